//! The position-major models: a trial is a draw of every source at a
//! target position of the delta robot and its wrist. They differ only in
//! how a chunk of trials is evaluated ([`Trials`]): the plain model's is
//! `kernel` (compiled per instruction set by `simd`), the pose model's
//! `crate::mc::pose`. Their visit of a block is `visit`, their pilot
//! `pilot::positions`, their map block `map::plain`; here they are put
//! together as a [`Model`], once for both.

pub(crate) mod map;
pub(crate) mod sobol;

use std::sync::atomic::AtomicBool;

use self::map::MapBlock;
use crate::mc::block::BlockResult;
use crate::mc::cells::{BlockCells, CellCounts, MapRows, Mapping};
use crate::mc::kernel::{self, Aim, Count, Scratch, Trials};
use crate::mc::model::Model;
use crate::mc::pickfreeze::SobolSetup;
use crate::mc::plan::{Plain, Plan};
use crate::mc::schedule::Block;
use crate::mc::simd::{self, Isa, Kernel};
use crate::mc::stats::Moments;
use crate::mc::table::Layout;
use crate::mc::uncertainty::BatchSums;
use crate::mc::visit::visit;

impl Trials for Plain {
    #[inline(always)]
    fn evaluate<I: Isa, A: Aim>(
        &self,
        _isa: I,
        plan: &Plan,
        config: usize,
        aim: &A,
        scratch: &mut Scratch,
        n: usize,
    ) -> usize {
        kernel::evaluate(plan, config, aim, scratch, n)
    }
}

/// Every position-major model (the plain one, the pose model's of
/// `crate::mc::pose`) is a [`Model`] by its chunk's evaluation.
impl<T: Trials> Model for T {
    type Scratch = Scratch;

    fn scratch(&self, plan: &Plan) -> Scratch {
        Scratch::new(plan)
    }

    fn pilot(&self, plan: &Plan, threads: usize, cancel: &AtomicBool) -> Option<Vec<(f64, f64)>> {
        crate::mc::pilot::positions(plan, self, threads, cancel)
    }

    fn run_block<C: Count>(
        &self,
        plan: &Plan,
        block: &Block,
        ranges: &[(f64, f64)],
        counts: &mut [C],
        batches: &mut BatchSums,
        scratch: &mut Scratch,
    ) -> BlockResult {
        simd::dispatch(RunBlock {
            model: self,
            plan,
            block,
            ranges,
            counts,
            batches,
            scratch,
        })
    }

    fn map_rows(&self, plan: &Plan) -> MapRows {
        MapRows {
            rows: plan.responses.iter().map(|r| r.index()).collect(),
            responses: plan.responses.clone(),
            trials_per_position: plan.trials_per_cluster,
            robots: None,
        }
    }

    fn map_block<C: Count>(
        &self,
        map: &Mapping<'_>,
        block: &Block,
        ranges: &[(f64, f64)],
        counts: &mut CellCounts<C>,
        scratch: &mut Scratch,
        slots: &mut [u32],
    ) -> BlockCells {
        simd::dispatch(MapBlock {
            model: self,
            map,
            block,
            ranges,
            counts,
            scratch,
            slots,
        })
    }

    type Sobol<'a>
        = sobol::Job<'a, T>
    where
        T: 'a;

    fn sobol<'a>(
        &'a self,
        plan: &'a Plan,
        setup: &'a SobolSetup,
        samples: u64,
    ) -> sobol::Job<'a, T> {
        sobol::Job::new(self, plan, setup, samples)
    }
}

/// A block of trials, counting into `counts`, a thread's buffer laid out
/// like the table's counts.
pub(crate) struct RunBlock<'a, C, T> {
    pub model: &'a T,
    pub plan: &'a Plan,
    pub block: &'a Block,
    pub ranges: &'a [(f64, f64)],
    pub counts: &'a mut [C],
    /// The thread's batch sums (see [`crate::mc::uncertainty`]).
    pub batches: &'a mut BatchSums,
    pub scratch: &'a mut Scratch,
}

impl<C: Count, T: Trials> Kernel for RunBlock<'_, C, T> {
    type Output = BlockResult;

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) -> BlockResult {
        let RunBlock {
            model,
            plan,
            block,
            ranges,
            counts,
            batches,
            scratch,
        } = self;
        let layout = Layout {
            replicates: plan.replicates as usize,
            configs: plan.configs,
            responses: plan.responses.len(),
        };
        // this block's moments: one replicate's
        let own = Layout {
            replicates: 1,
            ..layout
        };
        let rep = block.rep as usize;
        let mut moments = vec![Moments::default(); own.slots()];
        let mut infeasible = vec![0u64; plan.configs];
        let mut trials = 0u64;
        let rows: Vec<usize> = plan.responses.iter().map(|x| x.index()).collect();
        visit(
            isa,
            model,
            plan,
            block,
            plan.trials_per_cluster,
            0..plan.configs,
            scratch,
            |config, s, n, bad, place| {
                trials += n as u64;
                // plus the trials whose values turned out not to be finite
                let refused = kernel::accumulate_all(
                    isa,
                    s,
                    &rows,
                    n,
                    bad,
                    &mut moments[own.slots_of(0, config)],
                    &mut counts[layout.counts_of(rep, config)],
                    batches.at(place.position, config),
                    &ranges[layout.ranges_of(config)],
                );
                infeasible[config] += (bad + refused) as u64;
            },
        );
        BlockResult {
            rep,
            moments,
            infeasible,
            trials,
        }
    }
}

/// A study whose trials take every path of the plain kernel: a
/// common-mode and a per-chain source, a rail angle (the rail directions
/// per trial), encoders (the wrist responses), the three distributions, and
/// a partial last chunk.
#[cfg(test)]
pub(crate) fn every_path_study() -> crate::study::Study {
    use crate::study::{Distribution, Param, Study, Tolerance};
    let tolerance = |param, half_width, distribution| Tolerance {
        param,
        half_width,
        distribution,
    };
    let mut study = Study {
        tolerances: vec![
            tolerance(Param::LinkLength(None), 0.05, Distribution::Normal),
            tolerance(Param::LinkLength(Some(1)), 0.05, Distribution::Triangular),
            tolerance(Param::RailAngle(1), 0.01, Distribution::Uniform),
        ],
        ..Study::default()
    };
    study.encoders.slider_mm = 0.005;
    study.encoders.wrist_deg = 5.0 / 3600.0;
    study.monte_carlo.samples = 300;
    study
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn avx2_and_the_baseline_give_the_same_bits() {
        let test = "plain::tests::avx2_and_the_baseline_give_the_same_bits";
        let Some(isas) = simd::avx2_against_baseline(test) else {
            return;
        };
        let plan = Plan::new(&every_path_study());
        let layout = plan.layout();
        let ranges = crate::mc::pilot_ranges(&plan);
        let block = Block {
            rep: 0,
            units: 1..5,
        };
        let [baseline, avx2] = isas.map(|isa| {
            let mut counts = vec![0u32; layout.counts_len()];
            let mut batches = BatchSums::new(layout.configs, layout.responses);
            let mut scratch = Scratch::new(&plan);
            let kernel = RunBlock {
                model: &Plain,
                plan: &plan,
                block: &block,
                ranges: &ranges,
                counts: &mut counts,
                batches: &mut batches,
                scratch: &mut scratch,
            };
            (isa.run(kernel), counts, batches)
        });
        assert!(baseline.0.trials > 0 && baseline.1.iter().any(|&c| c > 0));
        assert!(baseline.2.n.iter().any(|&n| n > 0));
        assert_eq!(avx2, baseline);
    }
}
