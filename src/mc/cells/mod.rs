//! What a map's blocks count into and hand to the fold: per pool thread,
//! each cell's histogram counts and batch sums; per block, the moments of
//! the cells it reached, which the fold merges cell by cell in block order.

pub mod grid;

use std::sync::Mutex;

use crate::mc::cells::grid::Grid;
use crate::mc::counts::{CountWidth, lock};
use crate::mc::kernel::Count;
use crate::mc::plan::Plan;
use crate::mc::stats::Moments;
use crate::mc::table::Layout;
use crate::mc::uncertainty::{BatchAt, BatchSums};
use crate::study::Response;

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

/// What a model's map holds per cell (see [`crate::mc::model::Model::map_rows`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MapRows {
    /// The rows of the model's block outputs the cells hold.
    pub rows: Vec<usize>,
    /// Their responses (a calibrated study's: calibrated, then uncalibrated).
    pub responses: Vec<Response>,
    /// Trials per target position (1 where every target is a position of
    /// its own).
    pub trials_per_position: u32,
    /// A calibrated study's map: which errors it is published with first
    /// (`None`: the study is not calibrated).
    pub robots: Option<Robots>,
}

/// What every block of a map shares: the mapped configuration, the cells
/// and the rows.
pub(crate) struct Mapping<'a> {
    pub plan: &'a Plan,
    pub config: usize,
    pub grid: &'a Grid,
    /// [`MapRows::rows`].
    pub rows: &'a [usize],
}

/// What a block yields besides its counts: its cells in the order it
/// first reached them, with their infeasible trials and their moments
/// (`rows` per cell).
#[derive(Debug, PartialEq)]
pub(crate) struct BlockCells {
    pub cells: Vec<usize>,
    pub infeasible: Vec<u64>,
    pub moments: Vec<Moments>,
    rows: usize,
    pub trials: u64,
}

/// One cell's share of a block: its infeasible trials and its moments.
pub(crate) struct Entry<'a> {
    pub infeasible: &'a mut u64,
    pub moments: &'a mut [Moments],
}

impl BlockCells {
    pub fn new(rows: usize) -> BlockCells {
        BlockCells {
            cells: Vec::new(),
            infeasible: Vec::new(),
            moments: Vec::new(),
            rows,
            trials: 0,
        }
    }

    /// The entry of `cell`, made when the block first reaches it (`slots`
    /// holds, per cell, its entry's index or `u32::MAX`).
    #[inline]
    pub fn entry(&mut self, slots: &mut [u32], cell: usize) -> Entry<'_> {
        let i = match slots[cell] {
            u32::MAX => {
                slots[cell] = self.cells.len() as u32;
                self.cells.push(cell);
                self.infeasible.push(0);
                self.moments
                    .resize(self.moments.len() + self.rows, Moments::default());
                self.cells.len() - 1
            }
            i => i as usize,
        };
        Entry {
            infeasible: &mut self.infeasible[i],
            moments: &mut self.moments[i * self.rows..(i + 1) * self.rows],
        }
    }

    /// Leaves `slots` all `u32::MAX` again.
    pub fn clear(&self, slots: &mut [u32]) {
        for &cell in &self.cells {
            slots[cell] = u32::MAX;
        }
    }
}

/// A round's blocks folded, in block order, cell by cell.
pub(crate) struct CellsFolded {
    /// `[cell][row]`.
    pub moments: Vec<Moments>,
    pub infeasible: Vec<u64>,
    pub trials: u64,
}

impl CellsFolded {
    pub fn new(cells: usize, rows: usize) -> CellsFolded {
        CellsFolded {
            moments: vec![Moments::default(); cells * rows],
            infeasible: vec![0; cells],
            trials: 0,
        }
    }

    /// Folds the next block in.
    pub fn fold(&mut self, rows: usize, res: &BlockCells) {
        for (i, &cell) in res.cells.iter().enumerate() {
            let slots = &mut self.moments[cell * rows..(cell + 1) * rows];
            for (p, m) in slots.iter_mut().zip(&res.moments[i * rows..(i + 1) * rows]) {
                p.merge(m);
            }
            self.infeasible[cell] += res.infeasible[i];
        }
        self.trials += res.trials;
    }
}

/// One pool thread's histogram counts, `[cell][response][BINS + 2]`, and
/// the cells it counted into since it was last drained: only those are
/// added and zeroed (a round reaches at most its positions' cells).
#[derive(Debug, PartialEq)]
pub(crate) struct CellCounts<C> {
    counts: Vec<C>,
    /// Counts per cell.
    width: usize,
    /// Batch sums, a cell per "configuration" of [`BatchSums`].
    batches: BatchSums,
    touched: Vec<usize>,
    seen: Vec<bool>,
}

impl<C: Count> CellCounts<C> {
    pub(crate) fn new(cells: usize, rows: usize) -> Self {
        let width = rows * Layout::HISTOGRAM;
        CellCounts {
            counts: vec![C::default(); cells * width],
            width,
            batches: BatchSums::new(cells, rows),
            touched: Vec::new(),
            seen: vec![false; cells],
        }
    }

    /// The counts of `cell` and its sums in the batch of `cluster` (a
    /// position, or a calibrated study's robot), marked as counted into.
    #[inline]
    pub(crate) fn of(&mut self, cell: usize, cluster: u32) -> (&mut [C], BatchAt<'_>) {
        if !self.seen[cell] {
            self.seen[cell] = true;
            self.touched.push(cell);
        }
        (
            &mut self.counts[cell * self.width..(cell + 1) * self.width],
            self.batches.at(cluster, cell),
        )
    }

    /// Adds the counted cells to `total` and the batch sums to `batches`,
    /// and zeroes them (exact: integers).
    fn drain(&mut self, total: &mut [u64], batches: &mut BatchSums) {
        for &cell in &self.touched {
            let range = cell * self.width..(cell + 1) * self.width;
            for (t, c) in total[range.clone()].iter_mut().zip(&mut self.counts[range]) {
                *t += c.widen();
                *c = C::default();
            }
            self.seen[cell] = false;
            self.batches.drain_config(batches, cell);
        }
        self.touched.clear();
    }
}

/// Every pool thread's counts, of the width the rounds need.
pub(crate) enum CellBuffers {
    Narrow(Vec<Mutex<CellCounts<u32>>>),
    Wide(Vec<Mutex<CellCounts<u64>>>),
}

impl CellBuffers {
    pub fn new(width: CountWidth, threads: usize, cells: usize, rows: usize) -> Self {
        fn make<C: Count>(threads: usize, cells: usize, rows: usize) -> Vec<Mutex<CellCounts<C>>> {
            (0..threads.max(1))
                .map(|_| Mutex::new(CellCounts::new(cells, rows)))
                .collect()
        }
        match width {
            CountWidth::Narrow => CellBuffers::Narrow(make(threads, cells, rows)),
            CountWidth::Wide => CellBuffers::Wide(make(threads, cells, rows)),
        }
    }

    /// Adds every thread's counts and batch sums to `total` and `batches`
    /// and zeroes them.
    pub fn drain(&self, total: &mut [u64], batches: &mut BatchSums) {
        match self {
            CellBuffers::Narrow(b) => b.iter().for_each(|c| lock(c).drain(total, batches)),
            CellBuffers::Wide(b) => b.iter().for_each(|c| lock(c).drain(total, batches)),
        }
    }
}
