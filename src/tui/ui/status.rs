//! The status lines: run state (idle / running round r of R / cancelled /
//! done / failed, and `stale` when the edited study is not the one the
//! results came from), a progress gauge, samples/s, ETA, infeasible count,
//! the settings the results came from; below, the message, prompt or key hints.

use std::sync::LazyLock;

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, cut, pad, wrap};
use crate::report::number::sig;
use crate::tui::app::{App, Level, Mode, RunStatus, Session, with_cursor};
use crate::tui::event::WriteKind;
use crate::tui::keymap::{self, Context, EDIT_HINTS, FILTER_HINTS, NORMAL_HINTS, PROMPT_HINTS};

/// The key hints of normal mode (the keymap does not change).
static NORMAL: LazyLock<String> =
    LazyLock::new(|| format!(" {}", keymap::hints(&keymap::anywhere(), NORMAL_HINTS)));

fn si(x: f64) -> String {
    if x >= 1e6 {
        format!("{:.1}M", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.1}k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

fn duration(s: f64) -> String {
    if !s.is_finite() {
        return "—".into();
    }
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}

/// The state words of the status line, long and short.
fn state_name(session: &Session) -> (String, String) {
    let same = |s: &str| (s.to_string(), s.to_string());
    if session.read_only.is_some() {
        let state = session
            .results
            .as_ref()
            .map_or("done", |r| r.snapshot.state.name());
        return (format!("report, {state}, read-only"), "report".to_string());
    }
    match session.run {
        RunStatus::Idle => same("idle"),
        RunStatus::Running => match &session.results {
            Some(r) if session.results_generation == session.generation => {
                let (round, rounds) = (r.snapshot.round, r.snapshot.rounds);
                (
                    format!("running round {round} of {rounds}"),
                    format!("run {round}/{rounds}"),
                )
            }
            _ => same("starting"),
        },
        RunStatus::Cancelling => same("cancelling"),
        RunStatus::Finished => same(
            session
                .results
                .as_ref()
                .map_or("done", |r| r.snapshot.state.name()),
        ),
        RunStatus::Failed => same("failed"),
    }
}

/// A part of the run line: its forms from the longest to the shortest.
struct Part {
    forms: Vec<Span<'static>>,
    /// The form shown; `forms.len()`: dropped.
    form: usize,
}

impl Part {
    fn new(forms: Vec<Span<'static>>) -> Part {
        Part { forms, form: 0 }
    }
    fn width(&self) -> usize {
        self.forms.get(self.form).map_or(0, Span::width)
    }
}

/// What gives way, in order, when the run line is too long: `(part,
/// form)` shows `part` in `form` (its number of forms: dropped). The
/// state, `stale` and the ETA are never dropped.
const STEPS: [(usize, usize); 11] = [
    (GAUGE, 1),
    (SETTINGS, 1),
    (STATE, 1),
    (INFEASIBLE, 1),
    (RATE, 1),
    (UNTIL, 1),
    (SETTINGS, 2),
    (GAUGE, 2),
    (ETA, 1),
    (INFEASIBLE, 2),
    (UNTIL, 2),
];
const STATE: usize = 0;
const STALE: usize = 1;
const GAUGE: usize = 2;
const ETA: usize = 3;
/// With `[monte_carlo] until`: the half-width against the tolerance.
const UNTIL: usize = 4;
const RATE: usize = 5;
const INFEASIBLE: usize = 6;
const SETTINGS: usize = 7;

/// Draws the run line and, below it, `bottom` (from [`bottom_lines`]).
pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme, bottom: Vec<Line<'static>>) {
    let w = area.width as usize;
    let session = &app.session;
    let state_style = match session.run {
        RunStatus::Failed => theme.error(),
        RunStatus::Running => theme.ok(),
        _ => theme.title(),
    };
    let (state, short_state) = state_name(session);
    let mut parts: Vec<Part> = (0..=SETTINGS).map(|_| Part::new(Vec::new())).collect();
    parts[STATE] = Part::new(vec![
        Span::styled(format!(" {state} "), state_style),
        Span::styled(format!(" {short_state} "), state_style),
    ]);
    if session.stale() {
        parts[STALE] = Part::new(vec![Span::styled(" stale ", theme.stale())]);
    }
    if let Some(r) = &session.results {
        let s = &r.snapshot;
        let f = s.fraction_done().clamp(0.0, 1.0);
        let gauge_w = 10;
        let filled = (f * gauge_w as f64).round() as usize;
        parts[GAUGE] = Part::new(vec![
            Span::raw(format!(
                " [{}{}] {:>3.0}%",
                "#".repeat(filled),
                ".".repeat(gauge_w - filled),
                f * 100.0
            )),
            Span::raw(format!(" {:.0}%", f * 100.0)),
        ]);
        parts[RATE] = Part::new(vec![Span::raw(format!(" {}/s", si(s.trials_per_second())))]);
        if session.run == RunStatus::Running && f > 0.0 && f < 1.0 {
            let eta = duration(s.elapsed.as_secs_f64() * (1.0 - f) / f);
            parts[ETA] = Part::new(vec![
                Span::styled(format!(" ETA {eta}"), theme.title()),
                Span::styled(format!(" {eta}"), theme.title()),
            ]);
        }
        if let Some(u) = &s.until {
            let unit = u.response.unit();
            let style = if u.reached { theme.ok() } else { theme.title() };
            let (half, tol) = (sig(u.half_width), sig(u.tolerance));
            parts[UNTIL] = Part::new(vec![
                Span::styled(format!(" until ±{half}/{tol} {unit}"), style),
                Span::styled(format!(" ±{half}/{tol}"), style),
            ]);
        }
        let inf = s.table.infeasible_total();
        let inf_style = if inf > 0 {
            theme.error()
        } else {
            Style::default()
        };
        parts[INFEASIBLE] = Part::new(vec![
            Span::styled(format!(" infeasible {inf}"), inf_style),
            Span::styled(format!(" inf {inf}"), inf_style),
        ]);
        let mc = &s.study.monte_carlo;
        let reps = if mc.replicates > 1 {
            format!("x{}", mc.replicates)
        } else {
            String::new()
        };
        parts[SETTINGS] = Part::new(vec![
            Span::styled(
                format!(
                    " · {} seed {} {}x{}{reps}",
                    s.study.name, mc.seed, mc.positions, mc.samples
                ),
                theme.dim(),
            ),
            Span::styled(format!(" · {} s{}", s.study.name, mc.seed), theme.dim()),
        ]);
    }
    for (part, form) in STEPS {
        if parts.iter().map(Part::width).sum::<usize>() <= w {
            break;
        }
        let p = &mut parts[part];
        p.form = p.form.max(form.min(p.forms.len()));
    }
    let top: Vec<Span> = parts
        .into_iter()
        .filter_map(|mut p| (p.form < p.forms.len()).then(|| p.forms.swap_remove(p.form)))
        .collect();
    let mut lines = vec![Line::from(top)];
    lines.extend(bottom);
    frame.render_widget(Paragraph::new(lines), area);
}

/// The lines under the run line, `width` wide: the message or question
/// word-wrapped whole, the path prompt, or the key hints. `edit_error`: the
/// refusal reason of the open editor too (when the setup pane cannot show
/// it whole). At most `max` lines; a cut last line ends in `…`.
pub fn bottom_lines(
    app: &App,
    width: u16,
    theme: &Theme,
    edit_error: bool,
    max: usize,
) -> Vec<Line<'static>> {
    let w = usize::from(width);
    // the wrapped text in `style`, each line padded to the width
    let wrapped = |text: &str, style: Style| -> Vec<Line<'static>> {
        wrap(text, w.saturating_sub(1))
            .into_iter()
            .map(|l| Line::styled(pad(&format!(" {l}"), w), style))
            .collect()
    };
    let mut lines = match &app.mode {
        Mode::Prompt { .. } | Mode::Filter { .. } => {
            let (label, buffer, hints) = match &app.mode {
                Mode::Prompt { kind, buffer } => (
                    match kind {
                        WriteKind::Export => " export to: ",
                        WriteKind::Preset => " write preset to: ",
                        WriteKind::Report => " write the HTML report to: ",
                    },
                    buffer,
                    keymap::hints(&[Context::Prompt], PROMPT_HINTS),
                ),
                Mode::Filter { buffer } => (
                    " filter (abc, l1+ s-, pass, fail): ",
                    buffer,
                    keymap::hints(&[Context::Prompt], FILTER_HINTS),
                ),
                _ => return Vec::new(),
            };
            let label = label.to_string();
            let hints = format!("  {hints}");
            // the end of a long path, so the cursor stays in sight
            let room = w
                .saturating_sub(label.chars().count() + hints.chars().count() + 1)
                .max(8);
            let line = with_cursor(buffer, app.line_cursor);
            let n = line.chars().count();
            // the part around the cursor
            let at = line.chars().position(|c| c == '▏').unwrap_or(n);
            let shown: String = if n > room {
                let skip = (at + 2).saturating_sub(room).min(n - room + 1);
                let tail: String = line.chars().skip(skip).take(room - 1).collect();
                format!("…{tail}")
            } else {
                line
            };
            // why the last path was refused, above the prompt
            let mut lines = match &app.message {
                Some((Level::Error, m)) => wrapped(m, theme.error()),
                _ => Vec::new(),
            };
            lines.push(Line::from(vec![
                Span::styled(label, theme.title()),
                Span::raw(shown),
                Span::styled(hints, theme.hint()),
            ]));
            lines
        }
        Mode::ConfirmOverwrite
        | Mode::ConfirmQuit
        | Mode::ConfirmRun { .. }
        | Mode::ConfirmDestructive { .. } => {
            wrapped(&app.question().unwrap_or_default(), theme.stale())
        }
        Mode::Edit { error, .. } => {
            let mut lines = match error {
                Some(e) if edit_error => wrapped(&format!("✗ {e}"), theme.error()),
                _ => Vec::new(),
            };
            lines.push(Line::styled(
                cut(
                    &format!(
                        " editing: {}",
                        keymap::hints(&[Context::Prompt], EDIT_HINTS)
                    ),
                    w,
                ),
                theme.hint(),
            ));
            lines
        }
        Mode::Normal => match &app.message {
            Some((Level::Error, m)) => wrapped(m, theme.error()),
            Some((Level::Info, m)) => wrapped(m, Style::default()),
            None => vec![Line::styled(cut(NORMAL.as_str(), w), theme.hint())],
        },
    };
    if lines.len() > max.max(1) {
        let keep_last = matches!(
            app.mode,
            Mode::Edit { .. } | Mode::Prompt { .. } | Mode::Filter { .. }
        );
        let last = keep_last.then(|| lines.pop()).flatten();
        lines.truncate(max.max(1) - usize::from(last.is_some()));
        if let Some(l) = lines.last_mut() {
            let text: String = l.spans.iter().map(|s| s.content.as_ref()).collect();
            let style = l.style;
            *l = Line::styled(
                format!("{}…", cut(text.trim_end(), w.saturating_sub(1))),
                style,
            );
        }
        lines.extend(last);
    }
    lines
}
