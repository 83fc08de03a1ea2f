//! The one verdict of a check and the 1 % infeasible rule, as every output
//! applies them: the text report, the JSON and the explorer (on the fixed
//! data of `support::tui`).

use crate::support;

use crossterm::event::KeyCode;
use deltatol::tui::app::Pane;
use support::tui::{app_with_snapshot, key, pane_words, screen, snapshot, study, with_infeasible};

/// The JSON applies the 1 % rule as the text report and the explorer do:
/// above it no `pareto.bars[].significant` is true; below it the bars keep
/// their significance.
#[test]
fn the_json_withholds_significance_as_the_text_does() {
    let s = study(4);
    let significant = |snap: &deltatol::mc::Snapshot| -> usize {
        let json = deltatol::report::json::to_string(&deltatol::report::json::RunReport::new(
            snap, "fixture",
        ));
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["analysis"]
            .as_object()
            .unwrap()
            .values()
            .flat_map(|a| a["pareto"]["bars"].as_array().unwrap().clone())
            .filter(|b| b["significant"] == serde_json::Value::Bool(true))
            .count()
    };
    let below = with_infeasible(snapshot(&s, 200, 4, 4), &[(1, 1)]);
    assert!(significant(&below) > 0);
    let above = with_infeasible(snapshot(&s, 200, 4, 4), &[(3, 11), (1, 1)]);
    assert!(
        above
            .analysis
            .iter()
            .any(|a| a.pareto.bars.iter().any(|b| b.significant))
    );
    assert_eq!(significant(&above), 0);
}

/// A configuration without a feasible trial fails its checks everywhere,
/// by the one verdict, with the reason: the configurations pane, the
/// histogram, the checks view, the text report and the JSON.
#[test]
fn a_configuration_without_data_fails_and_says_why() {
    use deltatol::study::CheckVerdict;
    let s = study(4);
    let mut snap = snapshot(&s, 200, 4, 4);
    // configuration a (1): every trial infeasible
    let mut table = (*snap.table).clone();
    let bins = deltatol::mc::BINS + 2;
    for r in 0..table.responses.len() {
        let idx = table.slot(0, 1, r);
        table.moments[idx] = deltatol::mc::Moments::default();
        table.counts[idx * bins..(idx + 1) * bins].fill(0);
    }
    table.infeasible[1] = 200;
    snap.table = std::sync::Arc::new(table);
    let report = deltatol::report::text::run_report(&snap, "fixture");
    assert!(
        report.contains("FAIL et std ≤ 7.000 um: no feasible trial in configuration a"),
        "{report}"
    );
    let json = deltatol::report::json::to_string(&deltatol::report::json::RunReport::new(
        &snap, "fixture",
    ));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["checks"][0]["pass"], serde_json::Value::Bool(false));
    assert_eq!(v["checks"][0]["config"], "a");

    let mut app = app_with_snapshot(s, snap);
    let r = app.session.results.as_ref().unwrap();
    assert_eq!(r.digest.pass[1], Some(CheckVerdict::NoData));
    assert_eq!(r.digest.failed_checks(1), vec![(0, CheckVerdict::NoData)]);
    app.view.focus = Pane::Configs;
    let text = screen(&app, 100, 32);
    let configs = pane_words(&text, "Configurations:").join(" ");
    assert!(configs.contains("a +--- — FAIL 1 no data"), "{text}");
    // the histogram of a: the check fails, and why
    app.update(key(KeyCode::Down));
    let text = screen(&app, 100, 32);
    assert!(text.contains("Histogram: et a"), "{text}");
    let histogram = pane_words(&text, "Histogram:").join(" ");
    assert!(
        histogram.contains("check 1 std ≤ 7.000 um: FAIL (no feasible trial)"),
        "{text}"
    );
    // the checks view: the worst is the configuration without data
    app.update(key(KeyCode::Char('C')));
    let text = screen(&app, 100, 32);
    assert!(text.contains("no feasible trial (a)"), "{text}");
    assert!(text.contains("of 16"), "{text}");
}
