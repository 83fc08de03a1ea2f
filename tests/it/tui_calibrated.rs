//! Calibrated studies show the fit (issue 26 item 4): the setup pane names
//! the method the study runs, `F` shows the rows `deltatol run` prints
//! (condition number, convergence, probe residual RMS, fitted − true), and
//! every view says which robots it scores, calibrated or uncalibrated (`u`).

use crate::support;

use std::sync::atomic::AtomicBool;

use crate::support::tui::feed;
use crossterm::event::KeyCode;
use deltatol::mc::Engine;
use deltatol::mc::calibrated::view::calibration_summary;
use deltatol::report::number::{sig, sig_u};
use deltatol::tui::app::{App, Overlay};
use support::tui::{app_with_snapshot, chars, key, screen};

fn small_calibrated() -> deltatol::study::Study {
    let mut s = deltatol::preset::load("calibrated").unwrap();
    s.monte_carlo.samples = 200;
    s.monte_carlo.positions = 40;
    s
}

fn title_line<'a>(s: &'a str, start: &str) -> &'a str {
    s.lines()
        .find(|l| l.contains(start))
        .unwrap_or_else(|| panic!("no {start:?} in\n{s}"))
}

#[test]
fn the_setup_pane_names_the_method_the_study_runs() {
    let section = |app: &App| {
        app.setup_rows()
            .into_iter()
            .find(|r| r.section && r.label.starts_with("Calibration"))
            .map(|r| r.label)
            .unwrap()
    };
    let app = App::new(small_calibrated(), "calibrated", true);
    let title = section(&app);
    assert!(
        title.starts_with(
            "Calibration: method standard6 (6 parameters) from rrf10, condition number 11.59"
        ),
        "{title}"
    );
    let mut plain = small_calibrated();
    plain.calibration = None;
    let app = App::new(plain, "thesis", true);
    assert_eq!(
        section(&app),
        "Calibration: method none, the robots uncalibrated"
    );
}

#[test]
fn f_shows_the_fit_and_every_view_says_which_robots_it_scores() {
    let study = small_calibrated();
    let snap = Engine::new(Some(2))
        .unwrap()
        .run(&study, &AtomicBool::new(false), &mut |_| {})
        .unwrap();
    let first = calibration_summary(&snap.study, &snap.table, 0).unwrap();
    let mut app = app_with_snapshot(study, snap);

    feed(&mut app, chars("F"));
    assert_eq!(app.view.overlay, Some(Overlay::Calibration));
    let s = screen(&app, 160, 48);
    for want in [
        "method standard6 fits endstop[1], endstop[2], endstop[3], radius, tower_angle[1], tower_angle[2] from rrf10",
        "condition number",
        "every fit converged",
        "fitted − true in configuration (1):",
        "the panes, checks, analysis and map score the robots calibrated",
    ] {
        assert!(s.contains(want), "{want:?} in\n{s}");
    }
    // the configuration's numbers, as the run's report computes them
    let rms = sig_u(first.residual_rms_um, first.residual_rms_u);
    assert!(
        s.contains(&format!("probe residual rms {rms} µm")),
        "{rms}\n{s}"
    );
    let endstop = &first.parameters[0];
    let row = title_line(&s, "  endstop[1]");
    assert!(row.contains(&sig_u(endstop.std, endstop.u_std)), "{row}");
    assert!(row.contains(&sig(endstop.mean)), "{row}");
    assert!(row.contains(&format!("{} um", sig(endstop.max))), "{row}");
    // on a plain terminal at 80×24: ASCII, ± as +/-
    app.ascii = true;
    let plain = screen(&app, 80, 24);
    assert!(plain.is_ascii() && plain.contains("+/-"), "{plain}");
    app.ascii = false;

    // the checks and analysis views say which robots they score
    feed(&mut app, chars("C"));
    let s = screen(&app, 160, 48);
    assert!(
        title_line(&s, "Checks").contains("Checks (calibrated robots)"),
        "{s}"
    );
    let count = |app: &App| {
        let d = &app.session.results.as_ref().unwrap().digest;
        let n = d
            .pass
            .iter()
            .filter(|v| v.is_some_and(|v| v.passes()))
            .count();
        format!("{n} of {}", d.configs)
    };
    assert!(s.contains(&count(&app)), "{s}");
    feed(&mut app, chars("u"));
    assert!(app.session.uncalibrated);
    let s = screen(&app, 160, 48);
    assert!(
        title_line(&s, "Checks").contains("Checks (UNCALIBRATED robots)"),
        "{s}"
    );
    assert!(s.contains(&count(&app)), "the uncalibrated verdicts: {s}");
    feed(&mut app, vec![key(KeyCode::Esc)]);
    feed(&mut app, chars("A"));
    let s = screen(&app, 160, 48);
    assert!(
        title_line(&s, "Analysis:").contains("(UNCALIBRATED robots)"),
        "{s}"
    );
    feed(&mut app, vec![key(KeyCode::Esc)]);
    feed(&mut app, chars("F"));
    let s = screen(&app, 160, 48);
    assert!(
        s.contains("score the robots UNCALIBRATED"),
        "the fit view says so too: {s}"
    );
    assert!(
        s.contains("every fit converged"),
        "the fit is the run's: {s}"
    );
}
