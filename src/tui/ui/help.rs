//! The help overlay: one line per row of the keymap, the keys and what
//! they do, in the keymap's order (the README's key table is made from the
//! same rows).

use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Clear, Row, Table};

use super::{Theme, cut};
use crate::tui::keymap::KEYMAP;

/// Width of the keys column.
const KEYS_WIDTH: u16 = 17;

pub fn render(frame: &mut Frame, area: Rect, theme: &Theme) {
    let w = (area.width.saturating_sub(4)).min(78);
    let h = (KEYMAP.len() as u16 + 2).min(area.height);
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
    let what_width = usize::from(block.inner(r).width.saturating_sub(KEYS_WIDTH + 1));
    let rows = KEYMAP
        .iter()
        .map(|row| Row::new([row.keys.to_string(), cut(row.what, what_width)]));
    let table =
        Table::new(rows, [Constraint::Length(KEYS_WIDTH), Constraint::Fill(1)]).block(block);
    frame.render_widget(table, r);
}
