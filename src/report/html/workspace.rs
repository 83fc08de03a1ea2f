//! The workspace map of one configuration as heat maps: the top view (x
//! right, y up; every height together, one value per ring and sector, the
//! towers in their directions) and the side view (r right, z up; every
//! angle together, one value per ring and layer), on viridis with a legend
//! in the response's unit. A cell without a position is white.

use std::f64::consts::PI;

use super::axis::{self, Scale, Ticks};
use super::colour::viridis;
use super::effects::WIDTH;
use super::svg::{self, Anchor, Svg};
use super::{Figure, unit_label};
use crate::mc::Summary;
use crate::mc::map::{MIN_BATCHES, MapSummaries, WorkspaceMap};
use crate::report::map::{describe_cell, shaded};
use crate::report::number::{sig, sig_u};
use crate::study::{Response, Statistic};

/// What the map figure draws.
pub struct MapFigure {
    pub map: WorkspaceMap,
    pub sums: MapSummaries,
    /// The configuration's label, and why it was chosen (`the worst for et p95`).
    pub label: String,
    pub chosen: String,
    pub response: Response,
    pub statistic: Statistic,
    /// The towers: angle (deg) and rail radius (mm; drawn just outside
    /// the cylinder, in their directions).
    pub towers: Vec<(f64, f64)>,
}

/// A point of the top view at radius `r` and angle `theta_deg`.
fn polar(cx: f64, cy: f64, scale: f64, r: f64, theta_deg: f64) -> (f64, f64) {
    let t = theta_deg * PI / 180.0;
    (cx + scale * r * t.cos(), cy - scale * r * t.sin())
}

/// The path of an annular sector (r0..r1, t0..t1 degrees).
pub(super) fn sector_path(c: (f64, f64), scale: f64, r: (f64, f64), t: (f64, f64)) -> String {
    let (cx, cy) = c;
    let p = |rr: f64, tt: f64| polar(cx, cy, scale, rr, tt);
    let large = if t.1 - t.0 > 180.0 { 1 } else { 0 };
    let (a, b) = (p(r.1, t.0), p(r.1, t.1));
    let (c_, d) = (p(r.0, t.1), p(r.0, t.0));
    let (ro, ri) = (svg::coord(scale * r.1), svg::coord(scale * r.0));
    let pt = |q: (f64, f64)| format!("{} {}", svg::coord(q.0), svg::coord(q.1));
    if t.1 - t.0 >= 360.0 {
        // a whole ring: two half arcs each way
        let (m, n) = (p(r.1, 180.0), p(r.0, 180.0));
        let mut d_ = format!(
            "M{} A{ro} {ro} 0 1 0 {} A{ro} {ro} 0 1 0 {}Z",
            pt(a),
            pt(m),
            pt(a)
        );
        if r.0 > 0.0 {
            d_.push_str(&format!(
                " M{} A{ri} {ri} 0 1 1 {} A{ri} {ri} 0 1 1 {}Z",
                pt(d),
                pt(n),
                pt(d)
            ));
        }
        return d_;
    }
    if r.0 <= 0.0 {
        return format!(
            "M{} L{} A{ro} {ro} 0 {large} 0 {}Z",
            pt((cx, cy)),
            pt(a),
            pt(b)
        );
    }
    format!(
        "M{} A{ro} {ro} 0 {large} 0 {} L{} A{ri} {ri} 0 {large} 1 {}Z",
        pt(a),
        pt(b),
        pt(c_),
        pt(d)
    )
}

/// The colour of value `v` on `ticks`' range (white without data).
fn fill(v: Option<f64>, t: &Ticks) -> String {
    match v {
        Some(v) if t.hi > t.lo => viridis((v - t.lo) / (t.hi - t.lo)),
        Some(_) => viridis(0.5),
        None => "#ffffff".into(),
    }
}

/// A cell's tooltip.
fn tip(what: &str, s: &Summary, statistic: Statistic, unit: &str) -> String {
    if s.n == 0 {
        return format!("{what}: no position");
    }
    format!(
        "{what}: {statistic} {} {unit}, n = {}",
        sig_u(s.get(statistic), s.u_of(statistic)),
        s.n
    )
}

/// The heat maps of `m`.
pub fn map_figure(m: &MapFigure) -> Option<Figure> {
    let ri = m.map.response_index(m.response)?;
    let grid = &m.map.grid;
    let spec = grid.spec;
    let unit = unit_label(m.response.unit());
    let stat = m.statistic;
    let mut values = Vec::new();
    for ring in 0..spec.rings {
        for sector in 0..spec.sectors {
            values.extend(shaded(m.sums.column(ring, sector, ri), stat));
        }
        for layer in 0..spec.layers {
            values.extend(shaded(m.sums.side(ring, layer, ri), stat));
        }
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let ticks = Ticks::new(lo, hi, 6);
    let side = 280.0;
    let height = 30.0 + side + 76.0;
    let title = format!(
        "Workspace map of {}: {} {}",
        m.label,
        m.response,
        stat.name()
    );
    let mut s = Svg::new(WIDTH, height, &title);
    // the top view
    // the towers just outside the cylinder, in their directions
    let reach = grid.radius_mm * 1.18;
    let scale = (side / 2.0 - 12.0) / reach;
    let c = (20.0 + side / 2.0, 30.0 + side / 2.0);
    s.bold((c.0, 16.0), Anchor::Middle, 11.0, "top view (all heights)");
    let worst = m.sums.worst(ri, stat).map(|(cell, _)| grid.cell(cell));
    for ring in 0..spec.rings {
        for sector in 0..spec.sectors {
            let sum = m.sums.column(ring, sector, ri);
            let v = shaded(sum, stat);
            let (r0, r1) = grid.ring_mm(ring);
            let (t0, t1) = grid.sector_deg(sector);
            let what = format!(
                "ring {} (r {}–{} mm), sector {} (θ {}–{}°)",
                ring + 1,
                sig(r0),
                sig(r1),
                sector + 1,
                sig(t0),
                sig(t1)
            );
            s.tag("path")
                .attr("d", &sector_path(c, scale, (r0, r1), (t0, t1)))
                .attr("fill", &fill(v, &ticks))
                .attr("stroke", "#fff")
                .num("stroke-width", 0.6)
                .attr("data-view", "top")
                .data("ring", f64::from(ring))
                .data("sector", f64::from(sector))
                .data("value", v.unwrap_or(f64::NAN))
                .data("u", sum.u_of(stat))
                .data("n", sum.n as f64)
                .title("path", &tip(&what, sum, stat, unit));
        }
    }
    s.tag("circle")
        .num("cx", c.0)
        .num("cy", c.1)
        .num("r", scale * grid.radius_mm)
        .attr("fill", "none")
        .attr("stroke", "#333")
        .close();
    for (i, &(angle, _)) in m.towers.iter().enumerate() {
        let at = polar(c.0, c.1, scale, reach, angle);
        s.tag("circle")
            .num("cx", at.0)
            .num("cy", at.1)
            .num("r", 8.0)
            .attr("fill", "#fff")
            .attr("stroke", "#333")
            .close();
        s.bold(
            (at.0, at.1 + 4.0),
            Anchor::Middle,
            11.0,
            &(i + 1).to_string(),
        );
    }
    if let Some(w) = worst {
        let (r0, r1) = grid.ring_mm(w.ring);
        let (t0, t1) = grid.sector_deg(w.sector);
        outline(&mut s, &sector_path(c, scale, (r0, r1), (t0, t1)));
    }
    // the side view
    let (sx0, sx1) = (20.0 + side + 70.0, WIDTH - 20.0);
    let (sy0, sy1) = (30.0, 30.0 + side - 30.0);
    s.bold(
        ((sx0 + sx1) / 2.0, 16.0),
        Anchor::Middle,
        11.0,
        "side view (all angles)",
    );
    let xr = Scale::new((0.0, grid.radius_mm), (sx0, sx1));
    let yz = Scale::new((grid.z_min_mm, grid.z_max_mm), (sy1, sy0));
    for ring in 0..spec.rings {
        for layer in 0..spec.layers {
            let sum = m.sums.side(ring, layer, ri);
            let v = shaded(sum, stat);
            let (r0, r1) = grid.ring_mm(ring);
            let (z0, z1) = grid.layer_mm(layer);
            let what = format!(
                "ring {} (r {}–{} mm), layer {} (z {}–{} mm)",
                ring + 1,
                sig(r0),
                sig(r1),
                layer + 1,
                sig(z0),
                sig(z1)
            );
            s.tag("rect")
                .num("x", xr.at(r0))
                .num("y", yz.at(z1))
                .num("width", xr.at(r1) - xr.at(r0))
                .num("height", yz.at(z0) - yz.at(z1))
                .attr("fill", &fill(v, &ticks))
                .attr("stroke", "#fff")
                .num("stroke-width", 0.6)
                .attr("data-view", "side")
                .data("ring", f64::from(ring))
                .data("layer", f64::from(layer))
                .data("value", v.unwrap_or(f64::NAN))
                .data("u", sum.u_of(stat))
                .data("n", sum.n as f64)
                .title("rect", &tip(&what, sum, stat, unit));
        }
    }
    if let Some(w) = worst {
        let (r0, r1) = grid.ring_mm(w.ring);
        let (z0, z1) = grid.layer_mm(w.layer);
        let d = svg::polyline(&[
            (xr.at(r0), yz.at(z0)),
            (xr.at(r1), yz.at(z0)),
            (xr.at(r1), yz.at(z1)),
            (xr.at(r0), yz.at(z1)),
        ]) + "Z";
        outline(&mut s, &d);
    }
    let rt = axis::fitting_ticks(0.0, grid.radius_mm, sx1 - sx0, axis::TICK_SIZE);
    let rt = Ticks {
        hi: rt.hi.min(grid.radius_mm),
        ..rt
    };
    axis::x_axis(&mut s, &xr, &rt, sy1, sy1, "r (mm)");
    let zt = Ticks::new(grid.z_min_mm, grid.z_max_mm, 5);
    let zt = Ticks {
        lo: zt.lo.max(grid.z_min_mm),
        hi: zt.hi.min(grid.z_max_mm),
        ..zt
    };
    axis::y_axis(&mut s, &yz, &zt, sx0, sx0, (sx0 - 44.0, "z (mm)"));
    legend(
        &mut s,
        &ticks,
        30.0 + side + 14.0,
        &format!("{} ({unit})", stat.name()),
    );
    let mut caption = format!(
        "Where in the working cylinder the error is, for configuration {} ({}): |{stat}| of \
         {} per cell, on the viridis scale of the legend (dark: small, light: large; it reads \
         in greyscale too). Top view: {} rings of equal area × {} sectors, every height \
         together, towers 1–3 in their directions; side view: the rings × {} layers, every \
         angle together. White: no position fell there. Outlined: the worst cell.",
        m.label,
        m.chosen,
        m.response,
        spec.rings,
        spec.sectors,
        spec.layers,
        stat = stat.name()
    );
    if let Some((cell, value)) = m.sums.worst(ri, stat) {
        let w = grid.cell(cell);
        caption.push_str(&format!(
            " The worst cell: {}, {stat} {} {unit}.",
            describe_cell(grid, w),
            sig_u(value, m.sums.cell(cell, ri).u_of(stat)),
            stat = stat.name()
        ));
    }
    if let Some(c) = m.sums.coverage(ri).describe() {
        caption.push_str(&format!(
            " Cells: {c}; a thin cell (trials in fewer than {MIN_BATCHES} batches, no u) is \
             noise and is not ranked."
        ));
    }
    Some(Figure::new("workspace-map".into(), s.finish(), caption))
}

/// The worst cell's outline: black over white, visible on any colour.
fn outline(s: &mut Svg, d: &str) {
    s.tag("path")
        .attr("d", d)
        .attr("fill", "none")
        .attr("stroke", "#fff")
        .num("stroke-width", 4.0)
        .close();
    s.tag("path")
        .attr("d", d)
        .attr("fill", "none")
        .attr("stroke", "#000")
        .num("stroke-width", 2.0)
        .attr("data-worst", "true")
        .close();
}

/// A colour bar from `x0` to `x1` at row `y`: `colour` of 0..1 along it,
/// labelled with `ticks` (`ticks.lo` at `x0`, `ticks.hi` at `x1`) and `label`.
pub(super) fn colour_bar(
    s: &mut Svg,
    (x0, x1): (f64, f64),
    y: f64,
    ticks: &Ticks,
    label: &str,
    colour: impl Fn(f64) -> String,
) {
    let steps = 64;
    let w = (x1 - x0) / f64::from(steps);
    for i in 0..steps {
        let t = (f64::from(i) + 0.5) / f64::from(steps);
        s.tag("rect")
            .num("x", x0 + w * f64::from(i))
            .num("y", y)
            .num("width", w + 0.3)
            .num("height", 14.0)
            .attr("fill", &colour(t))
            .close();
    }
    s.tag("rect")
        .num("x", x0)
        .num("y", y)
        .num("width", x1 - x0)
        .num("height", 14.0)
        .attr("fill", "none")
        .attr("stroke", "#333")
        .close();
    let scale = Scale::new((ticks.lo, ticks.hi), (x0, x1));
    axis::x_axis(s, &scale, ticks, y + 14.0, y + 14.0, label);
}

/// The colour legend: a viridis bar from `ticks.lo` to `ticks.hi` with its
/// ticks, and the white of a cell without data.
fn legend(s: &mut Svg, ticks: &Ticks, y: f64, label: &str) {
    let (x0, x1) = (80.0, WIDTH - 180.0);
    colour_bar(s, (x0, x1), y, ticks, label, viridis);
    let wx = x1 + 30.0;
    s.tag("rect")
        .num("x", wx)
        .num("y", y)
        .num("width", 14.0)
        .num("height", 14.0)
        .attr("fill", "#fff")
        .attr("stroke", "#333")
        .close();
    s.text((wx + 20.0, y + 11.0), Anchor::Start, 10.0, "no position");
}
