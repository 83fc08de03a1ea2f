//! The help overlay: the rows of the keymap, the keys and what they do
//! (word-wrapped), in the keymap's order (the reference's key table is made
//! from the same rows). When the lines do not fit it scrolls, and the
//! bottom border says which are shown.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph};

use super::{Theme, pad, wrap};
use crate::tui::app::App;
use crate::tui::keymap::KEYMAP;

/// Width of the keys column.
const KEYS_WIDTH: usize = 17;

/// The help's lines for an inner width of `width`.
fn lines(width: usize, theme: &Theme) -> Vec<Line<'static>> {
    let what_width = width.saturating_sub(KEYS_WIDTH + 1).max(8);
    let mut out = Vec::new();
    for row in KEYMAP {
        for (i, what) in wrap(row.what, what_width).into_iter().enumerate() {
            let keys = if i == 0 { row.keys } else { "" };
            out.push(Line::from(vec![
                Span::styled(pad(keys, KEYS_WIDTH + 1), theme.title()),
                Span::raw(what),
            ]));
        }
    }
    out
}

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let w = (area.width.saturating_sub(4)).min(78);
    let all = lines(usize::from(w.saturating_sub(2)), theme);
    let len = all.len();
    let h = (len as u16 + 2).min(area.height);
    let r = Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    };
    frame.render_widget(Clear, r);
    let page = usize::from(h.saturating_sub(2));
    let first = app.view.help.first(len, page);
    let mut block = Block::default()
        .borders(Borders::ALL)
        .border_style(theme.border(true))
        .title(Line::styled(" Keys ", theme.title()));
    if page < len {
        block = block.title_bottom(Line::styled(
            format!(
                " lines {}–{} of {len}, ↑↓ PgUp PgDn scroll ",
                first + 1,
                (first + page).min(len)
            ),
            theme.title(),
        ));
    }
    let shown: Vec<Line> = all.into_iter().skip(first).take(page).collect();
    frame.render_widget(Paragraph::new(shown).block(block), r);
}
