//! The map run: the rounds and blocks of a run, one configuration's trials,
//! each chunk into the cell of its target.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::{Grid, MapError, MapSpec, WorkspaceMap, calibrated};
use crate::mc::RunState;
use crate::mc::block::visit;
use crate::mc::counts::{CountWidth, lock};
use crate::mc::engine::Engine;
use crate::mc::kernel::{self, Count, Scratch};
use crate::mc::pilot::pilot_ranges_parallel;
use crate::mc::plan::Plan;
use crate::mc::schedule::{Block, round_blocks, schedule};
use crate::mc::simd::{self, Isa, Kernel};
use crate::mc::stats::Moments;
use crate::mc::table::Layout;
use crate::mc::uncertainty::{BatchAt, BatchSums};
use crate::study::Study;

impl Engine {
    /// The map of configuration `config` of `study`, cut by `spec`:
    /// `publish` gets it after every round. Stops between blocks when
    /// `cancel` is set; the result is then the last published map, state
    /// `Cancelled`.
    pub fn map(
        &self,
        study: &Study,
        config: usize,
        spec: MapSpec,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&WorkspaceMap) + Send),
    ) -> Result<WorkspaceMap, MapError> {
        study.validate()?;
        spec.validate()?;
        let configs = study.configurations();
        if config >= configs {
            return Err(MapError::NoSuchConfig { config, configs });
        }
        let start = Instant::now();
        let plan = Plan::new(study);
        let grid = Grid::of(study, spec);
        let rounds = schedule(plan.positions, plan.samples, plan.replicates);
        let blocks = round_blocks(&rounds, plan.samples, plan.replicates);
        // a calibrated study's rows: its responses calibrated, then uncalibrated
        let rows: Vec<usize> = match plan.calibration.as_deref() {
            Some(cal) => cal.out_rows.clone(),
            None => plan.responses.iter().map(|r| r.index()).collect(),
        };
        let buffers = CellBuffers::new(
            CountWidth::of(&rounds, plan.samples),
            self.threads(),
            grid.cells(),
            rows.len(),
        );
        let mut map = WorkspaceMap::empty(&plan, config, grid, blocks.len(), self.threads());
        let job = MapJob {
            plan: &plan,
            config,
            grid: &grid,
            batch: batch_len(grid.cells(), rows.len(), self.threads()),
            rows,
        };
        self.pool().install(|| {
            let layout = Layout {
                replicates: plan.replicates as usize,
                configs: plan.configs,
                responses: plan.rows(),
            };
            let Some(ranges) = pilot_ranges_parallel(&plan, self.threads(), cancel) else {
                return Ok(finish(map, start, publish));
            };
            map.ranges = ranges[layout.ranges_of(config)][..job.rows.len()].to_vec();
            for (k, round) in blocks.iter().enumerate() {
                let Some(pending) = job.round(round, &map.ranges, &buffers, cancel) else {
                    return Ok(finish(map, start, publish));
                };
                for (m, p) in map.moments.iter_mut().zip(&pending.moments) {
                    m.merge(p);
                }
                for (a, p) in map.infeasible.iter_mut().zip(&pending.infeasible) {
                    *a += p;
                }
                buffers.drain(&mut map);
                map.samples_done += pending.samples;
                map.round = k + 1;
                map.state = if k + 1 == blocks.len() {
                    RunState::Done
                } else {
                    RunState::Running
                };
                map.elapsed = start.elapsed();
                publish(&calibrated::shown(&map));
            }
            map.state = RunState::Done;
            Ok(calibrated::into_shown(map))
        })
    }
}

/// The map as it is, `Cancelled`, published once more.
fn finish(
    mut map: WorkspaceMap,
    start: Instant,
    publish: &mut (dyn FnMut(&WorkspaceMap) + Send),
) -> WorkspaceMap {
    map.state = RunState::Cancelled;
    map.elapsed = start.elapsed();
    let map = calibrated::into_shown(map);
    publish(&map);
    map
}

/// Block results held at once, about (a batch of blocks is collected, then
/// folded).
const BATCH_BYTES: usize = 1 << 20;

/// Blocks per batch: at least four per thread.
fn batch_len(cells: usize, responses: usize, threads: usize) -> usize {
    let bytes = cells * (responses * std::mem::size_of::<Moments>() + 16);
    (BATCH_BYTES / bytes.max(1)).max(4 * threads)
}

/// What every block of a map run shares.
pub(super) struct MapJob<'a> {
    pub plan: &'a Plan,
    pub config: usize,
    pub grid: &'a Grid,
    /// Kernel rows of the plan's responses (a calibrated study: rows of its
    /// robots' outputs, calibrated then uncalibrated).
    pub rows: Vec<usize>,
    batch: usize,
}

/// A round's blocks folded, in block order.
struct Pending {
    /// `[cell][response]`.
    moments: Vec<Moments>,
    infeasible: Vec<u64>,
    samples: u64,
}

impl MapJob<'_> {
    /// The blocks of one round, in batches, folded in block order; `None`
    /// if `cancel` was set before some block started.
    fn round(
        &self,
        blocks: &[Block],
        ranges: &[(f64, f64)],
        buffers: &CellBuffers,
        cancel: &AtomicBool,
    ) -> Option<Pending> {
        let r = self.rows.len();
        let cells = self.grid.cells();
        let mut pending = Pending {
            moments: vec![Moments::default(); cells * r],
            infeasible: vec![0; cells],
            samples: 0,
        };
        for batch in blocks.chunks(self.batch) {
            let results: Vec<Option<BlockCells>> = batch
                .par_iter()
                .with_max_len(1)
                .map_init(
                    || (Scratch::new(self.plan), vec![u32::MAX; cells]),
                    |(scratch, slots), block| {
                        if cancel.load(Ordering::Relaxed) {
                            return None;
                        }
                        Some(match buffers {
                            CellBuffers::Narrow(b) => self.block(block, ranges, b, scratch, slots),
                            CellBuffers::Wide(b) => self.block(block, ranges, b, scratch, slots),
                        })
                    },
                )
                .collect();
            for res in results {
                let res = res?;
                for (i, &cell) in res.cells.iter().enumerate() {
                    let slots = &mut pending.moments[cell * r..(cell + 1) * r];
                    for (p, m) in slots.iter_mut().zip(&res.moments[i * r..(i + 1) * r]) {
                        p.merge(m);
                    }
                    pending.infeasible[cell] += res.infeasible[i];
                }
                pending.samples += res.samples;
            }
        }
        Some(pending)
    }

    /// One block, counting into the current thread's buffer.
    fn block<C: Count>(
        &self,
        block: &Block,
        ranges: &[(f64, f64)],
        buffers: &[Mutex<CellCounts<C>>],
        scratch: &mut Scratch,
        slots: &mut [u32],
    ) -> BlockCells {
        // one buffer per pool thread: never contended
        let me = rayon::current_thread_index().unwrap_or(0) % buffers.len().max(1);
        let mut counts = lock(&buffers[me]);
        if self.plan.calibration.is_some() {
            return calibrated::block(self, block, ranges, &mut counts, slots);
        }
        simd::dispatch(MapBlock {
            job: self,
            block,
            ranges,
            counts: &mut counts,
            scratch,
            slots,
        })
    }
}

/// What a block yields besides its counts: its cells in the order it
/// first reached them, with their infeasible trials and their moments
/// (`rows` per cell).
pub(super) struct BlockCells {
    pub cells: Vec<usize>,
    pub infeasible: Vec<u64>,
    pub moments: Vec<Moments>,
    rows: usize,
    pub samples: u64,
}

/// One cell's share of a block: its infeasible trials and its moments.
pub(super) struct Entry<'a> {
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
            samples: 0,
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

/// A block of one configuration's trials, each chunk accumulated into the
/// cell of its target.
struct MapBlock<'a, C> {
    job: &'a MapJob<'a>,
    block: &'a Block,
    ranges: &'a [(f64, f64)],
    /// This thread's counts.
    counts: &'a mut CellCounts<C>,
    scratch: &'a mut Scratch,
    /// Per cell, its entry in this block (`u32::MAX`: none); left all
    /// `u32::MAX` again.
    slots: &'a mut [u32],
}

impl<C: Count> Kernel for MapBlock<'_, C> {
    type Output = BlockCells;

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) -> BlockCells {
        let MapBlock {
            job,
            block,
            ranges,
            counts,
            scratch,
            slots,
        } = self;
        let rows = &job.rows[..];
        let mut out = BlockCells::new(rows.len());
        visit(
            isa,
            job.plan,
            block,
            job.plan.samples,
            job.config..job.config + 1,
            scratch,
            |_, s, n, bad, place| {
                out.samples += n as u64;
                let cell = job.grid.locate(place.target.p_mm);
                let e = out.entry(slots, cell);
                let (counts, batch) = counts.of(cell, place.position);
                let refused =
                    kernel::accumulate_all(isa, s, rows, n, bad, e.moments, counts, batch, ranges);
                *e.infeasible += (bad + refused) as u64;
            },
        );
        out.clear(slots);
        out
    }
}

/// One pool thread's histogram counts, `[cell][response][BINS + 2]`, and
/// the cells it counted into since it was last drained: only those are
/// added and zeroed (a round reaches at most its positions' cells).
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
    fn new(cells: usize, rows: usize) -> Self {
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
    pub(super) fn of(&mut self, cell: usize, cluster: u32) -> (&mut [C], BatchAt<'_>) {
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
    fn new(width: CountWidth, threads: usize, cells: usize, rows: usize) -> Self {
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

    /// Adds every thread's counts and batch sums to `map`'s and zeroes them.
    fn drain(&self, map: &mut WorkspaceMap) {
        let (total, batches) = (&mut map.counts, &mut map.batches);
        match self {
            CellBuffers::Narrow(b) => b.iter().for_each(|c| lock(c).drain(total, batches)),
            CellBuffers::Wide(b) => b.iter().for_each(|c| lock(c).drain(total, batches)),
        }
    }
}
