//! `deltatol sobol PRESET`: the Sobol indices of one configuration (see
//! docs/sobol.md). Without `--config`, the configuration with every factor
//! high, or a study's only one.

use std::path::Path;

use crate::cli::SobolArgs;
use crate::commands::map::find_config;
use crate::commands::sobol_state::{self, SobolState};
use crate::commands::{
    check_threads, input_file, load_study, progress_bar, resolve_outputs, write_reports,
};
use crate::error::{Error, exit};
use crate::mc::shard::ShardSpec;
use crate::mc::sobol::{DEFAULT_SAMPLES, SobolError, SobolSnapshot, SobolSpec};
use crate::mc::{Engine, RunState};
use crate::report::sobol::{Chosen, SobolReport, SobolSubject, csv, text};
use crate::study::sobol::{default_config, default_responses};
use crate::study::{Response, Study};
use crate::{fsutil, report, signals};

pub fn run(args: &SobolArgs) -> Result<u8, Error> {
    let threads = args.engine.threads();
    check_threads(threads)?;
    let study = load_study(&args.preset, args.engine.seed)?;
    let responses = responses(&study, &args.responses)?;
    let labels = study.labels();
    let (config, chosen) = match &args.config {
        Some(label) => (find_config(&labels, label)?, Chosen::Given),
        None => default_config(&study),
    };
    let json_file = args.output.json_file();
    let outputs = resolve_outputs(
        input_file(&args.preset),
        &[("--json", json_file), ("--csv", args.csv.as_deref())],
    )?;
    let spec = SobolSpec::new(config, responses, args.samples, args.until);
    if let (Some(shard), Some(state)) = (args.shard, &args.state) {
        return run_shard(args, &study, &spec, shard, state);
    }
    let merged = if args.merge.is_empty() {
        None
    } else {
        Some(sobol_state::merge(&args.merge, &study, &spec)?)
    };
    let signals = signals::Stop::install()?;
    let engine = Engine::new(threads).map_err(|e| Error::internal(e.to_string()))?;
    let bar = progress_bar(
        args.samples,
        format!("{}: Sobol indices of {}", study.name, labels[config]),
        args.output.quiet,
    );
    let snapshot = match merged {
        Some(sums) => engine.sobol_merged(&study, &spec, sums),
        None => engine.sobol(&study, &spec, signals.flag(), &mut |s| {
            if let Some(bar) = &bar {
                bar.set_position(s.samples_done);
            }
        }),
    }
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
        .output
        .json
        .as_ref()
        .map(|_| report::json::to_string(&SobolReport::new(&snapshot, &subject)));
    let csv_text = args.csv.as_ref().map(|_| csv(&snapshot));
    let written = write_reports(
        &outputs,
        &args.output,
        json_text.as_deref(),
        csv_text.as_deref(),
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

/// `sobol --shard I/N --state PATH`: the shard's blocks, their sums written
/// as a state file (atomically: a shard stopped midway writes nothing).
fn run_shard(
    args: &SobolArgs,
    study: &Study,
    spec: &SobolSpec,
    shard: ShardSpec,
    state: &Path,
) -> Result<u8, Error> {
    let outputs = resolve_outputs(input_file(&args.preset), &[("--state", Some(state))])?;
    let signals = signals::Stop::install()?;
    let engine = Engine::new(args.engine.threads()).map_err(|e| Error::internal(e.to_string()))?;
    let snapshot = engine
        .sobol_shard(study, spec, shard, signals.flag(), &mut |_| {})
        .map_err(|e| sobol_error(&args.preset, e))?;
    if snapshot.state != RunState::Done || signals.exit_code().is_some() {
        eprintln!(
            "deltatol: shard {shard} stopped by a signal; no state written to {}",
            state.display()
        );
        return Ok(signals.exit_code().unwrap_or(exit::INTERNAL));
    }
    let bytes = SobolState::new(study, spec, shard, (*snapshot.sums).clone()).encode()?;
    let files: Vec<(&fsutil::Output, &[u8])> =
        outputs.iter().map(|(_, o)| (o, &bytes[..])).collect();
    signals.write_outputs(&files)?;
    if !args.output.quiet {
        eprintln!(
            "deltatol: Sobol shard {shard} of {}: {} samples, {} evaluations in {:.2} s; state in {} ({} bytes)",
            args.preset,
            snapshot.samples_done,
            snapshot.evaluations,
            snapshot.elapsed.as_secs_f64(),
            state.display(),
            bytes.len()
        );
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
    Ok(default_responses(study)
        .into_iter()
        .filter(|r| asked.is_empty() || asked.contains(r))
        .collect())
}

/// A refusal of the run as the user's error (exit 2), naming the preset.
fn sobol_error(preset: &str, e: SobolError) -> Error {
    match e {
        SobolError::Group(_)
        | SobolError::Response(_)
        | SobolError::Samples(_)
        | SobolError::Subjects(_)
        | SobolError::InvalidStudy(_)
        | SobolError::ShardUntil
        | SobolError::Shape => Error::input(format!("{preset}: {e}")),
        SobolError::NoSuchConfig { .. } | SobolError::NoResponses | SobolError::Lost => {
            Error::internal(e.to_string())
        }
    }
}

/// The Sobol indices `[analysis] sobol = true` asks for beside a run's
/// factorial analysis: the default configuration, every response but `ed`,
/// [`DEFAULT_SAMPLES`] samples (`None` when stopped by `cancel`).
pub fn beside_run(
    study: &Study,
    source: &str,
    engine: &Engine,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<Option<(SobolSnapshot, Chosen, String)>, Error> {
    let (config, chosen) = default_config(study);
    let spec = SobolSpec::new(config, responses(study, &[])?, DEFAULT_SAMPLES, None);
    let snapshot = engine
        .sobol(study, &spec, cancel, &mut |_| {})
        .map_err(|e| sobol_error(source, e))?;
    let label = study.labels().get(config).cloned().unwrap_or_default();
    Ok((snapshot.state == RunState::Done).then_some((snapshot, chosen, label)))
}

/// The run's JSON key `sobol` of `[analysis] sobol = true`, for the HTML
/// report: the indices of [`beside_run`] as their JSON reads back (`None`
/// without the key, or when stopped).
pub fn beside_report(
    study: &Study,
    source: &str,
    engine: &Engine,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<Option<crate::report::html::model::SobolJson>, Error> {
    if study.analysis.sobol != Some(true) {
        return Ok(None);
    }
    let Some((snapshot, chosen, label)) = beside_run(study, source, engine, cancel)? else {
        return Ok(None);
    };
    let subject = SobolSubject {
        study,
        source,
        label,
        chosen,
    };
    let value = serde_json::to_value(SobolReport::new(&snapshot, &subject))
        .map_err(|e| Error::internal(format!("the Sobol report: {e}")))?;
    serde_json::from_value(value)
        .map(Some)
        .map_err(|e| Error::internal(format!("the Sobol report read back: {e}")))
}
