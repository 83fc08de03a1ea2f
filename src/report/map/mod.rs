//! The workspace error map as text (a top view and a side view drawn in
//! characters, a legend, the towers, the worst cell), JSON and CSV.
//!
//! The views are rasters shared with the explorer: [`top_view`] puts every
//! character of an area into a (ring, sector) column of the cylinder, a
//! tower or nothing; [`side_view`] puts it into a (ring, layer). A shade is
//! the |statistic| of the cells under the character on a five-step ramp
//! between the smallest and largest value drawn ([`Scale`]); a cell where
//! no target position fell is blank.

mod json;
mod views;

pub use json::{
    CellBounds, CellReport, ConfigChoice, GridReport, MapReport, TowerReport, UntilReport,
    WorstReport,
};
pub use views::{Scale, TopMark, side_view, top_view};

use std::fmt::Write;

use crate::mc::map::{Cell, Grid, MIN_BATCHES, MapSummaries, Robots, WorkspaceMap};
use crate::mc::uncertainty::BATCHES;
use crate::mc::{RunState, Summary};
use crate::report::number::{sig, sig_u};
use crate::study::{Response, Statistic, Study};

/// The shading ramp, lightest first.
pub const RAMP: [&str; 5] = ["·", "░", "▒", "▓", "█"];
/// The same in ASCII, for plain terminals and locales.
pub const RAMP_ASCII: [&str; 5] = [".", ":", "+", "*", "#"];

/// The value shaded for a summary: |statistic|, or none without data.
pub fn shaded(s: &Summary, statistic: Statistic) -> Option<f64> {
    let v = s.get(statistic);
    (s.n > 0 && v.is_finite()).then_some(v.abs())
}

/// A bound or a dimension: [`sig`]'s digits without trailing zeros
/// (`80`, `56.57`, `120`).
pub fn short(x: f64) -> String {
    let s = sig(x);
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A cell in words: `ring 4 of 4 (r 69.28–80 mm), sector 3 of 12 (θ 60–90°),
/// layer 1 of 4 (z 200–250 mm)` (1-based, as people count).
pub fn describe_cell(grid: &Grid, cell: Cell) -> String {
    let s = grid.spec;
    let (r0, r1) = grid.ring_mm(cell.ring);
    let (t0, t1) = grid.sector_deg(cell.sector);
    let (z0, z1) = grid.layer_mm(cell.layer);
    format!(
        "ring {} of {} (r {}–{} mm), sector {} of {} (θ {}–{}°), layer {} of {} (z {}–{} mm)",
        cell.ring + 1,
        s.rings,
        short(r0),
        short(r1),
        cell.sector + 1,
        s.sectors,
        short(t0),
        short(t1),
        cell.layer + 1,
        s.layers,
        short(z0),
        short(z1)
    )
}

/// `n 3000 (3 positions), mean … ± …, std … ± …, rms … ± …, p95 … ± …,
/// max … um` (± the Monte Carlo standard uncertainty, where known).
pub fn describe_stats(s: &Summary, positions: u64, unit: &str) -> String {
    format!(
        "n {} ({positions} position{}), mean {}, std {}, rms {}, p95 {}, max {} {unit}",
        s.n,
        if positions == 1 { "" } else { "s" },
        sig_u(s.mean, s.u.mean),
        sig_u(s.std, s.u.std),
        sig_u(s.rms, s.u.rms),
        sig_u(s.p95, s.u.p95),
        sig(s.max),
    )
}

/// The legend of a scale: `· 20.1–22.3  ░ 22.3–24.5 … um`.
pub fn legend(scale: &Scale, ramp: &[&str; 5], unit: &str) -> String {
    let steps: Vec<String> = (0..5)
        .map(|l| {
            let (a, b) = scale.bounds(l);
            format!("{} {}–{}", ramp[l], sig(a), sig(b))
        })
        .collect();
    format!("{} {unit}", steps.join("  "))
}

/// What the text and JSON reports say about the map's configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct MapSubject<'a> {
    pub study: &'a Study,
    /// Preset name or path.
    pub source: &'a str,
    pub label: String,
    /// Why this configuration: `--config`, or the worst for the response
    /// and statistic.
    pub chosen: Chosen,
    pub response: Response,
    pub statistic: Statistic,
    /// Where `[monte_carlo] until` stopped the run the map follows (`None`:
    /// no `until`, or it ran every position).
    pub until: Option<UntilStop>,
}

/// Where `until` stopped a run: the positions of its schedule done and
/// planned per replicate (robots in a calibrated study). `study` of the
/// [`MapSubject`] is then the study of the positions done.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UntilStop {
    pub positions_done: u32,
    pub positions: u32,
}

/// How the configuration was chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Chosen {
    /// Named with `--config`.
    Given,
    /// The study has one configuration.
    Only,
    /// The worst of the run of the whole design, with that value.
    Worst { value: f64 },
}

impl Chosen {
    pub fn name(self) -> &'static str {
        match self {
            Chosen::Given => "given",
            Chosen::Only => "only",
            Chosen::Worst { .. } => "worst",
        }
    }
}

/// Rows of the text report's top view (its columns are twice as many).
const TOP_ROWS: usize = 17;
/// Rows and columns of the text report's side view.
const SIDE_ROWS: usize = 8;
const SIDE_COLS: usize = 48;

/// The text report of a map.
pub fn text(map: &WorkspaceMap, sums: &MapSummaries, subject: &MapSubject, ascii: bool) -> String {
    let mut out = String::new();
    let study = subject.study;
    let grid = &map.grid;
    let spec = grid.spec;
    let (response, statistic) = (subject.response, subject.statistic);
    let unit = response.unit();
    let ramp = if ascii { &RAMP_ASCII } else { &RAMP };
    let Some(ri) = map.response_index(response) else {
        let _ = writeln!(out, "{response} is not simulated by this study");
        return out;
    };
    let _ = writeln!(
        out,
        "deltatol map — {} ({}), seed {}{}",
        study.name,
        subject.source,
        study.monte_carlo.seed,
        if map.state == RunState::Done {
            String::new()
        } else {
            format!(
                ", {} after round {} of {}",
                map.state.name(),
                map.round,
                map.rounds
            )
        }
    );
    let configs = study.configurations();
    let why = match subject.chosen {
        Chosen::Given => "as given".to_string(),
        Chosen::Only => "the only one".to_string(),
        Chosen::Worst { value } => format!(
            "the worst of {configs} for {response} {statistic} ({} {unit}; --config LABEL maps another)",
            sig(value)
        ),
    };
    let _ = writeln!(out, "Configuration {}: {why}", subject.label);
    if let Some(stop) = subject.until {
        let _ = writeln!(
            out,
            "`until` stopped the run after {} of {} {}: the map is of those",
            stop.positions_done,
            stop.positions,
            if study.calibrated().is_some() {
                "robots"
            } else {
                "positions"
            }
        );
    }
    let mc = &study.monte_carlo;
    // a calibrated study's trials are robots, each at its own targets
    let (sizes, per) = match (study.calibrated(), map.robots) {
        (Some(c), Some(robots)) => {
            let other = match robots {
                Robots::Calibrated => "--uncalibrated maps the same robots uncalibrated",
                Robots::Uncalibrated => "without --uncalibrated, the map is of them calibrated",
            };
            let _ = writeln!(
                out,
                "Calibrated study ({}): the robots {} ({other})",
                c.method,
                robots.name()
            );
            ((mc.samples, mc.positions), ("robots", "targets"))
        }
        _ => ((mc.positions, mc.samples), ("positions", "samples")),
    };
    let empty = sums.positions.iter().filter(|p| **p == 0).count();
    let most = sums.positions.iter().max().copied().unwrap_or(0);
    let _ = writeln!(
        out,
        "{} rings (equal area) × {} sectors (counter-clockwise from +x) × {} layers (z {}–{} mm) = {} cells\n\
         {} {} × {} {} × {} replicate{}: up to {most} {} per cell, {empty} cells without any{}",
        spec.rings,
        spec.sectors,
        spec.layers,
        short(grid.z_min_mm),
        short(grid.z_max_mm),
        grid.cells(),
        sizes.0,
        per.0,
        sizes.1,
        per.1,
        mc.replicates,
        if mc.replicates == 1 { "" } else { "s" },
        if map.robots.is_some() {
            "targets"
        } else {
            "positions"
        },
        if empty > 0 {
            " (more `positions` fill them)"
        } else {
            ""
        }
    );
    // top view
    let columns = |ring: u32, sector: u32| shaded(sums.column(ring, sector, ri), statistic);
    let top_scale = Scale::of(
        (0..spec.rings).flat_map(|ring| (0..spec.sectors).filter_map(move |s| columns(ring, s))),
    );
    let _ = writeln!(
        out,
        "\nTop view (x right, y up), every height: |{response} {statistic}| per ring and sector"
    );
    let rows = TOP_ROWS;
    let cols = 2 * rows + 1;
    let marks = top_view(grid, study.geometry.rail_angle_deg, cols, rows);
    for row in 0..rows {
        let mut line = String::from("  ");
        for mark in &marks[row * cols..(row + 1) * cols] {
            line.push_str(&match *mark {
                TopMark::Outside => " ".to_string(),
                TopMark::Tower(i) => (i + 1).to_string(),
                TopMark::Column { ring, sector } => match (columns(ring, sector), top_scale) {
                    (Some(v), Some(scale)) => ramp[scale.level(v)].to_string(),
                    _ => " ".to_string(),
                },
            });
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
    let angles: Vec<String> = study
        .geometry
        .rail_angle_deg
        .iter()
        .map(|a| format!("{}°", short(*a)))
        .collect();
    let mut rails: Vec<String> = study
        .geometry
        .rail_radius_mm
        .iter()
        .map(|r| short(*r))
        .collect();
    rails.dedup();
    let _ = writeln!(
        out,
        "  1 2 3: the towers, in their directions ({}; rails at r {} mm); the disc is r ≤ {} mm",
        angles.join(", "),
        rails.join(", "),
        short(grid.radius_mm)
    );
    match top_scale {
        Some(scale) => {
            let _ = writeln!(out, "  {}; blank: no position", legend(&scale, ramp, unit));
        }
        None => {
            let _ = writeln!(out, "  no data yet");
        }
    }
    // side view
    let side = |ring: u32, layer: u32| shaded(sums.side(ring, layer, ri), statistic);
    let side_scale = Scale::of(
        (0..spec.rings).flat_map(|ring| (0..spec.layers).filter_map(move |l| side(ring, l))),
    );
    let _ = writeln!(
        out,
        "\nSide view (r right, z up), every angle: |{response} {statistic}| per ring and layer"
    );
    let cells = side_view(grid, SIDE_COLS, SIDE_ROWS);
    let z_label = |row: usize| {
        if row == 0 {
            format!("{:>8} ", format!("{} mm", short(grid.z_max_mm)))
        } else if row + 1 == SIDE_ROWS {
            format!("{:>8} ", format!("{} mm", short(grid.z_min_mm)))
        } else {
            " ".repeat(9)
        }
    };
    for row in 0..SIDE_ROWS {
        let mut line = z_label(row);
        line.push('|');
        for &(ring, layer) in &cells[row * SIDE_COLS..(row + 1) * SIDE_COLS] {
            line.push_str(match (side(ring, layer), side_scale) {
                (Some(v), Some(scale)) => ramp[scale.level(v)],
                _ => " ",
            });
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
    let right = format!("r {} mm", short(grid.radius_mm));
    let _ = writeln!(
        out,
        "{}0{}{right}",
        " ".repeat(10),
        " ".repeat(SIDE_COLS.saturating_sub(1 + right.chars().count()))
    );
    match side_scale {
        Some(scale) => {
            let _ = writeln!(out, "  {}; blank: no position", legend(&scale, ramp, unit));
        }
        None => {
            let _ = writeln!(out, "  no data yet");
        }
    }
    // the worst cell and all cells
    out.push('\n');
    match sums.worst(ri, statistic) {
        Some((c, v)) => {
            let _ = writeln!(
                out,
                "Worst cell: {}: {response} {statistic} {} {unit}",
                describe_cell(grid, grid.cell(c)),
                sig_u(v, sums.cell(c, ri).u_of(statistic))
            );
            let _ = writeln!(
                out,
                "  {}",
                describe_stats(sums.cell(c, ri), sums.positions[c], unit)
            );
        }
        None if sums.overall[ri].n == 0 => {
            let _ = writeln!(out, "Worst cell: none yet (no feasible trial)");
        }
        None => {
            let _ = writeln!(
                out,
                "Worst cell: none has a u: {} positions over {} cells leave every cell with \
                 data thin; map more positions ([monte_carlo] positions) or fewer cells \
                 (--rings, --sectors, --layers)",
                sums.positions.iter().sum::<u64>(),
                grid.cells()
            );
        }
    }
    if let Some(c) = sums.coverage(ri).describe() {
        let _ = writeln!(
            out,
            "Cells: {c}; a thin cell has trials in fewer than {MIN_BATCHES} batches: \
             noise, not ranked"
        );
    }
    let all = &sums.overall[ri];
    let _ = writeln!(
        out,
        "All cells: {response} {statistic} {} {unit}; {} (the configuration's statistics)",
        sig_u(all.get(statistic), all.u_of(statistic)),
        describe_stats(all, sums.positions.iter().sum(), unit)
    );
    let _ = writeln!(
        out,
        "± u: the Monte Carlo standard uncertainty, by batch means of the {} in {BATCHES} batches \
         (none where a cell's trials are in fewer than {MIN_BATCHES})",
        if map.robots.is_some() {
            "robots"
        } else {
            "positions"
        }
    );
    let infeasible: u64 = map.infeasible.iter().sum();
    if infeasible > 0 {
        let _ = writeln!(
            out,
            "Infeasible trials: {infeasible} (left out of every cell)"
        );
    }
    out
}

/// The statistics columns of each response, in order (as the run's CSV).
const STATISTICS: [&str; 6] = ["mean", "std", "rms", "p95", "min", "max"];

/// One row per cell: its indices and bounds, positions, then mean, std,
/// rms, p95, min, max and n of every response, then infeasible trials.
pub fn csv(map: &WorkspaceMap, sums: &MapSummaries) -> String {
    let grid = &map.grid;
    let mut header: Vec<String> = [
        "ring",
        "sector",
        "layer",
        "r_lo_mm",
        "r_hi_mm",
        "theta_lo_deg",
        "theta_hi_deg",
        "z_lo_mm",
        "z_hi_mm",
        "positions",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for r in &map.responses {
        header.extend(
            STATISTICS
                .iter()
                .map(|stat| format!("{}_{}_{}", r.name(), stat, r.unit())),
        );
        header.push(format!("{}_n", r.name()));
    }
    header.push("infeasible".into());
    // a calibrated study: which of its robots' errors the rows hold
    let robots = map.robots.map(|r| r.name());
    if robots.is_some() {
        header.push("robots".into());
    }
    let number = |v: f64| {
        if v.is_finite() {
            format!("{v:?}")
        } else {
            String::new()
        }
    };
    let mut rows = vec![header];
    for c in 0..grid.cells() {
        let cell = grid.cell(c);
        let (r0, r1) = grid.ring_mm(cell.ring);
        let (t0, t1) = grid.sector_deg(cell.sector);
        let (z0, z1) = grid.layer_mm(cell.layer);
        let mut row = vec![
            cell.ring.to_string(),
            cell.sector.to_string(),
            cell.layer.to_string(),
        ];
        row.extend([r0, r1, t0, t1, z0, z1].map(number));
        row.push(sums.positions[c].to_string());
        for ri in 0..map.responses.len() {
            let s = sums.cell(c, ri);
            row.extend([s.mean, s.std, s.rms, s.p95, s.min, s.max].map(number));
            row.push(s.n.to_string());
        }
        row.push(map.infeasible[c].to_string());
        row.extend(robots.map(str::to_string));
        rows.push(row);
    }
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in &rows {
        // writing to memory cannot fail
        let _ = writer.write_record(row);
    }
    let bytes = writer.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}
