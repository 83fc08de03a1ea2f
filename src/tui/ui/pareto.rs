//! The Pareto pane: `analysis.pareto` of the selected response drawn as
//! horizontal bars exactly as the analysis orders them (largest first), the
//! reference (t critical value or Lenth's ME) as a marker column, and
//! significant bars marked with colour and a `●` before the term (a `*`
//! joins the factors of an interaction; in a fraction, `+` the rest of the
//! term's alias set). The header is the legend. `P` ranks by |effect| or by
//! the share of the total sum of squares instead ([`ParetoRank`]).

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, cut, notice, num_fit, pad, pane_block, rpad, wrap};
use crate::analysis::{Analysis, ParetoBar, ParetoKind};
use crate::report::number::sig;
use crate::tui::app::{App, Pane};
use crate::tui::keymap::{Action, normal_key};
use crate::tui::view::{ParetoRank, Scroll};

/// The mark of a significant term.
pub const SIGNIFICANT: &str = "●";

/// A bar as the pane draws it: the term with its aliases, the value ranked.
#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    /// The term, and in a fraction the rest of its alias set: `a*b + c*d`.
    pub term: String,
    pub value: f64,
    pub significant: bool,
}

/// What the pane ranks: the bars in order, largest first, the reference
/// line and what both are.
#[derive(Clone, Debug, PartialEq)]
pub struct Ranked {
    pub bars: Vec<Bar>,
    pub reference: Option<f64>,
    /// `|t|`, `|effect|` or `% of SS`.
    pub value_label: &'static str,
    /// `t crit`, `Lenth ME`, `t crit × se`; empty without a reference.
    pub reference_label: &'static str,
    /// Some term is aliased (a fraction).
    pub aliased: bool,
}

/// A term and the rest of its alias set, as the analysis view writes it.
pub fn with_aliases(term: &str, aliases: &[String]) -> String {
    if aliases.is_empty() {
        term.to_string()
    } else {
        format!("{term} + {}", aliases.join(" + "))
    }
}

/// The bars of `a` ranked by `rank`. The terms and their significance are
/// the analysis's; only the value and the order change. With |effect|
/// where the analysis ranks |t|, the reference is t crit × se, the effect
/// a term needs to be significant (every estimate of a two-level design has
/// the same se; where they differ there is no line).
pub fn ranked(a: &Analysis, rank: ParetoRank) -> Ranked {
    let p = &a.pareto;
    let effect = |term: &str| a.effects.iter().find(|e| e.term == term);
    let aliases = |term: &str| effect(term).map_or(&[][..], |e| e.aliases.as_slice());
    let rank = match (rank, p.kind) {
        (ParetoRank::Effect, ParetoKind::Effect) => ParetoRank::Analysis,
        (r, _) => r,
    };
    let value = |b: &ParetoBar| match rank {
        ParetoRank::Analysis => b.value,
        ParetoRank::Effect => effect(&b.term).map_or(f64::NAN, |e| e.effect.abs()),
        ParetoRank::Percent => effect(&b.term).map_or(f64::NAN, |e| e.percent),
    };
    let mut bars: Vec<Bar> = p
        .bars
        .iter()
        .map(|b| Bar {
            term: with_aliases(&b.term, aliases(&b.term)),
            value: value(b),
            significant: b.significant,
        })
        .collect();
    if rank != ParetoRank::Analysis {
        // stable: ties keep the analysis's order; NaN last
        bars.sort_by(|x, y| match (x.value.is_nan(), y.value.is_nan()) {
            (false, false) => y.value.total_cmp(&x.value),
            (a, b) => a.cmp(&b),
        });
    }
    let aliased = p.bars.iter().any(|b| !aliases(&b.term).is_empty());
    let (value_label, reference_label, reference) = match (rank, p.kind) {
        (ParetoRank::Analysis, ParetoKind::Standardized) => ("|t|", "t crit", p.reference),
        (ParetoRank::Analysis, ParetoKind::Effect) => ("|effect|", "Lenth ME", p.reference),
        (ParetoRank::Effect, _) => (
            "|effect|",
            "t crit × se",
            common_se(a).zip(p.reference).map(|(se, t)| t * se),
        ),
        (ParetoRank::Percent, _) => ("% of SS", "", None),
    };
    Ranked {
        bars,
        reference,
        value_label,
        reference_label,
        aliased,
    }
}

/// The standard error every ranked estimate shares, if they share one.
fn common_se(a: &Analysis) -> Option<f64> {
    let mut ses = a
        .effects
        .iter()
        .filter(|e| a.pareto.bars.iter().any(|b| b.term == e.term))
        .map(|e| e.se);
    let first = ses.next()??;
    ses.all(|se| se.is_some_and(|se| (se - first).abs() <= 1e-9 * first.abs()))
        .then_some(first)
        .filter(|se| se.is_finite() && *se > 0.0)
}

/// The legend in one line: `│ t crit 2.018 · ● 10`.
fn short_legend(r: &Ranked, significant: usize) -> String {
    match r.reference {
        Some(v) => format!(
            "│ {} {} · {SIGNIFICANT} {significant}",
            r.reference_label,
            sig(v)
        ),
        None => format!("{SIGNIFICANT} {significant}"),
    }
}

/// The legend, one line each: what the reference line is, the mark, and in
/// a fraction what `+` joins (what the bars are is in the title).
fn legend(r: &Ranked, significant: usize) -> Vec<String> {
    let mut out = vec![
        match r.reference {
            Some(v) => format!("│ = {} {} (reference)", r.reference_label, sig(v)),
            None => "no reference line".to_string(),
        },
        format!(
            "{SIGNIFICANT} = significant ({significant} of {})",
            r.bars.len()
        ),
    ];
    if r.aliased {
        out.push("a + b = aliased: one estimate of their sum".to_string());
    }
    out
}

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let response = app.view.response;
    let analysis = app.session.analysis();
    let title = match &analysis {
        Some((a, _)) if !a.is_empty() => {
            let a = &a[app.response_index().min(a.len() - 1)];
            let ranked = ranked(a, app.view.pareto_rank);
            format!("Pareto: {response} {}, {}", a.statistic, ranked.value_label)
        }
        _ => format!("Pareto: {response}"),
    };
    let block = pane_block(title, Pane::Pareto, app, theme, area.width);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.height == 0 {
        return;
    }
    let Some((analyses, pending)) = analysis else {
        let text = format!("no results yet: press {} to run", normal_key(Action::Run));
        return notice(frame, inner, &text, theme);
    };
    let Some(a) = analyses.get(app.response_index()) else {
        let text = if app
            .session
            .results
            .as_ref()
            .is_some_and(|r| r.snapshot.study.factors.is_empty())
        {
            format!(
                "no factors: nothing to rank ({} adds one in Setup)",
                normal_key(Action::AddFactor)
            )
        } else {
            "no analysis in this snapshot yet".to_string()
        };
        return notice(frame, inner, &text, theme);
    };
    let mut lines = Vec::new();
    let withheld = app.significance_withheld();
    let ranked = ranked(a, app.view.pareto_rank);
    let significant = if withheld.is_some() {
        0
    } else {
        ranked.bars.iter().filter(|b| b.significant).count()
    };
    let w = inner.width as usize;
    // the legend wraps (its numbers are never cut), a space in from the
    // border; when it would leave fewer than three bars, without the
    // aliases' line, then in short
    let wrapped = |text: &str| wrap(text, w.saturating_sub(1));
    let full = legend(&ranked, significant);
    let lines_of =
        |texts: &[String]| -> Vec<String> { texts.iter().flat_map(|t| wrapped(t)).collect() };
    let mut legend_lines = lines_of(&full);
    if usize::from(inner.height) < legend_lines.len() + 4 {
        legend_lines = lines_of(&full[..2]);
    }
    if usize::from(inner.height) < legend_lines.len() + 4 {
        legend_lines = wrapped(&short_legend(&ranked, significant));
    }
    lines.extend(legend_lines.into_iter().map(|l| Line::raw(format!(" {l}"))));
    if pending {
        let text = format!("(re-analysing on {}…)", app.session.statistic);
        lines.extend(
            wrap(&text, w)
                .into_iter()
                .map(|l| Line::styled(l, theme.dim())),
        );
    }
    match &withheld {
        Some(why) => lines.extend(
            wrap(why, w)
                .into_iter()
                .map(|l| Line::styled(pad(&l, w), theme.error())),
        ),
        // the error term when there is room for it and eight bars
        None if usize::from(inner.height) >= lines.len() + 9 => lines.push(Line::styled(
            pad(&format!("error: {}", a.error_term), w),
            theme.dim(),
        )),
        None => {}
    }
    let rows = (inner.height as usize).saturating_sub(lines.len());
    lines.extend(bar_lines(
        &ranked,
        withheld.is_none(),
        &app.view.pareto,
        w,
        rows,
        theme,
    ));
    frame.render_widget(Paragraph::new(lines), inner);
}

/// The bar lines, at most `rows` of them from `scroll`'s first (when they
/// do not all fit, the last line says which are shown); bars are marked
/// significant only when `significance` is drawn.
pub fn bar_lines(
    p: &Ranked,
    significance: bool,
    scroll: &Scroll,
    width: usize,
    rows: usize,
    theme: &Theme,
) -> Vec<Line<'static>> {
    let significant = |b: &Bar| significance && b.significant;
    let mut out = Vec::new();
    if rows == 0 {
        return out;
    }
    if p.bars.is_empty() {
        out.push(Line::styled("no terms", theme.dim()));
        return out;
    }
    let len = p.bars.len();
    // the last line says which are shown, when there is room for a bar too
    let page = if len > rows && rows > 1 {
        rows - 1
    } else {
        len.min(rows)
    };
    let first = scroll.first(len, page);
    let shown = &p.bars[first..(first + page).min(len)];
    let term_w = shown
        .iter()
        .map(|b| b.term.chars().count())
        .max()
        .unwrap_or(1)
        .clamp(2, 14.max(width * 2 / 5))
        + 3;
    let value_w = 8;
    let bar_w = width.saturating_sub(term_w + value_w + 1).max(1);
    let max = p
        .bars
        .iter()
        .map(|b| b.value)
        .chain(p.reference)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let scale = |v: f64| -> usize {
        if max > 0.0 && v.is_finite() {
            ((v / max) * bar_w as f64).round().clamp(0.0, bar_w as f64) as usize
        } else {
            0
        }
    };
    // Reference marker column (the last column when it equals the maximum).
    let ref_col = p.reference.map(|r| scale(r).min(bar_w - 1));
    for b in shown {
        let len = scale(b.value);
        let mut spans = Vec::new();
        let mark = if significant(b) { SIGNIFICANT } else { " " };
        let term = pad(&cut(&format!("{mark} {}", b.term), term_w - 1), term_w);
        let style = if significant(b) {
            theme.significant()
        } else {
            ratatui::style::Style::default()
        };
        spans.push(Span::styled(term, style));
        let bar_style = if significant(b) {
            theme.significant()
        } else {
            theme.bar()
        };
        for col in 0..bar_w {
            let on_ref = ref_col == Some(col);
            let (ch, st) = match (col < len, on_ref) {
                (true, true) => ("┃", theme.reference()),
                (false, true) => ("│", theme.reference()),
                (true, false) => ("█", bar_style),
                (false, false) => (" ", ratatui::style::Style::default()),
            };
            spans.push(Span::styled(ch, st));
        }
        spans.push(Span::raw(rpad(&num_fit(b.value, value_w - 1), value_w)));
        out.push(Line::from(spans));
    }
    if page < len && rows > 1 {
        let below = len - first - shown.len();
        let significant_below = p.bars[first + shown.len()..]
            .iter()
            .filter(|b| significant(b))
            .count();
        let mut text = format!("{}–{} of {len}", first + 1, first + shown.len());
        if below > 0 {
            text.push_str(&format!(", {below} smaller"));
            if significant_below > 0 {
                text.push_str(&format!(" ({significant_below} {SIGNIFICANT})"));
            }
        }
        // the keys when they fit
        if text.chars().count() + 11 <= width {
            text.push_str(", ↑↓ scroll");
        } else if text.chars().count() + 4 <= width {
            text.push_str(", ↑↓");
        }
        out.push(Line::styled(cut(&text, width), theme.dim()));
    }
    out
}
