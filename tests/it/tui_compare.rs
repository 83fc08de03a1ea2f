//! The explorer's `m`: a marked configuration, each other one's Δ ± u
//! against it (the paired difference `deltatol compare` reports for the
//! same two configurations), the histogram overlaid, unmarking.

use crate::support;

use std::sync::atomic::AtomicBool;

use crossterm::event::KeyCode;
use deltatol::mc::Engine;
use deltatol::study::Statistic;
use deltatol::tui::app::{App, Pane};
use serde_json::Value;
use support::tui::{app_with_snapshot, chars, key, screen, study};

fn feed(app: &mut App, keys: &str) {
    for e in chars(keys) {
        let _ = app.update(e);
    }
}

/// Moves the configurations pane's cursor to the row of configuration `c`.
fn cursor_to(app: &mut App, c: usize) {
    app.view.focus = Pane::Configs;
    let _ = app.update(key(KeyCode::Home));
    while app.view.configs.selected() != Some(c) {
        let before = app.view.configs.cursor;
        let _ = app.update(key(KeyCode::Down));
        assert_ne!(
            app.view.configs.cursor, before,
            "configuration {c} not found"
        );
    }
}

/// The explorer on a real run of the fixture study (8 configurations).
fn explorer() -> (App, deltatol::study::Study) {
    let mut s = study(3);
    s.monte_carlo.positions = 96;
    s.monte_carlo.samples = 16;
    s.monte_carlo.until = None;
    let engine = Engine::new(Some(2)).expect("engine");
    let snap = engine
        .run(&s, &AtomicBool::new(false), &mut |_| {})
        .expect("run");
    (app_with_snapshot(s.clone(), snap), s)
}

#[test]
fn marked_rows_show_the_paired_difference_compare_reports() {
    let (mut app, s) = explorer();
    cursor_to(&mut app, 1);
    feed(&mut app, "m");
    assert_eq!(app.view.configs.marked, Some(1));
    let (_, m) = app.message.clone().unwrap();
    assert!(m.contains("marked a") && m.contains("paired"), "{m}");

    // against itself: exactly 0 ± 0
    let own = app.config_delta(1).expect("a delta");
    assert_eq!((own.delta.value, own.delta.u), (0.0, 0.0));

    // configuration 5 (`ac`) against the marked `a`: the value of the
    // difference of the two rows, and what `compare` says of them
    let d = app.config_delta(5).expect("a delta");
    assert_eq!(d.delta.value, app.config_value(5) - app.config_value(1));
    assert!(d.delta.u > 0.0 && d.delta.u.is_finite());
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("s.toml");
    std::fs::write(&preset, deltatol::preset::to_toml(&s, "fixture")).unwrap();
    let p = preset.to_str().unwrap();
    let out = assert_cmd::Command::cargo_bin("deltatol")
        .unwrap()
        .args(["compare", p, p, "--config", "a", "--config", "ac"])
        .args(["--response", "et", "--statistic", "std", "--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let row = &v["views"][0]["deltas"][0];
    assert_eq!(app.session.statistic, Statistic::Std);
    assert_eq!(row["delta"].as_f64().unwrap(), d.delta.value);
    assert_eq!(row["u_delta"].as_f64().unwrap(), d.delta.u);

    // on screen: the column, the marked row, the overlay
    cursor_to(&mut app, 5);
    let text = screen(&app, 120, 40);
    assert!(text.contains("Δ vs a"), "{text}");
    assert!(text.contains("marked"), "{text}");
    assert!(text.contains("x: marked a"), "{text}");

    // m on the marked row unmarks; elsewhere it moves the mark
    feed(&mut app, "m");
    assert_eq!(app.view.configs.marked, Some(5));
    feed(&mut app, "m");
    assert_eq!(app.view.configs.marked, None);
    assert!(app.config_delta(3).is_none());
    let text = screen(&app, 120, 40);
    assert!(!text.contains("Δ vs"), "{text}");
}

#[test]
fn m_before_a_run_says_to_run() {
    let mut app = App::new(study(2), "fixture", true);
    feed(&mut app, "m");
    assert_eq!(app.view.configs.marked, None);
    let (_, m) = app.message.clone().unwrap();
    assert!(m.contains("to run"), "{m}");
}
