//! The status lines: run state (idle / running round r of R / cancelled /
//! done / failed, and `stale` when the edited study is not the one the
//! results came from), a progress gauge, samples/s, ETA, infeasible count,
//! the settings the results came from; below, the message, prompt or key hints.

use std::sync::LazyLock;

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, pad};
use crate::tui::app::{App, Level, Mode, RunStatus, Session};
use crate::tui::event::WriteKind;
use crate::tui::keymap::{self, Context, EDIT_HINTS, NORMAL_HINTS, PROMPT_HINTS};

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

/// The state word of the status line.
fn state_name(session: &Session) -> String {
    match session.run {
        RunStatus::Idle => "idle".into(),
        RunStatus::Running => match &session.results {
            Some(r) if session.results_generation == session.generation => {
                format!(
                    "running round {} of {}",
                    r.snapshot.round, r.snapshot.rounds
                )
            }
            _ => "starting".into(),
        },
        RunStatus::Cancelling => "cancelling".into(),
        RunStatus::Finished => session
            .results
            .as_ref()
            .map_or("done".into(), |r| r.snapshot.state.name().to_string()),
        RunStatus::Failed => "failed".into(),
    }
}

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let w = area.width as usize;
    // (priority, span): the lowest priorities go first when the line is too
    // long; the state, `stale` and the settings the results came from stay.
    let mut top: Vec<(u8, Span)> = Vec::new();
    let session = &app.session;
    let state = state_name(session);
    let state_style = match session.run {
        RunStatus::Failed => theme.error(),
        RunStatus::Running => theme.ok(),
        _ => theme.title(),
    };
    top.push((9, Span::styled(format!(" {state} "), state_style)));
    if session.stale() {
        top.push((9, Span::styled(" stale ", theme.stale())));
    }
    if let Some(r) = &session.results {
        let s = &r.snapshot;
        let f = s.fraction_done().clamp(0.0, 1.0);
        let gauge_w = 10;
        let filled = (f * gauge_w as f64).round() as usize;
        top.push((
            5,
            Span::raw(format!(
                " [{}{}] {:>3.0}%",
                "#".repeat(filled),
                ".".repeat(gauge_w - filled),
                f * 100.0
            )),
        ));
        top.push((2, Span::raw(format!(" {}/s", si(s.samples_per_second())))));
        if session.run == RunStatus::Running && f > 0.0 && f < 1.0 {
            let eta = s.elapsed.as_secs_f64() * (1.0 - f) / f;
            top.push((3, Span::raw(format!(" ETA {}", duration(eta)))));
        }
        let inf = s.table.infeasible_total();
        let inf_style = if inf > 0 {
            theme.error()
        } else {
            ratatui::style::Style::default()
        };
        top.push((4, Span::styled(format!(" infeasible {inf}"), inf_style)));
        let mc = &s.study.monte_carlo;
        top.push((
            8,
            Span::styled(
                format!(
                    " · {} seed {} {}x{}{}",
                    s.study.name,
                    mc.seed,
                    mc.positions,
                    mc.samples,
                    if mc.replicates > 1 {
                        format!("x{}", mc.replicates)
                    } else {
                        String::new()
                    }
                ),
                theme.dim(),
            ),
        ));
    }
    while top.iter().map(|(_, s)| s.width()).sum::<usize>() > w {
        let Some(i) = top
            .iter()
            .enumerate()
            .filter(|(_, (p, _))| *p < 9)
            .min_by_key(|(_, (p, _))| *p)
            .map(|(i, _)| i)
        else {
            break;
        };
        top.remove(i);
    }
    let top: Vec<Span> = top.into_iter().map(|(_, s)| s).collect();
    let bottom = match &app.mode {
        Mode::Prompt { kind, buffer } => {
            let what = match kind {
                WriteKind::Export => "export to",
                WriteKind::Preset => "write preset to",
            };
            Line::from(vec![
                Span::styled(format!(" {what}: "), theme.title()),
                Span::raw(format!("{buffer}▏")),
                Span::styled(
                    format!("  {}", keymap::hints(&[Context::Prompt], PROMPT_HINTS)),
                    theme.dim(),
                ),
            ])
        }
        Mode::ConfirmOverwrite | Mode::ConfirmQuit | Mode::ConfirmRun { .. } => Line::styled(
            pad(&format!(" {}", app.question().unwrap_or_default()), w),
            theme.stale(),
        ),
        Mode::Edit { .. } => Line::styled(
            format!(
                " editing: {}",
                keymap::hints(&[Context::Prompt], EDIT_HINTS)
            ),
            theme.dim(),
        ),
        Mode::Normal => match &app.message {
            Some((Level::Error, m)) => Line::styled(pad(&format!(" {m}"), w), theme.error()),
            Some((Level::Info, m)) => Line::raw(pad(&format!(" {m}"), w)),
            None => Line::styled(NORMAL.as_str(), theme.dim()),
        },
    };
    frame.render_widget(Paragraph::new(vec![Line::from(top), bottom]), area);
}
