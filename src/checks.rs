//! The study's checks on a run's results: the one evaluation behind the
//! report, `run`'s exit code and `optimize`'s verification, each verdict
//! by [`Check::verdict`] (the explorer applies the same verdict to the
//! statistics it has digested). A configuration without data fails.

use crate::mc::Snapshot;
use crate::study::{Basis, Check, CheckVerdict, Response, Statistic};

/// A check evaluated on a snapshot: the worst configuration decides.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckResult {
    pub response: Response,
    pub statistic: Statistic,
    pub limit: f64,
    /// Largest value of the statistic over all configurations (NaN when a
    /// configuration has none: then that configuration decides).
    pub value: f64,
    /// Monte Carlo standard uncertainty of `value` (NaN when unknown).
    pub u: f64,
    /// Label of the configuration with that value.
    pub config: String,
    /// The verdict of that configuration by [`Basis::Value`].
    pub verdict: CheckVerdict,
}

impl CheckResult {
    /// Every configuration meets the limit.
    pub fn pass(&self) -> bool {
        self.verdict.passes()
    }

    /// The verdict of the worst configuration by `basis`.
    pub fn verdict_by(&self, basis: Basis) -> CheckVerdict {
        let check = Check {
            response: self.response,
            statistic: self.statistic,
            limit: self.limit,
        };
        check.verdict(Some(self.value), self.u, basis)
    }
}

/// The value `check` tests in configuration `config` (`None` without data).
pub fn check_value(snapshot: &Snapshot, check: &Check, config: usize) -> Option<f64> {
    let r = snapshot.table.response_index(check.response)?;
    let v = snapshot.table.summary(config, r).get(check.statistic);
    v.is_finite().then_some(v)
}

/// Every check of the study: passes when no configuration exceeds the
/// limit; a configuration without data fails it, and is named.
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
                verdict: check.verdict(Some(worst.0), u, Basis::Value),
            }
        })
        .collect()
}
