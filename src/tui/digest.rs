//! The display digest of a snapshot: every per-configuration summary, the
//! pass/fail of every configuration against the study's checks, and the
//! pooled histogram and summary per response. It is computed once per
//! snapshot on a worker thread, so drawing a frame never computes
//! statistics (quantiles of 2^k histograms are too slow for a frame).

use crate::mc::{Histogram, Moments, Snapshot, Summary};
use crate::report::text::{Infeasible, significance_withheld};

/// Bins of the pooled (all configurations) histogram.
pub const POOLED_BINS: usize = 256;

#[derive(Clone, Debug, PartialEq)]
pub struct Digest {
    pub configs: usize,
    pub responses: usize,
    /// `[config * responses + response]`.
    pub summaries: Vec<Summary>,
    /// Per configuration: `None` when the study has no checks (or a checked
    /// response is not in the table), else whether every check passes.
    pub pass: Vec<Option<bool>>,
    /// Per response: all configurations pooled.
    pub pooled: Vec<(Summary, Histogram)>,
    /// Per configuration: the infeasible trials, left out of its statistics.
    pub infeasible: Vec<Infeasible>,
    /// The worst configuration when it has too many infeasible trials for
    /// significance: then no effect is marked significant.
    pub withheld: Option<Infeasible>,
}

impl Digest {
    /// Digests `snapshot` (on the worker thread, never while drawing).
    pub fn of(snapshot: &Snapshot) -> Digest {
        let table = &snapshot.table;
        let nr = table.responses.len();
        let mut summaries = Vec::with_capacity(table.configs * nr);
        for c in 0..table.configs {
            for r in 0..nr {
                summaries.push(table.summary(c, r));
            }
        }
        let checks: Vec<_> = snapshot
            .study
            .checks
            .iter()
            .map(|ch| (table.response_index(ch.response), ch.statistic, ch.limit))
            .collect();
        let pass = (0..table.configs)
            .map(|c| {
                if checks.is_empty() {
                    return None;
                }
                let mut all = true;
                for (r, statistic, limit) in &checks {
                    let r = (*r)?;
                    let s = summaries[c * nr + r];
                    if s.n == 0 {
                        return None;
                    }
                    // NaN (no feasible sample) fails.
                    all &= s.get(*statistic) <= *limit;
                }
                Some(all)
            })
            .collect();
        let pooled = (0..nr)
            .map(|r| {
                let parts: Vec<Histogram> =
                    (0..table.configs).map(|c| table.histogram(c, r)).collect();
                let hist = Histogram::pooled(&parts, POOLED_BINS);
                let mut m = Moments::default();
                for c in 0..table.configs {
                    m.merge(&table.moments_pooled(c, r));
                }
                (Summary::of(&m, &hist), hist)
            })
            .collect();
        Digest {
            configs: table.configs,
            responses: nr,
            summaries,
            pass,
            pooled,
            infeasible: (0..table.configs)
                .map(|c| Infeasible::of(table, c))
                .collect(),
            withheld: significance_withheld(table),
        }
    }

    /// Whether any configuration has an infeasible trial.
    pub fn any_infeasible(&self) -> bool {
        self.infeasible.iter().any(|i| i.infeasible > 0)
    }

    /// All configurations together.
    pub fn infeasible_total(&self) -> Infeasible {
        Infeasible {
            config: 0,
            infeasible: self.infeasible.iter().map(|i| i.infeasible).sum(),
            trials: self.infeasible.iter().map(|i| i.trials).sum(),
        }
    }

    pub fn summary(&self, config: usize, response: usize) -> Option<&Summary> {
        if response >= self.responses {
            return None;
        }
        self.summaries.get(config * self.responses + response)
    }
}
