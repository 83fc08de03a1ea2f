//! The report's tables as HTML: the manifest, the study (factors, design
//! and aliases, Monte Carlo sizes, calibration), the checks, a response's
//! ANOVA, and the configurations (sortable by the inline script, readable
//! without it).

use std::fmt::Write;

use super::model::{AnalysisJson, Nan, RunJson};
use super::svg::escape;
use super::{Report, unit_label};
use crate::report::map::short;
use crate::report::number::{p_value, sig, sig_u};

/// Aliases listed per effect in the design's table, at most.
const ALIASES_LISTED: usize = 6;
/// Words of the defining relation listed, at most.
const WORDS_LISTED: usize = 12;

/// A `<td>` with a number to sort by.
fn num_cell(out: &mut String, text: &str, sort: f64) {
    let key = if sort.is_finite() {
        format!("{sort}")
    } else {
        String::new()
    };
    let _ = write!(
        out,
        "<td class=\"n\" data-v=\"{key}\">{}</td>",
        escape(text)
    );
}

/// The manifest: what made this report.
pub fn manifest(r: &Report, out: &mut String) {
    let run = &r.run;
    out.push_str("<table class=\"kv\"><tbody>");
    let mut row = |k: &str, v: &str| {
        let _ = write!(out, "<tr><th>{}</th><td>{v}</td></tr>", escape(k));
    };
    row("deltatol", &escape(&r.version));
    row(
        "preset (SHA-256 of its content)",
        &format!("<code>{}</code>", escape(&r.preset_sha256)),
    );
    row("source", &escape(&run.source));
    let completion = run.completion();
    let mut state = format!("<strong>{completion}</strong>");
    if let Some(missing) = run.missing_shards.as_ref().filter(|m| !m.is_empty()) {
        let list: Vec<String> = missing.iter().map(u32::to_string).collect();
        let _ = write!(state, ": shards {} missing", list.join(", "));
    }
    if completion == "cancelled" {
        state.push_str(": the run was stopped; the numbers are those of the trials made");
    }
    row("run", &state);
    row("threads", &run.threads.to_string());
    row(
        "trials",
        &format!(
            "{} ({} infeasible)",
            group(run.samples),
            group(run.infeasible)
        ),
    );
    out.push_str("</tbody></table>");
}

/// `1234567` as `1 234 567` (thin spaces would not survive every font).
pub fn group(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// The study: description, factors and levels, design, sizes, calibration.
pub fn study(run: &RunJson, out: &mut String) {
    let mc = &run.monte_carlo;
    out.push_str("<table class=\"kv\"><tbody>");
    let mut row = |k: &str, v: String| {
        let _ = write!(out, "<tr><th>{}</th><td>{v}</td></tr>", escape(k));
    };
    row(
        "Monte Carlo",
        format!(
            "{} positions × {} samples × {} replicate{}, seed {}, common random numbers {}",
            mc.positions,
            mc.samples,
            mc.replicates,
            if mc.replicates == 1 { "" } else { "s" },
            run.seed,
            if mc.common_random_numbers {
                "on"
            } else {
                "off"
            }
        ),
    );
    let analysed = match run.analysis.values().next() {
        Some(a) => escape(&a.statistic),
        None => "none (no factors)".into(),
    };
    row("statistic analysed", analysed);
    if let Some(u) = &run.until {
        row(
            "adaptive stop",
            escape(&format!(
                "until {} {} within ±{} {}: half-width {} in {}, {}",
                u.response,
                u.statistic,
                sig(u.tolerance),
                unit_label(&u.unit),
                sig(u.half_width.nan()),
                u.config,
                if u.reached { "reached" } else { "not reached" }
            )),
        );
    }
    if let Some(c) = &run.calibration {
        row(
            "calibration",
            escape(&format!(
                "{} on {} ({} probe points, radius {} mm), probe noise σ {} mm, bias {} mm, \
                 condition number {}; {} robots × {} targets",
                c.method,
                c.pattern,
                c.probe_points.len(),
                short(c.probe_radius),
                short(c.probe_noise),
                short(c.probe_bias),
                sig(c.condition.nan()),
                c.robots,
                c.targets_per_robot
            )),
        );
    }
    row(
        "design",
        match &run.design {
            Some(d) => escape(&format!(
                "{} fraction, {} runs{}{}",
                d.fraction,
                d.runs,
                d.resolution
                    .map_or(String::new(), |r| format!(", resolution {r}")),
                if d.folded { ", folded over" } else { "" }
            )),
            None if run.factors.is_empty() => "no factors: one configuration".into(),
            None => escape(&format!(
                "full 2^{} factorial, {} configurations",
                run.factors.len(),
                run.configs.len()
            )),
        },
    );
    out.push_str("</tbody></table>");
    if run.factors.is_empty() {
        return;
    }
    out.push_str(
        "<table><thead><tr><th>letter</th><th>factor</th><th>parameter</th>\
         <th class=\"n\">low (±)</th><th class=\"n\">high (±)</th><th>unit</th>\
         <th>distribution</th></tr></thead><tbody>",
    );
    for (j, f) in run.factors.iter().enumerate() {
        let letter = char::from_u32('a' as u32 + j as u32).unwrap_or('?');
        let _ = write!(
            out,
            "<tr><td>{letter}</td><td>{}</td><td><code>{}</code></td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td>{}</td><td>{}</td></tr>",
            escape(&f.name),
            escape(&f.parameter),
            short(f.low),
            short(f.high),
            escape(&f.unit),
            escape(&f.distribution)
        );
    }
    out.push_str("</tbody></table>");
    if let Some(d) = &run.design {
        design(run, d, out);
    }
}

fn design(run: &RunJson, d: &super::model::DesignJson, out: &mut String) {
    let _ = write!(
        out,
        "<p>Generators: {}. Defining relation: I = {}{}. Word length pattern (words of \
         length 3, 4, …): {}.</p>",
        d.generators
            .iter()
            .map(|g| format!("<code>{}</code>", escape(g)))
            .collect::<Vec<_>>()
            .join(", "),
        d.defining_relation
            .iter()
            .take(WORDS_LISTED)
            .map(|w| escape(w))
            .collect::<Vec<_>>()
            .join(" = "),
        if d.defining_relation.len() > WORDS_LISTED {
            format!(" = … ({} words in all)", d.defining_relation.len())
        } else {
            String::new()
        },
        d.word_length_pattern
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    let Some(a) = run.analysis.values().next() else {
        return;
    };
    out.push_str(
        "<details open><summary>Aliases of each estimate (up to order 3; the estimate is their sum)\
         </summary><table><thead><tr><th>estimate</th><th>aliases</th></tr></thead><tbody>",
    );
    for e in a.effects.iter().filter(|e| e.order <= 2) {
        let more = e.aliases.len().saturating_sub(ALIASES_LISTED);
        let _ = write!(
            out,
            "<tr><td>{}</td><td>{}{}</td></tr>",
            escape(&e.term),
            e.aliases
                .iter()
                .take(ALIASES_LISTED)
                .map(|s| escape(s))
                .collect::<Vec<_>>()
                .join(", "),
            if more > 0 {
                format!(", … ({more} more)")
            } else {
                String::new()
            }
        );
    }
    out.push_str("</tbody></table></details>");
}

/// The checks: pass or fail, value ± u, limit, worst configuration.
pub fn checks(run: &RunJson, out: &mut String) {
    if run.checks.is_empty() {
        out.push_str("<p>The study has no checks.</p>");
        return;
    }
    out.push_str(
        "<table><thead><tr><th>check</th><th>verdict</th><th class=\"n\">worst value ± u</th>\
         <th class=\"n\">limit</th><th>worst configuration</th></tr></thead><tbody>",
    );
    for (i, c) in run.checks.iter().enumerate() {
        let unit = unit_label(&c.unit);
        let _ = write!(
            out,
            "<tr class=\"{cls}\" data-response=\"{r}\" data-statistic=\"{s}\" data-value=\"{v}\" \
             data-u=\"{u}\" data-limit=\"{l}\"><td>{n}. {r} {s} ≤ {lim} {unit}</td>\
             <td class=\"verdict\">{verdict}</td><td class=\"n\">{val} {unit}</td>\
             <td class=\"n\">{lim} {unit}</td><td>{cfg}</td></tr>",
            cls = if c.pass { "pass" } else { "fail" },
            r = escape(&c.response),
            s = escape(&c.statistic),
            v = super::svg::data(c.value.nan()),
            u = super::svg::data(c.u.nan()),
            l = super::svg::data(c.limit),
            n = i + 1,
            lim = sig(c.limit),
            verdict = if c.pass { "✓ pass" } else { "✗ FAIL" },
            val = sig_u(c.value.nan(), c.u.nan()),
            cfg = escape(&c.config),
        );
    }
    out.push_str("</tbody></table>");
}

/// A response's ANOVA table.
pub fn anova(a: &AnalysisJson, out: &mut String) {
    let _ = write!(
        out,
        "<p>Error term: {} ({} df). Lenth's PSE {}, ME {}.</p>",
        escape(&a.error_term),
        a.error_df,
        sig(a.lenth_pse.nan()),
        sig(a.lenth_me.nan())
    );
    out.push_str(
        "<table class=\"anova\"><thead><tr><th>source</th><th class=\"n\">df</th>\
         <th class=\"n\">SS</th><th class=\"n\">MS</th><th class=\"n\">F</th>\
         <th class=\"n\">p</th></tr></thead><tbody>",
    );
    for row in &a.anova {
        let group = matches!(
            row.source.as_str(),
            "Model" | "Linear" | "Blocks" | "Error" | "Total"
        ) || row.source.ends_with("Interactions");
        let _ = write!(
            out,
            "<tr{}><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
            if group { " class=\"group\"" } else { "" },
            escape(&row.source),
            row.df,
            sig(row.ss.nan()),
            sig(row.ms.nan()),
            sig(row.f.nan()),
            escape(&p_value(row.p, 4))
        );
    }
    out.push_str("</tbody></table>");
}

/// The configurations: per response the analysed statistic ± u, and the
/// checks each fails. `responses` are the columns.
pub fn configurations(run: &RunJson, responses: &[String], out: &mut String) {
    let statistic = run.statistic();
    let any_infeasible = run.configs.iter().any(|c| c.infeasible > 0);
    out.push_str("<table class=\"configs sortable\"><thead><tr><th data-sort=\"n\">#</th><th>label</th><th>levels</th>");
    if any_infeasible {
        out.push_str("<th class=\"n\" data-sort=\"n\">infeasible</th>");
    }
    for r in responses {
        let _ = write!(
            out,
            "<th class=\"n\" data-sort=\"n\">{} {} ({})</th>",
            escape(r),
            escape(statistic),
            unit_label(run.unit(r))
        );
    }
    if !run.checks.is_empty() {
        out.push_str("<th>checks</th>");
    }
    out.push_str("</tr></thead><tbody>");
    for (i, c) in run.configs.iter().enumerate() {
        let levels: String = c
            .levels
            .iter()
            .map(|&l| if l > 0 { '+' } else { '−' })
            .collect();
        let _ = write!(
            out,
            "<tr><td class=\"n\" data-v=\"{i}\">{}</td><td>{}</td><td class=\"lv\">{levels}</td>",
            i + 1,
            escape(&c.label)
        );
        if any_infeasible {
            num_cell(out, &c.infeasible.to_string(), c.infeasible as f64);
        }
        for r in responses {
            let (v, u) = c
                .stats
                .get(r)
                .map_or((f64::NAN, f64::NAN), |s| s.get(statistic));
            num_cell(out, &sig_u(v, u), v);
        }
        if !run.checks.is_empty() {
            let failed: Vec<String> = run
                .checks
                .iter()
                .enumerate()
                .filter(|(_, k)| {
                    let v = c.stats.get(&k.response).map(|s| s.get(&k.statistic).0);
                    !v.is_some_and(|v| v.is_finite() && v <= k.limit)
                })
                .map(|(n, _)| (n + 1).to_string())
                .collect();
            if failed.is_empty() {
                out.push_str("<td>pass</td>");
            } else {
                let _ = write!(out, "<td class=\"fail\">FAIL {}</td>", failed.join(","));
            }
        }
        out.push_str("</tr>");
    }
    out.push_str("</tbody></table>");
}

/// A calibrated study: per configuration the fits and the residual.
pub fn calibration(run: &RunJson, out: &mut String) {
    out.push_str(
        "<table class=\"sortable\"><thead><tr><th>label</th><th class=\"n\" data-sort=\"n\">robots</th>\
         <th class=\"n\" data-sort=\"n\">unconverged</th>\
         <th class=\"n\" data-sort=\"n\">probe residual RMS (µm)</th></tr></thead><tbody>",
    );
    for c in &run.configs {
        let Some(k) = &c.calibration else { continue };
        let _ = write!(out, "<tr><td>{}</td>", escape(&c.label));
        num_cell(out, &k.robots.to_string(), k.robots as f64);
        num_cell(out, &k.unconverged.to_string(), k.unconverged as f64);
        num_cell(
            out,
            &sig(k.probe_residual.rms.nan()),
            k.probe_residual.rms.nan(),
        );
        out.push_str("</tr>");
    }
    out.push_str("</tbody></table>");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_counts_are_grouped_by_thousands() {
        assert_eq!(group(0), "0");
        assert_eq!(group(999), "999");
        assert_eq!(group(6_400_000), "6 400 000");
        assert_eq!(group(12_345), "12 345");
    }
}
