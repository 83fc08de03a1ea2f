//! The Sobol run: a pilot, then rounds of blocks of chunks as a [`Job`] of
//! the round executor (`mc::executor`, the one that runs a run, a shard
//! and a map): a block's sums are integers, so a round's fold is exact,
//! and each merged round is estimated and published. The model's
//! evaluation is chosen once, by [`Plan::with_model`].

use std::ops::Range;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::{SobolError, SobolSetup, SobolSnapshot, SobolSpec, SobolUntil};
use crate::analysis::sobol::{CHUNK, Pilot, SobolSums, estimate, widest};
use crate::mc::RunState;
use crate::mc::engine::Engine;
use crate::mc::executor::{Ended, Flow, Job, execute};
use crate::mc::model::{Model, WithModel};
use crate::mc::pickfreeze::SobolEval;
use crate::mc::plan::Plan;
use crate::mc::schedule::Block;
use crate::mc::shard::ShardSpec;
use crate::study::Study;

/// Chunks of the first round (4096 samples: every batch gets one).
const FIRST_ROUND_CHUNKS: u64 = 16;
/// Blocks per round, and of the last round (nothing follows it that a
/// thread could go on with, so it is cut finer).
const BLOCKS_PER_ROUND: u64 = 16;
const BLOCKS_LAST_ROUND: u64 = 64;

/// The rounds of a run of `samples`: each a list of blocks (ranges of
/// chunks). The first round is 16 chunks, then rounds double up to a 16th
/// of the chunks (at least 16); each is cut into up to 16 near-equal blocks
/// (64 in the last round). The cut depends on `samples` alone.
pub(crate) fn rounds(samples: u64) -> Vec<Vec<Range<u64>>> {
    let chunks = samples.div_ceil(CHUNK as u64);
    let cap = (chunks / 16).max(FIRST_ROUND_CHUNKS);
    let mut ranges = Vec::new();
    let (mut start, mut size) = (0u64, FIRST_ROUND_CHUNKS);
    while start < chunks {
        let n = size.min(chunks - start);
        ranges.push(start..start + n);
        start += n;
        size = (size * 2).min(cap);
    }
    let last = ranges.len().saturating_sub(1);
    ranges
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let most = if k == last {
                BLOCKS_LAST_ROUND
            } else {
                BLOCKS_PER_ROUND
            };
            let len = r.end - r.start;
            let count = len.clamp(1, most);
            (0..count)
                .map(|i| r.start + len * i / count..r.start + len * (i + 1) / count)
                .filter(|b| !b.is_empty())
                .collect()
        })
        .collect()
}

impl Engine {
    /// The Sobol indices of `spec` for `study`: `publish` gets a snapshot
    /// after every round. Stops between blocks when `cancel` is set; the
    /// result is then the rounds merged so far, state `Cancelled`.
    pub fn sobol(
        &self,
        study: &Study,
        spec: &SobolSpec,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&SobolSnapshot) + Send),
    ) -> Result<SobolSnapshot, SobolError> {
        self.sobol_part(study, spec, Part::Whole, cancel, publish)
    }

    /// Shard `shard` of the Sobol run of `spec`: the blocks it owns (every
    /// block whose number, counted through the rounds, is `shard.index`
    /// mod `shard.count`), published as the run's. Its
    /// [`SobolSnapshot::sums`] added to the other shards' are the whole
    /// run's, bit for bit ([`Engine::sobol_merged`]). `spec.until` is
    /// refused: a shard cannot stop by the others' results.
    pub fn sobol_shard(
        &self,
        study: &Study,
        spec: &SobolSpec,
        shard: ShardSpec,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&SobolSnapshot) + Send),
    ) -> Result<SobolSnapshot, SobolError> {
        if spec.until.is_some() {
            return Err(SobolError::ShardUntil);
        }
        self.sobol_part(study, spec, Part::Shard(shard), cancel, publish)
    }

    /// The indices of `spec` from `sums`, the shards' sums added: the
    /// snapshot of the whole run (but its timing).
    pub fn sobol_merged(
        &self,
        study: &Study,
        spec: &SobolSpec,
        sums: SobolSums,
    ) -> Result<SobolSnapshot, SobolError> {
        let cancel = AtomicBool::new(false);
        self.sobol_part(study, spec, Part::Merged(sums), &cancel, &mut |_| {})
    }

    fn sobol_part(
        &self,
        study: &Study,
        spec: &SobolSpec,
        part: Part,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&SobolSnapshot) + Send),
    ) -> Result<SobolSnapshot, SobolError> {
        study.validate()?;
        let start = Instant::now();
        let plan = Plan::new(study);
        let setup = Arc::new(SobolSetup::new(study, &plan, spec)?);
        plan.with_model(SobolRun {
            engine: self,
            setup,
            spec,
            part,
            start,
            cancel,
            publish,
        })
    }
}

/// What of a run is evaluated.
enum Part {
    Whole,
    /// The blocks of one shard.
    Shard(ShardSpec),
    /// Nothing: the shards' sums, merged.
    Merged(SobolSums),
}

/// A Sobol run, for [`Plan::with_model`].
struct SobolRun<'a> {
    engine: &'a Engine,
    setup: Arc<SobolSetup>,
    spec: &'a SobolSpec,
    part: Part,
    start: Instant,
    cancel: &'a AtomicBool,
    publish: &'a mut (dyn FnMut(&SobolSnapshot) + Send),
}

impl WithModel for SobolRun<'_> {
    type Output = Result<SobolSnapshot, SobolError>;

    fn run<M: Model>(self, plan: &Plan, model: &M) -> Self::Output {
        let SobolRun {
            engine,
            setup,
            spec,
            part,
            start,
            cancel,
            publish,
        } = self;
        let eval = model.sobol(plan, &setup, spec.samples);
        let pilot = eval.pilot(&mut eval.buffers());
        let mut number = 0u64;
        let mut blocks: Vec<Vec<Block>> = rounds(spec.samples)
            .into_iter()
            .map(|round| {
                round
                    .into_iter()
                    .filter(|_| {
                        number += 1;
                        match &part {
                            Part::Whole => true,
                            Part::Shard(shard) => {
                                (number - 1) % u64::from(shard.count) == u64::from(shard.index)
                            }
                            Part::Merged(_) => false,
                        }
                    })
                    .map(|units| Block { rep: 0, units })
                    .collect()
            })
            .collect();
        let job = SobolJob {
            eval: &eval,
            pilot,
            responses: setup.rows.len(),
            columns: setup.columns.len(),
        };
        let planned = blocks.len();
        let merged = match part {
            Part::Merged(sums) => {
                let shape = SobolSums::new(job.responses, job.columns);
                if (sums.responses, sums.columns, sums.n.len(), sums.sums.len())
                    != (
                        shape.responses,
                        shape.columns,
                        shape.n.len(),
                        shape.sums.len(),
                    )
                {
                    return Err(SobolError::Shape);
                }
                blocks.clear();
                Some(sums)
            }
            _ => None,
        };
        let mut state = SobolState {
            total: merged.unwrap_or_else(|| SobolSums::new(job.responses, job.columns)),
            last: None,
            setup: Arc::clone(&setup),
            until: spec.until,
            samples: spec.samples,
            rounds: planned,
            start,
            threads: engine.threads(),
            publish,
        };
        let ended = execute(engine.pool(), &job, &mut state, &blocks, cancel)?;
        let mut last = match state.last.take() {
            Some(last) => last,
            // merged sums are every round's; else none was merged
            None if blocks.is_empty() => state.snapshot(&job.pilot, planned, RunState::Done),
            None => state.snapshot(&job.pilot, 0, RunState::Running),
        };
        match ended {
            Ended::Done | Ended::Stopped => {
                last.state = RunState::Done;
                Ok(last)
            }
            Ended::Cancelled => {
                last.state = RunState::Cancelled;
                last.elapsed = state.start.elapsed();
                (state.publish)(&last);
                Ok(last)
            }
        }
    }
}

/// The blocks of a Sobol run.
struct SobolJob<'a, E> {
    eval: &'a E,
    pilot: Pilot,
    responses: usize,
    columns: usize,
}

/// What a Sobol run's merges build.
struct SobolState<'a> {
    /// The rounds merged so far.
    total: SobolSums,
    /// The snapshot of the last merged round.
    last: Option<SobolSnapshot>,
    setup: Arc<SobolSetup>,
    until: Option<f64>,
    samples: u64,
    rounds: usize,
    start: Instant,
    threads: usize,
    publish: &'a mut (dyn FnMut(&SobolSnapshot) + Send),
}

impl SobolState<'_> {
    /// The snapshot of the rounds merged so far (`round` of them).
    fn snapshot(&self, pilot: &Pilot, round: usize, state: RunState) -> SobolSnapshot {
        let indices = estimate(&self.total, &self.setup.columns, pilot);
        let done = self.total.samples() + self.total.left_out;
        let until = self.until.map(|width| {
            let widest = widest(&indices);
            SobolUntil {
                width,
                widest,
                reached: round > 0 && widest <= width,
            }
        });
        SobolSnapshot {
            setup: Arc::clone(&self.setup),
            state,
            round,
            rounds: self.rounds,
            samples_done: done,
            samples_total: self.samples,
            evaluations: done * self.setup.evaluations_per_sample(),
            left_out: self.total.left_out,
            elapsed: self.start.elapsed(),
            threads: self.threads,
            indices,
            until,
            sums: Arc::new(self.total.clone()),
        }
    }
}

impl<'a, E: SobolEval> Job for SobolJob<'a, E> {
    type Scratch = E::Buffers;
    type Output = SobolSums;
    type Round = SobolSums;
    type State = SobolState<'a>;
    type Error = SobolError;

    fn scratch(&self) -> E::Buffers {
        self.eval.buffers()
    }

    fn output_bytes(&self) -> usize {
        SobolSums::new(self.responses, self.columns).sums.len() * std::mem::size_of::<i128>()
    }

    fn run(&self, buffers: &mut E::Buffers, _: usize, block: &Block) -> SobolSums {
        self.eval.block(block.units.clone(), &self.pilot, buffers)
    }

    fn round(&self, _: usize) -> SobolSums {
        SobolSums::new(self.responses, self.columns)
    }

    /// Adds a block's sums to its round's: exact, in any order.
    fn fold(&self, round: &mut SobolSums, _: usize, output: SobolSums) {
        round.add(&output);
    }

    fn merge(
        &self,
        state: &mut SobolState<'a>,
        round: usize,
        folded: SobolSums,
    ) -> Result<Flow, SobolError> {
        state.total.add(&folded);
        let last = round + 1 == state.rounds;
        let mut s = state.snapshot(
            &self.pilot,
            round + 1,
            if last {
                RunState::Done
            } else {
                RunState::Running
            },
        );
        let reached = s.until.is_some_and(|u| u.reached);
        if reached {
            s.state = RunState::Done;
            s.samples_total = s.samples_done;
        }
        state.last = Some(s);
        Ok(if reached { Flow::Stop } else { Flow::Go })
    }

    fn publish(&self, state: &mut SobolState<'a>, _: usize) {
        if let Some(s) = &state.last {
            (state.publish)(s);
        }
    }
}
