//! The six-rod platform and leaning rails end to end (issue 22): the
//! pose kernel against the parallelogram, every trial's rods, the tilt
//! and twist, calibration, thread counts, shards, and bad input refused.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use assert_cmd::Command;
use deltatol::calibration::Method;
use deltatol::kinematics::six_rod::solve::POSITION_TOL_MM;
use deltatol::mc::plan::{ModelPlan, Plan, quantity};
use deltatol::mc::{Engine, Snapshot, pose};
use deltatol::report::json::{RunReport, to_string};
use deltatol::study::{
    CalibrationSettings, Distribution, Factor, Model, Param, Response, Study, Tolerance,
};
use rand::{RngExt, SeedableRng};
use serde_json::Value;

fn tolerance(param: Param, half_width: f64) -> Tolerance {
    Tolerance {
        param,
        half_width,
        distribution: Distribution::Uniform,
    }
}

fn factor(name: &str, param: Param, low: f64, high: f64) -> Factor {
    Factor {
        name: name.into(),
        param,
        low,
        high,
        ..Default::default()
    }
}

/// The thesis geometry on six rods 40 mm apart, the given tolerances.
fn six_rod(tolerances: Vec<Tolerance>, positions: u32, samples: u32) -> Study {
    let mut s = Study {
        name: "six".into(),
        tolerances,
        ..Study::default()
    };
    s.geometry.model = Some(Model::SixRod);
    s.geometry.rod_spacing_mm = Some([40.0; 3]);
    s.monte_carlo.positions = positions;
    s.monte_carlo.samples = samples;
    s
}

fn run(study: &Study, threads: usize) -> Snapshot {
    study.validate().unwrap();
    let engine = Engine::new(Some(threads)).unwrap();
    engine
        .run(study, &AtomicBool::new(false), &mut |_| {})
        .unwrap()
}

fn report(snapshot: &Snapshot) -> Value {
    serde_json::from_str(&to_string(&RunReport::new(snapshot, "test"))).unwrap()
}

fn stat(report: &Value, config: usize, side: &str, response: &str, statistic: &str) -> f64 {
    report["configs"][config][side][response][statistic]
        .as_f64()
        .unwrap_or(f64::NAN)
}

/// The parallelogram's tolerances: links, radii, wrist offset, encoders.
fn chain_tolerances() -> Vec<Tolerance> {
    vec![
        tolerance(Param::LinkLength(Some(0)), 0.1),
        tolerance(Param::LinkLength(Some(2)), 0.05),
        tolerance(Param::RailRadius(None), 0.2),
        tolerance(Param::PlatformRadius(Some(1)), 0.1),
        tolerance(Param::WristOffset, 0.1),
        tolerance(Param::SliderEncoder(None), 0.01),
    ]
}

#[test]
fn equal_pairs_run_as_the_parallelogram() {
    let six = six_rod(chain_tolerances(), 20, 300);
    let mut parallelogram = six.clone();
    parallelogram.geometry.model = None;
    parallelogram.geometry.rod_spacing_mm = None;
    let (a, b) = (run(&six, 2), run(&parallelogram, 2));
    let (a, b) = (&a.table, &b.table);
    assert_eq!(a.infeasible, b.infeasible);
    for r in [Response::Ex, Response::Ey, Response::Ez, Response::Et] {
        let (ma, mb) = (
            a.moments_pooled(0, a.response_index(r).unwrap()),
            b.moments_pooled(0, b.response_index(r).unwrap()),
        );
        assert_eq!(ma.n, mb.n);
        assert!(ma.std() > 1.0, "{r}: {} µm", ma.std());
        // 1e-9 mm is 1e-6 µm
        assert!((ma.mean - mb.mean).abs() < 1e-6, "{r} mean");
        assert!((ma.std() - mb.std()).abs() < 1e-6, "{r} std");
        assert!((ma.max - mb.max).abs() < 1e-6 && (ma.min - mb.min).abs() < 1e-6);
    }
    // no rotation at all, and the shift is the wrist offset's error alone
    for r in [
        Response::Roll,
        Response::Pitch,
        Response::Twist,
        Response::Tilt,
    ] {
        let m = a.moments_pooled(0, a.response_index(r).unwrap());
        assert!(m.max.abs() < 1e-6 && m.min.abs() < 1e-6, "{r}: {m:?}");
    }
    let shift = a.moments_pooled(0, a.response_index(Response::Shift).unwrap());
    assert!(shift.max <= 100.0 + 1e-6 && shift.max > 90.0, "{shift:?}");
    // the parallelogram has neither twist nor tilt
    assert!(b.response_index(Response::Twist).is_none());
}

#[test]
fn every_trial_of_the_kernel_satisfies_all_six_rods() {
    let study = six_rod(
        vec![
            tolerance(Param::RodMismatch(None), 0.1),
            tolerance(Param::RodMismatch(Some(1)), 0.2),
            tolerance(Param::CarriageSpacing(Some(0)), 0.5),
            tolerance(Param::PlatformSpacing(None), 0.5),
            tolerance(Param::RailLeanRadial(Some(2)), 0.3),
            tolerance(Param::RailLeanTangential(None), 0.2),
            tolerance(Param::RailAngle(1), 0.2),
            tolerance(Param::LinkLength(None), 0.5),
            tolerance(Param::SliderEncoder(None), 0.05),
        ],
        1,
        1,
    );
    study.validate().unwrap();
    let plan = Plan::new(&study);
    let pose_plan = plan.model.pose().unwrap();
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
    let nominal = deltatol::kinematics::Robot::nominal(&study.geometry);
    for _ in 0..3000 {
        // a trial's perturbations as the kernel adds them: Σ scale·unit
        let mut d = [0.0; quantity::ALL];
        for source in &plan.sources {
            let u = 2.0 * rng.random::<f64>() - 1.0;
            for &q in &source.quantities {
                d[q] += source.scale[0] * u;
            }
        }
        let machine = pose::machine(pose_plan, &d);
        let rad = 80.0 * rng.random::<f64>().sqrt();
        let th = std::f64::consts::TAU * rng.random::<f64>();
        let target = [
            rad * th.cos(),
            rad * th.sin(),
            200.0 + 200.0 * rng.random::<f64>(),
        ];
        let q0 = deltatol::kinematics::delta::inverse(&nominal, target).unwrap();
        let q = std::array::from_fn(|i| q0[i] + d[quantity::SLIDER + i]);
        let (rails, joints) = (machine.rails(), machine.joints());
        let p = pose::pose(Model::SixRod, &machine, &rails, &joints, q).unwrap();
        for r in p.residuals_mm(&machine.rods_on(&rails, &joints, q)) {
            assert!(r.abs() <= POSITION_TOL_MM, "{r} mm");
        }
    }
}

#[test]
fn a_mismatch_tilts_and_twists_the_platform_in_proportion() {
    let mut study = six_rod(vec![], 20, 200);
    study.factors = vec![factor("m", Param::RodMismatch(Some(0)), 0.01, 0.1)];
    let snapshot = run(&study, 2);
    let t = &snapshot.table;
    for r in [
        Response::Tilt,
        Response::Twist,
        Response::Roll,
        Response::Ey,
    ] {
        let i = t.response_index(r).unwrap();
        let (low, high) = (t.moments_pooled(0, i).rms(), t.moments_pooled(1, i).rms());
        // linear in the mismatch to first order: ten times the level, ten times the error
        assert!(
            (high / low - 10.0).abs() < 0.05,
            "{r}: {low} → {high} ({})",
            high / low
        );
    }
    // about the centre check's size: ±0.1 mm uniform has an rms of
    // 0.0577 mm, 2·l·m/(3·d·ĥ) at the centre with d = 40, c = 105.6
    let i = t.response_index(Response::Tilt).unwrap();
    let h = (215.0f64.powi(2) - 105.6f64.powi(2)).sqrt();
    let first_order = 2.0 * 215.0 * 0.1 / 3f64.sqrt() / (3.0 * 40.0 * h) * 206_264.8;
    let tilt = t.moments_pooled(1, i).rms();
    assert!(
        tilt > 0.7 * first_order && tilt < 1.3 * first_order,
        "{tilt} arcsec vs {first_order} at the centre"
    );
}

fn calibrated(tolerances: Vec<Tolerance>, robots: u32, targets: u32) -> Study {
    let mut s = six_rod(tolerances, targets, robots);
    s.calibration = Some(CalibrationSettings {
        method: Method::Standard6,
        probe_noise_mm: 0.0,
        probe_offset_mm: Some([0.0, 25.0, -30.0]),
        ..CalibrationSettings::default()
    });
    s
}

#[test]
fn calibration_does_not_remove_the_tilt_of_a_rod_mismatch() {
    let study = calibrated(
        vec![
            tolerance(Param::RodMismatch(Some(0)), 0.1),
            tolerance(Param::RodMismatch(Some(2)), 0.1),
            tolerance(Param::RailRadius(None), 0.3),
            tolerance(Param::PlatformRadius(None), 0.2),
        ],
        40,
        40,
    );
    let r = report(&run(&study, 2));
    let (cal, uncal) = (
        stat(&r, 0, "stats", "tilt", "rms"),
        stat(&r, 0, "uncalibrated", "tilt", "rms"),
    );
    assert!(cal > 30.0, "tilt {cal} arcsec");
    // the same robots, the tilt left as it was (the fit moves the targets
    // a little, which changes the tilt a little)
    assert!((cal - uncal).abs() < 0.05 * uncal, "{cal} vs {uncal}");
    let (twist_c, twist_u) = (
        stat(&r, 0, "stats", "twist", "rms"),
        stat(&r, 0, "uncalibrated", "twist", "rms"),
    );
    assert!((twist_c - twist_u).abs() < 0.05 * twist_u);
    // while the common radius error, which the fit models, is taken out
    let (et_c, et_u) = (
        stat(&r, 0, "stats", "et", "rms"),
        stat(&r, 0, "uncalibrated", "et", "rms"),
    );
    assert!(et_c < 0.5 * et_u, "et {et_c} vs {et_u}");
    assert_eq!(r["configs"][0]["infeasible"], 0);
}

#[test]
fn a_tilted_probe_reads_the_tilt() {
    // the probe 25 mm beside the reference point: a tilted platform
    // misreads, so the fit is off where it was exact with the probe at P
    let base = calibrated(vec![tolerance(Param::RodMismatch(Some(1)), 0.2)], 30, 20);
    let mut centred = base.clone();
    if let Some(c) = centred.calibration.as_mut() {
        c.probe_offset_mm = None;
    }
    let ez = |s: &Study| stat(&report(&run(s, 1)), 0, "stats", "ez", "rms");
    let (offset, at_p) = (ez(&base), ez(&centred));
    // a roll of ~2 mrad misreads by ~50 µm 25 mm aside, which the fit
    // takes for endstops and radius: ez grows many times (35 vs 1.8 µm)
    assert!(
        offset > 5.0 * at_p,
        "ez {offset} µm with the offset probe, {at_p} at P"
    );
}

#[test]
fn the_same_bits_on_one_and_two_threads() {
    let plain = six_rod(
        vec![
            tolerance(Param::RodMismatch(None), 0.05),
            tolerance(Param::RailLeanTangential(Some(1)), 0.1),
            tolerance(Param::PlatformSpacing(Some(2)), 0.2),
        ],
        7,
        300,
    );
    let mut independent = plain.clone();
    independent.monte_carlo.common_random_numbers = false;
    independent.factors = vec![factor("m", Param::RodMismatch(Some(0)), 0.01, 0.1)];
    let cal = calibrated(vec![tolerance(Param::RodMismatch(Some(0)), 0.1)], 9, 30);
    let mut leaning = Study {
        name: "leaning parallelogram".into(),
        tolerances: vec![tolerance(Param::RailLeanRadial(None), 0.2)],
        ..Study::default()
    };
    leaning.monte_carlo.positions = 5;
    leaning.monte_carlo.samples = 300;
    // a calibrated parallelogram on leaning rails: the pose kernel's probing
    let mut leaning_calibrated = leaning.clone();
    leaning_calibrated.monte_carlo.samples = 7;
    leaning_calibrated.monte_carlo.positions = 40;
    leaning_calibrated.calibration = Some(CalibrationSettings {
        method: Method::Standard6,
        ..CalibrationSettings::default()
    });
    for s in [plain, independent, cal, leaning, leaning_calibrated] {
        let (a, b) = (run(&s, 1), run(&s, 2));
        let bits = |s: &Snapshot| format!("{:?}", s.table.moments);
        assert_eq!(bits(&a), bits(&b), "{}", s.name);
        assert_eq!(a.table.counts, b.table.counts, "{}", s.name);
        assert_eq!(a.table.infeasible, b.table.infeasible, "{}", s.name);
        assert!(a.table.infeasible.iter().all(|n| *n == 0), "{}", s.name);
    }
}

#[test]
fn a_leaning_parallelogram_takes_the_pose_kernel_and_moves() {
    let mut s = Study {
        name: "lean".into(),
        tolerances: vec![tolerance(Param::RailLeanRadial(Some(0)), 0.1)],
        ..Study::default()
    };
    s.monte_carlo.positions = 10;
    s.monte_carlo.samples = 200;
    let plan = Plan::new(&s);
    assert!(
        plan.model
            .pose()
            .is_some_and(|p| p.model == Model::Parallelogram)
    );
    assert!(matches!(plan.model, ModelPlan::Posed(_)));
    // without a lean: the plain model
    let plain = Plan::new(&Study::default());
    assert!(matches!(plain.model, ModelPlan::Plain(_)));
    let t = run(&s, 2).table;
    // 0.1° at 200..400 mm moves the carriage 0.35..0.7 mm out
    let ex = t.moments_pooled(0, t.response_index(Response::Et).unwrap());
    assert!(ex.max > 100.0 && ex.max < 1500.0, "{ex:?}");
    assert!(t.response_index(Response::Tilt).is_none());
}

const SIX_ROD_TOML: &str = r#"
name = "six"
[geometry]
link_length = 215.0
rail_radius = 125.5
platform_radius = 19.9
wrist_offset = 50.0
model = "six_rod"
rod_spacing = 40.0
[workspace]
radius = 80.0
z_min = 200.0
z_max = 400.0
wrist_tilt = 30.0
[monte_carlo]
positions = 12
samples = 300
[encoders]
wrist = 0.005
[tolerances]
rail_lean_tangential = 0.05
[[factor]]
name = "m"
parameter = "rod_mismatch[1]"
low = 0.01
high = 0.1
[[factor]]
name = "dp"
parameter = "platform_spacing"
low = 0.02
high = 0.2
"#;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// The JSON report without the fields that depend on time and threads.
fn without_timing(path: &Path) -> Value {
    let mut v: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in ["seconds", "samples_per_second", "threads"] {
        o.remove(k);
    }
    v
}

#[test]
fn shards_of_a_six_rod_study_merge_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = d.join("six.toml");
    std::fs::write(&preset, SIX_ROD_TOML).unwrap();
    let p = preset.to_str().unwrap();
    deltatol()
        .args(["run", p, "-q", "--json"])
        .arg(d.join("one.json"))
        .arg("--csv")
        .arg(d.join("one.csv"))
        .assert()
        .success();
    let mut states = Vec::new();
    for i in 0..3 {
        let state = d.join(format!("{i}.state"));
        deltatol()
            .args(["run", p, "-q", "--threads", &(1 + i % 2).to_string()])
            .args(["--shard", &format!("{i}/3"), "--state"])
            .arg(&state)
            .assert()
            .success();
        states.push(state);
    }
    states.reverse();
    deltatol()
        .arg("merge")
        .args(&states)
        .arg("--json")
        .arg(d.join("merged.json"))
        .arg("--csv")
        .arg(d.join("merged.csv"))
        .assert()
        .success();
    let one = without_timing(&d.join("one.json"));
    assert_eq!(one, without_timing(&d.join("merged.json")));
    assert_eq!(
        std::fs::read(d.join("one.csv")).unwrap(),
        std::fs::read(d.join("merged.csv")).unwrap()
    );
    let responses: Vec<&str> = one["responses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    assert_eq!(
        responses,
        [
            "ex",
            "ey",
            "ez",
            "et",
            "roll",
            "pitch",
            "twist",
            "tilt",
            "shift",
            "wrist_roll",
            "wrist_pitch"
        ]
    );
}

/// `run` of the six-rod preset edited by `edit`: exit 2, the message
/// naming `key`, and no report written.
fn refused(edit: impl Fn(&str) -> String, key: &str, why: &str) {
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("bad.toml");
    std::fs::write(&preset, edit(SIX_ROD_TOML)).unwrap();
    let json = dir.path().join("out.json");
    let out = deltatol()
        .args(["run", preset.to_str().unwrap(), "-q", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains(key), "expected `{key}` in: {text}");
    assert!(text.contains(why), "expected `{why}` in: {text}");
    assert!(!json.exists());
}

#[test]
fn bad_six_rod_input_is_refused_naming_the_key() {
    let set = |from: &'static str, to: &'static str| move |t: &str| t.replace(from, to);
    refused(
        set("rod_spacing = 40.0", "rod_spacing = 0.0"),
        "rod_spacing",
        "0 < rod_spacing",
    );
    refused(
        set("rod_spacing = 40.0", "rod_spacing = [40.0, -1.0, 40.0]"),
        "rod_spacing",
        "0 < rod_spacing",
    );
    refused(
        set("rod_spacing = 40.0", "rod_spacing = 70.0"),
        "rod_spacing",
        "collide",
    );
    refused(set("rod_spacing = 40.0\n", ""), "rod_spacing", "missing");
    refused(
        set("rail_lean_tangential = 0.05", "rail_lean_tangential = 5.5"),
        "rail_lean_tangential",
        "0 to 5 deg",
    );
    refused(
        set(
            "rail_lean_tangential = 0.05",
            "\"rail_lean_radial[2]\" = 6.0",
        ),
        "rail_lean_radial[2]",
        "0 to 5 deg",
    );
    // 5 % of a 215 mm rod is 10.75 mm
    refused(
        set("high = 0.1", "high = 11.0"),
        "high",
        "5 % of the link length",
    );
    // 5 % of a 40 mm spacing is 2 mm
    refused(
        set("high = 0.2", "high = 2.5"),
        "high",
        "5 % of the rod spacing",
    );
    // the pair's errors in a parallelogram study
    refused(
        set("model = \"six_rod\"", "model = \"parallelogram\""),
        "rod_mismatch[1]",
        "six_rod",
    );
    refused(
        |t: &str| {
            t.replace("model = \"six_rod\"\n", "")
                .replace("rod_mismatch[1]", "link_length[1]")
        },
        "platform_spacing",
        "six_rod",
    );
    refused(
        |t: &str| {
            t.replace("model = \"six_rod\"\n", "")
                .replace("[[factor]]\nname = \"m\"\nparameter = \"rod_mismatch[1]\"\nlow = 0.01\nhigh = 0.1\n", "")
                .replace("[[factor]]\nname = \"dp\"\nparameter = \"platform_spacing\"\nlow = 0.02\nhigh = 0.2\n", "")
                .replace("rail_lean_tangential = 0.05", "\"carriage_spacing[3]\" = 0.1")
        },
        "carriage_spacing[3]",
        "six_rod",
    );
    refused(
        set("model = \"six_rod\"", "model = \"six_rods\""),
        "model",
        "parallelogram, six_rod",
    );
    // a common-mode and a chain's own mismatch add
    refused(
        set("rail_lean_tangential = 0.05", "rod_mismatch = 10.7"),
        "high",
        "together with the common-mode",
    );
}

#[test]
fn more_responses_allow_fewer_histogram_sets() {
    // 8 configurations × 1000 replicates = 8000 sets: within the 8192 of a
    // study of up to 9 responses, over the 8192·9/11 = 6702 of a six-rod
    // study with the wrist (11 responses)
    let mut s = six_rod(vec![], 1, 1);
    s.encoders.wrist_deg = 0.001;
    s.factors = vec![
        factor("a", Param::RodMismatch(Some(0)), 0.01, 0.1),
        factor("b", Param::LinkLength(None), 0.01, 0.1),
        factor("c", Param::RailRadius(None), 0.01, 0.1),
    ];
    s.monte_carlo.replicates = 1000;
    let e = s.validate().unwrap_err();
    assert_eq!(e.key.to_string(), "monte_carlo.replicates", "{e}");
    assert!(e.message.contains("more than 6702"), "{e}");
    let mut parallelogram = s.clone();
    parallelogram.geometry.model = None;
    parallelogram.factors[0].param = Param::LinkLength(Some(0));
    parallelogram.validate().unwrap();
}
