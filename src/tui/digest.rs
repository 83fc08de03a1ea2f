//! The display digest of a snapshot: every per-configuration summary, the
//! pass/fail of every configuration against the study's checks, and the
//! pooled histogram and summary per response. It is computed once per
//! snapshot on a worker thread, so drawing a frame never computes
//! statistics (quantiles of 2^k histograms are too slow for a frame).

use std::sync::Arc;

use crate::mc::{Histogram, Moments, Snapshot, Summary};
use crate::report::infeasible::{Infeasible, significance_withheld};
use crate::study::{Basis, Check, CheckVerdict};

/// Bins of the pooled (all configurations) histogram.
pub const POOLED_BINS: usize = 256;

#[derive(Clone, Debug, PartialEq)]
pub struct Digest {
    pub configs: usize,
    pub responses: usize,
    /// `[config * responses + response]`.
    pub summaries: Vec<Summary>,
    /// Per configuration: `None` when the study has no checks, else the
    /// worst verdict of its checks (a check without data fails).
    pub pass: Vec<Option<CheckVerdict>>,
    /// The number of the study's checks.
    pub checks: usize,
    /// `[config * checks + check]`: that check's verdict ([`Check::verdict`]).
    pub check_pass: Vec<CheckVerdict>,
    /// Per response: all configurations pooled.
    pub pooled: Vec<(Summary, Histogram)>,
    /// Per response: all configurations pooled for drawing, each
    /// configuration's counts spread over the pooled bins they overlap.
    pub pooled_density: Vec<Density>,
    /// Per configuration: the infeasible trials, left out of its statistics.
    pub infeasible: Vec<Infeasible>,
    /// The worst configuration when it has too many infeasible trials for
    /// significance: then no effect is marked significant.
    pub withheld: Option<Infeasible>,
    /// Per configuration: its factors' levels (bit j high) and its label,
    /// from the study's design (a fraction's runs are not the Yates order).
    pub run_levels: Vec<u64>,
    pub labels: Vec<String>,
    /// A calibrated run: the same robots' uncalibrated statistics, as a
    /// snapshot and digest of their own (the explorer toggles to it).
    pub uncalibrated: Option<Alternate>,
}

/// A second view of a snapshot: its uncalibrated statistics.
#[derive(Clone, Debug)]
pub struct Alternate {
    pub snapshot: Arc<Snapshot>,
    pub digest: Arc<Digest>,
}

impl PartialEq for Alternate {
    /// The same view of the same snapshot.
    fn eq(&self, other: &Alternate) -> bool {
        Arc::ptr_eq(&self.snapshot, &other.snapshot) && self.digest == other.digest
    }
}

impl Digest {
    /// The label of configuration `c` (`?` beyond the table).
    pub fn label(&self, c: usize) -> &str {
        self.labels.get(c).map_or("?", String::as_str)
    }

    /// Whether factor `j` is high in configuration `c`.
    pub fn high(&self, c: usize, j: usize) -> bool {
        self.run_levels.get(c).is_some_and(|m| m >> j & 1 == 1)
    }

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
        let (check_pass, pass) = verdicts(snapshot, &summaries);
        let nc = snapshot.study.checks.len();
        let mut pooled_density = Vec::with_capacity(nr);
        let pooled = (0..nr)
            .map(|r| {
                let parts: Vec<Histogram> =
                    (0..table.configs).map(|c| table.histogram(c, r)).collect();
                let hist = Histogram::pooled(&parts, POOLED_BINS);
                let mut density = Density::new(hist.min, hist.max, POOLED_BINS);
                for part in &parts {
                    density.add(part);
                }
                pooled_density.push(density);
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
            checks: nc,
            check_pass,
            pooled,
            pooled_density,
            infeasible: (0..table.configs)
                .map(|c| Infeasible::of(table, c))
                .collect(),
            withheld: significance_withheld(table),
            run_levels: snapshot.study.run_levels(),
            labels: snapshot.study.labels(),
            uncalibrated: crate::mc::calibrated::view::uncalibrated_snapshot(snapshot)
                .and_then(Result::ok)
                .map(|s| Alternate {
                    digest: Arc::new(Digest::of(&s)),
                    snapshot: Arc::new(s),
                }),
        }
    }

    /// This digest with the verdicts of `snapshot`'s checks (the same
    /// table, other checks): the statistics are not computed again.
    pub fn with_checks_of(&self, snapshot: &Snapshot) -> Digest {
        let (check_pass, pass) = verdicts(snapshot, &self.summaries);
        Digest {
            check_pass,
            pass,
            checks: snapshot.study.checks.len(),
            ..self.clone()
        }
    }

    /// The checks configuration `config` fails (0-based), with their
    /// verdicts.
    pub fn failed_checks(&self, config: usize) -> Vec<(usize, CheckVerdict)> {
        self.check_pass
            .get(config * self.checks..(config + 1) * self.checks)
            .map_or_else(Vec::new, |r| {
                r.iter()
                    .copied()
                    .enumerate()
                    .filter(|(_, v)| !v.passes())
                    .collect()
            })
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

/// Per configuration and check the one verdict ([`Check::verdict`]; no
/// data fails), `[config * checks + check]`, and per configuration the
/// worst of them (`None` without checks).
fn verdicts(
    snapshot: &Snapshot,
    summaries: &[Summary],
) -> (Vec<CheckVerdict>, Vec<Option<CheckVerdict>>) {
    let table = &snapshot.table;
    let nr = table.responses.len();
    let checks: Vec<(&Check, Option<usize>)> = snapshot
        .study
        .checks
        .iter()
        .map(|ch| (ch, table.response_index(ch.response)))
        .collect();
    let check_pass: Vec<CheckVerdict> = (0..table.configs)
        .flat_map(|c| {
            checks.iter().map(move |(check, r)| {
                let s = r.and_then(|r| summaries.get(c * nr + r));
                check.verdict(
                    s.map(|s| s.get(check.statistic)),
                    s.map_or(f64::NAN, |s| s.u_of(check.statistic)),
                    Basis::Value,
                )
            })
        })
        .collect();
    let nc = checks.len();
    let pass = (0..table.configs)
        .map(|c| check_pass[c * nc..(c + 1) * nc].iter().copied().max())
        .collect();
    (check_pass, pass)
}

/// Counts over equal bins of [lo, hi], fractional once re-binned: a
/// histogram drawn at any width. Counts are spread over the bins a source
/// interval overlaps, in proportion to the overlap, so re-binning onto
/// finer or coarser bins keeps the shape (no comb of empty bins) and the
/// total.
#[derive(Clone, Debug, PartialEq)]
pub struct Density {
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<f64>,
}

impl Density {
    /// Empty, `bins` bins over [lo, hi] (a point when `hi <= lo`).
    pub fn new(lo: f64, hi: f64, bins: usize) -> Density {
        Density {
            lo,
            hi,
            counts: vec![0.0; bins.max(1)],
        }
    }

    /// `h` re-binned onto `bins` bins over [lo, hi].
    pub fn of(h: &Histogram, lo: f64, hi: f64, bins: usize) -> Density {
        let mut d = Density::new(lo, hi, bins);
        d.add(h);
        d
    }

    /// Adds the counts of `h`: each bin over its interval, the tails over
    /// [min, lo) and [hi, max].
    pub fn add(&mut self, h: &Histogram) {
        let bw = h.bin_width();
        for (i, &c) in h.bins.iter().enumerate() {
            self.spread(h.lo + i as f64 * bw, h.lo + (i + 1) as f64 * bw, c as f64);
        }
        self.spread(h.min, h.lo, h.under as f64);
        self.spread(h.hi, h.max, h.over as f64);
    }

    /// These counts re-binned onto `bins` bins over [lo, hi].
    pub fn rebin(&self, lo: f64, hi: f64, bins: usize) -> Density {
        let mut d = Density::new(lo, hi, bins);
        let bw = (self.hi - self.lo) / self.counts.len() as f64;
        for (i, &c) in self.counts.iter().enumerate() {
            d.spread(self.lo + i as f64 * bw, self.lo + (i + 1) as f64 * bw, c);
        }
        d
    }

    /// `count` spread evenly over [a, b] (all at `a` when b ≤ a); what lies
    /// outside [lo, hi] goes to the end bins.
    fn spread(&mut self, a: f64, b: f64, count: f64) {
        if count == 0.0 || !(a.is_finite() && b.is_finite()) {
            return;
        }
        let n = self.counts.len();
        let last = n - 1;
        if self.hi <= self.lo {
            self.counts[0] += count;
            return;
        }
        let scale = n as f64 / (self.hi - self.lo);
        let ca = ((a - self.lo) * scale).clamp(0.0, n as f64);
        let cb = ((b - self.lo) * scale).clamp(0.0, n as f64);
        if cb - ca < 1e-12 {
            self.counts[(ca.floor() as usize).min(last)] += count;
            return;
        }
        let mut j = ca.floor();
        while j < cb {
            let overlap = cb.min(j + 1.0) - ca.max(j);
            if overlap > 0.0 {
                self.counts[(j as usize).min(last)] += count * overlap / (cb - ca);
            }
            j += 1.0;
        }
    }

    pub fn total(&self) -> f64 {
        self.counts.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(bins: usize, lo: f64, hi: f64) -> Histogram {
        Histogram {
            lo,
            hi,
            bins: vec![100; bins],
            under: 0,
            over: 0,
            min: lo,
            max: hi,
        }
    }

    #[test]
    fn counts_are_kept_when_rebinned() {
        let mut h = flat(256, -2.0, 3.0);
        h.under = 7;
        h.min = -2.5;
        for width in [1, 10, 60, 250, 300] {
            let d = Density::of(&h, -2.5, 3.0, width);
            assert!((d.total() - h.total() as f64).abs() < 1e-6, "{width}");
            let again = d.rebin(-2.5, 3.0, 77);
            assert!((again.total() - h.total() as f64).abs() < 1e-6, "{width}");
        }
    }

    #[test]
    fn a_flat_histogram_stays_flat_on_finer_and_coarser_bins() {
        let h = flat(180, 0.0, 1.0);
        for width in [43, 180, 233, 250, 1000] {
            let d = Density::of(&h, 0.0, 1.0, width);
            let (lo, hi) = d
                .counts
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), c| (a.min(*c), b.max(*c)));
            assert!(hi - lo < 1e-9 * hi, "{width}: {lo}..{hi}");
        }
    }
}
