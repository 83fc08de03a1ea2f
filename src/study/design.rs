//! The `[design]` table: a regular fraction of the 2^k design instead of
//! the full one, given by generators in factor names, or by run count or
//! resolution from the built-in minimum-aberration catalogue
//! ([`crate::design::catalogue`]).

use serde::Deserializer;
use toml_edit::Item;

use super::schema::{Def, InvalidStudy, KeyPath, Rule, Value, settings_table};
use crate::design::{DesignError, FractionalDesign, catalogue};

settings_table! {
    /// A regular fractional factorial design (one of `generators`, `runs`
    /// or `resolution`).
    pub struct DesignSettings / DesignKey {
        /// Generators in factor names, e.g. `["h = l1*l2*l3*Rp*s"]` (a `-` before the product picks the other half).
        Generators => generators: Generators = Generators::default(),
            Def::optional("generators").tui("generators");
        /// The minimum-aberration design with this many runs (8 to 128).
        Runs => runs: Option<u32> = None,
            Def::optional("runs").rule(Rule::between(4.0, 4096.0)).tui("runs");
        /// Or: the fewest runs that reach this resolution (3 to 8).
        Resolution => resolution: Option<u32> = None,
            Def::optional("resolution").rule(Rule::between(3.0, 8.0)).tui("resolution");
        /// Full foldover: doubles the runs and lifts resolution III to IV.
        Fold => fold: bool = false,
            Def::optional("fold").tui("fold");
    }
}

/// The generators of a design: a list of strings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Generators(pub Vec<String>);

impl Value for Generators {
    fn kind() -> String {
        "array of strings".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <Vec<String> as serde::Deserialize>::deserialize(d).map(Generators)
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

impl DesignSettings {
    /// The design for the factors `names`, and which key it came from (for
    /// messages).
    pub fn build(&self, names: Vec<String>) -> Result<FractionalDesign, (DesignKey, DesignError)> {
        let given = [
            (!self.generators.0.is_empty(), DesignKey::Generators),
            (self.runs.is_some(), DesignKey::Runs),
            (self.resolution.is_some(), DesignKey::Resolution),
        ];
        let chosen: Vec<DesignKey> = given
            .iter()
            .filter(|(on, _)| *on)
            .map(|(_, k)| *k)
            .collect();
        if chosen.len() > 1 {
            return Err((chosen[1], DesignError::Conflicting));
        }
        let base = match chosen.first() {
            None => FractionalDesign::full(names),
            Some(DesignKey::Generators) => {
                return FractionalDesign::new(names, &self.generators.0, self.fold)
                    .map_err(|e| (DesignKey::Generators, e));
            }
            Some(DesignKey::Runs) => {
                catalogue::by_runs(names, u64::from(self.runs.unwrap_or_default()))
            }
            Some(_) => catalogue::by_resolution(names, self.resolution.unwrap_or_default()),
        };
        let key = chosen.first().copied().unwrap_or(DesignKey::Fold);
        let design = base.map_err(|e| (key, e))?;
        if !self.fold {
            return Ok(design);
        }
        FractionalDesign::from_generators(
            design.factors().to_vec(),
            design.generators().to_vec(),
            true,
        )
        .map_err(|e| (DesignKey::Fold, e))
    }
}
