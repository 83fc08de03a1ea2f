//! Delta calibration as the firmware does it: probe the bed, fit the
//! geometry, then print with the fitted geometry.
//!
//! A [`Machine`] is a robot as built, plus what the firmware's model of it
//! holds beyond the kinematic geometry: the carriage endstop offsets and
//! the bed's slope. The firmware commands its *believed* machine's inverse
//! kinematics; the real machine goes where its forward kinematics takes it.
//!
//! Calibration ([`fit`]) probes the bed at a pattern of points ([`probe`]),
//! and fits the parameters of the chosen [`Method`] (RepRapFirmware's 3 to
//! 9 factors; Klipper's basic six is `Standard6`) by least squares to the
//! readings. The fitted machine is then the firmware's belief when the
//! study's targets are commanded. What no probe can see, a rigid motion in
//! the bed plane, is removed per robot for the dimensional error `ed`
//! ([`planar`]).

pub mod fast;
pub mod fit;
pub mod planar;
pub mod probe;
#[cfg(test)]
mod tests;

use std::fmt;

use strum::{IntoStaticStr, VariantArray};

use crate::kinematics::{ARCSEC_PER_RAD, CHAINS, Robot, UM_PER_MM, delta};

/// A parameter the firmware can fit. Each acts on a [`Machine`] as the
/// firmware's model does: a tower-angle correction rotates the tower's
/// whole sphere centre (rail and effector offset together), the radius and
/// rod corrections are common to all towers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fitted {
    /// Carriage endstop offset of a tower, mm.
    Endstop(usize),
    /// Common delta radius (rail radius minus effector offset), mm.
    Radius,
    /// Angle of a tower about z, rad (tower 3 is never fitted: it fixes the
    /// orientation).
    TowerAngle(usize),
    /// Common diagonal rod length, mm.
    Rod,
    /// Bed slope dz/dx (dimensionless).
    TiltX,
    /// Bed slope dz/dy.
    TiltY,
}

impl Fitted {
    /// The name reports give it: `endstop[1]`, `radius`, `tower_angle[2]`,
    /// `rod`, `tilt_x`, `tilt_y` (towers numbered from 1, as in presets).
    pub fn name(self) -> String {
        match self {
            Fitted::Endstop(i) => format!("endstop[{}]", i + 1),
            Fitted::Radius => "radius".into(),
            Fitted::TowerAngle(i) => format!("tower_angle[{}]", i + 1),
            Fitted::Rod => "rod".into(),
            Fitted::TiltX => "tilt_x".into(),
            Fitted::TiltY => "tilt_y".into(),
        }
    }

    /// Whether the parameter is an angle (a tower angle or a bed slope),
    /// reported in arcseconds; lengths are reported in micrometres.
    pub fn is_angle(self) -> bool {
        matches!(self, Fitted::TowerAngle(_) | Fitted::TiltX | Fitted::TiltY)
    }

    /// The output unit: `um` or `arcsec`.
    pub fn unit(self) -> &'static str {
        if self.is_angle() { "arcsec" } else { "um" }
    }

    /// The difference `fitted − truth` of two values in this parameter's
    /// own units (mm, rad, slope), in the output unit (µm, arcsec; a slope
    /// as the angle atan(slope)).
    pub fn output_difference(self, fitted: f64, truth: f64) -> f64 {
        match self {
            Fitted::Endstop(_) | Fitted::Radius | Fitted::Rod => (fitted - truth) * UM_PER_MM,
            Fitted::TowerAngle(_) => (fitted - truth) * ARCSEC_PER_RAD,
            Fitted::TiltX | Fitted::TiltY => (fitted.atan() - truth.atan()) * ARCSEC_PER_RAD,
        }
    }
}

impl fmt::Display for Fitted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

/// The calibration method: which parameters the firmware fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, IntoStaticStr, VariantArray)]
pub enum Method {
    /// No calibration: the firmware commands the nominal geometry.
    #[default]
    #[strum(serialize = "none")]
    None,
    /// The three endstop offsets.
    #[strum(serialize = "endstops3")]
    Endstops3,
    /// + the common delta radius.
    #[strum(serialize = "radius4")]
    Radius4,
    /// + two tower angles (Klipper's basic 6, Marlin G33 P3, RRF 6-factor).
    #[strum(serialize = "standard6")]
    Standard6,
    /// Standard6 + the common rod length.
    #[strum(serialize = "rod7")]
    Rod7,
    /// Standard6 + the bed tilt in x and y.
    #[strum(serialize = "tilt8")]
    Tilt8,
    /// Standard6 + rod + tilt.
    #[strum(serialize = "full9")]
    Full9,
}

impl Method {
    /// The name presets give it: `none`, `standard6`, …
    pub fn name(self) -> &'static str {
        self.into()
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Method {
    /// The fitted parameters, in a fixed order.
    pub fn parameters(self) -> Vec<Fitted> {
        use Fitted::*;
        let endstops = [Endstop(0), Endstop(1), Endstop(2)];
        let standard = [
            Endstop(0),
            Endstop(1),
            Endstop(2),
            Radius,
            TowerAngle(0),
            TowerAngle(1),
        ];
        match self {
            Method::None => vec![],
            Method::Endstops3 => endstops.to_vec(),
            Method::Radius4 => vec![Endstop(0), Endstop(1), Endstop(2), Radius],
            Method::Standard6 => standard.to_vec(),
            Method::Rod7 => [&standard[..], &[Rod]].concat(),
            Method::Tilt8 => [&standard[..], &[TiltX, TiltY]].concat(),
            Method::Full9 => [&standard[..], &[Rod, TiltX, TiltY]].concat(),
        }
    }
}

/// A robot as built (or as the firmware believes it to be): geometry,
/// endstop offsets and bed slope. The bed is the plane
/// `z = bed_z_mm + slope[0]·x + slope[1]·y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Machine {
    pub robot: Robot,
    /// Real carriage height minus the height the firmware believes, per
    /// tower, after homing.
    pub endstop_mm: [f64; CHAINS],
    pub bed_slope: [f64; 2],
}

impl Machine {
    /// The machine with this geometry, no endstop offsets and a level bed.
    pub fn new(robot: Robot) -> Machine {
        Machine {
            robot,
            endstop_mm: [0.0; CHAINS],
            bed_slope: [0.0; 2],
        }
    }

    /// This machine with the firmware parameters `params` changed by `delta`.
    pub fn adjusted(&self, params: &[Fitted], delta: &[f64]) -> Machine {
        let mut m = *self;
        for (&param, &d) in params.iter().zip(delta) {
            match param {
                Fitted::Endstop(i) => m.endstop_mm[i] += d,
                Fitted::Radius => m.robot.rail_radius_mm.iter_mut().for_each(|s| *s += d),
                Fitted::TowerAngle(i) => {
                    m.robot.rail_angle_rad[i] += d;
                    m.robot.joint_angle_rad[i] += d;
                }
                Fitted::Rod => m.robot.link_mm.iter_mut().for_each(|l| *l += d),
                Fitted::TiltX => m.bed_slope[0] += d,
                Fitted::TiltY => m.bed_slope[1] += d,
            }
        }
        m
    }

    /// Height of the bed below (x, y), in mm above the plane's origin height.
    pub fn bed_height(&self, bed_z_mm: f64, x: f64, y: f64) -> f64 {
        bed_z_mm + self.bed_slope[0] * x + self.bed_slope[1] * y
    }

    /// Where this (real) machine goes when a firmware believing `belief`
    /// commands the point (x, y, z) of its own frame: the firmware solves its
    /// inverse kinematics and corrects by the endstop offsets it believes.
    /// `None` where either kinematics has no solution.
    pub fn reached(&self, belief: &Machine, command: [f64; 3]) -> Option<[f64; 3]> {
        let q = delta::inverse(&belief.robot, command)?;
        let q_real = std::array::from_fn(|i| q[i] - belief.endstop_mm[i] + self.endstop_mm[i]);
        delta::forward(&self.robot, q_real)
    }

    /// The position error (mm) of this machine at `target` (x, y, z above
    /// the bed plane's origin height, in the bed frame), when the firmware
    /// believes `belief`: the firmware compensates its believed bed slope by
    /// shearing z, and the error is measured against the real bed, sheared
    /// alike. With level beds this is `FK_real(IK_belief(p)) − p`.
    pub fn error(&self, belief: &Machine, target: [f64; 3]) -> Option<[f64; 3]> {
        let [x, y, z] = target;
        let command = [x, y, z + belief.bed_slope[0] * x + belief.bed_slope[1] * y];
        let p = self.reached(belief, command)?;
        let ideal = z + self.bed_slope[0] * x + self.bed_slope[1] * y;
        Some([p[0] - x, p[1] - y, p[2] - ideal])
    }
}
