//! [`Value`] for each type a setting can have: numbers, booleans, strings,
//! per-chain numbers, choices ([`Choice`]), optional values and arrays of
//! tables.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, SeqAccess, Visitor};
use toml_edit::{ArrayOfTables, Item, Table as TomlTable};

use super::{Def, Entry, InvalidStudy, KeyPath, KeyRow, Rule, Table, Value, write_scalar};
use crate::study::CHAINS;

/// A TOML float that reads back as exactly `v`: Rust's shortest round-trip
/// digits (`{:?}` uses an exponent for very large and very small
/// magnitudes, which TOML accepts, and always shows a `.` or an `e`).
pub fn float_value(v: f64) -> toml_edit::Value {
    let text = if v.is_nan() {
        "nan".to_owned()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else {
        format!("{v:?}")
    };
    text.parse().unwrap_or_else(|_| toml_edit::Value::from(v))
}

/// A number as the explorer shows it: shortest round-trip form.
pub fn number_text(x: f64) -> String {
    format!("{x}")
}

pub(crate) fn parse_f64(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let x = t
        .parse::<f64>()
        .map_err(|_| format!("`{t}` is not a number"))?;
    // a number a double cannot hold is refused, not rounded to 0 or ∞
    let mantissa = t.split(['e', 'E']).next().unwrap_or(t);
    if x == 0.0 && mantissa.chars().any(|c| ('1'..='9').contains(&c)) {
        return Err(format!("`{t}` is too small to hold: it would read as 0"));
    }
    if x.is_infinite() && mantissa.chars().any(|c| c.is_ascii_digit()) {
        return Err(format!("`{t}` is too large to hold"));
    }
    Ok(x)
}

fn parse_integer<T: std::str::FromStr + fmt::Display>(text: &str, max: T) -> Result<T, String> {
    let t = text.trim();
    t.parse::<T>()
        .map_err(|_| format!("`{t}` is not a whole number from 0 to {max}"))
}

fn invalid(at: &KeyPath) -> impl FnOnce(String) -> InvalidStudy + '_ {
    move |message| InvalidStudy::new(at.clone(), message)
}

impl Value for f64 {
    fn kind() -> String {
        "number".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <f64 as Deserialize>::deserialize(d)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        write_scalar(self, item, float_value(*self));
    }
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        def.rule
            .check_float(*self, def.key, def.unit)
            .map_err(invalid(at))
    }
    fn cells(&self) -> Vec<String> {
        vec![number_text(*self)]
    }
    fn set_cell(&mut self, _cell: usize, text: &str) -> Result<(), String> {
        *self = parse_f64(text)?;
        Ok(())
    }
}

impl Value for u32 {
    fn kind() -> String {
        "integer".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <u32 as Deserialize>::deserialize(d)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        write_scalar(self, item, toml_edit::Value::from(i64::from(*self)));
    }
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        def.rule
            .check_integer(u64::from(*self), def.key)
            .map_err(invalid(at))
    }
    fn cells(&self) -> Vec<String> {
        vec![self.to_string()]
    }
    fn set_cell(&mut self, _cell: usize, text: &str) -> Result<(), String> {
        *self = parse_integer(text, u32::MAX)?;
        Ok(())
    }
}

/// The largest integer a TOML file can hold (TOML integers are `i64`).
pub const MAX_TOML_INTEGER: u64 = i64::MAX as u64;

impl Value for u64 {
    fn kind() -> String {
        "integer".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <u64 as Deserialize>::deserialize(d)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        // `check` refuses what does not fit; should an unchecked value get
        // here, its digits are written as a string, which reading refuses
        // loudly instead of changing the number.
        let new = match i64::try_from(*self) {
            Ok(v) => toml_edit::Value::from(v),
            Err(_) => toml_edit::Value::from(self.to_string()),
        };
        write_scalar(self, item, new);
    }
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        if *self > MAX_TOML_INTEGER {
            return Err(InvalidStudy::new(
                at.clone(),
                format!(
                    "must be at most {MAX_TOML_INTEGER}, the largest integer a TOML file holds (got {self})"
                ),
            ));
        }
        def.rule.check_integer(*self, def.key).map_err(invalid(at))
    }
    fn cells(&self) -> Vec<String> {
        vec![self.to_string()]
    }
    fn set_cell(&mut self, _cell: usize, text: &str) -> Result<(), String> {
        *self = parse_integer(text, MAX_TOML_INTEGER)?;
        Ok(())
    }
}

impl Value for bool {
    fn kind() -> String {
        "`true` | `false`".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <bool as Deserialize>::deserialize(d)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        write_scalar(self, item, toml_edit::Value::from(*self));
    }
    fn check(&self, _def: &Def, _at: &KeyPath) -> Result<(), InvalidStudy> {
        Ok(())
    }
    fn cells(&self) -> Vec<String> {
        vec![if *self { "yes" } else { "no" }.to_owned()]
    }
    fn is_choice() -> bool {
        true
    }
    fn cycle(&mut self) {
        *self = !*self;
    }
}

impl Value for String {
    fn kind() -> String {
        "string".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <String as Deserialize>::deserialize(d)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        write_scalar(self, item, toml_edit::Value::from(self.as_str()));
    }
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        if def.rule == Rule::NotBlank && self.trim().is_empty() {
            return Err(InvalidStudy::new(at.clone(), "must not be empty"));
        }
        Ok(())
    }
    fn cells(&self) -> Vec<String> {
        vec![self.clone()]
    }
    fn set_cell(&mut self, _cell: usize, text: &str) -> Result<(), String> {
        *self = text.trim().to_owned();
        Ok(())
    }
}

/// A per-chain value: one number for all three chains, or an array of 3.
impl Value for [f64; CHAINS] {
    fn kind() -> String {
        "number or array of 3".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct PerChain;
        impl<'de> Visitor<'de> for PerChain {
            type Value = [f64; CHAINS];
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers (one per chain)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok([v; CHAINS])
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok([v as f64; CHAINS])
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok([v as f64; CHAINS])
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = [0.0; CHAINS];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                let mut extra = 0;
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(de::Error::invalid_length(CHAINS + extra, &self));
                }
                Ok(out)
            }
        }
        d.deserialize_any(PerChain)
    }
    /// One number when the three chains are bit-identical, else an array.
    fn write(&self, _def: &Def, item: &mut Item) {
        let new = if self.iter().all(|x| x.to_bits() == self[0].to_bits()) {
            float_value(self[0])
        } else {
            toml_edit::Value::Array(self.iter().map(|x| float_value(*x)).collect())
        };
        write_scalar(self, item, new);
    }
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        for (i, x) in self.iter().enumerate() {
            def.rule
                .check_float(*x, def.key, def.unit)
                .map_err(invalid(&at.element(i, None)))?;
        }
        Ok(())
    }
    fn cells(&self) -> Vec<String> {
        self.iter().map(|x| number_text(*x)).collect()
    }
    fn set_cell(&mut self, cell: usize, text: &str) -> Result<(), String> {
        let x = parse_f64(text)?;
        let slot = self
            .get_mut(cell)
            .ok_or_else(|| format!("there is no chain {}", cell + 1))?;
        *slot = x;
        Ok(())
    }
}

/// A closed set of names (distributions, statistics, responses): read and
/// written by name, refused with the list, cycled in the explorer.
pub trait Choice: Copy + Eq + fmt::Debug + 'static {
    /// What the names are of, for messages: `distribution`.
    const WHAT: &'static str;
    /// Every value, in the order of the list and of cycling.
    fn all() -> &'static [Self];
    fn name(self) -> &'static str;
}

/// `a, b, c`: the names of a [`Choice`].
pub fn choice_names<C: Choice>() -> String {
    C::all()
        .iter()
        .map(|c| c.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The value of a [`Choice`] named `text`, or the error listing them.
pub fn parse_choice<C: Choice>(text: &str) -> Result<C, String> {
    C::all()
        .iter()
        .copied()
        .find(|c| c.name() == text)
        .ok_or_else(|| {
            format!(
                "unknown {} `{text}`; expected one of {}",
                C::WHAT,
                choice_names::<C>()
            )
        })
}

impl<C: Choice> Value for C {
    fn kind() -> String {
        C::all()
            .iter()
            .map(|c| format!("`{}`", c.name()))
            .collect::<Vec<_>>()
            .join(" | ")
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = <String as Deserialize>::deserialize(d)?;
        parse_choice(&text).map_err(de::Error::custom)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        write_scalar(self, item, toml_edit::Value::from(self.name()));
    }
    fn check(&self, _def: &Def, _at: &KeyPath) -> Result<(), InvalidStudy> {
        Ok(())
    }
    fn cells(&self) -> Vec<String> {
        vec![self.name().to_owned()]
    }
    fn is_choice() -> bool {
        true
    }
    fn cycle(&mut self) {
        let all = C::all();
        let i = all.iter().position(|c| c == self).unwrap_or(0);
        if let Some(next) = all.get((i + 1) % all.len()) {
            *self = *next;
        }
    }
}

/// An optional value: `None` is a missing key.
impl<T: Value + Default> Value for Option<T> {
    fn kind() -> String {
        T::kind()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        T::deserialize(d).map(Some)
    }
    fn write(&self, def: &Def, item: &mut Item) {
        if let Some(v) = self {
            v.write(def, item);
        }
    }
    fn is_absent(&self) -> bool {
        self.is_none()
    }
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        match self {
            Some(v) => v.check(def, at),
            None => Ok(()),
        }
    }
    fn describe(at: &str, rows: &mut Vec<KeyRow>) {
        T::describe(at, rows);
    }
    fn cells(&self) -> Vec<String> {
        self.as_ref().map(Value::cells).unwrap_or_default()
    }
    /// An empty text unsets the value; a text typed into an unset one sets
    /// it, every cell of it (an unset per-chain value shows as one cell).
    fn set_cell(&mut self, cell: usize, text: &str) -> Result<(), String> {
        if text.trim().is_empty() && T::cells(&T::default()).len() <= 1 {
            *self = None;
            return Ok(());
        }
        let value = match self {
            Some(v) => {
                let mut v = v.clone();
                v.set_cell(cell, text)?;
                v
            }
            None => {
                let mut v = T::default();
                for c in 0..v.cells().len().max(1) {
                    v.set_cell(c, text)?;
                }
                v
            }
        };
        *self = Some(value);
        Ok(())
    }
    fn is_choice() -> bool {
        T::is_choice()
    }
    /// An unset choice (its default, absent) goes on to the choice after
    /// the default.
    fn cycle(&mut self) {
        self.get_or_insert_with(T::default).cycle();
    }
}

/// An optional table: its settings are there when it is; editing one in
/// the explorer creates the table with its defaults.
impl<T: Table + Default> Table for Option<T> {
    type Key = T::Key;
    fn leaves() -> Vec<Self::Key> {
        T::leaves()
    }
    fn defs_to(key: Self::Key, out: &mut Vec<&'static Def>) {
        T::defs_to(key, out);
    }
    fn cell(&self, key: Self::Key) -> Option<&dyn super::Cell> {
        self.as_ref()?.cell(key)
    }
    fn cell_mut(&mut self, key: Self::Key) -> Option<&mut dyn super::Cell> {
        self.get_or_insert_with(T::default).cell_mut(key)
    }
}

/// The element as a `T`, read back from a table of the document.
fn read_table<T: Value>(table: &TomlTable) -> Option<T> {
    let text = table.clone().into_inline_table().to_string();
    let deserializer = toml::de::ValueDeserializer::parse(&text).ok()?;
    T::deserialize(deserializer).ok()
}

/// An array of tables (`[[factor]]`); empty is a missing key.
impl<T: Entry> Value for Vec<T> {
    fn kind() -> String {
        "array of tables".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Elements<T>(std::marker::PhantomData<T>);
        impl<'de, T: Entry> Visitor<'de> for Elements<T> {
            type Value = Vec<T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an array of tables")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
                let mut out = Vec::new();
                while let Some(e) = seq.next_element_seed(super::ValueSeed::<T>::new())? {
                    out.push(e);
                }
                Ok(out)
            }
        }
        d.deserialize_seq(Elements(std::marker::PhantomData))
    }

    /// Each element goes into the document table that held it before: the
    /// one with the same label (a factor keeps its comments when others
    /// are deleted or reordered), else the one at its position.
    fn write(&self, def: &Def, item: &mut Item) {
        let mut old: Vec<Option<TomlTable>> = match std::mem::take(item) {
            Item::ArrayOfTables(mut a) => (0..a.len())
                .map(|i| a.get_mut(i).map(std::mem::take))
                .collect(),
            _ => Vec::new(),
        };
        let old_labels: Vec<Option<String>> = old
            .iter()
            .map(|t| {
                t.as_ref()
                    .and_then(read_table::<T>)
                    .and_then(|e| e.label().map(str::to_owned))
            })
            .collect();
        let mut used = vec![false; old.len()];
        let mut slots: Vec<Option<usize>> = self
            .iter()
            .map(|e| {
                let j = e
                    .label()
                    .and_then(|l| old_labels.iter().position(|o| o.as_deref() == Some(l)))?;
                (!std::mem::replace(&mut used[j], true)).then_some(j)
            })
            .collect();
        for (i, slot) in slots.iter_mut().enumerate() {
            if slot.is_none() && i < used.len() && !used[i] {
                used[i] = true;
                *slot = Some(i);
            }
        }
        let mut tables: Vec<TomlTable> = Vec::with_capacity(self.len());
        for (e, slot) in self.iter().zip(slots) {
            let mut it = match slot.and_then(|j| old[j].take()) {
                Some(t) => Item::Table(t),
                None => Item::None,
            };
            e.write(def, &mut it);
            tables.push(it.into_table().unwrap_or_default());
        }
        // The document orders tables by position: give the kept ones their
        // old positions in the new order (new ones follow their predecessor).
        let mut positions: Vec<isize> = tables.iter().filter_map(TomlTable::position).collect();
        positions.sort_unstable();
        let mut positions = positions.into_iter();
        let mut aot = ArrayOfTables::new();
        for mut t in tables {
            if t.position().is_some() {
                t.set_position(positions.next());
            }
            aot.push(t);
        }
        *item = Item::ArrayOfTables(aot);
    }
    fn is_absent(&self) -> bool {
        self.is_empty()
    }
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        for (i, e) in self.iter().enumerate() {
            e.check(def, &at.element(i, e.label()))?;
        }
        Ok(())
    }
    fn describe(at: &str, rows: &mut Vec<KeyRow>) {
        T::describe(at, rows);
    }
}

/// A list of strings (a design's generators, a Sobol group's inputs);
/// the explorer edits it as one text, `;` between the strings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StringList(pub Vec<String>);

impl Value for StringList {
    fn kind() -> String {
        "array of strings".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <Vec<String> as Deserialize>::deserialize(d).map(StringList)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        let array: toml_edit::Array = self.0.iter().map(String::as_str).collect();
        let same = item.as_array().is_some_and(|a| {
            a.iter()
                .map(|v| v.as_str())
                .eq(self.0.iter().map(|s| Some(s.as_str())))
        });
        if !same {
            *item = Item::Value(toml_edit::Value::Array(array));
        }
    }
    fn is_absent(&self) -> bool {
        self.0.is_empty()
    }
    fn check(&self, _def: &Def, _at: &KeyPath) -> Result<(), InvalidStudy> {
        Ok(())
    }
    fn cells(&self) -> Vec<String> {
        vec![self.0.join("; ")]
    }
    fn set_cell(&mut self, _cell: usize, text: &str) -> Result<(), String> {
        self.0 = text
            .split(';')
            .map(str::trim)
            .filter(|g| !g.is_empty())
            .map(str::to_owned)
            .collect();
        Ok(())
    }
}
