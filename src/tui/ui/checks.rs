//! The checks view (`C`), drawn over the panes: one row per check of the
//! edited study (response, statistic, limit), with the worst configuration
//! and how many pass in the results on screen, the cell under the cursor,
//! the inline editor and the reason an edit was refused.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph};

use super::{Theme, cut, fit_spans, pad, wrap};
use crate::report::number::sig;
use crate::study::{Check, CheckKey, CheckVerdict};
use crate::tui::app::{App, EditField, Mode, with_cursor};
use crate::tui::keymap::{Action, Context, key_name};
use crate::tui::setup_fields::{self as fields, Field};

/// The worst value of check `i` over the configurations on screen (not
/// finite: a configuration without data, which fails), its configuration,
/// and how many configurations pass (of how many): the verdicts of the
/// digest, the ones the configurations pane shows. `None` when the results
/// were not analysed under this check (the re-analysis failed).
fn against_results(app: &App, i: usize, check: &Check) -> Option<(f64, usize, usize, usize)> {
    let r = app.session.results.as_ref()?;
    if r.snapshot.study.checks.get(i) != Some(check) {
        return None;
    }
    let ri = r.snapshot.table.response_index(check.response)?;
    let mut worst: Option<(f64, usize)> = None;
    let mut passing = 0;
    for c in 0..r.digest.configs {
        let s = r.digest.summary(c, ri)?;
        let v = s.get(check.statistic);
        let verdict = *r.digest.check_pass.get(c * r.digest.checks + i)?;
        // no data: fails, and is the worst
        let key = if verdict == CheckVerdict::NoData {
            f64::INFINITY
        } else {
            v
        };
        if worst.is_none_or(|(w, _)| key > w) {
            worst = Some((key, c));
        }
        passing += usize::from(verdict.passes());
    }
    let (w, c) = worst?;
    Some((w, c, passing, r.digest.configs))
}

/// The box the views are drawn in: the panes' area less a margin.
pub fn view_area(panes: Rect) -> Rect {
    let w = panes.width.saturating_sub(4).min(110);
    let h = panes.height.saturating_sub(2);
    Rect {
        x: panes.x + (panes.width - w) / 2,
        y: panes.y + (panes.height - h) / 2,
        width: w,
        height: h,
    }
}

/// Clears the views' box over the panes and draws its frame with `title`
/// and the key line `keys` (each cut to the width, with an ellipsis); the
/// area inside, or `None` when there is no room.
pub fn view_frame(
    frame: &mut Frame,
    panes: Rect,
    theme: &Theme,
    title: &str,
    keys: &str,
) -> Option<Rect> {
    let r = view_area(panes);
    frame.render_widget(Clear, r);
    let room = usize::from(r.width.saturating_sub(2));
    let block = Block::default()
        .borders(Borders::ALL)
        .border_style(theme.border(true))
        .title(Line::styled(cut(title, room), theme.title()))
        .title_bottom(Line::styled(cut(keys, room), theme.title()));
    let inner = block.inner(r);
    frame.render_widget(block, r);
    (inner.height > 0).then_some(inner)
}

pub fn render(frame: &mut Frame, panes: Rect, app: &App, theme: &Theme) {
    let keys = |a: Action| key_name(&[Context::Checks], a);
    let bottom = format!(
        " {} add · {} delete · Enter edit (cycles response, statistic) · {} close ",
        keys(Action::AddCheck),
        keys(Action::DeleteCheck),
        keys(Action::CloseView)
    );
    let title = format!(
        " Checks{}: every configuration must meet each ",
        super::side(app)
    );
    let Some(inner) = view_frame(frame, panes, theme, &title, &bottom) else {
        return;
    };
    let w = usize::from(inner.width);
    let study = &app.session.study;
    let editing = match &app.mode {
        Mode::Edit {
            field: EditField::View(s),
            buffer,
            error,
        } => Some((*s, buffer.as_str(), error.as_deref())),
        _ => None,
    };
    let mut lines = vec![Line::styled(
        fit_text(
            &format!(
                "{} {} {} {} {} {}",
                pad("#", 2),
                pad("response", 12),
                pad("statistic", 9),
                pad("limit", 12),
                pad("worst (configuration)", 24),
                "pass"
            ),
            w,
        ),
        theme.header(),
    )];
    if study.checks.is_empty() {
        lines.push(Line::styled(
            format!(
                "no checks: {} adds one (every configuration must then meet it)",
                keys(Action::AddCheck)
            ),
            theme.dim(),
        ));
    }
    let cursor = app.check_cell();
    for (i, check) in study.checks.iter().enumerate() {
        let mut spans = vec![Span::raw(pad(&(i + 1).to_string(), 3))];
        for (j, cell) in fields::check_cells(i).into_iter().enumerate() {
            let width = [12, 9, 12][j];
            let text = match editing {
                Some((s, buffer, _)) if s == cell => with_cursor(buffer, app.line_cursor),
                _ if cell == Field::Check(i, CheckKey::Limit) => {
                    format!("{} {}", fields::text(study, cell), check.response.unit())
                }
                _ => fields::text(study, cell),
            };
            let style = if cursor == Some(cell) {
                theme.selected()
            } else {
                Style::default()
            };
            spans.push(Span::styled(
                pad(&text, width.max(text.chars().count())),
                style,
            ));
            spans.push(Span::raw(" "));
        }
        let (worst, passing, style) = match against_results(app, i, check) {
            Some((v, c, passing, n)) => (
                format!(
                    "{} ({})",
                    if v.is_finite() {
                        format!("{} {}", sig(v), check.response.unit())
                    } else {
                        CheckVerdict::NoData
                            .reason()
                            .unwrap_or("no data")
                            .to_string()
                    },
                    app.session
                        .results
                        .as_ref()
                        .map_or("?", |r| r.digest.label(c))
                ),
                format!("{passing} of {n}"),
                if passing == n {
                    theme.ok()
                } else {
                    theme.error()
                },
            ),
            None => ("—".into(), "—".into(), theme.dim()),
        };
        spans.push(Span::raw(pad(&worst, 24)));
        spans.push(Span::raw(" "));
        spans.push(Span::styled(passing, style));
        lines.push(Line::from(fit_spans(spans, w)));
    }
    if app.session.stale() && app.session.results.is_some() {
        lines.push(Line::raw(""));
        lines.extend(
            wrap(
                "worst and pass: the results on screen, which are stale (r runs the edited study)",
                w,
            )
            .into_iter()
            .map(|l| Line::styled(l, theme.stale())),
        );
    }
    if let Some((_, _, Some(e))) = editing {
        lines.push(Line::raw(""));
        lines.extend(
            wrap(&format!("✗ {e}"), w)
                .into_iter()
                .map(|l| Line::styled(l, theme.error())),
        );
    }
    frame.render_widget(Paragraph::new(lines), inner);
}

fn fit_text(s: &str, w: usize) -> String {
    super::cut(s, w)
}
