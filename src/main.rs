//! The `deltatol` binary: parses the command line, dispatches, and maps
//! errors to exit codes (0 ok, 1 a check failed, 2 invalid input or usage,
//! 3 internal error).

use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;

use clap::Parser;
use clap::error::ContextValue;

use deltatol::cli::{Cli, Command, EngineArgs, Output};
use deltatol::commands::{
    check_threads, input_file, load_study, load_study_with, optimizable, progress_bar,
    resolve_outputs,
};
use deltatol::error::{self, Error, exit};
use deltatol::mc::shard::ShardSpec;
use deltatol::study::schema::Unit;
use deltatol::{analysis, bench, fsutil, mc, preset, report, signals, study, tui};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // help and version go to stdout as they are; a usage error is cut
        // like every other message (it may echo a huge argument)
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::from(exit::OK);
        }
        Err(e) => {
            let mut text = e.render().to_string();
            for (_, value) in e.context() {
                if let ContextValue::String(v) = value {
                    text = text.replace(v.as_str(), &error::shorten(v));
                }
            }
            eprintln!("{}", error::clip_lines(&text));
            return ExitCode::from(exit::INVALID_INPUT);
        }
    };
    match dispatch(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            // the reason's line; a source line quoted below stays as written
            let message = e.to_string();
            let (reason, context) = message.split_at(message.find('\n').unwrap_or(message.len()));
            let message = error::short_numbers(reason) + context;
            eprintln!("deltatol: {}", error::clip_lines(&message));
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
            output,
            csv,
            engine,
            shard,
            state,
        }) => match (shard, state) {
            (Some(spec), Some(state)) => run_shard(&preset, spec, &state, &engine, output.quiet),
            _ => run(&preset, &output, csv.as_deref(), &engine),
        },
        Some(Command::Optimize {
            preset,
            output,
            write,
            engine,
        }) => {
            check_threads(engine.threads())?;
            deltatol::commands::optimize::run(deltatol::commands::optimize::Request {
                study: load_study_with(&preset, engine.seed, optimizable)?,
                source: &preset,
                json: output.json.as_deref(),
                write: write.as_deref(),
                threads: engine.threads(),
                quiet: output.quiet,
            })
        }
        Some(Command::Merge {
            states,
            output,
            csv,
            partial,
            state,
        }) => merge(&states, &output, csv.as_deref(), partial, state.as_deref()),
        Some(Command::Analyze {
            csv,
            factors,
            output,
            pool_order,
            alpha,
        }) => analyze(&csv, factors.as_deref(), &output, pool_order, alpha),
        Some(Command::Presets { name }) => presets(name.as_deref()),
        Some(Command::Map(args)) => deltatol::commands::map::run(&args),
        Some(Command::Compare(args)) => deltatol::commands::compare::run(&args),
        Some(Command::Report(args)) => deltatol::commands::report::run(&args),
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
    output: &Output,
    csv: Option<&Path>,
    engine: &EngineArgs,
) -> Result<u8, Error> {
    let (json, quiet, threads) = (output.json.as_deref(), output.quiet, engine.threads());
    check_threads(threads)?;
    let study = load_study(source, engine.seed)?;
    let outputs = resolve_outputs(
        input_file(source),
        &[("--json", output.json_file()), ("--csv", csv)],
    )?;
    let signals = signals::Stop::install()?;
    let progress = progress_bar(study.total_trials(), study.name.clone(), quiet);
    // The engine, its threads and buffers go with the run: nothing is kept
    // while the reports are made.
    let snapshot = mc::Engine::new(threads)
        .and_then(|engine| {
            engine.run(&study, signals.flag(), &mut |s| {
                if let Some(bar) = &progress {
                    bar.set_position(s.trials_done);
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
        state: None,
        signals: &signals,
    };
    if let Some(code) = signals.exit_code() {
        let written = report.write(&snapshot)?;
        eprintln!(
            "deltatol: stopped by a signal after {} of {} samples{}",
            snapshot.trials_done,
            snapshot.trials_total,
            if written {
                "; the report is marked cancelled"
            } else {
                ""
            }
        );
        return Ok(code);
    }
    report.write(&snapshot)?;
    if let Some(code) = late_signal(&signals) {
        return Ok(code);
    }
    Ok(report_checks(&snapshot))
}

/// The exit code of a signal that arrived while a finished command wrote
/// its outputs (they are complete): it still ends the process.
fn late_signal(signals: &signals::Stop) -> Option<u8> {
    let code = signals.exit_code()?;
    eprintln!("deltatol: stopped by a signal as the outputs were written; they are complete");
    Some(code)
}

/// Where a finished run's reports go.
struct Report<'a> {
    source: &'a str,
    json: Option<&'a str>,
    outputs: &'a [(&'a str, fsutil::Output)],
    quiet: bool,
    /// A partial merge's missing shards (indices, count).
    missing_shards: Option<(&'a [u32], u32)>,
    /// The merged state, for `--state`.
    state: Option<&'a [u8]>,
    signals: &'a signals::Stop,
}

impl Report<'_> {
    /// Writes the report files (and a merge's state) as a set: all, or
    /// none; then the JSON or text to standard output. Whether a file was
    /// written.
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
            let bytes = match *flag {
                "--json" => json_text.as_deref().map(str::as_bytes),
                "--csv" => csv_text.as_deref().map(str::as_bytes),
                _ => self.state,
            };
            if let Some(bytes) = bytes {
                files.push((out, bytes));
            }
        }
        self.signals.write_outputs(&files)?;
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
    let failed: Vec<_> = deltatol::checks::evaluate_checks(snapshot)
        .into_iter()
        .filter(|c| !c.pass())
        .collect();
    for c in &failed {
        let unit = c.response.unit();
        match (c.verdict, c.verdict.reason()) {
            (study::CheckVerdict::NoData, Some(why)) => eprintln!(
                "deltatol: check failed: {} {} in configuration {}: {why} (limit {} {unit})",
                c.response,
                c.statistic,
                c.config,
                report::text::sig(c.limit),
            ),
            _ => eprintln!(
                "deltatol: check failed: {} {} = {} {unit} in configuration {} exceeds the limit {} {unit}",
                c.response,
                c.statistic,
                report::text::sig(c.value),
                c.config,
                report::text::sig(c.limit),
            ),
        }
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
    engine: &EngineArgs,
    quiet: bool,
) -> Result<u8, Error> {
    let threads = engine.threads();
    check_threads(threads)?;
    let study = load_study_with(source, engine.seed, mc::shard::shardable)?;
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
    let (trials, blocks, seconds) = (result.trials(), result.blocks(&study), result.seconds);
    let bytes = deltatol::state::State::new(&study, source, spec, result).encode()?;
    let files: Vec<(&fsutil::Output, &[u8])> =
        outputs.iter().map(|(_, o)| (o, &bytes[..])).collect();
    signals.write_outputs(&files)?;
    if let Some(code) = late_signal(&signals) {
        return Ok(code);
    }
    if !quiet {
        eprintln!(
            "deltatol: shard {spec} of {source}: {blocks} blocks, {trials} samples in {seconds:.2} s; state in {} ({} bytes)",
            state_path.display(),
            bytes.len()
        );
    }
    Ok(exit::OK)
}

/// `merge STATE...`: the shards folded and reported as `run` reports.
fn merge(
    paths: &[std::path::PathBuf],
    output: &Output,
    csv: Option<&Path>,
    partial: bool,
    state_out: Option<&Path>,
) -> Result<u8, Error> {
    let (json, quiet) = (output.json.as_deref(), output.quiet);
    let json_file = output.json_file();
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
    let signals = signals::Stop::install()?;
    let merged = deltatol::state::merge(paths, partial)?;
    if let Some(code) = signals.exit_code() {
        eprintln!("deltatol: merge stopped by a signal; nothing written");
        return Ok(code);
    }
    let snapshot = &merged.folding.snapshot;
    let state = match state_out {
        Some(_) => Some(merged.state.encode()?),
        None => None,
    };
    let report = Report {
        source: &merged.source,
        json,
        outputs: &outputs,
        quiet,
        missing_shards: (!merged.missing.is_empty())
            .then_some((merged.missing.as_slice(), merged.shards)),
        state: state.as_deref(),
        signals: &signals,
    };
    report.write(snapshot)?;
    if let Some(code) = late_signal(&signals) {
        return Ok(code);
    }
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
    output: &Output,
    pool_order: u32,
    alpha: f64,
) -> Result<u8, Error> {
    let json = output.json.as_deref();
    study::ALPHA
        .check_float(alpha, "alpha", Unit::None)
        .map_err(|e| Error::input(format!("--alpha {e}")))?;
    study::POOL_ORDER
        .check_integer(u64::from(pool_order), "pool_order")
        .map_err(|e| Error::input(format!("--pool-order {e}")))?;
    let outputs = resolve_outputs(Some(path), &[("--json", output.json_file())])?;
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
    if output.quiet {
        return Ok(exit::OK);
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
