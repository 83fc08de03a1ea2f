//! The allocation loop: the factorial run, the models, the search on them
//! and the Monte Carlo verification of each candidate (see the module
//! documentation of [`super`]).

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::cost::FactorCost;
use super::model::{Kind, Model};
use super::search::{self, Constraint};
use super::{
    Allocation, CheckAllocation, Corner, FactorAllocation, Factorial, ModelSummary, OptimizeError,
    Progress, RangeEnd, Verdict, VerificationRun,
};
use crate::checks::evaluate_checks;
use crate::mc::{Engine, RunState, Snapshot};
use crate::study::{Basis, Study, Tolerance};

/// At most this many verification runs.
pub const MAX_RUNS: usize = 12;
/// A passing point is final when every binding check is within this
/// fraction of its limit.
const CONVERGED: f64 = 0.01;
/// How far inside the limit a candidate aims once a run has failed (then
/// doubled at each failure).
const FIRST_MARGIN: f64 = 0.002;

/// The factor-less study of half-widths `t`: each factor becomes a fixed
/// tolerance at its half-width (with its distribution), the design goes,
/// everything else stays. Random streams are keyed by parameter, so it
/// draws what the factorial's configurations draw.
pub fn allocated_study(study: &Study, t: &[f64]) -> Study {
    let mut out = study.clone();
    out.factors.clear();
    out.design = None;
    for (f, &half_width) in study.factors.iter().zip(t) {
        out.tolerances.push(Tolerance {
            param: f.param,
            half_width,
            distribution: f.distribution,
        });
    }
    out
}

/// A verified point.
#[derive(Clone, Debug)]
struct Verified {
    t: Vec<f64>,
    values: Vec<f64>,
    u: Vec<f64>,
    /// value + 2u ≤ limit, per check.
    pass: Vec<bool>,
    /// The checks that bound the point on the models that produced it.
    binding: Vec<bool>,
}

impl Verified {
    fn passes(&self) -> bool {
        self.pass.iter().all(|p| *p)
    }
    /// value + 2u (u unknown: the value).
    fn upper(&self, c: usize) -> f64 {
        upper(self.values[c], self.u[c])
    }
}

/// Finds the cheapest half-widths meeting every check of `study` (see
/// [`super`]). `progress` hears of each stage; `cancel` stops the runs.
pub fn allocate(
    study: &Study,
    engine: &Engine,
    cancel: &AtomicBool,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<Allocation, OptimizeError> {
    let start = Instant::now();
    study
        .validate()
        .map_err(|e| OptimizeError::Invalid(e.to_string()))?;
    if study.factors.is_empty() {
        return Err(OptimizeError::Invalid(
            "the study has no factors: there is nothing to allocate".into(),
        ));
    }
    if study.checks.is_empty() {
        return Err(OptimizeError::Invalid(
            "the study has no [[check]]: without a requirement every tolerance would go to its loosest; \
             add the spec as checks"
                .into(),
        ));
    }
    let mut factors = Vec::new();
    let mut missing = Vec::new();
    for f in &study.factors {
        match FactorCost::of(f, &study.geometry) {
            Ok(c) => factors.push(c),
            Err(e) => missing.push(format!("factor {}: {e}", f.name)),
        }
    }
    if !missing.is_empty() {
        return Err(OptimizeError::Invalid(missing.join("\n")));
    }

    // 1. the factorial run
    let snapshot = engine.run(study, cancel, &mut |s| {
        progress(Progress::Factorial {
            samples_done: s.samples_done,
            samples_total: s.samples_total,
        })
    })?;
    if snapshot.state != RunState::Done {
        return Err(OptimizeError::Cancelled);
    }
    let k = study.factors.len();
    let levels = study.run_levels();
    let runs_t: Vec<Vec<f64>> = levels
        .iter()
        .map(|&mask| {
            (0..k)
                .map(|j| study.factors[j].half_width(mask >> j & 1 == 1))
                .collect()
        })
        .collect();
    let factorial = Factorial {
        runs: levels.len(),
        samples: snapshot.samples_done,
        seconds: snapshot.elapsed.as_secs_f64(),
    };

    // 2. the models: of each checked value (reported: contributions, the
    // model's value) and of value + 2u, the criterion (searched on)
    let mut models = Vec::new();
    let mut criteria = Vec::new();
    for check in &study.checks {
        let (y, u) = check_values(&snapshot, check, levels.len());
        let no_data = || {
            OptimizeError::Invalid(format!(
                "check {} {}: no run of the factorial has a feasible trial to fit a model to",
                check.response, check.statistic
            ))
        };
        models.push(Model::fit(Kind::of(check.statistic), &runs_t, &y).ok_or_else(no_data)?);
        let upper: Vec<f64> = y.iter().zip(&u).map(|(y, u)| upper(*y, *u)).collect();
        criteria.push(Criterion::new(check.statistic, runs_t.clone(), upper).ok_or_else(no_data)?);
    }
    let corner = cheapest_corner(study, &snapshot, &factors, &runs_t);

    // 3–5. search, verify, refit and calibrate
    let limits: Vec<f64> = study.checks.iter().map(|c| c.limit).collect();
    let tight = search::tightest(&factors);
    let mut margin = FIRST_MARGIN;
    let mut targets: Vec<f64> = limits.iter().map(|l| l * (1.0 - margin)).collect();
    let mut verified: Vec<Verified> = Vec::new();
    let mut solves = 0;
    while verified.len() < MAX_RUNS && solves < 4 * MAX_RUNS {
        solves += 1;
        let fitted: Vec<Model> = criteria.iter().map(|c| c.model.clone()).collect();
        let cons = constraints(&fitted, &targets);
        let candidate = search::solve(&factors, &cons)
            .map_or_else(|| tight.clone(), |s| search::round_down(&factors, &s.t));
        if let Some(seen) = verified.iter().find(|v| v.t == candidate) {
            if seen.passes() {
                break;
            }
            // a point that failed, again: aim further inside
            margin = next_margin(margin);
            targets = calibrate(&fitted, seen, &limits, margin, &targets);
            continue;
        }
        progress(Progress::Verifying {
            run: verified.len() + 1,
        });
        let binding = search::binding(&factors, &cons, &candidate);
        let v = verify(study, engine, cancel, candidate, binding)?;
        let passes = v.passes();
        let at_tightest = v.t == tight;
        // within 1 % of every limit that binds; without common random
        // numbers every point has its own noise, and within 2u is as
        // close as it gets
        let converged = passes
            && (0..limits.len()).all(|c| {
                let noise = if study.monte_carlo.common_random_numbers {
                    0.0
                } else {
                    v.upper(c) - v.values[c]
                };
                let room = (CONVERGED * limits[c]).max(noise);
                !v.binding[c] || v.upper(c) >= limits[c] - room
            });
        if !passes {
            margin = next_margin(margin);
        }
        for (c, criterion) in criteria.iter_mut().enumerate() {
            criterion.add(v.t.clone(), v.upper(c));
        }
        let fitted: Vec<Model> = criteria.iter().map(|c| c.model.clone()).collect();
        targets = calibrate(&fitted, &v, &limits, margin, &targets);
        verified.push(v);
        if converged || (at_tightest && !passes) {
            break;
        }
    }
    let best = verified
        .iter()
        .filter(|v| v.passes())
        .min_by(|a, b| {
            search::total_cost(&factors, &a.t).total_cmp(&search::total_cost(&factors, &b.t))
        })
        .cloned();
    let (answer, verdict) = match best {
        Some(v) => (v, Verdict::Found),
        None => {
            let v = match verified.iter().find(|v| v.t == tight) {
                Some(v) => v.clone(),
                None => {
                    progress(Progress::Verifying {
                        run: verified.len() + 1,
                    });
                    let fitted: Vec<Model> = criteria.iter().map(|c| c.model.clone()).collect();
                    let binding =
                        search::binding(&factors, &constraints(&fitted, &targets), &tight);
                    let v = verify(study, engine, cancel, tight.clone(), binding)?;
                    verified.push(v.clone());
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
    Ok(assemble(
        study, &factors, &models, &limits, answer, verdict, corner, &verified, factorial, engine,
        start,
    ))
}

/// value + 2u (u unknown: the value).
fn upper(value: f64, u: f64) -> f64 {
    Basis::ValuePlus2u.of(value, u)
}

/// Weight of a verified point against a factorial run in the fit of a
/// criterion (on the residual): the verified points are where the answer
/// is.
const VERIFIED_EMPHASIS: f64 = 10.0;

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
    fn new(statistic: crate::study::Statistic, t: Vec<Vec<f64>>, y: Vec<f64>) -> Option<Criterion> {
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

/// The statistic of `check` in every run (NaN without data) and its u.
fn check_values(
    snapshot: &Snapshot,
    check: &crate::study::Check,
    runs: usize,
) -> (Vec<f64>, Vec<f64>) {
    let Some(r) = snapshot.table.response_index(check.response) else {
        return (vec![f64::NAN; runs], vec![f64::NAN; runs]);
    };
    (0..runs)
        .map(|c| {
            let s = snapshot.table.summary(c, r);
            (s.get(check.statistic), s.u_of(check.statistic))
        })
        .unzip()
}

/// The cheapest run of the factorial that passes every check with its
/// uncertainty (`None`: none does, or none can be priced).
fn cheapest_corner(
    study: &Study,
    snapshot: &Snapshot,
    factors: &[FactorCost],
    runs_t: &[Vec<f64>],
) -> Option<Corner> {
    let values: Vec<(Vec<f64>, Vec<f64>)> = study
        .checks
        .iter()
        .map(|c| check_values(snapshot, c, runs_t.len()))
        .collect();
    let labels = study.labels();
    let mut best: Option<Corner> = None;
    for (r, t) in runs_t.iter().enumerate() {
        let pass =
            study.checks.iter().zip(&values).all(|(check, (v, u))| {
                check.verdict(Some(v[r]), u[r], Basis::ValuePlus2u).passes()
            });
        let cost = search::total_cost(factors, t);
        if pass && cost.is_finite() && best.as_ref().is_none_or(|b| cost < b.cost) {
            best = Some(Corner {
                label: labels.get(r).cloned().unwrap_or_default(),
                cost,
                half_widths: t.clone(),
            });
        }
    }
    best
}

/// Runs the factor-less study of `t` and evaluates the checks on it.
fn verify(
    study: &Study,
    engine: &Engine,
    cancel: &AtomicBool,
    t: Vec<f64>,
    binding: Vec<bool>,
) -> Result<Verified, OptimizeError> {
    let s = allocated_study(study, &t);
    let snapshot = engine.run(&s, cancel, &mut |_| {})?;
    if snapshot.state != RunState::Done {
        return Err(OptimizeError::Cancelled);
    }
    let results = evaluate_checks(&snapshot);
    let values: Vec<f64> = results.iter().map(|c| c.value).collect();
    let u: Vec<f64> = results.iter().map(|c| c.u).collect();
    let pass = results
        .iter()
        .map(|c| c.verdict_by(Basis::ValuePlus2u).passes())
        .collect();
    Ok(Verified {
        t,
        values,
        u,
        pass,
        binding,
    })
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    study: &Study,
    factors: &[FactorCost],
    models: &[Model],
    limits: &[f64],
    answer: Verified,
    verdict: Verdict,
    corner: Option<Corner>,
    verified: &[Verified],
    factorial: Factorial,
    engine: &Engine,
    start: Instant,
) -> Allocation {
    let t = &answer.t;
    let contributions: Vec<(Vec<f64>, f64)> = models.iter().map(|m| m.contributions(t)).collect();
    let binding = &answer.binding;
    let factor_rows = factors
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let range = f.range();
            let near = |a: f64| (t[j] - a).abs() <= 1e-9 * a.abs();
            FactorAllocation {
                name: f.name.clone(),
                param: f.param,
                half_width: t[j],
                grade: f.grade_at(t[j]),
                cost: f.cost_at(t[j]).unwrap_or(f64::NAN),
                range,
                at: if near(range.1) {
                    Some(RangeEnd::Max)
                } else if near(range.0) {
                    Some(RangeEnd::Min)
                } else {
                    None
                },
                contributions: contributions.iter().map(|(c, _)| c[j]).collect(),
            }
        })
        .collect();
    let checks = study
        .checks
        .iter()
        .enumerate()
        .map(|(c, check)| CheckAllocation {
            check: check.clone(),
            value: answer.values[c],
            u: answer.u[c],
            pass: answer.pass[c],
            binding: binding[c],
            model_value: models[c].value(t),
            rest_percent: contributions[c].1,
            model: ModelSummary {
                kind: models[c].kind,
                cross_terms: models[c].cross,
                fit_error: models[c].fit_error,
            },
        })
        .collect();
    let runs = verified
        .iter()
        .map(|v| VerificationRun {
            half_widths: v.t.clone(),
            cost: search::total_cost(factors, &v.t),
            pass: v.passes(),
            ratios: (0..limits.len()).map(|c| v.upper(c) / limits[c]).collect(),
        })
        .collect();
    Allocation {
        study: Arc::new(study.clone()),
        verdict,
        factors: factor_rows,
        checks,
        total_cost: search::total_cost(factors, t),
        corner,
        runs,
        factorial,
        allocated: allocated_study(study, t),
        seconds: start.elapsed().as_secs_f64(),
        threads: engine.threads(),
    }
}
