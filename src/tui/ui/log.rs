//! The message log (`L`): every message the keys left on the status line,
//! oldest first, word-wrapped; it opens on the newest and scrolls like the
//! help.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Clear, Paragraph};

use super::{Theme, wrap};
use crate::tui::app::{App, Level};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let w = (area.width.saturating_sub(4)).min(100);
    let inner = usize::from(w.saturating_sub(2)).max(8);
    let mut all: Vec<Line> = Vec::new();
    for (n, (level, m)) in app.log.iter().enumerate() {
        let style = match level {
            Level::Info => ratatui::style::Style::default(),
            Level::Error => theme.error(),
        };
        let number = format!("{:>3} ", n + 1);
        for (i, part) in wrap(m, inner.saturating_sub(4).max(4))
            .into_iter()
            .enumerate()
        {
            let head = if i == 0 {
                number.clone()
            } else {
                "    ".into()
            };
            all.push(Line::styled(format!("{head}{part}"), style));
        }
    }
    if all.is_empty() {
        all.push(Line::styled("no messages yet", theme.dim()));
    }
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
    let first = app.view.log.first(len, page);
    let mut block = Block::default()
        .borders(Borders::ALL)
        .border_style(theme.border(true))
        .title(Line::styled(
            format!(" Messages: {} ", app.log.len()),
            theme.title(),
        ));
    if page < len {
        block = block.title_bottom(Line::styled(
            format!(
                " lines {}–{} of {len}, ↑↓ PgUp PgDn scroll, Esc closes ",
                first + 1,
                (first + page).min(len)
            ),
            theme.title(),
        ));
    }
    let shown: Vec<Line> = all.into_iter().skip(first).take(page).collect();
    frame.render_widget(Paragraph::new(shown).block(block), r);
}
