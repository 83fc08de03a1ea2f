//! The closed sets of names of a study: distributions, statistics,
//! responses and the kinematic model. Each name table is the enum itself (`strum`); files, messages,
//! reports and the explorer all read it from there.

use std::fmt;

use strum::{EnumCount, IntoStaticStr, VariantArray};

use super::schema::{Choice, parse_choice};

/// `all` as an array (for the `ALL` constants, built from strum's list).
const fn array<T: Copy, const N: usize>(all: &[T]) -> [T; N] {
    assert!(all.len() == N);
    let mut out = [all[0]; N];
    let mut i = 0;
    while i < N {
        out[i] = all[i];
        i += 1;
    }
    out
}

/// Distribution of a tolerance or encoder error over its ±half-width.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, IntoStaticStr, VariantArray, EnumCount,
)]
#[strum(serialize_all = "snake_case")]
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
    pub const ALL: [Distribution; Distribution::COUNT] = array(Distribution::VARIANTS);
    pub fn name(self) -> &'static str {
        self.into()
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
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, IntoStaticStr, VariantArray, EnumCount,
)]
#[strum(serialize_all = "snake_case")]
pub enum Statistic {
    #[default]
    Std,
    Mean,
    Rms,
    /// 95th percentile of |response| (a 95 % bound of the error magnitude).
    P95,
}

impl Statistic {
    pub const ALL: [Statistic; Statistic::COUNT] = array(Statistic::VARIANTS);
    pub fn name(self) -> &'static str {
        self.into()
    }
    pub fn next(self) -> Statistic {
        let mut s = self;
        super::schema::Value::cycle(&mut s);
        s
    }
}

/// A simulated output, evaluated per sample.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, IntoStaticStr, VariantArray, EnumCount,
)]
#[strum(serialize_all = "snake_case")]
pub enum Response {
    /// Position error components and magnitude, µm.
    Ex,
    Ey,
    Ez,
    Et,
    /// Platform tilt about x, arcsec: from the y error (thesis 3.10), or in
    /// a `six_rod` study the platform's true rotation about x.
    Roll,
    /// Platform tilt about y, arcsec: from the x error (thesis 3.9), or in
    /// a `six_rod` study the platform's true rotation about y.
    Pitch,
    /// Displacement of the wrist centre caused by tilt and offset error, µm.
    Shift,
    /// Agile-eye orientation errors from the rotary encoders (composed with
    /// the platform's rotation in a `six_rod` study), arcsec.
    WristRoll,
    WristPitch,
    /// A `six_rod` study's platform rotation about z, arcsec.
    Twist,
    /// A `six_rod` study's angle of the platform normal from z, arcsec.
    Tilt,
    /// Dimensional error of a calibrated robot: |e| after the best rigid
    /// motion in the bed plane over its targets, µm.
    Ed,
}

impl Response {
    pub const ALL: [Response; Response::COUNT] = array(Response::VARIANTS);
    pub fn name(self) -> &'static str {
        self.into()
    }
    pub fn parse(text: &str) -> Option<Response> {
        parse_choice(text).ok()
    }
    pub fn is_angle(self) -> bool {
        matches!(
            self,
            Response::Roll
                | Response::Pitch
                | Response::WristRoll
                | Response::WristPitch
                | Response::Twist
                | Response::Tilt
        )
    }
    /// Output unit: `um` for lengths, `arcsec` for angles.
    pub fn unit(self) -> &'static str {
        if self.is_angle() { "arcsec" } else { "um" }
    }
    /// Index into the fixed response arrays of the kernel.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The kinematic model of the chains (`[geometry] model`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, IntoStaticStr, VariantArray, EnumCount,
)]
#[strum(serialize_all = "snake_case")]
pub enum Model {
    /// Each chain one ideal link: the platform only translates.
    #[default]
    Parallelogram,
    /// Each chain a pair of rods: the platform can tilt and twist.
    SixRod,
}

macro_rules! choice {
    ($($t:ident: $what:literal),*) => {$(
        impl Choice for $t {
            const WHAT: &'static str = $what;
            fn all() -> &'static [Self] {
                $t::VARIANTS
            }
            fn name(self) -> &'static str {
                self.into()
            }
        }
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
    )*};
}

choice!(Distribution: "distribution", Statistic: "statistic", Response: "response", Model: "model");
