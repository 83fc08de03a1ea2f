//! No key loses work: every edit of the study undoes (`z`) to the study
//! before it, bit for bit, and redoes (`Z`); `d` asks before it deletes a
//! factor, a tolerance or a check; the message log (`L`) keeps what each
//! key did and scrolls.

use crate::support;

use crate::support::tui::{feed, goto};
use crossterm::event::KeyCode;
use deltatol::study::Study;
use deltatol::tui::app::{App, Mode, Pane};
use deltatol::tui::setup_fields::Field;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use support::tui::{buffer_text, chars, ctrl, key, study};

fn edit(app: &mut App, field: Field, text: &str) {
    goto(app, field);
    let mut ev = vec![key(KeyCode::Enter), ctrl('u')];
    ev.extend(chars(text));
    ev.push(key(KeyCode::Enter));
    feed(app, ev);
}

/// The study as bits: its preset TOML and every field, floats as the
/// shortest text that reads back to the same bits.
fn bits(s: &Study) -> String {
    format!("{}\n{s:?}", deltatol::preset::to_toml(s, ""))
}

fn screen(app: &App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, app)).unwrap();
    buffer_text(t.backend().buffer())
}

#[test]
fn every_edit_undoes_to_the_study_before_it_bit_for_bit_and_redoes() {
    let mut app = App::new(study(3), "fixture", true);
    let mut states = vec![bits(&app.session.study)];
    let mut keep = |app: &App| states.push(bits(&app.session.study));
    // a level, a choice, a setting
    edit(&mut app, Field::FactorLow(0), "0.0123456789");
    keep(&app);
    goto(&mut app, Field::FactorDist(1));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    keep(&app);
    edit(&mut app, Field::Samples, "33");
    keep(&app);
    // a factor added, one deleted (after y)
    goto(&mut app, Field::EncoderSlider);
    feed(&mut app, chars("a"));
    keep(&app);
    goto(&mut app, Field::FactorName(0));
    feed(&mut app, chars("dy"));
    keep(&app);
    // a check added, its limit edited, one deleted; alpha edited
    feed(&mut app, chars("Ca"));
    keep(&app);
    feed(&mut app, vec![key(KeyCode::Enter), ctrl('u')]);
    feed(&mut app, chars("12.5"));
    feed(&mut app, vec![key(KeyCode::Enter)]);
    keep(&app);
    feed(&mut app, chars("gdy"));
    keep(&app);
    feed(&mut app, vec![key(KeyCode::Esc)]);
    feed(&mut app, chars("A"));
    feed(&mut app, vec![key(KeyCode::Enter), ctrl('u')]);
    feed(&mut app, chars("0.01"));
    feed(&mut app, vec![key(KeyCode::Enter), key(KeyCode::Esc)]);
    keep(&app);
    assert_eq!(states.len(), 10);
    for w in states.windows(2) {
        assert_ne!(w[0], w[1], "each step is an edit");
    }
    // undo, one edit at a time, back to the start
    for want in states.iter().rev().skip(1) {
        feed(&mut app, chars("z"));
        assert_eq!(&bits(&app.session.study), want);
    }
    assert!(app.message.clone().unwrap().1.starts_with("undone: "));
    feed(&mut app, chars("z"));
    assert_eq!(app.message.clone().unwrap().1, "nothing to undo");
    assert_eq!(bits(&app.session.study), states[0]);
    // redo, to the end
    for want in states.iter().skip(1) {
        feed(&mut app, chars("Z"));
        assert_eq!(&bits(&app.session.study), want);
    }
    feed(&mut app, chars("Z"));
    assert_eq!(app.message.clone().unwrap().1, "nothing to redo");
    // a new edit after an undo forgets the redo
    feed(&mut app, chars("zz"));
    edit(&mut app, Field::Seed, "7");
    feed(&mut app, chars("Z"));
    assert_eq!(app.message.clone().unwrap().1, "nothing to redo");
}

#[test]
fn d_asks_before_it_deletes_and_n_keeps_everything() {
    let mut app = App::new(study(2), "fixture", true);
    let before = bits(&app.session.study);
    goto(&mut app, Field::FactorHigh(1));
    feed(&mut app, chars("d"));
    assert!(matches!(app.mode, Mode::ConfirmDestructive { .. }));
    let q = app.question().unwrap();
    assert_eq!(
        q,
        "delete factor l2 on link_length[2] (levels 0.01 and 0.05)? (y/n; z undoes)"
    );
    assert!(screen(&app, 100, 32).contains(&q));
    feed(&mut app, chars("n"));
    assert_eq!(app.mode, Mode::Normal);
    assert_eq!(bits(&app.session.study), before);
    // Esc is no too
    feed(&mut app, chars("d"));
    feed(&mut app, vec![key(KeyCode::Esc)]);
    assert_eq!(bits(&app.session.study), before);
    // the checks view asks as well
    feed(&mut app, chars("Cd"));
    assert!(app.question().unwrap().starts_with("delete check 1 et std"));
    feed(&mut app, chars("n"));
    assert_eq!(app.session.study.checks.len(), 1);
    feed(&mut app, chars("dy"));
    assert!(app.session.study.checks.is_empty());
    feed(&mut app, chars("z"));
    assert_eq!(bits(&app.session.study), before);
}

#[test]
fn the_log_keeps_what_each_key_did_and_scrolls() {
    let mut app = App::new(study(2), "fixture", true);
    for i in 0..30 {
        edit(&mut app, Field::Seed, &(i + 2).to_string());
    }
    goto(&mut app, Field::FactorName(0));
    feed(&mut app, chars("dy"));
    feed(&mut app, chars("z"));
    assert!(app.log.len() >= 32, "{:?}", app.log);
    feed(&mut app, chars("L"));
    assert!(app.log_open);
    let s = screen(&app, 100, 32);
    assert!(s.contains("Messages: "), "{s}");
    // it opens on the newest
    assert!(s.contains("undone: deleted factor l1"), "{s}");
    assert!(s.contains("deleted factor l1 on link_length[1]"), "{s}");
    assert!(!s.contains("seed: 2 (z undoes)"), "{s}");
    // and scrolls back to the oldest
    feed(&mut app, chars("g"));
    let s = screen(&app, 100, 32);
    assert!(s.contains("  1 seed: 2 (z undoes)"), "{s}");
    // other keys do nothing while it is open; Esc closes it
    feed(&mut app, chars("d"));
    assert_eq!(app.mode, Mode::Normal);
    feed(&mut app, vec![key(KeyCode::Esc)]);
    assert!(!app.log_open);
}

/// The configuration rows on screen: lines whose second word is a levels
/// pattern of `k` marks.
fn config_rows(s: &str, k: usize) -> usize {
    s.lines()
        .filter(|l| {
            let left: String = l.chars().take(40).collect();
            left.split_whitespace()
                .any(|w| w.len() == k && w.chars().all(|c| c == '+' || c == '-'))
        })
        .count()
}

#[test]
fn g_and_end_fill_the_configurations_pane_and_missing_responses_say_so() {
    for k in [5, 6, 7] {
        let mut app = support::tui::app_with_results(study(k), 2, 4);
        app.view.focus = Pane::Configs;
        let first = config_rows(&screen(&app, 80, 24), k);
        assert!(first > 2, "{first}");
        feed(&mut app, chars("G"));
        let s = screen(&app, 80, 24);
        assert_eq!(config_rows(&s, k), first, "2^{k}: a full last page\n{s}");
        feed(&mut app, chars("9"));
        let m = app.message.clone().unwrap().1;
        assert!(m.starts_with("no response 9: the study has"), "{m}");
    }
}
