//! The Pareto chart of the effects (standardized against the error term, or
//! absolute effects against Lenth's ME when there is none) and the
//! hierarchical reduced model with its fitted values and residuals.

use super::effects::{Decomposition, synthesize_in_place};
use super::{Effect, FactorialData, Pareto, ParetoBar, ParetoKind, ReducedModel};

/// The Pareto chart and, per mask (index 0 unused), whether the bar is
/// significant. `effects[mask − 1]` is term `mask`.
///
/// Standardized (|t| against t(1 − α/2, error df)) whenever the analysis
/// has an error term with df > 0 and a positive MSE, pure error from
/// replicates or the pooled high-order interactions of an unreplicated
/// design: the bars then agree with the p values of the tables and the
/// ANOVA, and pooled terms (the error itself) get no bar, as in Minitab's
/// chart of a reduced model. Without an error term (nothing pooled, one
/// replicate), or with an error of exactly zero (every t infinite):
/// |effect| of every term against Lenth's ME, as Minitab draws it for an
/// unreplicated full model.
pub fn pareto(
    effects: &[Effect],
    error_df: u32,
    mse: Option<f64>,
    lenth_me: Option<f64>,
    alpha: f64,
) -> (Pareto, Vec<bool>) {
    let standardized = error_df > 0
        && mse.is_some_and(|m| m > 0.0)
        && effects.iter().filter(|e| !e.pooled).all(|e| e.t.is_some());
    let (kind, reference) = if standardized {
        (
            ParetoKind::Standardized,
            super::lenth::t_quantile(1.0 - alpha / 2.0, f64::from(error_df)),
        )
    } else {
        (ParetoKind::Effect, lenth_me)
    };
    let mut significant = vec![false; effects.len() + 1];
    let mut bars: Vec<ParetoBar> = effects
        .iter()
        .enumerate()
        .filter(|(_, e)| !(standardized && e.pooled))
        .map(|(i, e)| {
            let value = if standardized {
                e.t.map_or(0.0, f64::abs)
            } else {
                e.effect.abs()
            };
            let sig = reference.is_some_and(|r| value > r);
            significant[i + 1] = sig;
            ParetoBar {
                term: e.term.clone(),
                value,
                significant: sig,
            }
        })
        .collect();
    // Stable: ties stay in Yates order.
    bars.sort_by(|a, b| b.value.total_cmp(&a.value));
    (
        Pareto {
            kind,
            reference,
            bars,
        },
        significant,
    )
}

/// The reduced model: terms with p < α; when the design has no error term
/// at all (no term has a p), the terms significant on the Pareto chart.
/// Pooled terms are the error estimate and never enter. Closed under taking
/// sub-terms so the model is hierarchical. Fitted values per configuration and residuals per
/// observation.
pub fn reduced_model(
    data: &FactorialData,
    dec: &Decomposition,
    effects: &[Effect],
    pareto_significant: &[bool],
    alpha: f64,
) -> ReducedModel {
    let layout = dec.layout;
    let configs = layout.runs();
    let mut in_model = vec![false; configs];
    let any_p = effects.iter().any(|e| e.p.is_some());
    for (i, e) in effects.iter().enumerate() {
        let mask = i + 1;
        in_model[mask] = match e.p {
            Some(p) => p < alpha,
            None => !any_p && !e.pooled && pareto_significant[mask],
        };
    }
    // Downward closure: visiting terms from the highest order down, each
    // selected term selects its sub-terms with one factor fewer (for a
    // fraction, the terms estimating them), which have a lower order and
    // are visited later.
    if layout.is_fraction() {
        for order in (2..=layout.k as u32).rev() {
            for t in 1..configs {
                if in_model[t] && layout.order(t) == order {
                    for sub in layout.sub_terms(t) {
                        in_model[sub] = true;
                    }
                }
            }
        }
    } else {
        // Full design: sub-terms have smaller masks.
        for mask in (1..configs).rev() {
            if in_model[mask] {
                for j in 0..dec.k {
                    let sub = mask & !(1 << j);
                    if sub != mask && sub != 0 {
                        in_model[sub] = true;
                    }
                }
            }
        }
    }
    // Per base-design column: the coefficient of the term it estimates,
    // with the sign of the term's name.
    let mut v = vec![0.0; configs];
    v[0] = dec.grand_mean;
    let mut terms = Vec::new();
    for t in 1..configs {
        if in_model[t] {
            let coef = dec.coefs[t];
            v[layout.column(t)] = if layout.negative(t) { -coef } else { coef };
            terms.push(effects[t - 1].term.clone());
        }
    }
    synthesize_in_place(&mut v);
    let fitted = v;
    let residuals = data
        .y
        .iter()
        .zip(&fitted)
        .map(|(row, f)| row.iter().map(|y| y - f).collect())
        .collect();
    ReducedModel {
        terms,
        fitted,
        residuals,
    }
}

#[cfg(test)]
mod tests {
    use crate::analysis::{AnalysisOptions, FactorialData, analyze};

    #[test]
    fn pooled_terms_never_enter_the_reduced_model() {
        // 2^3 unreplicated; ABC is the pooled error term and is made large.
        // A and the large ABC both stand out; only A may be in the model.
        let sign = |c: usize, mask: usize| {
            if (c & mask).count_ones().is_multiple_of(2) {
                1.0
            } else {
                -1.0
            }
        };
        let y: Vec<Vec<f64>> = (0..8)
            .map(|c| {
                let a = if c & 1 == 1 { 1.0 } else { -1.0 };
                let b = if c & 2 == 2 { 1.0 } else { -1.0 };
                vec![10.0 + 5.0 * a + 0.01 * b + -(3.0 * sign(c, 0b111)) + 0.001 * c as f64]
            })
            .collect();
        let data = FactorialData {
            factors: vec!["A".into(), "B".into(), "C".into()],
            y,
            blocked: false,
        };
        let a = analyze(
            &data,
            &AnalysisOptions {
                pool_order: 3,
                alpha: 0.05,
            },
        )
        .unwrap();
        let abc = a.effects.iter().find(|e| e.term == "A*B*C").unwrap();
        assert!(abc.pooled && abc.effect.abs() > 1.0);
        assert!(
            !a.model.terms.iter().any(|t| t == "A*B*C"),
            "{:?}",
            a.model.terms
        );
        // Without any error term the Pareto (Lenth) significance decides:
        // Montgomery's filtration example, where A, C, D, AC, AD stand out.
        let y = [
            45.0, 71.0, 48.0, 65.0, 68.0, 60.0, 80.0, 65.0, 43.0, 100.0, 45.0, 104.0, 75.0, 86.0,
            70.0, 96.0,
        ];
        let data = FactorialData {
            factors: vec!["A".into(), "B".into(), "C".into(), "D".into()],
            y: y.iter().map(|v| vec![*v]).collect(),
            blocked: false,
        };
        let none = analyze(
            &data,
            &AnalysisOptions {
                pool_order: 5,
                alpha: 0.05,
            },
        )
        .unwrap();
        assert_eq!(none.error_term, "none");
        assert_eq!(none.model.terms, ["A", "C", "A*C", "D", "A*D"]);
    }
}
