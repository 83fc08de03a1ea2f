//! The cheapest half-widths on the models: minimise Σ C_j(t_j) subject to
//! P_c(t) ≤ B_c for every check c, each t_j in its range or one of its
//! grades.
//!
//! Continuous factors are solved in x = ln t (tolerances span decades; the
//! box becomes simple bounds) by a log-barrier interior-point method with
//! damped Newton steps. The cost a + b·e^(−kx) is convex in x, and so is a
//! model polynomial with non-negative coefficients (a posynomial in e^x),
//! so the problem is convex in the usual case: the closed Lagrange form of
//! the pure RSS case, t_j^(k+2) ∝ b_j / c_j, is its solution without
//! bounds and with one check. Negative cross terms (sampling covariances)
//! make it only locally convex; the Newton steps are regularised.
//!
//! Then every factor is loosened as far as the models allow, those with
//! the largest saving first: loosening never costs more (C is
//! non-increasing), so among allocations of equal cost the loosest is
//! taken, and a factor whose cost does not depend on its tolerance goes to
//! its loosest value unless tightening it lets priced factors loosen.
//!
//! Graded factors: every combination of grades when there are few (with
//! the continuous factors solved for each, and pruned by a lower bound),
//! else a local search from the tightest grades: loosen one factor one
//! grade, or tighten one and loosen another, whichever saves most, until
//! nothing saves.

use nalgebra::{DMatrix, DVector};

use super::cost::{Domain, FactorCost};
use super::model::Model;

/// One check on the models: P(t) ≤ `bound`.
#[derive(Clone, Copy, Debug)]
pub struct Constraint<'a> {
    pub model: &'a Model,
    pub bound: f64,
}

impl Constraint<'_> {
    fn excess(&self, t: &[f64]) -> f64 {
        self.model.poly.at(t) - self.bound
    }
}

/// A point and its total cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    pub t: Vec<f64>,
    pub cost: f64,
}

/// Combinations of grades enumerated when there are no continuous factors.
const ENUMERATE_DISCRETE: u128 = 1 << 20;
/// … and when each needs a continuous solve.
const ENUMERATE_MIXED: u128 = 2048;
/// Points of the continuous factors' box scanned for starts, per solve,
/// when a model is not monotone (shared by the grade combinations, at
/// least [`SCAN_LEAST`] and at most [`SCAN_MOST`] each).
const SCAN_POINTS: usize = 1 << 14;
const SCAN_LEAST: usize = 64;
const SCAN_MOST: usize = 4096;
/// The cheapest strictly feasible scanned points the barrier starts from
/// (one for each grade combination of a mixed problem).
const SCAN_STARTS: usize = 4;
/// Grade combinations scanned for a feasible start of the local search
/// when the tightest grades break a check.
const SCAN_CHOICES: usize = 256;

/// Σ C_j(t_j) (NaN when a half-width has no price).
pub fn total_cost(factors: &[FactorCost], t: &[f64]) -> f64 {
    factors
        .iter()
        .zip(t)
        .map(|(f, &t)| f.cost_at(t).unwrap_or(f64::NAN))
        .sum()
}

/// Every factor at its tightest allowed half-width.
pub fn tightest(factors: &[FactorCost]) -> Vec<f64> {
    factors.iter().map(|f| f.range().0).collect()
}

pub fn feasible(constraints: &[Constraint], t: &[f64]) -> bool {
    constraints.iter().all(|c| c.excess(t) <= 0.0)
}

/// The cheapest point on the models, `None` when even the tightest one
/// breaks a check.
pub fn solve(factors: &[FactorCost], constraints: &[Constraint]) -> Option<Solution> {
    let graded: Vec<usize> = (0..factors.len())
        .filter(|&j| factors[j].is_graded())
        .collect();
    let free: Vec<usize> = (0..factors.len())
        .filter(|&j| {
            let (lo, hi) = factors[j].range();
            !factors[j].is_graded() && lo < hi
        })
        .collect();
    let choices: Vec<usize> = graded.iter().map(|&j| options(&factors[j]).len()).collect();
    let combos = choices
        .iter()
        .fold(1u128, |n, &c| n.saturating_mul(c as u128));
    let limit = if free.is_empty() {
        ENUMERATE_DISCRETE
    } else {
        ENUMERATE_MIXED
    };
    let enumerated = combos <= limit;
    let (scan, starts) = match (free.is_empty(), enumerated) {
        (true, _) => (0, 0),
        (false, true) if combos == 1 => (SCAN_MOST, SCAN_STARTS),
        (false, true) => (
            (SCAN_POINTS / combos as usize).clamp(SCAN_LEAST, SCAN_MOST),
            1,
        ),
        (false, false) => (SCAN_LEAST, 1),
    };
    let problem = Problem {
        factors,
        constraints,
        graded,
        free,
        scan,
        starts,
    };
    if enumerated {
        problem.enumerate(&choices)
    } else {
        problem.local_search(&choices)
    }
}

/// Significant digits a continuous half-width is given with.
pub const DIGITS: i32 = 3;

/// `t` with each continuous half-width rounded down to [`DIGITS`]
/// significant digits (as a drawing gives it; down, so the models still
/// hold), not below its range. The rounded number is n / 10^d, the double
/// nearest the decimal, so it is written and read back as those digits.
pub fn round_down(factors: &[FactorCost], t: &[f64]) -> Vec<f64> {
    factors
        .iter()
        .zip(t)
        .map(|(f, &x)| {
            if f.is_graded() || x <= 0.0 || !x.is_finite() {
                return x;
            }
            let (lo, hi) = f.range();
            if x >= hi {
                return hi;
            }
            let d = DIGITS - 1 - x.log10().floor() as i32;
            let scale = 10f64.powi(d.abs());
            let rounded = if d >= 0 {
                (x * scale * (1.0 + 1e-12)).floor() / scale
            } else {
                (x / scale * (1.0 + 1e-12)).floor() * scale
            };
            rounded.clamp(lo, hi)
        })
        .collect()
}

/// For each check: whether it holds the answer back on the models, that
/// is, loosening every factor not at its loosest by 1 % (a graded one by
/// one grade) at once would break it. All at once, so that the slack the
/// rounding of many half-widths leaves does not hide a limit; a check is
/// never binding when every factor is at its loosest.
pub fn binding(factors: &[FactorCost], constraints: &[Constraint], t: &[f64]) -> Vec<bool> {
    let mut p = t.to_vec();
    let mut moved = false;
    for (j, f) in factors.iter().enumerate() {
        let looser = match &f.domain {
            Domain::Continuous { max, .. } => {
                (t[j] < max * (1.0 - 1e-9)).then(|| (t[j] * 1.01).min(*max))
            }
            Domain::Graded { options, .. } => options
                .iter()
                .find(|o| o.half_width > t[j] * (1.0 + 1e-9))
                .map(|o| o.half_width),
        };
        if let Some(looser) = looser {
            p[j] = looser;
            moved = true;
        }
    }
    constraints
        .iter()
        .map(|con| moved && con.excess(&p) > 0.0)
        .collect()
}

fn options(f: &FactorCost) -> &[super::cost::GradeOption] {
    match &f.domain {
        Domain::Graded { options, .. } => options,
        Domain::Continuous { .. } => &[],
    }
}

struct Problem<'a> {
    factors: &'a [FactorCost],
    constraints: &'a [Constraint<'a>],
    graded: Vec<usize>,
    /// Continuous factors with a range (min < max).
    free: Vec<usize>,
    /// Points scanned, and starts taken from them, when a model is not
    /// monotone over the continuous factors (see [`Problem::evaluate`]).
    scan: usize,
    starts: usize,
}

impl Problem<'_> {
    /// The base point of a grade choice: graded factors at their grades,
    /// continuous ones at their tightest.
    fn base(&self, choice: &[usize]) -> Vec<f64> {
        let mut t = tightest(self.factors);
        for (g, &j) in self.graded.iter().enumerate() {
            t[j] = options(&self.factors[j])[choice[g]].half_width;
        }
        t
    }

    /// The best point with the graded factors at `choice`.
    ///
    /// From the tightest point when every model grows with every
    /// continuous half-width (then the tightest point is the most feasible
    /// one and the problem is convex in the usual case). Where a model
    /// falls as some half-width grows (calibration absorbing an error, or
    /// a fit with negative cross terms), the tightest point may break a
    /// check that looser points meet, and the barrier may stop in a local
    /// minimum: then the box is also scanned (a Halton sequence in ln t)
    /// and the barrier run from the cheapest strictly feasible points. A
    /// point so found replaces the one from the tightest point only when
    /// clearly cheaper.
    fn evaluate(&self, choice: &[usize]) -> Option<Solution> {
        let base = self.base(choice);
        let mut best = self.tightest_descent(&base);
        if self.scan == 0 || monotone(self.factors, self.constraints, &base, &self.free) {
            return best;
        }
        for x in self.scanned_starts(&base) {
            let Some(t) = descend_from(self.factors, self.constraints, &base, &self.free, x) else {
                continue;
            };
            let t = loosen(self.factors, self.constraints, t, &self.free);
            if !feasible(self.constraints, &t) {
                continue;
            }
            let s = Solution {
                cost: total_cost(self.factors, &t),
                t,
            };
            if best
                .as_ref()
                .is_none_or(|b| s.cost < b.cost - 1e-6 * b.cost.abs())
            {
                best = Some(s);
            }
        }
        best
    }

    /// The point from the tightest one (`None` when it breaks a check).
    fn tightest_descent(&self, base: &[f64]) -> Option<Solution> {
        if !feasible(self.constraints, base) {
            return None;
        }
        let t = if self.free.is_empty() {
            base.to_vec()
        } else {
            continuous(self.factors, self.constraints, base, &self.free)?
        };
        let t = loosen(self.factors, self.constraints, t, &self.free);
        let cost = total_cost(self.factors, &t);
        Some(Solution { t, cost })
    }

    /// The cheapest strictly feasible points of a scan of the continuous
    /// factors' box (in x = ln t), the others at `base`.
    fn scanned_starts(&self, base: &[f64]) -> Vec<Vec<f64>> {
        let barrier = Barrier::new(self.factors, self.constraints, &self.free, base);
        let mut found: Vec<(f64, Vec<f64>)> = Vec::new();
        for i in 1..=self.scan {
            let x: Vec<f64> = (0..self.free.len())
                .map(|a| {
                    let u = halton(i, a);
                    barrier.lo[a] + u * (barrier.hi[a] - barrier.lo[a])
                })
                .collect();
            if barrier.value(&x, 0.0).is_some() {
                found.push((barrier.cost(&x), x));
            }
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        found
            .into_iter()
            .take(self.starts)
            .map(|(_, x)| x)
            .collect()
    }

    /// Whether `a` is better than `b`: cheaper, or as cheap and looser.
    fn better(a: &Solution, b: &Solution) -> bool {
        let tol = 1e-12 * a.cost.abs().max(b.cost.abs()).max(1e-300);
        if a.cost < b.cost - tol {
            return true;
        }
        if a.cost > b.cost + tol {
            return false;
        }
        let looseness = |s: &Solution| s.t.iter().map(|t| t.ln()).sum::<f64>();
        looseness(a) > looseness(b)
    }

    fn enumerate(&self, choices: &[usize]) -> Option<Solution> {
        let mut choice = vec![0usize; choices.len()];
        let mut best: Option<Solution> = None;
        // the continuous factors cost at least their cost at their loosest
        let floor: f64 = self
            .free
            .iter()
            .map(|&j| {
                let (_, hi) = self.factors[j].range();
                self.factors[j].cost_at(hi).unwrap_or(0.0)
            })
            .sum();
        // factors without a choice: continuous ones with min = max
        let fixed: f64 = (0..self.factors.len())
            .filter(|j| !self.graded.contains(j) && !self.free.contains(j))
            .map(|j| {
                self.factors[j]
                    .cost_at(self.factors[j].range().0)
                    .unwrap_or(0.0)
            })
            .sum();
        loop {
            let discrete: f64 = self
                .graded
                .iter()
                .enumerate()
                .map(|(g, &j)| options(&self.factors[j])[choice[g]].cost)
                .sum();
            // a lower bound of the cost of this choice (exact without
            // continuous factors)
            let bound = discrete + fixed + floor;
            let hopeful = best
                .as_ref()
                .is_none_or(|b| bound <= b.cost + 1e-12 * b.cost.abs().max(1e-300));
            if hopeful
                && let Some(s) = self.evaluate(&choice)
                && best.as_ref().is_none_or(|b| Self::better(&s, b))
            {
                best = Some(s);
            }
            // next combination (mixed radix, first factor fastest)
            let mut g = 0;
            loop {
                if g == choice.len() {
                    return best;
                }
                choice[g] += 1;
                if choice[g] < choices[g] {
                    break;
                }
                choice[g] = 0;
                g += 1;
            }
        }
    }

    fn local_search(&self, choices: &[usize]) -> Option<Solution> {
        let mut choice = vec![0usize; choices.len()];
        let mut current = match self.evaluate(&choice) {
            Some(s) => s,
            None => {
                // the tightest grades break a check: a model falls as some
                // half-width grows; start from the cheapest feasible scanned
                let (c, s) = self.scanned_choice(choices)?;
                choice = c;
                s
            }
        };
        let n = choices.len();
        for _ in 0..10_000 {
            let mut best: Option<(Vec<usize>, Solution)> = None;
            let consider = |c: Vec<usize>, best: &mut Option<(Vec<usize>, Solution)>| {
                if let Some(s) = self.evaluate(&c) {
                    let improves = s.cost < current.cost - 1e-12 * current.cost.abs();
                    if improves && best.as_ref().is_none_or(|(_, b)| Self::better(&s, b)) {
                        *best = Some((c, s));
                    }
                }
            };
            for j in 0..n {
                if choice[j] + 1 < choices[j] {
                    let mut c = choice.clone();
                    c[j] += 1;
                    consider(c, &mut best);
                }
                for i in 0..n {
                    if i != j && choice[i] > 0 && choice[j] + 1 < choices[j] {
                        let mut c = choice.clone();
                        c[i] -= 1;
                        c[j] += 1;
                        consider(c, &mut best);
                    }
                }
            }
            match best {
                Some((c, s)) => {
                    choice = c;
                    current = s;
                }
                None => break,
            }
        }
        // as cheap and looser
        for j in 0..n {
            while choice[j] + 1 < choices[j] {
                let mut c = choice.clone();
                c[j] += 1;
                match self.evaluate(&c) {
                    Some(s) if s.cost <= current.cost + 1e-12 * current.cost.abs() => {
                        choice = c;
                        current = s;
                    }
                    _ => break,
                }
            }
        }
        Some(current)
    }
}

impl Problem<'_> {
    /// The cheapest feasible grade combination of a Halton scan of
    /// [`SCAN_CHOICES`] of them.
    fn scanned_choice(&self, choices: &[usize]) -> Option<(Vec<usize>, Solution)> {
        let mut best: Option<(Vec<usize>, Solution)> = None;
        for i in 1..=SCAN_CHOICES {
            let choice: Vec<usize> = choices
                .iter()
                .enumerate()
                .map(|(g, &n)| ((halton(i, g) * n as f64) as usize).min(n - 1))
                .collect();
            if let Some(s) = self.evaluate(&choice)
                && best.as_ref().is_none_or(|(_, b)| Self::better(&s, b))
            {
                best = Some((choice, s));
            }
        }
        best
    }
}

/// Whether every constraint's polynomial is non-decreasing in every
/// variable of `vars` over the box of their ranges, the other factors at
/// `base`. ∂P/∂t_i = l_i + Σ_j H_ij·t_j is linear in t, so its least value
/// over the box is at a vertex: each term at whichever end makes it
/// smaller.
fn monotone(
    factors: &[FactorCost],
    constraints: &[Constraint],
    base: &[f64],
    vars: &[usize],
) -> bool {
    constraints.iter().all(|c| {
        let poly = &c.model.poly;
        let k = poly.dim();
        vars.iter().all(|&i| {
            let mut least = poly.lin[i];
            for j in 0..k {
                let h = poly.hess[i * k + j];
                least += if vars.contains(&j) {
                    let (lo, hi) = factors[j].range();
                    (h * lo).min(h * hi)
                } else {
                    h * base[j]
                };
            }
            least >= 0.0
        })
    })
}

/// The `i`-th point (i ≥ 1) of the Halton sequence in dimension `d`: the
/// radical inverse of i in the d-th prime base, in (0, 1).
fn halton(i: usize, d: usize) -> f64 {
    let base = nth_prime(d) as f64;
    let (mut f, mut r, mut n) = (1.0, 0.0, i as f64);
    while n > 0.0 {
        f /= base;
        r += f * (n % base);
        n = (n / base).floor();
    }
    r
}

/// The n-th prime (0-based: 2, 3, 5, …).
fn nth_prime(n: usize) -> u64 {
    let mut count = 0;
    let mut p = 1u64;
    loop {
        p += 1;
        if (2..p)
            .take_while(|d| d * d <= p)
            .all(|d| !p.is_multiple_of(d))
        {
            if count == n {
                return p;
            }
            count += 1;
        }
    }
}

/// Loosens each factor of `vars` as far as the constraints allow, the
/// largest saving first (bisection in ln t).
fn loosen(
    factors: &[FactorCost],
    constraints: &[Constraint],
    mut t: Vec<f64>,
    vars: &[usize],
) -> Vec<f64> {
    let mut order: Vec<usize> = vars.to_vec();
    order.sort_by(|&a, &b| {
        factors[b]
            .saving_rate(t[b])
            .total_cmp(&factors[a].saving_rate(t[a]))
            .then(a.cmp(&b))
    });
    for j in order {
        let (_, hi) = factors[j].range();
        let mut p = t.clone();
        p[j] = hi;
        if feasible(constraints, &p) {
            t = p;
            continue;
        }
        let (mut a, mut b) = (t[j].ln(), hi.ln());
        for _ in 0..60 {
            let mid = 0.5 * (a + b);
            p[j] = mid.exp();
            if feasible(constraints, &p) {
                a = mid;
            } else {
                b = mid;
            }
        }
        p[j] = a.exp().max(t[j]);
        if feasible(constraints, &p) {
            t = p;
        }
    }
    t
}

/// The barrier problem over the continuous factors `vars`, the others at
/// `base`.
struct Barrier<'a> {
    factors: &'a [FactorCost],
    constraints: &'a [Constraint<'a>],
    vars: &'a [usize],
    base: &'a [f64],
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The cost is divided by this, so τ starts near 1.
    scale: f64,
}

impl<'a> Barrier<'a> {
    /// The barrier problem of `vars` in the box of their ranges (ln t),
    /// the cost unscaled.
    fn new(
        factors: &'a [FactorCost],
        constraints: &'a [Constraint<'a>],
        vars: &'a [usize],
        base: &'a [f64],
    ) -> Barrier<'a> {
        Barrier {
            factors,
            constraints,
            vars,
            base,
            lo: vars.iter().map(|&j| factors[j].range().0.ln()).collect(),
            hi: vars.iter().map(|&j| factors[j].range().1.ln()).collect(),
            scale: 1.0,
        }
    }

    fn point(&self, x: &[f64]) -> Vec<f64> {
        let mut t = self.base.to_vec();
        for (a, &j) in self.vars.iter().enumerate() {
            t[j] = x[a].exp();
        }
        t
    }

    fn cost(&self, x: &[f64]) -> f64 {
        self.vars
            .iter()
            .enumerate()
            .map(|(a, &j)| self.factors[j].cost_x(x[a]).0)
            .sum::<f64>()
            / self.scale
    }

    /// τ·cost − Σ ln(−g_c) − Σ ln(x − lo) + ln(hi − x); `None` outside.
    fn value(&self, x: &[f64], tau: f64) -> Option<f64> {
        let mut out = tau * self.cost(x);
        for (a, &xa) in x.iter().enumerate() {
            let (d_lo, d_hi) = (xa - self.lo[a], self.hi[a] - xa);
            if d_lo <= 0.0 || d_hi <= 0.0 {
                return None;
            }
            out -= d_lo.ln() + d_hi.ln();
        }
        let t = self.point(x);
        for c in self.constraints {
            let g = c.excess(&t);
            if g >= 0.0 || !g.is_finite() {
                return None;
            }
            out -= (-g).ln();
        }
        Some(out)
    }

    fn derivatives(&self, x: &[f64], tau: f64) -> (Vec<f64>, Vec<f64>) {
        let n = x.len();
        let mut grad = vec![0.0; n];
        let mut hess = vec![0.0; n * n];
        for (a, &j) in self.vars.iter().enumerate() {
            let (_, d1, d2) = self.factors[j].cost_x(x[a]);
            grad[a] += tau * d1 / self.scale;
            hess[a * n + a] += tau * d2 / self.scale;
            let (d_lo, d_hi) = (x[a] - self.lo[a], self.hi[a] - x[a]);
            grad[a] += -1.0 / d_lo + 1.0 / d_hi;
            hess[a * n + a] += 1.0 / (d_lo * d_lo) + 1.0 / (d_hi * d_hi);
        }
        let t = self.point(x);
        for c in self.constraints {
            let s = -c.excess(&t);
            let (g, h) = c.model.poly.derivatives_x(&t, self.vars);
            for a in 0..n {
                grad[a] += g[a] / s;
                for b in 0..n {
                    hess[a * n + b] += h[a * n + b] / s + g[a] * g[b] / (s * s);
                }
            }
        }
        (grad, hess)
    }

    /// Damped Newton on the barrier function at `tau`, from `x`.
    fn center(&self, mut x: Vec<f64>, tau: f64) -> Vec<f64> {
        let n = x.len();
        for _ in 0..200 {
            let Some(f0) = self.value(&x, tau) else {
                return x;
            };
            let (g, h) = self.derivatives(&x, tau);
            let Some(d) = newton_step(&g, &h, n) else {
                return x;
            };
            let slope: f64 = g.iter().zip(&d).map(|(a, b)| a * b).sum();
            if -slope < 1e-14 {
                return x;
            }
            let mut s = 1.0;
            let mut moved = false;
            for _ in 0..60 {
                let trial: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + s * b).collect();
                if let Some(f1) = self.value(&trial, tau)
                    && f1 <= f0 + 0.25 * s * slope
                {
                    x = trial;
                    moved = true;
                    break;
                }
                s *= 0.5;
            }
            if !moved {
                return x;
            }
        }
        x
    }
}

/// (H + λI)·d = −g by Cholesky, λ raised until H + λI is positive definite.
fn newton_step(g: &[f64], h: &[f64], n: usize) -> Option<Vec<f64>> {
    let diag = (0..n)
        .fold(0.0f64, |m, i| m.max(h[i * n + i].abs()))
        .max(1e-300);
    let mut lambda = 0.0;
    for _ in 0..40 {
        let m = DMatrix::from_fn(n, n, |i, j| {
            h[i * n + j] + if i == j { lambda } else { 0.0 }
        });
        if let Some(ch) = m.cholesky() {
            let d = ch.solve(&DVector::from_fn(n, |i, _| -g[i]));
            return Some(d.iter().copied().collect());
        }
        lambda = if lambda == 0.0 {
            1e-10 * diag
        } else {
            lambda * 10.0
        };
    }
    None
}

/// The cheapest continuous factors `vars` with the others at `base`,
/// before loosening; `None` when no strictly feasible start is found and
/// the tightest point breaks a check.
fn continuous(
    factors: &[FactorCost],
    constraints: &[Constraint],
    base: &[f64],
    vars: &[usize],
) -> Option<Vec<f64>> {
    let barrier = Barrier::new(factors, constraints, vars, base);
    // a strictly feasible start near the tightest point
    let start = [1e-3, 1e-6, 1e-9].iter().find_map(|eps| {
        let x: Vec<f64> = (barrier.lo.iter().zip(&barrier.hi))
            .map(|(l, h)| l + eps * (h - l))
            .collect();
        barrier.value(&x, 0.0).map(|_| x)
    });
    let Some(x) = start else {
        return feasible(constraints, base).then(|| base.to_vec());
    };
    Some(descend(barrier, x))
}

/// The barrier's descent from the strictly feasible start `x` (ln t of
/// `vars`, which must be feasible), the others at `base`.
fn descend_from(
    factors: &[FactorCost],
    constraints: &[Constraint],
    base: &[f64],
    vars: &[usize],
    x: Vec<f64>,
) -> Option<Vec<f64>> {
    let barrier = Barrier::new(factors, constraints, vars, base);
    barrier.value(&x, 0.0)?;
    Some(descend(barrier, x))
}

/// The central path from `x` to the barrier problem's solution.
fn descend(mut barrier: Barrier, mut x: Vec<f64>) -> Vec<f64> {
    let (constraints, vars) = (barrier.constraints, barrier.vars);
    let c0 = barrier.cost(&x);
    barrier.scale = if c0 > 0.0 && c0.is_finite() { c0 } else { 1.0 };
    let m = (constraints.len() + 2 * vars.len()) as f64;
    let mut tau = 1.0;
    while m / tau > 1e-10 {
        x = barrier.center(x, tau);
        tau *= 8.0;
    }
    barrier.point(&x)
}

#[cfg(test)]
mod tests;
