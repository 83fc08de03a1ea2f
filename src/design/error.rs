//! Why a design is refused. Every message names the generator text or the
//! numbers that are wrong; all are input errors (exit code 2).

use thiserror::Error;

use super::term::MAX_DESIGN_FACTORS;
use super::{MAX_GENERATORS, MAX_RUN_BITS};

#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum DesignError {
    #[error("give one of `generators`, `runs` and `resolution`, not several")]
    Conflicting,

    #[error("factor name {name:?} appears twice")]
    DuplicateName { name: String },

    #[error("{factors} factors: a design has at most {MAX_DESIGN_FACTORS}")]
    TooManyFactors { factors: usize },

    #[error(
        "generator of factor index {factor}: a factor index is out of range (the design has {factors} factors)"
    )]
    FactorIndex { factor: usize, factors: usize },

    #[error("generator {generator:?}: {reason}")]
    Syntax {
        generator: String,
        reason: &'static str,
    },

    #[error("generator {generator:?}: unknown factor {name:?} (factors: {})", known.join(", "))]
    UnknownFactor {
        generator: String,
        name: String,
        known: Vec<String>,
    },

    #[error("generator {generator:?}: {name} appears twice in the product")]
    RepeatedInProduct { generator: String, name: String },

    #[error("generator {generator:?}: {factor} is defined again (first by {first:?})")]
    DefinedTwice {
        generator: String,
        first: String,
        factor: String,
    },

    #[error(
        "generator {generator:?}: {name} is itself generated (by {by:?}); a product may only use base factors"
    )]
    GeneratedInProduct {
        generator: String,
        name: String,
        by: String,
    },

    #[error(
        "generator {generator:?} makes {a} and {b} {relation}: their effects could not be told apart (resolution II)"
    )]
    IdenticalFactors {
        generator: String,
        a: String,
        b: String,
        relation: &'static str,
    },

    #[error(
        "generators {first:?} and {second:?} make {a} and {b} {relation}: their effects could not be told apart (resolution II)"
    )]
    IdenticalGenerated {
        first: String,
        second: String,
        a: String,
        b: String,
        relation: &'static str,
    },

    #[error("{generators} generators: at most {MAX_GENERATORS} are supported")]
    TooManyGenerators { generators: usize },

    #[error(
        "{factors} factors with {generators} generators leave 2^{bits} runs: at most 2^{MAX_RUN_BITS} are supported"
    )]
    TooManyRuns {
        factors: usize,
        generators: usize,
        bits: usize,
    },

    #[error(
        "fold = true would repeat every run: every word of the defining relation ({relation}) has even length, so the mirror image is the same fraction"
    )]
    FoldRepeatsRuns { relation: String },

    #[error(
        "fold = true on the full design would repeat every run: it already holds the mirror image of each; fold a fraction (give `generators`, `runs` or `resolution`)"
    )]
    FoldOfFull,

    #[error(
        "runs = {runs}: the number of runs of a two-level design is a power of two (4, 8, 16, …)"
    )]
    RunsNotPowerOfTwo { runs: u64 },

    #[error(
        "runs = {runs} is too few for {factors} factors: a two-level design of {factors} factors needs at least {minimum} runs"
    )]
    TooFewRuns {
        runs: u64,
        factors: usize,
        minimum: u64,
    },

    #[error(
        "runs = {runs} is more than the full 2^{factors} design of {factors} factors ({full} runs)"
    )]
    MoreThanFull {
        runs: u64,
        factors: usize,
        full: u64,
    },

    #[error(
        "the built-in catalogue has no {runs}-run design for {factors} factors (it covers 4 to 128 runs and up to {max} factors in {runs} runs); give generators instead"
    )]
    NotInCatalogue {
        runs: u64,
        factors: usize,
        max: usize,
    },

    #[error(
        "the built-in catalogue has no {runs}-run designs (it covers 4 to 128 runs); give generators for {factors} factors in {runs} runs instead"
    )]
    RunsBeyondCatalogue { runs: u64, factors: usize },

    #[error("resolution = {resolution}: it must be at least 3 (III)")]
    ResolutionTooLow { resolution: u32 },

    #[error(
        "resolution = {resolution}: no design in the catalogue (up to 128 runs) reaches it for {factors} factors, and the full 2^{factors} design has more than 2^{MAX_RUN_BITS} runs"
    )]
    ResolutionUnreachable { resolution: u32, factors: usize },
}

impl From<DesignError> for crate::error::Error {
    fn from(e: DesignError) -> Self {
        crate::error::Error::input(e.to_string())
    }
}
