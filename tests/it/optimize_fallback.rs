//! `deltatol optimize` where the checked value does not grow with every
//! half-width (issue 27, item 1): a calibrated study, whose calibration
//! absorbs the endstop errors, without common random numbers. The search's
//! models miss the cheap region; the answer must still never cost more
//! than a run of the factorial that passes, and "no allocation" must not
//! be said while one passes.

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// The fuzz case `01-opt-corner.toml`.
const OPT_CORNER: &str = r#"name = "opt-corner"
[geometry]
link_length = 215.0
rail_radius = 125.5
platform_radius = 19.9
wrist_offset = 50.0
[workspace]
radius = 60.0
z_min = 150.0
z_max = 300.0
wrist_tilt = 30.0
[monte_carlo]
positions = 32
samples = 64
seed = 9
common_random_numbers = false
[[factor]]
name = "tilt"
parameter = "bed_tilt"
low = 0.005
high = 0.2
cost = { a = 1.66, b = 0.0 }
[[factor]]
name = "noise"
parameter = "probe_noise"
low = 0.003
high = 0.03
distribution = "triangular"
cost = { a = 1.2, b = 0.0 }
[[factor]]
name = "endstop"
parameter = "endstop"
low = 0.01
high = 0.5
cost = { a = 0.43, b = 0.2, k = 3.0 }
min = 0.005
max = 0.75
[calibration]
method = "standard6"
pattern = "rrf10"
[[check]]
response = "et"
statistic = "mean"
max_um = 12.0
"#;

/// `optimize` of the case at `seed`, writing the answer to `written`: the
/// exit code, the JSON and the text.
fn optimize(dir: &Path, seed: &str, written: &Path) -> (Option<i32>, Value, String) {
    let path = dir.join("opt-corner.toml");
    std::fs::write(&path, OPT_CORNER).unwrap();
    let json = dir.join(format!("answer-{seed}.json"));
    let out = deltatol()
        .args([
            "optimize",
            path.to_str().unwrap(),
            "--seed",
            seed,
            "--json",
            json.to_str().unwrap(),
            "--write",
            written.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let err = String::from_utf8_lossy(&out.stderr);
    let report = serde_json::from_slice(&std::fs::read(&json).unwrap())
        .unwrap_or_else(|e| panic!("{e}: {err}"));
    (out.status.code(), report, text + &err)
}

#[test]
fn the_answer_never_costs_more_than_a_passing_run_of_the_factorial() {
    let dir = tempfile::tempdir().unwrap();
    for seed in ["9", "23"] {
        let written = dir.path().join(format!("answer-{seed}.toml"));
        let (code, report, text) = optimize(dir.path(), seed, &written);
        // seed 23 said "no allocation" (exit 1) while run c passes
        assert_eq!(code, Some(0), "seed {seed}: {text}");
        assert_eq!(report["result"], "found", "seed {seed}");
        let total = report["total_cost"].as_f64().unwrap();
        let corner = &report["corner"];
        assert_eq!(corner["label"], "c", "seed {seed}");
        let corner_cost = corner["cost"].as_f64().unwrap();
        // seed 9 answered 1.6e6 against the corner's 4.89
        assert!(
            total <= corner_cost,
            "seed {seed}: total {total} > corner {corner_cost}\n{text}"
        );
        assert!(corner["saving_percent"].as_f64().unwrap() >= 0.0);
        assert!(!text.contains("saves -"), "{text}");
        // every check passes at the answer, by value + 2u
        for c in report["checks"].as_array().unwrap() {
            assert_eq!(c["pass"], true, "seed {seed}: {c}");
        }
        // and the written preset passes a fresh run
        let run = deltatol()
            .args(["run", written.to_str().unwrap(), "-q"])
            .output()
            .unwrap();
        assert_eq!(
            run.status.code(),
            Some(0),
            "seed {seed}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        // a fallback says so, in the JSON and the text
        if let Some(f) = report.get("fallback") {
            assert_eq!(f["corner"], "c", "seed {seed}");
            assert!(f["reason"].as_str().unwrap().contains("run c"), "{f}");
            assert!(text.contains("Fallback: "), "{text}");
        } else {
            assert!(!text.contains("Fallback: "), "{text}");
        }
    }
}

#[test]
fn a_fallback_is_reported_with_its_reason() {
    // seed 23: the search's only verified point, the tightest, fails;
    // run c of the factorial passes its verification run
    let dir = tempfile::tempdir().unwrap();
    let written = dir.path().join("answer.toml");
    let (code, report, text) = optimize(dir.path(), "23", &written);
    assert_eq!(code, Some(0), "{text}");
    let f = &report["fallback"];
    assert_eq!(f["corner"], "c", "{report}");
    assert!(f["searched_cost"].is_null(), "{f}");
    let reason = f["reason"].as_str().unwrap();
    assert!(reason.contains("it verified no passing point"), "{reason}");
    assert!(
        text.contains("Fallback: the search's models assume checked values that grow"),
        "{text}"
    );
    // the run's own verification is among the verification runs
    let runs = report["runs"].as_array().unwrap();
    let corner = &report["corner"]["half_widths"];
    assert!(
        runs.iter()
            .any(|r| r["half_widths"] == *corner && r["pass"] == true),
        "{runs:?}"
    );
}
