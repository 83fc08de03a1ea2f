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
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::mc::analyze::analyze_table_parallel;
use crate::mc::block::BlockResult;
pub use crate::mc::block::Folded;
use crate::mc::counts::CountWidth;
use crate::mc::engine::{Engine, EngineError, RunBlocks, result_bytes};
use crate::mc::executor::{Ended, Flow, Job, execute};
use crate::mc::model::{Model, WithModel};
use crate::mc::plan::Plan;
use crate::mc::schedule::{Block, Cut};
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
        let usage = || format!("`{s}`: expected I/N with 0 ≤ I < N ≤ {MAX_SHARDS}, e.g. 0/4");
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
    pub fn trials(&self) -> u64 {
        self.rounds
            .iter()
            .map(|(_, p)| match p {
                Part::Whole(f) => f.trials,
                Part::Blocks(b) => b.iter().map(|(_, r)| r.trials).sum(),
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
    Cut::of(plan).blocks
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
        plan.with_model(RunShard {
            engine: self,
            spec,
            cancel,
            start,
        })
    }
}

/// A shard's run, for [`Plan::with_model`].
struct RunShard<'a> {
    engine: &'a Engine,
    spec: ShardSpec,
    cancel: &'a AtomicBool,
    start: Instant,
}

impl WithModel for RunShard<'_> {
    type Output = Result<Option<ShardResult>, EngineError>;

    fn run<M: Model>(self, plan: &Plan, model: &M) -> Self::Output {
        let RunShard {
            engine,
            spec,
            cancel,
            start,
        } = self;
        let Cut {
            rounds,
            blocks: all,
        } = Cut::of(plan);
        let layout = plan.layout();
        let threads = engine.threads();
        // this shard's blocks of every round of the run (none of most)
        let mut blocks = vec![Vec::new(); all.len()];
        let mut parts = vec![(false, 0); all.len()];
        for (round, range) in owned(&all, spec) {
            parts[round] = (range.len() == all[round].len(), range.start);
            blocks[round] = all[round][range].to_vec();
        }
        let buffers = engine.buffers(CountWidth::of(&rounds, plan.trials_per_cluster), layout);
        let Some(ranges) = engine.pool().install(|| model.pilot(plan, threads, cancel)) else {
            engine.keep(buffers);
            return Ok(None);
        };
        let job = ShardJob {
            blocks: RunBlocks {
                plan,
                model,
                ranges: &ranges,
                buffers: &buffers,
            },
            layout,
            parts,
            empty: blocks.iter().map(Vec::is_empty).collect(),
        };
        let mut held = Held {
            counts: vec![0u64; layout.counts_len()],
            batches: BatchSums::new(layout.configs, layout.responses),
            rounds: Vec::new(),
        };
        let ended = execute(engine.pool(), &job, &mut held, &blocks, cancel);
        engine.keep(buffers);
        Ok(match ended? {
            Ended::Done | Ended::Stopped => Some(ShardResult {
                ranges,
                rounds: held.rounds,
                counts: held.counts,
                batches: held.batches,
                seconds: start.elapsed().as_secs_f64(),
                threads,
            }),
            Ended::Cancelled => None,
        })
    }
}

/// A shard's blocks: a round it holds whole is folded as the engine folds
/// it, a round it holds part of is kept block by block.
struct ShardJob<'a, M> {
    blocks: RunBlocks<'a, M>,
    layout: Layout,
    /// Per round of the run: whether the shard holds all of its blocks,
    /// and the index in the round of its first.
    parts: Vec<(bool, usize)>,
    /// Per round: whether the shard holds none of its blocks.
    empty: Vec<bool>,
}

/// What a shard holds so far.
struct Held {
    counts: Vec<u64>,
    batches: BatchSums,
    rounds: Vec<(u32, Part)>,
}

impl<M: Model> Job for ShardJob<'_, M> {
    type Scratch = M::Scratch;
    type Output = BlockResult;
    /// The round's part, and the index in the round of its first block.
    type Round = (Part, usize);
    type State = Held;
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

    fn round(&self, round: usize) -> (Part, usize) {
        match self.parts[round] {
            (true, first) => (Part::Whole(Folded::new(self.layout)), first),
            (false, first) => (Part::Blocks(Vec::new()), first),
        }
    }

    fn fold(&self, (part, first): &mut (Part, usize), index: usize, output: BlockResult) {
        match part {
            Part::Whole(folded) => folded.fold(self.layout, &output),
            Part::Blocks(kept) => kept.push(((*first + index) as u32, output)),
        }
    }

    fn merge(
        &self,
        held: &mut Held,
        round: usize,
        (part, _): (Part, usize),
    ) -> Result<Flow, EngineError> {
        if self.empty[round] {
            return Ok(Flow::Go);
        }
        // a round's counts fit the buffers' width; the total is u64
        self.blocks.buffers[round % 2].drain(&mut held.counts, &mut held.batches);
        held.rounds.push((round as u32, part));
        Ok(Flow::Go)
    }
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
    let layout = plan.layout();
    let Cut { rounds, blocks } = Cut::of(&plan);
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
    let mut trials = 0u64;
    let mut missing = 0usize;
    let mut clusters_done = 0u32;
    let mut complete_so_far = true;
    for (k, round_blocks) in blocks.iter().enumerate() {
        let parts: Vec<&Part> = shards
            .iter()
            .flat_map(|s| s.rounds.iter())
            .filter(|(r, _)| *r as usize == k)
            .map(|(_, p)| p)
            .collect();
        let (folded, absent) = fold_round(layout, round_blocks.len(), k as u32, &parts)?;
        missing += absent;
        complete_so_far &= absent == 0;
        if complete_so_far {
            clusters_done = rounds.get(k).map_or(clusters_done, |r| r.end);
        }
        folded.merge_into(&mut table);
        trials += folded.trials;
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
            clusters_done,
            trials_done: trials,
            trials_total: study.total_trials(),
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
) -> Result<(Folded, usize), FoldError> {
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
            if !f.has_shape(layout) {
                return Err(FoldError::Shape { what: "moments" });
            }
            return Ok(((*f).clone(), 0));
        }
        (_, first) => return Err(duplicate(first.map_or(0, |(i, _)| *i))),
    }
    let mut folded = Folded::new(layout);
    for w in listed.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(duplicate(w[0].0));
        }
    }
    for (i, res) in &listed {
        if *i as usize >= len || !Folded::fits(layout, res) {
            return Err(FoldError::Shape { what: "blocks" });
        }
        folded.fold(layout, res);
    }
    Ok((folded, len - listed.len()))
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
