//! What a calibrated study's table holds beyond its calibrated responses,
//! for the reports and the explorer: the same robots' uncalibrated
//! statistics (as a table of their own, so everything that reads a table
//! reads them too), and each configuration's calibration summary.

use std::sync::Arc;

use super::Rows;
use crate::calibration::Fitted;
use crate::mc::analyze::{TableAnalysisError, analyze_table};
use crate::mc::stats::Moments;
use crate::mc::{Snapshot, StatsTable};
use crate::study::Study;

/// The rows of `study` if `table` has them (a calibrated study's table).
fn rows_of(study: &Study, table: &StatsTable) -> Option<Rows> {
    Rows::of(study).filter(|r| table.rows == r.count() && table.responses.len() == r.responses)
}

/// The uncalibrated statistics of `table`'s robots as a table of the
/// study's responses; `None` unless `table` is a calibrated study's.
pub fn uncalibrated_table(study: &Study, table: &StatsTable) -> Option<StatsTable> {
    let rows = rows_of(study, table)?;
    let r = rows.responses;
    let wide = table.layout();
    let mut out = StatsTable::new(
        table.configs,
        table.replicates,
        table.responses.clone(),
        vec![(-1.0, 1.0); table.configs * r],
    );
    let narrow = out.layout();
    for config in 0..table.configs {
        for ri in 0..r {
            out.ranges[narrow.range(config, ri)] =
                table.ranges[wide.range(config, rows.uncalibrated(ri))];
        }
        for rep in 0..table.replicates {
            for ri in 0..r {
                let (from, to) = (
                    wide.slot(rep, config, rows.uncalibrated(ri)),
                    narrow.slot(rep, config, ri),
                );
                out.moments[to] = table.moments[from];
                out.counts[narrow.counts(to)].copy_from_slice(&table.counts[wide.counts(from)]);
            }
        }
    }
    out.infeasible.clone_from(&table.infeasible);
    out.batches = table
        .batches
        .select(rows.uncalibrated(0)..rows.uncalibrated(r));
    Some(out)
}

/// The snapshot of the same run showing the uncalibrated statistics: its
/// table is [`uncalibrated_table`], its analysis that table's on the
/// study's statistic. `None` unless the snapshot is a calibrated study's.
pub fn uncalibrated_snapshot(snapshot: &Snapshot) -> Option<Result<Snapshot, TableAnalysisError>> {
    let study = &snapshot.study;
    let table = uncalibrated_table(study, &snapshot.table)?;
    let analysis = if snapshot.analysis.is_empty() {
        Ok(Vec::new())
    } else {
        analyze_table(study, &table, study.analysis.statistic)
    };
    Some(analysis.map(|analysis| Snapshot {
        table: Arc::new(table),
        analysis,
        until: None,
        ..snapshot.clone()
    }))
}

/// One fitted parameter's fitted − true over a configuration's robots
/// (µm or arcsec).
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterScatter {
    pub param: Fitted,
    pub n: u64,
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// Standard uncertainty of `std` (the robots are independent).
    pub u_std: f64,
}

/// A configuration's calibration: how the fits went.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationSummary {
    /// Robots probed and fitted, all replicates.
    pub robots: u64,
    /// Of them, the fits that did not converge (their trials are counted
    /// infeasible, never averaged).
    pub unconverged: u64,
    pub iterations_mean: f64,
    pub iterations_max: f64,
    /// √(mean of the robots' squared post-fit probe residual RMS): the RMS
    /// of every post-fit probe residual, µm.
    pub residual_rms_um: f64,
    /// Its standard uncertainty.
    pub residual_rms_u: f64,
    /// The largest robot's residual RMS, µm.
    pub residual_max_um: f64,
    pub parameters: Vec<ParameterScatter>,
}

fn pooled(table: &StatsTable, config: usize, row: usize) -> Moments {
    let mut m = Moments::default();
    for rep in 0..table.replicates {
        m.merge(&table.moments[table.slot(rep, config, row)]);
    }
    m
}

/// The calibration summary of configuration `config` of a calibrated
/// study's `table`.
pub fn calibration_summary(
    study: &Study,
    table: &StatsTable,
    config: usize,
) -> Option<CalibrationSummary> {
    let rows = rows_of(study, table)?;
    let params = study.calibrated()?.method.parameters();
    let iterations = pooled(table, config, rows.iterations());
    let residual = pooled(table, config, rows.residual());
    let nan_if_empty = |m: &Moments, x: f64| if m.n > 0 { x } else { f64::NAN };
    // u(rms) of independent values: u(q)/(2·rms) with q the mean square,
    // and u(q) ≈ 2·mean·s/√n (the delta method: Σx⁴ is not kept)
    let residual_rms_u = if residual.n > 1 && residual.rms() > 0.0 {
        residual.mean * residual.std() / (residual.rms() * (residual.n as f64).sqrt())
    } else {
        f64::NAN
    };
    let parameters = params
        .iter()
        .enumerate()
        .map(|(k, &param)| {
            let m = pooled(table, config, rows.parameter(k));
            ParameterScatter {
                param,
                n: m.n,
                mean: nan_if_empty(&m, m.mean),
                std: nan_if_empty(&m, m.std()),
                min: nan_if_empty(&m, m.min),
                max: nan_if_empty(&m, m.max),
                u_std: if m.n > 1 {
                    m.std() / (2.0 * (m.n - 1) as f64).sqrt()
                } else {
                    f64::NAN
                },
            }
        })
        .collect();
    Some(CalibrationSummary {
        robots: iterations.n,
        unconverged: iterations.n.saturating_sub(residual.n),
        iterations_mean: nan_if_empty(&iterations, iterations.mean),
        iterations_max: nan_if_empty(&iterations, iterations.max),
        residual_rms_um: nan_if_empty(&residual, residual.rms()),
        residual_rms_u,
        residual_max_um: nan_if_empty(&residual, residual.max),
        parameters,
    })
}
