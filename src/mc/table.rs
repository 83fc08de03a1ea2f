//! The table of a run's streaming statistics and its flat layout.
//!
//! Everything is stored flat, `[replicate][config][response]` for moments
//! and `[replicate][config][response][bin]` for histogram counts; [`Layout`]
//! is the one place that knows the index arithmetic.

use std::ops::Range;

use crate::mc::Summary;
use crate::mc::stats::{BINS, Histogram, Moments};
use crate::mc::uncertainty::{BATCHES, BatchSums, scale_of, uncertainty};
use crate::study::{Response, Statistic};

/// Index arithmetic of the flat tables of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub replicates: usize,
    pub configs: usize,
    pub responses: usize,
}

impl Layout {
    /// Counts per histogram: under, `BINS` bins, over.
    pub const HISTOGRAM: usize = BINS + 2;

    /// Number of (replicate, configuration, response) slots.
    pub fn slots(&self) -> usize {
        self.replicates * self.configs * self.responses
    }

    /// The layout of one replicate's slots (a block's).
    pub fn one_replicate(self) -> Layout {
        Layout {
            replicates: 1,
            ..self
        }
    }

    /// The moments slot of (replicate, configuration, response).
    #[inline]
    pub fn slot(&self, rep: usize, config: usize, response: usize) -> usize {
        self.cell(rep, config) * self.responses + response
    }

    /// The slots of every response of (replicate, configuration).
    #[inline]
    pub fn slots_of(&self, rep: usize, config: usize) -> Range<usize> {
        let first = self.cell(rep, config) * self.responses;
        first..first + self.responses
    }

    /// The (replicate, configuration) cell: the index of its infeasible count.
    #[inline]
    pub fn cell(&self, rep: usize, config: usize) -> usize {
        rep * self.configs + config
    }

    /// Length of the histogram counts.
    pub fn counts_len(&self) -> usize {
        self.slots() * Self::HISTOGRAM
    }

    /// The counts of one slot's histogram.
    #[inline]
    pub fn counts(&self, slot: usize) -> Range<usize> {
        slot * Self::HISTOGRAM..(slot + 1) * Self::HISTOGRAM
    }

    /// The counts of every response of (replicate, configuration).
    #[inline]
    pub fn counts_of(&self, rep: usize, config: usize) -> Range<usize> {
        let slots = self.slots_of(rep, config);
        slots.start * Self::HISTOGRAM..slots.end * Self::HISTOGRAM
    }

    /// The histogram range of (configuration, response): ranges are shared by
    /// all replicates, `[config][response]`.
    #[inline]
    pub fn range(&self, config: usize, response: usize) -> usize {
        config * self.responses + response
    }

    /// The ranges of every response of a configuration.
    #[inline]
    pub fn ranges_of(&self, config: usize) -> Range<usize> {
        let first = self.range(config, 0);
        first..first + self.responses
    }
}

/// All streaming statistics of a run, indexed by (replicate, configuration,
/// row). Response slots follow `responses`; a calibrated study keeps more
/// rows after them (`rows`, see [`crate::mc::calibrated::Rows`]).
#[derive(Clone, Debug, PartialEq)]
pub struct StatsTable {
    pub configs: usize,
    pub replicates: usize,
    pub responses: Vec<Response>,
    /// Rows per configuration: `responses.len()`, or more in a calibrated
    /// study.
    pub rows: usize,
    /// `[rep][config][response]`
    pub moments: Vec<Moments>,
    /// Histogram range per `[config][response]` (shared by all replicates).
    pub ranges: Vec<(f64, f64)>,
    /// `[rep][config][response][BINS + 2]`: under, bins, over.
    pub counts: Vec<u64>,
    /// Infeasible (no real forward-kinematics solution) samples per `[rep][config]`.
    pub infeasible: Vec<u64>,
    /// Position batches' sums, all replicates together, for the Monte Carlo
    /// uncertainty ([`crate::mc::uncertainty`]).
    pub batches: BatchSums,
}

impl StatsTable {
    pub fn new(
        configs: usize,
        replicates: usize,
        responses: Vec<Response>,
        ranges: Vec<(f64, f64)>,
    ) -> Self {
        let rows = responses.len();
        StatsTable::with_rows(configs, replicates, responses, rows, ranges)
    }

    /// A table of `rows` rows per configuration, the first `responses`.
    pub fn with_rows(
        configs: usize,
        replicates: usize,
        responses: Vec<Response>,
        rows: usize,
        ranges: Vec<(f64, f64)>,
    ) -> Self {
        let rows = rows.max(responses.len());
        let layout = Layout {
            replicates,
            configs,
            responses: rows,
        };
        StatsTable {
            configs,
            replicates,
            moments: vec![Moments::default(); layout.slots()],
            counts: vec![0; layout.counts_len()],
            infeasible: vec![0; replicates * configs],
            batches: BatchSums::new(configs, rows),
            ranges,
            responses,
            rows,
        }
    }

    /// The flat layout: `responses` of it counts every row.
    pub fn layout(&self) -> Layout {
        Layout {
            replicates: self.replicates,
            configs: self.configs,
            responses: self.rows,
        }
    }

    #[inline]
    pub fn slot(&self, rep: usize, config: usize, response: usize) -> usize {
        self.layout().slot(rep, config, response)
    }

    pub fn response_index(&self, response: Response) -> Option<usize> {
        self.responses.iter().position(|r| *r == response)
    }

    /// Histogram of one replicate.
    pub fn histogram_rep(&self, rep: usize, config: usize, response: usize) -> Histogram {
        let layout = self.layout();
        let s = layout.slot(rep, config, response);
        let c = &self.counts[layout.counts(s)];
        let m = &self.moments[s];
        let (lo, hi) = self.ranges[layout.range(config, response)];
        Histogram {
            lo,
            hi,
            bins: c[1..=BINS].to_vec(),
            under: c[0],
            over: c[BINS + 1],
            min: m.min,
            max: m.max,
        }
    }

    /// Histogram of a configuration, all replicates added.
    pub fn histogram(&self, config: usize, response: usize) -> Histogram {
        let mut h = self.histogram_rep(0, config, response);
        for rep in 1..self.replicates {
            h.add(&self.histogram_rep(rep, config, response));
        }
        h
    }

    /// Moments of a configuration, replicates merged in order.
    pub fn moments_pooled(&self, config: usize, response: usize) -> Moments {
        let mut m = Moments::default();
        for rep in 0..self.replicates {
            m.merge(&self.moments[self.slot(rep, config, response)]);
        }
        m
    }

    /// Summary of a configuration over all replicates, with the Monte
    /// Carlo uncertainties.
    pub fn summary(&self, config: usize, response: usize) -> Summary {
        let m = self.moments_pooled(config, response);
        let h = self.histogram(config, response);
        let mut s = Summary::of(&m, &h);
        s.u = uncertainty(&self.batch_sums(config, response), &m, &h);
        s
    }

    /// Per position batch (n, Σx, Σx²) of (config, response).
    pub fn batch_sums(&self, config: usize, response: usize) -> [(f64, f64, f64); BATCHES] {
        let range = self.ranges[self.layout().range(config, response)];
        self.batches.batches(config, response, scale_of(range))
    }

    /// Value of `statistic` for one replicate of a configuration (only the
    /// percentile needs the histogram).
    pub fn value_rep(
        &self,
        rep: usize,
        config: usize,
        response: usize,
        statistic: Statistic,
    ) -> f64 {
        let m = &self.moments[self.slot(rep, config, response)];
        if m.n == 0 {
            return f64::NAN;
        }
        match statistic {
            Statistic::Std => m.std(),
            Statistic::Mean => m.mean,
            Statistic::Rms => m.rms(),
            Statistic::P95 => self.histogram_rep(rep, config, response).abs_quantile(0.95),
        }
    }

    /// Value of `statistic` per configuration and replicate: the observations
    /// of the factorial analysis, `y[config][rep]`.
    pub fn observations(&self, response: usize, statistic: Statistic) -> Vec<Vec<f64>> {
        (0..self.configs)
            .map(|c| {
                (0..self.replicates)
                    .map(|r| self.value_rep(r, c, response, statistic))
                    .collect()
            })
            .collect()
    }

    pub fn infeasible_total(&self) -> u64 {
        self.infeasible.iter().sum()
    }

    pub fn infeasible_config(&self, config: usize) -> u64 {
        let layout = self.layout();
        (0..self.replicates)
            .map(|r| self.infeasible[layout.cell(r, config)])
            .sum()
    }

    /// Samples counted so far in one configuration (feasible ones).
    pub fn samples_config(&self, config: usize) -> u64 {
        self.moments_pooled(config, 0).n
    }
}
