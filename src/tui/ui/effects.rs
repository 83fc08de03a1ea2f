//! The effects pane: the main-effects table (mean at low and high level,
//! effect, p) of the selected response, or with `i` the two-way interaction
//! table (means at the four level pairs).

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::Paragraph;

use super::{Theme, notice, num, pad, pane_block, pval, rpad};
use crate::tui::app::{App, Pane};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let unit = app.response.unit();
    let analysis = app.analysis();
    let statistic = analysis
        .as_ref()
        .and_then(|(a, _)| a.first())
        .map_or(app.statistic.name().to_string(), |a| a.statistic.clone());
    let title = if app.interactions {
        format!("Interactions: {} {statistic}, {unit} (i)", app.response)
    } else {
        format!("Main effects: {} {statistic}, {unit} (i)", app.response)
    };
    let block = pane_block(title, Pane::Effects, app, theme);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.height == 0 {
        return;
    }
    let Some(a) = analysis.and_then(|(a, _)| a.get(app.response_index()).cloned()) else {
        return notice(frame, inner, "no effects yet: press r to run", theme);
    };
    let w = inner.width as usize;
    let mut lines: Vec<Line> = Vec::new();
    let body: Vec<Line> = if app.interactions {
        let nw = a
            .interactions
            .iter()
            .map(|i| i.a.chars().count() + i.b.chars().count() + 1)
            .max()
            .unwrap_or(3)
            .clamp(3, 16);
        lines.push(Line::styled(
            pad(
                &format!(
                    "{} {} {} {} {}",
                    pad("a×b", nw),
                    rpad("a- b-", 9),
                    rpad("a- b+", 9),
                    rpad("a+ b-", 9),
                    rpad("a+ b+", 9)
                ),
                w,
            ),
            theme.header(),
        ));
        if a.interactions.is_empty() {
            vec![Line::styled("fewer than two factors", theme.dim())]
        } else {
            a.interactions
                .iter()
                .map(|i| {
                    Line::raw(format!(
                        "{} {} {} {} {}",
                        pad(&format!("{}×{}", i.a, i.b), nw),
                        rpad(&num(i.means[0][0]), 9),
                        rpad(&num(i.means[0][1]), 9),
                        rpad(&num(i.means[1][0]), 9),
                        rpad(&num(i.means[1][1]), 9)
                    ))
                })
                .collect()
        }
    } else {
        let nw = a
            .main_effects
            .iter()
            .map(|m| m.factor.chars().count())
            .max()
            .unwrap_or(6)
            .clamp(6, 14);
        lines.push(Line::styled(
            pad(
                &format!(
                    "{} {} {} {} {}",
                    pad("factor", nw),
                    rpad("low", 8),
                    rpad("high", 8),
                    rpad("effect", 8),
                    rpad("p", 6)
                ),
                w,
            ),
            theme.header(),
        ));
        a.main_effects
            .iter()
            .map(|m| {
                let text = format!(
                    "{} {} {} {} {}",
                    pad(&m.factor, nw),
                    rpad(&num(m.low_mean), 8),
                    rpad(&num(m.high_mean), 8),
                    rpad(&num(m.effect), 8),
                    rpad(&pval(m.p), 6)
                );
                let significant = m.p.is_some_and(|p| p < app_alpha(app));
                if significant {
                    Line::styled(format!("{text}*"), theme.significant())
                } else {
                    Line::raw(text)
                }
            })
            .collect()
    };
    let rows = (inner.height as usize).saturating_sub(lines.len());
    let max_scroll = body.len().saturating_sub(rows);
    let scroll = app.effects_scroll.min(max_scroll);
    lines.extend(body.into_iter().skip(scroll).take(rows));
    frame.render_widget(Paragraph::new(lines), inner);
}

fn app_alpha(app: &App) -> f64 {
    app.results.as_ref().map_or(app.study.analysis.alpha, |r| {
        r.snapshot.study.analysis.alpha
    })
}
