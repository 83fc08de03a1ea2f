//! The `deltatol` binary: parses the command line, dispatches, and maps
//! errors to exit codes (0 ok, 1 a check failed, 2 invalid input or usage,
//! 3 internal error).

use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

use clap::Parser;

use deltatol::cli::{Cli, Command};
use deltatol::error::{Error, exit};
use deltatol::{analysis, bench, fsutil, mc, preset, report, tui};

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
            eprintln!("deltatol: {e}");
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
    let study = preset::load(source)?;
    tui::run(
        study,
        tui::TuiOptions {
            no_color,
            source: source.to_string(),
        },
    )?;
    Ok(exit::OK)
}

/// Refuses an output path whose directory does not exist, before the run.
fn check_output(path: &Path) -> Result<(), Error> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::input(format!(
            "{}: directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(Error::input(format!("{}: is a directory", path.display())));
    }
    Ok(())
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
    let mut study = preset::load(source)?;
    if let Some(seed) = seed {
        study.monte_carlo.seed = seed;
    }
    if let Some(path) = json.filter(|p| *p != "-") {
        check_output(Path::new(path))?;
    }
    if let Some(path) = csv {
        check_output(path)?;
    }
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
    let cancel = AtomicBool::new(false);
    // The engine, its threads and buffers go with the run: nothing is kept
    // while the reports are made.
    let snapshot = mc::Engine::new(threads)
        .and_then(|engine| {
            engine.run(&study, &cancel, &mut |s| {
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
        json.map(|_| report::json::to_string(&report::json::run_report(&snapshot, source)));
    let csv_text = csv.map(|_| report::csv::configs_csv(&snapshot));
    // the report files as a set: both written, or neither
    let mut files: Vec<(&Path, &[u8])> = Vec::new();
    if let (Some(path), Some(text)) = (json, &json_text)
        && path != "-"
    {
        files.push((Path::new(path), text.as_bytes()));
    }
    if let (Some(path), Some(text)) = (csv, &csv_text) {
        files.push((path, text.as_bytes()));
    }
    fsutil::write_all_atomic(&files)?;
    if let (Some("-"), Some(text)) = (json, &json_text) {
        print_stdout(text)?;
    }
    if !quiet && json != Some("-") {
        print_stdout(&report::text::run_report(&snapshot, source))?;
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
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(Error::input(format!(
            "--alpha must be in 0 < alpha < 1 (got {alpha})"
        )));
    }
    if pool_order < 2 {
        return Err(Error::input(format!(
            "--pool-order must be ≥ 2 (got {pool_order})"
        )));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
    let origin = path.display().to_string();
    let datasets = analysis::parse_csv(&text, &origin, factors)?;
    let options = analysis::AnalysisOptions { pool_order, alpha };
    let mut analyses = Vec::new();
    for (name, data) in &datasets {
        let mut a = analysis::analyze(data, &options)
            .map_err(|e| Error::input(format!("{origin}: column \"{name}\": {e}")))?;
        a.statistic = name.clone();
        analyses.push(a);
    }
    if let Some(path_or_dash) = json {
        let factors: Vec<&String> = datasets
            .first()
            .map(|(_, d)| d.factors.iter().collect())
            .unwrap_or_default();
        let value = serde_json::json!({
            "source": origin,
            "factors": factors,
            "responses": datasets.iter().map(|(n, _)| n).collect::<Vec<_>>(),
            "replicates": datasets.first().map_or(0, |(_, d)| d.y.first().map_or(0, Vec::len)),
            "blocked": datasets.first().is_some_and(|(_, d)| d.blocked),
            "analysis": report::json::analysis_map(datasets.iter().map(|(n, _)| n.clone()), &analyses),
        });
        let text = report::json::to_string(&value);
        if path_or_dash == "-" {
            return print_stdout(&text).map(|_| exit::OK);
        }
        check_output(Path::new(path_or_dash))?;
        fsutil::write_atomic(Path::new(path_or_dash), text.as_bytes(), true)?;
    }
    let mut out = String::new();
    for ((name, data), a) in datasets.iter().zip(&analyses) {
        out.push_str(&format!(
            "\n{name}: 2^{} design, {} replicate(s){}\n",
            data.factors.len(),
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
