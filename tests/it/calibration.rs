//! Calibrated studies through the engine, end to end (issue 10's list):
//! the firmware's probing and fit of every robot, then the error that
//! remains, against what the firmware documentation and the linear theory
//! say; thread-count independence; bad input refused; `method = "none"`
//! the study without calibration, bit for bit.

use crate::support;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use assert_cmd::Command;
use deltatol::calibration::Method;
use deltatol::kinematics::ARCSEC_PER_RAD;
use deltatol::mc::Engine;
use deltatol::report::json::{RunReport, to_string};
use deltatol::study::{CalibrationSettings, Distribution, Param, Study, Tolerance};
use serde_json::Value;
use support::map::unconverged_study;

fn tolerance(param: Param, half_width: f64) -> Tolerance {
    Tolerance {
        param,
        half_width,
        distribution: Distribution::Uniform,
    }
}

/// A calibrated study of `robots` robots × `targets` targets, no probe
/// noise unless set, the given fixed tolerances.
fn study(method: Method, tolerances: Vec<Tolerance>, robots: u32, targets: u32) -> Study {
    let mut s = Study {
        name: "calibration".into(),
        tolerances,
        calibration: Some(CalibrationSettings {
            method,
            probe_noise_mm: 0.0,
            ..CalibrationSettings::default()
        }),
        ..Study::default()
    };
    s.monte_carlo.samples = robots;
    s.monte_carlo.positions = targets;
    s
}

/// The JSON report of a run of `study` on `threads` threads.
fn run(study: &Study, threads: usize) -> Value {
    study.validate().unwrap();
    let engine = Engine::new(Some(threads)).unwrap();
    let snapshot = engine
        .run(study, &AtomicBool::new(false), &mut |_| {})
        .unwrap();
    let text = to_string(&RunReport::new(&snapshot, "test"));
    serde_json::from_str(&text).unwrap()
}

fn config(report: &Value) -> &Value {
    &report["configs"][0]
}

fn stat(report: &Value, response: &str, statistic: &str) -> f64 {
    config(report)["stats"][response][statistic]
        .as_f64()
        .unwrap()
}

fn uncalibrated(report: &Value, response: &str, statistic: &str) -> f64 {
    config(report)["uncalibrated"][response][statistic]
        .as_f64()
        .unwrap()
}

fn calibration<'a>(report: &'a Value, key: &str) -> &'a Value {
    &config(report)["calibration"][key]
}

/// The largest |fitted − true| of each parameter (µm or arcsec).
fn parameter_errors(report: &Value) -> Vec<(String, f64)> {
    calibration(report, "parameters")
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let (min, max) = (p["min"].as_f64().unwrap(), p["max"].as_f64().unwrap());
            (
                p["parameter"].as_str().unwrap().to_string(),
                min.abs().max(max.abs()),
            )
        })
        .collect()
}

fn residual_rms(report: &Value) -> f64 {
    calibration(report, "probe_residual")["rms"]
        .as_f64()
        .unwrap()
}

fn residual_max(report: &Value) -> f64 {
    calibration(report, "probe_residual")["max"]
        .as_f64()
        .unwrap()
}

fn every_fit_converged(report: &Value, robots: u64) {
    assert_eq!(calibration(report, "robots").as_u64(), Some(robots));
    assert_eq!(calibration(report, "unconverged").as_u64(), Some(0));
    assert_eq!(config(report)["infeasible"].as_u64(), Some(0));
}

#[test]
fn a_robot_without_errors_or_noise_stays_at_nominal() {
    for method in [Method::Endstops3, Method::Standard6, Method::Full9] {
        let r = run(&study(method, vec![], 20, 50), 2);
        every_fit_converged(&r, 20);
        // residual < 1e-9 mm, and no error anywhere (µm in the report)
        assert!(residual_max(&r) < 1e-6, "{method:?}: {}", residual_max(&r));
        for response in ["et", "ed"] {
            let worst = stat(&r, response, "max");
            assert!(worst < 1e-6, "{method:?} {response}: {worst} µm");
        }
        for (p, e) in parameter_errors(&r) {
            assert!(e < 1e-6, "{method:?} {p}: {e}");
        }
    }
}

#[test]
fn errors_in_the_fitted_parameters_are_recovered() {
    // endstops ±1 mm, the common radius ±1 mm, tower angles ±0.3°
    let tolerances = vec![
        tolerance(Param::Endstop(Some(0)), 1.0),
        tolerance(Param::Endstop(Some(1)), 1.0),
        tolerance(Param::Endstop(Some(2)), 1.0),
        tolerance(Param::RailRadius(None), 1.0),
        tolerance(Param::TowerAngle(0), 0.3),
        tolerance(Param::TowerAngle(1), 0.3),
    ];
    let r = run(&study(Method::Standard6, tolerances, 200, 100), 2);
    every_fit_converged(&r, 200);
    // recovered to 1e-6 (mm and rad): 1e-3 µm, 0.2 arcsec
    for (p, e) in parameter_errors(&r) {
        let limit = if p.starts_with("tower_angle") {
            1e-6 * ARCSEC_PER_RAD
        } else {
            1e-3
        };
        assert!(e < limit, "{p}: fitted − true up to {e}");
    }
    // and the robots then reach every target to within 1 µm, when
    // uncalibrated they are off by up to millimetres
    assert!(stat(&r, "et", "max") < 1.0, "{}", stat(&r, "et", "max"));
    assert!(residual_max(&r) < 1.0);
    assert!(uncalibrated(&r, "et", "max") > 500.0);
}

#[test]
fn a_turn_of_tower_3_is_a_rigid_motion_calibration_leaves() {
    // standard6 fixes tower 3's angle: what the fit cannot see is a turn
    // of the whole machine, and that is no dimensional error
    for param in [Param::TowerAngle(2), Param::RailAngle(2)] {
        let r = run(
            &study(Method::Standard6, vec![tolerance(param, 0.3)], 100, 100),
            2,
        );
        every_fit_converged(&r, 100);
        let (et, ed) = (stat(&r, "et", "max"), stat(&r, "ed", "max"));
        assert!(
            et > 100.0,
            "{param}: the absolute error stays large: {et} µm"
        );
        assert!(ed < 1.0, "{param}: ed {ed} µm");
    }
}

#[test]
fn a_common_rod_error_is_a_scale_error_unless_the_rod_is_fitted() {
    let rod = || vec![tolerance(Param::LinkLength(None), 0.5)];
    let r = run(&study(Method::Standard6, rod(), 200, 100), 2);
    every_fit_converged(&r, 200);
    // the probe residual is small: the radius absorbs the rod in height
    assert!(residual_max(&r) < 20.0, "{} µm", residual_max(&r));
    // but the parts are out of scale: about 0.1 mm at ±0.5 mm of rod
    let ed = stat(&r, "ed", "max");
    assert!((50.0..300.0).contains(&ed), "ed up to {ed} µm");
    let r = run(&study(Method::Rod7, rod(), 200, 100), 2);
    every_fit_converged(&r, 200);
    assert!(residual_max(&r) < 1e-3, "{} µm", residual_max(&r));
    assert!(stat(&r, "et", "max") < 1.0 && stat(&r, "ed", "max") < 1.0);
    let (p, e) = parameter_errors(&r)[6].clone();
    assert_eq!(p, "rod");
    assert!(e < 1e-3, "rod: {e} µm");
}

#[test]
fn an_error_outside_the_model_stays_at_every_level() {
    // one link 0.3 mm long: no method fits a single link
    for method in [
        Method::Standard6,
        Method::Rod7,
        Method::Tilt8,
        Method::Full9,
    ] {
        let r = run(
            &study(
                method,
                vec![tolerance(Param::LinkLength(Some(0)), 0.3)],
                200,
                100,
            ),
            2,
        );
        every_fit_converged(&r, 200);
        let ed = stat(&r, "ed", "max");
        assert!(ed > 10.0, "{method:?}: ed {ed} µm");
        assert!(stat(&r, "et", "max") > 10.0);
    }
}

#[test]
fn probe_noise_scatters_the_parameters_as_the_linear_theory_says() {
    let sigma = 0.005;
    let mut s = study(Method::Standard6, vec![], 4000, 1);
    if let Some(c) = s.calibration.as_mut() {
        c.probe_noise_mm = sigma;
    }
    let r = run(&s, 2);
    every_fit_converged(&r, 4000);
    let cal = s.calibration_setup().unwrap().unwrap();
    let covariance = cal.covariance(sigma);
    let parameters = calibration(&r, "parameters").as_array().unwrap();
    assert_eq!(parameters.len(), cal.params.len());
    for (c, p) in parameters.iter().enumerate() {
        let std = p["std"].as_f64().unwrap();
        let unit = if cal.params[c].is_angle() {
            ARCSEC_PER_RAD
        } else {
            1e3
        };
        let expected = covariance[(c, c)].sqrt() * unit;
        // the std of 4000 draws is within ±3.5 % of σ (3 of its standard
        // deviations, 1/√(2·4000))
        assert!(
            (std / expected - 1.0).abs() < 0.035,
            "{}: {std} vs {expected}",
            cal.params[c]
        );
    }
    // the post-fit residual: σ·√((N − p)/N)
    let (n, p) = (cal.points.len() as f64, cal.params.len() as f64);
    let expected = sigma * 1e3 * ((n - p) / n).sqrt();
    let rms = residual_rms(&r);
    assert!(
        (rms / expected - 1.0).abs() < 0.03,
        "{rms} vs {expected} µm"
    );
}

/// A report without the fields that may differ between runs.
fn without_timing(mut v: Value) -> Value {
    for k in ["seconds", "samples_per_second", "threads"] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

#[test]
fn the_same_results_for_any_thread_count() {
    let tolerances = vec![
        tolerance(Param::LinkLength(Some(0)), 0.05),
        tolerance(Param::RailRadius(None), 0.2),
        tolerance(Param::Endstop(None), 0.5),
        tolerance(Param::BedTilt(None), 0.02),
        tolerance(Param::SliderEncoder(None), 0.005),
        tolerance(Param::WristEncoder(None), 0.002),
    ];
    let mut s = study(Method::Tilt8, tolerances, 60, 300); // two chunks of targets
    s.monte_carlo.replicates = 2;
    s.factors = vec![deltatol::study::Factor {
        name: "noise".into(),
        param: Param::ProbeNoise,
        low: 0.006,
        high: 0.03,
        distribution: Distribution::Normal,
        ..Default::default()
    }];
    for crn in [true, false] {
        s.monte_carlo.common_random_numbers = crn;
        let one = without_timing(run(&s, 1));
        for threads in [2, 3] {
            assert_eq!(
                one,
                without_timing(run(&s, threads)),
                "crn {crn}, {threads} threads"
            );
        }
        // a factor on the probe noise shows in the fit's residual
        let configs = one["configs"].as_array().unwrap();
        let rms = |c: usize| {
            configs[c]["calibration"]["probe_residual"]["rms"]
                .as_f64()
                .unwrap()
        };
        assert!(rms(1) > 3.0 * rms(0), "{} {}", rms(0), rms(1));
        assert!(configs[0]["stats"]["wrist_roll"]["std"].as_f64().unwrap() > 0.0);
    }
}

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// `thesis` with `calibration` appended, written to `dir`.
fn thesis_with(dir: &Path, name: &str, calibration: &str) -> std::path::PathBuf {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "thesis")
        .map(|(_, t)| t.to_string())
        .unwrap()
        .replace("positions = 100", "positions = 10")
        .replace("samples = 1000", "samples = 200");
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, format!("{text}\n{calibration}\n")).unwrap();
    path
}

#[test]
fn bad_calibration_input_is_refused_with_the_key_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "[calibration]\nmethod = \"standard7\"",
            "method",
            "unknown calibration method `standard7`",
        ),
        (
            "[calibration]\nmethod = \"standard6\"\npattern = [[0, 0], [40, 0], [0, 40], [-40, 0]]",
            "calibration.pattern",
            "4 probe points cannot fit the 6 parameters",
        ),
        (
            "[calibration]\nmethod = \"tilt8\"\npattern = \"klipper7\"",
            "calibration.pattern",
            "7 probe points cannot fit the 8 parameters",
        ),
        (
            "[calibration]\nmethod = \"endstops3\"\npattern = [[0, 0], [90, 0], [0, 40], [-40, 0]]",
            "calibration.pattern",
            "outside the working cylinder",
        ),
        (
            "[calibration]\nmethod = \"standard6\"\nprobe_radius = 95",
            "calibration.probe_radius",
            "outside the working cylinder",
        ),
        (
            "[calibration]\nmethod = \"standard6\"\nprobe_noise = -0.001",
            "calibration.probe_noise",
            "≥ 0",
        ),
        (
            "[calibration]\nmethod = \"standard6\"\nprobe_bias = 0.05",
            "calibration.probe_bias",
            "from -0.025 to 0.025",
        ),
        (
            "[calibration]\nmethod = \"standard6\"\npattern = \"rrf11\"",
            "pattern",
            "unknown probe pattern `rrf11`",
        ),
        (
            "[calibration]\nmethod = \"none\"\n[[factor]]\nname = \"e1\"\nparameter = \"endstop[1]\"\nlow = 0.1\nhigh = 0.5",
            "factor e1: `parameter`",
            "needs `[calibration] method`",
        ),
    ];
    for (i, (calibration, key, message)) in cases.iter().enumerate() {
        // a factor needs its place among the factors: append after them
        let path = thesis_with(dir.path(), &format!("bad{i}"), calibration);
        let out = deltatol()
            .args(["run", path.to_str().unwrap(), "--quiet"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{calibration}: {stderr}");
        assert!(
            stderr.contains(key),
            "{calibration}: no key {key} in {stderr}"
        );
        assert!(
            stderr.contains(message),
            "{calibration}: no {message:?} in {stderr}"
        );
    }
}

#[test]
fn method_none_is_the_study_without_calibration_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let plain = thesis_with(dir.path(), "plain", "");
    let none = thesis_with(
        dir.path(),
        "none",
        "[calibration]\nmethod = \"none\"\npattern = \"klipper7\"\nprobe_noise = 0.01",
    );
    let json = |p: &Path| {
        let out = deltatol()
            .args([
                "run",
                p.to_str().unwrap(),
                "--quiet",
                "--json",
                "-",
                "--threads",
                "2",
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut v: Value = serde_json::from_slice(&out.stdout).unwrap();
        // the preset's name and the hash of its text differ (the second has
        // a [calibration] table); the results may not
        v.as_object_mut().unwrap().remove("source");
        v.as_object_mut().unwrap().remove("preset_sha256");
        without_timing(v)
    };
    let (a, b) = (json(&plain), json(&none));
    assert!(a.get("calibration").is_none() && b.get("calibration").is_none());
    assert_eq!(a, b);
}

#[test]
fn the_calibrated_preset_fits_the_common_radius_away_and_keeps_the_links() {
    let dir = tempfile::tempdir().unwrap();
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "calibrated")
        .map(|(_, t)| {
            t.replace("positions = 100", "positions = 20")
                .replace("samples = 1000", "samples = 300")
        })
        .unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, text).unwrap();
    let out = deltatol()
        .args(["run", path.to_str().unwrap(), "--quiet", "--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["calibration"]["method"], "standard6");
    assert_eq!(
        r["calibration"]["probe_points"].as_array().unwrap().len(),
        10
    );
    let effect = |term: &str| {
        r["analysis"]["et"]["effects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["term"] == term)
            .and_then(|e| e["effect"].as_f64())
            .unwrap()
    };
    // s and Rp change the delta radius, which the fit takes out; a link
    // of its own is outside the model
    assert!(
        effect("s").abs() < 0.1 * effect("l1").abs(),
        "{} {}",
        effect("s"),
        effect("l1")
    );
    assert!(effect("Rp").abs() < 0.1 * effect("l2").abs());
    let last = &r["configs"][63];
    assert!(
        last["stats"]["ez"]["std"].as_f64().unwrap()
            < 0.2 * last["uncalibrated"]["ez"]["std"].as_f64().unwrap()
    );
}

#[test]
fn shards_of_a_calibrated_run_merge_to_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "calibrated")
        .map(|(_, t)| {
            t.replace("positions = 100", "positions = 30")
                .replace("samples = 1000", "samples = 300")
        })
        .unwrap();
    let preset = dir.path().join("c.toml");
    std::fs::write(&preset, text).unwrap();
    let p = preset.to_str().unwrap();
    let run = dir.path().join("run.json");
    deltatol()
        .args(["run", p, "--quiet", "--json", run.to_str().unwrap()])
        .assert()
        .success();
    let mut states = Vec::new();
    for i in 0..3 {
        let state = dir.path().join(format!("s{i}.state"));
        deltatol()
            .args(["run", p, "--quiet", "--shard", &format!("{i}/3"), "--state"])
            .arg(&state)
            .args(["--threads", "1"])
            .assert()
            .success();
        states.push(state);
    }
    states.reverse();
    let merged = dir.path().join("merged.json");
    deltatol()
        .arg("merge")
        .args(&states)
        .args(["--quiet", "--json", merged.to_str().unwrap()])
        .assert()
        .success();
    let read = |p: &Path| {
        without_timing(serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap())
    };
    assert_eq!(read(&run), read(&merged));
}

#[test]
fn an_exported_configuration_reproduces_its_statistics() {
    let mut s = deltatol::preset::load("calibrated").unwrap();
    s.monte_carlo.positions = 20;
    s.monte_carlo.samples = 100;
    let all = run(&s, 2);
    for c in [0usize, 21, 63] {
        let one = run(&s.configuration_study(c), 1);
        let (a, b) = (&all["configs"][c], &one["configs"][0]);
        for key in ["stats", "uncalibrated"] {
            assert_eq!(a[key], b[key], "configuration {c}: {key}");
        }
        assert_eq!(a["calibration"], b["calibration"], "configuration {c}");
    }
}

#[test]
fn fits_that_do_not_converge_are_counted_and_left_out() {
    // errors far beyond any assembly and a badly conditioned pattern
    // (support::map::unconverged_study): not every fit converges
    let s = unconverged_study(4000, 10);
    let r = run(&s, 2);
    let condition = r["calibration"]["condition"].as_f64().unwrap();
    assert!(condition > 1000.0, "{condition}");
    let robots = calibration(&r, "robots").as_u64().unwrap();
    let unconverged = calibration(&r, "unconverged").as_u64().unwrap();
    assert_eq!(robots, 4000);
    assert!(unconverged > 0, "every fit converged");
    // their trials are infeasible, and in neither view's statistics
    assert_eq!(config(&r)["infeasible"].as_u64(), Some(10 * unconverged));
    let n = |view: &str| config(&r)[view]["et"]["n"].as_u64().unwrap();
    assert_eq!(n("stats"), 10 * (robots - unconverged));
    assert_eq!(n("uncalibrated"), n("stats"));
    let converged = calibration(&r, "parameters")[0]["n"].as_u64().unwrap();
    assert_eq!(converged, robots - unconverged);
}
