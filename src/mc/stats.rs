//! Streaming statistics: moments (Welford's update, Chan's merge) and fixed
//! range histograms with under/overflow counts. Nothing here stores samples,
//! so memory does not depend on how many samples a run draws.

/// Bins per histogram. The range is fixed per (configuration, response) by
/// the engine's pilot; values outside it are counted in under/overflow and
/// still bounded by the exact `min`/`max`.
pub const BINS: usize = 256;

/// Count, mean, second central moment, min and max of a stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments {
    pub n: u64,
    pub mean: f64,
    /// Sum of squared deviations from the mean.
    pub m2: f64,
    pub min: f64,
    pub max: f64,
}

impl Default for Moments {
    fn default() -> Self {
        Moments {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

/// Pairwise sum of eight lanes in a fixed order.
#[inline(always)]
fn lanes_sum(v: &[f64; 8]) -> f64 {
    ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]))
}

impl Moments {
    /// Welford's update with one value.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let delta = x - self.mean;
        self.mean += delta / self.n as f64;
        self.m2 += delta * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Moments of a slice, two-pass (mean first, then deviations), each
    /// pass over eight interleaved lanes summed in a fixed order, so it
    /// vectorizes and stays deterministic. Used on chunks by the kernel,
    /// then merged with [`Moments::merge`].
    #[inline(always)]
    pub fn of_slice(xs: &[f64]) -> Moments {
        const L: usize = 8;
        if xs.is_empty() {
            return Moments::default();
        }
        let mut sum = [0.0f64; L];
        let mut min = [f64::INFINITY; L];
        let mut max = [f64::NEG_INFINITY; L];
        let blocks = xs.chunks_exact(L);
        let rest = blocks.remainder();
        for b in blocks {
            for k in 0..L {
                sum[k] += b[k];
                min[k] = min[k].min(b[k]);
                max[k] = max[k].max(b[k]);
            }
        }
        for (k, &x) in rest.iter().enumerate() {
            sum[k] += x;
            min[k] = min[k].min(x);
            max[k] = max[k].max(x);
        }
        let n = xs.len() as f64;
        let mean = lanes_sum(&sum) / n;
        let mut m2 = [0.0f64; L];
        let blocks = xs.chunks_exact(L);
        for b in blocks {
            for k in 0..L {
                let d = b[k] - mean;
                m2[k] += d * d;
            }
        }
        for (k, &x) in rest.iter().enumerate() {
            let d = x - mean;
            m2[k] += d * d;
        }
        Moments {
            n: xs.len() as u64,
            mean,
            m2: lanes_sum(&m2),
            min: min.iter().fold(f64::INFINITY, |a, b| a.min(*b)),
            max: max.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b)),
        }
    }

    /// Chan et al.'s pairwise merge. `self` then `other`: the order is part of
    /// the result's bits, so callers merge in a fixed order.
    #[inline]
    pub fn merge(&mut self, other: &Moments) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let n_a = self.n as f64;
        let n_b = other.n as f64;
        let n = n_a + n_b;
        let delta = other.mean - self.mean;
        self.mean += delta * (n_b / n);
        self.m2 += other.m2 + delta * delta * (n_a * n_b / n);
        self.n += other.n;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Sample standard deviation (n − 1); 0 for fewer than two values.
    pub fn std(&self) -> f64 {
        if self.n < 2 {
            0.0
        } else {
            (self.m2 / (self.n - 1) as f64).max(0.0).sqrt()
        }
    }

    /// Root mean square, sqrt(mean² + population variance).
    pub fn rms(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.mean * self.mean + self.m2 / self.n as f64)
                .max(0.0)
                .sqrt()
        }
    }
}

/// A histogram over [lo, hi) with `BINS` equal bins, plus the counts below
/// and above, and the exact min and max of all values counted.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    pub lo: f64,
    pub hi: f64,
    pub bins: Vec<u64>,
    pub under: u64,
    pub over: u64,
    pub min: f64,
    pub max: f64,
}

impl Histogram {
    pub fn total(&self) -> u64 {
        self.under + self.over + self.bins.iter().sum::<u64>()
    }

    pub fn bin_width(&self) -> f64 {
        (self.hi - self.lo) / self.bins.len().max(1) as f64
    }

    /// Empirical CDF at `x`, linear within bins; the underflow mass is spread
    /// over [min, lo) and the overflow mass over [hi, max].
    pub fn cdf(&self, x: f64) -> f64 {
        Cdf::new(self).at(x)
    }

    /// The q-quantile (0 ≤ q ≤ 1), inverting [`Histogram::cdf`].
    pub fn quantile(&self, q: f64) -> f64 {
        Cdf::new(self).quantile(q)
    }

    /// The q-quantile of |x|: the t ≥ 0 with P(−t ≤ x ≤ t) = q.
    pub fn abs_quantile(&self, q: f64) -> f64 {
        Cdf::new(self).abs_quantile(q)
    }

    /// Adds another histogram over the same range.
    pub fn add(&mut self, other: &Histogram) {
        for (a, b) in self.bins.iter_mut().zip(&other.bins) {
            *a += b;
        }
        self.under += other.under;
        self.over += other.over;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Re-bins several histograms with different ranges onto one common
    /// range (each source bin's count goes to the target bin holding its
    /// centre). Used to pool configurations for display.
    pub fn pooled(parts: &[Histogram], bins: usize) -> Histogram {
        let bins = bins.max(1);
        let lo = parts
            .iter()
            .map(|h| h.min.min(h.lo))
            .fold(f64::INFINITY, f64::min);
        let hi = parts
            .iter()
            .map(|h| h.max.max(h.hi))
            .fold(f64::NEG_INFINITY, f64::max);
        let mut out = Histogram {
            lo,
            hi,
            bins: vec![0; bins],
            under: 0,
            over: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        };
        if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
            for h in parts {
                out.bins[0] += h.total();
                out.min = out.min.min(h.min);
                out.max = out.max.max(h.max);
            }
            return out;
        }
        let w = (hi - lo) / bins as f64;
        let mut put = |x: f64, c: u64| {
            let i = (((x - lo) / w) as usize).min(bins - 1);
            out.bins[i] += c;
        };
        for h in parts {
            let hw = h.bin_width();
            for (i, &c) in h.bins.iter().enumerate() {
                if c > 0 {
                    put(h.lo + (i as f64 + 0.5) * hw, c);
                }
            }
            if h.under > 0 {
                put(0.5 * (h.min + h.lo), h.under);
            }
            if h.over > 0 {
                put(0.5 * (h.hi + h.max), h.over);
            }
        }
        for h in parts {
            out.min = out.min.min(h.min);
            out.max = out.max.max(h.max);
        }
        out
    }
}

/// A histogram's piecewise-linear CDF, with prefix sums so that one
/// evaluation is O(1) and a quantile O(log BINS).
pub struct Cdf<'a> {
    h: &'a Histogram,
    /// Cumulative count at the left edge of bin i (i = 0..=bins).
    edges: Vec<f64>,
    n: f64,
}

impl<'a> Cdf<'a> {
    pub fn new(h: &'a Histogram) -> Cdf<'a> {
        let mut edges = Vec::with_capacity(h.bins.len() + 1);
        let mut acc = h.under as f64;
        edges.push(acc);
        for &c in &h.bins {
            acc += c as f64;
            edges.push(acc);
        }
        Cdf {
            h,
            edges,
            n: h.total() as f64,
        }
    }

    pub fn at(&self, x: f64) -> f64 {
        let h = self.h;
        if self.n == 0.0 || x < h.min {
            return 0.0;
        }
        if x >= h.max {
            return 1.0;
        }
        let under = h.under as f64;
        if x < h.lo {
            let span = h.lo - h.min;
            let frac = if span > 0.0 { (x - h.min) / span } else { 1.0 };
            return under * frac / self.n;
        }
        let w = h.bin_width();
        if x < h.hi && w > 0.0 {
            let pos = (x - h.lo) / w;
            let i = (pos as usize).min(h.bins.len() - 1);
            let below = self.edges[i] + h.bins[i] as f64 * (pos - i as f64).clamp(0.0, 1.0);
            return below / self.n;
        }
        let below = self.edges[h.bins.len()];
        let span = h.max - h.hi;
        let frac = if span > 0.0 { (x - h.hi) / span } else { 0.0 };
        (below + h.over as f64 * frac.clamp(0.0, 1.0)) / self.n
    }

    /// Bisection on the monotone CDF between min and max.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.n == 0.0 {
            return f64::NAN;
        }
        let (mut a, mut b) = (self.h.min, self.h.max);
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            if self.at(m) < q {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }

    pub fn abs_quantile(&self, q: f64) -> f64 {
        if self.n == 0.0 {
            return f64::NAN;
        }
        let mut a = 0.0;
        let mut b = self.h.min.abs().max(self.h.max.abs());
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            if self.at(m) - self.at(-m) < q {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }
}

/// Index of the counting slot of `x` in the [under, bins..., over] layout:
/// 0 below `lo` (and NaN), `BINS + 1` at or above `hi`. Branch-free so the
/// kernel's loop vectorizes; the reference uses the same function.
#[inline(always)]
pub fn slot(x: f64, lo: f64, inv_width: f64) -> usize {
    // clamp in floating point, then an i32 conversion (vectorizes; a
    // saturating u64 conversion does not)
    let pos = (((x - lo) * inv_width).max(-1.0) + 1.0).min((BINS + 1) as f64);
    pos as i32 as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn data(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..n).map(|_| 3.0 + 1e-3 * rng.random::<f64>()).collect()
    }

    fn two_pass(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    }

    #[test]
    fn streaming_equals_two_pass() {
        let xs = data(10_007, 7);
        let (mean, std) = two_pass(&xs);
        let mut w = Moments::default();
        xs.iter().for_each(|x| w.push(*x));
        let mut chunked = Moments::default();
        for c in xs.chunks(256) {
            chunked.merge(&Moments::of_slice(c));
        }
        for m in [w, chunked] {
            assert_eq!(m.n, xs.len() as u64);
            assert!(
                ((m.mean - mean) / mean).abs() < 1e-14,
                "{} {}",
                m.mean,
                mean
            );
            assert!(((m.std() - std) / std).abs() < 1e-9, "{} {}", m.std(), std);
        }
        let rms = (xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64).sqrt();
        assert!(((chunked.rms() - rms) / rms).abs() < 1e-13);
        assert_eq!(
            chunked.min,
            xs.iter().cloned().fold(f64::INFINITY, f64::min)
        );
        assert_eq!(
            chunked.max,
            xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        );
    }

    fn hist_of(xs: &[f64], lo: f64, hi: f64) -> Histogram {
        let mut h = Histogram {
            lo,
            hi,
            bins: vec![0; BINS],
            under: 0,
            over: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        };
        let inv = BINS as f64 / (hi - lo);
        for &x in xs {
            match slot(x, lo, inv) {
                0 => h.under += 1,
                s if s == BINS + 1 => h.over += 1,
                s => h.bins[s - 1] += 1,
            }
            h.min = h.min.min(x);
            h.max = h.max.max(x);
        }
        h
    }

    #[test]
    fn histogram_quantiles_match_sorted_data() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut xs: Vec<f64> = (0..100_000)
            .map(|_| rng.random::<f64>() * 2.0 - 1.0)
            .collect();
        let h = hist_of(&xs, -0.8, 0.8); // deliberately narrow: tails in under/overflow
        assert_eq!(h.total(), xs.len() as u64);
        xs.sort_by(f64::total_cmp);
        let exact = |q: f64| xs[(q * (xs.len() - 1) as f64) as usize];
        for q in [0.025, 0.5, 0.95, 0.975] {
            assert!(
                (h.quantile(q) - exact(q)).abs() < 0.01,
                "q={q}: {} vs {}",
                h.quantile(q),
                exact(q)
            );
        }
        let mut abs: Vec<f64> = xs.iter().map(|x| x.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let p95 = abs[(0.95 * (abs.len() - 1) as f64) as usize];
        assert!(
            (h.abs_quantile(0.95) - p95).abs() < 0.01,
            "{} vs {p95}",
            h.abs_quantile(0.95)
        );
    }

    #[test]
    fn pooled_histogram_keeps_every_count() {
        let a = hist_of(&data(1000, 1), 3.0, 3.001);
        let b = hist_of(
            &data(500, 2).iter().map(|x| x + 1.0).collect::<Vec<_>>(),
            4.0,
            4.001,
        );
        let p = Histogram::pooled(&[a.clone(), b.clone()], 64);
        assert_eq!(p.total(), 1500);
        assert_eq!(p.min, a.min);
        assert_eq!(p.max, b.max);
    }
}
