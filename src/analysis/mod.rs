//! Factorial analysis of a 2^k design or a regular 2^(k−p) fraction:
//! effects, sums of squares, error term, t and p values, Lenth's PSE/ME,
//! grouped ANOVA, main-effect and two-way interaction tables, and the
//! reduced model with fitted values and residuals. Pure functions of the
//! observations: the engine, `analyze` on a CSV and the TUI all call
//! [`analyze`] (full designs) or [`analyze_fraction`]. Nothing here knows
//! about robots.
//!
//! Conventions: configurations are in standard (Yates) order, configuration
//! index `c` has factor `j` at its high level iff bit `j` of `c` is set; a
//! term is a non-empty bit mask of factors, and terms are listed in Yates
//! order too (A, B, AB, C, AC, BC, ABC, ...), i.e. by increasing mask.
//!
//! A fraction's configurations are its runs in the design's order
//! ([`FractionalDesign`]: Yates order of the base factors, then the mirror
//! half of a foldover). Its effects are the 2^(k−p) − 1 contrasts of the
//! base design, each named by its lowest-order alias and carrying the
//! others up to order 3; they are listed in Yates order of those names, and
//! orders (pooling, ANOVA groups, hierarchy) are those of the names.

use serde::Serialize;

pub mod anova;
pub mod csv;
pub mod effects;
pub mod layout;
pub mod lenth;
pub mod model;
pub mod names;
pub mod sobol;

pub use csv::{CsvExperiment, parse_csv, parse_experiment};

use crate::design::FractionalDesign;
use layout::Layout;

/// Largest number of factors of a full 2^k design (the analysis and the
/// engine's tables are sized by it).
pub const MAX_FACTORS: usize = 12;
/// The significance level `alpha` lies in `ALPHA_MIN..=ALPHA_MAX`. Below
/// 10⁻⁴ the reference quantiles lose their meaning (and in the extreme
/// overflow); above 0.5 nothing is "significant" in any sense.
pub const ALPHA_MIN: f64 = 1e-4;
pub const ALPHA_MAX: f64 = 0.5;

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
    /// The significance level the analysis was made at (the reports show
    /// the terms with p < alpha; not in the JSON, which has the p values).
    #[serde(skip)]
    pub alpha: f64,
    /// Human-readable: "pure error (n replicates)", "pooled interactions of
    /// order ≥ 3", or "none".
    pub error_term: String,
    pub error_df: u32,
    pub lenth_pse: Option<f64>,
    pub lenth_me: Option<f64>,
    pub grand_mean: f64,
    /// All 2^k − 1 terms in Yates order (a fraction: one per contrast,
    /// 2^(k−p) − 1, in Yates order of their names).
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
    /// A fraction: the other terms of order ≤ 3 this estimate includes,
    /// `-B*C*D` where one enters with a minus sign. Absent when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub aliases: Vec<String>,
    /// Monte Carlo standard uncertainty of `effect` (a run's analysis;
    /// absent for external data).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub u: Option<f64>,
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
    pub kind: ParetoKind,
    pub reference: Option<f64>,
    /// Largest first.
    pub bars: Vec<ParetoBar>,
}

/// What the bars of a Pareto chart are (`standardized` or `effect` in JSON).
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ParetoKind {
    /// |t| against t(1 − α/2, error df): the design has pure error.
    Standardized,
    /// |effect| against Lenth's ME: unreplicated.
    Effect,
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
    /// `residuals[c][r] = y[c][r] − fitted[c]`.
    pub residuals: Vec<Vec<f64>>,
}

/// Why observations cannot be analysed: the data's shape or values (the
/// message names the configuration and replicate).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("{k} factors: at most {max} are supported (2^{max} configurations) in a full design", max = MAX_FACTORS)]
    TooManyFactors { k: usize },
    #[error("{got} configurations of observations: a {design} design needs {runs}")]
    WrongRunCount {
        got: usize,
        design: String,
        runs: usize,
    },
    #[error("the data's factors ({data}) are not the design's ({design})")]
    FactorsMismatch { data: String, design: String },
    #[error("configuration {config} has no observations: at least one replicate is needed")]
    NoObservations { config: String },
    #[error(
        "configuration {config} has {replicates} replicates, configuration {first} has \
         {first_replicates}: every configuration needs the same number"
    )]
    UnequalReplicates {
        config: String,
        replicates: usize,
        first: String,
        first_replicates: usize,
    },
    #[error(
        "configuration {config}, replicate {replicate}: the observation is {value}, not a finite number"
    )]
    NotFinite {
        config: String,
        replicate: usize,
        value: f64,
    },
    #[error("alpha {0}")]
    Alpha(String),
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
pub fn analyze(data: &FactorialData, options: &AnalysisOptions) -> Result<Analysis, AnalysisError> {
    let (k, n) = effects::validate(data)?;
    analyze_layout(data, &Layout::full(k), n, options)
}

/// [`analyze`] for the runs of a regular design: `data.y[r]` holds the
/// observations of run `r` of `design` (see [`FractionalDesign`] for the
/// order) and `data.factors` are its factor names. Effects are named by
/// their lowest-order alias and list the others ([`Effect::aliases`]).
/// A full factorial's analysis is that of [`analyze`]. The design itself is
/// not repeated here: a report gives it once ([`FractionalDesign::summary`]).
pub fn analyze_fraction(
    data: &FactorialData,
    design: &FractionalDesign,
    options: &AnalysisOptions,
) -> Result<Analysis, AnalysisError> {
    let n = effects::validate_design(data, design)?;
    if design.is_full() && !design.folded() {
        return analyze(data, options);
    }
    analyze_layout(data, &Layout::of_design(design), n, options)
}

/// The effect estimates of one value per run of `design` (runs in the
/// design's order), per term in the order of [`Analysis::effects`]: the
/// linear map the analysis applies to the configuration means.
pub fn effect_estimates(design: &FractionalDesign, values: &[f64]) -> Vec<f64> {
    let layout = if design.is_full() && !design.folded() {
        Layout::full(design.k())
    } else {
        Layout::of_design(design)
    };
    let runs = layout.runs();
    if values.len() != runs || runs < 2 {
        return Vec::new();
    }
    let mut v = values.to_vec();
    effects::contrasts_in_place(&mut v);
    let half = (runs / 2) as f64;
    (1..runs)
        .map(|t| {
            let c = if layout.is_fraction() {
                let c = v[layout.column(t)];
                if layout.negative(t) { -c } else { c }
            } else {
                v[t]
            };
            c / half
        })
        .collect()
}

fn analyze_layout(
    data: &FactorialData,
    layout: &Layout,
    n: usize,
    options: &AnalysisOptions,
) -> Result<Analysis, AnalysisError> {
    let alpha = options.alpha;
    if !(ALPHA_MIN..=ALPHA_MAX).contains(&alpha) {
        return Err(AnalysisError::Alpha(format!(
            "must be a finite number from {ALPHA_MIN} to {ALPHA_MAX} (got {alpha:?})"
        )));
    }
    let configs = layout.runs();
    let total_n = (n * configs) as f64;
    let dec = effects::decompose(data, layout, n);
    let (err, pooled) = anova::error_term(&dec, data.blocked, options.pool_order);
    // SE Coef = sqrt(MSE / N); a t needs it positive.
    let se = err.mse.map(|mse| (mse / total_n).sqrt());
    let se_positive = se.filter(|s| s.is_finite() && *s > 0.0);

    let mut term_p = vec![None; configs];
    let mut effect_rows = Vec::with_capacity(configs.saturating_sub(1));
    for mask in 1..configs {
        let coef = dec.coefs[mask];
        let (se, t) = if pooled[mask] {
            (None, None)
        } else {
            let t = se_positive.map(|s| coef / s).filter(|t| t.is_finite());
            (se, t)
        };
        let p = t.and_then(|t| anova::p_t(t, err.df));
        term_p[mask] = p;
        let ss = dec.ss[mask];
        effect_rows.push(Effect {
            term: crate::design::term_name(layout.name(mask).mask() as usize, &data.factors),
            order: layout.order(mask),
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
            aliases: layout.aliases(mask).to_vec(),
            u: None,
        });
    }

    let lenth = lenth::lenth(&dec.effects[1..], alpha);
    let mut main_effects = effects::main_effects(&dec, &data.factors);
    for (j, me) in main_effects.iter_mut().enumerate() {
        me.p = term_p[layout.factor_term(j)];
    }
    let interactions = effects::interactions(&dec, &data.factors);
    let anova = anova::table(&dec, &effect_rows, data.blocked, &pooled, &err);
    let (pareto, significant) =
        model::pareto(&effect_rows, err.df, err.mse, lenth.map(|l| l.1), alpha);
    let model = model::reduced_model(data, &dec, &effect_rows, &significant, alpha);

    Ok(Analysis {
        statistic: String::new(),
        alpha,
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

#[cfg(test)]
mod tests {
    use super::*;
    use effects::tests::Rng;

    fn names(k: usize) -> Vec<String> {
        (0..k).map(|j| format!("x{j}")).collect()
    }

    fn random_data(k: usize, n: usize, seed: u64, blocked: bool) -> FactorialData {
        let mut rng = Rng::new(seed);
        FactorialData {
            factors: names(k),
            y: (0..1 << k)
                .map(|c| {
                    (0..n)
                        .map(|_| 5.0 * rng.next() + if c & 1 == 1 { 12.0 } else { 0.0 })
                        .collect()
                })
                .collect(),
            blocked,
        }
    }

    fn opts(pool_order: u32) -> AnalysisOptions {
        AnalysisOptions {
            pool_order,
            alpha: 0.05,
        }
    }

    /// Every f64 in the analysis is finite (no NaN/inf hidden anywhere).
    fn assert_finite(a: &Analysis) {
        let mut all: Vec<f64> = vec![a.grand_mean];
        all.extend(a.lenth_pse);
        all.extend(a.lenth_me);
        for e in &a.effects {
            all.extend([e.effect, e.coef, e.ss, e.percent]);
            all.extend(e.se.iter().chain(&e.t).chain(&e.p));
        }
        for m in &a.main_effects {
            all.extend([m.low_mean, m.high_mean, m.effect]);
            all.extend(m.p);
        }
        for i in &a.interactions {
            all.extend(i.means.iter().flatten());
        }
        for r in &a.anova {
            all.push(r.ss);
            all.extend(r.ms.iter().chain(&r.f).chain(&r.p));
        }
        all.extend(a.pareto.reference);
        all.extend(a.pareto.bars.iter().map(|b| b.value));
        all.extend(&a.model.fitted);
        all.extend(a.model.residuals.iter().flatten());
        assert!(
            all.iter().all(|v| v.is_finite()),
            "non-finite value in {a:?}"
        );
    }

    fn row<'a>(a: &'a Analysis, source: &str) -> Option<&'a AnovaRow> {
        a.anova.iter().find(|r| r.source == source)
    }

    #[test]
    fn anova_rows_add_up_to_total_on_random_data() {
        for (k, n, blocked, pool) in [
            (3, 3, false, 3),
            (4, 2, true, 3),
            (5, 1, false, 3),
            (6, 1, false, 4),
            (2, 4, true, 3),
        ] {
            let a = analyze(&random_data(k, n, 100 + k as u64, blocked), &opts(pool)).unwrap();
            assert_finite(&a);
            let total = row(&a, "Total").unwrap();
            assert_eq!(total.df as usize, n * (1 << k) - 1);
            let model = row(&a, "Model").unwrap();
            let error = row(&a, "Error").map_or((0, 0.0), |r| (r.df, r.ss));
            // Model + Error = Total, in SS and df.
            assert!((model.ss + error.1 - total.ss).abs() < 1e-9 * total.ss);
            assert_eq!(model.df + error.0, total.df);
            // All terms (pooled or not) + blocks + pure error = Total.
            let terms: f64 = a.effects.iter().map(|e| e.ss).sum();
            let blocks = row(&a, "Blocks").map_or(0.0, |r| r.ss);
            let pure = if n > 1 { error.1 } else { 0.0 };
            assert!((terms + blocks + pure - total.ss).abs() < 1e-9 * total.ss);
            let pct: f64 = a.effects.iter().map(|e| e.percent).sum();
            assert!(pct <= 100.0 + 1e-9);
            // Group rows hold the sums of their term rows.
            let linear = row(&a, "Linear").unwrap();
            let mains: f64 = a
                .effects
                .iter()
                .filter(|e| e.order == 1)
                .map(|e| e.ss)
                .sum();
            assert!((linear.ss - mains).abs() < 1e-9 * total.ss.max(1.0));
            assert_eq!(linear.df as usize, k);
        }
    }

    #[test]
    fn residuals_sum_to_zero_and_fit_is_hierarchical() {
        for (k, n, blocked) in [(3, 2, false), (5, 1, false), (4, 3, true), (1, 3, false)] {
            let data = random_data(k, n, 7 * k as u64 + 1, blocked);
            let a = analyze(&data, &opts(3)).unwrap();
            let sum: f64 = a.model.residuals.iter().flatten().sum();
            assert!(sum.abs() < 1e-9, "k={k}: residual sum {sum}");
            // Factor x0 carries a large effect by construction.
            assert!(
                a.model.terms.contains(&"x0".to_string()),
                "k={k}: {:?} {:?}",
                a.model.terms,
                a.effects[0]
            );
            for term in &a.model.terms {
                for part in term.split('*') {
                    assert!(
                        a.model.terms.iter().any(|t| t == part),
                        "{term} without {part}"
                    );
                }
            }
            // Fitted = ȳ + Σ coef · sign, checked naively.
            for (c, f) in a.model.fitted.iter().enumerate() {
                let mut expect = a.grand_mean;
                for (i, e) in a.effects.iter().enumerate() {
                    if a.model.terms.contains(&e.term) {
                        let mask = i + 1;
                        let lows = (mask & !c).count_ones();
                        expect += if lows % 2 == 0 { e.coef } else { -e.coef };
                    }
                }
                assert!((f - expect).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn saturated_unreplicated_design_has_no_error() {
        let a = analyze(&random_data(2, 1, 3, false), &opts(3)).unwrap();
        assert_finite(&a);
        assert_eq!(a.error_term, "none");
        assert_eq!(a.error_df, 0);
        assert!(a.effects.iter().all(|e| e.se.is_none() && e.p.is_none()));
        assert!(row(&a, "Error").is_none());
        assert!(row(&a, "Model").unwrap().f.is_none());
        assert_eq!(a.pareto.kind, ParetoKind::Effect);
        // m = 3 effects: Lenth works with df 1.
        assert!(a.lenth_me.is_some());
    }

    #[test]
    fn constant_response_gives_no_nan() {
        for (k, n) in [(3, 2), (3, 1), (0, 3)] {
            let data = FactorialData {
                factors: names(k),
                y: vec![vec![4.0; n]; 1 << k],
                blocked: false,
            };
            let a = analyze(&data, &opts(2)).unwrap();
            assert_finite(&a);
            assert!(a.effects.iter().all(|e| e.t.is_none() && e.percent == 0.0));
            assert_eq!(a.lenth_pse, None);
            assert!(a.pareto.bars.iter().all(|b| !b.significant));
            assert!(a.model.terms.is_empty());
        }
    }

    #[test]
    fn zero_pure_error_falls_back_to_lenth() {
        // Replicates agree exactly: MSE = 0, every t would be infinite.
        let mut rng = Rng::new(21);
        let data = FactorialData {
            factors: names(3),
            y: (0..8).map(|_| vec![rng.next(); 2]).collect(),
            blocked: false,
        };
        let a = analyze(&data, &opts(3)).unwrap();
        assert_finite(&a);
        assert_eq!(a.error_term, "pure error (2 replicates)");
        assert_eq!(a.pareto.kind, ParetoKind::Effect);
        assert_eq!(a.pareto.reference, a.lenth_me);
        assert!(a.effects.iter().all(|e| e.se == Some(0.0) && e.t.is_none()));
        assert!(row(&a, "Model").unwrap().f.is_none());
    }

    #[test]
    fn blocked_without_replicates_has_no_block_row() {
        let a = analyze(&random_data(3, 1, 4, true), &opts(3)).unwrap();
        assert!(row(&a, "Blocks").is_none());
        assert_eq!(a.error_term, "pooled interactions of order ≥ 3");
        assert_eq!(a.error_df, 1);
        assert_eq!(row(&a, "Model").unwrap().df, 6);
    }

    #[test]
    fn k_zero_works() {
        let data = FactorialData {
            factors: vec![],
            y: vec![vec![1.0, 2.0, 6.0]],
            blocked: false,
        };
        let a = analyze(&data, &opts(3)).unwrap();
        assert_finite(&a);
        assert!(a.effects.is_empty() && a.main_effects.is_empty() && a.interactions.is_empty());
        assert!(a.pareto.bars.is_empty());
        assert_eq!((a.lenth_pse, a.lenth_me), (None, None));
        let sources: Vec<&str> = a.anova.iter().map(|r| r.source.as_str()).collect();
        assert_eq!(sources, ["Error", "Total"]);
        assert_eq!(a.error_df, 2);
        assert!((a.grand_mean - 3.0).abs() < 1e-12);
        assert!((a.anova[1].ss - 14.0).abs() < 1e-12);
        assert_eq!(a.model.fitted, vec![3.0]);

        let single = FactorialData {
            factors: vec![],
            y: vec![vec![5.0]],
            blocked: true,
        };
        let a = analyze(&single, &opts(3)).unwrap();
        assert_finite(&a);
        assert_eq!(a.error_term, "none");
        let sources: Vec<&str> = a.anova.iter().map(|r| r.source.as_str()).collect();
        assert_eq!(sources, ["Total"]);
    }

    #[test]
    fn one_factor_has_no_lenth() {
        let a = analyze(&random_data(1, 1, 9, false), &opts(3)).unwrap();
        assert_eq!((a.lenth_pse, a.lenth_me), (None, None));
        assert_eq!(a.pareto.reference, None);
        assert_eq!(a.pareto.bars.len(), 1);
    }

    #[test]
    fn malformed_input_is_an_error() {
        let mut d = random_data(3, 2, 1, false);
        d.y.truncate(7);
        assert!(
            analyze(&d, &opts(3))
                .unwrap_err()
                .to_string()
                .contains("needs 8")
        );
        let mut d = random_data(3, 2, 1, false);
        d.y[5].pop();
        assert!(
            analyze(&d, &opts(3))
                .unwrap_err()
                .to_string()
                .contains("ac has 1 replicates")
        );
        let mut d = random_data(3, 2, 1, false);
        d.y[2][0] = f64::INFINITY;
        assert!(
            analyze(&d, &opts(3))
                .unwrap_err()
                .to_string()
                .contains("not a finite number")
        );
        let d = FactorialData {
            factors: names(13),
            y: vec![vec![0.0]; 1 << 13],
            blocked: false,
        };
        assert!(
            analyze(&d, &opts(3))
                .unwrap_err()
                .to_string()
                .contains("at most 12")
        );
        let d = random_data(2, 2, 1, false);
        let bad = AnalysisOptions {
            pool_order: 3,
            alpha: 1.5,
        };
        assert!(analyze(&d, &bad).unwrap_err().to_string().contains("alpha"));
    }

    #[test]
    fn pareto_is_sorted_with_ties_in_yates_order() {
        // y = 2·x0 + 2·x1 exactly: effects of x0 and x1 tie.
        let data = FactorialData {
            factors: names(3),
            y: (0..8usize)
                .map(|c| {
                    vec![2.0 * (c & 1) as f64 + 2.0 * (c >> 1 & 1) as f64 + 0.1 * (c >> 2) as f64]
                })
                .collect(),
            blocked: false,
        };
        let a = analyze(&data, &opts(3)).unwrap();
        let terms: Vec<&str> = a.pareto.bars.iter().map(|b| b.term.as_str()).collect();
        assert_eq!(&terms[..3], ["x0", "x1", "x2"]);
        assert!(a.pareto.bars.windows(2).all(|w| w[0].value >= w[1].value));
    }

    /// `cargo test --release --lib analysis -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn timing_2_to_the_12() {
        for (n, pool) in [(1, 3), (1, 13), (2, 3)] {
            let data = random_data(12, n, 42, false);
            let runs = 20;
            let start = std::time::Instant::now();
            for _ in 0..runs {
                std::hint::black_box(analyze(std::hint::black_box(&data), &opts(pool)).unwrap());
            }
            let per = start.elapsed().as_secs_f64() * 1e3 / runs as f64;
            println!("2^12, n = {n}, pool_order = {pool}: {per:.3} ms per analyze");
            if n == 1 {
                assert!(per < 10.0, "{per} ms");
            }
        }
    }
}
