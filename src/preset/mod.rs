//! Preset files: the TOML schema, parsing with line:column errors, the
//! embedded presets, and writing a study back to TOML.
//!
//! [`parse`] runs in three steps, each with its own error position: the TOML
//! syntax (toml's span), the schema (serde errors, span and dotted key
//! path), and the semantic rules of [`Study::validate`] (its key path mapped
//! back to the key in the text).

mod embedded;
mod locate;
mod schema;
mod write;

use std::path::Path;

use serde::Deserialize;
use toml::de::DeTable;

use crate::error::Error;
use crate::study::{InvalidStudy, Study};

/// Loads an embedded preset by name, or a preset file by path.
///
/// The argument is a path if it names an existing file, contains a `/` or
/// ends in `.toml`; otherwise it is the name of an embedded preset.
pub fn load(name_or_path: &str) -> Result<Study, Error> {
    let is_path = Path::new(name_or_path).is_file()
        || name_or_path.contains('/')
        || name_or_path.ends_with(".toml");
    if is_path {
        let text = std::fs::read_to_string(name_or_path).map_err(|e| {
            Error::input(format!("{name_or_path}: cannot read the preset file: {e}"))
        })?;
        return parse(&text, name_or_path);
    }
    match embedded().iter().find(|(name, _)| *name == name_or_path) {
        Some((name, text)) => parse(text, &format!("<{name}>")),
        None => {
            let names: Vec<&str> = embedded().iter().map(|(n, _)| *n).collect();
            Err(Error::input(format!(
                "unknown preset \"{name_or_path}\"; embedded presets: {} (or give a path to a .toml file)",
                names.join(", ")
            )))
        }
    }
}

/// Parses preset TOML; `origin` (file path or `<embedded name>`) prefixes errors.
pub fn parse(text: &str, origin: &str) -> Result<Study, Error> {
    let root = match DeTable::parse(text) {
        Ok(root) => root,
        Err(e) => {
            let (partial, _) = DeTable::parse_recoverable(text);
            let partial = partial.get_ref();
            // The recovered table can be odd around the error (an unclosed
            // array swallows the next lines), so only a key that starts on
            // the error's line is trusted.
            let key = e
                .span()
                .and_then(|s| locate::key_on_line(partial, text, s.start));
            let mut message = e.message().trim_end().to_owned();
            // Name the repeated key (it is not in the recovered table).
            if message == "duplicate key"
                && let Some(k) = e.span().and_then(|s| text.get(s))
            {
                message = format!("duplicate key `{}`", k.trim());
            }
            return Err(Error::input(locate::format_error(
                origin,
                text,
                e.span(),
                key.as_deref(),
                &format!("TOML syntax error: {message}"),
            )));
        }
    };
    let file = schema::PresetFile::deserialize(toml::de::Deserializer::from(root.clone()))
        .map_err(|e| Error::input(schema_error(origin, text, &root, &e)))?;
    let located = |e: InvalidStudy| {
        let span = locate::locate(root.get_ref(), &e.key);
        Error::input(locate::format_error(
            origin,
            text,
            span,
            Some(&e.key),
            &e.message,
        ))
    };
    let study = file.into_study().map_err(located)?;
    study.validate().map_err(located)?;
    Ok(study)
}

/// A serde error of the schema (unknown key, wrong type, missing key) with
/// its position and dotted key path.
fn schema_error(
    origin: &str,
    text: &str,
    root: &toml::Spanned<DeTable<'_>>,
    e: &toml::de::Error,
) -> String {
    let span = e.span();
    // An error spanning the whole document is about the top level.
    let at_root = span.as_ref().is_none_or(|s| *s == root.span());
    let path = match &span {
        Some(s) if !at_root => locate::path_at(root.get_ref(), s.start),
        _ => None,
    };
    let message = e.message().trim_end();
    if let Some(field) = message
        .strip_prefix("missing field `")
        .and_then(|m| m.strip_suffix('`'))
    {
        let key = match &path {
            Some(p) => format!("{p}.{field}"),
            None => field.to_owned(),
        };
        let span = if at_root { Some(0..0) } else { span };
        return locate::format_error(origin, text, span, Some(&key), "missing required key");
    }
    let message = message
        .replace("expected u32", "expected an integer in 0..=4294967295")
        .replace(
            "expected u64",
            "expected an integer in 0..=18446744073709551615",
        )
        .replace("expected f64", "expected a number");
    locate::format_error(origin, text, span, path.as_deref(), &message)
}

/// Names and TOML texts of the embedded presets.
pub fn embedded() -> &'static [(&'static str, &'static str)] {
    embedded::PRESETS
}

/// The study as preset TOML, preceded by `header` as `#` comment lines.
pub fn to_toml(study: &Study, header: &str) -> String {
    write::to_toml(study, header)
}
