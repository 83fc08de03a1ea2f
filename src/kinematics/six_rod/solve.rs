//! The pose of the platform from its six rod lengths: Newton's method on
//! (P, ω), no allocation (docs/six-rod.md, "The pose").
//!
//! Unknowns: the reference point P and the rotation R, updated as
//! R ← exp(\[δω\]×)·R (δω a small rotation in the world frame). Residual of
//! rod k, in mm (its root is the root of |v_k| − l_k):
//!
//!   f_k = (|v_k|² − l_k²) / (2 l_k),   v_k = P + R·b_k − A_k.
//!
//! Moving P by δP and turning the platform by δω moves the joint by
//! δP + δω × (R·b_k), so
//!
//!   ∂f_k/∂P = v_kᵀ / l_k,   ∂f_k/∂ω = (v_kᵀ [δω × R b_k] =) ((R·b_k) × v_k)ᵀ / l_k,
//!
//! exact at δω = 0: this is Newton's method, quadratically convergent,
//! with J·(δP, δω) = −f solved by Gaussian elimination with partial
//! pivoting. It stops when a step is below [`POSITION_TOL_MM`] and
//! [`ROTATION_TOL_RAD`]; then every rod's |v_k| − l_k must be within
//! [`POSITION_TOL_MM`] and every rod must rise from its carriage to the
//! platform (v_k,z > 0), or the pose is refused.

use super::{Pose, RODS, Rods};
use crate::kinematics::rotation::{self, IDENTITY};

/// Largest step of P at which the solve has converged, mm; also the
/// largest rod-length residual of an accepted pose.
pub const POSITION_TOL_MM: f64 = 1e-9;
/// Largest step of the rotation at which the solve has converged, rad.
pub const ROTATION_TOL_RAD: f64 = 1e-9;
/// Newton steps before a pose is given up (from the parallelogram start,
/// a tolerance-sized robot converges in three or four).
pub const MAX_ITERATIONS: usize = 16;

/// A converged pose and the Newton steps it took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    pub pose: Pose,
    pub iterations: usize,
}

/// The residuals f and the Jacobian J of `rods` at `pose` (rows: rods;
/// columns: P_x, P_y, P_z, ω_x, ω_y, ω_z).
#[inline(always)]
pub fn system(rods: &Rods, pose: &Pose) -> ([f64; RODS], [[f64; 6]; RODS]) {
    let mut f = [0.0; RODS];
    let mut j = [[0.0; 6]; RODS];
    for k in 0..RODS {
        let rb = rotation::apply(&pose.r, rods.platform[k]);
        let a = rods.carriage[k];
        let v = [
            pose.p_mm[0] + rb[0] - a[0],
            pose.p_mm[1] + rb[1] - a[1],
            pose.p_mm[2] + rb[2] - a[2],
        ];
        let l = rods.length[k];
        let inv = 1.0 / l;
        f[k] = 0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - l * l) * inv;
        let m = [
            rb[1] * v[2] - rb[2] * v[1],
            rb[2] * v[0] - rb[0] * v[2],
            rb[0] * v[1] - rb[1] * v[0],
        ];
        j[k] = [
            v[0] * inv,
            v[1] * inv,
            v[2] * inv,
            m[0] * inv,
            m[1] * inv,
            m[2] * inv,
        ];
    }
    (f, j)
}

/// x with A·x = b, by Gaussian elimination with partial pivoting; `None`
/// when A is singular (a zero or non-finite pivot).
#[inline(always)]
pub fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    for col in 0..6 {
        let mut pivot = col;
        for row in col + 1..6 {
            if a[row][col].abs() > a[pivot][col].abs() {
                pivot = row;
            }
        }
        let p = a[pivot][col];
        if p == 0.0 || !p.is_finite() {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let inv = 1.0 / p;
        for row in col + 1..6 {
            let factor = a[row][col] * inv;
            if factor != 0.0 {
                let pivot_row = a[col];
                for (x, p) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= factor * p;
                }
                b[row] -= factor * b[col];
            }
        }
    }
    let mut x = [0.0; 6];
    for row in (0..6).rev() {
        let mut s = b[row];
        for c in row + 1..6 {
            s -= a[row][c] * x[c];
        }
        x[row] = s / a[row][row];
    }
    Some(x)
}

/// The pose of the platform on `rods`, Newton from P = `start_mm`, R = I
/// (the parallelogram solution); `None` when it does not converge within
/// [`MAX_ITERATIONS`], the system is singular, or the converged pose is
/// refused (see the module's documentation).
pub fn solve(rods: &Rods, start_mm: [f64; 3]) -> Option<Solved> {
    let mut pose = Pose {
        p_mm: start_mm,
        r: IDENTITY,
    };
    for iteration in 1..=MAX_ITERATIONS {
        let (f, j) = system(rods, &pose);
        let step = solve6(j, f.map(|x| -x))?;
        for (p, d) in pose.p_mm.iter_mut().zip(&step[..3]) {
            *p += d;
        }
        let dw = [step[3], step[4], step[5]];
        pose.r = rotation::mul(&rotation::exp(dw), &pose.r);
        let dp = (step[0] * step[0] + step[1] * step[1] + step[2] * step[2]).sqrt();
        let dr = (dw[0] * dw[0] + dw[1] * dw[1] + dw[2] * dw[2]).sqrt();
        if !(dp.is_finite() && dr.is_finite()) {
            return None;
        }
        if dp <= POSITION_TOL_MM && dr <= ROTATION_TOL_RAD {
            return accept(rods, pose).then_some(Solved {
                pose,
                iterations: iteration,
            });
        }
    }
    None
}

/// Whether a converged pose satisfies every rod to [`POSITION_TOL_MM`]
/// with every rod rising from its carriage.
fn accept(rods: &Rods, pose: Pose) -> bool {
    let residuals = pose.residuals_mm(rods);
    let rising = (0..RODS).all(|k| pose.joint(rods, k)[2] > rods.carriage[k][2]);
    rising && residuals.iter().all(|r| r.abs() <= POSITION_TOL_MM)
}
