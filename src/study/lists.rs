//! The two settings that are not plain tables: `[tolerances]`, a table
//! keyed by parameter name, and `[[check]]`, whose limit key depends on the
//! response.

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use toml::Spanned;
use toml_edit::{InlineTable, Item};

use super::param::Param;
use super::schema::{
    Cell, Def, Entry, InvalidStudy, KeyPath, KeyRow, KeySeed, Rule, Unit, Value, ValueSeed,
    retain_keys, settings_table, write_field, write_table,
};
use super::{Distribution, Response, Statistic};

/// A fixed tolerance of a parameter that is not a factor.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerance {
    pub param: Param,
    /// Half-width of the ±interval, in `param.unit()`.
    pub half_width: f64,
    pub distribution: Distribution,
}

settings_table! {
    /// A `[tolerances]` value written as a table,
    /// `{ half_width = …, distribution = "…" }` (a plain number is uniform).
    pub struct Spread / SpreadKey {
        /// Half-width of the ±interval (mm, or deg for angles and wrist encoders).
        HalfWidth => half_width: f64 = 0.0, Def::required("half_width");
        /// Distribution over the interval.
        Distribution => distribution: Distribution = Distribution::Uniform, Def::optional("distribution");
    }
}

/// A `[tolerances]` value: a number (uniform) or a [`Spread`] table.
fn deserialize_spread<'de, D: Deserializer<'de>>(d: D) -> Result<Spread, D::Error> {
    struct SpreadVisitor;
    impl SpreadVisitor {
        fn uniform(half_width: f64) -> Spread {
            Spread {
                half_width,
                distribution: Distribution::Uniform,
            }
        }
    }
    impl<'de> Visitor<'de> for SpreadVisitor {
        type Value = Spread;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(
                "a half-width (number) or a table `{ half_width = …, distribution = \"…\" }`",
            )
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<Spread, E> {
            Ok(Self::uniform(v))
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<Spread, E> {
            Ok(Self::uniform(v as f64))
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Spread, E> {
            Ok(Self::uniform(v as f64))
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Spread, A::Error> {
            <Spread as Value>::deserialize(de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_any(SpreadVisitor)
}

/// The spread an entry of the document holds (either form).
fn read_spread(item: &Item) -> Option<Spread> {
    let mut value = item.as_value()?.clone();
    value.decor_mut().clear();
    let text = value.to_string();
    deserialize_spread(toml::de::ValueDeserializer::parse(&text).ok()?).ok()
}

/// `[tolerances]`: `"parameter" = half-width` entries, kept in document
/// order (the toml map is sorted by key, so the entries are re-sorted by
/// their position in the text).
impl Value for Vec<Tolerance> {
    fn kind() -> String {
        "table".to_owned()
    }

    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Entries;
        struct SpreadSeed;
        impl<'de> de::DeserializeSeed<'de> for SpreadSeed {
            type Value = Spread;
            fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Spread, D::Error> {
                deserialize_spread(d)
            }
        }
        impl<'de> Visitor<'de> for Entries {
            type Value = Vec<Tolerance>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a table of `\"parameter\" = half-width` entries")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Vec<Tolerance>, A::Error> {
                let mut entries: Vec<(Spanned<Param>, Spread)> = Vec::new();
                while let Some(key) = map.next_key::<Spanned<Param>>()? {
                    entries.push((key, map.next_value_seed(SpreadSeed)?));
                }
                entries.sort_by_key(|(k, _)| k.span().start);
                Ok(entries
                    .into_iter()
                    .map(|(k, s)| Tolerance {
                        param: k.into_inner(),
                        half_width: s.half_width,
                        distribution: s.distribution,
                    })
                    .collect())
            }
        }
        d.deserialize_map(Entries)
    }

    /// Entries keep their key spelling, form (a number stays a number while
    /// uniform) and comments; new ones are written as tables.
    fn write(&self, def: &Def, item: &mut Item) {
        write_table(def, item, |table, _| {
            let existing: Vec<(String, Option<Param>)> = table
                .iter()
                .map(|(k, _)| (k.to_owned(), Param::parse(k).ok()))
                .collect();
            for (key, param) in &existing {
                if !param.is_some_and(|p| self.iter().any(|t| t.param == p)) {
                    table.remove(key);
                }
            }
            for t in self {
                let spread = Spread {
                    half_width: t.half_width,
                    distribution: t.distribution,
                };
                let key = existing
                    .iter()
                    .find(|(_, p)| *p == Some(t.param))
                    .map_or_else(|| t.param.to_string(), |(k, _)| k.clone());
                let old = table.get_mut(&key);
                if old
                    .as_deref()
                    .and_then(read_spread)
                    .is_some_and(|o| format!("{o:?}") == format!("{spread:?}"))
                {
                    continue;
                }
                let was_number = old
                    .as_deref()
                    .is_some_and(|i| i.is_integer() || i.is_float());
                let mut new = if was_number && t.distribution == Distribution::Uniform {
                    super::schema::float_value(t.half_width)
                } else {
                    let mut inline = InlineTable::new();
                    inline.insert("half_width", super::schema::float_value(t.half_width));
                    inline.insert("distribution", t.distribution.name().into());
                    toml_edit::Value::InlineTable(inline)
                };
                match old {
                    Some(old) => {
                        if let Some(v) = old.as_value() {
                            *new.decor_mut() = v.decor().clone();
                        }
                        *old = Item::Value(new);
                    }
                    None => {
                        table.insert(&key, Item::Value(new));
                    }
                }
            }
        });
    }

    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        for t in self {
            Rule::NON_NEGATIVE
                .check_float(t.half_width, def.key, Unit::None)
                .map_err(|m| InvalidStudy::new(at.param(t.param), m))?;
        }
        Ok(())
    }

    fn describe(at: &str, rows: &mut Vec<KeyRow>) {
        let key = KeyRow::join(at, "\"parameter\"");
        rows.push(KeyRow::custom(
            &key,
            "number or table",
            "none",
            "≥ 0",
            "Fixed half-width of a parameter that is not a factor (see Parameters); a number is uniform",
        ));
        Spread::describe(&key, rows);
    }
}

/// A pass/fail requirement: `statistic` of `response` must not exceed `limit`
/// (µm or arcsec) in any configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    pub response: Response,
    pub statistic: Statistic,
    pub limit: f64,
}

const CHECK_DEFS: [Def; 4] = [
    Def {
        doc: "The response checked.",
        ..Def::required("response")
    },
    Def {
        doc: "The statistic of the response, per configuration.",
        ..Def::required("statistic")
    },
    Def {
        doc: "Largest allowed value for a length response.",
        ..Def::optional("max_um").unit(Unit::Um).rule(Rule::POSITIVE)
    },
    Def {
        doc: "Largest allowed value for an angle response (give exactly one of max_um / max_arcsec).",
        ..Def::optional("max_arcsec")
            .unit(Unit::Arcsec)
            .rule(Rule::POSITIVE)
    },
];
const CHECK_KEYS: &[&str] = &["response", "statistic", "max_um", "max_arcsec"];

/// A `[[check]]` whose limit keys do not fit its response.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LimitMismatch {
    /// The key given that should not be (`None`: the right one is missing).
    pub wrong_key: Option<&'static str>,
    pub message: String,
}

/// The settings of a `[[check]]`, in the order of its keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckKey {
    Response,
    Statistic,
    /// `max_um` or `max_arcsec`, by the response.
    Limit,
}

impl CheckKey {
    pub const ALL: [CheckKey; 3] = [CheckKey::Response, CheckKey::Statistic, CheckKey::Limit];
}

/// What a check compares with its limit: the basis of its verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basis {
    /// The statistic itself: the report, `run`'s exit code, the explorer.
    Value,
    /// The statistic plus twice its Monte Carlo standard uncertainty (an
    /// unknown u counts as 0): what `deltatol optimize` verifies.
    ValuePlus2u,
}

impl Basis {
    /// What is compared with the limit: the value, or value + 2u (an
    /// unknown u counting 0).
    pub fn of(self, value: f64, u: f64) -> f64 {
        match self {
            Basis::Value => value,
            Basis::ValuePlus2u => value + 2.0 * if u.is_finite() { u } else { 0.0 },
        }
    }
}

/// What a check says of one configuration (or one verified point).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum CheckVerdict {
    Pass,
    /// The value (on the basis asked for) is above the limit.
    Exceeds,
    /// There is no value to compare: the configuration has no feasible
    /// trial (or its statistic is not a number). It fails.
    NoData,
}

impl CheckVerdict {
    pub fn passes(self) -> bool {
        self == CheckVerdict::Pass
    }

    /// Why it fails, in words (`None` when it passes).
    pub fn reason(self) -> Option<&'static str> {
        match self {
            CheckVerdict::Pass => None,
            CheckVerdict::Exceeds => Some("above the limit"),
            CheckVerdict::NoData => Some("no feasible trial"),
        }
    }
}

impl Check {
    /// The verdict of this check on `value` (`None`: there is none) with
    /// its standard uncertainty `u`: the one rule the report, the explorer
    /// and `optimize` apply. A value that is missing or not finite fails.
    pub fn verdict(&self, value: Option<f64>, u: f64, basis: Basis) -> CheckVerdict {
        let Some(value) = value.filter(|v| v.is_finite()) else {
            return CheckVerdict::NoData;
        };
        if basis.of(value, u) <= self.limit {
            CheckVerdict::Pass
        } else {
            CheckVerdict::Exceeds
        }
    }

    /// The definition of `response`, for error paths.
    pub fn response_def() -> &'static Def {
        &CHECK_DEFS[0]
    }

    /// The definition of the limit key of a check on `response`:
    /// `max_arcsec` for angles, `max_um` for lengths.
    pub fn limit_def(response: Response) -> &'static Def {
        &CHECK_DEFS[if response.is_angle() { 3 } else { 2 }]
    }

    /// The definition of setting `key` of this check (the limit's key
    /// follows the response).
    pub fn def(&self, key: CheckKey) -> &'static Def {
        match key {
            CheckKey::Response => &CHECK_DEFS[0],
            CheckKey::Statistic => &CHECK_DEFS[1],
            CheckKey::Limit => Check::limit_def(self.response),
        }
    }

    /// Where setting `key` of check `index` (0-based) is in a preset:
    /// `check[2].max_um`.
    pub fn key_path(&self, index: usize, key: CheckKey) -> KeyPath {
        KeyPath::of::<super::Study>(super::StudyKey::Checks)
            .element(index, None)
            .key(self.def(key).key)
    }

    /// Setting `key` as the explorer reads and edits it.
    pub fn cell(&self, key: CheckKey) -> &dyn Cell {
        match key {
            CheckKey::Response => &self.response,
            CheckKey::Statistic => &self.statistic,
            CheckKey::Limit => &self.limit,
        }
    }

    /// Setting `key`, to be edited.
    pub fn cell_mut(&mut self, key: CheckKey) -> &mut dyn Cell {
        match key {
            CheckKey::Response => &mut self.response,
            CheckKey::Statistic => &mut self.statistic,
            CheckKey::Limit => &mut self.limit,
        }
    }

    /// The one rule between a check's response and its limit keys: exactly
    /// the right one of `max_um` / `max_arcsec` (`has` tells which are given).
    pub fn limit_rule(response: Response, has: impl Fn(&str) -> bool) -> Result<(), LimitMismatch> {
        let (right, wrong, unit, kind) = if response.is_angle() {
            ("max_arcsec", "max_um", "arcsec", "an angle")
        } else {
            ("max_um", "max_arcsec", "µm", "a length")
        };
        if has(wrong) {
            return Err(LimitMismatch {
                wrong_key: Some(wrong),
                message: format!(
                    "`{response}` is {kind} response: give its limit as `{right}` ({unit}), not `{wrong}`"
                ),
            });
        }
        if !has(right) {
            return Err(LimitMismatch {
                wrong_key: None,
                message: format!(
                    "missing required key `{right}` (the {unit} limit of {kind} response `{response}`)"
                ),
            });
        }
        Ok(())
    }
}

impl Value for Check {
    fn kind() -> String {
        "table".to_owned()
    }

    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct CheckVisitor;
        impl<'de> Visitor<'de> for CheckVisitor {
            type Value = Check;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Check, A::Error> {
                let (mut response, mut statistic) = (None, None);
                let mut limits: [Option<f64>; 2] = [None, None];
                while let Some(i) = map.next_key_seed(KeySeed(CHECK_KEYS))? {
                    match i {
                        0 => response = Some(map.next_value_seed(ValueSeed::<Response>::new())?),
                        1 => statistic = Some(map.next_value_seed(ValueSeed::<Statistic>::new())?),
                        _ => {
                            limits[(i - 2) & 1] =
                                Some(map.next_value_seed(ValueSeed::<f64>::new())?)
                        }
                    }
                }
                let response = response.ok_or_else(|| de::Error::missing_field("response"))?;
                let statistic = statistic.ok_or_else(|| de::Error::missing_field("statistic"))?;
                let index = |key: &str| usize::from(key == "max_arcsec");
                Check::limit_rule(response, |key| limits[index(key)].is_some())
                    .map_err(|e| de::Error::custom(e.message))?;
                let limit = limits[index(Check::limit_def(response).key)].unwrap_or_default();
                Ok(Check {
                    response,
                    statistic,
                    limit,
                })
            }
        }
        d.deserialize_map(CheckVisitor)
    }

    fn write(&self, def: &Def, item: &mut Item) {
        write_table(def, item, |table, fill| {
            let limit = Check::limit_def(self.response);
            retain_keys(table, &["response", "statistic", limit.key]);
            write_field(table, &CHECK_DEFS[0], &self.response, None, fill);
            write_field(table, &CHECK_DEFS[1], &self.statistic, None, fill);
            write_field(table, limit, &self.limit, None, fill);
        });
    }

    fn check(&self, _def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        let limit = Check::limit_def(self.response);
        self.limit.check(limit, &at.key(limit.key))
    }

    fn describe(at: &str, rows: &mut Vec<KeyRow>) {
        rows.push(KeyRow::new(
            &KeyRow::join(at, "response"),
            &CHECK_DEFS[0],
            Response::kind(),
            &Response::Et,
        ));
        rows.push(KeyRow::new(
            &KeyRow::join(at, "statistic"),
            &CHECK_DEFS[1],
            Statistic::kind(),
            &Statistic::Std,
        ));
        for def in &CHECK_DEFS[2..] {
            rows.push(KeyRow::new(
                &KeyRow::join(at, def.key),
                def,
                f64::kind(),
                &None::<f64>,
            ));
        }
    }
}

impl Entry for Check {}
