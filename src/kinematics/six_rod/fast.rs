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
//!
//! The code is written once on a [`Real`]: [`solve`] runs it on f64, and
//! the Monte Carlo on four trials at a time in the lanes of a vector
//! ([`solve_of`]). A lane that has stopped is frozen (its state selected
//! back) while the others step on, so each lane stops where [`solve`]
//! would and gives its bits.

use super::Pose;
use super::solve::POSITION_TOL_MM;
use crate::kinematics::CHAINS;
use crate::kinematics::delta::intersect_spheres_squared_of;
use crate::kinematics::real::{Real, cross, dot, sub};
use crate::kinematics::rotation::exp_series_of;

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
/// joints, whose z is 0), mm; on any [`Real`] (one trial per lane).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairOf<T> {
    /// C_i: the carriage's centre.
    pub carriage: [T; 3],
    /// hc_i: half the carriage's pair vector, a joint minus the centre.
    pub carriage_half: [T; 3],
    /// b_i: the pair's centre on the platform (x, y).
    pub joint: [T; 2],
    /// hp_i: half the platform's pair vector, a joint minus the centre.
    pub joint_half: [T; 2],
    /// l_i: the pair's mean rod.
    pub length: T,
    /// m_i: rod a minus rod b.
    pub mismatch: T,
}

/// One trial's pair.
pub type Pair = PairOf<f64>;

/// A rotation matrix of [`Real`]s, rows first.
type Mat<T> = [[T; 3]; 3];

/// What one evaluation at a rotation gives.
#[derive(Clone, Copy)]
struct Eval<T: Real> {
    p: [T; 3],
    r: Mat<T>,
    /// v̄_i, δ_i and g_i of each pair.
    centre_line: [[T; 3]; CHAINS],
    delta: [[T; 3]; CHAINS],
    g: [T; CHAINS],
    solved: T::Mask,
}

/// `a` where `m` holds, else `b`, lane by lane.
#[inline(always)]
fn select3<T: Real>(m: T::Mask, a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        T::select(m, a[0], b[0]),
        T::select(m, a[1], b[1]),
        T::select(m, a[2], b[2]),
    ]
}

/// [`select3`] of three rows.
#[inline(always)]
fn select33<T: Real>(m: T::Mask, a: &[[T; 3]; 3], b: &[[T; 3]; 3]) -> [[T; 3]; 3] {
    [
        select3(m, a[0], b[0]),
        select3(m, a[1], b[1]),
        select3(m, a[2], b[2]),
    ]
}

/// [`select3`] of evaluations.
#[inline(always)]
fn select_eval<T: Real>(m: T::Mask, a: &Eval<T>, b: &Eval<T>) -> Eval<T> {
    Eval {
        p: select3(m, a.p, b.p),
        r: select33(m, &a.r, &b.r),
        centre_line: select33(m, &a.centre_line, &b.centre_line),
        delta: select33(m, &a.delta, &b.delta),
        g: select3(m, a.g, b.g),
        solved: T::select_mask(m, a.solved, b.solved),
    }
}

/// The pairs at the rotation `r`.
#[inline(always)]
fn evaluate<T: Real>(pairs: &[PairOf<T>; CHAINS], r: Mat<T>) -> Eval<T> {
    let zero = T::splat(0.0);
    let mut centres = [[zero; 3]; CHAINS];
    let mut r2 = [zero; CHAINS];
    let mut delta = [[zero; 3]; CHAINS];
    for i in 0..CHAINS {
        let p = &pairs[i];
        let rb = apply_xy(&r, p.joint);
        let rh = apply_xy(&r, p.joint_half);
        let d = sub(rh, p.carriage_half);
        delta[i] = d;
        centres[i] = sub(p.carriage, rb);
        r2[i] = p.length * p.length + T::splat(0.25) * p.mismatch * p.mismatch - dot(d, d);
    }
    let (p, solved) = intersect_spheres_squared_of(centres, r2);
    let mut centre_line = [[zero; 3]; CHAINS];
    let mut g = [zero; CHAINS];
    for i in 0..CHAINS {
        let v = sub(p, centres[i]);
        g[i] = dot(v, delta[i]) - T::splat(0.5) * pairs[i].length * pairs[i].mismatch;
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
fn apply_xy<T: Real>(r: &Mat<T>, v: [T; 2]) -> [T; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1],
        r[1][0] * v[0] + r[1][1] * v[1],
        r[2][0] * v[0] + r[2][1] * v[1],
    ]
}

/// The chord step M⁻¹·g, M⁻¹'s columns `cols` over the determinant
/// (`inv` its reciprocal).
#[inline(always)]
fn step<T: Real>(cols: &[[T; 3]; 3], inv: T, g: [T; CHAINS]) -> [T; 3] {
    let mut s = g;
    for (k, s) in s.iter_mut().enumerate() {
        *s = (cols[0][k] * g[0] + cols[1][k] * g[1] + cols[2][k] * g[2]) * inv;
    }
    s
}

/// |v| ≤ tol.
#[inline(always)]
fn small<T: Real>(v: [T; 3], tol: f64) -> T::Mask {
    dot(v, v).le(T::splat(tol * tol))
}

/// The pose of the platform on `pairs`, and whether it is accepted: every
/// rod within [`POSITION_TOL_MM`] (the bound above), the next chord step
/// below [`STEP_TOL_RAD`], every rod rising from its carriage. An
/// unaccepted pose is to be solved again by [`super::solve::solve`].
#[inline(always)]
pub fn solve(pairs: &[Pair; CHAINS]) -> (Pose, bool) {
    let (p_mm, r, ok) = solve_of(pairs);
    (Pose { p_mm, r }, ok)
}

/// [`solve`] on any [`Real`]: P, R and whether each lane's pose is
/// accepted. The chord iteration runs while some lane has not stopped
/// (converged, or [`STEPS`] steps taken); a stopped lane keeps its state.
#[inline(always)]
pub fn solve_of<T: Real>(pairs: &[PairOf<T>; CHAINS]) -> ([T; 3], Mat<T>, T::Mask) {
    let (zero, one) = (T::splat(0.0), T::splat(1.0));
    // R = I at ω = 0 (exp_series(0) is I exactly)
    let identity = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
    let mut e = evaluate(pairs, identity);
    let mut solved = e.solved;
    // M's rows (R = I) and M⁻¹'s columns, the adjugate over the determinant
    let mut rows = [[zero; 3]; CHAINS];
    for (i, row) in rows.iter_mut().enumerate() {
        let half = [pairs[i].joint_half[0], pairs[i].joint_half[1], zero];
        *row = cross(half, e.centre_line[i]);
    }
    let det = dot(rows[0], cross(rows[1], rows[2]));
    let inv = one / det;
    let cols = [
        cross(rows[1], rows[2]),
        cross(rows[2], rows[0]),
        cross(rows[0], rows[1]),
    ];
    let fit_tol = T::splat(0.5 * POSITION_TOL_MM);
    let mut w = [zero; 3];
    // lanes still stepping, and whether each converged where it stopped
    let mut stepping = T::all_lanes();
    let mut converged = !stepping;
    for k in 0..=STEPS {
        let s = step(&cols, inv, e.g);
        // every pair's |g_i| (CHAINS = 3; no iterator in the lanes' code)
        let fits = e.g[0].abs().le(fit_tol * pairs[0].length)
            & e.g[1].abs().le(fit_tol * pairs[1].length)
            & e.g[2].abs().le(fit_tol * pairs[2].length);
        let now = small(s, STEP_TOL_RAD) & fits;
        converged = T::select_mask(stepping, now, converged);
        stepping = stepping & !now;
        if k == STEPS || !T::any(stepping) {
            break;
        }
        let next_w = sub(w, s);
        w = select3(stepping, next_w, w);
        let next = evaluate(pairs, exp_series_of(w));
        solved = T::select_mask(stepping, solved & next.solved, solved);
        e = select_eval(stepping, &next, &e);
    }
    let mut ok = converged & solved & det.is_finite() & det.ne(zero);
    ok = ok & small(w, LARGEST_ROTATION_RAD);
    for i in 0..CHAINS {
        let (v, d) = (e.centre_line[i], e.delta[i]);
        ok = ok & (v[2] + d[2]).gt(zero) & (v[2] - d[2]).gt(zero);
    }
    (e.p, e.r, ok)
}
