//! Linear delta inverse and forward kinematics.
//!
//! Chain i: d_i = p + b_i − s_i, link vector l_i = d_i − q_i ẑ, |l_i| = l_i.
//! Squaring (thesis 3.2): l_i² = |d_i,xy|² + (p_z − q_i)², so with the
//! platform above the sliders
//!
//!   q_i = p_z − sqrt(l_i² − |d_i,xy|²)                          (IK)
//!
//! (the thesis' d·u − sqrt(dᵀ(uuᵀ − I)d + l²) with u = ẑ is the same).
//! Forward kinematics is the intersection of the three spheres
//! |p − c_i| = l_i with c_i = s_i − b_i + q_i ẑ, solved in general (unequal
//! chains, any rail angles): with r = p − c_1 and a_j = c_j − c_1,
//! subtracting sphere 1 from spheres 2 and 3 gives two linear equations
//! a_j · r = g_j, g_j = (|a_j|² + l_1² − l_j²)/2. Their solutions form the
//! line r = r_0 + t n with r_0 in span(a_2, a_3) and n = a_2 × a_3; then
//! |r|² = l_1² gives t² |n|² = l_1² − |r_0|² (r_0 ⟂ n), and the root with
//! the larger z is the platform above the sliders. |n|² equals the Gram
//! determinant (Lagrange's identity), so no cross-product norm is needed.
//! The thesis' closed form is not used: it assumes equal (Rp − s) on all
//! chains and its k3 is garbled in the transcription.

use super::Robot;
use super::real::{Real, cross, dot, sub};

/// Slider heights that put the TCP at `p`, or `None` if a link cannot reach.
pub fn inverse(robot: &Robot, p: [f64; 3]) -> Option<[f64; 3]> {
    let mut q = [0.0; 3];
    for (i, qi) in q.iter_mut().enumerate() {
        let c = robot.centre_xy(i);
        let dx = p[0] - c[0];
        let dy = p[1] - c[1];
        let h2 = robot.link_mm[i] * robot.link_mm[i] - dx * dx - dy * dy;
        if h2.is_nan() || h2 <= 0.0 {
            return None;
        }
        *qi = p[2] - h2.sqrt();
    }
    Some(q)
}

/// Intersection of three spheres (centres `c`, radii `r`), the root with
/// the larger z. `None` when the spheres do not meet or the centres are
/// collinear.
#[inline]
pub fn intersect_spheres(c: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let (p, ok) = intersect_spheres_unchecked(c, r);
    ok.then_some(p)
}

/// [`intersect_spheres`] without branches, for the batched kernel: always
/// returns a point, and whether it is a real solution. The arithmetic is
/// the same operation for operation, so both give the same bits.
#[inline(always)]
pub fn intersect_spheres_unchecked(c: [[f64; 3]; 3], r: [f64; 3]) -> ([f64; 3], bool) {
    intersect_spheres_squared(c, [r[0] * r[0], r[1] * r[1], r[2] * r[2]])
}

/// [`intersect_spheres_unchecked`] of the spheres' squared radii `r2`.
#[inline(always)]
pub fn intersect_spheres_squared(c: [[f64; 3]; 3], r2: [f64; 3]) -> ([f64; 3], bool) {
    intersect_spheres_squared_of(c, r2)
}

/// [`intersect_spheres_squared`] on any [`Real`]: lane by lane, the same
/// operations and bits.
#[inline(always)]
pub fn intersect_spheres_squared_of<T: Real>(c: [[T; 3]; 3], r2: [T; 3]) -> ([T; 3], T::Mask) {
    let a2 = sub(c[1], c[0]);
    let a3 = sub(c[2], c[0]);
    let r1sq = r2[0];
    let d22 = dot(a2, a2);
    let d33 = dot(a3, a3);
    let d23 = dot(a2, a3);
    let half = T::splat(0.5);
    let g2 = half * (d22 + r1sq - r2[1]);
    let g3 = half * (d33 + r1sq - r2[2]);
    let det = d22 * d33 - d23 * d23;
    let inv = T::splat(1.0) / det;
    let x = (g2 * d33 - g3 * d23) * inv;
    let y = (g3 * d22 - g2 * d23) * inv;
    let r0 = [
        x * a2[0] + y * a3[0],
        x * a2[1] + y * a3[1],
        x * a2[2] + y * a3[2],
    ];
    let n = cross(a2, a3);
    let h2 = (r1sq - dot(r0, r0)) * inv;
    let zero = T::splat(0.0);
    let ok = det.gt(zero) & h2.ge(zero);
    let t = h2.max_zero().sqrt().copysign(n[2]);
    (
        [
            c[0][0] + r0[0] + t * n[0],
            c[0][1] + r0[1] + t * n[1],
            c[0][2] + r0[2] + t * n[2],
        ],
        ok,
    )
}

/// TCP position for slider heights `q`, or `None` if the geometry has no
/// real solution (or the solution is not above every slider).
pub fn forward(robot: &Robot, q: [f64; 3]) -> Option<[f64; 3]> {
    let c = std::array::from_fn(|i| {
        let xy = robot.centre_xy(i);
        [xy[0], xy[1], q[i]]
    });
    let p = intersect_spheres(c, robot.link_mm)?;
    if q.iter().all(|qi| p[2] > *qi) {
        Some(p)
    } else {
        None
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};
    use rand::{RngExt, SeedableRng};

    fn perturbed(rng: &mut impl rand::Rng, scale: f64) -> Robot {
        let mut r = Robot::thesis();
        let mut d = || scale * (2.0 * rng.random::<f64>() - 1.0);
        for i in 0..3 {
            r.link_mm[i] += d();
            r.rail_radius_mm[i] += d();
            r.platform_radius_mm[i] += d();
            r.rail_angle_rad[i] += d() * 1e-3;
        }
        r
    }

    fn workspace_point(rng: &mut impl rand::Rng) -> [f64; 3] {
        let rad = 80.0 * rng.random::<f64>().sqrt();
        let th = std::f64::consts::TAU * rng.random::<f64>();
        [
            rad * th.cos(),
            rad * th.sin(),
            200.0 + 200.0 * rng.random::<f64>(),
        ]
    }

    /// Newton's method on the three sphere equations, with nalgebra: an
    /// independent check of the closed-form intersection.
    fn newton(robot: &Robot, q: [f64; 3], start: [f64; 3]) -> [f64; 3] {
        let mut p = Vector3::from(start);
        for _ in 0..50 {
            let mut f = Vector3::zeros();
            let mut j = Matrix3::zeros();
            for i in 0..3 {
                let c = robot.centre_xy(i);
                let d = Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - q[i]);
                f[i] = d.norm_squared() - robot.link_mm[i] * robot.link_mm[i];
                j.set_row(i, &(2.0 * d.transpose()));
            }
            let step = j.lu().solve(&f).unwrap();
            p -= step;
            if step.norm() < 1e-13 {
                break;
            }
        }
        [p[0], p[1], p[2]]
    }

    #[test]
    fn ik_then_fk_round_trips_with_perturbed_geometry() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut worst: f64 = 0.0;
        for _ in 0..20_000 {
            let robot = perturbed(&mut rng, 0.5);
            let p = workspace_point(&mut rng);
            let q = inverse(&robot, p).unwrap();
            let back = forward(&robot, q).unwrap();
            for k in 0..3 {
                worst = worst.max((back[k] - p[k]).abs());
            }
        }
        assert!(worst <= 1e-9, "round trip error {worst} mm");
    }

    #[test]
    fn fk_matches_an_independent_newton_solve() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..2_000 {
            let robot = perturbed(&mut rng, 1.0);
            // slider heights from the nominal robot, so robot and q disagree
            let q = inverse(&Robot::thesis(), workspace_point(&mut rng)).unwrap();
            let p = forward(&robot, q).unwrap();
            let start = [p[0] + 3.0, p[1] - 2.0, p[2] + 5.0];
            let n = newton(&robot, q, start);
            for k in 0..3 {
                assert!((n[k] - p[k]).abs() < 1e-9, "{n:?} vs {p:?}");
            }
            // and it satisfies the sphere equations
            for i in 0..3 {
                let c = robot.centre_xy(i);
                let d2 = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - q[i]).powi(2);
                assert!((d2.sqrt() - robot.link_mm[i]).abs() < 1e-10);
            }
        }
    }

    #[test]
    fn ik_matches_thesis_form_and_platform_is_above_sliders() {
        // thesis 3.1.1: q = d·u − sqrt(dᵀ(uuᵀ − I)d + l²) with u = ẑ
        let robot = Robot::thesis();
        let p = [30.0, -20.0, 300.0];
        let q = inverse(&robot, p).unwrap();
        for i in 0..3 {
            let c = robot.centre_xy(i);
            let d = [p[0] - c[0], p[1] - c[1], p[2]];
            let thesis = d[2] - (-(d[0] * d[0] + d[1] * d[1]) + robot.link_mm[i].powi(2)).sqrt();
            assert!((thesis - q[i]).abs() < 1e-12);
            assert!(q[i] < p[2]);
        }
        // at the centre, by symmetry, all sliders are at the same height
        let q0 = inverse(&robot, [0.0, 0.0, 300.0]).unwrap();
        assert!((q0[0] - q0[1]).abs() < 1e-12 && (q0[1] - q0[2]).abs() < 1e-12);
        let expected = 300.0 - (215.0f64.powi(2) - (125.5f64 - 19.9).powi(2)).sqrt();
        assert!((q0[0] - expected).abs() < 1e-12);
    }

    #[test]
    fn unreachable_geometry_has_no_solution() {
        let robot = Robot::thesis();
        assert!(inverse(&robot, [300.0, 0.0, 300.0]).is_none());
        // sliders so far apart that the spheres cannot meet
        assert!(forward(&robot, [0.0, 500.0, 1000.0]).is_none());
        // collinear centres
        let c = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert!(intersect_spheres(c, [5.0, 5.0, 5.0]).is_none());
    }

    #[test]
    fn a_longer_link_moves_the_platform_up() {
        let nominal = Robot::thesis();
        let q = inverse(&nominal, [0.0, 0.0, 300.0]).unwrap();
        let mut longer = nominal;
        for l in &mut longer.link_mm {
            *l += 0.1;
        }
        let p = forward(&longer, q).unwrap();
        // all three links longer by δ: the platform rises by δ·l/sqrt(l² − ρ²)
        let rho: f64 = 125.5 - 19.9;
        let rise = 0.1 * 215.0 / (215.0f64.powi(2) - rho * rho).sqrt();
        assert!((p[2] - 300.0 - rise).abs() < 1e-4, "{}", p[2] - 300.0);
        assert!(p[0].abs() < 1e-9 && p[1].abs() < 1e-9);
    }
}
