//! Shards: one run cut into fixed sets of blocks, run apart (on other
//! machines, at other times) and folded back to the same bits.
//!
//! The blocks of a run ([`crate::mc::schedule`]) depend on the study alone.
//! Shard i of n owns the blocks whose middle work unit falls in the i-th
//! n-th of the run's work units: a contiguous run of blocks, the same on
//! every machine. A round wholly inside one shard is folded there, exactly
//! as the engine folds it; a round cut by a shard boundary is kept block by
//! block, and [`fold`] folds its blocks in block order. The rounds are then
//! merged in round order. That is the engine's sequence of floating-point
//! operations, so the merged table is the single run's, bit for bit.
//! Histogram counts are integers: they are added in any order.

use std::fmt;
use std::ops::Range;
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::analysis::table::analyze_table_parallel;
use crate::mc::block::BlockResult;
use crate::mc::counts::{Buffers, CountWidth};
use crate::mc::engine::{Engine, EngineError, Pending, batch_len, run_block};
use crate::mc::kernel::Scratch;
use crate::mc::pilot::pilot_ranges_parallel;
use crate::mc::plan::Plan;
use crate::mc::schedule::{Block, round_blocks, schedule};
use crate::mc::stats::Moments;
use crate::mc::table::Layout;
use crate::mc::uncertainty::BatchSums;
use crate::mc::{RunState, Snapshot, StatsTable};
use crate::study::{InvalidStudy, KeyPath, MonteCarloKey, Study, StudyKey, UntilKey};

/// Shard `index` of `count` (0-based: `0/4` … `3/4`, as Slurm array and
/// Kubernetes Indexed Job indices are).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardSpec {
    pub index: u32,
    pub count: u32,
}

/// The most shards a run is cut into.
pub const MAX_SHARDS: u32 = 65_536;

impl FromStr for ShardSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<ShardSpec, String> {
        // clap's message shows the value already
        let usage = || format!("expected I/N with 0 ≤ I < N ≤ {MAX_SHARDS}, e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(usage)?;
        let index: u32 = i.trim().parse().map_err(|_| usage())?;
        let count: u32 = n.trim().parse().map_err(|_| usage())?;
        if count == 0 || count > MAX_SHARDS || index >= count {
            return Err(usage());
        }
        Ok(ShardSpec { index, count })
    }
}

impl fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A study a shard can run: a shard is a fixed set of blocks, so nothing
/// may stop the run by its results.
pub fn shardable(study: &Study) -> Result<(), InvalidStudy> {
    if study.monte_carlo.until.is_none() {
        return Ok(());
    }
    let until = KeyPath::of::<Study>(StudyKey::MonteCarlo(MonteCarloKey::Until(
        UntilKey::Response,
    )))
    .parent();
    Err(InvalidStudy::new(
        until,
        "stops a run by its own results, and a shard is a fixed set of blocks that cannot \
         know them: remove `until` to shard the run (`positions` then sets its size), or run \
         it whole",
    ))
}

/// A round's blocks folded in block order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Folded {
    /// `[rep][config][response]`
    pub moments: Vec<Moments>,
    /// Infeasible trials per `[rep][config]`.
    pub infeasible: Vec<u64>,
    pub samples: u64,
}

/// What a shard holds of one round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) enum Part {
    /// Every block of the round, folded.
    Whole(Folded),
    /// Some of its blocks, by index in the round, ascending.
    Blocks(Vec<(u32, BlockResult)>),
}

/// The mergeable result of one shard (or of several, merged).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardResult {
    /// Histogram ranges from the pilot, `[config][response]`.
    pub ranges: Vec<(f64, f64)>,
    /// (round, part), ascending by round.
    pub(crate) rounds: Vec<(u32, Part)>,
    /// Histogram counts, laid out like [`StatsTable::counts`].
    pub counts: Vec<u64>,
    /// Position batches' sums, like [`StatsTable::batches`].
    pub batches: BatchSums,
    /// Wall time of the shard.
    pub seconds: f64,
    pub threads: usize,
}

impl ShardResult {
    /// Trials evaluated, all configurations.
    pub fn samples(&self) -> u64 {
        self.rounds
            .iter()
            .map(|(_, p)| match p {
                Part::Whole(f) => f.samples,
                Part::Blocks(b) => b.iter().map(|(_, r)| r.samples).sum(),
            })
            .sum()
    }

    /// Blocks held.
    pub fn blocks(&self, study: &Study) -> usize {
        let blocks = run_blocks(&Plan::new(study));
        self.rounds
            .iter()
            .map(|(k, p)| match p {
                Part::Whole(_) => blocks.get(*k as usize).map_or(0, Vec::len),
                Part::Blocks(b) => b.len(),
            })
            .sum()
    }
}

/// The blocks of `study`'s run: per round, in fold order.
pub(crate) fn run_blocks(plan: &Plan) -> Vec<Vec<Block>> {
    let rounds = schedule(plan.positions, plan.samples, plan.replicates);
    round_blocks(&rounds, plan.samples, plan.replicates)
}

/// The shard that owns each block (per round, per block) when the run is
/// cut into `count` shards: the one of the block's middle work unit,
/// ⌊(start + len/2)·count / total⌋.
pub(crate) fn owners(blocks: &[Vec<Block>], count: u32) -> Vec<Vec<u32>> {
    let total: u128 = blocks.iter().flatten().map(units).sum();
    let owner = |start: u128, len: u128| -> u32 {
        if total == 0 {
            return 0;
        }
        let i = ((2 * start + len) * u128::from(count)) / (2 * total);
        let last = count.saturating_sub(1);
        u32::try_from(i).map_or(last, |i| i.min(last))
    };
    let mut at = 0u128;
    blocks
        .iter()
        .map(|bs| {
            bs.iter()
                .map(|b| {
                    let o = owner(at, units(b));
                    at += units(b);
                    o
                })
                .collect()
        })
        .collect()
}

/// The blocks `spec` owns: (round, range of block indices in the round), in
/// round order.
pub(crate) fn owned(blocks: &[Vec<Block>], spec: ShardSpec) -> Vec<(usize, Range<usize>)> {
    let mut out = Vec::new();
    for (round, of_round) in owners(blocks, spec.count).iter().enumerate() {
        let mut mine: Option<Range<usize>> = None;
        for (i, _) in of_round
            .iter()
            .enumerate()
            .filter(|(_, o)| **o == spec.index)
        {
            mine = Some(mine.map_or(i..i + 1, |r| r.start..i + 1));
        }
        if let Some(r) = mine {
            out.push((round, r));
        }
    }
    out
}

fn units(b: &Block) -> u128 {
    u128::from(b.units.end - b.units.start)
}

pub(crate) fn layout_of(plan: &Plan) -> Layout {
    Layout {
        replicates: plan.replicates as usize,
        configs: plan.configs,
        responses: plan.rows(),
    }
}

impl From<Pending> for Folded {
    fn from(p: Pending) -> Folded {
        Folded {
            moments: p.moments,
            infeasible: p.infeasible,
            samples: p.samples,
        }
    }
}

impl Engine {
    /// Runs only the blocks of shard `spec` of `study` (the pilot included,
    /// which every shard runs alike). `None` if `cancel` was set.
    pub fn run_shard(
        &self,
        study: &Study,
        spec: ShardSpec,
        cancel: &AtomicBool,
    ) -> Result<Option<ShardResult>, EngineError> {
        study.validate()?;
        let start = Instant::now();
        let plan = Plan::new(study);
        let rounds = schedule(plan.positions, plan.samples, plan.replicates);
        let blocks = round_blocks(&rounds, plan.samples, plan.replicates);
        let layout = layout_of(&plan);
        let threads = self.threads();
        let batch = batch_len(layout, threads);
        let buffers = self.buffers(CountWidth::of(&rounds, plan.samples), layout);
        let result = self.pool().install(|| {
            let ranges = pilot_ranges_parallel(&plan, threads, cancel)?;
            let mut counts = vec![0u64; layout.counts_len()];
            let mut batches = BatchSums::new(layout.configs, layout.responses);
            let mut parts = Vec::new();
            for (round, range) in owned(&blocks, spec) {
                let all = &blocks[round];
                let whole = range.len() == all.len();
                let mut pending = Pending::new(layout);
                let mut kept = Vec::new();
                let mut index = range.start;
                for batch in all[range].chunks(batch) {
                    for res in run_batch(&plan, batch, &ranges, &buffers[0], cancel)? {
                        if whole {
                            pending.fold(&res);
                        } else {
                            kept.push((index as u32, res));
                        }
                        index += 1;
                    }
                }
                // a round's counts fit the buffers' width; the total is u64
                buffers[0].drain(&mut counts, &mut batches);
                let part = if whole {
                    Part::Whole(pending.into())
                } else {
                    Part::Blocks(kept)
                };
                parts.push((round as u32, part));
            }
            Some(ShardResult {
                ranges,
                rounds: parts,
                counts,
                batches,
                seconds: start.elapsed().as_secs_f64(),
                threads,
            })
        });
        self.keep(buffers);
        Ok(result)
    }
}

/// Runs `blocks` on the current pool, each counting into its thread's
/// buffer; their results in block order. `None` if `cancel` was set before
/// some block started (the blocks in progress finish).
fn run_batch(
    plan: &Plan,
    blocks: &[Block],
    ranges: &[(f64, f64)],
    buffers: &Buffers,
    cancel: &AtomicBool,
) -> Option<Vec<BlockResult>> {
    let results: Vec<Option<BlockResult>> = blocks
        .par_iter()
        .with_max_len(1)
        .map_init(
            || Scratch::new(plan),
            |scratch, block| {
                if cancel.load(Ordering::Relaxed) {
                    return None;
                }
                Some(match buffers {
                    Buffers::Narrow(b) => run_block(plan, block, ranges, b, scratch),
                    Buffers::Wide(b) => run_block(plan, block, ranges, b, scratch),
                })
            },
        )
        .collect();
    results.into_iter().collect()
}

/// Why shard results do not fold.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FoldError {
    #[error("round {round}, block {block} is in two of the shards")]
    Duplicate { round: u32, block: u32 },
    #[error("the shards' {what} do not match the study (another preset or version?)")]
    Shape { what: &'static str },
    #[error("{0}")]
    Analysis(String),
}

/// The shards' results folded into a table, as one run would have.
pub struct Folding {
    pub snapshot: Snapshot,
    /// Blocks of the run that no shard held (only with `partial`).
    pub missing_blocks: usize,
    pub blocks: usize,
}

/// Folds shard results (in any order) into the snapshot one run of `study`
/// ends with. Every block must be present unless `partial`. `elapsed` and
/// `threads` go into the snapshot as they are.
pub fn fold(
    study: &Study,
    shards: &[&ShardResult],
    partial: bool,
    elapsed: std::time::Duration,
    threads: usize,
) -> Result<Folding, FoldError> {
    let plan = Plan::new(study);
    let layout = layout_of(&plan);
    let blocks = run_blocks(&plan);
    let first_ranges = shards.first().map(|s| &s.ranges);
    let ranges = match first_ranges {
        Some(r) => r.clone(),
        None => crate::mc::pilot::default_ranges(&plan),
    };
    for s in shards {
        if s.ranges.len() != layout.configs * layout.responses || s.ranges != ranges {
            return Err(FoldError::Shape {
                what: "histogram ranges",
            });
        }
        if s.counts.len() != layout.counts_len() {
            return Err(FoldError::Shape {
                what: "histogram counts",
            });
        }
        if !s.batches.has_shape(layout.configs, layout.responses) {
            return Err(FoldError::Shape { what: "batch sums" });
        }
    }
    let mut table = StatsTable::with_rows(
        layout.configs,
        layout.replicates,
        plan.responses.clone(),
        layout.responses,
        ranges,
    );
    let mut samples = 0u64;
    let mut missing = 0usize;
    let mut positions_done = 0u32;
    let mut complete_so_far = true;
    let rounds = schedule(plan.positions, plan.samples, plan.replicates);
    for (k, round_blocks) in blocks.iter().enumerate() {
        let parts: Vec<&Part> = shards
            .iter()
            .flat_map(|s| s.rounds.iter())
            .filter(|(r, _)| *r as usize == k)
            .map(|(_, p)| p)
            .collect();
        let (pending, absent) = fold_round(layout, round_blocks.len(), k as u32, &parts)?;
        missing += absent;
        complete_so_far &= absent == 0;
        if complete_so_far {
            positions_done = rounds.get(k).map_or(positions_done, |r| r.end);
        }
        pending.merge_into(&mut table);
        samples += pending.samples;
    }
    if shards
        .iter()
        .flat_map(|s| s.rounds.iter())
        .any(|(r, _)| *r as usize >= blocks.len())
    {
        return Err(FoldError::Shape { what: "rounds" });
    }
    for s in shards {
        for (a, b) in table.counts.iter_mut().zip(&s.counts) {
            *a += b;
        }
        table.batches.add(&s.batches);
    }
    let analysis = analyze_table_parallel(study, &table, study.analysis.statistic)
        .map_err(|e| FoldError::Analysis(e.to_string()))?;
    let until = crate::mc::until::status(study, &table);
    let state = if missing == 0 {
        RunState::Done
    } else {
        RunState::Cancelled
    };
    if missing > 0 && !partial {
        return Err(FoldError::Shape { what: "blocks" });
    }
    Ok(Folding {
        snapshot: Snapshot {
            study: std::sync::Arc::new(study.clone()),
            state,
            round: blocks.len(),
            rounds: blocks.len(),
            positions_done,
            samples_done: samples,
            samples_total: study.total_samples(),
            elapsed,
            threads,
            table: std::sync::Arc::new(table),
            analysis,
            until,
        },
        missing_blocks: missing,
        blocks: blocks.iter().map(Vec::len).sum(),
    })
}

/// Folds one round's parts: a whole one as it is, or blocks in block order.
/// Returns the fold and how many blocks were absent.
fn fold_round(
    layout: Layout,
    len: usize,
    round: u32,
    parts: &[&Part],
) -> Result<(Pending, usize), FoldError> {
    let wholes: Vec<&Folded> = parts
        .iter()
        .filter_map(|p| match p {
            Part::Whole(f) => Some(f),
            Part::Blocks(_) => None,
        })
        .collect();
    let mut listed: Vec<(u32, &BlockResult)> = parts
        .iter()
        .filter_map(|p| match p {
            Part::Blocks(b) => Some(b.iter().map(|(i, r)| (*i, r))),
            Part::Whole(_) => None,
        })
        .flatten()
        .collect();
    listed.sort_by_key(|(i, _)| *i);
    let duplicate = |block| FoldError::Duplicate { round, block };
    match (wholes.as_slice(), listed.first()) {
        ([], _) => {}
        ([f], None) => {
            if f.moments.len() != layout.slots()
                || f.infeasible.len() != layout.replicates * layout.configs
            {
                return Err(FoldError::Shape { what: "moments" });
            }
            let pending = Pending {
                layout,
                moments: f.moments.clone(),
                infeasible: f.infeasible.clone(),
                samples: f.samples,
            };
            return Ok((pending, 0));
        }
        (_, first) => return Err(duplicate(first.map_or(0, |(i, _)| *i))),
    }
    let mut pending = Pending::new(layout);
    let own = layout.configs * layout.responses;
    for w in listed.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(duplicate(w[0].0));
        }
    }
    for (i, res) in &listed {
        if *i as usize >= len
            || res.rep >= layout.replicates
            || res.moments.len() != own
            || res.infeasible.len() != layout.configs
        {
            return Err(FoldError::Shape { what: "blocks" });
        }
        pending.fold(res);
    }
    Ok((pending, len - listed.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blocks_of(preset: &str) -> Vec<Vec<Block>> {
        let study = crate::preset::load(preset).unwrap();
        run_blocks(&Plan::new(&study))
    }

    #[test]
    fn shard_specs_parse_and_refuse() {
        assert_eq!("2/7".parse(), Ok(ShardSpec { index: 2, count: 7 }));
        assert_eq!(ShardSpec { index: 0, count: 1 }.to_string(), "0/1");
        for bad in ["7/7", "1/0", "a/3", "3", "-1/3", "0/65537", "/"] {
            assert!(bad.parse::<ShardSpec>().is_err(), "{bad}");
        }
    }

    #[test]
    fn shards_cover_every_block_once_in_order_and_are_balanced() {
        let blocks = blocks_of("full");
        let all: usize = blocks.iter().map(Vec::len).sum();
        let work: u128 = blocks.iter().flatten().map(units).sum();
        for n in [1u32, 2, 3, 7, 64, 1000] {
            let mut seen = vec![vec![0u32; 0]; blocks.len()];
            for (r, b) in blocks.iter().enumerate() {
                seen[r] = vec![0; b.len()];
            }
            let mut shares = Vec::new();
            for i in 0..n {
                let mine = owned(&blocks, ShardSpec { index: i, count: n });
                let mut share = 0u128;
                for (r, range) in mine {
                    for b in range {
                        seen[r][b] += 1;
                        share += units(&blocks[r][b]);
                    }
                }
                shares.push(share);
            }
            assert!(seen.iter().flatten().all(|&c| c == 1), "{n} shards");
            assert_eq!(seen.iter().map(Vec::len).sum::<usize>(), all);
            if u128::from(n) * 4 <= all as u128 {
                // no shard does more than twice its fair share
                let most = shares.iter().max().copied().unwrap_or(0);
                assert!(most * u128::from(n) <= 2 * work, "{n} shards: {shares:?}");
            }
        }
    }
}
