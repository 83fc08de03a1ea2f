//! `[calibration]`: the firmware's delta calibration of every robot before
//! its targets are commanded (see `crate::calibration` for the model and
//! `crate::mc::calibrated` for the Monte Carlo), its settings, the probe
//! pattern as a setting, and the rules between them.

use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use toml_edit::Item;

use strum::VariantArray;

use super::schema::{
    Choice, Def, InvalidStudy, KeyPath, Rule, Unit, Value, float_value, settings_table,
};
use super::{MAX_HISTOGRAM_SETS, MonteCarloKey, Param, ROWS_PER_HISTOGRAM_SET, Study, StudyKey};
use crate::calibration::fast::MAX_POINTS;
use crate::calibration::fit::{Calibration, CalibrationError};
use crate::calibration::probe::Pattern;
use crate::calibration::{Machine, Method};
use crate::kinematics::Robot;

/// The most targets per robot of a calibrated study: a robot's targets are
/// evaluated together (for `ed`), so each worker holds them all (about
/// 300 bytes each).
pub const MAX_TARGETS_PER_ROBOT: u32 = 100_000;
/// The largest probe offset from the platform's reference point, per axis,
/// mm: a probe mounted on the effector.
pub const MAX_PROBE_OFFSET_MM: f64 = 100.0;

/// The calibration method as a preset setting (a closed set of names).
impl Choice for Method {
    const WHAT: &'static str = "calibration method";
    fn all() -> &'static [Self] {
        Method::VARIANTS
    }
    fn name(self) -> &'static str {
        Method::name(self)
    }
}

settings_table! {
    /// The firmware's calibration: every robot is probed and its geometry
    /// fitted before its targets are commanded with the fitted geometry.
    pub struct CalibrationSettings / CalibrationKey {
        /// What the firmware fits: `none` (no calibration: the study as without this table),
        /// `endstops3`, `radius4`, `standard6` (+ two tower angles), `rod7` (+ rod),
        /// `tilt8` (standard6 + bed tilt), `full9` (standard6 + rod + tilt).
        Method => method: Method = Method::None,
            Def::optional("method").tui("method");
        /// The probe points: `rrf10`, `klipper7`, or an array of [x, y] points (mm).
        Pattern => pattern: Pattern = Pattern::Rrf10,
            Def::optional("pattern").tui("pattern");
        /// Radius of a named pattern (default: the workspace radius); refused with
        /// explicit points, whose radius is their own.
        ProbeRadius => probe_radius_mm: Option<f64> = None,
            Def::optional("probe_radius").unit(Unit::Mm).rule(Rule::POSITIVE).tui("probe radius");
        /// Standard deviation of one probe reading (normal), unless a factor or
        /// tolerance names `probe_noise`; 3σ is held to a `probe_noise` half-width's rule (≤ 1 mm).
        ProbeNoise => probe_noise_mm: f64 = 0.005,
            Def::optional("probe_noise").unit(Unit::Mm).rule(Rule::NON_NEGATIVE).tui("probe noise");
        /// A systematic error of every probe reading (the probe's trigger height).
        ProbeBias => probe_bias_mm: Option<f64> = None,
            Def::optional("probe_bias").unit(Unit::Mm).rule(Rule::between(-0.025, 0.025)).tui("probe bias");
        /// Where the probe's tip is, [x, y, z] in the platform frame from its reference point
        /// (absent: at it). The firmware compensates it as if the platform did not rotate, so a
        /// tilt of a `six_rod` platform enters the readings as it does on a real effector.
        ProbeOffset => probe_offset_mm: Option<[f64; 3]> = None,
            Def::optional("probe_offset").unit(Unit::Mm).rule(Rule::between(-MAX_PROBE_OFFSET_MM, MAX_PROBE_OFFSET_MM)).tui("probe offset");
    }
}

impl CalibrationSettings {
    /// The probe pattern's radius for `study`: a named pattern's
    /// `probe_radius` (default: the workspace radius); for explicit points,
    /// their largest distance from the centre (the fit's angle columns are
    /// scaled by it, so its condition number is the points' own).
    pub fn probe_radius(&self, study: &Study) -> f64 {
        match &self.pattern {
            Pattern::Points(points) => points.iter().fold(0.0, |m, p| m.max(p[0].hypot(p[1]))),
            Pattern::Rrf10 | Pattern::Klipper7 => {
                self.probe_radius_mm.unwrap_or(study.workspace.radius_mm)
            }
        }
    }

    /// The probe's tip from the platform's reference point, platform frame, mm.
    pub fn probe_offset(&self) -> [f64; 3] {
        self.probe_offset_mm.unwrap_or([0.0; 3])
    }

    /// The probe bias, mm (0 when not given).
    pub fn bias_mm(&self) -> f64 {
        self.probe_bias_mm.unwrap_or(0.0)
    }
}

/// Where a calibrated study's probe noise comes from: what the Monte Carlo
/// draws for every probe reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ProbeNoise<'a> {
    /// `[calibration] probe_noise`: normal with this σ, mm (half-width 3σ).
    Setting { sigma_mm: f64 },
    /// The fixed tolerance naming `probe_noise`, which replaces the setting.
    Tolerance(&'a super::Tolerance),
    /// The factor naming `probe_noise`: its level sets it per configuration.
    Factor(&'a super::Factor),
}

impl ProbeNoise<'_> {
    /// σ of one reading, mm: at the factor's low and high level (the same
    /// twice for a setting or tolerance).
    pub fn sigma_mm(&self) -> (f64, f64) {
        match self {
            ProbeNoise::Setting { sigma_mm } => (*sigma_mm, *sigma_mm),
            ProbeNoise::Tolerance(t) => {
                let s = t.half_width * t.distribution.unit_std();
                (s, s)
            }
            ProbeNoise::Factor(f) => {
                let unit = f.distribution.unit_std();
                (f.low * unit, f.high * unit)
            }
        }
    }
}

impl Study {
    /// The probe noise a calibrated study simulates (`None` without
    /// calibration): a factor or tolerance naming `probe_noise`, else
    /// `[calibration] probe_noise`.
    pub fn probe_noise(&self) -> Option<ProbeNoise<'_>> {
        let c = self.calibrated()?;
        if let Some(f) = self.factors.iter().find(|f| f.param == Param::ProbeNoise) {
            return Some(ProbeNoise::Factor(f));
        }
        if let Some(t) = self
            .tolerances
            .iter()
            .find(|t| t.param == Param::ProbeNoise)
        {
            return Some(ProbeNoise::Tolerance(t));
        }
        Some(ProbeNoise::Setting {
            sigma_mm: c.probe_noise_mm,
        })
    }

    /// The calibration, when the study has one with a method (`none` is
    /// the study without calibration).
    pub fn calibrated(&self) -> Option<&CalibrationSettings> {
        self.calibration
            .as_ref()
            .filter(|c| c.method != Method::None)
    }

    /// The bed plane of a calibrated study: the bottom of the working
    /// cylinder, mm.
    pub fn bed_z_mm(&self) -> f64 {
        self.workspace.z_min_mm
    }

    /// The firmware's calibration of this study's nominal machine (`None`
    /// without one).
    pub fn calibration_setup(&self) -> Option<Result<Calibration, CalibrationError>> {
        let c = self.calibrated()?;
        Some(Calibration::new(
            c.method,
            Machine::new(Robot::nominal(&self.geometry)),
            &c.pattern,
            c.probe_radius(self),
            self.bed_z_mm(),
        ))
    }

    /// Rows the statistics table keeps per configuration: the responses,
    /// and for a calibrated study also the uncalibrated responses and the
    /// calibration's own rows (see `crate::mc::calibrated::Rows`).
    pub fn table_rows(&self) -> usize {
        let responses = self.responses().len();
        match self.calibrated() {
            Some(c) => 2 * responses + 2 + c.method.parameters().len(),
            None => responses,
        }
    }
}

fn at(key: super::CalibrationKey) -> KeyPath {
    KeyPath::of::<Study>(StudyKey::Calibration(key))
}

/// The rules of `[calibration]` and of the calibration parameters.
/// Largest half-width of the probe noise, mm (a factor's, a tolerance's,
/// or 3σ of `[calibration] probe_noise`; Klipper calls more than 0.025 mm
/// of scatter unusable).
pub const MAX_PROBE_NOISE_MM: f64 = 1.0;

pub(super) fn validate(study: &Study) -> Result<(), InvalidStudy> {
    let Some(c) = study.calibrated() else {
        return no_calibration_parameters(study);
    };
    use super::CalibrationKey as K;
    let pattern = at(K::Pattern);
    let radius = c.probe_radius(study);
    let limit = study.workspace.radius_mm;
    match &c.pattern {
        Pattern::Points(_) if c.probe_radius_mm.is_some() => {
            return Err(InvalidStudy::new(
                at(K::ProbeRadius),
                "is the radius of a named pattern (rrf10, klipper7); explicit probe points are \
                 where they are written: remove `probe_radius`",
            ));
        }
        Pattern::Points(points) => {
            if points.len() > MAX_POINTS {
                return Err(InvalidStudy::new(
                    pattern,
                    format!("{} probe points: at most {MAX_POINTS}", points.len()),
                ));
            }
            for p in points {
                let r = p[0].hypot(p[1]);
                if r > limit * (1.0 + 1e-12) {
                    return Err(InvalidStudy::new(
                        pattern,
                        format!(
                            "probe point [{}, {}] is {r:.3} mm from the centre, outside the working \
                             cylinder (workspace.radius = {limit} mm): the bed is probed where the robot works",
                            p[0], p[1]
                        ),
                    ));
                }
            }
        }
        Pattern::Rrf10 | Pattern::Klipper7 if radius > limit * (1.0 + 1e-12) => {
            let key = if c.probe_radius_mm.is_some() {
                at(K::ProbeRadius)
            } else {
                pattern
            };
            return Err(InvalidStudy::new(
                key,
                format!(
                    "probe radius {radius} mm is outside the working cylinder (workspace.radius = {limit} mm): \
                     the bed is probed where the robot works"
                ),
            ));
        }
        _ => {}
    }
    // σ of a normal noise, whose half-width is 3σ: bounded by the rule of a
    // factor or tolerance naming `probe_noise` (its half-width)
    let sigma = c.probe_noise_mm;
    let half_width = 3.0 * sigma;
    if half_width > MAX_PROBE_NOISE_MM {
        return Err(InvalidStudy::new(
            at(K::ProbeNoise),
            format!(
                "σ = {sigma:?} mm is a normal noise of half-width 3σ = {half_width:?} mm; that \
                 half-width must be from 0 to {MAX_PROBE_NOISE_MM} mm: a probe that scatters more \
                 cannot calibrate"
            ),
        ));
    }
    if let Some(Err(e)) = study.calibration_setup() {
        let key = match e {
            CalibrationError::TooFewPoints { .. }
            | CalibrationError::Unreachable { .. }
            | CalibrationError::Singular { .. } => at(K::Pattern),
        };
        let message = match &e {
            CalibrationError::TooFewPoints { points, params } => format!(
                "{points} probe points cannot fit the {params} parameters of {} (at least {params} are needed)",
                c.method
            ),
            _ => e.to_string(),
        };
        return Err(InvalidStudy::new(key, message));
    }
    let mc = &study.monte_carlo;
    if mc.positions > MAX_TARGETS_PER_ROBOT {
        return Err(InvalidStudy::new(
            KeyPath::of::<Study>(StudyKey::MonteCarlo(MonteCarloKey::Positions)),
            format!(
                "{} targets per robot: a calibrated study evaluates each robot's targets together, \
                 at most {MAX_TARGETS_PER_ROBOT}",
                mc.positions
            ),
        ));
    }
    let rows = study.table_rows() as u64;
    let sets = u64::from(mc.replicates) * study.configurations() as u64;
    let most = MAX_HISTOGRAM_SETS * ROWS_PER_HISTOGRAM_SET / rows;
    if sets > most {
        return Err(InvalidStudy::new(
            KeyPath::of::<Study>(StudyKey::MonteCarlo(MonteCarloKey::Replicates)),
            format!(
                "replicates × configurations = {sets} is more than {most} for a calibrated study: every one \
                 keeps {rows} histograms (calibrated, uncalibrated and the fit's), so use fewer replicates or factors"
            ),
        ));
    }
    Ok(())
}

/// Without a calibration method, the calibration parameters mean nothing.
fn no_calibration_parameters(study: &Study) -> Result<(), InvalidStudy> {
    let message = |p: Param| {
        format!(
            "`{p}` is a calibration parameter: it needs `[calibration] method` (e.g. \"standard6\")"
        )
    };
    for t in &study.tolerances {
        if t.param.is_calibration() {
            return Err(InvalidStudy::new(
                KeyPath::of::<Study>(StudyKey::Tolerances).param(t.param),
                message(t.param),
            ));
        }
    }
    for (i, f) in study.factors.iter().enumerate() {
        if f.param.is_calibration() {
            return Err(InvalidStudy::new(
                KeyPath::of::<Study>(StudyKey::Factors)
                    .element(i, Some(&f.name))
                    .then::<super::Factor>(super::FactorKey::Param),
                message(f.param),
            ));
        }
    }
    Ok(())
}

/// One probe point, `[x, y]` (mm): exactly two numbers, so that a third
/// coordinate (which the fit would not use) is refused, not dropped.
struct Point([f64; 2]);

impl<'de> de::Deserialize<'de> for Point {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct PointVisitor;
        const EXPECTED: &str = "a probe point [x, y] of two numbers (mm)";
        impl<'de> Visitor<'de> for PointVisitor {
            type Value = Point;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Point, A::Error> {
                let mut xy = [0.0; 2];
                for (i, v) in xy.iter_mut().enumerate() {
                    *v = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &EXPECTED))?;
                }
                let mut n = 2;
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    n += 1;
                }
                if n > 2 {
                    return Err(de::Error::invalid_length(n, &EXPECTED));
                }
                Ok(Point(xy))
            }
        }
        d.deserialize_seq(PointVisitor)
    }
}

/// A probe pattern by name, or its points.
impl Value for Pattern {
    fn kind() -> String {
        "`rrf10` | `klipper7` | array of [x, y]".to_owned()
    }

    fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct PatternVisitor;
        impl<'de> Visitor<'de> for PatternVisitor {
            type Value = Pattern;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("`rrf10`, `klipper7` or an array of [x, y] points (mm)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Pattern, E> {
                match v {
                    "rrf10" => Ok(Pattern::Rrf10),
                    "klipper7" => Ok(Pattern::Klipper7),
                    _ => Err(E::custom(format!(
                        "unknown probe pattern `{v}`; expected rrf10, klipper7 or an array of [x, y] points"
                    ))),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Pattern, A::Error> {
                let mut points = Vec::new();
                while let Some(Point(p)) = seq.next_element::<Point>()? {
                    points.push(p);
                }
                Ok(Pattern::Points(points))
            }
        }
        d.deserialize_any(PatternVisitor)
    }

    fn write(&self, _def: &Def, item: &mut Item) {
        let new = match self {
            Pattern::Rrf10 => toml_edit::Value::from("rrf10"),
            Pattern::Klipper7 => toml_edit::Value::from("klipper7"),
            Pattern::Points(points) => toml_edit::Value::Array(
                points
                    .iter()
                    .map(|p| {
                        toml_edit::Value::Array(
                            [float_value(p[0]), float_value(p[1])].into_iter().collect(),
                        )
                    })
                    .collect(),
            ),
        };
        super::schema::write_scalar(self, item, new);
    }

    fn check(&self, def: &Def, at: &KeyPath) -> Result<(), InvalidStudy> {
        if let Pattern::Points(points) = self {
            for (i, p) in points.iter().enumerate() {
                for x in p {
                    Rule::Any
                        .check_float(*x, def.key, Unit::Mm)
                        .map_err(|m| InvalidStudy::new(at.element(i, None), m))?;
                }
            }
        }
        Ok(())
    }

    fn cells(&self) -> Vec<String> {
        vec![match self {
            Pattern::Rrf10 => "rrf10".to_owned(),
            Pattern::Klipper7 => "klipper7".to_owned(),
            Pattern::Points(p) => format!("{} points", p.len()),
        }]
    }

    fn is_choice() -> bool {
        true
    }

    /// rrf10 → klipper7 → rrf10; explicit points (set in the file) → rrf10.
    fn cycle(&mut self) {
        *self = match self {
            Pattern::Rrf10 => Pattern::Klipper7,
            _ => Pattern::Rrf10,
        };
    }
}
