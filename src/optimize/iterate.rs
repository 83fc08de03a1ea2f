//! Steps 3–5 of [`super`]: the search on the criteria's models, the
//! verification of each candidate, the refit and calibration, and the
//! answer: the cheapest verified point that passes, never dearer than the
//! cheapest run of the factorial that passes its own verification run.
//!
//! The models assume a checked value grows with every half-width. Where it
//! does not (calibration absorbs some errors, so loosening one tolerance
//! can lower the checked value, and a fit over values spanning decades is
//! poor at the small ones), the search can end at a dear point, or at the
//! tightest point failing, while a run of the factorial passes. Then that
//! run is verified (its verification run draws what its configuration drew
//! in the factorial, see `crate::mc::sampling`) and taken ([`Fallback`]),
//! and the loop goes on from it while verification runs remain.
//!
//! The loop sees the Monte Carlo only through `verify`, so it can be tried
//! on a response given in closed form (the tests do).

use super::cost::FactorCost;
use super::model::{Kind, Model};
use super::search::{self, Constraint};
use super::{Corner, Fallback, OptimizeError, Verdict};
use crate::study::Statistic;

/// At most this many verification runs.
pub const MAX_RUNS: usize = 12;
/// A passing point is final when every binding check is within this
/// fraction of its limit.
const CONVERGED: f64 = 0.01;
/// How far inside the limit a candidate aims once a run has failed (then
/// doubled at each failure).
const FIRST_MARGIN: f64 = 0.002;
/// Weight of a verified point against a factorial run in the fit of a
/// criterion (on the residual): the verified points are where the answer
/// is.
const VERIFIED_EMPHASIS: f64 = 10.0;

/// A verified point.
#[derive(Clone, Debug)]
pub struct Verified {
    pub t: Vec<f64>,
    pub values: Vec<f64>,
    pub u: Vec<f64>,
    /// value + 2u ≤ limit, per check.
    pub pass: Vec<bool>,
    /// The checks that bound the point on the models that produced it.
    pub binding: Vec<bool>,
}

impl Verified {
    pub fn passes(&self) -> bool {
        self.pass.iter().all(|p| *p)
    }
    /// value + 2u (u unknown: the value).
    pub fn upper(&self, c: usize) -> f64 {
        upper(self.values[c], self.u[c])
    }
}

/// value + 2u (u unknown: the value).
pub fn upper(value: f64, u: f64) -> f64 {
    value + 2.0 * if u.is_finite() { u } else { 0.0 }
}

/// What the loop starts from: the factorial and what it found.
pub struct Start<'a> {
    pub factors: &'a [FactorCost],
    /// Each check's statistic and limit.
    pub statistics: Vec<Statistic>,
    pub limits: Vec<f64>,
    /// The half-widths of the factorial's runs, and per check its value
    /// and u in each run.
    pub runs_t: &'a [Vec<f64>],
    pub values: &'a [(Vec<f64>, Vec<f64>)],
    /// The runs of the factorial that pass every check, cheapest first.
    pub corners: &'a [Corner],
    pub common_random_numbers: bool,
}

/// What the loop found.
pub struct Outcome {
    pub answer: Verified,
    pub verdict: Verdict,
    /// Every verification run, in order.
    pub verified: Vec<Verified>,
    pub fallback: Option<Fallback>,
}

/// Runs a candidate's verification: its half-widths and the checks that
/// bind it on the models.
pub type Verify<'a> = dyn FnMut(Vec<f64>, Vec<bool>) -> Result<Verified, OptimizeError> + 'a;

/// The loop (see the module documentation).
pub fn run(start: &Start, verify: &mut Verify) -> Result<Outcome, OptimizeError> {
    let mut criteria = Vec::new();
    for (c, (y, u)) in start.values.iter().enumerate() {
        let upper: Vec<f64> = y.iter().zip(u).map(|(y, u)| upper(*y, *u)).collect();
        let criterion = Criterion::new(start.statistics[c], start.runs_t.to_vec(), upper)
            .ok_or_else(|| {
                OptimizeError::Invalid(format!(
                    "check {}: no run of the factorial has a feasible trial to fit a model to",
                    c + 1
                ))
            })?;
        criteria.push(criterion);
    }
    let mut state = Loop {
        factors: start.factors,
        limits: &start.limits,
        common_random_numbers: start.common_random_numbers,
        tight: search::tightest(start.factors),
        margin: FIRST_MARGIN,
        targets: start
            .limits
            .iter()
            .map(|l| l * (1.0 - FIRST_MARGIN))
            .collect(),
        criteria,
        verified: Vec::new(),
    };
    state.iterate(verify)?;
    let mut best = state.cheapest_passing();
    let mut fallback = None;
    if let Some(corner) = state.passing_corner(start.corners, best.as_ref(), verify)? {
        fallback = Some(Fallback {
            corner: corner.0.label.clone(),
            searched_cost: best.as_ref().map(|b| state.cost(b)),
        });
        // go on from the run: the models now hold a passing point the search missed
        state.resume_from(&corner.1);
        state.iterate(verify)?;
        best = state.cheapest_passing();
    }
    let (answer, verdict) = match best {
        Some(v) => (v, Verdict::Found),
        None => {
            let v = match state.verified.iter().find(|v| v.t == state.tight) {
                Some(v) => v.clone(),
                None => {
                    let binding = state.binding(&state.tight);
                    let v = verify(state.tight.clone(), binding)?;
                    state.verified.push(v.clone());
                    v
                }
            };
            let verdict = if v.passes() {
                Verdict::Found
            } else {
                Verdict::Infeasible
            };
            (v, verdict)
        }
    };
    Ok(Outcome {
        answer,
        verdict,
        verified: state.verified,
        fallback,
    })
}

/// The loop's state between verification runs.
struct Loop<'a> {
    factors: &'a [FactorCost],
    limits: &'a [f64],
    common_random_numbers: bool,
    tight: Vec<f64>,
    margin: f64,
    /// The limits on the criteria's models.
    targets: Vec<f64>,
    criteria: Vec<Criterion>,
    verified: Vec<Verified>,
}

impl Loop<'_> {
    fn cost(&self, v: &Verified) -> f64 {
        search::total_cost(self.factors, &v.t)
    }

    fn fitted(&self) -> Vec<Model> {
        self.criteria.iter().map(|c| c.model.clone()).collect()
    }

    /// The checks that bind `t` on the current models.
    fn binding(&self, t: &[f64]) -> Vec<bool> {
        let fitted = self.fitted();
        search::binding(self.factors, &constraints(&fitted, &self.targets), t)
    }

    /// The cheapest verified point that passes.
    fn cheapest_passing(&self) -> Option<Verified> {
        self.verified
            .iter()
            .filter(|v| v.passes())
            .min_by(|a, b| self.cost(a).total_cmp(&self.cost(b)))
            .cloned()
    }

    /// Search, verify, refit and calibrate until the verified point is
    /// within 1 % of its binding limits, a passing candidate repeats, the
    /// tightest point fails, or [`MAX_RUNS`] runs are done.
    fn iterate(&mut self, verify: &mut Verify) -> Result<(), OptimizeError> {
        let limits = self.limits;
        let mut solves = 0;
        while self.verified.len() < MAX_RUNS && solves < 4 * MAX_RUNS {
            solves += 1;
            let fitted = self.fitted();
            let cons = constraints(&fitted, &self.targets);
            let candidate = search::solve(self.factors, &cons).map_or_else(
                || self.tight.clone(),
                |s| search::round_down(self.factors, &s.t),
            );
            if let Some(seen) = self.verified.iter().find(|v| v.t == candidate) {
                if seen.passes() {
                    break;
                }
                // a point that failed, again: aim further inside
                self.margin = next_margin(self.margin);
                self.targets = calibrate(&fitted, seen, limits, self.margin, &self.targets);
                continue;
            }
            let binding = search::binding(self.factors, &cons, &candidate);
            let v = verify(candidate, binding)?;
            let passes = v.passes();
            let at_tightest = v.t == self.tight;
            // within 1 % of every limit that binds; without common random
            // numbers every point has its own noise, and within 2u is as
            // close as it gets
            let converged = passes
                && (0..limits.len()).all(|c| {
                    let noise = if self.common_random_numbers {
                        0.0
                    } else {
                        v.upper(c) - v.values[c]
                    };
                    let room = (CONVERGED * limits[c]).max(noise);
                    !v.binding[c] || v.upper(c) >= limits[c] - room
                });
            if !passes {
                self.margin = next_margin(self.margin);
            }
            self.add(&v);
            self.verified.push(v);
            if converged || (at_tightest && !passes) {
                break;
            }
        }
        Ok(())
    }

    /// Adds a verified point to the criteria's fits and calibrates the
    /// targets at it.
    fn add(&mut self, v: &Verified) {
        for (c, criterion) in self.criteria.iter_mut().enumerate() {
            criterion.add(v.t.clone(), v.upper(c));
        }
        let fitted = self.fitted();
        self.targets = calibrate(&fitted, v, self.limits, self.margin, &self.targets);
    }

    /// The cheapest run of the factorial that is cheaper than `best` (or
    /// any, without one) and passes its verification run (made here unless
    /// the point was verified already), with that verification.
    fn passing_corner<'c>(
        &mut self,
        corners: &'c [Corner],
        best: Option<&Verified>,
        verify: &mut Verify,
    ) -> Result<Option<(&'c Corner, Verified)>, OptimizeError> {
        let best_cost = best.map(|b| self.cost(b));
        for corner in corners {
            if best_cost.is_some_and(|b| corner.cost >= b) {
                break;
            }
            let v = match self.verified.iter().find(|v| v.t == corner.half_widths) {
                Some(v) => v.clone(),
                None => {
                    let binding = self.binding(&corner.half_widths);
                    let v = verify(corner.half_widths.clone(), binding)?;
                    self.verified.push(v.clone());
                    v
                }
            };
            if v.passes() {
                return Ok(Some((corner, v)));
            }
        }
        Ok(None)
    }

    /// Makes a passing run of the factorial the loop's newest point: it
    /// joins the fits, the targets are calibrated at it and the margin
    /// starts again.
    fn resume_from(&mut self, v: &Verified) {
        self.margin = FIRST_MARGIN;
        self.add(v);
    }
}

/// The model of one check's criterion, value + 2u, and the points it is
/// fitted to: the factorial's runs, then every verified point.
struct Criterion {
    kinds: Vec<Kind>,
    t: Vec<Vec<f64>>,
    y: Vec<f64>,
    emphasis: Vec<f64>,
    model: Model,
}

impl Criterion {
    /// A square model for std, rms, p95; for a mean, whose criterion is
    /// mostly its uncertainty when the mean is near 0, the better fitting
    /// of a linear and (where every value is positive) a square model.
    fn new(statistic: Statistic, t: Vec<Vec<f64>>, y: Vec<f64>) -> Option<Criterion> {
        let kinds = match Kind::of(statistic) {
            Kind::Linear if y.iter().all(|v| !v.is_finite() || *v > 0.0) => {
                vec![Kind::Linear, Kind::Square]
            }
            kind => vec![kind],
        };
        let emphasis = vec![1.0; y.len()];
        let model = Self::best(&kinds, &t, &y, &emphasis)?;
        Some(Criterion {
            kinds,
            t,
            y,
            emphasis,
            model,
        })
    }

    fn best(kinds: &[Kind], t: &[Vec<f64>], y: &[f64], emphasis: &[f64]) -> Option<Model> {
        let mut best: Option<Model> = None;
        for &kind in kinds {
            if let Some(m) = Model::fit_weighted(kind, t, y, emphasis)
                // the first kind unless another fits clearly better
                && best.as_ref().is_none_or(|b| m.fit_error < 0.5 * b.fit_error)
            {
                best = Some(m);
            }
        }
        best
    }

    /// Adds a verified point and refits.
    fn add(&mut self, t: Vec<f64>, y: f64) {
        if !y.is_finite() {
            return;
        }
        self.t.push(t);
        self.y.push(y);
        self.emphasis.push(VERIFIED_EMPHASIS);
        if let Some(m) = Self::best(&self.kinds, &self.t, &self.y, &self.emphasis) {
            self.model = m;
        }
    }
}

fn next_margin(margin: f64) -> f64 {
    if margin == 0.0 {
        FIRST_MARGIN
    } else {
        (2.0 * margin).min(0.5)
    }
}

fn constraints<'a>(models: &'a [Model], targets: &[f64]) -> Vec<Constraint<'a>> {
    models
        .iter()
        .zip(targets)
        .map(|(model, &limit)| Constraint {
            model,
            bound: model.bound(limit),
        })
        .collect()
}

/// The limits on the models that would put each check's value + 2u at
/// limit·(1 − margin), if the models' error at `v` held nearby: a ratio
/// for a square model, an offset for a mean.
fn calibrate(
    models: &[Model],
    v: &Verified,
    limits: &[f64],
    margin: f64,
    current: &[f64],
) -> Vec<f64> {
    (0..limits.len())
        .map(|c| {
            let aim = limits[c] * (1.0 - margin);
            let modelled = models[c].value(&v.t);
            let actual = v.upper(c);
            if !actual.is_finite() {
                // no feasible trial: aim lower than before
                return current[c] * (1.0 - margin.max(FIRST_MARGIN));
            }
            match models[c].kind {
                Kind::Square if modelled > 0.0 && actual > 0.0 => aim * modelled / actual,
                Kind::Square => aim,
                Kind::Linear => aim - (actual - modelled),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests;
