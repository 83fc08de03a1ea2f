//! Products of factors as bit masks: a main effect, an interaction, a
//! generator's product or a word of the defining relation are all a
//! [`Term`]. With ±1 levels a factor times itself is the identity, so the
//! product of two terms is the symmetric difference (XOR) of their masks.

use std::cmp::Ordering;
use std::ops::Mul;

/// Most factors a design may have (a [`Term`] is a `u32` mask).
pub const MAX_DESIGN_FACTORS: usize = 32;

/// A set of factors, bit `j` = factor `j`. The empty set is the identity
/// `I`. The derived `Ord` is Yates order (increasing mask: A, B, AB, C, …).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Term(u32);

impl Term {
    /// The identity (no factor).
    pub const IDENTITY: Term = Term(0);

    pub const fn from_mask(mask: u32) -> Term {
        Term(mask)
    }

    /// The main effect of factor `j` (< [`MAX_DESIGN_FACTORS`]).
    pub const fn factor(j: usize) -> Term {
        Term(1 << j)
    }

    pub const fn mask(self) -> u32 {
        self.0
    }

    /// Number of factors (the word length, or the interaction order).
    pub const fn order(self) -> u32 {
        self.0.count_ones()
    }

    pub const fn is_identity(self) -> bool {
        self.0 == 0
    }

    pub const fn contains(self, j: usize) -> bool {
        j < MAX_DESIGN_FACTORS && self.0 >> j & 1 == 1
    }

    /// The factor indices, increasing.
    pub fn factors(self) -> impl Iterator<Item = usize> {
        let mut rest = self.0;
        std::iter::from_fn(move || {
            (rest != 0).then(|| {
                let j = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                j
            })
        })
    }

    /// Factor names joined by `*` (`I` for the identity).
    pub fn name(self, names: &[String]) -> String {
        if self.is_identity() {
            return "I".into();
        }
        let mut out = String::new();
        for j in self.factors() {
            if !out.is_empty() {
                out.push('*');
            }
            out.push_str(names.get(j).map_or("?", String::as_str));
        }
        out
    }

    /// The order in which aliases are listed and the lowest-order alias is
    /// chosen: by order, then lexicographically by factor indices (`A*D`
    /// before `B*C`, as Minitab and FrF2 list them).
    pub fn alias_cmp(self, other: Term) -> Ordering {
        self.order().cmp(&other.order()).then_with(|| {
            let diff = self.0 ^ other.0;
            if diff == 0 {
                Ordering::Equal
            } else if self.0 & diff & diff.wrapping_neg() != 0 {
                // The smallest factor in which they differ is in `self`.
                Ordering::Less
            } else {
                Ordering::Greater
            }
        })
    }
}

impl Mul for Term {
    type Output = Term;
    // The product of ±1 columns: a factor in both cancels (x² = 1).
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, rhs: Term) -> Term {
        Term(self.0 ^ rhs.0)
    }
}

/// A term with a sign: `-A*B*C` in a defining relation `I = -A*B*C`, or an
/// alias that enters an estimate with a minus sign.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SignedTerm {
    pub term: Term,
    pub negative: bool,
}

impl SignedTerm {
    /// `A*B`, or `-A*B` when negative.
    pub fn name(self, names: &[String]) -> String {
        let name = self.term.name(names);
        if self.negative {
            format!("-{name}")
        } else {
            name
        }
    }
}

impl Mul for SignedTerm {
    type Output = SignedTerm;
    fn mul(self, rhs: SignedTerm) -> SignedTerm {
        SignedTerm {
            term: self.term * rhs.term,
            negative: self.negative != rhs.negative,
        }
    }
}

/// Every term of `order` factors out of `k`, in increasing mask order
/// (Gosper's hack). Empty when `order > k`; the identity alone for order 0.
pub fn terms_of_order(k: usize, order: usize) -> impl Iterator<Item = Term> {
    let limit: u64 = 1 << k.min(MAX_DESIGN_FACTORS);
    let mut next: Option<u64> = (order <= k.min(MAX_DESIGN_FACTORS)).then(|| (1u64 << order) - 1);
    std::iter::from_fn(move || {
        let v = next?;
        next = if v == 0 {
            None
        } else {
            let c = v & v.wrapping_neg();
            let r = v + c;
            let n = (((r ^ v) >> 2) / c) | r;
            (n < limit).then_some(n)
        };
        Some(Term(v as u32))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn product_cancels_squares() {
        let ab = Term::from_mask(0b011);
        let bc = Term::from_mask(0b110);
        assert_eq!(ab * bc, Term::from_mask(0b101));
        assert_eq!(ab * ab, Term::IDENTITY);
        assert_eq!((ab * bc).order(), 2);
        let n = names(&["A", "B", "C"]);
        assert_eq!((ab * bc).name(&n), "A*C");
        assert_eq!(Term::IDENTITY.name(&n), "I");
        let s = SignedTerm {
            term: ab,
            negative: true,
        } * SignedTerm {
            term: bc,
            negative: false,
        };
        assert_eq!(s.name(&n), "-A*C");
    }

    #[test]
    fn alias_order_is_by_order_then_lexicographic() {
        let t =
            |s: &str| Term::from_mask(s.bytes().map(|b| 1u32 << (b - b'A')).fold(0, |a, b| a | b));
        let mut list = [t("BC"), t("AD"), t("ABC"), t("D"), t("CD"), t("AB")];
        list.sort_by(|a, b| a.alias_cmp(*b));
        let n = names(&["A", "B", "C", "D"]);
        let shown: Vec<String> = list.iter().map(|x| x.name(&n)).collect();
        assert_eq!(shown, ["D", "A*B", "A*D", "B*C", "C*D", "A*B*C"]);
        assert_eq!(t("AD").alias_cmp(t("AD")), Ordering::Equal);
    }

    #[test]
    fn gosper_enumerates_every_subset_once() {
        for k in 0..=10 {
            let mut total = 0;
            for r in 0..=k + 1 {
                let all: Vec<Term> = terms_of_order(k, r).collect();
                assert!(all.windows(2).all(|w| w[0] < w[1]));
                assert!(
                    all.iter()
                        .all(|t| t.order() as usize == r && t.mask() >> k == 0)
                );
                total += all.len();
            }
            assert_eq!(total, 1 << k);
        }
        assert_eq!(terms_of_order(32, 32).count(), 1);
        assert_eq!(terms_of_order(32, 1).count(), 32);
        assert_eq!(terms_of_order(32, 2).count(), 496);
        assert_eq!(
            Term::from_mask(0b1011).factors().collect::<Vec<_>>(),
            [0, 1, 3]
        );
    }
}
