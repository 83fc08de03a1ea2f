//! Property tests over mutated presets and generated CSVs (issue 16): the
//! parser, the validator, the CSV reader and the analysis never panic; an
//! input error names its file and a line or a key; an analysis of finite
//! data has no NaN where it reports a number.
//!
//! The budget is proptest's: 256 cases per property by default, set with
//! `PROPTEST_CASES` (CI runs the default; `PROPTEST_CASES=20000 cargo test
//! --release --test it fuzz::` for a long run).

use proptest::prelude::*;

use crate::support;
use support::mutate::{Mutation, NASTY, apply};

use deltatol::analysis::{self, AnalysisOptions};
use deltatol::error::Error;
use deltatol::preset;

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), 0..NASTY.len()).prop_map(|(n, v)| Mutation::Number(n, v)),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => any::<usize>().prop_map(Mutation::Truncate),
        1 => (any::<usize>(), "[\\[\\]{}=\",.#\\n a-z0-9\\\\]{1,6}")
            .prop_map(|(n, s)| Mutation::Insert(n, s)),
    ]
}

/// An input error names the file and, after it, a line (`file:L:C:` or
/// `file:L:`) or a key (in backticks).
fn assert_located(message: &str, origin: &str) {
    let rest = message
        .strip_prefix(origin)
        .unwrap_or_else(|| panic!("message does not start with {origin}: {message}"));
    let first = rest.lines().next().unwrap_or("");
    let has_line = first.starts_with(':') && first[1..].starts_with(|c: char| c.is_ascii_digit());
    let has_key = first.contains('`');
    assert!(has_line || has_key, "neither a line nor a key: {message}");
}

proptest! {
    #[test]
    fn mutated_presets_are_read_or_refused_with_a_location(
        which in 0..preset::embedded().len(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let mut text = preset::embedded()[which].1.to_string();
        for m in &mutations {
            text = apply(&text, m);
        }
        match preset::parse(&text, "fuzz.toml") {
            Ok(study) => {
                // what is accepted is valid, and validates the same again
                prop_assert!(study.validate().is_ok());
            }
            Err(Error::Input(message)) => assert_located(&message, "fuzz.toml"),
            Err(e) => prop_assert!(false, "not an input error: {e:?}"),
        }
    }
}

/// A generated CSV: factor columns (levels or near-levels), responses
/// (finite, extreme or junk cells), maybe a replicate column.
fn csv_text() -> impl Strategy<Value = String> {
    let name = prop_oneof![
        8 => "[A-Za-z][a-z0-9_]{0,3}",
        1 => Just("replicate".to_string()),
        1 => Just("Block".to_string()),
        1 => Just("a*b".to_string()),
        1 => Just("Error".to_string()),
        1 => Just("".to_string()),
    ];
    let level = prop_oneof![
        6 => prop_oneof![Just("-1"), Just("1"), Just("+1"), Just("low"), Just("HIGH")],
        1 => prop_oneof![Just("0.5"), Just("2"), Just(""), Just("x")],
    ];
    let value = prop_oneof![
        8 => (-1e3f64..1e3).prop_map(|v| format!("{v}")),
        1 => prop_oneof![
            Just("1e200".to_string()),
            Just("1e308".to_string()),
            Just("nan".to_string()),
            Just("".to_string()),
            Just("\"7\"".to_string()),
        ],
    ];
    (1usize..5, 1usize..3, 2usize..20).prop_flat_map(move |(k, r, rows)| {
        let names = prop::collection::vec(name.clone(), k + r);
        let cells = prop::collection::vec(
            (
                prop::collection::vec(level.clone(), k),
                prop::collection::vec(value.clone(), r),
            ),
            rows,
        );
        (names, cells).prop_map(move |(names, cells)| {
            let mut out = names.join(",");
            out.push('\n');
            for (levels, values) in cells {
                let mut row: Vec<&str> = levels.to_vec();
                row.extend(values.iter().map(String::as_str));
                out.push_str(&row.join(","));
                out.push('\n');
            }
            out
        })
    })
}

proptest! {
    #[test]
    fn generated_csvs_are_analysed_or_refused_with_the_file_named(text in csv_text()) {
        match analysis::parse_experiment(&text, "fuzz.csv", None) {
            Ok(experiment) => {
                let options = AnalysisOptions { pool_order: 3, alpha: 0.05 };
                for (name, data) in &experiment.responses {
                    prop_assert!(data.y.iter().flatten().all(|v| v.is_finite()));
                    match analysis::analyze_fraction(data, &experiment.design, &options) {
                        Ok(a) => {
                            prop_assert!(a.grand_mean.is_finite(), "{name}: {a:?}");
                            for e in &a.effects {
                                prop_assert!(e.effect.is_finite() && e.ss.is_finite(), "{name}: {e:?}");
                            }
                        }
                        // an analysis may refuse (e.g. too few runs), never panic
                        Err(e) => prop_assert!(!e.to_string().is_empty()),
                    }
                }
            }
            Err(Error::Input(message)) => {
                prop_assert!(message.starts_with("fuzz.csv"), "{message}");
            }
            Err(e) => prop_assert!(false, "not an input error: {e:?}"),
        }
    }
}
