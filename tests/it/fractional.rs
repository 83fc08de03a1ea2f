//! Regular fractional factorials: textbook examples (Montgomery, Design and
//! Analysis of Experiments, chapter 8) through the public API and the
//! binary, asserted to the printed digits; refused designs and CSVs.

use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

use deltatol::analysis::{
    Analysis, AnalysisOptions, FactorialData, analyze, analyze_fraction, parse_csv,
    parse_experiment,
};
use deltatol::design::{FractionalDesign, catalogue};

fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

fn options(pool_order: u32) -> AnalysisOptions {
    AnalysisOptions {
        pool_order,
        alpha: 0.05,
    }
}

fn design(factors: &[&str], generators: &[&str], fold: bool) -> FractionalDesign {
    FractionalDesign::new(names(factors), generators, fold).unwrap()
}

/// Observations in the design's run order, looked up by treatment label.
fn data_by_label(d: &FractionalDesign, y: &[(&str, f64)]) -> FactorialData {
    FactorialData {
        factors: d.factors().to_vec(),
        y: (0..d.runs())
            .map(|r| {
                let label = d.label(r);
                let v = y
                    .iter()
                    .find(|(l, _)| *l == label)
                    .unwrap_or_else(|| panic!("no observation for {label}"))
                    .1;
                vec![v]
            })
            .collect(),
        blocked: false,
    }
}

fn effect<'a>(a: &'a Analysis, term: &str) -> &'a deltatol::analysis::Effect {
    a.effects
        .iter()
        .find(|e| e.term == term)
        .unwrap_or_else(|| panic!("no effect {term}: {:?}", a.effects))
}

/// Printed to two decimals: within half a unit of the last digit.
fn printed(actual: f64, expected: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= 0.005 + 1e-9,
        "{what}: {actual} is not {expected} to the printed digits"
    );
}

/// Example 8.1, filtration rate: 2^(4-1), I = ABCD (D = ABC).
const FILTRATION: [(&str, f64); 8] = [
    ("(1)", 45.0),
    ("ad", 100.0),
    ("bd", 45.0),
    ("ab", 65.0),
    ("cd", 75.0),
    ("ac", 60.0),
    ("bc", 80.0),
    ("abcd", 96.0),
];

#[test]
fn montgomery_example_8_1_filtration_rate() {
    let d = design(&["A", "B", "C", "D"], &["D = A*B*C"], false);
    assert_eq!(d.defining_relation_text(), "I = A*B*C*D");
    let a = analyze_fraction(&data_by_label(&d, &FILTRATION), &d, &options(3)).unwrap();
    let terms: Vec<&str> = a.effects.iter().map(|e| e.term.as_str()).collect();
    assert_eq!(terms, ["A", "B", "A*B", "C", "A*C", "D", "A*D"]);
    for (term, value, aliases) in [
        ("A", 19.00, vec!["B*C*D"]),
        ("B", 1.50, vec!["A*C*D"]),
        ("C", 14.00, vec!["A*B*D"]),
        ("D", 16.50, vec!["A*B*C"]),
        ("A*B", -1.00, vec!["C*D"]),
        ("A*C", -18.50, vec!["B*D"]),
        ("A*D", 19.00, vec!["B*C"]),
    ] {
        let e = effect(&a, term);
        printed(e.effect, value, term);
        assert_eq!(e.aliases, aliases, "{term}");
    }
    // Main effects agree with the effects; the design's summary.
    let me: Vec<(String, f64)> = a
        .main_effects
        .iter()
        .map(|m| (m.factor.clone(), m.effect))
        .collect();
    assert_eq!(me.len(), 4);
    printed(me[3].1, 16.50, "main effect D");
    let s = d.summary();
    assert_eq!(
        (s.runs, s.resolution, s.fraction.as_str()),
        (8, Some(4), "2^(4-1)")
    );
    assert_eq!(s.defining_relation, ["A*B*C*D"]);
    // Unreplicated, nothing of order ≥ 3 to pool: Lenth's method judges.
    assert_eq!(a.error_term, "none");
    assert_eq!(a.pareto.kind, deltatol::analysis::ParetoKind::Effect);
    assert!(a.lenth_me.is_some());
    // Lenth's ME with 7 effects (df 7/3) is too wide for any of them.
    assert!(a.pareto.bars.iter().all(|b| !b.significant));
    // Textbook model ŷ = 70.75 + 9.5 A + 7 C + 8.25 D − 9.25 AC + 9.5 AD:
    // its coefficients are half the effects.
    printed(a.grand_mean, 70.75, "mean");
    printed(effect(&a, "A*C").coef, -9.25, "coef AC");
    printed(effect(&a, "D").coef, 8.25, "coef D");
}

#[test]
fn the_other_half_of_example_8_1_has_negative_aliases() {
    let d = design(&["A", "B", "C", "D"], &["D = -A*B*C"], false);
    let y: Vec<(&str, f64)> = ["d", "a", "b", "abd", "c", "acd", "bcd", "abc"]
        .iter()
        .zip([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 9.0])
        .map(|(l, v)| (*l, v))
        .collect();
    let a = analyze_fraction(&data_by_label(&d, &y), &d, &options(3)).unwrap();
    assert_eq!(effect(&a, "A").aliases, ["-B*C*D"]);
    assert_eq!(effect(&a, "A*D").aliases, ["-B*C"]);
    // D's estimate is its own contrast: mean at D high minus D low.
    let high: f64 = [1.0, 4.0, 6.0, 7.0].iter().sum::<f64>() / 4.0;
    let low: f64 = [2.0, 3.0, 5.0, 9.0].iter().sum::<f64>() / 4.0;
    assert!((effect(&a, "D").effect - (high - low)).abs() < 1e-12);
    assert_eq!(d.summary().defining_relation, ["-A*B*C*D"]);
}

#[test]
fn montgomery_example_8_1_from_a_csv_in_any_row_order() {
    let csv = "A,B,C,D,filtration\n\
        1,1,1,1,96\n-1,-1,-1,-1,45\n1,-1,-1,1,100\n-1,1,-1,1,45\n\
        1,1,-1,-1,65\n-1,-1,1,1,75\n1,-1,1,-1,60\n-1,1,1,-1,80\n";
    let exp = parse_experiment(csv, "filtration.csv", None).unwrap();
    assert_eq!(exp.design.defining_relation_text(), "I = A*B*C*D");
    assert_eq!(exp.design.generators().len(), 1);
    let (name, data) = &exp.responses[0];
    assert_eq!(name, "filtration");
    let a = analyze_fraction(data, &exp.design, &options(3)).unwrap();
    printed(effect(&a, "A*C").effect, -18.50, "AC + BD");
    printed(effect(&a, "A*D").effect, 19.00, "AD + BC");
    // The full-design reader refuses it, naming the fraction.
    let e = parse_csv(csv, "filtration.csv", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("2^(4-1) fraction, resolution IV") && e.contains("I = A*B*C*D"),
        "{e}"
    );
}

#[test]
fn montgomery_example_8_2_integrated_circuit_yield() {
    // 2^(5-1), I = ABCDE (E = ABCD), Table 8.6.
    let d = design(&["A", "B", "C", "D", "E"], &["E = A*B*C*D"], false);
    assert_eq!(d.resolution(), Some(5));
    let y = [
        ("e", 8.0),
        ("a", 9.0),
        ("b", 34.0),
        ("abe", 52.0),
        ("c", 16.0),
        ("ace", 22.0),
        ("bce", 45.0),
        ("abc", 60.0),
        ("d", 6.0),
        ("ade", 10.0),
        ("bde", 30.0),
        ("abd", 50.0),
        ("cde", 15.0),
        ("acd", 21.0),
        ("bcd", 44.0),
        ("abcde", 63.0),
    ];
    let a = analyze_fraction(&data_by_label(&d, &y), &d, &options(3)).unwrap();
    // Table 8.7, effect estimates; every 2fi is aliased with a 3fi.
    for (term, value) in [
        ("A", 11.125),
        ("B", 33.875),
        ("C", 10.875),
        ("D", -0.875),
        ("E", 0.625),
        ("A*B", 6.875),
        ("A*C", 0.375),
        ("A*D", 1.125),
        ("A*E", 1.125),
        ("B*C", 0.625),
        ("B*D", -0.125),
        ("B*E", -0.125),
        ("C*D", 0.875),
        ("C*E", 0.375),
        ("D*E", -1.375),
    ] {
        assert!((effect(&a, term).effect - value).abs() < 1e-12, "{term}");
    }
    assert_eq!(effect(&a, "A*B").aliases, ["C*D*E"]);
    assert_eq!(effect(&a, "A").aliases, Vec::<String>::new());
    // Table 8.8: sums of squares and the total.
    for (term, ss) in [
        ("A", 495.0625),
        ("B", 4590.0625),
        ("C", 473.0625),
        ("A*B", 189.0625),
    ] {
        assert!((effect(&a, term).ss - ss).abs() < 1e-9, "{term}");
    }
    let total = a.anova.iter().find(|r| r.source == "Total").unwrap();
    assert_eq!(total.df, 15);
    assert!((total.ss - 5775.4375).abs() < 1e-9);
    // The error of the textbook's reduced model: everything but A, B, C, AB.
    let error: f64 = a
        .effects
        .iter()
        .filter(|e| !["A", "B", "C", "A*B"].contains(&e.term.as_str()))
        .map(|e| e.ss)
        .sum();
    assert!((error - 28.1875).abs() < 1e-9);
}

/// Example 8.4 and its foldover, Example 8.5: eye focus time, 2^(7-4)
/// resolution III with D = AB, E = AC, F = BC, G = ABC.
const EYE_FOCUS: [f64; 8] = [85.5, 75.1, 93.2, 145.4, 83.7, 77.6, 95.0, 141.8];
const EYE_FOCUS_FOLD: [f64; 8] = [91.3, 136.7, 82.4, 73.4, 94.1, 143.8, 87.3, 71.9];
const EYE_GENERATORS: [&str; 4] = ["D = A*B", "E = A*C", "F = B*C", "G = A*B*C"];
const SEVEN: [&str; 7] = ["A", "B", "C", "D", "E", "F", "G"];

fn unreplicated(d: &FractionalDesign, y: &[f64]) -> FactorialData {
    FactorialData {
        factors: d.factors().to_vec(),
        y: y.iter().map(|v| vec![*v]).collect(),
        blocked: false,
    }
}

#[test]
fn montgomery_example_8_4_eye_focus_time() {
    let d = design(&SEVEN, &EYE_GENERATORS, false);
    assert_eq!(d.resolution(), Some(3));
    let a = analyze_fraction(&unreplicated(&d, &EYE_FOCUS), &d, &options(3)).unwrap();
    assert_eq!(a.effects.len(), 7);
    for (term, value) in [
        ("A", 20.63),
        ("B", 38.38),
        ("C", -0.28),
        ("D", 28.88),
        ("E", -0.28),
        ("F", -0.63),
        ("G", -2.43),
    ] {
        printed(effect(&a, term).effect, value, term);
    }
    // A is aliased with BD, CE, FG (and 3fi).
    let aliases = &effect(&a, "A").aliases;
    assert_eq!(&aliases[..3], ["B*D", "C*E", "F*G"]);
}

#[test]
fn montgomery_example_8_5_full_foldover() {
    // The fold alone (all signs switched), then the 16 runs together.
    let d = design(&SEVEN, &EYE_GENERATORS, true);
    assert_eq!((d.runs(), d.resolution()), (16, Some(4)));
    let mut y = EYE_FOCUS.to_vec();
    y.extend(EYE_FOCUS_FOLD);
    let a = analyze_fraction(&unreplicated(&d, &y), &d, &options(3)).unwrap();
    // Main effects, de-aliased from the 2fi: ½(ℓ + ℓ').
    for (term, value) in [
        ("A", 1.48),
        ("B", 38.05),
        ("C", -1.80),
        ("D", 29.38),
        ("E", 0.13),
        ("F", 0.50),
        ("G", 0.13),
    ] {
        printed(effect(&a, term).effect, value, term);
    }
    // ½(ℓA − ℓ'A) = BD + CE + FG = 19.15, named by its first alias.
    let bd = effect(&a, "B*D");
    printed(bd.effect, 19.15, "BD + CE + FG");
    assert_eq!(bd.aliases, ["C*E", "F*G"]);
    let s = d.summary();
    assert!(s.folded);
    assert_eq!(s.fraction, "2^(7-3)");
    assert_eq!(s.generators, EYE_GENERATORS);
}

#[test]
fn a_full_design_through_the_fraction_path_is_unchanged() {
    let f = FractionalDesign::full(names(&["A", "B", "C"])).unwrap();
    let data = FactorialData {
        factors: names(&["A", "B", "C"]),
        y: (0..8)
            .map(|c| vec![c as f64 * 1.5 + (c % 3) as f64])
            .collect(),
        blocked: false,
    };
    let a = analyze_fraction(&data, &f, &options(3)).unwrap();
    let b = analyze(&data, &options(3)).unwrap();
    assert_eq!(a, b);
    let json = serde_json::to_value(&a).unwrap();
    assert!(json.get("design").is_none());
    assert!(json["effects"][0].get("aliases").is_none());
}

#[test]
fn catalogue_designs_analyse_with_every_column_named() {
    // A 2^(9-4) from the catalogue: 31 estimates, each named by its
    // lowest-order alias; no main effect or 2fi is listed twice.
    let n: Vec<String> = (1..=9).map(|i| format!("x{i}")).collect();
    let d = catalogue::by_runs(n, 32).unwrap();
    assert_eq!(d.resolution(), Some(4));
    let y: Vec<f64> = (0..32)
        .map(|r| {
            let lv = |j: usize| f64::from(d.level(r, j));
            10.0 + 3.0 * lv(0) - 2.0 * lv(8) + 0.5 * lv(0) * lv(1) + (r % 5) as f64 * 0.01
        })
        .collect();
    let a = analyze_fraction(&unreplicated(&d, &y), &d, &options(3)).unwrap();
    assert_eq!(a.effects.len(), 31);
    let mains: Vec<&str> = a
        .effects
        .iter()
        .filter(|e| e.order == 1)
        .map(|e| e.term.as_str())
        .collect();
    assert_eq!(mains.len(), 9);
    assert!((effect(&a, "x1").effect - 6.0).abs() < 0.05);
    assert!((effect(&a, "x9").effect + 4.0).abs() < 0.05);
    assert!((effect(&a, "x1*x2").effect - 1.0).abs() < 0.05);
    let mut seen = std::collections::HashSet::new();
    for e in &a.effects {
        assert!(seen.insert(e.term.clone()), "{} twice", e.term);
        for al in &e.aliases {
            assert!(
                seen.insert(al.trim_start_matches('-').to_string()),
                "{al} twice"
            );
        }
    }
    // Resolution IV: no main effect has a 2fi alias.
    for e in a.effects.iter().filter(|e| e.order == 1) {
        assert!(
            e.aliases.iter().all(|x| x.matches('*').count() >= 2),
            "{:?}",
            e
        );
    }
}

#[test]
fn fifteen_factors_in_sixteen_runs_from_a_csv() {
    // More than the 12 factors of a full design: the saturated 2^(15-11).
    let n: Vec<String> = (1..=15).map(|i| format!("f{i}")).collect();
    let d = catalogue::by_runs(n.clone(), 16).unwrap();
    let mut csv = format!("{},y\n", n.join(","));
    for r in 0..16 {
        let lv: Vec<String> = d.levels(r).iter().map(|v| v.to_string()).collect();
        let y = 5.0 + 2.0 * f64::from(d.level(r, 14)) + 0.25 * r as f64;
        csv.push_str(&format!("{},{y}\n", lv.join(",")));
    }
    let exp = parse_experiment(&csv, "wide.csv", None).unwrap();
    assert_eq!(exp.design.runs(), 16);
    assert_eq!(exp.design.resolution(), Some(3));
    assert_eq!(exp.design.word_length_pattern()[..2], [35, 105]);
    let a = analyze_fraction(&exp.responses[0].1, &exp.design, &options(3)).unwrap();
    assert_eq!(a.effects.len(), 15);
    assert!(a.effects.iter().all(|e| e.order == 1));
    // Each main effect carries its 7 two-factor aliases.
    assert!(a.effects.iter().all(|e| {
        e.aliases
            .iter()
            .filter(|x| x.matches('*').count() == 1)
            .count()
            == 7
    }));
    assert!((effect(&a, "f15").effect - (4.0 + 0.25 * effect_of_run_index(&d, 14))).abs() < 1e-9);
}

/// The effect of y = r (the run index) on factor j's column.
fn effect_of_run_index(d: &FractionalDesign, j: usize) -> f64 {
    (0..d.runs())
        .map(|r| r as f64 * f64::from(d.level(r, j)))
        .sum::<f64>()
        / (d.runs() / 2) as f64
}

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

#[test]
fn analyze_reports_the_fraction_in_text_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("filtration.csv");
    let mut text = String::from("A,B,C,D,rate\n");
    let d = design(&["A", "B", "C", "D"], &["D = A*B*C"], false);
    for r in (0..8).rev() {
        let lv: Vec<String> = d.levels(r).iter().map(|v| v.to_string()).collect();
        let y = FILTRATION.iter().find(|(l, _)| *l == d.label(r)).unwrap().1;
        text.push_str(&format!("{},{y}\n", lv.join(",")));
    }
    std::fs::write(&csv, text).unwrap();
    let out = deltatol()
        .args(["analyze", csv.to_str().unwrap(), "--factors", "A,B,C,D"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "2^(4-1) fraction, resolution IV, 8 runs",
        "Generators: D = A*B*C",
        "Defining relation: I = A*B*C*D",
        "A*C + B*D",
        "rate: 2^(4-1) fraction, 1 replicate(s)",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?} in\n{stdout}");
    }
    let out = deltatol()
        .args([
            "analyze",
            csv.to_str().unwrap(),
            "--factors",
            "A,B,C,D",
            "--json",
            "-",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["design"]["resolution"], 4);
    assert_eq!(v["design"]["runs"], 8);
    assert_eq!(v["design"]["generators"][0], "D = A*B*C");
    assert_eq!(v["design"]["defining_relation"][0], "A*B*C*D");
    let rate = &v["analysis"]["rate"];
    // the design is written once, at the top
    assert!(rate.get("design").is_none());
    let ac = rate["effects"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["term"] == "A*C")
        .unwrap();
    assert_eq!(ac["aliases"][0], "B*D");
    assert!((ac["effect"].as_f64().unwrap() + 18.5).abs() < 1e-12);
}

#[test]
fn analyze_refuses_rows_that_are_no_regular_fraction() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("odd.csv");
    // Three runs of the half fraction I = ABC.
    std::fs::write(&csv, "A,B,C,y\n-1,-1,1,1\n1,-1,-1,2\n-1,1,-1,3\n").unwrap();
    deltatol()
        .args(["analyze", csv.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("odd.csv: the 3 factor columns (A, B, C) are neither the full 2^3 design nor a regular fraction"))
        .stderr(predicate::str::contains("configuration \"abc\" (A=+1, B=+1, C=+1) is missing"));
    // Two factors always equal.
    std::fs::write(&csv, "A,B,y\n-1,-1,1\n1,1,2\n").unwrap();
    deltatol()
        .args(["analyze", csv.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "factors \"A\" and \"B\" are equal in every row",
        ));
    // A half fraction with one run twice and the others once.
    std::fs::write(
        &csv,
        "A,B,C,y\n-1,-1,1,1\n1,-1,-1,2\n-1,1,-1,3\n1,1,1,4\n1,1,1,5\n",
    )
    .unwrap();
    deltatol()
        .args(["analyze", csv.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("appears 2 times"));
}
