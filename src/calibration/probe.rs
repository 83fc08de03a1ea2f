//! Probe patterns, and what a probe reads.
//!
//! The firmware descends at a probe point (x, y) of its own frame until
//! the probe triggers, where the real effector touches the real bed, and
//! records the height it believes it commanded. [`reading`] solves that
//! contact by a secant iteration on the commanded height: the real
//! height moves with the commanded one at a rate close to 1.

use super::Machine;

/// Where the firmware probes.
#[derive(Clone, Debug, PartialEq)]
pub enum Pattern {
    /// RepRapFirmware's 10-point guide pattern: the centre, 6 points on the
    /// edge at and between the towers, 3 at half radius towards the towers.
    Rrf10,
    /// Klipper's default: the centre and 6 points alternately at and
    /// between the towers, at radius × [0.95, 0.90, 0.85, 0.70, 0.75, 0.80]
    /// (Klipper's 90° + 60°·i with its tower C at 90°: here from tower 3).
    Klipper7,
    /// Explicit [x, y] points, mm.
    Points(Vec<[f64; 2]>),
}

/// Klipper's radius factors of its six outer points.
const KLIPPER_SCATTER: [f64; 6] = [0.95, 0.90, 0.85, 0.70, 0.75, 0.80];

impl Pattern {
    /// The probe points, mm, for towers at `tower_angle_rad` and probe radius
    /// `radius_mm`.
    pub fn points(&self, tower_angle_rad: [f64; 3], radius_mm: f64) -> Vec<[f64; 2]> {
        let at = |angle: f64, r: f64| {
            let (s, c) = angle.sin_cos();
            [r * c, r * s]
        };
        let sixty = std::f64::consts::FRAC_PI_3;
        match self {
            Pattern::Rrf10 => {
                let mut v = vec![[0.0, 0.0]];
                for &a in &tower_angle_rad {
                    v.push(at(a, radius_mm));
                    v.push(at(a + sixty, radius_mm));
                }
                v.extend(tower_angle_rad.iter().map(|&a| at(a, 0.5 * radius_mm)));
                v
            }
            Pattern::Klipper7 => {
                let mut v = vec![[0.0, 0.0]];
                for (i, f) in KLIPPER_SCATTER.iter().enumerate() {
                    v.push(at(tower_angle_rad[2] + sixty * i as f64, f * radius_mm));
                }
                v
            }
            Pattern::Points(p) => p.clone(),
        }
    }
}

/// Secant iterations of a probe reading at the most.
const READING_ITERATIONS: usize = 30;
/// Convergence of the commanded height, mm.
const READING_TOLERANCE_MM: f64 = 1e-12;

/// The height (relative to `bed_z_mm`) the firmware, believing `belief`,
/// records when probing the real machine `real` at (x, y) of its frame
/// (noise-free). `None` where the contact cannot be reached.
pub fn reading(real: &Machine, belief: &Machine, bed_z_mm: f64, xy: [f64; 2]) -> Option<f64> {
    // gap between the real effector and the real bed below it
    let gap = |h: f64| -> Option<f64> {
        let p = real.reached(belief, [xy[0], xy[1], bed_z_mm + h])?;
        Some(p[2] - real.bed_height(bed_z_mm, p[0], p[1]))
    };
    let (mut h0, mut g0) = (0.0, gap(0.0)?);
    let mut h1 = -g0;
    for _ in 0..READING_ITERATIONS {
        let g1 = gap(h1)?;
        if g1 == 0.0 || (h1 - h0).abs() < READING_TOLERANCE_MM {
            return Some(h1);
        }
        let slope = (g1 - g0) / (h1 - h0);
        if !slope.is_finite() || slope == 0.0 {
            return None;
        }
        (h0, g0) = (h1, g1);
        h1 -= g1 / slope;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Robot;

    fn towers() -> [f64; 3] {
        [0.0f64, 120.0, 240.0].map(f64::to_radians)
    }

    #[test]
    fn patterns_have_their_points() {
        let rrf = Pattern::Rrf10.points(towers(), 80.0);
        assert_eq!(rrf.len(), 10);
        assert_eq!(rrf[0], [0.0, 0.0]);
        let radii: Vec<f64> = rrf.iter().map(|p| p[0].hypot(p[1])).collect();
        assert_eq!(radii.iter().filter(|r| (*r - 80.0).abs() < 1e-9).count(), 6);
        assert_eq!(radii.iter().filter(|r| (*r - 40.0).abs() < 1e-9).count(), 3);
        // the half-radius points are towards the towers
        for (p, a) in rrf[7..].iter().zip(towers()) {
            assert!((p[1].atan2(p[0]) - a).sin().abs() < 1e-12);
        }
        let k = Pattern::Klipper7.points(towers(), 100.0);
        assert_eq!(k.len(), 7);
        let r: Vec<f64> = k[1..].iter().map(|p| p[0].hypot(p[1])).collect();
        for (ri, f) in r.iter().zip(KLIPPER_SCATTER) {
            assert!((ri - 100.0 * f).abs() < 1e-9);
        }
        // the first outer point is at tower 3, the third at tower 1
        assert!((k[1][1].atan2(k[1][0]) - towers()[2]).sin().abs() < 1e-12);
        assert!((k[3][1].atan2(k[3][0]) - towers()[0]).sin().abs() < 1e-12);
    }

    #[test]
    fn a_nominal_machine_reads_zero_and_an_endstop_offset_reads_itself() {
        let nominal = Machine::new(Robot::thesis());
        for xy in Pattern::Rrf10.points(towers(), 80.0) {
            let h = reading(&nominal, &nominal, 200.0, xy).unwrap();
            assert!(h.abs() < 1e-12, "{h}");
        }
        // all carriages 0.5 mm high: the bed is met 0.5 mm lower
        let mut high = nominal;
        high.endstop_mm = [0.5; 3];
        let h = reading(&high, &nominal, 200.0, [10.0, -20.0]).unwrap();
        assert!((h + 0.5).abs() < 1e-12, "{h}");
        // a sloped bed is read as its height under the effector
        let mut sloped = nominal;
        sloped.bed_slope = [1e-3, 0.0];
        let h = reading(&sloped, &nominal, 200.0, [50.0, 0.0]).unwrap();
        assert!((h - 0.05).abs() < 1e-12, "{h}");
    }
}
