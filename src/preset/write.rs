//! Writing a [`Study`] back to preset TOML, in exactly the schema that
//! [`super::parse`] reads, with every section and default written out and
//! floats in a form that parses back bit-exactly.

use std::fmt::Write as _;

use crate::study::{CHAINS, Study};

/// A TOML float that parses back to exactly `v`: Rust's shortest
/// round-trip digits (`{:?}` switches to exponent form for very large and
/// very small magnitudes, which TOML accepts, and always shows a `.` or an
/// `e`, so the value is read as a float).
fn float(v: f64) -> String {
    if v.is_nan() {
        "nan".to_owned()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else {
        format!("{v:?}")
    }
}

/// One number when the three chains are bit-identical, else an array.
fn per_chain(v: &[f64; CHAINS], always_array: bool) -> String {
    if !always_array && v.iter().all(|x| x.to_bits() == v[0].to_bits()) {
        float(v[0])
    } else {
        let items: Vec<String> = v.iter().map(|x| float(*x)).collect();
        format!("[{}]", items.join(", "))
    }
}

/// A TOML basic string with every character that needs it escaped.
fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => {
                // Writing to a String cannot fail.
                let _ = write!(out, "\\u{:04X}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn line(out: &mut String, text: String) {
    out.push_str(&text);
    out.push('\n');
}

/// The study as preset TOML, preceded by `header` as `# ` comment lines.
pub(crate) fn to_toml(study: &Study, header: &str) -> String {
    let mut out = String::new();
    for h in header.lines() {
        let h: String = h
            .chars()
            .map(|c| if c.is_control() && c != '\t' { ' ' } else { c })
            .collect();
        line(&mut out, format!("# {h}").trim_end().to_owned());
    }
    if !header.is_empty() {
        line(&mut out, String::new());
    }
    line(&mut out, format!("name = {}", string(&study.name)));
    line(
        &mut out,
        format!("description = {}", string(&study.description)),
    );

    let g = &study.geometry;
    line(&mut out, "\n[geometry]".to_owned());
    line(
        &mut out,
        format!("link_length = {}", per_chain(&g.link_length_mm, false)),
    );
    line(
        &mut out,
        format!("rail_radius = {}", per_chain(&g.rail_radius_mm, false)),
    );
    line(
        &mut out,
        format!(
            "platform_radius = {}",
            per_chain(&g.platform_radius_mm, false)
        ),
    );
    line(
        &mut out,
        format!("rail_angle = {}", per_chain(&g.rail_angle_deg, true)),
    );
    line(
        &mut out,
        format!("wrist_offset = {}", float(g.wrist_offset_mm)),
    );

    let w = &study.workspace;
    line(&mut out, "\n[workspace]".to_owned());
    line(&mut out, format!("radius = {}", float(w.radius_mm)));
    line(&mut out, format!("z_min = {}", float(w.z_min_mm)));
    line(&mut out, format!("z_max = {}", float(w.z_max_mm)));
    line(
        &mut out,
        format!("wrist_tilt = {}", float(w.wrist_tilt_deg)),
    );

    let mc = &study.monte_carlo;
    line(&mut out, "\n[monte_carlo]".to_owned());
    line(&mut out, format!("positions = {}", mc.positions));
    line(&mut out, format!("samples = {}", mc.samples));
    line(&mut out, format!("replicates = {}", mc.replicates));
    line(&mut out, format!("seed = {}", mc.seed));
    line(
        &mut out,
        format!("common_random_numbers = {}", mc.common_random_numbers),
    );

    let a = &study.analysis;
    line(&mut out, "\n[analysis]".to_owned());
    line(
        &mut out,
        format!("statistic = {}", string(a.statistic.name())),
    );
    line(&mut out, format!("pool_order = {}", a.pool_order));
    line(&mut out, format!("alpha = {}", float(a.alpha)));

    line(&mut out, "\n[encoders]".to_owned());
    line(
        &mut out,
        format!("slider = {}", float(study.encoders.slider_mm)),
    );
    line(
        &mut out,
        format!("wrist = {}", float(study.encoders.wrist_deg)),
    );

    line(&mut out, "\n[tolerances]".to_owned());
    if study.tolerances.is_empty() {
        line(
            &mut out,
            "# none: parameters that are not factors are exact".to_owned(),
        );
    }
    for t in &study.tolerances {
        line(
            &mut out,
            format!(
                "{} = {{ half_width = {}, distribution = {} }}",
                string(&t.param.to_string()),
                float(t.half_width),
                string(t.distribution.name())
            ),
        );
    }

    if study.factors.is_empty() {
        line(
            &mut out,
            "\n# no [[factor]]: a single configuration".to_owned(),
        );
    }
    for f in &study.factors {
        line(&mut out, "\n[[factor]]".to_owned());
        line(&mut out, format!("name = {}", string(&f.name)));
        line(
            &mut out,
            format!("parameter = {}", string(&f.param.to_string())),
        );
        line(&mut out, format!("low = {}", float(f.low)));
        line(&mut out, format!("high = {}", float(f.high)));
        line(
            &mut out,
            format!("distribution = {}", string(f.distribution.name())),
        );
    }

    if study.checks.is_empty() {
        line(&mut out, "\n# no [[check]]".to_owned());
    }
    for c in &study.checks {
        line(&mut out, "\n[[check]]".to_owned());
        line(
            &mut out,
            format!("response = {}", string(c.response.name())),
        );
        line(
            &mut out,
            format!("statistic = {}", string(c.statistic.name())),
        );
        let key = if c.response.is_angle() {
            "max_arcsec"
        } else {
            "max_um"
        };
        line(&mut out, format!("{key} = {}", float(c.limit)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_toml_floats_that_round_trip() {
        for (v, text) in [
            (0.1, "0.1"),
            (215.0, "215.0"),
            (-0.0, "-0.0"),
            (1e16, "1e16"),
            (1e-300, "1e-300"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(float(v), text);
        }
        for v in [0.1 + 0.2, 5e-324, f64::MAX, 1.0 / 3600.0, 123456789.123] {
            let doc = format!("x = {}", float(v));
            let back: toml::Table = toml::from_str(&doc).unwrap();
            assert_eq!(
                back["x"].as_float().unwrap().to_bits(),
                v.to_bits(),
                "{doc}"
            );
        }
    }

    #[test]
    fn strings_are_escaped() {
        assert_eq!(string("a\"b\\c\nd\u{1}"), "\"a\\\"b\\\\c\\nd\\u0001\"");
        let doc = format!("x = {}", string("µ \"q\" \t\r\n\u{7f}"));
        let back: toml::Table = toml::from_str(&doc).unwrap();
        assert_eq!(back["x"].as_str(), Some("µ \"q\" \t\r\n\u{7f}"));
    }
}
