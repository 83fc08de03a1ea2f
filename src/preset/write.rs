//! Writing a [`Study`] back to preset TOML with `toml_edit`, through the
//! definitions of the study (`Value::write`): a fresh document with every
//! section written out, or the document the study was read from, edited so
//! that its comments, key order and number forms stay where nothing changed.
//! Floats are written in a form that reads back bit-exactly.

use toml_edit::DocumentMut;

use crate::study::Study;
use crate::study::schema::Fill;

/// `header` as `# ` comment lines and a blank line (nothing if empty).
fn header_comment(header: &str) -> String {
    let mut out = String::new();
    for h in header.lines() {
        let h: String = h
            .chars()
            .map(|c| if c.is_control() && c != '\t' { ' ' } else { c })
            .collect();
        out.push_str(format!("# {h}").trim_end());
        out.push('\n');
    }
    if !header.is_empty() {
        out.push('\n');
    }
    out
}

/// The study as a new preset document, preceded by `header`.
pub(crate) fn to_toml(study: &Study, header: &str) -> String {
    let mut doc = DocumentMut::new();
    study.write_fields(
        doc.as_table_mut(),
        Fill {
            inline: false,
            fresh: true,
        },
    );
    format!("{}{doc}", header_comment(header))
}

/// The study written into `original` (the document it was read from),
/// preceded by `header`.
pub(crate) fn edit(original: &DocumentMut, study: &Study, header: &str) -> String {
    let mut doc = original.clone();
    study.write_fields(
        doc.as_table_mut(),
        Fill {
            inline: false,
            fresh: false,
        },
    );
    format!("{}{doc}", header_comment(header))
}

#[cfg(test)]
mod tests {
    use crate::study::schema::float_value;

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
            assert_eq!(float_value(v).to_string(), text);
        }
        for v in [0.1 + 0.2, 5e-324, f64::MAX, 1.0 / 3600.0, 123456789.123] {
            let doc = format!("x = {}", float_value(v));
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
        let text = "µ \"q\" \\ \t\r\n\u{7f}\u{1}";
        let doc = format!("x = {}", toml_edit::Value::from(text));
        let back: toml::Table = toml::from_str(&doc).unwrap();
        assert_eq!(back["x"].as_str(), Some(text), "{doc}");
    }
}
