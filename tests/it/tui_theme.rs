//! Colours (issue 26 item 11): one meaning per colour, and a light theme
//! (`T`, `DELTATOL_THEME=light`) that uses neither yellow nor cyan, which
//! fade on a white background.

use crate::support;

use std::collections::BTreeSet;

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::style::Color;

use deltatol::tui::app::App;
use support::tui::{app_with_results, chars, study};

/// The foreground colours drawn at 120×40, and those of the Pareto's
/// reference line (`│` or `┃` in its pane, right of the names).
fn colours(app: &App) -> (BTreeSet<String>, BTreeSet<String>) {
    let mut t = Terminal::new(TestBackend::new(120, 40)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, app)).unwrap();
    let buf = t.backend().buffer();
    let mut all = BTreeSet::new();
    let mut reference = BTreeSet::new();
    for y in 0..40 {
        for x in 0..120 {
            let cell = &buf[(x, y)];
            if cell.fg != Color::Reset {
                all.insert(format!("{:?}", cell.fg));
            }
            if cell.symbol() == "┃" {
                reference.insert(format!("{:?}", cell.fg));
            }
        }
    }
    (all, reference)
}

#[test]
fn t_toggles_a_light_palette_without_yellow_or_cyan() {
    let mut app = app_with_results(study(4), 2, 4);
    app.no_color = false;
    let (dark, reference) = colours(&app);
    assert!(dark.contains("Cyan"), "{dark:?}");
    assert_eq!(
        reference,
        BTreeSet::from(["Magenta".to_string()]),
        "the reference line is not yellow, which says stale"
    );
    for e in chars("T") {
        app.update(e);
    }
    assert!(app.light);
    let (light, reference) = colours(&app);
    assert!(
        !light.contains("Yellow") && !light.contains("Cyan"),
        "{light:?}"
    );
    assert!(light.contains("Blue"), "{light:?}");
    assert_eq!(reference, BTreeSet::from(["Magenta".to_string()]));
    assert!(app.message.clone().unwrap().1.contains("light background"));
    for e in chars("T") {
        app.update(e);
    }
    assert!(!app.light);
    assert_eq!(colours(&app).0, dark, "and back");
}

#[test]
fn deltatol_theme_names_light_or_dark() {
    use deltatol::tui::light_theme;
    assert!(!light_theme(None).unwrap());
    assert!(!light_theme(Some("dark")).unwrap());
    assert!(light_theme(Some("light")).unwrap());
    assert!(light_theme(Some(" light ")).unwrap());
    let e = light_theme(Some("blue")).unwrap_err().to_string();
    assert!(
        e.contains("DELTATOL_THEME=blue: must be `light` or `dark`"),
        "{e}"
    );
}
