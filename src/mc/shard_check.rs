//! A shard's result read from a state file is untrusted input: its
//! checksum catches accidents, not intent. Before it is folded, every
//! decoded field is checked against the run of the study it claims to be
//! of: the shapes are the study's, the blocks are those of the shards it
//! covers, every count is within what those blocks can hold (so no sum of
//! them overflows), and every number is finite.

use crate::mc::plan::Plan;
use crate::mc::schedule::{Block, trials_in};
use crate::mc::shard::{Folded, Part, ShardResult, owners, run_blocks};
use crate::mc::stats::Moments;
use crate::mc::table::Layout;
use crate::study::Study;

/// Longest wall time a shard may have taken, s (about 31 years).
pub const MAX_SECONDS: f64 = 1e9;

/// Most worker threads a shard may have had (`--threads` is a u16).
pub const MAX_THREADS: usize = u16::MAX as usize;

/// A number as a message shows it: short, whatever its size.
fn shown(x: f64) -> String {
    format!("{x:?}")
}

impl ShardResult {
    /// Checks this result against the run of `study` cut into `count`
    /// shards, as the result of shards `covers` (ascending, each < `count`).
    /// The error names the field at fault.
    pub fn check(&self, study: &Study, covers: &[u32], count: u32) -> Result<(), String> {
        if !(self.seconds.is_finite() && (0.0..=MAX_SECONDS).contains(&self.seconds)) {
            return Err(format!(
                "`seconds` is {}, not a wall time from 0 to {MAX_SECONDS:e} s",
                shown(self.seconds)
            ));
        }
        if !(1..=MAX_THREADS).contains(&self.threads) {
            return Err(format!(
                "`threads` is {}, not from 1 to {MAX_THREADS}",
                self.threads
            ));
        }
        let plan = Plan::new(study);
        let layout = plan.layout();
        let cells = layout.configs * layout.responses;
        if self.ranges.len() != cells {
            return Err(format!(
                "`ranges` has {} histogram ranges; the study has {cells} (configurations × responses)",
                self.ranges.len()
            ));
        }
        if let Some((i, (lo, hi))) = self.ranges.iter().enumerate().find(|(_, (lo, hi))| {
            !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && lo < hi)
        }) {
            return Err(format!(
                "`ranges[{i}]` is ({}, {}), not a finite range low < high",
                shown(*lo),
                shown(*hi)
            ));
        }
        if self.counts.len() != layout.counts_len() {
            return Err(format!(
                "`counts` has {} histogram counts; the study has {}",
                self.counts.len(),
                layout.counts_len()
            ));
        }
        if !self.batches.has_shape(layout.configs, layout.responses) {
            return Err("`batches` does not have the study's shape".into());
        }
        let trials = self.check_rounds(&plan, layout, covers, count)?;
        // each trial is counted once per response, in a bin or out of range
        let most = u128::from(trials) * layout.responses as u128;
        let counted: u128 = self.counts.iter().map(|&c| u128::from(c)).sum();
        if counted > most {
            return Err(format!(
                "`counts` holds {counted} values; its {trials} trials have at most {most}"
            ));
        }
        let batched: u128 = self.batches.n.iter().map(|&n| u128::from(n)).sum();
        if batched > u128::from(trials) {
            return Err(format!(
                "`batches` counts {batched} trials; it holds {trials}"
            ));
        }
        Ok(())
    }

    /// The rounds: each block once, of a covered shard, every block of the
    /// covered shards there, each with its block's trials. The trials held.
    fn check_rounds(
        &self,
        plan: &Plan,
        layout: Layout,
        covers: &[u32],
        count: u32,
    ) -> Result<u64, String> {
        let blocks = run_blocks(plan);
        let owner = owners(&blocks, count);
        let covered = |o: u32| covers.binary_search(&o).is_ok();
        let mut held: Vec<Vec<bool>> = blocks.iter().map(|b| vec![false; b.len()]).collect();
        let mut trials = 0u64;
        let mut previous = 0u32;
        for (k, (round, part)) in self.rounds.iter().enumerate() {
            let what = format!("`rounds[{k}]` (round {round})");
            if *round < previous {
                return Err(format!("{what}: the rounds are not in order"));
            }
            previous = *round;
            let r = *round as usize;
            let Some(of_round) = blocks.get(r) else {
                return Err(format!("{what}: the run has {} rounds", blocks.len()));
            };
            let indices: Vec<usize> = match part {
                Part::Whole(_) => (0..of_round.len()).collect(),
                Part::Blocks(list) => list.iter().map(|(i, _)| *i as usize).collect(),
            };
            for &i in &indices {
                let Some(seen) = held[r].get_mut(i) else {
                    return Err(format!(
                        "{what}: block {i} of a round of {} blocks",
                        of_round.len()
                    ));
                };
                if *seen {
                    return Err(format!("{what}: block {i} is held twice"));
                }
                *seen = true;
                if !covered(owner[r][i]) {
                    return Err(format!(
                        "{what}: block {i} is of shard {}/{count}, which the file does not cover",
                        owner[r][i]
                    ));
                }
            }
            trials += match part {
                Part::Whole(folded) => check_whole(folded, of_round, plan, layout)
                    .map_err(|e| format!("{what}: {e}"))?,
                Part::Blocks(list) => {
                    let mut sum = 0u64;
                    for (i, res) in list {
                        let block = &of_round[*i as usize];
                        let in_block = trials_in(&block.units, plan.trials_per_cluster);
                        if res.rep != block.rep as usize {
                            return Err(format!(
                                "{what}: block {i} is of replicate {}, not {}",
                                res.rep, block.rep
                            ));
                        }
                        sum += check_cells(
                            &res.moments,
                            &res.infeasible,
                            res.trials,
                            &[in_block],
                            layout,
                        )
                        .map_err(|e| format!("{what}, block {i}: {e}"))?;
                    }
                    sum
                }
            };
        }
        for (r, of_round) in owner.iter().enumerate() {
            if let Some(i) = (0..of_round.len()).find(|&i| covered(of_round[i]) && !held[r][i]) {
                return Err(format!(
                    "`rounds`: round {r}, block {i} of shard {}/{count} is missing",
                    of_round[i]
                ));
            }
        }
        Ok(trials)
    }
}

/// A whole round folded: per replicate, the trials of its blocks.
fn check_whole(
    folded: &Folded,
    blocks: &[Block],
    plan: &Plan,
    layout: Layout,
) -> Result<u64, String> {
    let mut per_rep = vec![0u64; layout.replicates];
    for b in blocks {
        if let Some(t) = per_rep.get_mut(b.rep as usize) {
            *t += trials_in(&b.units, plan.trials_per_cluster);
        }
    }
    check_cells(
        &folded.moments,
        &folded.infeasible,
        folded.trials,
        &per_rep,
        layout,
    )
}

/// Moments `[rep][config][response]` and infeasible counts `[rep][config]`
/// of `per_rep[rep]` trials per configuration: the shapes, `trials` (all
/// configurations), and every count within the trials. The trials.
fn check_cells(
    moments: &[Moments],
    infeasible: &[u64],
    trials: u64,
    per_rep: &[u64],
    layout: Layout,
) -> Result<u64, String> {
    let own = Layout {
        replicates: per_rep.len(),
        ..layout
    };
    if moments.len() != own.slots() || infeasible.len() != own.replicates * own.configs {
        return Err(format!(
            "{} moments and {} infeasible counts; the study has {} and {}",
            moments.len(),
            infeasible.len(),
            own.slots(),
            own.replicates * own.configs
        ));
    }
    let expected: u64 = per_rep.iter().sum::<u64>() * layout.configs as u64;
    if trials != expected {
        return Err(format!("`trials` is {trials}; its blocks have {expected}"));
    }
    for (rep, &t) in per_rep.iter().enumerate() {
        for config in 0..own.configs {
            let cell = own.cell(rep, config);
            if infeasible[cell] > t {
                return Err(format!(
                    "configuration {config} has {} infeasible trials of {t}",
                    infeasible[cell]
                ));
            }
            for m in &moments[own.slots_of(rep, config)] {
                check_moments(m, t).map_err(|e| format!("configuration {config}: {e}"))?;
            }
        }
    }
    Ok(trials)
}

/// At most `trials` values, and finite moments when there are any.
fn check_moments(m: &Moments, trials: u64) -> Result<(), String> {
    if m.n > trials {
        return Err(format!("moments of {} values from {trials} trials", m.n));
    }
    let finite = [m.mean, m.m2, m.min, m.max].iter().all(|x| x.is_finite());
    if m.n > 0 && !(finite && m.m2 >= 0.0 && m.min <= m.max) {
        return Err(format!(
            "moments (mean {}, m2 {}, min {}, max {}) are not those of {} numbers",
            shown(m.mean),
            shown(m.m2),
            shown(m.min),
            shown(m.max),
            m.n
        ));
    }
    Ok(())
}
