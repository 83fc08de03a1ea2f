//! The explorer with the real runtime and engine: edit → run → snapshots
//! arrive on the channel → choose → export → the exported file, run headless
//! with `mc::Engine::run`, reproduces the statistics the explorer showed for
//! that configuration. Also the main loop on a `TestBackend`.

use crate::support;

use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

use crate::support::tui::{press, until};
use crossterm::event::KeyCode;
use deltatol::mc::Engine;
use deltatol::tui::app::{App, Mode, Pane, RunStatus};
use deltatol::tui::runtime::Runtime;
use deltatol::tui::setup_fields::Field;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use support::tui::{buffer_text, chars, ctrl, key, study};

/// How long a run of the test studies may take on a debug build.
const WITHIN: std::time::Duration = std::time::Duration::from_secs(60);

fn small_study() -> deltatol::study::Study {
    let mut s = study(3);
    s.monte_carlo.positions = 8;
    s.monte_carlo.samples = 50;
    s
}

#[test]
fn edit_run_export_and_the_export_reproduces_the_statistics() {
    let (tx, rx) = mpsc::channel();
    let mut rt = Runtime::with_threads(tx, Some(2));
    let mut app = App::new(small_study(), "fixture", true);

    // Edit the seed (valid), then run.
    let row = app
        .setup_rows()
        .iter()
        .position(|r| r.cells.contains(&Field::Seed))
        .unwrap();
    app.view.setup.row = row;
    let mut ev = vec![key(KeyCode::Enter), ctrl('u')];
    ev.extend(chars("42"));
    ev.push(key(KeyCode::Enter));
    ev.extend(chars("r"));
    press(&mut app, &mut rt, ev);
    assert_eq!(app.session.study.monte_carlo.seed, 42);
    assert_eq!(app.session.run, RunStatus::Running);
    until(&mut app, &mut rt, &rx, WITHIN, |a| {
        a.session.run == RunStatus::Finished
    });
    assert!(
        app.session.run_error.is_none(),
        "{:?}",
        app.session.run_error
    );
    let res = app.session.results.clone().unwrap();
    assert!(!app.session.stale());
    assert!(
        !res.snapshot.analysis.is_empty(),
        "the engine attaches the analysis"
    );

    // Choose configuration 5 (ac) and export it.
    app.view.focus = Pane::Configs;
    press(&mut app, &mut rt, vec![key(KeyCode::Down); 5]);
    let chosen = app.view.configs.selected().unwrap();
    assert_eq!(chosen, 5);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ac.toml");
    let mut ev = chars("ce");
    ev.push(ctrl('u'));
    ev.extend(chars(path.to_str().unwrap()));
    ev.push(key(KeyCode::Enter));
    press(&mut app, &mut rt, ev);
    until(&mut app, &mut rt, &rx, WITHIN, |a| {
        a.message
            .as_ref()
            .is_some_and(|(_, m)| m.contains("exported"))
    });

    let loaded = deltatol::preset::load(path.to_str().unwrap()).unwrap();
    assert!(loaded.factors.is_empty());
    assert_eq!(loaded.monte_carlo.seed, 42);
    let cancel = AtomicBool::new(false);
    let last = Engine::new(None)
        .unwrap()
        .run(&loaded, &cancel, &mut |_| {})
        .unwrap();
    for (r, resp) in res.snapshot.table.responses.iter().enumerate() {
        let shown = res.digest.summary(chosen, r).unwrap();
        let again = last
            .table
            .summary(0, last.table.response_index(*resp).unwrap());
        assert_eq!(shown.n, again.n, "{resp}");
        assert_eq!(shown.mean, again.mean, "{resp}");
        assert_eq!(shown.std, again.std, "{resp}");
        assert_eq!(shown.p95, again.p95, "{resp}");
    }

    // `s` re-analyses off the UI thread and the result comes back.
    press(&mut app, &mut rt, chars("s"));
    until(&mut app, &mut rt, &rx, WITHIN, |a| {
        a.session.analysis().is_some_and(|(_, p)| !p)
    });
    assert_eq!(app.session.analysis().unwrap().0[0].statistic, "mean");
}

#[test]
fn editing_during_a_run_restarts_it_and_old_snapshots_are_ignored() {
    let (tx, rx) = mpsc::channel();
    let mut rt = Runtime::with_threads(tx, Some(1));
    let mut s = small_study();
    // many rounds (a study of up to 2^14 trials per configuration is one)
    s.monte_carlo.positions = 2000;
    let mut app = App::new(s, "fixture", true);
    press(&mut app, &mut rt, chars("r"));
    until(&mut app, &mut rt, &rx, WITHIN, |a| {
        a.session.results.is_some()
    });
    assert_eq!(app.session.generation, 1);
    // Edit the positions while running: generation 2.
    app.view.setup.row = app
        .setup_rows()
        .iter()
        .position(|r| r.cells.contains(&Field::Positions))
        .unwrap();
    let mut ev = vec![key(KeyCode::Enter), ctrl('u')];
    ev.extend(chars("16"));
    ev.push(key(KeyCode::Enter));
    press(&mut app, &mut rt, ev);
    assert_eq!(app.session.generation, 2);
    assert!(app.session.stale());
    until(&mut app, &mut rt, &rx, WITHIN, |a| {
        a.session.run == RunStatus::Finished && a.session.results_generation == 2
    });
    assert!(!app.session.stale());
    assert_eq!(
        app.session
            .results
            .unwrap()
            .snapshot
            .study
            .monte_carlo
            .positions,
        16
    );
}

#[test]
fn main_loop_draws_runs_and_quits_on_a_test_backend() {
    let (tx, rx) = mpsc::channel();
    let mut rt = Runtime::with_threads(tx.clone(), Some(1));
    let mut app = App::new(small_study(), "fixture", true);
    let mut term = Terminal::new(TestBackend::new(100, 32)).unwrap();
    // r, then q once the run is done: sent from another thread.
    let keys = std::thread::spawn(move || {
        tx.send(key(KeyCode::Char('r'))).unwrap();
        std::thread::sleep(Duration::from_secs(3));
        tx.send(key(KeyCode::Char('q'))).unwrap();
    });
    deltatol::tui::run_loop(&mut term, &mut app, &rx, |c| rt.execute(c)).unwrap();
    keys.join().unwrap();
    assert!(app.quit);
    assert_eq!(app.mode, Mode::Normal);
    let s = buffer_text(term.backend().buffer());
    assert!(s.contains("Pareto: et std"), "{s}");
    assert!(s.contains('█'), "bars drawn: {s}");
}

/// Issue 26 item 6: alpha and a check's limit edited after a run re-analyse
/// the results in memory (no new run), and what the explorer then shows is
/// what a run of the edited study gives: the same analysis and verdicts.
#[test]
fn alpha_and_a_limit_edited_after_a_run_read_as_a_run_of_the_edited_study() {
    let (tx, rx) = mpsc::channel();
    let mut rt = Runtime::with_threads(tx, Some(2));
    let mut app = App::new(small_study(), "fixture", true);
    press(&mut app, &mut rt, chars("r"));
    until(&mut app, &mut rt, &rx, WITHIN, |a| {
        a.session.run == RunStatus::Finished
    });
    let generation = app.session.generation;
    let before = app.session.results.clone().unwrap();
    // alpha 0.2 in the analysis view, check 1's limit at the median et std
    let mut ev = chars("A");
    ev.extend([key(KeyCode::Enter), ctrl('u')]);
    ev.extend(chars("0.2"));
    ev.extend([key(KeyCode::Enter), key(KeyCode::Esc)]);
    press(&mut app, &mut rt, ev);
    let et = before
        .snapshot
        .table
        .response_index(deltatol::study::Response::Et)
        .unwrap();
    let mut stds: Vec<f64> = (0..before.digest.configs)
        .map(|c| before.digest.summary(c, et).unwrap().std)
        .collect();
    stds.sort_by(f64::total_cmp);
    let limit = deltatol::report::number::sig(stds[stds.len() / 2]);
    let mut ev = chars("C");
    ev.extend([key(KeyCode::Right), key(KeyCode::Right)]);
    ev.extend([key(KeyCode::Enter), ctrl('u')]);
    ev.extend(chars(&limit));
    ev.extend([key(KeyCode::Enter), key(KeyCode::Esc)]);
    press(&mut app, &mut rt, ev);
    assert_eq!(app.session.generation, generation, "no new run");
    assert_eq!(app.session.run, RunStatus::Finished);
    assert!(!app.session.stale());
    let shown = app.session.results.clone().unwrap();
    assert!(std::sync::Arc::ptr_eq(
        &shown.snapshot.table,
        &before.snapshot.table
    ));

    let edited = app.session.study.clone();
    assert_eq!(edited.analysis.alpha, 0.2);
    let cancel = AtomicBool::new(false);
    let run = Engine::new(None)
        .unwrap()
        .run(&edited, &cancel, &mut |_| {})
        .unwrap();
    assert_eq!(
        shown.snapshot.analysis, run.analysis,
        "the edited run's analysis"
    );
    let digest = deltatol::tui::digest::Digest::of(&run);
    assert_eq!(shown.digest.pass, digest.pass, "the edited run's verdicts");
    assert_eq!(shown.digest.check_pass, digest.check_pass);
    let fails = digest
        .pass
        .iter()
        .filter(|v| v.is_some_and(|v| !v.passes()));
    assert!(fails.count() > 0, "the new limit fails some configurations");
}
