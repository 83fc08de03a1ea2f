//! Rotations of the platform and the wrist: 3×3 matrices, the exponential
//! map, and the angles the responses report.
//!
//! Convention (docs/six-rod.md): an orientation is R = Rx(roll)·Ry(pitch)·Rz(twist),
//! rotations about the fixed x, y and z axes applied twist first. The
//! agile eye's own angles are the same convention without the twist:
//! R_w(α, β) = Rx(α)·Ry(β), which is what its inverse kinematics (thesis
//! eq. 3.7) says: θ2 = α is the angle of the tool's y axis about x, and
//! θ1 = atan(cos α·tan β) the angle of the tool's x axis about y. With
//! R = Rx(a)·Ry(b)·Rz(c),
//!
//!   R = | cb·cc             −cb·sc             sb    |
//!       | ca·sc + sa·sb·cc   ca·cc − sa·sb·sc  −sa·cb |
//!       | sa·sc − ca·sb·cc   sa·cc + ca·sb·sc   ca·cb |
//!
//! so b = atan2(R₀₂, √(R₀₀² + R₀₁²)), a = atan2(−R₁₂, R₂₂), c = atan2(−R₀₁, R₀₀).
//! The platform normal is n = R·ẑ (the third column); the tilt is its angle
//! from ẑ, atan2(√(R₀₂² + R₁₂²), R₂₂), and does not depend on the twist.

use super::real::Real;

/// A rotation matrix, rows first.
pub type Mat3 = [[f64; 3]; 3];

/// The identity.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// R·v.
#[inline(always)]
pub fn apply(r: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

/// A·B.
#[inline(always)]
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    out
}

/// Below this angle the exponential map uses its series (the first term
/// left out, θ⁸/9!, is below 10⁻²² of the kept ones).
const SERIES_ANGLE_RAD: f64 = 1e-2;

/// exp(\[ω\]×): the rotation by |ω| about ω/|ω| (Rodrigues),
/// I + (sin θ/θ)·\[ω\]× + ((1 − cos θ)/θ²)·\[ω\]×².
#[inline(always)]
pub fn exp(w: [f64; 3]) -> Mat3 {
    let t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    if t2 < SERIES_ANGLE_RAD * SERIES_ANGLE_RAD {
        return exp_series(w);
    }
    let t = t2.sqrt();
    rodrigues(w, t.sin() / t, (1.0 - t.cos()) / t2)
}

/// [`exp`] by its series, for |ω| below 10⁻² rad (above, it drifts from
/// the rotation: the caller checks).
#[inline(always)]
pub fn exp_series(w: [f64; 3]) -> Mat3 {
    exp_series_of(w)
}

/// [`exp_series`] on any [`Real`]: lane by lane, the same operations and
/// bits.
#[inline(always)]
pub fn exp_series_of<T: Real>(w: [T; 3]) -> [[T; 3]; 3] {
    let t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let c = T::splat;
    // the coefficients' reciprocals: multiplications, not divisions
    rodrigues(
        w,
        c(1.0) - t2 * c(1.0 / 6.0) * (c(1.0) - t2 * c(1.0 / 20.0) * (c(1.0) - t2 * c(1.0 / 42.0))),
        c(0.5) - t2 * c(1.0 / 24.0) * (c(1.0) - t2 * c(1.0 / 30.0) * (c(1.0) - t2 * c(1.0 / 56.0))),
    )
}

/// I + a·\[ω\]× + b·\[ω\]×².
#[inline(always)]
fn rodrigues<T: Real>(w: [T; 3], a: T, b: T) -> [[T; 3]; 3] {
    let [x, y, z] = w;
    let one = T::splat(1.0);
    [
        [
            one - b * (y * y + z * z),
            -a * z + b * x * y,
            a * y + b * x * z,
        ],
        [
            a * z + b * x * y,
            one - b * (x * x + z * z),
            -a * x + b * y * z,
        ],
        [
            -a * y + b * x * z,
            a * x + b * y * z,
            one - b * (x * x + y * y),
        ],
    ]
}

/// Rotation about x by `a` rad.
pub fn rot_x(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

/// Rotation about y by `b` rad.
pub fn rot_y(b: f64) -> Mat3 {
    let (s, c) = b.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// Rotation about z by `c` rad.
pub fn rot_z(c: f64) -> Mat3 {
    let (s, co) = c.sin_cos();
    [[co, -s, 0.0], [s, co, 0.0], [0.0, 0.0, 1.0]]
}

/// The angles of an orientation, rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Angles {
    /// About x.
    pub roll: f64,
    /// About y.
    pub pitch: f64,
    /// About z.
    pub twist: f64,
}

/// The angles of R = Rx(roll)·Ry(pitch)·Rz(twist).
#[inline(always)]
pub fn angles(r: &Mat3) -> Angles {
    Angles {
        roll: (-r[1][2]).atan2(r[2][2]),
        pitch: r[0][2].atan2(r[0][0].hypot(r[0][1])),
        twist: (-r[0][1]).atan2(r[0][0]),
    }
}

/// Rx(roll)·Ry(pitch)·Rz(twist).
pub fn from_angles(a: Angles) -> Mat3 {
    mul(&rot_x(a.roll), &mul(&rot_y(a.pitch), &rot_z(a.twist)))
}

/// The angle of the normal R·ẑ from ẑ, rad.
#[inline(always)]
pub fn tilt(r: &Mat3) -> f64 {
    r[0][2].hypot(r[1][2]).atan2(r[2][2])
}

/// 1 − n_z of the normal n = R·ẑ without cancellation: the column is a
/// unit vector, so 1 − n_z = (n_x² + n_y²)/(1 + n_z).
#[inline(always)]
pub fn one_minus_nz(r: &Mat3) -> f64 {
    (r[0][2] * r[0][2] + r[1][2] * r[1][2]) / (1.0 + r[2][2])
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // matrix entries by row and column
mod tests {
    use super::*;

    fn close(a: &Mat3, b: &Mat3, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() <= tol))
    }

    #[test]
    fn exp_is_the_rotation_about_the_axis() {
        // about z by 0.3 (closed form) and by 1e-3 (series)
        for t in [0.3, 1e-3, 0.009_999, 0.010_001] {
            assert!(close(&exp([0.0, 0.0, t]), &rot_z(t), 1e-16));
            assert!(close(&exp([t, 0.0, 0.0]), &rot_x(t), 1e-16));
            assert!(close(&exp([0.0, t, 0.0]), &rot_y(t), 1e-16));
        }
        // orthonormal, and the axis is fixed
        let w = [0.002, -0.004, 0.001];
        let r = exp(w);
        let rt = [
            [r[0][0], r[1][0], r[2][0]],
            [r[0][1], r[1][1], r[2][1]],
            [r[0][2], r[1][2], r[2][2]],
        ];
        assert!(close(&mul(&r, &rt), &IDENTITY, 4e-16));
        let a = apply(&r, w);
        assert!((0..3).all(|k| (a[k] - w[k]).abs() < 1e-18));
        // series and closed form meet at the switch
        let w = [0.006, 0.0, 0.008]; // |w| = 0.01
        let t = 0.01f64;
        let n = [0.6, 0.0, 0.8];
        let (s, c) = t.sin_cos();
        let closed = |i: usize, j: usize| {
            let k = [[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]];
            let kk = (0..3).map(|m| k[i][m] * k[m][j]).sum::<f64>();
            f64::from(u8::from(i == j)) + s * k[i][j] + (1.0 - c) * kk
        };
        let r = exp([w[0] * (1.0 - 1e-12), 0.0, w[2] * (1.0 - 1e-12)]);
        for i in 0..3 {
            for j in 0..3 {
                assert!((r[i][j] - closed(i, j)).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn angles_invert_the_convention() {
        for (a, b, c) in [
            (0.01, -0.02, 0.03),
            (-0.4, 0.3, -1.2),
            (0.0, 0.0, 0.0),
            (1e-6, 2e-6, -3e-6),
        ] {
            let r = from_angles(Angles {
                roll: a,
                pitch: b,
                twist: c,
            });
            let back = angles(&r);
            assert!((back.roll - a).abs() < 1e-15, "{back:?}");
            assert!((back.pitch - b).abs() < 1e-15);
            assert!((back.twist - c).abs() < 1e-15);
            // the tilt is the normal's angle from z: cos tilt = cos a cos b
            let expect = (a.cos() * b.cos()).acos();
            assert!((tilt(&r) - expect).abs() < 1e-7, "{} {expect}", tilt(&r));
            assert!((one_minus_nz(&r) - (1.0 - a.cos() * b.cos())).abs() < 1e-15);
        }
        // a pure twist does not tilt
        assert_eq!(tilt(&rot_z(0.5)), 0.0);
        // and a roll is about x: it moves ẑ towards −y
        let n = apply(&rot_x(0.1), [0.0, 0.0, 1.0]);
        assert!(n[1] < 0.0 && n[0] == 0.0);
    }
}
