//! How a run is cut into rounds and blocks.
//!
//! The cut depends on the study's positions, samples and replicates alone,
//! never on the thread count or the number of configurations: it fixes the
//! order in which block moments are folded, and so the bits of the result.

use std::ops::Range;

use crate::mc::kernel::CHUNK;
use crate::mc::plan::Plan;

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
/// before a first snapshot would help.
const ONE_ROUND_TRIALS: u64 = 1 << 14;

/// The rounds: position ranges covering `0..positions`.
///
/// A study of at most 2^14 trials per configuration (positions × samples ×
/// replicates) is one round. Otherwise the first round is one position (the
/// first complete snapshot at once), then rounds double, each with at least
/// 2^16 trials per configuration and at most 1/16 of the positions (unless
/// that is less). A configuration exported on its own (same positions,
/// samples and replicates) is therefore merged in the same order.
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

/// A plan's run cut: its rounds (ranges of clusters) and every round's
/// blocks, in fold order.
pub(crate) struct Cut {
    pub rounds: Vec<Range<u32>>,
    pub blocks: Vec<Vec<Block>>,
}

impl Cut {
    pub(crate) fn of(plan: &Plan) -> Cut {
        let (clusters, trials) = (plan.clusters, plan.trials_per_cluster);
        let rounds = schedule(clusters, trials, plan.replicates);
        let blocks = round_blocks(&rounds, trials, plan.replicates);
        Cut { rounds, blocks }
    }
}

/// Chunks of [`CHUNK`] trials per position (the last one may be partial).
pub(crate) fn chunks_per_position(samples: u32) -> u64 {
    u64::from(samples).div_ceil(CHUNK as u64).max(1)
}

/// Trials of one configuration in the work units `units`, with `samples`
/// trials per position: a chunk of [`CHUNK`] each, the last chunk of a
/// position the rest.
pub(crate) fn trials_in(units: &Range<u64>, samples: u32) -> u64 {
    let chunks = chunks_per_position(samples);
    let last = u64::from(samples).saturating_sub((chunks - 1) * CHUNK as u64);
    let (a, b) = (units.start, units.end.max(units.start));
    // units u in a..b with u mod chunks = chunks − 1
    let lasts = b / chunks - a / chunks;
    (b - a - lasts) * CHUNK as u64 + lasts * last
}

/// A block of work: a range of work units of one replicate in one round.
/// Unit u is chunk u mod c of position u div c, with c chunks per position.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Block {
    pub rep: u32,
    pub units: Range<u64>,
}

/// The blocks of every round, in fold order: replicate by replicate, each
/// cut into up to 16 near-equal blocks (64 in the last round).
pub(crate) fn round_blocks(
    rounds: &[Range<u32>],
    samples: u32,
    replicates: u32,
) -> Vec<Vec<Block>> {
    let chunks = chunks_per_position(samples);
    rounds
        .iter()
        .enumerate()
        .map(|(k, range)| {
            let most = if k + 1 == rounds.len() {
                BLOCKS_LAST_ROUND
            } else {
                BLOCKS_PER_ROUND
            };
            (0..replicates)
                .flat_map(|rep| {
                    blocks(range, chunks, most)
                        .into_iter()
                        .map(move |units| Block { rep, units })
                })
                .collect()
        })
        .collect()
}

/// Up to `most` near-equal ranges of the work units of `range` (sizes
/// differ by at most one chunk), so no thread waits on a big last block,
/// and a round of a single position is still shared by all threads.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mc::counts::CountWidth;

    #[test]
    fn trials_in_units_are_those_of_their_chunks() {
        for samples in [
            1u32,
            7,
            CHUNK as u32,
            CHUNK as u32 + 1,
            3 * CHUNK as u32 - 5,
        ] {
            let chunks = chunks_per_position(samples);
            let of_unit = |u: u64| {
                let start = (u % chunks) * CHUNK as u64;
                (u64::from(samples) - start).min(CHUNK as u64)
            };
            for a in 0..2 * chunks + 1 {
                for b in a..4 * chunks + 2 {
                    let brute: u64 = (a..b).map(of_unit).sum();
                    assert_eq!(trials_in(&(a..b), samples), brute, "{samples}: {a}..{b}");
                }
            }
        }
        // the whole run: positions × samples
        assert_eq!(
            trials_in(&(0..10 * chunks_per_position(1000)), 1000),
            10_000
        );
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

    #[test]
    fn round_blocks_are_replicate_major_and_the_last_round_is_cut_finer() {
        let rounds = schedule(3000, 100, 2);
        let all = round_blocks(&rounds, 100, 2);
        assert_eq!(all.len(), rounds.len());
        for (k, blocks) in all.iter().enumerate() {
            let most = if k + 1 == rounds.len() { 64 } else { 16 };
            assert!(blocks.len() <= 2 * most);
            assert!(blocks.windows(2).all(|w| w[0].rep <= w[1].rep));
        }
    }
}
