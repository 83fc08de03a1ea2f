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

pub mod anova;
pub mod csv;
pub mod effects;
pub mod lenth;
pub mod model;

pub use csv::parse_csv;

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
///
/// `statistic` is left empty for the caller. `alpha` must lie in (0, 1).
/// Details that the contract leaves open:
/// - `blocked` is ignored when n = 1 (one block has no block SS);
/// - the error term is `none` (df 0) whenever it has no degrees of freedom,
///   also for a blocked k = 0 design, where the blocks take all of them;
/// - pooled terms have no `se`, `t` or `p` (they are the error);
/// - a 1-df term row's p is its t-test p (identical to F(1, ν) with F = t²);
/// - Lenth's PSE/ME are `None` for k ≤ 1 and when PSE = 0 (see [`lenth`]);
/// - the Pareto chart is standardized only when pure error has df > 0 and
///   a positive MSE (otherwise every |t| would be infinite or missing).
pub fn analyze(data: &FactorialData, options: &AnalysisOptions) -> Result<Analysis, String> {
    let (k, n) = effects::validate(data)?;
    let alpha = options.alpha;
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(format!("alpha = {alpha}: it must lie strictly between 0 and 1"));
    }
    let configs = 1usize << k;
    let total_n = (n * configs) as f64;
    let dec = effects::decompose(data, k, n);
    let (err, pooled) = anova::error_term(&dec, data.blocked, options.pool_order);
    let se = err
        .mse
        .map(|mse| (mse / total_n).sqrt())
        .filter(|s| s.is_finite() && *s > 0.0);

    let mut term_p = vec![None; configs];
    let mut effect_rows = Vec::with_capacity(configs.saturating_sub(1));
    for mask in 1..configs {
        let coef = dec.coefs[mask];
        let (se, t) = if pooled[mask] {
            (None, None)
        } else {
            let t = se.map(|s| coef / s).filter(|t| t.is_finite());
            (err.mse.map(|mse| (mse / total_n).sqrt()), t)
        };
        let p = t.and_then(|t| anova::p_t(t, err.df));
        term_p[mask] = p;
        let ss = dec.ss[mask];
        effect_rows.push(Effect {
            term: crate::design::term_name(mask, &data.factors),
            order: anova::order(mask),
            effect: dec.effects[mask],
            coef,
            se,
            t,
            p,
            ss,
            percent: if dec.ss_total > 0.0 {
                100.0 * ss / dec.ss_total
            } else {
                0.0
            },
            pooled: pooled[mask],
        });
    }

    let lenth = lenth::lenth(&dec.effects[1..], alpha);
    let mut main_effects = effects::main_effects(&dec, &data.factors);
    for (j, me) in main_effects.iter_mut().enumerate() {
        me.p = term_p[1 << j];
    }
    let interactions = effects::interactions(&dec, &data.factors);
    let anova = anova::table(&dec, &data.factors, data.blocked, &pooled, &err, &term_p);
    let (pareto, significant) = model::pareto(
        &effect_rows,
        err.pure,
        err.df,
        err.mse,
        lenth.map(|l| l.1),
        alpha,
    );
    let model = model::reduced_model(data, &dec, &effect_rows, &significant, alpha);

    Ok(Analysis {
        statistic: String::new(),
        error_term: err.label,
        error_df: err.df,
        lenth_pse: lenth.map(|l| l.0),
        lenth_me: lenth.map(|l| l.1),
        grand_mean: dec.grand_mean,
        effects: effect_rows,
        main_effects,
        interactions,
        anova,
        pareto,
        model,
    })
}
