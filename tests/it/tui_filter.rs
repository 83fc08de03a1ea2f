//! Large designs are navigable (issue 26 item 7): `/` filters the
//! configurations pane by label, level or pass/fail and the title says
//! "n of N" and the cursor's row; `W` jumps to the worst configuration
//! listed; a levels column cut short ends in `…`.

use crate::support;

use crate::support::tui::feed;
use crossterm::event::KeyCode;
use deltatol::tui::app::{App, Mode, Pane};
use support::tui::{app_with_results, chars, ctrl, key, screen, study};

/// `/`, the line cleared, `text`, Enter.
fn filter(app: &mut App, text: &str) {
    let mut ev = chars("/");
    ev.push(ctrl('u'));
    ev.extend(chars(text));
    ev.push(key(KeyCode::Enter));
    feed(app, ev);
}

fn said(app: &App) -> String {
    app.message.clone().map(|m| m.1).unwrap_or_default()
}

#[test]
fn slash_filters_by_level_pass_fail_and_label_and_says_n_of_n() {
    let mut app = app_with_results(study(4), 4, 4);
    app.view.focus = Pane::Configs;
    let digest = app.session.results.as_ref().unwrap().digest.clone();
    assert!(screen(&app, 120, 40).contains("Configurations: 16, row 1, sort"));

    filter(&mut app, "l1+ r1-");
    let listed = app.view.configs.order.clone();
    assert_eq!(listed.len(), 4);
    assert!(
        listed
            .iter()
            .all(|&c| digest.high(c, 0) && !digest.high(c, 3))
    );
    assert_eq!(said(&app), "filter l1+ r1-: 4 of 16 configurations");
    let s = screen(&app, 120, 40);
    assert!(
        s.contains("Configurations: 4 of 16 (/l1+ r1-), row 1"),
        "{s}"
    );
    feed(&mut app, vec![key(KeyCode::Down)]);
    assert!(screen(&app, 120, 40).contains("row 2"));

    // pass / fail: the digest's verdicts
    let failing: Vec<usize> = (0..16)
        .filter(|&c| digest.pass[c].is_some_and(|v| !v.passes()))
        .collect();
    assert!(!failing.is_empty() && failing.len() < 16);
    filter(&mut app, "fail");
    let mut listed = app.view.configs.order.clone();
    listed.sort_unstable();
    assert_eq!(listed, failing);
    filter(&mut app, "pass");
    assert_eq!(app.view.configs.order.len(), 16 - failing.len());

    // a label: that configuration
    filter(&mut app, "abd");
    assert_eq!(app.view.configs.order, vec![0b1011]);

    // a word naming no factor: said, the editor stays open
    filter(&mut app, "zz+");
    assert!(matches!(app.mode, Mode::Filter { .. }));
    assert!(said(&app).contains("no factor `zz`"), "{}", said(&app));
    assert_eq!(app.view.configs.order, vec![0b1011], "the filter unchanged");
    feed(&mut app, vec![key(KeyCode::Esc)]);
    assert_eq!(app.mode, Mode::Normal);

    // empty: every configuration again
    filter(&mut app, "");
    assert_eq!(app.view.configs.order.len(), 16);
    assert_eq!(said(&app), "no filter: all 16 configurations");
}

#[test]
fn w_jumps_to_the_worst_configuration_listed() {
    let mut app = app_with_results(study(10), 4, 4);
    let value = |app: &App, c: usize| app.config_value(c);
    let n = app.view.configs.order.len();
    assert_eq!(n, 1024);
    let worst = (0..n)
        .max_by(|a, b| value(&app, *a).total_cmp(&value(&app, *b)))
        .unwrap();
    feed(&mut app, chars("W"));
    assert_eq!(app.view.focus, Pane::Configs);
    assert_eq!(app.view.configs.selected(), Some(worst));
    assert!(said(&app).starts_with("worst listed: "), "{}", said(&app));
    // among those listed: the low level of the first factor
    filter(&mut app, "l1-");
    assert_eq!(app.view.configs.order.len(), 512);
    feed(&mut app, chars("W"));
    let c = app.view.configs.selected().unwrap();
    assert_eq!(c & 1, 0);
    let listed_worst = (0..n)
        .filter(|c| c & 1 == 0)
        .max_by(|a, b| value(&app, *a).total_cmp(&value(&app, *b)))
        .unwrap();
    assert_eq!(c, listed_worst);
    let s = screen(&app, 120, 40);
    assert!(s.contains("Configurations: 512 of 1024 (/l1-), row"), "{s}");
}

#[test]
fn a_levels_column_cut_short_ends_in_an_ellipsis() {
    let chains = deltatol::preset::load("chains").unwrap();
    assert_eq!(chains.factors.len(), 18);
    let app = app_with_results(chains, 4, 4);
    let s = screen(&app, 160, 48);
    let row = s
        .lines()
        .find(|l| l.contains("+…") || l.contains("-…"))
        .unwrap_or_else(|| panic!("no cut levels in\n{s}"));
    assert!(row.contains('…'), "{row}");
}
