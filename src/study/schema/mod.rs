//! The one definition of every preset setting.
//!
//! A setting is declared once, as a field line in a `settings_table!`
//! invocation: its Rust field and type, its default, and a [`Def`] (TOML key,
//! required or optional, unit, rule, explorer label). The doc comment of the
//! field is its description. From that line come:
//!
//! * the struct field and its `Default`;
//! * a typed key (`MonteCarloKey::Seed`) for errors and the explorer;
//! * reading (`serde::Deserialize`, with `deny_unknown_fields` and the
//!   required keys), see [`Value::deserialize`];
//! * writing back into a `toml_edit` document, keeping the comments and
//!   order of what did not change ([`Value::write`]);
//! * the per-key rule checked by `Study::validate` ([`Value::check`]);
//! * the explorer's setup rows and cells ([`Table::leaves`], [`Cell`]);
//! * the key table of docs/REFERENCE.md ([`key_table`]).
//!
//! What a setting's *type* means (how a number, a per-chain value, a choice
//! or a nested table is read, written, checked and edited) is the [`Value`]
//! trait, implemented once per type in `values.rs`; tables implement it via
//! the macro. Rules that involve more than one key live in
//! `crate::study::validate`, one function per section.
//!
//! Adding a numeric setting is one line (its rule included), e.g. in
//! `[monte_carlo]`:
//!
//! ```text
//! /// Stop after this many samples per configuration (none: no limit).
//! MaxSamples => max_samples: Option<u64> = None, Def::optional("max_samples").tui("max samples");
//! ```
//!
//! Then the reference's key table is regenerated (`DELTATOL_BLESS=1 cargo
//! test --test it presets::key_table`), and struct literals that list every field of the table
//! (not `..Default::default()`) name the new one; with `.tui`, the explorer
//! shows a new row.
//!
//! A nested table is a `settings_table!` of its own plus one line in its
//! parent, `Until(UntilKey) => until: Option<Until> = None, Def::optional("until").inline();`
//! (`Option` makes the table optional; without it, missing keys take their
//! defaults or, if `required`, are refused). A new section is such a line in
//! `Study`, with `.section(title, rank)` to show it in the explorer, and its
//! validator (if it has rules between keys) in `validate::SECTIONS`. A new
//! closed set of names is a strum enum with a [`Choice`] impl (see
//! `study/choice.rs`); a new kind of value (a list of strings, a pattern
//! given by name or as points) is one [`Value`] impl.

mod doc;
mod key;
pub(crate) mod macros;
#[cfg(test)]
mod tests;
pub(crate) mod values;

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, DeserializeSeed, Deserializer};
use toml_edit::{Item, TableLike};

pub use doc::{KeyRow, key_table};
pub use key::{InvalidStudy, KeyPath, Segment};
pub(crate) use macros::settings_table;
pub use values::{
    Choice, MAX_TOML_INTEGER, StringList, choice_names, float_value, number_text, parse_choice,
};

/// The unit of a setting, as files and messages write it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    None,
    Mm,
    Deg,
    Um,
    Arcsec,
}

impl Unit {
    pub fn name(self) -> &'static str {
        match self {
            Unit::None => "",
            Unit::Mm => "mm",
            Unit::Deg => "deg",
            Unit::Um => "µm",
            Unit::Arcsec => "arcsec",
        }
    }
}

/// One end of a [`Rule::Range`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    Unbounded,
    /// `x ≥ v` (lower) or `x ≤ v` (upper).
    Inclusive(f64),
    /// `x > v` (lower) or `x < v` (upper).
    Exclusive(f64),
}

/// The rule one setting must meet on its own (rules between settings are
/// the section validators'). Numbers are checked cell by cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Anything the type can hold (floats must still be finite).
    Any,
    /// A string that is not empty or blank.
    NotBlank,
    /// A number in a range (floats: also finite).
    Range { min: Bound, max: Bound },
}

impl Rule {
    /// `x > 0`.
    pub const POSITIVE: Rule = Rule::Range {
        min: Bound::Exclusive(0.0),
        max: Bound::Unbounded,
    };
    /// `x ≥ 0`.
    pub const NON_NEGATIVE: Rule = Rule::at_least(0.0);

    /// `x ≥ min`.
    pub const fn at_least(min: f64) -> Rule {
        Rule::Range {
            min: Bound::Inclusive(min),
            max: Bound::Unbounded,
        }
    }

    /// `x ≤ max`.
    pub const fn at_most(max: f64) -> Rule {
        Rule::Range {
            min: Bound::Unbounded,
            max: Bound::Inclusive(max),
        }
    }

    /// `min ≤ x ≤ max`.
    pub const fn between(min: f64, max: f64) -> Rule {
        Rule::Range {
            min: Bound::Inclusive(min),
            max: Bound::Inclusive(max),
        }
    }

    fn contains(self, x: f64) -> bool {
        match self {
            Rule::Any | Rule::NotBlank => true,
            Rule::Range { min, max } => {
                let above = match min {
                    Bound::Unbounded => true,
                    Bound::Inclusive(m) => x >= m,
                    Bound::Exclusive(m) => x > m,
                };
                let below = match max {
                    Bound::Unbounded => true,
                    Bound::Inclusive(m) => x <= m,
                    Bound::Exclusive(m) => x < m,
                };
                above && below
            }
        }
    }

    /// The rule in words, for messages and the key table: `> 0`, `≥ 1`,
    /// `from 1 to 1000`, `in 0 ≤ wrist_tilt < 80` (`name` is the key).
    pub fn describe(self, name: &str) -> String {
        let (min, max) = match self {
            Rule::Any => return String::new(),
            Rule::NotBlank => return "not empty".to_owned(),
            Rule::Range { min, max } => (min, max),
        };
        let lower = match min {
            Bound::Unbounded => None,
            Bound::Inclusive(a) => Some((a, "≤", "≥")),
            Bound::Exclusive(a) => Some((a, "<", ">")),
        };
        let upper = match max {
            Bound::Unbounded => None,
            Bound::Inclusive(b) => Some((b, "≤")),
            Bound::Exclusive(b) => Some((b, "<")),
        };
        match (lower, upper) {
            (None, None) => String::new(),
            (Some((a, "≤", _)), Some((b, "≤"))) => format!("from {a} to {b}"),
            (Some((a, _, alone)), None) => format!("{alone} {a}"),
            (None, Some((b, op))) => format!("{op} {b}"),
            (Some((a, op_a, _)), Some((b, op_b))) => format!("in {a} {op_a} {name} {op_b} {b}"),
        }
    }

    /// Checks a float: finite and in the range. `name` and `unit` word the
    /// message (`must be a finite number ≥ 0 (got -0.5)`).
    pub fn check_float(self, x: f64, name: &str, unit: Unit) -> Result<(), String> {
        if x.is_finite() && self.contains(x) {
            return Ok(());
        }
        let what = self.describe(name);
        let unit = match unit {
            Unit::None => String::new(),
            u => format!(" {}", u.name()),
        };
        Err(if what.is_empty() {
            format!("must be a finite number (got {x:?})")
        } else {
            format!("must be a finite number {what}{unit} (got {x:?})")
        })
    }

    /// Checks an integer against the range (`must be ≥ 1 (got 0)`).
    pub fn check_integer(self, x: u64, name: &str) -> Result<(), String> {
        // The bounds of integer rules are small integers, exact in f64.
        if self.contains(x as f64) {
            Ok(())
        } else {
            Err(format!("must be {} (got {x})", self.describe(name)))
        }
    }
}

/// The definition of one setting (or one table). Built with the `const`
/// builders: `Def::required("positions").rule(Rule::at_least(1.0)).tui("positions")`.
/// `doc` is filled in by `settings_table!` from the field's doc comment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Def {
    /// The TOML key.
    pub key: &'static str,
    /// What the setting means (the doc comment).
    pub doc: &'static str,
    /// Refused when missing (else it takes its default).
    pub required: bool,
    pub unit: Unit,
    pub rule: Rule,
    /// The explorer's row label; for a table, its section title.
    pub tui: Option<&'static str>,
    /// Position of a section in the explorer's setup pane (lower first).
    pub rank: u8,
    /// A table written inline (`until = { … }`) when it is new.
    pub inline: bool,
}

impl Def {
    const fn new(key: &'static str, required: bool) -> Def {
        Def {
            key,
            doc: "",
            required,
            unit: Unit::None,
            rule: Rule::Any,
            tui: None,
            rank: 0,
            inline: false,
        }
    }
    /// A key the file must give.
    pub const fn required(key: &'static str) -> Def {
        Def::new(key, true)
    }
    /// A key that takes its default when missing.
    pub const fn optional(key: &'static str) -> Def {
        Def::new(key, false)
    }
    pub const fn unit(self, unit: Unit) -> Def {
        Def { unit, ..self }
    }
    pub const fn rule(self, rule: Rule) -> Def {
        Def { rule, ..self }
    }
    /// Shown in the explorer's setup pane with this row label.
    pub const fn tui(self, label: &'static str) -> Def {
        Def {
            tui: Some(label),
            ..self
        }
    }
    /// A table shown as a section of the explorer, titled `title`, at
    /// position `rank` (sections are listed by rank).
    pub const fn section(self, title: &'static str, rank: u8) -> Def {
        Def {
            tui: Some(title),
            rank,
            ..self
        }
    }
    /// Written as an inline table when new.
    pub const fn inline(self) -> Def {
        Def {
            inline: true,
            ..self
        }
    }

    /// The description on one line.
    pub fn summary(&self) -> String {
        self.doc.split_whitespace().collect::<Vec<_>>().join(" ")
    }
}

/// What a type of setting is: how it is read, written, checked, documented
/// and edited. Implemented once per type (numbers, strings, per-chain
/// values, choices, tables, lists).
pub trait Value: Clone + fmt::Debug + PartialEq + Sized + 'static {
    /// The type as the key table names it (`number`, `integer`, `table`).
    fn kind() -> String;

    /// Reads the value from TOML.
    fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error>;

    /// Writes the value into `item` (`Item::None` for a new key), keeping
    /// its comments, and the item itself when it already says the same.
    fn write(&self, def: &Def, item: &mut Item);

    /// Whether the key is left out of the file (an `Option` that is `None`).
    fn is_absent(&self) -> bool {
        false
    }

    /// Checks the rule of `def` (a table: the rules of its settings); `at`
    /// is where the value is.
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy>;

    /// The rows of the key table below this value (a table's settings).
    fn describe(_at: &str, _rows: &mut Vec<KeyRow>) {}

    /// The name of a list element in messages (a factor's name).
    fn label(&self) -> Option<&str> {
        None
    }

    /// The texts of the explorer's cells (none: not editable there).
    fn cells(&self) -> Vec<String> {
        Vec::new()
    }

    /// Parses the text typed into cell `cell`.
    fn set_cell(&mut self, _cell: usize, _text: &str) -> Result<(), String> {
        Err("this setting is not edited in a cell".to_owned())
    }

    /// Whether Enter cycles the value instead of opening an editor.
    fn is_choice() -> bool {
        false
    }

    /// The next value of a choice.
    fn cycle(&mut self) {}
}

/// A value that is written as a TOML table, so it can be an element of an
/// array of tables (`[[factor]]`).
pub trait Entry: Value {}

/// A table of settings with typed keys: what the explorer navigates.
pub trait Table: Value {
    /// One setting of this table, or of a table nested in it.
    type Key: Copy + Eq + fmt::Debug + 'static;
    /// Every setting, depth first, in definition order.
    fn leaves() -> Vec<Self::Key>;
    /// The definitions from this table down to `key`, outermost first.
    fn defs_to(key: Self::Key, out: &mut Vec<&'static Def>);
    /// The value of `key` (`None` inside an absent optional table).
    fn cell(&self, key: Self::Key) -> Option<&dyn Cell>;
    /// The value of `key` to edit (an absent optional table is created).
    fn cell_mut(&mut self, key: Self::Key) -> Option<&mut dyn Cell>;
}

/// [`Value`]'s explorer part, object safe.
pub trait Cell {
    fn texts(&self) -> Vec<String>;
    fn set_text(&mut self, cell: usize, text: &str) -> Result<(), String>;
    fn is_choice(&self) -> bool;
    fn cycle(&mut self);
}

impl<T: Value> Cell for T {
    fn texts(&self) -> Vec<String> {
        self.cells()
    }
    fn set_text(&mut self, cell: usize, text: &str) -> Result<(), String> {
        self.set_cell(cell, text)
    }
    fn is_choice(&self) -> bool {
        T::is_choice()
    }
    fn cycle(&mut self) {
        Value::cycle(self)
    }
}

/// Deserializes a `T` through [`Value::deserialize`].
pub struct ValueSeed<T>(PhantomData<T>);

impl<T> ValueSeed<T> {
    pub fn new() -> Self {
        ValueSeed(PhantomData)
    }
}

impl<T> Default for ValueSeed<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'de, T: Value> DeserializeSeed<'de> for ValueSeed<T> {
    type Value = T;
    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<T, D::Error> {
        T::deserialize(deserializer)
    }
}

/// Deserializes a table key into its position in `names`, refusing any
/// other key (as `deny_unknown_fields` does, so the error is the key's).
pub struct KeySeed(pub &'static [&'static str]);

impl<'de> DeserializeSeed<'de> for KeySeed {
    type Value = usize;
    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<usize, D::Error> {
        struct KeyVisitor(&'static [&'static str]);
        impl de::Visitor<'_> for KeyVisitor {
            type Value = usize;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a key")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<usize, E> {
                self.0
                    .iter()
                    .position(|k| *k == v)
                    .ok_or_else(|| E::unknown_field(v, self.0))
            }
        }
        deserializer.deserialize_identifier(KeyVisitor(self.0))
    }
}

/// How a table is being filled by [`write_field`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fill {
    /// The table is an inline table (its new values must be inline too).
    pub inline: bool,
    /// The table is new: every setting is written. In a table that was
    /// already in the document, a missing key that still has its default
    /// stays missing.
    pub fresh: bool,
}

/// Writes `value` at `def.key` of `table`: in place when the key exists
/// (its position and comments stay), appended when new (unless it is
/// optional, still `default` and the table was already there), removed
/// when the value is absent.
pub fn write_field<T: Value>(
    table: &mut dyn TableLike,
    def: &Def,
    value: &T,
    default: Option<&T>,
    fill: Fill,
) {
    if value.is_absent() {
        table.remove(def.key);
        return;
    }
    match table.get_mut(def.key) {
        Some(item) => value.write(def, item),
        None => {
            let unchanged = default.is_some_and(|d| format!("{value:?}") == format!("{d:?}"));
            if !fill.fresh && !def.required && unchanged {
                return;
            }
            let mut item = Item::None;
            value.write(def, &mut item);
            if fill.inline && !item.is_value() {
                item = match item.into_value() {
                    Ok(v) => Item::Value(v),
                    Err(item) => item,
                };
            }
            table.insert(def.key, item);
        }
    }
}

/// Removes every key of `table` that is not in `keys` (a key that a new
/// study no longer has, e.g. `max_um` when a check became an angle check).
pub fn retain_keys(table: &mut dyn TableLike, keys: &[&str]) {
    let stale: Vec<String> = table
        .iter()
        .map(|(k, _)| k.to_owned())
        .filter(|k| !keys.contains(&k.as_str()))
        .collect();
    for k in stale {
        table.remove(&k);
    }
}

/// Makes `item` a table (keeping an existing table or inline table, else a
/// new one, inline if `def.inline`) and fills it with `fill`.
pub fn write_table(def: &Def, item: &mut Item, fill: impl FnOnce(&mut dyn TableLike, Fill)) {
    let fresh = !(item.is_table() || item.is_inline_table());
    if fresh {
        *item = if def.inline {
            Item::Value(toml_edit::Value::InlineTable(toml_edit::InlineTable::new()))
        } else {
            Item::Table(toml_edit::Table::new())
        };
    }
    match item {
        Item::Table(t) => fill(
            t,
            Fill {
                inline: false,
                fresh,
            },
        ),
        Item::Value(toml_edit::Value::InlineTable(t)) => fill(
            t,
            Fill {
                inline: true,
                fresh,
            },
        ),
        _ => {}
    }
}

/// The value `item` holds, read as a `T` (`None` if it is not one).
pub fn read_item<T: Value>(item: &Item) -> Option<T> {
    let mut value = item.as_value()?.clone();
    value.decor_mut().clear();
    let text = value.to_string();
    let deserializer = toml::de::ValueDeserializer::parse(&text).ok()?;
    T::deserialize(deserializer).ok()
}

/// Whether `item` already holds exactly `value` (bit for bit: `Debug`
/// tells -0.0 from 0.0), so it can stay as written (`215` for `215.0`).
pub fn holds<T: Value>(item: &Item, value: &T) -> bool {
    read_item::<T>(item).is_some_and(|old| format!("{old:?}") == format!("{value:?}"))
}

/// Writes a scalar: keeps `item` if it already holds `value`, else
/// replaces it with `new`, keeping the old value's comments.
pub fn write_scalar<T: Value>(value: &T, item: &mut Item, new: toml_edit::Value) {
    if holds(item, value) {
        return;
    }
    let mut new = new;
    if let Some(old) = item.as_value() {
        *new.decor_mut() = old.decor().clone();
    }
    *item = Item::Value(new);
}
