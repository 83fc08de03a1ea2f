//! The explorer's map view against the marked configuration (`m`, then
//! `d` in the map): the marked configuration's map is a second background
//! map job, each cell shows Δ = the mapped configuration − the marked one
//! ± u(Δ), the very numbers `deltatol compare --map` reports for the same
//! two configurations, and unmarking clears it.

use crate::support;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crossterm::event::KeyCode;
use deltatol::mc::Engine;
use deltatol::study::{Statistic, Study};
use deltatol::tui::app::{App, Command, Overlay, Pane};
use deltatol::tui::event::Event;
use serde_json::Value;
use support::tui::{app_with_snapshot, chars, key, screen, study};

fn feed(app: &mut App, keys: &str) -> Vec<Command> {
    chars(keys)
        .into_iter()
        .flat_map(|e| app.update(e))
        .collect()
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

/// The explorer on a real run of the fixture study (8 configurations),
/// many positions so that most cells hold data.
fn explorer() -> (App, Study) {
    let mut s = study(3);
    s.monte_carlo.positions = 1200;
    s.monte_carlo.samples = 16;
    s.monte_carlo.until = None;
    let snap = Engine::new(Some(2))
        .expect("engine")
        .run(&s, &AtomicBool::new(false), &mut |_| {})
        .expect("run");
    (app_with_snapshot(s.clone(), snap), s)
}

/// Runs the map jobs among `commands` as the runtime would (the marked
/// one's too) and feeds their maps to `app`; the configurations mapped.
fn run_maps(app: &mut App, commands: &[Command]) -> Vec<(bool, usize)> {
    let mut done = Vec::new();
    for c in commands {
        let (marked, job, study, config, spec) = match c {
            Command::StartMap {
                job,
                study,
                config,
                spec,
            } => (false, job, study, config, spec),
            Command::StartMarkedMap {
                job,
                study,
                config,
                spec,
            } => (true, job, study, config, spec),
            _ => continue,
        };
        let mut events = Vec::new();
        Engine::new(Some(2))
            .unwrap()
            .map(study, *config, *spec, &AtomicBool::new(false), &mut |m| {
                events.push(Event::Map {
                    job: *job,
                    map: Arc::new(m.clone()),
                    summaries: Arc::new(m.summaries()),
                })
            })
            .unwrap();
        for e in events {
            let _ = app.update(e);
        }
        done.push((marked, *config));
    }
    done
}

/// `deltatol compare --map` of configurations `a` then `b` of `s`.
fn compare_map(s: &Study, a: &str, b: &str) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("s.toml");
    std::fs::write(&preset, deltatol::preset::to_toml(s, "fixture")).unwrap();
    let p = preset.to_str().unwrap();
    let out = assert_cmd::Command::cargo_bin("deltatol")
        .unwrap()
        .args(["compare", p, p, "--config", a, "--config", b, "--map"])
        .args(["--response", "et", "--statistic", "std", "--json", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A JSON number, or NaN for `null`.
fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn same(x: f64, y: f64) -> bool {
    x == y || (x.is_nan() && y.is_nan())
}

#[test]
fn the_map_shows_the_cells_delta_compare_map_reports_and_unmarking_clears_it() {
    let (mut app, s) = explorer();
    assert_eq!(app.session.statistic, Statistic::Std);
    // mark `a` (configuration 1), map `ac` (5)
    cursor_to(&mut app, 1);
    feed(&mut app, "m");
    cursor_to(&mut app, 5);
    let cmds = feed(&mut app, "M");
    assert_eq!(app.view.overlay, Some(Overlay::Map));
    assert_eq!(run_maps(&mut app, &cmds), vec![(false, 5)]);
    assert!(app.map_cell_delta(0).is_none(), "no Δ before d");
    let text = screen(&app, 120, 40);
    assert!(text.contains("d Δ vs a · Esc close"), "the hint: {text}");

    // d: the marked configuration's map is a job of its own
    let cmds = feed(&mut app, "d");
    assert!(app.view.map.delta);
    let (_, m) = app.message.clone().unwrap();
    assert!(m.contains("Δ = this configuration − a"), "{m}");
    assert!(
        !cmds.iter().any(|c| matches!(c, Command::StartMap { .. })),
        "the mapped configuration's map is kept: {cmds:?}"
    );
    let text = screen(&app, 120, 40);
    assert!(
        text.contains("mapping the marked configuration a"),
        "{text}"
    );
    assert_eq!(run_maps(&mut app, &cmds), vec![(true, 1)]);

    // every cell: the numbers of compare --map, to the bit
    let v = compare_map(&s, "a", "ac");
    let cells = v["map"]["cells"].as_array().unwrap();
    let grid = app.map.as_ref().unwrap().map.as_ref().unwrap().0.grid;
    assert_eq!(cells.len(), grid.cells());
    let mut beyond = 0;
    for (i, cell) in cells.iter().enumerate() {
        let d = app.map_cell_delta(i).expect("a Δ per cell");
        let at = grid.cell(i);
        assert_eq!(cell["ring"].as_u64(), Some(u64::from(at.ring)));
        assert_eq!(cell["sector"].as_u64(), Some(u64::from(at.sector)));
        assert_eq!(cell["layer"].as_u64(), Some(u64::from(at.layer)));
        for (what, json, ours) in [
            ("delta", &cell["delta"], d.delta.value),
            ("u_delta", &cell["u_delta"], d.delta.u),
            ("a", &cell["a"], d.a.value),
            ("b", &cell["b"], d.b.value),
        ] {
            assert!(
                same(num(json), ours),
                "cell {i} {what}: {json} against {ours}"
            );
        }
        assert_eq!(cell["significant"].as_bool(), Some(d.significant()));
        beyond += usize::from(d.significant());
    }
    assert_eq!(v["map"]["beyond_2u"].as_u64(), Some(beyond as u64));
    assert!(beyond > 0, "the factor c moves et's std somewhere");

    // on screen: what is shown, the cursor's Δ, the count; in ASCII too
    let text = screen(&app, 120, 40);
    let unit = deltatol::study::Response::Et.unit();
    assert!(
        text.contains(&format!("Δ vs a: et std of ac − a, {unit}")),
        "{text}"
    );
    assert!(
        text.contains(&format!("{beyond} of {} cells", grid.cells())),
        "{text}"
    );
    assert!(text.contains("Δ std ") && text.contains("(ac "), "{text}");
    let lower = cells
        .iter()
        .filter(|c| c["significant"] == true && num(&c["delta"]) < 0.0)
        .count();
    assert!(
        text.contains(&format!("({} higher, {lower} lower)", beyond - lower)),
        "{text}"
    );
    assert!(text.contains("=: within 2u"), "{text}");
    app.ascii = true;
    let ascii = screen(&app, 100, 32);
    app.ascii = false;
    assert!(ascii.is_ascii(), "{ascii}");
    assert!(ascii.contains("delta vs a"), "{ascii}");
    assert!(ascii.contains("+/-"), "{ascii}");

    // d again: the map itself, and the marked map kept for the next d
    let cmds = feed(&mut app, "d");
    assert!(cmds.is_empty(), "{cmds:?}");
    assert!(app.map_cell_delta(0).is_none());
    assert!(!screen(&app, 120, 40).contains("Map: Δ vs"));
    let cmds = feed(&mut app, "d");
    assert!(cmds.is_empty(), "the finished map of a is reused: {cmds:?}");
    assert!(app.map_cell_delta(0).is_some());

    // unmark (m on a in the configurations pane): the Δ is gone
    let _ = app.update(key(KeyCode::Esc));
    assert_eq!(app.view.overlay, None);
    cursor_to(&mut app, 1);
    feed(&mut app, "m");
    assert_eq!(app.view.configs.marked, None);
    assert!(!app.view.map.delta && app.marked_map.is_none());
    cursor_to(&mut app, 5);
    feed(&mut app, "M");
    assert!(app.map_cell_delta(0).is_none());
    assert!(!screen(&app, 120, 40).contains("Map: Δ vs"));
    feed(&mut app, "d");
    let (_, m) = app.message.clone().unwrap();
    assert!(m.contains("no configuration marked"), "{m}");
    assert!(!app.view.map.delta);
}

#[test]
fn leaving_the_map_stops_the_marked_map_job_that_runs() {
    let (mut app, _) = explorer();
    cursor_to(&mut app, 1);
    feed(&mut app, "m");
    cursor_to(&mut app, 5);
    let cmds = feed(&mut app, "M");
    run_maps(&mut app, &cmds);
    let cmds = feed(&mut app, "d");
    assert!(
        cmds.iter()
            .any(|c| matches!(c, Command::StartMarkedMap { config: 1, .. })),
        "{cmds:?}"
    );
    let cmds = app.update(key(KeyCode::Esc));
    assert!(
        cmds.iter().any(|c| matches!(c, Command::CancelMarkedMap)),
        "{cmds:?}"
    );
    assert!(app.marked_map.is_none());
}
