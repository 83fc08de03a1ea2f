//! Factorial analysis of a 2^k design: effects, sums of squares, error term,
//! t and p values, Lenth's PSE/ME, grouped ANOVA, main-effect and two-way
//! interaction tables, and the reduced model with fitted values and
//! residuals. Pure functions of the observations: the engine, `analyze` on
//! a CSV and the TUI all call [`analyze`]. Nothing here knows about robots.
//!
//! Conventions: configurations are in standard (Yates) order, configuration
//! index `c` has factor `j` at its high level iff bit `j` of `c` is set; a
//! term is a non-empty bit mask of factors, and terms are listed in Yates
//! order too (A, B, AB, C, AC, BC, ABC, ...), i.e. by increasing mask.

use serde::Serialize;

/// Observations of a 2^k design.
#[derive(Clone, Debug)]
pub struct FactorialData {
    /// Factor names, k ≤ 12 (bit j of a configuration index is factor j).
    pub factors: Vec<String>,
    /// `y[c][r]`: response of configuration `c` (Yates order) in replicate `r`.
    /// Every configuration has the same number of replicates n ≥ 1.
    pub y: Vec<Vec<f64>>,
    /// Replicate `r` is a block (common random numbers, or a `block` column):
    /// block SS gets its own row and n − 1 degrees of freedom are taken from error.
    pub blocked: bool,
}

#[derive(Clone, Debug)]
pub struct AnalysisOptions {
    /// Unreplicated designs: interactions of this order and higher are pooled
    /// into the error term (as the thesis does).
    pub pool_order: u32,
    pub alpha: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Analysis {
    /// Filled by the caller: `std`, `mean`, ... or the CSV column name.
    pub statistic: String,
    /// Human-readable: "pure error (n replicates)", "pooled interactions of
    /// order ≥ 3", or "none".
    pub error_term: String,
    pub error_df: u32,
    pub lenth_pse: Option<f64>,
    pub lenth_me: Option<f64>,
    pub grand_mean: f64,
    /// All 2^k − 1 terms in Yates order.
    pub effects: Vec<Effect>,
    pub main_effects: Vec<MainEffect>,
    pub interactions: Vec<Interaction>,
    pub anova: Vec<AnovaRow>,
    pub pareto: Pareto,
    pub model: ReducedModel,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Effect {
    /// Factor names joined by `*`, e.g. `l1*l2`.
    pub term: String,
    /// Number of factors in the term.
    pub order: u32,
    pub effect: f64,
    /// Regression coefficient, effect / 2.
    pub coef: f64,
    pub se: Option<f64>,
    pub t: Option<f64>,
    pub p: Option<f64>,
    pub ss: f64,
    /// SS as a percentage of the total SS.
    pub percent: f64,
    /// The term is part of the pooled error term (unreplicated designs).
    pub pooled: bool,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MainEffect {
    pub factor: String,
    pub low_mean: f64,
    pub high_mean: f64,
    pub effect: f64,
    pub p: Option<f64>,
}

/// Two-way interaction table: means at the four level pairs.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Interaction {
    pub a: String,
    pub b: String,
    /// `means[i][j]`: mean with `a` at level i and `b` at level j (0 low, 1 high).
    pub means: [[f64; 2]; 2],
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct AnovaRow {
    /// `Model`, `Linear`, `2-Way Interactions`, ..., a term name, `Blocks`,
    /// `Error`, `Total`.
    pub source: String,
    pub df: u32,
    pub ss: f64,
    pub ms: Option<f64>,
    pub f: Option<f64>,
    pub p: Option<f64>,
}

/// What the Pareto chart draws.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Pareto {
    /// `standardized` (|t| against t(1 − α/2, error df)) when the design has
    /// pure error, `effect` (|effect| against Lenth's ME) when unreplicated.
    pub kind: String,
    pub reference: Option<f64>,
    /// Largest first.
    pub bars: Vec<ParetoBar>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ParetoBar {
    pub term: String,
    pub value: f64,
    pub significant: bool,
}

/// The model refitted on the significant terms (plus the main effects they
/// contain, keeping it hierarchical).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ReducedModel {
    pub terms: Vec<String>,
    /// Per configuration (Yates order).
    pub fitted: Vec<f64>,
    /// `residuals[c][r]` = y[c][r] − fitted[c].
    pub residuals: Vec<Vec<f64>>,
}

/// Runs the whole analysis. Errors only on malformed input (ragged `y`,
/// wrong length, k > 12, non-finite values), with a message naming it.
pub fn analyze(data: &FactorialData, options: &AnalysisOptions) -> Result<Analysis, String> {
    let _ = (data, options);
    Err("analysis is not implemented yet".into())
}
