//! The indices and their uncertainties from the batches' sums.

use super::sums::{BatchView, Pilot, SobolSums};
use super::{BATCHES, Columns};

/// An estimate and its Monte Carlo standard uncertainty (NaN when
/// unknown: fewer than two batches hold samples, or no variance).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Index {
    pub value: f64,
    pub u: f64,
}

/// What a first-order estimate's sign says. An index is never negative;
/// its estimate can be, by noise, when the index is near 0. For an index
/// that is exactly 0 about one estimate in six is negative beyond u (and
/// one in forty beyond 2u): that is noise, not a fault of the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sign {
    /// Zero or positive.
    NotNegative,
    /// Negative, and −u ≤ value < 0: consistent with a small index.
    WithinU,
    /// Below −u.
    NegativeBeyondU,
}

impl Sign {
    /// The flag printed beside the value (none when not negative).
    pub fn flag(self) -> Option<&'static str> {
        match self {
            Sign::NotNegative => None,
            Sign::WithinU => Some("within u of 0"),
            Sign::NegativeBeyondU => Some("negative beyond u"),
        }
    }
}

impl Index {
    pub fn sign(&self) -> Sign {
        if self.value >= 0.0 || self.value.is_nan() {
            Sign::NotNegative
        } else if self.value >= -self.u {
            Sign::WithinU
        } else {
            Sign::NegativeBeyondU
        }
    }
}

/// Every index of one response.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseIndices {
    /// Samples (rows of A) summed.
    pub samples: u64,
    /// Mean and variance of the response over A and B, in its unit.
    pub mean: f64,
    pub variance: f64,
    /// First-order (closed, for a group) index of every row: inputs, then groups.
    pub first: Vec<Index>,
    /// Total index of every row.
    pub total: Vec<Index>,
    /// ΣS over the inputs.
    pub sum_first: Index,
    /// 1 − ΣS: the share of the variance that is interaction.
    pub interaction: Index,
}

impl ResponseIndices {
    /// The largest 2u of any index (NaN if some u is unknown).
    pub fn widest(&self) -> f64 {
        self.first
            .iter()
            .chain(&self.total)
            .map(|i| 2.0 * i.u)
            .fold(0.0, nan_max)
    }
}

/// The largest 2u of any index of any response that varies (NaN if some u
/// is unknown). A response without variance has no indices, and is passed
/// over.
pub fn widest(all: &[ResponseIndices]) -> f64 {
    all.iter()
        .filter(|r| r.variance != 0.0)
        .map(ResponseIndices::widest)
        .fold(0.0, nan_max)
}

/// The larger of two, NaN if either is.
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// A ratio X/Y of sums and the batches' (X_b, Y_b): the value and its
/// linearised batch uncertainty.
fn ratio(x: f64, y: f64, parts: &[(f64, f64)], batches: usize) -> Index {
    let value = x / y;
    if batches < 2 || y.is_nan() || y <= 0.0 {
        return Index { value, u: f64::NAN };
    }
    let spread: f64 = parts.iter().map(|(xb, yb)| (xb - value * yb).powi(2)).sum();
    let b = batches as f64;
    Index {
        value,
        u: (b / (b - 1.0) * spread).sqrt() / y,
    }
}

/// The indices of every response from `sums`, whose matrices are
/// `columns`, in the pilot's `pilot` units.
pub fn estimate(sums: &SobolSums, columns: &Columns, pilot: &Pilot) -> Vec<ResponseIndices> {
    (0..sums.responses)
        .map(|r| estimate_response(sums, columns, pilot, r))
        .collect()
}

fn estimate_response(
    sums: &SobolSums,
    columns: &Columns,
    pilot: &Pilot,
    r: usize,
) -> ResponseIndices {
    let views: Vec<BatchView<'_>> = (0..BATCHES)
        .map(|b| sums.batch(b, r))
        .filter(|v| v.n > 0.0)
        .collect();
    let batches = views.len();
    let n: f64 = views.iter().map(|v| v.n).sum();
    let base = views.iter().fold([0.0; 4], |mut t, v| {
        for (a, x) in t.iter_mut().zip(v.base()) {
            *a += x;
        }
        t
    });
    let [sa, sb, qa, qb] = base;
    // the pooled mean of A and B, and Y = N·V = ½Σ(z_A − m)² + ½Σ(z_B − m)²
    let m = (sa + sb) / (2.0 * n);
    let y = 0.5 * (qa + qb) - n * m * m;
    let y_parts: Vec<f64> = views
        .iter()
        .map(|v| {
            let [sa, sb, qa, qb] = v.base();
            0.5 * (qa + qb) - m * (sa + sb) + v.n * m * m
        })
        .collect();
    // per matrix, batch by batch: X of S, Σ(z_B − m)·d, and of ST, ½Σd²
    let of_column = |c: usize| -> (Vec<f64>, Vec<f64>) {
        views
            .iter()
            .map(|v| {
                let [p, d, q] = v.column(c);
                (p - m * d, 0.5 * q)
            })
            .unzip()
    };
    let index = |x_b: &[f64]| {
        let parts: Vec<(f64, f64)> = x_b.iter().copied().zip(y_parts.iter().copied()).collect();
        ratio(x_b.iter().sum(), y, &parts, batches)
    };
    let per_column: Vec<(Index, Index, Vec<f64>)> = (0..columns.len())
        .map(|c| {
            let (xs, xt) = of_column(c);
            (index(&xs), index(&xt), xs)
        })
        .collect();
    let mut first = Vec::with_capacity(columns.of_row.len());
    let mut total = Vec::with_capacity(columns.of_row.len());
    // ΣS over the inputs: the sum of their X, batch by batch
    let mut sum_b = vec![0.0; batches];
    for (row, &c) in columns.of_row.iter().enumerate() {
        let (s, st, xs) = &per_column[c];
        first.push(*s);
        total.push(*st);
        if row < columns.inputs {
            for (a, x) in sum_b.iter_mut().zip(xs) {
                *a += x;
            }
        }
    }
    let sum_first = index(&sum_b);
    let (centre, scale) = (pilot.centre[r], pilot.scale[r]);
    ResponseIndices {
        samples: n as u64,
        mean: centre + m * scale,
        variance: y / n * scale * scale,
        first,
        total,
        sum_first,
        interaction: Index {
            value: 1.0 - sum_first.value,
            u: sum_first.u,
        },
    }
}
