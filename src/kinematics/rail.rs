//! Leaning rails: where a carriage is when the firmware commands it to q.
//!
//! Rail i stands at angle φ_i and radius s_i; its foot F_i = s_i·r̂_i is at
//! z = 0, with r̂_i = (cos φ_i, sin φ_i, 0) pointing out from the centre
//! through the rail and t̂_i = ẑ × r̂_i = (−sin φ_i, cos φ_i, 0) towards
//! increasing φ (counter-clockwise seen from above). A rail that leans by
//! θr radially (top outward: positive) and θt tangentially (top towards
//! +t̂: positive) runs along
//!
//!   u_i = (tan θr·r̂_i + tan θt·t̂_i + ẑ) / |tan θr·r̂_i + tan θt·t̂_i + ẑ|,
//!
//! so that at any height z the rail is z·tan θr out and z·tan θt across
//! from where a vertical rail would be. The firmware commands the carriage
//! travel q (it believes the rail vertical); the carriage moves q along its
//! rail from the foot: C_i(q) = F_i + q·u_i, at the height z = q·u_i,z,
//! which is q·(1 − O(θ²)). A lean applies to both kinematic models.
//!
//! The carriage turns with its rail but not about it: its cross axis (the
//! direction from its b joint to its a joint, for six rods) is t̂_i made
//! perpendicular to the rail, w_i = (t̂_i − (t̂_i·u_i)·u_i)/|…|. A radial
//! lean leaves w_i = t̂_i; a tangential lean tilts it by θt (the carriage's
//! two joints are then at heights that differ by spacing·sin θt).

use super::real::Real;

/// The lean of one rail from vertical, about its foot at z = 0, rad.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lean {
    /// Top outward (away from the centre): positive.
    pub radial_rad: f64,
    /// Top towards increasing rail angle (counter-clockwise from above): positive.
    pub tangential_rad: f64,
}

/// The directions of one rail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailFrame {
    /// r̂: horizontal, from the centre out through the rail's foot.
    pub radial: [f64; 3],
    /// t̂ = ẑ × r̂: horizontal, towards increasing rail angle.
    pub tangential: [f64; 3],
    /// u: the unit direction the carriage travels, up the rail.
    pub along: [f64; 3],
    /// w: the carriage's cross axis, t̂ made perpendicular to u.
    pub cross: [f64; 3],
}

impl RailFrame {
    /// The frame of a rail at angle `angle_rad` leaning by `lean`.
    pub fn new(angle_rad: f64, lean: Lean) -> RailFrame {
        let (s, c) = angle_rad.sin_cos();
        let radial = [c, s, 0.0];
        let tangential = [-s, c, 0.0];
        let (tr, tt) = (lean.radial_rad.tan(), lean.tangential_rad.tan());
        let raw = [tr * c - tt * s, tr * s + tt * c, 1.0];
        let along = unit(raw);
        let dot = tangential[0] * along[0] + tangential[1] * along[1];
        let cross = unit([
            tangential[0] - dot * along[0],
            tangential[1] - dot * along[1],
            -dot * along[2],
        ]);
        RailFrame {
            radial,
            tangential,
            along,
            cross,
        }
    }

    /// The carriage's centre at travel `q_mm` on the rail whose foot is at
    /// radius `radius_mm`: F + q·u.
    #[inline(always)]
    pub fn carriage(&self, radius_mm: f64, q_mm: f64) -> [f64; 3] {
        self.carriage_of(radius_mm, q_mm)
    }

    /// [`RailFrame::carriage`] on any [`Real`] (the same operations).
    #[inline(always)]
    pub fn carriage_of<T: Real>(&self, radius_mm: T, q_mm: T) -> [T; 3] {
        let c = T::splat;
        [
            radius_mm * c(self.radial[0]) + q_mm * c(self.along[0]),
            radius_mm * c(self.radial[1]) + q_mm * c(self.along[1]),
            q_mm * c(self.along[2]),
        ]
    }
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    #[test]
    fn a_radial_lean_moves_the_carriage_out_by_z_tan_theta() {
        let theta = 0.3f64.to_radians();
        for angle in [0.0f64, 120.0, 240.0, 17.0] {
            let f = RailFrame::new(
                angle.to_radians(),
                Lean {
                    radial_rad: theta,
                    tangential_rad: 0.0,
                },
            );
            let vertical = RailFrame::new(angle.to_radians(), Lean::default());
            for q in [0.0, 150.0, 400.0] {
                let c = f.carriage(125.5, q);
                let z = c[2];
                // the same height on a vertical rail
                let v = [vertical.radial[0] * 125.5, vertical.radial[1] * 125.5, z];
                let d = [c[0] - v[0], c[1] - v[1], 0.0];
                assert!((dot(d, f.radial) - z * theta.tan()).abs() < 1e-12, "{d:?}");
                assert!(dot(d, f.tangential).abs() < 1e-12);
                // the carriage travelled q along the rail from the foot
                let foot = f.carriage(125.5, 0.0);
                let run = [c[0] - foot[0], c[1] - foot[1], c[2] - foot[2]];
                assert!((dot(run, run).sqrt() - q).abs() < 1e-12);
                assert!((z - q * theta.cos()).abs() < 1e-12);
            }
            // a radial lean keeps the cross axis horizontal and tangential
            assert!((dot(f.cross, f.tangential) - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn a_tangential_lean_moves_across_and_tilts_the_cross_axis() {
        let theta = -0.7f64.to_radians();
        let f = RailFrame::new(
            2.0,
            Lean {
                radial_rad: 0.0,
                tangential_rad: theta,
            },
        );
        let c = f.carriage(100.0, 300.0);
        let off = [c[0] - 100.0 * f.radial[0], c[1] - 100.0 * f.radial[1], 0.0];
        assert!((dot(off, f.tangential) - c[2] * theta.tan()).abs() < 1e-12);
        assert!(dot(off, f.radial).abs() < 1e-12);
        // w ⟂ u, unit, and tilted by θ from t̂ (its z is −sin θ)
        assert!(dot(f.cross, f.along).abs() < 1e-15);
        assert!((dot(f.cross, f.cross) - 1.0).abs() < 1e-15);
        assert!((f.cross[2] + theta.sin()).abs() < 1e-15);
        // both leans: the offsets at height z are z·tan of each
        let (tr, tt) = (0.4f64.to_radians(), 0.2f64.to_radians());
        let f = RailFrame::new(
            1.0,
            Lean {
                radial_rad: tr,
                tangential_rad: tt,
            },
        );
        let c = f.carriage(0.0, 250.0);
        assert!((dot(c, f.radial) - c[2] * tr.tan()).abs() < 1e-12);
        assert!((dot(c, f.tangential) - c[2] * tt.tan()).abs() < 1e-12);
    }
}
