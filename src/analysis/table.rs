//! The analysis of a Monte Carlo run's table: one factorial analysis per
//! response, of the chosen statistic per configuration and replicate.
//!
//! The engine attaches it to every snapshot; the explorer calls it again,
//! off its UI thread, when the user switches the statistic.

use rayon::prelude::*;

use crate::analysis::{Analysis, AnalysisOptions, FactorialData, analyze_fraction};
use crate::design::FractionalDesign;
use crate::mc::StatsTable;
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
    Ok(Some(a))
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
