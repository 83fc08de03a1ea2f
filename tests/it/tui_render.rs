//! Rendering of every pane on fixed data with ratatui's `TestBackend`, at
//! 80×24 and 120×40, as insta text snapshots; the "terminal too small"
//! notice; the colour rules (16 named colours, none with no_color); and an
//! ignored timing test of one frame with 2^10 configurations.

use crate::support;

use crossterm::event::KeyCode;
use deltatol::tui::app::{App, Pane};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::style::Color;
use support::tui::{
    app_with_results, app_with_snapshot, chars, key, pane_words, screen, snapshot, study,
    with_infeasible,
};

fn terminal(app: &App, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, app)).unwrap();
    t
}

fn results_app() -> App {
    let mut app = app_with_results(study(4), 2, 4);
    // Choose configuration `a` and put the cursor on `b`.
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

#[test]
fn idle_before_any_run_80x24() {
    let app = App::new(study(3), "fixture", true);
    let s = screen(&app, 80, 24);
    assert!(s.contains("press r to run"), "{s}");
    assert!(s.contains(" idle"), "{s}");
    insta::assert_snapshot!("idle_80x24", s);
}

#[test]
fn results_80x24_histogram() {
    let app = results_app();
    let s = screen(&app, 80, 24);
    assert!(s.contains("Pareto: et std"), "{s}");
    assert!(s.contains("Pareto: et std, |effect|"), "{s}");
    assert!(s.contains("│ = Lenth ME 1.058 (reference)"), "legend: {s}");
    assert!(s.contains("● = significant (1 of 10)"), "legend: {s}");
    assert!(s.contains("● l1 "), "significant bar marked: {s}");
    assert!(
        !s.contains("l1*"),
        "`*` only joins the factors of an interaction: {s}"
    );
    assert!(
        s.contains("a=l1 b=l2 c=l3 d=r1"),
        "the labels' letters: {s}"
    );
    assert!(s.contains('│') || s.contains('┃'), "reference marker: {s}");
    assert!(s.contains("Histogram: et b"), "{s}");
    assert!(s.contains("running round 2 of 4"), "{s}");
    assert!(s.contains("✓ a"), "chosen marked: {s}");
    insta::assert_snapshot!("results_80x24_histogram", s);
}

#[test]
fn results_80x24_effects_and_interactions() {
    let mut app = results_app();
    app.update(key(KeyCode::BackTab)); // Configs → Histogram
    app.update(key(KeyCode::BackTab)); // → Effects
    assert_eq!(app.view.focus, Pane::Effects);
    let s = screen(&app, 80, 24);
    assert!(s.contains("Main effects: et std, um"), "{s}");
    assert!(s.contains("factor"), "{s}");
    assert!(s.contains("0.031●"), "the p column fits at 80 columns: {s}");
    insta::assert_snapshot!("results_80x24_effects", s);
    app.update(key(KeyCode::Char('i')));
    let s = screen(&app, 80, 24);
    assert!(s.contains("Interactions: et"), "{s}");
    assert!(s.contains("l1×l2"), "{s}");
    // the level pairs in the levels' own marks, not letters that clash with the factors'
    assert!(
        s.contains("pair") && s.contains("-+") && s.contains("++"),
        "{s}"
    );
    assert!(!s.contains("a-b-") && !s.contains("a×b "), "{s}");
    insta::assert_snapshot!("results_80x24_interactions", s);
}

#[test]
fn results_80x24_pooled_and_angles() {
    let mut app = results_app();
    for e in chars("p]") {
        app.update(e);
    }
    let s = screen(&app, 80, 24);
    assert!(s.contains("roll all 16 pooled"), "{s}");
    assert!(s.contains("arcsec"), "{s}");
    insta::assert_snapshot!("results_80x24_pooled_roll", s);
}

#[test]
fn results_120x40_all_panes() {
    let app = results_app();
    let s = screen(&app, 120, 40);
    for pane in [
        "Setup:",
        "Pareto:",
        "Main effects:",
        "Histogram:",
        "Configurations:",
    ] {
        assert!(s.contains(pane), "{pane} missing:\n{s}");
    }
    insta::assert_snapshot!("results_120x40", s);
}

#[test]
fn stale_and_editing_120x40() {
    let mut app = results_app();
    app.view.focus = Pane::Setup;
    // Positions row: edit to an invalid value.
    let rows = app.setup_rows();
    app.view.setup.row = rows.iter().position(|r| r.label == "positions").unwrap();
    app.view.setup.col = 0;
    for e in [key(KeyCode::Enter), support::tui::ctrl('u')]
        .into_iter()
        .chain(chars("0"))
        .chain([key(KeyCode::Enter)])
    {
        app.update(e);
    }
    let s = screen(&app, 120, 40);
    assert!(s.contains("monte_carlo.positions"), "{s}");
    assert!(!s.contains("stale"), "nothing changed yet: {s}");
    insta::assert_snapshot!("invalid_edit_120x40", s);
    for e in [key(KeyCode::Esc), key(KeyCode::Down)]
        .into_iter()
        .chain([key(KeyCode::Enter), support::tui::ctrl('u')])
        .chain(chars("40"))
        .chain([key(KeyCode::Enter)])
    {
        app.update(e);
    }
    assert_eq!(app.session.study.monte_carlo.samples, 40);
    let s = screen(&app, 120, 40);
    assert!(s.contains("stale"), "{s}");
    insta::assert_snapshot!("stale_120x40", s);
}

#[test]
fn help_overlay_80x24() {
    let mut app = results_app();
    app.update(key(KeyCode::Char('?')));
    let s = screen(&app, 80, 24);
    assert!(s.contains("Keys"), "{s}");
    assert!(
        s.contains("run, or restart with the edited settings"),
        "{s}"
    );
    insta::assert_snapshot!("help_80x24", s);
    app.update(key(KeyCode::Esc));
    assert!(!screen(&app, 80, 24).contains("run, or restart with the edited settings"));
}

#[test]
fn export_prompt_80x24() {
    let mut app = results_app();
    app.update(key(KeyCode::Char('e')));
    let s = screen(&app, 80, 24);
    assert!(s.contains("export to: fixture-a.toml"), "{s}");
}

#[test]
fn too_small_is_a_notice_not_a_panic() {
    let app = results_app();
    let s = screen(&app, 40, 10);
    assert!(s.contains("terminal too small"), "{s}");
    insta::assert_snapshot!("too_small_40x10", s);
    for (w, h) in [(1, 1), (0, 0), (59, 30), (200, 15), (60, 16)] {
        let _ = screen(&app, w, h);
    }
}

fn colours(t: &Terminal<TestBackend>) -> Vec<Color> {
    t.backend()
        .buffer()
        .content()
        .iter()
        .flat_map(|c| [c.fg, c.bg])
        .collect()
}

#[test]
fn only_named_colours_and_none_without_colour() {
    let mut app = results_app();
    app.no_color = false;
    let t = terminal(&app, 120, 40);
    let used = colours(&t);
    assert!(used.contains(&Color::Red), "significant bars are red");
    assert!(
        used.iter()
            .all(|c| !matches!(c, Color::Rgb(..) | Color::Indexed(_))),
        "only the 16 named colours"
    );
    // and of those the basic eight: an 8-colour terminal shows them, and
    // grey (colour 8) is unreadable on dark themes
    for c in &used {
        assert!(
            matches!(
                c,
                Color::Reset
                    | Color::Black
                    | Color::Red
                    | Color::Green
                    | Color::Yellow
                    | Color::Blue
                    | Color::Magenta
                    | Color::Cyan
                    | Color::Gray
            ),
            "{c:?}"
        );
    }
    assert!(used.contains(&Color::Cyan), "the key hints");
    app.no_color = true;
    let t = terminal(&app, 120, 40);
    assert!(
        colours(&t).iter().all(|c| *c == Color::Reset),
        "no colour at all with no_color"
    );
}

/// `cargo test --release --test it tui_render::frame_time -- --ignored --nocapture`
#[test]
#[ignore]
fn frame_time_with_1024_configurations() {
    let mut app = app_with_results(study(10), 2, 4);
    assert_eq!(app.view.configs.order.len(), 1024);
    app.view.focus = Pane::Configs;
    app.update(key(KeyCode::Char('o'))); // sorted by value
    app.update(key(KeyCode::End));
    let mut t = Terminal::new(TestBackend::new(120, 40)).unwrap();
    t.draw(|f| deltatol::tui::draw(f, &app)).unwrap();
    let n = 200;
    let start = std::time::Instant::now();
    for i in 0..n {
        // Force a full redraw each time: move the cursor.
        app.update(key(if i % 2 == 0 {
            KeyCode::Up
        } else {
            KeyCode::Down
        }));
        t.draw(|f| deltatol::tui::draw(f, &app)).unwrap();
    }
    let per_frame = start.elapsed() / n;
    println!("one 120x40 frame with 1024 configurations: {per_frame:?}");
    assert!(per_frame.as_secs_f64() < 0.005, "{per_frame:?}");
}

#[test]
fn a_cut_column_title_ends_in_an_ellipsis() {
    let mut app = results_app();
    app.view.focus = Pane::Effects;
    app.view.lower_right = Pane::Effects;
    // A p value below 0.001 widens the p column: the names get 5 columns.
    let results = app.session.results.as_mut().unwrap();
    let mut snapshot = (*results.snapshot).clone();
    for a in &mut snapshot.analysis {
        a.main_effects[0].p = Some(0.0001);
    }
    results.snapshot = std::sync::Arc::new(snapshot);
    let s = screen(&app, 80, 24);
    assert!(s.contains("<0.001●"), "{s}");
    assert!(s.contains("fact… "), "{s}");
}

/// Configuration `ab` (3) with 11 of 211 trials infeasible (5.2 %), `a`
/// (1) with 1 of 201 (0.50 %).
fn infeasible_app() -> App {
    let s = study(4);
    let snap = with_infeasible(snapshot(&s, 200, 2, 4), &[(3, 11), (1, 1)]);
    let mut app = app_with_snapshot(s, snap);
    app.view.focus = Pane::Configs;
    app
}

#[test]
fn infeasible_trials_are_shown_and_withhold_significance() {
    let mut app = infeasible_app();
    let s = screen(&app, 100, 32);
    // the table has a column for them, the worst in the error style
    assert!(s.contains("infeas"), "{s}");
    assert!(s.contains("5.2%"), "{s}");
    assert!(s.contains("0.50%"), "{s}");
    // above 1 %: no bar is significant, and the Pareto says why
    assert!(s.contains("no significance drawn: configuration ab"), "{s}");
    assert!(s.contains("● = significant (0 of 10)"), "{s}");
    assert!(!s.contains("● l1"), "no significance mark: {s}");
    // the histogram of configuration ab says so
    app.update(key(KeyCode::Down));
    app.update(key(KeyCode::Down));
    app.update(key(KeyCode::Down));
    let s = screen(&app, 100, 32);
    assert!(s.contains("Histogram: et ab"), "{s}");
    assert!(s.contains("11 infeasible trials (5.2 %) left out"), "{s}");
    insta::assert_snapshot!("infeasible_100x32", s);
    // pooled: all of them
    app.update(key(KeyCode::Char('p')));
    let s = screen(&app, 100, 32);
    assert!(s.contains("12 infeasible trials"), "{s}");
    // and the effects table has no significance mark either
    app.view.focus = Pane::Effects;
    app.view.lower_right = Pane::Effects;
    let s = screen(&app, 100, 32);
    assert!(s.contains("0.500 "), "{s}");
    assert!(!s.contains("0.031●"), "{s}");
}

#[test]
fn below_one_percent_significance_is_drawn_and_the_report_warns() {
    let s = study(4);
    let snap = with_infeasible(snapshot(&s, 200, 4, 4), &[(1, 1)]);
    let report = deltatol::report::text::run_report(&snap, "fixture");
    assert!(
        report.contains(
            "WARNING: infeasible trials (left out of the statistics) in 1 of 16 configurations: a 0.50 %"
        ),
        "{report}"
    );
    assert!(!report.contains("no significance drawn"), "{report}");
    assert!(report.contains("; * significant"), "{report}");
    let app = app_with_snapshot(s.clone(), snap);
    let text = screen(&app, 100, 32);
    assert!(!text.contains("no significance drawn"), "{text}");

    let snap = with_infeasible(snapshot(&s, 200, 4, 4), &[(3, 11), (1, 1)]);
    let report = deltatol::report::text::run_report(&snap, "fixture");
    assert!(
        report.contains("configurations: ab 5.2 %, a 0.50 %"),
        "{report}"
    );
    assert!(
        report.contains(
            "WARNING: no significance drawn: configuration ab has 5.2 % infeasible trials (above 1.0 %)"
        ),
        "{report}"
    );
    let pareto = report
        .lines()
        .skip_while(|l| !l.contains("Pareto of"))
        .take(8)
        .collect::<Vec<_>>();
    assert!(pareto.iter().all(|l| !l.ends_with('*')), "{pareto:?}");
}

/// Opens the editor on `field`, types `text` and presses Enter.
fn refuse(app: &mut App, field: deltatol::tui::setup_fields::Field, text: &str) {
    let rows = app.setup_rows();
    let (row, col) = rows
        .iter()
        .enumerate()
        .find_map(|(i, r)| r.cells.iter().position(|c| *c == field).map(|j| (i, j)))
        .unwrap();
    app.view.focus = Pane::Setup;
    app.view.setup.row = row;
    app.view.setup.col = col;
    app.update(key(KeyCode::Enter));
    app.update(support::tui::ctrl('u'));
    for e in chars(text) {
        app.update(e);
    }
    app.update(key(KeyCode::Enter));
}

/// The words of `text` in order in the screen `s` (which may wrap them).
fn shows_whole(s: &str, text: &str) -> bool {
    let words: Vec<&str> = s.split_whitespace().collect();
    let wanted: Vec<&str> = text.split_whitespace().collect();
    words.windows(wanted.len()).any(|w| w == wanted.as_slice())
}

/// The words of the setup pane (the upper left one), then of the lines
/// below the panes, with the borders taken out.
fn screen_words(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    let setup_w = lines[0].chars().position(|c| c == '┐').unwrap() + 1;
    let last_pane = lines.iter().rposition(|l| l.starts_with('└')).unwrap();
    let mut out = String::new();
    for l in &lines[..=last_pane] {
        out.extend(l.chars().take(setup_w));
        out.push('\n');
    }
    for l in &lines[last_pane + 1..] {
        out.push_str(l);
        out.push('\n');
    }
    out.replace(['│', '┌', '┐', '└', '┘', '─'], " ")
}

#[test]
fn refusal_reasons_are_shown_whole() {
    use deltatol::tui::app::Mode;
    use deltatol::tui::setup_fields::Field;
    for (field, text) in [
        (Field::FactorLow(0), "-1"),
        (Field::Seed, "abc"),
        (Field::FactorParam(0), "nonsense"),
    ] {
        for (w, h) in [(60, 16), (80, 24), (120, 40)] {
            let mut app = App::new(study(3), "fixture", true);
            refuse(&mut app, field, text);
            let Mode::Edit { error: Some(e), .. } = app.mode.clone() else {
                panic!("{field:?} {text}: refused expected, got {:?}", app.mode);
            };
            let s = screen(&app, w, h);
            assert!(
                shows_whole(&screen_words(&s), &e),
                "{field:?} `{text}` at {w}x{h}: {e:?} not whole in\n{s}"
            );
            if (w, h) == (80, 24) {
                insta::assert_snapshot!(
                    format!("refused_{}_80x24", text.trim_start_matches('-')),
                    s
                );
            }
        }
    }
}

#[test]
fn questions_and_messages_on_the_status_lines_wrap_whole() {
    let mut s = study(3);
    s.monte_carlo.positions = u32::MAX;
    let mut app = App::new(s, "fixture", true);
    app.update(key(KeyCode::Char('r')));
    let q = app.question().unwrap();
    for (w, h) in [(60, 16), (80, 24)] {
        let s = screen(&app, w, h);
        assert!(shows_whole(&screen_words(&s), &q), "{q:?} at {w}x{h}:\n{s}");
    }
    insta::assert_snapshot!("long_run_question_60x16", screen(&app, 60, 16));
}

#[test]
fn the_pareto_pane_scrolls_to_every_term() {
    let mut app = app_with_results(study(10), 2, 4);
    app.view.focus = Pane::Pareto;
    let bars: Vec<String> = app.session.analysis().unwrap().0[0]
        .pareto
        .bars
        .iter()
        .map(|b| b.term.clone())
        .collect();
    assert_eq!(bars.len(), 55);
    let s = screen(&app, 80, 24);
    assert!(s.contains("1–6 of 55, 49 smaller, ↑↓ scroll"), "{s}");
    let pane = |s: &str| -> Vec<String> {
        s.lines()
            .filter_map(|l| l.split('│').nth(3).map(str::to_string))
            .collect()
    };
    let mut seen = std::collections::BTreeSet::new();
    for _ in 0..60 {
        for l in pane(&screen(&app, 80, 24)) {
            // the significance mark comes before the term
            if let Some(t) = l.split_whitespace().find(|t| *t != "●") {
                seen.insert(t.to_string());
            }
        }
        app.update(key(KeyCode::Char('j')));
    }
    for b in &bars {
        assert!(seen.contains(b), "{b} never shown: {seen:?}");
    }
    // at the end, the last term is on the last bar line and k scrolls back at once
    let s = screen(&app, 80, 24);
    assert!(s.contains("50–55 of 55, ↑↓ scroll"), "{s}");
    app.update(key(KeyCode::Char('k')));
    let s = screen(&app, 80, 24);
    assert!(s.contains("49–54 of 55"), "{s}");
    app.update(key(KeyCode::Char('g')));
    assert!(screen(&app, 80, 24).contains("1–6 of 55"));
}

#[test]
fn the_help_overlay_scrolls_at_60x16() {
    let mut app = results_app();
    app.update(key(KeyCode::Char('?')));
    let s = screen(&app, 60, 16);
    assert!(s.contains("lines 1–14 of"), "{s}");
    assert!(!s.contains("rank the Pareto by"), "{s}");
    app.update(key(KeyCode::Char('G')));
    let s = screen(&app, 60, 16);
    // (since `O`, the last row, "export the chosen" is one line above the last page)
    for what in [
        "rank the Pareto by",
        "main effects / two-way",
        "histogram: selected",
        "checks: see and edit",
        "analysis: ANOVA",
        "tolerance allocation",
    ] {
        assert!(s.contains(what), "{what}:\n{s}");
    }
    insta::assert_snapshot!("help_end_60x16", s);
    // the last row's last line goes when k scrolls back
    app.update(key(KeyCode::Char('k')));
    assert!(!screen(&app, 60, 16).contains("x stops)"));
    app.update(key(KeyCode::Esc));
    assert!(!app.help);
}

#[test]
fn numbers_are_never_cut_at_60_to_66_columns() {
    let mut s = study(4);
    s.factors[3].low = 0.015;
    s.factors[3].high = 0.15;
    let mut app = app_with_results(s, 2, 4);
    for w in 60..=66 {
        let text = screen(&app, w, 20);
        let setup = pane_words(&text, "Setup:");
        for n in ["0.01", "0.05", "0.015", "0.15"] {
            assert!(setup.iter().any(|t| t == n), "{n} at {w}:\n{text}");
        }
        let pareto = pane_words(&text, "Pareto:").join(" ");
        assert!(pareto.contains("Lenth ME 1.058"), "at {w}:\n{text}");
        for l in text.lines() {
            assert!(!l.contains("0.│") && !l.contains("0.1│"), "at {w}: {l}");
        }
    }
    app.update(key(KeyCode::Char('i')));
    app.update(key(KeyCode::Char('i')));
    let main = screen(&app, 60, 16);
    insta::assert_snapshot!("main_effects_60x16", main);
    app.update(key(KeyCode::Char('i')));
    let inter = screen(&app, 60, 16);
    assert!(
        pane_words(&inter, "Interactions:").contains(&"a×b".to_string()),
        "{inter}"
    );
    insta::assert_snapshot!("interactions_60x16", inter);
}

#[test]
fn the_encoders_note_names_every_factor_that_varies_one() {
    use deltatol::study::{Distribution, Factor, Param};
    let mut s = study(0);
    s.factors = (0..3u8)
        .map(|i| Factor {
            name: format!("q{}", i + 1),
            param: Param::SliderEncoder(Some(i)),
            low: 0.01,
            high: 0.02,
            distribution: Distribution::Uniform,
            ..Default::default()
        })
        .collect();
    let mut app = App::new(s, "fixture", true);
    // the cursor on the encoders' rows
    let rows = app.setup_rows();
    app.view.setup.row = rows.iter().position(|r| r.label == "slider mm").unwrap();
    let text = screen(&app, 80, 24);
    let words = pane_words(&text, "Setup:").join(" ");
    for q in [
        "q1 varies slider_encoder[1]",
        "q2 varies slider_encoder[2]",
        "q3 varies slider_encoder[3]",
    ] {
        assert!(words.contains(q), "{q}:\n{text}");
    }
}

#[test]
fn the_run_line_keeps_the_eta() {
    let mut s = study(4);
    s.name = "thesis".into();
    s.monte_carlo.positions = 100;
    s.monte_carlo.samples = 1000;
    let snap = with_infeasible(snapshot(&s, 200, 2, 4), &[(3, 1)]);
    let app = app_with_snapshot(s, snap);
    let run_line = |w: u16, h: u16| -> String {
        let text = screen(&app, w, h);
        text.lines().rev().nth(1).unwrap().to_string()
    };
    let line = run_line(80, 24);
    for part in ["run", "50%", "ETA 0:01", "/s", "infeasible 1", "thesis"] {
        assert!(line.contains(part), "{part} in {line:?}");
    }
    assert_eq!(
        line,
        " running round 2 of 4  50% ETA 0:01 6.4k/s infeasible 1 · thesis seed 1 100x1000"
    );
    assert!(run_line(120, 40).contains("[#####.....]  50% ETA 0:01"));
    assert!(run_line(120, 40).contains("thesis seed 1 100x1000"));
    let narrow = run_line(60, 16);
    assert!(narrow.contains("ETA 0:01"), "{narrow:?}");
    assert!(narrow.chars().count() <= 60, "{narrow:?}");
}

/// The rows of the pane whose top border holds `title`, inside its borders.
fn pane_rows(s: &str, title: &str) -> Vec<String> {
    let lines: Vec<Vec<char>> = s.lines().map(|l| l.chars().collect()).collect();
    let text: Vec<&str> = s.lines().collect();
    let Some((top, line)) = text.iter().enumerate().find(|(_, l)| l.contains(title)) else {
        return Vec::new();
    };
    let col = line[..line.find(title).unwrap()].chars().count();
    let left = lines[top][..col].iter().rposition(|c| *c == '┌').unwrap();
    let right = left + lines[top][left..].iter().position(|c| *c == '┐').unwrap();
    lines[top + 1..]
        .iter()
        .take_while(|l| l.get(left) != Some(&'└'))
        .map(|l| {
            let mut row: String = l[left + 1..right.min(l.len())].iter().collect();
            row.extend(std::iter::repeat_n(
                ' ',
                (right - left - 1).saturating_sub(row.chars().count()),
            ));
            row
        })
        .collect()
}

#[test]
fn the_histogram_axis_is_the_datas_with_units_and_marks() {
    let mut s = study(4);
    s.checks[0] = deltatol::study::Check {
        response: deltatol::study::Response::Et,
        statistic: deltatol::study::Statistic::P95,
        limit: 40.0,
    };
    let snap = snapshot(&s, 20000, 2, 4);
    let mut app = app_with_snapshot(s, snap);
    app.view.focus = Pane::Histogram;
    for (w, h) in [(80, 24), (120, 40), (250, 60)] {
        let text = screen(&app, w, h);
        let rows = pane_rows(&text, "Histogram:");
        let last = rows.iter().rposition(|r| !r.trim().is_empty()).unwrap();
        let (marks, labels) = (&rows[last - 1], &rows[last]);
        // a magnitude: from 0, with the unit at both ends
        assert!(labels.starts_with("0 um"), "{labels:?}\n{text}");
        assert!(labels.trim_end().ends_with(" um"), "{labels:?}");
        assert!(!labels.contains('-'), "{labels:?}");
        for m in ['m', 'p', 'L'] {
            assert!(marks.contains(m), "{m} in {marks:?}\n{text}");
        }
        assert!(text.contains("check 1 (L) p95 ≤ 40.00 um: "), "{text}");
        // no comb: no blank column between two drawn ones in the bottom row
        let bottom = rows[last - 2].trim_end();
        let first = bottom.find(|c: char| c != ' ').unwrap();
        assert!(
            !bottom[first..].contains(' '),
            "a gap at {w} columns: {bottom:?}\n{text}"
        );
    }
    insta::assert_snapshot!("histogram_marks_120x40", screen(&app, 120, 40));
    // a signed response: ±p95, and pooled draws without a comb too
    app.update(key(KeyCode::Char(']')));
    app.update(key(KeyCode::Char('p')));
    for w in [120, 250] {
        let text = screen(&app, w, 40);
        let rows = pane_rows(&text, "Histogram:");
        let last = rows.iter().rposition(|r| !r.trim().is_empty()).unwrap();
        assert!(rows[last].starts_with('-'), "{:?}", rows[last]);
        assert!(
            rows[last].trim_end().ends_with("arcsec"),
            "{:?}",
            rows[last]
        );
        assert_eq!(
            rows[last - 1].matches('p').count(),
            2,
            "{:?}",
            rows[last - 1]
        );
        let bottom = rows[last - 2].trim_end();
        let first = bottom.find(|c: char| c != ' ').unwrap();
        assert!(
            !bottom[first..].contains(' '),
            "a gap at {w}: {bottom:?}\n{text}"
        );
    }
}

#[test]
fn the_check_column_names_the_failed_checks_and_the_view_shows_them() {
    let mut s = study(4);
    s.checks.push(deltatol::study::Check {
        response: deltatol::study::Response::Et,
        statistic: deltatol::study::Statistic::P95,
        limit: 30.0,
    });
    let mut app = app_with_results(s, 4, 4);
    let text = screen(&app, 80, 24);
    let configs = pane_words(&text, "Configurations:").join(" ");
    // (1) passes both; ab fails std ≤ 7 (1) and p95 ≤ 30 (2)
    assert!(configs.contains("(1) ---- 4.584 pass"), "{text}");
    assert!(configs.contains("ab ++-- 7.758 FAIL 1,2"), "{text}");
    assert!(
        configs.contains("checks: 1 et std ≤ 7.000 um, 2 et p95 ≤ 30.00 um"),
        "{text}"
    );
    app.update(key(KeyCode::Char('C')));
    let text = screen(&app, 100, 32);
    assert!(
        text.contains("Checks: every configuration must meet each"),
        "{text}"
    );
    assert!(text.contains("1  et           std       7 um"), "{text}");
    assert!(text.contains("2  et           p95       30 um"), "{text}");
    assert!(text.contains("of 16"), "{text}");
    insta::assert_snapshot!("checks_view_100x32", text);
    let _ = screen(&app, 60, 16);
}

#[test]
fn the_analysis_view_shows_anova_lenth_contributions_and_the_model() {
    let s = study(4);
    let mut snap = snapshot(&s, 2000, 4, 4);
    snap.analysis =
        deltatol::mc::analyze::analyze_table(&s, &snap.table, deltatol::study::Statistic::Std)
            .unwrap();
    let mut app = app_with_snapshot(s, snap);
    app.update(key(KeyCode::Char('A')));
    let text = screen(&app, 100, 32);
    for part in [
        "Analysis: et std, um",
        "alpha 0.05",
        "pool_order 3",
        "error term: pooled interactions of order ≥ 3",
        "Lenth PSE",
        "reduced model: ",
        "ANOVA",
        "Model",
        "Total",
        "effects, by % contribution",
    ] {
        assert!(text.contains(part), "{part}:\n{text}");
    }
    insta::assert_snapshot!("analysis_view_100x32", text);
    // scrolls to the last effect
    app.update(key(KeyCode::Char('G')));
    let end = screen(&app, 100, 32);
    assert!(!end.contains("ANOVA"), "{end}");
    let _ = screen(&app, 60, 16);
}

#[test]
fn a_plain_terminal_gets_ascii_only() {
    let mut app = results_app();
    app.ascii = true;
    for (w, h) in [(80, 24), (120, 40), (60, 16)] {
        let s = screen(&app, w, h);
        assert!(s.is_ascii(), "{s}");
        assert!(s.contains("+ Setup: fixture ---"), "{s}");
        if w >= 80 {
            assert!(s.contains("! l1"), "the significance mark: {s}");
        }
    }
    insta::assert_snapshot!("ascii_80x24", screen(&app, 80, 24));
    app.update(key(KeyCode::Char('?')));
    assert!(screen(&app, 80, 24).is_ascii());
    app.update(key(KeyCode::Esc));
    app.update(key(KeyCode::Char('C')));
    assert!(screen(&app, 80, 24).is_ascii());
}

#[test]
fn a_report_says_so_on_the_status_line() {
    let s = study(3);
    let mut app = App::new(s.clone(), "merged.state", true);
    let _ = app.open_report(snapshot(&s, 40, 4, 4), "merged.state".into());
    let wide = screen(&app, 100, 32);
    assert!(wide.contains("report, done, read-only"), "{wide}");
    assert!(
        wide.contains("merged.state: a finished run, read-only"),
        "{wide}"
    );
    let narrow = screen(&app, 60, 16);
    assert!(narrow.contains("report"), "{narrow}");
}

#[test]
fn values_show_their_monte_carlo_uncertainty() {
    use std::sync::atomic::AtomicBool;
    let mut s = study(3);
    s.monte_carlo.positions = 48;
    let snap = deltatol::mc::Engine::new(Some(1))
        .unwrap()
        .run(&s, &AtomicBool::new(false), &mut |_| {})
        .unwrap();
    let mut app = app_with_snapshot(s, snap);
    app.view.focus = Pane::Configs;
    let text = screen(&app, 120, 40);
    // the configurations' values, the histogram's mean and std, the effects
    let configs_line = text.lines().find(|l| l.contains("(1)   ---")).unwrap();
    assert!(configs_line.contains(" ± "), "{text}");
    assert!(text.contains("mean(m) ") && text.contains(" ± "), "{text}");
    assert!(text.contains("effect ± u"), "{text}");
    // narrow: the values stay, the uncertainties give way
    let narrow = screen(&app, 60, 16);
    assert!(!narrow.contains("terminal too small"), "{narrow}");
}
