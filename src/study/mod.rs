//! The validated study: the one input of the engine, the analysis and the reports.
//!
//! A [`Study`] is what a preset file means once it has been parsed and
//! checked. Every setting of the file is defined once, below, with
//! `schema::settings_table!`: its field, default, key, rule and explorer
//! label; reading, writing, the explorer's setup rows and the reference's key
//! table come from those lines (see [`schema`]). `crate::preset` owns the
//! text (spans, file errors); `validate` holds the rules between settings,
//! one function per section, so the explorer validates an edit with the very
//! same rules as `deltatol run`. Inputs are millimetres and degrees; outputs
//! (responses, check limits) are micrometres and arcseconds.

pub mod calibration;
mod choice;
pub mod cost;
pub mod design;
mod lists;
mod overridden;
mod param;
pub mod schema;
mod six_rod;
pub mod sobol;
#[cfg(test)]
mod tests;
mod validate;

pub use crate::analysis::MAX_FACTORS;
pub use crate::analysis::names::{RESERVED_NAMES, check_name};
pub use crate::kinematics::{CHAINS, WRIST_JOINTS};
pub use calibration::{CalibrationKey, CalibrationSettings, ProbeNoise};
pub use choice::{Distribution, Model, Response, Statistic};
pub use cost::{GradeCosts, GradeSystem, Reciprocal, ReciprocalKey};
pub use lists::{
    Basis, Check, CheckKey, CheckVerdict, LimitMismatch, Spread, SpreadKey, Tolerance,
};
pub use overridden::{Overridden, OverriddenBy};
pub use param::{Param, parameter_names};
pub use schema::{InvalidStudy, KeyPath, Segment};

use crate::analysis::{ALPHA_MAX, ALPHA_MIN};
use crate::kinematics::{Robot, thesis};
use schema::{Def, Rule, Unit, settings_table};

/// The significance level of the analysis as a setting: the analysis's own
/// range, `0.0001 ≤ alpha ≤ 0.5` (for `[analysis] alpha` and `deltatol
/// analyze --alpha`).
pub const ALPHA: Rule = Rule::between(ALPHA_MIN, ALPHA_MAX);
/// Largest dimension of the robot or its working volume, mm: 10 m. Beyond
/// it the error (µm) of a part that size is below the floating-point
/// resolution of its coordinates.
pub const MAX_DIMENSION_MM: f64 = 10_000.0;
/// A length: `0 < x ≤ 10 m`.
const LENGTH: Rule = Rule::Range {
    min: schema::Bound::Exclusive(0.0),
    max: schema::Bound::Inclusive(MAX_DIMENSION_MM),
};
/// A length that may be zero: `0 ≤ x ≤ 10 m`.
const LENGTH_OR_ZERO: Rule = Rule::between(0.0, MAX_DIMENSION_MM);
/// Unreplicated designs pool interactions of this order and up; main
/// effects are never pooled (for `[analysis] pool_order` and `--pool-order`).
pub const POOL_ORDER: Rule = Rule::at_least(2.0);
/// Largest replicates × configurations: each keeps 9 × 258 histogram counts
/// in the table (u64) and in every worker thread's two round buffers (u32,
/// or u64 in runs whose rounds could reach 2³² trials per configuration):
/// about 150 MB per u64 copy here.
pub const MAX_HISTOGRAM_SETS: u64 = 8192;
/// The rows (responses) per histogram set [`MAX_HISTOGRAM_SETS`] is sized
/// for; a calibrated study keeps more per configuration and is allowed
/// proportionally fewer sets.
pub const ROWS_PER_HISTOGRAM_SET: u64 = 9;
/// Largest number of samples of one run.
pub const MAX_SAMPLES: u64 = 1_000_000_000_000_000;
/// Largest number of replicates.
pub const MAX_REPLICATES: u32 = 1000;

settings_table! {
    /// A study: what a preset file means once it is read and checked.
    pub struct Study / StudyKey {
        /// Name of the study, in reports and the explorer.
        Name => name: String = String::new(),
            Def::required("name").rule(Rule::NotBlank);
        /// One line, shown by `deltatol presets`.
        Description => description: String = String::new(),
            Def::optional("description");
        /// Nominal geometry, mm and degrees.
        Geometry(GeometryKey) => geometry: Geometry = Geometry::default(),
            Def::required("geometry").section("Nominal geometry (mm, deg)", 4);
        /// The working volume.
        Workspace(WorkspaceKey) => workspace: Workspace = Workspace::default(),
            Def::required("workspace").section("Working volume (mm, deg)", 5);
        /// How much to simulate.
        MonteCarlo(MonteCarloKey) => monte_carlo: MonteCarlo = MonteCarlo::default(),
            Def::required("monte_carlo").section("Monte Carlo", 3);
        /// The factorial analysis.
        Analysis(AnalysisKey) => analysis: AnalysisSettings = AnalysisSettings::default(),
            Def::optional("analysis");
        /// Fixed accuracy (half-width, uniform) of the encoders no factor or tolerance names.
        Encoders(EncodersKey) => encoders: Encoders = Encoders::default(),
            Def::optional("encoders").section("Encoders ±", 1);
        /// Fixed tolerances of parameters that are not factors; a parameter in neither is exact.
        Tolerances => tolerances: Vec<Tolerance> = Vec::new(),
            Def::optional("tolerances").section("Fixed tolerances ±", 2);
        /// The factors, 0 to 12; their order sets the letters a, b, c, …
        Factors => factors: Vec<Factor> = Vec::new(),
            Def::optional("factor").section("Factors", 0);
        /// Pass/fail requirements every configuration must meet.
        Checks => checks: Vec<Check> = Vec::new(),
            Def::optional("check");
        /// A regular fraction of the 2^k design (absent: the full design).
        Design(design::DesignKey) => design: Option<design::DesignSettings> = None,
            Def::optional("design").section("Design: a fraction (empty: full 2^k)", 6);
        /// The firmware's delta calibration of every robot (absent: none).
        Calibration(CalibrationKey) => calibration: Option<CalibrationSettings> = None,
            Def::optional("calibration").section("Calibration (method none: uncalibrated)", 7);
        /// `deltatol sobol`: groups of inputs (absent: only the built-in ones) and a calibrated study's samples per robot.
        Sobol(sobol::SobolKey) => sobol: Option<sobol::SobolSettings> = None,
            Def::optional("sobol");
    }
}

settings_table! {
    /// Nominal geometry of the robot, mm and degrees.
    pub struct Geometry / GeometryKey {
        /// l_i, the diagonal rods (one number for all chains, or one per chain).
        LinkLength => link_length_mm: [f64; CHAINS] = [thesis::LINK_LENGTH_MM; CHAINS],
            Def::required("link_length").unit(Unit::Mm).rule(LENGTH).tui("link_length");
        /// s_i, rail radius: the slider joints' distance from the centre.
        RailRadius => rail_radius_mm: [f64; CHAINS] = [thesis::RAIL_RADIUS_MM; CHAINS],
            Def::required("rail_radius").unit(Unit::Mm).rule(LENGTH).tui("rail_radius");
        /// Rp_i, the platform joints' distance from the tool centre.
        PlatformRadius => platform_radius_mm: [f64; CHAINS] = [thesis::PLATFORM_RADIUS_MM; CHAINS],
            Def::required("platform_radius").unit(Unit::Mm).rule(LENGTH_OR_ZERO).tui("platform_rad");
        /// φ_i, the rails' angles about the vertical axis.
        RailAngle => rail_angle_deg: [f64; CHAINS] = thesis::RAIL_ANGLE_DEG,
            Def::optional("rail_angle").unit(Unit::Deg).rule(Rule::between(-360.0, 360.0)).tui("rail_angle");
        /// h, platform to agile-eye centre.
        WristOffset => wrist_offset_mm: f64 = thesis::WRIST_OFFSET_MM,
            Def::required("wrist_offset").unit(Unit::Mm).rule(LENGTH).tui("wrist_offset");
        /// `parallelogram`: each chain one ideal link, the platform only translates;
        /// `six_rod`: two rods per chain, the platform can tilt and twist (docs/six-rod.md).
        /// (Absent: `parallelogram`, today's model bit for bit.)
        Model => model: Option<Model> = None,
            Def::optional("model").tui("model");
        /// d_i, the centre-to-centre distance of the two rods of a pair, at the carriage and
        /// at the platform (required for `six_rod`; neighbouring pairs must not collide).
        RodSpacing => rod_spacing_mm: Option<[f64; CHAINS]> = None,
            Def::optional("rod_spacing").unit(Unit::Mm).rule(LENGTH).tui("rod_spacing");
    }
}

settings_table! {
    /// The working volume: a vertical cylinder, plus the wrist tilt range.
    pub struct Workspace / WorkspaceKey {
        /// Radius of the working cylinder.
        Radius => radius_mm: f64 = 80.0,
            Def::required("radius").unit(Unit::Mm).rule(LENGTH_OR_ZERO).tui("radius");
        /// Bottom of the cylinder, measured up from the rail base; 0 < z_min < z_max.
        ZMin => z_min_mm: f64 = 200.0,
            Def::required("z_min").unit(Unit::Mm).rule(Rule::at_most(MAX_DIMENSION_MM)).tui("z_min");
        /// Top of the cylinder.
        ZMax => z_max_mm: f64 = 400.0,
            Def::required("z_max").unit(Unit::Mm).rule(Rule::at_most(MAX_DIMENSION_MM)).tui("z_max");
        /// Wrist targets are uniform in ±wrist_tilt.
        WristTilt => wrist_tilt_deg: f64 = 30.0,
            Def::required("wrist_tilt").unit(Unit::Deg).tui("wrist_tilt")
                .rule(Rule::Range { min: schema::Bound::Inclusive(0.0), max: schema::Bound::Exclusive(80.0) });
    }
}

settings_table! {
    /// How much to simulate, and with which random numbers.
    pub struct MonteCarlo / MonteCarloKey {
        /// Random target positions per configuration and replicate (in a
        /// calibrated study: the targets of each robot).
        Positions => positions: u32 = 100,
            Def::required("positions").rule(Rule::at_least(1.0)).tui("positions");
        /// Trials (robots drawn from the tolerance distributions) per position
        /// (in a calibrated study: the robots per configuration and replicate,
        /// each commanded to its `positions` targets).
        Samples => samples: u32 = 1000,
            Def::required("samples").rule(Rule::at_least(1.0)).tui("samples");
        /// Independent repetitions of the whole design.
        Replicates => replicates: u32 = 1,
            Def::optional("replicates").rule(Rule::between(1.0, MAX_REPLICATES as f64)).tui("replicates");
        /// Seed of every random stream.
        Seed => seed: u64 = 1,
            Def::optional("seed").tui("seed");
        /// The same random draws in every configuration (sharper effects).
        CommonRandomNumbers => common_random_numbers: bool = true,
            Def::optional("common_random_numbers").tui("common rn");
        /// Adaptive stopping: go on in rounds until a statistic is known well enough,
        /// `positions` being the cap.
        Until(UntilKey) => until: Option<Until> = None,
            Def::optional("until").inline();
    }
}

settings_table! {
    /// `[monte_carlo] until = { … }`: the run stops after the first round at
    /// which the watched statistic's 95 % half-width (2u, GUM Supplement 1
    /// §7.9) is within the tolerance in every configuration.
    pub struct Until / UntilKey {
        /// The response watched.
        Response => response: Response = Response::Et,
            Def::required("response");
        /// Its statistic.
        Statistic => statistic: Statistic = Statistic::P95,
            Def::required("statistic");
        /// Largest 95 % half-width, for a length response (ex … shift).
        ToleranceUm => tolerance_um: Option<f64> = None,
            Def::optional("tolerance_um").unit(Unit::Um).rule(Rule::POSITIVE);
        /// The same for an angle response (roll, pitch, twist, tilt, wrist_*).
        ToleranceArcsec => tolerance_arcsec: Option<f64> = None,
            Def::optional("tolerance_arcsec").unit(Unit::Arcsec).rule(Rule::POSITIVE);
    }
}

impl Until {
    /// The tolerance in the response's unit (µm or arcsec), if given in it.
    pub fn tolerance(&self) -> Option<f64> {
        if self.response.unit() == "arcsec" {
            self.tolerance_arcsec
        } else {
            self.tolerance_um
        }
    }
}

settings_table! {
    /// How the factorial analysis is run.
    pub struct AnalysisSettings / AnalysisKey {
        /// The per-configuration statistic analysed.
        Statistic => statistic: Statistic = Statistic::Std,
            Def::optional("statistic");
        /// Significance level.
        Alpha => alpha: f64 = 0.05,
            Def::optional("alpha").rule(ALPHA).tui("alpha");
        /// Unreplicated designs: interactions of this order and up form the error term.
        PoolOrder => pool_order: u32 = 3,
            Def::optional("pool_order").rule(POOL_ORDER).tui("pool_order");
        /// `true`: `deltatol run` and `deltatol report` also give the Sobol indices of the default configuration (docs/sobol.md).
        Sobol => sobol: Option<bool> = None,
            Def::optional("sobol");
    }
}

settings_table! {
    /// Fixed encoder accuracy (half-width of ±u, uniform) for encoders that
    /// no factor and no `[tolerances]` entry names.
    pub struct Encoders / EncodersKey {
        /// Every slider (linear) encoder.
        Slider => slider_mm: f64 = 0.0,
            Def::optional("slider").unit(Unit::Mm).rule(Rule::NON_NEGATIVE).tui("slider mm");
        /// Both agile-eye (rotary) encoders.
        Wrist => wrist_deg: f64 = 0.0,
            Def::optional("wrist").unit(Unit::Deg).rule(Rule::NON_NEGATIVE).tui("wrist deg");
    }
}

settings_table! {
    /// A two-level factor: the half-width of a parameter's tolerance at the
    /// low and high level.
    pub struct Factor / FactorKey, label = name {
        /// Unique; a letter, then letters, digits, `_`, `-` or `.` (at most 32),
        /// and not an ANOVA row's name (Model, Linear, Blocks, Error, Total).
        Name => name: String = String::new(),
            Def::required("name").rule(Rule::NotBlank);
        /// The toleranced parameter (see Parameters).
        Param => param: Param = Param::WristOffset,
            Def::required("parameter");
        /// Half-width at the low level (mm, or deg for angles).
        Low => low: f64 = 0.0,
            Def::required("low").rule(Rule::NON_NEGATIVE);
        /// Half-width at the high level, ≠ low.
        High => high: f64 = 0.0,
            Def::required("high").rule(Rule::NON_NEGATIVE);
        /// Distribution over ±half-width (normal: the half-width is 3σ).
        Distribution => distribution: Distribution = Distribution::Uniform,
            Def::optional("distribution");
        /// `deltatol optimize`: the cost of the part, C(t) = a + b·t^(−k) of the half-width t.
        Cost(ReciprocalKey) => cost: Option<Reciprocal> = None, Def::optional("cost").inline();
        /// `"iso286"`: `deltatol optimize` picks among the ISO 286 grades IT5 … IT12 of the nominal size.
        Grades => grades: Option<GradeSystem> = None, Def::optional("grades");
        /// With `grades`: the cost of each grade IT5 … IT12, not increasing (else `cost` is evaluated at each).
        GradeCosts => grade_costs: Option<GradeCosts> = None, Def::optional("grade_costs");
        /// `deltatol optimize`: the tightest half-width allowed (default: the smaller level).
        Min => min: Option<f64> = None, Def::optional("min").rule(Rule::POSITIVE);
        /// `deltatol optimize`: the loosest half-width allowed (default: the larger level).
        Max => max: Option<f64> = None, Def::optional("max").rule(Rule::POSITIVE);
    }
}

impl Geometry {
    /// The kinematic model (`parallelogram` when `model` is absent).
    pub fn model(&self) -> Model {
        self.model.unwrap_or_default()
    }
}

impl Study {
    /// The 2^k configurations.
    pub fn configurations(&self) -> usize {
        self.design()
            .map_or(1usize << self.factors.len().min(MAX_FACTORS), |d| d.runs())
    }

    /// The factors' names, in order.
    pub fn factor_names(&self) -> Vec<String> {
        self.factors.iter().map(|f| f.name.clone()).collect()
    }

    /// The design: the full 2^k, or the fraction of `[design]`. Run r of
    /// it is configuration r of the study (for the full design, Yates
    /// order). Errors name the `[design]` key at fault.
    pub fn design(&self) -> Result<crate::design::FractionalDesign, InvalidStudy> {
        let names = self.factor_names();
        let at = |key: design::DesignKey, e: crate::design::DesignError| {
            InvalidStudy::new(KeyPath::of::<Study>(StudyKey::Design(key)), e.to_string())
        };
        match &self.design {
            None => crate::design::FractionalDesign::full(names).map_err(|e| {
                InvalidStudy::new(KeyPath::of::<Study>(StudyKey::Factors), e.to_string())
            }),
            Some(settings) => settings.build(names).map_err(|(key, e)| at(key, e)),
        }
    }

    /// Whether factor `j` is at its high level in each configuration, as
    /// bit j of one word per configuration (one design built, not one per
    /// lookup).
    pub fn run_levels(&self) -> Vec<u64> {
        match self.design() {
            Ok(d) => (0..d.runs())
                .map(|r| u64::from(d.configuration(r).mask()))
                .collect(),
            Err(_) => (0..self.configurations() as u64).collect(),
        }
    }

    /// The labels of all configurations: `(1)`, `a`, `ab`, … (the letters
    /// of each one's high factors).
    pub fn labels(&self) -> Vec<String> {
        let k = self.factors.len();
        self.run_levels()
            .into_iter()
            .map(|mask| crate::design::treatment_label(mask as usize, k))
            .collect()
    }

    /// The coded levels (−1/+1) of every configuration, in factor order.
    pub fn all_levels(&self) -> Vec<Vec<i8>> {
        let k = self.factors.len();
        self.run_levels()
            .into_iter()
            .map(|mask| {
                (0..k)
                    .map(|j| if mask >> j & 1 == 1 { 1 } else { -1 })
                    .collect()
            })
            .collect()
    }

    /// Whether the study simulates the wrist: the fixed wrist encoder
    /// accuracy is non-zero, or a factor or tolerance names a wrist encoder
    /// (even at 0, so a configuration exported with a wrist factor at a zero
    /// level keeps the wrist responses and checks of its source study).
    pub fn has_wrist_errors(&self) -> bool {
        self.encoders.wrist_deg > 0.0
            || self
                .tolerances
                .iter()
                .any(|t| matches!(t.param, Param::WristEncoder(_)))
            || self
                .factors
                .iter()
                .any(|f| matches!(f.param, Param::WristEncoder(_)))
    }

    /// Whether the study's platform hangs on six rods (`[geometry] model`).
    pub fn is_six_rod(&self) -> bool {
        self.geometry.model() == Model::SixRod
    }

    /// The responses this study reports, in output order: a `six_rod`
    /// study adds the platform's twist and tilt after its roll and pitch.
    pub fn responses(&self) -> Vec<Response> {
        let mut out = vec![
            Response::Ex,
            Response::Ey,
            Response::Ez,
            Response::Et,
            Response::Roll,
            Response::Pitch,
        ];
        if self.is_six_rod() {
            out.push(Response::Twist);
            out.push(Response::Tilt);
        }
        out.push(Response::Shift);
        if self.has_wrist_errors() {
            out.push(Response::WristRoll);
            out.push(Response::WristPitch);
        }
        if self.calibrated().is_some() {
            out.push(Response::Ed);
        }
        out
    }

    /// Trials (evaluations) of a complete run: configurations × replicates ×
    /// positions × samples.
    pub fn total_trials(&self) -> u64 {
        (self.configurations() as u64)
            .saturating_mul(u64::from(self.monte_carlo.replicates))
            .saturating_mul(u64::from(self.monte_carlo.positions))
            .saturating_mul(u64::from(self.monte_carlo.samples))
    }

    /// Largest horizontal distance from a slider's sphere centre to the
    /// tool-centre point over the working cylinder, per chain, mm.
    pub fn worst_reach_mm(&self) -> [f64; CHAINS] {
        let g = &self.geometry;
        std::array::from_fn(|i| {
            (g.rail_radius_mm[i] - g.platform_radius_mm[i]).abs() + self.workspace.radius_mm
        })
    }

    /// Checks every rule: each setting's own, then the rules between
    /// settings, section by section. The first violation is returned,
    /// naming the key and the allowed range.
    pub fn validate(&self) -> Result<(), InvalidStudy> {
        validate::validate(self)
    }

    /// Half-width of factor `j` in configuration `config` (Yates order).
    pub fn factor_half_width(&self, j: usize, config: usize) -> f64 {
        let mask = self
            .run_levels()
            .get(config)
            .copied()
            .unwrap_or(config as u64);
        self.factors[j].half_width(mask >> j & 1 == 1)
    }

    /// The chosen configuration as a study without factors: every factor
    /// becomes a fixed tolerance at its level in `config`, the description
    /// says which configuration it is, the settings the factors overrode
    /// ([`Study::overridden`]) are back at their defaults, everything else
    /// is kept. Random streams are keyed by parameter, not by list position, so
    /// running this study with the same seed reproduces the statistics of
    /// `config` in the factorial run exactly.
    pub fn configuration_study(&self, config: usize) -> Study {
        let mut out = self.clone();
        out.factors.clear();
        out.design = None;
        // the source's description tells of its design, not of this one
        if let Some(label) = self
            .labels()
            .get(config)
            .filter(|_| !self.factors.is_empty())
        {
            out.description = format!(
                "configuration {label} of the study \"{}\": its {} factors fixed at their levels",
                self.name,
                self.factors.len()
            );
        }
        // one design built, not one per factor
        let mask = self
            .run_levels()
            .get(config)
            .copied()
            .unwrap_or(config as u64);
        for (j, f) in self.factors.iter().enumerate() {
            out.tolerances.push(Tolerance {
                param: f.param,
                half_width: f.half_width(mask >> j & 1 == 1),
                distribution: f.distribution,
            });
        }
        // a Sobol group naming a factor names its parameter now
        if let Some(groups) = out.sobol.as_mut().map(|s| &mut s.groups) {
            for g in groups {
                let mut names: Vec<String> = Vec::with_capacity(g.inputs.0.len());
                for name in &g.inputs.0 {
                    let name = match self.factors.iter().find(|f| f.name == *name) {
                        Some(f) => f.param.to_string(),
                        None => name.clone(),
                    };
                    if !names.contains(&name) {
                        names.push(name);
                    }
                }
                g.inputs.0 = names;
            }
        }
        // what the factors overrode still has no effect: back to its default,
        // so that the export holds only what the configuration uses
        out.reset_overridden();
        out
    }
}

/// The robot of a preset's nominal geometry. Defined here, not in
/// `crate::kinematics`: the kinematics sits below the study and knows only
/// millimetres and degrees ([`Robot::from_mm_deg`]).
impl Robot {
    pub fn nominal(g: &Geometry) -> Robot {
        Robot::from_mm_deg(
            g.link_length_mm,
            g.rail_radius_mm,
            g.platform_radius_mm,
            g.rail_angle_deg,
            g.wrist_offset_mm,
        )
    }
}

impl Factor {
    /// The half-width at the high level (`true`) or the low one.
    pub fn half_width(&self, high: bool) -> f64 {
        if high { self.high } else { self.low }
    }
}
