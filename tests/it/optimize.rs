//! `deltatol optimize` end to end: the answer against an exhaustive grid
//! of `deltatol run`s, free factors, no allocation, thread counts, invalid
//! cost models and the written preset.

use std::path::{Path, PathBuf};
use std::process::Output;

use assert_cmd::Command;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// A small study (fast in a debug build): `factors` and `checks` are
/// TOML text appended to the common part.
fn preset(dir: &Path, name: &str, positions: u32, samples: u32, body: &str) -> PathBuf {
    let text = format!(
        r#"name = "{name}"
[geometry]
link_length = 215.0
rail_radius = 125.5
platform_radius = 19.9
wrist_offset = 50.0
[workspace]
radius = 80.0
z_min = 200.0
z_max = 400.0
wrist_tilt = 30.0
[monte_carlo]
positions = {positions}
samples = {samples}
seed = 7
{body}"#
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn run(args: &[&str]) -> Output {
    deltatol().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The JSON answer of `optimize` (exit 0 required).
fn optimize(path: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["optimize", path.to_str().unwrap(), "--json", "-"];
    args.extend_from_slice(extra);
    let out = run(&args);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A factor-less preset of `base` (a study file without factors) with
/// fixed tolerances `(parameter, half-width)`.
fn grid_point(base: &str, tolerances: &[(&str, f64)]) -> String {
    let mut text = base.to_string();
    text.push_str("\n[tolerances]\n");
    for (p, t) in tolerances {
        text.push_str(&format!("\"{p}\" = {t:?}\n"));
    }
    text
}

/// Runs every grid point with `deltatol run` (two at a time); for each,
/// whether it passes: exit 0, and (second) also value + 2u within the
/// limit, the optimizer's rule.
fn run_grid(dir: &Path, points: &[String]) -> Vec<(bool, bool)> {
    let results: Vec<(usize, (bool, bool))> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..2)
            .map(|w| {
                scope.spawn(move || {
                    let mut out = Vec::new();
                    for (i, text) in points.iter().enumerate().filter(|(i, _)| i % 2 == w) {
                        let path = dir.join(format!("grid-{i}.toml"));
                        std::fs::write(&path, text).unwrap();
                        let o = run(&[
                            "run",
                            path.to_str().unwrap(),
                            "--json",
                            "-",
                            "--quiet",
                            "--threads",
                            "1",
                        ]);
                        let code = o.status.code();
                        assert!(matches!(code, Some(0 | 1)), "{}", stderr(&o));
                        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
                        let margin_ok = v["checks"].as_array().unwrap().iter().all(|c| {
                            let u = c["u"].as_f64().unwrap_or(0.0);
                            c["value"].as_f64().unwrap() + 2.0 * u <= c["limit"].as_f64().unwrap()
                        });
                        out.push((i, (code == Some(0), code == Some(0) && margin_ok)));
                    }
                    out
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    let mut pass = vec![(false, false); points.len()];
    for (i, p) in results {
        pass[i] = p;
    }
    pass
}

/// `n` values from `lo` to `hi`, evenly in ln t.
fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let x = lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (n - 1) as f64;
            // three significant digits, like the optimizer's half-widths
            let d = 2 - x.exp().log10().floor() as i32;
            (x.exp() * 10f64.powi(d)).round() / 10f64.powi(d)
        })
        .collect()
}

/// The cheapest grid point that exits 0, and that also passes with 2u.
fn cheapest(pass: &[(bool, bool)], costs: &[f64]) -> (f64, f64) {
    let min = |which: fn(&(bool, bool)) -> bool| {
        pass.iter()
            .zip(costs)
            .filter(|(p, _)| which(p))
            .map(|(_, c)| *c)
            .fold(f64::INFINITY, f64::min)
    };
    (min(|p| p.0), min(|p| p.1))
}

const COMMON_CHECKS: &str = r#"
[[check]]
response = "et"
statistic = "p95"
max_um = 100.0

[[check]]
response = "ez"
statistic = "p95"
max_um = 45.0
"#;

/// The study part of the presets (everything above the factors).
fn base_text(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.split("[[factor]]").next().unwrap().to_string() + COMMON_CHECKS
}

#[test]
fn the_answer_is_within_2_percent_of_an_exhaustive_grid_of_runs_continuous() {
    let dir = tempfile::tempdir().unwrap();
    let factors = r#"
[[factor]]
name = "l1"
parameter = "link_length[1]"
low = 0.01
high = 0.1
min = 0.005
max = 0.2
cost = { a = 1.0, b = 0.05, k = 1.0 }

[[factor]]
name = "s"
parameter = "rail_radius"
low = 0.02
high = 0.2
cost = { a = 0.5, b = 0.2, k = 1.5 }
"#;
    let path = preset(
        dir.path(),
        "cont",
        32,
        256,
        &format!("{factors}{COMMON_CHECKS}"),
    );
    let written = dir.path().join("answer.toml");
    let answer = optimize(&path, &["--write", written.to_str().unwrap()]);
    assert_eq!(answer["result"], "found");
    let cost = answer["total_cost"].as_f64().unwrap();
    // the written preset passes a fresh run
    let o = run(&["run", written.to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    let base = base_text(&path);
    let (l1s, ss) = (log_grid(0.005, 0.2, 20), log_grid(0.02, 0.2, 20));
    let mut points = Vec::new();
    let mut costs = Vec::new();
    for &l1 in &l1s {
        for &s in &ss {
            points.push(grid_point(
                &base,
                &[("link_length[1]", l1), ("rail_radius", s)],
            ));
            costs.push(1.0 + 0.05 / l1 + 0.5 + 0.2 * s.powf(-1.5));
        }
    }
    let (exit0, grid) = cheapest(&run_grid(dir.path(), &points), &costs);
    eprintln!(
        "optimizer {cost}, grid (value + 2u within the limit) {grid}, grid (exit 0 alone) {exit0}"
    );
    assert!(grid.is_finite());
    assert!(
        (cost - grid).abs() <= 0.02 * grid,
        "optimizer {cost}, grid {grid}"
    );
}

#[test]
fn the_answer_is_within_2_percent_of_an_exhaustive_grid_of_runs_graded() {
    let dir = tempfile::tempdir().unwrap();
    let factors = r#"
[[factor]]
name = "l1"
parameter = "link_length[1]"
low = 0.01
high = 0.1
grades = "iso286"
grade_costs = [8.0, 6.0, 4.5, 3.4, 2.6, 2.0, 1.6, 1.3]

[[factor]]
name = "s"
parameter = "rail_radius"
low = 0.02
high = 0.2
grades = "iso286"
cost = { a = 0.5, b = 0.2, k = 1.0 }

[[factor]]
name = "Rp"
parameter = "platform_radius"
low = 0.015
high = 0.15
grades = "iso286"
grade_costs = [5.0, 4.0, 3.0, 2.5, 2.0, 1.5, 1.2, 1.0]
"#;
    let path = preset(
        dir.path(),
        "graded",
        32,
        256,
        &format!("{factors}{COMMON_CHECKS}"),
    );
    let written = dir.path().join("answer.toml");
    let answer = optimize(&path, &["--write", written.to_str().unwrap()]);
    let cost = answer["total_cost"].as_f64().unwrap();
    for f in answer["factors"].as_array().unwrap() {
        assert!(f["grade"].as_str().unwrap().starts_with("IT"), "{f}");
    }
    let o = run(&["run", written.to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // every grade combination in the ranges: ±IT/2 of 215, 125.5 and 19.9 mm
    let l1 = [
        (0.010, 8.0),
        (0.0145, 6.0),
        (0.023, 4.5),
        (0.036, 3.4),
        (0.0575, 2.6),
        (0.0925, 2.0),
    ];
    let s: Vec<(f64, f64)> = [0.02, 0.0315, 0.05, 0.08, 0.125, 0.2]
        .iter()
        .map(|&t| (t, 0.5 + 0.2 / t))
        .collect();
    let rp = [
        (0.0165, 2.5),
        (0.026, 2.0),
        (0.042, 1.5),
        (0.065, 1.2),
        (0.105, 1.0),
    ];
    let base = base_text(&path);
    let mut points = Vec::new();
    let mut costs = Vec::new();
    for a in &l1 {
        for b in &s {
            for c in &rp {
                points.push(grid_point(
                    &base,
                    &[
                        ("link_length[1]", a.0),
                        ("rail_radius", b.0),
                        ("platform_radius", c.0),
                    ],
                ));
                costs.push(a.1 + b.1 + c.1);
            }
        }
    }
    let (exit0, grid) = cheapest(&run_grid(dir.path(), &points), &costs);
    eprintln!(
        "optimizer {cost}, grid (value + 2u within the limit) {grid}, grid (exit 0 alone) {exit0}"
    );
    assert!(
        (cost - grid).abs() <= 0.02 * grid,
        "optimizer {cost}, grid {grid}"
    );
}

const FREE: &str = r#"
[[factor]]
name = "l1"
parameter = "link_length[1]"
low = 0.01
high = 0.1
cost = { a = 1.0, b = 0.05, k = 1.0 }

[[factor]]
name = "s"
parameter = "rail_radius"
low = 0.02
high = 0.2
cost = { a = 0.5, b = 0.2, k = 1.0 }

[[factor]]
name = "h"
parameter = "wrist_offset"
low = 0.01
high = 0.1
cost = { a = 1.0, b = 0.0, k = 1.0 }

[[check]]
response = "et"
statistic = "p95"
max_um = 60.0
"#;

#[test]
fn a_factor_whose_cost_does_not_depend_on_it_goes_to_its_loosest() {
    let dir = tempfile::tempdir().unwrap();
    let path = preset(dir.path(), "free", 16, 256, FREE);
    let answer = optimize(&path, &[]);
    let f = &answer["factors"];
    // h cannot move the tool point: nothing holds it back
    assert_eq!(f[2]["name"], "h");
    assert_eq!(f[2]["half_width"].as_f64(), Some(0.1));
    assert_eq!(f[2]["at"], "max");
    assert_eq!(f[2]["cost"].as_f64(), Some(1.0));
    // the priced ones share the check
    assert!(f[0]["at"].is_null() && f[1]["at"].is_null(), "{f}");
    assert_eq!(answer["checks"][0]["binding"], true);

    // a free factor that does enter the binding check is made as tight as
    // it can be instead: that costs nothing and lets the priced ones loosen
    let tight = FREE.replace(
        "cost = { a = 0.5, b = 0.2, k = 1.0 }",
        "cost = { a = 0.5, b = 0.0, k = 1.0 }",
    );
    let path = preset(dir.path(), "free2", 16, 256, &tight);
    let answer = optimize(&path, &[]);
    assert_eq!(answer["factors"][1]["at"], "min", "{}", answer["factors"]);
    assert_eq!(answer["factors"][2]["at"], "max");
}

#[test]
fn no_allocation_exits_1_and_names_the_check() {
    let dir = tempfile::tempdir().unwrap();
    let body = FREE.replace("max_um = 60.0", "max_um = 8.0")
        + "\n[[check]]\nresponse = \"ez\"\nstatistic = \"std\"\nmax_um = 1000.0\n";
    let path = preset(dir.path(), "impossible", 16, 128, &body);
    let written = dir.path().join("never.toml");
    let o = run(&[
        "optimize",
        path.to_str().unwrap(),
        "--write",
        written.to_str().unwrap(),
        "--json",
        dir.path().join("a.json").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("check et p95 fails even with every factor at its tightest"),
        "{e}"
    );
    assert!(
        !e.contains("ez std"),
        "only the failing check is named: {e}"
    );
    assert!(
        !written.exists(),
        "no preset is written without an allocation"
    );
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("a.json")).unwrap()).unwrap();
    assert_eq!(v["result"], "infeasible");
    assert_eq!(v["checks"][0]["pass"], false);
    assert_eq!(v["checks"][1]["pass"], true);
    for f in v["factors"].as_array().unwrap() {
        assert_eq!(f["at"], "min", "{f}");
    }
}

fn without_timing(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    for k in ["seconds", "threads"] {
        assert!(o.remove(k).is_some(), "missing {k}");
    }
    v
}

#[test]
fn the_answer_does_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let body = FREE.replace(
        "cost = { a = 1.0, b = 0.05, k = 1.0 }",
        "grades = \"iso286\"\ncost = { a = 1.0, b = 0.05, k = 1.0 }",
    );
    let path = preset(dir.path(), "threads", 16, 256, &body);
    let one = without_timing(optimize(&path, &["--threads", "1"]));
    let two = without_timing(optimize(&path, &["--threads", "2"]));
    assert_eq!(one, two);
    // the schema's keys
    for k in [
        "preset",
        "source",
        "seed",
        "result",
        "total_cost",
        "factors",
        "checks",
        "corner",
        "verification_runs",
        "runs",
        "factorial",
        "monte_carlo",
    ] {
        assert!(one.get(k).is_some(), "missing {k}");
    }
    assert!(one["verification_runs"].as_u64().unwrap() >= 1);
    assert_eq!(
        one["factors"][0]["grade"].as_str().map(|g| &g[..2]),
        Some("IT")
    );
}

#[test]
fn invalid_cost_models_are_refused_with_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &str)] = &[
        (
            "b = 0.05",
            "b = -0.05",
            "factor l1: `cost.b`: must be a finite number ≥ 0",
        ),
        (
            "a = 1.0, b = 0.05",
            "a = nan, b = 0.05",
            "factor l1: `cost.a`",
        ),
        (
            "k = 1.0 }\n\n[[factor]]\nname = \"s\"",
            "k = inf }\n\n[[factor]]\nname = \"s\"",
            "factor l1: `cost.k`",
        ),
        (
            "cost = { a = 1.0, b = 0.05, k = 1.0 }",
            "grades = \"iso286\"\ngrade_costs = [8.0, 6.0, 4.5, 3.4, 3.6, 2.0, 1.6, 1.3]",
            "factor l1: `grade_costs`: must not increase from IT5 to IT12",
        ),
        (
            "cost = { a = 1.0, b = 0.05, k = 1.0 }",
            "grades = \"iso286\"\ngrade_costs = [8.0, 6.0]",
            "factor l1: `grade_costs`: needs 8 costs",
        ),
        (
            "cost = { a = 1.0, b = 0.05, k = 1.0 }",
            "cost = { b = 0.05 }\nmin = 0.05\nmax = 0.02",
            "factor l1: `min`: the search range is empty",
        ),
        (
            "cost = { a = 1.0, b = 0.05, k = 1.0 }",
            "cost = { b = 0.05 }\nmin = 0.0",
            "factor l1: `min`: must be a finite number > 0",
        ),
    ];
    for (from, to, wanted) in cases {
        assert!(FREE.contains(from), "{from}");
        let path = preset(dir.path(), "bad", 4, 16, &FREE.replacen(from, to, 1));
        for command in ["optimize", "run"] {
            let o = run(&[command, path.to_str().unwrap(), "--quiet"]);
            assert_eq!(o.status.code(), Some(2), "{command} {to}: {}", stderr(&o));
            assert!(
                stderr(&o).contains(wanted),
                "{command} {to}: {}",
                stderr(&o)
            );
        }
    }
    // grades need a nominal length
    let enc = FREE.replace(
        "parameter = \"wrist_offset\"\nlow = 0.01\nhigh = 0.1\ncost = { a = 1.0, b = 0.0, k = 1.0 }",
        "parameter = \"slider_encoder\"\nlow = 0.005\nhigh = 0.015\ngrades = \"iso286\"\ncost = { b = 1.0 }",
    );
    let path = preset(dir.path(), "enc", 4, 16, &enc);
    let o = run(&["optimize", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("factor h: `grades`: iso286: `slider_encoder` is an encoder"),
        "{}",
        stderr(&o)
    );
    // a factor without a cost, and a study without checks
    let none = FREE.replace("cost = { a = 1.0, b = 0.0, k = 1.0 }\n", "");
    let path = preset(dir.path(), "none", 4, 16, &none);
    let o = run(&["optimize", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("factor h: has no cost"),
        "{}",
        stderr(&o)
    );
    let unchecked = FREE.split("[[check]]").next().unwrap().to_string();
    let path = preset(dir.path(), "unchecked", 4, 16, &unchecked);
    let o = run(&["optimize", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no [[check]]"), "{}", stderr(&o));
    // an output may not replace the input (of a study optimize could run:
    // its own rules are checked as the preset is read, before the outputs)
    let path = preset(dir.path(), "clash", 4, 16, FREE);
    let o = run(&[
        "optimize",
        path.to_str().unwrap(),
        "--write",
        path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    // the study (without checks) is refused before the outputs are resolved
    let e = stderr(&o);
    assert!(
        e.contains("is the input file") || e.contains("no [[check]]"),
        "{e}"
    );
}

#[test]
fn the_example_preset_is_valid_and_every_factor_has_a_cost() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/thesis-costs.toml");
    let study = deltatol::preset::load(path).unwrap();
    assert_eq!(study.factors.len(), 6);
    assert!(study.factors.iter().all(deltatol::study::cost::has_cost));
    assert_eq!(study.checks[0].limit, 120.0);
}
