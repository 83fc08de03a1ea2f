//! The serde types of the preset file format: one struct per TOML table,
//! `deny_unknown_fields` everywhere, and the conversion of a parsed file into
//! a [`Study`] (the only checks done here are the ones the schema itself
//! implies, such as `max_um` versus `max_arcsec`; every semantic rule lives in
//! [`Study::validate`]).

use std::fmt;

use serde::Deserialize;
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use toml::Spanned;

use crate::study::{
    AnalysisSettings, CHAINS, Check, Distribution, Encoders, Factor, Geometry, InvalidStudy,
    MonteCarlo, Param, Response, Statistic, Study, Tolerance, Workspace,
};

/// The whole preset file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PresetFile {
    name: String,
    #[serde(default)]
    description: String,
    geometry: GeometryToml,
    workspace: WorkspaceToml,
    monte_carlo: MonteCarloToml,
    #[serde(default)]
    analysis: AnalysisToml,
    #[serde(default)]
    encoders: EncodersToml,
    #[serde(default)]
    tolerances: TolerancesToml,
    #[serde(default)]
    factor: Vec<FactorToml>,
    #[serde(default)]
    check: Vec<CheckToml>,
}

/// `[geometry]`, mm and degrees.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometryToml {
    link_length: PerChain,
    rail_radius: PerChain,
    platform_radius: PerChain,
    #[serde(default = "default_rail_angle")]
    rail_angle: PerChain,
    wrist_offset: f64,
}

fn default_rail_angle() -> PerChain {
    PerChain(Geometry::default().rail_angle_deg)
}

/// `[workspace]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorkspaceToml {
    radius: f64,
    z_min: f64,
    z_max: f64,
    wrist_tilt: f64,
}

/// `[monte_carlo]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MonteCarloToml {
    positions: u32,
    samples: u32,
    #[serde(default = "default_replicates")]
    replicates: u32,
    #[serde(default = "default_seed")]
    seed: u64,
    #[serde(default = "default_crn")]
    common_random_numbers: bool,
}

fn default_replicates() -> u32 {
    MonteCarlo::default().replicates
}
fn default_seed() -> u64 {
    MonteCarlo::default().seed
}
fn default_crn() -> bool {
    MonteCarlo::default().common_random_numbers
}

/// `[analysis]`: optional, and so is each of its keys.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct AnalysisToml {
    statistic: Statistic,
    pool_order: u32,
    alpha: f64,
}

impl Default for AnalysisToml {
    fn default() -> Self {
        let a = AnalysisSettings::default();
        AnalysisToml {
            statistic: a.statistic,
            pool_order: a.pool_order,
            alpha: a.alpha,
        }
    }
}

/// `[encoders]`: optional, and so is each of its keys.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct EncodersToml {
    slider: f64,
    wrist: f64,
}

impl Default for EncodersToml {
    fn default() -> Self {
        let e = Encoders::default();
        EncodersToml {
            slider: e.slider_mm,
            wrist: e.wrist_deg,
        }
    }
}

/// `[[factor]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FactorToml {
    name: String,
    parameter: Param,
    low: f64,
    high: f64,
    #[serde(default)]
    distribution: Distribution,
}

/// `[[check]]`: exactly one of `max_um` / `max_arcsec`, checked in
/// [`PresetFile::into_study`] because the right one depends on the response.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckToml {
    response: ResponseToml,
    statistic: Statistic,
    max_um: Option<f64>,
    max_arcsec: Option<f64>,
}

/// A response name, refused with the list of valid names.
#[derive(Debug)]
struct ResponseToml(Response);

impl<'de> Deserialize<'de> for ResponseToml {
    fn deserialize<D: de::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        Response::parse(&text).map(ResponseToml).ok_or_else(|| {
            let names: Vec<&str> = Response::ALL.iter().map(|r| r.name()).collect();
            de::Error::custom(format!(
                "unknown response `{text}`; expected one of {}",
                names.join(", ")
            ))
        })
    }
}

/// A per-chain value: one number for all three chains, or an array of 3.
#[derive(Debug, Clone, Copy)]
struct PerChain([f64; CHAINS]);

impl<'de> Deserialize<'de> for PerChain {
    fn deserialize<D: de::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct PerChainVisitor;
        impl<'de> Visitor<'de> for PerChainVisitor {
            type Value = PerChain;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers (one per chain)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<PerChain, E> {
                Ok(PerChain([v; CHAINS]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<PerChain, E> {
                Ok(PerChain([v as f64; CHAINS]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<PerChain, E> {
                Ok(PerChain([v as f64; CHAINS]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PerChain, A::Error> {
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
                Ok(PerChain(out))
            }
        }
        deserializer.deserialize_any(PerChainVisitor)
    }
}

/// `[tolerances]`, kept in document order (the toml map is sorted by key,
/// so the entries are re-sorted by their position in the text).
#[derive(Debug, Default)]
struct TolerancesToml(Vec<(Param, ToleranceToml)>);

impl<'de> Deserialize<'de> for TolerancesToml {
    fn deserialize<D: de::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct TolerancesVisitor;
        impl<'de> Visitor<'de> for TolerancesVisitor {
            type Value = TolerancesToml;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a table of `\"parameter\" = half-width` entries")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TolerancesToml, A::Error> {
                let mut entries: Vec<(Spanned<Param>, ToleranceToml)> = Vec::new();
                while let Some(key) = map.next_key::<Spanned<Param>>()? {
                    let value = map.next_value::<ToleranceToml>()?;
                    entries.push((key, value));
                }
                entries.sort_by_key(|(k, _)| k.span().start);
                Ok(TolerancesToml(
                    entries
                        .into_iter()
                        .map(|(k, v)| (k.into_inner(), v))
                        .collect(),
                ))
            }
        }
        deserializer.deserialize_map(TolerancesVisitor)
    }
}

/// One `[tolerances]` value: a number (uniform) or
/// `{ half_width = …, distribution = "…" }`.
#[derive(Debug)]
struct ToleranceToml {
    half_width: f64,
    distribution: Distribution,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ToleranceTableToml {
    half_width: f64,
    #[serde(default)]
    distribution: Distribution,
}

impl<'de> Deserialize<'de> for ToleranceToml {
    fn deserialize<D: de::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ToleranceVisitor;
        impl ToleranceVisitor {
            fn uniform(half_width: f64) -> ToleranceToml {
                ToleranceToml {
                    half_width,
                    distribution: Distribution::Uniform,
                }
            }
        }
        impl<'de> Visitor<'de> for ToleranceVisitor {
            type Value = ToleranceToml;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "a half-width (number) or a table `{ half_width = …, distribution = \"…\" }`",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ToleranceToml, E> {
                Ok(Self::uniform(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ToleranceToml, E> {
                Ok(Self::uniform(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ToleranceToml, E> {
                Ok(Self::uniform(v as f64))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ToleranceToml, A::Error> {
                let t =
                    ToleranceTableToml::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(ToleranceToml {
                    half_width: t.half_width,
                    distribution: t.distribution,
                })
            }
        }
        deserializer.deserialize_any(ToleranceVisitor)
    }
}

impl PresetFile {
    /// The study this file describes. Errors here are the schema rules that
    /// serde cannot express; they name the preset key like
    /// [`Study::validate`] does.
    pub(crate) fn into_study(self) -> Result<Study, InvalidStudy> {
        let mut checks = Vec::with_capacity(self.check.len());
        for (i, c) in self.check.into_iter().enumerate() {
            let response = c.response.0;
            let key = |k: &str| format!("check[{}].{k}", i + 1);
            let (right, wrong, unit, kind) = if response.is_angle() {
                ("max_arcsec", "max_um", "arcsec", "an angle")
            } else {
                ("max_um", "max_arcsec", "µm", "a length")
            };
            let (right_value, wrong_value) = if response.is_angle() {
                (c.max_arcsec, c.max_um)
            } else {
                (c.max_um, c.max_arcsec)
            };
            if wrong_value.is_some() {
                return Err(InvalidStudy {
                    key: key(wrong),
                    message: format!(
                        "`{response}` is {kind} response: give its limit as `{right}` ({unit}), not `{wrong}`"
                    ),
                });
            }
            let Some(limit) = right_value else {
                return Err(InvalidStudy {
                    key: format!("check[{}]", i + 1),
                    message: format!(
                        "missing required key `{right}` (the {unit} limit of {kind} response `{response}`)"
                    ),
                });
            };
            checks.push(Check {
                response,
                statistic: c.statistic,
                limit,
            });
        }
        let g = self.geometry;
        let w = self.workspace;
        let mc = self.monte_carlo;
        Ok(Study {
            name: self.name,
            description: self.description,
            geometry: Geometry {
                link_length_mm: g.link_length.0,
                rail_radius_mm: g.rail_radius.0,
                platform_radius_mm: g.platform_radius.0,
                rail_angle_deg: g.rail_angle.0,
                wrist_offset_mm: g.wrist_offset,
            },
            workspace: Workspace {
                radius_mm: w.radius,
                z_min_mm: w.z_min,
                z_max_mm: w.z_max,
                wrist_tilt_deg: w.wrist_tilt,
            },
            monte_carlo: MonteCarlo {
                positions: mc.positions,
                samples: mc.samples,
                replicates: mc.replicates,
                seed: mc.seed,
                common_random_numbers: mc.common_random_numbers,
            },
            analysis: AnalysisSettings {
                statistic: self.analysis.statistic,
                pool_order: self.analysis.pool_order,
                alpha: self.analysis.alpha,
            },
            encoders: Encoders {
                slider_mm: self.encoders.slider,
                wrist_deg: self.encoders.wrist,
            },
            tolerances: self
                .tolerances
                .0
                .into_iter()
                .map(|(param, t)| Tolerance {
                    param,
                    half_width: t.half_width,
                    distribution: t.distribution,
                })
                .collect(),
            factors: self
                .factor
                .into_iter()
                .map(|f| Factor {
                    name: f.name,
                    param: f.parameter,
                    low: f.low,
                    high: f.high,
                    distribution: f.distribution,
                })
                .collect(),
            checks,
        })
    }
}
