//! Writing a [`Study`] back to preset TOML with `toml_edit`, through the
//! definitions of the study (`Value::write`): a fresh document with every
//! section written out, or the document the study was read from, edited so
//! that its comments, key order and number forms stay where nothing changed.
//! Floats are written in a form that reads back bit-exactly.

use toml_edit::{DocumentMut, Item, TableLike};

use crate::study::schema::Fill;
use crate::study::schema::Table;
use crate::study::{Study, StudyKey};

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

/// The study as a new preset document without the settings `omitted`
/// (a table left empty goes too), preceded by `header`.
pub(crate) fn to_toml_omitting(study: &Study, header: &str, omitted: &[StudyKey]) -> String {
    let mut doc = DocumentMut::new();
    study.write_fields(
        doc.as_table_mut(),
        Fill {
            inline: false,
            fresh: true,
        },
    );
    for key in omitted {
        let mut defs = Vec::new();
        Study::defs_to(*key, &mut defs);
        let keys: Vec<&str> = defs.iter().map(|d| d.key).collect();
        remove(doc.as_table_mut(), &keys);
    }
    format!("{}{doc}", header_comment(header))
}

/// Removes the key at `path` of `table`, and a table it leaves empty.
fn remove(table: &mut dyn TableLike, path: &[&str]) {
    match path {
        [] => {}
        [key] => {
            table.remove(key);
        }
        [first, rest @ ..] => {
            let Some(inner) = table.get_mut(first).and_then(Item::as_table_like_mut) else {
                return;
            };
            remove(inner, rest);
            if inner.is_empty() {
                table.remove(first);
            }
        }
    }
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
