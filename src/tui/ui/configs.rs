//! The configurations pane: the 2^k configurations (treatment label, coded
//! levels, the selected statistic of the selected response, pass/fail
//! against the study's checks, and the infeasible trials when there are
//! any) in the chosen sort order, the cursor and the chosen configuration.
//!
//! The table pages by whole screens and holds only the visible rows, so a
//! frame costs the same for 2^3 and 2^12 configurations. Too narrow, the
//! levels column goes first (the label says the same) and the value is
//! rounded to fit, never cut.

use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Cell, Paragraph, Row, Table, TableState};

use super::{Theme, cut, notice, num_fit, num_u_fit, pane_block, wrap};
use crate::study::{CheckVerdict, Study};
use crate::tui::app::{App, Pane};
use crate::tui::digest::Digest;
use crate::tui::keymap::{Action, normal_key};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let view = &app.view.configs;
    let n = view.order.len();
    let title = format!("Configurations: {n}, sort {}", view.sort.name());
    let block = pane_block(title, Pane::Configs, app, theme, area.width);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.height == 0 {
        return;
    }
    let Some(res) = &app.session.results else {
        let text = format!(
            "no configurations yet: press {} to run",
            normal_key(Action::Run)
        );
        return notice(frame, inner, &text, theme);
    };
    let k = res.snapshot.study.factors.len();
    // The letters of the labels (`a=l1 b=l2 …`) and the checks' numbers
    // above the table, at most three lines and half the pane (the last
    // ends in `…` when cut), none when only a few rows fit.
    let mut legend = letter_legend(&res.snapshot.study, usize::from(inner.width));
    legend.extend(check_legend(&res.snapshot.study, usize::from(inner.width)));
    let legend_h = legend
        .len()
        .min(usize::from(inner.height.saturating_sub(3)) / 2)
        .min(3);
    let mut legend: Vec<String> = legend.into_iter().take(legend_h + 1).collect();
    if legend.len() > legend_h {
        legend.pop();
        if let Some(last) = legend.last_mut() {
            *last = cut(&format!("{last} …"), usize::from(inner.width));
        }
    }
    if !legend.is_empty() {
        let lines: Vec<Line> = legend
            .iter()
            .map(|l| Line::styled(l.clone(), theme.dim()))
            .collect();
        frame.render_widget(
            Paragraph::new(lines),
            Rect {
                height: legend.len() as u16,
                ..inner
            },
        );
    }
    let inner = Rect {
        y: inner.y + legend.len() as u16,
        height: inner.height - legend.len() as u16,
        ..inner
    };
    let response = app.view.response;
    let value_title = format!("{}({response}) {}", app.session.statistic, response.unit());
    // the infeasible column only when a configuration has any
    let infeasible = res.digest.any_infeasible();
    let label_w = k.clamp(5, 12);
    let levels_w = k.clamp(6, 12);
    // room for `42.33 ± 0.05` once the uncertainties are known
    let with_u = res.digest.summaries.iter().any(|s| s.u.mean.is_finite());
    let mut value_w = value_title
        .chars()
        .count()
        .max(if with_u { 16 } else { 10 });
    let width = usize::from(inner.width);
    // `FAIL 1,2`: the numbers of the failed checks (and `no data`)
    let n_checks = res.snapshot.study.checks.len();
    let no_data = res.digest.check_pass.contains(&CheckVerdict::NoData);
    let check_w = if n_checks == 0 {
        5
    } else if no_data {
        (12 + 2 * n_checks).min(18)
    } else {
        (4 + 2 * n_checks).clamp(6, 10)
    };
    // a calibrated run: the other view's value beside (side by side)
    let other_w = 9;
    let fixed = 1 + label_w + check_w + if infeasible { 6 } else { 0 };
    let gaps = if infeasible { 4 } else { 3 };
    let other = app
        .session
        .other_view()
        .filter(|_| fixed + value_w + gaps + other_w + 1 < width);
    let (fixed, gaps) = match other {
        Some(_) => (fixed + other_w, gaps + 1),
        None => (fixed, gaps),
    };
    // a marked configuration (`m`): each row's Δ ± u against it
    let delta_w = 15;
    let marked = view
        .marked
        .filter(|_| fixed + value_w + gaps + delta_w + 1 < width);
    let (fixed, gaps) = match marked {
        Some(_) => (fixed + delta_w, gaps + 1),
        None => (fixed, gaps),
    };
    let levels = fixed + levels_w + value_w + gaps < width;
    if !levels {
        value_w = width.saturating_sub(fixed + gaps).clamp(6, value_w);
    }
    let mut widths = vec![Constraint::Length(1), Constraint::Length(label_w as u16)];
    let mut titles = vec![Cell::from(""), Cell::from("label")];
    if levels {
        widths.push(Constraint::Length(levels_w as u16));
        titles.push(Cell::from("levels"));
    }
    widths.push(Constraint::Length(value_w as u16));
    titles.push(Cell::from(
        Line::from(cut(&value_title, value_w)).right_aligned(),
    ));
    if other.is_some() {
        widths.push(Constraint::Length(other_w as u16));
        let name = if app.session.uncalibrated {
            "calib"
        } else {
            "uncal"
        };
        titles.push(Cell::from(Line::from(name).right_aligned()));
    }
    if let Some(m) = marked {
        widths.push(Constraint::Length(delta_w as u16));
        let title = format!("Δ vs {}", res.digest.label(m));
        titles.push(Cell::from(Line::from(cut(&title, delta_w)).right_aligned()));
    }
    widths.push(Constraint::Length(check_w as u16));
    titles.push(Cell::from("check"));
    if infeasible {
        widths.push(Constraint::Length(6));
        titles.push(Cell::from(Line::from("infeas").right_aligned()));
    }
    let header = Row::new(titles).style(theme.header());
    let rows = (inner.height as usize).saturating_sub(1);
    // whole pages: the first row of the cursor's page
    let offset = view.cursor.checked_div(rows).map_or(0, |page| page * rows);
    let body = view
        .order
        .iter()
        .enumerate()
        .skip(offset)
        .take(rows)
        .map(|(pos, &c)| {
            let chosen = view.chosen == Some(c);
            let (check, check_style) = match res.digest.pass.get(c).copied().flatten() {
                Some(v) if v.passes() => ("pass".to_string(), theme.ok()),
                Some(_) => (cut(&failed_text(&res.digest, c), check_w), theme.error()),
                None => ("—".to_string(), theme.dim()),
            };
            let mut cells = vec![
                Cell::from(if chosen {
                    "✓"
                } else if view.marked == Some(c) {
                    "m"
                } else {
                    ""
                }),
                Cell::from(res.digest.label(c).to_string()),
            ];
            if levels {
                let levels: String = (0..k)
                    .map(|j| if res.digest.high(c, j) { '+' } else { '-' })
                    .collect();
                cells.push(Cell::from(levels));
            }
            cells.push(Cell::from(
                Line::from(num_u_fit(app.config_value(c), app.config_u(c), value_w))
                    .right_aligned(),
            ));
            if let Some(other) = other {
                let v = other
                    .summary(c, app.response_index())
                    .map_or(f64::NAN, |s| s.get(app.session.statistic));
                cells.push(
                    Cell::from(Line::from(num_fit(v, other_w)).right_aligned()).style(theme.dim()),
                );
            }
            if let Some(m) = marked {
                cells.push(if c == m {
                    Cell::from(Line::from("marked").right_aligned()).style(theme.title())
                } else {
                    match app.config_delta(c) {
                        Some(d) => {
                            let text = num_u_fit(d.delta.value, d.delta.u, delta_w - 1);
                            let text = if d.delta.value > 0.0 {
                                format!("+{text}")
                            } else {
                                text
                            };
                            // beyond 2u stands out; within it is dim
                            let style = if d.significant() {
                                theme.title()
                            } else {
                                theme.dim()
                            };
                            Cell::from(Line::from(cut(&text, delta_w)).right_aligned()).style(style)
                        }
                        None => Cell::from(""),
                    }
                });
            }
            cells.push(Cell::from(check).style(check_style));
            if infeasible {
                cells.push(match res.digest.infeasible.get(c) {
                    Some(i) if i.infeasible > 0 => {
                        let style = if i.too_many() {
                            theme.error()
                        } else {
                            theme.stale()
                        };
                        let text = i.percent().replace(' ', "");
                        Cell::from(Line::from(text).right_aligned()).style(style)
                    }
                    _ => Cell::from(""),
                });
            }
            let row = Row::new(cells);
            // the cursor's highlight alone on the cursor's row
            if chosen && pos != view.cursor {
                row.style(theme.title())
            } else {
                row
            }
        });
    let table = Table::new(body, widths)
        .header(header)
        .row_highlight_style(theme.selected());
    let mut state = TableState::default().with_selected(view.cursor.checked_sub(offset));
    frame.render_stateful_widget(table, inner, &mut state);
}

/// `a=l1 b=l2 …`: which factor each letter of a label stands for, wrapped
/// to `width`.
fn letter_legend(study: &Study, width: usize) -> Vec<String> {
    if study.factors.is_empty() {
        return Vec::new();
    }
    let pairs: Vec<String> = study
        .factors
        .iter()
        .enumerate()
        .map(|(j, f)| format!("{}={}", char::from(b'a' + (j as u8 % 26)), f.name))
        .collect();
    wrap(&pairs.join(" "), width)
}

/// `checks: 1 et p95 ≤ 300 um, 2 …` (C opens them), wrapped to `width`.
fn check_legend(study: &Study, width: usize) -> Vec<String> {
    if study.checks.is_empty() {
        return Vec::new();
    }
    let checks: Vec<String> = study
        .checks
        .iter()
        .enumerate()
        .map(|(i, c)| check_name(i, c))
        .collect();
    let text = format!(
        "checks: {} ({} shows them)",
        checks.join(", "),
        normal_key(Action::OpenChecks)
    );
    wrap(&text, width)
}

/// `1 et p95 ≤ 300 um`: check `i` (0-based) as the panes number it.
pub fn check_name(i: usize, c: &crate::study::Check) -> String {
    format!(
        "{} {} {} ≤ {} {}",
        i + 1,
        c.response,
        c.statistic,
        crate::report::number::sig(c.limit),
        c.response.unit()
    )
}

/// `FAIL 1,2`: the checks configuration `c` fails, with the reason when
/// one has no data (`FAIL 1 no data`: no feasible trial).
fn failed_text(digest: &Digest, c: usize) -> String {
    let failed = digest.failed_checks(c);
    let numbers: Vec<String> = failed.iter().map(|(i, _)| (i + 1).to_string()).collect();
    let no_data = failed.iter().any(|(_, v)| *v == CheckVerdict::NoData);
    format!(
        "FAIL {}{}",
        numbers.join(","),
        if no_data { " no data" } else { "" }
    )
}
