//! Paired comparison of two designs: Δ = B − A of every statistic, with the
//! Monte Carlo uncertainty of the difference.
//!
//! Both sides are run with the same keyed random streams (the same seed,
//! working volume and sizes), so side A and side B see the same targets and
//! the same unit draws of every source they share, each scaled by its own
//! half-width. Their batches (position p in batch p mod 16, or robot r in a
//! calibrated study) are then the same positions or robots, and the
//! uncertainty of the difference comes from the batch-by-batch differences
//! of the linearised contributions (see [`crate::mc::uncertainty`]):
//!
//! * mean, rms and std: u²(Δ) = B/(B−1) · Σ_b (d^B_b − d^A_b)², with d the
//!   influence of batch b on each side's statistic. A design compared with
//!   itself gives d^B = d^A, so Δ = 0 and u(Δ) = 0 exactly.
//! * p95 (a quantile; the batch sums hold moments, not counts below it):
//!   u²(Δ) = (u_A − u_B)² + 2 (1 − ρ) u_A u_B, with ρ the correlation of
//!   the two sides' batch influences on the mean square (the magnitude the
//!   percentile measures). An approximation, exact for ρ = 1 (u(Δ) = |u_A −
//!   u_B|, 0 for a design against itself) and for ρ = 0 (independent runs).
//!
//! The independent uncertainty √(u_A² + u_B²) is what two unpaired runs
//! would give; its ratio to u(Δ) is the variance reduction the pairing buys.
//! Without pairing (`--unpaired`, or sides whose batches hold different
//! positions), u(Δ) is the independent one.

pub mod pairing;

use crate::mc::map::WorkspaceMap;
use crate::mc::uncertainty::{BATCHES, Influence, from_influences};
use crate::mc::{StatsTable, Summary};
use crate::study::{Response, Statistic};

pub use pairing::{Pairing, Unpaired, pairing};

/// One side of a comparison: a statistics table and its configuration.
#[derive(Clone, Copy)]
pub struct Side<'a> {
    pub table: &'a StatsTable,
    pub config: usize,
}

/// A value with its standard uncertainty (NaN: unknown).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Valued {
    pub value: f64,
    pub u: f64,
}

/// B − A of one response and statistic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delta {
    pub response: Response,
    pub statistic: Statistic,
    pub a: Valued,
    pub b: Valued,
    /// B − A, with its uncertainty from the paired batches (or the
    /// independent one when the sides are not paired).
    pub delta: Valued,
    /// √(u_A² + u_B²): the uncertainty of the difference of two
    /// independent runs.
    pub u_independent: f64,
    /// Correlation of the two sides' batch influences (0 when unpaired):
    /// how much of the difference's noise the pairing cancels.
    pub correlation: f64,
}

impl Delta {
    /// Δ in % of A (NaN when A is 0 or unknown).
    pub fn percent(&self) -> f64 {
        if self.a.value != 0.0 && self.a.value.is_finite() {
            100.0 * self.delta.value / self.a.value.abs()
        } else {
            f64::NAN
        }
    }

    /// u of the independent difference over u(Δ): how many times smaller
    /// the paired uncertainty is (NaN when u(Δ) is 0 or unknown).
    pub fn variance_reduction(&self) -> f64 {
        if self.delta.u > 0.0 && self.u_independent.is_finite() {
            self.u_independent / self.delta.u
        } else {
            f64::NAN
        }
    }

    /// |Δ| > 2u(Δ): a difference beyond the Monte Carlo uncertainty. A
    /// difference with u(Δ) = 0 is beyond it when it is not 0.
    pub fn significant(&self) -> bool {
        let (d, u) = (self.delta.value, self.delta.u);
        d.is_finite() && u.is_finite() && d.abs() > 2.0 * u
    }
}

/// What a difference is computed from: a summary with its uncertainties
/// and the per-batch (n, Σx, Σx²) behind them (of a configuration in a
/// table, or of a map's cell).
#[derive(Clone, Copy, Debug)]
pub struct Stats {
    pub summary: Summary,
    pub batches: [(f64, f64, f64); BATCHES],
}

impl Stats {
    /// `response` (its row) of `side`'s configuration.
    pub fn of(side: Side<'_>, response: usize) -> Stats {
        Stats {
            summary: side.table.summary(side.config, response),
            batches: side.table.batch_sums(side.config, response),
        }
    }

    /// `response` (its row) of a map's `cells`, pooled.
    pub fn of_cells(
        map: &WorkspaceMap,
        cells: impl IntoIterator<Item = usize> + Clone,
        response: usize,
    ) -> Stats {
        Stats {
            summary: map.summary_of(cells.clone(), response),
            batches: map.batch_sums_of(cells, response),
        }
    }

    /// The per-batch influences of `statistic` (over this side's N), and
    /// the number of batches holding trials.
    fn influences(&self, statistic: Statistic) -> ([f64; BATCHES], usize) {
        let inf = Influence::of(&self.batches);
        let s = &self.summary;
        let half = |d: &[f64; BATCHES], x: f64| -> [f64; BATCHES] {
            std::array::from_fn(|b| if x > 0.0 { d[b] / (2.0 * x) } else { f64::NAN })
        };
        let d = match statistic {
            Statistic::Mean => inf.mean,
            Statistic::Rms => half(&inf.square, s.rms),
            Statistic::Std => half(&inf.variance, s.std),
            // the magnitude the percentile measures
            Statistic::P95 => inf.square,
        };
        (d, inf.batches)
    }
}

/// Correlation of two influence vectors: Σab / √(Σa² Σb²), in [−1, 1]
/// (exactly 1 for a vector against itself, as √(x²) = x in floating
/// point; 0 when either is 0).
fn correlation(a: &[f64; BATCHES], b: &[f64; BATCHES]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let aa: f64 = a.iter().map(|x| x * x).sum();
    let bb: f64 = b.iter().map(|x| x * x).sum();
    if aa > 0.0 && bb > 0.0 {
        (ab / (aa * bb).sqrt()).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

/// B − A of `statistic`, paired batch by batch when `paired` (and both
/// sides hold trials in the same number of batches, at least 2).
pub fn delta_of(
    a: &Stats,
    b: &Stats,
    response: Response,
    statistic: Statistic,
    paired: bool,
) -> Delta {
    let va = Valued {
        value: a.summary.get(statistic),
        u: a.summary.u_of(statistic),
    };
    let vb = Valued {
        value: b.summary.get(statistic),
        u: b.summary.u_of(statistic),
    };
    let u_independent = va.u.hypot(vb.u);
    let (da, na) = a.influences(statistic);
    let (db, nb) = b.influences(statistic);
    let paired = paired && na == nb && na >= 2 && va.u.is_finite() && vb.u.is_finite();
    let rho = if paired { correlation(&da, &db) } else { 0.0 };
    let u = if !paired {
        u_independent
    } else if statistic == Statistic::P95 {
        let (ua, ub) = (va.u, vb.u);
        ((ua - ub) * (ua - ub) + 2.0 * (1.0 - rho) * ua * ub)
            .max(0.0)
            .sqrt()
    } else {
        let d: [f64; BATCHES] = std::array::from_fn(|i| db[i] - da[i]);
        from_influences(&d, na)
    };
    Delta {
        response,
        statistic,
        a: va,
        b: vb,
        delta: Valued {
            value: vb.value - va.value,
            u,
        },
        u_independent,
        correlation: rho,
    }
}

/// B − A of `statistic` of response `ra` of side A and `rb` of side B
/// (their rows in each table).
pub fn delta(
    a: Side<'_>,
    b: Side<'_>,
    (response, ra, rb): (Response, usize, usize),
    statistic: Statistic,
    paired: bool,
) -> Delta {
    delta_of(
        &Stats::of(a, ra),
        &Stats::of(b, rb),
        response,
        statistic,
        paired,
    )
}

/// B − A of `statistic` of `response` in `cells` (pooled) of two maps of
/// the same grid (the same working volume and cut): one cell's is what
/// `compare --map` reports per cell and the explorer's map shows. `None`
/// when a map does not hold the response.
pub fn cells_delta(
    a: &WorkspaceMap,
    b: &WorkspaceMap,
    cells: impl IntoIterator<Item = usize> + Clone,
    (response, statistic): (Response, Statistic),
    paired: bool,
) -> Option<Delta> {
    let (ra, rb) = (a.response_index(response)?, b.response_index(response)?);
    Some(delta_of(
        &Stats::of_cells(a, cells.clone(), ra),
        &Stats::of_cells(b, cells, rb),
        response,
        statistic,
        paired,
    ))
}

/// Every (response, statistic) asked for that both tables hold, in A's
/// response order.
pub fn deltas(
    a: Side<'_>,
    b: Side<'_>,
    responses: &[Response],
    statistics: &[Statistic],
    paired: bool,
) -> Vec<Delta> {
    let mut out = Vec::new();
    for &response in responses {
        let (Some(ra), Some(rb)) = (
            a.table.response_index(response),
            b.table.response_index(response),
        ) else {
            continue;
        };
        for &statistic in statistics {
            out.push(delta(a, b, (response, ra, rb), statistic, paired));
        }
    }
    out
}

/// The verdict line: the statistics whose |Δ| > 2u(Δ), or none.
pub fn verdict(deltas: &[Delta]) -> Vec<&Delta> {
    deltas.iter().filter(|d| d.significant()).collect()
}
