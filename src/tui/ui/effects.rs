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
    let width_of = |xs: &mut dyn Iterator<Item = String>| xs.map(|x| x.chars().count()).max();
    let body: Vec<Line> = if app.interactions {
        // Columns as wide as the numbers; names get what is left.
        let vw =
            width_of(&mut a.interactions.iter().flat_map(|i| {
                [i.means[0][0], i.means[0][1], i.means[1][0], i.means[1][1]].map(num)
            }))
            .unwrap_or(4)
            .max(4);
        let names = a
            .interactions
            .iter()
            .map(|i| i.a.chars().count() + i.b.chars().count() + 1)
            .max()
            .unwrap_or(3);
        let nw = names.min(w.saturating_sub(4 * (vw + 1))).max(3);
        lines.push(Line::styled(
            pad(
                &format!(
                    "{} {} {} {} {}",
                    pad("a×b", nw),
                    rpad("a-b-", vw),
                    rpad("a-b+", vw),
                    rpad("a+b-", vw),
                    rpad("a+b+", vw)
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
                        rpad(&num(i.means[0][0]), vw),
                        rpad(&num(i.means[0][1]), vw),
                        rpad(&num(i.means[1][0]), vw),
                        rpad(&num(i.means[1][1]), vw)
                    ))
                })
                .collect()
        }
    } else {
        let vw = width_of(
            &mut a
                .main_effects
                .iter()
                .flat_map(|m| [m.low_mean, m.high_mean, m.effect].map(num)),
        )
        .unwrap_or(4)
        .max(4);
        let pw = width_of(&mut a.main_effects.iter().map(|m| pval(m.p)))
            .unwrap_or(1)
            .max(1);
        let names = a
            .main_effects
            .iter()
            .map(|m| m.factor.chars().count())
            .max()
            .unwrap_or(6)
            .max(6);
        // name, three numbers, p and the `*` of a significant effect.
        let nw = names.min(w.saturating_sub(3 * (vw + 1) + pw + 2)).max(4);
        let effect = if vw >= 6 { "effect" } else { "eff" };
        lines.push(Line::styled(
            pad(
                &format!(
                    "{} {} {} {} {}",
                    pad("factor", nw),
                    rpad("low", vw),
                    rpad("high", vw),
                    rpad(effect, vw),
                    rpad("p", pw)
                ),
                w,
            ),
            theme.header(),
        ));
        let alpha = app_alpha(app);
        a.main_effects
            .iter()
            .map(|m| {
                let text = format!(
                    "{} {} {} {} {}",
                    pad(&m.factor, nw),
                    rpad(&num(m.low_mean), vw),
                    rpad(&num(m.high_mean), vw),
                    rpad(&num(m.effect), vw),
                    rpad(&pval(m.p), pw)
                );
                if m.p.is_some_and(|p| p < alpha) {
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
