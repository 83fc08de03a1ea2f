//! The JSON report of `deltatol map`, as types: the schema of docs/REFERENCE.md is
//! these structs.

use serde::Serialize;

use super::{Chosen, MapSubject};
use crate::mc::Summary;
use crate::mc::map::{Coverage, Grid, MapSummaries, WorkspaceMap};
use crate::report::fields::{ByResponse, StatsReport};
use crate::report::json::MonteCarloReport;

/// The JSON report of `deltatol map`.
#[derive(Serialize)]
pub struct MapReport<'a> {
    pub preset: &'a str,
    pub source: &'a str,
    pub seed: u64,
    /// `done`, or `cancelled` when the map was stopped.
    pub state: &'static str,
    pub config: ConfigChoice,
    /// A calibrated study: `calibrated` or `uncalibrated`, the errors of its
    /// robots the cells hold (absent for a study without calibration).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robots: Option<&'static str>,
    /// The response and statistic the text shows and `worst` is of.
    pub response: &'static str,
    pub statistic: &'static str,
    pub unit: &'static str,
    pub responses: Vec<&'static str>,
    pub units: ByResponse<&'static str>,
    pub grid: GridReport,
    pub towers: Vec<TowerReport>,
    pub monte_carlo: MonteCarloReport,
    /// Present when `[monte_carlo] until` stopped the run early: the map
    /// (and `monte_carlo`) follow it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub until: Option<UntilReport>,
    pub cells: Vec<CellReport>,
    /// The cell with the largest |statistic| of `response` among the cells
    /// with a u (a thin cell is never ranked).
    pub worst: Option<WorstReport>,
    /// How many cells of `response` are empty and how many thin.
    pub coverage: Coverage,
    /// Every cell pooled: the configuration's statistics.
    pub overall: ByResponse<StatsReport>,
    pub samples: u64,
    pub infeasible: u64,
    pub seconds: f64,
    pub samples_per_second: f64,
    pub threads: usize,
}

/// Where `until` stopped the run the map follows: positions of the
/// schedule per replicate (robots in a calibrated study) done and planned.
#[derive(Serialize)]
pub struct UntilReport {
    pub positions_done: u32,
    pub positions: u32,
}

#[derive(Serialize)]
pub struct ConfigChoice {
    pub index: usize,
    pub label: String,
    pub levels: Vec<i8>,
    /// `given` (--config), `worst` (of a run of the whole design) or `only`.
    pub chosen: &'static str,
    /// With `worst`: its value of the statistic.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
}

#[derive(Serialize)]
pub struct GridReport {
    pub rings: u32,
    pub sectors: u32,
    pub layers: u32,
    pub radius_mm: f64,
    pub z_min_mm: f64,
    pub z_max_mm: f64,
}

#[derive(Serialize)]
pub struct TowerReport {
    pub angle_deg: f64,
    pub radius_mm: f64,
}

/// Where a cell is: its indices and bounds.
#[derive(Serialize)]
pub struct CellBounds {
    pub ring: u32,
    pub sector: u32,
    pub layer: u32,
    /// [inner, outer] radius, mm.
    pub r: [f64; 2],
    /// [first, last] angle, degrees counter-clockwise from +x.
    pub theta: [f64; 2],
    /// [bottom, top], mm.
    pub z: [f64; 2],
}

impl CellBounds {
    /// The bounds of flat cell `c` of `grid`.
    pub fn of(grid: &Grid, c: usize) -> CellBounds {
        let cell = grid.cell(c);
        let pair = |(a, b): (f64, f64)| [a, b];
        CellBounds {
            ring: cell.ring,
            sector: cell.sector,
            layer: cell.layer,
            r: pair(grid.ring_mm(cell.ring)),
            theta: pair(grid.sector_deg(cell.sector)),
            z: pair(grid.layer_mm(cell.layer)),
        }
    }
}

#[derive(Serialize)]
pub struct CellReport {
    #[serde(flatten)]
    pub at: CellBounds,
    pub positions: u64,
    pub infeasible: u64,
    pub stats: ByResponse<StatsReport>,
}

#[derive(Serialize)]
pub struct WorstReport {
    #[serde(flatten)]
    pub at: CellBounds,
    pub value: f64,
}

impl MapReport<'_> {
    pub fn new<'a>(
        map: &WorkspaceMap,
        sums: &MapSummaries,
        subject: &'a MapSubject<'a>,
    ) -> MapReport<'a> {
        let study = subject.study;
        let grid = &map.grid;
        let names = || map.responses.iter().map(|r| r.name().to_string());
        let by_response = |s: &dyn Fn(usize) -> Summary| {
            ByResponse(names().enumerate().map(|(r, n)| (n, s(r).into())).collect())
        };
        let cells = (0..grid.cells())
            .map(|c| CellReport {
                at: CellBounds::of(grid, c),
                positions: sums.positions[c],
                infeasible: map.infeasible[c],
                stats: by_response(&|r| *sums.cell(c, r)),
            })
            .collect();
        let ri = map.response_index(subject.response);
        let coverage = sums.coverage(ri.unwrap_or(0));
        let worst = ri
            .and_then(|ri| sums.worst(ri, subject.statistic))
            .map(|(c, value)| WorstReport {
                at: CellBounds::of(grid, c),
                value,
            });
        let mc = &study.monte_carlo;
        let seconds = map.elapsed.as_secs_f64();
        MapReport {
            preset: &study.name,
            source: subject.source,
            seed: mc.seed,
            state: map.state.name(),
            config: ConfigChoice {
                index: map.config,
                label: subject.label.clone(),
                levels: study.all_levels().swap_remove(map.config),
                chosen: subject.chosen.name(),
                value: match subject.chosen {
                    Chosen::Worst { value } => Some(value),
                    _ => None,
                },
            },
            robots: map.robots.map(|r| r.name()),
            response: subject.response.name(),
            statistic: subject.statistic.name(),
            unit: subject.response.unit(),
            responses: map.responses.iter().map(|r| r.name()).collect(),
            units: ByResponse(
                map.responses
                    .iter()
                    .map(|r| (r.name().to_string(), r.unit()))
                    .collect(),
            ),
            grid: GridReport {
                rings: grid.spec.rings,
                sectors: grid.spec.sectors,
                layers: grid.spec.layers,
                radius_mm: grid.radius_mm,
                z_min_mm: grid.z_min_mm,
                z_max_mm: grid.z_max_mm,
            },
            towers: study
                .geometry
                .rail_angle_deg
                .iter()
                .zip(&study.geometry.rail_radius_mm)
                .map(|(a, r)| TowerReport {
                    angle_deg: *a,
                    radius_mm: *r,
                })
                .collect(),
            monte_carlo: MonteCarloReport {
                positions: mc.positions,
                samples: mc.samples,
                replicates: mc.replicates,
                common_random_numbers: mc.common_random_numbers,
            },
            until: subject.until.map(|u| UntilReport {
                positions_done: u.positions_done,
                positions: u.positions,
            }),
            cells,
            worst,
            coverage,
            overall: by_response(&|r| sums.overall[r]),
            samples: map.trials_done,
            infeasible: map.infeasible.iter().sum(),
            seconds,
            samples_per_second: if seconds > 0.0 {
                map.trials_done as f64 / seconds
            } else {
                0.0
            },
            threads: map.threads,
        }
    }
}
