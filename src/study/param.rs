//! Toleranced parameters: `link_length[2]`, `wrist_offset`, … Their base
//! names are one table (`Base`); parsing, printing and the list in messages
//! come from it.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer};
use strum::{IntoStaticStr, VariantArray};
use toml_edit::Item;

use super::schema::{Def, InvalidStudy, KeyPath, Value, write_scalar};

/// A toleranced quantity of the robot. Chain and joint indices are 0-based
/// here and 1-based in preset files (`link_length[1]` is chain index 0).
///
/// For the geometric parameters, the form without an index (`link_length`)
/// is one common-mode error: the same draw on all three chains (rods cut on
/// one jig). For the encoders, the form without an index is an encoder
/// *class*: every joint gets the same half-width, but each joint draws its
/// own independent reading error, as real encoders do.
///
/// `rail_lean_radial` and `rail_lean_tangential` lean a rail from vertical
/// about its foot (both models; `crate::kinematics::rail`); `rod_mismatch`,
/// `carriage_spacing` and `platform_spacing` are errors of a chain's pair
/// of rods and exist only in a `six_rod` study
/// (`crate::kinematics::six_rod`).
///
/// The last four exist only for a calibrated study (`[calibration]` with a
/// method): the carriage endstop offsets, a whole tower turned about the
/// centre (rail and effector joints: what the firmware's tower angle
/// models), the bed's tilt (the class form draws x and y apart) and the
/// probe's reading noise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    LinkLength(Option<u8>),
    RailRadius(Option<u8>),
    PlatformRadius(Option<u8>),
    RailAngle(u8),
    WristOffset,
    SliderEncoder(Option<u8>),
    WristEncoder(Option<u8>),
    RailLeanRadial(Option<u8>),
    RailLeanTangential(Option<u8>),
    RodMismatch(Option<u8>),
    CarriageSpacing(Option<u8>),
    PlatformSpacing(Option<u8>),
    Endstop(Option<u8>),
    TowerAngle(u8),
    BedTilt(Option<u8>),
    ProbeNoise,
}

/// The base names, in the order messages list them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, IntoStaticStr, VariantArray)]
#[strum(serialize_all = "snake_case")]
enum Base {
    LinkLength,
    RailRadius,
    PlatformRadius,
    RailAngle,
    WristOffset,
    SliderEncoder,
    WristEncoder,
    RailLeanRadial,
    RailLeanTangential,
    RodMismatch,
    CarriageSpacing,
    PlatformSpacing,
    Endstop,
    TowerAngle,
    BedTilt,
    ProbeNoise,
}

/// Which indices a base name takes.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Indices {
    /// `name[i]` (i = 1..3) or `name`.
    Chain,
    /// `name[i]` only.
    ChainOnly,
    /// `name[j]` (j = 1..2) or `name`.
    Joint,
    /// `name[k]` (k = 1 for x, 2 for y) or `name`.
    Axis,
    /// `name` only.
    None,
}

impl Base {
    fn indices(self) -> Indices {
        match self {
            Base::RailAngle | Base::TowerAngle => Indices::ChainOnly,
            Base::WristOffset | Base::ProbeNoise => Indices::None,
            Base::WristEncoder => Indices::Joint,
            Base::BedTilt => Indices::Axis,
            _ => Indices::Chain,
        }
    }
    fn name(self) -> &'static str {
        self.into()
    }
}

/// Every parameter form, for messages and the reference:
/// `link_length[i], link_length, …, wrist_encoder (i = 1..3, j = 1..2)`.
pub fn parameter_names() -> String {
    let forms: Vec<String> = Base::VARIANTS
        .iter()
        .flat_map(|b| {
            let n = b.name();
            match b.indices() {
                Indices::Chain => vec![format!("{n}[i]"), n.to_owned()],
                Indices::ChainOnly => vec![format!("{n}[i]")],
                Indices::Joint => vec![format!("{n}[j]"), n.to_owned()],
                Indices::Axis => vec![format!("{n}[k]"), n.to_owned()],
                Indices::None => vec![n.to_owned()],
            }
        })
        .collect();
    format!("{} (i = 1..3, j = 1..2, k = 1..2)", forms.join(", "))
}

/// The base names, short enough for a message line:
/// `link_length, …, rail_angle[i], … ([i]: chain, [j]: joint, [k]: axis)`
/// (`rail_angle` and `tower_angle` take an index always, the others where
/// [`parameter_names`] lists one).
fn parameter_bases() -> String {
    let names: Vec<String> = Base::VARIANTS
        .iter()
        .map(|b| match b.indices() {
            Indices::ChainOnly => format!("{}[i]", b.name()),
            _ => b.name().to_owned(),
        })
        .collect();
    format!("{} ([i]: chain, [j]: joint, [k]: axis)", names.join(", "))
}

impl Param {
    /// Parses `link_length[2]`, `wrist_offset`, ... (1-based indices).
    pub fn parse(text: &str) -> Result<Param, String> {
        let text = text.trim();
        let (name, index) = match text.find('[') {
            Some(open) => {
                let close = text
                    .strip_suffix(']')
                    .ok_or_else(|| format!("`{text}`: missing `]`"))?;
                let digits = &close[open + 1..];
                let index: u8 = digits
                    .parse()
                    .map_err(|_| format!("`{text}`: index `{digits}` is not a number"))?;
                (&text[..open], Some(index))
            }
            None => (text, None),
        };
        let unknown = || {
            format!(
                "unknown parameter `{text}`; expected one of {}",
                parameter_bases()
            )
        };
        let base = Base::VARIANTS
            .iter()
            .copied()
            .find(|b| b.name() == name)
            .ok_or_else(unknown)?;
        let chain = || -> Result<Option<u8>, String> {
            match index {
                None => Ok(None),
                Some(i @ 1..=3) => Ok(Some(i - 1)),
                Some(i) => Err(format!("`{text}`: chain index {i} is out of range 1..3")),
            }
        };
        let joint = match (base.indices(), index) {
            (Indices::Joint | Indices::Axis, Some(j @ 1..=2)) => Some(j - 1),
            (Indices::Joint, Some(j)) => {
                return Err(format!(
                    "`{text}`: wrist joint index {j} is out of range 1..2"
                ));
            }
            (Indices::Axis, Some(k)) => {
                return Err(format!(
                    "`{text}`: axis index {k} is out of range 1..2 (1: x, 2: y)"
                ));
            }
            (Indices::None, Some(_)) => return Err(unknown()),
            _ => None,
        };
        Ok(match base {
            Base::LinkLength => Param::LinkLength(chain()?),
            Base::RailRadius => Param::RailRadius(chain()?),
            Base::PlatformRadius => Param::PlatformRadius(chain()?),
            Base::RailAngle => match chain()? {
                Some(i) => Param::RailAngle(i),
                None => {
                    return Err(format!(
                        "`{text}`: rail_angle needs a rail index, e.g. rail_angle[2] \
                         (a common rotation of all rails moves nothing)"
                    ));
                }
            },
            Base::WristOffset => Param::WristOffset,
            Base::SliderEncoder => Param::SliderEncoder(chain()?),
            Base::WristEncoder => Param::WristEncoder(joint),
            Base::RailLeanRadial => Param::RailLeanRadial(chain()?),
            Base::RailLeanTangential => Param::RailLeanTangential(chain()?),
            Base::RodMismatch => Param::RodMismatch(chain()?),
            Base::CarriageSpacing => Param::CarriageSpacing(chain()?),
            Base::PlatformSpacing => Param::PlatformSpacing(chain()?),
            Base::Endstop => Param::Endstop(chain()?),
            Base::TowerAngle => match chain()? {
                Some(i) => Param::TowerAngle(i),
                None => {
                    return Err(format!(
                        "`{text}`: tower_angle needs a tower index, e.g. tower_angle[2] \
                         (a common turn of all towers moves nothing)"
                    ));
                }
            },
            Base::BedTilt => Param::BedTilt(joint),
            Base::ProbeNoise => Param::ProbeNoise,
        })
    }

    /// The parameter's name without its index (`link_length` of
    /// `link_length[2]`).
    pub fn base_name(self) -> &'static str {
        self.base().0.name()
    }

    /// The 0-based chain (or joint, or tower) index, if the parameter has one.
    pub fn index(self) -> Option<u8> {
        self.base().1
    }

    fn base(self) -> (Base, Option<u8>) {
        match self {
            Param::LinkLength(i) => (Base::LinkLength, i),
            Param::RailRadius(i) => (Base::RailRadius, i),
            Param::PlatformRadius(i) => (Base::PlatformRadius, i),
            Param::RailAngle(i) => (Base::RailAngle, Some(i)),
            Param::WristOffset => (Base::WristOffset, None),
            Param::SliderEncoder(i) => (Base::SliderEncoder, i),
            Param::WristEncoder(i) => (Base::WristEncoder, i),
            Param::RailLeanRadial(i) => (Base::RailLeanRadial, i),
            Param::RailLeanTangential(i) => (Base::RailLeanTangential, i),
            Param::RodMismatch(i) => (Base::RodMismatch, i),
            Param::CarriageSpacing(i) => (Base::CarriageSpacing, i),
            Param::PlatformSpacing(i) => (Base::PlatformSpacing, i),
            Param::Endstop(i) => (Base::Endstop, i),
            Param::TowerAngle(i) => (Base::TowerAngle, Some(i)),
            Param::BedTilt(k) => (Base::BedTilt, k),
            Param::ProbeNoise => (Base::ProbeNoise, None),
        }
    }

    /// Unit of the half-width of this parameter's tolerance in preset files.
    pub fn unit(self) -> &'static str {
        if self.is_angle() { "deg" } else { "mm" }
    }

    /// Whether the half-width is an angle (deg in files, rad in the kernel).
    pub fn is_angle(self) -> bool {
        matches!(
            self,
            Param::RailAngle(_)
                | Param::WristEncoder(_)
                | Param::TowerAngle(_)
                | Param::BedTilt(_)
                | Param::RailLeanRadial(_)
                | Param::RailLeanTangential(_)
        )
    }

    /// Whether the parameter is an error of a pair of rods, which exists
    /// only in a `six_rod` study (rod mismatch, carriage and platform
    /// spacing).
    pub fn is_six_rod(self) -> bool {
        matches!(
            self,
            Param::RodMismatch(_) | Param::CarriageSpacing(_) | Param::PlatformSpacing(_)
        )
    }

    /// Whether the parameter leans a rail.
    pub fn is_lean(self) -> bool {
        matches!(
            self,
            Param::RailLeanRadial(_) | Param::RailLeanTangential(_)
        )
    }

    pub fn is_encoder(self) -> bool {
        matches!(self, Param::SliderEncoder(_) | Param::WristEncoder(_))
    }

    /// The chain (0-based) a per-chain parameter belongs to; `None` for a
    /// common-mode parameter and for those of no chain.
    pub fn chain(self) -> Option<usize> {
        match self {
            Param::LinkLength(i)
            | Param::RailRadius(i)
            | Param::PlatformRadius(i)
            | Param::SliderEncoder(i)
            | Param::Endstop(i)
            | Param::RailLeanRadial(i)
            | Param::RailLeanTangential(i)
            | Param::RodMismatch(i)
            | Param::CarriageSpacing(i)
            | Param::PlatformSpacing(i) => i.map(usize::from),
            Param::RailAngle(i) | Param::TowerAngle(i) => Some(usize::from(i)),
            Param::WristOffset | Param::WristEncoder(_) | Param::BedTilt(_) | Param::ProbeNoise => {
                None
            }
        }
    }

    /// Whether the parameter exists only in a calibrated study (endstops,
    /// tower angles, bed tilt, probe noise).
    pub fn is_calibration(self) -> bool {
        matches!(
            self,
            Param::Endstop(_) | Param::TowerAngle(_) | Param::BedTilt(_) | Param::ProbeNoise
        )
    }

    /// Whether two parameters name an overlapping quantity in a way that is
    /// not allowed (the same encoder twice, or the same name twice).
    /// `link_length` and `link_length[1]` may coexist: a common-mode error
    /// plus an individual one, and they add.
    pub fn conflicts_with(self, other: Param) -> bool {
        if self == other {
            return true;
        }
        match (self, other) {
            (Param::SliderEncoder(a), Param::SliderEncoder(b))
            | (Param::WristEncoder(a), Param::WristEncoder(b))
            | (Param::BedTilt(a), Param::BedTilt(b)) => a.is_none() || b.is_none(),
            _ => false,
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (base, index) = self.base();
        match index {
            Some(i) => write!(f, "{}[{}]", base.name(), i + 1),
            None => f.write_str(base.name()),
        }
    }
}

impl Value for Param {
    fn kind() -> String {
        "parameter name".to_owned()
    }
    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = <String as Deserialize>::deserialize(d)?;
        Param::parse(&text).map_err(de::Error::custom)
    }
    fn write(&self, _def: &Def, item: &mut Item) {
        write_scalar(self, item, toml_edit::Value::from(self.to_string()));
    }
    fn check(&self, _def: &Def, _at: &KeyPath) -> Result<(), InvalidStudy> {
        Ok(())
    }
    fn cells(&self) -> Vec<String> {
        vec![self.to_string()]
    }
    fn set_cell(&mut self, _cell: usize, text: &str) -> Result<(), String> {
        *self = Param::parse(text)?;
        Ok(())
    }
}

impl<'de> Deserialize<'de> for Param {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <Param as Value>::deserialize(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_round_trip_through_text() {
        for text in [
            "link_length[1]",
            "link_length",
            "rail_radius[3]",
            "rail_radius",
            "platform_radius[2]",
            "platform_radius",
            "rail_angle[2]",
            "wrist_offset",
            "slider_encoder[1]",
            "slider_encoder",
            "wrist_encoder[2]",
            "wrist_encoder",
            "rail_lean_radial[1]",
            "rail_lean_radial",
            "rail_lean_tangential[3]",
            "rail_lean_tangential",
            "rod_mismatch[2]",
            "rod_mismatch",
            "carriage_spacing[1]",
            "carriage_spacing",
            "platform_spacing[3]",
            "platform_spacing",
            "endstop[3]",
            "endstop",
            "tower_angle[1]",
            "bed_tilt[2]",
            "bed_tilt",
            "probe_noise",
        ] {
            let p = Param::parse(text).unwrap();
            assert_eq!(p.to_string(), text);
        }
        assert_eq!(
            Param::parse("link_length[1]").unwrap(),
            Param::LinkLength(Some(0))
        );
    }

    #[test]
    fn bad_params_are_refused_with_the_list() {
        let e = Param::parse("link_lenght[1]").unwrap_err();
        assert!(e.contains("unknown parameter `link_lenght[1]`"), "{e}");
        assert!(e.contains("wrist_offset"), "{e}");
        assert!(e.contains("rod_mismatch, carriage_spacing"), "{e}");
        assert!(
            e.contains("rail_angle[i]") && e.ends_with("[k]: axis)"),
            "{e}"
        );
        assert!(
            Param::parse("link_length[4]")
                .unwrap_err()
                .contains("out of range 1..3")
        );
        assert!(
            Param::parse("wrist_encoder[3]")
                .unwrap_err()
                .contains("1..2")
        );
        assert!(Param::parse("rail_angle").is_err());
        assert!(Param::parse("link_length[x]").is_err());
        assert!(Param::parse("wrist_offset[1]").is_err());
        assert!(Param::parse("tower_angle").is_err());
        assert!(Param::parse("bed_tilt[3]").unwrap_err().contains("1..2"));
        assert!(Param::parse("probe_noise[1]").is_err());
    }

    #[test]
    fn the_list_names_every_form() {
        assert_eq!(
            parameter_names(),
            "link_length[i], link_length, rail_radius[i], rail_radius, \
             platform_radius[i], platform_radius, rail_angle[i], wrist_offset, slider_encoder[i], \
             slider_encoder, wrist_encoder[j], wrist_encoder, rail_lean_radial[i], rail_lean_radial, \
             rail_lean_tangential[i], rail_lean_tangential, rod_mismatch[i], rod_mismatch, \
             carriage_spacing[i], carriage_spacing, platform_spacing[i], platform_spacing, \
             endstop[i], endstop, tower_angle[i], \
             bed_tilt[k], bed_tilt, probe_noise (i = 1..3, j = 1..2, k = 1..2)"
        );
    }

    #[test]
    fn encoder_class_conflicts_with_single_encoder() {
        assert!(Param::SliderEncoder(None).conflicts_with(Param::SliderEncoder(Some(1))));
        assert!(!Param::LinkLength(None).conflicts_with(Param::LinkLength(Some(1))));
        assert!(!Param::SliderEncoder(Some(0)).conflicts_with(Param::SliderEncoder(Some(1))));
        assert!(Param::BedTilt(None).conflicts_with(Param::BedTilt(Some(0))));
        assert!(!Param::Endstop(None).conflicts_with(Param::Endstop(Some(2))));
    }
}
