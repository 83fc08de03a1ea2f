//! The `?` overlay: every key of the explorer. [`KEYS`] is the one list
//! (the README's key table is copied from it).

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Clear, Paragraph};

use super::{Theme, pad};

pub const KEYS: &[(&str, &str)] = &[
    ("q / Ctrl-C", "quit (asks y/n when there are unsaved edits)"),
    ("?", "this help (Esc or ? closes it)"),
    ("Tab / Shift-Tab", "next / previous pane"),
    ("arrows / h j k l", "move (cells, configurations, scroll)"),
    ("PgUp PgDn g G", "page / first / last"),
    ("Enter", "edit the cell (cycles choices) / confirm"),
    ("Esc", "cancel the edit or prompt"),
    (
        "a / d",
        "setup: add a factor (on an encoder row: make it one) / delete",
    ),
    ("r", "run, or restart with the edited settings"),
    ("x", "cancel the run"),
    ("[ ] or 1-9", "previous / next response, or response n"),
    ("s", "cycle the statistic: std, mean, rms, p95"),
    ("o", "cycle the configurations' sort order"),
    ("c", "choose the selected configuration"),
    ("e", "export the chosen configuration to TOML"),
    ("w", "write the edited study to TOML"),
    ("i", "main effects / two-way interactions"),
    ("p", "histogram: selected configuration / all pooled"),
];

pub fn render(frame: &mut Frame, area: Rect, theme: &Theme) {
    let w = (area.width.saturating_sub(4)).min(78);
    let h = (KEYS.len() as u16 + 2).min(area.height);
    let r = Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    };
    frame.render_widget(Clear, r);
    let block = Block::default()
        .borders(Borders::ALL)
        .border_style(theme.border(true))
        .title(Line::styled(" Keys ", theme.title()));
    let inner = block.inner(r);
    frame.render_widget(block, r);
    let lines: Vec<Line> = KEYS
        .iter()
        .map(|(k, what)| Line::raw(pad(&format!("{} {what}", pad(k, 17)), inner.width as usize)))
        .collect();
    frame.render_widget(Paragraph::new(lines), inner);
}
