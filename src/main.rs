//! The `deltatol` binary: parses the command line, dispatches, and maps
//! errors to exit codes (0 ok, 1 a check failed, 2 invalid input or usage,
//! 3 internal error).

use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;

use clap::Parser;

use deltatol::cli::{Cli, Command};
use deltatol::commands::{check_threads, input_file, load_study, progress_bar, resolve_outputs};
use deltatol::error::{self, Error, exit};
use deltatol::mc::shard::ShardSpec;
use deltatol::study::schema::Unit;
use deltatol::{analysis, bench, fsutil, mc, preset, report, signals, study, tui};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() {
                exit::INVALID_INPUT
            } else {
                exit::OK
            };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match dispatch(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("deltatol: {}", error::clip_lines(&e.to_string()));
            ExitCode::from(e.exit_code())
        }
    }
}

fn dispatch(cli: Cli) -> Result<u8, Error> {
    let no_color = cli.no_color;
    match cli.command {
        None => explore("thesis", no_color),
        Some(Command::Tui {
            report: Some(state),
            no_color: tui_no_color,
            ..
        }) => explore_report(&state, no_color || tui_no_color),
        Some(Command::Tui {
            preset,
            no_color: tui_no_color,
            report: None,
        }) => explore(&preset, no_color || tui_no_color),
        Some(Command::Run {
            preset,
            json,
            csv,
            seed,
            threads,
            quiet,
            shard,
            state,
        }) => match (shard, state) {
            (Some(spec), Some(state)) => {
                run_shard(&preset, spec, &state, seed, threads.map(usize::from), quiet)
            }
            _ => run(
                &preset,
                json.as_deref(),
                csv.as_deref(),
                seed,
                threads.map(usize::from),
                quiet,
            ),
        },
        Some(Command::Optimize {
            preset,
            json,
            write,
            seed,
            threads,
            quiet,
        }) => {
            check_threads(threads.map(usize::from))?;
            deltatol::optimize::command::run(deltatol::optimize::command::Request {
                study: load_study(&preset, seed)?,
                source: &preset,
                json: json.as_deref(),
                write: write.as_deref(),
                threads: threads.map(usize::from),
                quiet,
            })
        }
        Some(Command::Merge {
            states,
            json,
            csv,
            partial,
            state,
            quiet,
        }) => merge(
            &states,
            json.as_deref(),
            csv.as_deref(),
            partial,
            state.as_deref(),
            quiet,
        ),
        Some(Command::Analyze {
            csv,
            factors,
            json,
            pool_order,
            alpha,
        }) => analyze(&csv, factors.as_deref(), json.as_deref(), pool_order, alpha),
        Some(Command::Presets { name }) => presets(name.as_deref()),
        Some(Command::Map(args)) => deltatol::commands::map::run(&args),
        Some(Command::Sobol(args)) => deltatol::commands::sobol::run(&args),
        Some(Command::Bench {
            samples,
            repeat,
            scaling,
        }) => {
            bench::run(samples, repeat.max(1), scaling)?;
            Ok(exit::OK)
        }
    }
}

fn explore(source: &str, no_color: bool) -> Result<u8, Error> {
    if !std::io::stdout().is_terminal() {
        return Err(Error::input(
            "standard output is not a terminal, and the explorer needs one; \
             for a headless run use `deltatol run thesis` (see `deltatol --help`)",
        ));
    }
    let (study, origin) = preset::load_source(source)?;
    // 0, or 128 + the signal that ended it
    tui::run(
        study,
        tui::TuiOptions {
            no_color,
            source: source.to_string(),
            origin: Some(origin),
            report: None,
        },
    )
}

/// `tui --report STATE`: a merged (or single-shard) run, read-only.
fn explore_report(path: &Path, no_color: bool) -> Result<u8, Error> {
    if !std::io::stdout().is_terminal() {
        return Err(Error::input(
            "standard output is not a terminal, and the explorer needs one; \
             for the report as text use `deltatol merge STATE`",
        ));
    }
    let merged = deltatol::state::merge(&[path.to_path_buf()], true)?;
    let what = path.display().to_string();
    tui::run(
        merged.study,
        tui::TuiOptions {
            no_color,
            source: merged.source,
            origin: None,
            report: Some((merged.folding.snapshot, what)),
        },
    )
}

fn print_stdout(text: &str) -> Result<(), Error> {
    fsutil::write_stdout(text).map(|_| ())
}

fn run(
    source: &str,
    json: Option<&str>,
    csv: Option<&Path>,
    seed: Option<u64>,
    threads: Option<usize>,
    quiet: bool,
) -> Result<u8, Error> {
    check_threads(threads)?;
    let study = load_study(source, seed)?;
    let json_file = json.filter(|p| *p != "-").map(Path::new);
    let outputs = resolve_outputs(input_file(source), &[("--json", json_file), ("--csv", csv)])?;
    let signals = signals::Stop::install()?;
    let progress = progress_bar(study.total_samples(), study.name.clone(), quiet);
    // The engine, its threads and buffers go with the run: nothing is kept
    // while the reports are made.
    let snapshot = mc::Engine::new(threads)
        .and_then(|engine| {
            engine.run(&study, signals.flag(), &mut |s| {
                if let Some(bar) = &progress {
                    bar.set_position(s.samples_done);
                }
            })
        })
        .map_err(|e| Error::internal(e.to_string()))?;
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let report = Report {
        source,
        json,
        outputs: &outputs,
        quiet,
        missing_shards: None,
    };
    if let Some(code) = signals.exit_code() {
        let written = report.write(&snapshot)?;
        eprintln!(
            "deltatol: stopped by a signal after {} of {} samples{}",
            snapshot.samples_done,
            snapshot.samples_total,
            if written {
                "; the report is marked cancelled"
            } else {
                ""
            }
        );
        return Ok(code);
    }
    report.write(&snapshot)?;
    Ok(report_checks(&snapshot))
}

/// Where a finished run's reports go.
struct Report<'a> {
    source: &'a str,
    json: Option<&'a str>,
    outputs: &'a [(&'a str, fsutil::Output)],
    quiet: bool,
    /// A partial merge's missing shards (indices, count).
    missing_shards: Option<(&'a [u32], u32)>,
}

impl Report<'_> {
    /// Writes the report files as a set (both, or neither), then the JSON
    /// or text to standard output. Whether a file was written.
    fn write(&self, snapshot: &mc::Snapshot) -> Result<bool, Error> {
        let json_text = self.json.map(|_| {
            let mut r = report::json::RunReport::new(snapshot, self.source);
            r.missing_shards = self.missing_shards.map(|(m, _)| m.to_vec());
            report::json::to_string(&r)
        });
        let csv_text = self
            .outputs
            .iter()
            .any(|(flag, _)| *flag == "--csv")
            .then(|| report::csv::configs_csv(snapshot));
        let mut files: Vec<(&fsutil::Output, &[u8])> = Vec::new();
        for (flag, out) in self.outputs {
            let text = if *flag == "--json" {
                &json_text
            } else {
                &csv_text
            };
            if let Some(text) = text {
                files.push((out, text.as_bytes()));
            }
        }
        fsutil::write_outputs(&files)?;
        if let (Some("-"), Some(text)) = (self.json, &json_text) {
            print_stdout(text)?;
        }
        if !self.quiet && self.json != Some("-") {
            let mut text = report::text::run_report(snapshot, self.source);
            if let Some((missing, count)) = self.missing_shards {
                text.push_str(&format!(
                    "\nPartial merge: missing shards {}\n",
                    deltatol::state::list_shards(missing, count)
                ));
            }
            print_stdout(&text)?;
        }
        Ok(!files.is_empty())
    }
}

/// Reports the failed checks on stderr; the exit code.
fn report_checks(snapshot: &mc::Snapshot) -> u8 {
    let failed: Vec<_> = report::evaluate_checks(snapshot)
        .into_iter()
        .filter(|c| !c.pass)
        .collect();
    for c in &failed {
        eprintln!(
            "deltatol: check failed: {} {} = {} {unit} in configuration {} exceeds the limit {} {unit}",
            c.response,
            c.statistic,
            report::text::sig(c.value),
            c.config,
            report::text::sig(c.limit),
            unit = c.response.unit()
        );
    }
    if failed.is_empty() {
        exit::OK
    } else {
        exit::CHECK_FAILED
    }
}

/// `run --shard I/N --state PATH`: one shard's blocks, written as a state
/// file (atomically: a shard stopped midway writes nothing).
fn run_shard(
    source: &str,
    spec: ShardSpec,
    state_path: &Path,
    seed: Option<u64>,
    threads: Option<usize>,
    quiet: bool,
) -> Result<u8, Error> {
    check_threads(threads)?;
    let study = load_study(source, seed)?;
    if study.monte_carlo.until.is_some() {
        return Err(Error::input(format!(
            "{source}: `monte_carlo.until` stops a run by its own results, and a shard is a \
             fixed set of blocks that cannot know them: remove `until` to shard the run \
             (`positions` then sets its size), or run it whole"
        )));
    }
    let outputs = resolve_outputs(input_file(source), &[("--state", Some(state_path))])?;
    let signals = signals::Stop::install()?;
    let result = mc::Engine::new(threads)
        .and_then(|engine| engine.run_shard(&study, spec, signals.flag()))
        .map_err(|e| Error::internal(e.to_string()))?;
    let (Some(result), None) = (result, signals.exit_code()) else {
        eprintln!(
            "deltatol: shard {spec} stopped by a signal; no state written to {}",
            state_path.display()
        );
        return Ok(signals.exit_code().unwrap_or(exit::INTERNAL));
    };
    let (samples, blocks, seconds) = (result.samples(), result.blocks(&study), result.seconds);
    let bytes = deltatol::state::State::new(&study, source, spec, result).encode()?;
    let files: Vec<(&fsutil::Output, &[u8])> =
        outputs.iter().map(|(_, o)| (o, &bytes[..])).collect();
    fsutil::write_outputs(&files)?;
    if !quiet {
        eprintln!(
            "deltatol: shard {spec} of {source}: {blocks} blocks, {samples} samples in {seconds:.2} s; state in {} ({} bytes)",
            state_path.display(),
            bytes.len()
        );
    }
    Ok(exit::OK)
}

/// `merge STATE...`: the shards folded and reported as `run` reports.
fn merge(
    paths: &[std::path::PathBuf],
    json: Option<&str>,
    csv: Option<&Path>,
    partial: bool,
    state_out: Option<&Path>,
    quiet: bool,
) -> Result<u8, Error> {
    let json_file = json.filter(|p| *p != "-").map(Path::new);
    let outputs = resolve_outputs(
        None,
        &[
            ("--json", json_file),
            ("--csv", csv),
            ("--state", state_out),
        ],
    )?;
    // an output may not replace one of the inputs
    let named: Vec<(&str, &fsutil::Output)> = outputs.iter().map(|(f, o)| (*f, o)).collect();
    for path in paths {
        fsutil::refuse_clashes(Some(path), &named)?;
    }
    let merged = deltatol::state::merge(paths, partial)?;
    let snapshot = &merged.folding.snapshot;
    let (reports, states): (Vec<_>, Vec<_>) = outputs
        .into_iter()
        .partition(|(flag, _)| *flag != "--state");
    if let Some((_, out)) = states.first() {
        let bytes = merged.state.encode()?;
        fsutil::write_outputs(&[(out, &bytes[..])])?;
    }
    let report = Report {
        source: &merged.source,
        json,
        outputs: &reports,
        quiet,
        missing_shards: (!merged.missing.is_empty())
            .then_some((merged.missing.as_slice(), merged.shards)),
    };
    report.write(snapshot)?;
    if !merged.missing.is_empty() {
        eprintln!(
            "deltatol: partial merge: {} of {} shards missing ({}), {} of {} blocks; the report is marked partial",
            merged.missing.len(),
            merged.shards,
            deltatol::state::list_shards(&merged.missing, merged.shards),
            merged.folding.missing_blocks,
            merged.folding.blocks
        );
    }
    Ok(report_checks(snapshot))
}

fn analyze(
    path: &Path,
    factors: Option<&[String]>,
    json: Option<&str>,
    pool_order: u32,
    alpha: f64,
) -> Result<u8, Error> {
    study::ALPHA
        .check_float(alpha, "alpha", Unit::None)
        .map_err(|e| Error::input(format!("--alpha {e}")))?;
    study::POOL_ORDER
        .check_integer(u64::from(pool_order), "pool_order")
        .map_err(|e| Error::input(format!("--pool-order {e}")))?;
    let outputs = resolve_outputs(
        Some(path),
        &[("--json", json.filter(|p| *p != "-").map(Path::new))],
    )?;
    let text = fsutil::read_text(path, fsutil::CSV_CAP_BYTES, "CSV file")?;
    let origin = path.display().to_string();
    let experiment = analysis::parse_experiment(&text, &origin, factors)?;
    let design = &experiment.design;
    let datasets = &experiment.responses;
    let options = analysis::AnalysisOptions { pool_order, alpha };
    let mut analyses = Vec::new();
    for (name, data) in datasets {
        let mut a = analysis::analyze_fraction(data, design, &options)
            .map_err(|e| Error::input(format!("{origin}: column \"{name}\": {e}")))?;
        a.statistic = name.clone();
        analyses.push(a);
    }
    if json.is_some() {
        let mut report = report::json::AnalyzeReport::new(&origin, datasets, &analyses);
        report.design = (!design.is_full()).then(|| design.summary());
        let text = report::json::to_string(&report);
        if json == Some("-") {
            return print_stdout(&text).map(|_| exit::OK);
        }
        let files: Vec<(&fsutil::Output, &[u8])> =
            outputs.iter().map(|(_, o)| (o, text.as_bytes())).collect();
        fsutil::write_outputs(&files)?;
    }
    let mut out = String::new();
    if !design.is_full() {
        out.push_str(&format!("\n{}\n{}", design.headline(), design.describe()));
    }
    for ((name, data), a) in datasets.iter().zip(&analyses) {
        let what = if design.is_full() {
            format!("2^{} design", data.factors.len())
        } else {
            format!("{} fraction", design.fraction_name())
        };
        out.push_str(&format!(
            "\n{name}: {what}, {} replicate(s){}\n",
            data.y.first().map_or(0, Vec::len),
            if data.blocked { " as blocks" } else { "" }
        ));
        report::text::pareto(a, &mut out);
        report::text::analysis_tables(a, "response units", &mut out);
    }
    print_stdout(&format!("deltatol analyze — {origin}\n{out}"))?;
    Ok(exit::OK)
}

fn presets(name: Option<&str>) -> Result<u8, Error> {
    match name {
        Some(name) => {
            let text = preset::embedded()
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, t)| *t)
                .ok_or_else(|| {
                    let names: Vec<&str> = preset::embedded().iter().map(|(n, _)| *n).collect();
                    Error::input(format!(
                        "unknown preset \"{name}\"; embedded presets: {}",
                        names.join(", ")
                    ))
                })?;
            print_stdout(text)?;
        }
        None => {
            let mut out = String::from(
                "Embedded presets (run one with `deltatol run NAME`, print it with `deltatol presets NAME`):\n",
            );
            for (name, _) in preset::embedded() {
                let study = preset::load(name)?;
                out.push_str(&format!(
                    "  {name:<10} {:>5} configurations  {}\n",
                    study.configurations(),
                    study.description
                ));
            }
            print_stdout(&out)?;
        }
    }
    Ok(exit::OK)
}
