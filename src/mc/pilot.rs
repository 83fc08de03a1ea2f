//! The pilot that fixes the histogram ranges.
//!
//! It evaluates the first positions of replicate 0 with a few trials each
//! and takes, per (configuration, response), the [min, max] of the feasible
//! values, widened by 0.55 of its span on each side (not 0.5: that puts the
//! pilot's extremes exactly on bin edges, where the last bit of a value
//! decides the bin). Min and max do not depend on the order, so however
//! the pilot is split over threads, the ranges are the same bits.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::mc::kernel::{CHUNK, Scratch};
use crate::mc::model::{Model, WithModel};
use crate::mc::plan::Plan;
use crate::mc::schedule::{Block, chunks_per_position};
use crate::mc::simd::{self, Isa, Kernel};
use crate::mc::visit::visit;

/// Positions of the pilot (replicate 0).
pub const PILOT_POSITIONS: u32 = 4;
/// Trials per pilot position.
pub const PILOT_TRIALS: u32 = 64;
/// Widening of the pilot range on each side, in units of its span.
const PILOT_WIDEN: f64 = 0.55;
/// Slices of the configurations per pilot position when several threads
/// share the pilot, so that they finish it together.
const PILOT_SLICES: usize = 4;

/// Per `[config][response]` (min, max) of the feasible values.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Extremes {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl Extremes {
    pub(crate) fn none(len: usize) -> Extremes {
        Extremes {
            lo: vec![f64::INFINITY; len],
            hi: vec![f64::NEG_INFINITY; len],
        }
    }

    /// Takes `other`'s bounds in (min and max: the order does not matter).
    pub(crate) fn absorb(mut self, other: &Extremes) -> Extremes {
        for (x, y) in self.lo.iter_mut().zip(&other.lo) {
            *x = x.min(*y);
        }
        for (x, y) in self.hi.iter_mut().zip(&other.hi) {
            *x = x.max(*y);
        }
        self
    }
}

/// Histogram ranges per `[config][row]` of the plan's model, on the
/// calling thread (the scalar reference of the tests uses this form).
pub fn pilot_ranges(plan: &Plan) -> Vec<(f64, f64)> {
    struct Alone;
    impl WithModel for Alone {
        type Output = Vec<(f64, f64)>;
        fn run<M: Model>(self, plan: &Plan, model: &M) -> Vec<(f64, f64)> {
            let never = AtomicBool::new(false);
            model
                .pilot(plan, 1, &never)
                .unwrap_or_else(|| default_ranges(plan))
        }
    }
    plan.with_model(Alone)
}

/// The plain model's ranges, the pilot shared by the threads of the
/// current rayon pool in pieces of one position and a slice of the
/// configurations (on the calling thread for one); `None` if `cancel` is
/// set before every piece is taken.
pub(crate) fn plain(plan: &Plan, threads: usize, cancel: &AtomicBool) -> Option<Vec<(f64, f64)>> {
    let len = plan.configs * plan.responses.len();
    if threads <= 1 {
        let mut scratch = Scratch::new(plan);
        let mut all = Extremes::none(len);
        for i in 0..pieces(plan, 1) {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            all = all.absorb(&piece(plan, i, 1, &mut scratch));
        }
        return Some(widen(&all));
    }
    let slices = PILOT_SLICES.clamp(1, plan.configs.max(1));
    let all = (0..pieces(plan, slices))
        .into_par_iter()
        .with_max_len(1)
        .map_init(
            || Scratch::new(plan),
            |scratch, i| (!cancel.load(Ordering::Relaxed)).then(|| piece(plan, i, slices, scratch)),
        )
        .reduce(|| Some(Extremes::none(len)), |a, b| Some(a?.absorb(&b?)))?;
    Some(widen(&all))
}

fn pieces(plan: &Plan, slices: usize) -> usize {
    plan.clusters.min(PILOT_POSITIONS) as usize * slices
}

/// Piece `i` of the pilot cut into `slices` per position: the extremes of
/// one position for a slice of the configurations (±∞ for the others).
fn piece(plan: &Plan, i: usize, slices: usize, scratch: &mut Scratch) -> Extremes {
    let (pos, slice) = ((i / slices) as u32, i % slices);
    let configs = plan.configs * slice / slices..plan.configs * (slice + 1) / slices;
    simd::dispatch(PilotPiece {
        plan,
        pos,
        configs,
        scratch,
    })
}

struct PilotPiece<'a> {
    plan: &'a Plan,
    pos: u32,
    configs: std::ops::Range<usize>,
    scratch: &'a mut Scratch,
}

impl Kernel for PilotPiece<'_> {
    type Output = Extremes;

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) -> Extremes {
        let PilotPiece {
            plan,
            pos,
            configs,
            scratch,
        } = self;
        let r = plan.responses.len();
        let mut all = Extremes::none(plan.configs * r);
        let trials = plan.trials_per_cluster.min(PILOT_TRIALS);
        let chunks = chunks_per_position(trials);
        let mut penalty = [0.0; CHUNK];
        visit(
            isa,
            plan,
            &Block {
                rep: 0,
                units: u64::from(pos) * chunks..u64::from(pos + 1) * chunks,
            },
            trials,
            configs,
            scratch,
            |config, s, n, _, _| {
                for (p, &ok) in penalty.iter_mut().zip(&s.ok[..n]) {
                    *p = if ok { 0.0 } else { f64::INFINITY };
                }
                for ri in 0..r {
                    let row = plan.responses[ri].index();
                    let i = config * r + ri;
                    (all.lo[i], all.hi[i]) = extremes(
                        &s.out[row * CHUNK..row * CHUNK + n],
                        &penalty[..n],
                        (all.lo[i], all.hi[i]),
                    );
                }
            },
        );
        all
    }
}

/// (min, max) of `start` and those `values` whose `penalty` is 0 (it is
/// +∞ for an infeasible trial, which then counts as +∞ for the min and −∞
/// for the max, or NaN); `f64::min` and `f64::max` pass over a NaN, so a
/// NaN never replaces a bound. In eight independent lanes so that it
/// vectorizes (one running min and max would be a chain of dependent
/// compares). Min and max do not depend on the order, so neither the lanes
/// nor the instruction set change a result.
#[inline(always)]
fn extremes(values: &[f64], penalty: &[f64], start: (f64, f64)) -> (f64, f64) {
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

/// The ranges of the pilot's extremes: (−1, 1) where the pilot saw no
/// feasible value.
pub(crate) fn widen(all: &Extremes) -> Vec<(f64, f64)> {
    all.lo
        .iter()
        .zip(&all.hi)
        .map(|(&a, &b)| {
            if !(a.is_finite() && b.is_finite()) {
                return (-1.0, 1.0);
            }
            let span = (b - a).max(1e-9 * (1.0 + a.abs().max(b.abs())));
            (a - PILOT_WIDEN * span, b + PILOT_WIDEN * span)
        })
        .collect()
}

/// The ranges of a run that has no pilot result (cancelled first, or no
/// positions).
pub(crate) fn default_ranges(plan: &Plan) -> Vec<(f64, f64)> {
    vec![(-1.0, 1.0); plan.configs * plan.rows()]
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
            // a start bound holds unless a valid value passes it
            let wide = (-1e9, 1e9);
            assert_eq!(extremes(&values, &penalty, wide), wide, "n = {n}");
        }
    }
}
