//! The Sobol indices of `[analysis] sobol = true`, beside the factorial
//! analysis: per response, the first-order index S and the total index ST
//! of every input and every group as bars, each with its ± u whisker, and
//! the share that is interaction.

use std::fmt::Write;

use super::axis::{self, AXIS, Scale};
use super::colour::{NOT_SIGNIFICANT, SIGNIFICANT};
use super::effects::WIDTH;
use super::model::{Nan, SobolJson, SobolResponseJson};
use super::svg::{Anchor, Svg, escape, fit, text_width};
use super::{Figure, unit_label};
use crate::report::number::{sig, sig_u};

/// A finite value, or 0 (a bar of a value that is not a number is not drawn).
fn finite(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

/// The bars of `response`'s indices.
pub fn bars(s: &SobolJson, response: &str) -> Option<Figure> {
    let r: &SobolResponseJson = s.responses.get(response)?;
    if r.indices.is_empty() {
        return None;
    }
    let label_w = r
        .indices
        .iter()
        .map(|i| text_width(&i.name, 11.0))
        .fold(30.0, f64::max)
        .min(170.0);
    let (top, row) = (12.0, 20.0);
    let left = 12.0 + label_w + 8.0;
    let right = WIDTH - 20.0;
    let bottom = top + row * r.indices.len() as f64;
    let ends = r.indices.iter().flat_map(|i| {
        let (s, su) = (i.first.nan(), finite(i.first_u.nan()));
        let (t, tu) = (i.total.nan(), finite(i.total_u.nan()));
        [s - su, s + su, t - tu, t + tu]
    });
    let (lo, hi) = ends
        .filter(|v| v.is_finite())
        .fold((0.0f64, 1.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let t = axis::fitting_ticks(lo, hi, right - left, axis::TICK_SIZE);
    let x = Scale::new((t.lo, t.hi), (left, right));
    let mut svg = Svg::new(
        WIDTH,
        bottom + 46.0,
        &format!("Sobol indices of {response}"),
    );
    axis::x_axis(
        &mut svg,
        &x,
        &t,
        bottom + 2.0,
        top,
        &format!("share of the variance of {response} (S dark, ST light, whiskers ± u)"),
    );
    for (k, i) in r.indices.iter().enumerate() {
        let y = top + row * k as f64;
        let name = if i.kind == "group" {
            format!("{} (group)", i.name)
        } else {
            i.name.clone()
        };
        // ST behind, the full row; S in front, half of it
        let rows = [
            (
                "ST",
                i.total.nan(),
                i.total_u.nan(),
                NOT_SIGNIFICANT,
                2.0,
                row - 4.0,
            ),
            (
                "S",
                i.first.nan(),
                i.first_u.nan(),
                SIGNIFICANT,
                6.0,
                row - 12.0,
            ),
        ];
        for (what, v, u, fill, inset, height) in rows {
            let (x0, x1) = (x.at(0.0), x.at(finite(v)));
            svg.tag("rect")
                .num("x", x0.min(x1))
                .num("y", y + inset)
                .num("width", (x1 - x0).abs())
                .num("height", height)
                .attr("fill", fill)
                .data_str("index", what)
                .data_str("subject", &i.name)
                .data("value", v)
                .data("u", u)
                .title("rect", &format!("{name}: {what} = {}", sig_u(v, u)));
            if v.is_finite() && u.is_finite() {
                let mid = y + inset + height / 2.0;
                svg.line((x.at(v - u), mid), (x.at(v + u), mid), AXIS, 1.0);
            }
        }
        svg.text(
            (left - 6.0, y + row - 6.0),
            Anchor::End,
            11.0,
            &fit(&name, 11.0, label_w),
        );
    }
    Some(Figure::new(
        format!("sobol-{response}"),
        svg.finish(),
        format!(
            "Sobol indices of {response} in configuration {} ({} samples, {} model \
             evaluations): the first-order index S (dark) and the total index ST (light) of \
             every input and group, with their Monte Carlo standard uncertainty u; ΣS = {}, \
             interaction 1 − ΣS = {}. A negative S is drawn as it is.",
            s.config.label,
            s.samples,
            s.evaluations,
            sig_u(r.sum_first.value.nan(), r.sum_first.u.nan()),
            sig_u(r.interaction.value.nan(), r.interaction.u.nan()),
        ),
    ))
}

/// The table of the responses' variance and interaction share.
pub fn table(s: &SobolJson, responses: &[String], out: &mut String) {
    let _ = write!(
        out,
        "<p>Variance-based (Sobol) indices of configuration <strong>{}</strong> ({}), {} \
         samples, {} model evaluations (docs/sobol.md).</p>",
        escape(&s.config.label),
        escape(&s.config.chosen),
        s.samples,
        s.evaluations
    );
    out.push_str(
        "<table><thead><tr><th>response</th><th class=\"n\">variance</th>\
         <th class=\"n\">ΣS ± u</th><th class=\"n\">interaction 1 − ΣS ± u</th>\
         </tr></thead><tbody>",
    );
    for name in responses {
        let Some(r) = s.responses.get(name) else {
            continue;
        };
        let _ = write!(
            out,
            "<tr><td>{}</td><td class=\"n\">{} {}²</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td></tr>",
            escape(name),
            sig(r.variance.nan()),
            unit_label(&r.unit),
            sig_u(r.sum_first.value.nan(), r.sum_first.u.nan()),
            sig_u(r.interaction.value.nan(), r.interaction.u.nan()),
        );
    }
    out.push_str("</tbody></table>");
}
