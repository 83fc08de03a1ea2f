//! How the contrasts of the base design map to the reported terms and to
//! the factors: the identity for a full 2^k design (term index = mask),
//! and for a regular fraction one term per estimable column, named by its
//! lowest-order alias and listed in Yates order of the names.

use crate::design::{FractionalDesign, Term, treatment_label};

/// The term table of an analysis. Term index `t` runs over 1..runs (0 is
/// the grand mean); every per-term vector has `runs` entries.
#[derive(Clone, Debug)]
pub struct Layout {
    pub k: usize,
    /// log2 of the number of runs (configurations).
    pub run_bits: usize,
    /// `false` only for a full design, where every table is the identity.
    pub fraction: bool,
    /// Term `t`'s base-design column, and whether the term's ±1 column is
    /// the negative of it.
    pub column: Vec<usize>,
    pub negative: Vec<bool>,
    /// The factors of term `t`'s name (its lowest-order alias).
    pub name: Vec<Term>,
    /// Its aliases up to order 3 (signed names, `-B*C*D`); empty for a
    /// full design.
    pub aliases: Vec<Vec<String>>,
    /// Factor `j`: its column, sign, and the index of its main-effect term.
    pub factor_column: Vec<usize>,
    pub factor_negated: Vec<bool>,
    pub factor_term: Vec<usize>,
    /// The term index of each base-design column (0 for column 0).
    pub term_of_column: Vec<usize>,
    /// Per run: the set of factors at their high level (for labels).
    run_config: Vec<Term>,
}

impl Layout {
    /// The full 2^k design (k ≤ 12, checked by the caller).
    pub fn full(k: usize) -> Layout {
        let runs = 1usize << k;
        Layout {
            k,
            run_bits: k,
            fraction: false,
            column: (0..runs).collect(),
            negative: vec![false; runs],
            name: (0..runs).map(|m| Term::from_mask(m as u32)).collect(),
            aliases: vec![Vec::new(); runs],
            factor_column: (0..k).map(|j| 1 << j).collect(),
            factor_negated: vec![false; k],
            factor_term: (0..k).map(|j| 1 << j).collect(),
            term_of_column: (0..runs).collect(),
            run_config: Vec::new(),
        }
    }

    /// The terms of a regular design (also a full one: its estimable
    /// columns are then exactly the masks, with no aliases).
    pub fn of_design(design: &FractionalDesign) -> Layout {
        let k = design.k();
        let runs = design.runs();
        let names = design.factors();
        let mut layout = Layout {
            k,
            run_bits: design.run_bits(),
            fraction: true,
            column: vec![0; runs],
            negative: vec![false; runs],
            name: vec![Term::IDENTITY; runs],
            aliases: vec![Vec::new(); runs],
            factor_column: Vec::with_capacity(k),
            factor_negated: Vec::with_capacity(k),
            factor_term: vec![0; k],
            term_of_column: vec![0; runs],
            run_config: (0..runs).map(|r| design.configuration(r)).collect(),
        };
        for (i, e) in design.estimable().iter().enumerate() {
            let t = i + 1;
            layout.column[t] = e.column as usize;
            layout.negative[t] = e.negative;
            layout.term_of_column[e.column as usize] = t;
            layout.name[t] = e.name;
            layout.aliases[t] = e.aliases.iter().map(|a| a.name(names)).collect();
            if e.name.order() == 1 {
                layout.factor_term[e.name.factors().next().unwrap_or(0)] = t;
            }
        }
        for j in 0..k {
            let (c, neg) = design.factor_column(j);
            layout.factor_column.push(c as usize);
            layout.factor_negated.push(neg);
        }
        layout
    }

    pub fn runs(&self) -> usize {
        1 << self.run_bits
    }

    /// Order of term `t`'s name.
    pub fn order(&self, t: usize) -> u32 {
        self.name[t].order()
    }

    /// Treatment label of run `run`.
    pub fn label(&self, run: usize) -> String {
        let config = self.run_config.get(run).map_or(run, |t| t.mask() as usize);
        treatment_label(config, self.k)
    }

    /// Whether factor `j` is at its high level in run `run`.
    pub fn high(&self, run: usize, j: usize) -> bool {
        let lows = self.factor_column[j] & !run;
        lows.count_ones().is_multiple_of(2) != self.factor_negated[j]
    }

    /// The terms of `t`'s name with one factor removed (the hierarchy of
    /// the reduced model), as term indices; a removed factor that leaves
    /// the identity gives nothing.
    pub fn sub_terms(&self, t: usize) -> Vec<usize> {
        let name = self.name[t];
        if !self.fraction {
            return name
                .factors()
                .map(|j| t & !(1 << j))
                .filter(|&s| s != 0)
                .collect();
        }
        name.factors()
            .filter_map(|j| {
                let sub = name * Term::factor(j);
                let column = sub.factors().fold(0, |c, f| c ^ self.factor_column[f]);
                (column != 0).then(|| self.term_of_column[column])
            })
            .collect()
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
        assert_eq!(a.column, b.column);
        assert_eq!(a.negative, b.negative);
        assert_eq!(a.name, b.name);
        assert_eq!(a.factor_term, b.factor_term);
        assert_eq!(a.factor_column, b.factor_column);
        for t in 1..8 {
            assert_eq!(a.sub_terms(t), b.sub_terms(t), "term {t}");
            assert_eq!(a.label(t), b.label(t));
        }
        for r in 0..8 {
            for j in 0..3 {
                assert_eq!(a.high(r, j), r >> j & 1 == 1);
            }
        }
    }

    #[test]
    fn fraction_terms_are_named_and_ordered() {
        let names: Vec<String> = ["A", "B", "C", "D"].iter().map(|s| s.to_string()).collect();
        let d = match FractionalDesign::new(names, &["D = -A*B*C"], false) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        let l = Layout::of_design(&d);
        let shown: Vec<String> = (1..8).map(|t| l.name[t].name(d.factors())).collect();
        assert_eq!(shown, ["A", "B", "A*B", "C", "A*C", "D", "A*D"]);
        assert_eq!(l.aliases[6], ["-A*B*C"]);
        assert_eq!(l.factor_term, [1, 2, 4, 6]);
        // D's column is A*B*C, negated.
        assert_eq!((l.column[6], l.negative[6]), (7, true));
        // A*D = -B*C: sub-terms D (A removed) and A.
        assert_eq!(l.sub_terms(7), [6, 1]);
        assert_eq!(l.label(0), "d");
    }
}
