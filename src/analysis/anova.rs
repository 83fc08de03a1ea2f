//! The error term (pure error, pooled high-order interactions, or none),
//! p-values from Student's t and Fisher's F, and the grouped Minitab-style
//! ANOVA table: Model, Blocks, Linear, terms, 2-Way Interactions, terms, …,
//! Error, Total.

use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

use super::effects::Decomposition;
use super::{AnovaRow, Effect};

/// The denominator of every t and F.
#[derive(Clone, Debug)]
pub struct ErrorTerm {
    pub label: String,
    pub df: u32,
    pub ss: f64,
    /// `ss / df`; `None` when df = 0.
    pub mse: Option<f64>,
    /// The error is pure (replicates) rather than pooled terms.
    pub pure: bool,
}

/// Order (number of factors) of term `mask` of a full design (of a
/// fraction: `Layout::order`, the order of the term's name).
pub fn order(mask: usize) -> u32 {
    mask.count_ones()
}

/// Chooses the error term. Returns it and, per mask, whether the term is
/// pooled into it (only for n = 1: terms of order ≥ `pool_order`).
pub fn error_term(dec: &Decomposition, blocked: bool, pool_order: u32) -> (ErrorTerm, Vec<bool>) {
    let configs = dec.layout.runs();
    let n = dec.n;
    let mut pooled = vec![false; configs];
    let (label, df, ss, pure) = if n > 1 {
        let blocked = blocked && n > 1;
        let df = configs * (n - 1) - if blocked { n - 1 } else { 0 };
        let label = if blocked {
            format!("pure error ({n} replicates, blocked)")
        } else {
            format!("pure error ({n} replicates)")
        };
        (label, df, dec.ss_pure_error, true)
    } else {
        let mut df = 0;
        let mut ss = 0.0;
        for (mask, p) in pooled.iter_mut().enumerate().skip(1) {
            if dec.layout.order(mask) >= pool_order {
                *p = true;
                df += 1;
                ss += dec.ss[mask];
            }
        }
        let what = if pool_order <= 1 {
            "terms"
        } else {
            "interactions"
        };
        (
            format!("pooled {what} of order ≥ {pool_order}"),
            df,
            ss,
            false,
        )
    };
    let df = df as u32;
    let term = if df == 0 {
        ErrorTerm {
            label: "none".into(),
            df: 0,
            ss,
            mse: None,
            pure,
        }
    } else {
        ErrorTerm {
            label,
            df,
            ss,
            mse: Some(ss / f64::from(df)),
            pure,
        }
    };
    (term, pooled)
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Two-sided p of `t` with `df` degrees of freedom.
pub fn p_t(t: f64, df: u32) -> Option<f64> {
    if df == 0 || !t.is_finite() {
        return None;
    }
    let dist = StudentsT::new(0.0, 1.0, f64::from(df)).ok()?;
    finite((2.0 * dist.sf(t.abs())).min(1.0))
}

/// Upper-tail p of `f` with (df1, df2) degrees of freedom.
pub fn p_f(f: f64, df1: u32, df2: u32) -> Option<f64> {
    if df1 == 0 || df2 == 0 || !f.is_finite() {
        return None;
    }
    let dist = FisherSnedecor::new(f64::from(df1), f64::from(df2)).ok()?;
    finite(dist.sf(f))
}

/// `ms / mse` when both exist and the ratio is finite.
pub fn f_ratio(ms: Option<f64>, mse: Option<f64>) -> Option<f64> {
    finite(ms? / mse?)
}

/// A row with df `df` and SS `ss`, tested against `err` (F from `FisherSnedecor`).
fn tested_row(source: String, df: u32, ss: f64, err: &ErrorTerm) -> AnovaRow {
    let ms = (df > 0).then(|| ss / f64::from(df));
    let f = f_ratio(ms, err.mse);
    let p = f.and_then(|f| p_f(f, df, err.df));
    AnovaRow {
        source,
        df,
        ss,
        ms,
        f,
        p,
    }
}

fn group_name(order: u32) -> String {
    if order == 1 {
        "Linear".into()
    } else {
        format!("{order}-Way Interactions")
    }
}

/// The ANOVA table. `effects[mask − 1]` is term `mask`; its t-test p is
/// reused for its 1-df row (F(1, ν) = t²(ν), so the p is the same).
pub fn table(
    dec: &Decomposition,
    effects: &[Effect],
    blocked: bool,
    pooled: &[bool],
    err: &ErrorTerm,
) -> Vec<AnovaRow> {
    let configs = dec.layout.runs();
    let blocked = blocked && dec.n > 1;
    let block_df = if blocked { dec.n as u32 - 1 } else { 0 };

    let mut by_order: Vec<Vec<usize>> = vec![Vec::new(); dec.k + 1];
    for mask in 1..configs {
        if !pooled[mask] {
            by_order[dec.layout.order(mask) as usize].push(mask);
        }
    }
    let model_terms: usize = by_order.iter().map(Vec::len).sum();
    let model_df = block_df + model_terms as u32;
    let model_ss = dec.ss_blocks
        + by_order
            .iter()
            .flatten()
            .map(|&mask| dec.ss[mask])
            .sum::<f64>();

    let mut rows = Vec::with_capacity(model_terms + 2 * dec.k + 5);
    if model_df > 0 {
        rows.push(tested_row("Model".into(), model_df, model_ss, err));
    }
    if blocked {
        rows.push(tested_row("Blocks".into(), block_df, dec.ss_blocks, err));
    }
    for (o, masks) in by_order.iter().enumerate() {
        if masks.is_empty() {
            continue;
        }
        let ss = masks.iter().map(|&m| dec.ss[m]).sum();
        rows.push(tested_row(
            group_name(o as u32),
            masks.len() as u32,
            ss,
            err,
        ));
        for &mask in masks {
            let ss = dec.ss[mask];
            let ms = Some(ss);
            rows.push(AnovaRow {
                source: effects[mask - 1].term.clone(),
                df: 1,
                ss,
                ms,
                f: f_ratio(ms, err.mse),
                p: effects[mask - 1].p,
            });
        }
    }
    if err.df > 0 || dec.n > 1 {
        rows.push(AnovaRow {
            source: "Error".into(),
            df: err.df,
            ss: err.ss,
            ms: err.mse,
            f: None,
            p: None,
        });
    }
    let total_df = (dec.n * configs - 1) as u32;
    rows.push(AnovaRow {
        source: "Total".into(),
        df: total_df,
        ss: dec.ss_total,
        ms: None,
        f: None,
        p: None,
    });
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_values_match_tables() {
        // t(0.975, 8) = 2.306 → p = 0.05; F(0.95; 1, 8) = 5.32 → p ≈ 0.05.
        assert!((p_t(2.306, 8).unwrap() - 0.05).abs() < 1e-4);
        assert!((p_t(-2.306, 8).unwrap() - 0.05).abs() < 1e-4);
        assert!((p_f(5.32, 1, 8).unwrap() - 0.05).abs() < 1e-3);
        // Same p from t and from F = t².
        let t: f64 = 3.7;
        assert!((p_t(t, 6).unwrap() - p_f(t * t, 1, 6).unwrap()).abs() < 1e-12);
        assert_eq!(p_t(f64::INFINITY, 8), None);
        assert_eq!(p_t(1.0, 0), None);
        assert_eq!(p_f(1.0, 1, 0), None);
        assert_eq!(f_ratio(Some(1.0), Some(0.0)), None);
    }

    #[test]
    fn group_names() {
        assert_eq!(group_name(1), "Linear");
        assert_eq!(group_name(3), "3-Way Interactions");
    }
}
