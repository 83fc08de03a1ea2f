//! Re-analysis without a rerun (issue 26 item 6): alpha, pool_order and
//! the checks only read the results, so an edit of them re-analyses the
//! results in memory at once. No run starts or restarts, the results are
//! not stale, and every pane shows the one verdict of the edited checks.

use crate::support;

use crate::support::tui::feed;
use crossterm::event::KeyCode;
use deltatol::mc::analyze::analyze_table;
use deltatol::study::Statistic;
use deltatol::tui::app::{App, Command, Pane};
use deltatol::tui::event::Event;
use deltatol::tui::setup_fields::Field;
use support::tui::{app_with_results, chars, ctrl, key, screen, snapshot, snapshot_event, study};

fn runs(cmds: &[Command]) -> usize {
    cmds.iter()
        .filter(|c| matches!(c, Command::StartRun { .. } | Command::CancelRun))
        .count()
}

/// In the analysis view (`A`): the setting `right` steps right of alpha
/// set to `text`.
fn edit_analysis(app: &mut App, right: usize, text: &str) -> Vec<Command> {
    let mut ev = chars("A");
    ev.extend(vec![key(KeyCode::Right); right]);
    ev.extend([key(KeyCode::Enter), ctrl('u')]);
    ev.extend(chars(text));
    ev.extend([key(KeyCode::Enter), key(KeyCode::Esc)]);
    feed(app, ev)
}

/// In the checks view (`C`): check 1's limit set to `text`.
fn edit_limit(app: &mut App, text: &str) -> Vec<Command> {
    let mut ev = vec![key(KeyCode::Esc)];
    ev.extend(chars("C"));
    ev.extend([key(KeyCode::Right), key(KeyCode::Right)]);
    ev.extend([key(KeyCode::Enter), ctrl('u')]);
    ev.extend(chars(text));
    ev.push(key(KeyCode::Enter));
    feed(app, ev)
}

/// The analysis the engine would attach to a run of the edited study.
fn analysis_of_the_edited(app: &App) -> Vec<deltatol::analysis::Analysis> {
    let r = app.session.results.as_ref().unwrap();
    let s = &app.session.study;
    analyze_table(s, &r.snapshot.table, s.analysis.statistic).unwrap()
}

#[test]
fn alpha_and_pool_order_reanalyse_the_results_at_once_without_a_run() {
    let mut app = app_with_results(study(4), 4, 4);
    let table = app.session.results.as_ref().unwrap().snapshot.table.clone();
    let cmds = edit_analysis(&mut app, 0, "0.01");
    assert_eq!(app.session.study.analysis.alpha, 0.01);
    assert_eq!(runs(&cmds), 0, "no Monte Carlo run: {cmds:?}");
    assert!(!app.session.stale(), "the results are of the edited study");
    let r = app.session.results.clone().unwrap();
    assert!(
        std::sync::Arc::ptr_eq(&r.snapshot.table, &table),
        "same table"
    );
    assert_eq!(r.snapshot.study.analysis.alpha, 0.01);
    assert_eq!(r.snapshot.analysis, analysis_of_the_edited(&app));
    assert_eq!(r.snapshot.analysis[0].alpha, 0.01);
    let said = app.message.clone().unwrap().1;
    assert!(said.contains("re-analysed, no new run"), "{said}");

    let cmds = edit_analysis(&mut app, 1, "2");
    assert_eq!(app.session.study.analysis.pool_order, 2);
    assert_eq!(runs(&cmds), 0, "{cmds:?}");
    assert!(!app.session.stale());
    let r = app.session.results.clone().unwrap();
    assert_eq!(r.snapshot.analysis, analysis_of_the_edited(&app));
    assert!(
        r.snapshot.analysis[0].error_term.contains("order ≥ 2"),
        "{}",
        r.snapshot.analysis[0].error_term
    );
    // undo is an edit like another: re-analysed back, still no run
    let cmds = feed(&mut app, chars("zz"));
    assert_eq!(runs(&cmds), 0, "{cmds:?}");
    assert!(!app.session.stale());
    assert_eq!(
        app.session.results.as_ref().unwrap().snapshot.analysis,
        analysis_of_the_edited(&app)
    );
    assert_eq!(
        app.session.results.as_ref().unwrap().snapshot.analysis[0].alpha,
        0.05
    );
}

#[test]
fn a_check_edit_changes_the_verdict_of_every_pane_at_once() {
    let mut app = app_with_results(study(3), 4, 4);
    let n = app.session.results.as_ref().unwrap().digest.configs;
    let passing = |app: &App| {
        let d = &app.session.results.as_ref().unwrap().digest;
        d.pass
            .iter()
            .filter(|v| v.is_some_and(|v| v.passes()))
            .count()
    };
    // every configuration passes 100; about half pass the median of et std
    let et = &app.session.results.as_ref().unwrap().snapshot.table;
    let et = et.response_index(deltatol::study::Response::Et).unwrap();
    let mut values: Vec<f64> = (0..n)
        .map(|c| {
            let d = &app.session.results.as_ref().unwrap().digest;
            d.summary(c, et).unwrap().get(Statistic::Std)
        })
        .collect();
    values.sort_by(f64::total_cmp);
    let cmds = edit_limit(&mut app, "100");
    assert_eq!(runs(&cmds), 0, "{cmds:?}");
    assert_eq!(passing(&app), n);
    let limit = (values[n / 2 - 1] + values[n / 2]) / 2.0;
    let cmds = edit_limit(&mut app, &format!("{limit}"));
    assert_eq!(runs(&cmds), 0, "{cmds:?}");
    assert!(!app.session.stale());
    assert_eq!(
        passing(&app),
        n / 2,
        "the table's verdicts follow the limit"
    );
    // the checks view counts the same verdicts
    let s = screen(&app, 120, 40);
    assert!(s.contains(&format!("{} of {n}", n / 2)), "{s}");
    assert!(!s.contains("stale"), "{s}");
    // and the configurations pane shows them: as many pass as the view says
    feed(&mut app, vec![key(KeyCode::Esc)]);
    let s = screen(&app, 120, 40);
    let words = support::tui::pane_words(&s, "Configurations");
    assert_eq!(words.iter().filter(|w| *w == "pass").count(), n / 2, "{s}");
}

#[test]
fn during_a_run_an_analysis_edit_keeps_the_run_and_reanalyses_each_snapshot() {
    let mut app = app_with_results(study(3), 1, 4);
    assert!(app.session.running());
    let generation = app.session.generation;
    let cmds = edit_analysis(&mut app, 0, "0.2");
    assert_eq!(runs(&cmds), 0, "the run goes on: {cmds:?}");
    assert_eq!(app.session.generation, generation);
    assert!(!app.session.stale());
    let cmds = edit_limit(&mut app, "9");
    assert_eq!(runs(&cmds), 0, "{cmds:?}");
    // the run's next snapshot carries its own (old) settings: shown under
    // the edited ones
    let old = snapshot(&study(3), 200, 2, 4);
    assert_eq!(old.study.analysis.alpha, 0.05);
    feed(&mut app, vec![snapshot_event(generation, old)]);
    let r = app.session.results.clone().unwrap();
    assert_eq!(r.snapshot.round, 2);
    assert!(!app.session.stale());
    assert_eq!(r.snapshot.study.analysis.alpha, 0.2);
    assert_eq!(r.snapshot.study.checks[0].limit, 9.0);
    assert_eq!(r.snapshot.analysis, analysis_of_the_edited(&app));
    // an edit the run does depend on still restarts it
    feed(&mut app, vec![key(KeyCode::Esc)]);
    let rows = app.setup_rows();
    app.view.focus = Pane::Setup;
    app.view.setup.row = rows
        .iter()
        .position(|r| r.cells.contains(&Field::FactorLow(0)))
        .unwrap();
    app.view.setup.col = 2;
    let mut ev = vec![key(KeyCode::Enter), ctrl('u')];
    ev.extend(chars("0.02"));
    ev.push(key(KeyCode::Enter));
    let cmds = feed(&mut app, ev);
    assert_eq!(app.session.study.factors[0].low, 0.02);
    assert_eq!(
        runs(&cmds),
        2,
        "a factor's level: cancel and restart {cmds:?}"
    );
}

#[test]
fn a_reanalysis_of_older_analysis_settings_is_not_shown() {
    let mut app = app_with_results(study(3), 4, 4);
    let cmds = feed(&mut app, chars("s"));
    let Some(Command::Analyze {
        generation,
        round,
        table,
        statistic,
        ..
    }) = cmds.into_iter().next()
    else {
        panic!("an analysis on mean");
    };
    edit_analysis(&mut app, 0, "0.01");
    // the analysis asked before the edit comes back: of alpha 0.05
    let cmds = app.update(Event::Analysis {
        generation,
        round,
        statistic,
        result: Ok(support::tui::analysis_of(&study(3), &table, statistic)),
    });
    let (_, pending) = app.session.analysis().unwrap();
    assert!(pending, "not the edited settings' analysis");
    let again = cmds.iter().find_map(|c| match c {
        Command::Analyze { study, .. } => Some(study.analysis.alpha),
        _ => None,
    });
    assert_eq!(again, Some(0.01), "asked again with the edited alpha");
}
