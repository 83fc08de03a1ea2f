//! The plain-text report: run summary, then per response the Pareto bars
//! with the reference line, the main-effects table and the ANOVA, then the
//! checks. Meant for terminals and CI logs (UTF-8, no colour).

use std::fmt::Write;

use crate::analysis::Analysis;
use crate::analysis::ParetoKind;
use crate::checks::{CheckResult, evaluate_checks};
use crate::mc::Snapshot;
use crate::report::infeasible::{infeasible_configs, significance_withheld, withheld_reason};
use crate::report::number::p_value;
use crate::study::CheckVerdict;

pub use super::number::{sig, sig_u};

/// Bars shown per Pareto chart; the rest are summarised in one line.
const PARETO_BARS: usize = 15;
const BAR_WIDTH: usize = 36;
/// Decimals of p values.
const P_DECIMALS: usize = 4;
/// Configurations named in the infeasible warning (the worst ones).
const INFEASIBLE_LISTED: usize = 8;

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "—".into(), sig)
}

/// The Pareto chart as text lines.
pub fn pareto(a: &Analysis, out: &mut String) {
    pareto_withheld(a, None, out);
}

/// The Pareto chart as text lines; `withheld` says why no bar is marked
/// significant.
pub fn pareto_withheld(a: &Analysis, withheld: Option<&str>, out: &mut String) {
    let p = &a.pareto;
    if p.bars.is_empty() {
        return;
    }
    let what = match p.kind {
        ParetoKind::Standardized => "|t| (standardized effect)",
        ParetoKind::Effect => "|effect|",
    };
    let reference = match (p.kind, p.reference) {
        (ParetoKind::Standardized, Some(r)) => format!("reference t = {}", sig(r)),
        (_, Some(r)) => format!("reference Lenth ME = {}", sig(r)),
        _ => "no reference line".into(),
    };
    match withheld {
        Some(why) => {
            let _ = writeln!(out, "  Pareto of {what}, {reference}; {why}");
        }
        None => {
            let _ = writeln!(out, "  Pareto of {what}, {reference}; * significant");
        }
    }
    let top = p
        .bars
        .iter()
        .map(|b| b.value)
        .fold(0.0f64, f64::max)
        .max(p.reference.unwrap_or(0.0));
    let scale = if top > 0.0 {
        BAR_WIDTH as f64 / top
    } else {
        0.0
    };
    let ref_col = p
        .reference
        .map(|r| ((r * scale).round() as usize).min(BAR_WIDTH));
    let name_w = p
        .bars
        .iter()
        .take(PARETO_BARS)
        .map(|b| b.term.chars().count())
        .max()
        .unwrap_or(4)
        .max(4);
    for b in p.bars.iter().take(PARETO_BARS) {
        let len = (b.value * scale).round() as usize;
        let bar: String = (0..=BAR_WIDTH)
            .map(|i| {
                if Some(i) == ref_col {
                    '│'
                } else if i < len {
                    '█'
                } else {
                    ' '
                }
            })
            .collect();
        let mark = if b.significant && withheld.is_none() {
            "*"
        } else {
            " "
        };
        let _ = writeln!(out, "  {:<name_w$} {bar} {}{mark}", b.term, sig(b.value));
    }
    let rest = p.bars.len().saturating_sub(PARETO_BARS);
    if rest > 0 && withheld.is_some() {
        let _ = writeln!(out, "  … {rest} smaller terms");
    } else if rest > 0 {
        let sig_rest = p
            .bars
            .iter()
            .skip(PARETO_BARS)
            .filter(|b| b.significant)
            .count();
        let _ = writeln!(out, "  … {rest} smaller terms ({sig_rest} significant)");
    }
}

/// Main effects and ANOVA of one response: every group row and main
/// effect, and the interaction rows with p below the analysis's alpha.
pub fn analysis_tables(a: &Analysis, unit: &str, out: &mut String) {
    if !a.main_effects.is_empty() {
        let _ = writeln!(out, "  Main effects ({unit}):");
        let w = a
            .main_effects
            .iter()
            .map(|m| m.factor.chars().count())
            .max()
            .unwrap_or(6)
            .max(6);
        let with_u = a.effects.iter().any(|e| e.u.is_some());
        let effect_w = if with_u { 20 } else { 12 };
        let _ = writeln!(
            out,
            "    {:<w$} {:>12} {:>12} {:>effect_w$} {:>8}",
            "factor",
            "low mean",
            "high mean",
            if with_u { "effect ± u" } else { "effect" },
            "p"
        );
        for m in &a.main_effects {
            let u = a
                .effects
                .iter()
                .find(|e| e.term == m.factor)
                .and_then(|e| e.u)
                .unwrap_or(f64::NAN);
            let _ = writeln!(
                out,
                "    {:<w$} {:>12} {:>12} {:>effect_w$} {:>8}",
                m.factor,
                sig(m.low_mean),
                sig(m.high_mean),
                sig_u(m.effect, u),
                p_value(m.p, P_DECIMALS)
            );
        }
    }
    let _ = writeln!(out, "  ANOVA (error term: {}):", a.error_term);
    let w = a
        .anova
        .iter()
        .map(|r| r.source.chars().count())
        .max()
        .unwrap_or(6)
        .clamp(6, 28);
    let _ = writeln!(
        out,
        "    {:<w$} {:>5} {:>12} {:>12} {:>10} {:>8}",
        "Source", "DF", "SS", "MS", "F", "p"
    );
    let mut hidden = 0;
    for row in &a.anova {
        let is_term = !matches!(
            row.source.as_str(),
            "Model" | "Linear" | "Blocks" | "Error" | "Total"
        ) && !row.source.ends_with("Interactions");
        let main = is_term && !row.source.contains('*');
        let shown = !is_term || main || row.p.is_some_and(|p| p < a.alpha);
        if !shown {
            hidden += 1;
            continue;
        }
        let _ = writeln!(
            out,
            "    {:<w$} {:>5} {:>12} {:>12} {:>10} {:>8}",
            row.source,
            row.df,
            sig(row.ss),
            opt(row.ms),
            opt(row.f),
            p_value(row.p, P_DECIMALS)
        );
    }
    if hidden > 0 {
        let _ = writeln!(
            out,
            "    ({hidden} interaction rows with p ≥ {} not shown; see --json)",
            a.alpha
        );
    }
    if !a.model.terms.is_empty() {
        let _ = writeln!(out, "  Reduced model: {}", a.model.terms.join(" + "));
    }
}

fn checks_section(results: &[CheckResult], out: &mut String) {
    if results.is_empty() {
        return;
    }
    let _ = writeln!(out, "\nChecks (every configuration must meet the limit):");
    for c in results {
        let unit = c.response.unit();
        let found = match (c.verdict, c.verdict.reason()) {
            (CheckVerdict::NoData, Some(why)) => format!("{why} in configuration {}", c.config),
            _ => format!(
                "worst {} {unit} in configuration {}",
                sig_u(c.value, c.u),
                c.config
            ),
        };
        let _ = writeln!(
            out,
            "  {} {} {} ≤ {} {unit}: {found}",
            if c.pass() { "PASS" } else { "FAIL" },
            c.response,
            c.statistic,
            sig(c.limit),
        );
    }
}

/// The whole report of a run.
pub fn run_report(snapshot: &Snapshot, source: &str) -> String {
    let study = &snapshot.study;
    let table = &snapshot.table;
    let mc = &study.monte_carlo;
    let k = study.factors.len();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "deltatol {} — {} ({source})",
        env!("CARGO_PKG_VERSION"),
        study.name
    );
    if !study.description.is_empty() {
        let _ = writeln!(out, "{}", study.description);
    }
    let design = study.design().ok().filter(|d| !d.is_full());
    // every configuration's label, from one build of the design
    let labels = study.labels();
    let names: Vec<&str> = study.factors.iter().map(|f| f.name.as_str()).collect();
    // a calibrated study's trials are robots, each at its own targets
    let (sizes, per) = match study.calibrated() {
        Some(_) => ((mc.samples, mc.positions), ("robots", "targets")),
        None => ((mc.positions, mc.samples), ("positions", "samples")),
    };
    let _ = writeln!(
        out,
        "configurations {} (2^{k}{}{}), replicates {}, {} {} × {} {} each, common random numbers {}",
        table.configs,
        if k > 0 { ": " } else { "" },
        names.join(", "),
        mc.replicates,
        sizes.0,
        per.0,
        sizes.1,
        per.1,
        if mc.common_random_numbers {
            "on"
        } else {
            "off"
        },
    );
    if let Some(d) = &design {
        // the generators and the defining relation; the aliases of every
        // estimate are in the JSON (`aliases`) and `deltatol analyze`
        let _ = writeln!(out, "design: {}", d.headline());
        for line in d.describe().lines().take(2) {
            let _ = writeln!(out, "{line}");
        }
    }
    let _ = writeln!(
        out,
        "samples {} ({}), infeasible {}, {:.3} s, {:.1} M samples/s on {} threads, seed {}",
        snapshot.trials_done,
        if snapshot.is_partial() {
            "PARTIAL: run cancelled"
        } else {
            "complete"
        },
        table.infeasible_total(),
        snapshot.elapsed.as_secs_f64(),
        snapshot.trials_per_second() / 1e6,
        snapshot.threads,
        mc.seed,
    );
    if let Some(u) = &snapshot.until {
        let _ = writeln!(
            out,
            "until {} {}: 95 % half-width {} {unit} (configuration {}) {} the tolerance {} {unit}: {}",
            u.response,
            u.statistic,
            sig(u.half_width),
            labels[u.config],
            if u.reached { "within" } else { "above" },
            sig(u.tolerance),
            if u.reached {
                format!("reached after {} {}", snapshot.clusters_done, per.0)
            } else {
                format!("NOT reached within the cap of {} {}", sizes.0, per.0)
            },
            unit = u.response.unit()
        );
    }
    let mut infeasible = infeasible_configs(table);
    if !infeasible.is_empty() {
        // the worst first, at most a line's worth
        infeasible.sort_by(|a, b| b.fraction().total_cmp(&a.fraction()));
        let mut list: Vec<String> = infeasible
            .iter()
            .take(INFEASIBLE_LISTED)
            .map(|i| format!("{} {}", labels[i.config], i.percent()))
            .collect();
        if infeasible.len() > INFEASIBLE_LISTED {
            list.push(format!("{} more", infeasible.len() - INFEASIBLE_LISTED));
        }
        let _ = writeln!(
            out,
            "WARNING: infeasible trials (left out of the statistics) in {} of {} configurations: {}",
            infeasible.len(),
            table.configs,
            list.join(", ")
        );
    }
    let withheld = significance_withheld(table).map(|w| withheld_reason(&w, &labels[w.config]));
    if let Some(why) = &withheld {
        let _ = writeln!(out, "WARNING: {why}");
    }
    if snapshot.analysis.is_empty() {
        let _ = writeln!(
            out,
            "\nStatistics ({}):",
            if k == 0 {
                "one configuration"
            } else {
                "no analysis"
            }
        );
        for (c, label) in labels.iter().enumerate().take(table.configs) {
            let _ = writeln!(out, "  configuration {label}");
            for (ri, r) in table.responses.iter().enumerate() {
                let s = table.summary(c, ri);
                let _ = writeln!(
                    out,
                    "    {:<12} mean {:>16}  std {:>16}  rms {:>16}  p95 {:>16}  95% interval [{}, {}] {}",
                    r.name(),
                    sig_u(s.mean, s.u.mean),
                    sig_u(s.std, s.u.std),
                    sig_u(s.rms, s.u.rms),
                    sig_u(s.p95, s.u.p95),
                    sig(s.ci95.0),
                    sig(s.ci95.1),
                    r.unit()
                );
            }
        }
    }
    for (a, r) in snapshot.analysis.iter().zip(&table.responses) {
        let _ = writeln!(
            out,
            "\n{} ({}), statistic {}:",
            r.name(),
            r.unit(),
            a.statistic
        );
        pareto_withheld(a, withheld.as_deref(), &mut out);
        analysis_tables(a, r.unit(), &mut out);
    }
    super::calibration::text_section(snapshot, &mut out);
    checks_section(&evaluate_checks(snapshot), &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{AnalysisOptions, FactorialData, analyze};

    /// A replicated 2^2 whose interaction row is made p = 0.03.
    fn with_interaction_p(alpha: f64) -> Analysis {
        let data = FactorialData {
            factors: vec!["A".into(), "B".into()],
            y: vec![
                vec![10.0, 10.4],
                vec![14.0, 14.6],
                vec![11.0, 11.2],
                vec![16.0, 15.4],
            ],
            blocked: false,
        };
        let options = AnalysisOptions {
            pool_order: 3,
            alpha,
        };
        let mut a = analyze(&data, &options).unwrap();
        let row = a.anova.iter_mut().find(|r| r.source == "A*B").unwrap();
        row.p = Some(0.03);
        a
    }

    #[test]
    fn interaction_rows_are_shown_below_the_analysis_alpha() {
        let mut out = String::new();
        analysis_tables(&with_interaction_p(0.05), "um", &mut out);
        assert!(out.contains("    A*B "), "{out}");
        assert!(!out.contains("not shown"), "{out}");
        // at alpha 0.01 the same row is not significant: hidden, and said so
        let mut out = String::new();
        analysis_tables(&with_interaction_p(0.01), "um", &mut out);
        assert!(!out.contains("    A*B "), "{out}");
        assert!(
            out.contains("(1 interaction rows with p ≥ 0.01 not shown; see --json)"),
            "{out}"
        );
    }
}
