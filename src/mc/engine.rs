//! Runs a study in rounds on a rayon pool and publishes snapshots.
//!
//! The pilot fixes the histogram ranges. Then every block of every round
//! (see [`crate::mc::schedule`]) is a job of one `rayon::scope_fifo`, started
//! in fold order by the fold loop, which runs on a thread of the pool. A job
//! counts into its thread's histogram buffer and sends its block's result
//! over a channel to the fold loop, which folds the results in block order
//! (holding any that come early) and merges a round into the table (its
//! threads' histogram counts added), analyses and publishes it as soon as
//! its last block is folded. The cut and the fold order depend on the study
//! alone, not on which thread runs a block or when, so the result is the same
//! bits for any number of threads.
//!
//! Two rounds are in flight: round k + 2 starts once round k is merged, so a
//! thread done with round k + 1's blocks goes on with round k + 2's while the
//! others finish theirs (no thread waits for a round's last block). The two
//! rounds count into two sets of buffers: round k's set is drained by its
//! merge before round k + 2, the next to count into it, starts. The second
//! round starts only after the first is merged, so the first snapshot waits
//! on no block of the second. At most `BATCH_BYTES` of results (at least
//! four blocks per thread) are started and not yet folded.
//!
//! While it waits for a result the fold loop runs blocks itself (those of its
//! jobs no other thread has taken, by `rayon::yield_local`); it blocks on the
//! channel only when there is none. A block that finds `cancel` set is
//! skipped and says so, and the run ends `Cancelled`: the blocks not begun
//! are skipped, those in progress finish before [`Engine::run`] returns. A
//! panic of a block is sent to the fold loop as well, and passed on when the
//! scope is over.
//!
//! An [`Engine`] owns the pool and the spare histogram buffers: the
//! explorer and `bench`, which run again and again, keep one and reuse the
//! buffers (fresh memory costs page faults); a headless run drops it.

use std::any::Any;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvError, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use rayon::{ScopeFifo, Yield};

use crate::mc::analyze::{TableAnalysisError, analyze_table_parallel};
use crate::mc::block::{BlockResult, RunBlock};
use crate::mc::counts::{Buffers, CountWidth, PerThread, lock};
use crate::mc::kernel::{Count, Scratch};
use crate::mc::pilot::{default_ranges, pilot_ranges_parallel};
use crate::mc::plan::Plan;
use crate::mc::schedule::{Block, round_blocks, schedule};
use crate::mc::simd;
use crate::mc::stats::Moments;
use crate::mc::table::Layout;
use crate::mc::window::Window;
use crate::mc::{RunState, Snapshot, StatsTable};
use crate::study::{InvalidStudy, Study};

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("invalid study: {0}")]
    InvalidStudy(#[from] InvalidStudy),
    #[error("cannot start {threads} worker threads: {source}")]
    Threads {
        threads: usize,
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
    #[error("cannot start the engine thread: {0}")]
    Spawn(#[source] std::io::Error),
    #[error(transparent)]
    Analysis(#[from] TableAnalysisError),
    /// A worker or the subscriber panicked (only from [`spawn`]: [`Engine::run`]
    /// passes the panic on).
    #[error("the run failed: {0}")]
    Panicked(String),
    /// A block's result never reached the fold loop (it cannot, while the
    /// loop holds the channel's sender: an error rather than a panic).
    #[error("a block's result was lost")]
    LostBlock,
}

/// Buffers bigger than this, both sets of all threads together, are not
/// kept for the next run (2^12 configurations with nine responses take
/// 38 MB per thread and set in u32).
const SPARE_BYTES: usize = 32 << 20;

/// A pool of worker threads and the histogram buffers of its last run.
pub struct Engine {
    pool: rayon::ThreadPool,
    threads: usize,
    spare: Mutex<Option<[Buffers; 2]>>,
    count_width: Option<CountWidth>,
}

impl Engine {
    /// An engine of `threads` worker threads (`None`: one per core).
    /// Results do not depend on the number.
    pub fn new(threads: Option<usize>) -> Result<Engine, EngineError> {
        let threads = threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            .max(1);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("deltatol-mc-{i}"))
            .build()
            .map_err(|source| EngineError::Threads { threads, source })?;
        Ok(Engine {
            pool,
            threads,
            spare: Mutex::new(None),
            count_width: None,
        })
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The worker pool.
    pub(crate) fn pool(&self) -> &rayon::ThreadPool {
        &self.pool
    }

    /// Histogram buffers of at least `width` (the tests of both widths;
    /// never narrower than a run needs).
    #[doc(hidden)]
    pub fn with_count_width(mut self, width: CountWidth) -> Engine {
        self.count_width = Some(width);
        self
    }

    /// Runs `study` to completion or until `cancel` is set, calling
    /// `publish` after every round. Returns the last snapshot (state `Done`
    /// or `Cancelled`). A panic of a worker or of `publish` is passed on.
    pub fn run(
        &self,
        study: &Study,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&Snapshot) + Send),
    ) -> Result<Snapshot, EngineError> {
        study.validate()?;
        self.run_unchecked(study, cancel, publish)
    }

    /// [`Engine::run`] without validating the study first. For tests that
    /// need geometry outside the validated range (infeasible samples).
    #[doc(hidden)]
    pub fn run_unchecked(
        &self,
        study: &Study,
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&Snapshot) + Send),
    ) -> Result<Snapshot, EngineError> {
        let start = Instant::now();
        let plan = Plan::new(study);
        let rounds = schedule(plan.positions, plan.samples, plan.replicates);
        let layout = Layout {
            replicates: plan.replicates as usize,
            configs: plan.configs,
            responses: plan.rows(),
        };
        let width = match (self.count_width, CountWidth::of(&rounds, plan.samples)) {
            (Some(CountWidth::Wide), _) | (_, CountWidth::Wide) => CountWidth::Wide,
            _ => CountWidth::Narrow,
        };
        let buffers = self.buffers(width, layout);
        let table = StatsTable::with_rows(
            layout.configs,
            layout.replicates,
            plan.responses.clone(),
            layout.responses,
            default_ranges(&plan),
        );
        let run = Run {
            study,
            study_arc: Arc::new(study.clone()),
            plan: &plan,
            rounds: rounds.len(),
            positions_done: rounds.iter().map(|r| r.end).collect(),
            layout,
            batch: batch_len(layout, self.threads),
            start,
            threads: self.threads,
            table: Arc::new(table),
            samples_done: 0,
            last: None,
        };
        let blocks = round_blocks(&rounds, plan.samples, plan.replicates);
        let outcome = self
            .pool
            .install(|| run.go(&blocks, &buffers, cancel, publish));
        self.keep(buffers);
        outcome
    }

    /// Zeroed (or stale) buffers for this run: the spare ones if they have
    /// its shape.
    pub(crate) fn buffers(&self, width: CountWidth, layout: Layout) -> [Buffers; 2] {
        let (len, configs, responses) = (layout.counts_len(), layout.configs, layout.responses);
        let mut spare = lock(&self.spare);
        match spare.take() {
            Some(b) if b[0].shape() == (width, self.threads, len, configs, responses) => b,
            _ => [(); 2].map(|()| Buffers::new(width, self.threads, len, configs, responses)),
        }
    }

    /// Keeps a run's buffers for the next run, stale (a cancelled run leaves
    /// counts in them), unless they are big: then the memory goes back.
    pub(crate) fn keep(&self, buffers: [Buffers; 2]) {
        if 2 * buffers[0].bytes() <= SPARE_BYTES {
            buffers.iter().for_each(Buffers::mark_stale);
            *lock(&self.spare) = Some(buffers);
        }
    }
}

/// One run, on a thread of the pool.
struct Run<'a> {
    study: &'a Study,
    study_arc: Arc<Study>,
    plan: &'a Plan,
    rounds: usize,
    /// Positions per replicate done after each round.
    positions_done: Vec<u32>,
    layout: Layout,
    /// Blocks started and not yet folded, at most (see [`BATCH_BYTES`]).
    batch: usize,
    start: Instant,
    threads: usize,
    /// Shared with the snapshots; copied on write only while a subscriber
    /// still holds an older one.
    table: Arc<StatsTable>,
    samples_done: u64,
    last: Option<Snapshot>,
}

impl Run<'_> {
    /// The pilot, then the rounds, until every one is merged or `cancel`
    /// is set.
    fn go(
        mut self,
        blocks: &[Vec<Block>],
        buffers: &[Buffers; 2],
        cancel: &AtomicBool,
        publish: &mut (dyn FnMut(&Snapshot) + Send),
    ) -> Result<Snapshot, EngineError> {
        let Some(ranges) = pilot_ranges_parallel(self.plan, self.threads, cancel) else {
            return Ok(self.finish(RunState::Cancelled, publish));
        };
        Arc::make_mut(&mut self.table).ranges.clone_from(&ranges);
        let (sender, reports) = mpsc::channel();
        let work = Work {
            plan: self.plan,
            ranges: &ranges,
            buffers,
            cancel,
            stop: AtomicBool::new(false),
            reports: sender,
        };
        let end = rayon::scope_fifo(|scope| {
            // however the fold loop ends, the blocks not begun are skipped
            let _stop = StopOnDrop(&work.stop);
            let reports = reports; // moved in: a receiver is not shared
            self.fold_rounds(scope, &work, blocks, &reports, publish)
        });
        match end {
            End::Done => Ok(self.finish(RunState::Done, publish)),
            End::Cancelled => Ok(self.finish(RunState::Cancelled, publish)),
            End::Failed(e) => Err(e),
            End::Panicked(panic) => std::panic::resume_unwind(panic),
        }
    }

    /// The fold loop: starts the blocks as the window allows, folds their
    /// results in block order, and merges and publishes each round as soon
    /// as its last block is folded. While it waits for a result it runs
    /// blocks of its own.
    fn fold_rounds<'s>(
        &mut self,
        scope: &ScopeFifo<'s>,
        work: &'s Work<'s>,
        blocks: &'s [Vec<Block>],
        reports: &Receiver<Report>,
        publish: &mut (dyn FnMut(&Snapshot) + Send),
    ) -> End {
        let mut window = Window::new(blocks, self.batch);
        let mut pending = Pending::new(self.layout);
        loop {
            while let Some(res) = window.next_folded() {
                pending.fold(&res);
            }
            if let Some(round) = window.round_folded() {
                let folded = std::mem::replace(&mut pending, Pending::new(self.layout));
                if let Err(e) = self.merge(round, folded, &work.buffers[round % 2]) {
                    return End::Failed(e);
                }
                if let Some(s) = self
                    .last
                    .as_ref()
                    .filter(|s| s.until.is_some_and(|u| u.reached))
                {
                    // `until` is reached at this round: it ends the run, and
                    // the blocks begun beside it are not part of the result
                    publish(s);
                    return End::Done;
                }
                // round + 2 may start now: it counts into the buffers just
                // drained; the threads run it while the snapshot is published
                window.next_round();
                start_blocks(&mut window, scope, work);
                if let Some(s) = &self.last {
                    publish(s);
                }
                continue;
            }
            if window.done() {
                return End::Done;
            }
            start_blocks(&mut window, scope, work);
            match next_report(reports) {
                Ok(Report { seq, outcome }) => match outcome {
                    Outcome::Done(res) => window.arrived(seq, res),
                    Outcome::Skipped => return End::Cancelled,
                    Outcome::Panicked(panic) => return End::Panicked(panic),
                },
                Err(RecvError) => return End::Failed(EngineError::LostBlock),
            }
        }
    }

    /// Merges round `round`, folded into `pending`, into the table: the
    /// moments merged into the table's, the threads' counts added. Then the
    /// analysis and the snapshot.
    fn merge(
        &mut self,
        round: usize,
        pending: Pending,
        buffers: &Buffers,
    ) -> Result<(), EngineError> {
        // The last snapshot is published already: dropping it here leaves the
        // table unshared unless a subscriber kept a copy.
        self.last = None;
        let table = Arc::make_mut(&mut self.table);
        pending.merge_into(table);
        self.samples_done += pending.samples;
        buffers.drain(&mut table.counts, &mut table.batches);
        let state = if round + 1 == self.rounds {
            RunState::Done
        } else {
            RunState::Running
        };
        let analysis = analyze_table_parallel(self.study, table, self.study.analysis.statistic)?;
        let until = crate::mc::until::status(self.study, table);
        // reached: this round ends the run
        let (state, samples_total) = match until {
            Some(u) if u.reached => (RunState::Done, self.samples_done),
            _ => (state, self.study.total_samples()),
        };
        self.last = Some(Snapshot {
            study: Arc::clone(&self.study_arc),
            state,
            round: round + 1,
            rounds: self.rounds,
            positions_done: self.positions_done[round],
            samples_done: self.samples_done,
            samples_total,
            elapsed: self.start.elapsed(),
            threads: self.threads,
            table: Arc::clone(&self.table),
            analysis,
            until,
        });
        Ok(())
    }

    /// The run's last snapshot: the last round's if `Done`; the last
    /// published one, published again as `Cancelled`; or an empty one if
    /// no round was merged.
    fn finish(self, state: RunState, publish: &mut (dyn FnMut(&Snapshot) + Send)) -> Snapshot {
        match self.last {
            Some(s) if state == RunState::Done => s,
            Some(mut s) => {
                s.state = state;
                s.elapsed = self.start.elapsed();
                publish(&s);
                s
            }
            None => {
                // cancelled before the first round, or nothing to run
                let s = Snapshot {
                    study: self.study_arc,
                    state,
                    round: 0,
                    rounds: self.rounds,
                    positions_done: 0,
                    samples_done: 0,
                    samples_total: self.study.total_samples(),
                    elapsed: self.start.elapsed(),
                    threads: self.threads,
                    table: self.table,
                    analysis: Vec::new(),
                    until: None,
                };
                publish(&s);
                s
            }
        }
    }
}

/// A round's blocks folded so far, in block order.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Pending {
    pub layout: Layout,
    pub moments: Vec<Moments>,
    pub infeasible: Vec<u64>,
    pub samples: u64,
}

impl Pending {
    pub fn new(layout: Layout) -> Pending {
        Pending {
            layout,
            moments: vec![Moments::default(); layout.slots()],
            infeasible: vec![0; layout.replicates * layout.configs],
            samples: 0,
        }
    }

    /// Folds the next block in: a Chan merge per slot, so the order is part
    /// of the bits.
    pub fn fold(&mut self, res: &BlockResult) {
        let layout = self.layout;
        let own = Layout {
            replicates: 1,
            ..layout
        };
        for config in 0..layout.configs {
            let slots = layout.slots_of(res.rep, config);
            for (p, m) in self.moments[slots]
                .iter_mut()
                .zip(&res.moments[own.slots_of(0, config)])
            {
                p.merge(m);
            }
            self.infeasible[layout.cell(res.rep, config)] += res.infeasible[config];
        }
        self.samples += res.samples;
    }

    /// Merges the folded round into `table`'s moments and infeasible counts
    /// (rounds are merged in round order: the order is part of the bits).
    pub fn merge_into(&self, table: &mut StatsTable) {
        for (m, p) in table.moments.iter_mut().zip(&self.moments) {
            m.merge(p);
        }
        for (a, p) in table.infeasible.iter_mut().zip(&self.infeasible) {
            *a += p;
        }
    }
}

/// Block results held at once, about, at most: the blocks started and not
/// yet folded are limited to about this many bytes of results, so two
/// rounds of many blocks of a big design do not hold them all.
const BATCH_BYTES: usize = 1 << 20;

/// Blocks started and not yet folded, at most, for `layout` on `threads`
/// threads: at least four per thread.
pub(crate) fn batch_len(layout: Layout, threads: usize) -> usize {
    let bytes = layout.configs
        * (layout.responses * std::mem::size_of::<Moments>() + std::mem::size_of::<u64>());
    (BATCH_BYTES / bytes.max(1)).max(4 * threads)
}

/// What every block job of a run shares.
struct Work<'a> {
    plan: &'a Plan,
    ranges: &'a [(f64, f64)],
    /// Round k counts into set k mod 2.
    buffers: &'a [Buffers; 2],
    cancel: &'a AtomicBool,
    /// Set when the fold loop has ended, however it ended: a block not
    /// begun is skipped.
    stop: AtomicBool,
    /// To the fold loop.
    reports: Sender<Report>,
}

impl Work<'_> {
    /// Runs block number `seq` (of round `round`) unless the run is ending,
    /// and reports it to the fold loop.
    fn run(&self, seq: usize, round: usize, block: &Block) {
        let outcome = if self.cancel.load(Ordering::Relaxed) || self.stop.load(Ordering::Relaxed) {
            Outcome::Skipped
        } else {
            let buffers = &self.buffers[round % 2];
            let ran = std::panic::catch_unwind(AssertUnwindSafe(|| {
                let mut scratch = Scratch::new(self.plan);
                match buffers {
                    Buffers::Narrow(b) => run_block(self.plan, block, self.ranges, b, &mut scratch),
                    Buffers::Wide(b) => run_block(self.plan, block, self.ranges, b, &mut scratch),
                }
            }));
            match ran {
                Ok(res) => Outcome::Done(res),
                Err(panic) => Outcome::Panicked(panic),
            }
        };
        // nobody listens once the fold loop has ended: nothing to report then
        let _ = self.reports.send(Report { seq, outcome });
    }
}

/// A block job's report: its number in fold order, and how it went.
struct Report {
    seq: usize,
    outcome: Outcome,
}

enum Outcome {
    Done(BlockResult),
    /// Not run: `cancel` was set (or the run was ending) when it was to
    /// begin.
    Skipped,
    /// The block panicked; passed on once the scope is over.
    Panicked(Box<dyn Any + Send>),
}

/// How the fold loop ended.
enum End {
    Done,
    Cancelled,
    Failed(EngineError),
    Panicked(Box<dyn Any + Send>),
}

/// Sets the flag when dropped (also when unwinding from a panic).
struct StopOnDrop<'a>(&'a AtomicBool);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// Starts every block the window allows, as jobs of `scope`, in fold order
/// (the scope runs a thread's jobs first in, first out).
fn start_blocks<'s>(window: &mut Window<'s>, scope: &ScopeFifo<'s>, work: &'s Work<'s>) {
    while let Some((seq, round, block)) = window.next_to_start() {
        scope.spawn_fifo(move |_| work.run(seq, round, block));
        window.started();
    }
}

/// The next report. Meanwhile this thread runs blocks the others have not
/// taken; with none left, it waits for one of theirs.
fn next_report(reports: &Receiver<Report>) -> Result<Report, RecvError> {
    loop {
        if let Ok(report) = reports.try_recv() {
            return Ok(report);
        }
        if rayon::yield_local() != Some(Yield::Executed) {
            return reports.recv();
        }
    }
}

/// Runs `block`, counting into the current thread's buffer of `buffers`.
pub(crate) fn run_block<C: Count>(
    plan: &Plan,
    block: &Block,
    ranges: &[(f64, f64)],
    buffers: &PerThread<C>,
    scratch: &mut Scratch,
) -> BlockResult {
    // one buffer per pool thread: never contended
    let me = rayon::current_thread_index().unwrap_or(0) % buffers.len().max(1);
    let mut counts = lock(&buffers[me]);
    let (counts, batches) = counts.fresh();
    // a calibrated study is robot-major (its blocks hold robots)
    if plan.calibration.is_some() {
        return crate::mc::calibrated::run_block(plan, block, ranges, counts, batches);
    }
    simd::dispatch(RunBlock {
        plan,
        block,
        ranges,
        counts,
        batches,
        scratch,
    })
}

/// A run on a background thread.
pub struct RunHandle {
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl RunHandle {
    /// Asks the run to stop: the threads finish the blocks they are on, and
    /// the last published snapshot is the result (state `Cancelled`), unless
    /// every block of the run had started: it then finishes (`Done`).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Waits for the run's thread to end.
    pub fn join(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for RunHandle {
    /// Cancels without waiting: the thread ends after the blocks in progress.
    fn drop(&mut self) {
        self.cancel();
    }
}

/// Starts `study` on a background thread, on `engine`. `sink` receives
/// every snapshot; the last one has state `Done` or `Cancelled`, or
/// `sink_error` gets the error (a panic of the run included).
pub fn spawn(
    engine: Arc<Engine>,
    study: Study,
    sink: impl Fn(Snapshot) + Send + 'static,
    sink_error: impl FnOnce(EngineError) + Send + 'static,
) -> Result<RunHandle, EngineError> {
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    let thread = std::thread::Builder::new()
        .name("deltatol-engine".into())
        .spawn(move || {
            let mut publish = move |s: &Snapshot| sink(s.clone());
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
                engine.run(&study, &flag, &mut publish)
            }));
            match outcome {
                Ok(Ok(_)) => {}
                Ok(Err(e)) => sink_error(e),
                Err(panic) => sink_error(EngineError::Panicked(panic_message(&*panic))),
            }
        })
        .map_err(EngineError::Spawn)?;
    Ok(RunHandle {
        cancel,
        thread: Some(thread),
    })
}

/// The message of a panic payload.
fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "a thread panicked".to_string()
    }
}
