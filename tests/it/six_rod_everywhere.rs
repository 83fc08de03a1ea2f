//! A `six_rod` study everywhere else (issue 22): the map shows tilt, twist
//! and shift per cell (plain and calibrated), the shards and state files
//! of a calibrated six-rod study merge bit for bit, the explorer's setup
//! pane shows and edits the model, the rod spacing and the pairs'
//! parameters, and optimize trades a priced `rod_mismatch` against the
//! rest.

use crate::support;

use std::path::{Path, PathBuf};

use crate::support::tui::{feed, goto};
use assert_cmd::Command;
use crossterm::event::KeyCode;
use deltatol::study::{CalibrationKey, GeometryKey, Model, Param, StudyKey};
use deltatol::tui::app::{App, Mode};
use deltatol::tui::setup_fields::Field;
use serde_json::Value;
use support::tui::{chars, ctrl, key, study};

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// A small six-rod study (fast in a debug build): rod 1's mismatch and
/// the platform spacing are factors; `extra` is TOML appended.
fn preset(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"name = "{name}"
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
positions = 24
samples = 64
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
{extra}"#
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

const CALIBRATED: &str = r#"
[calibration]
method = "standard6"
pattern = "rrf10"
probe_radius = 70.0
probe_offset = [0.0, 10.0, -20.0]
"#;

fn json_of(args: &[&str]) -> Value {
    let out = deltatol().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Every cell's trials of `response` and the largest |value| over them.
fn cells_of(map: &Value, response: &str) -> (u64, f64) {
    let cells = map["cells"].as_array().unwrap();
    let mut n = 0;
    let mut largest = 0.0f64;
    for c in cells {
        let s = &c["stats"][response];
        n += s["n"].as_u64().unwrap_or(0);
        for k in ["min", "max"] {
            if let Some(x) = s[k].as_f64() {
                largest = largest.max(x.abs());
            }
        }
    }
    (n, largest)
}

#[test]
fn the_map_of_a_six_rod_study_shows_tilt_twist_and_shift_per_cell() {
    let dir = tempfile::tempdir().unwrap();
    for (name, extra) in [("plain", ""), ("calibrated", CALIBRATED)] {
        let path = preset(dir.path(), name, extra);
        let p = path.to_str().unwrap();
        // the all-high configuration: a 0.1 mm mismatch tilts and twists
        let map = json_of(&["map", p, "--config", "ab", "--json", "-", "--threads", "2"]);
        let responses: Vec<&str> = map["responses"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_str().unwrap())
            .collect();
        for r in ["tilt", "twist", "shift"] {
            assert!(responses.contains(&r), "{name}: {responses:?}");
            let (n, largest) = cells_of(&map, r);
            // every trial is in a cell (none infeasible here): 24 × 64
            // trials, or 64 robots × 24 targets
            assert_eq!(n, 24 * 64, "{name} {r}");
            // tens of arcseconds / micrometres at least, not zero
            assert!(largest > 10.0, "{name} {r}: {largest}");
        }
        // the map's cells pool back to the run's configuration
        let run = json_of(&["run", p, "--json", "-", "--threads", "2"]);
        let ab = run["configs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["label"] == "ab")
            .unwrap();
        for r in ["tilt", "twist"] {
            assert_eq!(
                map["overall"][r]["max"], ab["stats"][r]["max"],
                "{name} {r}"
            );
            assert_eq!(map["overall"][r]["n"], ab["stats"][r]["n"], "{name} {r}");
        }
    }
}

fn without_timing(path: &Path) -> Value {
    let mut v: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in ["seconds", "samples_per_second", "threads"] {
        o.remove(k);
    }
    v
}

#[test]
fn shards_of_a_calibrated_six_rod_study_merge_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let path = preset(d, "cal", CALIBRATED);
    let p = path.to_str().unwrap();
    deltatol()
        .args(["run", p, "-q", "--json"])
        .arg(d.join("one.json"))
        .arg("--csv")
        .arg(d.join("one.csv"))
        .assert()
        .code(predicates::ord::lt(2));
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
    states.rotate_left(1);
    deltatol()
        .arg("merge")
        .args(&states)
        .arg("--json")
        .arg(d.join("merged.json"))
        .arg("--csv")
        .arg(d.join("merged.csv"))
        .assert()
        .code(predicates::ord::lt(2));
    let one = without_timing(&d.join("one.json"));
    assert_eq!(one, without_timing(&d.join("merged.json")));
    assert_eq!(
        std::fs::read(d.join("one.csv")).unwrap(),
        std::fs::read(d.join("merged.csv")).unwrap()
    );
    // a calibrated six-rod report: twist and tilt on both sides
    let ab = &one["configs"][3];
    for side in ["stats", "uncalibrated"] {
        let tilt = ab[side]["tilt"]["max"].as_f64();
        assert!(tilt.is_some_and(|t| t > 10.0), "{side}: {}", ab[side]);
    }
}

/// Types `text` into the cell (Enter alone on a choice: it cycles).
fn edit(app: &mut App, field: Field, text: Option<&str>) {
    goto(app, field);
    let mut ev = vec![key(KeyCode::Enter)];
    if let Some(text) = text {
        ev.push(ctrl('u'));
        ev.extend(chars(text));
        ev.push(key(KeyCode::Enter));
    }
    feed(app, ev);
}

/// The refusal shown while the cell editor stays open (then closed).
fn refusal(app: &mut App) -> Option<String> {
    let e = match &app.mode {
        Mode::Edit { error, .. } => error.clone(),
        _ => None,
    };
    feed(app, vec![key(KeyCode::Esc)]);
    e
}

#[test]
fn the_setup_pane_shows_and_edits_the_model_the_spacing_and_the_pairs_parameters() {
    let geometry = |k| Field::Setting(StudyKey::Geometry(k), 0);
    let mut app = App::new(study(2), "fixture", true);
    let labels: Vec<String> = app.setup_rows().into_iter().map(|r| r.label).collect();
    for label in ["model", "rod_spacing"] {
        assert!(labels.iter().any(|l| l == label), "{labels:?}");
    }
    // a pair's parameter means nothing on the parallelogram: refused
    edit(&mut app, Field::FactorParam(0), Some("rod_mismatch[1]"));
    let e = refusal(&mut app).expect("refused");
    assert!(e.contains("six_rod"), "{e}");
    // six rods need the spacing: refused first (the message names it),
    // then set (one number, every chain) and switched
    edit(&mut app, geometry(GeometryKey::Model), None);
    assert_eq!(app.session.study.geometry.model(), Model::Parallelogram);
    let shown = app
        .message
        .as_ref()
        .map(|m| m.1.clone())
        .unwrap_or_default();
    assert!(shown.contains("geometry.rod_spacing"), "{shown}");
    edit(&mut app, geometry(GeometryKey::RodSpacing), Some("40"));
    assert_eq!(app.session.study.geometry.rod_spacing_mm, Some([40.0; 3]));
    edit(&mut app, geometry(GeometryKey::Model), None);
    assert_eq!(app.session.study.geometry.model(), Model::SixRod);
    // one chain's spacing, then a pair's parameters as factor and tolerance
    edit(
        &mut app,
        Field::Setting(StudyKey::Geometry(GeometryKey::RodSpacing), 2),
        Some("38.5"),
    );
    assert_eq!(
        app.session.study.geometry.rod_spacing_mm,
        Some([40.0, 40.0, 38.5])
    );
    edit(&mut app, Field::FactorParam(0), Some("rod_mismatch[1]"));
    assert_eq!(refusal(&mut app), None);
    assert_eq!(
        app.session.study.factors[0].param,
        Param::RodMismatch(Some(0))
    );
    edit(&mut app, Field::FactorParam(1), Some("rail_lean_radial[2]"));
    assert_eq!(
        app.session.study.factors[1].param,
        Param::RailLeanRadial(Some(1))
    );
    // a spacing whose pairs collide is refused naming the key (pair 1's
    // joints 79° from its centre line, pair 2's 44°: more than 120°)
    edit(&mut app, geometry(GeometryKey::RodSpacing), Some("200"));
    let e = refusal(&mut app).expect("refused");
    assert!(
        e.contains("geometry.rod_spacing") && e.contains("collide"),
        "{e}"
    );
    assert_eq!(
        app.session.study.geometry.rod_spacing_mm,
        Some([40.0, 40.0, 38.5])
    );
    // the probe's offset, once the study is calibrated
    let calibration = |k| Field::Setting(StudyKey::Calibration(k), 0);
    edit(&mut app, calibration(CalibrationKey::Method), None);
    assert!(app.session.study.calibrated().is_some());
    edit(
        &mut app,
        calibration(CalibrationKey::ProbeOffset),
        Some("-2.5"),
    );
    let offset = app
        .session
        .study
        .calibration
        .as_ref()
        .map(|c| c.probe_offset());
    assert_eq!(offset, Some([-2.5; 3]));
}

const PRICED: &str = r#"
[[factor]]
name = "m"
parameter = "rod_mismatch[1]"
low = 0.005
high = 0.1
cost = { a = 1.0, b = 0.02, k = 1.0 }

[[factor]]
name = "l1"
parameter = "link_length[1]"
low = 0.005
high = 0.1
cost = { a = 1.0, b = 0.02, k = 1.0 }

[[check]]
response = "tilt"
statistic = "p95"
max_arcsec = 150.0
"#;

#[test]
fn optimize_trades_a_priced_rod_mismatch_against_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        r#"name = "priced"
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
positions = 8
samples = 64
seed = 7
{PRICED}"#
    );
    let path = dir.path().join("priced.toml");
    std::fs::write(&path, text).unwrap();
    let answer = json_of(&["optimize", path.to_str().unwrap(), "--json", "-"]);
    let f = &answer["factors"];
    assert_eq!(f[0]["name"], "m");
    assert_eq!(f[1]["name"], "l1");
    // the tilt is the mismatch's: it is held inside its range by the
    // check, while the equal rods of pair 1 tilt nothing and go loosest
    let m = f[0]["half_width"].as_f64().unwrap();
    assert!(m > 0.005 && m < 0.1, "{f}");
    assert!(f[0]["at"].is_null(), "{f}");
    let l1 = f[1]["half_width"].as_f64().unwrap();
    assert!(l1 > 0.09 && l1 > 2.0 * m, "{f}");
    assert_eq!(answer["checks"][0]["binding"], true, "{answer}");
}
