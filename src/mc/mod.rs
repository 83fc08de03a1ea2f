//! The Monte Carlo engine and what it publishes.
//!
//! `plan` compiles a [`Study`] into sources of random error, per-configuration
//! scales and the model of a trial, chosen there once (`model`: the plain
//! model in `plain`, a calibrated robot in `calibrated`); `sampling` owns
//! the keyed random streams. `schedule` cuts a run into rounds and blocks,
//! the pilot fixes the histogram ranges, and `executor` runs the rounds of
//! blocks of every kind of job (the run in `engine`, a shard in `shard`, a
//! map in `map`), each block on the model's kernel (`kernel`, compiled per
//! instruction set by `simd`) accumulated with `stats`.
//!
//! [`Engine`] runs the rounds on its rayon pool and publishes a [`Snapshot`]
//! after each; `table` holds the statistics and their flat [`Layout`], and
//! `analyze` their factorial analysis, attached to every snapshot.

pub mod analyze;
pub(crate) mod block;
pub mod calibrated;
pub(crate) mod cells;
pub(crate) mod counts;
pub mod engine;
pub(crate) mod executor;
pub(crate) mod kernel;
pub mod map;
pub(crate) mod model;
pub(crate) mod pilot;
pub(crate) mod plain;
pub mod plan;
pub mod sampling;
pub(crate) mod schedule;
pub mod shard;
mod shard_check;
pub(crate) mod simd;
pub(crate) mod sources;
pub mod stats;
pub mod table;
pub mod uncertainty;
pub mod until;
pub(crate) mod visit;
pub(crate) mod window;

use std::sync::Arc;
use std::time::Duration;

use crate::analysis::Analysis;
use crate::study::{Statistic, Study};
#[doc(hidden)]
pub use counts::CountWidth;
pub use engine::{Engine, EngineError, RunHandle, spawn};
pub use kernel::CHUNK;
pub use pilot::pilot_ranges;
pub use schedule::schedule;
pub use stats::{BINS, Histogram, Moments};
pub use table::{Layout, StatsTable};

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
    /// Monte Carlo standard uncertainties of mean, std, rms and p95 (NaN
    /// when unknown: from moments alone, or fewer than two batches).
    pub u: uncertainty::Uncertainty,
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
                u: uncertainty::Uncertainty::UNKNOWN,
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
            u: uncertainty::Uncertainty::UNKNOWN,
        }
    }

    /// The standard uncertainty of `statistic`'s value.
    pub fn u_of(&self, statistic: Statistic) -> f64 {
        match statistic {
            Statistic::Std => self.u.std,
            Statistic::Mean => self.u.mean,
            Statistic::Rms => self.u.rms,
            Statistic::P95 => self.u.p95,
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

/// What the engine publishes after every round; the TUI and the reports read
/// only this.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub study: Arc<Study>,
    pub state: RunState,
    /// Rounds completed and planned.
    pub round: usize,
    pub rounds: usize,
    /// Clusters completed per replicate: target positions, or a calibrated
    /// study's robots ([`plan::Plan::clusters`]).
    pub clusters_done: u32,
    /// Trials evaluated so far (feasible and infeasible), all configurations.
    pub trials_done: u64,
    /// Trials of the whole run (those done, once `until` is reached).
    pub trials_total: u64,
    pub elapsed: Duration,
    pub threads: usize,
    pub table: Arc<StatsTable>,
    /// Analysis of `study.analysis.statistic`, one per response in `table.responses`
    /// order. Empty for a single configuration (no factors).
    pub analysis: Vec<Analysis>,
    /// The adaptive stop's status (with `[monte_carlo] until`).
    pub until: Option<until::UntilStatus>,
}

impl Snapshot {
    pub fn is_partial(&self) -> bool {
        self.state != RunState::Done
    }

    pub fn trials_per_second(&self) -> f64 {
        let s = self.elapsed.as_secs_f64();
        if s > 0.0 {
            self.trials_done as f64 / s
        } else {
            0.0
        }
    }

    pub fn fraction_done(&self) -> f64 {
        if self.trials_total == 0 {
            1.0
        } else {
            self.trials_done as f64 / self.trials_total as f64
        }
    }
}
