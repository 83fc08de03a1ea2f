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
pub mod rotation;
pub mod six_rod;
pub mod tilt;
pub mod wrist;

use crate::study::{CHAINS, Geometry};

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
    pub fn nominal(g: &Geometry) -> Robot {
        let angles = g.rail_angle_deg.map(f64::to_radians);
        Robot {
            link_mm: g.link_length_mm,
            rail_radius_mm: g.rail_radius_mm,
            platform_radius_mm: g.platform_radius_mm,
            rail_angle_rad: angles,
            joint_angle_rad: angles,
            wrist_offset_mm: g.wrist_offset_mm,
        }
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
