//! Runs a study in rounds on a rayon pool and publishes snapshots.
//!
//! Work is cut by the study's positions, samples and replicates alone, never
//! by the thread count or the number of configurations: a round is a range
//! of target positions (one position first, so the first complete snapshot
//! comes at once, then doubling rounds of at least 64k trials per
//! configuration, up to 1/16 of the positions; a small study is a single
//! round; see [`schedule`]), and a
//! round is split into at most sixteen blocks per replicate (64 in the last
//! round, after which there is nothing to go on with), cut at chunks
//! of 256 trials, not only at positions (so two threads are never more than
//! one small block apart, and even a one-position round is shared; the
//! random streams are keyed by chunk, see `sampling`). Each block
//! yields its own moments, folded in block order, so the floating-point
//! result is the same for any number of threads.
//!
//! The threads first share the pilot that fixes the histogram ranges (in
//! pieces of a position and a slice of the configurations; whichever thread
//! finishes the last piece sets the ranges). The rounds
//! are pipelined, not separated by barriers: the threads take blocks in
//! order from one list covering every round; the calling thread is one of
//! them, and between its own blocks it folds the finished blocks of the
//! round being merged, in order, so when the round's last block is in,
//! little is left before it is merged, analysed and published. While round
//! k is the next to merge, threads may work on rounds k and k + 1, no
//! further. Histogram counts are integers and go straight into per-thread
//! buffers (u32, or u64 if a round could reach 2³² trials per
//! configuration), one for even and one for odd rounds (locked once per
//! block, never per sample); the merge of round k drains the buffers of its
//! parity (reads them, and marks them stale: each thread zeroes its own
//! before it counts into it again), which no thread touches again before
//! round k + 2, allowed only once round k is merged. Integer sums do not
//! depend on the order. In the last round the calling thread drains its
//! own buffer as soon as it has no block left, while the others finish
//! theirs, and all threads share the last round's analysis by response.
//! With `reuse_buffers` (the explorer, `bench`) a run's buffers are kept,
//! stale, for the next run of the same shape.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rand_xoshiro::Xoshiro256PlusPlus;

use crate::analysis::{Analysis, AnalysisOptions, FactorialData};
use crate::mc::kernel::{self, CHUNK, Count, Nominal, Scratch};
use crate::mc::plan::Plan;
use crate::mc::sampling::{self, TARGET};
use crate::mc::stats::{BINS, Moments};
use crate::mc::{RunState, Snapshot, StatsTable};
use crate::study::{Statistic, Study};

#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Worker threads; `None` = all cores. Results do not depend on it.
    pub threads: Option<usize>,
    /// Keep this run's worker buffers for the next run of the same shape (the
    /// explorer and `bench`, which run again and again; a single run would
    /// only hold on to the memory).
    pub reuse_buffers: bool,
    /// The width of the workers' histogram buffers, for the tests of both
    /// (`None`, or `Narrow` where that could overflow: the narrowest that
    /// cannot).
    #[doc(hidden)]
    pub count_width: Option<CountWidth>,
}

/// Positions of the pilot that fixes the histogram ranges (replicate 0).
pub const PILOT_POSITIONS: u32 = 4;
/// Trials per pilot position.
pub const PILOT_TRIALS: u32 = 64;
/// Widening of the pilot range on each side, in units of its span.
const PILOT_WIDEN: f64 = 0.55;
/// Blocks per round and replicate.
const BLOCKS_PER_ROUND: u32 = 16;
/// Blocks of the last round per replicate: nothing follows it that a
/// thread could go on with, so it is cut finer.
const BLOCKS_LAST_ROUND: u32 = 64;

/// Least trials per configuration in a round after the first: a round costs
/// a merge, a snapshot and an analysis, which this much work outweighs.
const MIN_ROUND_TRIALS: u32 = 1 << 16;

/// A study of at most this many trials per configuration, all replicates
/// together, runs in one round: every round costs a merge, a snapshot and an
/// analysis (about 0.3 ms with 64 configurations), and such a study is over
/// before a first snapshot would help (in about 8 ms with 64 configurations
/// on two cores; with 2^12 configurations, the most, about 0.5 s).
const ONE_ROUND_TRIALS: u64 = 1 << 14;

/// The rounds: position ranges covering 0..positions. A study of at most
/// `ONE_ROUND_TRIALS` (2^14) trials per configuration (positions × samples ×
/// replicates) is one round. Otherwise the first round is one position (the
/// first complete snapshot at once), then rounds double, each with at least
/// `MIN_ROUND_TRIALS` (2^16) trials per configuration and at most 1/16 of the
/// positions (unless that is less). The schedule never depends on the
/// number of configurations, so a configuration exported on its own (with
/// the same positions, samples and replicates) is merged in the same order.
pub fn schedule(positions: u32, samples: u32, replicates: u32) -> Vec<Range<u32>> {
    let trials = u64::from(positions) * u64::from(samples) * u64::from(replicates);
    if positions > 0 && trials <= ONE_ROUND_TRIALS {
        return std::iter::once(0..positions).collect();
    }
    let least = MIN_ROUND_TRIALS.div_ceil(samples.max(1)).max(1);
    let cap = positions.div_ceil(16).max(least);
    let mut out = Vec::new();
    let (mut start, mut size) = (0u32, 1u32);
    while start < positions {
        let n = size.min(positions - start);
        out.push(start..start + n);
        start += n;
        size = size.saturating_mul(2).clamp(least, cap);
    }
    out
}

/// Chunks of [`CHUNK`] trials per position (the last one may be partial).
pub fn chunks_per_position(samples: u32) -> u64 {
    u64::from(samples).div_ceil(CHUNK as u64).max(1)
}

/// Blocks of one round for one replicate: up to `most` near-equal ranges
/// of work units (unit u is chunk u mod c of position u div c, with c
/// chunks per position; sizes differ by at most one chunk), so no thread
/// waits on a big last block, and a round of a single position is still
/// shared by all threads.
fn blocks(range: &Range<u32>, chunks: u64, most: u32) -> Vec<Range<u64>> {
    let (start, end) = (
        u64::from(range.start) * chunks,
        u64::from(range.end) * chunks,
    );
    let len = end - start;
    let count = len.clamp(1, u64::from(most));
    (0..count)
        .map(|i| start + len * i / count..start + len * (i + 1) / count)
        .filter(|b| !b.is_empty())
        .collect()
}

/// Visits every (chunk, configuration) of the work `units` (see `blocks`)
/// of replicate `rep`, trials `0..trials` per position, `configs` of the
/// plan's, in a fixed order, handing the evaluated chunk to
/// `sink(config, scratch, n, infeasible)`.
pub fn visit(
    plan: &Plan,
    rep: u32,
    units: Range<u64>,
    trials: u32,
    configs: Range<usize>,
    scratch: &mut Scratch,
    mut sink: impl FnMut(usize, &mut Scratch, usize, usize),
) {
    let target_of = |rng: &mut Xoshiro256PlusPlus| {
        sampling::target(
            rng,
            plan.radius_mm,
            plan.z_min_mm,
            plan.z_max_mm,
            plan.wrist_tilt_rad,
        )
    };
    let crn = plan.common_random_numbers;
    // Without common random numbers every configuration has its own target and
    // streams; with them, one set serves all. Allocated per block, not per sample.
    let own = if crn { 0..1 } else { configs.clone() };
    let config_key = |k: usize| (!crn).then(|| plan.config_keys[k]);
    let mut nominals: Vec<Option<Nominal>> = vec![None; own.len()];
    let chunks = chunks_per_position(trials);
    let mut unit = units.start;
    while unit < units.end {
        let pos = (unit / chunks) as u32;
        let first = unit % chunks;
        let last = (units.end - u64::from(pos) * chunks).min(chunks);
        for (k, nominal) in own.clone().zip(nominals.iter_mut()) {
            let mut rng = sampling::stream(plan.seed, rep, pos, TARGET, config_key(k));
            *nominal = Nominal::new(plan, target_of(&mut rng));
        }
        for chunk in first..last {
            let start = chunk as u32 * CHUNK as u32;
            let n = (trials - start).min(CHUNK as u32) as usize;
            for config in configs.clone() {
                let k = if crn { 0 } else { config };
                if config == configs.start || !crn {
                    let key = config_key(k);
                    for (s, source) in plan.sources.iter().enumerate() {
                        let mut rng = sampling::chunk_stream(
                            plan.seed,
                            rep,
                            pos,
                            chunk as u32,
                            source.key,
                            key,
                        );
                        sampling::fill_unit(
                            source.distribution,
                            &mut rng,
                            &mut scratch.draws[s * CHUNK..s * CHUNK + n],
                        );
                    }
                }
                let infeasible = match &nominals[k - own.start] {
                    Some(nominal) => kernel::evaluate(plan, config, nominal, scratch, n),
                    None => {
                        scratch.ok[..n].fill(false);
                        n
                    }
                };
                sink(config, scratch, n, infeasible);
            }
        }
        unit = u64::from(pos) * chunks + last;
    }
}

/// Histogram ranges per `[config][response]` from the pilot: the pilot's
/// [min, max] widened by 0.55 of its span on each side (not 0.5: that puts
/// the pilot's extremes exactly on bin edges, where the last bit of a value
/// decides the bin). This is the sequential form, for the reference; a run
/// spreads the pilot over its threads in pieces: min and max do not depend
/// on the order, so the ranges are the same bits.
pub fn pilot_ranges(plan: &Plan) -> Vec<(f64, f64)> {
    let mut scratch = Scratch::new(plan);
    let mut extremes = None;
    for pos in 0..plan.positions.min(PILOT_POSITIONS) {
        let piece = pilot_piece(plan, pos, 0..plan.configs, &mut scratch);
        absorb_extremes(plan, &mut extremes, &piece, 0);
    }
    pilot_widen(plan, extremes)
}

/// Per [config][response] (min, max) of the feasible values.
type Extremes = (Vec<f64>, Vec<f64>);

/// The pilot is cut into pieces of a position and a slice of the
/// configurations, so the threads, which do not start at the same moment,
/// finish it together.
const PILOT_SLICES: usize = 4;

/// The `configs` slice of the configurations: the `slice`-th of `slices`.
fn config_slice(plan: &Plan, slice: usize, slices: usize) -> Range<usize> {
    plan.configs * slice / slices..plan.configs * (slice + 1) / slices
}

/// The extremes of one pilot position for `configs`, per
/// [config − configs.start][response].
fn pilot_piece(plan: &Plan, pos: u32, configs: Range<usize>, scratch: &mut Scratch) -> Extremes {
    let r = plan.responses.len();
    let mut lo = vec![f64::INFINITY; configs.len() * r];
    let mut hi = vec![f64::NEG_INFINITY; configs.len() * r];
    let trials = plan.samples.min(PILOT_TRIALS);
    let chunks = chunks_per_position(trials);
    let first = configs.start;
    let mut penalty = [0.0; CHUNK];
    visit(
        plan,
        0,
        u64::from(pos) * chunks..u64::from(pos + 1) * chunks,
        trials,
        configs,
        scratch,
        |config, s, n, _| {
            for (p, &ok) in penalty.iter_mut().zip(&s.ok[..n]) {
                *p = if ok { 0.0 } else { f64::INFINITY };
            }
            for ri in 0..r {
                let row = plan.responses[ri].index();
                let i = (config - first) * r + ri;
                (lo[i], hi[i]) = extremes(
                    &s.out[row * CHUNK..row * CHUNK + n],
                    &penalty[..n],
                    (lo[i], hi[i]),
                );
            }
        },
    );
    (lo, hi)
}

/// (min, max) of `start` and those `values` whose `penalty` is 0 (it is
/// +∞ for an infeasible trial, which then counts as +∞ for the min and −∞
/// for the max, or NaN); `f64::min` and `f64::max` pass over a NaN, so a
/// NaN never replaces a bound. In eight independent lanes so that it
/// vectorizes (one running min and max would be a chain of dependent
/// compares), with AVX2 where the CPU has it. Min and max do not depend on
/// the order, so neither the lanes nor the instruction set change a result.
fn extremes(values: &[f64], penalty: &[f64], start: (f64, f64)) -> (f64, f64) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { extremes_avx2(values, penalty, start) };
        }
    }
    extremes_inline(values, penalty, start)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn extremes_avx2(values: &[f64], penalty: &[f64], start: (f64, f64)) -> (f64, f64) {
    extremes_inline(values, penalty, start)
}

#[inline(always)]
fn extremes_inline(values: &[f64], penalty: &[f64], start: (f64, f64)) -> (f64, f64) {
    const LANES: usize = 8;
    let (mut lo, mut hi) = ([start.0; LANES], [start.1; LANES]);
    let (xs, ps) = (values.chunks_exact(LANES), penalty.chunks_exact(LANES));
    let (x_rest, p_rest) = (xs.remainder(), ps.remainder());
    for (x, p) in xs.zip(ps) {
        for j in 0..LANES {
            lo[j] = lo[j].min(x[j] + p[j]);
            hi[j] = hi[j].max(x[j] - p[j]);
        }
    }
    for (j, (&x, &p)) in x_rest.iter().zip(p_rest).enumerate() {
        lo[j] = lo[j].min(x + p);
        hi[j] = hi[j].max(x - p);
    }
    (
        lo.into_iter().fold(start.0, f64::min),
        hi.into_iter().fold(start.1, f64::max),
    )
}

/// Takes `piece`, the extremes of configurations from `first` on, into
/// `all` (min and max: the order does not matter).
fn absorb_extremes(plan: &Plan, all: &mut Option<Extremes>, piece: &Extremes, first: usize) {
    let len = plan.configs * plan.responses.len();
    let (lo, hi) =
        all.get_or_insert_with(|| (vec![f64::INFINITY; len], vec![f64::NEG_INFINITY; len]));
    let at = first * plan.responses.len();
    for (x, y) in lo[at..].iter_mut().zip(&piece.0) {
        *x = x.min(*y);
    }
    for (x, y) in hi[at..].iter_mut().zip(&piece.1) {
        *x = x.max(*y);
    }
}

fn pilot_widen(plan: &Plan, extremes: Option<Extremes>) -> Vec<(f64, f64)> {
    let Some((lo, hi)) = extremes else {
        return vec![(-1.0, 1.0); plan.configs * plan.responses.len()];
    };
    lo.iter()
        .zip(&hi)
        .map(|(&a, &b)| {
            if !(a.is_finite() && b.is_finite()) {
                return (-1.0, 1.0);
            }
            let span = (b - a).max(1e-9 * (1.0 + a.abs().max(b.abs())));
            (a - PILOT_WIDEN * span, b + PILOT_WIDEN * span)
        })
        .collect()
}

struct BlockResult {
    rep: usize,
    moments: Vec<Moments>,
    infeasible: Vec<u64>,
    samples: u64,
}

fn run_block<C: Count>(
    plan: &Plan,
    rep: u32,
    units: Range<u64>,
    ranges: &[(f64, f64)],
    counts: &mut [C],
    scratch: &mut Scratch,
) -> BlockResult {
    let r = plan.responses.len();
    let mut moments = vec![Moments::default(); plan.configs * r];
    let mut infeasible = vec![0u64; plan.configs];
    let mut samples = 0u64;
    let rows: Vec<usize> = plan.responses.iter().map(|x| x.index()).collect();
    let width = r * (BINS + 2);
    visit(
        plan,
        rep,
        units,
        plan.samples,
        0..plan.configs,
        scratch,
        |config, s, n, bad| {
            infeasible[config] += bad as u64;
            samples += n as u64;
            let base = (rep as usize * plan.configs + config) * width;
            kernel::accumulate_all(
                s,
                &rows,
                n,
                bad,
                &mut moments[config * r..(config + 1) * r],
                &mut counts[base..base + width],
                &ranges[config * r..(config + 1) * r],
            );
        },
    );
    BlockResult {
        rep: rep as usize,
        moments,
        infeasible,
        samples,
    }
}

/// Runs `study` to completion or until `cancel` is set, calling `publish`
/// after every round. Returns the last snapshot (state `Done` or `Cancelled`).
pub fn run(
    study: &Study,
    options: &RunOptions,
    cancel: &AtomicBool,
    publish: &mut dyn FnMut(&Snapshot),
) -> Result<Snapshot, String> {
    study
        .validate()
        .map_err(|e| format!("invalid study: {e}"))?;
    run_unchecked(study, options, cancel, publish)
}

/// [`run`] without validating the study first. For tests that need
/// geometry outside the validated range (infeasible samples).
#[doc(hidden)]
pub fn run_unchecked(
    study: &Study,
    options: &RunOptions,
    cancel: &AtomicBool,
    publish: &mut dyn FnMut(&Snapshot),
) -> Result<Snapshot, String> {
    let start = Instant::now();
    let plan = Plan::new(study);
    let threads = options
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    // The calling thread works too: the pool holds the other threads.
    let pool = if threads > 1 {
        Some(helper_pool(threads - 1)?)
    } else {
        None
    };
    let rounds = schedule(plan.positions, plan.samples, plan.replicates);
    // never narrower than the run needs
    let width = match (options.count_width, CountWidth::of(&rounds, plan.samples)) {
        (Some(CountWidth::Wide), _) | (_, CountWidth::Wide) => CountWidth::Wide,
        _ => CountWidth::Narrow,
    };
    let counts_len = plan.replicates as usize * plan.configs * plan.responses.len() * (BINS + 2);
    let work = Work::new(&plan, &rounds, threads, counts_len, width);
    let study_arc = Arc::new(study.clone());
    let lead = |work: &Work, publish: &mut dyn FnMut(&Snapshot)| {
        let mut scratch = Scratch::new(&plan);
        work.pilot(&plan, &mut scratch, cancel);
        // (made while the other threads may still be on the pilot)
        let reps = plan.replicates as usize;
        let mut table = StatsTable::new(plan.configs, reps, plan.responses.clone(), Vec::new());
        let Some(ranges) = work.wait_ranges(cancel) else {
            return work.stopped().map(|state| (state, None));
        };
        table.ranges = ranges.to_vec();
        let mut lead = Lead {
            study,
            study_arc: Arc::clone(&study_arc),
            plan: &plan,
            rounds: &rounds,
            start,
            threads,
            pending: vec![Moments::default(); table.moments.len()],
            pending_infeasible: vec![0; table.infeasible.len()],
            pending_samples: 0,
            cursor: 0,
            staged: false,
            table: Arc::new(table),
            merged: 0,
            samples_done: 0,
            last: None,
        };
        let state = lead.run(work, &ranges, &mut scratch, cancel, publish)?;
        Ok((state, Some(lead)))
    };
    let outcome = match &pool {
        Some(pool) => pool.in_place_scope(|scope| {
            for worker in 1..threads {
                let (work, plan) = (&work, &plan);
                scope.spawn(move |_| work.helper(study, plan, worker, cancel));
            }
            // Stops the helpers however the lead ends (done, cancelled,
            // error, panic).
            let _stop = StopOnDrop {
                work: &work,
                armed: true,
            };
            lead(&work, publish)
        }),
        None => lead(&work, publish),
    };
    let (state, lead) = outcome?;
    let (last, table) = match lead {
        Some(lead) => (lead.last, lead.table),
        None => {
            // stopped before the lead had the ranges: whether a helper
            // happened to finish the pilot does not show (no sample is in)
            let ranges = pilot_widen(&plan, None);
            let reps = plan.replicates as usize;
            let table = StatsTable::new(plan.configs, reps, plan.responses.clone(), ranges);
            (None, Arc::new(table))
        }
    };
    if options.reuse_buffers {
        work.counts.keep();
    }
    match last {
        Some(mut s) if state == RunState::Cancelled => {
            s.state = RunState::Cancelled;
            s.elapsed = start.elapsed();
            publish(&s);
            Ok(s)
        }
        Some(s) => Ok(s),
        None => {
            // cancelled before the first round, or nothing to run
            let s = Snapshot {
                study: study_arc,
                state,
                round: 0,
                rounds: rounds.len(),
                positions_done: 0,
                samples_done: 0,
                samples_total: study.total_samples(),
                elapsed: start.elapsed(),
                threads,
                table,
                analysis: Vec::new(),
            };
            publish(&s);
            Ok(s)
        }
    }
}

/// The pool of `helpers` helper threads, started on first use and kept for
/// the process (the explorer starts a run at every edit; a thread start is
/// a visible part of a short run).
fn helper_pool(helpers: usize) -> Result<Arc<rayon::ThreadPool>, String> {
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = lock(&POOLS);
    if let Some((_, pool)) = pools.iter().find(|(n, _)| *n == helpers) {
        return Ok(Arc::clone(pool));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(helpers)
        .thread_name(|i| format!("deltatol-mc-{}", i + 1))
        .build()
        .map_err(|e| format!("cannot start {helpers} worker threads: {e}"))?;
    let pool = Arc::new(pool);
    pools.push((helpers, Arc::clone(&pool)));
    Ok(pool)
}

/// A block of work: a range of work units (chunks of positions, see
/// [`blocks`]) of one replicate in one round.
struct Item {
    round: usize,
    rep: u32,
    units: Range<u64>,
}

/// Per-thread, per-round-parity histogram counts. A bin of one round
/// counts at most the round's trials per configuration: u32 unless a round
/// has 2³² or more (in u32 both parities together take the memory of one
/// u64 copy, as a single buffer per thread did).
enum Buffers {
    Narrow(Vec<[Mutex<Counts<u32>>; 2]>),
    Wide(Vec<[Mutex<Counts<u64>>; 2]>),
}

/// One thread's counts of one round parity.
struct Counts<C> {
    bins: Vec<C>,
    /// Drained (or left from an earlier run), not yet zeroed: its thread
    /// zeroes it before it counts into it again, in its own cache, so the
    /// drain only reads the other threads' buffers.
    stale: bool,
}

impl<C: Count> Counts<C> {
    /// The bins to count into, zeroed first if stale.
    fn fresh(&mut self) -> &mut [C] {
        if self.stale {
            self.bins.fill(C::default());
            self.stale = false;
        }
        &mut self.bins
    }
}

/// The width of [`Buffers`].
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CountWidth {
    Narrow,
    Wide,
}

impl CountWidth {
    /// The narrowest that cannot overflow for `rounds` of `samples` trials
    /// per position.
    fn of(rounds: &[Range<u32>], samples: u32) -> CountWidth {
        let most = rounds.iter().map(|r| r.end - r.start).max().unwrap_or(0);
        if u64::from(most) * u64::from(samples) <= u64::from(u32::MAX) {
            CountWidth::Narrow
        } else {
            CountWidth::Wide
        }
    }
}

/// The buffers of the last runs, all stale, most recent first, for the next
/// run of the same shape: new ones are a visible part of a short run (on a
/// virtual machine, the page faults of fresh memory), and the explorer
/// starts a run at every edit. Two shapes, for `bench`, which alternates
/// one thread and all threads.
static SPARE_BUFFERS: Mutex<Vec<Buffers>> = Mutex::new(Vec::new());
const SPARE_SHAPES: usize = 2;
/// Buffers bigger than this, all threads and both parities, are not kept
/// (2^12 configurations with nine responses take 76 MB per thread in u32).
const SPARE_BYTES: usize = 32 << 20;

impl Buffers {
    /// Zeroed (or stale) buffers: the spare ones if they have this shape.
    fn new(width: CountWidth, threads: usize, len: usize) -> Buffers {
        fn make<C: Count>(threads: usize, len: usize) -> Vec<[Mutex<Counts<C>>; 2]> {
            let counts = || {
                Mutex::new(Counts {
                    bins: vec![C::default(); len],
                    stale: false,
                })
            };
            (0..threads).map(|_| [counts(), counts()]).collect()
        }
        let mut spare = lock(&SPARE_BUFFERS);
        if let Some(i) = spare
            .iter()
            .position(|b| b.shape() == (width, threads, len))
        {
            return spare.remove(i);
        }
        drop(spare);
        match width {
            CountWidth::Narrow => Buffers::Narrow(make(threads, len)),
            CountWidth::Wide => Buffers::Wide(make(threads, len)),
        }
    }

    /// Keeps these buffers for the next run, stale (a cancelled run leaves
    /// counts in them), unless they are big: then the memory goes back.
    fn keep(self) {
        let (width, threads, len) = self.shape();
        let bytes = match width {
            CountWidth::Narrow => 4,
            CountWidth::Wide => 8,
        } * 2
            * threads
            * len;
        if bytes > SPARE_BYTES {
            return;
        }
        fn stale<C>(b: &[[Mutex<Counts<C>>; 2]]) {
            for c in b.iter().flatten() {
                lock(c).stale = true;
            }
        }
        match &self {
            Buffers::Narrow(b) => stale(b),
            Buffers::Wide(b) => stale(b),
        }
        let mut spare = lock(&SPARE_BUFFERS);
        spare.insert(0, self);
        spare.truncate(SPARE_SHAPES);
    }

    fn shape(&self) -> (CountWidth, usize, usize) {
        fn len<C>(b: &[[Mutex<Counts<C>>; 2]]) -> usize {
            b.first()
                .map_or(0, |per_thread| lock(&per_thread[0]).bins.len())
        }
        match self {
            Buffers::Narrow(b) => (CountWidth::Narrow, b.len(), len(b)),
            Buffers::Wide(b) => (CountWidth::Wide, b.len(), len(b)),
        }
    }

    /// Adds the `parity` buffers of `threads` that are not stale to `total`
    /// and marks them stale (a stale one holds counts drained already, or
    /// none of this run).
    fn drain(&self, threads: Range<usize>, parity: usize, total: &mut [u64]) {
        fn drain<C: Count>(buffers: &[[Mutex<Counts<C>>; 2]], parity: usize, total: &mut [u64]) {
            for per_thread in buffers {
                let mut c = lock(&per_thread[parity]);
                if c.stale {
                    continue;
                }
                for (a, b) in total.iter_mut().zip(&c.bins) {
                    *a += b.widen();
                }
                c.stale = true;
            }
        }
        match self {
            Buffers::Narrow(b) => drain(b.get(threads).unwrap_or_default(), parity, total),
            Buffers::Wide(b) => drain(b.get(threads).unwrap_or_default(), parity, total),
        }
    }
}

/// What the calling thread and the helpers share.
struct Work {
    /// Every block of every round, in merge order.
    items: Vec<Item>,
    /// `items[round_start[k]..round_start[k + 1]]` are round k's blocks.
    round_start: Vec<usize>,
    /// Index of the next item to take. Item 0 (round 0, the first
    /// snapshot) is the calling thread's, so it can publish as soon as it
    /// is done; helpers start at 1.
    next: AtomicUsize,
    /// Pieces of the pilot (positions × configuration slices), their
    /// slices, and the next one to take.
    pilot_pieces: usize,
    pilot_slices: usize,
    pilot_next: AtomicUsize,
    progress: Mutex<Progress>,
    /// Signalled when a block is done (the calling thread waits on it).
    block_done: Condvar,
    /// Signalled when the ranges are set, a round is merged or the run
    /// stops (helpers wait on it).
    released: Condvar,
    /// `[thread][round parity]` histogram counts of the unmerged rounds.
    counts: Buffers,
}

struct Progress {
    /// The pilot pieces done so far, and their extremes.
    pilot_done: usize,
    pilot: Option<Extremes>,
    /// The histogram ranges, set by the thread that finishes the pilot.
    ranges: Option<Arc<Vec<(f64, f64)>>>,
    results: Vec<Option<BlockResult>>,
    /// Blocks done per round.
    done: Vec<usize>,
    /// Rounds merged into the table so far.
    merged: usize,
    stop: bool,
    /// A thread panicked: what it was on never completes.
    failed: bool,
    /// The last round's table once merged: every thread takes responses of
    /// it to analyse, in turn (the helpers have nothing else left to do).
    last_table: Option<Arc<StatsTable>>,
    next_response: usize,
    analyses: Vec<Option<AnalysisResult>>,
}

/// Stops the run when dropped: the lead holds one for the whole scope, and
/// every helper one for its whole life (disarmed when it returns), so a
/// panic on any thread releases the others (the scope then passes the
/// panic on) instead of leaving them waiting for a round that never
/// completes.
struct StopOnDrop<'a> {
    work: &'a Work,
    armed: bool,
}

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        if self.armed {
            let mut g = lock(&self.work.progress);
            g.stop = true;
            g.failed |= std::thread::panicking();
            drop(g);
            self.work.released.notify_all();
            self.work.block_done.notify_all();
        }
    }
}

/// How long the calling thread sleeps between looks at the cancel flag
/// while it waits for blocks.
const CANCEL_POLL: Duration = Duration::from_millis(5);

/// How long a thread spins before it sleeps in a wait (see [`Work::wait`]).
const SPIN: Duration = Duration::from_micros(500);

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Work {
    fn new(
        plan: &Plan,
        rounds: &[Range<u32>],
        threads: usize,
        counts_len: usize,
        width: CountWidth,
    ) -> Work {
        let mut items = Vec::new();
        let mut round_start = vec![0];
        let chunks = chunks_per_position(plan.samples);
        for (round, range) in rounds.iter().enumerate() {
            let most = if round + 1 == rounds.len() {
                BLOCKS_LAST_ROUND
            } else {
                BLOCKS_PER_ROUND
            };
            for rep in 0..plan.replicates {
                for units in blocks(range, chunks, most) {
                    items.push(Item { round, rep, units });
                }
            }
            round_start.push(items.len());
        }
        // (one thread has nobody to finish with)
        let pilot_slices = if threads > 1 {
            PILOT_SLICES.clamp(1, plan.configs.max(1))
        } else {
            1
        };
        let pilot_pieces = plan.positions.min(PILOT_POSITIONS) as usize * pilot_slices;
        Work {
            progress: Mutex::new(Progress {
                pilot_done: 0,
                pilot: None,
                // without pilot positions there is nothing to wait for
                ranges: (pilot_pieces == 0).then(|| Arc::new(pilot_widen(plan, None))),
                results: std::iter::repeat_with(|| None).take(items.len()).collect(),
                done: vec![0; rounds.len()],
                merged: 0,
                stop: false,
                failed: false,
                last_table: None,
                next_response: 0,
                analyses: Vec::new(),
            }),
            items,
            round_start,
            next: AtomicUsize::new(1),
            pilot_pieces,
            pilot_slices,
            pilot_next: AtomicUsize::new(0),
            block_done: Condvar::new(),
            released: Condvar::new(),
            counts: Buffers::new(width, threads, counts_len),
        }
    }

    /// Takes pilot pieces until none is left; the thread that finishes
    /// the last one sets the ranges ([`pilot_ranges`], the same bits).
    fn pilot(&self, plan: &Plan, scratch: &mut Scratch, cancel: &AtomicBool) {
        while !cancel.load(Ordering::Relaxed) {
            let i = self.pilot_next.fetch_add(1, Ordering::Relaxed);
            if i >= self.pilot_pieces {
                break;
            }
            let (pos, slice) = (i / self.pilot_slices, i % self.pilot_slices);
            let configs = config_slice(plan, slice, self.pilot_slices);
            let first = configs.start;
            let piece = pilot_piece(plan, pos as u32, configs, scratch);
            let mut g = lock(&self.progress);
            absorb_extremes(plan, &mut g.pilot, &piece, first);
            g.pilot_done += 1;
            if g.pilot_done == self.pilot_pieces {
                let extremes = g.pilot.take();
                g.ranges = Some(Arc::new(pilot_widen(plan, extremes)));
                drop(g);
                self.released.notify_all();
            }
        }
    }

    /// The histogram ranges once the pilot is done; `None` if the run is
    /// cancelled or stops first.
    fn wait_ranges(&self, cancel: &AtomicBool) -> Option<Arc<Vec<(f64, f64)>>> {
        self.wait(&self.released, SPIN, |g| {
            if let Some(r) = &g.ranges {
                Some(Some(Arc::clone(r)))
            } else {
                (g.stop || cancel.load(Ordering::Relaxed)).then_some(None)
            }
        })
    }

    /// Waits until `ready` gives an answer. It spins for `spin` first (a wait
    /// for another thread's last block is short, and on a virtual machine a
    /// sleeping thread takes tens of microseconds to wake), then sleeps on
    /// `cv`, looking again at least every [`CANCEL_POLL`].
    fn wait<R>(
        &self,
        cv: &Condvar,
        spin: Duration,
        mut ready: impl FnMut(&Progress) -> Option<R>,
    ) -> R {
        let spin_until = Instant::now() + spin;
        let mut g = lock(&self.progress);
        loop {
            if let Some(answer) = ready(&g) {
                return answer;
            }
            if Instant::now() < spin_until {
                drop(g);
                for _ in 0..64 {
                    std::hint::spin_loop();
                }
                std::thread::yield_now();
                g = lock(&self.progress);
            } else {
                g = cv
                    .wait_timeout(g, CANCEL_POLL)
                    .unwrap_or_else(|e| e.into_inner())
                    .0;
            }
        }
    }

    /// How a run that stopped early ends: an error if a thread failed.
    fn stopped(&self) -> Result<RunState, String> {
        if lock(&self.progress).failed {
            Err("a worker thread failed".to_string())
        } else {
            Ok(RunState::Cancelled)
        }
    }

    /// Runs item `i` on thread `worker` and files its result.
    fn run_item(
        &self,
        plan: &Plan,
        worker: usize,
        ranges: &[(f64, f64)],
        i: usize,
        scratch: &mut Scratch,
    ) {
        let item = &self.items[i];
        let (rep, units, parity) = (item.rep, item.units.clone(), item.round % 2);
        let result = match &self.counts {
            Buffers::Narrow(b) => {
                let mut counts = lock(&b[worker][parity]);
                run_block(plan, rep, units, ranges, counts.fresh(), scratch)
            }
            Buffers::Wide(b) => {
                let mut counts = lock(&b[worker][parity]);
                run_block(plan, rep, units, ranges, counts.fresh(), scratch)
            }
        };
        let mut g = lock(&self.progress);
        g.results[i] = Some(result);
        g.done[item.round] += 1;
        drop(g);
        self.block_done.notify_one();
    }

    /// A helper thread: its share of the pilot, then items in order until
    /// none is left or the run stops. An item of round k waits until round
    /// k − 2 is merged (the buffers of its parity are drained then).
    fn helper(&self, study: &Study, plan: &Plan, worker: usize, cancel: &AtomicBool) {
        // a panic anywhere in a helper stops the run (the lead would wait
        // for it otherwise)
        let mut guard = StopOnDrop {
            work: self,
            armed: true,
        };
        self.help(study, plan, worker, cancel);
        guard.armed = false;
    }

    fn help(&self, study: &Study, plan: &Plan, worker: usize, cancel: &AtomicBool) {
        let mut scratch = Scratch::new(plan);
        self.pilot(plan, &mut scratch, cancel);
        let Some(ranges) = self.wait_ranges(cancel) else {
            return;
        };
        loop {
            if cancel.load(Ordering::Relaxed) {
                break;
            }
            let i = self.next.fetch_add(1, Ordering::Relaxed);
            let Some(item) = self.items.get(i) else {
                break;
            };
            {
                let mut g = lock(&self.progress);
                while !g.stop && item.round >= g.merged + 2 {
                    g = self.released.wait(g).unwrap_or_else(|e| e.into_inner());
                }
                if g.stop {
                    break;
                }
            }
            self.run_item(plan, worker, &ranges, i, &mut scratch);
        }
        // No block left: wait for the last round's table and take a share of
        // its analysis (spinning longer: the lead is on its last block).
        if study.factors.is_empty() || cancel.load(Ordering::Relaxed) {
            return;
        }
        let table = self.wait(&self.released, 4 * SPIN, |g| {
            if g.stop {
                Some(None)
            } else {
                g.last_table.as_ref().map(|t| Some(Arc::clone(t)))
            }
        });
        if let Some(table) = table {
            self.analyze_some(study, &table);
        }
    }

    /// Takes responses of the last round's `table` in turn and analyses
    /// them, until none is left.
    fn analyze_some(&self, study: &Study, table: &StatsTable) {
        loop {
            let ri = {
                let mut g = lock(&self.progress);
                let ri = g.next_response;
                if ri >= g.analyses.len() || g.stop {
                    return;
                }
                g.next_response += 1;
                ri
            };
            let a = analyze_response(study, table, ri, study.analysis.statistic);
            lock(&self.progress).analyses[ri] = Some(a);
            self.block_done.notify_one();
        }
    }

    /// The analysis of the last round's `table`, shared by every thread (the
    /// calling thread's side).
    fn analyze_last(
        &self,
        study: &Study,
        table: &Arc<StatsTable>,
    ) -> Result<Vec<Analysis>, String> {
        let r = table.responses.len();
        if study.factors.is_empty() {
            return Ok(Vec::new());
        }
        {
            let mut g = lock(&self.progress);
            g.analyses = std::iter::repeat_with(|| None).take(r).collect();
            g.next_response = 0;
            g.last_table = Some(Arc::clone(table));
        }
        self.released.notify_all();
        self.analyze_some(study, table);
        let done = self.wait(&self.block_done, SPIN, |g| {
            if g.failed || g.stop {
                Some(false)
            } else {
                g.analyses.iter().all(Option::is_some).then_some(true)
            }
        });
        let results = {
            let mut g = lock(&self.progress);
            g.last_table = None;
            std::mem::take(&mut g.analyses)
        };
        if !done {
            return Err("a worker thread failed".to_string());
        }
        collect_analyses(study, results.into_iter().flatten())
    }

    fn round_len(&self, round: usize) -> usize {
        self.round_start[round + 1] - self.round_start[round]
    }

    fn round_done(&self, g: &Progress, round: usize) -> bool {
        g.done[round] == self.round_len(round)
    }

    fn round_complete(&self, round: usize) -> bool {
        self.round_done(&lock(&self.progress), round)
    }

    /// Waits for every block of `round`; false if the run is cancelled
    /// first (unless `cancel` is `None`), or a thread failed or stopped.
    fn wait_round(&self, round: usize, cancel: Option<&AtomicBool>) -> bool {
        self.wait(&self.block_done, SPIN, |g| {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) || g.failed || g.stop {
                Some(false)
            } else {
                self.round_done(g, round).then_some(true)
            }
        })
    }

    /// The results of the done items `from..`, in order, up to the first
    /// that is not done or `end`.
    fn take_done(&self, from: usize, end: usize) -> Vec<BlockResult> {
        let mut g = lock(&self.progress);
        g.results[from..end]
            .iter_mut()
            .map_while(Option::take)
            .collect()
    }

    /// Round `round`'s counts (its parity's buffers) of `threads` are in the
    /// table: lets the helpers run one round further.
    fn release(&self, round: usize) {
        lock(&self.progress).merged = round + 1;
        self.released.notify_all();
    }
}

/// The calling thread's side of a run: it works like a helper, and merges
/// and publishes each round as soon as its last block is in.
struct Lead<'a> {
    study: &'a Study,
    study_arc: Arc<Study>,
    plan: &'a Plan,
    rounds: &'a [Range<u32>],
    start: Instant,
    threads: usize,
    /// The blocks of round `merged` folded so far (items `..cursor`), in
    /// block order: folded between the lead's own blocks, so the merge at
    /// the round's end has little left to do.
    pending: Vec<Moments>,
    pending_infeasible: Vec<u64>,
    pending_samples: u64,
    cursor: usize,
    /// The lead's counts of the last round are in the table (added while
    /// the helpers finish their last blocks): the run ends `Done`, a cancel
    /// notwithstanding, as only blocks in progress are left.
    staged: bool,
    /// Shared with the snapshots; copied on write only while a subscriber
    /// still holds an older one.
    table: Arc<StatsTable>,
    /// Rounds merged (and published) so far.
    merged: usize,
    samples_done: u64,
    last: Option<Snapshot>,
}

impl Lead<'_> {
    /// Works and publishes until every round is merged (`Done`) or the
    /// cancel flag is seen before the last round is staged (`Cancelled`);
    /// an error if a helper failed.
    fn run(
        &mut self,
        work: &Work,
        ranges: &[(f64, f64)],
        scratch: &mut Scratch,
        cancel: &AtomicBool,
        publish: &mut dyn FnMut(&Snapshot),
    ) -> Result<RunState, String> {
        let mut next = Some(0);
        loop {
            while self.merged < self.rounds.len()
                && !self.cancelled(cancel)
                && work.round_complete(self.merged)
            {
                self.merge(work, publish)?;
            }
            if self.merged == self.rounds.len() {
                return Ok(RunState::Done);
            }
            if lock(&work.progress).failed {
                return Err("a worker thread failed".to_string());
            }
            if self.cancelled(cancel) {
                return Ok(RunState::Cancelled);
            }
            let item = next
                .take()
                .unwrap_or_else(|| work.next.fetch_add(1, Ordering::Relaxed));
            let round = work.items.get(item).map(|it| it.round);
            if round.is_none() {
                // nothing left to take: use the wait for the helpers' last
                // blocks
                self.fold(work);
                self.stage(work);
            }
            // Without an item, or with one two rounds ahead, or one past
            // round 0 while round 0 (the first snapshot) is still out:
            // merge the next round first (its blocks are all taken, so they
            // finish).
            let ahead =
                |merged: usize| round.is_none_or(|r| r >= merged + 2 || (merged == 0 && r > 0));
            while ahead(self.merged) && self.merged < self.rounds.len() {
                let cancel = (!self.staged).then_some(cancel);
                if !work.wait_round(self.merged, cancel) {
                    return work.stopped();
                }
                self.merge(work, publish)?;
                if round.is_none() {
                    break;
                }
            }
            if round.is_some() && !cancel.load(Ordering::Relaxed) {
                work.run_item(self.plan, 0, ranges, item, scratch);
                self.fold(work);
            }
        }
    }

    /// The cancel flag is set, and the run is not past [`Lead::stage`].
    fn cancelled(&self, cancel: &AtomicBool) -> bool {
        !self.staged && cancel.load(Ordering::Relaxed)
    }

    /// Folds the done blocks of round `merged` that follow those folded
    /// already into `pending`, in block order.
    fn fold(&mut self, work: &Work) {
        let Some(&end) = work.round_start.get(self.merged + 1) else {
            return;
        };
        let (configs, r) = (self.plan.configs, self.plan.responses.len());
        for res in work.take_done(self.cursor, end) {
            let base = res.rep * configs;
            for (c, m) in res.moments.chunks_exact(r).enumerate() {
                let slot = (base + c) * r;
                for (p, m) in self.pending[slot..slot + r].iter_mut().zip(m) {
                    p.merge(m);
                }
                self.pending_infeasible[base + c] += res.infeasible[c];
            }
            self.pending_samples += res.samples;
            self.cursor += 1;
        }
    }

    /// In the last round, once the lead has no block left: adds its own
    /// counts to the table while the helpers finish their last blocks, so
    /// the merge has only theirs left to add. From here on the table is no
    /// longer the last snapshot's, so the run finishes even if cancelled:
    /// a cancel waits for the blocks in progress anyway, and no other is
    /// left.
    fn stage(&mut self, work: &Work) {
        if self.staged || self.merged + 1 != self.rounds.len() {
            return;
        }
        self.last = None;
        let table = Arc::make_mut(&mut self.table);
        work.counts.drain(0..1, self.merged % 2, &mut table.counts);
        self.staged = true;
    }

    /// Merges round `self.merged` (every block done) into the table and
    /// publishes it.
    fn merge(&mut self, work: &Work, publish: &mut dyn FnMut(&Snapshot)) -> Result<(), String> {
        let round = self.merged;
        self.fold(work);
        // The last snapshot is published already: dropping it here leaves the
        // table unshared unless a subscriber kept a copy.
        self.last = None;
        let table = Arc::make_mut(&mut self.table);
        // (the lead's own are stale if staged)
        work.counts
            .drain(0..self.threads, round % 2, &mut table.counts);
        work.release(round);
        for (m, p) in table.moments.iter_mut().zip(&mut self.pending) {
            m.merge(p);
            *p = Moments::default();
        }
        for (a, p) in table
            .infeasible
            .iter_mut()
            .zip(&mut self.pending_infeasible)
        {
            *a += std::mem::take(p);
        }
        self.samples_done += std::mem::take(&mut self.pending_samples);
        self.merged += 1;
        self.cursor = work.round_start[self.merged];
        let state = if self.merged == self.rounds.len() {
            RunState::Done
        } else {
            RunState::Running
        };
        let analysis = if state == RunState::Done && self.threads > 1 {
            work.analyze_last(self.study, &self.table)?
        } else {
            analyze_table(self.study, table, self.study.analysis.statistic)?
        };
        let snapshot = Snapshot {
            study: Arc::clone(&self.study_arc),
            state,
            round: round + 1,
            rounds: self.rounds.len(),
            positions_done: self.rounds[round].end,
            samples_done: self.samples_done,
            samples_total: self.study.total_samples(),
            elapsed: self.start.elapsed(),
            threads: self.threads,
            table: Arc::clone(&self.table),
            analysis,
        };
        publish(&snapshot);
        self.last = Some(snapshot);
        Ok(())
    }
}

/// The analysis of every response of `table` on `statistic` (what the engine
/// attaches to each snapshot; the TUI calls it off the UI thread when the
/// user switches the statistic). Empty without factors, or while some
/// configuration has no feasible sample yet.
pub fn analyze_table(
    study: &Study,
    table: &StatsTable,
    statistic: Statistic,
) -> Result<Vec<Analysis>, String> {
    let results =
        (0..table.responses.len()).map(|ri| analyze_response(study, table, ri, statistic));
    collect_analyses(study, results)
}

/// The analysis of response `ri` of `table`; `None` while some
/// configuration has no feasible sample yet.
fn analyze_response(
    study: &Study,
    table: &StatsTable,
    ri: usize,
    statistic: Statistic,
) -> AnalysisResult {
    let y = table.observations(ri, statistic);
    if y.iter().flatten().any(|v| !v.is_finite()) {
        return Ok(None);
    }
    let data = FactorialData {
        factors: study.factors.iter().map(|f| f.name.clone()).collect(),
        y,
        blocked: study.monte_carlo.common_random_numbers && table.replicates > 1,
    };
    let options = AnalysisOptions {
        pool_order: study.analysis.pool_order,
        alpha: study.analysis.alpha,
    };
    let design = study
        .design()
        .map_err(|e| format!("analysis of {}: {e}", table.responses[ri]))?;
    let mut a = crate::analysis::analyze_fraction(&data, &design, &options)
        .map_err(|e| format!("analysis of {}: {e}", table.responses[ri]))?;
    a.statistic = statistic.name().to_string();
    Ok(Some(a))
}

/// One response's analysis (see [`analyze_response`]).
type AnalysisResult = Result<Option<Analysis>, String>;

/// Every response's analysis, in order: empty without factors or if some
/// response has none yet; the first error, if any.
fn collect_analyses(
    study: &Study,
    results: impl IntoIterator<Item = AnalysisResult>,
) -> Result<Vec<Analysis>, String> {
    if study.factors.is_empty() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for a in results {
        match a? {
            Some(a) => out.push(a),
            None => return Ok(Vec::new()),
        }
    }
    Ok(out)
}

/// A run on a background thread.
pub struct RunHandle {
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl RunHandle {
    /// Asks the run to stop: the threads finish the blocks they are on, and
    /// the last published snapshot is the result (state `Cancelled`), unless
    /// the run had no block left to start: it then finishes (`Done`).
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

/// Starts `study` on a background thread. `sink` receives every snapshot;
/// the last one has state `Done` or `Cancelled`, or `sink_error` gets the
/// error message.
pub fn spawn(
    study: Study,
    options: RunOptions,
    sink: impl Fn(Snapshot) + Send + 'static,
    sink_error: impl FnOnce(String) + Send + 'static,
) -> RunHandle {
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    let thread = std::thread::Builder::new()
        .name("deltatol-engine".into())
        .spawn(move || {
            let mut publish = |s: &Snapshot| sink(s.clone());
            if let Err(e) = run(&study, &options, &flag, &mut publish) {
                sink_error(e);
            }
        })
        .ok();
    RunHandle { cancel, thread }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extremes_are_those_of_the_valid_values_for_any_length() {
        for n in [0usize, 1, 7, 8, 9, 64, 255] {
            let ok: Vec<bool> = (0..n).map(|i| i % 3 != 1).collect();
            // valid values in [-50, 50] with some NaN; invalid ones far
            // outside, infinite too
            let values: Vec<f64> = (0..n)
                .map(|i| match (ok[i], i % 4) {
                    (true, 0) if i % 5 == 0 => f64::NAN,
                    (true, _) => (i * 37 % 101) as f64 - 50.0,
                    (false, 0) => f64::NEG_INFINITY,
                    (false, 1) => f64::INFINITY,
                    (false, 2) => -1e300,
                    (false, _) => 1e300,
                })
                .collect();
            let penalty: Vec<f64> = ok
                .iter()
                .map(|&k| if k { 0.0 } else { f64::INFINITY })
                .collect();
            let valid = || {
                values
                    .iter()
                    .zip(&ok)
                    .filter(|(x, k)| **k && !x.is_nan())
                    .map(|(x, _)| *x)
            };
            let want = (
                valid().fold(f64::INFINITY, f64::min),
                valid().fold(f64::NEG_INFINITY, f64::max),
            );
            let start = (f64::INFINITY, f64::NEG_INFINITY);
            assert_eq!(extremes(&values, &penalty, start), want, "n = {n}");
            assert_eq!(extremes_inline(&values, &penalty, start), want, "n = {n}");
            // a start bound holds unless a valid value passes it
            let wide = (-1e9, 1e9);
            assert_eq!(extremes(&values, &penalty, wide), wide, "n = {n}");
        }
    }

    #[test]
    fn schedule_covers_all_positions_and_starts_small() {
        for p in [1u32, 2, 7, 15, 100, 1000, 10_000] {
            for samples in [1u32, 100, 1000, 100_000] {
                let s = schedule(p, samples, 1);
                if u64::from(p) * u64::from(samples) <= ONE_ROUND_TRIALS {
                    assert_eq!(
                        s,
                        std::iter::once(0..p).collect::<Vec<_>>(),
                        "{p} × {samples}: one round"
                    );
                } else {
                    assert_eq!(
                        s[0],
                        0..1,
                        "{p} × {samples}: the first round is one position"
                    );
                }
                assert_eq!(s.last().map(|r| r.end), Some(p));
                for w in s.windows(2) {
                    assert_eq!(w[0].end, w[1].start);
                }
                assert!(s.len() <= 32, "{p} × {samples}: {} rounds", s.len());
                for r in &s[1..s.len().saturating_sub(1).max(1)] {
                    // every middle round does enough work to outweigh its cost
                    assert!(
                        u64::from(r.end - r.start) * u64::from(samples)
                            >= u64::from(MIN_ROUND_TRIALS)
                            || r.end - r.start >= p.div_ceil(16),
                        "{p} × {samples}: round {r:?}"
                    );
                }
                let chunks = chunks_per_position(samples);
                for r in &s {
                    let b = blocks(r, chunks, BLOCKS_PER_ROUND);
                    assert!(b.len() <= BLOCKS_PER_ROUND as usize);
                    let sizes: Vec<u64> = b.iter().map(|x| x.end - x.start).collect();
                    let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                    assert!(hi - lo <= 1, "unbalanced blocks {sizes:?}");
                    for w in b.windows(2) {
                        assert_eq!(w[0].end, w[1].start);
                    }
                    let units = |p: u32| u64::from(p) * chunks;
                    assert_eq!(b.first().map(|x| x.start), Some(units(r.start)));
                    assert_eq!(b.last().map(|x| x.end), Some(units(r.end)));
                    // a round is shared as widely as its chunks allow
                    let all = units(r.end) - units(r.start);
                    assert_eq!(b.len() as u64, all.min(u64::from(BLOCKS_PER_ROUND)));
                }
            }
        }
        // a worker counts a round in u32 unless a round could reach 2³²
        let width = |p: u32, samples: u32| CountWidth::of(&schedule(p, samples, 1), samples);
        assert_eq!(width(1000, 1000), CountWidth::Narrow);
        assert_eq!(width(10_000_000, 100_000), CountWidth::Wide);
        assert_eq!(width(16, u32::MAX), CountWidth::Narrow);
        assert_eq!(width(17, u32::MAX), CountWidth::Wide);
        // many rounds on big runs, so the explorer keeps moving
        assert!(schedule(10_000, 1000, 1).len() >= 16);
        // a small study is one round
        let small = schedule(15, 1000, 1);
        assert_eq!((small.len(), small.first()), (1, Some(&(0..15))));
        assert_eq!(schedule(17, 1000, 1).len(), 2);
        // replicates count: 15 × 1000 × 2 trials per configuration
        assert_eq!(schedule(15, 1000, 2).first(), Some(&(0..1)));
        assert_eq!(schedule(0, 1000, 1), []);
    }
}
