//! The effects pane: the main-effects table (mean at low and high level,
//! effect, p) of the selected response, or with `i` the two-way interaction
//! table (means at the four level pairs). In a fraction each row names
//! the rest of its alias set after a `+`: the estimate is their sum.
//!
//! Number columns are as wide as their widest number; names get what is
//! left. The table scrolls by the pane's scroll line.

use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Cell, Row, Table, TableState};

use super::pareto::{SIGNIFICANT, with_aliases};
use super::{Theme, cut, notice, num_fit, pane_block, pval};
use crate::analysis::{Analysis, Interaction, MainEffect};
use crate::report::number::{sig, sig_u};
use crate::tui::app::{App, Pane};
use crate::tui::keymap::{Action, normal_key};

/// A right-aligned cell.
fn right<'a>(text: impl Into<String>) -> Cell<'a> {
    Cell::from(Line::from(text.into()).right_aligned())
}

fn widest(xs: impl Iterator<Item = String>) -> Option<usize> {
    xs.map(|x| x.chars().count()).max()
}

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let response = app.view.response;
    let unit = response.unit();
    let analysis = app.session.analysis();
    let statistic = analysis
        .as_ref()
        .and_then(|(a, _)| a.first())
        .map_or(app.session.statistic.name().to_string(), |a| {
            a.statistic.clone()
        });
    let toggle = normal_key(Action::ToggleInteractions);
    let title = if app.view.effects.interactions {
        format!("Interactions: {response} {statistic}, {unit} ({toggle})")
    } else {
        format!("Main effects: {response} {statistic}, {unit} ({toggle})")
    };
    let block = pane_block(title, Pane::Effects, app, theme, area.width);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.height == 0 {
        return;
    }
    let Some(a) = analysis.and_then(|(a, _)| a.get(app.response_index())) else {
        let text = format!("no effects yet: press {} to run", normal_key(Action::Run));
        return notice(frame, inner, &text, theme);
    };
    let w = inner.width as usize;
    let (table, len) = if app.view.effects.interactions {
        interactions(a, w, app, theme)
    } else {
        main_effects(a, w, app, theme)
    };
    let rows = (inner.height as usize).saturating_sub(1);
    let scroll = app.view.effects.scroll.first(len, rows);
    let mut state = TableState::default().with_offset(scroll);
    frame.render_stateful_widget(table, inner, &mut state);
}

/// The main-effects table and its number of rows. The names get what the
/// numbers leave (at least 3 columns); when even that does not fit, the
/// low and high means go, then the numbers are rounded to fit.
fn main_effects<'a>(a: &Analysis, w: usize, app: &App, theme: &Theme) -> (Table<'a>, usize) {
    let m = &a.main_effects;
    let widest_of = |f: &dyn Fn(&MainEffect) -> f64| widest(m.iter().map(|m| sig(f(m))));
    let mut vw = widest_of(&|m| m.low_mean)
        .max(widest_of(&|m| m.high_mean))
        .max(widest_of(&|m| m.effect))
        .unwrap_or(4)
        .max(4);
    // the p column ends with the significance mark (or a blank)
    let pw = widest(m.iter().map(|m| pval(m.p))).unwrap_or(1).max(1) + 1;
    // a fraction's main effect is the sum of its alias set
    let name = |m: &MainEffect| {
        let aliases = a.effects.iter().find(|e| e.term == m.factor);
        with_aliases(&m.factor, aliases.map_or(&[][..], |e| e.aliases.as_slice()))
    };
    let names = widest(m.iter().map(name)).unwrap_or(6).max(6);
    let means = 3 + 3 * (vw + 1) + pw < w;
    let numbers = if means { 3 } else { 1 };
    if 3 + numbers * (vw + 1) + pw + 1 > w {
        vw = w.saturating_sub(3 + pw + 2).max(1);
    }
    // the effect with its Monte Carlo uncertainty, where there is room
    let u_of = |m: &MainEffect| {
        a.effects
            .iter()
            .find(|e| e.term == m.factor)
            .and_then(|e| e.u)
            .unwrap_or(f64::NAN)
    };
    let with_u = widest(m.iter().map(|m| sig_u(m.effect, u_of(m)))).unwrap_or(0);
    let ew = if with_u > vw && numbers * (vw + 1) + (with_u - vw) + pw + 1 + names.min(8) <= w {
        with_u
    } else {
        vw
    };
    let nw = names
        .min(w.saturating_sub(numbers * (vw + 1) + (ew - vw) + pw + 1))
        .max(3);
    let effect = match ew {
        _ if ew > vw => "effect ± u",
        6.. => "effect",
        _ => "eff",
    };
    let mut titles = vec![Cell::from(cut("factor", nw))];
    if means {
        titles.extend([right("low"), right("high")]);
    }
    titles.extend([right(effect), right("p ")]);
    let header = Row::new(titles).style(theme.header());
    let alpha = app
        .session
        .results
        .as_ref()
        .map_or(app.session.study.analysis.alpha, |r| {
            r.snapshot.study.analysis.alpha
        });
    let withheld = app.significance_withheld();
    let rows: Vec<Row> = m
        .iter()
        .map(|m| {
            let significant = withheld.is_none() && m.p.is_some_and(|p| p < alpha);
            let mark = if significant { SIGNIFICANT } else { " " };
            let mut cells = vec![Cell::from(cut(&name(m), nw))];
            if means {
                cells.extend([
                    right(num_fit(m.low_mean, vw)),
                    right(num_fit(m.high_mean, vw)),
                ]);
            }
            let effect = if ew > vw {
                sig_u(m.effect, u_of(m))
            } else {
                num_fit(m.effect, vw)
            };
            cells.extend([right(effect), right(format!("{}{mark}", pval(m.p)))]);
            let row = Row::new(cells);
            if significant {
                row.style(theme.significant())
            } else {
                row
            }
        })
        .collect();
    let len = rows.len();
    let mut widths = vec![Constraint::Length(nw as u16)];
    widths.extend(std::iter::repeat_n(
        Constraint::Length(vw as u16),
        numbers - 1,
    ));
    widths.push(Constraint::Length(ew as u16));
    widths.push(Constraint::Length(pw as u16));
    (Table::new(rows, widths).header(header), len)
}

/// The two-way interaction table and its number of rows: per pair, the
/// means with the first and the second factor at low (-) or high (+). The
/// pair is named by its factors, or by their letters when the names do not
/// fit; the numbers are rounded to fit.
fn interactions<'a>(a: &Analysis, w: usize, app: &App, theme: &Theme) -> (Table<'a>, usize) {
    let it = &a.interactions;
    let mut vw = widest(
        it.iter()
            .flat_map(|i| [i.means[0][0], i.means[0][1], i.means[1][0], i.means[1][1]].map(sig)),
    )
    .unwrap_or(4)
    .max(4);
    // a fraction's interaction is the sum of its alias set
    let aliases = |i: &Interaction| {
        let term = format!("{}*{}", i.a, i.b);
        a.effects
            .iter()
            .find(|e| e.term == term)
            .map_or(&[][..], |e| e.aliases.as_slice())
    };
    let pair = |i: &Interaction| with_aliases(&format!("{}×{}", i.a, i.b), aliases(i));
    let plain = widest(it.iter().map(|i| format!("{}×{}", i.a, i.b)))
        .unwrap_or(4)
        .max(4);
    // letters: `a×b` for factors 1 and 2 (`a×b+` when aliased); the alias
    // sets get what the numbers leave
    let letters = plain + 4 * (vw + 1) > w;
    let names = if letters {
        3 + usize::from(it.iter().any(|i| !aliases(i).is_empty()))
    } else {
        widest(it.iter().map(pair))
            .unwrap_or(4)
            .clamp(plain, w.saturating_sub(4 * (vw + 1)).max(plain))
    };
    if names + 4 * (vw + 1) > w {
        vw = (w.saturating_sub(names) / 4).saturating_sub(1).max(1);
    }
    // at least the letters, and the title when there is room
    let nw = names.max(4).min(w.saturating_sub(4 * (vw + 1))).max(3);
    let factor_names: Vec<&str> = app
        .session
        .results
        .as_ref()
        .map(|r| {
            r.snapshot
                .study
                .factors
                .iter()
                .map(|f| f.name.as_str())
                .collect()
        })
        .unwrap_or_default();
    let letter = |name: &str| {
        factor_names.iter().position(|n| *n == name).map_or_else(
            || name.to_string(),
            |j| char::from(b'a' + (j as u8 % 26)).to_string(),
        )
    };
    let header = Row::new([
        Cell::from(cut("pair", nw)),
        right("--"),
        right("-+"),
        right("+-"),
        right("++"),
    ])
    .style(theme.header());
    let rows: Vec<Row> = if it.is_empty() {
        vec![Row::new([Cell::from("fewer than two factors").column_span(5)]).style(theme.dim())]
    } else {
        it.iter()
            .map(|i| {
                let name = if letters {
                    let short = format!("{}×{}", letter(&i.a), letter(&i.b));
                    if aliases(i).is_empty() {
                        short
                    } else {
                        format!("{short}+")
                    }
                } else {
                    pair(i)
                };
                Row::new([
                    Cell::from(cut(&name, nw)),
                    right(num_fit(i.means[0][0], vw)),
                    right(num_fit(i.means[0][1], vw)),
                    right(num_fit(i.means[1][0], vw)),
                    right(num_fit(i.means[1][1], vw)),
                ])
            })
            .collect()
    };
    let len = rows.len();
    let widths = [
        Constraint::Length(nw as u16),
        Constraint::Length(vw as u16),
        Constraint::Length(vw as u16),
        Constraint::Length(vw as u16),
        Constraint::Length(vw as u16),
    ];
    (Table::new(rows, widths).header(header), len)
}
