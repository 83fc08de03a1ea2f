//! A regular two-level design: the full 2^k factorial, a 2^(k−p)
//! fraction given by p generators, and optionally its full foldover.
//!
//! # Model
//! The runs are those of a full factorial in `run_bits` "base" variables,
//! in standard (Yates) order: run `r` has base variable `i` at its high
//! level iff bit `i` of `r` is set. Every factor `j` is the product of a set
//! of base variables (its *column*, a bit mask over them), possibly negated:
//! level(r, j) = ±(−1)^(number of base variables of the column at their low level in r).
//!
//! - The base factors (those no generator defines), in factor order, are the
//!   base variables 0, 1, …; a generated factor's column is the product of
//!   its generator's base factors, negated for `E = -A*B*C*D`.
//! - A full foldover appends the mirror image of every run (all levels
//!   negated). It adds one base variable, the half: run `r` and run
//!   `r + 2^(k−p)` are mirror images, and the first half is the unfolded
//!   design. Every factor's column gains that variable and its sign flips.
//!
//! A product of factors (a [`Term`]) then has the product of their columns;
//! when that is empty the term is constant over all runs, a word of the
//! defining relation, and otherwise it is aliased with every other term of
//! the same column. The data of a design are estimated by the fast
//! Walsh–Hadamard transform over the 2^run_bits base runs, one contrast per
//! non-empty column (see [`Estimable`]).

use super::alias::{Estimable, estimable};
use super::error::DesignError;
use super::relation::Relation;
use super::term::{MAX_DESIGN_FACTORS, SignedTerm, Term};
use super::{MAX_GENERATORS, MAX_RUN_BITS};

/// One generator: `factor = ±product` (the product over base factors).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Generator {
    pub factor: usize,
    pub product: Term,
    /// `E = -A*B*C*D`: the other half (the "minus" fraction).
    pub negative: bool,
}

impl Generator {
    /// The word `factor · product` this generator puts in the defining relation.
    pub fn word(self) -> SignedTerm {
        SignedTerm {
            term: Term::factor(self.factor) * self.product,
            negative: self.negative,
        }
    }

    /// `E = A*B*C*D`, or `E = -A*B*C*D`.
    pub fn text(self, names: &[String]) -> String {
        format!(
            "{} = {}{}",
            Term::factor(self.factor).name(names),
            if self.negative { "-" } else { "" },
            self.product.name(names)
        )
    }
}

/// A regular two-level design; see the module doc. Immutable: everything
/// derived (defining relation, alias structure) is computed once.
#[derive(Clone, Debug, PartialEq)]
pub struct FractionalDesign {
    names: Vec<String>,
    generators: Vec<Generator>,
    fold: bool,
    /// Base factors in factor order; base variable `i` is `base[i]`.
    base: Vec<usize>,
    run_bits: usize,
    /// Per factor: its column (mask over base variables) and sign.
    columns: Vec<u32>,
    negated: Vec<bool>,
    /// The defining relation without `I`: counted, the shortest kept.
    relation: Relation,
    estimable: Vec<Estimable>,
}

fn syntax(generator: &str, reason: &'static str) -> DesignError {
    DesignError::Syntax {
        generator: generator.to_string(),
        reason,
    }
}

fn check_names(names: &[String]) -> Result<(), DesignError> {
    if names.len() > MAX_DESIGN_FACTORS {
        return Err(DesignError::TooManyFactors {
            factors: names.len(),
        });
    }
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(DesignError::DuplicateName { name: n.clone() });
        }
    }
    Ok(())
}

/// Parses `"h = l1*l2*l3*Rp*s"` (also `E = -A*B*C*D`, with `-` or `−`)
/// against the factor names. Checks only this generator's own text.
pub fn parse_generator(text: &str, names: &[String]) -> Result<Generator, DesignError> {
    let lookup = |name: &str| {
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| DesignError::UnknownFactor {
                generator: text.to_string(),
                name: name.to_string(),
                known: names.to_vec(),
            })
    };
    let (lhs, rhs) = text
        .split_once('=')
        .ok_or_else(|| syntax(text, "expected `factor = product`, e.g. \"E = A*B*C*D\""))?;
    if rhs.contains('=') {
        return Err(syntax(text, "more than one '='"));
    }
    let lhs = lhs.trim();
    if lhs.is_empty() {
        return Err(syntax(text, "no factor before '='"));
    }
    let factor = lookup(lhs)?;
    let rhs = rhs.trim();
    let (negative, product_text) = if let Some(rest) = rhs.strip_prefix('-') {
        (true, rest)
    } else if let Some(rest) = rhs.strip_prefix('−') {
        (true, rest)
    } else if let Some(rest) = rhs.strip_prefix('+') {
        (false, rest)
    } else {
        (false, rhs)
    };
    if product_text.trim().is_empty() {
        return Err(syntax(text, "no product after '='"));
    }
    let mut product = Term::IDENTITY;
    for part in product_text.split('*') {
        let name = part.trim();
        if name.is_empty() {
            return Err(syntax(text, "an empty factor name in the product"));
        }
        let j = lookup(name)?;
        if product.contains(j) {
            return Err(DesignError::RepeatedInProduct {
                generator: text.to_string(),
                name: name.to_string(),
            });
        }
        product = product * Term::factor(j);
    }
    Ok(Generator {
        factor,
        product,
        negative,
    })
}

impl FractionalDesign {
    /// The full 2^k factorial (k ≤ 12).
    pub fn full(names: Vec<String>) -> Result<Self, DesignError> {
        Self::build(names, Vec::new(), Vec::new(), false)
    }

    /// A design from generator texts in factor names (see
    /// [`parse_generator`]); no generators gives the full factorial.
    pub fn new<S: AsRef<str>>(
        names: Vec<String>,
        generators: &[S],
        fold: bool,
    ) -> Result<Self, DesignError> {
        check_names(&names)?;
        let texts: Vec<String> = generators
            .iter()
            .map(|g| g.as_ref().trim().to_string())
            .collect();
        let parsed = texts
            .iter()
            .map(|t| parse_generator(t, &names))
            .collect::<Result<Vec<_>, _>>()?;
        Self::build(names, parsed, texts, fold)
    }

    /// A design from typed generators (factor indices).
    pub fn from_generators(
        names: Vec<String>,
        generators: Vec<Generator>,
        fold: bool,
    ) -> Result<Self, DesignError> {
        check_names(&names)?;
        let k = names.len();
        let in_range = |t: Term| k >= MAX_DESIGN_FACTORS || t.mask() >> k == 0;
        if let Some(g) = generators
            .iter()
            .find(|g| g.factor >= k || !in_range(g.product))
        {
            return Err(DesignError::FactorIndex {
                factor: g.factor,
                factors: k,
            });
        }
        let texts = generators.iter().map(|g| g.text(&names)).collect();
        Self::build(names, generators, texts, fold)
    }

    fn build(
        names: Vec<String>,
        generators: Vec<Generator>,
        texts: Vec<String>,
        fold: bool,
    ) -> Result<Self, DesignError> {
        check_names(&names)?;
        let k = names.len();
        let p = generators.len();
        // Who is generated, and the checks that need all generators.
        let mut generated_by: Vec<Option<usize>> = vec![None; k];
        for (i, g) in generators.iter().enumerate() {
            if let Some(first) = generated_by[g.factor] {
                return Err(DesignError::DefinedTwice {
                    generator: texts[i].clone(),
                    first: texts[first].clone(),
                    factor: names[g.factor].clone(),
                });
            }
            generated_by[g.factor] = Some(i);
        }
        for (i, g) in generators.iter().enumerate() {
            if g.product.is_identity() {
                return Err(syntax(&texts[i], "no product after '='"));
            }
            if let Some(j) = g.product.factors().find(|&j| generated_by[j].is_some()) {
                let by = generated_by[j].map_or_else(String::new, |b| texts[b].clone());
                return Err(DesignError::GeneratedInProduct {
                    generator: texts[i].clone(),
                    name: names[j].clone(),
                    by,
                });
            }
            let relation = if g.negative { "opposite" } else { "identical" };
            if g.product.order() == 1 {
                return Err(DesignError::IdenticalFactors {
                    generator: texts[i].clone(),
                    a: names[g.factor].clone(),
                    b: g.product.name(&names),
                    relation,
                });
            }
            if let Some(j) = generators[..i].iter().position(|h| h.product == g.product) {
                let h = generators[j];
                return Err(DesignError::IdenticalGenerated {
                    first: texts[j].clone(),
                    second: texts[i].clone(),
                    a: names[h.factor].clone(),
                    b: names[g.factor].clone(),
                    relation: if h.negative == g.negative {
                        "identical"
                    } else {
                        "opposite"
                    },
                });
            }
        }
        if p > MAX_GENERATORS {
            return Err(DesignError::TooManyGenerators { generators: p });
        }
        let base: Vec<usize> = (0..k).filter(|&j| generated_by[j].is_none()).collect();
        let run_bits = base.len() + usize::from(fold);
        if run_bits > MAX_RUN_BITS {
            return Err(DesignError::TooManyRuns {
                factors: k,
                generators: p,
                bits: run_bits,
            });
        }
        let mut columns = vec![0u32; k];
        let mut negated = vec![false; k];
        for (i, &j) in base.iter().enumerate() {
            columns[j] = 1 << i;
        }
        for g in &generators {
            columns[g.factor] = g.product.factors().fold(0, |c, j| c ^ columns[j]);
            negated[g.factor] = g.negative;
        }
        // The defining relation: counted whole, the shortest words kept.
        let gen_words: Vec<SignedTerm> = generators.iter().map(|g| g.word()).collect();
        let relation = Relation::new(&gen_words, k, fold);
        if fold {
            if generators.is_empty() {
                return Err(DesignError::FoldOfFull);
            }
            if relation.odd == 0 {
                let relation = relation.text(&names);
                return Err(DesignError::FoldRepeatsRuns { relation });
            }
            let half = 1u32 << base.len();
            for (c, n) in columns.iter_mut().zip(negated.iter_mut()) {
                *c |= half;
                *n = !*n;
            }
        }
        let estimable = estimable(&columns, &negated, run_bits);
        Ok(FractionalDesign {
            names,
            generators,
            fold,
            base,
            run_bits,
            columns,
            negated,
            relation,
            estimable,
        })
    }

    pub fn factors(&self) -> &[String] {
        &self.names
    }

    pub fn k(&self) -> usize {
        self.names.len()
    }

    /// The generators as given (for a folded design, those of the design
    /// before folding).
    pub fn generators(&self) -> &[Generator] {
        &self.generators
    }

    pub fn folded(&self) -> bool {
        self.fold
    }

    /// Base factors (not generated), in factor order.
    pub fn base_factors(&self) -> &[usize] {
        &self.base
    }

    /// log2 of the run count.
    pub fn run_bits(&self) -> usize {
        self.run_bits
    }

    pub fn runs(&self) -> usize {
        1 << self.run_bits
    }

    /// No word in the defining relation: every combination of levels appears.
    pub fn is_full(&self) -> bool {
        self.relation.words() == 0
    }

    /// The words `w` of the defining relation `I = w₁ = w₂ = …`, shortest
    /// first (ties lexicographic): all 2^p − 1 of them (2^(p−1) − 1
    /// folded), or the first [`super::LISTED_WORDS`] when there are more (see
    /// [`Self::defining_relation_words`]).
    pub fn defining_relation(&self) -> &[SignedTerm] {
        &self.relation.listed
    }

    /// How many words the defining relation has, listed or not.
    pub fn defining_relation_words(&self) -> u64 {
        self.relation.words()
    }

    /// `I = A*B*C*D = …`, or `I` for a full design (`= … (N words in all)`
    /// after the words listed, when there are more).
    pub fn defining_relation_text(&self) -> String {
        self.relation.text(&self.names)
    }

    /// Length of the shortest word; `None` for a full design (no word).
    pub fn resolution(&self) -> Option<u32> {
        let shortest = self.relation.by_length.iter().position(|&n| n > 0)?;
        u32::try_from(shortest).ok()
    }

    /// `A_3, A_4, …, A_k`: the number of words of each length from 3 on (the
    /// convention of FrF2 and Wu & Hamada; shorter words never occur).
    pub fn word_length_pattern(&self) -> Vec<u64> {
        let mut counts = self.relation.by_length.clone();
        counts.resize(self.k().max(2) + 1, 0);
        counts.split_off(3)
    }

    /// One entry per non-empty base column (runs − 1 of them), in Yates
    /// order of their names; see [`Estimable`].
    pub fn estimable(&self) -> &[Estimable] {
        &self.estimable
    }

    /// Per factor: its column over the base variables and whether it is negated.
    pub fn factor_column(&self, j: usize) -> (u32, bool) {
        (self.columns[j], self.negated[j])
    }

    /// The column and sign of a product of factors (empty column: a word).
    pub fn term_column(&self, term: Term) -> (u32, bool) {
        term.factors().fold((0, false), |(c, n), j| {
            (c ^ self.columns[j], n != self.negated[j])
        })
    }

    /// Coded level (−1 or +1) of factor `j` in run `run`.
    pub fn level(&self, run: usize, j: usize) -> i8 {
        let lows = self.columns[j] & !(run as u32);
        if (lows.count_ones() % 2 == 1) != self.negated[j] {
            -1
        } else {
            1
        }
    }

    /// Coded levels of all factors in run `run`.
    pub fn levels(&self, run: usize) -> Vec<i8> {
        (0..self.k()).map(|j| self.level(run, j)).collect()
    }

    /// The factors at their high level in run `run` (for a full design, the
    /// run index itself).
    pub fn configuration(&self, run: usize) -> Term {
        (0..self.k())
            .filter(|&j| self.level(run, j) == 1)
            .fold(Term::IDENTITY, |t, j| t * Term::factor(j))
    }

    /// The run with the factors of `config` high and the others low, if the
    /// design has it.
    pub fn run_of(&self, config: Term) -> Option<usize> {
        let low: usize = self
            .base
            .iter()
            .enumerate()
            .filter(|(_, j)| config.contains(**j))
            .map(|(i, _)| 1usize << i)
            .sum();
        let half = 1usize << self.base.len();
        let candidates = if self.fold {
            // First half: base variables are the base levels; mirror half:
            // their opposites.
            vec![low, (!low & (half - 1)) | half]
        } else {
            vec![low]
        };
        candidates
            .into_iter()
            .find(|&r| self.configuration(r) == config)
    }

    /// Treatment label of run `run`: `(1)`, `ad`, `bd`, … (letters by
    /// factor position).
    pub fn label(&self, run: usize) -> String {
        super::treatment_label(self.configuration(run).mask() as usize, self.k())
    }

    /// `2^(7-4)`, or `2^4` for a full design.
    pub fn fraction_name(&self) -> String {
        let k = self.k();
        if self.is_full() {
            format!("2^{k}")
        } else {
            format!("2^({k}-{})", k - self.run_bits)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    fn letters(k: usize) -> Vec<String> {
        (0..k)
            .map(|j| char::from(b'A' + j as u8).to_string())
            .collect()
    }

    fn design(k: usize, gens: &[&str], fold: bool) -> FractionalDesign {
        match FractionalDesign::new(letters(k), gens, fold) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        }
    }

    fn err(k: usize, gens: &[&str], fold: bool) -> DesignError {
        match FractionalDesign::new(letters(k), gens, fold) {
            Ok(d) => panic!("accepted {}", d.defining_relation_text()),
            Err(e) => e,
        }
    }

    /// Every word is constant over the runs with its sign, and every run
    /// is distinct; brute force on the ±1 levels.
    fn check_runs(d: &FractionalDesign) {
        let mut seen = std::collections::HashSet::new();
        for r in 0..d.runs() {
            assert!(seen.insert(d.configuration(r)), "run {r} repeated");
            assert_eq!(d.run_of(d.configuration(r)), Some(r));
            for w in d.defining_relation() {
                let prod: i32 = w.term.factors().map(|j| i32::from(d.level(r, j))).product();
                assert_eq!(prod, if w.negative { -1 } else { 1 }, "{w:?} in run {r}");
            }
        }
    }

    #[test]
    fn half_fraction_2_4_1() {
        let d = design(4, &["D = A*B*C"], false);
        assert_eq!(d.runs(), 8);
        assert_eq!(d.resolution(), Some(4));
        assert_eq!(d.defining_relation_text(), "I = A*B*C*D");
        assert_eq!(d.word_length_pattern(), vec![0, 1]);
        assert_eq!(d.fraction_name(), "2^(4-1)");
        let labels: Vec<String> = (0..8).map(|r| d.label(r)).collect();
        assert_eq!(labels, ["(1)", "ad", "bd", "ab", "cd", "ac", "bc", "abcd"]);
        check_runs(&d);
        assert_eq!(d.run_of(Term::factor(0)), None);
    }

    #[test]
    fn negative_generator_selects_the_other_half() {
        let d = design(4, &["D = -A*B*C"], false);
        assert_eq!(d.defining_relation_text(), "I = -A*B*C*D");
        let labels: Vec<String> = (0..8).map(|r| d.label(r)).collect();
        assert_eq!(labels, ["d", "a", "b", "abd", "c", "acd", "bcd", "abc"]);
        check_runs(&d);
        let d = design(4, &["D = −A*B*C"], false);
        assert_eq!(d.defining_relation_text(), "I = -A*B*C*D");
    }

    #[test]
    fn quarter_fraction_relation_and_generated_factors_anywhere() {
        // Generated factors need not be the last ones.
        let n = names(&["x", "g", "y", "z", "h"]);
        let d = match FractionalDesign::new(n, &["g = x*y", " h=x * z "], false) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(d.base_factors(), [0, 2, 3]);
        assert_eq!(d.runs(), 8);
        assert_eq!(d.defining_relation_text(), "I = x*g*y = x*z*h = g*y*z*h");
        assert_eq!(d.resolution(), Some(3));
        assert_eq!(d.word_length_pattern(), vec![2, 1, 0]);
        check_runs(&d);
        assert_eq!(d.generators()[1].text(d.factors()), "h = x*z");
    }

    #[test]
    fn full_design_is_the_same_type() {
        let d = match FractionalDesign::full(letters(3)) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        assert!(d.is_full());
        assert_eq!(d.resolution(), None);
        assert_eq!(d.defining_relation_text(), "I");
        assert_eq!(d.fraction_name(), "2^3");
        for r in 0..8 {
            assert_eq!(d.configuration(r).mask() as usize, r);
            assert_eq!(d.levels(r), crate::design::levels(r, 3));
        }
        assert_eq!(d.estimable().len(), 7);
        assert!(d.estimable().iter().all(|e| e.aliases.is_empty()));
    }

    #[test]
    fn foldover_of_resolution_three_is_resolution_four() {
        let d = design(7, &["D = A*B", "E = A*C", "F = B*C", "G = A*B*C"], false);
        assert_eq!(d.resolution(), Some(3));
        assert_eq!(d.word_length_pattern(), vec![7, 7, 0, 0, 1]);
        let f = design(7, &["D = A*B", "E = A*C", "F = B*C", "G = A*B*C"], true);
        assert_eq!(f.runs(), 16);
        assert_eq!(f.resolution(), Some(4));
        // The even words of the original relation: 7 of length 4.
        assert_eq!(f.word_length_pattern(), vec![0, 7, 0, 0, 0]);
        assert_eq!(f.fraction_name(), "2^(7-3)");
        check_runs(&f);
        // The second half mirrors the first.
        for r in 0..8 {
            let a = f.levels(r);
            let b: Vec<i8> = f.levels(r + 8).iter().map(|v| -v).collect();
            assert_eq!(a, b);
            assert_eq!(f.levels(r), d.levels(r));
        }
        // Brute force: exactly 7 products of factors are constant.
        let brute = (1u32..1 << 7)
            .filter(|&m| {
                let t = Term::from_mask(m);
                let prod =
                    |r: usize| -> i32 { t.factors().map(|j| i32::from(f.level(r, j))).product() };
                (1..16).all(|r| prod(r) == prod(0))
            })
            .count();
        assert_eq!(brute, 7);
        // Folding a resolution-IV design with only even words repeats runs.
        assert!(matches!(
            err(4, &["D = A*B*C"], true),
            DesignError::FoldRepeatsRuns { .. }
        ));
        // the full design: no words to speak of
        assert_eq!(err(3, &[], true), DesignError::FoldOfFull);
        assert!(!DesignError::FoldOfFull.to_string().contains("(I)"));
        // one odd word: the foldover is the full design, and that is fine
        let f = design(3, &["C = A*B"], true);
        assert!(f.is_full() && f.runs() == 8);
    }

    #[test]
    fn bad_generators_are_refused_with_their_text() {
        let e = err(5, &["E = A*B*X"], false);
        assert_eq!(
            e.to_string(),
            "generator \"E = A*B*X\": unknown factor \"X\" (factors: A, B, C, D, E)"
        );
        let e = err(5, &["E = A"], false);
        assert_eq!(
            e.to_string(),
            "generator \"E = A\" makes E and A identical: their effects could not be told apart (resolution II)"
        );
        let e = err(5, &["E = -A"], false);
        assert!(e.to_string().contains("opposite"), "{e}");
        let e = err(6, &["E = A*B*C", "F = A*B*C"], false);
        assert_eq!(
            e.to_string(),
            "generators \"E = A*B*C\" and \"F = A*B*C\" make E and F identical: their effects could not be told apart (resolution II)"
        );
        let e = err(6, &["E = A*B", "F = A*E"], false);
        assert_eq!(
            e.to_string(),
            "generator \"F = A*E\": E is itself generated (by \"E = A*B\"); a product may only use base factors"
        );
        let e = err(5, &["E = A*B", "E = C*D"], false);
        assert_eq!(
            e.to_string(),
            "generator \"E = C*D\": E is defined again (first by \"E = A*B\")"
        );
        let e = err(5, &["E = A*A*B"], false);
        assert!(matches!(e, DesignError::RepeatedInProduct { .. }), "{e}");
        let e = err(5, &["E = E*A*B"], false);
        assert!(matches!(e, DesignError::GeneratedInProduct { .. }), "{e}");
        for bad in ["E A*B", "= A*B", "E =", "E = -", "E = A**B", "E = A = B"] {
            assert!(
                matches!(err(5, &[bad], false), DesignError::Syntax { .. }),
                "{bad}"
            );
        }
        let e = FractionalDesign::full(names(&["A", "A"])).unwrap_err();
        assert!(matches!(e, DesignError::DuplicateName { .. }));
        assert!(matches!(
            FractionalDesign::full(letters(13)).unwrap_err(),
            DesignError::TooManyRuns { .. }
        ));
        let bad = Generator {
            factor: 7,
            product: Term::from_mask(0b11),
            negative: false,
        };
        assert_eq!(
            FractionalDesign::from_generators(letters(5), vec![bad], false).unwrap_err(),
            DesignError::FactorIndex {
                factor: 7,
                factors: 5
            }
        );
        let e: crate::error::Error = err(5, &["E = A"], false).into();
        assert_eq!(e.exit_code(), crate::error::exit::INVALID_INPUT);
    }
}
