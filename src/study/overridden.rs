//! Settings that a factor or a fixed tolerance overrides, so that their
//! value has no effect: `[encoders] slider` when every slider encoder is
//! a factor or a tolerance, `[encoders] wrist` for the wrist encoders, and
//! `[calibration] probe_noise` when a factor or tolerance names
//! `probe_noise`. The preset loader warns of those given a value other
//! than their default, and an exported configuration leaves them out.

use std::fmt;

use super::calibration::CalibrationKey;
use super::schema::{Def, Table, number_text};
use super::{CHAINS, EncodersKey, Param, Study, StudyKey, WRIST_JOINTS};

/// What sets the quantity of an overridden setting instead.
#[derive(Clone, Debug, PartialEq)]
pub enum OverriddenBy {
    /// A factor: its name, parameter and two levels.
    Factor {
        name: String,
        param: Param,
        low: f64,
        high: f64,
    },
    /// A fixed tolerance: its parameter and half-width.
    Tolerance { param: Param, half_width: f64 },
}

impl fmt::Display for OverriddenBy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OverriddenBy::Factor {
                name,
                param,
                low,
                high,
            } => write!(
                f,
                "factor {name} varies {param} (levels {}, {})",
                number_text(*low),
                number_text(*high)
            ),
            OverriddenBy::Tolerance { param, half_width } => {
                write!(
                    f,
                    "[tolerances] {param} = {} sets it",
                    number_text(*half_width)
                )
            }
        }
    }
}

/// A setting whose quantity the factors and tolerances set everywhere.
#[derive(Clone, Debug, PartialEq)]
pub struct Overridden {
    pub key: StudyKey,
    /// Its value as the preset writes it (`0.5`).
    pub value: String,
    /// Whether the value is the setting's default (the study says nothing
    /// by it, so nobody is warned).
    pub is_default: bool,
    pub by: Vec<OverriddenBy>,
}

impl Overridden {
    /// `[encoders] slider`: the setting as a preset spells it.
    pub fn key_name(&self) -> String {
        let mut defs: Vec<&'static Def> = Vec::new();
        Study::defs_to(self.key, &mut defs);
        match defs.split_last() {
            Some((last, [])) => last.key.to_string(),
            Some((last, tables)) => {
                let tables: Vec<&str> = tables.iter().map(|d| d.key).collect();
                format!("[{}] {}", tables.join("."), last.key)
            }
            None => String::new(),
        }
    }
}

/// `[encoders] slider = 0.5 has no effect: factor enc_slider varies
/// slider_encoder (levels 0.005, 0.02)`.
impl fmt::Display for Overridden {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let by: Vec<String> = self.by.iter().map(ToString::to_string).collect();
        write!(
            f,
            "{} = {} has no effect: {}",
            self.key_name(),
            self.value,
            by.join("; ")
        )
    }
}

impl Study {
    /// What the factors and tolerances set of `atoms` (each quantity once):
    /// `None` unless every one of them is set.
    fn set_by(&self, atoms: &[Param]) -> Option<Vec<OverriddenBy>> {
        let mut by = Vec::new();
        for atom in atoms {
            if let Some(f) = self.factors.iter().find(|f| f.param.conflicts_with(*atom)) {
                let b = OverriddenBy::Factor {
                    name: f.name.clone(),
                    param: f.param,
                    low: f.low,
                    high: f.high,
                };
                if !by.contains(&b) {
                    by.push(b);
                }
            } else if let Some(t) = self
                .tolerances
                .iter()
                .find(|t| t.param.conflicts_with(*atom))
            {
                let b = OverriddenBy::Tolerance {
                    param: t.param,
                    half_width: t.half_width,
                };
                if !by.contains(&b) {
                    by.push(b);
                }
            } else {
                return None;
            }
        }
        Some(by)
    }

    /// The settings the factors and tolerances override, whatever their
    /// value (see the module's documentation).
    pub fn overridden(&self) -> Vec<Overridden> {
        let slider: Vec<Param> = (0..CHAINS as u8)
            .map(|i| Param::SliderEncoder(Some(i)))
            .collect();
        let wrist: Vec<Param> = (0..WRIST_JOINTS as u8)
            .map(|j| Param::WristEncoder(Some(j)))
            .collect();
        let defaults = Study::default();
        let mut candidates = vec![
            (
                StudyKey::Encoders(EncodersKey::Slider),
                self.set_by(&slider),
                self.encoders.slider_mm == defaults.encoders.slider_mm,
            ),
            (
                StudyKey::Encoders(EncodersKey::Wrist),
                self.set_by(&wrist),
                self.encoders.wrist_deg == defaults.encoders.wrist_deg,
            ),
        ];
        if let Some(c) = self.calibrated() {
            let default = super::CalibrationSettings::default().probe_noise_mm;
            candidates.push((
                StudyKey::Calibration(CalibrationKey::ProbeNoise),
                self.set_by(&[Param::ProbeNoise]),
                c.probe_noise_mm == default,
            ));
        }
        candidates
            .into_iter()
            .filter_map(|(key, by, is_default)| {
                let by = by?;
                let value = self
                    .cell(key)
                    .and_then(|c| c.texts().into_iter().next())
                    .unwrap_or_default();
                Some(Overridden {
                    key,
                    value,
                    is_default,
                    by,
                })
            })
            .collect()
    }

    /// The overridden settings given a value other than their default:
    /// what the preset loader warns of.
    pub fn without_effect(&self) -> Vec<Overridden> {
        self.overridden()
            .into_iter()
            .filter(|o| !o.is_default)
            .collect()
    }

    /// Every overridden setting back at its default (which changes nothing
    /// the study simulates).
    pub(super) fn reset_overridden(&mut self) {
        let defaults = Study::default();
        for o in self.overridden() {
            match o.key {
                StudyKey::Encoders(EncodersKey::Slider) => {
                    self.encoders.slider_mm = defaults.encoders.slider_mm;
                }
                StudyKey::Encoders(EncodersKey::Wrist) => {
                    self.encoders.wrist_deg = defaults.encoders.wrist_deg;
                }
                StudyKey::Calibration(CalibrationKey::ProbeNoise) => {
                    if let Some(c) = self.calibration.as_mut() {
                        c.probe_noise_mm = super::CalibrationSettings::default().probe_noise_mm;
                    }
                }
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{Distribution, Factor, Tolerance};

    fn slider_factor(param: Param, name: &str) -> Factor {
        Factor {
            name: name.into(),
            param,
            low: 0.005,
            high: 0.02,
            distribution: Distribution::Uniform,
            ..Factor::default()
        }
    }

    #[test]
    fn a_slider_factor_overrides_the_slider_setting() {
        let mut s = Study::default();
        s.encoders.slider_mm = 0.5;
        assert!(s.overridden().is_empty());
        s.factors
            .push(slider_factor(Param::SliderEncoder(None), "enc_slider"));
        let o = s.without_effect();
        assert_eq!(o.len(), 1);
        assert_eq!(
            o[0].to_string(),
            "[encoders] slider = 0.5 has no effect: factor enc_slider varies slider_encoder \
             (levels 0.005, 0.02)"
        );
        s.reset_overridden();
        assert_eq!(s.encoders.slider_mm, 0.0);
        assert!(s.without_effect().is_empty());
        assert_eq!(s.overridden().len(), 1, "still overridden, at its default");
    }

    #[test]
    fn two_chains_of_three_leave_the_setting_in_effect() {
        let mut s = Study::default();
        s.encoders.slider_mm = 0.5;
        s.factors
            .push(slider_factor(Param::SliderEncoder(Some(0)), "q1"));
        s.tolerances.push(Tolerance {
            param: Param::SliderEncoder(Some(1)),
            half_width: 0.01,
            distribution: Distribution::Uniform,
        });
        assert!(s.overridden().is_empty());
        s.factors
            .push(slider_factor(Param::SliderEncoder(Some(2)), "q3"));
        let o = s.without_effect();
        assert_eq!(o.len(), 1);
        let text = o[0].to_string();
        assert!(
            text.contains("factor q1 varies slider_encoder[1]"),
            "{text}"
        );
        assert!(
            text.contains("[tolerances] slider_encoder[2] = 0.01 sets it"),
            "{text}"
        );
        assert!(text.contains("factor q3"), "{text}");
    }
}
