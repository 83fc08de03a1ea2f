//! The one executor of the Monte Carlo code: it runs a [`Job`]'s rounds of
//! blocks on a rayon pool, for every kind of job (a run, a shard, a map).
//!
//! A job says how to run a block (on a worker, with the worker's scratch),
//! how to fold a block's result into its round, and how to merge a round
//! (and publish it); the executor owns the rest. Every block of every
//! round (see [`crate::mc::schedule`]) is a task of one
//! `rayon::scope_fifo`, started in fold order by the fold loop, which runs
//! on a thread of the pool. A task sends its block's result over a channel
//! to the fold loop, which folds the results in block order (holding any
//! that come early, [`Window`]) and merges a round as soon as its last
//! block is folded. The cut and the fold order depend on the job alone,
//! not on which thread runs a block or when, so the result is the same
//! bits for any number of threads.
//!
//! Two rounds are in flight: round k + 2 starts once round k is merged, so
//! a thread done with round k + 1's blocks goes on with round k + 2's while
//! the others finish theirs (no thread waits for a round's last block). A
//! job that counts into per-thread buffers keeps two sets, round k into set
//! k mod 2: round k's set is drained by its merge before round k + 2, the
//! next to count into it, starts. The second round starts only after the
//! first is merged, so the first snapshot waits on no block of the second.
//! At most [`BATCH_BYTES`] of results (at least four blocks per thread) are
//! started and not yet folded. A round is published after the next blocks
//! have started, so the threads work while it is.
//!
//! While it waits for a result the fold loop runs blocks itself (those of
//! its tasks no other thread has taken, by `rayon::yield_local`); it blocks
//! on the channel only when there is none. A block that finds `cancel` set
//! is skipped and says so, and the job ends [`Ended::Cancelled`]: the
//! blocks not begun are skipped, those in progress finish before
//! [`execute`] returns. A merge may end the job early ([`Flow::Stop`]:
//! `until` reached). A panic of a block is sent to the fold loop as well,
//! and passed on when the scope is over.

use std::any::Any;
use std::panic::AssertUnwindSafe;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvError, Sender};

use rayon::{ScopeFifo, ThreadPool, Yield};

use crate::mc::counts::lock;
use crate::mc::schedule::Block;
use crate::mc::window::{Ticket, Window};

/// Rounds of blocks, run by [`execute`].
pub(crate) trait Job: Sync {
    /// A worker's buffers, made once per pool thread on its first block.
    type Scratch: Send;
    /// What a block hands to the fold (what it counts stays in its
    /// thread's buffers).
    type Output: Send;
    /// A round's results folded so far.
    type Round: Send;
    /// What the merges build, owned by the fold loop.
    type State: Send;
    type Error: From<Lost> + Send;

    fn scratch(&self) -> Self::Scratch;

    /// Bytes of a block's output, about: the window holds at most
    /// [`BATCH_BYTES`] of them.
    fn output_bytes(&self) -> usize;

    /// Runs `block` of round `round`, on a worker.
    fn run(&self, scratch: &mut Self::Scratch, round: usize, block: &Block) -> Self::Output;

    /// Round `round` with nothing folded yet.
    fn round(&self, round: usize) -> Self::Round;

    /// Folds the output of block `index` of its round; the blocks of a
    /// round come in order, the rounds in order.
    fn fold(&self, round: &mut Self::Round, index: usize, output: Self::Output);

    /// Merges round `round`, every block of it folded, into `state`.
    fn merge(
        &self,
        state: &mut Self::State,
        round: usize,
        folded: Self::Round,
    ) -> Result<Flow, Self::Error>;

    /// Publishes the merged round `round` (after the next blocks started).
    fn publish(&self, state: &mut Self::State, round: usize) {
        let _ = (state, round);
    }
}

/// What a merge asks of the executor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Flow {
    Go,
    /// This round ends the job: it is published, the blocks begun beside
    /// it are not part of the result.
    Stop,
}

/// How a job ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Ended {
    /// Every round merged.
    Done,
    /// A merge said [`Flow::Stop`].
    Stopped,
    /// `cancel` was set: the rounds merged so far are the result.
    Cancelled,
}

/// A block's result never reached the fold loop (it cannot: the loop holds
/// the channel's sender, and a ticket is placed by its own window).
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct Lost;

/// Block results held at once, about, at most: the blocks started and not
/// yet folded are limited to about this many bytes of results, so two
/// rounds of many blocks of a big design do not hold them all.
pub(crate) const BATCH_BYTES: usize = 1 << 20;

/// Runs `job`'s `rounds` of blocks on `pool` until every round is merged,
/// a merge stops it, or `cancel` is set. A panic of a block, a merge or a
/// publish is passed on.
pub(crate) fn execute<J: Job>(
    pool: &ThreadPool,
    job: &J,
    state: &mut J::State,
    rounds: &[Vec<Block>],
    cancel: &AtomicBool,
) -> Result<Ended, J::Error> {
    let threads = pool.current_num_threads().max(1);
    let most = (BATCH_BYTES / job.output_bytes().max(1)).max(4 * threads);
    let (sender, reports) = mpsc::channel();
    let work = Work {
        job,
        cancel,
        stop: AtomicBool::new(false),
        reports: sender,
        scratch: (0..threads).map(|_| Mutex::new(None)).collect(),
    };
    let end = pool.install(|| {
        rayon::scope_fifo(|scope| {
            // however the fold loop ends, the blocks not begun are skipped
            let _stop = StopOnDrop(&work.stop);
            let reports = reports; // moved in: a receiver is not shared
            fold_rounds(scope, &work, state, rounds, most, &reports)
        })
    });
    match end {
        End::Ended(ended) => Ok(ended),
        End::Failed(e) => Err(e),
        End::Panicked(panic) => std::panic::resume_unwind(panic),
    }
}

/// The fold loop: starts the blocks as the window allows, folds their
/// results in block order, and merges and publishes each round as soon as
/// its last block is folded. While it waits for a result it runs blocks of
/// its own.
fn fold_rounds<'s, J: Job>(
    scope: &ScopeFifo<'s>,
    work: &'s Work<'s, J>,
    state: &mut J::State,
    rounds: &'s [Vec<Block>],
    most: usize,
    reports: &Receiver<Report<J::Output>>,
) -> End<J::Error> {
    let job = work.job;
    let mut window = Window::new(rounds, most);
    let mut folding: Option<J::Round> = None;
    loop {
        while let Some((index, output)) = window.next_folded() {
            let round = folding.get_or_insert_with(|| job.round(window.folding()));
            job.fold(round, index, output);
        }
        if let Some(round) = window.round_folded() {
            let folded = folding.take().unwrap_or_else(|| job.round(round));
            match job.merge(state, round, folded) {
                Ok(Flow::Go) => {}
                Ok(Flow::Stop) => {
                    job.publish(state, round);
                    return End::Ended(Ended::Stopped);
                }
                Err(e) => return End::Failed(e),
            }
            // round + 2 may start now: it counts into the buffers just
            // drained; the threads run it while the round is published
            window.next_round();
            start_blocks(&mut window, scope, work);
            job.publish(state, round);
            continue;
        }
        if window.done() {
            return End::Ended(Ended::Done);
        }
        start_blocks(&mut window, scope, work);
        let Ok(Report { ticket, outcome }) = next_report(reports) else {
            return End::Failed(Lost.into());
        };
        match outcome {
            Outcome::Done(output) => {
                if window.arrived(ticket, output).is_err() {
                    return End::Failed(Lost.into());
                }
            }
            Outcome::Skipped => return End::Ended(Ended::Cancelled),
            Outcome::Panicked(panic) => return End::Panicked(panic),
        }
    }
}

/// What every block task of a job shares.
struct Work<'a, J: Job> {
    job: &'a J,
    cancel: &'a AtomicBool,
    /// Set when the fold loop has ended, however it ended: a block not
    /// begun is skipped.
    stop: AtomicBool,
    /// To the fold loop.
    reports: Sender<Report<J::Output>>,
    /// Per pool thread, its scratch once it has run a block.
    scratch: Vec<Mutex<Option<J::Scratch>>>,
}

impl<J: Job> Work<'_, J> {
    /// Runs the block of `ticket` (of round `round`) unless the job is
    /// ending, and reports it to the fold loop.
    fn run(&self, ticket: Ticket, round: usize, block: &Block) {
        let outcome = if self.cancel.load(Ordering::Relaxed) || self.stop.load(Ordering::Relaxed) {
            Outcome::Skipped
        } else {
            let ran = std::panic::catch_unwind(AssertUnwindSafe(|| {
                // one scratch per pool thread: never contended
                let me = rayon::current_thread_index().unwrap_or(0) % self.scratch.len();
                let mut scratch = lock(&self.scratch[me]);
                let scratch = scratch.get_or_insert_with(|| self.job.scratch());
                self.job.run(scratch, round, block)
            }));
            match ran {
                Ok(output) => Outcome::Done(output),
                Err(panic) => Outcome::Panicked(panic),
            }
        };
        // nobody listens once the fold loop has ended: nothing to report then
        let _ = self.reports.send(Report { ticket, outcome });
    }
}

/// A block task's report: its ticket, and how it went.
struct Report<T> {
    ticket: Ticket,
    outcome: Outcome<T>,
}

enum Outcome<T> {
    Done(T),
    /// Not run: `cancel` was set (or the job was ending) when it was to
    /// begin.
    Skipped,
    /// The block panicked; passed on once the scope is over.
    Panicked(Box<dyn Any + Send>),
}

/// How the fold loop ended.
enum End<E> {
    Ended(Ended),
    Failed(E),
    Panicked(Box<dyn Any + Send>),
}

/// Sets the flag when dropped (also when unwinding from a panic).
struct StopOnDrop<'a>(&'a AtomicBool);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// Starts every block the window allows, as tasks of `scope`, in fold
/// order (the scope runs a thread's tasks first in, first out).
fn start_blocks<'s, J: Job>(
    window: &mut Window<'s, J::Output>,
    scope: &ScopeFifo<'s>,
    work: &'s Work<'s, J>,
) {
    while let Some((ticket, round, block)) = window.start() {
        scope.spawn_fifo(move |_| work.run(ticket, round, block));
    }
}

/// The next report. Meanwhile this thread runs blocks the others have not
/// taken; with none left, it waits for one of theirs.
fn next_report<T>(reports: &Receiver<Report<T>>) -> Result<Report<T>, RecvError> {
    loop {
        if let Ok(report) = reports.try_recv() {
            return Ok(report);
        }
        if rayon::yield_local() != Some(Yield::Executed) {
            return reports.recv();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;
    use std::time::Duration;

    /// Rounds of `sizes[k]` blocks, each one work unit, numbered through.
    fn rounds(sizes: &[u64]) -> Vec<Vec<Block>> {
        let mut unit = 0;
        sizes
            .iter()
            .map(|&n| {
                (0..n)
                    .map(|_| {
                        unit += 1;
                        Block {
                            rep: 0,
                            units: unit - 1..unit,
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// A job that records what it folds and merges: its blocks take
    /// unequal times, so they finish out of order.
    #[derive(Default)]
    struct Record {
        stop_at: Option<usize>,
        cancel_at: Option<usize>,
        panic_at: Option<u64>,
        cancel: AtomicBool,
        scratches: AtomicUsize,
    }

    /// Per merged round, its units in fold order (with their indices);
    /// the rounds published.
    #[derive(Default, Debug, PartialEq)]
    struct Seen {
        merged: Vec<(usize, Vec<(usize, u64)>)>,
        published: Vec<usize>,
    }

    impl Job for Record {
        type Scratch = ();
        type Output = u64;
        type Round = Vec<(usize, u64)>;
        type State = Seen;
        type Error = Lost;

        fn scratch(&self) {
            self.scratches.fetch_add(1, Ordering::Relaxed);
        }

        fn output_bytes(&self) -> usize {
            // a window of at most four blocks per thread
            usize::MAX
        }

        fn run(&self, _: &mut (), _: usize, block: &Block) -> u64 {
            let unit = block.units.start;
            assert_ne!(Some(unit), self.panic_at, "block {unit} panics");
            std::thread::sleep(Duration::from_micros(300 * (unit * 7 % 5)));
            unit
        }

        fn round(&self, _: usize) -> Vec<(usize, u64)> {
            Vec::new()
        }

        fn fold(&self, round: &mut Vec<(usize, u64)>, index: usize, unit: u64) {
            round.push((index, unit));
        }

        fn merge(&self, seen: &mut Seen, round: usize, folded: Self::Round) -> Result<Flow, Lost> {
            seen.merged.push((round, folded));
            if self.cancel_at == Some(round) {
                self.cancel.store(true, Ordering::Relaxed);
            }
            Ok(if self.stop_at == Some(round) {
                Flow::Stop
            } else {
                Flow::Go
            })
        }

        fn publish(&self, seen: &mut Seen, round: usize) {
            seen.published.push(round);
        }
    }

    fn pool(threads: usize) -> ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    fn go(pool: &ThreadPool, job: &Record, blocks: &[Vec<Block>]) -> (Result<Ended, Lost>, Seen) {
        let mut seen = Seen::default();
        let ended = execute(pool, job, &mut seen, blocks, &job.cancel);
        (ended, seen)
    }

    #[test]
    fn every_result_is_folded_in_block_order_on_any_number_of_threads() {
        let blocks = rounds(&[3, 0, 17, 5, 40, 1]);
        let want: Vec<(usize, Vec<(usize, u64)>)> = blocks
            .iter()
            .enumerate()
            .map(|(k, b)| (k, b.iter().map(|b| b.units.start).enumerate().collect()))
            .collect();
        for threads in [1, 2, 4] {
            let job = Record::default();
            let (ended, seen) = go(&pool(threads), &job, &blocks);
            assert_eq!(ended, Ok(Ended::Done), "{threads} threads");
            assert_eq!(seen.merged, want, "{threads} threads");
            assert_eq!(seen.published, (0..blocks.len()).collect::<Vec<_>>());
            // a scratch per thread that ran a block, not per block
            let made = job.scratches.load(Ordering::Relaxed);
            assert!((1..=threads).contains(&made), "{threads} threads: {made}");
        }
        // nothing to run is done at once
        let job = Record::default();
        assert_eq!(go(&pool(2), &job, &[]).0, Ok(Ended::Done));
    }

    #[test]
    fn a_stop_ends_the_job_after_its_round_is_published() {
        let blocks = rounds(&[2, 8, 8, 8, 8]);
        let job = Record {
            stop_at: Some(1),
            ..Record::default()
        };
        let (ended, seen) = go(&pool(2), &job, &blocks);
        assert_eq!(ended, Ok(Ended::Stopped));
        assert_eq!(seen.merged.iter().map(|m| m.0).collect::<Vec<_>>(), [0, 1]);
        assert_eq!(seen.published, [0, 1]);
    }

    #[test]
    fn a_cancel_ends_the_job_with_the_rounds_merged_so_far() {
        let blocks = rounds(&[2, 8, 8, 8, 8, 8]);
        // before the first block: nothing runs
        let job = Record::default();
        job.cancel.store(true, Ordering::Relaxed);
        let (ended, seen) = go(&pool(2), &job, &blocks);
        assert_eq!(ended, Ok(Ended::Cancelled));
        assert_eq!(seen, Seen::default());
        assert_eq!(job.scratches.load(Ordering::Relaxed), 0);
        // while round 1 merges: round 3 never starts, so the job ends
        // before it, and every round merged is whole, in order
        let job = Record {
            cancel_at: Some(1),
            ..Record::default()
        };
        let (ended, seen) = go(&pool(2), &job, &blocks);
        assert_eq!(ended, Ok(Ended::Cancelled));
        let merged: Vec<usize> = seen.merged.iter().map(|m| m.0).collect();
        assert!(merged == [0, 1] || merged == [0, 1, 2], "{merged:?}");
        for (k, units) in &seen.merged {
            assert_eq!(units.len(), blocks[*k].len());
        }
    }

    #[test]
    fn a_panicking_block_is_passed_on_and_the_pool_runs_on() {
        let blocks = rounds(&[2, 8, 8]);
        let pool = pool(2);
        let job = Record {
            panic_at: Some(5),
            ..Record::default()
        };
        let panic = std::panic::catch_unwind(AssertUnwindSafe(|| go(&pool, &job, &blocks)))
            .expect_err("the block's panic is passed on");
        let message = panic.downcast_ref::<String>().cloned().unwrap_or_default();
        assert!(message.contains("block 5 panics"), "{message}");
        let job = Record::default();
        assert_eq!(go(&pool, &job, &blocks).0, Ok(Ended::Done));
    }
}
