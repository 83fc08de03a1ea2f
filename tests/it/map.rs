//! The workspace error map: its cells pool back to the run's statistics of
//! the configuration, the map does not depend on the thread count, a
//! robot with one uncertain link is not symmetric under the towers' 120°
//! rotation (and the map names the worst sector) while the symmetric one is
//! within Monte Carlo noise, and `deltatol map` end to end: text, JSON, CSV,
//! refusals. The map of a calibrated study is in `map_calibrated.rs`.

use crate::support;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use assert_cmd::Command;
use deltatol::mc::map::{MapSpec, WorkspaceMap};
use deltatol::mc::{Engine, Snapshot};
use deltatol::study::{Distribution, Factor, Param, Response, Statistic, Study, Tolerance};
use serde_json::Value;
use support::map::{close, pools_back};

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

fn factor(name: &str, param: Param, low: f64, high: f64) -> Factor {
    Factor {
        name: name.into(),
        param,
        low,
        high,
        distribution: Distribution::Uniform,
        ..Default::default()
    }
}

fn tolerance(param: Param, half_width: f64) -> Tolerance {
    Tolerance {
        param,
        half_width,
        distribution: Distribution::Uniform,
    }
}

/// A 2^3 study with per-chain and common-mode errors and the wrist.
fn design(crn: bool, replicates: u32) -> Study {
    let mut s = Study {
        name: "map".into(),
        factors: vec![
            factor("l1", Param::LinkLength(Some(0)), 0.01, 0.1),
            factor("s", Param::RailRadius(None), 0.02, 0.2),
            factor("t", Param::WristEncoder(None), 0.001, 0.003),
        ],
        tolerances: vec![tolerance(Param::RailAngle(1), 0.01)],
        ..Study::default()
    };
    s.encoders.slider_mm = 0.005;
    s.monte_carlo.positions = 300;
    s.monte_carlo.samples = 300; // a partial last chunk
    s.monte_carlo.replicates = replicates;
    s.monte_carlo.common_random_numbers = crn;
    s
}

fn run(study: &Study, threads: usize) -> Snapshot {
    Engine::new(Some(threads))
        .unwrap()
        .run(study, &AtomicBool::new(false), &mut |_| {})
        .unwrap()
}

fn map(study: &Study, config: usize, spec: MapSpec, threads: usize) -> WorkspaceMap {
    let mut rounds = 0;
    let m = Engine::new(Some(threads))
        .unwrap()
        .map(study, config, spec, &AtomicBool::new(false), &mut |_| {
            rounds += 1
        })
        .unwrap();
    assert_eq!(rounds, m.rounds, "one snapshot per round");
    m
}

#[test]
fn the_cells_pool_back_to_the_configurations_statistics() {
    for (crn, replicates) in [(true, 1), (false, 1), (true, 2)] {
        let study = design(crn, replicates);
        let snapshot = run(&study, 2);
        let table = &snapshot.table;
        for config in [0, 5, 7] {
            let m = map(&study, config, MapSpec::default(), 2);
            let cells = m.grid.cells();
            let what = format!("crn {crn}, {replicates} rep, config {config}");
            pools_back(&m, table, config, 1e-9, &what);
            let samples = m.moments_of(0..cells, 0).n;
            assert_eq!(
                samples + table.infeasible_config(config),
                u64::from(study.monte_carlo.positions)
                    * u64::from(study.monte_carlo.samples)
                    * u64::from(replicates)
            );
            assert_eq!(m.trials_done, m.trials_total);
            // every position is in one cell
            let positions: u64 = (0..cells).map(|c| m.positions(c)).sum();
            assert_eq!(
                positions,
                u64::from(study.monte_carlo.positions) * u64::from(replicates)
            );
        }
    }
}

#[test]
fn the_map_does_not_depend_on_the_thread_count() {
    let study = design(true, 1);
    let spec = MapSpec {
        rings: 3,
        sectors: 7,
        layers: 2,
    };
    let one = map(&study, 3, spec, 1);
    let mut two = map(&study, 3, spec, 2);
    assert_eq!((one.threads, two.threads), (1, 2));
    two.threads = 1;
    two.elapsed = one.elapsed;
    assert!(one == two, "the same bits for 1 and 2 threads");
}

#[test]
fn a_cancelled_map_stops_and_says_so() {
    let study = design(true, 1);
    let cancel = AtomicBool::new(true);
    let m = Engine::new(Some(2))
        .unwrap()
        .map(&study, 0, MapSpec::default(), &cancel, &mut |_| {})
        .unwrap();
    assert_eq!(m.state, deltatol::mc::RunState::Cancelled);
    assert_eq!(m.trials_done, 0);
    // refusals
    let engine = Engine::new(Some(1)).unwrap();
    let go = AtomicBool::new(false);
    let e = engine
        .map(&study, 8, MapSpec::default(), &go, &mut |_| {})
        .unwrap_err();
    assert!(
        e.to_string().contains("configuration 8 does not exist"),
        "{e}"
    );
    let zero = MapSpec {
        layers: 0,
        ..MapSpec::default()
    };
    let e = engine.map(&study, 0, zero, &go, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("layers = 0"), "{e}");
}

/// One configuration, 12000 positions of one trial each: every trial is
/// independent of the others, and a sector holds about 1000.
fn sectors_study(tolerances: Vec<Tolerance>, slider_mm: f64) -> Study {
    let mut s = Study {
        name: "sectors".into(),
        tolerances,
        ..Study::default()
    };
    s.encoders.slider_mm = slider_mm;
    s.monte_carlo.positions = 12_000;
    s.monte_carlo.samples = 1;
    s
}

/// Per sector, `response`'s mean and std with their standard errors: the
/// trials are independent, so std/√n for the mean, and std/√n bounds the
/// standard error of the std for a kurtosis up to 5 (√((κ − 1)/4n)·std;
/// the uniform's is 1.8, the normal's 3).
fn sector_stats(m: &WorkspaceMap, response: Response) -> Vec<[(f64, f64); 2]> {
    let r = m.response_index(response).unwrap();
    (0..m.grid.spec.sectors)
        .map(|k| {
            let s = m.summary_of(m.sector(k), r);
            assert!(s.n > 800, "sector {k}: {} trials", s.n);
            let se = s.std / (s.n as f64).sqrt();
            [(s.mean, se), (s.std, se)]
        })
        .collect()
}

/// The largest |difference| between sector k and sector k + sectors/3
/// (120° further) of statistic `which` (0 mean, 1 std), in standard errors.
fn rotation_asymmetry(stats: &[[(f64, f64); 2]], which: usize) -> f64 {
    let n = stats.len();
    (0..n)
        .map(|k| {
            let (a, sa) = stats[k][which];
            let (b, sb) = stats[(k + n / 3) % n][which];
            (a - b).abs() / sa.hypot(sb)
        })
        .fold(0.0, f64::max)
}

#[test]
fn one_uncertain_link_breaks_the_120_degree_symmetry_and_the_worst_sector_is_named() {
    // only link 1 is uncertain: near tower 1 (at 0°) the link is steep and
    // its error goes into z; opposite, it is flat and ez is small
    let study = sectors_study(vec![tolerance(Param::LinkLength(Some(0)), 0.1)], 0.0);
    let m = map(&study, 0, MapSpec::default(), 2);
    let ez = sector_stats(&m, Response::Ez);
    let asymmetry = rotation_asymmetry(&ez, 1);
    assert!(asymmetry > 20.0, "{asymmetry} standard errors: {ez:?}");
    // the worst sector is at tower 1 (0–30° or 330–360°), and stands out
    // from its two rotations
    let worst = (0..12)
        .max_by(|a, b| ez[*a][1].0.total_cmp(&ez[*b][1].0))
        .unwrap();
    assert!(worst == 0 || worst == 11, "sector {worst}: {ez:?}");
    for k in [worst + 4, worst + 8] {
        let (a, sa) = ez[worst][1];
        let (b, sb) = ez[k % 12][1];
        assert!(
            (a - b) / sa.hypot(sb) > 10.0,
            "sector {worst} vs {}: {ez:?}",
            k % 12
        );
    }
    // and the map names it: with one ring and one layer a cell is a sector
    let spec = MapSpec {
        rings: 1,
        sectors: 12,
        layers: 1,
    };
    let by_sector = map(&study, 0, spec, 2);
    let sums = by_sector.summaries();
    let r = by_sector.response_index(Response::Ez).unwrap();
    let (cell, value) = sums.worst(r, Statistic::Std).expect("a worst cell");
    assert_eq!(by_sector.grid.cell(cell).sector as usize, worst);
    // (the same trials, merged in another order)
    assert!(close(value, ez[worst][1].0), "{value} vs {:?}", ez[worst]);
}

#[test]
fn the_symmetric_robot_is_symmetric_under_the_towers_rotation() {
    // common-mode link error and the slider encoder class: every chain alike
    let study = sectors_study(vec![tolerance(Param::LinkLength(None), 0.1)], 0.01);
    let m = map(&study, 0, MapSpec::default(), 2);
    for response in [Response::Et, Response::Ez] {
        let stats = sector_stats(&m, response);
        for which in [0, 1] {
            let asymmetry = rotation_asymmetry(&stats, which);
            assert!(
                asymmetry < 4.0,
                "{response} {which}: {asymmetry} standard errors: {stats:?}"
            );
        }
    }
    // not a vacuous test: the same study with link 1 alone uncertain is
    // told apart at this sample size
    let one = sectors_study(vec![tolerance(Param::LinkLength(Some(0)), 0.1)], 0.01);
    let stats = sector_stats(&map(&one, 0, MapSpec::default(), 2), Response::Ez);
    assert!(rotation_asymmetry(&stats, 1) > 4.0, "{stats:?}");
}

// ----- the command ----------------------------------------------------------

/// The embedded preset `name` shrunk to `positions` × `samples`, written to `dir`.
fn small_preset(dir: &Path, name: &str, positions: u32, samples: u32) -> std::path::PathBuf {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| t.to_string())
        .unwrap();
    let text = text
        .replace("positions = 100", &format!("positions = {positions}"))
        .replace("samples = 1000", &format!("samples = {samples}"));
    let path = dir.join(format!("{name}-small.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn stripped(json: &[u8]) -> Value {
    let mut v: Value = serde_json::from_slice(json).unwrap();
    for k in ["seconds", "samples_per_second", "threads"] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

#[test]
fn map_json_is_the_same_for_one_and_two_threads_and_matches_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let preset = small_preset(dir.path(), "thesis", 200, 64);
    let p = preset.to_str().unwrap();
    let json = |threads: &str| {
        let out = deltatol()
            .args(["map", p, "--json", "-", "--threads", threads])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stripped(&out.stdout)
    };
    let one = json("1");
    assert_eq!(one, json("2"));
    // the default configuration is the worst of the run for et std
    let run = deltatol()
        .args(["run", p, "--json", "-", "--threads", "2"])
        .output()
        .unwrap();
    let run: Value = serde_json::from_slice(&run.stdout).unwrap();
    let configs = run["configs"].as_array().unwrap();
    // the first of the largest (with common random numbers, `h` leaves et
    // unchanged: configurations tie)
    let v = |c: &Value| c["stats"]["et"]["std"].as_f64().unwrap();
    let worst = configs
        .iter()
        .fold(&configs[0], |w, c| if v(c) > v(w) { c } else { w });
    assert_eq!(one["config"]["label"], worst["label"]);
    assert_eq!(one["config"]["chosen"], "worst");
    assert_eq!(one["config"]["value"], worst["stats"]["et"]["std"]);
    // all cells together are the configuration's statistics
    for key in ["n", "max", "min", "p95"] {
        assert_eq!(
            one["overall"]["et"][key], worst["stats"]["et"][key],
            "{key}"
        );
    }
    let cells = one["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 192);
    let c = &cells[6]; // ring 0, sector 1 (of 12), layer 2 (of 4)
    assert_eq!(
        (c["ring"].clone(), c["sector"].clone(), c["layer"].clone()),
        (0.into(), 1.into(), 2.into())
    );
    assert_eq!(c["r"], serde_json::json!([0.0, 40.0]));
    assert_eq!(c["theta"], serde_json::json!([30.0, 60.0]));
    assert_eq!(c["z"], serde_json::json!([300.0, 350.0]));
    let positions: u64 = cells.iter().map(|c| c["positions"].as_u64().unwrap()).sum();
    assert_eq!(positions, 200);
    let n: u64 = cells
        .iter()
        .map(|c| c["stats"]["et"]["n"].as_u64().unwrap())
        .sum();
    assert_eq!(Some(n), worst["stats"]["et"]["n"].as_u64());
    assert!(one["worst"]["value"].as_f64().unwrap() > 0.0);
}

#[test]
fn map_text_draws_both_views_with_a_legend_the_towers_and_the_worst_cell() {
    let dir = tempfile::tempdir().unwrap();
    let preset = small_preset(dir.path(), "thesis", 400, 32);
    let p = preset.to_str().unwrap();
    let csv = dir.path().join("cells.csv");
    let out = deltatol()
        .env("LANG", "C.UTF-8")
        .env_remove("LC_ALL")
        .env_remove("LC_CTYPE")
        .args([
            "map",
            p,
            "--config",
            "abc",
            "--response",
            "roll",
            "--statistic",
            "p95",
        ])
        .args(["--csv", csv.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for want in [
        "Configuration abc: as given",
        "Top view (x right, y up)",
        "Side view (r right, z up)",
        "|roll p95|",
        "1 2 3: the towers",
        "arcsec; blank: no position",
        "Worst cell: ring ",
        "All cells: roll p95 ",
    ] {
        assert!(text.contains(want), "{want:?} in\n{text}");
    }
    assert!(text.contains('█') && text.contains('·'), "{text}");
    let lines: Vec<&str> = text.lines().collect();
    // the pooled statistic with its Monte Carlo uncertainty, and what ± is
    let all = lines.iter().find(|l| l.starts_with("All cells:")).unwrap();
    assert!(all.contains(" ± "), "{all}");
    assert!(
        text.contains("± u: the Monte Carlo standard uncertainty, by batch means of the positions"),
        "{text}"
    );
    assert!(
        lines.iter().any(|l| l.trim_end().ends_with(" 1")),
        "tower 1 at the right: {text}"
    );
    // the CSV: a header and one row per cell
    let csv = std::fs::read_to_string(csv).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 193);
    assert!(rows[0].starts_with("ring,sector,layer,r_lo_mm,r_hi_mm,theta_lo_deg,theta_hi_deg,z_lo_mm,z_hi_mm,positions,ex_mean_um"), "{}", rows[0]);
    // ASCII under a plain locale
    let out = deltatol()
        .env("LANG", "C")
        .env_remove("LC_ALL")
        .env_remove("LC_CTYPE")
        .args([
            "map",
            p,
            "--config",
            "abc",
            "--rings",
            "2",
            "--sectors",
            "6",
            "--layers",
            "1",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let views: String = text
        .lines()
        .filter(|l| l.starts_with("  ") || l.contains('|'))
        .collect();
    assert!(!views.contains('█') && views.contains('#'), "{text}");
    assert!(text.contains("2 rings (equal area) × 6 sectors"), "{text}");
}

#[test]
fn bad_arguments_are_refused_with_exit_2_and_the_flag_named() {
    let refused = |args: &[&str], want: &str| {
        let out = deltatol().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    };
    refused(
        &["map", "thesis", "--rings", "0"],
        "--rings 0: must be from 1 to 64",
    );
    refused(
        &["map", "thesis", "--sectors", "65"],
        "--sectors 65: must be from 1 to 64",
    );
    refused(
        &[
            "map",
            "thesis",
            "--rings",
            "64",
            "--sectors",
            "64",
            "--layers",
            "2",
        ],
        "8192 cells, at most 4096",
    );
    refused(
        &["map", "thesis", "--config", "xyz"],
        "--config xyz: no such configuration; the labels are (1), a, b, ab, c, ac, bc, abc, … (64 in all)",
    );
    refused(&["map", "thesis", "--response", "bogus"], "--response");
    refused(&["map", "thesis", "--response", "bogus"], "one of ex, ey");
    refused(
        &["map", "thesis", "--response", "wrist_roll"],
        "--response wrist_roll: not simulated by thesis",
    );
    refused(&["map", "thesis", "--statistic", "median"], "--statistic");
    refused(&["map", "no-such-preset"], "no-such-preset");
    // the outputs and threads as `run` checks them
    let dir = tempfile::tempdir().unwrap();
    let same = dir.path().join("x");
    let same = same.to_str().unwrap();
    refused(&["map", "wrist", "--json", same, "--csv", same], "--csv");
    refused(&["map", "wrist", "--threads", "65535"], "--threads 65535");
    assert!(!dir.path().join("x").exists());
}

/// `deltatol map PRESET ARGS --json -`.
fn map_json(args: &[&str]) -> Value {
    let out = deltatol()
        .args(["map", "-q", "--json", "-"])
        .args(args)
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
fn the_worst_cell_is_ranked_only_among_cells_with_a_u_and_thin_cells_are_counted() {
    // `thesis`: 100 positions over 192 cells, every cell with data thin
    let v = map_json(&["thesis", "--config", "a"]);
    let cells = v["cells"].as_array().unwrap();
    let (empty, thin) = cells.iter().fold((0, 0), |(e, t), c| {
        let s = &c["stats"]["et"];
        match (s["n"].as_u64().unwrap(), s["u"]["mean"].is_null()) {
            (0, _) => (e + 1, t),
            (_, true) => (e, t + 1),
            _ => (e, t),
        }
    });
    assert_eq!((empty, thin), (113, 79), "the issue's count of empty cells");
    let cov = &v["coverage"];
    assert_eq!(cov["cells"], 192);
    assert_eq!(cov["empty"], empty);
    assert_eq!(cov["thin"], thin);
    assert!(
        v["worst"].is_null(),
        "a single position is not the worst cell"
    );
    let text = String::from_utf8(
        deltatol()
            .args(["map", "thesis", "--config", "a"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert!(
        text.contains("Worst cell: none has a u: 100 positions over 192 cells"),
        "{text}"
    );
    assert!(
        text.contains("Cells: of 192 cells, 113 empty, 79 thin (no u)"),
        "{text}"
    );

    // a coarser cut: the worst of the cells with a u, which a thin cell may exceed
    let v = map_json(&[
        "thesis",
        "--config",
        "a",
        "--rings",
        "2",
        "--sectors",
        "3",
        "--layers",
        "2",
    ]);
    let std_of = |c: &Value| c["stats"]["et"]["std"].as_f64();
    let worst = &v["worst"];
    let value = worst["value"].as_f64().unwrap();
    let cells = v["cells"].as_array().unwrap();
    let at = |c: &Value| (c["ring"].clone(), c["sector"].clone(), c["layer"].clone());
    let w = cells.iter().find(|c| at(c) == at(worst)).unwrap();
    assert!(
        !w["stats"]["et"]["u"]["mean"].is_null(),
        "the worst cell has a u"
    );
    assert_eq!(std_of(w), Some(value));
    for c in cells
        .iter()
        .filter(|c| !c["stats"]["et"]["u"]["mean"].is_null())
    {
        assert!(std_of(c).unwrap() <= value, "{c}");
    }
    assert_eq!(v["coverage"]["cells"], 12);
}
