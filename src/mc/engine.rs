//! Runs a study in rounds on a rayon pool and publishes snapshots.
//!
//! Work is cut by the study's positions and samples alone, never by the
//! thread count or the number of configurations: a round is a range of
//! target positions (one position first, so the first complete snapshot
//! comes at once, then doubling rounds of at least 64k trials per
//! configuration, up to 1/16 of the positions; see [`schedule`]), and a
//! round is split into at most sixteen blocks of positions per replicate (so
//! two threads are never more than one small block apart). Each block
//! yields its own moments, merged into the table in block order, so the
//! floating-point result is the same for any number of threads. Histogram
//! counts are integers and go straight into per-thread buffers (locked once
//! per block, never per sample), whose sum is order-independent.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use crate::analysis::{Analysis, AnalysisOptions, FactorialData, analyze};
use crate::mc::kernel::{self, CHUNK, Nominal, Scratch};
use crate::mc::plan::Plan;
use crate::mc::sampling::{self, TARGET};
use crate::mc::stats::{BINS, Moments};
use crate::mc::{RunState, Snapshot, StatsTable};
use crate::study::{Statistic, Study};

#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Worker threads; `None` = all cores. Results do not depend on it.
    pub threads: Option<usize>,
}

/// Positions of the pilot that fixes the histogram ranges (replicate 0).
pub const PILOT_POSITIONS: u32 = 4;
/// Trials per pilot position.
pub const PILOT_TRIALS: u32 = 64;
/// Widening of the pilot range on each side, in units of its span.
const PILOT_WIDEN: f64 = 0.55;
/// Blocks per round and replicate.
const BLOCKS_PER_ROUND: u32 = 16;

/// Least trials per configuration in a round after the first: a round costs
/// a merge, a snapshot and an analysis, which this much work outweighs.
const MIN_ROUND_TRIALS: u32 = 1 << 16;

/// The rounds: position ranges covering 0..positions. The first round is one
/// position (the first complete snapshot at once), then rounds double, each
/// with at least [`MIN_ROUND_TRIALS`] trials per configuration and at most
/// 1/16 of the positions (unless that is less). The schedule depends on
/// positions and samples only, never on the number of configurations, so a
/// configuration exported on its own is merged in the same order.
pub fn schedule(positions: u32, samples: u32) -> Vec<Range<u32>> {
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

/// Blocks of one round for one replicate: up to sixteen near-equal ranges
/// (sizes differ by at most one position), so no thread waits on a big last
/// block.
fn blocks(range: &Range<u32>) -> Vec<Range<u32>> {
    let len = range.end - range.start;
    let count = len.clamp(1, BLOCKS_PER_ROUND);
    (0..count)
        .map(|i| {
            let a = range.start + (u64::from(len) * u64::from(i) / u64::from(count)) as u32;
            let b = range.start + (u64::from(len) * u64::from(i + 1) / u64::from(count)) as u32;
            a..b
        })
        .filter(|b| !b.is_empty())
        .collect()
}

/// Visits every (position, chunk, configuration) of `positions` in
/// replicate `rep`, trials `0..trials`, in a fixed order, handing the
/// evaluated chunk to `sink(config, scratch, n, infeasible)`.
pub fn visit(
    plan: &Plan,
    rep: u32,
    positions: Range<u32>,
    trials: u32,
    scratch: &mut Scratch,
    mut sink: impl FnMut(usize, &mut Scratch, usize, usize),
) {
    let sources = plan.sources.len();
    let target_of = |rng: &mut Xoshiro256PlusPlus| {
        sampling::target(
            rng,
            plan.radius_mm,
            plan.z_min_mm,
            plan.z_max_mm,
            plan.wrist_tilt_rad,
        )
    };
    // Without common random numbers every configuration has its own target and
    // streams; with them, one set serves all. Allocated per block, not per sample.
    let per_config = if plan.common_random_numbers {
        1
    } else {
        plan.configs
    };
    let mut nominals: Vec<Option<Nominal>> = vec![None; per_config];
    let mut streams: Vec<Xoshiro256PlusPlus> = Vec::with_capacity(per_config * sources);
    for pos in positions {
        streams.clear();
        for (k, nominal) in nominals.iter_mut().enumerate() {
            let config = (!plan.common_random_numbers).then(|| plan.config_keys[k]);
            let mut rng = sampling::stream(plan.seed, rep, pos, TARGET, config);
            *nominal = Nominal::new(plan, target_of(&mut rng));
            for s in &plan.sources {
                streams.push(sampling::stream(plan.seed, rep, pos, s.key, config));
            }
        }
        let mut start = 0;
        while start < trials {
            let n = (trials - start).min(CHUNK as u32) as usize;
            for config in 0..plan.configs {
                let k = if plan.common_random_numbers {
                    0
                } else {
                    config
                };
                if config == 0 || !plan.common_random_numbers {
                    for (s, source) in plan.sources.iter().enumerate() {
                        let rng = &mut streams[k * sources + s];
                        sampling::fill_unit(
                            source.distribution,
                            rng,
                            &mut scratch.draws[s * CHUNK..s * CHUNK + n],
                        );
                    }
                }
                let infeasible = match &nominals[k] {
                    Some(nominal) => kernel::evaluate(plan, config, nominal, scratch, n),
                    None => {
                        scratch.ok[..n].fill(false);
                        n
                    }
                };
                sink(config, scratch, n, infeasible);
            }
            start += n as u32;
        }
    }
}

/// Histogram ranges per [config][response] from the pilot: the pilot's
/// [min, max] widened by 0.55 of its span on each side (not 0.5: that puts
/// the pilot's extremes exactly on bin edges, where the last bit of a value
/// decides the bin).
pub fn pilot_ranges(plan: &Plan) -> Vec<(f64, f64)> {
    let r = plan.responses.len();
    let mut lo = vec![f64::INFINITY; plan.configs * r];
    let mut hi = vec![f64::NEG_INFINITY; plan.configs * r];
    let mut scratch = Scratch::new(plan);
    let positions = 0..plan.positions.min(PILOT_POSITIONS);
    let trials = plan.samples.min(PILOT_TRIALS);
    visit(
        plan,
        0,
        positions,
        trials,
        &mut scratch,
        |config, s, n, _| {
            for ri in 0..r {
                let row = plan.responses[ri].index();
                let i = config * r + ri;
                for t in 0..n {
                    if s.ok[t] {
                        let x = s.out[row * CHUNK + t];
                        lo[i] = lo[i].min(x);
                        hi[i] = hi[i].max(x);
                    }
                }
            }
        },
    );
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

fn run_block(
    plan: &Plan,
    rep: u32,
    positions: Range<u32>,
    ranges: &[(f64, f64)],
    counts: &mut [u64],
) -> BlockResult {
    let r = plan.responses.len();
    let mut moments = vec![Moments::default(); plan.configs * r];
    let mut infeasible = vec![0u64; plan.configs];
    let mut samples = 0u64;
    let mut scratch = Scratch::new(plan);
    let rows: Vec<usize> = plan.responses.iter().map(|x| x.index()).collect();
    let width = r * (BINS + 2);
    visit(
        plan,
        rep,
        positions,
        plan.samples,
        &mut scratch,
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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("deltatol-mc-{i}"))
        .build()
        .map_err(|e| format!("cannot start {threads} worker threads: {e}"))?;
    let ranges = pilot_ranges(&plan);
    let r = plan.responses.len();
    let reps = plan.replicates as usize;
    let mut table = StatsTable::new(plan.configs, reps, plan.responses.clone(), ranges);
    let counts_len = table.counts.len();
    let thread_counts: Vec<Mutex<Vec<u64>>> = (0..threads)
        .map(|_| Mutex::new(vec![0; counts_len]))
        .collect();
    let study_arc = Arc::new(study.clone());
    let rounds = schedule(plan.positions, plan.samples);
    let samples_total = study.total_samples();
    let mut samples_done = 0u64;
    let mut state = RunState::Running;
    let mut last: Option<Snapshot> = None;
    for (round, range) in rounds.iter().enumerate() {
        if cancel.load(Ordering::Relaxed) {
            state = RunState::Cancelled;
            break;
        }
        let items: Vec<(u32, Range<u32>)> = (0..plan.replicates)
            .flat_map(|rep| blocks(range).into_iter().map(move |b| (rep, b)))
            .collect();
        let ranges = &table.ranges;
        let results: Vec<BlockResult> = pool.install(|| {
            items
                .par_iter()
                .map(|(rep, b)| {
                    let tid = rayon::current_thread_index().unwrap_or(0) % threads;
                    let mut counts = thread_counts[tid].lock().unwrap_or_else(|e| e.into_inner());
                    run_block(&plan, *rep, b.clone(), ranges, &mut counts)
                })
                .collect()
        });
        for res in &results {
            for c in 0..plan.configs {
                for ri in 0..r {
                    let slot = table.slot(res.rep, c, ri);
                    table.moments[slot].merge(&res.moments[c * r + ri]);
                }
                table.infeasible[res.rep * plan.configs + c] += res.infeasible[c];
            }
            samples_done += res.samples;
        }
        table.counts.fill(0);
        for tc in &thread_counts {
            let tc = tc.lock().unwrap_or_else(|e| e.into_inner());
            for (a, b) in table.counts.iter_mut().zip(tc.iter()) {
                *a += b;
            }
        }
        let positions_done = range.end;
        let done = round + 1 == rounds.len();
        if done {
            state = RunState::Done;
        }
        let analysis = analyze_table(study, &table, study.analysis.statistic)?;
        let snapshot = Snapshot {
            study: Arc::clone(&study_arc),
            state,
            round: round + 1,
            rounds: rounds.len(),
            positions_done,
            samples_done,
            samples_total,
            elapsed: start.elapsed(),
            threads,
            table: Arc::new(table.clone()),
            analysis,
        };
        publish(&snapshot);
        last = Some(snapshot);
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
            let s = Snapshot {
                study: study_arc,
                state: RunState::Cancelled,
                round: 0,
                rounds: rounds.len(),
                positions_done: 0,
                samples_done: 0,
                samples_total,
                elapsed: start.elapsed(),
                threads,
                table: Arc::new(table),
                analysis: Vec::new(),
            };
            publish(&s);
            Ok(s)
        }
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
    if study.factors.is_empty() {
        return Ok(Vec::new());
    }
    let factors: Vec<String> = study.factors.iter().map(|f| f.name.clone()).collect();
    let options = AnalysisOptions {
        pool_order: study.analysis.pool_order,
        alpha: study.analysis.alpha,
    };
    let blocked = study.monte_carlo.common_random_numbers && table.replicates > 1;
    let mut out = Vec::with_capacity(table.responses.len());
    for ri in 0..table.responses.len() {
        let y = table.observations(ri, statistic);
        if y.iter().flatten().any(|v| !v.is_finite()) {
            return Ok(Vec::new());
        }
        let data = FactorialData {
            factors: factors.clone(),
            y,
            blocked,
        };
        let mut a = analyze(&data, &options)
            .map_err(|e| format!("analysis of {}: {e}", table.responses[ri]))?;
        a.statistic = statistic.name().to_string();
        out.push(a);
    }
    Ok(out)
}

/// A run on a background thread.
pub struct RunHandle {
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl RunHandle {
    /// Asks the run to stop after the current round.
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
    /// Cancels without waiting: the thread ends after its current round.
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
    fn schedule_covers_all_positions_and_starts_small() {
        for p in [1u32, 2, 7, 15, 100, 1000, 10_000] {
            for samples in [1u32, 100, 1000, 100_000] {
                let s = schedule(p, samples);
                assert_eq!(s[0], 0..1);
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
                for r in &s {
                    let b = blocks(r);
                    assert!(b.len() <= BLOCKS_PER_ROUND as usize);
                    let sizes: Vec<u32> = b.iter().map(|x| x.end - x.start).collect();
                    let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                    assert!(hi - lo <= 1, "unbalanced blocks {sizes:?}");
                    for w in b.windows(2) {
                        assert_eq!(w[0].end, w[1].start);
                    }
                    assert_eq!(b.first().map(|x| x.start), Some(r.start));
                    assert_eq!(b.last().map(|x| x.end), Some(r.end));
                }
            }
        }
        // many rounds on big runs, so the explorer keeps moving
        assert!(schedule(10_000, 1000).len() >= 16);
        assert_eq!(schedule(15, 1000).len(), 2);
    }
}
