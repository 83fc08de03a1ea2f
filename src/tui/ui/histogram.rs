//! The histogram pane: a text histogram of the selected response for the
//! selected configuration, or all configurations pooled (`p`), with mean,
//! std, p95 and the 95 % coverage interval in µm or arcsec. The summaries
//! come from the snapshot's digest; drawing only re-bins counts to columns.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, notice, pad, pane_block, rpad};
use crate::design::treatment_label;
use crate::mc::{Histogram, Summary};
use crate::report::number::sig;
use crate::tui::app::{App, Pane};
use crate::tui::keymap::{Action, normal_key};

const EIGHTHS: [&str; 9] = [" ", "▁", "▂", "▃", "▄", "▅", "▆", "▇", "█"];

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let r = app.response_index();
    let which = match (&app.session.results, app.view.configs.selected()) {
        (Some(res), _) if app.view.histogram.pooled => {
            format!("all {} pooled", res.digest.configs)
        }
        (Some(res), Some(c)) => treatment_label(c, res.snapshot.study.factors.len()),
        _ => "-".into(),
    };
    let title = format!(
        "Histogram: {} {which} ({})",
        app.view.response,
        normal_key(Action::TogglePooled)
    );
    let block = pane_block(title, Pane::Histogram, app, theme, area.width);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.height == 0 {
        return;
    }
    let Some(res) = &app.session.results else {
        let text = format!("no samples yet: press {} to run", normal_key(Action::Run));
        return notice(frame, inner, &text, theme);
    };
    let data: Option<(Summary, Histogram)> = if app.view.histogram.pooled {
        res.digest.pooled.get(r).cloned()
    } else {
        app.view.configs.selected().and_then(|c| {
            let s = *res.digest.summary(c, r)?;
            (r < res.snapshot.table.responses.len())
                .then(|| (s, res.snapshot.table.histogram(c, r)))
        })
    };
    let Some((s, h)) = data else {
        return notice(frame, inner, "no data for this selection", theme);
    };
    let unit = app.view.response.unit();
    let w = inner.width as usize;
    let stats = format!("mean {} std {} p95 {}", sig(s.mean), sig(s.std), sig(s.p95));
    let with_unit = format!("{stats} {unit}");
    let interval = format!("95%: [{}, {}] {unit}", sig(s.ci95.0), sig(s.ci95.1));
    let with_n = format!("{interval}  n={}", s.n);
    let fit = |long: String, short: String| {
        if long.chars().count() <= w {
            long
        } else {
            short
        }
    };
    let mut lines = vec![
        Line::raw(pad(&fit(with_unit, stats), w)),
        Line::raw(pad(&fit(with_n, interval), w)),
    ];
    let infeasible = if app.view.histogram.pooled {
        Some(res.digest.infeasible_total())
    } else {
        app.view
            .configs
            .selected()
            .and_then(|c| res.digest.infeasible.get(c).copied())
    };
    if let Some(i) = infeasible.filter(|i| i.infeasible > 0) {
        let style = if i.too_many() {
            theme.error()
        } else {
            theme.stale()
        };
        let long = format!(
            "{} infeasible trials ({}) left out",
            i.infeasible,
            i.percent()
        );
        let short = format!("infeasible {}", i.percent());
        lines.push(Line::styled(pad(&fit(long, short), w), style));
    }
    let chart_h = (inner.height as usize).saturating_sub(lines.len() + 1);
    if s.n == 0 || chart_h == 0 {
        lines.truncate(inner.height as usize);
        frame.render_widget(Paragraph::new(lines), inner);
        return;
    }
    // Only the occupied bins: the engine's ranges are wider than the data.
    let first = h.bins.iter().position(|c| *c > 0).unwrap_or(0);
    let last = h
        .bins
        .iter()
        .rposition(|c| *c > 0)
        .unwrap_or(h.bins.len().saturating_sub(1));
    let bw = h.bin_width();
    let window: &[u64] = if h.bins.is_empty() {
        &[]
    } else {
        &h.bins[first..=last.max(first)]
    };
    lines.extend(chart(window, w, chart_h, theme));
    let lo = sig(h.lo + first as f64 * bw);
    let hi = sig(h.lo + (last + 1) as f64 * bw);
    let mut axis = format!("{lo}{}", rpad(&hi, w.saturating_sub(lo.chars().count())));
    if h.under + h.over > 0 {
        let tails = format!(" ‹{} {}›", h.under, h.over);
        if axis.chars().count() + tails.chars().count() <= w {
            axis = format!(
                "{lo}{}{}",
                rpad(
                    &hi,
                    w.saturating_sub(lo.chars().count() + tails.chars().count())
                ),
                tails
            );
        }
    }
    lines.push(Line::styled(axis, theme.dim()));
    frame.render_widget(Paragraph::new(lines), inner);
}

/// Column heights of `bins` re-binned onto `width` columns,
/// drawn `height` lines tall with eighth blocks.
fn chart(bins: &[u64], width: usize, height: usize, theme: &Theme) -> Vec<Line<'static>> {
    let n = bins.len();
    if width == 0 || n == 0 {
        return Vec::new();
    }
    // Mean count per bin of each column (a density): columns that cover 3
    // and 4 bins alternately would otherwise draw a comb.
    let cols: Vec<f64> = (0..width)
        .map(|j| {
            // Fewer bins than columns: each bin spans several columns.
            let a = (j * n / width).min(n - 1);
            let b = ((j + 1) * n / width).max(a + 1).min(n);
            bins[a..b].iter().sum::<u64>() as f64 / (b - a) as f64
        })
        .collect();
    let max = cols
        .iter()
        .copied()
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let levels: Vec<usize> = cols
        .iter()
        .map(|c| ((*c / max) * (height * 8) as f64).round() as usize)
        .collect();
    (0..height)
        .map(|row| {
            let base = (height - 1 - row) * 8;
            let text: String = levels
                .iter()
                .map(|l| EIGHTHS[l.saturating_sub(base).min(8)])
                .collect();
            Line::from(Span::styled(text, theme.bar()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(lines: &[Line<'_>]) -> Vec<String> {
        lines
            .iter()
            .map(|l| l.spans.iter().map(|s| s.content.as_ref()).collect())
            .collect()
    }

    #[test]
    fn a_flat_histogram_draws_flat_columns_whatever_the_bin_to_column_ratio() {
        let theme = Theme { color: false };
        for (bins, width) in [(144, 43), (256, 70), (20, 43), (43, 43)] {
            let lines = chart(&vec![100; bins], width, 4, &theme);
            for row in text(&lines) {
                assert_eq!(row.chars().count(), width);
                assert!(
                    row.chars().all(|c| c == '█'),
                    "{bins} bins on {width} columns: {row:?}"
                );
            }
        }
        // and a single peak stays a single peak
        let mut bins = vec![0; 100];
        bins[50] = 10;
        let top = &text(&chart(&bins, 25, 2, &theme))[0];
        assert_eq!(top.chars().filter(|c| *c != ' ').count(), 1, "{top:?}");
    }
}
