//! The key table: every setting of a [`Value`] type with its type, default,
//! rule and description, generated from the definitions (docs/REFERENCE.md's
//! "Preset keys" table is this text, checked by a test).

use toml_edit::Item;

use super::{Def, Unit, Value};

/// One row of the key table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyRow {
    /// Dotted key from the root: `monte_carlo.seed`, `factor.low`.
    pub key: String,
    /// Type and unit: `number, mm`.
    pub kind: String,
    /// `required`, the default as TOML, or `none`.
    pub default: String,
    /// The key's own rule: `≥ 1` (rules between keys are in the reference's
    /// Rules paragraph).
    pub rule: String,
    pub doc: String,
}

impl KeyRow {
    /// The row of the setting `def` at `key`, of type `kind` with default
    /// `default`.
    pub fn new<T: Value>(key: &str, def: &Def, kind: String, default: &T) -> KeyRow {
        let default = if def.required {
            "required".to_owned()
        } else if default.is_absent() {
            "none".to_owned()
        } else {
            let mut item = Item::None;
            default.write(def, &mut item);
            match item.as_value() {
                Some(v) => {
                    let mut v = v.clone();
                    v.decor_mut().clear();
                    format!("`{v}`")
                }
                None => "optional".to_owned(),
            }
        };
        let kind = match def.unit {
            Unit::None => kind,
            u => format!("{kind}, {}", u.name()),
        };
        KeyRow {
            key: key.to_owned(),
            kind,
            default,
            rule: def.rule.describe(def.key),
            doc: def.summary(),
        }
    }

    /// A row written by hand, for keys that are not settings of a table
    /// (the parameter keys of `[tolerances]`).
    pub fn custom(key: &str, kind: &str, default: &str, rule: &str, doc: &str) -> KeyRow {
        KeyRow {
            key: key.to_owned(),
            kind: kind.to_owned(),
            default: default.to_owned(),
            rule: rule.to_owned(),
            doc: doc.to_owned(),
        }
    }

    /// `at.key`, or `key` at the root.
    pub fn join(at: &str, key: &str) -> String {
        if at.is_empty() {
            key.to_owned()
        } else {
            format!("{at}.{key}")
        }
    }
}

fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// The key table of `T` (the whole preset file for `Study`) as Markdown.
pub fn key_table<T: Value>() -> String {
    let mut rows = Vec::new();
    T::describe("", &mut rows);
    let mut out =
        String::from("| key | type | default | rule | meaning |\n|---|---|---|---|---|\n");
    for r in rows {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            cell(&r.key),
            cell(&r.kind),
            cell(&r.default),
            cell(&r.rule),
            cell(&r.doc)
        ));
    }
    out
}
