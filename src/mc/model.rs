//! The one place a study's model is chosen: every job (a run, a shard, a
//! map, the pilot) reaches its kernel through [`Model`], dispatched once
//! per job by [`Plan::with_model`] on the [`ModelPlan`] that
//! [`Plan::new`] decided. The jobs are generic over the model, so nothing
//! above this file asks which model a study has.
//!
//! A new model (a six-rod platform, plain or calibrated) is a variant of
//! [`ModelPlan`], its arm in [`Plan::with_model`], and an implementation
//! of [`Model`]; the engine, the shards, the map and the executor do not
//! change.

use std::sync::atomic::AtomicBool;

use crate::mc::block::BlockResult;
use crate::mc::cells::{BlockCells, CellCounts, MapRows, Mapping};
use crate::mc::kernel::Count;
use crate::mc::plan::{ModelPlan, Plan};
use crate::mc::schedule::Block;
use crate::mc::uncertainty::BatchSums;

/// What a trial is, and how a block of them is evaluated for each job.
pub(crate) trait Model: Sync {
    /// A worker's buffers for the blocks of a job (made once per pool
    /// thread; nothing in them carries over from one block to the next).
    type Scratch: Send;

    fn scratch(&self, plan: &Plan) -> Self::Scratch;

    /// The histogram ranges, `[config][row]`: the pilot, shared by the
    /// current rayon pool's threads (on the calling thread alone for one);
    /// `None` if `cancel` is set before it is done. The same bits for any
    /// number of threads.
    fn pilot(&self, plan: &Plan, threads: usize, cancel: &AtomicBool) -> Option<Vec<(f64, f64)>>;

    /// Evaluates `block` of a run: its moments in the result, its histogram
    /// counts into `counts` (a worker's, laid out like the table's) and its
    /// batch sums into `batches`.
    #[allow(clippy::too_many_arguments)] // the block's pieces, all needed
    fn run_block<C: Count>(
        &self,
        plan: &Plan,
        block: &Block,
        ranges: &[(f64, f64)],
        counts: &mut [C],
        batches: &mut BatchSums,
        scratch: &mut Self::Scratch,
    ) -> BlockResult;

    /// What a map of one configuration holds per cell.
    fn map_rows(&self, plan: &Plan) -> MapRows;

    /// Evaluates `block` of a run for the mapped configuration alone, every
    /// trial into the cell of its target (`counts`: a worker's; `slots`:
    /// per cell `u32::MAX`, and left so).
    fn map_block<C: Count>(
        &self,
        map: &Mapping<'_>,
        block: &Block,
        ranges: &[(f64, f64)],
        counts: &mut CellCounts<C>,
        scratch: &mut Self::Scratch,
        slots: &mut [u32],
    ) -> BlockCells;
}

/// Work generic over the model: [`Plan::with_model`] runs it with the
/// plan's.
pub(crate) trait WithModel {
    type Output;
    fn run<M: Model>(self, plan: &Plan, model: &M) -> Self::Output;
}

impl Plan {
    /// Runs `work` with this plan's model.
    pub(crate) fn with_model<W: WithModel>(&self, work: W) -> W::Output {
        match &self.model {
            ModelPlan::Plain(plain) => work.run(self, plain),
            ModelPlan::Calibrated(cal) => work.run(self, &**cal),
        }
    }
}
