//! The plain-text report: run summary, then per response the Pareto bars
//! with the reference line, the main-effects table and the ANOVA, then the
//! checks. Meant for terminals and CI logs (UTF-8, no colour).

use std::fmt::Write;

use crate::analysis::Analysis;
use crate::analysis::ParetoKind;
use crate::mc::Snapshot;
use crate::report::number::p_value;
use crate::report::{CheckResult, evaluate_checks};

pub use super::number::sig;

/// Bars shown per Pareto chart; the rest are summarised in one line.
const PARETO_BARS: usize = 15;
const BAR_WIDTH: usize = 36;
/// Decimals of p values.
const P_DECIMALS: usize = 4;

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "—".into(), sig)
}

/// The Pareto chart as text lines.
pub fn pareto(a: &Analysis, out: &mut String) {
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
    let _ = writeln!(out, "  Pareto of {what}, {reference}; * significant");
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
        let mark = if b.significant { "*" } else { " " };
        let _ = writeln!(out, "  {:<name_w$} {bar} {}{mark}", b.term, sig(b.value));
    }
    let rest = p.bars.len().saturating_sub(PARETO_BARS);
    if rest > 0 {
        let sig_rest = p
            .bars
            .iter()
            .skip(PARETO_BARS)
            .filter(|b| b.significant)
            .count();
        let _ = writeln!(out, "  … {rest} smaller terms ({sig_rest} significant)");
    }
}

/// Main effects and ANOVA of one response.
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
        let _ = writeln!(
            out,
            "    {:<w$} {:>12} {:>12} {:>12} {:>8}",
            "factor", "low mean", "high mean", "effect", "p"
        );
        for m in &a.main_effects {
            let _ = writeln!(
                out,
                "    {:<w$} {:>12} {:>12} {:>12} {:>8}",
                m.factor,
                sig(m.low_mean),
                sig(m.high_mean),
                sig(m.effect),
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
        let shown = !is_term || main || row.p.is_some_and(|p| p < 0.05);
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
            "    ({hidden} interaction rows with p ≥ 0.05 not shown; see --json)"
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
        let _ = writeln!(
            out,
            "  {} {} {} ≤ {} {unit}: worst {} {unit} in configuration {}",
            if c.pass { "PASS" } else { "FAIL" },
            c.response,
            c.statistic,
            sig(c.limit),
            sig(c.value),
            c.config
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
    let names: Vec<&str> = study.factors.iter().map(|f| f.name.as_str()).collect();
    let _ = writeln!(
        out,
        "configurations {} (2^{k}{}{}), replicates {}, {} positions × {} samples each, common random numbers {}",
        table.configs,
        if k > 0 { ": " } else { "" },
        names.join(", "),
        mc.replicates,
        mc.positions,
        mc.samples,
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
        snapshot.samples_done,
        if snapshot.is_partial() {
            "PARTIAL: run cancelled"
        } else {
            "complete"
        },
        table.infeasible_total(),
        snapshot.elapsed.as_secs_f64(),
        snapshot.samples_per_second() / 1e6,
        snapshot.threads,
        mc.seed,
    );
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
        for c in 0..table.configs {
            let _ = writeln!(out, "  configuration {}", study.label(c));
            for (ri, r) in table.responses.iter().enumerate() {
                let s = table.summary(c, ri);
                let _ = writeln!(
                    out,
                    "    {:<12} mean {:>10}  std {:>10}  rms {:>10}  p95 {:>10}  95% interval [{}, {}] {}",
                    r.name(),
                    sig(s.mean),
                    sig(s.std),
                    sig(s.rms),
                    sig(s.p95),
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
        pareto(a, &mut out);
        analysis_tables(a, r.unit(), &mut out);
    }
    checks_section(&evaluate_checks(snapshot), &mut out);
    out
}
