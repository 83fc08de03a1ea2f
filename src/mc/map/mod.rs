//! The workspace error map: the statistics of every response in cells of
//! the working cylinder, for one configuration.
//!
//! The cells are equal-area rings (radii R·√(i/rings)), sectors of
//! 360°/sectors counter-clockwise from the +x axis, and layers of equal
//! height between z_min and z_max. A map of every configuration would hold
//! cells × responses × histogram bins per configuration, too much for a big
//! design, so a map is made for one configuration on demand. That is exact:
//! the random streams are keyed by what they are for, so evaluating that
//! configuration alone (the block visit over `config..config + 1`) gives
//! exactly the trials the full run evaluated for it.
//!
//! A map run ([`crate::mc::Engine::map`], in `run`) goes over the run's own
//! rounds and blocks and pilot ranges: it is a job of the Monte Carlo
//! executor, on the engine's pool, and each block is the model's map block
//! (`plain`, `calibrated`). Every chunk of trials of the plain model shares
//! one target position, so a chunk falls in one cell; its statistics are
//! accumulated by the run's own chunk pass into that cell. A block's cells
//! are folded in block order, rounds in round order, so the bits do not
//! depend on the thread count; histogram counts are integers, counted into
//! one buffer per pool thread and round in flight (two sets; only the cells
//! a round reached are drained and zeroed, `cells`). Memory is one
//! configuration's cells, flat in the number of samples. A snapshot is
//! published after every round, and a cancel flag stops the map between
//! blocks.
//!
//! A calibrated study (`[calibration]` with a method) is simulated robot by
//! robot (`crate::mc::calibrated`): a block evaluates whole robots, and a
//! robot's targets are spread over the cylinder. Its map (in `calibrated`,
//! published through `wide`)
//! bins each target into its cell, both the calibrated and the uncalibrated
//! error of the same robot, with the run's own rule for what is left out
//! (a fit that did not converge: all its targets; an infeasible or
//! not-finite target: that target). Its cells pool back to the run's
//! calibrated and uncalibrated statistics; the published map is the
//! calibrated one, with the uncalibrated one beside it
//! ([`WorkspaceMap::uncalibrated`]), so a view shows whichever its panes
//! show.

mod run;
mod wide;

use std::time::Duration;

use crate::mc::cells::MapRows;
pub use crate::mc::cells::Robots;
pub use crate::mc::cells::grid::{
    Axis, Cell, Grid, MAX_CELLS, MAX_DIVISIONS, MapSpec, MapSpecError,
};
use crate::mc::engine::EngineError;
use crate::mc::executor::Lost;
use crate::mc::plan::Plan;
use crate::mc::stats::{BINS, Histogram, Moments};
use crate::mc::table::Layout;
use crate::mc::uncertainty::{BATCHES, BatchSums, scale_of, uncertainty};
use crate::mc::{RunState, StatsTable, Summary};
use crate::study::{InvalidStudy, Response, Statistic};

/// Fewest batches that must hold a cell's trials for its uncertainties (two
/// would give them, with one degree of freedom: mostly noise).
pub const MIN_BATCHES: usize = 4;

/// Why a map was not made.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    #[error("invalid study: {0}")]
    InvalidStudy(#[from] InvalidStudy),
    #[error(transparent)]
    Spec(#[from] MapSpecError),
    #[error("configuration {config} does not exist: the study has {configs}")]
    NoSuchConfig { config: usize, configs: usize },
    #[error(transparent)]
    Engine(#[from] EngineError),
}

impl From<Lost> for MapError {
    fn from(lost: Lost) -> MapError {
        MapError::Engine(lost.into())
    }
}

/// The map of one configuration: moments and histogram counts of every
/// response per cell, as far as the map run got.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceMap {
    /// The configuration (index in the study's design order).
    pub config: usize,
    pub grid: Grid,
    pub responses: Vec<Response>,
    /// The run's histogram range per response (of this configuration).
    pub ranges: Vec<(f64, f64)>,
    /// `[cell][response]`.
    pub moments: Vec<Moments>,
    /// `[cell][response][BINS + 2]`: under, bins, over.
    pub counts: Vec<u64>,
    /// Infeasible trials per cell.
    pub infeasible: Vec<u64>,
    /// Batch sums for the uncertainties: a cell per "configuration" of
    /// [`BatchSums`] (positions, or a calibrated study's robots, in 16
    /// batches as the run keeps them).
    pub batches: BatchSums,
    /// Trials per target position (1 in a calibrated study: every target
    /// of every robot is a position of its own).
    pub trials_per_position: u32,
    /// A calibrated study: which of its robots' errors this map holds
    /// (`None`: the study is not calibrated).
    pub robots: Option<Robots>,
    /// A calibrated study's map (of its calibrated errors): the same
    /// robots' uncalibrated errors, cell by cell.
    pub uncalibrated: Option<Box<WorkspaceMap>>,
    pub state: RunState,
    /// Rounds done and planned.
    pub round: usize,
    pub rounds: usize,
    /// Trials evaluated so far and in all (this configuration).
    pub trials_done: u64,
    pub trials_total: u64,
    pub elapsed: Duration,
    pub threads: usize,
}

impl WorkspaceMap {
    /// A map of `plan`'s configuration `config` with nothing in it yet:
    /// the rows `shape` gives (a calibrated study's map is wide while it
    /// runs, its responses calibrated then uncalibrated: split for
    /// publishing by `wide::shown`).
    pub(crate) fn empty(
        plan: &Plan,
        config: usize,
        grid: Grid,
        shape: &MapRows,
        rounds: usize,
        threads: usize,
    ) -> Self {
        let responses = shape.responses.clone();
        let r = responses.len();
        let cells = grid.cells();
        WorkspaceMap {
            config,
            grid,
            responses,
            ranges: vec![(-1.0, 1.0); r],
            moments: vec![Moments::default(); cells * r],
            counts: vec![0; cells * r * Layout::HISTOGRAM],
            infeasible: vec![0; cells],
            batches: BatchSums::new(cells, r),
            trials_per_position: shape.trials_per_position,
            robots: shape.robots,
            uncalibrated: None,
            state: RunState::Running,
            round: 0,
            rounds,
            trials_done: 0,
            trials_total: u64::from(plan.clusters)
                * u64::from(plan.trials_per_cluster)
                * u64::from(plan.replicates),
            elapsed: Duration::ZERO,
            threads,
        }
    }

    pub fn response_index(&self, response: Response) -> Option<usize> {
        self.responses.iter().position(|r| *r == response)
    }

    /// The map the panes' choice shows: the uncalibrated one when
    /// `uncalibrated` is asked for and this map has it, else this one.
    pub fn shown(&self, uncalibrated: bool) -> &WorkspaceMap {
        match (&self.uncalibrated, uncalibrated) {
            (Some(u), true) => u,
            _ => self,
        }
    }

    /// Moments of `cells` (flat indices), merged in that order.
    pub fn moments_of(&self, cells: impl IntoIterator<Item = usize>, response: usize) -> Moments {
        let r = self.responses.len();
        let mut m = Moments::default();
        for c in cells {
            m.merge(&self.moments[c * r + response]);
        }
        m
    }

    /// The histogram of `cells` together.
    pub fn histogram_of(
        &self,
        cells: impl IntoIterator<Item = usize>,
        response: usize,
    ) -> Histogram {
        let r = self.responses.len();
        let (lo, hi) = self.ranges[response];
        let mut h = Histogram {
            lo,
            hi,
            bins: vec![0; BINS],
            under: 0,
            over: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        };
        for c in cells {
            let slot = c * r + response;
            let counts = &self.counts[slot * Layout::HISTOGRAM..(slot + 1) * Layout::HISTOGRAM];
            h.under += counts[0];
            h.over += counts[BINS + 1];
            for (a, b) in h.bins.iter_mut().zip(&counts[1..=BINS]) {
                *a += b;
            }
            let m = &self.moments[slot];
            h.min = h.min.min(m.min);
            h.max = h.max.max(m.max);
        }
        h
    }

    /// Per batch (n, Σx, Σx²) of `cells` together.
    pub fn batch_sums_of(
        &self,
        cells: impl IntoIterator<Item = usize>,
        response: usize,
    ) -> [(f64, f64, f64); BATCHES] {
        let scale = scale_of(self.ranges[response]);
        let mut out = [(0.0, 0.0, 0.0); BATCHES];
        for c in cells {
            let b = self.batches.batches(c, response, scale);
            for (o, x) in out.iter_mut().zip(b) {
                *o = (o.0 + x.0, o.1 + x.1, o.2 + x.2);
            }
        }
        out
    }

    /// The summary of `cells` together, with its Monte Carlo uncertainties
    /// (by batch means, as a run's; unknown, NaN, unless the trials are in
    /// at least [`MIN_BATCHES`] batches).
    pub fn summary_of(
        &self,
        cells: impl IntoIterator<Item = usize> + Clone,
        response: usize,
    ) -> Summary {
        let m = self.moments_of(cells.clone(), response);
        let h = self.histogram_of(cells.clone(), response);
        let mut s = Summary::of(&m, &h);
        let batches = self.batch_sums_of(cells, response);
        if batches.iter().filter(|b| b.0 > 0.0).count() >= MIN_BATCHES {
            s.u = uncertainty(&batches, &m, &h);
        }
        s
    }

    /// The map's cells pooled into the table of its one configuration (one
    /// replicate): what `deltatol compare --map` reads each side's
    /// statistics from, so that it needs no second run. The same
    /// trials as the run's table of that configuration: the histogram
    /// counts, the infeasible counts and the batch sums are integers added
    /// exactly, so they are the run's; the moments are merged cell by cell
    /// (the run merges them block by block), so the mean, std and rms agree
    /// with the run's to rounding, not to the bit.
    pub fn pooled_table(&self) -> StatsTable {
        let r = self.responses.len();
        let mut t = StatsTable::new(1, 1, self.responses.clone(), self.ranges.clone());
        let cells = self.grid.cells();
        for ri in 0..r {
            t.moments[ri] = self.moments_of(0..cells, ri);
        }
        for (c, counts) in self.counts.chunks(r.max(1) * Layout::HISTOGRAM).enumerate() {
            if c < cells {
                for (a, b) in t.counts.iter_mut().zip(counts) {
                    *a += b;
                }
            }
        }
        t.infeasible[0] = self.infeasible.iter().sum();
        t.batches = self.batches.pooled();
        t
    }

    /// Target positions that fell in `cell` (each gives all its trials to
    /// one cell, feasible or not).
    pub fn positions(&self, cell: usize) -> u64 {
        let r = self.responses.len();
        let n = if r == 0 { 0 } else { self.moments[cell * r].n };
        (n + self.infeasible[cell]) / u64::from(self.trials_per_position.max(1))
    }

    /// The cells of the column (ring, sector): every layer.
    pub fn column(&self, ring: u32, sector: u32) -> impl Iterator<Item = usize> + Clone + '_ {
        (0..self.grid.spec.layers).map(move |layer| {
            self.grid.index(Cell {
                ring,
                sector,
                layer,
            })
        })
    }

    /// The cells of (ring, layer): every sector.
    pub fn ring_layer(&self, ring: u32, layer: u32) -> impl Iterator<Item = usize> + Clone + '_ {
        (0..self.grid.spec.sectors).map(move |sector| {
            self.grid.index(Cell {
                ring,
                sector,
                layer,
            })
        })
    }

    /// The cells of a sector: every ring and layer.
    pub fn sector(&self, sector: u32) -> impl Iterator<Item = usize> + Clone + '_ {
        (0..self.grid.spec.rings).flat_map(move |ring| {
            (0..self.grid.spec.layers).map(move |layer| {
                self.grid.index(Cell {
                    ring,
                    sector,
                    layer,
                })
            })
        })
    }

    /// The summaries a report or a view reads, computed once.
    pub fn summaries(&self) -> MapSummaries {
        let s = self.grid.spec;
        let nr = self.responses.len();
        let mut out = MapSummaries {
            responses: nr,
            spec: s,
            cells: Vec::with_capacity(self.grid.cells() * nr),
            columns: Vec::with_capacity((s.rings * s.sectors) as usize * nr),
            side: Vec::with_capacity((s.rings * s.layers) as usize * nr),
            overall: Vec::with_capacity(nr),
            positions: (0..self.grid.cells()).map(|c| self.positions(c)).collect(),
            uncalibrated: self.uncalibrated.as_ref().map(|u| Box::new(u.summaries())),
        };
        for c in 0..self.grid.cells() {
            for r in 0..nr {
                out.cells.push(self.summary_of(std::iter::once(c), r));
            }
        }
        for ring in 0..s.rings {
            for sector in 0..s.sectors {
                for r in 0..nr {
                    out.columns
                        .push(self.summary_of(self.column(ring, sector), r));
                }
            }
        }
        for ring in 0..s.rings {
            for layer in 0..s.layers {
                for r in 0..nr {
                    out.side
                        .push(self.summary_of(self.ring_layer(ring, layer), r));
                }
            }
        }
        for r in 0..nr {
            out.overall.push(self.summary_of(0..self.grid.cells(), r));
        }
        out
    }
}

/// A map's summaries: per cell, per column (ring, sector: all layers), per
/// (ring, layer) (all sectors) and of all cells, every response.
#[derive(Clone, Debug, PartialEq)]
pub struct MapSummaries {
    responses: usize,
    spec: MapSpec,
    /// `[cell][response]`.
    pub cells: Vec<Summary>,
    /// `[ring][sector][response]`.
    pub columns: Vec<Summary>,
    /// `[ring][layer][response]`.
    pub side: Vec<Summary>,
    /// `[response]`: every cell pooled, the configuration's statistics.
    pub overall: Vec<Summary>,
    /// Target positions per cell.
    pub positions: Vec<u64>,
    /// A calibrated study's map: the summaries of its uncalibrated map.
    pub uncalibrated: Option<Box<MapSummaries>>,
}

impl MapSummaries {
    /// The summaries of [`WorkspaceMap::shown`].
    pub fn shown(&self, uncalibrated: bool) -> &MapSummaries {
        match (&self.uncalibrated, uncalibrated) {
            (Some(u), true) => u,
            _ => self,
        }
    }

    pub fn cell(&self, cell: usize, response: usize) -> &Summary {
        &self.cells[cell * self.responses + response]
    }

    pub fn column(&self, ring: u32, sector: u32, response: usize) -> &Summary {
        let i = (ring * self.spec.sectors + sector) as usize;
        &self.columns[i * self.responses + response]
    }

    pub fn side(&self, ring: u32, layer: u32, response: usize) -> &Summary {
        let i = (ring * self.spec.layers + layer) as usize;
        &self.side[i * self.responses + response]
    }

    /// Whether cell `cell` holds enough of the run for a Monte Carlo
    /// uncertainty: its trials in at least [`MIN_BATCHES`] batches.
    pub fn has_u(&self, cell: usize, response: usize) -> bool {
        self.cell(cell, response).u.mean.is_finite()
    }

    /// The cell with the largest |statistic| among those with a u
    /// ([`MapSummaries::has_u`]), and that value. A thin cell (a position
    /// or two) is noise, not the worst place: it is never ranked.
    pub fn worst(&self, response: usize, statistic: Statistic) -> Option<(usize, f64)> {
        let cells = self.cells.len() / self.responses.max(1);
        let mut worst: Option<(usize, f64)> = None;
        for c in 0..cells {
            let v = self.cell(c, response).get(statistic);
            if v.is_finite()
                && self.has_u(c, response)
                && worst.is_none_or(|(_, w)| v.abs() > w.abs())
            {
                worst = Some((c, v));
            }
        }
        worst
    }

    /// How many cells are empty (no position) and how many are thin (data
    /// but no u), of all cells, for `response`.
    pub fn coverage(&self, response: usize) -> Coverage {
        let cells = self.cells.len() / self.responses.max(1);
        let mut out = Coverage {
            cells,
            empty: 0,
            thin: 0,
        };
        for c in 0..cells {
            if self.cell(c, response).n == 0 {
                out.empty += 1;
            } else if !self.has_u(c, response) {
                out.thin += 1;
            }
        }
        out
    }
}

/// Of a map's cells, how many are empty and how many thin
/// ([`MapSummaries::coverage`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Coverage {
    pub cells: usize,
    /// No trial: no target position fell in the cell.
    pub empty: usize,
    /// Trials in fewer than [`MIN_BATCHES`] batches: no u, left out of the
    /// worst cell.
    pub thin: usize,
}

impl Coverage {
    /// "113 of 192 cells empty, 40 thin (no u: left out of the worst)", or
    /// `None` when every cell has a u.
    pub fn describe(&self) -> Option<String> {
        let parts: Vec<String> = [(self.empty, "empty"), (self.thin, "thin (no u)")]
            .into_iter()
            .filter(|(n, _)| *n > 0)
            .map(|(n, what)| format!("{n} {what}"))
            .collect();
        (!parts.is_empty()).then(|| format!("of {} cells, {}", self.cells, parts.join(", ")))
    }
}
