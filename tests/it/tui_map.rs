//! The explorer's map view: opening it asks for the map of the
//! configuration under the cursor, maps arrive per round, the arrow keys
//! move the cell cursor, a new study or configuration asks for a new map
//! and closing a running one stops it; drawn at 80×24 and 120×40 (insta
//! snapshots), in colour, without colour and in ASCII.

use crate::support;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crossterm::event::KeyCode;
use deltatol::mc::Engine;
use deltatol::mc::map::{Cell, MapSpec, Robots};
use deltatol::study::{Response, Study};
use deltatol::tui::app::{App, Command, Overlay, Pane};
use deltatol::tui::event::Event;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::style::{Color, Modifier};
use support::tui::{app_with_snapshot, buffer_text, chars, key, snapshot, snapshot_event, study};

/// Two factors, many positions of few trials: a map with data in most cells.
fn map_study() -> Study {
    let mut s = study(2);
    s.monte_carlo.positions = 2000;
    s.monte_carlo.samples = 16;
    s
}

fn results_app() -> App {
    let s = map_study();
    let snap = snapshot(&s, 200, 4, 4);
    app_with_snapshot(s, snap)
}

/// The map events a `StartMap` among `commands` leads to, as the runtime
/// sends them (one per round), and the job's number.
fn map_events(commands: &[Command]) -> Option<(u64, Vec<Event>)> {
    commands.iter().find_map(|c| match c {
        Command::StartMap {
            job,
            study,
            config,
            spec,
        } => {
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
            Some((*job, events))
        }
        _ => None,
    })
}

fn press(app: &mut App, events: Vec<Event>) -> Vec<Command> {
    events.into_iter().flat_map(|e| app.update(e)).collect()
}

fn starts(commands: &[Command]) -> Vec<(usize, Arc<Study>)> {
    commands
        .iter()
        .filter_map(|c| match c {
            Command::StartMap { config, study, .. } => Some((*config, Arc::clone(study))),
            _ => None,
        })
        .collect()
}

/// The results app with the map view open on configuration `a` and its
/// map arrived.
fn mapped_app() -> App {
    let mut app = results_app();
    app.view.focus = Pane::Configs;
    press(&mut app, vec![key(KeyCode::Down)]);
    let cmds = press(&mut app, chars("M"));
    let (_, events) = map_events(&cmds).expect("a map job");
    press(&mut app, events);
    app
}

#[test]
fn opening_the_view_asks_for_the_map_and_the_arrows_move_the_cell_cursor() {
    let mut app = results_app();
    app.view.focus = Pane::Configs;
    press(&mut app, vec![key(KeyCode::Down)]);
    assert_eq!(app.view.configs.selected(), Some(1));
    let cmds = press(&mut app, chars("M"));
    assert_eq!(app.view.overlay, Some(Overlay::Map));
    let started = starts(&cmds);
    assert_eq!(started.len(), 1, "{cmds:?}");
    let results_study = Arc::clone(&app.session.results.as_ref().unwrap().snapshot.study);
    assert_eq!(started[0].0, 1, "the configuration under the cursor");
    assert!(
        Arc::ptr_eq(&started[0].1, &results_study),
        "of the results' study"
    );
    let (job, events) = map_events(&cmds).unwrap();
    assert!(events.len() > 1, "one map per round");
    // the first round's map arrives: the cursor follows the worst cell
    let mut events = events.into_iter();
    press(&mut app, vec![events.next().unwrap()]);
    let worst = |app: &App| {
        let (map, sums) = app.map.as_ref().unwrap().map.clone().unwrap();
        let r = map.response_index(app.view.response).unwrap();
        sums.worst(r, app.session.statistic)
            .map(|(c, _)| map.grid.cell(c))
    };
    // (a first round too thin for any u has no worst cell yet)
    if let Some(w) = worst(&app) {
        assert_eq!(app.view.map.cursor, w);
    }
    press(&mut app, events.collect());
    assert!(app.map.as_ref().unwrap().finished());
    assert_eq!(Some(app.view.map.cursor), worst(&app));

    // the arrows move on the screen (the top view: x to the right, y up),
    // whatever the angle; PgUp a layer up
    let at = |ring, sector, layer| Cell {
        ring,
        sector,
        layer,
    };
    app.view.map.cursor = at(1, 0, 1);
    press(&mut app, vec![key(KeyCode::Right)]);
    assert_eq!(app.view.map.cursor, at(2, 0, 1), "right of 0°..30°: out");
    assert!(!app.view.map.follow, "a moved cursor stays");
    press(&mut app, vec![key(KeyCode::Right), key(KeyCode::Right)]);
    assert_eq!(app.view.map.cursor, at(3, 0, 1), "stops at the rim");
    press(&mut app, vec![key(KeyCode::Down)]);
    assert_eq!(app.view.map.cursor, at(3, 11, 1), "down, below +x");
    // on the left half, Right goes in and Left out (by angle, Left went up)
    app.view.map.cursor = at(2, 6, 1);
    press(&mut app, vec![key(KeyCode::Right)]);
    assert_eq!(app.view.map.cursor, at(1, 6, 1));
    press(&mut app, vec![key(KeyCode::Left)]);
    assert_eq!(app.view.map.cursor, at(2, 6, 1));
    press(&mut app, vec![key(KeyCode::PageUp), key(KeyCode::PageUp)]);
    assert_eq!(app.view.map.cursor.layer, 3);
    press(&mut app, vec![key(KeyCode::PageDown)]);
    assert_eq!(app.view.map.cursor, at(2, 6, 2));
    // the configurations' cursor did not move
    assert_eq!(app.view.configs.selected(), Some(1));

    // another response or statistic: the same map (every response is in it)
    let cmds = press(&mut app, chars("]s"));
    assert!(starts(&cmds).is_empty(), "{cmds:?}");
    assert_eq!(app.view.response, Response::Roll);
    assert_eq!(app.map.as_ref().unwrap().job, job);

    // closing keeps a finished map; reopening on the same one asks nothing
    let cmds = press(&mut app, vec![key(KeyCode::Esc)]);
    assert_eq!(app.view.overlay, None);
    assert!(
        cmds.iter().all(|c| !matches!(c, Command::CancelMap)),
        "{cmds:?}"
    );
    let cmds = press(&mut app, chars("M"));
    assert!(starts(&cmds).is_empty(), "{cmds:?}");
    // M closes it too; another configuration asks for its map
    press(&mut app, chars("M"));
    assert_eq!(app.view.overlay, None);
    press(&mut app, vec![key(KeyCode::Down)]);
    let cmds = press(&mut app, chars("M"));
    assert_eq!(starts(&cmds).first().map(|s| s.0), Some(2));
    let new_job = app.map.as_ref().unwrap().job;
    assert!(new_job > job);
    assert!(
        app.view.map.follow,
        "a new map's cursor follows its worst cell"
    );
    // a late map of the old job is ignored
    let (_, old) = map_events(&[Command::StartMap {
        job,
        study: Arc::clone(&results_study),
        config: 1,
        spec: MapSpec::default(),
    }])
    .unwrap();
    press(&mut app, old);
    assert!(app.map.as_ref().unwrap().map.is_none());
    // closing a running job stops it
    let cmds = press(&mut app, vec![key(KeyCode::Esc)]);
    assert!(
        cmds.iter().any(|c| matches!(c, Command::CancelMap)),
        "{cmds:?}"
    );
    assert!(app.map.is_none());
    // and so does another view taking its place
    let cmds = press(&mut app, chars("M"));
    assert_eq!(starts(&cmds).len(), 1);
    let cmds = press(&mut app, chars("C"));
    assert_eq!(app.view.overlay, Some(Overlay::Checks));
    assert!(
        cmds.iter().any(|c| matches!(c, Command::CancelMap)),
        "{cmds:?}"
    );
}

#[test]
fn new_results_of_another_study_ask_for_a_new_map() {
    let mut app = mapped_app();
    let job = app.map.as_ref().unwrap().job;
    // another round of the same run: the same study, no new map
    let s = app.session.study.clone();
    let generation = app.session.generation;
    let cmds = press(
        &mut app,
        vec![snapshot_event(generation, snapshot(&s, 300, 4, 4))],
    );
    assert!(starts(&cmds).is_empty(), "{cmds:?}");
    assert_eq!(app.map.as_ref().unwrap().job, job);
    // a run of other settings: its first snapshot asks for the new study's map
    let mut other = s.clone();
    other.monte_carlo.seed = 7;
    app.session.study = other.clone();
    let cmds = press(&mut app, chars("r"));
    assert!(
        starts(&cmds).is_empty(),
        "the map waits for the new results"
    );
    let generation = app.session.generation;
    let cmds = press(
        &mut app,
        vec![snapshot_event(generation, snapshot(&other, 200, 1, 4))],
    );
    let started = starts(&cmds);
    assert_eq!(started.len(), 1, "{cmds:?}");
    assert_eq!(started[0].1.monte_carlo.seed, 7);
}

#[test]
fn before_any_run_the_view_says_what_to_do() {
    let mut app = App::new(map_study(), "fixture", true);
    let cmds = press(&mut app, chars("M"));
    assert!(starts(&cmds).is_empty());
    let s = screen(&app, 80, 24);
    assert!(s.contains("Map: et std"), "{s}");
    assert!(s.contains("no results yet: r runs the study"), "{s}");
}

fn terminal(app: &App, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, app)).unwrap();
    t
}

fn screen(app: &App, w: u16, h: u16) -> String {
    buffer_text(terminal(app, w, h).backend().buffer())
}

#[test]
fn map_view_80x24() {
    let app = mapped_app();
    let s = screen(&app, 80, 24);
    for want in [
        "Map: et std, um, configuration a",
        "top: x→ y↑, all z",
        "side: r 0–80 mm →",
        "towers 1 2 3",
        "top |std|: · ",
        "cursor r ",
        "←↑↓→ move · PgUp PgDn layer",
    ] {
        assert!(s.contains(want), "{want:?} in\n{s}");
    }
    for tower in ['1', '2', '3'] {
        assert!(s.contains(tower), "{s}");
    }
    // "blank: none" read as "no blank cells": the blank ones are counted
    let words = support::tui::pane_words(&s, "Map: et std").join(" ");
    assert!(
        words.contains("192 cells: 0 blank (no position), 3 thin (no u)"),
        "{words}"
    );
    assert!(s.contains('█') && s.contains('░'), "{s}");
    insta::assert_snapshot!("map_view_80x24", s);
    // a plain terminal: the same view, its meaning kept in ASCII
    let mut app = app;
    app.ascii = true;
    let a = screen(&app, 80, 24);
    assert!(a.is_ascii(), "{a}");
    for want in ["top: x-> y^, all z", "side: r 0-80 mm ->", " ; "] {
        assert!(a.contains(want), "{want:?} in\n{a}");
    }
    insta::assert_snapshot!("map_view_ascii_80x24", a);
}

#[test]
fn map_view_120x40() {
    let mut app = mapped_app();
    press(&mut app, chars("]"));
    let s = screen(&app, 120, 40);
    assert!(s.contains("Map: roll std, arcsec"), "{s}");
    assert!(s.contains("worst cell r "), "{s}");
    // the worst cell's value with its Monte Carlo uncertainty
    let worst = s.lines().find(|l| l.contains("worst cell r ")).unwrap();
    assert!(worst.contains(" ± "), "{worst}");
    assert!(s.contains("its column (all z)"), "{s}");
    insta::assert_snapshot!("map_view_120x40", s);
}

#[test]
fn the_ramp_is_coloured_with_named_colours_and_drawn_in_characters_without() {
    let mut app = mapped_app();
    // no colour: the characters carry the steps, reverse the cursor
    let t = terminal(&app, 100, 32);
    let buffer = t.backend().buffer();
    assert!(buffer.content.iter().all(|c| c.fg == Color::Reset));
    assert!(
        buffer
            .content
            .iter()
            .any(|c| c.modifier.contains(Modifier::REVERSED) && c.symbol() != " "),
        "the cursor's cells"
    );
    // colour: each step its colour, only named ones
    app.no_color = false;
    let t = terminal(&app, 100, 32);
    let buffer = t.backend().buffer();
    for (symbol, colour) in [
        ("·", Color::Blue),
        ("░", Color::Cyan),
        ("▒", Color::Green),
        ("▓", Color::Yellow),
        ("█", Color::Red),
    ] {
        assert!(
            buffer
                .content
                .iter()
                .any(|c| c.symbol() == symbol && c.fg == colour),
            "{symbol} in {colour:?}"
        );
    }
    // a plain terminal: ASCII only, the ramp in `.:+*#`
    app.ascii = true;
    let s = screen(&app, 100, 32);
    assert!(s.is_ascii(), "{s}");
    assert!(s.contains('#') && s.contains(':'), "{s}");
    assert!(s.contains("theta ") && s.contains(" deg"), "{s}");
    assert!(!s.contains("theta )"), "{s}");
}

#[test]
fn the_runtime_makes_the_map_beside_the_run() {
    use deltatol::tui::runtime::Runtime;
    use std::time::{Duration, Instant};
    let (tx, rx) = std::sync::mpsc::channel();
    let mut rt = Runtime::with_threads(tx, Some(2));
    let mut app = App::new(map_study(), "fixture", true);
    let feed = |app: &mut App, rt: &mut Runtime, e: Event| {
        for c in app.update(e) {
            rt.execute(c);
        }
    };
    // run, and open the map at once: it is made while the run goes on
    feed(&mut app, &mut rt, chars("r").remove(0));
    let deadline = Instant::now() + Duration::from_secs(60);
    while app.session.results.is_none() {
        let e = rx.recv_timeout(Duration::from_secs(60)).unwrap();
        feed(&mut app, &mut rt, e);
    }
    feed(&mut app, &mut rt, chars("M").remove(0));
    let job = app.map.as_ref().expect("a map job").job;
    while !app.map.as_ref().is_some_and(|j| j.finished())
        || app.session.run != deltatol::tui::app::RunStatus::Finished
    {
        assert!(Instant::now() < deadline, "timed out");
        let e = rx.recv_timeout(Duration::from_secs(60)).unwrap();
        feed(&mut app, &mut rt, e);
    }
    let j = app.map.as_ref().unwrap();
    assert!(j.error.is_none(), "{:?}", j.error);
    let (map, _) = j.map.as_ref().unwrap();
    // the study did not change: the same job, and its map is the run's
    assert_eq!(j.job, job);
    let table = &app.session.results.as_ref().unwrap().snapshot.table;
    let config = j.config;
    let r = map.response_index(Response::Et).unwrap();
    let pooled = map.moments_of(0..map.grid.cells(), r);
    assert_eq!(pooled.n, table.moments_pooled(config, r).n);
    assert_eq!(pooled.max, table.moments_pooled(config, r).max);
}

#[test]
fn a_calibrated_runs_map_shows_whichever_robots_the_panes_show() {
    let mut s = deltatol::preset::load("calibrated").unwrap();
    s.monte_carlo.samples = 200;
    s.monte_carlo.positions = 40;
    let snap = Engine::new(Some(2))
        .unwrap()
        .run(&s, &AtomicBool::new(false), &mut |_| {})
        .unwrap();
    let mut app = app_with_snapshot(s, snap);
    let cmds = press(&mut app, chars("M"));
    let (_, events) = map_events(&cmds).expect("a map job");
    press(&mut app, events);
    let shown = |app: &App| {
        let (map, sums) = app.map.as_ref().unwrap().map.clone().unwrap();
        let u = app.session.uncalibrated;
        let (map, sums) = (map.shown(u).clone(), sums.shown(u).clone());
        let r = map.response_index(app.view.response).unwrap();
        let worst = sums.worst(r, app.session.statistic).unwrap();
        (map.robots, map.grid.cell(worst.0), worst.1)
    };
    let calibrated = shown(&app);
    assert_eq!(calibrated.0, Some(Robots::Calibrated));
    assert_eq!(
        app.view.map.cursor, calibrated.1,
        "the cursor on the worst cell"
    );
    let s = screen(&app, 100, 32);
    assert!(s.contains("configuration (1), calibrated"), "{s}");

    // u: the panes and the map show the same robots uncalibrated, no new map
    let cmds = press(&mut app, chars("u"));
    assert!(app.session.uncalibrated);
    assert!(starts(&cmds).is_empty(), "{cmds:?}");
    assert_eq!(app.view.overlay, Some(Overlay::Map), "the view stays open");
    let uncalibrated = shown(&app);
    assert_eq!(uncalibrated.0, Some(Robots::Uncalibrated));
    assert_ne!(calibrated.2, uncalibrated.2, "another worst value");
    assert_eq!(app.view.map.cursor, uncalibrated.1, "the cursor follows");
    let s2 = screen(&app, 100, 32);
    assert!(s2.contains("configuration (1), uncalibrated"), "{s2}");
    assert_ne!(s, s2);
    press(&mut app, chars("u"));
    // (the message line says which is shown)
    let view = |s: &str| s.lines().take(30).collect::<Vec<_>>().join("\n");
    assert_eq!(view(&screen(&app, 100, 32)), view(&s), "and back");
    assert!(screen(&app, 100, 32).contains("showing the robots calibrated"));
}

#[test]
fn with_until_the_map_waits_for_the_run_and_follows_its_stop() {
    use deltatol::study::{Statistic, Until};
    let mut s = map_study();
    s.monte_carlo.until = Some(Until {
        response: Response::Et,
        statistic: Statistic::Mean,
        tolerance_um: Some(5.0),
        tolerance_arcsec: None,
    });
    // round 2 of 4 of a run that `until` may stop anywhere: no map yet
    let mut app = app_with_snapshot(s.clone(), snapshot(&s, 200, 2, 4));
    app.view.focus = Pane::Configs;
    let cmds = press(&mut app, chars("M"));
    assert!(starts(&cmds).is_empty(), "{cmds:?}");
    let text = screen(&app, 80, 24);
    assert!(text.contains("waiting for the run"), "{text}");
    // `until` stops it after round 3: the map is of the positions done
    let mut stopped = snapshot(&s, 300, 3, 4);
    stopped.state = deltatol::mc::RunState::Done;
    let generation = app.session.generation;
    let cmds = press(&mut app, vec![snapshot_event(generation, stopped)]);
    let started = starts(&cmds);
    assert_eq!(started.len(), 1, "{cmds:?}");
    let mapped = &started[0].1;
    assert_eq!(mapped.monte_carlo.positions, 3, "the positions done");
    assert_eq!(mapped.monte_carlo.samples, s.monte_carlo.samples);
    assert!(mapped.monte_carlo.until.is_none());
    // another snapshot of the same stop asks for no new map
    let mut again = snapshot(&s, 300, 3, 4);
    again.state = deltatol::mc::RunState::Done;
    let cmds = press(&mut app, vec![snapshot_event(generation, again)]);
    assert!(starts(&cmds).is_empty(), "{cmds:?}");
}

#[test]
fn a_thin_cell_says_so_and_is_never_the_worst() {
    let mut app = mapped_app();
    let (map, sums) = app.map.as_ref().unwrap().map.clone().unwrap();
    let r = map.response_index(app.view.response).unwrap();
    let cells = map.grid.cells();
    let thin: Vec<usize> = (0..cells)
        .filter(|&c| sums.cell(c, r).n > 0 && !sums.has_u(c, r))
        .collect();
    assert_eq!(thin.len(), 3, "the fixture's thin cells");
    let (worst, _) = sums.worst(r, app.session.statistic).unwrap();
    assert!(sums.has_u(worst, r), "the worst cell has a u");
    // a thin cell's |std| may exceed the worst's: it is still not ranked
    assert_eq!(app.view.map.cursor, map.grid.cell(worst));
    app.view.map.cursor = map.grid.cell(thin[0]);
    let s = screen(&app, 100, 32);
    let words = support::tui::pane_words(&s, "Map: et std").join(" ");
    assert!(words.contains("thin (no u): n "), "{words}");
    app.view.map.cursor = map.grid.cell(worst);
    let s = screen(&app, 100, 32);
    let words = support::tui::pane_words(&s, "Map: et std").join(" ");
    assert!(!words.contains("thin (no u): n "), "{words}");
}
