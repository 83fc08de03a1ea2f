//! Two-level designs.
//!
//! - The full 2^k design in standard (Yates) order: configuration index `c`
//!   has factor `j` at its high level iff bit `j` of `c` is set. Treatment
//!   labels follow the thesis (4.1): `(1)`, `a`, `b`, `ab`, `c`, ...
//!   (the functions of this module).
//! - Regular fractions 2^(k−p), from generators in factor names or from the
//!   built-in minimum-aberration [`catalogue`], optionally folded over:
//!   [`FractionalDesign`], with its defining relation, resolution,
//!   word-length pattern and alias structure ([`Estimable`]).
//! - Recognising a regular fraction in a set of runs (CSV data):
//!   [`detect_fraction`].

mod alias;
pub mod catalogue;
mod detect;
mod error;
mod fraction;
mod relation;
mod summary;
mod term;
#[cfg(test)]
mod verify;

pub use alias::{ALIAS_ORDER, Estimable};
pub use detect::{Detected, NotRegular, detect_fraction};
pub use error::DesignError;
pub use fraction::{FractionalDesign, Generator, parse_generator};
pub use relation::LISTED_WORDS;
pub use summary::{DesignSummary, roman};
pub use term::{MAX_DESIGN_FACTORS, SignedTerm, Term, terms_of_order};

/// Most generators a design may have (its defining relation has 2^p − 1 words).
pub const MAX_GENERATORS: usize = 20;

/// A design has at most 2^MAX_RUN_BITS runs (as many as the largest full
/// design the analysis takes, 2^12).
pub const MAX_RUN_BITS: usize = 12;

/// Treatment label of configuration `config` of a design with `k` factors.
pub fn treatment_label(config: usize, k: usize) -> String {
    let label: String = (0..k)
        .filter(|j| config >> j & 1 == 1)
        .map(|j| char::from(b'a' + j as u8))
        .collect();
    if label.is_empty() {
        "(1)".to_string()
    } else {
        label
    }
}

/// Coded level (−1 or +1) of factor `j` in configuration `config`.
pub fn level(config: usize, j: usize) -> i8 {
    if config >> j & 1 == 1 { 1 } else { -1 }
}

/// Coded levels of all `k` factors of `config`.
pub fn levels(config: usize, k: usize) -> Vec<i8> {
    (0..k).map(|j| level(config, j)).collect()
}

/// Name of the term with factor bit mask `mask`: factor names joined by `*`.
pub fn term_name(mask: usize, names: &[String]) -> String {
    let mut out = String::with_capacity(names.iter().map(|n| n.len() + 1).sum());
    let mut first = true;
    for (j, n) in names.iter().enumerate() {
        if mask >> j & 1 == 1 {
            if !first {
                out.push('*');
            }
            out.push_str(n);
            first = false;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yates_order_labels() {
        let labels: Vec<String> = (0..8).map(|c| treatment_label(c, 3)).collect();
        assert_eq!(labels, ["(1)", "a", "b", "ab", "c", "ac", "bc", "abc"]);
        assert_eq!(treatment_label(0, 0), "(1)");
        assert_eq!(levels(5, 3), vec![1, -1, 1]);
    }

    #[test]
    fn term_names_join_with_star() {
        let names: Vec<String> = ["l1", "l2", "l3"].iter().map(|s| s.to_string()).collect();
        assert_eq!(term_name(0b101, &names), "l1*l3");
        assert_eq!(term_name(0b010, &names), "l2");
    }
}
