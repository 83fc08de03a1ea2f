//! The analysis of a Monte Carlo run's table: one factorial analysis per
//! response, of the chosen statistic per configuration and replicate.
//!
//! The engine attaches it to every snapshot; the explorer calls it again,
//! off its UI thread, when the user switches the statistic.

use rayon::prelude::*;

use super::StatsTable;
use super::uncertainty::{BATCHES, Influence};
use crate::analysis::{
    Analysis, AnalysisOptions, FactorialData, analyze_fraction, effect_estimates,
};
use crate::design::FractionalDesign;
use crate::study::{Response, Statistic, Study};

/// The analysis of one response failed (malformed observations).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("analysis of {response}: {message}")]
pub struct TableAnalysisError {
    pub response: Response,
    pub message: String,
}

/// One response's analysis; `None` while some configuration has no
/// feasible sample yet.
type ResponseAnalysis = Result<Option<Analysis>, TableAnalysisError>;

/// The analysis of every response of `table` on `statistic`, in response
/// order. Empty without factors, or while some configuration has no
/// feasible sample yet.
pub fn analyze_table(
    study: &Study,
    table: &StatsTable,
    statistic: Statistic,
) -> Result<Vec<Analysis>, TableAnalysisError> {
    if study.factors.is_empty() {
        return Ok(Vec::new());
    }
    let design = design_of(study, table)?;
    collect(
        (0..table.responses.len()).map(|ri| analyze_response(study, &design, table, ri, statistic)),
    )
}

/// [`analyze_table`] with the responses shared by the threads of the
/// current rayon pool (the same result).
pub(crate) fn analyze_table_parallel(
    study: &Study,
    table: &StatsTable,
    statistic: Statistic,
) -> Result<Vec<Analysis>, TableAnalysisError> {
    if study.factors.is_empty() {
        return Ok(Vec::new());
    }
    let design = design_of(study, table)?;
    let results: Vec<ResponseAnalysis> = (0..table.responses.len())
        .into_par_iter()
        .with_max_len(1)
        .map(|ri| analyze_response(study, &design, table, ri, statistic))
        .collect();
    collect(results)
}

/// The study's design, built once per analysis of a table.
fn design_of(study: &Study, table: &StatsTable) -> Result<FractionalDesign, TableAnalysisError> {
    study.design().map_err(|e| TableAnalysisError {
        response: table
            .responses
            .first()
            .copied()
            .unwrap_or(crate::study::Response::Et),
        message: e.to_string(),
    })
}

fn analyze_response(
    study: &Study,
    design: &FractionalDesign,
    table: &StatsTable,
    ri: usize,
    statistic: Statistic,
) -> ResponseAnalysis {
    let y = table.observations(ri, statistic);
    if y.iter().flatten().any(|v| !v.is_finite()) {
        return Ok(None);
    }
    let data = FactorialData {
        factors: study.factors.iter().map(|f| f.name.clone()).collect(),
        y,
        blocked: study.monte_carlo.common_random_numbers && table.replicates > 1,
    };
    let options = AnalysisOptions {
        pool_order: study.analysis.pool_order,
        alpha: study.analysis.alpha,
    };
    let failed = |message: String| TableAnalysisError {
        response: table.responses[ri],
        message,
    };
    let mut a = analyze_fraction(&data, design, &options).map_err(|e| failed(e.to_string()))?;
    a.statistic = statistic.name().to_string();
    let u = effect_uncertainties(design, table, ri, statistic);
    for (e, u) in a.effects.iter_mut().zip(u) {
        e.u = u.is_finite().then_some(u);
    }
    Ok(Some(a))
}

/// The Monte Carlo standard uncertainty of every effect, in the order of
/// [`Analysis::effects`] (see [`crate::mc::uncertainty`]). Mean, std and
/// rms: each position batch's influence on every configuration's value,
/// carried through the effects' linear map, so the correlation that common
/// random numbers give the configurations is accounted for. p95, which has
/// no per-batch influence: the configurations' uncertainties combined as if
/// independent (with common random numbers, an upper bound).
fn effect_uncertainties(
    design: &FractionalDesign,
    table: &StatsTable,
    ri: usize,
    statistic: Statistic,
) -> Vec<f64> {
    let configs = table.configs;
    let terms = configs.saturating_sub(1);
    if statistic == Statistic::P95 {
        let sum: f64 = (0..configs)
            .map(|c| table.summary(c, ri).u.p95.powi(2))
            .sum();
        // every estimate weighs each run by ±2/R
        return vec![2.0 / configs as f64 * sum.sqrt(); terms];
    }
    let influences: Vec<(Influence, f64)> = (0..configs)
        .map(|c| {
            let m = table.moments_pooled(c, ri);
            let x = match statistic {
                Statistic::Rms => m.rms(),
                _ => m.std(),
            };
            (Influence::of(&table.batch_sums(c, ri)), x)
        })
        .collect();
    let batches = influences.iter().map(|(i, _)| i.batches).min().unwrap_or(0);
    if batches < 2 {
        return vec![f64::NAN; terms];
    }
    let mut sum_sq = vec![0.0; terms];
    let mut values = vec![0.0; configs];
    for b in 0..BATCHES {
        for (v, (inf, x)) in values.iter_mut().zip(&influences) {
            *v = match statistic {
                Statistic::Mean => inf.mean[b],
                Statistic::Rms => inf.square[b] / (2.0 * x),
                _ => inf.variance[b] / (2.0 * x),
            };
        }
        for (s, e) in sum_sq.iter_mut().zip(effect_estimates(design, &values)) {
            *s += e * e;
        }
    }
    let b = batches as f64;
    sum_sq.iter().map(|s| (b / (b - 1.0) * s).sqrt()).collect()
}

/// Every response's analysis, or none if some response has none yet; the
/// first error, if any.
fn collect(
    results: impl IntoIterator<Item = ResponseAnalysis>,
) -> Result<Vec<Analysis>, TableAnalysisError> {
    let mut out = Vec::new();
    for a in results {
        match a? {
            Some(a) => out.push(a),
            None => return Ok(Vec::new()),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effect_estimates_are_the_analysis_effects() {
        for preset in ["thesis", "chains"] {
            let study = crate::preset::load(preset).unwrap();
            let design = study.design().unwrap();
            let runs = study.configurations();
            let y: Vec<f64> = (0..runs).map(|i| ((i * 7919) % 101) as f64 * 0.3).collect();
            let data = FactorialData {
                factors: study.factors.iter().map(|f| f.name.clone()).collect(),
                y: y.iter().map(|&v| vec![v]).collect(),
                blocked: false,
            };
            let options = AnalysisOptions {
                pool_order: study.analysis.pool_order,
                alpha: study.analysis.alpha,
            };
            let a = analyze_fraction(&data, &design, &options).unwrap();
            let e = effect_estimates(&design, &y);
            assert_eq!(e.len(), a.effects.len(), "{preset}");
            for (x, eff) in e.iter().zip(&a.effects) {
                assert!(
                    (x - eff.effect).abs() < 1e-9,
                    "{preset} {}: {x} vs {}",
                    eff.term,
                    eff.effect
                );
            }
        }
    }
}
