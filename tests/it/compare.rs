//! `deltatol compare`: paired differences of two designs with their
//! Monte Carlo uncertainty.

use crate::support::compare as support;

use serde_json::Value;
use support::{compare, deltatol, small, write};

fn deltas(v: &Value) -> &Vec<Value> {
    v["views"][0]["deltas"].as_array().expect("deltas")
}

fn row<'a>(v: &'a Value, response: &str, statistic: &str) -> &'a Value {
    deltas(v)
        .iter()
        .find(|d| d["response"] == response && d["statistic"] == statistic)
        .unwrap_or_else(|| panic!("no row {response} {statistic}"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

#[test]
fn a_design_against_itself_differs_by_exactly_zero() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(dir.path(), "s.toml", &small("", 1));
    let v = compare(&[&p, &p, "--config", "ac", "--config", "ac"]);
    assert!(!deltas(&v).is_empty());
    for d in deltas(&v) {
        assert_eq!(f(&d["delta"]), 0.0, "{d}");
        assert_eq!(f(&d["u_delta"]), 0.0, "{d}");
        assert!(f(&d["u_independent"]) > 0.0, "{d}");
        assert_eq!(d["significant"], false);
    }
    assert_eq!(v["pairing"]["paired"], true);
    assert_eq!(v["beyond_2u"].as_array().map(Vec::len), Some(0));
}

#[test]
fn two_configurations_give_the_difference_of_the_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(dir.path(), "s.toml", &small("", 3));
    let run = deltatol()
        .args(["run", &p, "--json", "-", "--threads", "1"])
        .output()
        .expect("run");
    let run: Value = serde_json::from_slice(&run.stdout).expect("run JSON");
    let config = |label: &str| {
        run["configs"]
            .as_array()
            .and_then(|c| c.iter().find(|c| c["label"] == label))
            .cloned()
            .expect("config")
    };
    let (ca, cb) = (config("a"), config("bc"));
    let v = compare(&[&p, &p, "--config", "a", "--config", "bc"]);
    for response in ["et", "ex", "ez", "roll", "wrist_roll"] {
        for statistic in ["mean", "std", "rms", "p95"] {
            let d = row(&v, response, statistic);
            let a = f(&ca["stats"][response][statistic]);
            let b = f(&cb["stats"][response][statistic]);
            assert_eq!(f(&d["a"]), a, "{response} {statistic} A");
            assert_eq!(f(&d["b"]), b, "{response} {statistic} B");
            // serde_json's parsing may round the last bit
            let tol = 1e-12 * a.abs().max(b.abs());
            assert!(
                (f(&d["delta"]) - (b - a)).abs() <= tol,
                "{response} {statistic} Δ"
            );
            assert_eq!(
                f(&d["u_a"]),
                f(&ca["stats"][response]["u"][statistic]),
                "{response} {statistic} u_a"
            );
        }
    }
}

#[test]
fn paired_u_is_the_independent_u_reduced_as_the_correlation_predicts() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(dir.path(), "s.toml", &small("", 5));
    let v = compare(&[&p, &p, "--config", "(1)", "--config", "a"]);
    let mut reduced = 0;
    for d in deltas(&v) {
        let (ua, ub, rho) = (f(&d["u_a"]), f(&d["u_b"]), f(&d["correlation"]));
        let (u, ui) = (f(&d["u_delta"]), f(&d["u_independent"]));
        if !(ua.is_finite() && ub.is_finite() && u.is_finite()) {
            continue;
        }
        assert!((ui - ua.hypot(ub)).abs() <= 1e-12 * ui.max(1e-300), "{d}");
        let predicted = (ua * ua + ub * ub - 2.0 * rho * ua * ub).max(0.0).sqrt();
        assert!(
            (u - predicted).abs() <= 1e-6 * ui,
            "u(Δ) {u} against {predicted} from ρ {rho}: {d}"
        );
        if rho > 0.5 {
            assert!(u < ui, "{d}");
            reduced += 1;
        }
    }
    assert!(reduced >= 4, "the pairing should cancel noise somewhere");
}

#[test]
fn reported_u_of_delta_matches_the_spread_over_seeds() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut deltas_seen: Vec<Vec<f64>> = Vec::new();
    let mut us: Vec<Vec<f64>> = Vec::new();
    let cells = [("et", "mean"), ("et", "std"), ("ex", "rms"), ("et", "p95")];
    for seed in 1..=24u64 {
        let p = write(dir.path(), &format!("s{seed}.toml"), &small("", seed));
        let v = compare(&[
            &p,
            &p,
            "--config",
            "(1)",
            "--config",
            "a",
            "--response",
            "et",
            "--response",
            "ex",
        ]);
        deltas_seen.push(
            cells
                .iter()
                .map(|(r, s)| f(&row(&v, r, s)["delta"]))
                .collect(),
        );
        us.push(
            cells
                .iter()
                .map(|(r, s)| f(&row(&v, r, s)["u_delta"]))
                .collect(),
        );
    }
    for (k, (r, s)) in cells.iter().enumerate() {
        let x: Vec<f64> = deltas_seen.iter().map(|d| d[k]).collect();
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let spread =
            (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt();
        let mut u: Vec<f64> = us.iter().map(|u| u[k]).collect();
        u.sort_by(f64::total_cmp);
        let median = u[u.len() / 2];
        let ratio = median / spread;
        assert!(
            (0.5..=2.0).contains(&ratio),
            "{r} {s}: median u(Δ) {median} against the spread {spread} over seeds (ratio {ratio})"
        );
    }
}

#[test]
fn one_tolerance_more_moves_only_the_responses_it_drives() {
    let dir = tempfile::tempdir().expect("tempdir");
    let a = write(dir.path(), "a.toml", &small("", 2));
    // B: the same study with a looser wrist encoder (only the wrist angles
    // depend on it)
    let b = write(
        dir.path(),
        "b.toml",
        &small("", 2).replace("wrist = 0.001", "wrist = 0.01"),
    );
    let v = compare(&[&a, &b, "--config", "ab", "--config", "ab"]);
    for d in deltas(&v) {
        let wrist = d["response"]
            .as_str()
            .is_some_and(|r| r.starts_with("wrist_"));
        if !wrist {
            // the same draws of every other source: not a bit moves
            assert_eq!(f(&d["delta"]), 0.0, "{d}");
            assert_eq!(d["significant"], false, "{d}");
        } else if d["statistic"] != "mean" {
            // a wrist angle's spread grows with its encoder (its mean stays 0)
            assert_eq!(d["significant"], true, "{d}");
        }
    }
    assert_eq!(v["pairing"]["paired"], true);
}

#[test]
fn calibrated_sides_compare_both_views_and_calibrated_against_plain_is_unpaired() {
    let dir = tempfile::tempdir().expect("tempdir");
    let calibration =
        |method: &str| format!("[calibration]\nmethod = \"{method}\"\npattern = \"rrf10\"\n");
    let six = write(dir.path(), "six.toml", &small(&calibration("standard6"), 1));
    let seven = write(dir.path(), "seven.toml", &small(&calibration("rod7"), 1));
    let v = compare(&[&six, &seven]);
    let views: Vec<&str> = v["views"]
        .as_array()
        .expect("views")
        .iter()
        .filter_map(|w| w["robots"].as_str())
        .collect();
    assert_eq!(views, ["calibrated", "uncalibrated"]);
    // the same robots before calibration: the method does not change them
    for d in v["views"][1]["deltas"].as_array().expect("deltas") {
        assert_eq!(f(&d["delta"]), 0.0, "{d}");
    }
    let plain = write(dir.path(), "plain.toml", &small("", 1));
    let out = deltatol()
        .args(["compare", &six, &plain, "-q"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("`calibration`") && err.contains("--unpaired"),
        "{err}"
    );
    let v = compare(&[&six, &plain, "--unpaired"]);
    assert_eq!(v["pairing"]["paired"], false);
    for d in deltas(&v) {
        assert_eq!(f(&d["u_delta"]), f(&d["u_independent"]), "{d}");
        assert_eq!(f(&d["correlation"]), 0.0);
    }
}

#[test]
fn the_same_bits_on_one_and_two_threads() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(dir.path(), "s.toml", &small("", 7));
    let json = |threads: &str| {
        let out = deltatol()
            .args(["compare", &p, &p, "--config", "b", "--config", "abc"])
            .args(["--json", "-", "--threads", threads])
            .output()
            .expect("run");
        let mut v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
        v["seconds"] = Value::Null;
        v["threads"] = Value::Null;
        v
    };
    assert_eq!(json("1"), json("2"));
}

#[test]
fn text_and_csv_carry_the_verdict_and_every_row() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(dir.path(), "s.toml", &small("", 1));
    let csv = dir.path().join("c.csv");
    let out = deltatol()
        .args(["compare", &p, &p, "--config", "(1)", "--config", "abc"])
        .args(["--csv", csv.to_str().expect("path")])
        .output()
        .expect("run");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Verdict: B differs from A beyond 2u in"),
        "{text}"
    );
    assert!(text.contains("et std"), "{text}");
    let csv = std::fs::read_to_string(csv).expect("csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("robots,response,unit,statistic,a,u_a,b,u_b,delta,u_delta"));
    // 9 responses × 4 statistics
    assert_eq!(lines.len(), 1 + 9 * 4, "{csv}");
    let same = deltatol()
        .args(["compare", &p, &p, "--config", "a", "--config", "a"])
        .output()
        .expect("run");
    let text = String::from_utf8_lossy(&same.stdout);
    assert!(
        text.contains("no difference beyond the Monte Carlo uncertainty"),
        "{text}"
    );
}

#[test]
fn bad_input_exits_2_naming_the_argument() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(dir.path(), "s.toml", &small("", 1));
    let q = write(dir.path(), "q.toml", &small("", 2));
    let wide = write(
        dir.path(),
        "w.toml",
        &small("", 1).replace("radius = 80.0", "radius = 60.0"),
    );
    let cases: [(&[&str], &str); 6] = [
        (&[&p, &q], "`monte_carlo.seed`"),
        (&[&p, &wide], "`workspace.radius`"),
        (&[&p, &p, "--config", "zz", "--config", "a"], "--config zz"),
        (&[&p, &p, "--config", "a"], "give --config twice"),
        (&[&p, &p], "--config twice"),
        (
            &[&p, &p, "--response", "ed", "--config", "a", "--config", "b"],
            "--response ed",
        ),
    ];
    for (args, needle) in cases {
        let out = deltatol().arg("compare").args(args).output().expect("run");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    // different seeds compare as independent runs on request
    let v = compare(&[&p, &q, "--unpaired"]);
    assert_eq!(v["pairing"]["paired"], false);
    assert!(
        v["pairing"]["reason"]
            .as_str()
            .is_some_and(|r| r.contains("monte_carlo.seed"))
    );
}

#[test]
fn the_map_of_differences_names_the_cells_beyond_2u() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(
        dir.path(),
        "s.toml",
        &small("", 1)
            .replace("positions = 64", "positions = 1600")
            .replace("samples = 48", "samples = 8"),
    );
    let cut = ["--map", "--rings", "2", "--sectors", "3", "--layers", "2"];
    let mut args = vec![p.as_str(), p.as_str(), "--config", "(1)", "--config", "a"];
    args.extend(["--response", "et", "--statistic", "std"]);
    args.extend(cut);
    let v = compare(&args);
    let cells = v["map"]["cells"].as_array().expect("cells");
    assert_eq!(cells.len(), 12);
    let positions: u64 = cells.iter().filter_map(|c| c["positions"].as_u64()).sum();
    assert_eq!(positions, 1600);
    let beyond = cells.iter().filter(|c| c["significant"] == true).count();
    assert_eq!(v["map"]["beyond_2u"].as_u64(), Some(beyond as u64));
    // a looser link 1 raises the error spread everywhere
    assert!(beyond >= 10, "{beyond} of 12 cells beyond 2u");
    for c in cells {
        assert!(
            f(&c["u_delta"]) <= f(&c["u_a"]).hypot(f(&c["u_b"])) * 1.000001,
            "{c}"
        );
    }
    // against itself: no cell differs
    let mut same = vec![p.as_str(), p.as_str(), "--config", "a", "--config", "a"];
    same.extend(cut);
    let v = compare(&same);
    for c in v["map"]["cells"].as_array().expect("cells") {
        assert_eq!(f(&c["delta"]), 0.0, "{c}");
        assert_eq!(c["significant"], false);
    }
}
