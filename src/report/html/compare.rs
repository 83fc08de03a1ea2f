//! The page of `deltatol compare A B --html F`: the two sides and their
//! pairing, a bar chart of B − A per response with 2u whiskers, the two
//! error histograms overlaid, and with `--map` the difference per cell of
//! the working volume.

use std::f64::consts::PI;
use std::fmt::Write as _;

use super::axis::{self, Scale};
use super::colour::{NOT_SIGNIFICANT, REFERENCE, SIGNIFICANT};
use super::distributions::{self, Series};
use super::effects::WIDTH;
use super::svg::{Anchor, Svg, escape, fit};
use super::workspace::{colour_bar, sector_path};
use super::{Doc, Figure, Rendered, unit_label};
use crate::mc::map::Grid;
use crate::report::compare::{CompareReport, DeltaReport, MapDeltaReport, verdict_line};
use crate::report::number::{sig, sig_u};

/// What the comparison's page is drawn from.
pub struct ComparePage<'a> {
    pub report: &'a CompareReport,
    /// Per response: its name, its unit (as the JSON names it) and the
    /// two sides' histograms, A's then B's.
    pub histograms: Vec<(String, String, [Series; 2])>,
    /// With `--map`: the cells' geometry.
    pub grid: Option<Grid>,
}

/// Writes the page.
pub fn render(page: &ComparePage) -> Rendered {
    let r = page.report;
    let mut doc = Doc::new();
    sides_section(r, &mut doc);
    for view in &r.views {
        let id = format!("delta-{}", view.robots.replace(' ', "-"));
        doc.section(&id, &format!("B − A, {} robots", view.robots));
        let mut responses: Vec<&str> = Vec::new();
        for d in &view.deltas {
            if !responses.contains(&d.response) {
                responses.push(d.response);
            }
        }
        for response in responses {
            let rows: Vec<&DeltaReport> = view
                .deltas
                .iter()
                .filter(|d| d.response == response)
                .collect();
            doc.figure(delta_bars(&id, view.robots, response, &rows));
        }
        delta_table(&view.deltas, &mut doc.body);
    }
    if !page.histograms.is_empty() {
        doc.section("histograms", "Error histograms");
        for (response, unit, series) in &page.histograms {
            let [a, b] = series;
            let caption = format!(
                "The error {response} of A ({}) and of B ({}) on one axis, in {}; dashed \
                 verticals mark each side's 95th percentile{}.",
                a.name,
                b.name,
                unit_label(unit),
                if distributions::is_magnitude(response) {
                    ""
                } else {
                    " (at ±p95)"
                }
            );
            doc.figure(distributions::histograms(
                unit,
                response,
                series,
                format!("{response}-histograms"),
                "A and B",
                caption,
            ));
        }
    }
    if let (Some(map), Some(grid)) = (&r.map, &page.grid) {
        doc.section("map", "B − A per cell of the working volume");
        doc.p(&format!(
            "{} of {} cells differ by more than 2u; {} cells hold too few positions for a u.",
            map.beyond_2u,
            map.cells.len(),
            map.thin
        ));
        doc.figure(delta_map(map, grid));
    }
    let heading = format!("Comparison: {} against {}", label(&r.b), label(&r.a));
    doc.page(
        env!("CARGO_PKG_VERSION"),
        &heading,
        &verdict_line(r).replace(" um", " µm"),
        "deltatol compare",
    )
}

fn label(s: &crate::report::compare::SideReport) -> String {
    format!("{} {}", s.preset, s.config)
}

/// The sides, their checks and how they are paired.
fn sides_section(r: &CompareReport, doc: &mut Doc) {
    doc.section("sides", "The two sides");
    let b = &mut doc.body;
    b.push_str("<table class=\"kv\"><thead><tr><th></th><th>A</th><th>B</th></tr></thead><tbody>");
    let mut row = |k: &str, a: String, bb: String| {
        let _ = write!(
            b,
            "<tr><th>{}</th><td>{}</td><td>{}</td></tr>",
            escape(k),
            escape(&a),
            escape(&bb)
        );
    };
    row("preset", r.a.preset.clone(), r.b.preset.clone());
    row("source", r.a.source.clone(), r.b.source.clone());
    row("configuration", r.a.config.clone(), r.b.config.clone());
    let cost = |c: Option<f64>| c.map_or("—".to_string(), sig);
    row("cost", cost(r.a.cost), cost(r.b.cost));
    row("run", r.a.state.to_string(), r.b.state.to_string());
    row(
        "trials (infeasible)",
        format!("{} ({})", r.a.samples, r.a.infeasible),
        format!("{} ({})", r.b.samples, r.b.infeasible),
    );
    for (ca, cb) in r.a.checks.iter().zip(&r.b.checks) {
        let unit = unit_label(ca.unit);
        let side = |c: &crate::report::compare::SideCheck| {
            format!(
                "{} {unit}: {}",
                sig_u(c.value, c.u),
                if c.pass { "pass" } else { "FAIL" }
            )
        };
        row(
            &format!(
                "check {} {} ≤ {} {unit}",
                ca.response,
                ca.statistic,
                sig(ca.limit)
            ),
            side(ca),
            side(cb),
        );
    }
    b.push_str("</tbody></table>");
    let p = &r.pairing;
    let pairing = if p.paired {
        format!(
            "Paired: both sides drew the same targets, unit draws and robots (seed {}, {} \
             positions × {} samples); {:.0} % of the drawn parameters are shared{}.",
            r.seed,
            r.positions,
            r.samples,
            100.0 * p.shared_fraction,
            if p.only_a.is_empty() && p.only_b.is_empty() {
                String::new()
            } else {
                format!(
                    " (only A: {}; only B: {}: these are independent)",
                    none_or(&p.only_a),
                    none_or(&p.only_b)
                )
            }
        )
    } else {
        format!(
            "Not paired ({}): the sides are compared as independent runs.",
            p.reason.as_deref().unwrap_or("")
        )
    };
    doc.p(&pairing);
}

fn none_or(list: &[String]) -> String {
    if list.is_empty() {
        "none".into()
    } else {
        list.join(", ")
    }
}

/// The differences as a table.
fn delta_table(rows: &[DeltaReport], b: &mut String) {
    b.push_str(
        "<table class=\"num\"><thead><tr><th>response</th><th>statistic</th><th>A</th>\
         <th>B</th><th>B − A</th><th>%</th><th>u independent / u paired</th><th>beyond 2u</th>\
         </tr></thead><tbody>",
    );
    for d in rows {
        let unit = unit_label(d.unit);
        let _ = write!(
            b,
            "<tr><td>{}</td><td>{}</td><td>{} {unit}</td><td>{} {unit}</td><td>{} {unit}</td>\
             <td>{}</td><td>{}</td><td>{}</td></tr>",
            d.response,
            d.statistic,
            sig_u(d.a, d.u_a),
            sig_u(d.b, d.u_b),
            sig_u(d.delta, d.u_delta),
            if d.delta_percent.is_finite() {
                format!("{:+.1}", d.delta_percent)
            } else {
                "—".into()
            },
            if d.variance_reduction.is_finite() {
                format!("{:.1}×", d.variance_reduction)
            } else {
                "—".into()
            },
            if d.significant { "yes" } else { "no" }
        );
    }
    b.push_str("</tbody></table>");
}

/// B − A of one response, one bar per statistic, with whiskers at ±2u.
fn delta_bars(view_id: &str, robots: &str, response: &str, rows: &[&DeltaReport]) -> Figure {
    let unit = unit_label(rows.first().map_or("um", |d| d.unit));
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for d in rows {
        let w = if d.u_delta.is_finite() {
            2.0 * d.u_delta
        } else {
            0.0
        };
        if d.delta.is_finite() {
            lo = lo.min(d.delta - w);
            hi = hi.max(d.delta + w);
        }
    }
    if lo == hi {
        (lo, hi) = (-1.0, 1.0);
    }
    let (left, right, top, row_h) = (70.0, WIDTH - 150.0, 24.0, 26.0);
    let bottom = top + row_h * rows.len() as f64 + 8.0;
    let height = bottom + 44.0;
    let ticks = axis::fitting_ticks(lo, hi, right - left, axis::TICK_SIZE);
    let x = Scale::new((ticks.lo, ticks.hi), (left, right));
    let mut s = Svg::new(
        WIDTH,
        height,
        &format!("B − A of {response}, {robots} robots"),
    );
    s.bold(
        (left, 14.0),
        Anchor::Start,
        11.0,
        &format!("{response}: B − A, whiskers at ±2u"),
    );
    axis::x_axis(&mut s, &x, &ticks, bottom, top, &format!("B − A ({unit})"));
    for (i, d) in rows.iter().enumerate() {
        let yc = top + row_h * (i as f64 + 0.5);
        s.text((left - 8.0, yc + 4.0), Anchor::End, 11.0, d.statistic);
        if !d.delta.is_finite() {
            s.text((x.at(0.0) + 4.0, yc + 4.0), Anchor::Start, 10.0, "no data");
            continue;
        }
        let (x0, x1) = (x.at(0.0f64.min(d.delta)), x.at(0.0f64.max(d.delta)));
        s.tag("rect")
            .num("x", x0)
            .num("y", yc - 7.0)
            .num("width", (x1 - x0).max(0.5))
            .num("height", 14.0)
            .attr(
                "fill",
                if d.significant {
                    SIGNIFICANT
                } else {
                    NOT_SIGNIFICANT
                },
            )
            .data_str("statistic", d.statistic)
            .data("delta", d.delta)
            .data("u", d.u_delta)
            .title(
                "rect",
                &format!(
                    "{response} {}: A {} {unit}, B {} {unit}, B − A {} {unit}{}",
                    d.statistic,
                    sig_u(d.a, d.u_a),
                    sig_u(d.b, d.u_b),
                    sig_u(d.delta, d.u_delta),
                    if d.significant {
                        ", beyond 2u"
                    } else {
                        ", within 2u"
                    }
                ),
            );
        if d.u_delta.is_finite() && d.u_delta > 0.0 {
            let (w0, w1) = (
                x.clamped(d.delta - 2.0 * d.u_delta),
                x.clamped(d.delta + 2.0 * d.u_delta),
            );
            s.line((w0, yc), (w1, yc), "#000", 1.2);
            s.line((w0, yc - 5.0), (w0, yc + 5.0), "#000", 1.2);
            s.line((w1, yc - 5.0), (w1, yc + 5.0), "#000", 1.2);
        }
        let text = format!(
            "{} {unit}{}",
            sig_u(d.delta, d.u_delta),
            if d.significant { " *" } else { "" }
        );
        s.text(
            (right + 8.0, yc + 4.0),
            Anchor::Start,
            10.0,
            &fit(&text, 10.0, WIDTH - right - 12.0),
        );
    }
    s.line((x.at(0.0), top), (x.at(0.0), bottom), REFERENCE, 1.2);
    let caption = format!(
        "B − A of {response} for each statistic ({robots} robots), in {unit}. The whiskers \
         span ±2u(Δ), from the paired batches when paired; a dark bar (and *) is beyond 2u."
    );
    Figure::new(format!("{view_id}-{response}"), s.finish(), caption)
}

/// A diverging colour for `t` in −1..=1: blue below 0, white at 0,
/// vermilion above (Okabe–Ito ends; the sign is also written in the
/// cells beyond 2u, so it reads in greyscale).
fn diverging(t: f64) -> String {
    let t = if t.is_finite() {
        t.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let end: [f64; 3] = if t < 0.0 {
        [0.0, 114.0, 178.0]
    } else {
        [213.0, 94.0, 0.0]
    };
    let a = t.abs();
    let mix = |k: usize| (255.0 + (end[k] - 255.0) * a).round() as u8;
    format!("#{:02x}{:02x}{:02x}", mix(0), mix(1), mix(2))
}

/// B − A per cell: one top view per layer, on a diverging scale
/// symmetric about 0; cells beyond 2u carry the sign and a black edge.
fn delta_map(map: &MapDeltaReport, grid: &Grid) -> Figure {
    let unit = unit_label(map.unit);
    let scale_max = map
        .cells
        .iter()
        .filter(|c| c.positions > 0 && c.delta.is_finite())
        .map(|c| c.delta.abs())
        .fold(0.0f64, f64::max);
    // a scale symmetric about 0, to whole ticks
    let ticks = axis::fitting_ticks(
        -scale_max.max(f64::MIN_POSITIVE),
        scale_max.max(f64::MIN_POSITIVE),
        WIDTH - 160.0,
        axis::TICK_SIZE,
    );
    let m = ticks.hi.max(-ticks.lo);
    let per_row = map.layers.clamp(1, 4) as usize;
    let side = (WIDTH - 20.0) / per_row as f64;
    let rows = (map.layers as usize).div_ceil(per_row);
    let height = 20.0 + rows as f64 * (side + 18.0) + 60.0;
    let mut s = Svg::new(
        WIDTH,
        height,
        &format!("B − A of {} {} per cell", map.response, map.statistic),
    );
    let scale = (side / 2.0 - 10.0) / grid.radius_mm;
    for layer in 0..map.layers {
        let (row, col) = (layer as usize / per_row, layer as usize % per_row);
        let c = (
            10.0 + side * (col as f64 + 0.5),
            20.0 + row as f64 * (side + 18.0) + 14.0 + side / 2.0,
        );
        let (z0, z1) = grid.layer_mm(layer);
        s.bold(
            (c.0, c.1 - side / 2.0 - 2.0),
            Anchor::Middle,
            10.0,
            &format!("z {}–{} mm", sig(z0), sig(z1)),
        );
        for cell in map.cells.iter().filter(|c| c.layer == layer) {
            let (r0, r1) = grid.ring_mm(cell.ring);
            let (t0, t1) = grid.sector_deg(cell.sector);
            let fill = if cell.positions == 0 || !cell.delta.is_finite() {
                "#ffffff".to_string()
            } else {
                diverging(cell.delta / m)
            };
            let d = sector_path(c, scale, (r0, r1), (t0, t1));
            s.tag("path")
                .attr("d", &d)
                .attr("fill", &fill)
                .attr("stroke", if cell.significant { "#000" } else { "#bbb" })
                .num("stroke-width", if cell.significant { 1.6 } else { 0.5 })
                .data("ring", f64::from(cell.ring))
                .data("sector", f64::from(cell.sector))
                .data("layer", f64::from(cell.layer))
                .data("delta", cell.delta)
                .data("u", cell.u_delta)
                .data("n", cell.positions as f64)
                .title(
                    "path",
                    &format!(
                        "ring {}, sector {}, layer {}: A {} {unit}, B {} {unit}, B − A {} \
                         {unit}, {} positions",
                        cell.ring + 1,
                        cell.sector + 1,
                        cell.layer + 1,
                        sig_u(cell.a, cell.u_a),
                        sig_u(cell.b, cell.u_b),
                        sig_u(cell.delta, cell.u_delta),
                        cell.positions
                    ),
                );
            if cell.significant {
                let (rm, tm) = ((r0 + r1) / 2.0, (t0 + t1) / 2.0 * PI / 180.0);
                let at = (
                    c.0 + scale * rm * tm.cos(),
                    c.1 - scale * rm * tm.sin() + 4.0,
                );
                s.bold(
                    at,
                    Anchor::Middle,
                    11.0,
                    if cell.delta > 0.0 { "+" } else { "−" },
                );
            }
        }
    }
    // the legend: −max … 0 … +max
    colour_bar(
        &mut s,
        (80.0, WIDTH - 80.0),
        height - 48.0,
        &ticks,
        &format!(
            "B − A of {} {} ({unit}); white: no position",
            map.response, map.statistic
        ),
        |t| diverging(2.0 * t - 1.0),
    );
    let caption = format!(
        "B − A of {} {} in each cell of the working volume (rings of equal area, sectors \
         counter-clockwise from +x), one top view per layer. Blue: B is lower; vermilion: B is \
         higher. Cells beyond 2u(Δ) have a black edge and their sign written in.",
        map.response, map.statistic
    );
    Figure::new("delta-map".into(), s.finish(), caption)
}
