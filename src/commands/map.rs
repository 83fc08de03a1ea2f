//! `deltatol map PRESET`: the workspace error map of one configuration.
//!
//! Without `--config`, the whole design runs first and the map is of its
//! worst configuration for the response and statistic (largest |value|,
//! the one a check would name); with it, only that configuration is
//! simulated. The map then costs about one configuration's share of a run.

use crate::cli::MapArgs;
use crate::commands::{
    check_threads, input_file, load_study, progress_bar, resolve_outputs, write_reports,
};
use crate::error::{Error, exit};
use crate::mc::calibrated::view::uncalibrated_table;
use crate::mc::map::{MapError, MapSpec, MapSpecError};
use crate::mc::until::{schedule_positions, stopped_study};
use crate::mc::{Engine, StatsTable};
use crate::report::map::{Chosen, MapReport, MapSubject, UntilStop};
use crate::study::{Response, Statistic};
use crate::{report, signals};

/// Configuration labels named in the refusal of an unknown one.
const LABELS_LISTED: usize = 8;

pub fn run(args: &MapArgs) -> Result<u8, Error> {
    let threads = args.engine.threads();
    check_threads(threads)?;
    let spec = MapSpec {
        rings: args.rings,
        sectors: args.sectors,
        layers: args.layers,
    };
    spec.validate().map_err(|e| spec_error(&e))?;
    let study = load_study(&args.preset, args.engine.seed)?;
    if args.uncalibrated && study.calibrated().is_none() {
        return Err(Error::input(format!(
            "--uncalibrated: {} is not a calibrated study (its [calibration] has no method), \
             so its map is of the robots as built already",
            args.preset
        )));
    }
    let response = args.response.unwrap_or(Response::Et);
    let responses = study.responses();
    if !responses.contains(&response) {
        let names: Vec<&str> = responses.iter().map(|r| r.name()).collect();
        return Err(Error::input(format!(
            "--response {response}: not simulated by {} (its responses: {})",
            study.name,
            names.join(", ")
        )));
    }
    let statistic = args.statistic.unwrap_or(study.analysis.statistic);
    let labels = study.labels();
    let given = match &args.config {
        Some(label) => Some(find_config(&labels, label)?),
        None => None,
    };
    let json_file = args.output.json_file();
    let outputs = resolve_outputs(
        input_file(&args.preset),
        &[("--json", json_file), ("--csv", args.csv.as_deref())],
    )?;
    let signals = signals::Stop::install()?;
    let engine = Engine::new(threads).map_err(|e| Error::internal(e.to_string()))?;
    // The whole design runs first to find the worst configuration, and with
    // `until` to find where the run stops: the map follows the same stop.
    let until = study.monte_carlo.until.is_some();
    let run = if until || (given.is_none() && labels.len() > 1) {
        let bar = progress_bar(
            study.total_trials(),
            format!("{}: the whole design", study.name),
            args.output.quiet,
        );
        let snapshot = engine
            .run(&study, signals.flag(), &mut |s| {
                if let Some(bar) = &bar {
                    bar.set_position(s.trials_done);
                }
            })
            .map_err(|e| Error::internal(e.to_string()))?;
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        if let Some(code) = signals.exit_code() {
            eprintln!("deltatol: stopped by a signal during the run of the whole design; no map");
            return Ok(code);
        }
        Some(snapshot)
    } else {
        None
    };
    let (config, chosen) = match (given, &run) {
        (Some(c), _) => (c, Chosen::Given),
        (None, Some(snapshot)) if labels.len() > 1 => {
            let uncalibrated = args
                .uncalibrated
                .then(|| uncalibrated_table(&study, &snapshot.table))
                .flatten();
            worst_config(
                uncalibrated.as_ref().unwrap_or(&snapshot.table),
                response,
                statistic,
            )
        }
        (None, _) => (0, Chosen::Only),
    };
    let (mapped, stopped) = match &run {
        Some(snapshot) if until => {
            let mapped = stopped_study(snapshot);
            let stopped = (snapshot.trials_done < study.total_trials()).then(|| UntilStop {
                positions_done: snapshot.clusters_done,
                positions: schedule_positions(&study),
            });
            (mapped, stopped)
        }
        _ => (study.clone(), None),
    };
    let bar = progress_bar(
        mapped.total_trials() / labels.len().max(1) as u64,
        format!("{}: map of {}", study.name, labels[config]),
        args.output.quiet,
    );
    let map = engine
        .map(&mapped, config, spec, signals.flag(), &mut |m| {
            if let Some(bar) = &bar {
                bar.set_position(m.trials_done);
            }
        })
        .map_err(|e| match e {
            MapError::Spec(e) => spec_error(&e),
            e => Error::internal(e.to_string()),
        })?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let map = map.shown(args.uncalibrated);
    let sums = map.summaries();
    let subject = MapSubject {
        study: &mapped,
        until: stopped,
        source: &args.preset,
        label: labels[config].clone(),
        chosen,
        response,
        statistic,
    };
    let json_text = args
        .output
        .json
        .as_ref()
        .map(|_| report::json::to_string(&MapReport::new(map, &sums, &subject)));
    let csv_text = args.csv.as_ref().map(|_| report::map::csv(map, &sums));
    let written = write_reports(
        &outputs,
        &args.output,
        json_text.as_deref(),
        csv_text.as_deref(),
        || report::map::text(map, &sums, &subject, !utf8_locale()),
    )?;
    if let Some(code) = signals.exit_code() {
        eprintln!(
            "deltatol: stopped by a signal after {} of {} samples of the map{}",
            map.trials_done,
            map.trials_total,
            if written == 0 {
                ""
            } else {
                "; the map is marked cancelled"
            }
        );
        return Ok(code);
    }
    Ok(exit::OK)
}

/// A refused cut, naming its flag.
pub(crate) fn spec_error(e: &MapSpecError) -> Error {
    Error::input(match e {
        MapSpecError::Divisions { axis, value } => format!(
            "--{} {value}: must be from 1 to {}",
            axis.name(),
            crate::mc::map::MAX_DIVISIONS
        ),
        MapSpecError::TooManyCells {
            rings,
            sectors,
            layers,
            cells,
        } => format!(
            "--rings {rings} --sectors {sectors} --layers {layers}: {cells} cells, at most {}",
            crate::mc::map::MAX_CELLS
        ),
    })
}

/// The index of the configuration labelled `label`.
pub(crate) fn find_config(labels: &[String], label: &str) -> Result<usize, Error> {
    labels.iter().position(|l| l == label).ok_or_else(|| {
        let shown: Vec<&str> = labels
            .iter()
            .take(LABELS_LISTED)
            .map(String::as_str)
            .collect();
        let more = if labels.len() > LABELS_LISTED {
            format!(", … ({} in all)", labels.len())
        } else {
            String::new()
        };
        Error::input(format!(
            "--config {label}: no such configuration; the labels are {}{more}",
            shown.join(", ")
        ))
    })
}

/// The configuration with the largest |statistic| of `response` in `table`
/// (the first in design order of equal ones; the first if none has data).
fn worst_config(table: &StatsTable, response: Response, statistic: Statistic) -> (usize, Chosen) {
    let mut worst = (0, f64::NAN);
    if let Some(ri) = table.response_index(response) {
        for c in 0..table.configs {
            let v = table.summary(c, ri).get(statistic);
            if v.is_finite() && (worst.1.is_nan() || v.abs() > worst.1.abs()) {
                worst = (c, v);
            }
        }
    }
    (worst.0, Chosen::Worst { value: worst.1 })
}

/// Whether the locale says UTF-8 (else the views are drawn in ASCII).
fn utf8_locale() -> bool {
    let var = |k: &str| std::env::var(k).ok();
    // the terminal type does not matter for text that may go to a file
    !crate::tui::plain::is_plain(
        var("LC_ALL").as_deref(),
        var("LC_CTYPE").as_deref(),
        var("LANG").as_deref(),
        Some("xterm"),
    )
}
