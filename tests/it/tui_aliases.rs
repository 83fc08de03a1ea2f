//! A fraction's estimates name their alias sets where the effects are (the
//! Pareto, main-effects and interaction panes, not only the analysis
//! view), and the Pareto pane ranks by |t|, |effect| or % of the total sum
//! of squares (`P`).

use crossterm::event::KeyCode;
use deltatol::analysis::{Analysis, AnalysisOptions, FactorialData, ParetoKind, analyze};
use deltatol::study::Statistic;
use deltatol::study::design::DesignSettings;
use deltatol::tui::app::App;

use crate::support::tui::{
    app_with_results, app_with_snapshot, key, pane_lines, pane_words, screen, snapshot, study,
};

/// 5 factors in 8 runs (resolution III): every main effect is aliased with
/// two-factor interactions.
fn fraction_app() -> App {
    let mut s = study(5);
    s.design = Some(DesignSettings {
        runs: Some(8),
        ..Default::default()
    });
    assert_eq!(s.configurations(), 8);
    let mut snap = snapshot(&s, 2000, 4, 4);
    snap.analysis = deltatol::mc::analyze::analyze_table(&s, &snap.table, Statistic::Std).unwrap();
    app_with_snapshot(s, snap)
}

fn analysis(app: &App) -> Analysis {
    app.session.analysis().unwrap().0[app.response_index()].clone()
}

/// `term + a + b` as the analysis lists the estimate's alias set.
fn named(a: &Analysis, term: &str) -> String {
    let e = a.effects.iter().find(|e| e.term == term).unwrap();
    std::iter::once(term.to_string())
        .chain(e.aliases.iter().cloned())
        .collect::<Vec<_>>()
        .join(" + ")
}

#[test]
fn a_fraction_is_labelled_by_its_runs_and_the_analysis_view_lists_aliases() {
    // run 0 has the generated factors at the levels their generators give,
    // so it is not the Yates `(1)`
    let mut app = fraction_app();
    let labels = app.session.study.labels();
    assert_ne!(labels[0], "(1)", "{labels:?}");
    let text = screen(&app, 120, 40);
    assert!(text.contains(&format!(" {} ", labels[0])), "{text}");
    app.update(key(KeyCode::Char('A')));
    let text = screen(&app, 120, 60);
    // each estimate with the rest of its alias set
    assert!(text.contains("+ l2*r1 + l3*r2"), "{text}");
}

#[test]
fn the_pareto_and_main_effects_name_each_estimates_alias_set() {
    let app = fraction_app();
    let a = analysis(&app);
    let aliased: Vec<&str> = a
        .main_effects
        .iter()
        .map(|m| m.factor.as_str())
        .filter(|f| {
            a.effects
                .iter()
                .any(|e| e.term == *f && !e.aliases.is_empty())
        })
        .collect();
    assert!(!aliased.is_empty(), "a resolution III fraction");
    let text = screen(&app, 160, 48);
    let pareto = pane_words(&text, "Pareto").join(" ");
    let effects = pane_words(&text, "Main effects").join(" ");
    assert!(
        pareto.contains("a + b = aliased: one estimate of their sum"),
        "the legend says what + means: {pareto}"
    );
    for f in &aliased {
        let name = named(&a, f);
        assert!(
            pareto.contains(&name),
            "{name:?} in the Pareto pane: {pareto}"
        );
        assert!(
            effects.contains(&name),
            "{name:?} in the main effects: {effects}"
        );
    }
}

#[test]
fn the_interaction_table_names_each_pairs_alias_set() {
    let mut app = fraction_app();
    app.update(key(KeyCode::Char('i')));
    let a = analysis(&app);
    let text = screen(&app, 160, 48);
    let words = pane_words(&text, "Interactions").join(" ");
    let mut seen = 0;
    for i in &a.interactions {
        let term = format!("{}*{}", i.a, i.b);
        let Some(e) = a.effects.iter().find(|e| e.term == term) else {
            continue;
        };
        if e.aliases.is_empty() {
            continue;
        }
        let want = format!("{}×{} + {}", i.a, i.b, e.aliases[0]);
        assert!(words.contains(&want), "{want:?} in {words}");
        seen += 1;
    }
    assert!(
        seen > 0,
        "some pair is aliased in a resolution III fraction"
    );
}

#[test]
fn a_full_design_shows_no_alias_sets() {
    let app = app_with_results(study(3), 4, 4);
    let text = screen(&app, 160, 48);
    for pane in ["Pareto", "Main effects"] {
        let words = pane_words(&text, pane).join(" ");
        assert!(!words.contains(" + "), "{pane}: {words}");
        assert!(!words.contains("aliased"), "{pane}: {words}");
    }
}

/// The bars of the Pareto pane, from the top: (term, value). Below the
/// legend, a bar line ends in its value; the term is its first word after
/// the significance mark.
fn bars(app: &App) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for line in pane_lines(&screen(app, 160, 48), "Pareto") {
        let legend = ["=", "error:", "no reference", "of the", "of "];
        if legend.iter().any(|w| line.contains(w)) {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().filter(|w| *w != "●").collect();
        if let (Some(term), Some(Ok(value))) = (words.first(), words.last().map(|v| v.parse())) {
            out.push((term.to_string(), value));
        }
    }
    out
}

/// The bars drawn are `want`'s terms in order with their values (as drawn:
/// to 4 significant digits).
fn same_bars(got: &[(String, f64)], want: &[(String, f64)]) {
    assert_eq!(got.len(), want.len(), "{got:?} against {want:?}");
    for ((gt, gv), (wt, wv)) in got.iter().zip(want) {
        assert_eq!(gt, wt, "{got:?} against {want:?}");
        assert!(
            (gv - wv).abs() <= 1e-3 * wv.abs().max(1e-9),
            "{gt}: {gv} against {wv}"
        );
    }
}

/// `P` with the analysis of a replicated design (|t| against t crit) and of
/// an unreplicated one (|effect| against Lenth's ME).
#[test]
fn p_ranks_the_pareto_by_t_effect_and_percent() {
    for replicates in [2, 1] {
        p_ranks(replicates);
    }
}

/// y = 3·a + 2·b + a·c + noise over `replicates` replicates, as the
/// explorer's et std.
fn p_ranks(replicates: usize) {
    let s = study(3);
    let y = (0..8usize)
        .map(|c| {
            let x = |j: usize| if c >> j & 1 == 1 { 1.0 } else { -1.0 };
            (0..replicates)
                .map(|r| {
                    10.0 + 3.0 * x(0)
                        + 2.0 * x(1)
                        + x(0) * x(2)
                        + 0.1 * ((c * 7 + r * 3) % 5) as f64
                })
                .collect()
        })
        .collect();
    let data = FactorialData {
        factors: s.factors.iter().map(|f| f.name.clone()).collect(),
        y,
        blocked: false,
    };
    // unreplicated and nothing pooled: no error term, so Lenth's ME
    let options = AnalysisOptions {
        pool_order: if replicates > 1 { 3 } else { 4 },
        alpha: 0.05,
    };
    let mut real = analyze(&data, &options).unwrap();
    real.statistic = "std".into();
    let mut snap = snapshot(&s, 200, 4, 4);
    snap.analysis = vec![real; snap.analysis.len()];
    let mut app = app_with_snapshot(s, snap);
    let a = analysis(&app);
    assert_eq!(
        a.pareto.kind == ParetoKind::Standardized,
        replicates > 1,
        "{:?}",
        a.pareto.kind
    );
    let title = |app: &App| {
        let text = screen(app, 160, 48);
        text.lines()
            .find(|l| l.contains("Pareto:"))
            .unwrap()
            .to_string()
    };
    let standardized = a.pareto.kind == ParetoKind::Standardized;
    let first = if standardized { "|t|" } else { "|effect|" };
    assert!(title(&app).contains(first), "{}", title(&app));
    let by_analysis = bars(&app);
    assert_eq!(
        by_analysis.len(),
        a.pareto.bars.len().min(by_analysis.len())
    );
    assert_eq!(by_analysis[0].0, a.pareto.bars[0].term);

    let effect = |term: &str| a.effects.iter().find(|e| e.term == term).unwrap();
    let sorted_by = |f: &dyn Fn(&str) -> f64| {
        let mut terms: Vec<(String, f64)> = a
            .pareto
            .bars
            .iter()
            .map(|b| (b.term.clone(), f(&b.term)))
            .collect();
        terms.sort_by(|x, y| y.1.total_cmp(&x.1));
        terms
    };
    if standardized {
        app.update(key(KeyCode::Char('P')));
        assert!(title(&app).contains("|effect|"), "{}", title(&app));
        let want = sorted_by(&|t| effect(t).effect.abs());
        let got = bars(&app);
        same_bars(&got, &want);
        let text = screen(&app, 160, 48);
        let se = effect(&want[0].0).se.unwrap();
        let reference = a.pareto.reference.unwrap() * se;
        let legend = pane_words(&text, "Pareto").join(" ");
        assert!(
            legend.contains(&format!(
                "t crit × se {}",
                deltatol::report::number::sig(reference)
            )),
            "the reference in effect units: {legend}"
        );
    }
    app.update(key(KeyCode::Char('P')));
    assert!(title(&app).contains("% of SS"), "{}", title(&app));
    let want = sorted_by(&|t| effect(t).percent);
    let got = bars(&app);
    same_bars(&got, &want);
    let legend = pane_words(&screen(&app, 160, 48), "Pareto").join(" ");
    assert!(legend.contains("no reference line"), "{legend}");
    let (_, message) = app.message.as_ref().unwrap();
    assert!(
        message.contains("% of the total sum of squares"),
        "{message}"
    );
    // and back
    app.update(key(KeyCode::Char('P')));
    assert!(title(&app).contains(first), "{}", title(&app));
    assert_eq!(bars(&app), by_analysis);
}
