//! The validated study: the one input of the engine, the analysis and the reports.
//!
//! A [`Study`] is what a preset file means once it has been parsed and checked
//! (`crate::preset` owns parsing, spans and file errors; this module owns the
//! meaning and the semantic checks, so the TUI can validate an edit with the
//! very same rules as `deltatol run`). Inputs are millimetres and degrees;
//! outputs (responses, check limits) are micrometres and arcseconds.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Number of kinematic chains (rails, sliders, links) of the linear delta.
pub const CHAINS: usize = 3;
/// Number of actuated joints of the agile-eye wrist (θ1, θ2).
pub const WRIST_JOINTS: usize = 2;
/// Largest number of factors of a full 2^k design.
pub const MAX_FACTORS: usize = 12;

/// A toleranced quantity of the robot. Chain and joint indices are 0-based
/// here and 1-based in preset files (`link_length[1]` is chain index 0).
///
/// For the geometric parameters, the form without an index (`link_length`)
/// is one common-mode error: the same draw on all three chains (rods cut on
/// one jig). For the encoders, the form without an index is an encoder
/// *class*: every joint gets the same half-width, but each joint draws its
/// own independent reading error, as real encoders do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    LinkLength(Option<u8>),
    RailRadius(Option<u8>),
    PlatformRadius(Option<u8>),
    RailAngle(u8),
    WristOffset,
    SliderEncoder(Option<u8>),
    WristEncoder(Option<u8>),
}

/// The list shown in error messages and the README.
pub const PARAMETER_NAMES: &str = "link_length[i], link_length, rail_radius[i], rail_radius, \
platform_radius[i], platform_radius, rail_angle[i], wrist_offset, slider_encoder[i], \
slider_encoder, wrist_encoder[j], wrist_encoder (i = 1..3, j = 1..2)";

impl Param {
    /// Parses `link_length[2]`, `wrist_offset`, ... (1-based indices).
    pub fn parse(text: &str) -> Result<Param, String> {
        let text = text.trim();
        let (base, index) = match text.find('[') {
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
        let unknown = || format!("unknown parameter `{text}`; expected one of {PARAMETER_NAMES}");
        let chain = |index: Option<u8>| -> Result<Option<u8>, String> {
            match index {
                None => Ok(None),
                Some(i @ 1..=3) => Ok(Some(i - 1)),
                Some(i) => Err(format!("`{text}`: chain index {i} is out of range 1..3")),
            }
        };
        match base {
            "link_length" => Ok(Param::LinkLength(chain(index)?)),
            "rail_radius" => Ok(Param::RailRadius(chain(index)?)),
            "platform_radius" => Ok(Param::PlatformRadius(chain(index)?)),
            "rail_angle" => match chain(index)? {
                Some(i) => Ok(Param::RailAngle(i)),
                None => Err(format!(
                    "`{text}`: rail_angle needs a rail index, e.g. rail_angle[2] \
                     (a common rotation of all rails moves nothing)"
                )),
            },
            "wrist_offset" if index.is_none() => Ok(Param::WristOffset),
            "slider_encoder" => Ok(Param::SliderEncoder(chain(index)?)),
            "wrist_encoder" => match index {
                None => Ok(Param::WristEncoder(None)),
                Some(j @ 1..=2) => Ok(Param::WristEncoder(Some(j - 1))),
                Some(j) => Err(format!(
                    "`{text}`: wrist joint index {j} is out of range 1..2"
                )),
            },
            _ => Err(unknown()),
        }
    }

    /// Unit of the half-width of this parameter's tolerance in preset files.
    pub fn unit(self) -> &'static str {
        match self {
            Param::RailAngle(_) | Param::WristEncoder(_) => "deg",
            _ => "mm",
        }
    }

    pub fn is_encoder(self) -> bool {
        matches!(self, Param::SliderEncoder(_) | Param::WristEncoder(_))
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
            | (Param::WristEncoder(a), Param::WristEncoder(b)) => a.is_none() || b.is_none(),
            _ => false,
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (base, index) = match *self {
            Param::LinkLength(i) => ("link_length", i),
            Param::RailRadius(i) => ("rail_radius", i),
            Param::PlatformRadius(i) => ("platform_radius", i),
            Param::RailAngle(i) => ("rail_angle", Some(i)),
            Param::WristOffset => ("wrist_offset", None),
            Param::SliderEncoder(i) => ("slider_encoder", i),
            Param::WristEncoder(i) => ("wrist_encoder", i),
        };
        match index {
            Some(i) => write!(f, "{base}[{}]", i + 1),
            None => f.write_str(base),
        }
    }
}

impl Serialize for Param {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Param {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        Param::parse(&text).map_err(serde::de::Error::custom)
    }
}

/// Distribution of a tolerance or encoder error over its ±half-width.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform on [−a, a].
    #[default]
    Uniform,
    /// Normal with σ = a/3 (the half-width is the 3σ bound).
    Normal,
    /// Symmetric triangular on [−a, a] (sum of two uniforms).
    Triangular,
}

impl Distribution {
    pub const ALL: [Distribution; 3] = [
        Distribution::Uniform,
        Distribution::Normal,
        Distribution::Triangular,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Distribution::Uniform => "uniform",
            Distribution::Normal => "normal",
            Distribution::Triangular => "triangular",
        }
    }
    /// Standard deviation of the unit (half-width 1) distribution.
    pub fn unit_std(self) -> f64 {
        match self {
            Distribution::Uniform => 1.0 / 3f64.sqrt(),
            Distribution::Normal => 1.0 / 3.0,
            Distribution::Triangular => 1.0 / 6f64.sqrt(),
        }
    }
}

/// The per-configuration error indicator the factorial analysis is run on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Statistic {
    #[default]
    Std,
    Mean,
    Rms,
    /// 95th percentile of |response| (a 95 % bound of the error magnitude).
    P95,
}

impl Statistic {
    pub const ALL: [Statistic; 4] = [
        Statistic::Std,
        Statistic::Mean,
        Statistic::Rms,
        Statistic::P95,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Std => "std",
            Statistic::Mean => "mean",
            Statistic::Rms => "rms",
            Statistic::P95 => "p95",
        }
    }
    pub fn next(self) -> Statistic {
        let i = Statistic::ALL.iter().position(|s| *s == self).unwrap_or(0);
        Statistic::ALL[(i + 1) % Statistic::ALL.len()]
    }
}

impl fmt::Display for Statistic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A simulated output, evaluated per sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Response {
    /// Position error components and magnitude, µm.
    Ex,
    Ey,
    Ez,
    Et,
    /// Platform tilt about x from the y error, arcsec (thesis 3.10).
    Roll,
    /// Platform tilt about y from the x error, arcsec (thesis 3.9).
    Pitch,
    /// Displacement of the wrist centre caused by tilt and offset error, µm.
    Shift,
    /// Agile-eye orientation errors from the rotary encoders, arcsec.
    WristRoll,
    WristPitch,
}

impl Response {
    pub const ALL: [Response; 9] = [
        Response::Ex,
        Response::Ey,
        Response::Ez,
        Response::Et,
        Response::Roll,
        Response::Pitch,
        Response::Shift,
        Response::WristRoll,
        Response::WristPitch,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Response::Ex => "ex",
            Response::Ey => "ey",
            Response::Ez => "ez",
            Response::Et => "et",
            Response::Roll => "roll",
            Response::Pitch => "pitch",
            Response::Shift => "shift",
            Response::WristRoll => "wrist_roll",
            Response::WristPitch => "wrist_pitch",
        }
    }
    pub fn parse(text: &str) -> Option<Response> {
        Response::ALL.into_iter().find(|r| r.name() == text)
    }
    pub fn is_angle(self) -> bool {
        matches!(
            self,
            Response::Roll | Response::Pitch | Response::WristRoll | Response::WristPitch
        )
    }
    /// Output unit: `um` for lengths, `arcsec` for angles.
    pub fn unit(self) -> &'static str {
        if self.is_angle() { "arcsec" } else { "um" }
    }
    /// Index into the fixed 9-slot response arrays of the kernel.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for Response {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Nominal geometry of the robot, mm and degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    pub link_length_mm: [f64; CHAINS],
    pub rail_radius_mm: [f64; CHAINS],
    pub platform_radius_mm: [f64; CHAINS],
    pub rail_angle_deg: [f64; CHAINS],
    pub wrist_offset_mm: f64,
}

impl Default for Geometry {
    /// Kossel-mini class: 215 mm rods, 145 − 19.5 = 125.5 mm rail radius,
    /// 19.9 mm effector offset (Marlin's kossel_mini example configuration).
    fn default() -> Self {
        Geometry {
            link_length_mm: [215.0; CHAINS],
            rail_radius_mm: [125.5; CHAINS],
            platform_radius_mm: [19.9; CHAINS],
            rail_angle_deg: [0.0, 120.0, 240.0],
            wrist_offset_mm: 50.0,
        }
    }
}

/// The working volume: a vertical cylinder, plus the wrist tilt range.
#[derive(Clone, Debug, PartialEq)]
pub struct Workspace {
    pub radius_mm: f64,
    pub z_min_mm: f64,
    pub z_max_mm: f64,
    pub wrist_tilt_deg: f64,
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace {
            radius_mm: 80.0,
            z_min_mm: 200.0,
            z_max_mm: 400.0,
            wrist_tilt_deg: 30.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// Random target positions per configuration and replicate.
    pub positions: u32,
    /// Trials (robots drawn from the tolerance distributions) per position.
    pub samples: u32,
    pub replicates: u32,
    pub seed: u64,
    pub common_random_numbers: bool,
}

impl Default for MonteCarlo {
    fn default() -> Self {
        MonteCarlo {
            positions: 100,
            samples: 1000,
            replicates: 1,
            seed: 1,
            common_random_numbers: true,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisSettings {
    pub statistic: Statistic,
    /// Unreplicated designs: interactions of this order and higher form the error term.
    pub pool_order: u32,
    pub alpha: f64,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            statistic: Statistic::Std,
            pool_order: 3,
            alpha: 0.05,
        }
    }
}

/// Fixed encoder accuracy (half-width of ±u) for encoders that no factor
/// and no `[tolerances]` entry names. Uniform.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Encoders {
    pub slider_mm: f64,
    pub wrist_deg: f64,
}

/// A fixed tolerance of a parameter that is not a factor.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerance {
    pub param: Param,
    /// Half-width of the ±interval, in `param.unit()`.
    pub half_width: f64,
    pub distribution: Distribution,
}

/// A two-level factor: the half-width of a parameter's tolerance at the low
/// and high level.
#[derive(Clone, Debug, PartialEq)]
pub struct Factor {
    pub name: String,
    pub param: Param,
    pub low: f64,
    pub high: f64,
    pub distribution: Distribution,
}

/// A pass/fail requirement: `statistic` of `response` must not exceed `limit`
/// (µm or arcsec) in any configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    pub response: Response,
    pub statistic: Statistic,
    pub limit: f64,
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Study {
    pub name: String,
    pub description: String,
    pub geometry: Geometry,
    pub workspace: Workspace,
    pub monte_carlo: MonteCarlo,
    pub analysis: AnalysisSettings,
    pub encoders: Encoders,
    pub tolerances: Vec<Tolerance>,
    pub factors: Vec<Factor>,
    pub checks: Vec<Check>,
}

/// A semantic error in a study: the dotted preset key and what is wrong,
/// including the allowed range.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InvalidStudy {
    /// Preset key path, e.g. `monte_carlo.positions` or `factor[2].low`.
    pub key: String,
    pub message: String,
}

impl fmt::Display for InvalidStudy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.key, self.message)
    }
}

impl std::error::Error for InvalidStudy {}

fn invalid(key: impl Into<String>, message: impl Into<String>) -> InvalidStudy {
    InvalidStudy {
        key: key.into(),
        message: message.into(),
    }
}

fn positive(key: &str, value: f64) -> Result<(), InvalidStudy> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            key,
            format!("must be a finite number > 0 (got {value:?})"),
        ))
    }
}

fn non_negative(key: &str, value: f64) -> Result<(), InvalidStudy> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            key,
            format!("must be a finite number ≥ 0 (got {value:?})"),
        ))
    }
}

fn finite(key: &str, value: f64) -> Result<(), InvalidStudy> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(
            key,
            format!("must be a finite number (got {value:?})"),
        ))
    }
}

/// Largest replicates × configurations: each keeps 9 × 258 histogram counts
/// in the table (u64) and in every worker thread's two round buffers (u32,
/// or u64 in runs whose rounds could reach 2³² trials per configuration):
/// about 150 MB per u64 copy here.
pub const MAX_HISTOGRAM_SETS: u64 = 8192;
/// Largest number of samples of one run.
pub const MAX_SAMPLES: u64 = 1_000_000_000_000_000;

/// Half-widths above this fraction of the dimension they perturb are refused:
/// they are not manufacturing tolerances any more and break the model.
const MAX_RELATIVE_TOLERANCE: f64 = 0.05;

impl Study {
    /// The 2^k configurations.
    pub fn configurations(&self) -> usize {
        1usize << self.factors.len()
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

    /// The responses this study reports, in output order.
    pub fn responses(&self) -> Vec<Response> {
        let mut out = vec![
            Response::Ex,
            Response::Ey,
            Response::Ez,
            Response::Et,
            Response::Roll,
            Response::Pitch,
            Response::Shift,
        ];
        if self.has_wrist_errors() {
            out.push(Response::WristRoll);
            out.push(Response::WristPitch);
        }
        out
    }

    /// Total samples of a complete run: configurations × replicates × positions × samples.
    pub fn total_samples(&self) -> u64 {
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

    /// Checks every semantic rule. The first violation is returned, naming
    /// the preset key and the allowed range.
    pub fn validate(&self) -> Result<(), InvalidStudy> {
        if self.name.trim().is_empty() {
            return Err(invalid("name", "must not be empty"));
        }
        let g = &self.geometry;
        for i in 0..CHAINS {
            positive(
                &format!("geometry.link_length[{}]", i + 1),
                g.link_length_mm[i],
            )?;
            positive(
                &format!("geometry.rail_radius[{}]", i + 1),
                g.rail_radius_mm[i],
            )?;
            non_negative(
                &format!("geometry.platform_radius[{}]", i + 1),
                g.platform_radius_mm[i],
            )?;
            finite(
                &format!("geometry.rail_angle[{}]", i + 1),
                g.rail_angle_deg[i],
            )?;
        }
        positive("geometry.wrist_offset", g.wrist_offset_mm)?;
        // The rails must not be collinear: the three sphere centres would be
        // on a line and the forward kinematics degenerate.
        let xy: Vec<(f64, f64)> = (0..CHAINS)
            .map(|i| {
                let a = g.rail_angle_deg[i].to_radians();
                let r = g.rail_radius_mm[i] - g.platform_radius_mm[i];
                (r * a.cos(), r * a.sin())
            })
            .collect();
        let area =
            (xy[1].0 - xy[0].0) * (xy[2].1 - xy[0].1) - (xy[2].0 - xy[0].0) * (xy[1].1 - xy[0].1);
        let scale = g.rail_radius_mm.iter().fold(0.0f64, |m, r| m.max(*r));
        if area.abs() < 1e-3 * scale * scale {
            return Err(invalid(
                "geometry.rail_angle",
                "the three rails (minus the platform offsets) are collinear; the platform position is undetermined",
            ));
        }

        let w = &self.workspace;
        non_negative("workspace.radius", w.radius_mm)?;
        finite("workspace.z_min", w.z_min_mm)?;
        finite("workspace.z_max", w.z_max_mm)?;
        if w.z_min_mm <= 0.0 {
            return Err(invalid(
                "workspace.z_min",
                format!(
                    "must be > 0 mm (got {:?} mm): heights are measured up from the rail base, \
                     and the tilt angles atan(e / p'_z) need the platform above it",
                    w.z_min_mm
                ),
            ));
        }
        if w.z_min_mm >= w.z_max_mm {
            return Err(invalid(
                "workspace.z_min",
                format!(
                    "must be below workspace.z_max (got z_min = {:?} mm, z_max = {:?} mm)",
                    w.z_min_mm, w.z_max_mm
                ),
            ));
        }
        non_negative("workspace.wrist_tilt", w.wrist_tilt_deg)?;
        if w.wrist_tilt_deg >= 80.0 {
            return Err(invalid(
                "workspace.wrist_tilt",
                format!(
                    "must be in 0 ≤ wrist_tilt < 80 deg (got {:?})",
                    w.wrist_tilt_deg
                ),
            ));
        }
        let reach = self.worst_reach_mm();
        for (i, &reach_i) in reach.iter().enumerate() {
            // Keep the links at least ~10° above horizontal everywhere: near
            // 0° the forward kinematics is singular and errors explode.
            let max_reach = g.link_length_mm[i] * 10f64.to_radians().cos();
            if reach_i >= max_reach {
                return Err(invalid(
                    "workspace.radius",
                    format!(
                        "the nominal robot cannot reach the working volume: chain {} needs a horizontal \
                         reach of {:.2} mm (|rail_radius − platform_radius| + radius) but link_length = {} mm \
                         allows at most {:.2} mm (link 10° above horizontal); use radius < {:.2} mm",
                        i + 1,
                        reach_i,
                        g.link_length_mm[i],
                        max_reach,
                        (max_reach - (g.rail_radius_mm[i] - g.platform_radius_mm[i]).abs())
                            .max(0.0)
                    ),
                ));
            }
        }

        let mc = &self.monte_carlo;
        if mc.positions == 0 {
            return Err(invalid("monte_carlo.positions", "must be ≥ 1 (got 0)"));
        }
        if mc.samples == 0 {
            return Err(invalid("monte_carlo.samples", "must be ≥ 1 (got 0)"));
        }
        if mc.replicates == 0 {
            return Err(invalid("monte_carlo.replicates", "must be ≥ 1 (got 0)"));
        }
        let slots = u64::from(mc.replicates) << self.factors.len().min(MAX_FACTORS);
        if slots > MAX_HISTOGRAM_SETS {
            return Err(invalid(
                "monte_carlo.replicates",
                format!(
                    "replicates × configurations = {slots} is more than {MAX_HISTOGRAM_SETS}: every one keeps \
                     a histogram per response (and two per worker thread), so use fewer replicates or factors"
                ),
            ));
        }
        if u128::from(mc.positions) * u128::from(mc.samples) * u128::from(slots)
            > u128::from(MAX_SAMPLES)
        {
            return Err(invalid(
                "monte_carlo.samples",
                format!(
                    "configurations × replicates × positions × samples is more than {MAX_SAMPLES:e}"
                ),
            ));
        }
        if mc.replicates > 1000 {
            return Err(invalid(
                "monte_carlo.replicates",
                format!("must be in 1..=1000 (got {})", mc.replicates),
            ));
        }

        let a = &self.analysis;
        if !(a.alpha > 0.0 && a.alpha < 1.0) {
            return Err(invalid(
                "analysis.alpha",
                format!("must be in 0 < alpha < 1 (got {:?})", a.alpha),
            ));
        }
        if a.pool_order < 2 {
            return Err(invalid(
                "analysis.pool_order",
                format!(
                    "must be ≥ 2 (got {}); main effects are never pooled",
                    a.pool_order
                ),
            ));
        }

        non_negative("encoders.slider", self.encoders.slider_mm)?;
        non_negative("encoders.wrist", self.encoders.wrist_deg)?;

        for (i, t) in self.tolerances.iter().enumerate() {
            let key = format!("tolerances.\"{}\"", t.param);
            non_negative(&key, t.half_width)?;
            self.check_magnitude(&key, t.param, t.half_width)?;
            if let Some(other) = self.tolerances[..i]
                .iter()
                .find(|o| o.param.conflicts_with(t.param))
            {
                return Err(invalid(
                    key,
                    format!("`{}` and `{}` name the same quantity", other.param, t.param),
                ));
            }
        }

        if self.factors.len() > MAX_FACTORS {
            return Err(invalid(
                "factor",
                format!(
                    "at most {MAX_FACTORS} factors (2^{MAX_FACTORS} configurations), got {}",
                    self.factors.len()
                ),
            ));
        }
        for (i, f) in self.factors.iter().enumerate() {
            let key = format!("factor[{}]", i + 1);
            let name = f.name.trim();
            if name.is_empty() {
                return Err(invalid(format!("{key}.name"), "must not be empty"));
            }
            if name.contains(['*', ',', ' ', '"']) || name != f.name {
                return Err(invalid(
                    format!("{key}.name"),
                    format!("`{}` may not contain spaces, `*`, `,` or quotes", f.name),
                ));
            }
            if name == "replicate" || name == "block" {
                return Err(invalid(
                    format!("{key}.name"),
                    format!("`{name}` is reserved"),
                ));
            }
            if let Some(j) = self.factors[..i].iter().position(|o| o.name == f.name) {
                return Err(invalid(
                    format!("{key}.name"),
                    format!(
                        "duplicate factor name `{}` (also factor[{}])",
                        f.name,
                        j + 1
                    ),
                ));
            }
            non_negative(&format!("{key}.low"), f.low)?;
            non_negative(&format!("{key}.high"), f.high)?;
            self.check_magnitude(&format!("{key}.low"), f.param, f.low)?;
            self.check_magnitude(&format!("{key}.high"), f.param, f.high)?;
            if f.low == f.high {
                return Err(invalid(
                    format!("{key}.high"),
                    format!(
                        "low and high are both {}; a factor needs two different levels",
                        f.low
                    ),
                ));
            }
            if let Some(j) = self.factors[..i]
                .iter()
                .position(|o| o.param.conflicts_with(f.param))
            {
                return Err(invalid(
                    format!("{key}.parameter"),
                    format!(
                        "`{}` is already varied by factor[{}] `{}`",
                        f.param,
                        j + 1,
                        self.factors[j].name
                    ),
                ));
            }
            if let Some(t) = self
                .tolerances
                .iter()
                .find(|t| t.param.conflicts_with(f.param))
            {
                return Err(invalid(
                    format!("{key}.parameter"),
                    format!(
                        "`{}` is both a factor and a fixed tolerance (`tolerances.\"{}\"`); remove one",
                        f.param, t.param
                    ),
                ));
            }
        }

        for (i, c) in self.checks.iter().enumerate() {
            let key = format!(
                "check[{}].{}",
                i + 1,
                if c.response.is_angle() {
                    "max_arcsec"
                } else {
                    "max_um"
                }
            );
            positive(&key, c.limit)?;
            if !self.responses().contains(&c.response) {
                return Err(invalid(
                    format!("check[{}].response", i + 1),
                    format!(
                        "`{}` is not simulated by this study (no wrist encoder error is set)",
                        c.response
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Half-width of factor `j` in configuration `config` (Yates order).
    pub fn factor_half_width(&self, j: usize, config: usize) -> f64 {
        let f = &self.factors[j];
        if config >> j & 1 == 1 { f.high } else { f.low }
    }

    /// The chosen configuration as a study without factors: every factor
    /// becomes a fixed tolerance at its level in `config`, everything else is
    /// kept. Random streams are keyed by parameter, not by list position, so
    /// running this study with the same seed reproduces the statistics of
    /// `config` in the factorial run exactly.
    pub fn configuration_study(&self, config: usize) -> Study {
        let mut out = self.clone();
        out.factors.clear();
        for (j, f) in self.factors.iter().enumerate() {
            out.tolerances.push(Tolerance {
                param: f.param,
                half_width: self.factor_half_width(j, config),
                distribution: f.distribution,
            });
        }
        out
    }

    fn check_magnitude(
        &self,
        key: &str,
        param: Param,
        half_width: f64,
    ) -> Result<(), InvalidStudy> {
        let g = &self.geometry;
        let min_of = |v: &[f64; CHAINS], i: Option<u8>| match i {
            Some(i) => v[usize::from(i)],
            None => v.iter().fold(f64::INFINITY, |m, x| m.min(*x)),
        };
        let (reference, what) = match param {
            Param::LinkLength(i) => (min_of(&g.link_length_mm, i), "the link length"),
            Param::RailRadius(i) => (min_of(&g.rail_radius_mm, i), "the rail radius"),
            // the platform radius itself, unless it is 0 (joints at the centre)
            Param::PlatformRadius(i) if min_of(&g.platform_radius_mm, i) > 0.0 => {
                (min_of(&g.platform_radius_mm, i), "the platform radius")
            }
            Param::PlatformRadius(i) => (min_of(&g.rail_radius_mm, i), "the rail radius"),
            Param::WristOffset => (g.wrist_offset_mm, "the wrist offset"),
            Param::SliderEncoder(_) => (
                g.link_length_mm
                    .iter()
                    .fold(f64::INFINITY, |m, x| m.min(*x)),
                "the link length",
            ),
            Param::RailAngle(_) | Param::WristEncoder(_) => {
                if half_width > 5.0 {
                    return Err(invalid(
                        key,
                        format!("must be in 0..=5 deg (got {half_width:?})"),
                    ));
                }
                return Ok(());
            }
        };
        let max = MAX_RELATIVE_TOLERANCE * reference;
        if half_width > max {
            return Err(invalid(
                key,
                format!(
                    "{half_width:?} mm is more than 5 % of {what} ({reference:?} mm); allowed 0..={max:?} mm"
                ),
            ));
        }
        Ok(())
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
    }

    #[test]
    fn encoder_class_conflicts_with_single_encoder() {
        assert!(Param::SliderEncoder(None).conflicts_with(Param::SliderEncoder(Some(1))));
        assert!(!Param::LinkLength(None).conflicts_with(Param::LinkLength(Some(1))));
        assert!(!Param::SliderEncoder(Some(0)).conflicts_with(Param::SliderEncoder(Some(1))));
    }

    fn base() -> Study {
        Study {
            name: "t".into(),
            ..Study::default()
        }
    }

    #[test]
    fn default_study_is_valid() {
        base().validate().unwrap();
    }

    #[test]
    fn semantic_errors_name_the_key() {
        let mut s = base();
        s.workspace.z_min_mm = 500.0;
        assert_eq!(s.validate().unwrap_err().key, "workspace.z_min");

        let mut s = base();
        s.monte_carlo.positions = 0;
        assert_eq!(s.validate().unwrap_err().key, "monte_carlo.positions");

        let mut s = base();
        s.workspace.z_min_mm = -300.0;
        s.workspace.z_max_mm = -100.0;
        let e = s.validate().unwrap_err();
        assert_eq!(e.key, "workspace.z_min");
        assert!(e.message.contains("> 0"), "{e}");

        let mut s = base();
        s.monte_carlo.replicates = 200;
        s.factors = (0..6)
            .map(|i| Factor {
                name: format!("f{i}"),
                param: Param::RailAngle((i % 3) as u8),
                low: 0.0,
                high: 0.01,
                distribution: Distribution::Uniform,
            })
            .collect();
        assert_eq!(s.validate().unwrap_err().key, "monte_carlo.replicates");

        // 5 % of the platform radius (19.9 mm), not of the rail radius
        let mut s = base();
        s.tolerances.push(Tolerance {
            param: Param::PlatformRadius(None),
            half_width: 5.0,
            distribution: Distribution::Uniform,
        });
        let e = s.validate().unwrap_err();
        assert!(e.message.contains("platform radius"), "{e}");

        let mut s = base();
        s.workspace.radius_mm = 150.0;
        let e = s.validate().unwrap_err();
        assert_eq!(e.key, "workspace.radius");
        assert!(e.message.contains("cannot reach"), "{e}");

        let mut s = base();
        s.geometry.link_length_mm[1] = f64::NAN;
        assert_eq!(s.validate().unwrap_err().key, "geometry.link_length[2]");

        let f = |name: &str, param| Factor {
            name: name.into(),
            param,
            low: 0.01,
            high: 0.1,
            distribution: Distribution::Uniform,
        };
        let mut s = base();
        s.factors = vec![
            f("a", Param::LinkLength(Some(0))),
            f("a", Param::LinkLength(Some(1))),
        ];
        assert!(
            s.validate()
                .unwrap_err()
                .message
                .contains("duplicate factor name")
        );

        let mut s = base();
        s.factors = vec![f("a", Param::LinkLength(Some(0)))];
        s.tolerances = vec![Tolerance {
            param: Param::LinkLength(Some(0)),
            half_width: 0.01,
            distribution: Distribution::Uniform,
        }];
        assert!(
            s.validate()
                .unwrap_err()
                .message
                .contains("both a factor and a fixed tolerance")
        );

        let mut s = base();
        s.factors = (0..13)
            .map(|i| f(&format!("f{i}"), Param::LinkLength(None)))
            .collect();
        assert!(s.validate().unwrap_err().message.contains("at most 12"));

        let mut s = base();
        s.factors = vec![f("a", Param::LinkLength(Some(0)))];
        s.factors[0].low = -0.1;
        assert_eq!(s.validate().unwrap_err().key, "factor[1].low");
    }

    #[test]
    fn wrist_responses_only_with_wrist_errors() {
        let mut s = base();
        assert_eq!(s.responses().len(), 7);
        s.encoders.wrist_deg = 0.001;
        assert_eq!(s.responses().len(), 9);
        // a wrist factor at a zero level keeps the wrist responses in the export
        let mut s = base();
        s.factors.push(Factor {
            name: "t1".into(),
            param: Param::WristEncoder(Some(0)),
            low: 0.0,
            high: 0.003,
            distribution: Distribution::Uniform,
        });
        s.checks.push(Check {
            response: Response::WristPitch,
            statistic: Statistic::P95,
            limit: 20.0,
        });
        s.validate().unwrap();
        let exported = s.configuration_study(0);
        assert_eq!(exported.responses().len(), 9);
        exported.validate().unwrap();
    }
}
