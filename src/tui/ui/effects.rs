//! The effects pane: the main-effects table (mean at low and high level,
//! effect, p) of the selected response, or with `i` the two-way interaction
//! table (means at the four level pairs).
//!
//! Number columns are as wide as their widest number; names get what is
//! left. The table scrolls by the pane's scroll line.

use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Cell, Row, Table, TableState};

use super::{Theme, cut, notice, pane_block, pval};
use crate::analysis::Analysis;
use crate::report::number::sig;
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
    let block = pane_block(title, Pane::Effects, app, theme);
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
        interactions(a, w, theme)
    } else {
        main_effects(a, w, app, theme)
    };
    let rows = (inner.height as usize).saturating_sub(1);
    let scroll = app.view.effects.scroll.first(len, rows);
    let mut state = TableState::default().with_offset(scroll);
    frame.render_stateful_widget(table, inner, &mut state);
}

/// The main-effects table and its number of rows.
fn main_effects<'a>(a: &Analysis, w: usize, app: &App, theme: &Theme) -> (Table<'a>, usize) {
    let m = &a.main_effects;
    let vw = widest(
        m.iter()
            .flat_map(|m| [m.low_mean, m.high_mean, m.effect].map(sig)),
    )
    .unwrap_or(4)
    .max(4);
    let pw = widest(m.iter().map(|m| pval(m.p))).unwrap_or(1).max(1);
    let names = widest(m.iter().map(|m| m.factor.clone()))
        .unwrap_or(6)
        .max(6);
    // name, three numbers, p and the `*` of a significant effect.
    let nw = names.min(w.saturating_sub(3 * (vw + 1) + pw + 2)).max(4);
    let effect = if vw >= 6 { "effect" } else { "eff" };
    // The p column ends with the significance mark (or a blank).
    let header = Row::new([
        Cell::from(cut("factor", nw)),
        right("low"),
        right("high"),
        right(effect),
        right("p "),
    ])
    .style(theme.header());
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
            let mark = if significant { "*" } else { " " };
            let row = Row::new([
                Cell::from(cut(&m.factor, nw)),
                right(sig(m.low_mean)),
                right(sig(m.high_mean)),
                right(sig(m.effect)),
                right(format!("{}{mark}", pval(m.p))),
            ]);
            if significant {
                row.style(theme.significant())
            } else {
                row
            }
        })
        .collect();
    let len = rows.len();
    let widths = [
        Constraint::Length(nw as u16),
        Constraint::Length(vw as u16),
        Constraint::Length(vw as u16),
        Constraint::Length(vw as u16),
        Constraint::Length(pw as u16 + 1),
    ];
    (Table::new(rows, widths).header(header), len)
}

/// The two-way interaction table and its number of rows.
fn interactions<'a>(a: &Analysis, w: usize, theme: &Theme) -> (Table<'a>, usize) {
    let it = &a.interactions;
    let vw = widest(
        it.iter()
            .flat_map(|i| [i.means[0][0], i.means[0][1], i.means[1][0], i.means[1][1]].map(sig)),
    )
    .unwrap_or(4)
    .max(4);
    let names = it
        .iter()
        .map(|i| i.a.chars().count() + i.b.chars().count() + 1)
        .max()
        .unwrap_or(3);
    let nw = names.min(w.saturating_sub(4 * (vw + 1))).max(3);
    let header = Row::new([
        Cell::from("a×b"),
        right("a-b-"),
        right("a-b+"),
        right("a+b-"),
        right("a+b+"),
    ])
    .style(theme.header());
    let rows: Vec<Row> = if it.is_empty() {
        vec![Row::new([Cell::from("fewer than two factors").column_span(5)]).style(theme.dim())]
    } else {
        it.iter()
            .map(|i| {
                Row::new([
                    Cell::from(cut(&format!("{}×{}", i.a, i.b), nw)),
                    right(sig(i.means[0][0])),
                    right(sig(i.means[0][1])),
                    right(sig(i.means[1][0])),
                    right(sig(i.means[1][1])),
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
