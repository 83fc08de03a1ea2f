//! Infeasible trials and the 1 % rule: a configuration whose statistics
//! leave out more than [`INFEASIBLE_LIMIT`] of its trials withholds every
//! significance. The text report, the JSON (`pareto.bars[].significant`)
//! and the explorer all apply it through [`significance_withheld`].

use std::borrow::Cow;

use crate::analysis::Analysis;
use crate::mc::StatsTable;

/// Above this fraction of infeasible trials in any configuration no effect
/// is called significant: the statistics of that configuration leave out
/// the trials that failed, so its effects are biased by an unknown amount.
pub const INFEASIBLE_LIMIT: f64 = 0.01;

/// The infeasible trials of one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Infeasible {
    pub config: usize,
    pub infeasible: u64,
    /// Trials evaluated, feasible and infeasible.
    pub trials: u64,
}

impl Infeasible {
    /// Infeasible trials of configuration `config` so far.
    pub fn of(table: &StatsTable, config: usize) -> Infeasible {
        let infeasible = table.infeasible_config(config);
        let trials = if table.responses.is_empty() {
            infeasible
        } else {
            table.samples_config(config) + infeasible
        };
        Infeasible {
            config,
            infeasible,
            trials,
        }
    }

    /// The infeasible fraction of the trials (0 before any).
    pub fn fraction(&self) -> f64 {
        if self.trials == 0 {
            0.0
        } else {
            self.infeasible as f64 / self.trials as f64
        }
    }

    /// Too many for significance (above [`INFEASIBLE_LIMIT`]).
    pub fn too_many(&self) -> bool {
        self.fraction() > INFEASIBLE_LIMIT
    }

    /// `1.2 %`, `<0.01 %`.
    pub fn percent(&self) -> String {
        percent(self.fraction())
    }
}

/// A fraction as a percentage with about two significant digits; never
/// `0 %` for a fraction above zero.
pub fn percent(fraction: f64) -> String {
    let p = 100.0 * fraction;
    if p == 0.0 {
        "0 %".into()
    } else if p < 0.01 {
        "<0.01 %".into()
    } else if p < 1.0 {
        format!("{p:.2} %")
    } else if p < 10.0 {
        format!("{p:.1} %")
    } else {
        format!("{p:.0} %")
    }
}

/// The configurations with any infeasible trial, in Yates order.
pub fn infeasible_configs(table: &StatsTable) -> Vec<Infeasible> {
    (0..table.configs)
        .map(|c| Infeasible::of(table, c))
        .filter(|i| i.infeasible > 0)
        .collect()
}

/// The configuration with the largest infeasible fraction when it is above
/// [`INFEASIBLE_LIMIT`]: then no effect is called significant.
pub fn significance_withheld(table: &StatsTable) -> Option<Infeasible> {
    infeasible_configs(table)
        .into_iter()
        .filter(Infeasible::too_many)
        .max_by(|a, b| a.fraction().total_cmp(&b.fraction()))
}

/// Why no effect is called significant, naming the worst configuration.
pub fn withheld_reason(worst: &Infeasible, label: &str) -> String {
    format!(
        "no significance drawn: configuration {label} has {} infeasible trials (above {})",
        worst.percent(),
        percent(INFEASIBLE_LIMIT)
    )
}

/// `a` as the reports give it: with `withheld`, no Pareto bar is
/// significant (the text report and the explorer mark none either).
pub fn as_reported(a: &Analysis, withheld: bool) -> Cow<'_, Analysis> {
    if !withheld || !a.pareto.bars.iter().any(|b| b.significant) {
        return Cow::Borrowed(a);
    }
    let mut out = a.clone();
    for b in &mut out.pareto.bars {
        b.significant = false;
    }
    Cow::Owned(out)
}
