//! Numbers as people read them, the one formatting shared by the text
//! report and the explorer: about four significant digits, and p values.
//!
//! `—` stands for a value that is not a number (nothing counted yet, no
//! feasible sample, no error term).

/// A number with four significant digits; exponent form below 0.001 and
/// from 10^6.
pub fn sig(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{x:.3e}")
    } else {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{x:.decimals$}")
    }
}

/// A p value with `decimals` decimals, `<0.001` (for 3) below the
/// smallest it shows, `—` when there is none.
pub fn p_value(p: Option<f64>, decimals: usize) -> String {
    let smallest = 10f64.powi(-(decimals as i32));
    match p {
        Some(p) if p.is_finite() && p < smallest => format!("<{smallest:.decimals$}"),
        Some(p) if p.is_finite() => format!("{p:.decimals$}"),
        _ => "—".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits() {
        assert_eq!(sig(12.34567), "12.35");
        assert_eq!(sig(0.012345), "0.01235");
        assert_eq!(sig(1234.5), "1234");
        assert_eq!(sig(-3.0), "-3.000");
        assert_eq!(sig(1.5e-5), "1.500e-5");
        assert_eq!(sig(f64::NAN), "—");
    }

    #[test]
    fn p_values() {
        assert_eq!(p_value(Some(0.03125), 3), "0.031");
        assert_eq!(p_value(Some(0.0004), 3), "<0.001");
        assert_eq!(p_value(Some(0.00004), 4), "<0.0001");
        assert_eq!(p_value(Some(0.5), 4), "0.5000");
        assert_eq!(p_value(None, 3), "—");
        assert_eq!(p_value(Some(f64::NAN), 4), "—");
    }
}
