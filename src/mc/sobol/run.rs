//! The Sobol run: a pilot, then rounds of blocks of chunks on the engine's
//! pool, each round's block sums folded (integers: exact in any order),
//! merged, estimated and published.
//!
//! The job is cut as the round executor wants it: [`SobolJob::run_block`]
//! evaluates a block, [`SobolJob::fold`] adds its sums to the round's,
//! [`SobolJob::merge_round`] adds the round to the run and makes the
//! snapshot. The loop here runs one round at a time, its blocks in batches
//! on the pool.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;

use super::calibrated::{CalibratedBuffers, CalibratedJob};
use super::chunk::{Buffers, Job, PilotChunk, SobolBlock};
use super::{SobolError, SobolSetup, SobolSnapshot, SobolSpec, SobolUntil};
use crate::analysis::sobol::{CHUNK, Pilot, SobolSums, estimate, widest};
use crate::mc::counts::lock;
use crate::mc::engine::Engine;
use crate::mc::plan::Plan;
use crate::mc::{RunState, simd};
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

/// Blocks started together, per thread.
const BLOCKS_PER_THREAD: usize = 4;

/// How a kind of model evaluates Sobol chunks: the plain robot (the run's
/// vectorized kernel) or a calibrated one (a fit per evaluation), chosen
/// once per run from the plan.
trait Evaluator: Sync {
    type Buffers: Send;
    /// A worker's buffers, made once per run.
    fn buffers(&self) -> Self::Buffers;
    /// The pilot's centres and scales.
    fn pilot(&self, buffers: &mut Self::Buffers) -> Pilot;
    /// The sums of a block of chunks.
    fn block(&self, chunks: Range<u64>, pilot: &Pilot, buffers: &mut Self::Buffers) -> SobolSums;
}

impl Evaluator for Job<'_> {
    type Buffers = Buffers;
    fn buffers(&self) -> Buffers {
        Buffers::new(self)
    }
    fn pilot(&self, buffers: &mut Buffers) -> Pilot {
        simd::dispatch(PilotChunk { job: self, buffers })
    }
    fn block(&self, chunks: Range<u64>, pilot: &Pilot, buffers: &mut Buffers) -> SobolSums {
        simd::dispatch(SobolBlock {
            job: self,
            pilot,
            chunks,
            buffers,
        })
    }
}

impl Evaluator for CalibratedJob<'_> {
    type Buffers = CalibratedBuffers;
    fn buffers(&self) -> CalibratedBuffers {
        CalibratedJob::buffers(self)
    }
    fn pilot(&self, buffers: &mut CalibratedBuffers) -> Pilot {
        CalibratedJob::pilot(self, buffers)
    }
    fn block(
        &self,
        chunks: Range<u64>,
        pilot: &Pilot,
        buffers: &mut CalibratedBuffers,
    ) -> SobolSums {
        CalibratedJob::block(self, chunks, pilot, buffers)
    }
}

impl Engine {
    /// The Sobol indices of `spec` for `study`: `publish` gets a snapshot
    /// after every round. Stops between blocks when `cancel` is set; the
    /// result is then the last published snapshot, state `Cancelled`.
    pub fn sobol(
        &self,
        study: &Study,
        spec: &SobolSpec,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&SobolSnapshot) + Send),
    ) -> Result<SobolSnapshot, SobolError> {
        study.validate()?;
        let start = Instant::now();
        let plan = Plan::new(study);
        let setup = Arc::new(SobolSetup::new(study, &plan, spec)?);
        Ok(match plan.calibration.as_deref() {
            None => {
                let platform = plan.wrist.then(|| Plan {
                    wrist: false,
                    ..plan.clone()
                });
                let job = Job {
                    plan: &plan,
                    platform: platform.as_ref(),
                    setup: &setup,
                    samples: spec.samples,
                };
                self.sobol_rounds(&job, &setup, spec, start, cancel, publish)
            }
            Some(cal) => {
                let job = CalibratedJob::new(&plan, cal, &setup, spec.samples);
                self.sobol_rounds(&job, &setup, spec, start, cancel, publish)
            }
        })
    }

    /// The pilot and the rounds of `evaluator` on this engine's pool.
    fn sobol_rounds<E: Evaluator>(
        &self,
        evaluator: &E,
        setup: &Arc<SobolSetup>,
        spec: &SobolSpec,
        start: Instant,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&SobolSnapshot) + Send),
    ) -> SobolSnapshot {
        let threads = self.threads();
        let buffers: Vec<Mutex<E::Buffers>> = (0..threads)
            .map(|_| Mutex::new(evaluator.buffers()))
            .collect();
        let pilot = evaluator.pilot(&mut lock(&buffers[0]));
        let mut run = SobolJob {
            evaluator,
            setup: Arc::clone(setup),
            pilot,
            until: spec.until,
            samples: spec.samples,
            total: SobolSums::new(setup.rows.len(), setup.columns.len()),
            rounds: rounds(spec.samples),
            start,
            threads,
        };
        self.pool().install(|| run.go(&buffers, cancel, publish))
    }
}

/// A Sobol run's state between rounds.
struct SobolJob<'a, E> {
    evaluator: &'a E,
    setup: Arc<SobolSetup>,
    pilot: Pilot,
    until: Option<f64>,
    samples: u64,
    /// The rounds merged so far.
    total: SobolSums,
    rounds: Vec<Vec<Range<u64>>>,
    start: Instant,
    threads: usize,
}

impl<E: Evaluator> SobolJob<'_, E> {
    /// Every round, until the last is merged, `until` is reached or
    /// `cancel` is set.
    fn go(
        &mut self,
        buffers: &[Mutex<E::Buffers>],
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&SobolSnapshot) + Send),
    ) -> SobolSnapshot {
        let mut last = self.snapshot(0, RunState::Running);
        let batch = BLOCKS_PER_THREAD * self.threads;
        for k in 0..self.rounds.len() {
            let mut pending = SobolSums::new(self.total.responses, self.total.columns);
            for blocks in self.rounds[k].chunks(batch) {
                let results: Vec<Option<SobolSums>> = blocks
                    .par_iter()
                    .with_max_len(1)
                    .map(|block| {
                        if cancel.load(Ordering::Relaxed) {
                            return None;
                        }
                        // one buffer per pool thread: never contended
                        let me = rayon::current_thread_index().unwrap_or(0) % buffers.len();
                        Some(self.run_block(block, &mut lock(&buffers[me])))
                    })
                    .collect();
                for result in results {
                    let Some(result) = result else {
                        last.state = RunState::Cancelled;
                        last.elapsed = self.start.elapsed();
                        publish(&last);
                        return last;
                    };
                    Self::fold(&mut pending, &result);
                }
            }
            last = self.merge_round(k, pending);
            publish(&last);
            if last.state == RunState::Done {
                break;
            }
        }
        last
    }

    /// Evaluates the chunks of `block`.
    fn run_block(&self, block: &Range<u64>, buffers: &mut E::Buffers) -> SobolSums {
        self.evaluator.block(block.clone(), &self.pilot, buffers)
    }

    /// Adds a block's sums to its round's: exact, in any order.
    fn fold(pending: &mut SobolSums, block: &SobolSums) {
        pending.add(block);
    }

    /// Adds round `k` to the run and makes its snapshot.
    fn merge_round(&mut self, k: usize, pending: SobolSums) -> SobolSnapshot {
        self.total.add(&pending);
        let state = if k + 1 == self.rounds.len() {
            RunState::Done
        } else {
            RunState::Running
        };
        let mut s = self.snapshot(k + 1, state);
        if s.until.is_some_and(|u| u.reached) {
            s.state = RunState::Done;
            s.samples_total = s.samples_done;
        }
        s
    }

    /// The snapshot of the rounds merged so far.
    fn snapshot(&self, round: usize, state: RunState) -> SobolSnapshot {
        let indices = estimate(&self.total, &self.setup.columns, &self.pilot);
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
            rounds: self.rounds.len(),
            samples_done: done,
            samples_total: self.samples,
            evaluations: done * self.setup.evaluations_per_sample(),
            left_out: self.total.left_out,
            elapsed: self.start.elapsed(),
            threads: self.threads,
            indices,
            until,
        }
    }
}
