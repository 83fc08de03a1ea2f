//! Drawing: the layout of the panes for the terminal size, the colour theme
//! (16 named ANSI colours only, or none), small text helpers, and the
//! "terminal too small" notice.
//!
//! One file per pane draws that pane from `&App`; nothing here changes
//! state or computes statistics. The configurations, effects and help are
//! ratatui `Table`s; the setup form (rows of different shapes, an editor
//! that may outgrow its column) and the charts are laid out by hand.

mod allocation;
mod analysis;
mod calibration;
mod checks;
mod configs;
mod effects;
mod help;
mod histogram;
mod log;
mod map;
mod pareto;
mod setup;
mod sobol;

mod status;

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Wrap};

use super::app::{App, Overlay, Pane};
use crate::report::number::{p_value, sig};

/// Below this size only the notice is drawn.
pub const MIN_WIDTH: u16 = 60;
pub const MIN_HEIGHT: u16 = 16;

/// Styles; without colour, bold and reverse carry the meaning. Only the
/// eight basic colours are used, so an 8-colour terminal shows them all.
/// The colours: none (`NO_COLOR`), or the eight basic ones for a dark or
/// a light terminal background. Each colour carries one meaning: on a
/// dark background yellow is only `stale` (and the map's fourth step),
/// magenta the reference line and the histogram's markers; on a light one
/// neither yellow nor cyan is used (both fade on white).
#[derive(Clone, Copy, Debug)]
pub struct Theme {
    pub color: bool,
    /// A light terminal background (`T`, `DELTATOL_THEME=light`).
    pub light: bool,
}

impl Theme {
    /// The accent of borders and key hints: cyan on dark, blue on light.
    fn accent(&self) -> Color {
        if self.light { Color::Blue } else { Color::Cyan }
    }
    /// The colour of step `l` (0–4) of the map's ramp.
    pub fn level(&self, l: usize) -> Style {
        let dark = [
            Color::Blue,
            Color::Cyan,
            Color::Green,
            Color::Yellow,
            Color::Red,
        ];
        let light = [
            Color::Blue,
            Color::Green,
            Color::Magenta,
            Color::Red,
            Color::Black,
        ];
        let ramp = if self.light { light } else { dark };
        self.fg(ramp[l.min(4)])
    }
    pub fn fg(&self, c: Color) -> Style {
        if self.color {
            Style::default().fg(c)
        } else {
            Style::default()
        }
    }
    pub fn border(&self, focused: bool) -> Style {
        match (focused, self.color) {
            (true, true) => Style::default()
                .fg(self.accent())
                .add_modifier(Modifier::BOLD),
            (true, false) => Style::default().add_modifier(Modifier::BOLD),
            (false, _) => Style::default(),
        }
    }
    pub fn title(&self) -> Style {
        Style::default().add_modifier(Modifier::BOLD)
    }
    pub fn significant(&self) -> Style {
        self.fg(Color::Red).add_modifier(Modifier::BOLD)
    }
    pub fn bar(&self) -> Style {
        self.fg(Color::Blue)
    }
    pub fn reference(&self) -> Style {
        self.fg(Color::Magenta).add_modifier(Modifier::BOLD)
    }
    pub fn selected(&self) -> Style {
        Style::default().add_modifier(Modifier::REVERSED)
    }
    pub fn error(&self) -> Style {
        self.fg(Color::Red).add_modifier(Modifier::BOLD)
    }
    pub fn ok(&self) -> Style {
        self.fg(Color::Green)
    }
    pub fn stale(&self) -> Style {
        if self.color {
            Style::default()
                .fg(if self.light {
                    Color::Red
                } else {
                    Color::Yellow
                })
                .add_modifier(Modifier::BOLD)
        } else {
            Style::default().add_modifier(Modifier::REVERSED)
        }
    }
    /// Secondary text: the terminal's own colour (grey, colour 8, is
    /// unreadable on common dark themes).
    pub fn dim(&self) -> Style {
        Style::default()
    }
    /// The key hints.
    pub fn hint(&self) -> Style {
        self.fg(self.accent())
    }
    pub fn header(&self) -> Style {
        Style::default().add_modifier(Modifier::UNDERLINED)
    }
}

/// `s` cut to at most `w` characters, the last of a cut one `…`.
pub fn cut(s: &str, w: usize) -> String {
    if s.chars().count() <= w {
        return s.to_string();
    }
    if w == 0 {
        return String::new();
    }
    let mut out: String = s.chars().take(w - 1).collect();
    out.push('…');
    out
}

/// `text` word-wrapped to lines of at most `width` characters (a word
/// longer than a line is broken); at least one line. Space is sized by
/// the number of lines this returns, and they are drawn as they are, so
/// nothing is lost between measuring and drawing.
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let width = width.max(1);
    let mut lines = Vec::new();
    let mut line = String::new();
    let mut len = 0;
    for word in text.split_whitespace() {
        let mut word: Vec<char> = word.chars().collect();
        loop {
            let gap = usize::from(len > 0);
            if len + gap + word.len() <= width {
                if gap == 1 {
                    line.push(' ');
                }
                line.extend(word.iter());
                len += gap + word.len();
                break;
            }
            if len > 0 {
                lines.push(std::mem::take(&mut line));
                len = 0;
                continue;
            }
            // a word longer than the line: its first `width` characters
            let rest = word.split_off(width);
            lines.push(word.iter().collect());
            word = rest;
        }
    }
    if len > 0 || lines.is_empty() {
        lines.push(line);
    }
    lines
}

/// Text for the screen: on a plain terminal (`ascii`) in ASCII before it
/// is laid out (`θ`, `°` are much narrower than `theta`, ` deg`).
pub fn screen_text(ascii: bool, s: &str) -> String {
    if ascii {
        crate::tui::plain::to_ascii(s)
    } else {
        s.to_string()
    }
}

/// [`screen_text`] of `s`, word-wrapped to `w`, each line in `style`.
pub fn screen_lines(ascii: bool, s: &str, w: usize, style: Style) -> Vec<Line<'static>> {
    wrap(&screen_text(ascii, s), w)
        .into_iter()
        .map(|l| Line::styled(l, style))
        .collect()
}

/// `x` in at most `w` characters: [`sig`]'s four digits, or rounded to
/// fewer when that is wider. A number is rounded, never cut.
/// `x ± u` ([`sig_u`]) when it fits in `w`, else [`num_fit`] of `x` alone.
pub fn num_u_fit(x: f64, u: f64, w: usize) -> String {
    let s = crate::report::number::sig_u(x, u);
    if s.chars().count() <= w {
        s
    } else {
        num_fit(x, w)
    }
}

pub fn num_fit(x: f64, w: usize) -> String {
    let s = sig(x);
    if s.chars().count() <= w || !x.is_finite() {
        return s;
    }
    let fits = |t: &String| t.chars().count() <= w;
    if !s.contains('e') {
        let decimals = s.split('.').nth(1).map_or(0, str::len);
        if let Some(t) = (0..decimals).rev().map(|d| format!("{x:.d$}")).find(fits) {
            return t;
        }
    }
    (0..3)
        .rev()
        .map(|d| format!("{x:.d$e}"))
        .find(fits)
        .unwrap_or_else(|| format!("{x:.0e}"))
}

/// `s` cut or padded to `w` characters, left-aligned.
pub fn pad(s: &str, w: usize) -> String {
    let n = s.chars().count();
    if n > w {
        cut(s, w)
    } else {
        format!("{s}{}", " ".repeat(w - n))
    }
}

/// `s` cut or padded to `w` characters, right-aligned.
pub fn rpad(s: &str, w: usize) -> String {
    let n = s.chars().count();
    if n >= w {
        pad(s, w)
    } else {
        format!("{}{s}", " ".repeat(w - n))
    }
}

/// Decimals of p values on screen.
const P_DECIMALS: usize = 3;

/// A p value: `<0.001`, `0.034`, or `—`.
pub fn pval(p: Option<f64>) -> String {
    p_value(p, P_DECIMALS)
}

/// `spans` cut to `width` characters, the last of a cut line `…`.
pub fn fit_spans(spans: Vec<Span<'static>>, width: usize) -> Vec<Span<'static>> {
    let total: usize = spans.iter().map(|s| s.content.chars().count()).sum();
    if total <= width {
        return spans;
    }
    let mut out = Vec::new();
    let mut left = width.saturating_sub(1);
    for s in spans {
        let n = s.content.chars().count();
        if n <= left {
            left -= n;
            out.push(s);
            continue;
        }
        let head: String = s.content.chars().take(left).collect();
        out.push(Span::styled(head, s.style));
        break;
    }
    if width > 0 {
        out.push(Span::raw("…"));
    }
    out
}

/// Which robots a view of a calibrated run scores, for its title:
/// ` (calibrated robots)` or ` (UNCALIBRATED robots)` as the panes show
/// them (`u`); empty for other runs.
pub fn side(app: &App) -> &'static str {
    match (app.session.has_views(), app.session.uncalibrated) {
        (false, _) => "",
        (true, false) => " (calibrated robots)",
        (true, true) => " (UNCALIBRATED robots)",
    }
}

/// The bordered block of a pane `width` wide; the title says `stale` when
/// the results on screen came from other settings than the edited ones,
/// and is cut to fit with a `…`.
pub fn pane_block<'a>(
    title: String,
    pane: Pane,
    app: &App,
    theme: &Theme,
    width: u16,
) -> Block<'a> {
    let focused = app.view.focus == pane;
    let stale = pane != Pane::Setup && app.session.stale();
    // a calibrated run's panes say which view they show
    let view = match (
        pane != Pane::Setup && app.session.has_views(),
        app.session.uncalibrated,
    ) {
        (false, _) => "",
        (true, false) => "calibrated ",
        (true, true) => "UNCALIBRATED ",
    };
    // corners, the spaces around the title, the view and `stale `
    let room =
        usize::from(width).saturating_sub(4 + view.chars().count() + if stale { 6 } else { 0 });
    let mut spans = vec![Span::styled(
        format!(" {} ", cut(&title, room)),
        theme.title(),
    )];
    if !view.is_empty() {
        spans.push(Span::styled(view, theme.stale()));
    }
    if stale {
        spans.push(Span::styled("stale ", theme.stale()));
    }
    Block::default()
        .borders(Borders::ALL)
        .border_style(theme.border(focused))
        .title(Line::from(spans))
}

/// A one-line notice in an otherwise empty pane.
pub fn notice(frame: &mut Frame, area: Rect, text: &str, theme: &Theme) {
    frame.render_widget(
        Paragraph::new(Line::styled(text.to_string(), theme.dim())).wrap(Wrap { trim: true }),
        area,
    );
}

/// Where each pane goes for a terminal area (status excluded).
pub struct Areas {
    pub setup: Rect,
    pub pareto: Rect,
    pub effects: Option<Rect>,
    pub histogram: Option<Rect>,
    pub configs: Rect,
    pub status: Rect,
}

/// The panes' areas with `status_height` lines of status at the bottom.
pub fn layout(area: Rect, app: &App, status_height: u16) -> Areas {
    let [main, status] =
        Layout::vertical([Constraint::Min(0), Constraint::Length(status_height)]).areas(area);
    if area.width >= 120 && area.height >= 36 {
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(48), Constraint::Min(0)]).areas(main);
        let [setup, configs] =
            Layout::vertical([Constraint::Percentage(58), Constraint::Min(0)]).areas(left);
        let [pareto, effects, histogram] = Layout::vertical([
            Constraint::Percentage(36),
            Constraint::Percentage(30),
            Constraint::Min(0),
        ])
        .areas(right);
        Areas {
            setup,
            pareto,
            effects: Some(effects),
            histogram: Some(histogram),
            configs,
            status,
        }
    } else {
        let [top, bottom] =
            Layout::vertical([Constraint::Percentage(50), Constraint::Min(0)]).areas(main);
        let left = Constraint::Length(main.width * 11 / 20);
        let [setup, pareto] = Layout::horizontal([left, Constraint::Min(0)]).areas(top);
        let [configs, lower_right] = Layout::horizontal([left, Constraint::Min(0)]).areas(bottom);
        let (effects, histogram) = if app.view.lower_right == Pane::Effects {
            (Some(lower_right), None)
        } else {
            (None, Some(lower_right))
        };
        Areas {
            setup,
            pareto,
            effects,
            histogram,
            configs,
            status,
        }
    }
}

/// Draws one frame.
pub fn draw(frame: &mut Frame, app: &App) {
    let theme = Theme {
        color: !app.no_color,
        light: app.light,
    };
    let area = frame.area();
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        let text = vec![
            Line::styled("terminal too small", theme.error()),
            Line::from(format!(
                "{}x{}: need at least {MIN_WIDTH}x{MIN_HEIGHT}",
                area.width, area.height
            )),
            Line::from("q quits"),
        ];
        frame.render_widget(Paragraph::new(text).wrap(Wrap { trim: true }), area);
        return;
    }
    // The status lines grow with the message they show (up to half the
    // screen); while editing they repeat a refusal reason the setup pane
    // cannot show whole.
    let max = usize::from(area.height / 2).max(1);
    let mut bottom = status::bottom_lines(app, area.width, &theme, false, max);
    let mut a = layout(area, app, 1 + bottom.len() as u16);
    if !setup::error_fits(app, a.setup) {
        bottom = status::bottom_lines(app, area.width, &theme, true, max);
        a = layout(area, app, 1 + bottom.len() as u16);
    }
    setup::render(frame, a.setup, app, &theme);
    pareto::render(frame, a.pareto, app, &theme);
    if let Some(r) = a.effects {
        effects::render(frame, r, app, &theme);
    }
    if let Some(r) = a.histogram {
        histogram::render(frame, r, app, &theme);
    }
    configs::render(frame, a.configs, app, &theme);
    let panes = Rect {
        height: area.height - a.status.height,
        ..area
    };
    match app.view.overlay {
        Some(Overlay::Checks) => checks::render(frame, panes, app, &theme),
        Some(Overlay::Analysis) => analysis::render(frame, panes, app, &theme),
        Some(Overlay::Map) => map::render(frame, panes, app, &theme),
        Some(Overlay::Allocation) => allocation::render(frame, panes, app, &theme),
        Some(Overlay::Calibration) => calibration::render(frame, panes, app, &theme),
        Some(Overlay::Sobol) => sobol::render(frame, panes, app, &theme),
        None => {}
    }
    status::render(frame, a.status, app, &theme, bottom);
    if app.log_open {
        log::render(frame, area, app, &theme);
    }
    if app.help {
        help::render(frame, area, app, &theme);
    }
    if app.ascii {
        super::plain::asciify(frame.buffer_mut());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_rounded_to_fit_never_cut() {
        assert_eq!(num_fit(0.15, 6), "0.1500");
        assert_eq!(num_fit(0.15, 4), "0.15");
        assert_eq!(num_fit(0.15, 3), "0.1");
        assert_eq!(num_fit(5.201, 4), "5.20");
        assert_eq!(num_fit(1234.5, 4), "1234");
        assert_eq!(num_fit(1234.5, 3), "1e3");
        assert_eq!(num_fit(1.5e-5, 6), "1.5e-5");
        assert_eq!(num_fit(-0.7053, 5), "-0.71");
        assert_eq!(num_fit(f64::NAN, 1), "—");
    }

    #[test]
    fn wrap_keeps_every_word_and_fits_the_width() {
        let text = "factor[1].low = -1: a half-width must be ≥ 0 (mm for lengths)";
        for width in 1..70 {
            let lines = wrap(text, width);
            assert!(
                lines.iter().all(|l| l.chars().count() <= width),
                "{lines:?}"
            );
            let joined: String = lines.concat();
            let plain: String = text.split_whitespace().collect();
            assert_eq!(joined.replace(' ', ""), plain, "width {width}");
        }
        assert_eq!(wrap("", 10), vec![String::new()]);
        assert_eq!(wrap("ab cd", 2), vec!["ab", "cd"]);
        assert_eq!(wrap("abcde", 2), vec!["ab", "cd", "e"]);
    }
}
