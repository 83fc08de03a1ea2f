//! The batched Monte Carlo kernel: evaluates a chunk of trials of one
//! target position for one configuration, structure-of-arrays, no
//! allocation.
//!
//! The formulas are those of `crate::kinematics`, inlined and arranged so
//! the compiler can vectorize the trial loop. The scalar reference of the
//! tests (`tests/it/support/reference.rs`) evaluates them plainly, and the
//! tests hold the two to 1e-12.

use crate::kinematics::{ARCSEC_PER_RAD, UM_PER_MM, delta, wrist};
use crate::mc::plan::{Plan, quantity};
use crate::mc::sampling::Target;
use crate::mc::simd::Isa;
use crate::mc::stats::{BINS, Moments};
use crate::mc::uncertainty::BatchAt;

/// A histogram counter: u32 where a round cannot reach 2³² trials per
/// configuration (the engine decides), else u64.
pub trait Count: Copy + Default + Send + 'static {
    fn bump(&mut self);
    fn widen(self) -> u64;
}

impl Count for u32 {
    #[inline(always)]
    fn bump(&mut self) {
        *self += 1;
    }
    fn widen(self) -> u64 {
        u64::from(self)
    }
}

impl Count for u64 {
    #[inline(always)]
    fn bump(&mut self) {
        *self += 1;
    }
    fn widen(self) -> u64 {
        self
    }
}

/// Trials per chunk.
pub const CHUNK: usize = 256;
/// Response rows of the kernel output (`Response::index` order): every
/// response but `ed` (the last, a calibrated robot's).
pub const ROWS: usize = crate::study::Response::Ed as usize;

/// What is fixed for a target position: the target and the commands the
/// controller sends (nominal inverse kinematics of delta and wrist).
#[derive(Clone, Copy, Debug)]
pub struct Nominal {
    pub target: Target,
    pub q_mm: [f64; 3],
    pub theta_rad: (f64, f64),
}

impl Nominal {
    /// `None` if the nominal robot cannot reach the target (validation makes
    /// this impossible for a valid study; the caller counts it infeasible).
    pub fn new(plan: &Plan, target: Target) -> Option<Nominal> {
        let q = delta::inverse(&plan.robot, target.p_mm)?;
        Some(Nominal {
            target,
            q_mm: q,
            theta_rad: wrist::inverse(target.alpha_rad, target.beta_rad),
        })
    }
}

/// How a position-major model evaluates a chunk of trials of one target
/// position: the plain model's batched kernel ([`evaluate`]), or the pose
/// model's (`crate::mc::pose`). Trials `0..n` of the chunk whose unit draws
/// are in `scratch.draws`, for configuration `config`: responses into
/// `scratch.out`, feasibility into `scratch.ok`; returns the infeasible
/// count. Implementations are `#[inline(always)]`: the instruction set's
/// [`Isa::evaluate`] compiles them.
pub(crate) trait Trials: Sync {
    /// `aim` says where the trials aim: a run's chunk shares one
    /// position's [`Nominal`], a Sobol chunk has one per trial
    /// ([`crate::mc::aim::Aims`]).
    fn evaluate<I: Isa, A: Aim>(
        &self,
        isa: I,
        plan: &Plan,
        config: usize,
        aim: &A,
        scratch: &mut Scratch,
        n: usize,
    ) -> usize;
}

/// Per-worker buffers, allocated once per work item.
pub struct Scratch {
    /// Unit draws, `[source][CHUNK]`.
    pub draws: Vec<f64>,
    deltas: Vec<f64>,
    zeros: Vec<f64>,
    /// Responses, `[row][CHUNK]`.
    pub out: Vec<f64>,
    pub ok: Vec<bool>,
    compact: Vec<f64>,
    /// Trials outside the series' range, `[CHUNK]`.
    outside: Vec<bool>,
    /// Histogram slots, `[response][CHUNK]`.
    slots: Vec<i32>,
    /// The pose model's perturbation of every quantity, `[quantity][CHUNK]`
    /// (empty for the plain model; rows no source touches stay 0).
    pub quantities: Vec<f64>,
}

impl Scratch {
    pub fn new(plan: &Plan) -> Scratch {
        Scratch {
            draws: vec![0.0; plan.sources.len().max(1) * CHUNK],
            deltas: vec![0.0; quantity::COUNT * CHUNK],
            zeros: vec![0.0; CHUNK],
            out: vec![0.0; ROWS * CHUNK],
            ok: vec![true; CHUNK],
            compact: vec![0.0; CHUNK],
            outside: vec![false; CHUNK],
            slots: vec![0; ROWS * CHUNK],
            quantities: match plan.model.pose() {
                Some(_) => vec![0.0; quantity::ALL * CHUNK],
                None => Vec::new(),
            },
        }
    }

    /// Where each quantity's perturbation comes from in `config`: no
    /// source (a zero row, scale 0), one source (its draw row and its
    /// half-width: the kernel multiplies in the trial loop, with no copy), or
    /// several (their sum Σ scale·draw built in `deltas`, scale 1). The kernel
    /// computes nominal + scale·row, the same operations as the reference.
    fn feeds(&mut self, plan: &Plan, config: usize, n: usize) -> [Feed; quantity::COUNT] {
        let mut feeds = [Feed::Zero; quantity::COUNT];
        for (s, source) in plan.sources.iter().enumerate() {
            let scale = source.scale[config];
            if scale == 0.0 {
                continue;
            }
            for &q in &source.quantities {
                feeds[q] = match feeds[q] {
                    Feed::Zero => Feed::Draw { source: s, scale },
                    Feed::Draw {
                        source: first,
                        scale: first_scale,
                    } => {
                        let (draws, deltas) = (&self.draws, &mut self.deltas);
                        let row = &mut deltas[q * CHUNK..q * CHUNK + n];
                        let a = &draws[first * CHUNK..first * CHUNK + n];
                        let b = &draws[s * CHUNK..s * CHUNK + n];
                        for ((d, u), v) in row.iter_mut().zip(a).zip(b) {
                            *d = first_scale * u + scale * v;
                        }
                        Feed::Sum
                    }
                    Feed::Sum => {
                        let (draws, deltas) = (&self.draws, &mut self.deltas);
                        let row = &mut deltas[q * CHUNK..q * CHUNK + n];
                        for (d, v) in row.iter_mut().zip(&draws[s * CHUNK..s * CHUNK + n]) {
                            *d += scale * v;
                        }
                        Feed::Sum
                    }
                };
            }
        }
        feeds
    }
}

/// See [`Scratch::feeds`].
#[derive(Clone, Copy, Debug)]
enum Feed {
    Zero,
    Draw { source: usize, scale: f64 },
    Sum,
}

/// The (row, scale) of a feed: perturbation of trial t = scale·row[t].
#[inline(always)]
fn feed<'a>(
    draws: &'a [f64],
    deltas: &'a [f64],
    zeros: &'a [f64],
    feed: Feed,
    q: usize,
    n: usize,
) -> (&'a [f64], f64) {
    match feed {
        Feed::Zero => (&zeros[..n], 0.0),
        Feed::Draw { source, scale } => (&draws[source * CHUNK..source * CHUNK + n], scale),
        Feed::Sum => (&deltas[q * CHUNK..q * CHUNK + n], 1.0),
    }
}

/// Where the kernel's series hold: both tilt ratios e_x/p'_z and e_y/p'_z
/// below 1e-3 in magnitude (position errors of a few micrometres to a few
/// tenths of a millimetre put them near 1e-6 to 1e-3). A trial outside is
/// evaluated again with `atan`, the division and the square root, after the
/// vector loop.
pub(crate) const SERIES_LIMIT: f64 = 1e-3;

/// atan x = x − x³/3 + x⁵/5 − x⁷/7 + …: for |x| < 1e-3 the first omitted
/// term, x⁹/9, is below 1e-24 of x.
#[inline(always)]
pub(crate) fn atan_series(x: f64) -> f64 {
    let x2 = x * x;
    x * (1.0 - x2 * (1.0 / 3.0 - x2 * (1.0 / 5.0 - x2 * (1.0 / 7.0))))
}

/// 1 − n_z of the platform normal n = (e_x, e_y, p'_z)/N from
/// u = (e_x² + e_y²)/p'_z² = tan²β + tan²α: n_z = (1 + u)^(−1/2), so
/// 1 − n_z = u/2 − 3u²/8 + 5u³/16 − 35u⁴/128 + …. Within the series limit
/// u < 2e-6, and the first omitted term is below 1e-17 of u/2.
#[inline(always)]
pub(crate) fn one_minus_nz_series(u: f64) -> f64 {
    u * (0.5 - u * (3.0 / 8.0 - u * (5.0 / 16.0)))
}

/// The same quantity in closed form, for any u ≥ 0, without cancellation:
/// 1 − 1/√(1+u) = u / (√(1+u)·(√(1+u) + 1)).
#[inline(always)]
pub(crate) fn one_minus_nz_exact(u: f64) -> f64 {
    let w = (1.0 + u).sqrt();
    u / (w * (w + 1.0))
}

/// The target and commands of trial `t` of a chunk.
pub(crate) trait Aim {
    /// Slider commands, mm.
    fn q_mm(&self, t: usize) -> [f64; 3];
    /// The platform target, mm.
    fn p_mm(&self, t: usize) -> [f64; 3];
    /// Wrist motor commands, rad.
    fn theta_rad(&self, t: usize) -> (f64, f64);
    /// The wrist target (roll, pitch), rad.
    fn alpha_beta_rad(&self, t: usize) -> (f64, f64);
}

impl Aim for Nominal {
    #[inline(always)]
    fn q_mm(&self, _t: usize) -> [f64; 3] {
        self.q_mm
    }
    #[inline(always)]
    fn p_mm(&self, _t: usize) -> [f64; 3] {
        self.target.p_mm
    }
    #[inline(always)]
    fn theta_rad(&self, _t: usize) -> (f64, f64) {
        self.theta_rad
    }
    #[inline(always)]
    fn alpha_beta_rad(&self, _t: usize) -> (f64, f64) {
        (self.target.alpha_rad, self.target.beta_rad)
    }
}

/// Evaluates trials `0..n` of the chunk whose unit draws are in
/// `scratch.draws`, for configuration `config`. Responses land in
/// `scratch.out`, feasibility in `scratch.ok`; returns the infeasible count.
/// Inlined into the caller's [`crate::mc::simd::Kernel`], so it is compiled
/// for the instruction set the kernel runs on.
/// `aim` says where the trials aim: a run's chunk shares one position's
/// [`Nominal`], a Sobol chunk has one per trial ([`crate::mc::aim::Aims`]).
#[inline(always)]
pub(crate) fn evaluate<A: Aim>(
    plan: &Plan,
    config: usize,
    aim: &A,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    // also tells the trial loop its index is below CHUNK (an `Aims` row's length)
    assert!(n <= CHUNK);
    let feeds = scratch.feeds(plan, config, n);
    if plan.angles {
        trials::<true, A>(plan, aim, scratch, &feeds, n)
    } else {
        trials::<false, A>(plan, aim, scratch, &feeds, n)
    }
}

/// What one trial reads: the perturbation rows and where it aims.
struct Inputs<'a, A> {
    dl: [(&'a [f64], f64); 3],
    ds: [(&'a [f64], f64); 3],
    dr: [(&'a [f64], f64); 3],
    da: [(&'a [f64], f64); 3],
    dq: [(&'a [f64], f64); 3],
    dh: (&'a [f64], f64),
    joint_cs: [(f64, f64); 3],
    aim: &'a A,
}

/// The platform responses of one trial.
#[derive(Clone, Copy)]
struct Platform {
    ex: f64,
    ey: f64,
    ez: f64,
    et: f64,
    roll: f64,
    pitch: f64,
    shift: f64,
    feasible: bool,
    /// Outside [`SERIES_LIMIT`]: evaluate again with `SERIES = false`.
    outside: bool,
}

/// Trial `t`: perturbed geometry, forward kinematics, errors, tilt and
/// shift. With `SERIES` the tilt and 1 − n_z use the series above (no
/// division but one, no `atan`), valid where `outside` is false; without,
/// `atan` and [`one_minus_nz_exact`], the closed forms of
/// `kinematics::tilt` written in the tilt ratios (equal to its
/// e²/(N(N + p′z)) for p′z > 0, which validation guarantees).
#[inline(always)]
fn platform<const ANGLES: bool, const SERIES: bool, A: Aim>(
    robot: &crate::kinematics::Robot,
    x: &Inputs<'_, A>,
    t: usize,
) -> Platform {
    let mut c = [[0.0f64; 3]; 3];
    let mut l = [0.0f64; 3];
    let q = x.aim.q_mm(t);
    for i in 0..3 {
        l[i] = robot.link_mm[i] + x.dl[i].1 * x.dl[i].0[t];
        let rail = robot.rail_radius_mm[i] + x.ds[i].1 * x.ds[i].0[t];
        let plat = robot.platform_radius_mm[i] + x.dr[i].1 * x.dr[i].0[t];
        let (sj, cj) = x.joint_cs[i];
        let angle = if ANGLES {
            x.da[i].1 * x.da[i].0[t]
        } else {
            0.0
        };
        if ANGLES && angle != 0.0 {
            let (sr, cr) = (robot.rail_angle_rad[i] + angle).sin_cos();
            c[i][0] = rail * cr - plat * cj;
            c[i][1] = rail * sr - plat * sj;
        } else {
            let rho = rail - plat;
            c[i][0] = rho * cj;
            c[i][1] = rho * sj;
        }
        c[i][2] = q[i] + x.dq[i].1 * x.dq[i].0[t];
    }
    let (p, solved) = delta::intersect_spheres_unchecked(c, l);
    let feasible = solved & (p[2] > c[0][2]) & (p[2] > c[1][2]) & (p[2] > c[2][2]);
    let target = x.aim.p_mm(t);
    let e0 = p[0] - target[0];
    let e1 = p[1] - target[1];
    let e2 = p[2] - target[2];
    let et = (e0 * e0 + e1 * e1 + e2 * e2).sqrt();
    let (xr, xp, roll, pitch, u, outside);
    if SERIES {
        let inv_pz = 1.0 / p[2];
        xr = e1 * inv_pz;
        xp = e0 * inv_pz;
        roll = atan_series(xr);
        pitch = atan_series(xp);
        outside = (xr.abs() >= SERIES_LIMIT) | (xp.abs() >= SERIES_LIMIT);
    } else {
        xr = e1 / p[2];
        xp = e0 / p[2];
        roll = xr.atan();
        pitch = xp.atan();
        outside = false;
    }
    u = xr * xr + xp * xp;
    let one_minus_nz = if SERIES {
        one_minus_nz_series(u)
    } else {
        one_minus_nz_exact(u)
    };
    let h = robot.wrist_offset_mm;
    let hr = h + x.dh.1 * x.dh.0[t];
    let dhh = hr - h;
    let shift = (dhh * dhh + 2.0 * h * hr * one_minus_nz).sqrt();
    Platform {
        ex: e0 * UM_PER_MM,
        ey: e1 * UM_PER_MM,
        ez: e2 * UM_PER_MM,
        et: et * UM_PER_MM,
        roll: roll * ARCSEC_PER_RAD,
        pitch: pitch * ARCSEC_PER_RAD,
        shift: shift * UM_PER_MM,
        feasible,
        outside,
    }
}

#[inline(always)]
fn trials<const ANGLES: bool, A: Aim>(
    plan: &Plan,
    aim: &A,
    scratch: &mut Scratch,
    feeds: &[Feed; quantity::COUNT],
    n: usize,
) -> usize {
    use quantity::*;
    let robot = &plan.robot;
    let (draws, deltas, zeros) = (&scratch.draws, &scratch.deltas, &scratch.zeros);
    let row = |q: usize| feed(draws, deltas, zeros, feeds[q], q, n);
    let inputs = Inputs {
        dl: [row(LINK), row(LINK + 1), row(LINK + 2)],
        ds: [row(RAIL_RADIUS), row(RAIL_RADIUS + 1), row(RAIL_RADIUS + 2)],
        dr: [
            row(PLATFORM_RADIUS),
            row(PLATFORM_RADIUS + 1),
            row(PLATFORM_RADIUS + 2),
        ],
        da: [row(RAIL_ANGLE), row(RAIL_ANGLE + 1), row(RAIL_ANGLE + 2)],
        dq: [row(SLIDER), row(SLIDER + 1), row(SLIDER + 2)],
        dh: row(WRIST_OFFSET),
        joint_cs: plan.joint_sin_cos,
        aim,
    };
    let (out, rest) = scratch.out.split_at_mut(4 * CHUNK);
    let (ex, rest_a) = out.split_at_mut(CHUNK);
    let (ey, rest_b) = rest_a.split_at_mut(CHUNK);
    let (ez, et) = rest_b.split_at_mut(CHUNK);
    let (roll, rest) = rest.split_at_mut(CHUNK);
    let (pitch, rest) = rest.split_at_mut(CHUNK);
    let (shift, _) = rest.split_at_mut(CHUNK);
    let ok = &mut scratch.ok[..n];
    let outside = &mut scratch.outside[..n];
    let (ex, ey, ez, et) = (&mut ex[..n], &mut ey[..n], &mut ez[..n], &mut et[..n]);
    let (roll, pitch, shift) = (&mut roll[..n], &mut pitch[..n], &mut shift[..n]);
    let mut infeasible = 0usize;
    let mut redo = 0usize;
    for t in 0..n {
        let v = platform::<ANGLES, true, A>(robot, &inputs, t);
        (ex[t], ey[t], ez[t], et[t]) = (v.ex, v.ey, v.ez, v.et);
        (roll[t], pitch[t], shift[t]) = (v.roll, v.pitch, v.shift);
        ok[t] = v.feasible;
        outside[t] = v.outside;
        infeasible += usize::from(!v.feasible);
        redo += usize::from(v.outside);
    }
    if redo > 0 {
        for t in 0..n {
            if outside[t] {
                let v = platform::<ANGLES, false, A>(robot, &inputs, t);
                (ex[t], ey[t], ez[t], et[t]) = (v.ex, v.ey, v.ez, v.et);
                (roll[t], pitch[t], shift[t]) = (v.roll, v.pitch, v.shift);
            }
        }
    }
    if plan.wrist {
        let d1 = row(WRIST_JOINT);
        let d2 = row(WRIST_JOINT + 1);
        let (wr, wp) = scratch.out[7 * CHUNK..9 * CHUNK].split_at_mut(CHUNK);
        for t in 0..n {
            let (t1, t2) = aim.theta_rad(t);
            let (alpha, beta) = aim.alpha_beta_rad(t);
            let (a, b) = wrist::forward(t1 + d1.1 * d1.0[t], t2 + d2.1 * d2.0[t]);
            wr[t] = (a - alpha) * ARCSEC_PER_RAD;
            wp[t] = (b - beta) * ARCSEC_PER_RAD;
        }
    }
    infeasible
}

/// Marks infeasible (counted, never averaged) every trial counted as
/// feasible whose values of the responses `rows` are not all finite, as a
/// geometry far outside the model's range can produce; returns how many.
/// Only called when a chunk's statistics showed such a value.
fn refuse_non_finite(scratch: &mut Scratch, n: usize, rows: &[usize]) -> usize {
    let mut refused = 0;
    for t in 0..n {
        let finite = rows.iter().all(|r| scratch.out[r * CHUNK + t].is_finite());
        if scratch.ok[t] && !finite {
            scratch.ok[t] = false;
            refused += 1;
        }
    }
    refused
}

/// Adds the chunk's feasible values of every response to `moments[r]` and
/// to the `[under, BINS, over]` histograms `counts[r]` (a worker's counts
/// of one round, u32 or u64: see [`Count`]). The arithmetic is in the
/// instruction set's chunk pass ([`Isa::chunk_pass`]); what is left here is
/// a copy and integer increments.
///
/// The increments go response by response within each trial, not trial by
/// trial within each response: neighbouring trials of one response often
/// fall in the same bin, and back-to-back increments of one counter wait on
/// each other's store. Integer counts do not depend on the order.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the chunk's pieces, all needed
pub(crate) fn accumulate_all<C: Count, I: Isa>(
    isa: I,
    scratch: &mut Scratch,
    rows: &[usize],
    n: usize,
    infeasible: usize,
    moments: &mut [Moments],
    counts: &mut [C],
    mut batch: BatchAt<'_>,
    ranges: &[(f64, f64)],
) -> usize {
    // The chunk's statistics first; a value that is not finite shows in
    // them (its sum is not), and then the trials that hold one are made
    // infeasible and the chunk is taken again without them: a check that
    // costs nothing per trial.
    let mut chunk = [Moments::default(); ROWS];
    let mut infeasible = infeasible;
    let mut refused = 0;
    let mut len;
    loop {
        len = n;
        let mut finite = true;
        for (ri, &row) in rows.iter().enumerate() {
            let values = &scratch.out[row * CHUNK..row * CHUNK + n];
            let values = if infeasible == 0 {
                values
            } else {
                let mut k = 0;
                for (v, good) in values.iter().zip(&scratch.ok[..n]) {
                    if *good {
                        scratch.compact[k] = *v;
                        k += 1;
                    }
                }
                &scratch.compact[..k]
            };
            len = values.len();
            let (lo, hi) = ranges[ri];
            let inv = BINS as f64 / (hi - lo);
            let idx = &mut scratch.slots[ri * CHUNK..ri * CHUNK + len];
            let m = isa.chunk_pass(values, lo, inv, idx);
            finite &= m.mean.is_finite() & m.m2.is_finite();
            chunk[ri] = m;
        }
        if finite || refused > 0 {
            break;
        }
        refused = refuse_non_finite(scratch, n, rows);
        if refused == 0 {
            break;
        }
        infeasible += refused;
    }
    for (total, m) in moments.iter_mut().zip(&chunk[..rows.len()]) {
        total.merge(m);
    }
    batch.add_chunk(len, &chunk[..rows.len()], ranges);
    // SAFETY: the chunk pass wrote every slot of the `rows.len()` rows.
    unsafe { scatter(&scratch.slots, rows.len(), len, counts) };
    refused
}

/// Counts per histogram: under, bins, over.
const WIDTH: usize = BINS + 2;

/// The histogram increments of a chunk of `len` trials and `rows` rows:
/// one count in `counts[ri · (BINS + 2) + slots[ri · CHUNK + t]]` for every
/// row `ri < rows` and trial `t < len` (every row's `[under, BINS, over]`).
/// They go row by row within each trial, not trial by trial within each
/// row: neighbouring trials of one row often fall in the same bin, and
/// back-to-back increments of one counter wait on each other's store.
/// Integer counts do not depend on the order.
///
/// # Safety
///
/// Every slot `slots[ri · CHUNK + t]` read (`ri < rows`, `t < len`) must be
/// in `0..=BINS + 1`. A chunk pass writes such slots for every value, NaN
/// and ±∞ included (both paths: [`crate::mc::stats::slot`], and the AVX2
/// clamp before `cvttpd`). The lengths are checked: it panics unless
/// `len ≤ CHUNK`, `slots` holds `rows` rows of [`CHUNK`] and `counts`
/// `rows` histograms.
#[inline(always)]
pub(crate) unsafe fn scatter<C: Count>(slots: &[i32], rows: usize, len: usize, counts: &mut [C]) {
    assert!(len <= CHUNK && slots.len() >= rows * CHUNK && counts.len() >= rows * WIDTH);
    // SAFETY (of each call): the caller's slots, and the lengths just checked
    match rows {
        // the presets' row counts, unrolled: 7 or 9 responses; both sides of
        // a calibrated study's 8 or 10
        7 => unsafe { scatter_rows::<7, C>(slots, len, counts) },
        9 => unsafe { scatter_rows::<9, C>(slots, len, counts) },
        16 => unsafe { scatter_rows::<16, C>(slots, len, counts) },
        20 => unsafe { scatter_rows::<20, C>(slots, len, counts) },
        _ => {
            for t in 0..len {
                for ri in 0..rows {
                    let k = ri * WIDTH + slots[ri * CHUNK + t] as usize;
                    debug_assert!(k < (ri + 1) * WIDTH);
                    // SAFETY: the slot is in 0..WIDTH, so k < rows·WIDTH ≤ counts.len()
                    unsafe { counts.get_unchecked_mut(k).bump() };
                }
            }
        }
    }
}

/// [`scatter`] of `R` rows.
///
/// # Safety
///
/// As [`scatter`], with `rows = R` and its lengths checked.
#[inline(always)]
unsafe fn scatter_rows<const R: usize, C: Count>(slots: &[i32], len: usize, counts: &mut [C]) {
    let rows: [&[i32]; R] = std::array::from_fn(|ri| &slots[ri * CHUNK..ri * CHUNK + len]);
    for t in 0..len {
        for (ri, row) in rows.iter().enumerate() {
            let k = ri * WIDTH + row[t] as usize;
            debug_assert!(row[t] >= 0 && (row[t] as usize) < WIDTH);
            // SAFETY: the slot is in 0..WIDTH (the caller's), so
            // k < R·WIDTH ≤ counts.len() (checked by `scatter`)
            unsafe { counts.get_unchecked_mut(k).bump() };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_agree_with_the_closed_forms_inside_their_limit() {
        // at the limit and below: within a few ulps of the closed forms
        for k in 0..=1000 {
            let x = SERIES_LIMIT * f64::from(k) / 1000.0;
            for x in [x, -x] {
                let (a, b) = (atan_series(x), x.atan());
                assert!((a - b).abs() <= 4.5e-16 * b.abs(), "atan {x}: {a} vs {b}");
            }
            let u = 2.0 * x * x; // tan²α + tan²β with both at x
            let (a, b) = (one_minus_nz_series(u), one_minus_nz_exact(u));
            assert!((a - b).abs() <= 1e-15 * b, "1 − n_z {u}: {a} vs {b}");
        }
        // and the closed form is the geometry: n = (ex, ey, pz)/N
        let (ex, ey, pz) = (0.3f64, -0.4f64, 250.0f64);
        let n = (ex * ex + ey * ey + pz * pz).sqrt();
        let u = (ex * ex + ey * ey) / (pz * pz);
        assert!((one_minus_nz_exact(u) - (1.0 - pz / n)).abs() < 1e-15);
        // far outside, the series would be wrong: the kernel must not use it
        assert!((atan_series(0.3) - 0.3f64.atan()).abs() > 1e-7);
    }

    #[test]
    fn a_non_finite_response_makes_its_trial_infeasible() {
        let study = crate::preset::load("thesis").unwrap();
        let plan = Plan::new(&study);
        let mut scratch = Scratch::new(&plan);
        let n = 10;
        for r in 0..7 {
            scratch.out[r * CHUNK..r * CHUNK + n].fill(1.5);
        }
        scratch.ok[..n].fill(true);
        let rows: Vec<usize> = (0..7).collect();
        // all finite: nothing to refuse
        assert_eq!(refuse_non_finite(&mut scratch, n, &rows), 0);
        // a NaN in trial 3 (shift) and an infinity in trial 5 (ex), and a NaN
        // in trial 7, already infeasible
        scratch.out[6 * CHUNK + 3] = f64::NAN;
        scratch.out[5] = f64::INFINITY;
        scratch.out[2 * CHUNK + 7] = f64::NAN;
        scratch.ok[7] = false;
        assert_eq!(refuse_non_finite(&mut scratch, n, &rows), 2);
        let ok: Vec<bool> = scratch.ok[..n].to_vec();
        assert_eq!(
            ok,
            [
                true, true, true, false, true, false, true, false, true, true
            ]
        );
    }
}
