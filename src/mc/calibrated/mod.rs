//! The robot-major Monte Carlo of a calibrated study (`[calibration]` with
//! a method).
//!
//! **A trial is a robot.** Each robot is drawn once (its geometric errors,
//! endstop offsets and bed tilt keyed by (replicate, robot, source), never
//! by a target), probed at the pattern's points (the probe noise and the
//! carriages' reading errors there from their own streams, keyed by
//! (replicate, robot, source)), and fitted once per configuration
//! ([`crate::calibration::fast::FastFit`]). It is then commanded to its own
//! `positions` targets, keyed by (replicate, robot, position), so robots
//! are independent clusters: at each, the calibrated error (the firmware
//! commands the fitted geometry) and the uncalibrated error (it commands
//! the nominal geometry) of the same robot. Encoder errors are reading
//! errors: drawn per target (and per probe point for the carriages). With
//! all of a robot's targets at hand, the best rigid motion in the bed plane
//! is fitted and removed for `ed` ([`crate::calibration::planar`]), for
//! both errors. With common random numbers every configuration sees the
//! same robots' unit draws and targets, scaled by its own half-widths;
//! without, each configuration's keys hold its own content key.
//!
//! **The engine's rounds and blocks, over robots.** [`crate::mc::plan::Plan`]
//! holds a calibrated study's robots (`monte_carlo.samples`) as the
//! schedule's clusters and its targets per robot (`monte_carlo.positions`)
//! as the trials per cluster, so `schedule` cuts rounds over robots,
//! `round_blocks` cuts them into blocks of work units (a unit is a chunk of
//! 256 targets of one robot), and the engine folds the blocks in block
//! order, exactly as it does positions. A block evaluates the robots whose
//! *first* unit it holds, all their targets (a robot's targets must be
//! together for its rigid-motion fit; every robot has exactly one first
//! unit, so each is evaluated once, by one block). The cut and the fold
//! order therefore depend on the study alone, and the result is the same
//! bits for any thread count.
//!
//! **One table, wider.** The statistics table of a calibrated study keeps
//! [`Rows`] per configuration: the calibrated responses first (what the
//! analysis, the checks and `until` read, as for any study), then the same
//! responses uncalibrated, then the fit's rows, one value per robot: the
//! post-fit probe residual RMS, the fit's iterations, and fitted − true per
//! fitted parameter. A trial at which either the calibrated or the
//! uncalibrated evaluation has no solution is infeasible in both (the same
//! trials in both); a robot whose fit does not converge leaves all its
//! targets out of both, counted infeasible, and only its iteration count in
//! the fit's rows, so the unconverged robots are counted too
//! ([`view::CalibrationSummary::unconverged`]). Shards and state files
//! carry the wider table unchanged.
//!
//! **Uncertainty.** The batch sums ([`crate::mc::uncertainty`]) go by robot
//! index mod 16 instead of position: robots are the independent clusters
//! here (a robot's targets share its errors and its fit), so each batch is
//! an independent sample of robots. The fit's per-robot rows are
//! independent values, one per robot; their uncertainties are the plain
//! ones (s/√n).

pub(crate) mod accumulate;
pub(crate) mod map;
mod pilot;
pub(crate) mod robot;
#[cfg(test)]
mod tests;
pub mod view;

use std::sync::atomic::AtomicBool;

use crate::mc::block::BlockResult;
use crate::mc::cells::{BlockCells, CellCounts, MapRows, Mapping, Robots};
use crate::mc::kernel::Count;
use crate::mc::model::Model;
use crate::mc::plan::Plan;
use crate::mc::schedule::Block;
use crate::mc::simd::{self, Isa, Kernel};
use crate::mc::stats::Moments;
use crate::mc::uncertainty::BatchSums;

pub use crate::mc::plan::calibrated::{CalibratedPlan, Rows};
use robot::{Work, robots_of};

impl Model for CalibratedPlan {
    /// The robots' buffers, for robots of the study's targets.
    type Scratch = Work;

    fn scratch(&self, plan: &Plan) -> Work {
        Work::new(plan, self, plan.trials_per_cluster as usize)
    }

    fn pilot(&self, plan: &Plan, threads: usize, cancel: &AtomicBool) -> Option<Vec<(f64, f64)>> {
        pilot::pilot_ranges(plan, self, threads, cancel)
    }

    fn run_block<C: Count>(
        &self,
        plan: &Plan,
        block: &Block,
        ranges: &[(f64, f64)],
        counts: &mut [C],
        batches: &mut BatchSums,
        work: &mut Work,
    ) -> BlockResult {
        simd::dispatch(CalibratedBlock {
            plan,
            cal: self,
            block,
            ranges,
            counts,
            batches,
            work,
        })
    }

    fn map_rows(&self, plan: &Plan) -> MapRows {
        // wide while it runs: the responses calibrated, then uncalibrated;
        // every target of every robot is a position of its own
        MapRows {
            rows: self.out_rows.clone(),
            responses: plan.responses.repeat(2),
            trials_per_position: 1,
            robots: Some(Robots::Calibrated),
        }
    }

    fn map_block<C: Count>(
        &self,
        map: &Mapping<'_>,
        block: &Block,
        ranges: &[(f64, f64)],
        counts: &mut CellCounts<C>,
        work: &mut Work,
        slots: &mut [u32],
    ) -> BlockCells {
        crate::mc::calibrated::map::block(self, map, block, ranges, counts, work, slots)
    }
}

/// A block of a calibrated plan: its robots, counting into a thread's
/// buffers.
pub(crate) struct CalibratedBlock<'a, C> {
    pub plan: &'a Plan,
    pub cal: &'a CalibratedPlan,
    pub block: &'a Block,
    pub ranges: &'a [(f64, f64)],
    pub counts: &'a mut [C],
    pub batches: &'a mut BatchSums,
    pub work: &'a mut Work,
}

impl<C: Count> Kernel for CalibratedBlock<'_, C> {
    type Output = BlockResult;

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) -> BlockResult {
        let CalibratedBlock {
            plan,
            cal,
            block,
            ranges,
            counts,
            batches,
            work,
        } = self;
        let layout = plan.layout();
        let own = layout.one_replicate();
        let rep = block.rep as usize;
        let mut result = BlockResult {
            rep,
            moments: vec![Moments::default(); own.slots()],
            infeasible: vec![0; plan.configs],
            trials: 0,
        };
        let targets = plan.trials_per_cluster;
        robot::visit(
            plan,
            cal,
            block.rep,
            robots_of(plan, block),
            targets,
            0..plan.configs,
            work,
            |config, robot, work, outcome| {
                result.trials += u64::from(targets);
                let moments = &mut result.moments[own.slots_of(0, config)];
                let counts = &mut counts[layout.counts_of(rep, config)];
                let ranges = &ranges[layout.ranges_of(config)];
                let left_out = accumulate::robot(
                    isa,
                    cal,
                    work,
                    outcome,
                    moments,
                    counts,
                    batches.at(robot, config),
                    ranges,
                );
                result.infeasible[config] += left_out as u64;
            },
        );
        result
    }
}
