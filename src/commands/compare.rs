//! `deltatol compare A B`: is B better than A, and by how much?
//!
//! Each side is one configuration, run as a study without factors (its
//! [`Study::configuration_study`], which reproduces that configuration's
//! statistics in the factorial run exactly). With the same seed, working
//! volume and sizes, both sides draw the same targets and the same unit
//! draws, so their difference is paired (see [`crate::compare`]). The cost
//! is two one-configuration runs; with `--map` two maps, each side's
//! statistics pooled from its map's cells (the same trials, see
//! [`WorkspaceMap::pooled_table`]) instead of a run of their own.

use std::sync::Arc;
use std::time::Duration;

use crate::cli::CompareArgs;
use crate::commands::map::{find_config, spec_error};
use crate::commands::{check_threads, input_file, load_study, progress_bar, resolve_outputs};
use crate::compare::{self, Side, pairing::unpaired};
use crate::error::{Error, exit};
use crate::mc::calibrated::view::uncalibrated_table;
use crate::mc::map::{MapSpec, WorkspaceMap};
use crate::mc::{Engine, RunState, Snapshot, StatsTable};
use crate::optimize::cost::FactorCost;
use crate::report::compare::{
    CellDelta, CompareReport, DeltaReport, MapDeltaReport, PairingReport, SideCheck, SideReport,
    ViewReport,
};
use crate::report::html::compare::ComparePage;
use crate::report::html::distributions::Series;
use crate::study::{Basis, Check, Response, Statistic, Study};
use crate::{fsutil, report, signals};

/// One side as given: the preset and its configuration.
struct Given {
    source: String,
    study: Study,
    config: usize,
    label: String,
}

pub fn run(args: &CompareArgs) -> Result<u8, Error> {
    let threads = args.engine.threads();
    check_threads(threads)?;
    let (la, lb) = match args.config.as_slice() {
        [] => (None, None),
        [a, b] => (Some(a.as_str()), Some(b.as_str())),
        [one] => {
            return Err(Error::input(format!(
                "--config {one}: give --config twice, A's configuration then B's (or neither)"
            )));
        }
        more => {
            return Err(Error::input(format!(
                "--config: given {} times; give it twice, A's configuration then B's",
                more.len()
            )));
        }
    };
    let a = given(&args.a, la, args.engine.seed, "A")?;
    let b = given(&args.b, lb, args.engine.seed, "B")?;
    if args.a == args.b && a.config == b.config && args.config.is_empty() {
        return Err(Error::input(format!(
            "{}: the same preset twice compares a design with itself; give --config twice \
             (A's label, then B's) to compare two of its configurations",
            args.a
        )));
    }
    let mut sa = a.study.configuration_study(a.config);
    let mut sb = b.study.configuration_study(b.config);
    // both sides run to their cap: an adaptive stop could stop them apart
    let stopped = sa.monte_carlo.until.take().is_some() | sb.monte_carlo.until.take().is_some();
    let why_not = unpaired(&sa, &sb);
    if let (Some(why), false) = (&why_not, args.unpaired) {
        return Err(Error::input(format!(
            "{} and {} cannot be paired: {why}. The pairing needs the same targets and draws \
             (the same seed, working volume, positions, samples and replicates, common random \
             numbers on, and both calibrated or neither); compare them as independent runs \
             with --unpaired",
            args.a, args.b
        )));
    }
    let responses = responses(args, &sa, &sb)?;
    let spec = if args.map {
        let spec = MapSpec {
            rings: args.rings,
            sectors: args.sectors,
            layers: args.layers,
        };
        spec.validate().map_err(|e| spec_error(&e))?;
        Some(spec)
    } else {
        None
    };
    let statistics: Vec<Statistic> = if args.statistic.is_empty() {
        Statistic::ALL.to_vec()
    } else {
        args.statistic.clone()
    };
    let json_file = args.output.json_file();
    let outputs = resolve_outputs(
        input_file(&args.a),
        &[
            ("--json", json_file),
            ("--csv", args.csv.as_deref()),
            ("--html", args.html.as_deref()),
        ],
    )?;
    if let Some(input) = input_file(&args.b) {
        let named: Vec<(&str, &fsutil::Output)> = outputs.iter().map(|(f, o)| (*f, o)).collect();
        fsutil::refuse_clashes(Some(input), &named)?;
    }
    let signals = signals::Stop::install()?;
    let engine = Engine::new(threads).map_err(|e| Error::internal(e.to_string()))?;
    let quiet = args.output.quiet;
    // with `--map` each side's map run is its run: its cells pooled are its
    // statistics (the same trials), so nothing runs twice
    let run_side = |study: &Study, name: &str| -> Result<Ran, Error> {
        let bar = progress_bar(
            study.total_trials(),
            format!("{name}: {}", study.name),
            quiet,
        );
        let ran = match spec {
            Some(spec) => Ran::of_map(
                engine
                    .map(study, 0, spec, signals.flag(), &mut |m| {
                        if let Some(bar) = &bar {
                            bar.set_position(m.trials_done);
                        }
                    })
                    .map_err(|e| Error::internal(e.to_string()))?,
            ),
            None => Ran::of_run(
                study,
                engine
                    .run(study, signals.flag(), &mut |s| {
                        if let Some(bar) = &bar {
                            bar.set_position(s.trials_done);
                        }
                    })
                    .map_err(|e| Error::internal(e.to_string()))?,
            ),
        };
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        Ok(ran)
    };
    let ra = run_side(&sa, "A")?;
    let rb = if signals.exit_code().is_none() {
        run_side(&sb, "B")?
    } else {
        eprintln!("deltatol: stopped by a signal during side A; nothing written");
        return Ok(signals.exit_code().unwrap_or(exit::INTERNAL));
    };
    if let Some(code) = signals.exit_code() {
        eprintln!("deltatol: stopped by a signal during side B; nothing written");
        return Ok(code);
    }
    let paired = why_not.is_none() && !args.unpaired;
    let views = views(&ra, &rb, &responses, &statistics, paired);
    let grid = ra.map.as_ref().map(|m| m.grid);
    let map = match (spec, &ra.map, &rb.map) {
        (Some(spec), Some(ma), Some(mb)) => {
            let response = args.response.first().copied().unwrap_or(Response::Et);
            let statistic = args
                .statistic
                .first()
                .copied()
                .unwrap_or(a.study.analysis.statistic);
            Some(map_deltas(
                ma.shown(false),
                mb.shown(false),
                spec,
                (response, statistic),
                paired,
            ))
        }
        _ => None,
    };
    let checks: Vec<Check> = {
        let mut all = a.study.checks.clone();
        all.extend(
            b.study
                .checks
                .iter()
                .filter(|c| !a.study.checks.contains(c))
                .cloned(),
        );
        all
    };
    let report = CompareReport {
        a: side_report(&a, &ra, &checks),
        b: side_report(&b, &rb, &checks),
        seed: sa.monte_carlo.seed,
        positions: sa.monte_carlo.positions,
        samples: sa.monte_carlo.samples,
        pairing: PairingReport::new(&compare::pairing(&sa, &sb), why_not.as_ref(), args.unpaired),
        views,
        beyond_2u: Vec::new(),
        map,
        seconds: (ra.elapsed + rb.elapsed).as_secs_f64(),
        threads: ra.threads,
    }
    .with_verdict();
    let json_text = args
        .output
        .json
        .as_ref()
        .map(|_| report::json::to_string(&report));
    let csv_text = args.csv.as_ref().map(|_| report::compare::csv(&report));
    let html_text = args.html.as_ref().map(|_| {
        let page = ComparePage {
            report: &report,
            histograms: histograms(&responses, (&ra.table, &a.label), (&rb.table, &b.label)),
            grid,
        };
        report::html::compare::render(&page).html
    });
    let mut files: Vec<(&fsutil::Output, &[u8])> = Vec::new();
    for (flag, out) in &outputs {
        let text = match *flag {
            "--json" => &json_text,
            "--csv" => &csv_text,
            _ => &html_text,
        };
        if let Some(text) = text {
            files.push((out, text.as_bytes()));
        }
    }
    fsutil::write_outputs(&files)?;
    if let (Some("-"), Some(text)) = (args.output.json.as_deref(), &json_text) {
        fsutil::write_stdout(text)?;
    }
    if !args.output.quiet && args.output.json.as_deref() != Some("-") {
        let mut text = report::compare::text(&report);
        if stopped {
            text.push_str(
                "(`monte_carlo.until` is not used by compare: both sides ran to `positions`)\n",
            );
        }
        fsutil::write_stdout(&text)?;
    }
    Ok(exit::OK)
}

/// Each response's histograms of side A and side B (their only
/// configuration), with their p95 ± u.
fn histograms(
    responses: &[Response],
    (ra, la): (&StatsTable, &str),
    (rb, lb): (&StatsTable, &str),
) -> Vec<(String, String, [Series; 2])> {
    let series = |table: &StatsTable, side: &str, label: &str, response: Response| {
        let ri = table.response_index(response)?;
        let sum = table.summary(0, ri);
        Some(Series {
            name: format!("{side} {label}"),
            config: label.to_string(),
            histogram: table.histogram(0, ri),
            p95: sum.get(Statistic::P95),
            p95_u: sum.u_of(Statistic::P95),
        })
    };
    responses
        .iter()
        .filter_map(|&r| {
            Some((
                r.name().to_string(),
                r.unit().to_string(),
                [series(ra, "A", la, r)?, series(rb, "B", lb, r)?],
            ))
        })
        .collect()
}

/// A side's preset, with `--seed`, and its configuration.
fn given(source: &str, label: Option<&str>, seed: Option<u64>, side: &str) -> Result<Given, Error> {
    let study = load_study(source, seed)?;
    let labels = study.labels();
    let config = match label {
        Some(l) => {
            find_config(&labels, l).map_err(|e| Error::input(format!("{side} ({source}): {e}")))?
        }
        // the loosest (all-high) configuration, or the only one
        None => labels.len().saturating_sub(1),
    };
    Ok(Given {
        source: source.to_string(),
        label: labels.get(config).cloned().unwrap_or_default(),
        study,
        config,
    })
}

/// The responses compared: those asked for (each must be on both sides),
/// else every response both sides simulate.
fn responses(args: &CompareArgs, a: &Study, b: &Study) -> Result<Vec<Response>, Error> {
    let (ra, rb) = (a.responses(), b.responses());
    if args.response.is_empty() {
        return Ok(ra.into_iter().filter(|r| rb.contains(r)).collect());
    }
    for r in &args.response {
        for (side, list, source) in [("A", &ra, &args.a), ("B", &rb, &args.b)] {
            if !list.contains(r) {
                let names: Vec<&str> = list.iter().map(|r| r.name()).collect();
                return Err(Error::input(format!(
                    "--response {r}: not simulated by {side} ({source}; its responses: {})",
                    names.join(", ")
                )));
            }
        }
    }
    Ok(args.response.clone())
}

/// What a side's statistics are read from: its run's table, or with
/// `--map` its map's cells pooled ([`WorkspaceMap::pooled_table`]).
struct Ran {
    /// The side's one configuration (as run: calibrated, for a calibrated
    /// study).
    table: StatsTable,
    /// A calibrated study: the same robots uncalibrated.
    uncalibrated: Option<StatsTable>,
    /// With `--map`: the side's map.
    map: Option<WorkspaceMap>,
    state: RunState,
    trials_done: u64,
    elapsed: Duration,
    threads: usize,
}

impl Ran {
    fn of_run(study: &Study, s: Snapshot) -> Ran {
        Ran {
            uncalibrated: uncalibrated_table(study, &s.table),
            table: Arc::unwrap_or_clone(s.table),
            map: None,
            state: s.state,
            trials_done: s.trials_done,
            elapsed: s.elapsed,
            threads: s.threads,
        }
    }

    fn of_map(m: WorkspaceMap) -> Ran {
        Ran {
            table: m.pooled_table(),
            uncalibrated: m.uncalibrated.as_ref().map(|u| u.pooled_table()),
            state: m.state,
            trials_done: m.trials_done,
            elapsed: m.elapsed,
            threads: m.threads,
            map: Some(m),
        }
    }
}

/// The views compared: the robots as run, and for two calibrated sides the
/// same robots uncalibrated too.
fn views(
    ra: &Ran,
    rb: &Ran,
    responses: &[Response],
    statistics: &[Statistic],
    paired: bool,
) -> Vec<ViewReport> {
    let view = |robots: &'static str, ta: &StatsTable, tb: &StatsTable| ViewReport {
        robots,
        deltas: compare::deltas(
            Side {
                table: ta,
                config: 0,
            },
            Side {
                table: tb,
                config: 0,
            },
            responses,
            statistics,
            paired,
        )
        .iter()
        .map(DeltaReport::from)
        .collect(),
    };
    match (&ra.uncalibrated, &rb.uncalibrated) {
        (Some(ua), Some(ub)) => vec![
            view("calibrated", &ra.table, &rb.table),
            view("uncalibrated", ua, ub),
        ],
        (None, None) => vec![view("as built", &ra.table, &rb.table)],
        _ => vec![view("as run", &ra.table, &rb.table)],
    }
}

/// A side's report: its cost, and every check scored on its configuration
/// (no data fails).
fn side_report(g: &Given, s: &Ran, checks: &[Check]) -> SideReport {
    let table = &s.table;
    let checks = checks
        .iter()
        .map(|c| {
            let summary = table
                .response_index(c.response)
                .map(|r| table.summary(0, r));
            let value = summary.map_or(f64::NAN, |s| s.get(c.statistic));
            let u = summary.map_or(f64::NAN, |s| s.u_of(c.statistic));
            SideCheck {
                response: c.response.name(),
                statistic: c.statistic.name(),
                unit: c.response.unit(),
                limit: c.limit,
                value,
                u,
                pass: c.verdict(Some(value), u, Basis::Value).passes(),
            }
        })
        .collect();
    SideReport {
        preset: g.study.name.clone(),
        source: g.source.clone(),
        config: g.label.clone(),
        cost: cost(&g.study, g.config),
        checks,
        state: s.state.name(),
        samples: s.trials_done,
        infeasible: table.infeasible_total(),
    }
}

/// The configuration's cost, when every factor has a cost model.
fn cost(study: &Study, config: usize) -> Option<f64> {
    if study.factors.is_empty() || !study.factors.iter().all(crate::study::cost::has_cost) {
        return None;
    }
    let mut total = 0.0;
    for (j, f) in study.factors.iter().enumerate() {
        let c = FactorCost::of(f, &study.geometry).ok()?;
        total += c.cost_at(study.factor_half_width(j, config))?;
    }
    total.is_finite().then_some(total)
}

/// B − A of one response and statistic per cell of the two maps (the same
/// grid: the same working volume and cut).
fn map_deltas(
    a: &WorkspaceMap,
    b: &WorkspaceMap,
    spec: MapSpec,
    (response, statistic): (Response, Statistic),
    paired: bool,
) -> MapDeltaReport {
    let cells: Vec<CellDelta> = (0..a.grid.cells())
        .filter_map(|cell| {
            let d = compare::cells_delta(a, b, [cell], (response, statistic), paired)?;
            let at = a.grid.cell(cell);
            Some(CellDelta {
                ring: at.ring,
                sector: at.sector,
                layer: at.layer,
                positions: a.positions(cell),
                a: d.a.value,
                u_a: d.a.u,
                b: d.b.value,
                u_b: d.b.u,
                delta: d.delta.value,
                u_delta: d.delta.u,
                significant: d.significant(),
            })
        })
        .collect();
    MapDeltaReport {
        response: response.name(),
        unit: response.unit(),
        statistic: statistic.name(),
        rings: spec.rings,
        sectors: spec.sectors,
        layers: spec.layers,
        beyond_2u: cells.iter().filter(|c| c.significant).count(),
        thin: cells.iter().filter(|c| !c.u_delta.is_finite()).count(),
        cells,
        statistics_from: report::compare::MAP_STATISTICS,
    }
}
