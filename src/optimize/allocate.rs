//! An allocation: the factorial run, the models, the passing runs of the
//! factorial, the loop of [`super::iterate`] with the Monte Carlo
//! verification of each candidate, and the answer assembled (see the
//! module documentation of [`super`]).

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::cost::FactorCost;
use super::iterate::{self, Verified};
use super::model::{Kind, Model};
use super::search;
use super::{
    Allocation, CheckAllocation, Corner, FactorAllocation, Factorial, ModelSummary, OptimizeError,
    Progress, RangeEnd, VerificationRun,
};
use crate::checks::evaluate_checks;
use crate::mc::{Engine, RunState, Snapshot};
use crate::study::{Basis, Study, Tolerance};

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
            trials_done: s.trials_done,
            trials_total: s.trials_total,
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
        samples: snapshot.trials_done,
        seconds: snapshot.elapsed.as_secs_f64(),
    };

    // 2. the models of each checked value (reported: contributions, the
    // model's value); the loop fits its own, of value + 2u
    let mut models = Vec::new();
    let mut values = Vec::new();
    for check in &study.checks {
        let (y, u) = check_values(&snapshot, check, levels.len());
        let no_data = || {
            OptimizeError::Invalid(format!(
                "check {} {}: no run of the factorial has a feasible trial to fit a model to",
                check.response, check.statistic
            ))
        };
        models.push(Model::fit(Kind::of(check.statistic), &runs_t, &y).ok_or_else(no_data)?);
        values.push((y, u));
    }
    let corners = passing_corners(study, &values, &factors, &runs_t);

    // 3–5. search, verify, refit and calibrate
    let limits: Vec<f64> = study.checks.iter().map(|c| c.limit).collect();
    let start_at = iterate::Start {
        factors: &factors,
        statistics: study.checks.iter().map(|c| c.statistic).collect(),
        limits: limits.clone(),
        runs_t: &runs_t,
        values: &values,
        corners: &corners,
        common_random_numbers: study.monte_carlo.common_random_numbers,
    };
    let mut runs = 0;
    let outcome = iterate::run(&start_at, &mut |t, binding| {
        runs += 1;
        progress(Progress::Verifying { run: runs });
        verify(study, engine, cancel, t, binding)
    })?;
    Ok(assemble(
        study,
        &factors,
        &models,
        &limits,
        outcome,
        corners.into_iter().next(),
        factorial,
        engine,
        start,
    ))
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

/// The runs of the factorial that pass every check with their
/// uncertainty (`values`: per check, the value and u of each run), the
/// cheapest first (runs that cannot be priced are left out).
fn passing_corners(
    study: &Study,
    values: &[(Vec<f64>, Vec<f64>)],
    factors: &[FactorCost],
    runs_t: &[Vec<f64>],
) -> Vec<Corner> {
    let labels = study.labels();
    let mut out: Vec<Corner> = Vec::new();
    for (r, t) in runs_t.iter().enumerate() {
        let pass =
            study.checks.iter().zip(values).all(|(check, (v, u))| {
                check.verdict(Some(v[r]), u[r], Basis::ValuePlus2u).passes()
            });
        let cost = search::total_cost(factors, t);
        if pass && cost.is_finite() {
            out.push(Corner {
                label: labels.get(r).cloned().unwrap_or_default(),
                cost,
                half_widths: t.clone(),
            });
        }
    }
    // stable: of runs as cheap, the first
    out.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    out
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
    outcome: iterate::Outcome,
    corner: Option<Corner>,
    factorial: Factorial,
    engine: &Engine,
    start: Instant,
) -> Allocation {
    let iterate::Outcome {
        answer,
        verdict,
        verified,
        fallback,
    } = outcome;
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
        fallback,
        runs,
        factorial,
        allocated: allocated_study(study, t),
        seconds: start.elapsed().as_secs_f64(),
        threads: engine.threads(),
    }
}
