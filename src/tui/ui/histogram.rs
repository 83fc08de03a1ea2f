//! The histogram pane: a text histogram of the selected response for the
//! selected configuration, or all configurations pooled (`p`), with mean,
//! std, p95, the 95 % coverage interval and the study's checks on that
//! response, in µm or arcsec.
//!
//! The axis runs over the data (from 0 for a magnitude such as `et`), not
//! over the engine's bins, and its end labels carry the unit; the row
//! under the chart marks the mean `m`, the p95 `p` (±p95 for a signed
//! response: it is the 95th percentile of |x|) and a check's limit `L`.
//! Counts are spread over the columns in proportion to how much of each
//! bin a column covers, so any width draws the same shape (no comb).
//! The summaries come from the snapshot's digest.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{Theme, notice, pad, pane_block, rpad, wrap};
use crate::mc::{Histogram, Summary};
use crate::report::number::{sig, sig_u};
use crate::study::{Basis, Check, CheckVerdict, Response, Statistic};
use crate::tui::app::{App, Pane};
use crate::tui::digest::Density;
use crate::tui::keymap::{Action, normal_key};

const EIGHTHS: [&str; 9] = [" ", "▁", "▂", "▃", "▄", "▅", "▆", "▇", "█"];

/// A limit beyond the data within this fraction of the data's range
/// widens the axis to show it.
const LIMIT_REACH: f64 = 0.25;

/// Responses that are magnitudes (never negative): their axis starts at 0.
fn is_magnitude(r: Response) -> bool {
    matches!(r, Response::Et | Response::Shift)
}

/// Where a check's limit lies on the response's axis: a limit on the mean
/// is a value, one on p95 is ±(a value) for a signed response; std and
/// rms are spreads, not positions.
fn limit_positions(check: &Check, magnitude: bool) -> Vec<f64> {
    match check.statistic {
        Statistic::Mean => vec![check.limit],
        Statistic::P95 if magnitude => vec![check.limit],
        Statistic::P95 => vec![-check.limit, check.limit],
        Statistic::Std | Statistic::Rms => Vec::new(),
    }
}

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let r = app.response_index();
    let which = match (&app.session.results, app.view.configs.selected()) {
        (Some(res), _) if app.view.histogram.pooled => {
            format!("all {} pooled", res.digest.configs)
        }
        (Some(res), Some(c)) => res.digest.label(c).to_string(),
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
    let selected = app.view.configs.selected();
    let data: Option<(Summary, Histogram)> = if app.view.histogram.pooled {
        res.digest.pooled.get(r).cloned()
    } else {
        selected.and_then(|c| {
            let s = *res.digest.summary(c, r)?;
            (r < res.snapshot.table.responses.len())
                .then(|| (s, res.snapshot.table.histogram(c, r)))
        })
    };
    let Some((s, h)) = data else {
        return notice(frame, inner, "no data for this selection", theme);
    };
    // the marked configuration (`m`), overlaid on the selected one
    let marked: Option<(usize, Summary, Histogram)> = app
        .view
        .configs
        .marked
        .filter(|&m| !app.view.histogram.pooled && Some(m) != selected)
        .and_then(|m| {
            let sm = *res.digest.summary(m, r)?;
            (sm.n > 0 && r < res.snapshot.table.responses.len())
                .then(|| (m, sm, res.snapshot.table.histogram(m, r)))
        });
    let response = app.view.response;
    let magnitude = is_magnitude(response);
    let unit = response.unit();
    let w = inner.width as usize;
    let mut lines: Vec<Line> = Vec::new();
    let text = |t: String, style: ratatui::style::Style, lines: &mut Vec<Line>| {
        lines.extend(
            wrap(&t, w)
                .into_iter()
                .map(|l| Line::styled(pad(&l, w), style)),
        );
    };
    let plain = ratatui::style::Style::default();
    text(
        format!(
            "mean(m) {} · p95(p) {} {unit}",
            sig_u(s.mean, s.u.mean),
            sig_u(s.p95, s.u.p95)
        ),
        plain,
        &mut lines,
    );
    text(
        format!(
            "std {} · 95% in [{}, {}] · n={}",
            sig_u(s.std, s.u.std),
            sig(s.ci95.0),
            sig(s.ci95.1),
            s.n
        ),
        plain,
        &mut lines,
    );
    let infeasible = if app.view.histogram.pooled {
        Some(res.digest.infeasible_total())
    } else {
        selected.and_then(|c| res.digest.infeasible.get(c).copied())
    };
    if let Some(i) = infeasible.filter(|i| i.infeasible > 0) {
        let style = if i.too_many() {
            theme.error()
        } else {
            theme.stale()
        };
        text(
            format!(
                "{} infeasible trials ({}) left out",
                i.infeasible,
                i.percent()
            ),
            style,
            &mut lines,
        );
    }
    if let Some((m, sm, _)) = &marked {
        let stat = app.session.statistic;
        let delta = selected.and_then(|c| app.config_delta(c));
        let d = delta.map_or(String::new(), |d| {
            format!(
                " · Δ {stat} {}{}{}",
                if d.delta.value > 0.0 { "+" } else { "" },
                sig_u(d.delta.value, d.delta.u),
                if d.significant() { " (beyond 2u)" } else { "" }
            )
        });
        text(
            format!(
                "x: marked {} p95 {} {unit}{d}",
                res.digest.label(*m),
                sig_u(sm.p95, sm.u.p95)
            ),
            theme.reference(),
            &mut lines,
        );
    }
    // The checks on this response, with the value of this configuration.
    let checks: Vec<(usize, &Check)> = res
        .snapshot
        .study
        .checks
        .iter()
        .enumerate()
        .filter(|(_, c)| c.response == response)
        .collect();
    for (i, check) in &checks {
        let mut t = format!(
            "check {}{} {} ≤ {} {unit}",
            i + 1,
            if limit_positions(check, magnitude).is_empty() {
                ""
            } else {
                " (L)"
            },
            check.statistic,
            sig(check.limit)
        );
        let mut style = plain;
        if !app.view.histogram.pooled {
            let v = s.get(check.statistic);
            let verdict = check.verdict(Some(v), s.u_of(check.statistic), Basis::Value);
            t.push_str(&match verdict {
                CheckVerdict::Pass => format!(": {} pass", sig(v)),
                CheckVerdict::Exceeds => format!(": {} FAIL", sig(v)),
                CheckVerdict::NoData => {
                    format!(": FAIL ({})", verdict.reason().unwrap_or("no data"))
                }
            });
            style = if verdict.passes() {
                theme.ok()
            } else {
                theme.error()
            };
        }
        text(t, style, &mut lines);
    }
    // the chart between the lines above and the two axis rows
    let chart_h = (inner.height as usize).saturating_sub(lines.len() + 2);
    if s.n == 0 || chart_h == 0 || !(h.min.is_finite() && h.max.is_finite()) {
        lines.truncate(inner.height as usize);
        frame.render_widget(Paragraph::new(lines), inner);
        return;
    }
    // The axis: the data's range (from 0 for a magnitude), widened to a
    // limit just beyond it.
    let mut lo = if magnitude { h.min.min(0.0) } else { h.min };
    let mut hi = h.max;
    if let Some((_, _, hm)) = marked.as_ref().filter(|(_, _, hm)| hm.min.is_finite()) {
        lo = lo.min(hm.min);
        hi = hi.max(hm.max);
    }
    let limits: Vec<f64> = checks
        .iter()
        .flat_map(|(_, c)| limit_positions(c, magnitude))
        .collect();
    let reach = LIMIT_REACH * (hi - lo);
    for &x in &limits {
        if x > hi && x <= hi + reach {
            hi = x;
        }
        if x < lo && x >= lo - reach {
            lo = x;
        }
    }
    if hi <= lo {
        // one value: a narrow range around it
        let d = if lo == 0.0 { 1e-9 } else { lo.abs() * 1e-6 };
        lo -= d;
        hi += d;
    }
    let cols = match res.digest.pooled_density.get(r) {
        Some(d) if app.view.histogram.pooled => d.rebin(lo, hi, w),
        _ => Density::of(&h, lo, hi, w),
    };
    match &marked {
        Some((_, _, hm)) => {
            let other = Density::of(hm, lo, hi, w).counts;
            lines.extend(overlay(&cols.counts, &other, chart_h, theme));
        }
        None => lines.extend(chart(&cols.counts, chart_h, theme)),
    }
    // The axis row: the end labels, then the marks over them.
    let mut marks: Vec<(f64, char)> = vec![(s.mean, 'm'), (s.p95, 'p')];
    if !magnitude {
        marks.push((-s.p95, 'p'));
    }
    marks.extend(limits.iter().map(|x| (*x, 'L')));
    lines.extend(axis_lines(lo, hi, unit, &marks, w, theme));
    frame.render_widget(Paragraph::new(lines), inner);
}

/// The column of `x` on an axis from `lo` to `hi` `w` columns wide, if on it.
fn column(x: f64, lo: f64, hi: f64, w: usize) -> Option<usize> {
    if !(x.is_finite() && x >= lo && x <= hi) || w == 0 {
        return None;
    }
    Some(
        (((x - lo) / (hi - lo)) * w as f64)
            .floor()
            .clamp(0.0, (w - 1) as f64) as usize,
    )
}

/// Two rows under the chart: `marks` (value, letter) at their columns (a
/// mark off the axis is an arrow at that end), then `lo unit … hi unit`.
fn axis_lines(
    lo: f64,
    hi: f64,
    unit: &str,
    marks: &[(f64, char)],
    w: usize,
    theme: &Theme,
) -> [Line<'static>; 2] {
    let mut row: Vec<char> = vec![' '; w];
    let (mut left_off, mut right_off) = (String::new(), String::new());
    for &(x, mark) in marks {
        match column(x, lo, hi, w) {
            Some(c) => row[c] = mark,
            None if x.is_finite() && x > hi => right_off.push_str(&format!(" {mark}→")),
            None if x.is_finite() => left_off.push_str(&format!("←{mark} ")),
            None => {}
        }
    }
    // off-axis marks at the ends of the row
    for (i, c) in left_off.chars().take(w).enumerate() {
        row[i] = c;
    }
    let n = right_off.chars().count().min(w);
    for (i, c) in right_off.chars().take(n).enumerate() {
        row[w - n + i] = c;
    }
    let left = format!("{} {unit}", sig(lo));
    let right = format!("{} {unit}", sig(hi));
    let labels = if left.chars().count() + right.chars().count() < w {
        format!("{left}{}", rpad(&right, w - left.chars().count()))
    } else {
        let (l, r) = (sig(lo), sig(hi));
        format!("{l}{}", rpad(&r, w.saturating_sub(l.chars().count())))
    };
    [
        Line::styled(row.into_iter().collect::<String>(), theme.reference()),
        Line::styled(labels, theme.dim()),
    ]
}

/// The columns drawn `height` lines tall with eighth blocks, scaled to the
/// tallest.
fn chart(cols: &[f64], height: usize, theme: &Theme) -> Vec<Line<'static>> {
    if cols.is_empty() {
        return Vec::new();
    }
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

/// The columns `cols` drawn as [`chart`] draws them, with `other` (the
/// marked configuration) as an `x` at the top of each of its columns;
/// both as fractions of their own trials, on one scale.
fn overlay(cols: &[f64], other: &[f64], height: usize, theme: &Theme) -> Vec<Line<'static>> {
    let share = |c: &[f64]| -> Vec<f64> {
        let total: f64 = c.iter().sum();
        c.iter()
            .map(|x| if total > 0.0 { x / total } else { 0.0 })
            .collect()
    };
    let (a, b) = (share(cols), share(other));
    let max = a
        .iter()
        .chain(&b)
        .copied()
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let level = |x: f64| ((x / max) * (height * 8) as f64).round() as usize;
    (0..height)
        .map(|row| {
            let base = (height - 1 - row) * 8;
            let mut spans: Vec<Span<'static>> = Vec::new();
            let mut run = String::new();
            let mut run_marked = false;
            for (i, x) in a.iter().enumerate() {
                let lb = b.get(i).map_or(0, |y| level(*y));
                // the row holding the top of the marked column
                let top = lb > base && lb <= base + 8;
                let glyph = if top {
                    "x"
                } else {
                    EIGHTHS[level(*x).saturating_sub(base).min(8)]
                };
                if top != run_marked && !run.is_empty() {
                    let style = if run_marked {
                        theme.reference()
                    } else {
                        theme.bar()
                    };
                    spans.push(Span::styled(std::mem::take(&mut run), style));
                }
                run_marked = top;
                run.push_str(glyph);
            }
            if !run.is_empty() {
                let style = if run_marked {
                    theme.reference()
                } else {
                    theme.bar()
                };
                spans.push(Span::styled(run, style));
            }
            Line::from(spans)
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

    fn flat(bins: usize, lo: f64, hi: f64) -> Histogram {
        Histogram {
            lo,
            hi,
            bins: vec![100; bins],
            under: 0,
            over: 0,
            min: lo,
            max: hi,
        }
    }

    #[test]
    fn a_flat_histogram_draws_flat_columns_at_any_width() {
        let theme = Theme { color: false };
        for (bins, width) in [
            (144, 43),
            (256, 70),
            (20, 43),
            (43, 43),
            (256, 250),
            (180, 233),
        ] {
            let h = flat(bins, 0.0, 1.0);
            let lines = chart(&Density::of(&h, 0.0, 1.0, width).counts, 4, &theme);
            for row in text(&lines) {
                assert_eq!(row.chars().count(), width);
                assert!(
                    row.chars().all(|c| c == '█'),
                    "{bins} bins on {width} columns: {row:?}"
                );
            }
        }
        // and a single peak stays a single peak
        let mut h = flat(100, 0.0, 1.0);
        h.bins = vec![0; 100];
        h.bins[50] = 10;
        let top = &text(&chart(&Density::of(&h, 0.0, 1.0, 25).counts, 2, &theme))[0];
        assert_eq!(top.chars().filter(|c| *c != ' ').count(), 1, "{top:?}");
    }

    #[test]
    fn the_marked_histogram_is_an_x_at_the_top_of_its_columns() {
        let theme = Theme { color: false };
        // the selected: all in column 0; the marked: half its trials in
        // column 1 and half in column 2 (shares on one scale)
        let lines = overlay(&[10.0, 0.0, 0.0], &[0.0, 5.0, 5.0], 4, &theme);
        let rows = text(&lines);
        assert_eq!(rows, ["█  ", "█  ", "█xx", "█  "], "{rows:?}");
        // shares, not counts: the marked column of all 8 trials is twice
        // as tall as the selected ones of half of theirs each
        let rows = text(&overlay(&[4.0, 4.0], &[0.0, 8.0], 2, &theme));
        assert_eq!(rows, [" x", "██"], "{rows:?}");
    }

    #[test]
    fn the_axis_rows_mark_and_label() {
        let theme = Theme { color: false };
        let [marks, labels] = axis_lines(
            0.0,
            100.0,
            "um",
            &[(50.0, 'm'), (80.0, 'p'), (300.0, 'L'), (-3.0, 'p')],
            40,
            &theme,
        );
        let t = |l: &Line| -> String { l.spans.iter().map(|s| s.content.as_ref()).collect() };
        let (marks, labels) = (t(&marks), t(&labels));
        assert_eq!(marks.chars().nth(20), Some('m'), "{marks:?}");
        assert_eq!(marks.chars().nth(32), Some('p'), "{marks:?}");
        assert!(
            marks.ends_with(" L→") && marks.starts_with("←p "),
            "{marks:?}"
        );
        assert_eq!(marks.chars().count(), 40);
        assert!(
            labels.starts_with("0 um") && labels.ends_with("100.0 um"),
            "{labels:?}"
        );
        assert_eq!(labels.chars().count(), 40);
    }
}
