//! Plain terminals keep the meaning: every pane of the explorer at 80×24 in
//! UTF-8 and in ASCII (LANG=C, TERM=vt100), as insta snapshots, and each
//! symbol that carries a meaning (`±`, `≥`, `≤`, `→`, `·`, `—`) drawn in
//! ASCII as its stand-in of the glyph table, never as a character that
//! means something else.

use crate::support;

use crossterm::event::KeyCode;
use deltatol::tui::app::{App, Pane};
use deltatol::tui::plain::GLYPHS;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use support::tui::{app_with_results, buffer_text, chars, key, study};

fn screen(app: &App) -> String {
    let mut t = Terminal::new(TestBackend::new(80, 24)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, app)).unwrap();
    buffer_text(t.backend().buffer())
}

/// The UTF-8 and the ASCII screens of `app` at 80×24.
fn both(app: &mut App) -> (String, String) {
    app.ascii = false;
    let utf8 = screen(app);
    app.ascii = true;
    let ascii = screen(app);
    app.ascii = false;
    (utf8, ascii)
}

/// Every symbol that carries a meaning on `utf8` has its stand-in on
/// `ascii`, at least as often; `ascii` is ASCII, 24 lines of 80.
fn keeps_the_meaning(utf8: &str, ascii: &str) {
    assert!(ascii.is_ascii(), "{ascii}");
    assert_eq!(ascii.lines().count(), utf8.lines().count(), "{ascii}");
    for line in ascii.lines() {
        assert!(line.chars().count() <= 80, "{line}");
    }
    for symbol in ["±", "≥", "≤", "→", "·", "—"] {
        let stand_in = GLYPHS
            .iter()
            .find(|g| g.symbol == symbol)
            .map(|g| g.ascii)
            .unwrap();
        let n = utf8.matches(symbol).count();
        assert!(
            ascii.matches(stand_in).count() >= n,
            "{n} × {symbol} on the UTF-8 screen, fewer {stand_in} in ASCII:\n{utf8}\n{ascii}"
        );
    }
}

fn results_app() -> App {
    let mut app = app_with_results(study(4), 2, 4);
    app.view.focus = Pane::Configs;
    for e in [key(KeyCode::Down)]
        .into_iter()
        .chain(chars("c"))
        .chain([key(KeyCode::Down)])
    {
        app.update(e);
    }
    app
}

fn check(app: &mut App, name: &str) -> (String, String) {
    let (utf8, ascii) = both(app);
    keeps_the_meaning(&utf8, &ascii);
    insta::assert_snapshot!(format!("{name}_utf8_80x24"), utf8);
    insta::assert_snapshot!(format!("{name}_ascii_80x24"), ascii);
    (utf8, ascii)
}

#[test]
fn every_pane_in_utf8_and_ascii_80x24() {
    // before a run
    let mut idle = App::new(study(3), "fixture", true);
    let (_, ascii) = check(&mut idle, "idle");
    assert!(ascii.contains("3 -> 8 configurations"), "{ascii}");
    assert!(ascii.contains("Encoders +/-"), "{ascii}");

    // the panes with results: Pareto, histogram, configurations
    let mut app = results_app();
    let (utf8, ascii) = check(&mut app, "results_histogram");
    assert!(utf8.contains(" · "), "{utf8}");
    assert!(ascii.contains(" ; "), "the separator: {ascii}");
    assert!(!ascii.contains(" / "), "a slash reads as division: {ascii}");
    assert!(ascii.contains("<= 7.000"), "the check's limit: {ascii}");
    assert!(ascii.contains("* a "), "the chosen mark: {ascii}");

    // main effects, interactions
    app.update(key(KeyCode::BackTab));
    app.update(key(KeyCode::BackTab));
    check(&mut app, "results_effects");
    app.update(key(KeyCode::Char('i')));
    check(&mut app, "results_interactions");

    // the checks and analysis views, the help
    app.update(key(KeyCode::Char('C')));
    check(&mut app, "checks_view");
    app.update(key(KeyCode::Esc));
    app.update(key(KeyCode::Char('A')));
    let (_, ascii) = check(&mut app, "analysis_view");
    assert!(
        ascii.contains("<-->"),
        "the arrows of the key line: {ascii}"
    );
    app.update(key(KeyCode::Esc));
    app.update(key(KeyCode::Char('?')));
    check(&mut app, "help");
}
