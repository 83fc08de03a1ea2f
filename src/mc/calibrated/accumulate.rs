//! A calibrated robot's results into a configuration's moments, histogram
//! counts and batch sums: its targets' calibrated and uncalibrated
//! responses in chunks of [`CHUNK`] targets (one chunk pass per row, as the
//! uncalibrated kernel's `accumulate_all`), and the fit's one value per
//! robot.

use super::robot::{Outcome, Work};
use crate::mc::kernel::{CHUNK, Count, scatter};
use crate::mc::plan::calibrated::{CalibratedPlan, SIDE};
use crate::mc::simd::Isa;
use crate::mc::stats::{BINS, Moments, slot};
use crate::mc::uncertainty::BatchAt;

/// Counts per histogram: under, bins, over.
const WIDTH: usize = BINS + 2;

/// One value of a per-robot row: its moments and its histogram count
/// (a value that is not finite is left out).
#[inline(always)]
fn push<C: Count>(
    row: usize,
    x: f64,
    moments: &mut [Moments],
    counts: &mut [C],
    ranges: &[(f64, f64)],
) {
    if !x.is_finite() {
        return;
    }
    let (lo, hi) = ranges[row];
    moments[row].push(x);
    counts[row * WIDTH + slot(x, lo, BINS as f64 / (hi - lo))].bump();
}

/// Adds the robot in `work` with fit `outcome` to its configuration's
/// `moments`, `counts` (every row's `[under, BINS, over]`), its batch and
/// `ranges` (per row); returns its targets left out of the statistics
/// (infeasible, not finite, or all of them when the fit failed).
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the robot's pieces, all needed
pub(crate) fn robot<C: Count, I: Isa>(
    isa: I,
    cal: &CalibratedPlan,
    work: &mut Work,
    outcome: &Outcome,
    moments: &mut [Moments],
    counts: &mut [C],
    mut batch: BatchAt<'_>,
    ranges: &[(f64, f64)],
) -> usize {
    let rows = cal.rows;
    push(
        rows.iterations(),
        outcome.iterations as f64,
        moments,
        counts,
        ranges,
    );
    if !outcome.converged {
        return work.n;
    }
    push(
        rows.residual(),
        outcome.residual_um,
        moments,
        counts,
        ranges,
    );
    for k in 0..rows.params {
        push(
            rows.parameter(k),
            outcome.errors[k],
            moments,
            counts,
            ranges,
        );
    }
    let mut left_out = 0;
    let mut start = 0;
    while start < work.n {
        let end = (start + CHUNK).min(work.n);
        left_out += chunk(
            isa,
            cal,
            work,
            start..end,
            moments,
            counts,
            &mut batch,
            ranges,
        );
        start = end;
    }
    left_out
}

/// Targets `range` of the robot: every response row of both sides.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the chunk's pieces, all needed
fn chunk<C: Count, I: Isa>(
    isa: I,
    cal: &CalibratedPlan,
    work: &mut Work,
    range: std::ops::Range<usize>,
    moments: &mut [Moments],
    counts: &mut [C],
    batch: &mut BatchAt<'_>,
    ranges: &[(f64, f64)],
) -> usize {
    let n = range.len();
    let stride = work.out.len() / (2 * SIDE);
    let rows = &cal.out_rows;
    let mut bad = work.ok[range.clone()].iter().filter(|ok| !**ok).count();
    let mut refused = 0;
    let mut chunk = [Moments::default(); 2 * SIDE];
    let mut len;
    loop {
        len = n;
        let mut finite = true;
        for (ri, &row) in rows.iter().enumerate() {
            let start = row * stride + range.start;
            let values = &work.out[start..start + n];
            let values = if bad == 0 {
                values
            } else {
                let mut k = 0;
                for (v, good) in values.iter().zip(&work.ok[range.clone()]) {
                    if *good {
                        work.compact[k] = *v;
                        k += 1;
                    }
                }
                &work.compact[..k]
            };
            len = values.len();
            let (lo, hi) = ranges[ri];
            let inv = BINS as f64 / (hi - lo);
            let slots = &mut work.slots[ri * CHUNK..ri * CHUNK + len];
            let m = isa.chunk_pass(values, lo, inv, slots);
            finite &= m.mean.is_finite() & m.m2.is_finite();
            chunk[ri] = m;
        }
        if finite || refused > 0 {
            break;
        }
        // a trial whose values are not all finite is left out
        for t in range.clone() {
            let all = rows
                .iter()
                .all(|&row| work.out[row * stride + t].is_finite());
            if work.ok[t] && !all {
                work.ok[t] = false;
                refused += 1;
            }
        }
        if refused == 0 {
            break;
        }
        bad += refused;
    }
    let used = rows.len();
    for (total, m) in moments.iter_mut().zip(&chunk[..used]) {
        total.merge(m);
    }
    batch.add_chunk(len, &chunk[..used], &ranges[..used]);
    // SAFETY: the chunk pass wrote every slot of the `used` rows.
    unsafe { scatter(&work.slots, used, len, counts) };
    bad
}
