//! The plain-text report: run summary, then per response the Pareto bars
//! with the reference line, the main-effects table and the ANOVA, then the
//! checks. Meant for terminals and CI logs (UTF-8, no colour).

use std::fmt::Write;

use crate::analysis::Analysis;
use crate::analysis::ParetoKind;
use crate::mc::{Snapshot, StatsTable};
use crate::report::number::p_value;
use crate::report::{CheckResult, evaluate_checks};

pub use super::number::{sig, sig_u};

/// Bars shown per Pareto chart; the rest are summarised in one line.
const PARETO_BARS: usize = 15;
const BAR_WIDTH: usize = 36;
/// Decimals of p values.
const P_DECIMALS: usize = 4;
/// Configurations named in the infeasible warning (the worst ones).
const INFEASIBLE_LISTED: usize = 8;

/// Above this fraction of infeasible trials in any configuration no effect
/// is called significant: the statistics of that configuration leave out
/// the trials that failed, so its effects are biased by an unknown amount.
pub const INFEASIBLE_LIMIT: f64 = 0.01;

/// The infeasible trials of one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Infeasible {
    pub config: usize,
    pub infeasible: u64,
    /// Trials evaluated, feasible and infeasible.
    pub trials: u64,
}

impl Infeasible {
    /// Infeasible trials of configuration `config` so far.
    pub fn of(table: &StatsTable, config: usize) -> Infeasible {
        let infeasible = table.infeasible_config(config);
        let trials = if table.responses.is_empty() {
            infeasible
        } else {
            table.samples_config(config) + infeasible
        };
        Infeasible {
            config,
            infeasible,
            trials,
        }
    }

    /// The infeasible fraction of the trials (0 before any).
    pub fn fraction(&self) -> f64 {
        if self.trials == 0 {
            0.0
        } else {
            self.infeasible as f64 / self.trials as f64
        }
    }

    /// Too many for significance (above [`INFEASIBLE_LIMIT`]).
    pub fn too_many(&self) -> bool {
        self.fraction() > INFEASIBLE_LIMIT
    }

    /// `1.2 %`, `<0.01 %`.
    pub fn percent(&self) -> String {
        percent(self.fraction())
    }
}

/// A fraction as a percentage with about two significant digits; never
/// `0 %` for a fraction above zero.
pub fn percent(fraction: f64) -> String {
    let p = 100.0 * fraction;
    if p == 0.0 {
        "0 %".into()
    } else if p < 0.01 {
        "<0.01 %".into()
    } else if p < 1.0 {
        format!("{p:.2} %")
    } else if p < 10.0 {
        format!("{p:.1} %")
    } else {
        format!("{p:.0} %")
    }
}

/// The configurations with any infeasible trial, in Yates order.
pub fn infeasible_configs(table: &StatsTable) -> Vec<Infeasible> {
    (0..table.configs)
        .map(|c| Infeasible::of(table, c))
        .filter(|i| i.infeasible > 0)
        .collect()
}

/// The configuration with the largest infeasible fraction when it is above
/// [`INFEASIBLE_LIMIT`]: then no effect is called significant.
pub fn significance_withheld(table: &StatsTable) -> Option<Infeasible> {
    infeasible_configs(table)
        .into_iter()
        .filter(Infeasible::too_many)
        .max_by(|a, b| a.fraction().total_cmp(&b.fraction()))
}

/// Why no effect is called significant, naming the worst configuration.
pub fn withheld_reason(worst: &Infeasible, label: &str) -> String {
    format!(
        "no significance drawn: configuration {label} has {} infeasible trials (above {})",
        worst.percent(),
        percent(INFEASIBLE_LIMIT)
    )
}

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
            sig_u(c.value, c.u),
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
