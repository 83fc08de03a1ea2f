//! The Monte Carlo standard uncertainty of every statistic, by batch means.
//!
//! Trials at one position share its target, so they are not independent;
//! positions are. The trials are therefore grouped by position into
//! [`BATCHES`] interleaved batches (position p goes to batch p mod 16, in
//! every round, replicate and shard), each an independent sample of the same
//! study. Each batch keeps, per configuration and response, the trial count,
//! Σx and Σx². The uncertainty of a statistic is the spread of its batches'
//! contributions (the linearised, ratio form of batch means, which allows
//! batches of unequal size):
//!
//! * mean μ = ΣS_b/N: u²(μ) = B/(B−1) · Σ_b (S_b − μ n_b)² / N²;
//! * mean square q = ΣQ_b/N: u²(q) likewise with Q_b − q n_b, and
//!   u(rms) = u(q) / (2 rms);
//! * variance v = q − μ²: u²(v) with (Q_b − q n_b) − 2μ (S_b − μ n_b), and
//!   u(std) = u(v) / (2 std);
//! * the 95th percentile of |x|: the binomial uncertainty of the fraction
//!   below it, √(p(1−p)/N), times the square root of the design effect of
//!   the mean (u²(μ) over s²/N, at least 1: the clustering by position),
//!   over the density of |x| there, read off the histogram.
//!
//! In a calibrated study (robot-major, [`crate::mc::calibrated`]) the
//! independent clusters are robots, not positions: a robot's targets share
//! its errors and its fit, while every robot is drawn, probed and fitted on
//! its own streams. There the schedule's "positions" are the robots, so the
//! same keying puts robot r in batch r mod 16 and each batch is an
//! independent sample of robots; the calibrated and uncalibrated rows of a
//! robot share its trial counts (a trial is left out of both or neither).
//! The fit's own rows (one value per robot) get no batch sums; being
//! independent, they take the plain s/√n.
//!
//! B is the number of batches that hold trials (at least 2, else the
//! uncertainty is unknown, NaN). The sums are kept in fixed point (i128, in
//! units of 2⁻⁴⁰ of the pilot's range per configuration and response), so
//! they are added exactly, in any order: per thread, like the histogram
//! counts, and across shards.
//!
//! They are exact while every addend (a chunk's Σx or Σx², or one value's)
//! is below 2⁸³ units and a batch holds at most [`MAX_BATCH_TRIALS`]
//! trials: no partial sum, in any order, can then reach 2¹²⁷. A bigger
//! addend (a chunk whose rms passes about 4·10⁴ × the pilot's scale, far
//! outside its histogram) leaves its slot *overflowed* for good, and a
//! bigger batch leaves its slots unknown; either way the uncertainties of
//! that (configuration, response) are unknown, NaN, instead of the sums
//! wrapping silently. Both are decided by the addends and the final counts
//! alone, so they are the same bits in any order.

use serde::{Deserialize, Serialize};

use crate::mc::stats::{Cdf, Histogram, Moments};

/// Batches of positions (position p in batch p mod `BATCHES`).
pub const BATCHES: usize = 16;

/// Fixed-point units per unit of a slot's scale.
const FIXED: f64 = (1u64 << 40) as f64;

/// Addends of this magnitude or more (or not a number) overflow their slot.
const MAX_ADDEND: f64 = (1u128 << 83) as f64;

/// Trials a batch of one configuration may hold for its sums to be exact
/// (2⁴⁴ addends below 2⁸³ stay below 2¹²⁷).
pub const MAX_BATCH_TRIALS: u64 = 1 << 44;

/// A slot that an addend of [`MAX_ADDEND`] or more went into (no exact sum
/// reaches it: they stay above −2¹²⁷).
const OVERFLOWED: i128 = i128::MIN;

/// `acc + addend`, exact, or [`OVERFLOWED`] once either is.
#[inline(always)]
fn add_exact(acc: i128, addend: i128) -> i128 {
    if acc == OVERFLOWED || addend == OVERFLOWED {
        OVERFLOWED
    } else {
        // cannot wrap while the batch's trials are within MAX_BATCH_TRIALS;
        // beyond, the slot is read as unknown
        acc.wrapping_add(addend)
    }
}

/// `v` in fixed-point units, rounded, or [`OVERFLOWED`] if it is too big.
#[inline(always)]
fn addend(v: f64) -> i128 {
    if v.abs() < MAX_ADDEND {
        fixed(v)
    } else {
        OVERFLOWED
    }
}

/// The fixed-point scale of a (configuration, response): the larger end of
/// its histogram range (1 if both are 0 or not finite).
#[inline(always)]
pub fn scale_of((lo, hi): (f64, f64)) -> f64 {
    let s = lo.abs().max(hi.abs());
    if s > 0.0 && s.is_finite() { s } else { 1.0 }
}

/// Per batch, configuration and response: trial counts and fixed-point Σx,
/// Σx². `n` is `[batch][config]` (every response of a trial is counted
/// together), `sum` and `sq` are `[batch][config][response]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BatchSums {
    pub configs: usize,
    pub responses: usize,
    pub n: Vec<u64>,
    pub sum: Vec<i128>,
    pub sq: Vec<i128>,
}

/// One batch's sums of one configuration, for the kernel.
pub(crate) struct BatchAt<'a> {
    pub n: &'a mut u64,
    pub sum: &'a mut [i128],
    pub sq: &'a mut [i128],
}

impl BatchSums {
    pub fn new(configs: usize, responses: usize) -> BatchSums {
        BatchSums {
            configs,
            responses,
            n: vec![0; BATCHES * configs],
            sum: vec![0; BATCHES * configs * responses],
            sq: vec![0; BATCHES * configs * responses],
        }
    }

    /// The sums of position `position`'s batch for `config`.
    #[inline(always)]
    pub(crate) fn at(&mut self, position: u32, config: usize) -> BatchAt<'_> {
        let b = position as usize % BATCHES;
        let cell = b * self.configs + config;
        let slots = cell * self.responses..(cell + 1) * self.responses;
        BatchAt {
            n: &mut self.n[cell],
            sum: &mut self.sum[slots.clone()],
            sq: &mut self.sq[slots],
        }
    }

    /// Adds `other` (same shape) in: exact, in any order.
    pub fn add(&mut self, other: &BatchSums) {
        for (a, b) in self.n.iter_mut().zip(&other.n) {
            *a += b;
        }
        for (a, b) in self.sum.iter_mut().zip(&other.sum) {
            *a = add_exact(*a, *b);
        }
        for (a, b) in self.sq.iter_mut().zip(&other.sq) {
            *a = add_exact(*a, *b);
        }
    }

    /// The sums of responses `rows` alone (every configuration and batch;
    /// the trial counts are shared): a view of a wider table's rows. Rows
    /// this one does not have are left 0.
    pub fn select(&self, rows: std::ops::Range<usize>) -> BatchSums {
        let r = rows.len();
        let mut out = BatchSums::new(self.configs, r);
        out.n.clone_from(&self.n);
        for slot in 0..self.n.len() {
            let from = slot * self.responses + rows.start..slot * self.responses + rows.end;
            if let (Some(s), Some(q)) = (self.sum.get(from.clone()), self.sq.get(from)) {
                out.sum[slot * r..(slot + 1) * r].copy_from_slice(s);
                out.sq[slot * r..(slot + 1) * r].copy_from_slice(q);
            }
        }
        out
    }

    /// Adds configuration `config`'s sums (every batch) to `into` (same
    /// shape) and zeroes them here: exact.
    pub fn drain_config(&mut self, into: &mut BatchSums, config: usize) {
        let r = self.responses;
        for b in 0..BATCHES {
            let cell = b * self.configs + config;
            into.n[cell] += std::mem::take(&mut self.n[cell]);
            let slots = cell * r..(cell + 1) * r;
            for (a, x) in into.sum[slots.clone()]
                .iter_mut()
                .zip(&mut self.sum[slots.clone()])
            {
                *a = add_exact(*a, std::mem::take(x));
            }
            for (a, x) in into.sq[slots.clone()].iter_mut().zip(&mut self.sq[slots]) {
                *a = add_exact(*a, std::mem::take(x));
            }
        }
    }

    /// Every configuration's sums added into one configuration's (a map's
    /// cells into its configuration): exact, in any order.
    pub fn pooled(&self) -> BatchSums {
        let r = self.responses;
        let mut out = BatchSums::new(1, r);
        for b in 0..BATCHES {
            for config in 0..self.configs {
                let cell = b * self.configs + config;
                out.n[b] += self.n[cell];
                for ri in 0..r {
                    let (to, from) = (b * r + ri, cell * r + ri);
                    out.sum[to] = add_exact(out.sum[to], self.sum[from]);
                    out.sq[to] = add_exact(out.sq[to], self.sq[from]);
                }
            }
        }
        out
    }

    pub fn clear(&mut self) {
        self.n.fill(0);
        self.sum.fill(0);
        self.sq.fill(0);
    }

    /// Whether the shape is (configs, responses).
    pub fn has_shape(&self, configs: usize, responses: usize) -> bool {
        self.configs == configs
            && self.responses == responses
            && self.n.len() == BATCHES * configs
            && self.sum.len() == BATCHES * configs * responses
            && self.sq.len() == self.sum.len()
    }

    /// Whether the sums of (config, response) are not exact: an addend
    /// overflowed one of its batches, or a batch holds more than
    /// [`MAX_BATCH_TRIALS`] trials.
    pub fn overflowed(&self, config: usize, response: usize) -> bool {
        (0..BATCHES).any(|b| {
            let cell = b * self.configs + config;
            let slot = cell * self.responses + response;
            self.n.get(cell).is_some_and(|&n| n > MAX_BATCH_TRIALS)
                || self.sum.get(slot) == Some(&OVERFLOWED)
                || self.sq.get(slot) == Some(&OVERFLOWED)
        })
    }

    /// Per batch (n, Σx, Σx²) of (config, response), in the response's
    /// units; `scale` from [`scale_of`]. The sums are NaN, every batch's,
    /// when they are not exact ([`BatchSums::overflowed`]).
    pub fn batches(
        &self,
        config: usize,
        response: usize,
        scale: f64,
    ) -> [(f64, f64, f64); BATCHES] {
        let unknown = self.overflowed(config, response);
        std::array::from_fn(|b| {
            let cell = b * self.configs + config;
            let slot = cell * self.responses + response;
            let n = self.n.get(cell).map_or(0.0, |&n| n as f64);
            if unknown {
                return (n, f64::NAN, f64::NAN);
            }
            (
                n,
                self.sum.get(slot).map_or(0.0, |&s| s as f64) * scale / FIXED,
                self.sq.get(slot).map_or(0.0, |&q| q as f64) * scale * scale / FIXED,
            )
        })
    }
}

impl BatchAt<'_> {
    /// Adds one trial's value `x` of response `r`, whose fixed-point
    /// factors are `f` ([`FixedPoint::of`] its range); the trial itself is
    /// counted by [`BatchAt::count`], once for all its responses.
    #[inline(always)]
    pub fn add_value(&mut self, r: usize, x: f64, f: FixedPoint) {
        self.sum[r] = add_exact(self.sum[r], addend(x * f.sum));
        self.sq[r] = add_exact(self.sq[r], addend(x * x * f.sq));
    }

    /// Counts `n` trials.
    #[inline(always)]
    pub fn count(&mut self, n: u64) {
        *self.n += n;
    }

    /// Adds a chunk's `len` trials with moments `m` per response;
    /// `scales[r]` from [`scale_of`].
    #[inline(always)]
    pub fn add_chunk(&mut self, len: usize, chunk: &[Moments], scales: &[(f64, f64)]) {
        *self.n += len as u64;
        if len == 0 {
            return;
        }
        for ((m, range), (s, q)) in chunk
            .iter()
            .zip(scales)
            .zip(self.sum.iter_mut().zip(self.sq.iter_mut()))
        {
            let inv = FIXED / scale_of(*range);
            let sum = m.mean * len as f64;
            let sq = m.m2 + sum * m.mean;
            *s = add_exact(*s, addend(sum * inv));
            *q = add_exact(*q, addend(sq * inv / scale_of(*range)));
        }
    }
}

/// The fixed-point factors of a (configuration, response) of range
/// `range`: Σx and Σx² in units of 2⁻⁴⁰ of its scale ([`scale_of`]).
#[derive(Clone, Copy, Debug)]
pub struct FixedPoint {
    sum: f64,
    sq: f64,
}

impl FixedPoint {
    pub fn of(range: (f64, f64)) -> FixedPoint {
        let scale = scale_of(range);
        FixedPoint {
            sum: FIXED / scale,
            sq: FIXED / scale / scale,
        }
    }
}

/// `v.round() as i128` (nearest, halves away from 0; NaN to 0, saturating),
/// without the libm call `round` is in a baseline build when |v| < 2⁵²:
/// the truncation `t` and the fraction `v − t` are exact there.
#[inline(always)]
fn fixed(v: f64) -> i128 {
    const EXACT: f64 = (1u64 << 52) as f64;
    if v.abs() < EXACT {
        let t = v as i64;
        let f = v - t as f64;
        i128::from(t + i64::from(f >= 0.5) - i64::from(f <= -0.5))
    } else {
        v.round() as i128
    }
}

/// The standard uncertainties of a summary's statistics (NaN: unknown, with
/// fewer than two batches holding trials).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uncertainty {
    pub mean: f64,
    pub std: f64,
    pub rms: f64,
    pub p95: f64,
}

impl Uncertainty {
    pub const UNKNOWN: Uncertainty = Uncertainty {
        mean: f64::NAN,
        std: f64::NAN,
        rms: f64::NAN,
        p95: f64::NAN,
    };
}

/// The batch-means influences of one (configuration, response): per batch,
/// the contributions of its sums to (μ, q, v), each over N.
pub struct Influence {
    pub mean: [f64; BATCHES],
    pub square: [f64; BATCHES],
    pub variance: [f64; BATCHES],
    /// Batches holding trials.
    pub batches: usize,
    pub n: f64,
    pub mean_value: f64,
    pub square_value: f64,
}

impl Influence {
    pub fn of(batches: &[(f64, f64, f64); BATCHES]) -> Influence {
        let n: f64 = batches.iter().map(|b| b.0).sum();
        let s: f64 = batches.iter().map(|b| b.1).sum();
        let q: f64 = batches.iter().map(|b| b.2).sum();
        let (mu, sq) = if n > 0.0 { (s / n, q / n) } else { (0.0, 0.0) };
        let per = |f: &dyn Fn(&(f64, f64, f64)) -> f64| -> [f64; BATCHES] {
            std::array::from_fn(|b| if n > 0.0 { f(&batches[b]) / n } else { 0.0 })
        };
        Influence {
            mean: per(&|b| b.1 - mu * b.0),
            square: per(&|b| b.2 - sq * b.0),
            variance: per(&|b| (b.2 - sq * b.0) - 2.0 * mu * (b.1 - mu * b.0)),
            batches: batches.iter().filter(|b| b.0 > 0.0).count(),
            n,
            mean_value: mu,
            square_value: sq,
        }
    }
}

/// u of a linear combination whose per-batch influences are `d`: the
/// batch-means variance B/(B−1) Σ d², rooted. NaN with fewer than 2 batches.
pub fn from_influences(d: &[f64], batches: usize) -> f64 {
    if batches < 2 {
        return f64::NAN;
    }
    let b = batches as f64;
    (b / (b - 1.0) * d.iter().map(|x| x * x).sum::<f64>()).sqrt()
}

/// The uncertainties of (config, response)'s statistics from its batch sums,
/// its moments and its histogram.
pub fn uncertainty(
    batches: &[(f64, f64, f64); BATCHES],
    m: &Moments,
    h: &Histogram,
) -> Uncertainty {
    let inf = Influence::of(batches);
    if m.n < 2 || inf.batches < 2 {
        return Uncertainty::UNKNOWN;
    }
    let u_mean = from_influences(&inf.mean, inf.batches);
    let u_q = from_influences(&inf.square, inf.batches);
    let u_v = from_influences(&inf.variance, inf.batches);
    let (std, rms) = (m.std(), m.rms());
    let half = |u: f64, x: f64| if x > 0.0 { u / (2.0 * x) } else { f64::NAN };
    // the position clustering, as the mean sees it
    let iid = m.std() * m.std() / m.n as f64;
    let design_effect = if u_mean.is_nan() {
        // sums that are not exact: the clustering is unknown
        f64::NAN
    } else if iid > 0.0 {
        (u_mean * u_mean / iid).max(1.0)
    } else {
        1.0
    };
    Uncertainty {
        mean: u_mean,
        std: half(u_v, std),
        rms: half(u_q, rms),
        p95: quantile_uncertainty(h, 0.95, m.n as f64, design_effect),
    }
}

/// u of the `p` quantile of |x| from `n` trials: √(deff · p(1−p)/n) over
/// the density of |x| at the quantile (a central difference over a few
/// histogram bins).
fn quantile_uncertainty(h: &Histogram, p: f64, n: f64, design_effect: f64) -> f64 {
    let cdf = Cdf::new(h);
    let q = cdf.abs_quantile(p);
    let abs_cdf = |t: f64| cdf.at(t) - cdf.at(-t);
    let width = h.bin_width();
    if !(q.is_finite() && width > 0.0 && width.is_finite()) {
        return f64::NAN;
    }
    // widen the step until it holds some probability (a sparse tail)
    let mut step = 2.0 * width;
    for _ in 0..8 {
        let lo = (q - step).max(0.0);
        let mass = abs_cdf(q + step) - abs_cdf(lo);
        if mass > 0.0 {
            let density = mass / (q + step - lo);
            return (design_effect * p * (1.0 - p) / n).sqrt() / density;
        }
        step *= 2.0;
    }
    f64::NAN
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_sums_are_exact_in_any_order_and_match_the_moments() {
        let range = (-3.0, 7.0);
        let chunks: Vec<Vec<f64>> = (0..40)
            .map(|c| {
                (0..50)
                    .map(|i| ((c * 50 + i) as f64 * 0.37).sin() * 5.0)
                    .collect()
            })
            .collect();
        let moments = |v: &[f64]| {
            let mut m = Moments::default();
            v.iter().for_each(|&x| m.push(x));
            m
        };
        let add = |order: &mut dyn Iterator<Item = usize>| {
            let mut b = BatchSums::new(1, 1);
            for c in order {
                b.at(c as u32, 0)
                    .add_chunk(chunks[c].len(), &[moments(&chunks[c])], &[range]);
            }
            b
        };
        let forward = add(&mut (0..40));
        let backward = add(&mut (0..40).rev());
        assert_eq!(forward, backward);
        let all: Vec<f64> = chunks.iter().flatten().copied().collect();
        let per = forward.batches(0, 0, scale_of(range));
        let (n, s, q): (f64, f64, f64) = per
            .iter()
            .fold((0.0, 0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
        assert_eq!(n, all.len() as f64);
        assert!((s - all.iter().sum::<f64>()).abs() < 1e-9);
        assert!((q - all.iter().map(|x| x * x).sum::<f64>()).abs() < 1e-8);
    }

    #[test]
    fn a_value_at_a_time_is_rounded_as_a_chunk_is_and_sums_like_it() {
        for v in [
            0.0,
            0.4,
            0.5,
            1.5,
            -0.5,
            -2.5,
            2.6,
            -7.49,
            0.49999999999999994,
            -0.49999999999999994,
            1e15 + 0.5,
            4503599627370495.5,
            4503599627370497.0,
            -4503599627370497.0,
            3e19,
            -3e19,
            f64::NAN,
            f64::INFINITY,
        ] {
            assert_eq!(fixed(v), v.round() as i128, "{v}");
        }
        // values one at a time give the chunk's sums, to a unit per value
        let range = (-2.0, 9.0);
        let xs: Vec<f64> = (0..300).map(|i| (i as f64 * 0.71).cos() * 8.0).collect();
        let mut one = BatchSums::new(1, 1);
        let mut chunk = BatchSums::new(1, 1);
        let f = FixedPoint::of(range);
        for &x in &xs {
            let mut at = one.at(3, 0);
            at.add_value(0, x, f);
            at.count(1);
        }
        let mut m = Moments::default();
        xs.iter().for_each(|&x| m.push(x));
        chunk.at(3, 0).add_chunk(xs.len(), &[m], &[range]);
        assert_eq!(one.n, chunk.n);
        assert!((one.sum[3] - chunk.sum[3]).abs() <= xs.len() as i128);
        let sq = (one.sq[3] - chunk.sq[3]).abs() as f64;
        assert!(sq <= 1e-9 * chunk.sq[3] as f64, "{sq}");
    }

    #[test]
    fn independent_batches_give_the_textbook_standard_error() {
        // 16 batches of iid values: u(mean) ≈ s/√N, within the estimator's
        // own scatter (15 degrees of freedom: about 18 %)
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let range = (-4.0, 4.0);
        let mut b = BatchSums::new(1, 1);
        let mut all = Moments::default();
        for pos in 0..1600u32 {
            let v: Vec<f64> = (0..64).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect();
            let mut m = Moments::default();
            v.iter().for_each(|&x| {
                m.push(x);
                all.push(x);
            });
            b.at(pos, 0).add_chunk(v.len(), &[m], &[range]);
        }
        let h = Histogram {
            lo: -1.0,
            hi: 1.0,
            bins: vec![all.n / 256; 256],
            under: 0,
            over: 0,
            min: -1.0,
            max: 1.0,
        };
        let u = uncertainty(&b.batches(0, 0, scale_of(range)), &all, &h);
        let textbook = all.std() / (all.n as f64).sqrt();
        assert!(
            (u.mean / textbook - 1.0).abs() < 0.5,
            "{} vs {textbook}",
            u.mean
        );
        // uniform on [−1, 1]: std 1/√3, its u ≈ √((μ4 − σ⁴)/(4σ²N))
        let sigma2 = 1.0 / 3.0;
        let mu4 = 1.0 / 5.0;
        let u_std = ((mu4 - sigma2 * sigma2) / (4.0 * sigma2 * all.n as f64)).sqrt();
        assert!((u.std / u_std - 1.0).abs() < 0.5, "{} vs {u_std}", u.std);
        // |x| uniform on [0, 1]: p95 = 0.95, density 1
        let u_p95 = (0.95f64 * 0.05 / all.n as f64).sqrt();
        assert!((u.p95 / u_p95 - 1.0).abs() < 0.5, "{} vs {u_p95}", u.p95);
        // one batch: unknown
        let mut one = BatchSums::new(1, 1);
        one.at(0, 0).add_chunk(1, &[all], &[range]);
        assert!(uncertainty(&one.batches(0, 0, 4.0), &all, &h).mean.is_nan());
    }

    /// A chunk of `len` values all `x`.
    fn chunk_of(x: f64, len: u32) -> Moments {
        let mut m = Moments::default();
        (0..len).for_each(|_| m.push(x));
        m
    }

    #[test]
    fn sums_too_big_for_fixed_point_are_flagged_never_wrapped() {
        // values 10¹⁰ × the pilot's scale: Σx² of one chunk of 256 is about
        // 2.8·10³⁴ units, and 10 000 chunks in one batch pass i128::MAX
        let range = (-1.0, 1.0);
        let big = chunk_of(1e10, 256);
        let mut b = BatchSums::new(1, 1);
        for _ in 0..10_000 {
            b.at(0, 0).add_chunk(256, &[big], &[range]);
        }
        let per = b.batches(0, 0, scale_of(range));
        assert!(
            per.iter().all(|(_, s, q)| s.is_nan() && q.is_nan()),
            "the sums are unknown, not wrapped: {:?} (Σx² is {:e})",
            per[0],
            2.56e6 * 1e20
        );
        assert!(b.overflowed(0, 0));
        // the uncertainties built on them are unknown, all four
        let mut all = Moments::default();
        (0..10_000).for_each(|_| all.merge(&big));
        let h = Histogram {
            lo: -1.0,
            hi: 1.0,
            bins: vec![0; 256],
            under: 0,
            over: all.n,
            min: 1e10,
            max: 1e10,
        };
        let u = uncertainty(&per, &all, &h);
        assert!(u.mean.is_nan() && u.std.is_nan() && u.rms.is_nan() && u.p95.is_nan());
        // a single value too big for a value-at-a-time sum is flagged too
        let mut one = BatchSums::new(1, 2);
        let mut at = one.at(0, 0);
        at.add_value(0, 1e30, FixedPoint::of(range));
        at.add_value(1, 0.5, FixedPoint::of(range));
        at.count(1);
        assert!(one.overflowed(0, 0) && !one.overflowed(0, 1));
        // the flag survives any order of adding (shards, threads) and is
        // the same bits
        let mut small = BatchSums::new(1, 2);
        small
            .at(0, 0)
            .add_chunk(10, &[chunk_of(0.5, 10); 2], &[range; 2]);
        let mut ab = one.clone();
        ab.add(&small);
        let mut ba = small.clone();
        ba.add(&one);
        assert_eq!(ab, ba);
        assert!(ab.overflowed(0, 0) && !ab.overflowed(0, 1));
        let mut drained = BatchSums::new(1, 2);
        small.drain_config(&mut drained, 0);
        one.drain_config(&mut drained, 0);
        assert_eq!(drained, ab);
    }

    #[test]
    fn sums_below_the_limit_are_exact_and_a_huge_count_is_refused() {
        // 4·10⁴ × the scale, the largest rms the fixed point takes in a
        // chunk of 256 (2⁸³ units of Σx²)
        let range = (-1.0, 1.0);
        let x = 4e4;
        let mut b = BatchSums::new(1, 1);
        for pos in 0..1000u32 {
            b.at(pos, 0).add_chunk(256, &[chunk_of(x, 256)], &[range]);
        }
        assert!(!b.overflowed(0, 0));
        let (n, s, q) = b
            .batches(0, 0, 1.0)
            .iter()
            .fold((0.0, 0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
        assert_eq!(n, 256_000.0);
        assert!((s / (n * x) - 1.0).abs() < 1e-12, "{s}");
        assert!((q / (n * x * x) - 1.0).abs() < 1e-12, "{q}");
        // more trials in one batch than the sums are exact for: unknown
        let mut many = BatchSums::new(1, 1);
        many.at(0, 0).add_chunk(1, &[chunk_of(0.5, 1)], &[range]);
        many.n[0] = MAX_BATCH_TRIALS + 1;
        assert!(many.overflowed(0, 0));
        assert!(many.batches(0, 0, 1.0)[0].1.is_nan());
    }
}
