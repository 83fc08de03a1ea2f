//! Sobol indices of one configuration of a study: the robot as the model
//! f of [`crate::analysis::sobol`].
//!
//! **Inputs.** Every source of random error of the configuration
//! ([`crate::mc::plan::Source`]: a parameter, a common-mode parameter as one
//! input, each encoder reading) is one input, drawn from its own
//! distribution at the configuration's half-width; the target position
//! (the platform target and the wrist target) is one more, `position`. A
//! source exact in this configuration (half-width 0) is listed with
//! indices exactly 0 and costs no evaluation.
//!
//! **Groups.** Built in: `chain1` … `chain3` (every parameter of that chain,
//! its slider encoder included) and `encoders` (every encoder reading),
//! each when it holds at least two inputs; then the study's
//! `[[sobol.group]]` ones, in file order.
//!
//! **Draws.** Sample j of matrix A or B draws source s from the stream keyed
//! (seed, matrix, chunk of j, source), the target from (seed, matrix, chunk,
//! target): keyed by what they are for, never by thread or order, so any
//! chunk can be evaluated alone and a run can be cut anywhere.
//!
//! **Evaluation** (`mc::plain::sobol`; the setup, its inputs, groups and
//! matrices, is `mc::pickfreeze`): per chunk of 256 samples, A's and B's draws and
//! targets once, then A, B and every matrix AB through the run's own kernel
//! (one target per trial, `Aims`); an AB differs from A in
//! the rows of its sources (swapped in from B and back) or in its targets,
//! and one that swaps neither a wrist encoder nor the target skips the
//! wrist (its wrist responses are A's). A sample at which any evaluation
//! is infeasible or not finite is left out of every sum (and counted).
//!
//! **A calibrated study** (`mc::calibrated::sobol`): a sample is a robot and one target;
//! an evaluation builds its robot, probes it (with its probe noise and
//! carriage reading errors at the probe points), fits it and commands the
//! target with the fitted geometry: the indices are of the calibrated
//! errors. The samples of a chunk come in clusters of M (`[sobol]
//! targets_per_robot`, [`SobolSetup::cluster`]) that share their robot draws in A
//! and in B, so one fit serves a cluster's M targets as a run's fit serves
//! its robot's; a cluster never crosses a chunk, so the batches (whole
//! chunks) stay independent and u sees the clusters. The model is chosen
//! once, by `Plan::with_model` (`Model::sobol`).
//!
//! **Rounds** (`run`): the chunks are cut into rounds (16 chunks, doubling,
//! at most a 16th of the samples), each into blocks; a block's sums are
//! integers ([`SobolSums`]), so a round's fold is exact in any order, and
//! after each the indices are estimated and published: a job of the round
//! executor (`mc::executor`), live and cancellable. `until` stops after the
//! first round at which every index's 2u is at most its width. A shard
//! evaluates every N-th block; the shards' sums add up to the run's.

mod run;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_cluster;

use std::sync::Arc;
use std::time::Duration;

use crate::analysis::sobol::{ResponseIndices, SobolSums};
use crate::mc::RunState;
pub use crate::mc::pickfreeze::{
    DEFAULT_SAMPLES, Input, InputKind, MAX_SAMPLES, SobolError, SobolSetup, SobolSpec,
};

/// The adaptive stop's status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SobolUntil {
    /// The width asked for: every 2u at most this.
    pub width: f64,
    /// The largest 2u of any index now (NaN while some u is unknown).
    pub widest: f64,
    pub reached: bool,
}

/// What a Sobol run publishes after every round.
#[derive(Clone, Debug)]
pub struct SobolSnapshot {
    pub setup: Arc<SobolSetup>,
    pub state: RunState,
    /// Rounds merged and planned.
    pub round: usize,
    pub rounds: usize,
    /// Samples (rows of A) evaluated, and at most.
    pub samples_done: u64,
    pub samples_total: u64,
    /// Model evaluations so far.
    pub evaluations: u64,
    /// Samples left out: some evaluation infeasible or not finite.
    pub left_out: u64,
    pub elapsed: Duration,
    pub threads: usize,
    /// Per response of the setup.
    pub indices: Vec<ResponseIndices>,
    pub until: Option<SobolUntil>,
    /// The sums of the rounds merged (what a shard's state holds).
    pub sums: Arc<SobolSums>,
}

impl SobolSnapshot {
    pub fn evaluations_per_second(&self) -> f64 {
        let s = self.elapsed.as_secs_f64();
        if s > 0.0 {
            self.evaluations as f64 / s
        } else {
            0.0
        }
    }
}
