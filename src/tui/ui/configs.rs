//! The configurations pane: the 2^k configurations (treatment label, coded
//! levels, the selected statistic of the selected response, pass/fail
//! against the study's checks) in the chosen sort order, the cursor and the
//! chosen configuration. Only the visible rows are formatted, so a frame
//! costs the same for 2^3 and 2^12 configurations.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, notice, num, pad, pane_block, rpad};
use crate::design::treatment_label;
use crate::tui::app::{App, Pane};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let n = app.config_order.len();
    let title = format!("Configurations: {n}, sort {}", app.sort.name());
    let block = pane_block(title, Pane::Configs, app, theme);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.height == 0 {
        return;
    }
    let Some(res) = &app.results else {
        return notice(frame, inner, "no configurations yet: press r to run", theme);
    };
    let k = res.snapshot.study.factors.len();
    let w = inner.width as usize;
    let label_w = k.clamp(5, 12);
    let levels_w = k.clamp(6, 12);
    let value_title = format!(
        "{}({}) {}",
        app.statistic,
        app.response,
        app.response.unit()
    );
    let value_w = value_title.chars().count().max(10);
    let header = format!(
        "  {} {} {} check",
        pad("label", label_w),
        pad("levels", levels_w),
        rpad(&value_title, value_w),
    );
    let mut lines = vec![Line::styled(pad(&header, w), theme.header())];
    let rows = (inner.height as usize).saturating_sub(1);
    if rows == 0 {
        frame.render_widget(Paragraph::new(lines), inner);
        return;
    }
    let offset = (app.config_cursor / rows) * rows;
    let has_checks = !res.snapshot.study.checks.is_empty();
    for (pos, &c) in app.config_order.iter().enumerate().skip(offset).take(rows) {
        let chosen = app.chosen == Some(c);
        let mark = if chosen { "✓ " } else { "  " };
        let levels: String = (0..k)
            .map(|j| if c >> j & 1 == 1 { '+' } else { '-' })
            .collect();
        let text = format!(
            "{mark}{} {} {} ",
            pad(&treatment_label(c, k), label_w),
            pad(&levels, levels_w),
            rpad(&num(app.config_value(c)), value_w),
        );
        let (check, check_style) = match res.digest.pass.get(c).copied().flatten() {
            Some(true) => ("pass", theme.ok()),
            Some(false) => ("FAIL", theme.error()),
            None if has_checks => ("…", theme.dim()),
            None => ("—", theme.dim()),
        };
        let base = if pos == app.config_cursor {
            theme.selected()
        } else if chosen {
            theme.title()
        } else {
            Style::default()
        };
        lines.push(Line::from(vec![
            Span::styled(text, base),
            Span::styled(check, base.patch(check_style)),
        ]));
    }
    frame.render_widget(Paragraph::new(lines), inner);
}
