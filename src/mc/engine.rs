use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use crate::mc::analyze::{TableAnalysisError, analyze_table_parallel};
use crate::mc::block::{BlockResult, Folded};
use crate::mc::counts::{Buffers, CountWidth, PerThread, lock};
use crate::mc::executor::{Ended, Flow, Job, Lost, execute};
use crate::mc::kernel::Count;
use crate::mc::model::{Model, WithModel};
use crate::mc::pilot::default_ranges;
use crate::mc::plan::Plan;
use crate::mc::schedule::{Block, Cut};
use crate::mc::stats::Moments;
use crate::mc::table::Layout;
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
    /// A block's result never reached the fold loop (it cannot: an error
    /// rather than a panic).
    #[error("a block's result was lost")]
    LostBlock,
}

impl From<Lost> for EngineError {
    fn from(_: Lost) -> EngineError {
        EngineError::LostBlock
    }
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
        plan.with_model(RunStudy {
            engine: self,
            study,
            cancel,
            publish,
            start,
        })
    }

    /// The width of the histogram buffers of a run of `rounds` of
    /// `trials` trials per cluster.
    pub(crate) fn count_width(&self, rounds: &[std::ops::Range<u32>], trials: u32) -> CountWidth {
        match (self.count_width, CountWidth::of(rounds, trials)) {
            (Some(CountWidth::Wide), _) | (_, CountWidth::Wide) => CountWidth::Wide,
            _ => CountWidth::Narrow,
        }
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

/// A run of a study, for [`Plan::with_model`].
struct RunStudy<'a> {
    engine: &'a Engine,
    study: &'a Study,
    cancel: &'a AtomicBool,
    publish: &'a mut (dyn FnMut(&Snapshot) + Send),
    start: Instant,
}

impl WithModel for RunStudy<'_> {
    type Output = Result<Snapshot, EngineError>;

    /// The pilot, then the rounds, until every one is merged, `until` is
    /// reached, or `cancel` is set.
    fn run<M: Model>(self, plan: &Plan, model: &M) -> Self::Output {
        let RunStudy {
            engine,
            study,
            cancel,
            publish,
            start,
        } = self;
        let Cut { rounds, blocks } = Cut::of(plan);
        let layout = plan.layout();
        let width = engine.count_width(&rounds, plan.trials_per_cluster);
        let buffers = engine.buffers(width, layout);
        let threads = engine.threads;
        let pilot = engine.pool.install(|| model.pilot(plan, threads, cancel));
        let mut run = Run {
            study,
            study_arc: Arc::new(study.clone()),
            rounds: rounds.len(),
            clusters_done: rounds.iter().map(|r| r.end).collect(),
            start,
            threads,
            table: Arc::new(StatsTable::with_rows(
                layout.configs,
                layout.replicates,
                plan.responses.clone(),
                layout.responses,
                pilot.clone().unwrap_or_else(|| default_ranges(plan)),
            )),
            trials_done: 0,
            last: None,
            publish,
        };
        let outcome = match &pilot {
            None => Ok(run.finish(RunState::Cancelled)),
            Some(ranges) => {
                let job = RunJob {
                    blocks: RunBlocks {
                        plan,
                        model,
                        ranges,
                        buffers: &buffers,
                    },
                    layout,
                };
                match execute(&engine.pool, &job, &mut run, &blocks, cancel) {
                    Ok(Ended::Done | Ended::Stopped) => Ok(run.finish(RunState::Done)),
                    Ok(Ended::Cancelled) => Ok(run.finish(RunState::Cancelled)),
                    Err(e) => Err(e),
                }
            }
        };
        engine.keep(buffers);
        outcome
    }
}

/// The blocks of a run on model `M`, each counting into its thread's
/// buffer of its round's set: what a run and a shard share.
pub(crate) struct RunBlocks<'a, M> {
    pub plan: &'a Plan,
    pub model: &'a M,
    pub ranges: &'a [(f64, f64)],
    /// Round k counts into set k mod 2.
    pub buffers: &'a [Buffers; 2],
}

impl<M: Model> RunBlocks<'_, M> {
    pub fn scratch(&self) -> M::Scratch {
        self.model.scratch(self.plan)
    }

    /// Runs `block` of round `round`.
    pub fn run(&self, scratch: &mut M::Scratch, round: usize, block: &Block) -> BlockResult {
        match &self.buffers[round % 2] {
            Buffers::Narrow(b) => self.count_into(b, scratch, block),
            Buffers::Wide(b) => self.count_into(b, scratch, block),
        }
    }

    fn count_into<C: Count>(
        &self,
        buffers: &PerThread<C>,
        scratch: &mut M::Scratch,
        block: &Block,
    ) -> BlockResult {
        // one buffer per pool thread: never contended
        let me = rayon::current_thread_index().unwrap_or(0) % buffers.len().max(1);
        let mut counts = lock(&buffers[me]);
        let (counts, batches) = counts.fresh();
        self.model
            .run_block(self.plan, block, self.ranges, counts, batches, scratch)
    }
}

/// Bytes of a block's result for `layout`.
pub(crate) fn result_bytes(layout: Layout) -> usize {
    layout.configs
        * (layout.responses * std::mem::size_of::<Moments>() + std::mem::size_of::<u64>())
}

/// A run's rounds, merged into the table and published.
struct RunJob<'a, M> {
    blocks: RunBlocks<'a, M>,
    layout: Layout,
}

impl<'a, M: Model> Job for RunJob<'a, M> {
    type Scratch = M::Scratch;
    type Output = BlockResult;
    type Round = Folded;
    type State = Run<'a>;
    type Error = EngineError;

    fn scratch(&self) -> M::Scratch {
        self.blocks.scratch()
    }

    fn output_bytes(&self) -> usize {
        result_bytes(self.layout)
    }

    fn run(&self, scratch: &mut M::Scratch, round: usize, block: &Block) -> BlockResult {
        self.blocks.run(scratch, round, block)
    }

    fn round(&self, _: usize) -> Folded {
        Folded::new(self.layout)
    }

    fn fold(&self, round: &mut Folded, _: usize, output: BlockResult) {
        round.fold(self.layout, &output);
    }

    fn merge(&self, run: &mut Run<'a>, round: usize, folded: Folded) -> Result<Flow, EngineError> {
        run.merge(round, &folded, &self.blocks.buffers[round % 2])
    }

    fn publish(&self, run: &mut Run<'a>, _: usize) {
        if let Some(s) = &run.last {
            (run.publish)(s);
        }
    }
}

/// What a run's merges build: the table and its snapshots.
struct Run<'a> {
    study: &'a Study,
    study_arc: Arc<Study>,
    rounds: usize,
    /// Clusters (positions, or a calibrated study's robots) per replicate
    /// done after each round.
    clusters_done: Vec<u32>,
    start: Instant,
    threads: usize,
    /// Shared with the snapshots; copied on write only while a subscriber
    /// still holds an older one.
    table: Arc<StatsTable>,
    trials_done: u64,
    last: Option<Snapshot>,
    publish: &'a mut (dyn FnMut(&Snapshot) + Send),
}

impl Run<'_> {
    /// Merges round `round`, `folded`, into the table: the moments merged
    /// into the table's, the threads' counts added. Then the analysis and
    /// the snapshot; [`Flow::Stop`] when `until` is reached.
    fn merge(
        &mut self,
        round: usize,
        folded: &Folded,
        buffers: &Buffers,
    ) -> Result<Flow, EngineError> {
        // The last snapshot is published already: dropping it here leaves the
        // table unshared unless a subscriber kept a copy.
        self.last = None;
        let table = Arc::make_mut(&mut self.table);
        folded.merge_into(table);
        self.trials_done += folded.trials;
        buffers.drain(&mut table.counts, &mut table.batches);
        let state = if round + 1 == self.rounds {
            RunState::Done
        } else {
            RunState::Running
        };
        let analysis = analyze_table_parallel(self.study, table, self.study.analysis.statistic)?;
        let until = crate::mc::until::status(self.study, table);
        // reached: this round ends the run, and the blocks begun beside it
        // are not part of the result
        let (state, trials_total, flow) = match until {
            Some(u) if u.reached => (RunState::Done, self.trials_done, Flow::Stop),
            _ => (state, self.study.total_trials(), Flow::Go),
        };
        self.last = Some(Snapshot {
            study: Arc::clone(&self.study_arc),
            state,
            round: round + 1,
            rounds: self.rounds,
            clusters_done: self.clusters_done[round],
            trials_done: self.trials_done,
            trials_total,
            elapsed: self.start.elapsed(),
            threads: self.threads,
            table: Arc::clone(&self.table),
            analysis,
            until,
        });
        Ok(flow)
    }

    /// The run's last snapshot: the last round's if `Done`; the last
    /// published one, published again as `Cancelled`; or an empty one if
    /// no round was merged.
    fn finish(self, state: RunState) -> Snapshot {
        match self.last {
            Some(s) if state == RunState::Done => s,
            Some(mut s) => {
                s.state = state;
                s.elapsed = self.start.elapsed();
                (self.publish)(&s);
                s
            }
            None => {
                // cancelled before the first round, or nothing to run
                let s = Snapshot {
                    study: self.study_arc,
                    state,
                    round: 0,
                    rounds: self.rounds,
                    clusters_done: 0,
                    trials_done: 0,
                    trials_total: self.study.total_trials(),
                    elapsed: self.start.elapsed(),
                    threads: self.threads,
                    table: self.table,
                    analysis: Vec::new(),
                    until: None,
                };
                (self.publish)(&s);
                s
            }
        }
    }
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
