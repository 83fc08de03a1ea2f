//! The built-in catalogue of minimum-aberration (MA) regular 2^(k−p)
//! designs, 4 to 128 runs, up to 20 factors, and the selection by run count
//! (`runs = 32`) or by resolution (`resolution = 4`).
//!
//! # Source and checks
//! The generators up to 16 factors in 128 runs, and all of 8–64 runs, are
//! those of the first entry (`k-p.1`) of R's FrF2 catalogue `catlg`
//! (Grömping; MA designs of Chen, Sun & Wu 1993 and Xu 2009), as listed in
//! the project's `designs/minimum-aberration.md`; letters skip `I` as FrF2
//! does. The 128-run designs for 17–20 factors are not in that list; they
//! were found by a search in this crate (`verify::search_128_runs`, run
//! with `--ignored`): 1500 random resolution-IV starts and the extension of
//! the next smaller design, each improved by one-column changes, the best
//! then checked against every design two columns away. The same search
//! finds the published minimum-aberration patterns of all 64-run designs of
//! 13–20 factors and 128-run designs of 12–16 again. They are resolution IV
//! and the least aberration found (A4 = 15, 20, 27, 36), but not proven
//! minimum aberration; 17, 19 and 20 factors were reached from most starts,
//! 18 only from the extension of 17 and 1 random start in 1500.
//!
//! Every entry is tested (see `verify`): its resolution and word-length
//! pattern by brute force on the ±1 design matrix; its resolution is the
//! largest any design of that size reaches, and no smaller run count
//! reaches it; minimum aberration against an exhaustive search of all
//! designs where that is cheap (every 8- and 16-run design, 32 runs up to 10
//! factors, 64 runs up to 9, 128 runs up to 9) and against every design one
//! column away for all others. All entries of the reference list passed
//! those checks as published.

use super::MAX_RUN_BITS;
use super::error::DesignError;
use super::fraction::{FractionalDesign, Generator};
use super::term::Term;

/// Factor letters of the catalogue (FrF2 skips `I`).
pub const LETTERS: &str = "ABCDEFGHJKLMNOPQRSTU";

/// One catalogue design: `factors` factors in 2^`run_bits` runs, the
/// generated factors (letters from `run_bits` on) as products of the base
/// letters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry {
    pub run_bits: u32,
    pub factors: usize,
    /// The resolution claimed by the source (tested).
    pub resolution: u32,
    pub generators: &'static [&'static str],
}

impl Entry {
    pub const fn runs(&self) -> u64 {
        1 << self.run_bits
    }

    /// The generators as factor indices: generated factor `run_bits + i` is
    /// the product of the letters of `generators[i]`.
    pub fn typed_generators(&self) -> Vec<Generator> {
        self.generators
            .iter()
            .enumerate()
            .map(|(i, word)| Generator {
                factor: self.run_bits as usize + i,
                product: word
                    .chars()
                    .filter_map(|c| LETTERS.find(c))
                    .fold(Term::IDENTITY, |t, j| t * Term::factor(j)),
                negative: false,
            })
            .collect()
    }

    /// The design with these factor names (base factors first, in order).
    pub fn design(&self, names: Vec<String>) -> Result<FractionalDesign, DesignError> {
        FractionalDesign::from_generators(names, self.typed_generators(), false)
    }
}

const fn e(
    run_bits: u32,
    factors: usize,
    resolution: u32,
    generators: &'static [&'static str],
) -> Entry {
    Entry {
        run_bits,
        factors,
        resolution,
        generators,
    }
}

/// Largest factor count the catalogue holds for a run count above 16.
pub const MAX_CATALOGUE_FACTORS: usize = 20;

/// The catalogue, by run count then factor count.
pub static CATALOGUE: &[Entry] = &[
    // 4 runs
    e(2, 3, 3, &["AB"]),
    // 8 runs
    e(3, 4, 4, &["ABC"]),
    e(3, 5, 3, &["AB", "AC"]),
    e(3, 6, 3, &["AB", "AC", "BC"]),
    e(3, 7, 3, &["AB", "AC", "BC", "ABC"]),
    // 16 runs
    e(4, 5, 5, &["ABCD"]),
    e(4, 6, 4, &["ABC", "ABD"]),
    e(4, 7, 4, &["ABC", "ABD", "ACD"]),
    e(4, 8, 4, &["ABC", "ABD", "ACD", "BCD"]),
    e(4, 9, 3, &["AB", "AC", "AD", "BCD", "ABCD"]),
    e(4, 10, 3, &["AB", "AC", "BC", "AD", "BCD", "ABCD"]),
    e(4, 11, 3, &["AB", "AC", "BC", "AD", "BD", "ACD", "BCD"]),
    e(
        4,
        12,
        3,
        &["AB", "AC", "BC", "AD", "BD", "ACD", "BCD", "ABCD"],
    ),
    e(
        4,
        13,
        3,
        &["AB", "AC", "BC", "ABC", "AD", "BD", "ABD", "CD", "ACD"],
    ),
    e(
        4,
        14,
        3,
        &[
            "AB", "AC", "BC", "ABC", "AD", "BD", "ABD", "CD", "ACD", "BCD",
        ],
    ),
    e(
        4,
        15,
        3,
        &[
            "AB", "AC", "BC", "ABC", "AD", "BD", "ABD", "CD", "ACD", "BCD", "ABCD",
        ],
    ),
    // 32 runs
    e(5, 6, 6, &["ABCDE"]),
    e(5, 7, 4, &["ABC", "ABDE"]),
    e(5, 8, 4, &["ABC", "ABD", "ACDE"]),
    e(5, 9, 4, &["ABC", "ABD", "ABE", "ACDE"]),
    e(5, 10, 4, &["ABC", "ABD", "ABE", "ACDE", "BCDE"]),
    e(5, 11, 4, &["ABC", "ABD", "ACD", "ABE", "ACE", "ADE"]),
    e(5, 12, 4, &["ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "ADE"]),
    e(
        5,
        13,
        4,
        &["ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "BCE", "ADE"],
    ),
    e(
        5,
        14,
        4,
        &[
            "ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "BCE", "ADE", "BDE",
        ],
    ),
    e(
        5,
        15,
        4,
        &[
            "ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "BCE", "ADE", "BDE", "CDE",
        ],
    ),
    e(
        5,
        16,
        4,
        &[
            "ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "BCE", "ADE", "BDE", "CDE", "ABCDE",
        ],
    ),
    e(
        5,
        17,
        3,
        &[
            "AB", "AC", "AD", "BCD", "ABCD", "AE", "BCE", "ABCE", "BDE", "ABDE", "CDE", "ACDE",
        ],
    ),
    e(
        5,
        18,
        3,
        &[
            "AB", "AC", "BC", "AD", "BCD", "ABCD", "AE", "BCE", "ABCE", "BDE", "ABDE", "CDE",
            "ACDE",
        ],
    ),
    e(
        5,
        19,
        3,
        &[
            "AB", "AC", "BC", "AD", "BD", "BCD", "ABCD", "AE", "BCE", "ABCE", "BDE", "ABDE", "CDE",
            "ACDE",
        ],
    ),
    e(
        5,
        20,
        3,
        &[
            "AB", "AC", "BC", "AD", "BD", "BCD", "ABCD", "AE", "BE", "BCE", "ABCE", "BDE", "ABDE",
            "CDE", "ACDE",
        ],
    ),
    // 64 runs
    e(6, 7, 7, &["ABCDEF"]),
    e(6, 8, 5, &["ABCD", "ABEF"]),
    e(6, 9, 4, &["ABC", "ABDE", "ACDF"]),
    e(6, 10, 4, &["ABC", "ABDE", "ABDF", "ACEF"]),
    e(6, 11, 4, &["ABC", "ABD", "ACDE", "ACDF", "ABEF"]),
    e(6, 12, 4, &["ABC", "ABD", "ACDE", "ACDF", "ABEF", "BCDEF"]),
    e(
        6,
        13,
        4,
        &["ABC", "ABD", "ACE", "ADE", "BCF", "BDEF", "CDEF"],
    ),
    e(
        6,
        14,
        4,
        &["ABC", "ABD", "ABE", "BCDE", "ACF", "ADF", "AEF", "CDEF"],
    ),
    e(
        6,
        15,
        4,
        &[
            "ABC", "ABD", "ABE", "BCDE", "ACF", "ADF", "AEF", "CDEF", "ABCDEF",
        ],
    ),
    e(
        6,
        16,
        4,
        &[
            "ABC", "ABD", "ACD", "ABE", "ACE", "ABF", "ACF", "ADEF", "BDEF", "CDEF",
        ],
    ),
    e(
        6,
        17,
        4,
        &[
            "ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "ABF", "ACF", "ADEF", "BDEF", "CDEF",
        ],
    ),
    e(
        6,
        18,
        4,
        &[
            "ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "BCE", "ABF", "ACF", "ADEF", "BDEF", "CDEF",
        ],
    ),
    e(
        6,
        19,
        4,
        &[
            "ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "BCE", "ABF", "ACF", "BCF", "ADEF", "BDEF",
            "CDEF",
        ],
    ),
    e(
        6,
        20,
        4,
        &[
            "ABC", "ABD", "ACD", "BCD", "ABE", "ACE", "BCE", "ABF", "ACF", "BCF", "ADEF", "BDEF",
            "CDEF", "ABCDEF",
        ],
    ),
    // 128 runs
    e(7, 8, 8, &["ABCDEFG"]),
    e(7, 9, 6, &["ABCDE", "ABCFG"]),
    e(7, 10, 5, &["ABCDE", "ABCFG", "ABDF"]),
    e(7, 11, 5, &["ABCDE", "ABCFG", "ABDF", "ACEG"]),
    e(7, 12, 4, &["ABCDE", "ABCFG", "ABDF", "ACEG", "ADEFG"]),
    e(7, 13, 4, &["ABCDE", "ABCFG", "ABDF", "ACEG", "CDF", "BCEG"]),
    e(
        7,
        14,
        4,
        &["ABCDE", "ABCFG", "ABDF", "ACEG", "BCDF", "ACDEF", "BEFG"],
    ),
    e(
        7,
        15,
        4,
        &[
            "ABCDE", "ABCFG", "ABDF", "ACEG", "BCDF", "ACDEF", "BEFG", "ABG",
        ],
    ),
    e(
        7,
        16,
        4,
        &[
            "ABCDE", "ABCFG", "ABDF", "ACEG", "CDF", "BCEG", "DEG", "ACEF", "BCDFG",
        ],
    ),
    // 128 runs, 17 to 20 factors: not in the reference list; the least
    // aberration found by `verify::search_128_runs` (see the module doc).
    // A4 = 15, 20, 27, 36.
    e(
        7,
        17,
        4,
        &[
            "ABFG", "ABEG", "ABCDE", "BCEF", "ABC", "BDF", "ABDEF", "ACDEFG", "BDEG", "ABCDFG",
        ],
    ),
    e(
        7,
        18,
        4,
        &[
            "ABFG", "ABEG", "ABCDE", "BCEF", "ABC", "BDF", "ABDEF", "ACDEFG", "BDEG", "ABCDFG",
            "BCDG",
        ],
    ),
    e(
        7,
        19,
        4,
        &[
            "ACDEF", "DEG", "BCDEFG", "ADFG", "ABCEFG", "BCD", "ACF", "BDEF", "CDFG", "ACEG",
            "ABCDG", "ABE",
        ],
    ),
    e(
        7,
        20,
        4,
        &[
            "ACDEF", "DEG", "BCDEFG", "ADFG", "ABCEFG", "BCD", "ACF", "BDEF", "CDFG", "ACEG",
            "ABCDG", "ABE", "ABFG",
        ],
    ),
];

/// The catalogue design for `factors` factors in `runs` runs, if any.
pub fn lookup(factors: usize, runs: u64) -> Option<&'static Entry> {
    CATALOGUE
        .iter()
        .find(|e| e.factors == factors && e.runs() == runs)
}

/// Fewest runs any two-level design of `factors` factors has (resolution
/// III needs runs ≥ factors + 1).
pub fn minimum_runs(factors: usize) -> u64 {
    (factors as u64 + 1).next_power_of_two()
}

/// `runs = N`: the full design when N = 2^k, else the minimum-aberration
/// catalogue design for these factors in N runs.
pub fn by_runs(names: Vec<String>, runs: u64) -> Result<FractionalDesign, DesignError> {
    let k = names.len();
    if !runs.is_power_of_two() {
        return Err(DesignError::RunsNotPowerOfTwo { runs });
    }
    let minimum = minimum_runs(k);
    if runs < minimum {
        return Err(DesignError::TooFewRuns {
            runs,
            factors: k,
            minimum,
        });
    }
    let full = 1u64.checked_shl(k as u32).unwrap_or(u64::MAX);
    if runs > full {
        return Err(DesignError::MoreThanFull {
            runs,
            factors: k,
            full,
        });
    }
    if runs == full {
        return FractionalDesign::full(names);
    }
    match lookup(k, runs) {
        Some(entry) => entry.design(names),
        None => {
            let max = CATALOGUE
                .iter()
                .filter(|e| e.runs() == runs)
                .map(|e| e.factors)
                .max();
            Err(match max {
                Some(max) => DesignError::NotInCatalogue {
                    runs,
                    factors: k,
                    max,
                },
                None => DesignError::RunsBeyondCatalogue { runs, factors: k },
            })
        }
    }
}

/// `resolution = R`: the design with the fewest runs whose resolution is at
/// least R — a catalogue design, or the full design (which has no word)
/// when no fraction can reach R (R > k). Refused when the smallest such
/// design is beyond the catalogue (more than 128 runs).
pub fn by_resolution(names: Vec<String>, resolution: u32) -> Result<FractionalDesign, DesignError> {
    let k = names.len();
    if resolution < 3 {
        return Err(DesignError::ResolutionTooLow { resolution });
    }
    let mut runs = minimum_runs(k);
    while runs <= 128 {
        if runs == 1u64 << k.min(63) {
            return FractionalDesign::full(names);
        }
        if let Some(entry) = lookup(k, runs).filter(|e| e.resolution >= resolution) {
            return entry.design(names);
        }
        runs *= 2;
    }
    // No fraction has a resolution above k: then the full design is the
    // smallest (if it is not too large).
    if resolution as usize > k && k <= MAX_RUN_BITS {
        return FractionalDesign::full(names);
    }
    Err(DesignError::ResolutionUnreachable {
        resolution,
        factors: k,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(k: usize) -> Vec<String> {
        (0..k).map(|j| format!("x{j}")).collect()
    }

    #[test]
    fn selection_by_runs() {
        let d = match by_runs(names(6), 32) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(d.defining_relation_text(), "I = x0*x1*x2*x3*x4*x5");
        assert_eq!(d.resolution(), Some(6));
        let d = match by_runs(names(4), 16) {
            Ok(d) => d,
            Err(e) => panic!("{e}"),
        };
        assert!(d.is_full());
        assert_eq!(
            by_runs(names(9), 8).unwrap_err().to_string(),
            "runs = 8 is too few for 9 factors: a two-level design of 9 factors needs at least 16 runs"
        );
        assert!(matches!(
            by_runs(names(5), 24).unwrap_err(),
            DesignError::RunsNotPowerOfTwo { runs: 24 }
        ));
        assert!(matches!(
            by_runs(names(3), 16).unwrap_err(),
            DesignError::MoreThanFull { .. }
        ));
        assert!(matches!(
            by_runs(names(21), 64).unwrap_err(),
            DesignError::NotInCatalogue { max: 20, .. }
        ));
        // no design of that many runs at all: no "up to 0 factors"
        let e = by_runs(names(20), 4096).unwrap_err();
        assert_eq!(
            e,
            DesignError::RunsBeyondCatalogue {
                runs: 4096,
                factors: 20
            }
        );
        assert!(!e.to_string().contains("up to 0"), "{e}");
    }

    #[test]
    fn selection_by_resolution() {
        let pick = |k: usize, r: u32| match by_resolution(names(k), r) {
            Ok(d) => (d.runs(), d.resolution()),
            Err(e) => panic!("k={k} R={r}: {e}"),
        };
        // The cases pyDOE gets wrong: 7 factors resolution III in 8 runs,
        // 5 to 8 factors resolution IV in 16, 6 factors resolution V in 32
        // (it is resolution VI).
        assert_eq!(pick(7, 3), (8, Some(3)));
        for k in 5..=8 {
            assert_eq!(pick(k, 4).0, 16, "k={k}");
        }
        assert_eq!(pick(6, 5), (32, Some(6)));
        assert_eq!(pick(9, 5), (128, Some(6)));
        assert_eq!(pick(11, 5), (128, Some(5)));
        assert_eq!(pick(3, 3), (4, Some(3)));
        assert_eq!(pick(4, 5), (16, None));
        assert_eq!(pick(20, 4), (64, Some(4)));
        assert!(matches!(
            by_resolution(names(12), 5).unwrap_err(),
            DesignError::ResolutionUnreachable { .. }
        ));
        assert!(matches!(
            by_resolution(names(5), 2).unwrap_err(),
            DesignError::ResolutionTooLow { .. }
        ));
    }
}
