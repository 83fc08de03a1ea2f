//! `deltatol sobol` end to end: the same bits on one and two threads, the
//! JSON schema (a calibrated study's clusters), the CSV and the text with their flags, `--until`, the
//! preset's groups, and the refusals (exit 2, the key or flag named, no
//! output file left behind). The estimator's own tests are beside it
//! (`src/analysis/sobol/tests.rs`, `src/mc/sobol/tests.rs`).

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

fn stripped(json: &[u8]) -> Value {
    let mut v: Value = serde_json::from_slice(json).unwrap();
    for k in ["seconds", "evaluations_per_second", "threads"] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

fn ok(args: &[&str]) -> std::process::Output {
    let out = deltatol().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The text of embedded preset `name`.
fn embedded(name: &str) -> String {
    deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| t.to_string())
        .unwrap()
}

/// Embedded preset `name` with `extra` appended, written as `file` in `dir`.
fn appended(dir: &Path, name: &str, file: &str, extra: &str) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, format!("{}\n{extra}", embedded(name))).unwrap();
    path
}

/// `chains` with a `[[sobol.group]]` section appended.
fn with_groups(dir: &Path, groups: &str) -> PathBuf {
    appended(dir, "chains", "chains-groups.toml", groups)
}

#[test]
fn json_is_the_same_on_one_and_two_threads() {
    let json = |threads: &str| {
        let out = ok(&[
            "sobol",
            "chains",
            "--samples",
            "6000",
            "--response",
            "ey",
            "--json",
            "-",
            "--threads",
            threads,
        ]);
        stripped(&out.stdout)
    };
    let one = json("1");
    assert_eq!(one, json("2"));
    assert_eq!(one["samples"], 6000);
}

#[test]
fn the_json_names_every_input_group_and_index() {
    let dir = tempfile::tempdir().unwrap();
    let preset = with_groups(
        dir.path(),
        "[[sobol.group]]\nname = \"links\"\ninputs = [\"l1\", \"link_length[2]\", \"l3\"]\n\n\
         [[sobol.group]]\nname = \"where\"\ninputs = [\"position\", \"slider_encoder\"]\n",
    );
    let out = ok(&[
        "sobol",
        preset.to_str().unwrap(),
        "--samples",
        "4096",
        "--response",
        "et",
        "--response",
        "ey",
        "--json",
        "-",
    ]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["config"]["chosen"], "all-high");
    assert_eq!(v["config"]["label"], "abcdefghijklmnopqr");
    assert_eq!(v["state"], "done");
    let inputs = v["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 19);
    assert_eq!(inputs[0]["name"], "link_length[1]");
    assert_eq!(inputs[0]["factor"], "l1");
    assert_eq!(inputs[0]["half_width"], 0.1);
    assert_eq!(inputs[18]["name"], "position");
    let groups: Vec<&str> = v["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        groups,
        ["chain1", "chain2", "chain3", "encoders", "links", "where"]
    );
    assert_eq!(v["groups"][5]["builtin"], false);
    assert_eq!(
        v["groups"][5]["inputs"],
        serde_json::json!([
            "slider_encoder[1]",
            "slider_encoder[2]",
            "slider_encoder[3]",
            "position"
        ])
    );
    // 19 inputs and 6 groups, of which `links` and `chain`s are new sets: 25 + 2
    assert_eq!(v["evaluations_per_sample"], 27);
    assert_eq!(v["evaluations"], 27 * 4096);
    // in the study's order in the file; read back here as a sorted map
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.find("\"ey\": {").unwrap() < text.find("\"et\": {").unwrap());
    let responses: Vec<&String> = v["responses"].as_object().unwrap().keys().collect();
    assert_eq!(responses, ["et", "ey"]);
    for r in ["ey", "et"] {
        let rep = &v["responses"][r];
        assert_eq!(rep["unit"], "um");
        assert!(rep["variance"].as_f64().unwrap() > 0.0);
        let ix = rep["indices"].as_array().unwrap();
        assert_eq!(ix.len(), 25);
        for i in ix {
            let (s, su) = (i["S"].as_f64().unwrap(), i["S_u"].as_f64().unwrap());
            // a negative estimate is kept as it is, and flagged
            match i.get("flag").and_then(Value::as_str) {
                None => assert!(s >= 0.0, "{i}"),
                Some("within u of 0") => assert!(s < 0.0 && s >= -su, "{i}"),
                Some("negative beyond u") => assert!(s < -su, "{i}"),
                Some(other) => panic!("flag {other}"),
            }
        }
        let sum = rep["sum_first"]["value"].as_f64().unwrap();
        let inter = rep["interaction"]["value"].as_f64().unwrap();
        assert!((sum + inter - 1.0).abs() < 1e-12);
    }
    assert_eq!(
        v["estimators"]["first_order"],
        "Saltelli et al. 2010, table 2 (b)"
    );
}

/// `calibrated` with `[sobol] targets_per_robot = m` appended.
fn calibrated_with(dir: &Path, m: &str) -> PathBuf {
    let extra = format!("[sobol]\ntargets_per_robot = {m}\n");
    appended(dir, "calibrated", "calibrated-m.toml", &extra)
}

#[test]
fn a_calibrated_run_reports_its_clusters_and_a_plain_one_does_not() {
    let args = |preset: &str| {
        [
            "sobol",
            preset,
            "--samples",
            "600",
            "--response",
            "et",
            "--json",
            "-",
        ]
        .map(String::from)
    };
    let json = |preset: &str| {
        let args = args(preset);
        stripped(&ok(&args.iter().map(String::as_str).collect::<Vec<_>>()).stdout)
    };
    // the default, 4 samples a robot: 600 samples are chunks of 256, 256
    // and 88, so 64 + 64 + 22 robots in A
    assert_eq!(
        json("calibrated")["cluster"],
        serde_json::json!({ "samples": 4, "robots": 150 })
    );
    // the run's 100 targets a robot: 3 + 3 + 1 robots
    let dir = tempfile::tempdir().unwrap();
    let hundred = calibrated_with(dir.path(), "100");
    let hundred = hundred.to_str().unwrap();
    assert_eq!(
        json(hundred)["cluster"],
        serde_json::json!({ "samples": 100, "robots": 7 })
    );
    let text = ok(&["sobol", hundred, "--samples", "600", "--response", "et"]).stdout;
    let text = String::from_utf8_lossy(&text);
    assert!(
        text.contains("clusters of 100 samples share a robot: 7 robots in A"),
        "{text}"
    );
    let plain = json("chains");
    assert!(plain.get("cluster").is_none(), "{plain}");
    assert!(plain.get("evaluations_per_sample").is_some());
}

#[test]
fn targets_per_robot_in_a_plain_study_is_warned_of_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let extra = "[sobol]\ntargets_per_robot = 8\n";
    let plain = appended(dir.path(), "thesis", "plain.toml", extra);
    let p = plain.to_str().unwrap();
    let out = ok(&["sobol", p, "--samples", "256", "--response", "et"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!(
            "warning: {p}: [sobol] targets_per_robot = 8 has no effect: the study is not calibrated"
        )),
        "{stderr}"
    );
    // where it has an effect, nothing is said
    let calibrated = calibrated_with(dir.path(), "8");
    let out = ok(&[
        "sobol",
        calibrated.to_str().unwrap(),
        "--samples",
        "256",
        "--response",
        "et",
    ]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
}

#[test]
fn text_and_csv_carry_the_same_indices() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("s.csv");
    let out = ok(&[
        "sobol",
        "thesis",
        "--samples",
        "2048",
        "--response",
        "ez",
        "--csv",
        csv.to_str().unwrap(),
        "--config",
        "(1)",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("Sobol indices of configuration (1), seed 1"),
        "{text}"
    );
    assert!(
        text.contains("2048 samples × 9 evaluations = 18432 model evaluations"),
        "{text}"
    );
    assert!(
        text.contains("ΣS ") && text.contains("interaction 1 − ΣS"),
        "{text}"
    );
    let csv = std::fs::read_to_string(&csv).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("response,unit,variance,kind,name,factor,S,S_u,ST,ST_u,flag")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 6 sources and the position, then ΣS and 1 − ΣS
    assert_eq!(rows.len(), 9);
    assert_eq!(rows[0][4], "link_length[1]");
    assert_eq!(rows[6][4], "position");
    assert_eq!(rows[7][3], "sum_first");
    for row in &rows[..7] {
        let s: f64 = row[6].parse().unwrap();
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(row[4]))
            .unwrap();
        // the text shows the same value, rounded to its last digit
        let shown = line
            .split_whitespace()
            .find(|t| t.parse::<f64>().is_ok())
            .unwrap();
        let digit = match (shown.contains('e'), shown.split_once('.')) {
            (false, Some((_, decimals))) => 10f64.powi(-(decimals.len() as i32)),
            _ => s.abs() * 1e-3,
        };
        let value: f64 = shown.parse().unwrap();
        assert!((value - s).abs() <= 0.5 * digit + 1e-15, "{line} vs {s}");
        assert_eq!(row[10].is_empty(), s >= 0.0, "{row:?}");
    }
}

#[test]
fn until_stops_when_every_interval_is_narrow_enough() {
    let out = ok(&[
        "sobol",
        "thesis",
        "--response",
        "ez",
        "--until",
        "0.05",
        "--samples",
        "1000000",
        "--json",
        "-",
    ]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["until"]["reached"], true);
    assert!(v["until"]["widest"].as_f64().unwrap() <= 0.05);
    assert!(v["samples"].as_u64().unwrap() < 1_000_000);
    for i in v["responses"]["ez"]["indices"].as_array().unwrap() {
        assert!(2.0 * i["S_u"].as_f64().unwrap() <= 0.05, "{i}");
        assert!(2.0 * i["ST_u"].as_f64().unwrap() <= 0.05, "{i}");
    }
}

#[test]
fn bad_input_is_refused_with_exit_2_naming_the_key_or_flag() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("out.json");
    let refused = |args: &[&str], want: &str| {
        let mut all = args.to_vec();
        all.extend(["--json", json.to_str().unwrap()]);
        let out = deltatol().args(&all).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!json.exists(), "{args:?} left an output file");
    };
    let unknown = with_groups(
        dir.path(),
        "[[sobol.group]]\nname = \"g\"\ninputs = [\"l1\", \"nothing\"]\n",
    );
    refused(
        &["sobol", unknown.to_str().unwrap()],
        "sobol.group g: `inputs`: unknown input `nothing`",
    );
    // located in the file
    refused(&["sobol", unknown.to_str().unwrap()], "chains-groups.toml:");
    let empty = with_groups(dir.path(), "[[sobol.group]]\nname = \"g\"\ninputs = []\n");
    refused(&["sobol", empty.to_str().unwrap()], "the group is empty");
    let undrawn = with_groups(
        dir.path(),
        "[[sobol.group]]\nname = \"g\"\ninputs = [\"endstop[1]\"]\n",
    );
    refused(
        &["sobol", undrawn.to_str().unwrap()],
        "sobol.group g: `inputs`: `endstop[1]` is not an input of this study",
    );
    let builtin = with_groups(
        dir.path(),
        "[[sobol.group]]\nname = \"chain2\"\ninputs = [\"l1\"]\n",
    );
    refused(
        &["sobol", builtin.to_str().unwrap()],
        "`chain2` is a built-in name",
    );
    refused(
        &["sobol", "thesis", "--config", "xyz"],
        "--config xyz: no such configuration",
    );
    refused(
        &["sobol", "thesis", "--response", "wrist_roll"],
        "--response wrist_roll: not simulated by thesis",
    );
    refused(
        &["sobol", "calibrated", "--response", "ed"],
        "--response ed",
    );
    refused(&["sobol", "thesis", "--until", "0"], "--until");
    refused(&["sobol", "thesis", "--samples", "0"], "--samples");
    refused(&["sobol", "no-such-preset"], "no-such-preset");
    for m in ["0", "257", "2.5"] {
        let bad = calibrated_with(dir.path(), m);
        refused(&["sobol", bad.to_str().unwrap()], "targets_per_robot");
        refused(&["sobol", bad.to_str().unwrap()], "calibrated-m.toml:");
    }
}

#[test]
fn merged_shards_give_the_bits_of_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    // a calibrated evaluation fits its robot: fewer samples (still 5 chunks)
    for (preset, samples) in [("chains", "9000"), ("calibrated", "1100")] {
        let base = ["--samples", samples, "--response", "ey", "--response", "ez"];
        let run = |preset: &str, extra: &[&str]| {
            let mut args = vec!["sobol", preset];
            args.extend(base);
            args.extend(extra);
            ok(&args)
        };
        let whole = stripped(&run(preset, &["--json", "-", "--threads", "2"]).stdout);
        let states: Vec<String> = (0..3)
            .map(|i| {
                let path = dir.path().join(format!("{preset}-{i}.state"));
                let (shard, state) = (format!("{i}/3"), path.to_str().unwrap().to_string());
                run(
                    preset,
                    &["--shard", &shard, "--state", &state, "--threads", "1"],
                );
                state
            })
            .collect();
        // any order of the files
        let mut args = vec!["--json", "-", "--merge"];
        args.extend(states.iter().rev().map(String::as_str));
        let merged = stripped(&run(preset, &args).stdout);
        assert_eq!(merged, whole, "{preset}");
        // a shard missing, twice, or of another run: exit 2 naming it
        let refused = |args: &[&str], want: &str| {
            let mut all = vec!["sobol", preset];
            all.extend(base);
            all.extend(args);
            let out = deltatol().args(&all).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{all:?}: {err}");
            assert!(err.contains(want), "{all:?}: {err}");
        };
        refused(
            &["--merge", &states[0], &states[2]],
            "shards 1 of 3 are missing",
        );
        refused(
            &["--merge", &states[0], &states[1], &states[1], &states[2]],
            "shard 1/3 twice",
        );
        refused(
            &["--seed", "7", "--merge", &states[0], &states[1], &states[2]],
            "of another study",
        );
    }
    // a shard cannot stop by `until`
    let out = deltatol()
        .args([
            "sobol", "chains", "--until", "0.1", "--shard", "0/2", "--state",
        ])
        .arg(dir.path().join("x.state"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.path().join("x.state").exists());
}

#[test]
fn analysis_sobol_puts_the_indices_beside_the_factorial_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let text = embedded("wrist");
    assert!(text.contains("[analysis]\n"));
    let path = dir.path().join("wrist-sobol.toml");
    std::fs::write(
        &path,
        text.replace("[analysis]\n", "[analysis]\nsobol = true\n"),
    )
    .unwrap();
    let preset = path.to_str().unwrap();
    let run: Value = serde_json::from_slice(&ok(&["run", preset, "--json", "-"]).stdout).unwrap();
    let direct = stripped(&ok(&["sobol", preset, "--json", "-"]).stdout);
    let mut beside = run["sobol"].clone();
    for k in ["seconds", "evaluations_per_second", "threads"] {
        beside.as_object_mut().unwrap().remove(k);
    }
    assert_eq!(beside, direct);
    assert!(run["analysis"].is_object(), "the factorial analysis stays");
    let shown = String::from_utf8(ok(&["run", preset]).stdout).unwrap();
    assert!(shown.contains("Sobol indices of configuration"), "{shown}");
    // without the key: no indices
    let plain: Value =
        serde_json::from_slice(&ok(&["run", "wrist", "--json", "-"]).stdout).unwrap();
    assert!(plain.get("sobol").is_none());
}
