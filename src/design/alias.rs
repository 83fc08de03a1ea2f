//! The alias structure: which effects share each contrast of the base
//! design, the lowest-order one that names it, and the others up to order 3.

use std::cmp::Ordering;

use super::term::{SignedTerm, Term, terms_of_order};

/// Aliases are listed up to this order (as Minitab and FrF2 do).
pub const ALIAS_ORDER: u32 = 3;

/// One contrast of the base design (a non-empty column): the effects it
/// estimates together.
///
/// The contrast of column `c` over the base runs, divided by runs/2,
/// estimates Σ ± effect(T) over every term T of that column. Signs are
/// relative to the name: the estimate of `name` is `name + Σ aliases`,
/// an alias with `negative` entering with a minus sign (`A - B*C*D` in
/// the fraction `I = -A*B*C*D`).
#[derive(Clone, Debug, PartialEq)]
pub struct Estimable {
    /// The base-design column (bit mask over the base variables, ≥ 1).
    pub column: u32,
    /// The lowest-order term of the column; ties go to the
    /// lexicographically first ([`Term::alias_cmp`]).
    pub name: Term,
    /// The name's ±1 column is the negative of the base column: its
    /// estimate is −contrast / (runs/2).
    pub negative: bool,
    /// The other terms of order ≤ [`ALIAS_ORDER`] of the column, in
    /// [`Term::alias_cmp`] order, signed relative to the name.
    pub aliases: Vec<SignedTerm>,
}

/// The column and sign of `term` given every factor's column and sign.
fn column_of(term: Term, columns: &[u32], negated: &[bool]) -> (u32, bool) {
    term.factors()
        .fold((0, false), |(c, n), j| (c ^ columns[j], n != negated[j]))
}

/// All 2^run_bits − 1 estimable contrasts, in Yates order of their names.
///
/// Terms are visited by increasing order; a column's name is its first
/// term found, replaced only by a lexicographically smaller one of the
/// same order. Terms above [`ALIAS_ORDER`] are visited only while some
/// column has no name yet (at most up to the covering radius of the
/// design, ≤ run_bits).
pub(super) fn estimable(columns: &[u32], negated: &[bool], run_bits: usize) -> Vec<Estimable> {
    let k = columns.len();
    let n_cols = 1usize << run_bits;
    let mut name: Vec<Option<SignedTerm>> = vec![None; n_cols];
    let mut aliases: Vec<Vec<SignedTerm>> = vec![Vec::new(); n_cols];
    let mut named = 0;
    for order in 1..=k {
        if named == n_cols - 1 && order as u32 > ALIAS_ORDER {
            break;
        }
        for term in terms_of_order(k, order) {
            let (c, negative) = column_of(term, columns, negated);
            if c == 0 {
                continue; // a word of the defining relation
            }
            let c = c as usize;
            let here = SignedTerm { term, negative };
            match name[c] {
                None => {
                    name[c] = Some(here);
                    named += 1;
                }
                Some(cur)
                    if cur.term.order() == term.order()
                        && term.alias_cmp(cur.term) == Ordering::Less =>
                {
                    name[c] = Some(here);
                }
                Some(_) => {}
            }
            if order as u32 <= ALIAS_ORDER {
                aliases[c].push(here);
            }
        }
    }
    let mut out: Vec<Estimable> = name
        .iter()
        .zip(aliases)
        .enumerate()
        .skip(1)
        .filter_map(|(c, (n, mut list))| {
            let n = (*n)?;
            list.retain(|a| a.term != n.term);
            list.sort_by(|a, b| a.term.alias_cmp(b.term));
            for a in &mut list {
                a.negative = a.negative != n.negative;
            }
            Some(Estimable {
                column: c as u32,
                name: n.term,
                negative: n.negative,
                aliases: list,
            })
        })
        .collect();
    out.sort_by_key(|e| e.name);
    out
}

#[cfg(test)]
mod tests {
    use crate::design::FractionalDesign;

    fn letters(k: usize) -> Vec<String> {
        (0..k)
            .map(|j| char::from(b'A' + j as u8).to_string())
            .collect()
    }

    fn table(gens: &[&str], k: usize) -> Vec<String> {
        let d = match FractionalDesign::new(letters(k), gens, false) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        d.estimable()
            .iter()
            .map(|e| {
                let mut s = e.name.name(d.factors());
                for a in &e.aliases {
                    s.push_str(if a.negative { " - " } else { " + " });
                    s.push_str(&a.term.name(d.factors()));
                }
                s
            })
            .collect()
    }

    #[test]
    fn montgomery_2_4_1_alias_structure() {
        // Montgomery, Design and Analysis of Experiments, §8.2: I = ABCD.
        assert_eq!(
            table(&["D = A*B*C"], 4),
            [
                "A + B*C*D",
                "B + A*C*D",
                "A*B + C*D",
                "C + A*B*D",
                "A*C + B*D",
                "D + A*B*C",
                "A*D + B*C"
            ]
        );
        assert_eq!(
            table(&["D = -A*B*C"], 4),
            [
                "A - B*C*D",
                "B - A*C*D",
                "A*B - C*D",
                "C - A*B*D",
                "A*C - B*D",
                "D - A*B*C",
                "A*D - B*C"
            ]
        );
    }

    #[test]
    fn resolution_three_aliases_up_to_order_three() {
        // 2^(5-2), D = AB, E = AC: I = ABD = ACE = BCDE (Montgomery Table 8.10 style).
        let t = table(&["D = A*B", "E = A*C"], 5);
        assert_eq!(t[0], "A + B*D + C*E");
        assert!(
            t.contains(&"B*C + D*E + A*B*E + A*C*D".to_string()),
            "{t:?}"
        );
        assert!(
            t.contains(&"B*E + C*D + A*B*C + A*D*E".to_string()),
            "{t:?}"
        );
        assert_eq!(t.len(), 7);
    }

    #[test]
    fn every_term_of_low_order_is_listed_exactly_once() {
        let d = match FractionalDesign::new(
            letters(9),
            &["E = A*B", "F = A*C", "G = A*D", "H = B*C*D", "I = A*B*C*D"],
            false,
        ) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        let mut seen = std::collections::HashSet::new();
        for e in d.estimable() {
            let (c, neg) = d.term_column(e.name);
            assert_eq!((c, neg), (e.column, e.negative));
            assert!(seen.insert(e.name));
            for a in &e.aliases {
                let (ca, na) = d.term_column(a.term);
                assert_eq!(ca, e.column);
                assert_eq!(na != e.negative, a.negative);
                assert!(a.term.order() >= e.name.order());
                assert!(seen.insert(a.term));
            }
        }
        let words = d
            .defining_relation()
            .iter()
            .filter(|w| w.term.order() <= 3)
            .count();
        // 9 + 36 + 84 terms of order ≤ 3, minus the words among them.
        assert_eq!(seen.len() + words, 9 + 36 + 84);
    }
}
