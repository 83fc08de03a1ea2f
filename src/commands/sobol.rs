//! `deltatol sobol PRESET`: the Sobol indices of one configuration (see
//! docs/sobol.md). Without `--config`, the configuration with every factor
//! high, or a study's only one.

use std::path::Path;

use crate::cli::SobolArgs;
use crate::commands::{
    check_threads, find_config, input_file, load_study, progress_bar, resolve_outputs,
    write_reports,
};
use crate::error::{Error, exit};
use crate::mc::Engine;
use crate::mc::sobol::{SobolError, SobolSpec};
use crate::report::sobol::{Chosen, SobolReport, SobolSubject, csv, text};
use crate::study::sobol::default_config;
use crate::study::{Response, Study};
use crate::{report, signals};

pub fn run(args: &SobolArgs) -> Result<u8, Error> {
    let threads = args.threads.map(usize::from);
    check_threads(threads)?;
    let study = load_study(&args.preset, args.seed)?;
    let responses = responses(&study, &args.responses)?;
    let labels = study.labels();
    let (config, chosen) = match &args.config {
        Some(label) => (find_config(&labels, label)?, Chosen::Given),
        None => default_config(&study),
    };
    let json_file = args.json.as_deref().filter(|p| *p != "-").map(Path::new);
    let outputs = resolve_outputs(
        input_file(&args.preset),
        &[("--json", json_file), ("--csv", args.csv.as_deref())],
    )?;
    let spec = SobolSpec::new(config, responses, args.samples, args.until);
    let signals = signals::Stop::install()?;
    let engine = Engine::new(threads).map_err(|e| Error::internal(e.to_string()))?;
    let bar = progress_bar(
        args.samples,
        format!("{}: Sobol indices of {}", study.name, labels[config]),
        args.quiet,
    );
    let snapshot = engine
        .sobol(&study, &spec, signals.flag(), &mut |s| {
            if let Some(bar) = &bar {
                bar.set_position(s.samples_done);
            }
        })
        .map_err(|e| sobol_error(&args.preset, e))?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let subject = SobolSubject {
        study: &study,
        source: &args.preset,
        label: labels[config].clone(),
        chosen,
    };
    let json_text = args
        .json
        .as_ref()
        .map(|_| report::json::to_string(&SobolReport::new(&snapshot, &subject)));
    let csv_text = args.csv.as_ref().map(|_| csv(&snapshot));
    let written = write_reports(
        &outputs,
        args.json.as_deref(),
        json_text.as_deref(),
        csv_text.as_deref(),
        args.quiet,
        || text(&snapshot, &subject),
    )?;
    if let Some(code) = signals.exit_code() {
        eprintln!(
            "deltatol: stopped by a signal after {} of {} samples{}",
            snapshot.samples_done,
            snapshot.samples_total,
            if written == 0 {
                ""
            } else {
                "; the report is marked cancelled"
            }
        );
        return Ok(code);
    }
    Ok(exit::OK)
}

/// The responses asked for, or every one the study simulates but `ed`
/// (which needs all of a robot's targets at once).
fn responses(study: &Study, asked: &[Response]) -> Result<Vec<Response>, Error> {
    let simulated = study.responses();
    if let Some(r) = asked.iter().find(|r| !simulated.contains(r)) {
        let names: Vec<&str> = simulated.iter().map(|r| r.name()).collect();
        return Err(Error::input(format!(
            "--response {r}: not simulated by {} (its responses: {})",
            study.name,
            names.join(", ")
        )));
    }
    if asked.contains(&Response::Ed) {
        return Err(Error::input(
            "--response ed: not a function of one target (it removes the best rigid motion \
             over all of a robot's targets), so it has no Sobol indices",
        ));
    }
    let mut out: Vec<Response> = simulated
        .into_iter()
        .filter(|r| *r != Response::Ed && (asked.is_empty() || asked.contains(r)))
        .collect();
    out.dedup();
    Ok(out)
}

/// A refusal of the run as the user's error (exit 2), naming the preset.
fn sobol_error(preset: &str, e: SobolError) -> Error {
    match e {
        SobolError::Group(_)
        | SobolError::Response(_)
        | SobolError::Samples(_)
        | SobolError::Subjects(_)
        | SobolError::InvalidStudy(_) => Error::input(format!("{preset}: {e}")),
        SobolError::NoSuchConfig { .. } | SobolError::NoResponses => Error::internal(e.to_string()),
    }
}
