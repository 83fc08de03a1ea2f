//! The cost settings of a factor, for `deltatol optimize`: a reciprocal
//! cost model `cost = { a, b, k }` (C(t) = a + b·t^(−k)), or ISO 286 grades
//! (`grades = "iso286"`) with a cost per grade (`grade_costs`) or the same
//! model evaluated at each grade, and the search range `min`/`max`.
//!
//! Each setting's own rule is in its definition; the rules between them
//! (a grade table only with grades, a graded parameter that has a nominal
//! size, a search range inside the tolerance rules) are `costs`, the
//! section validator of `validate`.

use std::fmt;

use serde::de::{Deserialize, Deserializer};
use strum::{IntoStaticStr, VariantArray};
use toml_edit::Item;

use super::schema::values::parse_f64;
use super::schema::{
    Choice, Def, InvalidStudy, KeyPath, Rule, Table, Value, float_value, number_text,
    settings_table, write_scalar,
};
use super::{Factor, FactorKey, Geometry, Param, Study, StudyKey};
use crate::iso286;

settings_table! {
    /// `cost = { a = …, b = …, k = … }`: the cost of a part made to the
    /// half-width t, C(t) = a + b·t^(−k) (t in mm, or deg for angles),
    /// the reciprocal-power model of the cost–tolerance literature.
    pub struct Reciprocal / ReciprocalKey {
        /// The part of the cost that does not depend on the tolerance.
        A => a: f64 = 0.0, Def::optional("a").rule(Rule::NON_NEGATIVE);
        /// The coefficient of t^(−k).
        B => b: f64 = 0.0, Def::required("b").rule(Rule::NON_NEGATIVE);
        /// The exponent k.
        K => k: f64 = 1.0, Def::optional("k").rule(Rule::NON_NEGATIVE);
    }
}

impl Reciprocal {
    /// C(t).
    pub fn at(&self, t: f64) -> f64 {
        if self.b == 0.0 || self.k == 0.0 {
            self.a + self.b
        } else {
            self.a + self.b * t.powf(-self.k)
        }
    }
}

/// A system of tolerance grades a factor is restricted to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, IntoStaticStr, VariantArray)]
pub enum GradeSystem {
    /// ISO 286-1 IT5 … IT12 for the parameter's nominal size.
    #[default]
    #[strum(serialize = "iso286")]
    Iso286,
}

impl Choice for GradeSystem {
    const WHAT: &'static str = "grade system";
    fn all() -> &'static [Self] {
        GradeSystem::VARIANTS
    }
    fn name(self) -> &'static str {
        self.into()
    }
}

impl fmt::Display for GradeSystem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `grade_costs = [c5, c6, …, c12]`: the cost of a part made to each grade
/// IT5 … IT12; a looser grade must not cost more.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GradeCosts(pub Vec<f64>);

impl Value for GradeCosts {
    fn kind() -> String {
        format!("array of {} numbers", iso286::GRADES.len())
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Vec::<f64>::deserialize(d).map(GradeCosts)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        let array: toml_edit::Array = self.0.iter().map(|x| float_value(*x)).collect();
        write_scalar(self, item, toml_edit::Value::Array(array));
    }
    /// One cell: the costs separated by spaces (commas may separate them
    /// too when typed).
    fn cells(&self) -> Vec<String> {
        vec![
            self.0
                .iter()
                .map(|x| number_text(*x))
                .collect::<Vec<_>>()
                .join(" "),
        ]
    }
    fn set_cell(&mut self, _cell: usize, text: &str) -> Result<(), String> {
        self.0 = text
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .map(parse_f64)
            .collect::<Result<_, _>>()?;
        Ok(())
    }
    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        let n = iso286::GRADES.len();
        if self.0.len() != n {
            return Err(InvalidStudy::new(
                at.clone(),
                format!(
                    "needs {n} costs, one per grade IT5 … IT12 (got {})",
                    self.0.len()
                ),
            ));
        }
        for (i, x) in self.0.iter().enumerate() {
            Rule::NON_NEGATIVE
                .check_float(*x, def.key, def.unit)
                .map_err(|m| {
                    InvalidStudy::new(at.clone(), format!("IT{}: {m}", iso286::GRADES[i]))
                })?;
        }
        if let Some(i) = (1..n).find(|&i| self.0[i] > self.0[i - 1]) {
            return Err(InvalidStudy::new(
                at.clone(),
                format!(
                    "must not increase from IT5 to IT12 (a looser grade must not cost more): \
                     IT{} costs {:?}, more than IT{} at {:?}",
                    iso286::GRADES[i],
                    self.0[i],
                    iso286::GRADES[i - 1],
                    self.0[i - 1]
                ),
            ));
        }
        Ok(())
    }
}

/// The nominal size of a parameter, mm, for its ISO 286 grade: a length
/// of the robot. `Err` says why there is none (an angle, an encoder, chains
/// of different size bands).
pub fn nominal_size_mm(param: Param, g: &Geometry) -> Result<f64, String> {
    let of = |v: &[f64; 3], i: Option<u8>, what: &str| -> Result<f64, String> {
        match i {
            Some(i) => Ok(v[usize::from(i)]),
            None => {
                let bands: Vec<_> = v
                    .iter()
                    .map(|x| iso286::band(*x).map(|b| b.over_mm))
                    .collect();
                if bands.windows(2).all(|w| w[0] == w[1]) {
                    Ok(v.iter().fold(0.0f64, |m, x| m.max(*x)))
                } else {
                    Err(format!(
                        "the three {what}s ({}, {}, {} mm) are in different ISO 286 size bands; \
                         grade each chain's own parameter instead",
                        v[0], v[1], v[2]
                    ))
                }
            }
        }
    };
    match param {
        Param::LinkLength(i) => of(&g.link_length_mm, i, "link length"),
        Param::RailRadius(i) => of(&g.rail_radius_mm, i, "rail radius"),
        Param::PlatformRadius(i) => of(&g.platform_radius_mm, i, "platform radius"),
        Param::WristOffset => Ok(g.wrist_offset_mm),
        Param::CarriageSpacing(i) | Param::PlatformSpacing(i) => match &g.rod_spacing_mm {
            Some(d) => of(d, i, "rod spacing"),
            None => Err(format!(
                "`{param}` needs `[geometry] rod_spacing`, its nominal size"
            )),
        },
        Param::RodMismatch(_) => Err(format!(
            "`{param}` is the difference of a pair's two rods, not a size with ISO 286 grades \
             (give it a `cost` model)"
        )),
        Param::Endstop(_) | Param::ProbeNoise => Err(format!(
            "`{param}` has no nominal size for ISO 286 grades (give it a `cost` model)"
        )),
        Param::RailAngle(_)
        | Param::TowerAngle(_)
        | Param::BedTilt(_)
        | Param::RailLeanRadial(_)
        | Param::RailLeanTangential(_) => Err(format!(
            "`{param}` is an angle; ISO 286 grades are tolerances of lengths (give it a `cost` model)"
        )),
        Param::SliderEncoder(_) | Param::WristEncoder(_) => Err(format!(
            "`{param}` is an encoder, which has no nominal length for ISO 286 grades (give it a `cost` model)"
        )),
    }
}

impl FactorKey {
    /// Whether the setting is one of the allocation's (`deltatol
    /// optimize`, `O` in the explorer): the cost model, the grades and
    /// their costs, the search range.
    pub fn is_cost(self) -> bool {
        matches!(
            self,
            FactorKey::Cost(_)
                | FactorKey::Grades
                | FactorKey::GradeCosts
                | FactorKey::Min
                | FactorKey::Max
        )
    }
}

/// The allocation's settings of a factor ([`FactorKey::is_cost`]), in the
/// schema's order.
pub fn cost_keys() -> Vec<FactorKey> {
    Factor::leaves()
        .into_iter()
        .filter(|k| k.is_cost())
        .collect()
}

/// The search range `[min, max]` of a factor: its keys, else its levels.
pub fn search_range(f: &Factor) -> (f64, f64) {
    (
        f.min.unwrap_or(f.low.min(f.high)),
        f.max.unwrap_or(f.low.max(f.high)),
    )
}

/// Whether a factor has a cost model (`cost` or grades).
pub fn has_cost(f: &Factor) -> bool {
    f.cost.is_some() || f.grades.is_some()
}

/// The grades of a graded factor within its search range, tightest first
/// (relative slack of 1e-9, so a range written as a grade's half-width
/// keeps it).
pub fn grades_in_range(f: &Factor, g: &Geometry) -> Result<Vec<iso286::Grade>, String> {
    let size = nominal_size_mm(f.param, g)?;
    let all = iso286::grades(size).ok_or_else(|| {
        format!(
            "`{}` is {size} mm, outside the ISO 286 table here ({})",
            f.param,
            iso286::coverage()
        )
    })?;
    let (lo, hi) = search_range(f);
    Ok(all
        .into_iter()
        .filter(|gr| gr.half_width_mm >= lo * (1.0 - 1e-9) && gr.half_width_mm <= hi * (1.0 + 1e-9))
        .collect())
}

/// The rules between a factor's cost settings (the section validator).
pub(super) fn costs(
    study: &Study,
    check_magnitude: impl Fn(&KeyPath, Param, f64) -> Result<(), InvalidStudy>,
) -> Result<(), InvalidStudy> {
    // Σ of the costs at the tightest half-widths, the dearest total the
    // search can price: it must be a number, as each cost is
    let mut dearest = 0.0f64;
    for (i, f) in study.factors.iter().enumerate() {
        let key = |k: FactorKey| {
            KeyPath::of::<Study>(StudyKey::Factors)
                .element(i, Some(f.name.as_str()).filter(|n| !n.trim().is_empty()))
                .then::<Factor>(k)
        };
        let (lo, hi) = search_range(f);
        if let Some(min) = f.min {
            check_magnitude(&key(FactorKey::Min), f.param, min)?;
        }
        if let Some(max) = f.max {
            check_magnitude(&key(FactorKey::Max), f.param, max)?;
        }
        if lo > hi {
            return Err(InvalidStudy::new(
                key(if f.min.is_some() {
                    FactorKey::Min
                } else {
                    FactorKey::Max
                }),
                format!("the search range is empty: min = {lo:?} is above max = {hi:?}"),
            ));
        }
        if f.grade_costs.is_some() && f.grades.is_none() {
            return Err(InvalidStudy::new(
                key(FactorKey::GradeCosts),
                "a cost per grade needs `grades = \"iso286\"`",
            ));
        }
        if !has_cost(f) {
            if f.min.is_some() || f.max.is_some() {
                let k = if f.min.is_some() {
                    FactorKey::Min
                } else {
                    FactorKey::Max
                };
                return Err(InvalidStudy::new(
                    key(k),
                    "a search range needs a cost: give `cost = { a = …, b = …, k = … }` or `grades`",
                ));
            }
            continue;
        }
        if lo <= 0.0 {
            return Err(InvalidStudy::new(
                key(FactorKey::Min),
                format!(
                    "the search range starts at {lo:?} (the smaller level), where a cost of the \
                     tolerance is not defined: give `min` > 0"
                ),
            ));
        }
        if let Some(system) = f.grades {
            match (&f.cost, &f.grade_costs) {
                (Some(_), Some(_)) => {
                    return Err(InvalidStudy::new(
                        key(FactorKey::GradeCosts),
                        "give the grades' cost either as `grade_costs` or as the `cost` model, not both",
                    ));
                }
                (None, None) => {
                    return Err(InvalidStudy::new(
                        key(FactorKey::Grades),
                        "graded factors need a cost: `grade_costs = [IT5, …, IT12]` or `cost = { a = …, b = …, k = … }`",
                    ));
                }
                _ => {}
            }
            let grades = grades_in_range(f, &study.geometry)
                .map_err(|m| InvalidStudy::new(key(FactorKey::Grades), format!("{system}: {m}")))?;
            if grades.is_empty() {
                return Err(InvalidStudy::new(
                    key(FactorKey::Grades),
                    format!(
                        "{system}: no grade IT5 … IT12 of `{}` lies in the search range {lo:?} to {hi:?} mm; \
                         widen it with `min` / `max`",
                        f.param
                    ),
                ));
            }
        }
        let (worst, worst_key) = match (&f.cost, &f.grade_costs) {
            (Some(c), _) => {
                let worst = c.at(lo);
                if !worst.is_finite() {
                    return Err(InvalidStudy::new(
                        key(FactorKey::Cost(ReciprocalKey::K)),
                        format!(
                            "the cost at the tightest half-width, {:?} + {:?}·{lo:?}^(−{:?}), is not a finite number",
                            c.a, c.b, c.k
                        ),
                    ));
                }
                let part = if c.a >= worst - c.a {
                    ReciprocalKey::A
                } else {
                    ReciprocalKey::B
                };
                (worst, FactorKey::Cost(part))
            }
            // a looser grade never costs more: IT5's is the largest
            (None, Some(table)) => (
                table.0.iter().fold(0.0f64, |m, c| m.max(*c)),
                FactorKey::GradeCosts,
            ),
            (None, None) => continue,
        };
        dearest += worst;
        if !dearest.is_finite() {
            return Err(InvalidStudy::new(
                key(worst_key),
                format!(
                    "the costs at the tightest half-widths add up to more than the largest number \
                     ({:e}) with this factor's {worst:e}: the total cost could not be compared; \
                     give every cost in a smaller unit",
                    f64::MAX
                ),
            ));
        }
    }
    Ok(())
}
