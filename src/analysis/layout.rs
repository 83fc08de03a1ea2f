//! How the contrasts of the base design map to the reported terms and to
//! the factors: the identity for a full 2^k design (term index = mask),
//! and for a regular fraction one term per estimable column, named by its
//! lowest-order alias and listed in Yates order of the names.

use crate::design::{FractionalDesign, Term, treatment_label};

/// The term table of an analysis. Term index `t` runs over 1..runs (0 is
/// the grand mean). A full design keeps no tables (every lookup is the
/// identity), so its analysis allocates nothing extra.
#[derive(Clone, Debug)]
pub struct Layout {
    pub k: usize,
    /// log2 of the number of runs (configurations).
    pub run_bits: usize,
    /// `None` for a full design.
    fraction: Option<Tables>,
}

/// The tables of a fraction, all indexed by term index (runs entries)
/// unless noted.
#[derive(Clone, Debug)]
struct Tables {
    /// Term `t`'s base-design column, and whether the term's ±1 column is
    /// the negative of it.
    column: Vec<usize>,
    negative: Vec<bool>,
    /// The factors of term `t`'s name (its lowest-order alias).
    name: Vec<Term>,
    /// Its aliases up to order 3 (signed names, `-B*C*D`).
    aliases: Vec<Vec<String>>,
    /// Per factor: its column and the index of its main-effect term.
    factor_column: Vec<usize>,
    factor_term: Vec<usize>,
    /// The term index of each base-design column (0 for column 0).
    term_of_column: Vec<usize>,
    /// Per run: the factors at their high level (bit `j` = factor `j`).
    run_config: Vec<usize>,
}

impl Layout {
    /// The full 2^k design (k ≤ 12, checked by the caller).
    pub fn full(k: usize) -> Layout {
        Layout {
            k,
            run_bits: k,
            fraction: None,
        }
    }

    /// The terms of a regular design (for a full one, the same terms as
    /// [`Layout::full`] in another representation).
    pub fn of_design(design: &FractionalDesign) -> Layout {
        let k = design.k();
        let runs = design.runs();
        let names = design.factors();
        let mut t = Tables {
            column: vec![0; runs],
            negative: vec![false; runs],
            name: vec![Term::IDENTITY; runs],
            aliases: vec![Vec::new(); runs],
            factor_column: (0..k).map(|j| design.factor_column(j).0 as usize).collect(),
            factor_term: vec![0; k],
            term_of_column: vec![0; runs],
            run_config: (0..runs)
                .map(|r| design.configuration(r).mask() as usize)
                .collect(),
        };
        for (i, e) in design.estimable().iter().enumerate() {
            let index = i + 1;
            t.column[index] = e.column as usize;
            t.negative[index] = e.negative;
            t.term_of_column[e.column as usize] = index;
            t.name[index] = e.name;
            t.aliases[index] = e.aliases.iter().map(|a| a.name(names)).collect();
            if e.name.order() == 1 {
                t.factor_term[e.name.factors().next().unwrap_or(0)] = index;
            }
        }
        Layout {
            k,
            run_bits: design.run_bits(),
            fraction: Some(t),
        }
    }

    pub fn runs(&self) -> usize {
        1 << self.run_bits
    }

    /// Not a full design: the tables are not the identity.
    pub fn is_fraction(&self) -> bool {
        self.fraction.is_some()
    }

    /// Term `t`'s base-design column.
    pub fn column(&self, t: usize) -> usize {
        self.fraction.as_ref().map_or(t, |f| f.column[t])
    }

    /// Term `t`'s ±1 column is the negative of its base-design column.
    pub fn negative(&self, t: usize) -> bool {
        self.fraction.as_ref().is_some_and(|f| f.negative[t])
    }

    /// The factors of term `t`'s name.
    pub fn name(&self, t: usize) -> Term {
        self.fraction
            .as_ref()
            .map_or(Term::from_mask(t as u32), |f| f.name[t])
    }

    /// Order of term `t`'s name.
    pub fn order(&self, t: usize) -> u32 {
        self.name(t).order()
    }

    /// Term `t`'s other aliases up to order 3 (none in a full design).
    pub fn aliases(&self, t: usize) -> &[String] {
        self.fraction.as_ref().map_or(&[], |f| &f.aliases[t])
    }

    /// The term index of factor `j`'s main effect.
    pub fn factor_term(&self, j: usize) -> usize {
        self.fraction.as_ref().map_or(1 << j, |f| f.factor_term[j])
    }

    /// Treatment label of run `run`.
    pub fn label(&self, run: usize) -> String {
        let config = self.fraction.as_ref().map_or(run, |f| f.run_config[run]);
        treatment_label(config, self.k)
    }

    /// The factors at their high level in each run, as masks (bit `j` =
    /// factor `j`); `None` for a full design, where they are the run
    /// indices themselves.
    pub fn configurations(&self) -> Option<&[usize]> {
        self.fraction.as_ref().map(|f| f.run_config.as_slice())
    }

    /// The terms of `t`'s name with one factor removed (the hierarchy of
    /// the reduced model), as term indices; a removed factor that leaves
    /// the identity gives nothing.
    pub fn sub_terms(&self, t: usize) -> Vec<usize> {
        let name = self.name(t);
        match &self.fraction {
            None => name
                .factors()
                .map(|j| t & !(1 << j))
                .filter(|&s| s != 0)
                .collect(),
            Some(f) => name
                .factors()
                .filter_map(|j| {
                    let sub = name * Term::factor(j);
                    let column = sub.factors().fold(0, |c, i| c ^ f.factor_column[i]);
                    (column != 0).then(|| f.term_of_column[column])
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_design_through_the_design_type_is_the_identity() {
        let names: Vec<String> = ["A", "B", "C"].iter().map(|s| s.to_string()).collect();
        let d = match FractionalDesign::full(names) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        let a = Layout::of_design(&d);
        let b = Layout::full(3);
        assert!(a.is_fraction() && !b.is_fraction());
        for j in 0..3 {
            assert_eq!(a.factor_term(j), b.factor_term(j));
        }
        for t in 1..8 {
            assert_eq!(a.column(t), b.column(t));
            assert_eq!(a.negative(t), b.negative(t));
            assert_eq!(a.name(t), b.name(t));
            assert!(a.aliases(t).is_empty());
            assert_eq!(a.sub_terms(t), b.sub_terms(t), "term {t}");
            assert_eq!(a.label(t), b.label(t));
        }
        assert_eq!(a.configurations(), Some(&[0, 1, 2, 3, 4, 5, 6, 7][..]));
        assert_eq!(b.configurations(), None);
    }

    #[test]
    fn fraction_terms_are_named_and_ordered() {
        let names: Vec<String> = ["A", "B", "C", "D"].iter().map(|s| s.to_string()).collect();
        let d = match FractionalDesign::new(names, &["D = -A*B*C"], false) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        let l = Layout::of_design(&d);
        let shown: Vec<String> = (1..8).map(|t| l.name(t).name(d.factors())).collect();
        assert_eq!(shown, ["A", "B", "A*B", "C", "A*C", "D", "A*D"]);
        assert_eq!(l.aliases(6), ["-A*B*C"]);
        let mains: Vec<usize> = (0..4).map(|j| l.factor_term(j)).collect();
        assert_eq!(mains, [1, 2, 4, 6]);
        // D's column is A*B*C, negated.
        assert_eq!((l.column(6), l.negative(6)), (7, true));
        // A*D = -B*C: sub-terms D (A removed) and A.
        assert_eq!(l.sub_terms(7), [6, 1]);
        assert_eq!(l.label(0), "d");
    }
}
