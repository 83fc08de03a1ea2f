//! The allocation view (`O`), drawn over the panes: where the allocation
//! is, then per factor the half-width (its ISO grade), its cost and its
//! percent contribution to the chosen check's statistic as a bar, the
//! total against the cheapest passing run of the factorial, and the
//! verified checks with their Monte Carlo uncertainty.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::checks::view_frame;
use super::{Theme, cut, fit_spans, num_fit, pad, rpad, wrap};
use crate::optimize::{Allocation, MAX_RUNS, Progress, Verdict};
use crate::report::allocation::{binding_text, check_name, half_width};
use crate::report::number::{sig, sig_u};
use crate::tui::app::{AllocationStatus, App};
use crate::tui::keymap::{Action, Context, key_name, normal_key};

pub fn render(frame: &mut Frame, panes: Rect, app: &App, theme: &Theme) {
    let keys = |a: Action| key_name(&[Context::Allocation], a);
    let bottom = format!(
        " {} apply · {} stop · ←→ check · ↑↓ scroll · {} close ",
        keys(Action::ApplyAllocation),
        keys(Action::CancelOptimize),
        keys(Action::CloseView)
    );
    // the allocation verifies its answer on the run's own (calibrated) robots
    let robots = if app.session.study.calibrated().is_some() {
        " (calibrated robots)"
    } else {
        ""
    };
    let title =
        format!(" Tolerance allocation{robots}: the cheapest tolerances meeting every check ");
    let Some(inner) = view_frame(frame, panes, theme, &title, &bottom) else {
        return;
    };
    let w = usize::from(inner.width);
    let mut lines: Vec<Line<'static>> = Vec::new();
    let job = &app.allocation;
    let text = |lines: &mut Vec<Line<'static>>, t: &str, style: Style| {
        lines.extend(wrap(t, w).into_iter().map(|l| Line::styled(l, style)));
    };
    match &job.status {
        AllocationStatus::Idle => text(
            &mut lines,
            &format!(
                "{} allocates the edited study",
                normal_key(Action::Optimize)
            ),
            theme.dim(),
        ),
        AllocationStatus::Running(p) => {
            let what = match p {
                None => "starting".to_string(),
                Some(Progress::Factorial {
                    trials_done,
                    trials_total,
                }) => format!(
                    "the factorial run: {:.0} % — the models are fitted to it, then candidates are verified",
                    100.0 * *trials_done as f64 / (*trials_total).max(1) as f64
                ),
                Some(Progress::Verifying { run }) => format!(
                    "verification run {run} (at most {MAX_RUNS}): a Monte Carlo run of the candidate"
                ),
            };
            text(&mut lines, &format!("running: {what}"), theme.stale());
        }
        AllocationStatus::Failed(m) => text(&mut lines, &format!("✗ {m}"), theme.error()),
        AllocationStatus::Cancelled => text(
            &mut lines,
            &format!("stopped ({} starts it again)", normal_key(Action::Optimize)),
            theme.dim(),
        ),
        AllocationStatus::Done(a) => {
            if job.stale(&app.session.study) {
                text(
                    &mut lines,
                    &format!(
                        "of an earlier version of the study ({} allocates the edited one)",
                        normal_key(Action::Optimize)
                    ),
                    theme.stale(),
                );
            }
            answer(&mut lines, a, app, theme, w);
        }
    }
    let height = usize::from(inner.height);
    let first = app.view.allocation.scroll.first(lines.len(), height);
    let shown: Vec<Line> = lines.into_iter().skip(first).take(height).collect();
    frame.render_widget(Paragraph::new(shown), inner);
}

/// The answer's lines.
fn answer(lines: &mut Vec<Line<'static>>, a: &Allocation, app: &App, theme: &Theme, w: usize) {
    let headline = match a.verdict {
        Verdict::Found => {
            let corner = match (&a.corner, a.saving_percent()) {
                (Some(c), Some(s)) => format!(
                    ", {s:.1} % less than the cheapest passing run of the factorial (configuration {}, cost {})",
                    c.label,
                    sig(c.cost)
                ),
                (Some(c), None) => format!(
                    "; the cheapest passing run of the factorial (configuration {}) costs {}",
                    c.label,
                    sig(c.cost)
                ),
                (None, _) => "; no run of the factorial passes every check".into(),
            };
            let fallback = a.fallback.as_ref().map_or(String::new(), |f| {
                format!(
                    " · fell back to run {} of the factorial (the checked values do not grow \
                     with every half-width, as the search's models assume)",
                    f.corner
                )
            });
            format!(
                "found: total cost {}{corner} · {} verification run{}{fallback}",
                sig(a.total_cost),
                a.runs.len(),
                if a.runs.len() == 1 { "" } else { "s" }
            )
        }
        Verdict::Infeasible => format!(
            "NO ALLOCATION: with every factor at its tightest {} still fail{}",
            a.failing()
                .map(|c| check_name(&c.check))
                .collect::<Vec<_>>()
                .join(", "),
            if a.failing().count() == 1 { "s" } else { "" }
        ),
    };
    let style = if a.verdict == Verdict::Found {
        theme.ok()
    } else {
        theme.error()
    };
    lines.extend(
        wrap(&headline, w)
            .into_iter()
            .map(|l| Line::styled(l, style)),
    );
    lines.push(Line::raw(""));
    let shown_check = app
        .view
        .allocation
        .check
        .min(a.checks.len().saturating_sub(1));
    let (name_w, param_w, hw_w, grade_w, cost_w, pct_w) = (8, 15, 12, 5, 7, 6);
    let fixed = name_w + param_w + hw_w + grade_w + cost_w + pct_w + 6;
    let bar_w = w.saturating_sub(fixed + 7).min(40);
    // bars to the largest share, so that they read at any width
    let largest = a
        .factors
        .iter()
        .filter_map(|f| f.contributions.get(shown_check).copied())
        .filter(|p| p.is_finite())
        .fold(0.0f64, f64::max);
    let what = a.checks.get(shown_check).map_or(String::new(), |c| {
        format!(
            "% of c{} {} {} (bar: to the largest)",
            shown_check + 1,
            c.check.response,
            c.check.statistic
        )
    });
    lines.push(Line::styled(
        cut(
            &format!(
                "{} {} {} {} {} {}",
                pad("factor", name_w),
                pad("parameter", param_w),
                rpad("half-width", hw_w),
                pad("grade", grade_w),
                rpad("cost", cost_w),
                what
            ),
            w,
        ),
        theme.header(),
    ));
    for f in &a.factors {
        let pct = f
            .contributions
            .get(shown_check)
            .copied()
            .unwrap_or(f64::NAN);
        let filled = if pct.is_finite() && largest > 0.0 {
            ((pct.clamp(0.0, largest) / largest) * bar_w as f64).round() as usize
        } else {
            0
        };
        let spans = vec![
            Span::raw(format!(
                "{} {} {} {} {} ",
                pad(&f.name, name_w),
                pad(&f.param.to_string(), param_w),
                rpad(&half_width(f.half_width, f.param.unit()), hw_w),
                pad(&f.grade.map_or("—".to_string(), |g| g.to_string()), grade_w),
                rpad(&num_fit(f.cost, cost_w), cost_w),
            )),
            Span::raw(rpad(&percent(pct), pct_w)),
            Span::raw(" "),
            Span::styled("█".repeat(filled), theme.bar()),
            Span::raw(f.at.map_or(String::new(), |e| format!(" at {}", e.name()))),
        ];
        lines.push(Line::from(fit_spans(spans, w)));
    }
    let rest = a
        .checks
        .get(shown_check)
        .map_or(f64::NAN, |c| c.rest_percent);
    lines.push(Line::raw(cut(
        &format!(
            "{} {} {}",
            pad("rest", name_w),
            pad(
                "fixed tolerances, encoders, model",
                param_w + hw_w + grade_w + cost_w + 3
            ),
            rpad(&percent(rest), pct_w),
        ),
        w,
    )));
    lines.push(Line::raw(cut(
        &format!(
            "{} {} {}",
            pad("total", name_w),
            pad("", param_w + hw_w + grade_w + 2),
            rpad(&num_fit(a.total_cost, cost_w), cost_w),
        ),
        w,
    )));
    lines.push(Line::raw(""));
    lines.push(Line::styled(
        cut("checks, verified (pass: value + 2u within the limit):", w),
        theme.header(),
    ));
    for (i, c) in a.checks.iter().enumerate() {
        let marker = if i == shown_check { ">" } else { " " };
        let spans = vec![
            Span::raw(format!(
                "{marker}c{} {}: {} {} ",
                i + 1,
                check_name(&c.check),
                sig_u(c.value, c.u),
                c.check.response.unit()
            )),
            Span::styled(
                if c.pass { "pass" } else { "FAIL" },
                if c.pass { theme.ok() } else { theme.error() },
            ),
            Span::raw(format!(
                "{}, model {}",
                binding_text(a, c),
                sig(c.model_value)
            )),
        ];
        lines.push(Line::from(fit_spans(spans, w)));
    }
    if a.verdict == Verdict::Found {
        lines.push(Line::raw(""));
        lines.extend(
            wrap(
                &format!(
                    "{} replaces the edited study by this allocation (one configuration, the factors as fixed tolerances) and runs it",
                    key_name(&[Context::Allocation], Action::ApplyAllocation)
                ),
                w,
            )
            .into_iter()
            .map(|l| Line::styled(l, theme.dim())),
        );
    }
}

fn percent(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1}", if x.abs() < 0.05 { 0.0 } else { x })
    } else {
        "—".into()
    }
}
