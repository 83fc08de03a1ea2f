//! Kinematics of the linear delta (thesis 3.1), the platform tilt and wrist
//! shift (thesis 3.3) and the agile-eye wrist (thesis 3.2).
//!
//! Frame: z vertical and up, rails vertical at angle φ_i and radius s_i
//! about the z axis; the platform joints sit at radius Rp_i from the
//! tool-centre point p, at the nominal angles φ_i; slider i is at height
//! q_i and the platform is above the sliders. All lengths in mm, angles in
//! radians inside this module; conversion to µm/arcsec happens at the
//! response boundary ([`UM_PER_MM`], [`ARCSEC_PER_RAD`]).
//!
//! This module owns the formulas in their plain scalar form. The Monte
//! Carlo kernel (`mc::kernel`) evaluates the same formulas in batches and is
//! tested against these.

pub mod delta;
pub mod rail;
pub mod real;
pub mod rotation;
pub mod six_rod;
pub mod tilt;
pub mod wrist;

/// Number of kinematic chains (rails, sliders, links) of the linear delta.
pub const CHAINS: usize = 3;
/// Number of actuated joints of the agile-eye wrist (θ1, θ2).
pub const WRIST_JOINTS: usize = 2;

/// The nominal geometry of the thesis robot, mm and deg: Kossel-mini class
/// (Marlin's kossel_mini example configuration: 215 mm rods, rail radius
/// 145 − 19.5 = 125.5 mm, effector offset 19.9 mm), wrist offset 50 mm.
/// These are the defaults of a preset's `[geometry]` (`crate::study`).
pub mod thesis {
    use super::CHAINS;

    pub const LINK_LENGTH_MM: f64 = 215.0;
    pub const RAIL_RADIUS_MM: f64 = 125.5;
    pub const PLATFORM_RADIUS_MM: f64 = 19.9;
    pub const RAIL_ANGLE_DEG: [f64; CHAINS] = [0.0, 120.0, 240.0];
    pub const WRIST_OFFSET_MM: f64 = 50.0;
}

/// Micrometres per millimetre.
pub const UM_PER_MM: f64 = 1000.0;
/// Arcseconds per radian.
pub const ARCSEC_PER_RAD: f64 = 180.0 / std::f64::consts::PI * 3600.0;

/// The geometry of one robot (nominal or as built), mm and rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    pub link_mm: [f64; CHAINS],
    pub rail_radius_mm: [f64; CHAINS],
    pub platform_radius_mm: [f64; CHAINS],
    /// Angle of rail i about z (as built).
    pub rail_angle_rad: [f64; CHAINS],
    /// Angle of platform joint i about the TCP (always the nominal rail angle:
    /// a rail placement error does not move the joints on the platform).
    pub joint_angle_rad: [f64; CHAINS],
    pub wrist_offset_mm: f64,
}

impl Robot {
    /// The robot of a nominal geometry in mm and degrees: every platform
    /// joint at its rail's angle. (A preset's `[geometry]` becomes one by
    /// `Robot::nominal`, in `crate::study`, the layer that reads presets.)
    pub fn from_mm_deg(
        link_mm: [f64; CHAINS],
        rail_radius_mm: [f64; CHAINS],
        platform_radius_mm: [f64; CHAINS],
        rail_angle_deg: [f64; CHAINS],
        wrist_offset_mm: f64,
    ) -> Robot {
        let angles = rail_angle_deg.map(f64::to_radians);
        Robot {
            link_mm,
            rail_radius_mm,
            platform_radius_mm,
            rail_angle_rad: angles,
            joint_angle_rad: angles,
            wrist_offset_mm,
        }
    }

    /// The thesis robot ([`thesis`]), as the default preset geometry gives it.
    pub fn thesis() -> Robot {
        Robot::from_mm_deg(
            [thesis::LINK_LENGTH_MM; CHAINS],
            [thesis::RAIL_RADIUS_MM; CHAINS],
            [thesis::PLATFORM_RADIUS_MM; CHAINS],
            thesis::RAIL_ANGLE_DEG,
            thesis::WRIST_OFFSET_MM,
        )
    }

    /// Horizontal position of the centre of the sphere of chain i (rail
    /// position s_i minus platform joint offset b_i): the TCP lies on a
    /// sphere of radius l_i about (centre_xy, q_i).
    pub fn centre_xy(&self, i: usize) -> [f64; 2] {
        let (sj, cj) = self.joint_angle_rad[i].sin_cos();
        if self.rail_angle_rad[i] == self.joint_angle_rad[i] {
            // rail and joint on one radial line: one radial offset
            let rho = self.rail_radius_mm[i] - self.platform_radius_mm[i];
            return [rho * cj, rho * sj];
        }
        let (sr, cr) = self.rail_angle_rad[i].sin_cos();
        [
            self.rail_radius_mm[i] * cr - self.platform_radius_mm[i] * cj,
            self.rail_radius_mm[i] * sr - self.platform_radius_mm[i] * sj,
        ]
    }
}
