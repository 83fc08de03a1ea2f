//! The binary end to end: exit codes, messages, outputs, determinism.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// The embedded preset `name` shrunk to `positions` × `samples`, written to `dir`.
fn small_preset(dir: &Path, name: &str, positions: u32, samples: u32) -> PathBuf {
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

fn json_of(args: &[&str]) -> Value {
    let out = deltatol().args(args).output().unwrap();
    assert!(
        out.status.success() || out.status.code() == Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Standard output of a run that must succeed (exit 0).
fn stdout_ok(args: &[&str]) -> String {
    let out = deltatol().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn without_timing(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    for k in ["seconds", "samples_per_second", "threads"] {
        assert!(o.remove(k).is_some(), "missing {k}");
    }
    v
}

#[test]
fn json_is_identical_for_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_preset(dir.path(), "full", 6, 300);
    let p = p.to_str().unwrap();
    let one = json_of(&["run", p, "--json", "-", "--threads", "1"]);
    let two = json_of(&["run", p, "--json", "-", "--threads", "2"]);
    assert_eq!(one["threads"], 1);
    assert_eq!(two["threads"], 2);
    assert_eq!(without_timing(one.clone()), without_timing(two));
    // the schema keys are all there
    for key in [
        "preset",
        "seed",
        "factors",
        "responses",
        "units",
        "configs",
        "analysis",
        "checks",
        "samples",
        "infeasible",
    ] {
        assert!(one.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(one["configs"].as_array().unwrap().len(), 128);
    assert_eq!(one["configs"][3]["label"], "ab");
    assert_eq!(
        one["configs"][3]["levels"],
        serde_json::json!([1, 1, -1, -1, -1, -1, -1])
    );
    assert_eq!(one["units"]["roll"], "arcsec");
    assert_eq!(one["samples"], 128 * 6 * 300);
    let et = &one["analysis"]["et"];
    assert_eq!(et["statistic"], "std");
    assert!(
        et["effects"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["term"] == "l1*l2")
    );
    assert!(
        et["anova"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["source"] == "Error")
    );
    assert!(et["lenth_me"].as_f64().unwrap() > 0.0);
    // a different seed gives different numbers
    let other = json_of(&["run", p, "--json", "-", "--seed", "2"]);
    assert_eq!(other["seed"], 2);
    assert_ne!(
        other["configs"][0]["stats"]["et"]["std"],
        one["configs"][0]["stats"]["et"]["std"]
    );
}

#[test]
fn every_embedded_preset_runs_and_passes_its_checks() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["thesis", "encoders", "wrist", "full"] {
        let p = small_preset(dir.path(), name, 10, 500);
        deltatol()
            .args(["run", p.to_str().unwrap()])
            .assert()
            .success()
            .stdout(predicate::str::contains("PASS"))
            .stdout(predicate::str::contains("Pareto"))
            .stdout(predicate::str::contains("ANOVA"));
    }
}

#[test]
fn text_report_has_summary_pareto_main_effects_and_anova() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_preset(dir.path(), "thesis", 10, 500);
    let out = deltatol()
        .args(["run", p.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("configurations 64 (2^6: l1, l2, l3, Rp, s, h)"),
        "{text}"
    );
    assert!(
        text.contains("samples 320000 (complete), infeasible 0"),
        "{text}"
    );
    // one replicate, 3-way and higher pooled: standardized effects against t(0.975, 42)
    assert!(
        text.contains("Pareto of |t| (standardized effect), reference t = 2.018"),
        "{text}"
    );
    assert!(text.contains("Main effects (um):"));
    assert!(text.contains("2-Way Interactions"));
    // the wrist offset cannot move the platform: its effect on ex is exactly 0
    let ex = &text[text.find("ex (um)").unwrap()..text.find("ey (um)").unwrap()];
    let h_line = ex
        .lines()
        .find(|l| l.trim_start().starts_with("h "))
        .unwrap();
    assert!(h_line.split_whitespace().nth(3) == Some("0"), "{h_line}");
}

#[test]
fn failed_check_exits_1_and_names_value_and_limit() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_preset(dir.path(), "encoders", 5, 200);
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("max_um = 50.0", "max_um = 1.0");
    std::fs::write(&p, text).unwrap();
    let json = dir.path().join("out.json");
    deltatol()
        .args([
            "run",
            p.to_str().unwrap(),
            "-q",
            "--json",
            json.to_str().unwrap(),
        ])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("check failed: et p95 ="))
        .stderr(predicate::str::contains("exceeds the limit 1.000 um"));
    // the report is still written, and says which check failed
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["checks"][0]["pass"], false);
    assert_eq!(v["checks"][0]["limit"], 1.0);
    assert_eq!(v["checks"][0]["config"], "abc");
}

fn bad_preset(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let p = small_preset(dir, "thesis", 2, 10);
    let text = edit(std::fs::read_to_string(&p).unwrap());
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_presets_exit_2_with_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    type Edit = Box<dyn Fn(String) -> String>;
    let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
        (
            "syntax",
            Box::new(|t: String| t.replace("radius = 80.0", "radius = 80.0.0")),
            vec!["TOML syntax error", ":17:"],
        ),
        (
            "unknown key",
            Box::new(|t: String| t.replace("z_min = 200.0", "z_mni = 200.0")),
            vec!["unknown field `z_mni`", ":18:1"],
        ),
        (
            "wrong type",
            Box::new(|t: String| t.replace("positions = 2", "positions = \"many\"")),
            vec!["monte_carlo.positions", ":23:"],
        ),
        (
            "unknown parameter",
            Box::new(|t: String| t.replace("\"link_length[1]\"", "\"link_lenght[1]\"")),
            vec!["unknown parameter `link_lenght[1]`"],
        ),
        (
            "z order",
            Box::new(|t: String| t.replace("z_max = 400.0", "z_max = 100.0")),
            vec!["`workspace.z_min`", "must be below workspace.z_max"],
        ),
        (
            "unreachable",
            Box::new(|t: String| t.replace("radius = 80.0", "radius = 150.0")),
            vec!["`workspace.radius`", "cannot reach"],
        ),
        (
            "zero positions",
            Box::new(|t: String| t.replace("positions = 2", "positions = 0")),
            vec!["`monte_carlo.positions`", "must be ≥ 1"],
        ),
        (
            "negative",
            Box::new(|t: String| t.replacen("low = 0.01", "low = -0.01", 1)),
            vec!["factor l1: `low`", "≥ 0"],
        ),
        (
            "duplicate",
            Box::new(|t: String| t.replace("name = \"l2\"", "name = \"l1\"")),
            vec!["duplicate factor name `l1`"],
        ),
        (
            "both",
            Box::new(|t: String| {
                t.replace("[tolerances]", "[tolerances]\n\"link_length[1]\" = 0.01")
            }),
            vec!["both a factor and a fixed tolerance"],
        ),
        (
            "angle limit",
            Box::new(|t: String| {
                t + "\n[[check]]\nresponse = \"roll\"\nstatistic = \"std\"\nmax_um = 3.0\n"
            }),
            vec!["max_arcsec"],
        ),
    ];
    for (what, edit, needles) in cases {
        let p = bad_preset(dir.path(), edit);
        let out = dir.path().join(format!("{}.json", what.replace(' ', "_")));
        let assert = deltatol()
            .args(["run", p.to_str().unwrap(), "--json", out.to_str().unwrap()])
            .assert()
            .code(2)
            .stderr(predicate::str::contains(p.to_str().unwrap()));
        for n in needles {
            let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
            assert!(stderr.contains(n), "{what}: expected {n:?} in\n{stderr}");
        }
        assert!(!out.exists(), "{what}: an output file was written");
    }
}

#[test]
fn thirteen_factors_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = bad_preset(dir.path(), |mut t| {
        for i in 0..7 {
            t.push_str(&format!("\n[[factor]]\nname = \"x{i}\"\nparameter = \"rail_angle[{}]\"\nlow = 0.0\nhigh = 0.01\n", i % 3 + 1));
        }
        t
    });
    deltatol()
        .args(["run", p.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("at most 12 factors"));
}

#[test]
fn usage_errors_exit_2() {
    deltatol()
        .args(["run", "no-such-preset"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "unknown preset \"no-such-preset\"",
        ));
    deltatol()
        .args(["run", "/nonexistent/x.toml"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("/nonexistent/x.toml"));
    deltatol()
        .args(["run", "thesis", "--threads", "0"])
        .assert()
        .code(2);
    deltatol().args(["frobnicate"]).assert().code(2);
    deltatol()
        .args(["run", "thesis", "--json", "/nonexistent-dir/out.json"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("does not exist"));
    deltatol().args(["presets", "nope"]).assert().code(2);
}

#[test]
fn without_a_terminal_the_explorer_points_to_run() {
    deltatol()
        .assert()
        .code(2)
        .stderr(predicate::str::contains("deltatol run"));
}

#[test]
fn presets_lists_and_prints() {
    deltatol().arg("presets").assert().success().stdout(
        predicate::str::contains("thesis")
            .and(predicate::str::contains("full"))
            .and(predicate::str::contains("128")),
    );
    let out = deltatol().args(["presets", "wrist"]).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let study = deltatol::preset::parse(&text, "printed").unwrap();
    assert_eq!(study.name, "wrist");
}

#[test]
fn csv_output_has_one_row_per_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_preset(dir.path(), "encoders", 3, 100);
    let csv = dir.path().join("configs.csv");
    deltatol()
        .args([
            "run",
            p.to_str().unwrap(),
            "-q",
            "--csv",
            csv.to_str().unwrap(),
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 9);
    assert!(
        lines[0].starts_with("label,q1,q2,q3,ex_mean_um,ex_std_um"),
        "{}",
        lines[0]
    );
    assert!(lines[8].starts_with("abc,1,1,1,"));
}

#[test]
fn an_exported_configuration_runs_to_the_same_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let p = small_preset(dir.path(), "thesis", 6, 400);
    let full = json_of(&["run", p.to_str().unwrap(), "--json", "-"]);
    let study = deltatol::preset::load(p.to_str().unwrap()).unwrap();
    let config = 0b101101;
    let exported = dir.path().join("chosen.toml");
    let text = deltatol::preset::to_toml(
        &study.configuration_study(config),
        "chosen configuration acdf",
    );
    std::fs::write(&exported, text).unwrap();
    let single = json_of(&["run", exported.to_str().unwrap(), "--json", "-"]);
    assert_eq!(single["configs"].as_array().unwrap().len(), 1);
    assert_eq!(
        single["configs"][0]["stats"],
        full["configs"][config]["stats"]
    );
}

const ETCH_CSV: &str = "\
run,A,B,C,replicate,etch
1,-1,-1,-1,1,550
2,1,-1,-1,1,669
3,-1,1,-1,1,633
4,1,1,-1,1,642
5,-1,-1,1,1,1037
6,1,-1,1,1,749
7,-1,1,1,1,1075
8,1,1,1,1,729
9,-1,-1,-1,2,604
10,1,-1,-1,2,650
11,-1,1,-1,2,601
12,1,1,-1,2,635
13,-1,-1,1,2,1052
14,1,-1,1,2,868
15,-1,1,1,2,1063
16,1,1,1,2,860
";

#[test]
fn analyze_gives_the_textbook_tables_for_a_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("etch.csv");
    std::fs::write(&csv, ETCH_CSV).unwrap();
    let text = stdout_ok(&[
        "analyze",
        csv.to_str().unwrap(),
        "--factors",
        "A,B,C",
        "--json",
        "-",
    ]);
    let v: Value = serde_json::from_str(&text).unwrap();
    let a = &v["analysis"]["etch"];
    let effect = |t: &str| {
        a["effects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["term"] == t)
            .unwrap()["effect"]
            .as_f64()
            .unwrap()
    };
    assert!((effect("A") + 101.625).abs() < 1e-9);
    assert!((effect("C") - 306.125).abs() < 1e-9);
    assert!((effect("A*C") + 153.625).abs() < 1e-9);
    let error = a["anova"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["source"] == "Error")
        .unwrap();
    assert_eq!(error["df"], 8);
    assert!((error["ss"].as_f64().unwrap() - 18020.5).abs() < 1e-6);
    // the text report too
    deltatol()
        .args(["analyze", csv.to_str().unwrap(), "--factors", "A,B,C"])
        .assert()
        .success()
        .stdout(predicate::str::contains("A*C"))
        .stdout(predicate::str::contains("pure error"));
}

/// `analyze` shares `run`'s output flags: `--quiet` prints no text, and
/// `--json PATH` is still written.
#[test]
fn analyze_is_quiet_with_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("etch.csv");
    std::fs::write(&csv, ETCH_CSV).unwrap();
    let json = dir.path().join("a.json");
    deltatol()
        .args(["analyze", csv.to_str().unwrap(), "--quiet", "--json"])
        .arg(&json)
        .assert()
        .success()
        .stdout(predicate::str::is_empty());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["analysis"]["etch"]["effects"].is_array());
}

#[test]
fn a_malformed_csv_exits_2_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    std::fs::write(
        &csv,
        ETCH_CSV.replace("1,-1,-1,-1,1,550", "1,-1,-1,-1,1,abc"),
    )
    .unwrap();
    deltatol()
        .args(["analyze", csv.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bad.csv:2"))
        .stderr(predicate::str::contains("abc"));
    deltatol()
        .args(["analyze", "/nonexistent.csv"])
        .assert()
        .code(2);
}

#[test]
fn bench_reports_throughput_latency_and_memory() {
    let text = stdout_ok(&["bench", "--samples", "64000", "--repeat", "1"]);
    for needle in [
        "64 configurations × 1 positions × 1000 samples = 64000 samples per run",
        "1 thread :",
        "M samples/s",
        "ns/sample",
        "first complete snapshot",
        "2^12 design",
        "calibrated vs uncalibrated, `calibrated` (64000 samples, 640 robots fitted) vs `thesis` (64000 samples)",
        "six_rod vs parallelogram, `thesis` (64000 samples)",
        // the Sobol comparison scales with --samples: 2^18 at chains' 6.4 M
        "Sobol of `chains` (all-high, 4096 samples, 102400 evaluations) vs a run of `chains` (64000 samples)",
        // and the calibrated one at the default 4 samples per robot, then in
        // clusters of the run's 100 targets per robot
        "Sobol of `calibrated` (all-high, 4096 samples, 40960 evaluations, clusters of 4) vs a run of `calibrated` (64000 samples)",
        "Sobol of `calibrated` (all-high, 4096 samples, 40960 evaluations, clusters of 100) vs a run of `calibrated` (64000 samples)",
        "peak resident memory:",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn bench_stops_quietly_when_its_reader_goes_away() {
    // `deltatol bench | head -1`: the first line is read, the pipe closed
    use std::io::{BufRead, BufReader};
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_deltatol"))
        .args(["bench", "--samples", "64000", "--repeat", "2"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("deltatol bench:"), "{first}");
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn bench_scaling_compares_three_sizes_against_the_largest() {
    let text = stdout_ok(&[
        "bench",
        "--scaling",
        "--samples",
        "1000000",
        "--repeat",
        "1",
    ]);
    // 10^4 and 10^5 are below one position of the preset: 64 000 samples
    assert!(
        text.starts_with("deltatol bench --scaling: thesis preset at 64000, 64000, 960000 samples"),
        "{text}"
    );
    let threads = text.lines().filter(|l| l.contains("thread")).count();
    assert!(threads >= 2, "a line per thread count:\n{text}");
    for l in text.lines().skip(1) {
        // three sizes, the last against itself
        assert_eq!(l.matches(" ns (").count(), 3, "{l}");
        assert!(l.contains("960000: "), "{l}");
        assert!(l.trim_end().ends_with("(+0.0 %)"), "{l}");
    }
}

#[test]
fn a_seed_beyond_the_toml_integer_range_is_refused() {
    deltatol()
        .args(["run", "thesis", "--seed", "18446744073709551615"])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("`monte_carlo.seed`")
                .and(predicate::str::contains("9223372036854775807")),
        );
}
