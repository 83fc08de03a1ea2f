//! Reports of a finished (or cancelled) run: the plain-text report, JSON,
//! the per-configuration CSV, and the evaluation of the study's checks.
//! Everything here reads a [`Snapshot`]; nothing is computed twice.

pub mod allocation;
pub mod calibration;
pub mod csv;
pub mod json;
pub mod map;
pub mod number;
pub mod sobol;
pub mod text;

use crate::mc::Snapshot;
use crate::study::{Check, Response, Statistic};

/// A check evaluated on a snapshot: the worst configuration decides.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckResult {
    pub response: Response,
    pub statistic: Statistic,
    pub limit: f64,
    /// Largest value of the statistic over all configurations.
    pub value: f64,
    /// Monte Carlo standard uncertainty of `value` (NaN when unknown).
    pub u: f64,
    /// Label of the configuration with that value.
    pub config: String,
    pub pass: bool,
}

/// The value `check` tests in configuration `config` (`None` without data).
pub fn check_value(snapshot: &Snapshot, check: &Check, config: usize) -> Option<f64> {
    let r = snapshot.table.response_index(check.response)?;
    let v = snapshot.table.summary(config, r).get(check.statistic);
    v.is_finite().then_some(v)
}

/// Every check of the study: passes when no configuration exceeds the limit.
pub fn evaluate_checks(snapshot: &Snapshot) -> Vec<CheckResult> {
    let labels = snapshot.study.labels();
    snapshot
        .study
        .checks
        .iter()
        .map(|check| {
            let mut worst = (f64::NEG_INFINITY, 0usize);
            let mut missing = None;
            for c in 0..snapshot.table.configs {
                match check_value(snapshot, check, c) {
                    Some(v) if v > worst.0 => worst = (v, c),
                    Some(_) => {}
                    None => missing = missing.or(Some(c)),
                }
            }
            // a configuration without data fails the check, and is named
            if let Some(c) = missing {
                worst = (f64::NAN, c);
            }
            let u = snapshot
                .table
                .response_index(check.response)
                .filter(|_| worst.0.is_finite())
                .map_or(f64::NAN, |r| {
                    snapshot.table.summary(worst.1, r).u_of(check.statistic)
                });
            CheckResult {
                response: check.response,
                statistic: check.statistic,
                limit: check.limit,
                value: worst.0,
                u,
                config: labels[worst.1].clone(),
                pass: missing.is_none() && worst.0 <= check.limit,
            }
        })
        .collect()
}
