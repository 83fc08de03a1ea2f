//! What `deltatol report` reads, and the [`Report`] made of it.
//!
//! INPUT is one of three kinds, told apart by content, not by name:
//! - **state files** (`run --shard … --state`, `merge --state`): the
//!   16-byte magic; several inputs must all be state files of one run;
//! - **a JSON report** (`run --json`): a file whose text starts with `{`;
//!   it must be of this deltatol version (its `deltatol` key);
//! - **a preset**: an embedded preset's name, or a TOML file; it is run
//!   first, with `--seed` and `--threads`.
//!
//! Anything else is refused, naming the file (exit 2). A preset or state
//! files give everything: the run's tables (histograms), the workspace map
//! of the worst configuration (made now: one configuration's trials), and
//! with `--allocation` `optimize`'s answer. A JSON report gives what it
//! holds; the page says how to get the rest.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::commands::{check_threads, load_study, progress_bar};
use crate::error::Error;
use crate::fsutil;
use crate::mc::calibrated::view::uncalibrated_table;
use crate::mc::map::MapSpec;
use crate::mc::{Engine, RunState, Snapshot};
use crate::report::allocation::AllocationReport;
use crate::report::html::model::{AllocationJson, RunJson};
use crate::report::html::workspace::MapFigure;
use crate::report::html::{Options, Report, Tables, map_subject};
use crate::report::json::RunReport;
use crate::study::{Response, Statistic, Study};

/// The three kinds of input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// An embedded preset's name or a preset file's path.
    Preset(String),
    /// A run's JSON report.
    Json(PathBuf),
    /// State files of one run.
    States(Vec<PathBuf>),
}

/// What the command asked for, beside its input.
pub struct Request<'a> {
    pub seed: Option<u64>,
    pub threads: Option<usize>,
    pub quiet: bool,
    /// Merge state files with shards missing.
    pub partial: bool,
    /// `--config` labels and `--response` names.
    pub configs: &'a [String],
    pub responses: &'a [Response],
    pub allocation: bool,
}

const NONE_OF_THE_KINDS: &str = "not a preset (TOML), a JSON report of `deltatol run --json`, \
     nor a state file of `deltatol run --shard`";

/// Which kind `inputs` are.
pub fn classify(inputs: &[String]) -> Result<Input, Error> {
    let Some(first) = inputs.first() else {
        return Err(Error::input("report: no INPUT given"));
    };
    if inputs.len() > 1 {
        let mut paths = Vec::new();
        for i in inputs {
            let path = PathBuf::from(i);
            if !is_state(&path)? {
                return Err(Error::input(format!(
                    "{i}: not a state file; several inputs must all be the state files of one \
                     sharded run (a preset or a JSON report is given alone)"
                )));
            }
            paths.push(path);
        }
        return Ok(Input::States(paths));
    }
    let path = Path::new(first);
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(Error::input(format!(
            "{first}: is a directory; {NONE_OF_THE_KINDS}"
        ))),
        Ok(_) => {
            if is_state(path)? {
                return Ok(Input::States(vec![path.to_path_buf()]));
            }
            let bytes = std::fs::read(path)
                .map_err(|e| Error::input(format!("{first}: cannot read: {e}")))?;
            let Ok(text) = std::str::from_utf8(&bytes) else {
                return Err(Error::input(format!(
                    "{first}: {NONE_OF_THE_KINDS} (it is not UTF-8 text)"
                )));
            };
            let text = text.trim_start_matches('\u{feff}').trim_start();
            if text.starts_with('{') {
                return Ok(Input::Json(path.to_path_buf()));
            }
            let toml_named = path.extension().is_some_and(|e| e == "toml");
            if toml_named || text.parse::<toml::Table>().is_ok() {
                return Ok(Input::Preset(first.clone()));
            }
            Err(Error::input(format!("{first}: {NONE_OF_THE_KINDS}")))
        }
        // not a file: an embedded preset, or refused by the preset loader
        Err(_) => Ok(Input::Preset(first.clone())),
    }
}

/// Whether `path` starts like a state file.
fn is_state(path: &Path) -> Result<bool, Error> {
    use std::io::Read;
    let Ok(mut f) = std::fs::File::open(path) else {
        return Err(Error::input(format!(
            "{}: cannot open: no such file, or not readable",
            path.display()
        )));
    };
    let mut head = [0u8; 16];
    let mut got = 0;
    while got < head.len() {
        match f.read(&mut head[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) => {
                return Err(Error::input(format!(
                    "{}: cannot read: {e}",
                    path.display()
                )));
            }
        }
    }
    Ok(crate::state::is_state(&head[..got]))
}

/// The input file, if the input is one (for the outputs' clash check).
pub fn input_files(input: &Input) -> Vec<PathBuf> {
    match input {
        Input::Preset(p) => crate::commands::input_file(p)
            .map(Path::to_path_buf)
            .into_iter()
            .collect(),
        Input::Json(p) => vec![p.clone()],
        Input::States(p) => p.clone(),
    }
}

/// The report of `input`, and the exit code of a signal that stopped its
/// run (the report is then marked cancelled).
pub fn load(input: &Input, req: &Request, cancel: &AtomicBool) -> Result<(Report, Options), Error> {
    match input {
        Input::Json(path) => {
            for (flag, given) in [
                ("--seed", req.seed.is_some()),
                ("--threads", req.threads.is_some()),
                ("--allocation", req.allocation),
                ("--partial", req.partial),
            ] {
                if given {
                    return Err(Error::input(format!(
                        "{flag}: {} is a JSON report of a finished run; {flag} needs the preset \
                         (or the run's state files)",
                        path.display()
                    )));
                }
            }
            let run = read_json(path)?;
            let options = options_of(&run, req)?;
            let (response, statistic) = map_subject(&run, &options);
            let worst = run.worst_config(&response, &statistic);
            let label = run.configs.get(worst).map_or("", |c| c.label.as_str());
            let map = Err(format!(
                "A JSON report holds no map. The map of its worst configuration by {response} \
                 {statistic} ({label}) is made by `deltatol map {} --config '{label}' \
                 --response {response} --statistic {statistic}`, or in this page by \
                 `deltatol report {}` (the preset, run again) or from the run's state files.",
                run.source, run.source
            ));
            let report = Report {
                version: run.deltatol.clone().unwrap_or_default(),
                preset_sha256: run.preset_sha256.clone().unwrap_or_default(),
                run,
                tables: None,
                map,
                allocation: None,
            };
            Ok((report, options))
        }
        Input::Preset(source) => {
            check_threads(req.threads)?;
            let study = load_study(source, req.seed)?;
            check_labels(&study, req)?;
            let engine = Engine::new(req.threads).map_err(|e| Error::internal(e.to_string()))?;
            let bar = progress_bar(study.total_trials(), study.name.clone(), req.quiet);
            let snapshot = engine
                .run(&study, cancel, &mut |s| {
                    if let Some(bar) = &bar {
                        bar.set_position(s.trials_done);
                    }
                })
                .map_err(|e| Error::internal(e.to_string()))?;
            if let Some(bar) = bar {
                bar.finish_and_clear();
            }
            of_snapshot(&snapshot, source, None, &study, &engine, req, cancel)
        }
        Input::States(paths) => {
            if req.seed.is_some() {
                return Err(Error::input(
                    "--seed: state files hold their run's seed; give the preset to run another",
                ));
            }
            check_threads(req.threads)?;
            let merged = crate::state::merge(paths, req.partial)?;
            let this = env!("CARGO_PKG_VERSION");
            if merged.state.deltatol != this {
                return Err(Error::input(format!(
                    "{}: written by deltatol {}; this is deltatol {this}, and results are the \
                     same bits only within one version: report with the deltatol that ran it",
                    paths[0].display(),
                    merged.state.deltatol
                )));
            }
            check_labels(&merged.study, req)?;
            let engine = Engine::new(req.threads).map_err(|e| Error::internal(e.to_string()))?;
            let missing = (!merged.missing.is_empty()).then_some(merged.missing.as_slice());
            of_snapshot(
                &merged.folding.snapshot,
                &merged.source,
                missing,
                &merged.study,
                &engine,
                req,
                cancel,
            )
        }
    }
}

/// Refuses `--config` labels and `--response` names the study lacks.
fn check_labels(study: &Study, req: &Request) -> Result<(), Error> {
    let labels = study.labels();
    for label in req.configs {
        if !labels.contains(label) {
            return Err(unknown_config(label, &labels));
        }
    }
    let responses = study.responses();
    for r in req.responses {
        if !responses.contains(r) {
            let names: Vec<&str> = responses.iter().map(|r| r.name()).collect();
            return Err(Error::input(format!(
                "--response {r}: not simulated by {} (its responses: {})",
                study.name,
                names.join(", ")
            )));
        }
    }
    Ok(())
}

fn unknown_config(label: &str, labels: &[String]) -> Error {
    const LISTED: usize = 8;
    let shown: Vec<&str> = labels.iter().take(LISTED).map(String::as_str).collect();
    let more = if labels.len() > LISTED {
        format!(", … ({} in all)", labels.len())
    } else {
        String::new()
    };
    Error::input(format!(
        "--config {label}: no such configuration; the labels are {}{more}",
        shown.join(", ")
    ))
}

/// The options of `req` on `run` (labels as indices).
fn options_of(run: &RunJson, req: &Request) -> Result<Options, Error> {
    let labels: Vec<String> = run.configs.iter().map(|c| c.label.clone()).collect();
    let mut configs = Vec::new();
    for label in req.configs {
        match run.config_index(label) {
            Some(c) => configs.push(c),
            None => return Err(unknown_config(label, &labels)),
        }
    }
    let mut responses = Vec::new();
    for r in req.responses {
        let name = r.name().to_string();
        if !run.responses.contains(&name) {
            return Err(Error::input(format!(
                "--response {r}: not in the report's responses ({})",
                run.responses.join(", ")
            )));
        }
        if !responses.contains(&name) {
            responses.push(name);
        }
    }
    Ok(Options { configs, responses })
}

/// Reads a run's JSON report of this version.
fn read_json(path: &Path) -> Result<RunJson, Error> {
    let shown = path.display();
    let text = fsutil::read_text(path, fsutil::CSV_CAP_BYTES, "JSON report")?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        Error::input(format!(
            "{shown}:{}:{}: not valid JSON: {e}",
            e.line(),
            e.column()
        ))
    })?;
    let has = |k: &str| value.get(k).is_some();
    if !value.is_object() || !has("configs") {
        let what = if has("total_cost") {
            "an answer of `deltatol optimize`; give the preset with --allocation instead"
        } else if has("cells") {
            "a map of `deltatol map`; give the preset (the report makes the map)"
        } else if has("analysis") {
            "an analysis of `deltatol analyze`, not a run's report"
        } else {
            "not a run's report (`deltatol run --json`)"
        };
        return Err(Error::input(format!("{shown}: {what}")));
    }
    let this = env!("CARGO_PKG_VERSION");
    match value.get("deltatol").and_then(|v| v.as_str()) {
        Some(v) if v == this => {}
        Some(v) => {
            return Err(Error::input(format!(
                "{shown}: a JSON report of deltatol {v}; this is deltatol {this}, which reads \
                 only its own: run it again with this version (`deltatol run PRESET --json F`) \
                 or report from the preset"
            )));
        }
        None => {
            return Err(Error::input(format!(
                "{shown}: a JSON report of an earlier deltatol (it names no `deltatol` version); \
                 this is deltatol {this}: run it again with this version or report from the preset"
            )));
        }
    }
    serde_json::from_value(value)
        .map_err(|e| Error::input(format!("{shown}: not a run's report of this version: {e}")))
}

/// The report of a run's snapshot: its JSON read back, its tables, the
/// map of its worst configuration and, when asked, the allocation.
fn of_snapshot(
    snapshot: &Snapshot,
    source: &str,
    missing: Option<&[u32]>,
    study: &Study,
    engine: &Engine,
    req: &Request,
    cancel: &AtomicBool,
) -> Result<(Report, Options), Error> {
    let mut json = RunReport::new(snapshot, source);
    json.missing_shards = missing.map(<[u32]>::to_vec);
    let value =
        serde_json::to_value(&json).map_err(|e| Error::internal(format!("the report: {e}")))?;
    let run: RunJson = serde_json::from_value(value)
        .map_err(|e| Error::internal(format!("the report read back: {e}")))?;
    let options = options_of(&run, req)?;
    let tables = Tables {
        table: Arc::clone(&snapshot.table),
        uncalibrated: uncalibrated_table(study, &snapshot.table),
    };
    let map = if missing.is_some() {
        Err(
            "The merge is partial (shards are missing), so no map was made: which \
             configuration is the worst is not known yet."
                .into(),
        )
    } else if snapshot.state == RunState::Done {
        map_of(&run, &options, study, engine, cancel)?
    } else {
        Err("The run was stopped before its end, so no map was made.".into())
    };
    let allocation = if req.allocation {
        Some(allocation_of(study, source, engine, cancel)?)
    } else {
        None
    };
    let report = Report {
        version: run.deltatol.clone().unwrap_or_default(),
        preset_sha256: run.preset_sha256.clone().unwrap_or_default(),
        run,
        tables: Some(tables),
        map,
        allocation,
    };
    Ok((report, options))
}

/// The map of the worst configuration, by the map's subject.
fn map_of(
    run: &RunJson,
    options: &Options,
    study: &Study,
    engine: &Engine,
    cancel: &AtomicBool,
) -> Result<Result<MapFigure, String>, Error> {
    let (response, statistic) = map_subject(run, options);
    let (Some(r), Some(s)) = (
        Response::parse(&response),
        Statistic::ALL.into_iter().find(|s| s.name() == statistic),
    ) else {
        return Ok(Err(format!("No map of {response} {statistic}.")));
    };
    let config = run.worst_config(&response, &statistic);
    let map = engine
        .map(study, config, MapSpec::default(), cancel, &mut |_| {})
        .map_err(|e| Error::internal(e.to_string()))?;
    if map.state != RunState::Done {
        return Ok(Err("The map was stopped before its end.".into()));
    }
    let sums = map.summaries();
    let chosen = if run.configs.len() == 1 {
        "the only configuration".to_string()
    } else {
        format!("the worst by {response} {statistic}")
    };
    let g = &study.geometry;
    Ok(Ok(MapFigure {
        label: run
            .configs
            .get(config)
            .map_or(String::new(), |c| c.label.clone()),
        chosen,
        response: r,
        statistic: s,
        towers: g
            .rail_angle_deg
            .iter()
            .zip(&g.rail_radius_mm)
            .map(|(a, r)| (*a, *r))
            .collect(),
        map,
        sums,
    }))
}

/// `optimize`'s answer for `study`, read back from its JSON.
fn allocation_of(
    study: &Study,
    source: &str,
    engine: &Engine,
    cancel: &AtomicBool,
) -> Result<Result<AllocationJson, String>, Error> {
    use crate::optimize::{OptimizeError, allocate};
    match allocate(study, engine, cancel, &mut |_| {}) {
        Ok(a) => {
            let value = serde_json::to_value(AllocationReport::new(&a, source))
                .map_err(|e| Error::internal(format!("the allocation: {e}")))?;
            serde_json::from_value(value)
                .map(Ok)
                .map_err(|e| Error::internal(format!("the allocation read back: {e}")))
        }
        Err(OptimizeError::Invalid(m)) => Err(Error::input(format!("--allocation: {source}: {m}"))),
        Err(OptimizeError::Cancelled) => Ok(Err("The allocation was stopped by a signal.".into())),
        Err(OptimizeError::Engine(e)) => Err(Error::internal(e.to_string())),
    }
}
