//! The explorer's views that edit a study beside the setup pane, driven by
//! key sequences (no terminal, no threads): the checks view, the analysis
//! view's alpha and pool order, a fixed tolerance made a factor or deleted,
//! and the path prompt.

use crate::support;
use crate::support::tui::{feed, goto};
use crate::tui_app::perform_writes;

use crossterm::event::KeyCode;
use deltatol::tui::app::{App, Command, Mode};
use deltatol::tui::event::WriteKind;
use deltatol::tui::setup_fields::Field;
use support::tui::{app_with_results, chars, ctrl, key, study};

#[test]
fn checks_are_edited_in_their_view_through_validate() {
    use deltatol::study::{CheckKey, Response, Statistic};
    use deltatol::tui::app::{EditField, Overlay};
    let mut app = app_with_results(study(3), 4, 4);
    feed(&mut app, chars("C"));
    assert_eq!(app.view.overlay, Some(Overlay::Checks));
    assert_eq!(app.check_cell(), Some(Field::Check(0, CheckKey::Response)));
    // Enter cycles the response through those the study simulates
    feed(&mut app, vec![key(KeyCode::Enter)]);
    let next = app.session.study.checks[0].response;
    assert_ne!(next, Response::Et);
    assert!(app.session.study.responses().contains(&next));
    // only the verdicts read it: the results are re-analysed, not stale
    assert!(!app.session.stale());
    // the statistic
    feed(&mut app, vec![key(KeyCode::Right), key(KeyCode::Enter)]);
    assert_eq!(app.session.study.checks[0].statistic, Statistic::Mean);
    // the limit: a negative one is refused by Study::validate, the old kept
    let before = app.session.study.clone();
    feed(
        &mut app,
        vec![key(KeyCode::Right), key(KeyCode::Enter), ctrl('u')],
    );
    feed(&mut app, chars("-1"));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    match &app.mode {
        Mode::Edit {
            field: EditField::View(Field::Check(0, CheckKey::Limit)),
            error: Some(e),
            ..
        } => assert!(e.contains("check[1].max_arcsec"), "roll is an angle: {e}"),
        m => panic!("refused expected, got {m:?}"),
    }
    assert_eq!(app.session.study, before);
    feed(&mut app, vec![ctrl('u')]);
    feed(&mut app, chars("12.5"));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(app.mode, Mode::Normal);
    assert_eq!(app.session.study.checks[0].limit, 12.5);
    assert_eq!(
        app.view.overlay,
        Some(Overlay::Checks),
        "the view stays open"
    );
    // a adds a check (on a response none covers yet), d deletes the one under the cursor
    feed(&mut app, chars("a"));
    assert_eq!(app.session.study.checks.len(), 2);
    assert_eq!(app.check_cell(), Some(Field::Check(1, CheckKey::Limit)));
    assert_eq!(app.session.study.checks[1].statistic, Statistic::P95);
    feed(&mut app, chars("kdy"));
    assert_eq!(app.session.study.checks.len(), 1);
    assert_eq!(
        app.session.study.checks[0].limit, 100.0,
        "the second one is left"
    );
    feed(&mut app, chars("dy"));
    assert!(app.session.study.checks.is_empty());
    feed(&mut app, chars("d"));
    assert!(
        app.message
            .clone()
            .unwrap()
            .1
            .contains("no check to delete")
    );
    // normal keys still work in the view; Esc closes it
    let cmds = feed(&mut app, chars("r"));
    assert!(
        matches!(cmds.as_slice(), [Command::StartRun { .. }]),
        "{cmds:?}"
    );
    feed(&mut app, vec![key(KeyCode::Esc)]);
    assert_eq!(app.view.overlay, None);
}

#[test]
fn alpha_and_pool_order_are_edited_in_the_analysis_view() {
    use deltatol::study::{AnalysisKey, StudyKey};
    use deltatol::tui::app::{EditField, Overlay};
    let alpha = Field::Setting(StudyKey::Analysis(AnalysisKey::Alpha), 0);
    // the view's settings are the schema's [analysis] settings with a label
    assert_eq!(
        deltatol::tui::setup_fields::analysis_fields(),
        vec![
            alpha,
            Field::Setting(StudyKey::Analysis(AnalysisKey::PoolOrder), 0)
        ]
    );
    let mut app = app_with_results(study(3), 4, 4);
    feed(&mut app, chars("A"));
    assert_eq!(app.view.overlay, Some(Overlay::Analysis));
    // alpha: out of (0, 1) is refused by Study::validate
    feed(&mut app, vec![key(KeyCode::Enter), ctrl('u')]);
    feed(&mut app, chars("1.5"));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    match &app.mode {
        Mode::Edit {
            field: EditField::View(f),
            error: Some(e),
            ..
        } if *f == alpha => assert!(e.contains("analysis.alpha"), "{e}"),
        m => panic!("refused expected, got {m:?}"),
    }
    feed(&mut app, vec![ctrl('u')]);
    feed(&mut app, chars("0.01"));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(app.session.study.analysis.alpha, 0.01);
    // only the analysis reads it: the results are re-analysed, not stale
    assert!(!app.session.stale());
    // pool_order: below 2 is refused, 2 is taken
    feed(
        &mut app,
        vec![key(KeyCode::Right), key(KeyCode::Enter), ctrl('u')],
    );
    feed(&mut app, chars("1"));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert!(
        matches!(&app.mode, Mode::Edit { error: Some(e), .. } if e.contains("analysis.pool_order"))
    );
    feed(&mut app, vec![ctrl('u')]);
    feed(&mut app, chars("2"));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(app.session.study.analysis.pool_order, 2);
    feed(&mut app, chars("A"));
    assert_eq!(app.view.overlay, None);
}

#[test]
fn a_fixed_tolerance_becomes_a_factor_or_is_deleted() {
    use deltatol::study::{Distribution, Param, Tolerance};
    let mut s = study(1);
    s.tolerances = vec![
        Tolerance {
            param: Param::LinkLength(None),
            half_width: 0.002,
            distribution: Distribution::Normal,
        },
        Tolerance {
            param: Param::RailRadius(None),
            half_width: 0.002,
            distribution: Distribution::Uniform,
        },
    ];
    s.validate().unwrap();
    let mut app = App::new(s, "fixture", true);
    // a on a tolerance row: that tolerance becomes a factor, nothing else is added
    goto(&mut app, Field::ToleranceWidth(0));
    feed(&mut app, chars("a"));
    let study = &app.session.study;
    assert_eq!(study.tolerances.len(), 1);
    assert_eq!(study.tolerances[0].param, Param::RailRadius(None));
    assert_eq!(study.factors.len(), 2);
    let f = &study.factors[1];
    assert_eq!((f.name.as_str(), f.param), ("l", Param::LinkLength(None)));
    assert_eq!(
        (f.low, f.high, f.distribution),
        (0.002, 0.004, Distribution::Normal)
    );
    assert_eq!(app.setup_field(), Some(Field::FactorName(1)));
    // d on a tolerance row deletes it (after y)
    goto(&mut app, Field::ToleranceDist(0));
    feed(&mut app, chars("dy"));
    assert!(app.session.study.tolerances.is_empty());
    assert_eq!(app.session.study.factors.len(), 2, "no factor deleted");
    assert!(app.setup_field().is_some());
    goto(&mut app, Field::Seed);
    feed(&mut app, chars("d"));
    assert!(
        app.message
            .clone()
            .unwrap()
            .1
            .contains("or a tolerance row")
    );
}

#[test]
fn the_path_prompt_expands_home_refuses_directories_and_keeps_the_typed_path() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = App::new(study(2), "fixture", true);
    app.home = Some(dir.path().to_path_buf());
    let write = |app: &mut App, typed: &str| {
        let mut ev = chars("w");
        ev.push(ctrl('u'));
        ev.extend(chars(typed));
        ev.push(key(KeyCode::Enter));
        let cmds = feed(app, ev);
        perform_writes(app, cmds)
    };
    // ~ is the home directory
    write(&mut app, "~/edited.toml");
    assert!(dir.path().join("edited.toml").is_file());
    let (_, m) = app.message.clone().unwrap();
    assert!(
        m.contains(&dir.path().join("edited.toml").display().to_string()),
        "{m}"
    );
    assert_eq!(app.mode, Mode::Normal);
    // a directory is refused at once, not offered for overwriting; the typed path stays
    write(&mut app, "~");
    assert_eq!(
        app.mode,
        Mode::Prompt {
            kind: WriteKind::Preset,
            buffer: "~".into()
        }
    );
    let (_, m) = app.message.clone().unwrap();
    assert!(m.contains("is a directory"), "{m}");
    feed(&mut app, vec![key(KeyCode::Esc)]);
    // a failed write names the file asked for, never the temporary one
    let typed = format!("{}/no/such/dir/x.toml", dir.path().display());
    write(&mut app, &typed);
    let (_, m) = app.message.clone().unwrap();
    assert!(
        m.starts_with("not written: ") && m.contains("x.toml"),
        "{m}"
    );
    assert!(!m.contains(".deltatol-"), "{m}");
    assert_eq!(
        app.mode,
        Mode::Prompt {
            kind: WriteKind::Preset,
            buffer: typed.clone()
        }
    );
    // corrected in place, it is written
    let fixed = dir.path().join("fixed.toml");
    let mut ev = vec![ctrl('u')];
    ev.extend(chars(fixed.to_str().unwrap()));
    ev.push(key(KeyCode::Enter));
    let cmds = feed(&mut app, ev);
    perform_writes(&mut app, cmds);
    assert!(fixed.is_file());
    assert_eq!(app.mode, Mode::Normal);
}
