//! Preset files: parsing with line:column errors, the embedded presets, and
//! writing a study back to TOML. The schema itself is the study's
//! definitions (`crate::study::schema`).
//!
//! [`parse`] runs in three steps, each with its own error position: the TOML
//! syntax (toml's span), the schema (serde errors, span and key path), and
//! the rules of [`Study::validate`] (its typed key path found in the text).

mod embedded;
mod locate;
mod write;

use std::path::Path;

use serde::Deserialize;
use toml::de::{DeTable, DeValue};
use toml_edit::DocumentMut;

use crate::error::Error;
use crate::fsutil;
use crate::study::schema::MAX_TOML_INTEGER;
use crate::study::{Check, InvalidStudy, KeyPath, Response, Study, StudyKey};

/// Reads a preset: an embedded preset by name, or a preset file by path.
/// Returns the text and its origin for messages (`path` or `<name>`).
///
/// The argument is a path if something exists there, or it contains a `/`
/// or ends in `.toml`; otherwise it is the name of an embedded preset. A
/// path must be a regular UTF-8 file of at most
/// [`fsutil::PRESET_CAP_BYTES`].
fn read(name_or_path: &str) -> Result<(String, String), Error> {
    let is_path = Path::new(name_or_path).exists()
        || name_or_path.contains('/')
        || name_or_path.ends_with(".toml");
    if is_path {
        let text = fsutil::read_text(
            Path::new(name_or_path),
            fsutil::PRESET_CAP_BYTES,
            "preset file",
        )?;
        return Ok((text, name_or_path.to_owned()));
    }
    match embedded().iter().find(|(name, _)| *name == name_or_path) {
        Some((name, text)) => Ok(((*text).to_owned(), format!("<{name}>"))),
        None => {
            let names: Vec<&str> = embedded().iter().map(|(n, _)| *n).collect();
            Err(Error::input(format!(
                "unknown preset \"{name_or_path}\"; embedded presets: {} (or give a path to a .toml file)",
                names.join(", ")
            )))
        }
    }
}

/// Loads an embedded preset by name, or a preset file by path (see `read`).
/// A setting that has no effect (a factor overrides it) is warned of on
/// standard error ([`warnings`]), here and in [`load_with`] and
/// [`load_source`].
pub fn load(name_or_path: &str) -> Result<Study, Error> {
    let (text, origin) = read(name_or_path)?;
    let study = parse(&text, &origin)?;
    warn(&study, &origin);
    Ok(study)
}

/// Like [`load`], then the rules of one command beyond the study's own
/// (`optimize` needs costs, a shard no `until`): an error of `rules` is
/// located in the preset text as a validation error is.
pub fn load_with(
    name_or_path: &str,
    rules: impl FnOnce(&Study) -> Result<(), InvalidStudy>,
) -> Result<Study, Error> {
    let (text, origin) = read(name_or_path)?;
    let study = parse(&text, &origin)?;
    if let Err(e) = rules(&study) {
        let root = DeTable::parse(&text).map_err(|_| Error::input(format!("{origin}: {e}")))?;
        return Err(located(&root, &text, &origin, &e));
    }
    warn(&study, &origin);
    Ok(study)
}

/// A rule's error at its key in the text: `origin:line:col: key: message`.
fn located(root: &toml::Spanned<DeTable<'_>>, text: &str, origin: &str, e: &InvalidStudy) -> Error {
    let span = locate::locate(root.get_ref(), &e.key);
    Error::input(locate::format_error(
        origin,
        text,
        span,
        Some(&e.key),
        &e.message,
    ))
}

/// Like [`load`], and keeps the document, to write an edited study back
/// with the file's comments and key order ([`Source::to_toml`]).
pub fn load_source(name_or_path: &str) -> Result<(Study, Source), Error> {
    let (text, origin) = read(name_or_path)?;
    let study = parse(&text, &origin)?;
    warn(&study, &origin);
    let document = text.parse::<DocumentMut>().ok();
    Ok((study, Source { document }))
}

/// The document a study was read from.
#[derive(Clone, Debug, Default)]
pub struct Source {
    /// `None` when the text does not make an editable document (then
    /// writing starts a fresh one).
    document: Option<DocumentMut>,
}

impl Source {
    /// The study as preset TOML preceded by `header` as `#` comment lines,
    /// written into this document: its comments, key order and number forms
    /// stay for everything that did not change; new keys are appended.
    pub fn to_toml(&self, study: &Study, header: &str) -> String {
        match &self.document {
            Some(doc) => write::edit(doc, study, header),
            None => to_toml(study, header),
        }
    }
}

/// [`Source::to_toml`] when there is a source, else [`to_toml`].
pub fn to_toml_from(source: Option<&Source>, study: &Study, header: &str) -> String {
    match source {
        Some(s) => s.to_toml(study, header),
        None => to_toml(study, header),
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
                key.as_ref(),
                &format!("TOML syntax error: {message}"),
            )));
        }
    };
    let located = |e: InvalidStudy| located(&root, text, origin, &e);
    check_limit_keys(root.get_ref()).map_err(located)?;
    let study = Study::deserialize(toml::de::Deserializer::from(root.clone()))
        .map_err(|e| Error::input(schema_error(origin, text, &root, &e)))?;
    study.validate().map_err(located)?;
    Ok(study)
}

/// [`Check::limit_rule`] on the document, before reading it, so that a
/// wrong limit key is reported at that key (reading refuses it too, but
/// can only point at the whole `[[check]]`).
fn check_limit_keys(root: &DeTable<'_>) -> Result<(), InvalidStudy> {
    let checks = KeyPath::of::<Study>(StudyKey::Checks);
    let Some(crate::study::Segment::Key(key)) = checks.segments().first() else {
        return Ok(());
    };
    let Some(DeValue::Array(list)) = root
        .iter()
        .find(|(k, _)| k.get_ref() == key)
        .map(|(_, v)| v.get_ref())
    else {
        return Ok(());
    };
    for (i, element) in list.iter().enumerate() {
        let DeValue::Table(t) = element.get_ref() else {
            continue;
        };
        let has = |k: &str| t.iter().any(|(key, _)| key.get_ref() == k);
        let response = t
            .iter()
            .find(|(k, _)| k.get_ref() == Check::response_def().key)
            .and_then(|(_, v)| match v.get_ref() {
                DeValue::String(s) => Response::parse(s),
                _ => None,
            });
        // An unknown response is the schema's error, with the list.
        let Some(response) = response else { continue };
        if let Err(e) = Check::limit_rule(response, has) {
            let at = checks.element(i, None);
            let at = match e.wrong_key {
                Some(k) => at.key(k),
                None => at,
            };
            return Err(InvalidStudy::new(at, e.message));
        }
    }
    Ok(())
}

/// A serde error of the schema (unknown key, wrong type, missing key) with
/// its position and key path.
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
        let key = path.unwrap_or_default().key(field.to_owned());
        let span = if at_root { Some(0..0) } else { span };
        return locate::format_error(origin, text, span, Some(&key), "missing required key");
    }
    let message = message
        .replace("expected u32", "expected an integer from 0 to 4294967295")
        .replace(
            "expected u64",
            &format!("expected an integer from 0 to {MAX_TOML_INTEGER}"),
        )
        .replace("expected f64", "expected a number");
    locate::format_error(origin, text, span, path.as_ref(), &message)
}

/// Names and TOML texts of the embedded presets.
pub fn embedded() -> &'static [(&'static str, &'static str)] {
    embedded::PRESETS
}

/// The study as a new preset document, preceded by `header` as `#`
/// comment lines.
pub fn to_toml(study: &Study, header: &str) -> String {
    write::to_toml(study, header)
}

/// A chosen configuration (`Study::configuration_study`) as a new preset
/// document, preceded by `header` as `#` comment lines: every setting it
/// uses written out, the settings its tolerances override
/// ([`Study::overridden`]) left out, and no comment of the preset it came
/// from (they tell of that study's design, not of one configuration).
pub fn export_toml(configuration: &Study, header: &str) -> String {
    let omitted: Vec<StudyKey> = configuration
        .overridden()
        .into_iter()
        .map(|o| o.key)
        .collect();
    write::to_toml_omitting(configuration, header, &omitted)
}

/// The settings of `study` that have no effect, each as a warning naming
/// the key and what sets its quantity instead (`warning: x.toml: [encoders]
/// slider = 0.5 has no effect: factor enc_slider varies slider_encoder
/// (levels 0.005, 0.02)`).
pub fn warnings(study: &Study, origin: &str) -> Vec<String> {
    let mut out: Vec<String> = study
        .without_effect()
        .into_iter()
        .map(|o| format!("warning: {origin}: {o}"))
        .collect();
    // a plain study's Sobol samples are each their own robot already
    let per_robot = study.sobol.as_ref().and_then(|s| s.targets_per_robot);
    if let (Some(m), None) = (per_robot, study.calibrated()) {
        out.push(format!(
            "warning: {origin}: [sobol] targets_per_robot = {m} has no effect: \
             the study is not calibrated, so every Sobol sample is its own robot"
        ));
    }
    out
}

/// Prints [`warnings`] on standard error.
fn warn(study: &Study, origin: &str) {
    for w in warnings(study, origin) {
        eprintln!("{w}");
    }
}

/// The table of preset keys in docs/REFERENCE.md, generated from the
/// definitions.
pub fn key_table() -> String {
    crate::study::schema::key_table::<Study>()
}
