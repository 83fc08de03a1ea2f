//! The answer of `deltatol optimize` as text, as JSON (the schema of docs/REFERENCE.md
//! is [`AllocationReport`]) and as the header of the written preset.
//!
//! Everything except `seconds` and `threads` is the same for any thread
//! count. Non-finite numbers are `null`.

use std::fmt::Write;

use serde::Serialize;

use crate::optimize::model::Kind;
use crate::optimize::{Allocation, Fallback, Verdict};
use crate::report::number::{sig, sig_u};

/// The JSON of an allocation.
#[derive(Serialize)]
pub struct AllocationReport<'a> {
    pub preset: &'a str,
    pub source: &'a str,
    pub seed: u64,
    /// `found`, or `infeasible`: a check fails with every factor at its tightest.
    pub result: &'static str,
    pub total_cost: f64,
    pub factors: Vec<FactorJson<'a>>,
    pub checks: Vec<CheckJson>,
    /// The cheapest run of the factorial that passes every check (`null`: none).
    pub corner: Option<CornerJson<'a>>,
    /// Present when the search verified nothing as cheap as that run, so
    /// the answer fell back to it (and the search went on from it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fallback: Option<FallbackJson<'a>>,
    /// Monte Carlo runs made to verify candidates.
    pub verification_runs: usize,
    pub runs: Vec<RunJson<'a>>,
    pub factorial: FactorialJson,
    pub monte_carlo: MonteCarloJson,
    pub seconds: f64,
    pub threads: usize,
}

#[derive(Serialize)]
pub struct FactorJson<'a> {
    pub name: &'a str,
    pub parameter: String,
    pub unit: &'static str,
    pub half_width: f64,
    /// `IT7` for a graded factor, else `null`.
    pub grade: Option<String>,
    pub cost: f64,
    /// The search range (graded: the tightest and loosest grade in it).
    pub min: f64,
    pub max: f64,
    /// `min` or `max` when the half-width is at an end of the range.
    pub at: Option<&'static str>,
    /// Percent of each check's modelled statistic due to this factor, in
    /// check order (square models: of the statistic's square, for `std`
    /// its variance; `mean`: of the mean, signed).
    pub contributions: &'a [f64],
}

#[derive(Serialize)]
pub struct CheckJson {
    pub response: &'static str,
    pub statistic: &'static str,
    pub limit: f64,
    pub unit: &'static str,
    /// The verified value and its Monte Carlo standard uncertainty.
    pub value: f64,
    pub u: f64,
    /// value + 2u ≤ limit.
    pub pass: bool,
    /// Loosening some factor by 1 % (or one grade) would break it.
    pub binding: bool,
    /// The model's value at the answer, and the percent of it no factor
    /// explains (fixed tolerances, encoders, model error).
    pub model_value: f64,
    pub rest_percent: f64,
    pub model: ModelJson,
}

#[derive(Serialize)]
pub struct ModelJson {
    /// `square` (the statistic squared is a quadratic form) or `linear` (a mean).
    pub kind: &'static str,
    pub cross_terms: bool,
    /// Largest relative error over the factorial runs.
    pub fit_error: f64,
}

#[derive(Serialize)]
pub struct CornerJson<'a> {
    pub label: &'a str,
    pub cost: f64,
    pub half_widths: &'a [f64],
    /// (corner − total) / corner, percent.
    pub saving_percent: Option<f64>,
}

#[derive(Serialize)]
pub struct FallbackJson<'a> {
    /// The run of the factorial fallen back to.
    pub corner: &'a str,
    /// The cheapest passing point the search had verified before
    /// (`null`: none passed).
    pub searched_cost: Option<f64>,
    pub reason: String,
}

#[derive(Serialize)]
pub struct RunJson<'a> {
    pub half_widths: &'a [f64],
    pub cost: f64,
    pub pass: bool,
    /// (value + 2u) / limit per check.
    pub ratios: &'a [f64],
}

#[derive(Serialize)]
pub struct FactorialJson {
    pub runs: usize,
    pub samples: u64,
}

#[derive(Serialize)]
pub struct MonteCarloJson {
    pub positions: u32,
    pub samples: u32,
    pub replicates: u32,
}

fn kind_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Square => "square",
        Kind::Linear => "linear",
    }
}

impl<'a> AllocationReport<'a> {
    pub fn new(a: &'a Allocation, source: &'a str) -> AllocationReport<'a> {
        let mc = &a.study.monte_carlo;
        AllocationReport {
            preset: &a.study.name,
            source,
            seed: mc.seed,
            result: a.verdict.name(),
            total_cost: a.total_cost,
            factors: a
                .factors
                .iter()
                .map(|f| FactorJson {
                    name: &f.name,
                    parameter: f.param.to_string(),
                    unit: f.param.unit(),
                    half_width: f.half_width,
                    grade: f.grade.map(|g| g.to_string()),
                    cost: f.cost,
                    min: f.range.0,
                    max: f.range.1,
                    at: f.at.map(|e| e.name()),
                    contributions: &f.contributions,
                })
                .collect(),
            checks: a
                .checks
                .iter()
                .map(|c| CheckJson {
                    response: c.check.response.name(),
                    statistic: c.check.statistic.name(),
                    limit: c.check.limit,
                    unit: c.check.response.unit(),
                    value: c.value,
                    u: c.u,
                    pass: c.pass,
                    binding: c.binding,
                    model_value: c.model_value,
                    rest_percent: c.rest_percent,
                    model: ModelJson {
                        kind: kind_name(c.model.kind),
                        cross_terms: c.model.cross_terms,
                        fit_error: c.model.fit_error,
                    },
                })
                .collect(),
            corner: a.corner.as_ref().map(|c| CornerJson {
                label: &c.label,
                cost: c.cost,
                half_widths: &c.half_widths,
                saving_percent: a.saving_percent(),
            }),
            fallback: a.fallback.as_ref().map(|f| FallbackJson {
                corner: &f.corner,
                searched_cost: f.searched_cost,
                reason: fallback_reason(a, f),
            }),
            verification_runs: a.runs.len(),
            runs: a
                .runs
                .iter()
                .map(|r| RunJson {
                    half_widths: &r.half_widths,
                    cost: r.cost,
                    pass: r.pass,
                    ratios: &r.ratios,
                })
                .collect(),
            factorial: FactorialJson {
                runs: a.factorial.runs,
                samples: a.factorial.samples,
            },
            monte_carlo: MonteCarloJson {
                positions: mc.positions,
                samples: mc.samples,
                replicates: mc.replicates,
            },
            seconds: a.seconds,
            threads: a.threads,
        }
    }
}

/// `±0.0443 mm`: the number as the preset writes it when that is short
/// (rounded half-widths and grades are), else four significant digits.
pub fn half_width(x: f64, unit: &str) -> String {
    let exact = format!("{x}");
    let shown = if exact.len() <= 8 { exact } else { sig(x) };
    format!("±{shown} {unit}")
}

/// `, binding` / `, not binding` (nothing for an infeasible answer: no
/// factor can loosen there).
pub fn binding_text(a: &Allocation, c: &crate::optimize::CheckAllocation) -> &'static str {
    match (a.verdict, c.binding) {
        (Verdict::Infeasible, _) => "",
        (_, true) => ", binding",
        (_, false) => ", not binding",
    }
}

/// A check as one phrase: `et p95 ≤ 300.0 um`.
pub fn check_name(c: &crate::study::Check) -> String {
    format!(
        "{} {} ≤ {} {}",
        c.response,
        c.statistic,
        sig(c.limit),
        c.response.unit()
    )
}

/// Why the answer fell back to a run of the factorial, in one sentence.
pub fn fallback_reason(a: &Allocation, f: &Fallback) -> String {
    let searched = match f.searched_cost {
        Some(c) => format!("its cheapest passing point cost {}", sig(c)),
        None => "it verified no passing point".to_string(),
    };
    let corner = a
        .corner
        .as_ref()
        .map_or(String::new(), |c| format!(" (cost {})", sig(c.cost)));
    format!(
        "the search's models assume checked values that grow with every half-width, which these \
         do not: {searched}, while run {}{corner} of the factorial passes its verification run; \
         the answer fell back to that run and the search went on from it",
        f.corner
    )
}

/// The text report.
pub fn text(a: &Allocation, source: &str) -> String {
    let study = &a.study;
    let mc = &study.monte_carlo;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "deltatol optimize — {} ({source}), seed {}",
        study.name, mc.seed
    );
    let _ = writeln!(
        out,
        "factorial: {} runs, {} samples; {} verification run{} of {} positions × {} samples × {} replicate{}",
        a.factorial.runs,
        a.factorial.samples,
        a.runs.len(),
        if a.runs.len() == 1 { "" } else { "s" },
        mc.positions,
        mc.samples,
        mc.replicates,
        if mc.replicates == 1 { "" } else { "s" }
    );
    match a.verdict {
        Verdict::Found => {
            let _ = writeln!(out, "\nAllocation (cheapest verified half-widths):");
        }
        Verdict::Infeasible => {
            let _ = writeln!(
                out,
                "\nNO ALLOCATION: with every factor at its tightest a check still fails:"
            );
        }
    }
    let checks = &a.checks;
    let mut header = format!(
        "  {:<10} {:<18} {:>16} {:>5} {:>9}",
        "factor", "parameter", "half-width", "grade", "cost"
    );
    for i in 0..checks.len() {
        let _ = write!(header, " {:>7}", format!("%c{}", i + 1));
    }
    let _ = writeln!(out, "{header}");
    for f in &a.factors {
        let mut line = format!(
            "  {:<10} {:<18} {:>16} {:>5} {:>9}",
            f.name,
            f.param.to_string(),
            half_width(f.half_width, f.param.unit()),
            f.grade.map_or("—".to_string(), |g| g.to_string()),
            sig(f.cost)
        );
        for c in &f.contributions {
            let _ = write!(line, " {:>7}", percent(*c));
        }
        if let Some(end) = f.at {
            let _ = write!(line, "  at {}", end.name());
        }
        let _ = writeln!(out, "{line}");
    }
    let mut rest = format!(
        "  {:<10} {:<52}",
        "rest", "fixed tolerances, encoders, unexplained"
    );
    for c in checks {
        let _ = write!(rest, " {:>7}", percent(c.rest_percent));
    }
    let _ = writeln!(out, "{rest}");
    let _ = writeln!(
        out,
        "  {:<10} {:<18} {:>16} {:>5} {:>9}",
        "total",
        "",
        "",
        "",
        sig(a.total_cost)
    );
    let _ = writeln!(
        out,
        "\nChecks (pass: value + 2u within the limit, u the Monte Carlo standard uncertainty):"
    );
    for (i, c) in checks.iter().enumerate() {
        let _ = writeln!(
            out,
            "  c{} {}: {} {} — {}{}; model {} (fit within {} over the factorial)",
            i + 1,
            check_name(&c.check),
            sig_u(c.value, c.u),
            c.check.response.unit(),
            if c.pass { "pass" } else { "FAIL" },
            binding_text(a, c),
            sig(c.model_value),
            percent(c.model.fit_error * 100.0) + " %",
        );
    }
    match (&a.corner, a.saving_percent()) {
        (Some(c), saving) => {
            let _ = writeln!(
                out,
                "\nCheapest passing run of the factorial: {} at cost {}{}",
                c.label,
                sig(c.cost),
                saving.map_or(String::new(), |s| format!(
                    "; the allocation saves {s:.1} %"
                ))
            );
        }
        (None, _) => {
            let _ = writeln!(out, "\nNo run of the factorial passes every check.");
        }
    }
    if let Some(f) = &a.fallback {
        let _ = writeln!(out, "Fallback: {}.", fallback_reason(a, f));
    }
    if a.verdict == Verdict::Infeasible
        && let Some(c) = &a.corner
    {
        let _ = writeln!(
            out,
            "Run {} passed in the factorial, but not in its own verification run.",
            c.label
        );
    }
    let _ = writeln!(out, "\nVerification runs:");
    for (i, r) in a.runs.iter().enumerate() {
        let ratios: Vec<String> = r.ratios.iter().map(|x| format!("{:.4}", x)).collect();
        let _ = writeln!(
            out,
            "  {}: cost {} {} ((value + 2u) / limit: {})",
            i + 1,
            sig(r.cost),
            if r.pass { "pass" } else { "fail" },
            ratios.join(", ")
        );
    }
    out
}

fn percent(x: f64) -> String {
    if x.is_finite() {
        // a zero share off by rounding reads as 0.0, not -0.0
        format!("{:.1}", if x.abs() < 0.05 { 0.0 } else { x })
    } else {
        "—".into()
    }
}

/// The `#` header of the written preset: where it came from, date-free.
pub fn preset_header(a: &Allocation, source: &str) -> String {
    let study = &a.study;
    let mc = &study.monte_carlo;
    let mut h = format!(
        "Tolerance allocation of `{source}` (study \"{}\") by `deltatol optimize`, seed {}.\n",
        study.name, mc.seed
    );
    let parts: Vec<String> = a
        .factors
        .iter()
        .map(|f| {
            format!(
                "{} = {}{} (cost {})",
                f.name,
                half_width(f.half_width, f.param.unit()),
                f.grade.map_or(String::new(), |g| format!(" {g}")),
                sig(f.cost)
            )
        })
        .collect();
    let _ = writeln!(h, "{}", parts.join(", "));
    let _ = write!(h, "Total cost {}", sig(a.total_cost));
    if let Some(c) = &a.corner {
        let _ = write!(
            h,
            " (the cheapest passing run of the factorial, {}, costs {})",
            c.label,
            sig(c.cost)
        );
    }
    h.push_str(".\n");
    let checks: Vec<String> = a
        .checks
        .iter()
        .map(|c| {
            format!(
                "{} {} = {} {}",
                c.check.response,
                c.check.statistic,
                sig_u(c.value, c.u),
                c.check.response.unit()
            )
        })
        .collect();
    let _ = writeln!(
        h,
        "Verified by Monte Carlo ({} positions x {} samples x {} replicates, value + 2u within each limit): {}",
        mc.positions,
        mc.samples,
        mc.replicates,
        checks.join("; ")
    );
    h.push_str("Reproduce with: deltatol run <this file>");
    h
}
