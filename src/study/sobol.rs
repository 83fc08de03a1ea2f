//! `[sobol]`: the groups of inputs `deltatol sobol` reports beside its
//! inputs and built-in groups, the names of those, and their rules.
//!
//! An input is named by its parameter (`link_length[2]`, `slider_encoder[1]`;
//! the class form `slider_encoder` names all three), by the factor that
//! varies it, or `position` (the target). Whether a parameter named here is
//! toleranced in the study is checked when the inputs are known
//! (`crate::mc::sobol`), against the key of the group.

use super::check_name;
use super::schema::{Def, InvalidStudy, KeyPath, Rule, StringList, settings_table};
use super::{CHAINS, Param, Study, StudyKey};
use crate::analysis::sobol::CHUNK;

/// The input of the target position (and wrist target).
pub const POSITION: &str = "position";
/// The built-in group of every encoder reading.
pub const ENCODERS: &str = "encoders";

/// The built-in group of chain `i` (0-based): `chain1` …
pub fn chain_group(i: usize) -> String {
    format!("chain{}", i + 1)
}

settings_table! {
    /// `[sobol]`: groups of inputs for `deltatol sobol`.
    pub struct SobolSettings / SobolKey {
        /// `[[sobol.group]]`: a named set of inputs whose closed indices are reported.
        Groups => groups: Vec<SobolGroup> = Vec::new(), Def::optional("group");
        /// A calibrated study's samples per robot (default 4): one fit serves that many targets; more cost less per sample, but the samples of a robot are alike, and the total indices need longer to reach a given u (docs/sobol.md).
        TargetsPerRobot => targets_per_robot: Option<u32> = None,
            Def::optional("targets_per_robot").rule(Rule::between(1.0, CHUNK as f64));
    }
}

/// [`SobolSettings::targets_per_robot`] where the preset does not say: the
/// lowest time to a given u measured on `calibrated` (docs/sobol.md: the
/// median u² · t of its indices is lowest at 4 to 10 samples per robot, and
/// the worst index's at 4).
pub const DEFAULT_TARGETS_PER_ROBOT: u32 = 4;

impl SobolSettings {
    /// Samples per robot in a calibrated study's Sobol run.
    pub fn targets_per_robot(settings: Option<&SobolSettings>) -> u32 {
        settings
            .and_then(|s| s.targets_per_robot)
            .unwrap_or(DEFAULT_TARGETS_PER_ROBOT)
    }
}

settings_table! {
    /// A group of inputs: its first-order and total indices are those of
    /// its inputs taken together.
    pub struct SobolGroup / SobolGroupKey, label = name {
        /// Unique; a name like a factor's, not `position`, `encoders` or `chain1` … `chain3`.
        Name => name: String = String::new(),
            Def::required("name").rule(Rule::NotBlank);
        /// At least one: parameter names (`link_length[2]`), factor names or `position`.
        Inputs => inputs: StringList = StringList::default(),
            Def::required("inputs");
    }
}

/// What an input name in a group stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputName {
    Position,
    /// A parameter, or the one a factor varies.
    Param(Param),
}

impl InputName {
    /// `text` as an input name of `study`, or why not.
    pub fn parse(study: &Study, text: &str) -> Result<InputName, String> {
        if text == POSITION {
            return Ok(InputName::Position);
        }
        if let Some(f) = study.factors.iter().find(|f| f.name == text) {
            return Ok(InputName::Param(f.param));
        }
        Param::parse(text).map(InputName::Param).map_err(|_| {
            format!(
                "unknown input `{text}`: an input is a parameter name (`link_length[2]`, \
                 `slider_encoder`, …), a factor name or `{POSITION}`"
            )
        })
    }
}

/// How the configuration was chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Chosen {
    /// `--config`.
    Given,
    /// Every factor at its high level (the default).
    AllHigh,
    /// The default, in a fraction without the all-high run: the run with
    /// the most factors high.
    MostHigh,
    /// The study has no factors.
    Only,
}

impl Chosen {
    pub fn name(self) -> &'static str {
        match self {
            Chosen::Given => "given",
            Chosen::AllHigh => "all-high",
            Chosen::MostHigh => "most-high",
            Chosen::Only => "only",
        }
    }
}

/// Every factor high; in a fraction without that run, the run with the
/// most factors high (the first in design order); a study's only one.
pub fn default_config(study: &Study) -> (usize, Chosen) {
    if study.factors.is_empty() {
        return (0, Chosen::Only);
    }
    let levels = study.run_levels();
    let all = (1u64 << study.factors.len()) - 1;
    if let Some(c) = levels.iter().position(|&m| m == all) {
        return (c, Chosen::AllHigh);
    }
    let most = levels.iter().map(|m| m.count_ones()).max().unwrap_or(0);
    let c = levels
        .iter()
        .position(|m| m.count_ones() == most)
        .unwrap_or(0);
    (c, Chosen::MostHigh)
}

/// The responses Sobol indices are estimated of unless asked otherwise:
/// every one the study simulates but `ed` (which needs all of a robot's
/// targets at once, so is no function of one target).
pub fn default_responses(study: &Study) -> Vec<super::Response> {
    let mut out: Vec<super::Response> = study
        .responses()
        .into_iter()
        .filter(|r| *r != super::Response::Ed)
        .collect();
    out.dedup();
    out
}

/// The key of group `g`'s setting `key`.
pub fn group_key(study: &Study, g: usize, key: SobolGroupKey) -> KeyPath {
    let label = study
        .sobol
        .as_ref()
        .and_then(|s| s.groups.get(g))
        .map(|group| group.name.as_str());
    KeyPath::of::<Study>(StudyKey::Sobol(SobolKey::Groups))
        .element(g, label)
        .then::<SobolGroup>(key)
}

/// The names no group may take: the built-in ones and `position`.
fn reserved(name: &str) -> bool {
    name == POSITION || name == ENCODERS || (0..CHAINS).any(|i| chain_group(i) == name)
}

/// Every group named once, not a reserved name, with at least one input,
/// each a known name, none twice.
pub(super) fn validate(study: &Study) -> Result<(), InvalidStudy> {
    let Some(settings) = &study.sobol else {
        return Ok(());
    };
    for (g, group) in settings.groups.iter().enumerate() {
        let key = |k| group_key(study, g, k);
        check_name(&group.name).map_err(|m| InvalidStudy::new(key(SobolGroupKey::Name), m))?;
        if reserved(&group.name) {
            return Err(InvalidStudy::new(
                key(SobolGroupKey::Name),
                format!("`{}` is a built-in name; choose another", group.name),
            ));
        }
        if settings.groups[..g].iter().any(|o| o.name == group.name) {
            return Err(InvalidStudy::new(
                key(SobolGroupKey::Name),
                format!("duplicate group name `{}`", group.name),
            ));
        }
        let inputs = &group.inputs.0;
        if inputs.is_empty() {
            return Err(InvalidStudy::new(
                key(SobolGroupKey::Inputs),
                "the group is empty; name at least one input",
            ));
        }
        for (i, text) in inputs.iter().enumerate() {
            InputName::parse(study, text)
                .map_err(|m| InvalidStudy::new(key(SobolGroupKey::Inputs), m))?;
            if inputs[..i].contains(text) {
                return Err(InvalidStudy::new(
                    key(SobolGroupKey::Inputs),
                    format!("`{text}` is named twice"),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::design::DesignSettings;
    use crate::study::{Distribution, Factor};

    fn factor(name: &str, param: Param) -> Factor {
        Factor {
            name: name.into(),
            param,
            low: 0.01,
            high: 0.1,
            distribution: Distribution::Uniform,
            ..Default::default()
        }
    }

    #[test]
    fn the_default_configuration_has_every_factor_high_or_the_most() {
        let mut study = Study {
            name: "t".into(),
            ..Study::default()
        };
        assert_eq!(default_config(&study), (0, Chosen::Only));
        study.factors = vec![
            factor("a", Param::LinkLength(Some(0))),
            factor("b", Param::LinkLength(Some(1))),
            factor("c", Param::LinkLength(Some(2))),
        ];
        let (c, chosen) = default_config(&study);
        assert_eq!(
            (study.labels()[c].as_str(), chosen),
            ("abc", Chosen::AllHigh)
        );
        // the half with c = −ab has no run with all three high
        study.design = Some(DesignSettings {
            generators: StringList(vec!["c = -a*b".into()]),
            ..Default::default()
        });
        study.validate().unwrap();
        let (c, chosen) = default_config(&study);
        assert_eq!(chosen, Chosen::MostHigh);
        assert_eq!(study.labels()[c].len(), 2, "{}", study.labels()[c]);
    }
}
