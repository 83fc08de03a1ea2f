//! Typed key paths: where in a preset a setting lives (`monte_carlo.seed`,
//! `geometry.link_length[2]`, `tolerances."wrist_offset"`, the `low` of factor
//! `l1`), and the semantic error that names one.
//!
//! Validators build paths from the typed keys of the definitions
//! ([`KeyPath::of`]); `crate::preset` finds a path's span in the text by
//! walking the same segments, so nothing is printed and parsed again.

use std::borrow::Cow;
use std::fmt;

use super::{Def, Table};
use crate::study::Param;

/// One step of a [`KeyPath`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A key of a table. Keys of the definitions are `'static`; keys read
    /// back from a document (for syntax and schema errors) are owned.
    Key(Cow<'static, str>),
    /// Element `index` (0-based) of an array: a per-chain value or an array
    /// of tables. `label` names it in messages (a factor's name).
    Element { index: usize, label: Option<String> },
    /// The entry of a parameter in `[tolerances]`.
    Param(Param),
}

/// A path from the document root to a key.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyPath(Vec<Segment>);

impl KeyPath {
    /// The document root.
    pub fn root() -> KeyPath {
        KeyPath(Vec::new())
    }

    /// The path of the typed key `key` of the table `T`, from the root.
    pub fn of<T: Table>(key: T::Key) -> KeyPath {
        KeyPath::root().then::<T>(key)
    }

    /// This path followed by the typed key `key` of the table `T` found here.
    pub fn then<T: Table>(&self, key: T::Key) -> KeyPath {
        let mut defs = Vec::new();
        T::defs_to(key, &mut defs);
        let mut out = self.clone();
        out.0.extend(
            defs.into_iter()
                .map(|d: &Def| Segment::Key(Cow::Borrowed(d.key))),
        );
        out
    }

    /// This path followed by the key `key`.
    pub fn key(&self, key: impl Into<Cow<'static, str>>) -> KeyPath {
        self.with(Segment::Key(key.into()))
    }

    /// This path followed by array element `index` (0-based).
    pub fn element(&self, index: usize, label: Option<&str>) -> KeyPath {
        self.with(Segment::Element {
            index,
            label: label.map(str::to_owned),
        })
    }

    /// This path followed by the `[tolerances]` entry of `param`.
    pub fn param(&self, param: Param) -> KeyPath {
        self.with(Segment::Param(param))
    }

    fn with(&self, segment: Segment) -> KeyPath {
        let mut out = self.clone();
        out.0.push(segment);
        out
    }

    /// The path without its last segment (`monte_carlo.until` of
    /// `monte_carlo.until.response`).
    pub fn parent(&self) -> KeyPath {
        let mut out = self.clone();
        out.0.pop();
        out
    }

    pub fn segments(&self) -> &[Segment] {
        &self.0
    }

    pub fn is_root(&self) -> bool {
        self.0.is_empty()
    }

    /// The path as messages show it: `` `monte_carlo.seed` ``, or after a
    /// labelled element `` factor l1: `low` `` (the element by its name, the
    /// rest quoted).
    pub fn quoted(&self) -> String {
        let (named, rest) = self.split();
        match (named, rest.is_empty()) {
            (Some(n), true) => n,
            (Some(n), false) => format!("{n}: `{rest}`"),
            (None, _) => format!("`{rest}`"),
        }
    }

    /// (`factor l1` for the last labelled element, the dotted rest).
    fn split(&self) -> (Option<String>, String) {
        let mut named = None;
        let mut dotted = String::new();
        for segment in &self.0 {
            match segment {
                Segment::Key(k) => {
                    if !dotted.is_empty() {
                        dotted.push('.');
                    }
                    dotted.push_str(&bare_or_quoted(k));
                }
                Segment::Param(p) => {
                    if !dotted.is_empty() {
                        dotted.push('.');
                    }
                    dotted.push_str(&quote(&p.to_string()));
                }
                Segment::Element {
                    label: Some(label), ..
                } => {
                    named = Some(format!("{dotted} {label}"));
                    dotted.clear();
                }
                Segment::Element { index, label: None } => {
                    dotted.push_str(&format!("[{}]", index + 1));
                }
            }
        }
        (named, dotted)
    }
}

/// `factor l1: low`, `monte_carlo.seed`: [`KeyPath::quoted`] without quotes.
impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.split() {
            (Some(n), rest) if rest.is_empty() => f.write_str(&n),
            (Some(n), rest) => write!(f, "{n}: {rest}"),
            (None, rest) => f.write_str(&rest),
        }
    }
}

fn quote(key: &str) -> String {
    format!("\"{}\"", key.replace('\\', "\\\\").replace('"', "\\\""))
}

fn bare_or_quoted(key: &str) -> String {
    if !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        key.to_owned()
    } else {
        quote(key)
    }
}

/// A semantic error in a study: the key and what is wrong with it,
/// including the allowed range.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InvalidStudy {
    pub key: KeyPath,
    pub message: String,
}

impl InvalidStudy {
    pub fn new(key: KeyPath, message: impl Into<String>) -> InvalidStudy {
        InvalidStudy {
            key,
            message: message.into(),
        }
    }
}

impl fmt::Display for InvalidStudy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key.quoted(), self.message)
    }
}

impl std::error::Error for InvalidStudy {}
