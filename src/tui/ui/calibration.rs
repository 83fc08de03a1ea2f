//! The calibration view (`F`), drawn over the panes: a calibrated study's
//! fit as `deltatol run` reports it — the method, its parameters and probe
//! pattern, the condition number, every fit's convergence and iterations,
//! the probe residual RMS, and per fitted parameter its fitted − true
//! scatter — for the configuration under the configurations pane's cursor
//! and all configurations together; then that configuration's statistics
//! calibrated and uncalibrated, and which of the two the panes score.
//! Everything below the title scrolls.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::Line;
use ratatui::widgets::Paragraph;

use super::checks::view_frame;
use super::{Theme, cut, pad, rpad, wrap};
use crate::mc::calibrated::view::{CalibrationSummary, calibration_summary};
use crate::report::calibration::{calibration_report, probe_noise_text};
use crate::report::number::{sig, sig_u};
use crate::tui::app::App;
use crate::tui::keymap::{Action, Context, key_name, normal_key};

pub fn render(frame: &mut Frame, panes: Rect, app: &App, theme: &Theme) {
    let bottom = format!(
        " ↑↓ PgUp PgDn scroll · {} calibrated / uncalibrated · {} close ",
        normal_key(Action::ToggleCalibration),
        key_name(&[Context::Calibration], Action::CloseView)
    );
    let Some(inner) = view_frame(frame, panes, theme, " Calibration: the fit ", &bottom) else {
        return;
    };
    let w = usize::from(inner.width);
    let lines = lines(app, w, theme);
    let page = usize::from(inner.height);
    let first = app.view.calibration.first(lines.len(), page);
    let shown: Vec<Line> = lines.into_iter().skip(first).take(page).collect();
    frame.render_widget(Paragraph::new(shown), inner);
}

/// Every line of the view, wrapped to `w`.
pub fn lines(app: &App, w: usize, theme: &Theme) -> Vec<Line<'static>> {
    let mut out: Vec<Line<'static>> = Vec::new();
    let text = |t: &str, style: Style, out: &mut Vec<Line<'static>>| {
        out.extend(wrap(t, w).into_iter().map(|l| Line::styled(l, style)));
    };
    let plain = Style::default();
    // the fit of the results' study (the edited one before a run)
    let results = app.session.run_results();
    let study = results.map_or(&app.session.study, |r| &*r.snapshot.study);
    let Some(report) = calibration_report(study) else {
        text(
            "this study is not calibrated ([calibration] method none): the robots are used as built",
            theme.dim(),
            &mut out,
        );
        return out;
    };
    text(
        &format!(
            "method {} fits {} from {} ({} points, radius {} mm, on the bed at z = {} mm); probe noise {}, bias {} mm",
            report.method,
            report.parameters.join(", "),
            report.pattern,
            report.probe_points.len(),
            sig(report.probe_radius),
            sig(report.bed_z),
            study
                .probe_noise()
                .map_or_else(String::new, probe_noise_text),
            sig(report.probe_bias),
        ),
        plain,
        &mut out,
    );
    text(
        &format!(
            "condition number {}; {} robots × {} targets per configuration and replicate",
            sig(report.condition),
            report.robots,
            report.targets_per_robot
        ),
        plain,
        &mut out,
    );
    let Some(r) = results else {
        text(
            &format!("no fits yet: {} runs the study", normal_key(Action::Run)),
            theme.dim(),
            &mut out,
        );
        return out;
    };
    let table = &r.snapshot.table;
    let summaries: Vec<CalibrationSummary> = (0..table.configs)
        .filter_map(|c| calibration_summary(study, table, c))
        .collect();
    let robots: u64 = summaries.iter().map(|s| s.robots).sum();
    let unconverged: u64 = summaries.iter().map(|s| s.unconverged).sum();
    let iterations = summaries
        .iter()
        .map(|s| s.iterations_mean * s.robots as f64)
        .sum::<f64>()
        / robots.max(1) as f64;
    let rms_all = (summaries
        .iter()
        .map(|s| s.residual_rms_um.powi(2) * (s.robots - s.unconverged) as f64)
        .sum::<f64>()
        / (robots - unconverged).max(1) as f64)
        .sqrt();
    out.push(Line::raw(""));
    text(
        &format!(
            "all {} configurations: {robots} fits, {} iterations on average; {}; probe residual rms {} µm",
            summaries.len(),
            sig(iterations),
            converged(unconverged),
            sig(rms_all)
        ),
        if unconverged == 0 {
            plain
        } else {
            theme.error()
        },
        &mut out,
    );
    let Some(c) = app.view.configs.selected() else {
        return out;
    };
    let Some(s) = summaries.get(c) else {
        return out;
    };
    let label = r.digest.label(c).to_string();
    text(
        &format!(
            "configuration {label} (the configurations pane's cursor): {} fits, {} iterations (max {}); {}; probe residual rms {} µm, largest robot {} µm",
            s.robots,
            sig(s.iterations_mean),
            sig(s.iterations_max),
            converged(s.unconverged),
            sig_u(s.residual_rms_um, s.residual_rms_u),
            sig(s.residual_max_um)
        ),
        if s.unconverged == 0 {
            plain
        } else {
            theme.error()
        },
        &mut out,
    );
    out.push(Line::raw(""));
    text(
        &format!("fitted − true in configuration {label}:"),
        theme.header(),
        &mut out,
    );
    let head = format!(
        "  {} {} {} {} {} unit",
        pad("parameter", 14),
        rpad("mean", 10),
        rpad("std ± u", 18),
        rpad("min", 10),
        rpad("max", 10)
    );
    out.push(Line::styled(cut(&head, w), theme.header()));
    for p in &s.parameters {
        let row = format!(
            "  {} {} {} {} {} {}",
            pad(&p.param.name(), 14),
            rpad(&sig(p.mean), 10),
            rpad(&sig_u(p.std, p.u_std), 18),
            rpad(&sig(p.min), 10),
            rpad(&sig(p.max), 10),
            p.param.unit()
        );
        out.push(Line::raw(cut(&row, w)));
    }
    // the configuration calibrated and uncalibrated, and which the panes show
    let statistic = app.session.statistic;
    out.push(Line::raw(""));
    text(
        &format!("configuration {label}, {statistic}: calibrated / uncalibrated"),
        theme.header(),
        &mut out,
    );
    if let Some(uncal) = r.digest.uncalibrated.as_ref() {
        let cell = |d: &crate::tui::digest::Digest, i: Option<usize>| {
            i.and_then(|i| d.summary(c, i)).map_or_else(
                || "—".to_string(),
                |s| sig_u(s.get(statistic), s.u_of(statistic)),
            )
        };
        for (ri, resp) in table.responses.iter().enumerate() {
            let row = format!(
                "  {} {} / {} {}",
                pad(resp.name(), 12),
                rpad(&cell(&r.digest, Some(ri)), 16),
                rpad(
                    &cell(&uncal.digest, uncal.snapshot.table.response_index(*resp)),
                    16
                ),
                resp.unit()
            );
            out.push(Line::raw(cut(&row, w)));
        }
    }
    text(
        &format!(
            "the panes, checks, analysis and map score the robots {} ({} shows the other side)",
            if app.session.uncalibrated {
                "UNCALIBRATED"
            } else {
                "calibrated"
            },
            normal_key(Action::ToggleCalibration)
        ),
        theme.stale(),
        &mut out,
    );
    out
}

fn converged(unconverged: u64) -> String {
    if unconverged == 0 {
        "every fit converged".into()
    } else {
        format!("{unconverged} fits did NOT converge (their robots' trials are counted infeasible)")
    }
}
