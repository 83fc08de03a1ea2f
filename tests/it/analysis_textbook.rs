//! Textbook examples (Montgomery, Design and Analysis of Experiments) run
//! through the public analysis API, asserted to the printed digits.

use deltatol::analysis::{
    Analysis, AnalysisOptions, FactorialData, ParetoKind, analyze, parse_csv,
};

fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

fn options() -> AnalysisOptions {
    AnalysisOptions {
        pool_order: 3,
        alpha: 0.05,
    }
}

fn effect(a: &Analysis, term: &str) -> f64 {
    a.effects
        .iter()
        .find(|e| e.term == term)
        .map(|e| e.effect)
        .unwrap_or(f64::NAN)
}

fn row<'a>(a: &'a Analysis, source: &str) -> &'a deltatol::analysis::AnovaRow {
    a.anova
        .iter()
        .find(|r| r.source == source)
        .unwrap_or_else(|| panic!("no ANOVA row {source}"))
}

fn close(actual: f64, expected: f64, tol: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: {actual} differs from {expected} by more than {tol}"
    );
}

/// Example 6.1, plasma etch: 2^3, two replicates.
fn plasma_etch() -> FactorialData {
    FactorialData {
        factors: names(&["A", "B", "C"]),
        y: vec![
            vec![550.0, 604.0],
            vec![669.0, 650.0],
            vec![633.0, 601.0],
            vec![642.0, 635.0],
            vec![1037.0, 1052.0],
            vec![749.0, 868.0],
            vec![1075.0, 1063.0],
            vec![729.0, 860.0],
        ],
        blocked: false,
    }
}

#[test]
fn example_6_1_plasma_etch() {
    let a = analyze(&plasma_etch(), &options()).unwrap();
    let terms: Vec<&str> = a.effects.iter().map(|e| e.term.as_str()).collect();
    assert_eq!(terms, ["A", "B", "A*B", "C", "A*C", "B*C", "A*B*C"]);
    for (term, e, ss) in [
        ("A", -101.625, 41310.5625),
        ("B", 7.375, 217.5625),
        ("A*B", -24.875, 2475.0625),
        ("C", 306.125, 374850.0625),
        ("A*C", -153.625, 94402.5625),
        ("B*C", -2.125, 18.0625),
        ("A*B*C", 5.625, 126.5625),
    ] {
        close(effect(&a, term), e, 1e-9, term);
        close(row(&a, term).ss, ss, 1e-6, term);
        let eff = a.effects.iter().find(|x| x.term == term).unwrap();
        close(eff.coef, e / 2.0, 1e-9, term);
        assert!(!eff.pooled);
    }
    assert_eq!(a.error_term, "pure error (2 replicates)");
    assert_eq!(a.error_df, 8);
    let error = row(&a, "Error");
    assert_eq!(error.df, 8);
    close(error.ss, 18020.50, 1e-6, "SS_E");
    let total = row(&a, "Total");
    assert_eq!(total.df, 15);
    close(total.ss, 531420.9375, 1e-6, "SS_T");
    close(row(&a, "A").f.unwrap(), 18.34, 0.005, "F_A");
    close(row(&a, "C").f.unwrap(), 166.41, 0.005, "F_C");
    close(row(&a, "A*C").f.unwrap(), 41.91, 0.005, "F_AC");
    close(row(&a, "A").p.unwrap(), 0.0027, 0.00005, "p_A");
    assert!(row(&a, "C").p.unwrap() < 0.0001);
    close(row(&a, "A*C").p.unwrap(), 0.0002, 0.00005, "p_AC");
    close(a.grand_mean, 776.0625, 1e-9, "grand mean");

    // SE Coef = sqrt(MSE / N); t = coef / se, and t² = F for a 1-df term.
    let se = (18020.5f64 / 8.0 / 16.0).sqrt();
    let ea = &a.effects[0];
    close(ea.se.unwrap(), se, 1e-9, "se");
    close(
        ea.t.unwrap().powi(2),
        row(&a, "A").f.unwrap(),
        1e-9,
        "t² = F",
    );

    let sources: Vec<&str> = a.anova.iter().map(|r| r.source.as_str()).collect();
    assert_eq!(
        sources,
        [
            "Model",
            "Linear",
            "A",
            "B",
            "C",
            "2-Way Interactions",
            "A*B",
            "A*C",
            "B*C",
            "3-Way Interactions",
            "A*B*C",
            "Error",
            "Total"
        ]
    );
    let model = row(&a, "Model");
    assert_eq!(model.df, 7);
    close(model.ss, 531420.9375 - 18020.5, 1e-6, "SS_Model");
    close(
        row(&a, "Linear").ss,
        41310.5625 + 217.5625 + 374850.0625,
        1e-6,
        "Linear",
    );

    assert_eq!(a.pareto.kind, ParetoKind::Standardized);
    close(a.pareto.reference.unwrap(), 2.306, 0.0005, "t(0.975, 8)");
    let sig: Vec<&str> = a
        .pareto
        .bars
        .iter()
        .filter(|b| b.significant)
        .map(|b| b.term.as_str())
        .collect();
    assert_eq!(sig, ["C", "A*C", "A"]);
    assert_eq!(a.model.terms, ["A", "C", "A*C"]);
    // Fitted from the model: ȳ ± coefficients; (1) = 776.0625 + 50.8125 − 153.0625 − 76.8125.
    close(
        a.model.fitted[0],
        776.0625 + 50.8125 - 153.0625 - 76.8125,
        1e-9,
        "fitted (1)",
    );
    close(
        a.model.residuals[0][0],
        550.0 - a.model.fitted[0],
        1e-9,
        "residual",
    );

    let me = &a.main_effects[2];
    assert_eq!(me.factor, "C");
    close(me.high_mean - me.low_mean, 306.125, 1e-9, "main effect C");
    assert_eq!(me.p, row(&a, "C").p);
    let ac = a
        .interactions
        .iter()
        .find(|i| i.a == "A" && i.b == "C")
        .unwrap();
    // A low, C low: (1) and b: (550 + 604 + 633 + 601) / 4.
    close(ac.means[0][0], 597.0, 1e-9, "AC low/low");
}

#[test]
fn example_6_2_filtration_rate_lenth() {
    let y = [
        45.0, 71.0, 48.0, 65.0, 68.0, 60.0, 80.0, 65.0, 43.0, 100.0, 45.0, 104.0, 75.0, 86.0, 70.0,
        96.0,
    ];
    let data = FactorialData {
        factors: names(&["A", "B", "C", "D"]),
        y: y.iter().map(|v| vec![*v]).collect(),
        blocked: false,
    };
    let a = analyze(&data, &options()).unwrap();
    let expected = [
        ("A", 21.625),
        ("B", 3.125),
        ("A*B", 0.125),
        ("C", 9.875),
        ("A*C", -18.125),
        ("B*C", 2.375),
        ("A*B*C", 1.875),
        ("D", 14.625),
        ("A*D", 16.625),
        ("B*D", -0.375),
        ("A*B*D", 4.125),
        ("C*D", -1.125),
        ("A*C*D", -1.625),
        ("B*C*D", -2.625),
        ("A*B*C*D", 1.375),
    ];
    assert_eq!(a.effects.len(), 15);
    for ((term, e), got) in expected.iter().zip(&a.effects) {
        assert_eq!(got.term, *term);
        close(got.effect, *e, 1e-9, term);
        assert_eq!(got.pooled, got.order >= 3, "{term}");
    }
    close(a.lenth_pse.unwrap(), 2.625, 1e-9, "PSE");
    close(a.lenth_me.unwrap(), 2.5706 * 2.625, 0.0005, "ME");
    close(a.lenth_me.unwrap(), 6.75, 0.005, "ME printed");
    // With the 3- and 4-way interactions pooled there is an error term: the
    // Pareto shows standardized effects of the ten model terms against
    // t(0.975, 5), and its verdict is the one of the p values.
    assert_eq!(a.pareto.kind, ParetoKind::Standardized);
    close(a.pareto.reference.unwrap(), 2.5706, 1e-4, "t(0.975, 5)");
    assert_eq!(a.pareto.bars.len(), 10);
    for b in &a.pareto.bars {
        let e = a.effects.iter().find(|e| e.term == b.term).unwrap();
        assert!(!e.pooled);
        assert_eq!(b.significant, e.p.unwrap() < 0.05, "{}", b.term);
    }
    // Nothing pooled (the full model, as in Montgomery's Lenth analysis):
    // |effect| against Lenth's ME, and A, C, D, AC, AD stand out.
    let full = analyze(
        &data,
        &AnalysisOptions {
            pool_order: 5,
            ..options()
        },
    )
    .unwrap();
    assert_eq!(full.error_term, "none");
    assert_eq!(full.pareto.kind, ParetoKind::Effect);
    assert_eq!(full.pareto.reference, full.lenth_me);
    let sig: Vec<&str> = full
        .pareto
        .bars
        .iter()
        .filter(|b| b.significant)
        .map(|b| b.term.as_str())
        .collect();
    assert_eq!(sig, ["A", "A*C", "A*D", "D", "C"]);
    assert_eq!(full.pareto.bars.len(), 15);
    assert_eq!(a.error_term, "pooled interactions of order ≥ 3");
    assert_eq!(a.error_df, 5);
    // Pooled error: SS of the five 3- and 4-way terms, 4 · effect² each.
    let pooled_ss = 4.0 * (1.875f64.powi(2) + 4.125f64.powi(2) + 1.625f64.powi(2))
        + 4.0 * (2.625f64.powi(2) + 1.375f64.powi(2));
    close(row(&a, "Error").ss, pooled_ss, 1e-9, "pooled SS_E");
    assert!(a.anova.iter().all(|r| r.source != "A*B*C"));
    assert!(
        a.effects
            .iter()
            .filter(|e| e.pooled)
            .all(|e| e.t.is_none() && e.p.is_none())
    );
    assert_eq!(a.model.terms, ["A", "C", "A*C", "D", "A*D"]);
}

#[test]
fn example_7_1_blocked_chemical_process() {
    let data = FactorialData {
        factors: names(&["A", "B"]),
        y: vec![
            vec![28.0, 25.0, 27.0],
            vec![36.0, 32.0, 32.0],
            vec![18.0, 19.0, 23.0],
            vec![31.0, 30.0, 29.0],
        ],
        blocked: true,
    };
    let a = analyze(&data, &options()).unwrap();
    close(row(&a, "A").ss, 208.33, 0.005, "SS_A");
    close(row(&a, "B").ss, 75.00, 0.005, "SS_B");
    close(row(&a, "A*B").ss, 8.33, 0.005, "SS_AB");
    let blocks = row(&a, "Blocks");
    assert_eq!(blocks.df, 2);
    close(blocks.ss, 6.50, 0.005, "SS_Blocks");
    let error = row(&a, "Error");
    assert_eq!(error.df, 6);
    close(error.ss, 24.83, 0.005, "SS_E");
    let total = row(&a, "Total");
    assert_eq!(total.df, 11);
    close(total.ss, 323.00, 0.005, "SS_T");
    assert_eq!(a.error_term, "pure error (3 replicates, blocked)");
    let sources: Vec<&str> = a.anova.iter().map(|r| r.source.as_str()).collect();
    assert_eq!(
        sources,
        [
            "Model",
            "Blocks",
            "Linear",
            "A",
            "B",
            "2-Way Interactions",
            "A*B",
            "Error",
            "Total"
        ]
    );
    assert_eq!(row(&a, "Model").df, 5);
}

#[test]
fn csv_version_of_example_6_1_gives_the_same_analysis() {
    // Shuffled rows, −1/+1 coding, a replicate column, a second response.
    let csv = "\
replicate,C,A,B,etch,other
2,+1,-1,1,1063,1
1,-1,-1,-1,550,2
1,1,1,1,729,3
2,-1,1,-1,650,4
1,-1,-1,1,633,5
2,1,1,-1,868,6
1,1,-1,-1,1037,7
2,-1,-1,-1,604,8
1,-1,1,-1,669,9
2,-1,1,1,635,10
1,1,1,-1,749,11
2,1,1,1,860,12
1,-1,1,1,642,13
2,-1,-1,1,601,14
2,1,-1,-1,1052,15
1,1,-1,1,1075,16
";
    let parsed = parse_csv(csv, "etch.csv", None).unwrap();
    assert_eq!(parsed.len(), 2);
    assert_eq!(parsed[0].0, "etch");
    assert_eq!(parsed[1].0, "other");
    let data = &parsed[0].1;
    // Column order C, A, B: C is bit 0 here, so reorder with --factors.
    assert_eq!(data.factors, names(&["C", "A", "B"]));
    let order = names(&["A", "B", "C"]);
    let parsed = parse_csv(csv, "etch.csv", Some(&order)).unwrap();
    let data = &parsed[0].1;
    assert_eq!(data.factors, order);
    assert!(!data.blocked);
    let from_csv = analyze(data, &options()).unwrap();
    let direct = analyze(&plasma_etch(), &options()).unwrap();
    assert_eq!(from_csv, direct);
}
