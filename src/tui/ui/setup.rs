//! The setup pane: the editable table of factors, encoders, fixed
//! tolerances, Monte Carlo settings, nominal geometry and working volume,
//! with the cell under the cursor highlighted, the inline editor, and the
//! reason an edit was refused.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};

use super::{Theme, cut, pad, pane_block, wrap};
use crate::tui::app::{App, Mode, Pane};
use crate::tui::setup_fields::{self as fields, Field};

fn dist_short(s: &str, narrow: bool) -> String {
    if narrow {
        s.chars().take(4).collect()
    } else {
        s.to_string()
    }
}

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let title = if app.session.unsaved() {
        format!("Setup: {} (edited)", app.session.study.name)
    } else {
        format!("Setup: {}", app.session.study.name)
    };
    let block = pane_block(title, Pane::Setup, app, theme);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.height == 0 || inner.width == 0 {
        return;
    }
    let width = inner.width as usize;

    // The refusal reason takes the bottom lines while editing, as many as
    // it wraps to (one line is left for the cell being edited).
    let error = error_lines(app, width, inner.height);
    let table = Rect {
        height: inner.height - error.len() as u16,
        ..inner
    };

    let rows = app.setup_rows();
    let h = table.height as usize;
    let max_offset = rows.len().saturating_sub(h);
    let offset = app.view.setup.row.saturating_sub(h / 2).min(max_offset);

    let editing = match &app.mode {
        Mode::Edit { field, buffer, .. } => Some((*field, buffer.as_str())),
        _ => None,
    };
    let focused = app.view.focus == Pane::Setup;

    // Factor columns: letter, name, parameter, low, high, distribution.
    let k = app.session.study.factors.len();
    let name_w = (0..k)
        .map(|i| {
            fields::text(&app.session.study, Field::FactorName(i))
                .chars()
                .count()
        })
        .max()
        .unwrap_or(4)
        .clamp(4, 10);
    let param_w = (0..k)
        .map(|i| {
            fields::text(&app.session.study, Field::FactorParam(i))
                .chars()
                .count()
        })
        .max()
        .unwrap_or(9)
        .clamp(9, 18);
    // Wide: full distribution names; narrow: 4 letters and tighter numbers.
    let narrow = 2 + name_w + 1 + param_w + 1 + 2 * 8 + 10 > width;
    let num_w = if narrow { 6 } else { 7 };

    let mut lines = Vec::with_capacity(h);
    for (i, row) in rows.iter().enumerate().skip(offset).take(h) {
        if row.section {
            lines.push(Line::styled(pad(&row.label, width), theme.header()));
            if row.label.starts_with("Factors") && k > 0 && lines.len() < h {
                // Column titles under the factors' section title.
                let t = format!(
                    "  {} {} {} {} dist",
                    pad("name", name_w),
                    pad("parameter", param_w),
                    pad("low", num_w),
                    pad("high", num_w)
                );
                lines.push(Line::styled(pad(&t, width), theme.dim()));
            }
            continue;
        }
        let mut spans: Vec<Span> = Vec::new();
        let is_factor = matches!(row.cells.first(), Some(Field::FactorName(_)));
        let label_w = if is_factor { 2 } else { 13 };
        spans.push(Span::raw(pad(&row.label, label_w)));
        for (j, field) in row.cells.iter().enumerate() {
            let w = match field {
                Field::FactorName(_) => name_w,
                Field::FactorParam(_) => param_w,
                Field::FactorLow(_) | Field::FactorHigh(_) => num_w,
                Field::FactorDist(_) | Field::ToleranceDist(_) => {
                    if narrow {
                        4
                    } else {
                        10
                    }
                }
                _ => 8,
            };
            let here = focused
                && i == app.view.setup.row
                && j == app.view.setup.col.min(row.cells.len().saturating_sub(1));
            let text = match editing {
                Some((f, buffer)) if f == *field && here => format!("{buffer}▏"),
                _ => {
                    let t = fields::text(&app.session.study, *field);
                    if matches!(field, Field::FactorDist(_) | Field::ToleranceDist(_)) {
                        dist_short(&t, narrow)
                    } else {
                        t
                    }
                }
            };
            let cell = if editing.is_some_and(|(f, _)| f == *field) && here {
                // The editor may grow past the column.
                let room = width.saturating_sub(spans.iter().map(|s| s.width()).sum());
                pad(&text, w.max(text.chars().count()).min(room))
            } else {
                pad(&text, w)
            };
            let style = if here {
                theme.selected()
            } else {
                ratatui::style::Style::default()
            };
            spans.push(Span::styled(cell, style));
            spans.push(Span::raw(" "));
        }
        lines.push(Line::from(spans));
    }
    lines.truncate(h);
    frame.render_widget(Paragraph::new(lines), table);

    if !error.is_empty() {
        let r = Rect {
            y: inner.y + table.height,
            height: error.len() as u16,
            ..inner
        };
        let lines: Vec<Line> = error
            .into_iter()
            .map(|l| Line::styled(l, theme.error()))
            .collect();
        frame.render_widget(Paragraph::new(lines), r);
    }
}

/// The refusal reason of the open editor wrapped to `width`, at most
/// `height - 1` lines; the last ends in `…` when it had to be cut.
fn error_lines(app: &App, width: usize, height: u16) -> Vec<String> {
    let Mode::Edit { error: Some(e), .. } = &app.mode else {
        return Vec::new();
    };
    let mut lines = wrap(&format!("✗ {e}"), width);
    let room = usize::from(height.saturating_sub(1));
    if lines.len() > room {
        lines.truncate(room);
        if let Some(last) = lines.last_mut() {
            *last = cut(&format!("{last} …"), width);
            if !last.ends_with('…') {
                last.pop();
                last.push('…');
            }
        }
    }
    lines
}

/// Whether the setup pane of `area` shows the open editor's refusal reason
/// whole (else the status lines show it too).
pub fn error_fits(app: &App, area: Rect) -> bool {
    let inner = Block::default().borders(Borders::ALL).inner(area);
    match &app.mode {
        Mode::Edit { error: Some(e), .. } => {
            wrap(&format!("✗ {e}"), usize::from(inner.width)).len() < usize::from(inner.height)
        }
        _ => true,
    }
}
