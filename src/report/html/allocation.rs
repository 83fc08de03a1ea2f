//! `optimize`'s answer: per check, each factor's share of the checked
//! statistic as bars; the cost of the answer against the cheapest passing
//! corner of the factorial; the checks at the answer, binding or not.

use std::fmt::Write;

use super::axis::{self, Scale};
use super::colour::{LINES, NOT_SIGNIFICANT, SIGNIFICANT};
use super::effects::WIDTH;
use super::model::{AllocationJson, Nan};
use super::svg::{Anchor, Svg, escape, fit, text_width};
use super::{Figure, unit_label};
use crate::report::number::{sig, sig_u};

/// The contribution bars of check `k` (percent of its modelled statistic).
pub fn contributions(a: &AllocationJson, k: usize) -> Option<Figure> {
    let check = a.checks.get(k)?;
    let mut rows: Vec<(String, f64)> = a
        .factors
        .iter()
        .map(|f| {
            (
                f.name.clone(),
                f.contributions.get(k).copied().flatten().nan(),
            )
        })
        .collect();
    rows.push(("rest".into(), check.rest_percent.nan()));
    let label_w = rows
        .iter()
        .map(|r| text_width(&r.0, 11.0))
        .fold(30.0, f64::max)
        .min(170.0);
    let (top, row) = (12.0, 18.0);
    let left = 12.0 + label_w + 8.0;
    let right = WIDTH - 60.0;
    let bottom = top + row * rows.len() as f64;
    let height = bottom + 46.0;
    let lo = rows
        .iter()
        .map(|r| r.1)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::min);
    let hi = rows
        .iter()
        .map(|r| r.1)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let t = axis::fitting_ticks(lo, hi, right - left, axis::TICK_SIZE);
    let x = Scale::new((t.lo, t.hi), (left, right));
    let name = format!("c{} {} {}", k + 1, check.response, check.statistic);
    let mut s = Svg::new(WIDTH, height, &format!("Contributions to {name}"));
    axis::x_axis(
        &mut s,
        &x,
        &t,
        bottom + 2.0,
        top,
        &format!("share of the modelled {} (%)", check.statistic),
    );
    for (i, (factor, v)) in rows.iter().enumerate() {
        let y = top + row * i as f64;
        let (x0, x1) = (x.at(0.0), x.at(if v.is_finite() { *v } else { 0.0 }));
        s.tag("rect")
            .num("x", x0.min(x1))
            .num("y", y + 3.0)
            .num("width", (x1 - x0).abs())
            .num("height", row - 6.0)
            .attr(
                "fill",
                if factor == "rest" {
                    NOT_SIGNIFICANT
                } else {
                    SIGNIFICANT
                },
            )
            .data_str("factor", factor)
            .data("percent", *v)
            .title("rect", &format!("{factor}: {} % of {name}", sig(*v)));
        s.text(
            (left - 6.0, y + row - 5.0),
            Anchor::End,
            11.0,
            &fit(factor, 11.0, label_w),
        );
        s.text(
            (x0.max(x1) + 4.0, y + row - 5.0),
            Anchor::Start,
            axis::TICK_SIZE,
            &format!("{} %", sig(*v)),
        );
    }
    Some(Figure::new(
        format!("allocation-c{}", k + 1),
        s.finish(),
        format!(
            "Each factor's share of check {} ({} {} ≤ {} {}) at the allocated half-widths, from \
             the check's model (for std, p95 and rms: of the statistic's square); rest: the \
             fixed tolerances, encoders and what the half-widths do not explain.",
            k + 1,
            check.response,
            check.statistic,
            sig(check.limit),
            unit_label(&check.unit)
        ),
    ))
}

/// The cost of the answer against the cheapest passing corner.
pub fn cost(a: &AllocationJson) -> Figure {
    let mut bars = vec![("allocation".to_string(), a.total_cost.nan())];
    if let Some(c) = &a.corner {
        bars.push((format!("corner {}", c.label), c.cost.nan()));
    }
    let label_w = bars
        .iter()
        .map(|b| text_width(&b.0, 11.0))
        .fold(0.0, f64::max);
    let (top, row) = (12.0, 24.0);
    let left = 12.0 + label_w + 8.0;
    let right = WIDTH - 70.0;
    let bottom = top + row * bars.len() as f64;
    let hi = bars
        .iter()
        .map(|b| b.1)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let t = axis::fitting_ticks(0.0, hi, right - left, axis::TICK_SIZE);
    let x = Scale::new((0.0, t.hi), (left, right));
    let mut s = Svg::new(WIDTH, bottom + 46.0, "Cost of the allocation");
    axis::x_axis(&mut s, &x, &t, bottom + 2.0, top, "cost");
    for (i, (name, v)) in bars.iter().enumerate() {
        let y = top + row * i as f64;
        let style = LINES[i % LINES.len()];
        s.tag("rect")
            .num("x", left)
            .num("y", y + 4.0)
            .num(
                "width",
                (x.at(if v.is_finite() { *v } else { 0.0 }) - left).max(0.0),
            )
            .num("height", row - 8.0)
            .attr("fill", style.colour)
            .data_str("bar", name)
            .data("cost", *v)
            .title("rect", &format!("{name}: cost {}", sig(*v)));
        s.text((left - 6.0, y + row - 8.0), Anchor::End, 11.0, name);
        s.text(
            (
                x.at(if v.is_finite() { *v } else { 0.0 }) + 4.0,
                y + row - 8.0,
            ),
            Anchor::Start,
            axis::TICK_SIZE,
            &sig(*v),
        );
    }
    let caption = match &a.corner {
        Some(c) => format!(
            "The allocation's total cost against the cheapest run of the factorial that passes \
             every check ({}): it saves {} %.",
            c.label,
            sig(c.saving_percent.nan())
        ),
        None => "The allocation's total cost; no run of the factorial passes every check.".into(),
    };
    Figure::new("allocation-cost".into(), s.finish(), caption)
}

/// The allocated half-widths and the checks at the answer.
pub fn tables(a: &AllocationJson, out: &mut String) {
    let _ = write!(
        out,
        "<p>Result: <strong>{}</strong>, total cost {}, {} verification run{}.</p>",
        escape(&a.result),
        sig(a.total_cost.nan()),
        a.verification_runs,
        if a.verification_runs == 1 { "" } else { "s" }
    );
    out.push_str(
        "<table><thead><tr><th>factor</th><th>parameter</th><th class=\"n\">half-width</th>\
         <th>grade</th><th class=\"n\">cost</th><th>at</th></tr></thead><tbody>",
    );
    for f in &a.factors {
        let _ = write!(
            out,
            "<tr><td>{}</td><td><code>{}</code></td><td class=\"n\">±{} {}</td><td>{}</td>\
             <td class=\"n\">{}</td><td>{}</td></tr>",
            escape(&f.name),
            escape(&f.parameter),
            sig(f.half_width),
            escape(&f.unit),
            escape(f.grade.as_deref().unwrap_or("—")),
            sig(f.cost.nan()),
            escape(f.at.as_deref().unwrap_or(""))
        );
    }
    out.push_str("</tbody></table>");
    out.push_str(
        "<table><thead><tr><th>check</th><th>verdict (value + 2u ≤ limit)</th>\
         <th class=\"n\">verified value ± u</th><th class=\"n\">model</th><th>binding</th>\
         </tr></thead><tbody>",
    );
    for (i, c) in a.checks.iter().enumerate() {
        let unit = unit_label(&c.unit);
        let _ = write!(
            out,
            "<tr class=\"{}\"><td>c{} {} {} ≤ {} {unit}</td><td>{}</td><td class=\"n\">{} {unit}</td>\
             <td class=\"n\">{} {unit}</td><td>{}</td></tr>",
            if c.pass { "pass" } else { "fail" },
            i + 1,
            escape(&c.response),
            escape(&c.statistic),
            sig(c.limit),
            if c.pass { "✓ pass" } else { "✗ FAIL" },
            sig_u(c.value.nan(), c.u.nan()),
            sig(c.model_value.nan()),
            if c.binding {
                "binding"
            } else {
                "room to spare"
            }
        );
    }
    out.push_str("</tbody></table>");
}
