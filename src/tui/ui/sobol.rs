//! The Sobol view (`S`), drawn over the panes: of the error variance of
//! the selected response at the tolerances of the configuration under the
//! cursor, which input causes what share. Above, fixed: the job's state
//! (round, samples, model evaluations), the response's variance, ΣS and
//! the interaction share 1 − ΣS with u; below, scrolled: one line per
//! input and group with S ± u, ST ± u and a bar of both (S full, the rest
//! of ST light; on the scale 0–1), a negative S flagged as the text report
//! flags it. The groups (per chain, the encoders, the study's own) are
//! folded into one line each, or unfolded with their inputs under them;
//! the inputs of no group are listed first either way.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::checks::view_frame;
use super::{Theme, pad, screen_lines, screen_text};
use crate::analysis::sobol::{Index, ResponseIndices};
use crate::mc::RunState;
use crate::mc::sobol::{SobolSetup, SobolSnapshot};
use crate::report::number::{sig, sig_u};
use crate::study::Response;
use crate::tui::app::App;
use crate::tui::keymap::{Action, Context, key_name, normal_key};

/// The bar's full and light parts (on a plain terminal the glyph table's
/// stand-ins).
const FULL: &str = "█";
const LIGHT: &str = "░";

/// The fewest columns of a bar before the flag moves to a line of its own.
const MIN_BAR: usize = 10;

/// Text for the screen ([`super::screen_text`]).
fn text(app: &App, s: &str) -> String {
    screen_text(app.ascii, s)
}

pub fn render(frame: &mut Frame, panes: Rect, app: &App, theme: &Theme) {
    let response = app.view.response;
    let job = app.sobol.as_ref();
    let label = app
        .session
        .results
        .as_ref()
        .zip(job)
        .map(|(r, j)| r.digest.label(j.config()).to_string());
    // a calibrated study: the indices are of the calibrated robots
    let calibrated = job.is_some_and(|j| j.study.calibrated().is_some());
    let robots = if calibrated {
        ", calibrated robots"
    } else {
        ""
    };
    let title = match &label {
        Some(l) => format!(
            " Sobol: {response}, {}, configuration {l}{robots} ",
            response.unit()
        ),
        None => format!(" Sobol: {response} "),
    };
    let fold = if app.view.sobol.unfolded {
        "fold"
    } else {
        "unfold"
    };
    let bottom = format!(
        " ↑↓ PgUp PgDn scroll · {} {fold} groups · [ ] response · {} close ",
        key_name(&[Context::Sobol], Action::ToggleGroups),
        key_name(&[Context::Sobol], Action::CloseView)
    );
    let Some(inner) = view_frame(frame, panes, theme, &text(app, &title), &text(app, &bottom))
    else {
        return;
    };
    let w = usize::from(inner.width);
    let lines_of = |s: &str, style: Style| screen_lines(app.ascii, s, w, style);
    let message = |frame: &mut Frame, what: &str| {
        frame.render_widget(Paragraph::new(lines_of(what, theme.dim())), inner);
    };
    let Some(job) = job else {
        return message(
            frame,
            &app.sobol_unavailable()
                .unwrap_or_else(|| "estimating the configuration…".into()),
        );
    };
    let Some(snapshot) = job.snapshot.as_deref() else {
        return message(
            frame,
            &match &job.error {
                Some(e) => format!("the Sobol indices failed: {e}"),
                None => format!(
                    "estimating the Sobol indices of the configuration: {} samples, the first \
                     round comes soon{}",
                    job.spec.samples,
                    if calibrated {
                        " (a calibrated study: every evaluation fits its robot, so slower)"
                    } else {
                        ""
                    }
                ),
            },
        );
    };
    let setup = &*snapshot.setup;
    let Some(ix) = response_indices(snapshot, response) else {
        let why = if response == Response::Ed {
            "ed has no Sobol indices: it removes the best rigid motion over all of a robot's \
             targets, so it is no function of one target ([ ] another response)"
                .to_string()
        } else {
            format!("{response} is not simulated by this study ([ ] another response)")
        };
        return message(frame, &why);
    };
    let seed = job.study.monte_carlo.seed;
    let mut head = lines_of(
        &state_line(snapshot, seed, job.error.as_deref()),
        theme.dim(),
    );
    let unit = response.unit();
    let with_flag = |i: Index| match i.sign().flag() {
        Some(flag) => format!("{} ({flag})", sig_u(i.value, i.u)),
        None => sig_u(i.value, i.u),
    };
    head.extend(lines_of(
        &format!(
            "variance {} {unit}² · ΣS {} · interaction 1 − ΣS {}",
            sig(ix.variance),
            with_flag(ix.sum_first),
            with_flag(ix.interaction)
        ),
        theme.title(),
    ));
    if calibrated && app.session.uncalibrated {
        head.extend(lines_of(
            &format!(
                "of the calibrated robots (the panes show them uncalibrated: {} toggles)",
                normal_key(Action::ToggleCalibration)
            ),
            theme.dim(),
        ));
    }
    let unfolded = app.view.sobol.unfolded;
    let rows = rows(setup, unfolded);
    let layout = Layout::of(app, setup, ix, &rows, w);
    let header_y = head.len() as u16;
    head.push(Line::styled(text(app, &layout.header()), theme.header()));
    let mut body: Vec<Line<'static>> = Vec::new();
    for row in &rows {
        body.extend(layout.lines(app, theme, setup, ix, row));
    }
    let h = usize::from(inner.height);
    let page = h.saturating_sub(head.len()).max(1);
    let first = app.view.sobol.scroll.first(body.len(), page);
    let more = body.len() > page;
    let shown: Vec<Line<'static>> = body.into_iter().skip(first).take(page).collect();
    let mut lines = head;
    lines.extend(shown);
    frame.render_widget(Paragraph::new(lines), inner);
    if more {
        // where in the list: on the header line's right
        let at = format!(" {}–{} ", first + 1, (first + page).min(layout.count));
        let at = text(app, &at);
        let n = at.chars().count() as u16;
        if n < inner.width {
            frame.render_widget(
                Paragraph::new(Span::styled(at, theme.dim())),
                Rect {
                    x: inner.x + inner.width - n,
                    y: inner.y + header_y,
                    width: n,
                    height: 1,
                },
            );
        }
    }
}

/// An index ± u as the screen shows it.
fn value(app: &App, i: Index) -> String {
    text(app, &sig_u(i.value, i.u))
}

/// The indices of `response`, if the job estimates it.
fn response_indices(snapshot: &SobolSnapshot, response: Response) -> Option<&ResponseIndices> {
    let r = snapshot
        .setup
        .responses
        .iter()
        .position(|x| *x == response)?;
    snapshot.indices.get(r)
}

/// "round 3 of 9 · 12288 of 65536 samples · 307200 evaluations · 0.4 s".
fn state_line(s: &SobolSnapshot, seed: u64, error: Option<&str>) -> String {
    let state = match (s.state, error) {
        (_, Some(e)) => format!("failed: {e}"),
        (RunState::Running, _) => format!("estimating, round {} of {}", s.round, s.rounds),
        (RunState::Done, _) => "done".into(),
        (RunState::Cancelled, _) => "stopped (partial)".into(),
    };
    let left_out = if s.left_out > 0 {
        format!(" ({} left out: infeasible)", s.left_out)
    } else {
        String::new()
    };
    format!(
        "{state} · {} of {} samples{left_out} · {} model evaluations ({} per sample) · {:.1} s · seed {seed}",
        s.samples_done,
        s.samples_total,
        s.evaluations,
        s.setup.evaluations_per_sample(),
        s.elapsed.as_secs_f64(),
    )
}

/// One line of the list: an input or a group (folded or not), and
/// whether it is drawn under its group.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Row {
    /// The row of the indices: an input, then the groups.
    pub index: usize,
    pub member: bool,
}

/// The list's rows: the inputs of no group, then every group, each
/// followed by its inputs when `unfolded`.
pub fn rows(setup: &SobolSetup, unfolded: bool) -> Vec<Row> {
    let inputs = setup.inputs.len();
    let groups = &setup.subjects.groups;
    let mut out: Vec<Row> = (0..inputs)
        .filter(|i| !groups.iter().any(|g| g.members.contains(i)))
        .map(|index| Row {
            index,
            member: false,
        })
        .collect();
    for (g, group) in groups.iter().enumerate() {
        out.push(Row {
            index: inputs + g,
            member: false,
        });
        if unfolded {
            out.extend(group.members.iter().map(|&index| Row {
                index,
                member: true,
            }));
        }
    }
    out
}

/// The columns of the list for a width.
struct Layout {
    name: usize,
    s: usize,
    st: usize,
    bar: usize,
    /// Flags go on a line of their own (no room beside the bar).
    flag_below: bool,
    /// Lines of the list (a flag below is one more).
    count: usize,
    unfolded: bool,
    ascii: bool,
}

impl Layout {
    fn of(app: &App, setup: &SobolSetup, ix: &ResponseIndices, rows: &[Row], w: usize) -> Layout {
        let unfolded = app.view.sobol.unfolded;
        let widest = |f: &dyn Fn(&Row) -> usize| rows.iter().map(f).max().unwrap_or(0);
        let s = widest(&|r| value(app, ix.first[r.index]).chars().count())
            .max(text(app, "S ± u").chars().count());
        let st = widest(&|r| value(app, ix.total[r.index]).chars().count())
            .max(text(app, "ST ± u").chars().count());
        let name = widest(&|r| text(app, &label(setup, r, unfolded)).chars().count())
            .max(5)
            .min(w / 3);
        let flag = rows
            .iter()
            .filter_map(|r| ix.first[r.index].sign().flag())
            .map(|f| f.chars().count() + 1)
            .max()
            .unwrap_or(0);
        let fixed = name + 1 + s + 1 + st + 1;
        let room = w.saturating_sub(fixed);
        let flag_below = flag > 0 && room < MIN_BAR + flag;
        let bar = if flag_below {
            room
        } else {
            room.saturating_sub(flag)
        };
        let flagged = rows
            .iter()
            .filter(|r| ix.first[r.index].sign().flag().is_some())
            .count();
        Layout {
            name,
            s,
            st,
            bar,
            flag_below,
            count: rows.len() + if flag_below { flagged } else { 0 },
            unfolded,
            ascii: app.ascii,
        }
    }

    fn header(&self) -> String {
        let bar = if self.bar >= 14 {
            format!("{FULL} S {LIGHT} ST of 1")
        } else if self.bar >= 8 {
            format!("{FULL} S {LIGHT} ST")
        } else {
            String::new()
        };
        format!(
            "{} {} {} {bar}",
            pad("input", self.name),
            pad(&screen_text(self.ascii, "S ± u"), self.s),
            pad(&screen_text(self.ascii, "ST ± u"), self.st),
        )
    }

    fn lines(
        &self,
        app: &App,
        theme: &Theme,
        setup: &SobolSetup,
        ix: &ResponseIndices,
        row: &Row,
    ) -> Vec<Line<'static>> {
        let (s, st) = (ix.first[row.index], ix.total[row.index]);
        let group = row.index >= setup.inputs.len();
        let name = pad(&text(app, &label(setup, row, self.unfolded)), self.name);
        let style = if group {
            theme.title()
        } else {
            Style::default()
        };
        let mut spans = vec![
            Span::styled(name, style),
            Span::raw(" "),
            Span::raw(pad(&value(app, s), self.s)),
            Span::raw(" "),
            Span::raw(pad(&value(app, st), self.st)),
            Span::raw(" "),
        ];
        let (full, light) = bar_cells(s.value, st.value, self.bar);
        let (f, l) = (text(app, FULL), text(app, LIGHT));
        spans.push(Span::styled(f.repeat(full), theme.bar()));
        spans.push(Span::styled(l.repeat(light), theme.bar()));
        let flag = s.sign().flag();
        let mut out = Vec::new();
        match flag {
            Some(f) if !self.flag_below => {
                spans.push(Span::raw(" ".repeat(self.bar - full - light + 1)));
                spans.push(Span::styled(f.to_string(), theme.dim()));
                out.push(Line::from(spans));
            }
            Some(f) => {
                out.push(Line::from(spans));
                out.push(Line::styled(
                    format!("{}S {f}", " ".repeat(self.name + 1)),
                    theme.dim(),
                ));
            }
            None => out.push(Line::from(spans)),
        }
        out
    }
}

/// A row's name: a group folded `+ chain1 (7)` or unfolded `- chain1`, an
/// input with the factor that varies it, indented under its group.
fn label(setup: &SobolSetup, row: &Row, unfolded: bool) -> String {
    let inputs = setup.inputs.len();
    if row.index >= inputs {
        let g = &setup.subjects.groups[row.index - inputs];
        return if unfolded {
            format!("- {}", g.name)
        } else {
            format!("+ {} ({})", g.name, g.members.len())
        };
    }
    let input = &setup.inputs[row.index];
    let name = match &input.factor {
        Some(f) => format!("{} ({f})", input.name),
        None => input.name.clone(),
    };
    if row.member {
        format!("  {name}")
    } else {
        name
    }
}

/// The cells of a bar `width` wide on the scale 0–1: S full, the rest of
/// ST light (a negative or unknown estimate draws nothing).
pub fn bar_cells(s: f64, st: f64, width: usize) -> (usize, usize) {
    let cells = |x: f64| {
        if x.is_finite() && x > 0.0 {
            ((x.min(1.0) * width as f64).round() as usize).min(width)
        } else {
            0
        }
    };
    let full = cells(s);
    let total = cells(st).max(full);
    (full, total - full)
}

#[cfg(test)]
mod tests {
    use super::bar_cells;

    #[test]
    fn a_bar_draws_s_full_and_the_rest_of_st_light() {
        assert_eq!(bar_cells(0.5, 0.75, 20), (10, 5));
        // a negative or unknown S draws nothing of its own
        assert_eq!(bar_cells(-0.01, 0.2, 10), (0, 2));
        assert_eq!(bar_cells(f64::NAN, f64::NAN, 10), (0, 0));
        // S above ST by noise: no light part; past 1: the whole bar
        assert_eq!(bar_cells(0.31, 0.29, 10), (3, 0));
        assert_eq!(bar_cells(1.02, 1.05, 8), (8, 0));
        assert_eq!(bar_cells(0.5, 0.5, 0), (0, 0));
    }
}
