//! The `deltatol` binary: parses the command line, dispatches, and maps
//! errors to exit codes (0 ok, 1 a check failed, 2 invalid input or usage,
//! 3 internal error).

use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;

use clap::Parser;

use deltatol::cli::{Cli, Command};
use deltatol::error::{self, Error, exit};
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
            preset,
            no_color: tui_no_color,
        }) => explore(&preset, no_color || tui_no_color),
        Some(Command::Run {
            preset,
            json,
            csv,
            seed,
            threads,
            quiet,
        }) => run(
            &preset,
            json.as_deref(),
            csv.as_deref(),
            seed,
            threads.map(usize::from),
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
        },
    )
}

fn print_stdout(text: &str) -> Result<(), Error> {
    fsutil::write_stdout(text).map(|_| ())
}

/// The input file behind a preset argument, if it names one.
fn input_file(source: &str) -> Option<&Path> {
    let path = Path::new(source);
    path.is_file().then_some(path)
}

/// Resolves the output flags before the run, refusing clashes with the input
/// and with each other.
fn resolve_outputs<'a>(
    input: Option<&Path>,
    flags: &[(&'a str, Option<&Path>)],
) -> Result<Vec<(&'a str, fsutil::Output)>, Error> {
    let mut outputs = Vec::new();
    for (flag, path) in flags {
        if let Some(path) = path {
            let out =
                fsutil::resolve_output(path).map_err(|e| Error::input(format!("{flag} {e}")))?;
            outputs.push((*flag, out));
        }
    }
    let named: Vec<(&str, &fsutil::Output)> = outputs.iter().map(|(f, o)| (*f, o)).collect();
    fsutil::refuse_clashes(input, &named)?;
    Ok(outputs)
}

/// The worker-thread limit: more threads than this only slow a run down.
fn check_threads(threads: Option<usize>) -> Result<(), Error> {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    match threads {
        Some(n) if n > 4 * cores => Err(Error::input(format!(
            "--threads {n}: at most 4 × the {cores} cores of this machine ({})",
            4 * cores
        ))),
        _ => Ok(()),
    }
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
    let mut study = preset::load(source)?;
    if let Some(seed) = seed {
        study.monte_carlo.seed = seed;
        study
            .validate()
            .map_err(|e| Error::input(format!("--seed {seed}: {e}")))?;
    }
    let json_file = json.filter(|p| *p != "-").map(Path::new);
    let outputs = resolve_outputs(input_file(source), &[("--json", json_file), ("--csv", csv)])?;
    let signals = signals::Stop::install()?;
    let progress = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(study.total_samples());
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {percent:>3}% {human_pos}/{human_len} samples, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_message(study.name.clone());
        bar
    });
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
    let json_text =
        json.map(|_| report::json::to_string(&report::json::RunReport::new(&snapshot, source)));
    let csv_text = csv.map(|_| report::csv::configs_csv(&snapshot));
    // the report files as a set: both written, or neither
    let mut files: Vec<(&fsutil::Output, &[u8])> = Vec::new();
    for (flag, out) in &outputs {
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
    if let (Some("-"), Some(text)) = (json, &json_text) {
        print_stdout(text)?;
    }
    if !quiet && json != Some("-") {
        print_stdout(&report::text::run_report(&snapshot, source))?;
    }
    if let Some(code) = signals.exit_code() {
        eprintln!(
            "deltatol: stopped by a signal after {} of {} samples{}",
            snapshot.samples_done,
            snapshot.samples_total,
            if files.is_empty() {
                ""
            } else {
                "; the report is marked cancelled"
            }
        );
        return Ok(code);
    }
    let failed: Vec<_> = report::evaluate_checks(&snapshot)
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
    Ok(if failed.is_empty() {
        exit::OK
    } else {
        exit::CHECK_FAILED
    })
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
