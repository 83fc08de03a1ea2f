//! The `[design]` table: a regular fraction of the 2^k design instead of
//! the full one, given by generators in factor names, or by run count or
//! resolution from the built-in minimum-aberration catalogue
//! ([`crate::design::catalogue`]).

use super::schema::{Def, Rule, StringList, settings_table};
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
pub type Generators = StringList;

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
