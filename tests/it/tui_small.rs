//! The small things of issue 26 item 10, each driven by keys: the line
//! editor's cursor (← → Home End Del), digits on a setup cell edit it
//! instead of switching the response, numbers a double cannot hold and
//! levels out of order are refused naming the level typed, long levels are
//! shown short, and the configurations pane counts the setup's
//! configurations before a run.

use crate::support;

use crate::support::tui::{feed, goto};
use crossterm::event::KeyCode;
use deltatol::tui::app::{App, EditField, Mode, Pane};
use deltatol::tui::setup_fields::Field;
use support::tui::{app_with_results, chars, ctrl, key, screen, study};

fn editing(app: &App) -> Option<(String, Option<String>)> {
    match &app.mode {
        Mode::Edit { buffer, error, .. } => Some((buffer.clone(), error.clone())),
        _ => None,
    }
}

/// `text` typed into `field`'s editor (cleared first), then Enter: the
/// reason it was refused, if it was.
fn type_in(app: &mut App, field: Field, text: &str) -> Option<String> {
    goto(app, field);
    let mut ev = vec![key(KeyCode::Enter), ctrl('u')];
    ev.extend(chars(text));
    ev.push(key(KeyCode::Enter));
    feed(app, ev);
    let refused = editing(app).and_then(|(_, e)| e);
    feed(app, vec![key(KeyCode::Esc)]);
    refused
}

#[test]
fn the_line_editor_moves_with_left_home_end_and_deletes_with_del() {
    let mut app = App::new(study(2), "fixture", true);
    goto(&mut app, Field::FactorHigh(0));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(editing(&app).unwrap().0, "0.05");
    // ← ← puts the cursor before "05": typing goes there
    feed(&mut app, vec![key(KeyCode::Left), key(KeyCode::Left)]);
    feed(&mut app, chars("5"));
    assert_eq!(editing(&app).unwrap().0, "0.505");
    assert!(
        screen(&app, 100, 32).contains("0.5▏05"),
        "the cursor is drawn where it is"
    );
    // Home, Del: the first character goes
    feed(&mut app, vec![key(KeyCode::Home), key(KeyCode::Delete)]);
    assert_eq!(editing(&app).unwrap().0, ".505");
    assert!(screen(&app, 100, 32).contains("▏.505"));
    // End, Backspace: the last
    feed(&mut app, vec![key(KeyCode::End), key(KeyCode::Backspace)]);
    assert_eq!(editing(&app).unwrap().0, ".50");
    // Right at the end and Del there change nothing
    feed(&mut app, vec![key(KeyCode::Right), key(KeyCode::Delete)]);
    assert_eq!(editing(&app).unwrap().0, ".50");
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(app.mode, Mode::Normal);
    assert_eq!(app.session.study.factors[0].high, 0.5);
}

#[test]
fn digits_on_a_setup_cell_edit_it_and_never_switch_the_response() {
    let mut app = app_with_results(study(3), 4, 4);
    let response = app.view.response;
    goto(&mut app, Field::FactorHigh(0));
    feed(&mut app, chars("0.5"));
    assert_eq!(app.view.response, response, "no response switched");
    assert!(matches!(
        app.mode,
        Mode::Edit {
            field: EditField::Setup(Field::FactorHigh(0)),
            ..
        }
    ));
    assert_eq!(editing(&app).unwrap().0, "0.5");
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(app.session.study.factors[0].high, 0.5);
    // elsewhere, digits still pick a response
    app.view.focus = Pane::Configs;
    feed(&mut app, chars("2"));
    assert_eq!(app.view.response, app.session.responses()[1]);
    // a choice cannot be typed into: said so
    goto(&mut app, Field::FactorDist(0));
    feed(&mut app, chars("1"));
    assert_eq!(app.mode, Mode::Normal);
    let said = app.message.clone().unwrap().1;
    assert!(said.contains("is a choice"), "{said}");
}

#[test]
fn a_number_a_double_cannot_hold_is_refused_not_rounded() {
    let mut app = App::new(study(2), "fixture", true);
    let e = type_in(&mut app, Field::FactorLow(0), "1e-400").expect("refused");
    assert!(e.contains("`1e-400` is too small to hold"), "{e}");
    assert_eq!(app.session.study.factors[0].low, 0.01, "the old value kept");
    let e = type_in(&mut app, Field::FactorHigh(0), "1e400").expect("refused");
    assert!(e.contains("too large"), "{e}");
    // an exact 0 is still a number
    assert_eq!(type_in(&mut app, Field::FactorLow(0), "0e-400"), None);
    assert_eq!(app.session.study.factors[0].low, 0.0);
}

#[test]
fn levels_out_of_order_are_refused_naming_the_level_typed() {
    let mut app = App::new(study(2), "fixture", true);
    let e = type_in(&mut app, Field::FactorLow(0), "0.06").expect("refused");
    assert!(
        e.contains("factor l1 low 0.06 would be above its high level 0.05"),
        "{e}"
    );
    let e = type_in(&mut app, Field::FactorHigh(1), "0.001").expect("refused");
    assert!(
        e.contains("factor l2 high 0.001 would be below its low level 0.01"),
        "{e}"
    );
    let e = type_in(&mut app, Field::FactorLow(0), "0.05").expect("refused");
    assert!(
        e.contains("factor l1 low 0.05 is its high level too"),
        "the level typed, not `high`: {e}"
    );
    assert_eq!(app.session.study.factors[0].low, 0.01);
    assert_eq!(app.session.study.factors[1].high, 0.05);
}

#[test]
fn a_long_level_is_shown_short_and_edited_in_full() {
    let mut s = study(2);
    s.factors[1].low = 5.0 / 3600.0;
    let mut app = App::new(s, "fixture", true);
    let shown = screen(&app, 100, 32);
    assert!(shown.contains("0.001389"), "{shown}");
    assert!(!shown.contains("0.001388888888888889"), "{shown}");
    goto(&mut app, Field::FactorLow(1));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    assert_eq!(editing(&app).unwrap().0, "0.001388888888888889");
}

#[test]
fn before_a_run_the_configurations_pane_counts_the_setups_configurations() {
    let app = App::new(study(3), "fixture", true);
    let s = screen(&app, 100, 32);
    assert!(s.contains("Configurations: 8 (not run yet)"), "{s}");
    assert!(!s.contains("Configurations: 0"), "{s}");
    assert!(s.contains("Factors: 3 → 8 configurations"), "{s}");
}
