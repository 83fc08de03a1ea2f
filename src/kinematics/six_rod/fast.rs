//! The Monte Carlo's pose solve: the six rod equations with P eliminated
//! exactly, a chord iteration on the rotation alone, straight-line code
//! (docs/six-rod.md, "The kernel's solve"). [`super::solve`] is the
//! reference; tests hold the two together.
//!
//! Pair i's rods are v_a = v̄ + δ and v_b = v̄ − δ, with v̄ = P + R·b_i − C_i
//! the pair's centre line and δ = R·hp_i − hc_i (hp, hc the half-spacing
//! vectors at the platform and the carriage). |v_a|² = l_a² and
//! |v_b|² = l_b² are, by their sum and difference,
//!
//!   |v̄|² = l² + m²/4 − |δ|²      and      g_i = v̄·δ − l·m/2 = 0.
//!
//! For a given R the three sums are three spheres: P is their
//! intersection, in closed form. That leaves the three differences for the
//! rotation ω (R = exp(\[ω\]×)). Turning the platform by δω changes δ by
//! δω × R·hp and v̄ by a term that meets δ, itself small, so
//! ∂g_i/∂ω ≈ ((R·hp_i) × v̄_i)ᵀ =: M_i. The chord iteration
//! ω ← ω − M⁻¹·g, M taken once at ω = 0 (where P is the parallelogram's
//! solution with the pairs' sum radii), contracts by about the size of the
//! rotation (10⁻³) per step: two to four steps take a tolerance-sized
//! robot's 10⁻³ rad below 10⁻¹¹ rad. It stops at the first evaluation whose
//! next step is below [`STEP_TOL_RAD`] and whose |g_i| are below
//! l_i·10⁻⁹/2: with the sums exact, rod a's residual is
//! |v_a| − l_a = 2·g_i/(|v_a| + l_a), so that bounds every rod's residual
//! by 10⁻⁹ mm. A trial that has not got there (a large rotation, a
//! singular M, spheres that do not meet) is not accepted, and the kernel
//! solves it again with [`super::solve`].

use super::Pose;
use super::solve::POSITION_TOL_MM;
use crate::kinematics::CHAINS;
use crate::kinematics::delta::intersect_spheres_squared;
use crate::kinematics::rotation::{self, Mat3};

/// Chord steps of the fast solve at the most (a tolerance-sized robot
/// takes two to four).
pub const STEPS: usize = 8;
/// The fast solve stops when its next step is below this, rad: the
/// rotation is then within about as much of the root, and P, which a turn
/// by δω moves by about 2·Rp·|δω|, well within 10⁻⁹ mm of it. (Newton's
/// `ROTATION_TOL_RAD` stop is on a quadratically convergent step, whose
/// error after it is far smaller than the step.)
pub const STEP_TOL_RAD: f64 = 1e-11;
/// The largest rotation (rad) the fast solve takes: the exponential map's
/// series holds below it.
const LARGEST_ROTATION_RAD: f64 = 1e-2;

/// One pair at the commanded travel, world frame (platform frame for the
/// joints, whose z is 0), mm.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pair {
    /// C_i: the carriage's centre.
    pub carriage: [f64; 3],
    /// hc_i: half the carriage's pair vector, a joint minus the centre.
    pub carriage_half: [f64; 3],
    /// b_i: the pair's centre on the platform (x, y).
    pub joint: [f64; 2],
    /// hp_i: half the platform's pair vector, a joint minus the centre.
    pub joint_half: [f64; 2],
    /// l_i: the pair's mean rod.
    pub length: f64,
    /// m_i: rod a minus rod b.
    pub mismatch: f64,
}

/// What one evaluation at a rotation gives.
#[derive(Clone, Copy)]
struct Eval {
    p: [f64; 3],
    r: Mat3,
    /// v̄_i, δ_i and g_i of each pair.
    centre_line: [[f64; 3]; CHAINS],
    delta: [[f64; 3]; CHAINS],
    g: [f64; CHAINS],
    solved: bool,
}

/// The pairs at the rotation `r`.
#[inline(always)]
fn evaluate(pairs: &[Pair; CHAINS], r: Mat3) -> Eval {
    let mut centres = [[0.0; 3]; CHAINS];
    let mut r2 = [0.0; CHAINS];
    let mut delta = [[0.0; 3]; CHAINS];
    for i in 0..CHAINS {
        let p = &pairs[i];
        let rb = apply_xy(&r, p.joint);
        let rh = apply_xy(&r, p.joint_half);
        let d = [
            rh[0] - p.carriage_half[0],
            rh[1] - p.carriage_half[1],
            rh[2] - p.carriage_half[2],
        ];
        delta[i] = d;
        centres[i] = [
            p.carriage[0] - rb[0],
            p.carriage[1] - rb[1],
            p.carriage[2] - rb[2],
        ];
        r2[i] = p.length * p.length + 0.25 * p.mismatch * p.mismatch
            - (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    let (p, solved) = intersect_spheres_squared(centres, r2);
    let mut centre_line = [[0.0; 3]; CHAINS];
    let mut g = [0.0; CHAINS];
    for i in 0..CHAINS {
        let v = [
            p[0] - centres[i][0],
            p[1] - centres[i][1],
            p[2] - centres[i][2],
        ];
        let d = delta[i];
        g[i] = v[0] * d[0] + v[1] * d[1] + v[2] * d[2] - 0.5 * pairs[i].length * pairs[i].mismatch;
        centre_line[i] = v;
    }
    Eval {
        p,
        r,
        centre_line,
        delta,
        g,
        solved,
    }
}

/// R·(x, y, 0).
#[inline(always)]
fn apply_xy(r: &Mat3, v: [f64; 2]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1],
        r[1][0] * v[0] + r[1][1] * v[1],
        r[2][0] * v[0] + r[2][1] * v[1],
    ]
}

#[inline(always)]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The pose of the platform on `pairs`, and whether it is accepted: every
/// rod within [`POSITION_TOL_MM`] (the bound above), the next chord step
/// below [`STEP_TOL_RAD`], every rod rising from its carriage. An
/// unaccepted pose is to be solved again by [`super::solve::solve`].
#[inline(always)]
pub fn solve(pairs: &[Pair; CHAINS]) -> (Pose, bool) {
    solve_steps::<true, STEPS>(pairs)
}

/// The chord iteration, stopping at convergence (`EARLY`) or after
/// `STEPS` steps.
#[inline(always)]
fn solve_steps<const EARLY: bool, const STEPS: usize>(pairs: &[Pair; CHAINS]) -> (Pose, bool) {
    // R = I at ω = 0 (exp_series(0) is I exactly)
    let mut e = evaluate(pairs, rotation::IDENTITY);
    let mut solved = e.solved;
    // M's rows (R = I) and M⁻¹'s columns, the adjugate over the determinant
    let half = |i: usize| [pairs[i].joint_half[0], pairs[i].joint_half[1], 0.0];
    let rows = [
        cross(half(0), e.centre_line[0]),
        cross(half(1), e.centre_line[1]),
        cross(half(2), e.centre_line[2]),
    ];
    let det = dot(rows[0], cross(rows[1], rows[2]));
    let inv = 1.0 / det;
    let cols = [
        cross(rows[1], rows[2]),
        cross(rows[2], rows[0]),
        cross(rows[0], rows[1]),
    ];
    let step_of = |g: [f64; CHAINS]| -> [f64; 3] {
        let k = |k: usize| (cols[0][k] * g[0] + cols[1][k] * g[1] + cols[2][k] * g[2]) * inv;
        [k(0), k(1), k(2)]
    };
    let small = |v: [f64; 3], tol: f64| dot(v, v) <= tol * tol;
    let mut w = [0.0; 3];
    let mut converged = false;
    for k in 0..=STEPS {
        let s = step_of(e.g);
        let mut fits = true;
        for (g, pair) in e.g.iter().zip(pairs) {
            fits &= g.abs() <= 0.5 * POSITION_TOL_MM * pair.length;
        }
        converged = small(s, STEP_TOL_RAD) & fits;
        if k == STEPS || (EARLY && converged) {
            break;
        }
        w = [w[0] - s[0], w[1] - s[1], w[2] - s[2]];
        e = evaluate(pairs, rotation::exp_series(w));
        solved &= e.solved;
    }
    let mut ok = converged & solved & det.is_finite() & (det != 0.0);
    ok &= small(w, LARGEST_ROTATION_RAD);
    for i in 0..CHAINS {
        let (v, d) = (e.centre_line[i], e.delta[i]);
        ok &= (v[2] + d[2] > 0.0) & (v[2] - d[2] > 0.0);
    }
    (Pose { p_mm: e.p, r: e.r }, ok)
}
