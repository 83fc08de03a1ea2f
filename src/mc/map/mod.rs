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
//! rounds and blocks and pilot ranges, in parallel over the blocks on the
//! engine's pool. Every chunk of trials shares one target position, so a
//! chunk falls in one cell; its statistics are accumulated by the run's own
//! chunk pass into that cell. A block's cells are folded in block order,
//! rounds in round order, so the bits do not depend on the thread count;
//! histogram counts are integers, counted into one buffer per pool thread
//! (only the cells a round reached are drained and zeroed). Memory is one
//! configuration's cells, flat in the number of samples. A snapshot is
//! published after every round, and a cancel flag stops the map between
//! blocks.
//!
//! A calibrated study (`[calibration]` with a method) is simulated robot by
//! robot (`crate::mc::calibrated`): a block evaluates whole robots, and a
//! robot's targets are spread over the cylinder. Its map (in `calibrated`)
//! bins each target into its cell, both the calibrated and the uncalibrated
//! error of the same robot, with the run's own rule for what is left out
//! (a fit that did not converge: all its targets; an infeasible or
//! not-finite target: that target). Its cells pool back to the run's
//! calibrated and uncalibrated statistics; the published map is the
//! calibrated one, with the uncalibrated one beside it
//! ([`WorkspaceMap::uncalibrated`]), so a view shows whichever its panes
//! show.

mod calibrated;
mod run;

use std::time::Duration;

use crate::mc::engine::EngineError;
use crate::mc::plan::Plan;
use crate::mc::stats::{BINS, Histogram, Moments};
use crate::mc::table::Layout;
use crate::mc::uncertainty::{BATCHES, BatchSums, scale_of, uncertainty};
use crate::mc::{RunState, Summary};
use crate::study::{InvalidStudy, Response, Statistic, Study};

/// Most rings, sectors or layers of a map.
pub const MAX_DIVISIONS: u32 = 64;
/// Most cells of a map (each holds a histogram per response).
pub const MAX_CELLS: u32 = 4096;

/// Fewest batches that must hold a cell's trials for its uncertainties (two
/// would give them, with one degree of freedom: mostly noise).
pub const MIN_BATCHES: usize = 4;

/// An axis of the cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    Rings,
    Sectors,
    Layers,
}

impl Axis {
    pub fn name(self) -> &'static str {
        match self {
            Axis::Rings => "rings",
            Axis::Sectors => "sectors",
            Axis::Layers => "layers",
        }
    }
}

/// Which errors of a calibrated study's robots a map holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Robots {
    /// After the firmware's calibration (what the panes show by default).
    Calibrated,
    /// The same robots, commanded with the nominal geometry.
    Uncalibrated,
}

impl Robots {
    pub fn name(self) -> &'static str {
        match self {
            Robots::Calibrated => "calibrated",
            Robots::Uncalibrated => "uncalibrated",
        }
    }
}

/// How the working cylinder is cut into cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapSpec {
    /// Equal-area rings.
    pub rings: u32,
    /// Angular sectors, counter-clockwise from +x.
    pub sectors: u32,
    /// Layers of equal height.
    pub layers: u32,
}

impl Default for MapSpec {
    fn default() -> MapSpec {
        MapSpec {
            rings: 4,
            sectors: 12,
            layers: 4,
        }
    }
}

/// A cut the map refuses.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MapSpecError {
    #[error("{} = {value}: must be in 1..={MAX_DIVISIONS}", .axis.name())]
    Divisions { axis: Axis, value: u32 },
    #[error(
        "{rings} rings × {sectors} sectors × {layers} layers = {cells} cells: at most {MAX_CELLS}"
    )]
    TooManyCells {
        rings: u32,
        sectors: u32,
        layers: u32,
        cells: u64,
    },
}

impl MapSpec {
    /// The number of cells.
    pub fn cells(&self) -> usize {
        self.rings as usize * self.sectors as usize * self.layers as usize
    }

    /// Every axis in 1..=[`MAX_DIVISIONS`], at most [`MAX_CELLS`] cells.
    pub fn validate(&self) -> Result<(), MapSpecError> {
        for (axis, value) in [
            (Axis::Rings, self.rings),
            (Axis::Sectors, self.sectors),
            (Axis::Layers, self.layers),
        ] {
            if !(1..=MAX_DIVISIONS).contains(&value) {
                return Err(MapSpecError::Divisions { axis, value });
            }
        }
        let cells = u64::from(self.rings) * u64::from(self.sectors) * u64::from(self.layers);
        if cells > u64::from(MAX_CELLS) {
            return Err(MapSpecError::TooManyCells {
                rings: self.rings,
                sectors: self.sectors,
                layers: self.layers,
                cells,
            });
        }
        Ok(())
    }
}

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

/// One cell: ring (from the centre out), sector (counter-clockwise from
/// +x) and layer (from z_min up), all 0-based.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Cell {
    pub ring: u32,
    pub sector: u32,
    pub layer: u32,
}

/// The cells of a working cylinder: where a position falls and each
/// cell's bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub spec: MapSpec,
    pub radius_mm: f64,
    pub z_min_mm: f64,
    pub z_max_mm: f64,
}

impl Grid {
    pub fn of(study: &Study, spec: MapSpec) -> Grid {
        let w = &study.workspace;
        Grid {
            spec,
            radius_mm: w.radius_mm,
            z_min_mm: w.z_min_mm,
            z_max_mm: w.z_max_mm,
        }
    }

    pub fn cells(&self) -> usize {
        self.spec.cells()
    }

    /// The flat index of a cell: ring-major, then sector, then layer.
    pub fn index(&self, cell: Cell) -> usize {
        let s = &self.spec;
        ((cell.ring as usize * s.sectors as usize) + cell.sector as usize) * s.layers as usize
            + cell.layer as usize
    }

    /// The cell of a flat index.
    pub fn cell(&self, index: usize) -> Cell {
        let s = &self.spec;
        let layers = s.layers as usize;
        let sectors = s.sectors as usize;
        Cell {
            ring: (index / layers / sectors) as u32,
            sector: (index / layers % sectors) as u32,
            layer: (index % layers) as u32,
        }
    }

    /// The ring of radius `r_mm` (a radius beyond the cylinder's is in the
    /// outer ring).
    pub fn ring_of(&self, r_mm: f64) -> u32 {
        let f = if self.radius_mm > 0.0 {
            (r_mm / self.radius_mm).powi(2)
        } else {
            0.0
        };
        // `as` saturates: NaN and negatives go to 0
        ((f * f64::from(self.spec.rings)) as u32).min(self.spec.rings - 1)
    }

    /// The sector of the angle `theta_rad` about +z from +x.
    pub fn sector_of(&self, theta_rad: f64) -> u32 {
        let tau = std::f64::consts::TAU;
        let t = theta_rad.rem_euclid(tau) / tau;
        ((t * f64::from(self.spec.sectors)) as u32).min(self.spec.sectors - 1)
    }

    /// The layer of height `z_mm`.
    pub fn layer_of(&self, z_mm: f64) -> u32 {
        let f = (z_mm - self.z_min_mm) / (self.z_max_mm - self.z_min_mm);
        ((f * f64::from(self.spec.layers)) as u32).min(self.spec.layers - 1)
    }

    /// The cell of a position (x, y, z in mm).
    pub fn locate(&self, p_mm: [f64; 3]) -> usize {
        let [x, y, z] = p_mm;
        self.index(Cell {
            ring: self.ring_of(x.hypot(y)),
            sector: self.sector_of(y.atan2(x)),
            layer: self.layer_of(z),
        })
    }

    /// Inner and outer radius of a ring, mm.
    pub fn ring_mm(&self, ring: u32) -> (f64, f64) {
        let n = f64::from(self.spec.rings);
        let at = |i: u32| self.radius_mm * (f64::from(i) / n).sqrt();
        (at(ring), at(ring + 1))
    }

    /// First and last angle of a sector, degrees.
    pub fn sector_deg(&self, sector: u32) -> (f64, f64) {
        let w = 360.0 / f64::from(self.spec.sectors);
        (w * f64::from(sector), w * f64::from(sector + 1))
    }

    /// Bottom and top of a layer, mm.
    pub fn layer_mm(&self, layer: u32) -> (f64, f64) {
        let h = (self.z_max_mm - self.z_min_mm) / f64::from(self.spec.layers);
        let at = |i: u32| {
            if i == self.spec.layers {
                self.z_max_mm
            } else {
                self.z_min_mm + h * f64::from(i)
            }
        };
        (at(layer), at(layer + 1))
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
    pub samples_per_position: u32,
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
    pub samples_done: u64,
    pub samples_total: u64,
    pub elapsed: Duration,
    pub threads: usize,
}

impl WorkspaceMap {
    pub(crate) fn empty(
        plan: &Plan,
        config: usize,
        grid: Grid,
        rounds: usize,
        threads: usize,
    ) -> Self {
        // a calibrated study's map is wide while it runs: its responses
        // calibrated, then uncalibrated (split for publishing by `shown`)
        let calibrated = plan.calibration.is_some();
        let responses = plan.responses.repeat(if calibrated { 2 } else { 1 });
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
            samples_per_position: if calibrated { 1 } else { plan.samples },
            robots: calibrated.then_some(Robots::Calibrated),
            uncalibrated: None,
            state: RunState::Running,
            round: 0,
            rounds,
            samples_done: 0,
            samples_total: u64::from(plan.positions)
                * u64::from(plan.samples)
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

    /// Target positions that fell in `cell` (each gives all its trials to
    /// one cell, feasible or not).
    pub fn positions(&self, cell: usize) -> u64 {
        let r = self.responses.len();
        let n = if r == 0 { 0 } else { self.moments[cell * r].n };
        (n + self.infeasible[cell]) / u64::from(self.samples_per_position.max(1))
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

    /// The cell with the largest |statistic| of those with data, and that value.
    pub fn worst(&self, response: usize, statistic: Statistic) -> Option<(usize, f64)> {
        let cells = self.cells.len() / self.responses.max(1);
        let mut worst: Option<(usize, f64)> = None;
        for c in 0..cells {
            let v = self.cell(c, response).get(statistic);
            if v.is_finite() && worst.is_none_or(|(_, w)| v.abs() > w.abs()) {
                worst = Some((c, v));
            }
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_located_and_bounded_as_documented() {
        let grid = Grid {
            spec: MapSpec::default(),
            radius_mm: 80.0,
            z_min_mm: 200.0,
            z_max_mm: 400.0,
        };
        assert_eq!(grid.cells(), 192);
        for i in 0..grid.cells() {
            assert_eq!(grid.index(grid.cell(i)), i);
        }
        // equal-area rings: 40, 56.57, 69.28, 80 mm
        assert_eq!(grid.ring_mm(0), (0.0, 40.0));
        assert!((grid.ring_mm(1).1 - 80.0 * 0.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(grid.ring_mm(3).1, 80.0);
        assert_eq!(grid.sector_deg(1), (30.0, 60.0));
        assert_eq!(grid.layer_mm(3), (350.0, 400.0));
        let cell = |p: [f64; 3]| grid.cell(grid.locate(p));
        // on +x, inner ring, bottom layer
        assert_eq!(cell([10.0, 0.0, 200.0]), Cell::default());
        // 45°, r 50 mm (ring 1), z 399 (layer 3)
        let (s, c) = 45f64.to_radians().sin_cos();
        assert_eq!(
            cell([50.0 * c, 50.0 * s, 399.0]),
            Cell {
                ring: 1,
                sector: 1,
                layer: 3
            }
        );
        // just below +x (359°): the last sector; the rim and the top stay inside
        assert_eq!(cell([80.0, -1e-9, 400.0]).sector, 11);
        assert_eq!(cell([80.0, -1e-9, 400.0]).ring, 3);
        assert_eq!(cell([80.0, -1e-9, 400.0]).layer, 3);
        // 180° exactly: sector 6
        assert_eq!(cell([-10.0, 0.0, 300.0]).sector, 6);
        // a cylinder of radius 0: one ring
        let point = Grid {
            radius_mm: 0.0,
            ..grid
        };
        assert_eq!(point.ring_of(0.0), 0);
    }

    #[test]
    fn a_cut_is_refused_with_the_axis_named() {
        assert_eq!(MapSpec::default().validate(), Ok(()));
        let zero = MapSpec {
            rings: 0,
            ..MapSpec::default()
        };
        assert_eq!(
            zero.validate().unwrap_err().to_string(),
            "rings = 0: must be in 1..=64"
        );
        let many = MapSpec {
            rings: 64,
            sectors: 64,
            layers: 2,
        };
        assert!(
            many.validate()
                .unwrap_err()
                .to_string()
                .contains("8192 cells: at most 4096")
        );
    }
}
