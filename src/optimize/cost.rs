//! What a factor's half-width may be and what it costs: a continuous range
//! with the reciprocal model, or the ISO 286 grades in the range with a
//! cost per grade.

use crate::iso286::{self, Grade};
use crate::study::cost::{grades_in_range, nominal_size_mm, search_range};
use crate::study::{Factor, Geometry, Param, Reciprocal};

/// One allowed grade of a graded factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradeOption {
    pub grade: Grade,
    pub half_width: f64,
    pub cost: f64,
}

/// The half-widths a factor may take.
#[derive(Clone, Debug, PartialEq)]
pub enum Domain {
    /// Any half-width in `[min, max]`, at `model`'s cost.
    Continuous {
        min: f64,
        max: f64,
        model: Reciprocal,
    },
    /// One of the grades (in the search range, tightest first); `all` are
    /// every grade of the size, to price a half-width that is none of them.
    Graded {
        options: Vec<GradeOption>,
        all: Vec<GradeOption>,
    },
}

/// A factor as the search sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct FactorCost {
    pub name: String,
    pub param: Param,
    pub domain: Domain,
}

/// Relative slack when a half-width is compared with a grade's.
const SLACK: f64 = 1e-9;

impl FactorCost {
    /// The factor's domain and costs (`Err`: it has no cost model, or its
    /// grades cannot be had; the study's validation refuses the latter).
    pub fn of(f: &Factor, g: &Geometry) -> Result<FactorCost, String> {
        let (min, max) = search_range(f);
        let domain = match (f.grades, &f.cost) {
            (Some(_), _) => {
                let price = |grade: Grade| -> f64 {
                    match (&f.grade_costs, &f.cost) {
                        (Some(table), _) => table.0.get(grade.index).copied().unwrap_or(f64::NAN),
                        (None, Some(model)) => model.at(grade.half_width_mm),
                        (None, None) => f64::NAN,
                    }
                };
                let option = |grade: Grade| GradeOption {
                    grade,
                    half_width: grade.half_width_mm,
                    cost: price(grade),
                };
                let size = nominal_size_mm(f.param, g)?;
                let all: Vec<GradeOption> = iso286::grades(size)
                    .ok_or_else(|| format!("`{}`: no ISO 286 grades for {size} mm", f.param))?
                    .into_iter()
                    .map(option)
                    .collect();
                let options: Vec<GradeOption> =
                    grades_in_range(f, g)?.into_iter().map(option).collect();
                if options.is_empty() {
                    return Err(format!("no grade in the search range {min} to {max}"));
                }
                Domain::Graded { options, all }
            }
            (None, Some(model)) => Domain::Continuous {
                min,
                max,
                model: model.clone(),
            },
            (None, None) => {
                return Err(
                    "has no cost: give it `cost = { a = …, b = …, k = … }` or `grades = \"iso286\"`"
                        .into(),
                );
            }
        };
        Ok(FactorCost {
            name: f.name.clone(),
            param: f.param,
            domain,
        })
    }

    /// The tightest and loosest half-width allowed.
    pub fn range(&self) -> (f64, f64) {
        match &self.domain {
            Domain::Continuous { min, max, .. } => (*min, *max),
            Domain::Graded { options, .. } => (
                options.first().map_or(f64::NAN, |o| o.half_width),
                options.last().map_or(f64::NAN, |o| o.half_width),
            ),
        }
    }

    pub fn is_graded(&self) -> bool {
        matches!(self.domain, Domain::Graded { .. })
    }

    /// The cost of a part made to ±t: the model's C(t), or for grades the
    /// cost of the loosest grade that still holds ±t (`None` when even
    /// IT5 is looser than t).
    pub fn cost_at(&self, t: f64) -> Option<f64> {
        match &self.domain {
            Domain::Continuous { model, .. } => Some(model.at(t)),
            Domain::Graded { all, .. } => all
                .iter()
                .rev()
                .find(|o| o.half_width <= t * (1.0 + SLACK))
                .map(|o| o.cost),
        }
    }

    /// The grade whose half-width t is (graded factors only).
    pub fn grade_at(&self, t: f64) -> Option<Grade> {
        match &self.domain {
            Domain::Continuous { .. } => None,
            Domain::Graded { all, .. } => all
                .iter()
                .find(|o| (o.half_width - t).abs() <= SLACK * t)
                .map(|o| o.grade),
        }
    }

    /// The continuous cost C(x) in x = ln t and its first two derivatives.
    pub fn cost_x(&self, x: f64) -> (f64, f64, f64) {
        match &self.domain {
            Domain::Continuous { model, .. } => {
                if model.b == 0.0 || model.k == 0.0 {
                    return (model.a + model.b, 0.0, 0.0);
                }
                let e = model.b * (-model.k * x).exp();
                (model.a + e, -model.k * e, model.k * model.k * e)
            }
            Domain::Graded { .. } => (0.0, 0.0, 0.0),
        }
    }

    /// What loosening saves at t, per unit of ln t (0 for a cost that does
    /// not depend on the tolerance).
    pub fn saving_rate(&self, t: f64) -> f64 {
        -self.cost_x(t.ln()).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{GradeCosts, GradeSystem};

    fn factor(param: Param, low: f64, high: f64) -> Factor {
        Factor {
            name: "f".into(),
            param,
            low,
            high,
            ..Factor::default()
        }
    }

    #[test]
    fn grades_are_priced_by_table_or_model_and_levels_by_the_grade_that_holds_them() {
        let g = Geometry::default();
        let mut f = factor(Param::LinkLength(Some(0)), 0.01, 0.1);
        f.grades = Some(GradeSystem::Iso286);
        f.grade_costs = Some(GradeCosts(vec![8.0, 6.0, 4.5, 3.4, 2.6, 2.0, 1.6, 1.3]));
        let c = FactorCost::of(&f, &g).unwrap();
        // 215 mm: IT5 … IT10 are ±0.010 … ±0.0925, inside [0.01, 0.1]
        let Domain::Graded { options, .. } = &c.domain else {
            panic!("graded")
        };
        assert_eq!(options.len(), 6);
        assert_eq!(c.range(), (0.01, 0.0925));
        assert_eq!(c.cost_at(0.1), Some(2.0), "±0.1 is held by IT10");
        assert_eq!(c.cost_at(0.023), Some(4.5), "IT7 exactly");
        assert_eq!(c.cost_at(0.005), None);
        assert_eq!(c.grade_at(0.0575).map(|g| g.it), Some(9));
        f.grade_costs = None;
        f.cost = Some(Reciprocal {
            a: 1.0,
            b: 0.05,
            k: 1.0,
        });
        let c = FactorCost::of(&f, &g).unwrap();
        assert_eq!(c.cost_at(0.01), Some(1.0 + 0.05 / 0.01));
        let no_cost = factor(Param::RailAngle(0), 0.01, 0.1);
        assert!(
            FactorCost::of(&no_cost, &g)
                .unwrap_err()
                .contains("no cost")
        );
    }

    #[test]
    fn cost_derivatives_in_log_space() {
        let f = Factor {
            cost: Some(Reciprocal {
                a: 1.0,
                b: 0.05,
                k: 1.5,
            }),
            ..factor(Param::WristOffset, 0.01, 0.1)
        };
        let c = FactorCost::of(&f, &Geometry::default()).unwrap();
        let x = 0.03f64.ln();
        let (v, d1, d2) = c.cost_x(x);
        let h = 1e-5;
        let (vp, d1p, _) = c.cost_x(x + h);
        assert!((v - (1.0 + 0.05 * 0.03f64.powf(-1.5))).abs() < 1e-12);
        assert!(((vp - v) / h - d1).abs() < 1e-3 * d1.abs());
        assert!(((d1p - d1) / h - d2).abs() < 1e-3 * d2.abs());
    }
}
