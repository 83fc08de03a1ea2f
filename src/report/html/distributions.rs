//! Distributions: overlaid error histograms of a few configurations (the
//! worst, the best and those asked for; or one configuration calibrated
//! and uncalibrated), each with its 95th percentile marked, and a
//! calibrated study's per-configuration scatter of calibrated against
//! uncalibrated, and the fit's fitted − true ranges.

use super::axis::{self, Scale, Ticks};
use super::colour::{LINES, REFERENCE, Style};
use super::effects::WIDTH;
use super::model::{Nan, RunJson};
use super::svg::{self, Anchor, Svg, fit, text_width};
use super::{Figure, unit_label};
use crate::mc::Histogram;
use crate::report::number::{sig, sig_u};

/// At most this many bins are drawn per histogram (adjacent bins are
/// merged, by powers of two, until each holds enough trials to read).
const DRAWN_BINS: usize = 64;
/// Trials per drawn bin, on average over the data's span, at least.
const PER_BIN: f64 = 20.0;

/// A histogram's drawn bins, `(x_lo, x_hi, density)`.
type Bins = Vec<(f64, f64, f64)>;

/// One histogram drawn.
pub struct Series {
    /// The legend's text (`worst abcde`).
    pub name: String,
    /// The configuration's label, for the data attributes.
    pub config: String,
    pub histogram: Histogram,
    /// The 95th percentile of |x| and its u, as the report holds them.
    pub p95: f64,
    pub p95_u: f64,
}

/// Whether a response is a magnitude (never negative).
pub fn is_magnitude(response: &str) -> bool {
    matches!(response, "et" | "shift" | "ed")
}

/// The densities of `h` (per unit of x), merged `merge` bins at a time,
/// over the bins that hold data: `(x_lo, x_hi, density)`.
fn densities(h: &Histogram, merge: usize) -> Bins {
    let n = h.total() as f64;
    let w = h.bin_width();
    if n == 0.0 || !(w > 0.0 && w.is_finite()) {
        return Vec::new();
    }
    let first = h.bins.iter().position(|&c| c > 0).unwrap_or(0);
    let last = h.bins.iter().rposition(|&c| c > 0).unwrap_or(0);
    let first = first - first % merge;
    let mut out = Vec::new();
    let mut i = first;
    while i <= last {
        let j = (i + merge).min(h.bins.len());
        let c: u64 = h.bins[i..j].iter().sum();
        let (x0, x1) = (h.lo + i as f64 * w, h.lo + j as f64 * w);
        out.push((x0, x1, c as f64 / (n * (x1 - x0))));
        i = j;
    }
    out
}

/// How many bins to merge for `h`: a power of two that leaves at most
/// [`DRAWN_BINS`] over its data and about [`PER_BIN`] trials per bin.
fn merge_of(h: &Histogram) -> usize {
    let first = h.bins.iter().position(|&c| c > 0).unwrap_or(0);
    let last = h.bins.iter().rposition(|&c| c > 0).unwrap_or(0);
    let span = (last - first + 1) as f64;
    let n = h.total().max(1) as f64;
    let mut merge = 1usize;
    while merge < h.bins.len()
        && (span / merge as f64 > DRAWN_BINS as f64 || n / (span / merge as f64) < PER_BIN)
    {
        merge *= 2;
    }
    merge
}

/// Overlaid histograms of `series` of `response` (in `unit`, as the JSON
/// names it: `um`, `arcsec`), each with its p95 (±p95 for a signed
/// response). `what` names the figure in its title.
pub fn histograms(
    unit: &str,
    response: &str,
    series: &[Series],
    id: String,
    what: &str,
    caption: String,
) -> Figure {
    let unit = unit_label(unit);
    let magnitude = is_magnitude(response);
    // a magnitude's first bin may start below 0 (the pilot's range): the
    // axis starts at 0, and so does the bin
    let floor = if magnitude { 0.0 } else { f64::NEG_INFINITY };
    let drawn: Vec<(Bins, Style)> = series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let d = densities(&s.histogram, merge_of(&s.histogram))
                .into_iter()
                .filter(|&(_, x1, _)| x1 > floor)
                .map(|(x0, x1, v)| (x0.max(floor), x1, v))
                .collect();
            (d, LINES[i % LINES.len()])
        })
        .collect();
    let (mut lo, mut hi, mut top_d) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for (d, _) in &drawn {
        for &(x0, x1, v) in d {
            lo = lo.min(x0);
            hi = hi.max(x1);
            top_d = top_d.max(v);
        }
    }
    for s in series {
        if s.p95.is_finite() {
            hi = hi.max(s.p95);
            if !magnitude {
                lo = lo.min(-s.p95);
            }
        }
    }
    if magnitude {
        lo = lo.min(0.0);
    }
    let legend_h = 16.0 * series.len() as f64 + 6.0;
    let (left, right, top) = (64.0, WIDTH - 16.0, 14.0 + legend_h);
    let height = top + 200.0 + 46.0;
    let bottom = height - 46.0;
    let xt = axis::fitting_ticks(lo, hi, right - left, axis::TICK_SIZE);
    let yt = Ticks::new(0.0, top_d * 1.08, 5);
    let x = Scale::new((xt.lo, xt.hi), (left, right));
    let y = Scale::new((0.0, yt.hi), (bottom, top));
    let mut s = Svg::new(WIDTH, height, &format!("{what}: {response}"));
    axis::x_axis(
        &mut s,
        &x,
        &xt,
        bottom,
        top,
        &format!("{response} ({unit})"),
    );
    axis::y_axis(
        &mut s,
        &y,
        &yt,
        left,
        right,
        (16.0, &format!("density (1/{unit})")),
    );
    for (k, ((d, style), se)) in drawn.iter().zip(series).enumerate() {
        let mut pts = Vec::with_capacity(2 * d.len() + 2);
        if let Some(&(x0, _, _)) = d.first() {
            pts.push((x.at(x0), y.at(0.0)));
        }
        for &(x0, x1, v) in d {
            pts.push((x.at(x0), y.at(v)));
            pts.push((x.at(x1), y.at(v)));
        }
        if let Some(&(_, x1, _)) = d.last() {
            pts.push((x.at(x1), y.at(0.0)));
        }
        s.tag("path")
            .attr("d", &svg::polyline(&pts))
            .attr("fill", if k == 0 { style.colour } else { "none" })
            .attr("fill-opacity", if k == 0 { "0.12" } else { "1" })
            .attr("stroke", style.colour)
            .num("stroke-width", 1.6)
            .attr("stroke-dasharray", style.dash)
            .data_str("config", &se.config)
            .data("n", se.histogram.total() as f64)
            .data("p95", se.p95)
            .title(
                "path",
                &format!(
                    "{}: {} trials, p95 = {} {unit}",
                    se.name,
                    se.histogram.total(),
                    sig_u(se.p95, se.p95_u)
                ),
            );
        if se.p95.is_finite() {
            let marks: &[f64] = if magnitude { &[1.0] } else { &[-1.0, 1.0] };
            for &sign in marks {
                let px = x.at(sign * se.p95);
                s.tag("line")
                    .num("x1", px)
                    .num("y1", top)
                    .num("x2", px)
                    .num("y2", bottom)
                    .attr("stroke", style.colour)
                    .num("stroke-width", 1.2)
                    .attr("stroke-dasharray", "4 2")
                    .data_str("config", &se.config)
                    .data("p95-mark", sign * se.p95)
                    .title(
                        "line",
                        &format!("{}: p95 at {} {unit}", se.name, sig(se.p95)),
                    );
            }
        }
        // the legend, one line per series
        let ly = 14.0 + 16.0 * k as f64 + 8.0;
        s.tag("line")
            .num("x1", left)
            .num("y1", ly - 4.0)
            .num("x2", left + 26.0)
            .num("y2", ly - 4.0)
            .attr("stroke", style.colour)
            .num("stroke-width", 2.0)
            .attr("stroke-dasharray", style.dash)
            .close();
        let text = format!(
            "{}: p95 {} {unit}{}",
            se.name,
            sig_u(se.p95, se.p95_u),
            if magnitude { "" } else { " (of |x|)" }
        );
        s.text(
            (left + 32.0, ly),
            Anchor::Start,
            11.0,
            &fit(&text, 11.0, right - left - 32.0),
        );
    }
    Figure::new(id, s.finish(), caption)
}

/// A calibrated study: each configuration's statistic calibrated against
/// uncalibrated, with the line of equality.
pub fn calibrated_scatter(run: &RunJson, response: &str, statistic: &str) -> Option<Figure> {
    let unit = unit_label(run.unit(response));
    let points: Vec<(f64, f64, &str)> = run
        .configs
        .iter()
        .filter_map(|c| {
            let cal = c.stats.get(response)?.get(statistic).0;
            let unc = c.uncalibrated.as_ref()?.get(response)?.get(statistic).0;
            (cal.is_finite() && unc.is_finite()).then_some((unc, cal, c.label.as_str()))
        })
        .collect();
    if points.is_empty() {
        return None;
    }
    let hi = points.iter().map(|p| p.0.max(p.1)).fold(0.0, f64::max);
    let lo = points.iter().map(|p| p.0.min(p.1)).fold(0.0, f64::min);
    let (left, top, side) = (64.0, 16.0, 300.0);
    let width = WIDTH;
    let height = top + side + 46.0;
    let t = axis::fitting_ticks(lo, hi, side, axis::TICK_SIZE);
    let x = Scale::new((t.lo, t.hi), (left, left + side));
    let y = Scale::new((t.lo, t.hi), (top + side, top));
    let mut s = Svg::new(
        width,
        height,
        &format!("{response} {statistic}: calibrated against uncalibrated"),
    );
    axis::x_axis(
        &mut s,
        &x,
        &t,
        top + side,
        top,
        &format!("uncalibrated {statistic} ({unit})"),
    );
    axis::y_axis(
        &mut s,
        &y,
        &t,
        left,
        left + side,
        (16.0, &format!("calibrated {statistic} ({unit})")),
    );
    s.dashed(
        (x.at(t.lo), y.at(t.lo)),
        (x.at(t.hi), y.at(t.hi)),
        REFERENCE,
        "5 3",
    );
    for &(u, c, label) in &points {
        s.tag("circle")
            .num("cx", x.at(u))
            .num("cy", y.at(c))
            .num("r", 3.0)
            .attr("fill", LINES[1].colour)
            .attr("fill-opacity", "0.7")
            .data_str("config", label)
            .data("uncalibrated", u)
            .data("calibrated", c)
            .title(
                "circle",
                &format!(
                    "{label}: uncalibrated {} {unit}, calibrated {} {unit}",
                    sig(u),
                    sig(c)
                ),
            );
    }
    let below = points.iter().filter(|p| p.1 < p.0).count();
    let kx = left + side + 24.0;
    let key = [
        format!("{} configurations", points.len()),
        format!("{below} improved by calibration"),
        "(below the dashed line y = x)".to_string(),
    ];
    for (i, line) in key.iter().enumerate() {
        s.text(
            (kx, top + 20.0 + 16.0 * i as f64),
            Anchor::Start,
            11.0,
            &fit(line, 11.0, width - kx - 8.0),
        );
    }
    Some(Figure::new(
        format!("{response}-calibrated-scatter"),
        s.finish(),
        format!(
            "Each configuration's {response} {statistic} with the robots calibrated (up) against \
             the same robots uncalibrated (across); below the dashed line of equality, \
             calibration helps."
        ),
    ))
}

/// A calibrated study: the fit's fitted − true per parameter in the given
/// configurations: min–max (thin), mean ± std (thick), the mean (dot).
pub fn fit_scatter(run: &RunJson, configs: &[(usize, &str)]) -> Option<Figure> {
    let cal = run.calibration.as_ref()?;
    let mut units: Vec<&str> = Vec::new();
    for u in &cal.units {
        if !units.contains(&u.as_str()) {
            units.push(u);
        }
    }
    let rows_per_param = configs.len();
    let row = 14.0;
    let label_w = cal
        .parameters
        .iter()
        .map(|p| text_width(p, 11.0))
        .fold(0.0, f64::max)
        + configs
            .iter()
            .map(|(_, role)| text_width(role, 9.0))
            .fold(0.0, f64::max)
        + 16.0;
    let left = 12.0 + label_w;
    let right = WIDTH - 16.0;
    let mut panels = Vec::new();
    let mut height = 10.0;
    for unit in &units {
        let params: Vec<usize> = (0..cal.parameters.len())
            .filter(|&k| cal.units.get(k).map(String::as_str) == Some(unit))
            .collect();
        let h = params.len() as f64 * (rows_per_param as f64 * row + 8.0);
        panels.push((*unit, params, height, h));
        height += h + 46.0;
    }
    let mut s = Svg::new(WIDTH, height, "Calibration: fitted − true per parameter");
    for (unit, params, y0, h) in &panels {
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for &k in params {
            for &(c, _) in configs {
                if let Some(p) = param(run, c, k) {
                    lo = lo.min(p.min.nan());
                    hi = hi.max(p.max.nan());
                }
            }
        }
        let t = axis::fitting_ticks(lo, hi, right - left, axis::TICK_SIZE);
        let x = Scale::new((t.lo, t.hi), (left, right));
        let label = format!("fitted − true ({})", unit_label(unit));
        axis::x_axis(&mut s, &x, &t, y0 + h + 2.0, *y0, &label);
        s.line((x.at(0.0), *y0), (x.at(0.0), y0 + h), "#999", 1.0);
        for (i, &k) in params.iter().enumerate() {
            let py = y0 + i as f64 * (rows_per_param as f64 * row + 8.0) + 4.0;
            s.text(
                (12.0, py + row - 3.0),
                Anchor::Start,
                11.0,
                &cal.parameters[k],
            );
            for (j, &(c, role)) in configs.iter().enumerate() {
                let Some(p) = param(run, c, k) else { continue };
                let ry = py + j as f64 * row + row / 2.0;
                let style = LINES[j % LINES.len()];
                s.text((left - 6.0, ry + 3.0), Anchor::End, 9.0, role);
                let (mean, std) = (p.mean.nan(), p.std.nan());
                s.line(
                    (x.at(p.min.nan()), ry),
                    (x.at(p.max.nan()), ry),
                    style.colour,
                    1.0,
                );
                s.tag("rect")
                    .num("x", x.at(mean - std))
                    .num("y", ry - 3.5)
                    .num("width", (x.at(mean + std) - x.at(mean - std)).max(0.5))
                    .num("height", 7.0)
                    .attr("fill", style.colour)
                    .attr("fill-opacity", "0.45")
                    .data_str("parameter", &p.parameter)
                    .data_str("config", &run.configs[c].label)
                    .data("mean", mean)
                    .data("std", std)
                    .data("min", p.min.nan())
                    .data("max", p.max.nan())
                    .title(
                        "rect",
                        &format!(
                            "{} in {} ({role}): mean {}, std {}, range {} … {} {}",
                            p.parameter,
                            run.configs[c].label,
                            sig(mean),
                            sig(std),
                            sig(p.min.nan()),
                            sig(p.max.nan()),
                            unit_label(unit)
                        ),
                    );
                s.tag("circle")
                    .num("cx", x.at(mean))
                    .num("cy", ry)
                    .num("r", 2.5)
                    .attr("fill", style.colour)
                    .close();
            }
        }
    }
    Some(Figure::new(
        "calibration-fit".into(),
        s.finish(),
        format!(
            "What the fit ({} on {}) found against the truth, per fitted parameter, over the \
             robots of each configuration shown: the thin line is the range of fitted − true, \
             the bar mean ± one standard deviation, the dot the mean.",
            cal.method, cal.pattern
        ),
    ))
}

fn param(run: &RunJson, config: usize, k: usize) -> Option<&super::model::ParameterJson> {
    run.configs
        .get(config)?
        .calibration
        .as_ref()?
        .parameters
        .get(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn histogram(bins: Vec<u64>) -> Histogram {
        Histogram {
            lo: 0.0,
            hi: bins.len() as f64,
            bins,
            under: 0,
            over: 0,
            min: 0.0,
            max: 1.0,
        }
    }

    #[test]
    fn densities_integrate_to_the_counted_share() {
        let mut bins = vec![0u64; 256];
        for (i, b) in bins.iter_mut().enumerate().skip(10).take(100) {
            *b = (i as u64 % 7) * 100 + 50;
        }
        let h = histogram(bins);
        let merge = merge_of(&h);
        assert!(merge.is_power_of_two() && 100 / merge <= DRAWN_BINS);
        let area: f64 = densities(&h, merge)
            .iter()
            .map(|(a, b, d)| (b - a) * d)
            .sum();
        assert!((area - 1.0).abs() < 1e-12, "{area}");
    }

    #[test]
    fn few_trials_are_merged_into_fewer_bins() {
        let mut bins = vec![0u64; 256];
        bins.iter_mut().take(200).for_each(|b| *b = 1);
        let merge = merge_of(&histogram(bins));
        assert!(200.0 / merge as f64 * PER_BIN <= 200.0, "{merge}");
    }
}
