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
//! **Evaluation** (`chunk`): per chunk of 256 samples, A's and B's draws and
//! targets once, then A, B and every matrix AB through the run's own kernel
//! (one target per trial, [`crate::mc::aim::Aims`]); an AB differs from A in
//! the rows of its sources (swapped in from B and back) or in its targets,
//! and one that swaps neither a wrist encoder nor the target skips the
//! wrist (its wrist responses are A's). A sample at which any evaluation
//! is infeasible or not finite is left out of every sum (and counted).
//!
//! **A calibrated study** (`calibrated`): a sample is a robot and one target;
//! every evaluation builds its robot, probes it (with its probe noise and
//! carriage reading errors at the probe points), fits it and commands the
//! target with the fitted geometry: the indices are of the calibrated
//! errors. The kind of evaluation is chosen once, from the plan (`run`).
//!
//! **Rounds** (`run`): the chunks are cut into rounds (16 chunks, doubling,
//! at most a 16th of the samples), each into blocks; a block's sums are
//! integers ([`SobolSums`]), so a round's fold is exact in any order, and
//! after each the indices are estimated and published. `until` stops after
//! the first round at which every index's 2u is at most its width.

mod calibrated;
mod chunk;
mod run;
#[cfg(test)]
mod tests;

use std::sync::Arc;
use std::time::Duration;

use crate::analysis::sobol::{Columns, Group, ResponseIndices, Subjects, SubjectsError};
use crate::mc::RunState;
use crate::mc::plan::{Plan, atomic, quantity};
use crate::mc::sampling::Target;
use crate::study::sobol::{ENCODERS, InputName, POSITION, SobolGroupKey, chain_group, group_key};
use crate::study::{CHAINS, Distribution, InvalidStudy, Param, Response, Study};

/// Most samples of a Sobol run: 2⁴⁰ (chunks are numbered in u32).
pub const MAX_SAMPLES: u64 = 1 << 40;

/// What to estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct SobolSpec {
    /// The configuration's index in design order.
    pub config: usize,
    /// The responses, in the study's order (not `ed`).
    pub responses: Vec<Response>,
    /// Samples (rows of A and B), at most: the cap with `until`.
    pub samples: u64,
    /// Stop once every index's 2u is at most this.
    pub until: Option<f64>,
    /// Every trial at this target, the position no input (the tests'
    /// linear regime at one position).
    pub(crate) fixed_target: Option<Target>,
}

impl SobolSpec {
    pub fn new(config: usize, responses: Vec<Response>, samples: u64, until: Option<f64>) -> Self {
        SobolSpec {
            config,
            responses,
            samples,
            until,
            fixed_target: None,
        }
    }
}

/// What an input is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// Source `s` of the plan.
    Source(usize),
    Position,
}

/// One input of the configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// The parameter's name, or `position`.
    pub name: String,
    /// The factor that varies it, if one does.
    pub factor: Option<String>,
    pub kind: InputKind,
    /// Its distribution and half-width in this configuration (mm or deg;
    /// none for the position).
    pub distribution: Option<Distribution>,
    pub half_width: Option<f64>,
}

impl Input {
    /// Exact in this configuration: half-width 0.
    pub fn exact(&self) -> bool {
        self.half_width == Some(0.0)
    }
}

/// Why a Sobol run cannot start.
#[derive(Debug, thiserror::Error)]
pub enum SobolError {
    #[error("invalid study: {0}")]
    InvalidStudy(#[from] InvalidStudy),
    #[error("configuration {config} does not exist ({configs} in the design)")]
    NoSuchConfig { config: usize, configs: usize },
    /// A bad `[[sobol.group]]`, at its key.
    #[error("{0}")]
    Group(InvalidStudy),
    #[error("response `{0}` is not simulated by the study")]
    Response(Response),
    #[error("no responses to estimate")]
    NoResponses,
    #[error("samples must be in 1..={MAX_SAMPLES}, got {0}")]
    Samples(u64),
    /// No inputs at all (every source exact, the target fixed).
    #[error(transparent)]
    Subjects(#[from] SubjectsError),
}

/// How one matrix AB differs from A.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Swap {
    /// The plan's sources whose draws come from B.
    pub sources: Vec<usize>,
    /// The targets come from B.
    pub position: bool,
    /// Every input of the set is exact here: AB is A, nothing to evaluate.
    pub skip: bool,
    /// The wrist's responses can differ from A's (a wrist encoder or the
    /// target is swapped); if not, the plain kernel skips the wrist and
    /// their sums stay 0, as they would be.
    pub wrist: bool,
}

/// A configuration's Sobol problem: its inputs and groups, the matrices
/// and how each differs from A.
#[derive(Clone, Debug)]
pub struct SobolSetup {
    pub config: usize,
    pub responses: Vec<Response>,
    pub inputs: Vec<Input>,
    pub subjects: Subjects,
    pub columns: Columns,
    pub(crate) swaps: Vec<Swap>,
    /// Kernel rows of the responses.
    pub(crate) rows: Vec<usize>,
    /// Whether each response is the wrist's.
    pub(crate) wrist_rows: Vec<bool>,
    pub(crate) fixed_target: Option<Target>,
}

impl SobolSetup {
    /// The setup of `spec` for `study` (validated) and its plan.
    pub fn new(study: &Study, plan: &Plan, spec: &SobolSpec) -> Result<SobolSetup, SobolError> {
        if spec.config >= plan.configs {
            return Err(SobolError::NoSuchConfig {
                config: spec.config,
                configs: plan.configs,
            });
        }
        if spec.samples == 0 || spec.samples > MAX_SAMPLES {
            return Err(SobolError::Samples(spec.samples));
        }
        if spec.responses.is_empty() {
            return Err(SobolError::NoResponses);
        }
        let simulated = study.responses();
        if let Some(r) = spec
            .responses
            .iter()
            .find(|r| **r == Response::Ed || !simulated.contains(r))
        {
            return Err(SobolError::Response(*r));
        }
        let inputs = inputs(study, plan, spec);
        let groups = groups(study, plan, &inputs)?;
        let names = inputs.iter().map(|i| i.name.clone()).collect();
        let subjects = Subjects::new(names, groups)?;
        let columns = Columns::new(&subjects);
        let swaps = columns
            .sets
            .iter()
            .map(|set| Swap {
                sources: set
                    .iter()
                    .filter_map(|&i| match inputs[i].kind {
                        InputKind::Source(s) => Some(s),
                        InputKind::Position => None,
                    })
                    .collect(),
                position: set.iter().any(|&i| inputs[i].kind == InputKind::Position),
                skip: set.iter().all(|&i| inputs[i].exact()),
                wrist: set.iter().any(|&i| match inputs[i].kind {
                    InputKind::Position => true,
                    InputKind::Source(s) => plan.sources[s]
                        .quantities
                        .iter()
                        .any(|q| (quantity::WRIST_JOINT..quantity::COUNT).contains(q)),
                }),
            })
            .collect();
        Ok(SobolSetup {
            config: spec.config,
            responses: spec.responses.clone(),
            rows: spec.responses.iter().map(|r| r.index()).collect(),
            wrist_rows: spec
                .responses
                .iter()
                .map(|r| matches!(r, Response::WristRoll | Response::WristPitch))
                .collect(),
            inputs,
            subjects,
            columns,
            swaps,
            fixed_target: spec.fixed_target,
        })
    }

    /// Model evaluations per sample: A, B and every matrix AB not skipped.
    pub fn evaluations_per_sample(&self) -> u64 {
        2 + self.swaps.iter().filter(|s| !s.skip).count() as u64
    }
}

/// The plan's sources, then the position (unless the target is fixed).
fn inputs(study: &Study, plan: &Plan, spec: &SobolSpec) -> Vec<Input> {
    let c = spec.config;
    let mut out: Vec<Input> = plan
        .sources
        .iter()
        .enumerate()
        .map(|(s, source)| {
            let units = if source.param.is_angle() {
                180.0 / std::f64::consts::PI
            } else {
                1.0
            };
            Input {
                name: source.param.to_string(),
                factor: study
                    .factors
                    .iter()
                    .find(|f| atomic(f.param).contains(&source.param))
                    .map(|f| f.name.clone()),
                kind: InputKind::Source(s),
                distribution: Some(source.distribution),
                half_width: Some(source.scale[c] * units),
            }
        })
        .collect();
    if spec.fixed_target.is_none() {
        out.push(Input {
            name: POSITION.to_owned(),
            factor: None,
            kind: InputKind::Position,
            distribution: None,
            half_width: None,
        });
    }
    out
}

/// The built-in groups of at least two inputs, then the study's.
fn groups(study: &Study, plan: &Plan, inputs: &[Input]) -> Result<Vec<Group>, SobolError> {
    let param_of = |i: &Input| match i.kind {
        InputKind::Source(s) => Some(plan.sources[s].param),
        InputKind::Position => None,
    };
    let members = |keep: &dyn Fn(Param) -> bool| -> Vec<usize> {
        (0..inputs.len())
            .filter(|&i| param_of(&inputs[i]).is_some_and(keep))
            .collect()
    };
    let mut out = Vec::new();
    for chain in 0..CHAINS {
        out.push(Group {
            name: chain_group(chain),
            members: members(&|p| p.chain() == Some(chain)),
        });
    }
    out.push(Group {
        name: ENCODERS.to_owned(),
        members: members(&|p| p.is_encoder()),
    });
    out.retain(|g| g.members.len() >= 2);
    let listed = || {
        let names: Vec<&str> = inputs.iter().map(|i| i.name.as_str()).collect();
        names.join(", ")
    };
    for (g, group) in study.sobol.iter().flat_map(|s| s.groups.iter()).enumerate() {
        let mut members = Vec::new();
        for text in &group.inputs.0 {
            let refuse = |message: String| {
                SobolError::Group(InvalidStudy::new(
                    group_key(study, g, SobolGroupKey::Inputs),
                    message,
                ))
            };
            let name = InputName::parse(study, text).map_err(refuse)?;
            let found: Vec<usize> = match name {
                InputName::Position => inputs
                    .iter()
                    .position(|i| i.kind == InputKind::Position)
                    .into_iter()
                    .collect(),
                InputName::Param(p) => {
                    let atoms = atomic(p);
                    (0..inputs.len())
                        .filter(|&i| param_of(&inputs[i]).is_some_and(|q| atoms.contains(&q)))
                        .collect()
                }
            };
            if found.is_empty() {
                return Err(refuse(format!(
                    "`{text}` is not an input of this study: nothing draws it (its inputs: {})",
                    listed()
                )));
            }
            members.extend(found);
        }
        out.push(Group {
            name: group.name.clone(),
            members,
        });
    }
    Ok(out)
}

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
