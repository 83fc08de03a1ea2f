//! Tolerance allocation (`deltatol optimize`): the cheapest half-widths
//! that meet every `[[check]]`, verified by Monte Carlo.
//!
//! 1. The study's factorial design is run as `deltatol run` runs it.
//! 2. Per check, a response model of the checked statistic against the
//!    half-widths is fitted by least squares over the runs ([`model`]), and
//!    a second one of value + 2u, the pass criterion, on which the search
//!    runs.
//! 3. The total cost Σ C_j(t_j) ([`cost`]) is minimised on the criteria's
//!    models ([`search`]).
//! 4. The candidate is verified: the factor-less study of its half-widths
//!    is run at the study's sizes and seed (the very run `deltatol run`
//!    of the written preset makes). A check passes when its value plus
//!    twice its Monte Carlo standard uncertainty is within the limit.
//! 5. The verified point joins the criteria's fits, their limits on the
//!    models are calibrated at it (aiming a little inside), and 3–5 repeat
//!    until the verified point is within 1 % of its binding limits, a
//!    candidate repeats, or 12 runs are done ([`iterate`]). The answer is
//!    the cheapest verified point that passed.
//! 6. It never costs more than the cheapest run of the factorial that
//!    passes: when the search verified nothing as cheap, that run is
//!    verified and taken ([`Fallback`]), and 3–5 go on from it.
//!
//! A verification run draws the same numbers as the factorial's
//! configuration of the same half-widths (with common random numbers
//! because every configuration draws them, without because a
//! configuration's streams are keyed by its sources and half-widths), so
//! the runs of the factorial are verified points too: the cheapest passing
//! one is reported beside the answer. With common random numbers a
//! verified value is an exact function of the half-widths (no noise
//! between iterations). When no verified point passes, no run of the
//! factorial passes its verification and even the tightest allowed point
//! fails (verified), there is no allocation: [`Verdict::Infeasible`] names
//! the checks that fail there.

mod allocate;
pub mod cost;
mod iterate;
pub mod model;
pub mod search;

use std::sync::Arc;

pub use allocate::{allocate, allocated_study};
pub use iterate::MAX_RUNS;

use crate::iso286::Grade;
use crate::mc::EngineError;
use crate::study::{Check, Param, Study};
use model::Kind;

/// Whether an allocation was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Every check passes at the answer (verified).
    Found,
    /// Some check fails even with every factor at its tightest (verified
    /// there); the answer is that point.
    Infeasible,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Found => "found",
            Verdict::Infeasible => "infeasible",
        }
    }
}

/// An end of a factor's search range that its half-width is at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RangeEnd {
    Min,
    Max,
}

impl RangeEnd {
    pub fn name(self) -> &'static str {
        match self {
            RangeEnd::Min => "min",
            RangeEnd::Max => "max",
        }
    }
}

/// One factor of the answer.
#[derive(Clone, Debug, PartialEq)]
pub struct FactorAllocation {
    pub name: String,
    pub param: Param,
    /// Half-width, mm or deg (`param.unit()`).
    pub half_width: f64,
    /// Its ISO 286 grade, for a graded factor.
    pub grade: Option<Grade>,
    pub cost: f64,
    /// The search range (for a graded factor: its tightest and loosest grade).
    pub range: (f64, f64),
    /// At an end of the range.
    pub at: Option<RangeEnd>,
    /// Percent of each check's modelled statistic (square: its variance
    /// for std) due to this factor at the answer, in check order.
    pub contributions: Vec<f64>,
}

/// How a check's model was fitted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelSummary {
    pub kind: Kind,
    pub cross_terms: bool,
    /// Largest relative error of the model over the factorial runs.
    pub fit_error: f64,
}

/// One check at the answer.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckAllocation {
    pub check: Check,
    /// The verified value (µm or arcsec) and its Monte Carlo standard
    /// uncertainty (NaN: unknown, then the value alone decides).
    pub value: f64,
    pub u: f64,
    /// value + 2u ≤ limit.
    pub pass: bool,
    /// Loosening some factor by 1 % (or one grade) would break it on the
    /// calibrated model: the answer is pushed against this check.
    pub binding: bool,
    /// The model's value at the answer (before calibration).
    pub model_value: f64,
    /// Percent of the modelled statistic due to no factor: the fixed
    /// tolerances, encoders and what the half-widths do not explain.
    pub rest_percent: f64,
    pub model: ModelSummary,
}

/// The cheapest run of the factorial design that passes every check (by
/// the same rule, value + 2u ≤ limit).
#[derive(Clone, Debug, PartialEq)]
pub struct Corner {
    pub label: String,
    pub cost: f64,
    pub half_widths: Vec<f64>,
}

/// Why the answer is a run of the factorial rather than the search's
/// point: the search verified nothing that passes as cheaply (its models
/// assume a checked value that grows with every half-width), while that
/// run passes its verification run.
#[derive(Clone, Debug, PartialEq)]
pub struct Fallback {
    /// The run's label.
    pub corner: String,
    /// The cost of the cheapest passing point the search had verified
    /// (`None`: none passed).
    pub searched_cost: Option<f64>,
}

/// One verification run.
#[derive(Clone, Debug, PartialEq)]
pub struct VerificationRun {
    pub half_widths: Vec<f64>,
    pub cost: f64,
    pub pass: bool,
    /// (value + 2u) / limit of each check.
    pub ratios: Vec<f64>,
}

/// The factorial run the models were fitted to.
#[derive(Clone, Debug, PartialEq)]
pub struct Factorial {
    pub runs: usize,
    pub samples: u64,
    pub seconds: f64,
}

/// The answer of [`allocate`].
#[derive(Clone, Debug)]
pub struct Allocation {
    /// The study allocated (its seed the one used).
    pub study: Arc<Study>,
    pub verdict: Verdict,
    pub factors: Vec<FactorAllocation>,
    pub checks: Vec<CheckAllocation>,
    pub total_cost: f64,
    pub corner: Option<Corner>,
    /// Set when the answer fell back to a run of the factorial (the loop
    /// then went on from it, so the answer may be cheaper still).
    pub fallback: Option<Fallback>,
    pub runs: Vec<VerificationRun>,
    pub factorial: Factorial,
    /// The answer as a factor-less study: the factors are fixed
    /// `[tolerances]` at their half-widths, everything else kept.
    pub allocated: Study,
    pub seconds: f64,
    pub threads: usize,
}

impl Allocation {
    /// The checks that fail at the answer (those that make it infeasible).
    pub fn failing(&self) -> impl Iterator<Item = &CheckAllocation> {
        self.checks.iter().filter(|c| !c.pass)
    }

    /// What the answer saves against the cheapest passing corner, percent.
    pub fn saving_percent(&self) -> Option<f64> {
        let c = self.corner.as_ref()?;
        (c.cost > 0.0).then(|| (c.cost - self.total_cost) / c.cost * 100.0)
    }
}

/// Where an allocation is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress {
    /// The factorial run.
    Factorial { trials_done: u64, trials_total: u64 },
    /// Verification run `run` (1-based) is going.
    Verifying { run: usize },
}

/// Why there is no allocation at all.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    /// The study cannot be allocated (no factors, no checks, a factor
    /// without a cost): exit 2.
    #[error("{0}")]
    Invalid(String),
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error("the allocation was cancelled")]
    Cancelled,
}
