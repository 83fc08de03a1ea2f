//! Lenth's (1989) pseudo standard error and margin of error for the effects
//! of an unreplicated design, and the Student-t quantiles they use.
//!
//! s0 = 1.5 · median|effect|, PSE = 1.5 · median{|effect| : |effect| < 2.5 · s0},
//! ME = t(1 − α/2, m/3) · PSE over all m = 2^k − 1 effects (non-integer df).
//!
//! Both are `None` when
//! - m < 2 (k ≤ 1): with a single effect the "noise" estimate would be that
//!   effect itself, so it can never be judged against it;
//! - PSE = 0 (more than half of the effects are exactly zero, e.g. a
//!   constant response): ME would be 0 and every non-zero effect would be
//!   "significant", which is meaningless.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// Median of `values` (mean of the two middle ones for an even count);
/// `None` when empty. Reorders `values`.
pub fn median(values: &mut [f64]) -> Option<f64> {
    let len = values.len();
    if len == 0 {
        return None;
    }
    let mid = len / 2;
    let (lower, upper, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    let upper = *upper;
    if len % 2 == 1 {
        Some(upper)
    } else {
        let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some((below + upper) / 2.0)
    }
}

/// `t(q, df)`, the q-quantile of Student's t with `df` degrees of freedom;
/// `None` if `df` is not positive or the result is not finite.
///
/// Remembered per thread for the last few (q, df): the inverse is
/// iterative, and a run asks for the same two quantiles (Pareto reference,
/// Lenth's ME) of every response in every round.
pub fn t_quantile(q: f64, df: f64) -> Option<f64> {
    if !(df > 0.0 && q > 0.0 && q < 1.0) {
        return None;
    }
    type Memo = std::cell::RefCell<Vec<((u64, u64), Option<f64>)>>;
    thread_local! {
        static MEMO: Memo = const { std::cell::RefCell::new(Vec::new()) };
    }
    let key = (q.to_bits(), df.to_bits());
    if let Some(t) = MEMO.with_borrow(|m| m.iter().find(|(k, _)| *k == key).map(|e| e.1)) {
        return t;
    }
    let t = StudentsT::new(0.0, 1.0, df)
        .ok()
        .map(|d| d.inverse_cdf(q))
        .filter(|t| t.is_finite());
    MEMO.with_borrow_mut(|m| {
        if m.len() == 8 {
            m.remove(0);
        }
        m.push((key, t));
    });
    t
}

/// Relative size below which an effect counts as structurally zero.
pub const STRUCTURAL_ZERO: f64 = 1e-13;

/// (PSE, ME) of `effects` at level `alpha`; see the module doc for `None`.
pub fn lenth(effects: &[f64], alpha: f64) -> Option<(f64, f64)> {
    // Effects that are exactly zero are structural, not noise: in a
    // simulation with common random numbers a factor that cannot act on a
    // response (the wrist offset on the position error) gives bit-identical
    // responses at both levels, so it and all its interactions are 0. Left
    // in, they drag the medians to 0 and the margin with them, so Lenth's
    // method runs on the m non-zero effects.
    let largest = effects.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    let mut abs: Vec<f64> = effects
        .iter()
        .map(|e| e.abs())
        .filter(|a| *a > STRUCTURAL_ZERO * largest)
        .collect();
    let m = abs.len();
    if m < 2 {
        return None;
    }
    let s0 = 1.5 * median(&mut abs)?;
    let mut trimmed: Vec<f64> = abs.into_iter().filter(|a| *a < 2.5 * s0).collect();
    let pse = 1.5 * median(&mut trimmed)?;
    if !(pse > 0.0 && pse.is_finite()) {
        return None;
    }
    let me = t_quantile(1.0 - alpha / 2.0, m as f64 / 3.0)? * pse;
    me.is_finite().then_some((pse, me))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_odd_even_empty() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
    }

    #[test]
    fn t_quantile_matches_tables() {
        // t(0.975, 5) = 2.5706, t(0.975, 8) = 2.3060 (Montgomery, Table A.4).
        assert!((t_quantile(0.975, 5.0).unwrap() - 2.5706).abs() < 1e-4);
        assert!((t_quantile(0.975, 8.0).unwrap() - 2.3060).abs() < 1e-4);
        assert_eq!(t_quantile(0.975, 0.0), None);
    }

    #[test]
    fn structural_zeros_are_left_out() {
        let e = [1.0, -2.0, 3.0, -4.0, 5.0, 6.0, 100.0];
        let with_zeros = [
            1.0, 0.0, -2.0, 0.0, 3.0, 0.0, -4.0, 0.0, 5.0, 0.0, 6.0, 0.0, 100.0, 0.0,
        ];
        assert_eq!(lenth(&with_zeros, 0.05), lenth(&e, 0.05));
        assert!(lenth(&with_zeros, 0.05).is_some());
        assert_eq!(lenth(&[0.0, 0.0, 3.0], 0.05), None);
    }

    #[test]
    fn lenth_trims_large_effects() {
        // |effects| 1..=6 and one outlier 100: median 4, s0 6, cut 15 drops
        // 100, PSE = 1.5 · median(1..=6) = 5.25.
        let e = [1.0, -2.0, 3.0, -4.0, 5.0, 6.0, 100.0];
        let (pse, me) = lenth(&e, 0.05).unwrap();
        assert!((pse - 5.25).abs() < 1e-12);
        let t = t_quantile(0.975, 7.0 / 3.0).unwrap();
        assert!((me - t * 5.25).abs() < 1e-9);
        // Just inside the cut 2.5 · s0 = 15: kept, PSE = 1.5 · 4.
        let e = [1.0, -2.0, 3.0, -4.0, 5.0, 6.0, 14.5];
        assert!((lenth(&e, 0.05).unwrap().0 - 6.0).abs() < 1e-12);
        // Exactly at the cut: dropped (strict inequality).
        let e = [1.0, -2.0, 3.0, -4.0, 5.0, 6.0, -15.0];
        assert!((lenth(&e, 0.05).unwrap().0 - 5.25).abs() < 1e-12);
    }

    #[test]
    fn lenth_none_when_meaningless() {
        assert_eq!(lenth(&[], 0.05), None);
        assert_eq!(lenth(&[3.0], 0.05), None);
        assert_eq!(lenth(&[0.0, 0.0, 5.0], 0.05), None);
        assert!(lenth(&[1.0, 2.0, 5.0], 0.05).is_some());
    }
}
