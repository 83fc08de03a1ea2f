//! Recognising a regular fraction in a set of runs (e.g. the rows of a
//! CSV): the runs, as sets of high factors, must be a coset of a linear
//! subspace of GF(2)^k — the full design, or a 2^(k−p) fraction whose
//! defining relation is every product of factors that is constant over them.
//!
//! Base factors are the first factors (in factor order) that are
//! independent over the runs; every other factor is expressed as a signed
//! product of them, which gives the generators.

use std::collections::HashSet;

use super::error::DesignError;
use super::fraction::{FractionalDesign, Generator};
use super::term::{MAX_DESIGN_FACTORS, Term};
use super::{MAX_GENERATORS, MAX_RUN_BITS};

/// A regular design found in the runs.
#[derive(Clone, Debug)]
pub struct Detected {
    pub design: FractionalDesign,
    /// Per input run (same order): its run index in `design`.
    pub run_of: Vec<usize>,
}

/// Why the runs are not a usable regular design.
#[derive(Clone, Debug, PartialEq)]
pub enum NotRegular {
    /// No run at all.
    Empty,
    /// More factors than a [`Term`] holds.
    TooManyFactors { factors: usize },
    /// The smallest regular design containing the runs is the full 2^k
    /// design, and `missing` (the first absent, in Yates order) is not there.
    MissingFromFull { missing: Term },
    /// The runs span a regular fraction with `runs` runs, but only
    /// `present` of them appear; `missing` is one that does not.
    MissingFromFraction {
        runs: usize,
        present: usize,
        missing: Term,
    },
    /// Factor `factor` has the same level in every run.
    Constant { factor: usize },
    /// Factors `a` and `b` are equal (or opposite) in every run.
    Identical { a: usize, b: usize, opposite: bool },
    /// A regular design, but one the design type refuses (too many runs or
    /// generators).
    Design(DesignError),
}

/// Finds the regular design whose runs are exactly the distinct entries of
/// `runs` (each a set of high factors out of `names.len()`). Repeated runs
/// are allowed here (replicates); the caller checks their counts.
pub fn detect_fraction(names: Vec<String>, runs: &[Term]) -> Result<Detected, NotRegular> {
    let k = names.len();
    if k > MAX_DESIGN_FACTORS {
        return Err(NotRegular::TooManyFactors { factors: k });
    }
    let x0 = runs.first().copied().ok_or(NotRegular::Empty)?;
    let distinct: HashSet<u32> = runs.iter().map(|t| t.mask()).collect();

    // Reduced row-echelon basis of {x ⊕ x0}, pivots on the lowest factor
    // indices possible: pivot[i] is the factor of basis vector i.
    let mut basis: Vec<u32> = Vec::new();
    let mut pivot: Vec<usize> = Vec::new();
    let mut vectors: Vec<u32> = distinct.iter().map(|m| m ^ x0.mask()).collect();
    for j in 0..k {
        let bit = 1u32 << j;
        if let Some(pos) = vectors.iter().position(|v| v & bit != 0) {
            let b = vectors.swap_remove(pos);
            for v in vectors.iter_mut().chain(basis.iter_mut()) {
                if *v & bit != 0 {
                    *v ^= b;
                }
            }
            basis.push(b);
            pivot.push(j);
        }
        vectors.retain(|&v| v != 0);
    }
    let n = basis.len();

    // Is every element of x0 + span present? If not, name one that is not
    // (Gray-code walk: found within |distinct| + 1 steps).
    let span = 1u64 << n;
    if (distinct.len() as u64) < span {
        if n == k && k <= MAX_RUN_BITS {
            let missing = (0..1u32 << k)
                .find(|m| !distinct.contains(m))
                .unwrap_or_default();
            return Err(NotRegular::MissingFromFull {
                missing: Term::from_mask(missing),
            });
        }
        let mut x = x0.mask();
        let mut s: u64 = 0;
        let missing = loop {
            s += 1;
            x ^= basis[s.trailing_zeros() as usize];
            if !distinct.contains(&x) || s + 1 >= span {
                break x;
            }
        };
        if n == k {
            return Err(NotRegular::MissingFromFull {
                missing: Term::from_mask(missing),
            });
        }
        return Err(NotRegular::MissingFromFraction {
            runs: usize::try_from(span).unwrap_or(usize::MAX),
            present: distinct.len(),
            missing: Term::from_mask(missing),
        });
    }

    // Every non-pivot factor g is a product of the pivot factors whose
    // basis vectors have bit g; its sign is read off run x0.
    let level = |t: Term, j: usize| if t.contains(j) { 1i32 } else { -1 };
    let mut generators: Vec<Generator> = Vec::new();
    for g in (0..k).filter(|g| !pivot.contains(g)) {
        let product = basis
            .iter()
            .zip(&pivot)
            .filter(|(b, _)| *b >> g & 1 == 1)
            .fold(Term::IDENTITY, |t, (_, &p)| t * Term::factor(p));
        if product.is_identity() {
            return Err(NotRegular::Constant { factor: g });
        }
        let sign: i32 = level(x0, g) * product.factors().map(|j| level(x0, j)).product::<i32>();
        let negative = sign < 0;
        if product.order() == 1 {
            let a = product.factors().next().unwrap_or_default();
            return Err(NotRegular::Identical {
                a,
                b: g,
                opposite: negative,
            });
        }
        if let Some(h) = generators.iter().find(|h| h.product == product) {
            return Err(NotRegular::Identical {
                a: h.factor,
                b: g,
                opposite: h.negative != negative,
            });
        }
        generators.push(Generator {
            factor: g,
            product,
            negative,
        });
    }
    if generators.len() > MAX_GENERATORS {
        return Err(NotRegular::Design(DesignError::TooManyGenerators {
            generators: generators.len(),
        }));
    }
    let design =
        FractionalDesign::from_generators(names, generators, false).map_err(NotRegular::Design)?;
    // Base variable i of the design is pivot factor i (the design's base
    // factors are the non-generated ones in factor order: the pivots).
    let run_of: Vec<usize> = runs
        .iter()
        .map(|t| {
            pivot
                .iter()
                .enumerate()
                .filter(|(_, p)| t.contains(**p))
                .map(|(i, _)| 1usize << i)
                .sum()
        })
        .collect();
    debug_assert!(
        runs.iter()
            .zip(&run_of)
            .all(|(t, &r)| design.configuration(r) == *t)
    );
    Ok(Detected { design, run_of })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn letters(k: usize) -> Vec<String> {
        (0..k)
            .map(|j| char::from(b'A' + j as u8).to_string())
            .collect()
    }

    fn runs_of(d: &FractionalDesign) -> Vec<Term> {
        (0..d.runs()).map(|r| d.configuration(r)).collect()
    }

    fn detect(k: usize, runs: &[Term]) -> Result<Detected, NotRegular> {
        detect_fraction(letters(k), runs)
    }

    #[test]
    fn finds_the_generators_of_known_fractions() {
        for (k, gens) in [
            (4, vec!["D = A*B*C"]),
            (4, vec!["D = -A*B*C"]),
            (5, vec!["D = A*B", "E = -A*C"]),
            (7, vec!["D = A*B", "E = A*C", "F = B*C", "G = A*B*C"]),
            (3, vec![]),
        ] {
            let d = match FractionalDesign::new(letters(k), &gens, false) {
                Ok(d) => d,
                Err(e) => panic!("{e}"),
            };
            // Rows in reverse order, twice: still the same design.
            let mut rows = runs_of(&d);
            rows.reverse();
            rows.extend(rows.clone());
            let found = match detect(k, &rows) {
                Ok(f) => f,
                Err(e) => panic!("{gens:?}: {e:?}"),
            };
            assert_eq!(
                found.design.defining_relation(),
                d.defining_relation(),
                "{gens:?}"
            );
            assert_eq!(found.design.generators(), d.generators());
            for (row, &r) in rows.iter().zip(&found.run_of) {
                assert_eq!(found.design.configuration(r), *row);
            }
        }
    }

    #[test]
    fn base_factors_are_the_first_independent_ones() {
        // A = B*C written as the generated factor A: the detected design
        // uses A, B as base and C = A*B, the same fraction.
        let d = match FractionalDesign::new(letters(3), &["A = B*C"], false) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        let found = match detect(3, &runs_of(&d)) {
            Ok(f) => f,
            Err(e) => panic!("{e:?}"),
        };
        assert_eq!(found.design.base_factors(), [0, 1]);
        assert_eq!(found.design.defining_relation_text(), "I = A*B*C");
    }

    #[test]
    fn refuses_what_is_not_a_regular_fraction() {
        let t = Term::from_mask;
        // 3 of the 4 runs of a 2^2.
        assert_eq!(
            detect(2, &[t(0b11), t(0b10), t(0b01)]).unwrap_err(),
            NotRegular::MissingFromFull { missing: t(0) }
        );
        // Three runs of the half fraction I = ABC: the fourth is missing.
        assert_eq!(
            detect(3, &[t(0b000), t(0b011), t(0b101)]).unwrap_err(),
            NotRegular::MissingFromFraction {
                runs: 4,
                present: 3,
                missing: t(0b110)
            }
        );
        // Five runs of a 2^3 span all of it.
        assert_eq!(
            detect(3, &[0b000, 0b011, 0b101, 0b110, 0b111].map(t)).unwrap_err(),
            NotRegular::MissingFromFull { missing: t(0b001) }
        );
        // C constant; B identical to A; C opposite to B.
        assert_eq!(
            detect(3, &[t(0b100), t(0b101), t(0b110), t(0b111)]).unwrap_err(),
            NotRegular::Constant { factor: 2 }
        );
        assert_eq!(
            detect(3, &[t(0b000), t(0b011), t(0b100), t(0b111)]).unwrap_err(),
            NotRegular::Identical {
                a: 0,
                b: 1,
                opposite: false
            }
        );
        assert_eq!(
            detect(3, &[t(0b100), t(0b010), t(0b101), t(0b011)]).unwrap_err(),
            NotRegular::Identical {
                a: 1,
                b: 2,
                opposite: true
            }
        );
        assert_eq!(detect(3, &[]).unwrap_err(), NotRegular::Empty);
    }
}
