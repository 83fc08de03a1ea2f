//! The figures of one response's factorial analysis: the Pareto chart of
//! the (standardized) effects with its reference line, the half-normal
//! probability plot of the effects with the significant ones labelled, the
//! main-effect plots with their u, and the interaction plots of the
//! significant two-factor interactions.
//!
//! Every mark carries its numbers in `data-` attributes (full precision,
//! as the JSON holds them) and a `<title>` tooltip.

use statrs::distribution::{ContinuousCDF, Normal};

use super::axis::{self, Scale, Ticks};
use super::colour::{LINES, NOT_SIGNIFICANT, REFERENCE, SIGNIFICANT};
use super::model::{AnalysisJson, Nan, RunJson};
use super::svg::{self, Anchor, Svg, fit, text_width};
use super::{Figure, unit_label};
use crate::report::map::short;
use crate::report::number::sig;

/// Width of every figure, px.
pub const WIDTH: f64 = 680.0;
/// Bars shown in a Pareto chart; the rest are counted in its caption.
pub const PARETO_BARS: usize = 30;
/// Effects labelled in a half-normal plot, at most.
pub const LABELLED: usize = 20;
/// Above this many effects the unlabelled points are one path.
const POINTS_AS_MARKS: usize = 400;
/// Interaction plots drawn, at most (the largest |t| or |effect| first).
pub const INTERACTIONS: usize = 12;
/// Widest term label, px.
const LABEL_PX: f64 = 170.0;

/// What the Pareto chart's bars are, in words.
fn bar_meaning(a: &AnalysisJson, unit: &str) -> (String, String) {
    if a.pareto.kind == "standardized" {
        (
            "|t| = |effect| / se".into(),
            format!(
                "t(1 − α/2, {} df) = {}",
                a.error_df,
                sig(a.pareto.reference.nan())
            ),
        )
    } else {
        (
            format!("|effect| ({unit})"),
            format!("Lenth's ME = {} {unit}", sig(a.pareto.reference.nan())),
        )
    }
}

/// The Pareto chart of `response`'s effects.
pub fn pareto(run: &RunJson, response: &str, a: &AnalysisJson) -> Figure {
    let unit = unit_label(run.unit(response));
    let bars = &a.pareto.bars;
    let shown = &bars[..bars.len().min(PARETO_BARS)];
    let (axis_label, reference_label) = bar_meaning(a, unit);
    let label_w = shown
        .iter()
        .map(|b| text_width(&b.term, 11.0))
        .fold(30.0, f64::max)
        .min(LABEL_PX);
    let row = 16.0;
    let top = 36.0;
    let left = 12.0 + label_w + 8.0;
    let right = WIDTH - 56.0;
    let height = top + row * shown.len().max(1) as f64 + 48.0;
    let reference = a.pareto.reference.filter(|r| r.is_finite());
    let max = shown
        .iter()
        .filter_map(|b| b.value)
        .chain(reference)
        .fold(0.0, f64::max);
    let ticks = axis::fitting_ticks(0.0, max, right - left, axis::TICK_SIZE);
    let x = Scale::new((0.0, ticks.hi), (left, right));
    let title = format!("Pareto chart of the effects on {response} {}", a.statistic);
    let mut s = Svg::new(WIDTH, height, &title);
    legend_significant(&mut s, left, 14.0);
    let bottom = top + row * shown.len().max(1) as f64;
    axis::x_axis(&mut s, &x, &ticks, bottom + 4.0, top - 6.0, &axis_label);
    for (i, b) in shown.iter().enumerate() {
        let y = top + row * i as f64;
        let v = b.value.nan();
        let w = if v.is_finite() { x.at(v) - left } else { 0.0 };
        let fill = if b.significant {
            SIGNIFICANT
        } else {
            NOT_SIGNIFICANT
        };
        s.tag("rect")
            .num("x", left)
            .num("y", y + 2.0)
            .num("width", w.max(0.0))
            .num("height", row - 4.0)
            .attr("fill", fill)
            .data_str("term", &b.term)
            .data("value", v)
            .attr(
                "data-significant",
                if b.significant { "true" } else { "false" },
            )
            .title(
                "rect",
                &format!(
                    "{}: {} = {}{}",
                    b.term,
                    if a.pareto.kind == "standardized" {
                        "|t|"
                    } else {
                        "|effect|"
                    },
                    sig(v),
                    if b.significant { ", significant" } else { "" }
                ),
            );
        s.text(
            (left - 6.0, y + row - 4.5),
            Anchor::End,
            11.0,
            &fit(&b.term, 11.0, label_w),
        );
        s.text(
            (left + w.max(0.0) + 4.0, y + row - 4.5),
            Anchor::Start,
            axis::TICK_SIZE,
            &sig(v),
        );
    }
    if let Some(r) = reference {
        let rx = x.at(r);
        s.tag("line")
            .num("x1", rx)
            .num("y1", top - 4.0)
            .num("x2", rx)
            .num("y2", bottom + 4.0)
            .attr("stroke", REFERENCE)
            .num("stroke-width", 1.5)
            .attr("stroke-dasharray", "5 3")
            .data("reference", r)
            .title("line", &reference_label);
        // centred on the line, but kept inside the figure
        let w = text_width(&reference_label, axis::TICK_SIZE);
        let lx = (rx - w / 2.0).clamp(4.0, (WIDTH - 4.0 - w).max(4.0));
        s.text(
            (lx, top - 8.0),
            Anchor::Start,
            axis::TICK_SIZE,
            &reference_label,
        );
    }
    let significant = bars.iter().filter(|b| b.significant).count();
    let rest = bars.len() - shown.len();
    let hidden_sig = bars[shown.len()..].iter().filter(|b| b.significant).count();
    let mut caption = format!(
        "Pareto chart of the effects on {response} {stat}: bars {axis_label} of the model's \
         terms, largest first; the dashed line is the reference, {reference_label}. \
         {significant} of {} terms significant (dark bars).",
        bars.len(),
        stat = a.statistic
    );
    if rest > 0 {
        caption.push_str(&format!(
            " The {} largest are shown; {rest} smaller ones are not ({hidden_sig} of them significant).",
            shown.len()
        ));
    }
    Figure::new(format!("{response}-pareto"), s.finish(), caption)
}

/// The key of dark (significant) and light bars or points at (x, y).
fn legend_significant(s: &mut Svg, x: f64, y: f64) {
    s.tag("rect")
        .num("x", x)
        .num("y", y - 8.0)
        .num("width", 10.0)
        .num("height", 10.0)
        .attr("fill", SIGNIFICANT)
        .close();
    s.text((x + 14.0, y), Anchor::Start, axis::TICK_SIZE, "significant");
    let x2 = x + 14.0 + text_width("significant", axis::TICK_SIZE) + 14.0;
    s.tag("rect")
        .num("x", x2)
        .num("y", y - 8.0)
        .num("width", 10.0)
        .num("height", 10.0)
        .attr("fill", NOT_SIGNIFICANT)
        .close();
    s.text(
        (x2 + 14.0, y),
        Anchor::Start,
        axis::TICK_SIZE,
        "not significant",
    );
}

/// Half-normal scores Φ⁻¹(0.5 + 0.5·(i − 0.5)/m), i = 1..=m.
pub fn half_normal_scores(m: usize) -> Vec<f64> {
    let Ok(normal) = Normal::new(0.0, 1.0) else {
        return vec![0.0; m];
    };
    (1..=m)
        .map(|i| normal.inverse_cdf(0.5 + 0.5 * (i as f64 - 0.5) / m as f64))
        .collect()
}

/// A label's box, to keep labels apart.
#[derive(Clone, Copy)]
struct Boxed {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Boxed {
    fn overlaps(&self, o: &Boxed) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
}

/// The half-normal probability plot of `response`'s effects.
pub fn half_normal(run: &RunJson, response: &str, a: &AnalysisJson) -> Figure {
    let unit = unit_label(run.unit(response));
    let significant: std::collections::BTreeSet<&str> = a
        .pareto
        .bars
        .iter()
        .filter(|b| b.significant)
        .map(|b| b.term.as_str())
        .collect();
    let mut points: Vec<(f64, &str)> = a
        .effects
        .iter()
        .filter_map(|e| e.effect.map(|v| (v.abs(), e.term.as_str())))
        .filter(|(v, _)| v.is_finite() && *v > 0.0)
        .collect();
    let zeros = a.effects.len() - points.len();
    // ascending |effect|; equal ones in the analysis' order
    points.sort_by(|p, q| p.0.total_cmp(&q.0));
    let scores = half_normal_scores(points.len());
    let (left, right, top) = (56.0, WIDTH - 16.0, 16.0);
    let height = 340.0;
    let bottom = height - 46.0;
    let max = points.last().map_or(1.0, |p| p.0);
    let xt = axis::fitting_ticks(0.0, max, right - left, axis::TICK_SIZE);
    let yt = Ticks::new(0.0, scores.last().copied().unwrap_or(1.0), 6);
    let x = Scale::new((0.0, xt.hi), (left, right));
    let y = Scale::new((0.0, yt.hi), (bottom, top));
    let title = format!(
        "Half-normal plot of the effects on {response} {}",
        a.statistic
    );
    let mut s = Svg::new(WIDTH, height, &title);
    axis::x_axis(&mut s, &x, &xt, bottom, top, &format!("|effect| ({unit})"));
    axis::y_axis(&mut s, &y, &yt, left, right, (16.0, "half-normal score"));
    if let Some(pse) = a.lenth_pse.filter(|p| p.is_finite() && *p > 0.0) {
        // |effect| ≈ PSE · score for effects that are noise
        let q_end = (xt.hi / pse).min(yt.hi);
        s.tag("line")
            .num("x1", x.at(0.0))
            .num("y1", y.at(0.0))
            .num("x2", x.at(pse * q_end))
            .num("y2", y.at(q_end))
            .attr("stroke", REFERENCE)
            .num("stroke-width", 1.2)
            .attr("stroke-dasharray", "5 3")
            .data("pse", pse)
            .title(
                "line",
                &format!("|effect| = Lenth's PSE × score, PSE = {} {unit}", sig(pse)),
            );
    }
    let many = points.len() > POINTS_AS_MARKS;
    let mut path = String::new();
    for (&(v, term), &q) in points.iter().zip(&scores) {
        let sig_term = significant.contains(term);
        let (px, py) = (x.at(v), y.at(q));
        if many && !sig_term {
            path.push_str(&format!("M{} {}h0", svg::coord(px), svg::coord(py)));
            continue;
        }
        s.tag("circle")
            .num("cx", px)
            .num("cy", py)
            .num("r", 3.0)
            .attr("fill", if sig_term { SIGNIFICANT } else { "#fff" })
            .attr("stroke", if sig_term { SIGNIFICANT } else { "#777" })
            .data_str("term", term)
            .data("effect", v)
            .data("score", q)
            .title(
                "circle",
                &format!(
                    "{term}: |effect| = {} {unit}{}",
                    sig(v),
                    if sig_term { ", significant" } else { "" }
                ),
            );
    }
    if !path.is_empty() {
        s.tag("path")
            .attr("d", &path)
            .attr("stroke", "#777")
            .num("stroke-width", 4.0)
            .attr("stroke-linecap", "round")
            .close();
    }
    // labels: the significant effects, largest first, where they touch
    // neither another label nor a point
    let mut placed: Vec<Boxed> = points
        .iter()
        .zip(&scores)
        .map(|(&(v, _), &q)| Boxed {
            x0: x.at(v) - 3.5,
            x1: x.at(v) + 3.5,
            y0: y.at(q) - 3.5,
            y1: y.at(q) + 3.5,
        })
        .collect();
    let mut labelled = 0;
    let candidates: Vec<(f64, f64, &str)> = points
        .iter()
        .zip(&scores)
        .rev()
        .filter(|((_, t), _)| significant.contains(t))
        .map(|(&(v, t), &q)| (x.at(v), y.at(q), t))
        .collect();
    for &(px, py, term) in candidates.iter().take(LABELLED) {
        let text = fit(term, axis::TICK_SIZE, LABEL_PX);
        let w = text_width(&text, axis::TICK_SIZE);
        let spots = [
            (px - 6.0 - w, py + 3.5),
            (px + 6.0, py + 3.5),
            (px - 6.0 - w, py - 6.0),
            (px + 6.0, py - 6.0),
            (px - 6.0 - w, py + 13.0),
            (px + 6.0, py + 13.0),
            (px - w / 2.0, py - 7.0),
            (px - w / 2.0, py + 15.0),
        ];
        let spot = spots.iter().find(|(lx, ly)| {
            let b = Boxed {
                x0: *lx - 1.0,
                x1: lx + w + 1.0,
                y0: ly - 9.0,
                y1: ly + 2.0,
            };
            b.x0 >= left && b.x1 <= right && b.y0 >= 0.0 && !placed.iter().any(|p| p.overlaps(&b))
        });
        if let Some(&(lx, ly)) = spot {
            placed.push(Boxed {
                x0: lx - 1.0,
                x1: lx + w + 1.0,
                y0: ly - 9.0,
                y1: ly + 2.0,
            });
            s.text((lx, ly), Anchor::Start, axis::TICK_SIZE, &text);
            labelled += 1;
        }
    }
    let mut caption = format!(
        "Half-normal probability plot of the {} non-zero effects on {response} {}: \
         |effect| against its half-normal score; effects that are noise lie along the dashed \
         line |effect| = Lenth's PSE × score, real ones to its right. Significant effects \
         are filled; {labelled} of the {} significant are labelled{}.",
        points.len(),
        a.statistic,
        candidates.len(),
        if candidates.len() > labelled {
            " (the largest that fit without overlapping; every point has its name as a tooltip)"
        } else {
            ""
        }
    );
    if zeros > 0 {
        caption.push_str(&format!(
            " {zeros} effects are exactly zero (structural: no source they name moves this \
             response) and are left out."
        ));
    }
    Figure::new(format!("{response}-half-normal"), s.finish(), caption)
}

/// Panels laid out in rows: (columns, panel width).
fn grid(count: usize, left: f64, min_width: f64) -> (usize, f64) {
    let usable = WIDTH - left - 8.0;
    let per_row = ((usable / min_width).floor() as usize).clamp(1, count.max(1));
    // a few panels keep their width rather than stretch across the figure
    (per_row, (usable / per_row as f64).min(2.0 * min_width))
}

/// The main-effect plots of `response`: the statistic's mean at each
/// factor's low and high level, the error bars ±u(effect)/2 (the
/// uncertainty of the line's rise), the grand mean dashed.
pub fn main_effects(run: &RunJson, response: &str, a: &AnalysisJson) -> Figure {
    let unit = unit_label(run.unit(response));
    let u_of = |factor: &str| {
        a.effects
            .iter()
            .find(|e| e.term == factor)
            .map_or(f64::NAN, |e| e.u.nan())
    };
    let significant = |term: &str| {
        a.pareto
            .bars
            .iter()
            .any(|b| b.significant && b.term == term)
    };
    let mains = &a.main_effects;
    let left = 58.0;
    let (cols, pw) = grid(mains.len(), left, 96.0);
    let rows = mains.len().div_ceil(cols).max(1);
    let ph = 150.0;
    let plot_top = 22.0;
    let plot_h = 92.0;
    let height = rows as f64 * ph + 12.0;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for m in mains {
        let hu = u_of(&m.factor) / 2.0;
        let hu = if hu.is_finite() { hu } else { 0.0 };
        for v in [m.low_mean.nan(), m.high_mean.nan()] {
            if v.is_finite() {
                lo = lo.min(v - hu);
                hi = hi.max(v + hu);
            }
        }
    }
    let yt = Ticks::new(lo, hi, 5);
    let title = format!("Main effects on {response} {}", a.statistic);
    let mut s = Svg::new(WIDTH, height, &title);
    let y_label = &format!("{} ({unit})", a.statistic);
    let factors: Vec<(&str, &str, f64, f64)> = run
        .factors
        .iter()
        .map(|f| (f.name.as_str(), f.unit.as_str(), f.low, f.high))
        .collect();
    for (i, m) in mains.iter().enumerate() {
        let (x0, y0, y) = panel(
            &mut s,
            (left, cols, pw),
            (ph, plot_top, plot_h),
            i,
            &yt,
            y_label,
        );
        if let Some(g) = a.grand_mean.filter(|g| g.is_finite()) {
            s.dashed((x0 + 2.0, y.at(g)), (x0 + pw - 2.0, y.at(g)), "#999", "3 3");
        }
        let xs = [x0 + pw * 0.28, x0 + pw * 0.72];
        let vals = [m.low_mean.nan(), m.high_mean.nan()];
        let u = u_of(&m.factor);
        let colour = if significant(&m.factor) {
            SIGNIFICANT
        } else {
            "#888"
        };
        if vals.iter().all(|v| v.is_finite()) {
            s.line((xs[0], y.at(vals[0])), (xs[1], y.at(vals[1])), colour, 1.8);
        }
        let unit_f = factors
            .iter()
            .find(|f| f.0 == m.factor)
            .map_or(("", 0.0, 0.0), |f| (f.1, f.2, f.3));
        for (level, (&px, &v)) in xs.iter().zip(&vals).enumerate() {
            if !v.is_finite() {
                continue;
            }
            if u.is_finite() {
                let (a_, b_) = (y.at(v - u / 2.0), y.at(v + u / 2.0));
                s.line((px, a_), (px, b_), "#333", 1.0);
                s.line((px - 3.0, a_), (px + 3.0, a_), "#333", 1.0);
                s.line((px - 3.0, b_), (px + 3.0, b_), "#333", 1.0);
            }
            s.tag("circle")
                .num("cx", px)
                .num("cy", y.at(v))
                .num("r", 3.2)
                .attr("fill", colour)
                .data_str("factor", &m.factor)
                .data("level", if level == 0 { -1.0 } else { 1.0 })
                .data("value", v)
                .data("u", u / 2.0)
                .title(
                    "circle",
                    &format!(
                        "{} at its {} level (±{}): {} {unit}, error bar ±u(effect)/2 = ±{}",
                        m.factor,
                        if level == 0 { "low" } else { "high" },
                        sig(if level == 0 { unit_f.1 } else { unit_f.2 }),
                        sig(v),
                        sig(u / 2.0)
                    ),
                );
            // the levels' half-widths; the high one a line lower when the
            // two would touch
            let labels = [short(unit_f.1), short(unit_f.2)];
            let both = labels.iter().map(|l| text_width(l, 9.0)).sum::<f64>() / 2.0 + 6.0;
            let stagger = if level == 1 && both > xs[1] - xs[0] {
                10.0
            } else {
                0.0
            };
            s.text(
                (px, y0 + plot_h + 13.0 + stagger),
                Anchor::Middle,
                9.0,
                &fit(&labels[level], 9.0, pw * 0.5),
            );
        }
        let name = format!("{} ({})", m.factor, unit_f.0);
        s.text(
            (x0 + pw / 2.0, y0 + plot_h + 36.0),
            Anchor::Middle,
            11.0,
            &fit(&name, 11.0, pw - 6.0),
        );
    }
    let caption = format!(
        "Main effects on {response} {stat}: the mean of the statistic over the configurations \
         at each factor's low and high half-width (labelled under each point), on one scale; \
         the dashed line is the grand mean. Error bars are ±u(effect)/2, the Monte Carlo \
         uncertainty of the line's rise (the grand mean's own uncertainty moves every line \
         together and is left out). Blue lines: significant main effects.",
        stat = a.statistic
    );
    Figure::new(format!("{response}-main-effects"), s.finish(), caption)
}

/// The significant two-factor interactions of `a`, largest first, as the
/// Pareto chart orders them, with their tables.
fn significant_pairs(a: &AnalysisJson) -> Vec<(&str, &super::model::InteractionJson)> {
    a.pareto
        .bars
        .iter()
        .filter(|b| b.significant && b.term.matches('*').count() == 1)
        .filter_map(|b| {
            let (p, q) = b.term.split_once('*')?;
            a.interactions
                .iter()
                .find(|i| i.a == p && i.b == q)
                .map(|i| (b.term.as_str(), i))
        })
        .collect()
}

/// Panel `i` of a grid of small multiples `cols` wide, each `pw` wide and
/// `ph` tall from `left`, its plot `plot_h` tall from `plot_top`: its frame,
/// and the y axis (`y_label`, on `yt`) left of the first column. Returns the
/// panel's left and plot top (px) and its y scale.
fn panel(
    s: &mut Svg,
    (left, cols, pw): (f64, usize, f64),
    (ph, plot_top, plot_h): (f64, f64, f64),
    i: usize,
    yt: &Ticks,
    y_label: &str,
) -> (f64, f64, Scale) {
    let (r, c) = (i / cols, i % cols);
    let x0 = left + c as f64 * pw;
    let y0 = r as f64 * ph + plot_top;
    let y = Scale::new((yt.lo, yt.hi), (y0 + plot_h, y0));
    if c == 0 {
        axis::y_axis(s, &y, yt, left, left, (14.0, y_label));
    }
    s.tag("rect")
        .num("x", x0 + 2.0)
        .num("y", y0)
        .num("width", pw - 4.0)
        .num("height", plot_h)
        .attr("fill", "none")
        .attr("stroke", axis::GRID)
        .close();
    (x0, y0, y)
}

/// The interaction plots of `response`'s significant two-factor
/// interactions (`None` when there are none).
pub fn interactions(run: &RunJson, response: &str, a: &AnalysisJson) -> Option<Figure> {
    let pairs = significant_pairs(a);
    if pairs.is_empty() {
        return None;
    }
    let unit = unit_label(run.unit(response));
    let shown = &pairs[..pairs.len().min(INTERACTIONS)];
    let left = 58.0;
    let (cols, pw) = grid(shown.len(), left, 150.0);
    let rows = shown.len().div_ceil(cols);
    let (ph, plot_top, plot_h) = (168.0, 34.0, 96.0);
    let height = rows as f64 * ph + 10.0;
    let values = shown
        .iter()
        .flat_map(|(_, i)| i.means.iter().flatten().map(|v| v.nan()))
        .filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    let yt = Ticks::new(lo, hi, 5);
    let title = format!(
        "Interaction plots of the significant two-factor interactions on {response} {}",
        a.statistic
    );
    let mut s = Svg::new(WIDTH, height, &title);
    let y_label = &format!("{} ({unit})", a.statistic);
    for (k, (term, inter)) in shown.iter().enumerate() {
        let (x0, y0, y) = panel(
            &mut s,
            (left, cols, pw),
            (ph, plot_top, plot_h),
            k,
            &yt,
            y_label,
        );
        let xs = [x0 + pw * 0.25, x0 + pw * 0.75];
        for (j, &style) in LINES.iter().take(2).enumerate() {
            let pts: Vec<(f64, f64)> = (0..2)
                .map(|i| (xs[i], y.at(inter.means[i][j].nan())))
                .collect();
            let path = svg::polyline(&pts);
            s.tag("path")
                .attr("d", &path)
                .attr("fill", "none")
                .attr("stroke", style.colour)
                .num("stroke-width", 1.8)
                .attr("stroke-dasharray", style.dash)
                .close();
            for (i, &(px, py)) in pts.iter().enumerate() {
                let v = inter.means[i][j].nan();
                s.tag("circle")
                    .num("cx", px)
                    .num("cy", py)
                    .num("r", 3.0)
                    .attr("fill", style.colour)
                    .data_str("a", &inter.a)
                    .data_str("b", &inter.b)
                    .data("a-level", if i == 0 { -1.0 } else { 1.0 })
                    .data("b-level", if j == 0 { -1.0 } else { 1.0 })
                    .data("value", v)
                    .title(
                        "circle",
                        &format!(
                            "{} {}, {} {}: {} {unit}",
                            inter.a,
                            if i == 0 { "low" } else { "high" },
                            inter.b,
                            if j == 0 { "low" } else { "high" },
                            sig(v)
                        ),
                    );
            }
        }
        s.bold(
            (x0 + pw / 2.0, y0 - 22.0),
            Anchor::Middle,
            11.0,
            &fit(term, 11.0 * 1.1, pw - 6.0),
        );
        // key: the second factor's levels
        let key_y = y0 - 8.0;
        for (j, &style) in LINES.iter().take(2).enumerate() {
            let kx = x0 + 8.0 + j as f64 * (pw - 8.0) / 2.0;
            s.tag("line")
                .num("x1", kx)
                .num("y1", key_y - 3.0)
                .num("x2", kx + 16.0)
                .num("y2", key_y - 3.0)
                .attr("stroke", style.colour)
                .num("stroke-width", 1.8)
                .attr("stroke-dasharray", style.dash)
                .close();
            let key = format!("{} {}", inter.b, if j == 0 { "low" } else { "high" });
            s.text(
                (kx + 19.0, key_y),
                Anchor::Start,
                9.0,
                &fit(&key, 9.0, (pw - 8.0) / 2.0 - 24.0),
            );
        }
        for (i, &px) in xs.iter().enumerate() {
            s.text(
                (px, y0 + plot_h + 13.0),
                Anchor::Middle,
                9.0,
                if i == 0 { "low" } else { "high" },
            );
        }
        s.text(
            (x0 + pw / 2.0, y0 + plot_h + 28.0),
            Anchor::Middle,
            11.0,
            &fit(&inter.a, 11.0, pw - 6.0),
        );
    }
    let mut caption = format!(
        "Interaction plots of the significant two-factor interactions on {response} {stat}, \
         largest first: the mean of the statistic at the four level pairs, the first factor \
         along the axis, one line per level of the second (solid: low, dashed: high). \
         Lines that are not parallel are the interaction.",
        stat = a.statistic
    );
    if pairs.len() > shown.len() {
        caption.push_str(&format!(
            " The {} largest of {} are drawn.",
            shown.len(),
            pairs.len()
        ));
    }
    if run.design.is_some() {
        caption.push_str(
            " In a fraction each two-factor interaction is aliased with others (see the \
             design's aliases); the plot shows the sum.",
        );
    }
    Some(Figure::new(
        format!("{response}-interactions"),
        s.finish(),
        caption,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_normal_scores_are_the_textbook_ones() {
        let q = half_normal_scores(15);
        // Montgomery: the largest of 15 at Φ⁻¹(0.5 + 0.5·14.5/15) ≈ 2.128
        assert!((q[14] - 2.128).abs() < 1e-3, "{}", q[14]);
        assert!((q[0] - 0.0418).abs() < 1e-3, "{}", q[0]);
        assert!(q.windows(2).all(|w| w[0] < w[1]));
    }
}
