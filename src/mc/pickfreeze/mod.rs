//! What a Sobol run's models evaluate: the pick-freeze problem of one
//! configuration ([`SobolSetup`]: its inputs, groups, the matrices AB and
//! how each differs from A), the keyed streams of its draws
//! ([`sobol_key`]), and how a model evaluates a block of samples
//! ([`SobolEval`], one per model: `mc::plain::sobol`,
//! `mc::calibrated::sobol`). The run itself, a job of the round executor,
//! is `mc::sobol`; these sit below `mc::model`, which names them.

use std::ops::Range;

use crate::analysis::sobol::{CHUNK, Columns, Group, Pilot, SobolSums, Subjects, SubjectsError};
use crate::mc::executor::Lost;
use crate::mc::plan::{Plan, quantity};
use crate::mc::sampling::{Target, mix64};
use crate::mc::sources::atomic;
use crate::study::sobol::{
    ENCODERS, InputName, POSITION, SobolGroupKey, SobolSettings, chain_group, group_key,
};
use crate::study::{CHAINS, Distribution, InvalidStudy, Param, Response, Study};

/// Key mixed into every Sobol stream (its draws are not a run's).
const SOBOL: u64 = 0x736f_626f_6c00_0001;

/// The Sobol stream key of a source (or of the targets,
/// [`crate::mc::sampling::TARGET`]).
pub(crate) fn sobol_key(key: u64) -> u64 {
    mix64(key ^ SOBOL)
}

/// How a model evaluates the samples of a Sobol run: made once per run
/// from the plan ([`crate::mc::model::Model::sobol`]); a worker's buffers
/// once per pool thread.
pub(crate) trait SobolEval: Sync {
    type Buffers: Send;
    /// A worker's buffers.
    fn buffers(&self) -> Self::Buffers;
    /// The pilot's centres and scales (chunk 0's A).
    fn pilot(&self, buffers: &mut Self::Buffers) -> Pilot;
    /// The sums of a block of chunks.
    fn block(&self, chunks: Range<u64>, pilot: &Pilot, buffers: &mut Self::Buffers) -> SobolSums;
}

/// Samples of a Sobol run unless asked otherwise (`--samples`, and the
/// indices of `[analysis] sobol = true`).
pub const DEFAULT_SAMPLES: u64 = 1 << 16;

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
    /// A calibrated study's samples per robot instead of
    /// [`SobolSetup::cluster`]'s choice (the tests' unclustered estimator).
    pub(crate) cluster: Option<usize>,
}

impl SobolSpec {
    pub fn new(config: usize, responses: Vec<Response>, samples: u64, until: Option<f64>) -> Self {
        SobolSpec {
            config,
            responses,
            samples,
            until,
            fixed_target: None,
            cluster: None,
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
    #[error("samples must be from 1 to {MAX_SAMPLES}, got {0}")]
    Samples(u64),
    /// No inputs at all (every source exact, the target fixed).
    #[error(transparent)]
    Subjects(#[from] SubjectsError),
    #[error("a shard cannot stop by `until`: the shards together are the run of --samples")]
    ShardUntil,
    /// Merged sums of another setup (responses or columns).
    #[error("the merged sums do not fit the setup (other responses or inputs)")]
    Shape,
    /// A block's result never reached the round executor's fold.
    #[error("internal error: a block's result was lost")]
    Lost,
}

impl From<Lost> for SobolError {
    fn from(_: Lost) -> Self {
        SobolError::Lost
    }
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
    /// Samples per robot: a calibrated study's samples come in clusters of
    /// this many consecutive samples of a chunk that share their robot
    /// inputs (in A and in B) and differ in their targets and target
    /// readings, so one fit serves them all (`cluster_size`); 1 in a
    /// plain study.
    pub cluster: usize,
    /// A calibrated study: a sample is a robot and one of its targets.
    pub calibrated: bool,
}

/// The samples per robot of a Sobol run: in a calibrated study
/// `[sobol] targets_per_robot` (default
/// [`DEFAULT_TARGETS_PER_ROBOT`](crate::study::sobol::DEFAULT_TARGETS_PER_ROBOT)),
/// at most a chunk (a cluster never crosses a chunk, so never a batch); 1 in
/// a plain study (a sample's evaluation is one trial already) and with a
/// fixed target (the samples of a cluster would differ in nothing but their
/// target readings).
pub(crate) fn cluster_size(study: &Study, plan: &Plan, spec: &SobolSpec) -> usize {
    if plan.model.calibration().is_none() || spec.fixed_target.is_some() {
        return 1;
    }
    let preset = SobolSettings::targets_per_robot(study.sobol.as_ref()) as usize;
    spec.cluster.unwrap_or(preset).clamp(1, CHUNK)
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
            cluster: cluster_size(study, plan, spec),
            calibrated: plan.model.calibration().is_some(),
        })
    }

    /// Model evaluations per sample: A, B and every matrix AB not skipped.
    pub fn evaluations_per_sample(&self) -> u64 {
        2 + self.swaps.iter().filter(|s| !s.skip).count() as u64
    }

    /// Robots of A among the first `samples` samples: one per cluster
    /// (clusters start at every chunk's start), `samples` in a plain study.
    pub fn robots(&self, samples: u64) -> u64 {
        let (chunk, m) = (CHUNK as u64, self.cluster as u64);
        samples / chunk * chunk.div_ceil(m) + (samples % chunk).div_ceil(m)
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
