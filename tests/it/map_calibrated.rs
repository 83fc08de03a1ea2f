//! The workspace map of a calibrated study: every robot's targets binned
//! into their cells, calibrated and uncalibrated; the cells pool back to the
//! run's calibrated and uncalibrated statistics of the configuration, the
//! map does not depend on the thread count, and `deltatol map` shows the
//! robots calibrated, or uncalibrated with `--uncalibrated`.

use crate::support;

use std::sync::atomic::AtomicBool;

use assert_cmd::Command;
use deltatol::mc::Engine;
use deltatol::mc::calibrated::view::uncalibrated_table;
use deltatol::mc::map::{MIN_BATCHES, MapSpec, Robots, WorkspaceMap};
use deltatol::study::Study;
use serde_json::Value;
use support::map::{close, pools_back, unconverged_study};

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// The `calibrated` preset, small: 48 robots of 40 targets.
fn calibrated(crn: bool, replicates: u32) -> Study {
    let mut s = deltatol::preset::load("calibrated").unwrap();
    s.monte_carlo.samples = 48;
    s.monte_carlo.positions = 40;
    s.monte_carlo.replicates = replicates;
    s.monte_carlo.common_random_numbers = crn;
    s
}

fn map(study: &Study, config: usize, spec: MapSpec, threads: usize) -> WorkspaceMap {
    Engine::new(Some(threads))
        .unwrap()
        .map(study, config, spec, &AtomicBool::new(false), &mut |m| {
            assert_eq!(
                m.uncalibrated.is_some(),
                study.calibrated().is_some(),
                "every snapshot of a calibrated study has both sides"
            );
        })
        .unwrap()
}

#[test]
fn the_cells_pool_back_to_the_runs_calibrated_and_uncalibrated_statistics() {
    for (crn, replicates) in [(true, 1), (false, 1), (true, 2)] {
        let study = calibrated(crn, replicates);
        let snapshot = Engine::new(Some(2))
            .unwrap()
            .run(&study, &AtomicBool::new(false), &mut |_| {})
            .unwrap();
        let wide = &snapshot.table;
        let uncal = uncalibrated_table(&study, wide).unwrap();
        // the calibrated table's first rows are its responses calibrated
        let mut calibrated_rows = uncal.clone();
        let narrow = calibrated_rows.layout();
        let r = uncal.responses.len();
        for rep in 0..wide.replicates {
            for c in 0..wide.configs {
                for ri in 0..r {
                    let (from, to) = (wide.slot(rep, c, ri), narrow.slot(rep, c, ri));
                    calibrated_rows.moments[to] = wide.moments[from];
                    calibrated_rows.counts[narrow.counts(to)]
                        .copy_from_slice(&wide.counts[wide.layout().counts(from)]);
                }
                for ri in 0..r {
                    calibrated_rows.ranges[narrow.range(c, ri)] =
                        wide.ranges[wide.layout().range(c, ri)];
                }
            }
        }
        // and its batch sums (`[batch][config][row]`) the first rows too
        let b = &mut calibrated_rows.batches;
        for slot in 0..b.n.len() {
            for ri in 0..r {
                b.sum[slot * r + ri] = wide.batches.sum[slot * wide.batches.responses + ri];
                b.sq[slot * r + ri] = wide.batches.sq[slot * wide.batches.responses + ri];
            }
        }
        for config in [0, study.configurations() - 1] {
            let m = map(&study, config, MapSpec::default(), 2);
            let what = format!("crn {crn}, {replicates} rep, config {config}");
            assert_eq!(m.robots, Some(Robots::Calibrated));
            // u to 1e-6: the map adds values one at a time in fixed point
            // where the run adds chunks
            pools_back(
                &m,
                &calibrated_rows,
                config,
                1e-6,
                &format!("{what}, calibrated"),
            );
            let u = m.shown(true);
            assert_eq!(u.robots, Some(Robots::Uncalibrated));
            pools_back(u, &uncal, config, 1e-6, &format!("{what}, uncalibrated"));
            // the two sides are different errors of the same targets
            assert_ne!(m.moments, u.moments, "{what}");
            assert_eq!(m.shown(false), &m);
            // every target of every robot is a position of its own, in one cell
            let targets = u64::from(study.monte_carlo.samples)
                * u64::from(study.monte_carlo.positions)
                * u64::from(replicates);
            let positions: u64 = (0..m.grid.cells()).map(|c| m.positions(c)).sum();
            assert_eq!(positions, targets, "{what}");
            assert_eq!((m.trials_done, m.trials_total), (targets, targets));
            let sums = m.summaries();
            // (Debug: NaN, an unknown uncertainty, is not equal to itself)
            assert_eq!(
                format!("{:?}", sums.shown(true).overall),
                format!("{:?}", u.summaries().overall),
                "the summaries carry the uncalibrated side too"
            );
        }
    }
}

#[test]
fn a_calibrated_map_does_not_depend_on_the_thread_count() {
    let study = calibrated(true, 1);
    let spec = MapSpec {
        rings: 3,
        sectors: 6,
        layers: 2,
    };
    let strip = |mut m: WorkspaceMap| {
        m.threads = 0;
        m.elapsed = Default::default();
        if let Some(u) = m.uncalibrated.as_mut() {
            u.threads = 0;
            u.elapsed = Default::default();
        }
        m
    };
    let one = strip(map(&study, 1, spec, 1));
    let two = strip(map(&study, 1, spec, 2));
    assert!(one == two, "the same bits for 1 and 2 threads");
}

fn map_json(args: &[&str]) -> Value {
    let out = deltatol()
        .args(args)
        .args(["--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn deltatol_map_shows_the_robots_calibrated_or_uncalibrated_as_asked() {
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("small.toml");
    let out = deltatol().args(["presets", "calibrated"]).output().unwrap();
    let text = String::from_utf8(out.stdout)
        .unwrap()
        .replace("samples = 1000", "samples = 80");
    assert!(text.contains("samples = 80"), "{text}");
    std::fs::write(&preset, text).unwrap();
    let preset = preset.to_str().unwrap();
    let run = {
        let out = deltatol()
            .args(["run", preset, "--json", "-"])
            .output()
            .unwrap();
        serde_json::from_slice::<Value>(&out.stdout).unwrap()
    };
    let config = &run["configs"][2];
    let label = config["label"].as_str().unwrap();
    let cal = map_json(&["map", preset, "--config", label]);
    let uncal = map_json(&["map", preset, "--config", label, "--uncalibrated"]);
    assert_eq!(cal["robots"], "calibrated");
    assert_eq!(uncal["robots"], "uncalibrated");
    for (map, stats) in [(&cal, &config["stats"]), (&uncal, &config["uncalibrated"])] {
        for key in ["n", "p95", "min", "max"] {
            assert_eq!(map["overall"]["et"][key], stats["et"][key], "{key}");
        }
        let (a, b) = (
            map["overall"]["ed"]["std"].as_f64().unwrap(),
            stats["ed"]["std"].as_f64().unwrap(),
        );
        assert!(close(a, b), "{a} {b}");
    }
    assert_ne!(cal["overall"], uncal["overall"]);

    // the CSV says which robots its rows hold
    let csv = dir.path().join("cells.csv");
    let out = deltatol()
        .args([
            "map",
            preset,
            "--config",
            label,
            "--uncalibrated",
            "-q",
            "--csv",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success());
    let csv = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].ends_with(",infeasible,robots"), "{}", lines[0]);
    assert!(lines[1..].iter().all(|l| l.ends_with(",uncalibrated")));
    assert_eq!(lines.len(), 193);
    // the text says which, and how to see the other
    let out = deltatol()
        .args(["map", preset, "--config", label])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("the robots calibrated (--uncalibrated maps the same robots uncalibrated)"),
        "{text}"
    );
    assert!(text.contains("80 robots × 100 targets"), "{text}");
    assert!(text.contains("targets per cell"), "{text}");
    assert!(
        text.contains("by batch means of the robots in 16 batches (none where a cell's trials are in fewer than 4)"),
        "{text}"
    );
    // without --config: the worst configuration of the side asked for
    let worst = map_json(&["map", preset, "--uncalibrated", "--statistic", "p95"]);
    let uncal_p95 = |c: &Value| c["uncalibrated"]["et"]["p95"].as_f64().unwrap();
    let configs = run["configs"].as_array().unwrap();
    // the first in design order of equal ones (f does not move the platform)
    let want = configs
        .iter()
        .reduce(|w, c| if uncal_p95(c) > uncal_p95(w) { c } else { w })
        .unwrap();
    assert_eq!(worst["config"]["label"], want["label"]);
    assert_eq!(worst["config"]["value"].as_f64(), Some(uncal_p95(want)));
}

#[test]
fn uncalibrated_is_refused_for_a_study_without_calibration() {
    let out = deltatol()
        .args(["map", "thesis", "--uncalibrated"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains("--uncalibrated: thesis is not a calibrated study"),
        "{text}"
    );
}

#[test]
fn robots_whose_fit_does_not_converge_are_infeasible_in_their_targets_cells() {
    // some fits do not converge in 50 steps
    let s = unconverged_study(4000, 10);
    let snapshot = Engine::new(Some(2))
        .unwrap()
        .run(&s, &AtomicBool::new(false), &mut |_| {})
        .unwrap();
    let infeasible = snapshot.table.infeasible_config(0);
    assert!(infeasible > 0, "every fit converged");
    let m = map(&s, 0, MapSpec::default(), 2);
    for side in [&m, m.shown(true)] {
        assert_eq!(side.infeasible.iter().sum::<u64>(), infeasible);
        assert_eq!(
            side.moments_of(0..side.grid.cells(), 0).n + infeasible,
            4000 * 10,
            "every target is in a cell, used or counted infeasible"
        );
    }
    // they are spread over the cells, as their targets are
    assert!(m.infeasible.iter().filter(|n| **n > 0).count() > 10);
}

/// Every cell's batch sums are its own trials: per response, Σ_b n_b is the
/// cell's n and Σ_b Σx its n·mean; a cell whose trials are in fewer than
/// [`MIN_BATCHES`] batches has no uncertainty, the others have one.
fn cells_carry_their_batch_sums(map: &WorkspaceMap, what: &str) {
    let sums = map.summaries();
    let (mut known, mut unknown) = (0, 0);
    for c in 0..map.grid.cells() {
        for r in 0..map.responses.len() {
            let m = map.moments_of([c], r);
            let b = map.batch_sums_of([c], r);
            let n: f64 = b.iter().map(|x| x.0).sum();
            let sum: f64 = b.iter().map(|x| x.1).sum();
            assert_eq!(n, m.n as f64, "{what}: cell {c}, response {r}: n");
            if m.n > 0 {
                let want = m.mean * m.n as f64;
                let tol = 1e-9 * want.abs() + 1e-6 * m.n as f64;
                assert!(
                    (sum - want).abs() <= tol,
                    "{what}: cell {c}: Σx {sum} vs {want}"
                );
            }
            let batches = b.iter().filter(|x| x.0 > 0.0).count();
            let u = sums.cell(c, r).u.std;
            if batches < MIN_BATCHES {
                assert!(u.is_nan(), "{what}: cell {c}: {batches} batches, u {u}");
                unknown += 1;
            } else if m.n > 2 {
                assert!(u.is_finite() && u > 0.0, "{what}: cell {c}: u {u}");
                known += 1;
            }
        }
    }
    assert!(known > 0, "{what}: no cell with an uncertainty");
    let _ = unknown;
}

#[test]
fn every_cell_carries_its_own_batch_sums_over_several_rounds_on_both_sides() {
    // 400 robots × 100 targets: more than one round
    let mut study = calibrated(true, 1);
    study.monte_carlo.samples = 400;
    study.monte_carlo.positions = 100;
    let m = map(&study, 3, MapSpec::default(), 2);
    assert!(m.rounds > 1, "{} rounds", m.rounds);
    cells_carry_their_batch_sums(&m, "calibrated");
    cells_carry_their_batch_sums(m.shown(true), "uncalibrated");
    // the same in a study without calibration, where cells of few
    // positions have no uncertainty
    let mut plain = deltatol::preset::load("thesis").unwrap();
    plain.monte_carlo.positions = 600;
    plain.monte_carlo.samples = 50;
    let p = map(&plain, 5, MapSpec::default(), 2);
    assert!(p.rounds > 1 && p.robots.is_none());
    cells_carry_their_batch_sums(&p, "thesis");
    assert!(
        (0..p.grid.cells()).any(|c| p.positions(c) == 1 && p.summaries().cell(c, 0).u.std.is_nan()),
        "a cell of one position has no uncertainty"
    );
}
