//! The pick-freeze sums: per chunk in f64 ([`ChunkSums`]), then per batch
//! in fixed point ([`SobolSums`]), which adds exactly in any order.
//!
//! Values enter centred and scaled by the [`Pilot`]: z = (y − c)/s. Per
//! batch and response the sums are Σz_A, Σz_B, Σz_A², Σz_B², and per
//! matrix AB (its values z_C, d = z_C − z_A) Σz_B·d, Σd and Σd².

use serde::{Deserialize, Serialize};

use super::{BATCHES, CHUNK};

/// Fixed-point units per unit of a centred, scaled sum: 2⁴⁸. A chunk's
/// sum of squares of values up to 10⁸ pilot scales still fits an i128
/// (256 · 10¹⁶ · 2⁴⁸ < 2¹²⁶); the rounding, 2⁻⁴⁹ per chunk sum, is far
/// below any index's uncertainty.
const FIXED: f64 = (1u64 << 48) as f64;

/// Largest |z| of A and B and |d| of a matrix AB a sample may have:
/// beyond it (10⁸ pilot scales) the sample is left out, as a non-finite
/// one is ([`keeps`]).
pub const Z_LIMIT: f64 = 1e8;

/// Whether a centred, scaled value (z of A or B, or d = z_C − z_A) lets its
/// sample be summed: finite and within [`Z_LIMIT`].
#[inline(always)]
pub fn keeps(z: f64) -> bool {
    z.abs() <= Z_LIMIT
}

/// Base sums per response: Σz_A, Σz_B, Σz_A², Σz_B².
const BASE: usize = 4;
/// Sums per response and matrix AB: Σz_B·d, Σd, Σd².
const PER_COLUMN: usize = 3;

/// The centre and scale of each response, from a pilot chunk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pilot {
    pub centre: Vec<f64>,
    pub scale: Vec<f64>,
}

impl Pilot {
    /// Mean and standard deviation of each row of `values` (`[response]`
    /// rows of `stride`, the first `n` of each), over its finite values; the
    /// scale falls back to |mean|, then 1, where the spread is 0.
    pub fn of(values: &[f64], stride: usize, n: usize, responses: usize) -> Pilot {
        let mut centre = Vec::with_capacity(responses);
        let mut scale = Vec::with_capacity(responses);
        for r in 0..responses {
            let row = &values[r * stride..r * stride + n];
            let finite = || row.iter().copied().filter(|v| v.is_finite());
            let count = finite().count().max(1) as f64;
            let mean = finite().sum::<f64>() / count;
            let var = finite().map(|v| (v - mean) * (v - mean)).sum::<f64>() / count;
            let std = var.sqrt();
            let s = if std > 0.0 && std.is_finite() {
                std
            } else if mean != 0.0 && mean.is_finite() {
                mean.abs()
            } else {
                1.0
            };
            centre.push(if mean.is_finite() { mean } else { 0.0 });
            scale.push(s);
        }
        Pilot { centre, scale }
    }

    /// Response `r`'s (centre, 1/scale).
    #[inline(always)]
    pub fn of_response(&self, r: usize) -> (f64, f64) {
        (self.centre[r], 1.0 / self.scale[r])
    }
}

/// One chunk's sums in f64, `[response][slot]`, each summed over the
/// chunk's samples in order (four lanes, combined in a fixed order).
#[derive(Clone, Debug)]
pub struct ChunkSums {
    responses: usize,
    columns: usize,
    /// Samples summed.
    pub n: usize,
    f: Vec<f64>,
}

impl ChunkSums {
    pub fn new(responses: usize, columns: usize) -> ChunkSums {
        ChunkSums {
            responses,
            columns,
            n: 0,
            f: vec![0.0; responses * (BASE + PER_COLUMN * columns)],
        }
    }

    fn slots(&self) -> usize {
        BASE + PER_COLUMN * self.columns
    }

    /// Starts a chunk of `n` samples.
    pub fn clear(&mut self, n: usize) {
        debug_assert!(n <= CHUNK);
        self.n = n;
        self.f.fill(0.0);
    }

    /// Whether every sample of the chunk is kept by [`keeps`], as the sums
    /// show: every Σz_A², Σz_B² and Σd² at most [`Z_LIMIT`]² (each term is
    /// at most its sum; a value that is not finite makes its sums fail too).
    pub fn in_range(&self) -> bool {
        let limit = Z_LIMIT * Z_LIMIT;
        self.f.chunks_exact(self.slots()).all(|slots| {
            let (base, columns) = slots.split_at(BASE);
            base[2] <= limit
                && base[3] <= limit
                && columns.chunks_exact(PER_COLUMN).all(|c| c[2] <= limit)
                && slots.iter().all(|x| x.is_finite())
        })
    }

    /// The sums of A and B of response `r` (their centred, scaled values,
    /// `n` each).
    #[inline(always)]
    pub fn base(&mut self, r: usize, za: &[f64], zb: &[f64]) {
        let at = r * self.slots();
        let [sa, sb, qa, qb] = base_sums(&za[..self.n], &zb[..self.n]);
        self.f[at..at + BASE].copy_from_slice(&[sa, sb, qa, qb]);
    }

    /// The sums of matrix `c` of response `r`: its raw values `y`, centred
    /// and scaled by (`centre`, `inv_scale`) here.
    #[inline(always)]
    pub fn column(
        &mut self,
        r: usize,
        c: usize,
        (za, zb): (&[f64], &[f64]),
        y: &[f64],
        (centre, inv_scale): (f64, f64),
    ) {
        let at = r * self.slots() + BASE + PER_COLUMN * c;
        let n = self.n;
        let sums = column_sums(&za[..n], &zb[..n], &y[..n], centre, inv_scale);
        self.f[at..at + PER_COLUMN].copy_from_slice(&sums);
    }

    /// [`ChunkSums::base`] over the samples `keep` marks only.
    pub fn base_kept(&mut self, r: usize, za: &[f64], zb: &[f64], keep: &[bool]) {
        let at = r * self.slots();
        let mut s = [0.0; BASE];
        for t in (0..self.n).filter(|&t| keep[t]) {
            s[0] += za[t];
            s[1] += zb[t];
            s[2] += za[t] * za[t];
            s[3] += zb[t] * zb[t];
        }
        self.f[at..at + BASE].copy_from_slice(&s);
    }

    /// [`ChunkSums::column`] over the samples `keep` marks only.
    pub fn column_kept(
        &mut self,
        r: usize,
        c: usize,
        (za, zb): (&[f64], &[f64]),
        y: &[f64],
        (centre, inv_scale): (f64, f64),
        keep: &[bool],
    ) {
        let at = r * self.slots() + BASE + PER_COLUMN * c;
        let mut s = [0.0; PER_COLUMN];
        for t in (0..self.n).filter(|&t| keep[t]) {
            let d = (y[t] - centre) * inv_scale - za[t];
            s[0] += zb[t] * d;
            s[1] += d;
            s[2] += d * d;
        }
        self.f[at..at + PER_COLUMN].copy_from_slice(&s);
    }
}

/// Σz_A, Σz_B, Σz_A², Σz_B², four lanes.
#[inline(always)]
fn base_sums(za: &[f64], zb: &[f64]) -> [f64; BASE] {
    let mut acc = [[0.0f64; 4]; BASE];
    let full = za.len() / 4 * 4;
    for (a, b) in za[..full].chunks_exact(4).zip(zb[..full].chunks_exact(4)) {
        for l in 0..4 {
            acc[0][l] += a[l];
            acc[1][l] += b[l];
            acc[2][l] += a[l] * a[l];
            acc[3][l] += b[l] * b[l];
        }
    }
    for (a, b) in za[full..].iter().zip(&zb[full..]) {
        acc[0][0] += a;
        acc[1][0] += b;
        acc[2][0] += a * a;
        acc[3][0] += b * b;
    }
    acc.map(lanes)
}

/// Σz_B·d, Σd, Σd² with d = (y − centre)·inv_scale − z_A, four lanes.
#[inline(always)]
fn column_sums(za: &[f64], zb: &[f64], y: &[f64], centre: f64, inv: f64) -> [f64; PER_COLUMN] {
    let mut acc = [[0.0f64; 4]; PER_COLUMN];
    let full = za.len() / 4 * 4;
    for ((a, b), c) in za[..full]
        .chunks_exact(4)
        .zip(zb[..full].chunks_exact(4))
        .zip(y[..full].chunks_exact(4))
    {
        for l in 0..4 {
            let d = (c[l] - centre) * inv - a[l];
            acc[0][l] += b[l] * d;
            acc[1][l] += d;
            acc[2][l] += d * d;
        }
    }
    for ((a, b), c) in za[full..].iter().zip(&zb[full..]).zip(&y[full..]) {
        let d = (c - centre) * inv - a;
        acc[0][0] += b * d;
        acc[1][0] += d;
        acc[2][0] += d * d;
    }
    acc.map(lanes)
}

#[inline(always)]
fn lanes(l: [f64; 4]) -> f64 {
    (l[0] + l[1]) + (l[2] + l[3])
}

/// The sums of every batch, in fixed point: `n` is `[batch]`, `sums`
/// `[batch][response][slot]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SobolSums {
    pub responses: usize,
    pub columns: usize,
    /// Samples summed per batch.
    pub n: Vec<u64>,
    pub sums: Vec<i128>,
    /// Samples left out: an evaluation infeasible, not finite, or beyond
    /// [`Z_LIMIT`].
    pub left_out: u64,
}

/// A sum in fixed point (the value is finite and in range: see [`FIXED`]).
#[inline]
fn fixed(x: f64) -> i128 {
    (x * FIXED).round() as i128
}

impl SobolSums {
    pub fn new(responses: usize, columns: usize) -> SobolSums {
        SobolSums {
            responses,
            columns,
            n: vec![0; BATCHES],
            sums: vec![0; BATCHES * responses * (BASE + PER_COLUMN * columns)],
            left_out: 0,
        }
    }

    fn slots(&self) -> usize {
        BASE + PER_COLUMN * self.columns
    }

    /// Adds the sums of chunk number `chunk` (its batch: chunk mod 16).
    pub fn add_chunk(&mut self, chunk: u64, sums: &ChunkSums) {
        debug_assert_eq!(
            (sums.responses, sums.columns),
            (self.responses, self.columns)
        );
        let b = (chunk % BATCHES as u64) as usize;
        self.n[b] += sums.n as u64;
        let width = self.responses * self.slots();
        for (a, x) in self.sums[b * width..(b + 1) * width]
            .iter_mut()
            .zip(&sums.f)
        {
            *a += fixed(*x);
        }
    }

    /// Adds `other` (same shape) in: exact, in any order.
    pub fn add(&mut self, other: &SobolSums) {
        for (a, b) in self.n.iter_mut().zip(&other.n) {
            *a += b;
        }
        for (a, b) in self.sums.iter_mut().zip(&other.sums) {
            *a = a.wrapping_add(*b);
        }
        self.left_out += other.left_out;
    }

    /// Samples summed, all batches.
    pub fn samples(&self) -> u64 {
        self.n.iter().sum()
    }

    /// The f64 value of batch `b`'s sums of response `r`: base sums, then
    /// per column.
    pub(super) fn batch(&self, b: usize, r: usize) -> BatchView<'_> {
        let at = (b * self.responses + r) * self.slots();
        BatchView {
            n: self.n[b] as f64,
            sums: &self.sums[at..at + self.slots()],
        }
    }
}

/// One batch's sums of one response.
pub(super) struct BatchView<'a> {
    pub n: f64,
    sums: &'a [i128],
}

impl BatchView<'_> {
    fn get(&self, k: usize) -> f64 {
        self.sums[k] as f64 / FIXED
    }
    /// (Σz_A, Σz_B, Σz_A², Σz_B²).
    pub fn base(&self) -> [f64; BASE] {
        std::array::from_fn(|k| self.get(k))
    }
    /// (Σz_B·d, Σd, Σd²) of matrix `c`.
    pub fn column(&self, c: usize) -> [f64; PER_COLUMN] {
        std::array::from_fn(|k| self.get(BASE + PER_COLUMN * c + k))
    }
}
