//! The Monte Carlo engine and what it publishes.
//!
//! `plan` compiles a [`Study`] into sources of random error and per-configuration
//! scales; `sampling` owns the keyed random streams; `kernel` evaluates a batch of
//! trials for every configuration; `engine` runs rounds on rayon and publishes
//! [`Snapshot`]s; `stats` holds the streaming moments and histograms;
//! `reference` is the plain scalar implementation the kernel is tested against.

pub mod engine;
pub mod kernel;
pub mod plan;
pub mod reference;
pub mod sampling;
pub mod stats;

use std::sync::Arc;
use std::time::Duration;

use crate::analysis::Analysis;
use crate::study::{Response, Statistic, Study};
pub use engine::{RunHandle, RunOptions, run, spawn};
pub use stats::{BINS, Histogram, Moments};

/// Where a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunState {
    Running,
    Done,
    Cancelled,
}

impl RunState {
    pub fn name(self) -> &'static str {
        match self {
            RunState::Running => "running",
            RunState::Done => "done",
            RunState::Cancelled => "cancelled",
        }
    }
}

/// Summary of one (configuration, response) over all replicates so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    pub n: u64,
    pub mean: f64,
    pub std: f64,
    pub rms: f64,
    /// 95th percentile of |value|.
    pub p95: f64,
    pub min: f64,
    pub max: f64,
    /// 2.5 % and 97.5 % quantiles: the 95 % coverage interval.
    pub ci95: (f64, f64),
}

impl Summary {
    /// The summary of a stream from its moments and histogram (NaN
    /// everywhere for an empty stream).
    pub fn of(m: &Moments, h: &Histogram) -> Summary {
        if m.n == 0 {
            return Summary {
                n: 0,
                mean: f64::NAN,
                std: f64::NAN,
                rms: f64::NAN,
                p95: f64::NAN,
                min: f64::NAN,
                max: f64::NAN,
                ci95: (f64::NAN, f64::NAN),
            };
        }
        let cdf = stats::Cdf::new(h);
        Summary {
            n: m.n,
            mean: m.mean,
            std: m.std(),
            rms: m.rms(),
            p95: cdf.abs_quantile(0.95),
            min: m.min,
            max: m.max,
            ci95: (cdf.quantile(0.025), cdf.quantile(0.975)),
        }
    }

    pub fn get(&self, statistic: Statistic) -> f64 {
        match statistic {
            Statistic::Std => self.std,
            Statistic::Mean => self.mean,
            Statistic::Rms => self.rms,
            Statistic::P95 => self.p95,
        }
    }
}

/// All streaming statistics of a run, indexed by (replicate, configuration,
/// response). Response slots follow `responses`.
#[derive(Clone, Debug, PartialEq)]
pub struct StatsTable {
    pub configs: usize,
    pub replicates: usize,
    pub responses: Vec<Response>,
    /// `[rep][config][response]`
    pub moments: Vec<Moments>,
    /// Histogram range per `[config][response]` (shared by all replicates).
    pub ranges: Vec<(f64, f64)>,
    /// `[rep][config][response][BINS + 2]`: under, bins, over.
    pub counts: Vec<u64>,
    /// Infeasible (no real forward-kinematics solution) samples per `[rep][config]`.
    pub infeasible: Vec<u64>,
}

impl StatsTable {
    pub fn new(
        configs: usize,
        replicates: usize,
        responses: Vec<Response>,
        ranges: Vec<(f64, f64)>,
    ) -> Self {
        let r = responses.len();
        StatsTable {
            configs,
            replicates,
            moments: vec![Moments::default(); replicates * configs * r],
            counts: vec![0; replicates * configs * r * (BINS + 2)],
            infeasible: vec![0; replicates * configs],
            ranges,
            responses,
        }
    }

    #[inline]
    pub fn slot(&self, rep: usize, config: usize, response: usize) -> usize {
        (rep * self.configs + config) * self.responses.len() + response
    }

    pub fn response_index(&self, response: Response) -> Option<usize> {
        self.responses.iter().position(|r| *r == response)
    }

    /// Histogram of one replicate.
    pub fn histogram_rep(&self, rep: usize, config: usize, response: usize) -> Histogram {
        let s = self.slot(rep, config, response);
        let c = &self.counts[s * (BINS + 2)..(s + 1) * (BINS + 2)];
        let m = &self.moments[s];
        let (lo, hi) = self.ranges[config * self.responses.len() + response];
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

    /// Summary of a configuration over all replicates.
    pub fn summary(&self, config: usize, response: usize) -> Summary {
        Summary::of(
            &self.moments_pooled(config, response),
            &self.histogram(config, response),
        )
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
        (0..self.replicates)
            .map(|r| self.infeasible[r * self.configs + config])
            .sum()
    }

    /// Samples counted so far in one configuration (feasible ones).
    pub fn samples_config(&self, config: usize) -> u64 {
        self.moments_pooled(config, 0).n
    }
}

/// What the engine publishes after every round; the TUI and the reports read
/// only this.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub study: Arc<Study>,
    pub state: RunState,
    /// Rounds completed and planned.
    pub round: usize,
    pub rounds: usize,
    /// Positions completed per replicate.
    pub positions_done: u32,
    /// Samples evaluated so far (feasible and infeasible), all configurations.
    pub samples_done: u64,
    pub samples_total: u64,
    pub elapsed: Duration,
    pub threads: usize,
    pub table: Arc<StatsTable>,
    /// Analysis of `study.analysis.statistic`, one per response in `table.responses`
    /// order. Empty for a single configuration (no factors).
    pub analysis: Vec<Analysis>,
}

impl Snapshot {
    pub fn is_partial(&self) -> bool {
        self.state != RunState::Done
    }

    pub fn samples_per_second(&self) -> f64 {
        let s = self.elapsed.as_secs_f64();
        if s > 0.0 {
            self.samples_done as f64 / s
        } else {
            0.0
        }
    }

    pub fn fraction_done(&self) -> f64 {
        if self.samples_total == 0 {
            1.0
        } else {
            self.samples_done as f64 / self.samples_total as f64
        }
    }
}
