//! Input that was silently dropped, unbounded or misreported (issue 27,
//! items 2 and 4): probe points with extra coordinates, costs whose total
//! overflows, an unbounded `[calibration] probe_noise`, `probe_radius`
//! with explicit points, and the probe noise the reports give.

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// The embedded `calibrated` preset, small: its first two factors (4
/// configurations) of 4 targets × 50 robots.
fn calibrated() -> String {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "calibrated")
        .map(|(_, t)| t.to_string())
        .unwrap()
        .replace("positions = 100", "positions = 4")
        .replace("samples = 1000", "samples = 50");
    let (first, last) = (
        text.find("[[factor]]").unwrap(),
        text.find("[calibration]").unwrap(),
    );
    let kept: Vec<&str> = text[first..last].split_inclusive("\n\n").take(2).collect();
    format!("{}{}{}", &text[..first], kept.concat(), &text[last..])
}

/// `text` with `from` replaced by `to` (which must be in it).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` is not in the preset");
    text.replacen(from, to, 1)
}

/// Runs `command` on `text` written to `dir/edited.toml`, with `extra`.
fn run_text(dir: &Path, command: &str, text: &str, extra: &[&str]) -> std::process::Output {
    let path = dir.join("edited.toml");
    std::fs::write(&path, text).unwrap();
    let mut args = vec![command, path.to_str().unwrap()];
    args.extend_from_slice(extra);
    deltatol().args(&args).output().unwrap()
}

/// `text` must be refused by `command` with exit 2, a line:column in
/// edited.toml and every needle; nothing is written.
fn refused(command: &str, text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("out.json");
    let out = run_text(
        dir.path(),
        command,
        text,
        &["-q", "--json", json.to_str().unwrap()],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("edited.toml:"), "no location: {err}");
    for n in needles {
        assert!(err.contains(n), "missing `{n}` in: {err}");
    }
    assert!(!json.exists(), "an output was written");
}

/// The JSON and text reports of `run` on `text` (exit 0 required).
fn reports(text: &str) -> (Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = run_text(dir.path(), "run", text, &["--json", "-"]);
    let err = String::from_utf8_lossy(&out.stderr);
    // 1: a check fails, which does not matter here
    assert!(matches!(out.status.code(), Some(0 | 1)), "{err}");
    let json = serde_json::from_slice(&out.stdout).unwrap();
    let out = run_text(dir.path(), "run", text, &[]);
    assert!(matches!(out.status.code(), Some(0 | 1)));
    (json, String::from_utf8_lossy(&out.stdout).into_owned())
}

const SEVEN_POINTS: &str = "[[0.0, 0.0], [80.0, 0.0], [-40.0, 69.282032], [-40.0, -69.282032], \
                            [40.0, 0.0], [-20.0, 34.64], [-20.0, -34.64]]";

#[test]
fn probe_points_with_more_than_two_coordinates_are_refused() {
    let base = calibrated();
    for (i, extra) in ["999.0", "\"z\"", "true", "[1, 2]"].iter().enumerate() {
        // the extra coordinate on point i + 1
        let mut points: Vec<String> = SEVEN_POINTS
            .trim_matches(['[', ']'])
            .split("], [")
            .map(|p| format!("[{p}]"))
            .collect();
        let p = &mut points[i];
        p.insert_str(p.len() - 1, &format!(", {extra}"));
        let pattern = format!("pattern = [{}]", points.join(", "));
        let text = edit(&base, "pattern = \"rrf10\"", &pattern);
        refused(
            "run",
            &text,
            &[
                &format!("calibration.pattern[{}]", i + 1),
                "invalid length 3",
                "[x, y]",
            ],
        );
    }
    // two coordinates are fine
    let text = edit(
        &base,
        "pattern = \"rrf10\"",
        &format!("pattern = {SEVEN_POINTS}"),
    );
    let (json, _) = reports(&text);
    assert_eq!(
        json["calibration"]["probe_points"]
            .as_array()
            .unwrap()
            .len(),
        7
    );
}

#[test]
fn probe_radius_is_refused_with_explicit_points() {
    let text = edit(
        &calibrated(),
        "pattern = \"rrf10\"",
        "pattern = [[80.0, 0], [0, 0], [1, 1], [2, 3], [4, 5], [6, 7]]\nprobe_radius = 5.0",
    );
    refused(
        "run",
        &text,
        &["calibration.probe_radius", "named pattern", "remove"],
    );
}

#[test]
fn the_singularity_of_explicit_points_is_theirs_whatever_the_workspace() {
    // the points of the fuzz case: singular (condition 2.2e5) for the fit
    let singular = edit(
        &calibrated(),
        "pattern = \"rrf10\"",
        "pattern = [[80.0, 0], [0, 0], [1, 1], [2, 3], [4, 5], [6, 7]]",
    );
    refused("run", &singular, &["calibration.pattern", "singular"]);
    // the condition number of explicit points and the radius reported are
    // the points' own: a wider working cylinder changes neither
    let points = edit(
        &calibrated(),
        "pattern = \"rrf10\"",
        &format!("pattern = {SEVEN_POINTS}"),
    );
    let (narrow, _) = reports(&points);
    let (wide, _) = reports(&edit(&points, "radius = 80.0", "radius = 90.0"));
    for key in ["condition", "probe_radius"] {
        let (a, b) = (
            narrow["calibration"][key].as_f64().unwrap(),
            wide["calibration"][key].as_f64().unwrap(),
        );
        assert_eq!(a, b, "{key}");
    }
    assert_eq!(narrow["calibration"]["probe_radius"].as_f64(), Some(80.0));
}

#[test]
fn the_calibration_probe_noise_is_bounded_like_a_probe_noise_half_width() {
    let base = calibrated();
    for sigma in ["1e300", "0.34"] {
        let text = edit(
            &base,
            "probe_noise = 0.005",
            &format!("probe_noise = {sigma}"),
        );
        refused(
            "run",
            &text,
            &["calibration.probe_noise", "3σ", "0 to 1 mm"],
        );
    }
    // 3σ = 0.99 mm is within it, as a factor or tolerance of 0.99 mm is
    let text = edit(&base, "probe_noise = 0.005", "probe_noise = 0.33");
    let dir = tempfile::tempdir().unwrap();
    let out = run_text(dir.path(), "run", &text, &["-q"]);
    assert!(matches!(out.status.code(), Some(0 | 1)), "{out:?}");
}

#[test]
fn cost_totals_that_overflow_are_refused_naming_the_factor() {
    let example = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/thesis-costs.toml"
    ))
    .unwrap();
    let rod = "cost = { a = 1.0, b = 0.05, k = 1.0 }";
    let huge = "cost = { a = 1e308, b = 0.05 }";
    // one such cost is a number; two add up to more than any
    let one = edit(&example, rod, huge);
    let two = edit(&one, rod, huge);
    for command in ["optimize", "run"] {
        refused(
            command,
            &two,
            &[
                "factor l2",
                "cost.a",
                "add up to more than the largest number",
            ],
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let out = run_text(dir.path(), "run", &one, &["-q"]);
    assert!(matches!(out.status.code(), Some(0 | 1)), "{out:?}");
    // grade costs count too
    let graded = edit(
        &one,
        "grade_costs = [8.0, 6.0, 4.5, 3.4, 2.6, 2.0, 1.6, 1.3]",
        "grade_costs = [1e308, 6.0, 4.5, 3.4, 2.6, 2.0, 1.6, 1.3]",
    );
    refused("run", &graded, &["factor Rp", "grade_costs"]);
}

/// σ · √((points − parameters) / points): the RMS of a least-squares
/// residual of `points` readings with noise σ after fitting `parameters`.
fn residual_of(sigma_mm: f64) -> f64 {
    sigma_mm * ((10.0 - 6.0) / 10.0f64).sqrt()
}

#[test]
fn the_probe_noise_reported_is_the_one_simulated() {
    let base = calibrated();
    // the setting: σ 5 µm, as before
    let (json, text) = reports(&base);
    assert_eq!(json["calibration"]["probe_noise"].as_f64(), Some(0.005));
    assert!(json["calibration"].get("probe_noise_source").is_none());
    assert!(text.contains("probe noise σ 0.005000 mm,"), "{text}");

    // a tolerance replaces it: ±0.3 mm uniform is σ 0.3/√3
    let tolerance = edit(
        &base,
        "[tolerances]          # none: every parameter that is not a factor is exact",
        "[tolerances]\n\"probe_noise\" = 0.3",
    );
    let (json, text) = reports(&tolerance);
    let cal = &json["calibration"];
    let sigma = cal["probe_noise"].as_f64().unwrap();
    assert!((sigma - 0.3 / 3f64.sqrt()).abs() < 1e-12, "{sigma}");
    let source = &cal["probe_noise_source"];
    assert_eq!(source["kind"], "tolerance");
    assert_eq!(source["distribution"], "uniform");
    assert_eq!(source["half_width"].as_f64(), Some(0.3));
    assert!(
        text.contains("probe noise σ 0.1732 mm (tolerance ±0.3000 mm, uniform)"),
        "{text}"
    );
    // and it is what the fit saw: the residual of 10 readings after 6
    // parameters (every configuration, µm)
    for c in json["configs"].as_array().unwrap() {
        let rms_mm = c["calibration"]["probe_residual"]["rms"].as_f64().unwrap() / 1000.0;
        let want = residual_of(sigma);
        assert!((rms_mm - want).abs() < 0.15 * want, "{rms_mm} vs {want}");
    }

    // a factor: σ per level, none for the study as a whole
    let factor = edit(
        &base,
        "[calibration]",
        "[[factor]]\nname = \"noise\"\nparameter = \"probe_noise\"\nlow = 0.003\nhigh = 0.03\n\
         distribution = \"triangular\"\n\n[calibration]",
    );
    let (json, text) = reports(&factor);
    let cal = &json["calibration"];
    assert!(cal["probe_noise"].is_null(), "{}", cal["probe_noise"]);
    let source = &cal["probe_noise_source"];
    assert_eq!(source["kind"], "factor");
    assert_eq!(source["factor"], "noise");
    let unit = 1.0 / 6f64.sqrt();
    for (key, level) in [("sigma_low", 0.003), ("sigma_high", 0.03)] {
        let s = source[key].as_f64().unwrap();
        assert!((s - level * unit).abs() < 1e-15, "{key} {s}");
    }
    assert!(
        text.contains(
            "probe noise σ 0.001225–0.01225 mm (factor noise: ±0.003000–0.03000 mm, triangular)"
        ),
        "{text}"
    );
}
