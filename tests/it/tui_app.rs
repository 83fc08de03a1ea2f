//! The explorer's state machine driven by key sequences (no terminal, no
//! threads): inline validation, stale results and restarts, re-analysis
//! requests, choosing and exporting, overwrite and quit confirmations.

use crate::support;

use crate::support::tui::{feed, goto};
use crossterm::event::KeyCode;
use deltatol::study::{CheckVerdict, Statistic};
use deltatol::tui::app::{App, Command, Mode, Pane, RunStatus};
use deltatol::tui::event::{Event, WriteKind};
use deltatol::tui::runtime::write_file;
use deltatol::tui::setup_fields::Field;
use support::tui::{app_with_results, chars, ctrl, key, snapshot, snapshot_event, study};

/// Replaces the cell's text with `text` and presses Enter.
pub(crate) fn edit(app: &mut App, field: Field, text: &str) -> Vec<Command> {
    goto(app, field);
    let mut ev = vec![key(KeyCode::Enter), ctrl('u')];
    ev.extend(chars(text));
    ev.push(key(KeyCode::Enter));
    feed(app, ev)
}

/// Carries out the write commands the way the runtime does and feeds the
/// outcome back.
pub(crate) fn perform_writes(app: &mut App, commands: Vec<Command>) -> usize {
    let mut n = 0;
    for c in commands {
        if let Command::Write {
            kind,
            path,
            contents,
            overwrite,
        } = c
        {
            n += 1;
            let outcome = write_file(&path, &contents, overwrite);
            let more = app.update(Event::Written {
                kind,
                path,
                outcome,
            });
            n += perform_writes(app, more);
        }
    }
    n
}

#[test]
fn invalid_value_is_refused_with_the_key_and_the_old_value_kept() {
    let mut app = App::new(study(3), "fixture", true);
    let before = app.session.study.clone();

    let cmds = edit(&mut app, Field::Positions, "0");
    assert!(cmds.is_empty());
    assert_eq!(app.session.study, before, "old value kept");
    match &app.mode {
        Mode::Edit { error: Some(e), .. } => {
            assert!(e.contains("monte_carlo.positions"), "{e}");
            assert!(e.contains("≥ 1"), "{e}");
        }
        m => panic!("still editing with the reason shown, got {m:?}"),
    }
    let (_, message) = app.message.clone().expect("a message");
    assert!(message.contains("old value kept"), "{message}");

    // Unparsable text: the parser's reason.
    feed(&mut app, vec![key(KeyCode::Esc)]);
    assert_eq!(app.mode, Mode::Normal);
    edit(&mut app, Field::FactorLow(0), "abc");
    assert!(
        matches!(&app.mode, Mode::Edit { error: Some(e), .. } if e.contains("not a number")),
        "{:?}",
        app.mode
    );
    // low == high: refused naming the level typed (the study's rule would
    // name `high`)
    feed(&mut app, vec![key(KeyCode::Esc)]);
    edit(&mut app, Field::FactorLow(0), "0.05");
    assert!(
        matches!(&app.mode, Mode::Edit { error: Some(e), .. } if e.contains("factor l1 low 0.05 is its high level too")),
        "{:?}",
        app.mode
    );
    assert_eq!(app.session.study, before);
    assert!(!app.session.unsaved());

    // A valid value is taken.
    feed(&mut app, vec![key(KeyCode::Esc)]);
    edit(&mut app, Field::Positions, "25");
    assert_eq!(app.mode, Mode::Normal);
    assert_eq!(app.session.study.monte_carlo.positions, 25);
    assert!(app.session.unsaved());
}

#[test]
fn editing_while_running_marks_stale_and_restarts() {
    let mut app = app_with_results(study(3), 1, 4);
    assert_eq!(app.session.run, RunStatus::Running);
    assert!(!app.session.stale());
    let cmds = edit(&mut app, Field::Samples, "30");
    assert!(app.session.stale(), "results came from other settings");
    assert!(matches!(cmds.first(), Some(Command::CancelRun)), "{cmds:?}");
    match cmds.get(1) {
        Some(Command::StartRun { generation, study }) => {
            assert_eq!(*generation, 2);
            assert_eq!(study.monte_carlo.samples, 30);
        }
        other => panic!("restart expected, got {other:?}"),
    }
    // A late snapshot of the old run is ignored.
    let old = snapshot(&study(3), 200, 2, 4);
    app.update(snapshot_event(1, old));
    assert_eq!(app.session.results.as_ref().unwrap().snapshot.round, 1);
    assert_eq!(app.session.results_generation, 1);
    // The new run's snapshot is taken and is not stale.
    let new = snapshot(&app.session.study.clone(), 200, 1, 4);
    app.update(snapshot_event(2, new));
    assert!(!app.session.stale());

    // Editing when idle only marks stale.
    let mut idle = app_with_results(study(3), 4, 4);
    assert_eq!(idle.session.run, RunStatus::Finished);
    let cmds = edit(&mut idle, Field::Seed, "7");
    assert!(cmds.is_empty(), "{cmds:?}");
    assert!(idle.session.stale());
}

#[test]
fn s_requests_a_reanalysis_off_the_ui_thread() {
    let mut app = app_with_results(study(3), 4, 4);
    assert_eq!(app.session.statistic, Statistic::Std);
    let cmds = feed(&mut app, vec![key(KeyCode::Char('s'))]);
    let (generation, round, table, st) = match cmds.as_slice() {
        [
            Command::Analyze {
                generation,
                round,
                study,
                table,
                statistic,
            },
        ] => {
            assert_eq!(
                **study,
                app.session
                    .results
                    .as_ref()
                    .unwrap()
                    .snapshot
                    .study
                    .as_ref()
                    .clone()
            );
            (*generation, *round, table.clone(), *statistic)
        }
        other => panic!("one Analyze expected, got {other:?}"),
    };
    assert_eq!(st, Statistic::Mean);
    // Until it is back the old analysis is shown, marked pending.
    let (a, pending) = app.session.analysis().unwrap();
    assert!(pending);
    assert_eq!(a[0].statistic, "std");
    let result = Ok(support::tui::analysis_of(&study(3), &table, st));
    app.update(Event::Analysis {
        generation,
        round,
        statistic: st,
        result,
    });
    let (a, pending) = app.session.analysis().unwrap();
    assert!(!pending);
    assert_eq!(a[0].statistic, "mean");
    // Back to std after a full cycle: the snapshot's own analysis, no request.
    let cmds = feed(&mut app, chars("sss"));
    assert_eq!(app.session.statistic, Statistic::Std);
    assert_eq!(
        cmds.iter()
            .filter(|c| matches!(c, Command::Analyze { .. }))
            .count(),
        1,
        "rms asked (p95 waits for it), std needs nothing: {cmds:?}"
    );
}

#[test]
fn choose_then_export_writes_the_configuration_study() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = app_with_results(study(3), 4, 4);
    app.view.focus = Pane::Configs;
    feed(
        &mut app,
        vec![key(KeyCode::Down), key(KeyCode::Down), key(KeyCode::Down)],
    );
    assert_eq!(app.view.configs.selected(), Some(3));
    feed(&mut app, chars("c"));
    assert_eq!(app.view.configs.chosen, Some(3));
    feed(&mut app, chars("e"));
    match &app.mode {
        Mode::Prompt { kind, buffer } => {
            assert_eq!(*kind, WriteKind::Export);
            assert_eq!(buffer, "fixture-ab.toml");
        }
        m => panic!("path prompt expected, got {m:?}"),
    }
    let path = dir.path().join("chosen.toml");
    let mut ev = vec![ctrl('u')];
    ev.extend(chars(path.to_str().unwrap()));
    ev.push(key(KeyCode::Enter));
    let cmds = feed(&mut app, ev);
    assert_eq!(perform_writes(&mut app, cmds), 1);
    let text = std::fs::read_to_string(&path).expect("file written");
    assert!(
        text.contains("ab"),
        "header names the configuration: {text}"
    );
    assert!(text.contains("seed 1"), "{text}");
    assert!(text.contains("et std ="), "{text}");
    let loaded = deltatol::preset::load(path.to_str().unwrap()).expect("parses");
    assert_eq!(loaded, study(3).configuration_study(3));
    let (_, m) = app.message.clone().unwrap();
    assert!(m.contains("exported"), "{m}");
}

#[test]
fn export_needs_a_chosen_configuration() {
    let mut app = app_with_results(study(2), 4, 4);
    let cmds = feed(&mut app, chars("e"));
    assert!(cmds.is_empty());
    assert_eq!(app.mode, Mode::Normal);
    assert!(app.message.unwrap().1.contains("choose a configuration"));
}

#[test]
fn the_default_name_of_configuration_1_is_1() {
    let mut app = app_with_results(study(2), 4, 4);
    feed(&mut app, chars("ce"));
    assert!(
        matches!(&app.mode, Mode::Prompt { buffer, .. } if buffer == "fixture-1.toml"),
        "{:?}",
        app.mode
    );
}

#[test]
fn overwrite_is_refused_without_confirmation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("edited.toml");
    std::fs::write(&path, "old").unwrap();
    let mut app = App::new(study(2), "fixture", true);
    edit(&mut app, Field::Seed, "9");
    let write = |app: &mut App| {
        let mut ev = chars("w");
        ev.push(ctrl('u'));
        ev.extend(chars(path.to_str().unwrap()));
        ev.push(key(KeyCode::Enter));
        let cmds = feed(app, ev);
        perform_writes(app, cmds)
    };
    write(&mut app);
    assert_eq!(app.mode, Mode::ConfirmOverwrite);
    assert!(
        app.question()
            .unwrap()
            .contains("exists: overwrite it? (y/n)")
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
    // A snapshot arriving meanwhile does not hide the question.
    app.update(snapshot_event(
        app.session.generation,
        snapshot(&app.session.study.clone(), 10, 1, 1),
    ));
    assert_eq!(app.mode, Mode::ConfirmOverwrite);
    assert!(app.question().is_some());
    // n: nothing written.
    let cmds = feed(&mut app, chars("n"));
    assert!(cmds.is_empty());
    assert_eq!(app.mode, Mode::Normal);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
    assert!(app.session.unsaved());
    // y: written, and the edits count as saved.
    write(&mut app);
    assert_eq!(app.mode, Mode::ConfirmOverwrite);
    let cmds = feed(&mut app, chars("y"));
    assert_eq!(perform_writes(&mut app, cmds), 1);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_ne!(text, "old");
    assert_eq!(
        deltatol::preset::load(path.to_str().unwrap()).unwrap(),
        app.session.study
    );
    assert!(!app.session.unsaved());
}

#[test]
fn quit_with_unsaved_edits_asks() {
    let mut app = App::new(study(2), "fixture", true);
    let cmds = feed(&mut app, chars("q"));
    assert!(app.quit, "nothing edited: quits at once");
    assert!(matches!(cmds.as_slice(), [Command::Quit]));

    let mut app = App::new(study(2), "fixture", true);
    edit(&mut app, Field::Seed, "5");
    let cmds = feed(&mut app, chars("q"));
    assert!(cmds.is_empty());
    assert!(!app.quit);
    assert_eq!(app.mode, Mode::ConfirmQuit);
    assert!(app.question().unwrap().contains("quit anyway"));
    feed(&mut app, chars("n"));
    assert_eq!(app.mode, Mode::Normal);
    assert!(!app.quit);
    feed(&mut app, vec![ctrl('c')]);
    assert_eq!(app.mode, Mode::ConfirmQuit);
    let cmds = feed(&mut app, chars("y"));
    assert!(app.quit);
    assert!(matches!(cmds.as_slice(), [Command::Quit]));
}

#[test]
fn encoder_becomes_a_factor_and_factors_can_be_deleted() {
    let mut app = App::new(study(2), "fixture", true);
    goto(&mut app, Field::EncoderSlider);
    feed(&mut app, chars("a"));
    assert_eq!(app.session.study.factors.len(), 3);
    let f = &app.session.study.factors[2];
    assert_eq!(f.param.to_string(), "slider_encoder");
    assert_eq!((f.low, f.high), (0.01, 0.02));
    assert_eq!(app.setup_field(), Some(Field::FactorName(2)));
    feed(&mut app, chars("dy"));
    assert_eq!(app.session.study.factors.len(), 2);
    assert_eq!(app.session.study, study(2));
    // d elsewhere explains itself.
    goto(&mut app, Field::Seed);
    feed(&mut app, chars("d"));
    assert!(app.message.clone().unwrap().1.contains("factor row"));
}

#[test]
fn choices_cycle_on_enter() {
    let mut app = App::new(study(1), "fixture", true);
    goto(&mut app, Field::FactorDist(0));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(app.session.study.factors[0].distribution.name(), "normal");
    goto(&mut app, Field::CommonRandomNumbers);
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert!(!app.session.study.monte_carlo.common_random_numbers);
}

#[test]
fn responses_sort_and_cancel() {
    let mut app = app_with_results(study(3), 1, 4);
    // (digits on a setup cell edit it: response keys from another pane)
    app.view.focus = Pane::Configs;
    assert_eq!(app.view.response.name(), "et");
    feed(&mut app, chars("]"));
    assert_eq!(app.view.response.name(), "roll");
    feed(&mut app, chars("1"));
    assert_eq!(app.view.response.name(), "ex");
    feed(&mut app, chars("4"));
    // Sorting by value: the largest std is abc (all factors high).
    feed(&mut app, chars("oo"));
    assert_eq!(app.view.configs.order.first(), Some(&7));
    let cmds = feed(&mut app, chars("x"));
    assert!(matches!(cmds.as_slice(), [Command::CancelRun]));
    assert_eq!(app.session.run, RunStatus::Cancelling);
}

#[test]
fn the_digest_matches_the_table_and_the_checks() {
    let app = app_with_results(study(3), 4, 4);
    let r = app.session.results.as_ref().unwrap();
    let et = r
        .snapshot
        .table
        .response_index(deltatol::study::Response::Et)
        .unwrap();
    for c in 0..8 {
        let s = r.digest.summary(c, et).unwrap();
        // NaN uncertainties (a hand-made table has no batches) compare in Debug form
        assert_eq!(
            format!("{s:?}"),
            format!("{:?}", r.snapshot.table.summary(c, et))
        );
        // The fixture's check: et std <= 7 um.
        let verdict = if s.std <= 7.0 {
            CheckVerdict::Pass
        } else {
            CheckVerdict::Exceeds
        };
        assert_eq!(r.digest.pass[c], Some(verdict), "config {c}");
    }
    assert!(
        r.digest.pass.contains(&Some(CheckVerdict::Pass))
            && r.digest.pass.contains(&Some(CheckVerdict::Exceeds))
    );
    let (pooled, hist) = &r.digest.pooled[et];
    assert_eq!(pooled.n, 8 * 200);
    assert_eq!(hist.total(), 8 * 200);
}

#[test]
fn ctrl_c_while_editing_leaves_the_editor_and_asks_to_quit() {
    let mut app = App::new(study(2), "fixture", true);
    edit(&mut app, Field::Seed, "3");
    goto(&mut app, Field::Samples);
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert!(matches!(app.mode, Mode::Edit { .. }));
    feed(&mut app, vec![ctrl('c')]);
    assert_eq!(app.mode, Mode::ConfirmQuit);
    feed(&mut app, vec![key(KeyCode::Esc)]);
    assert_eq!(app.mode, Mode::Normal);
    assert!(!app.quit);
}

#[test]
fn a_stale_export_writes_the_settings_the_results_came_from() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = app_with_results(study(2), 4, 4);
    edit(&mut app, Field::Seed, "77");
    assert!(app.session.stale());
    app.view.focus = Pane::Configs;
    let path = dir.path().join("x.toml");
    let mut ev = vec![key(KeyCode::Down)];
    ev.extend(chars("ce"));
    ev.push(ctrl('u'));
    ev.extend(chars(path.to_str().unwrap()));
    ev.push(key(KeyCode::Enter));
    let cmds = feed(&mut app, ev);
    assert_eq!(perform_writes(&mut app, cmds), 1);
    let loaded = deltatol::preset::load(path.to_str().unwrap()).unwrap();
    assert_eq!(loaded, study(2).configuration_study(1));
    assert_eq!(loaded.monte_carlo.seed, 1, "not the edited seed");
    let (_, m) = app.message.clone().unwrap();
    assert!(m.contains("not the newer edits"), "{m}");
}

#[test]
fn a_long_run_is_started_only_when_confirmed() {
    let mut s = study(3);
    s.monte_carlo.positions = u32::MAX;
    let mut app = App::new(s, "fixture", true);
    let cmds = feed(&mut app, chars("r"));
    assert!(cmds.is_empty(), "{cmds:?}");
    assert_eq!(app.mode, Mode::ConfirmRun { restart: false });
    let q = app.question().unwrap();
    // 8 × 4294967295 × 20 samples at the assumed 100 M/s: about 2 h
    assert!(q.contains("this run takes about 115 min"), "{q}");
    assert!(
        q.contains("(687.2 G samples at 100.0 M samples/s, an assumed speed)"),
        "{q}"
    );
    assert!(q.ends_with("start it? (y/n)"), "{q}");
    let cmds = feed(&mut app, chars("n"));
    assert!(cmds.is_empty());
    assert_eq!(app.mode, Mode::Normal);
    assert!(app.message.clone().unwrap().1.contains("not started"));
    assert_eq!(app.session.run, RunStatus::Idle);
    let cmds = feed(&mut app, chars("ry"));
    assert!(
        matches!(cmds.as_slice(), [Command::StartRun { generation: 1, .. }]),
        "{cmds:?}"
    );
    // a short run starts at once
    let mut app = App::new(study(3), "fixture", true);
    let cmds = feed(&mut app, chars("r"));
    assert!(
        matches!(cmds.as_slice(), [Command::StartRun { .. }]),
        "{cmds:?}"
    );
}

#[test]
fn an_edit_that_makes_the_running_run_long_asks_before_restarting() {
    // the fixture's snapshots measure 3200 samples/s
    let mut app = app_with_results(study(3), 1, 4);
    assert_eq!(app.session.run, RunStatus::Running);
    let cmds = edit(&mut app, Field::Positions, "100000");
    assert!(cmds.is_empty(), "{cmds:?}");
    assert_eq!(app.mode, Mode::ConfirmRun { restart: true });
    assert_eq!(
        app.session.study.monte_carlo.positions, 100000,
        "the edit is taken"
    );
    let q = app.question().unwrap();
    // 8 × 100000 × 20 samples at 3200/s
    assert!(
        q.contains("settings changed: a run of them takes about 83 min"),
        "{q}"
    );
    assert!(q.ends_with("restart with them? (y/n)"), "{q}");
    assert!(q.contains("as fast as the last run"), "{q}");
    feed(&mut app, chars("n"));
    assert_eq!(app.mode, Mode::Normal);
    assert!(app.session.stale());
    assert_eq!(app.session.run, RunStatus::Running, "the old run goes on");
    assert!(app.message.clone().unwrap().1.contains("not restarted"));
    // r asks again; y restarts
    let cmds = feed(&mut app, chars("ry"));
    assert!(matches!(cmds.first(), Some(Command::CancelRun)), "{cmds:?}");
    assert!(
        matches!(cmds.get(1), Some(Command::StartRun { generation: 2, .. })),
        "{cmds:?}"
    );
}

#[test]
fn ctrl_l_repaints_ctrl_z_suspends_in_every_mode_and_signals_quit_with_128_plus_n() {
    let mut app = app_with_results(study(2), 4, 4);
    let modes: Vec<Vec<Event>> = vec![
        vec![],                                           // normal
        vec![key(KeyCode::Char('?'))],                    // help
        vec![key(KeyCode::Esc), key(KeyCode::Char('w'))], // path prompt
    ];
    for setup in modes {
        feed(&mut app, setup);
        assert!(matches!(
            feed(&mut app, vec![ctrl('l')]).as_slice(),
            [Command::Redraw]
        ));
        assert!(matches!(
            feed(&mut app, vec![ctrl('z')]).as_slice(),
            [Command::Suspend]
        ));
    }
    goto(&mut app, Field::Seed);
    feed(&mut app, vec![key(KeyCode::Esc), key(KeyCode::Enter)]);
    assert!(matches!(app.mode, Mode::Edit { .. }));
    assert!(matches!(
        feed(&mut app, vec![ctrl('l')]).as_slice(),
        [Command::Redraw]
    ));
    assert!(
        matches!(app.mode, Mode::Edit { .. }),
        "the editor stays open"
    );
    // a resize and SIGCONT repaint, SIGTSTP suspends
    assert!(matches!(
        app.update(Event::Resize(80, 24)).as_slice(),
        [Command::Redraw]
    ));
    assert!(matches!(
        app.update(Event::Continued).as_slice(),
        [Command::Redraw]
    ));
    assert!(matches!(
        app.update(Event::Suspend).as_slice(),
        [Command::Suspend]
    ));
    // SIGTERM: quit at once, even with unsaved edits, with 128 + 15
    feed(&mut app, vec![key(KeyCode::Esc)]);
    edit(&mut app, Field::Seed, "4");
    assert!(app.session.unsaved());
    assert!(matches!(
        app.update(Event::Signal(15)).as_slice(),
        [Command::Quit]
    ));
    assert!(app.quit);
    assert_eq!(app.exit_code, Some(143));
}

#[test]
fn a_report_opens_finished_and_read_only() {
    let s = study(3);
    let mut app = App::new(s.clone(), "merged.state", true);
    let cmds = app.open_report(snapshot(&s, 40, 4, 4), "merged.state".into());
    assert!(cmds.is_empty(), "{cmds:?}");
    assert_eq!(app.session.run, RunStatus::Finished);
    assert!(app.session.results.is_some());
    assert!(app.message.as_ref().unwrap().1.contains("read-only"));
    // neither a run nor an edit, in the panes or in the checks view
    for keys in [
        chars("r"),
        vec![key(KeyCode::Enter)],
        chars("a"),
        chars("Ca"),
    ] {
        app.message = None;
        let cmds = feed(&mut app, keys.clone());
        assert!(
            !cmds.iter().any(|c| matches!(c, Command::StartRun { .. })),
            "{keys:?}"
        );
        assert_eq!(app.mode, Mode::Normal, "{keys:?}");
        let m = app.message.clone().unwrap();
        assert!(m.1.contains("open read-only"), "{keys:?}: {}", m.1);
        app.view.overlay = None;
    }
    assert_eq!(app.session.study, s);
    // what the report shows can still be looked at in another way
    let cmds = feed(&mut app, chars("s"));
    assert_ne!(app.session.statistic, s.analysis.statistic);
    assert!(
        cmds.iter().any(|c| matches!(c, Command::Analyze { .. })),
        "{cmds:?}"
    );
}

#[test]
fn u_toggles_a_calibrated_run_between_its_two_views() {
    use deltatol::study::Response;
    let mut s = deltatol::preset::load("calibrated").unwrap();
    s.monte_carlo.positions = 10;
    s.monte_carlo.samples = 60;
    let engine = deltatol::mc::Engine::new(Some(1)).unwrap();
    let snap = engine
        .run(&s, &std::sync::atomic::AtomicBool::new(false), &mut |_| {})
        .unwrap();
    let mut app = support::tui::app_with_snapshot(s.clone(), snap);
    let value = |app: &App| app.config_value(5);
    let calibrated = value(&app);
    assert!(app.session.has_views() && !app.session.uncalibrated);
    assert_eq!(*app.session.responses().last().unwrap(), Response::Ed);
    let _ = app.update(key(KeyCode::Char('u')));
    assert!(app.session.uncalibrated);
    let results = app.session.results.as_ref().unwrap();
    // the panes read the uncalibrated table: the study's responses alone
    assert_eq!(
        results.snapshot.table.rows,
        results.snapshot.table.responses.len()
    );
    let uncalibrated = value(&app);
    assert!(calibrated.is_finite() && uncalibrated.is_finite());
    assert_ne!(calibrated, uncalibrated);
    // and its analysis is the uncalibrated table's
    let analysis = &results.snapshot.analysis;
    assert_eq!(analysis.len(), results.snapshot.table.responses.len());
    let _ = app.update(key(KeyCode::Char('u')));
    assert!(!app.session.uncalibrated);
    assert_eq!(value(&app), calibrated);
    // a study without calibration has one view: u says so and changes nothing
    let mut plain = app_with_results(study(2), 1, 1);
    let before = plain.config_value(0);
    let _ = plain.update(key(KeyCode::Char('u')));
    assert!(!plain.session.uncalibrated && !plain.session.has_views());
    assert_eq!(plain.config_value(0), before);
}
