//! The analysis view (`A`), drawn over the panes: for the selected
//! response and statistic, the analysis settings (alpha and pool_order,
//! editable), the error term, Lenth's PSE and ME, the reduced model, the
//! ANOVA table and every effect with its % contribution (largest first).
//! Everything below the settings line scrolls.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::checks::view_frame;
use super::{Theme, cut, fit_spans, num_fit, pad, pval, rpad, wrap};
use crate::analysis::Analysis;
use crate::report::number::sig;
use crate::tui::app::{App, EditField, Mode, with_cursor};
use crate::tui::keymap::{Action, Context, key_name, normal_key};
use crate::tui::setup_fields as fields;

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "—".into(), sig)
}

pub fn render(frame: &mut Frame, panes: Rect, app: &App, theme: &Theme) {
    let response = app.view.response;
    let analysis = app.session.analysis();
    let a = analysis
        .as_ref()
        .and_then(|(a, _)| a.get(app.response_index()));
    let title = match a {
        Some(a) => format!(
            " Analysis: {response} {}, {}{} ",
            a.statistic,
            response.unit(),
            super::side(app)
        ),
        None => format!(" Analysis: {response}{} ", super::side(app)),
    };
    let bottom = format!(
        " ←→ setting · Enter edit (applied at once) · ↑↓ scroll · {} close ",
        key_name(&[Context::Analysis], Action::CloseView)
    );
    let Some(inner) = view_frame(frame, panes, theme, &title, &bottom) else {
        return;
    };
    let w = usize::from(inner.width);

    // The settings line: the edited study's, the cursor's one highlighted.
    let editing = match &app.mode {
        Mode::Edit {
            field: EditField::View(s),
            buffer,
            error,
        } => Some((*s, buffer.as_str(), error.as_deref())),
        _ => None,
    };
    let mut spans = Vec::new();
    let settings = fields::analysis_fields();
    for (i, setting) in settings.iter().copied().enumerate() {
        let name = fields::label(&app.session.study, setting);
        let value = match editing {
            Some((s, buffer, _)) if s == setting => with_cursor(buffer, app.line_cursor),
            _ => fields::text(&app.session.study, setting),
        };
        spans.push(Span::raw(format!("{name} ")));
        let style = if i
            == app
                .view
                .analysis
                .setting
                .min(settings.len().saturating_sub(1))
        {
            theme.selected()
        } else {
            Style::default()
        };
        spans.push(Span::styled(
            pad(&value, 6.max(value.chars().count())),
            style,
        ));
        spans.push(Span::raw("  "));
    }
    let mut head = vec![Line::from(fit_spans(spans, w))];
    if let Some((_, _, Some(e))) = editing {
        head.extend(
            wrap(&format!("✗ {e}"), w)
                .into_iter()
                .map(|l| Line::styled(l, theme.error())),
        );
    }
    if let Some(res) = &app.session.results {
        let used = &res.snapshot.study.analysis;
        let edited = &app.session.study.analysis;
        if used.alpha != edited.alpha || used.pool_order != edited.pool_order {
            head.extend(
                wrap(
                    &format!(
                        "the results on screen used alpha {} and pool_order {} ({} runs the edited ones)",
                        used.alpha,
                        used.pool_order,
                        normal_key(Action::Run)
                    ),
                    w,
                )
                .into_iter()
                .map(|l| Line::styled(l, theme.stale())),
            );
        }
    }
    let body = match a {
        Some(a) => body_lines(a, app, w, theme),
        None => vec![Line::styled(
            match &app.session.results {
                None => format!("no analysis yet: press {} to run", normal_key(Action::Run)),
                Some(_) => "no analysis: the design has no factors".to_string(),
            },
            theme.dim(),
        )],
    };
    let page = usize::from(inner.height).saturating_sub(head.len());
    let first = app.view.analysis.scroll.first(body.len(), page);
    let mut lines = head;
    lines.extend(body.into_iter().skip(first).take(page));
    frame.render_widget(Paragraph::new(lines), inner);
}

/// Everything below the settings line.
fn body_lines(a: &Analysis, app: &App, w: usize, theme: &Theme) -> Vec<Line<'static>> {
    let mut out: Vec<Line<'static>> = Vec::new();
    let text = |t: String, style: Style, out: &mut Vec<Line<'static>>| {
        out.extend(wrap(&t, w).into_iter().map(|l| Line::styled(l, style)));
    };
    let plain = Style::default();
    text(
        format!("error term: {} ({} df)", a.error_term, a.error_df),
        plain,
        &mut out,
    );
    text(
        format!(
            "Lenth PSE {} · ME {} · grand mean {}",
            opt(a.lenth_pse),
            opt(a.lenth_me),
            sig(a.grand_mean)
        ),
        plain,
        &mut out,
    );
    if let Some(why) = app.significance_withheld() {
        text(why, theme.error(), &mut out);
    }
    text(
        format!(
            "reduced model: {}",
            if a.model.terms.is_empty() {
                "the grand mean alone (no significant term)".to_string()
            } else {
                a.model.terms.join(" + ")
            }
        ),
        plain,
        &mut out,
    );
    out.push(Line::raw(""));

    // ANOVA: the columns that fit (MS, then F, go when narrow).
    let src_w = a
        .anova
        .iter()
        .map(|r| r.source.chars().count())
        .max()
        .unwrap_or(6)
        .clamp(6, 24);
    let num = 9;
    let full = src_w + 4 + 5 * (num + 1);
    let (show_ms, show_f) = (full <= w, full - (num + 1) <= w);
    out.push(Line::styled("ANOVA".to_string(), theme.title()));
    let row = |cells: Vec<String>| -> String { cells.join(" ") };
    let mut titles = vec![pad("source", src_w), rpad("DF", 4), rpad("SS", num)];
    if show_ms {
        titles.push(rpad("MS", num));
    }
    if show_f {
        titles.push(rpad("F", num));
    }
    titles.push(rpad("p", num));
    out.push(Line::styled(cut(&row(titles), w), theme.header()));
    for r in &a.anova {
        let mut cells = vec![
            pad(&r.source, src_w),
            rpad(&r.df.to_string(), 4),
            rpad(&sig(r.ss), num),
        ];
        if show_ms {
            cells.push(rpad(&opt(r.ms), num));
        }
        if show_f {
            cells.push(rpad(&opt(r.f), num));
        }
        cells.push(rpad(&pval(r.p), num));
        out.push(Line::raw(cut(&row(cells), w)));
    }
    out.push(Line::raw(""));

    // Every effect, the largest contribution first.
    out.push(Line::styled(
        "effects, by % contribution to the total SS".to_string(),
        theme.title(),
    ));
    let term_w = a
        .effects
        .iter()
        .map(|e| e.term.chars().count())
        .max()
        .unwrap_or(4)
        .clamp(4, 20);
    out.push(Line::styled(
        cut(
            &row(vec![
                pad("term", term_w),
                rpad("%", 6),
                rpad("effect", num),
                rpad("t", num),
                rpad("p", 6),
                "pooled".into(),
            ]),
            w,
        ),
        theme.header(),
    ));
    let mut effects: Vec<_> = a.effects.iter().collect();
    effects.sort_by(|x, y| y.percent.total_cmp(&x.percent));
    for e in effects {
        out.push(Line::raw(cut(
            &row(vec![
                pad(&e.term, term_w),
                rpad(&format!("{:.1}", e.percent), 6),
                rpad(&sig(e.effect), num),
                rpad(&e.t.map_or_else(|| "—".into(), |t| num_fit(t, num)), num),
                rpad(&pval(e.p), 6),
                pad(if e.pooled { "pooled" } else { "" }, 6),
                // a fraction's estimate is the sum of its alias set
                if e.aliases.is_empty() {
                    String::new()
                } else {
                    format!("+ {}", e.aliases.join(" + "))
                },
            ]),
            w,
        )));
    }
    out
}
