//! The batched Monte Carlo kernel: evaluates a chunk of trials of one
//! target position for one configuration, structure-of-arrays, no
//! allocation. The formulas are those of `crate::kinematics`, inlined and
//! arranged so the compiler can vectorize the trial loop; `mc::reference`
//! evaluates them plainly and the tests hold the two to 1e-12.

use crate::kinematics::{ARCSEC_PER_RAD, UM_PER_MM, delta, wrist};
use crate::mc::plan::{Plan, quantity};
use crate::mc::sampling::Target;
use crate::mc::stats::{BINS, Moments, chunk_pass};

/// Trials per chunk.
pub const CHUNK: usize = 256;
/// Response rows of the kernel output (`Response::index` order).
pub const ROWS: usize = 9;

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
    ratios: Vec<f64>,
    slots: Vec<i32>,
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
            ratios: vec![0.0; 2 * CHUNK],
            slots: vec![0; CHUNK],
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

/// Series for atan on |x| < 1e-3, where position errors put the tilt
/// ratios: the first omitted term is x⁹/9, below 1e-25 relative. Larger
/// arguments are redone with `atan` after the vector loop.
const ATAN_SERIES_LIMIT: f64 = 1e-3;

#[inline(always)]
fn atan_series(x: f64) -> f64 {
    let x2 = x * x;
    x * (1.0 - x2 * (1.0 / 3.0 - x2 * (1.0 / 5.0 - x2 * (1.0 / 7.0))))
}

/// Evaluates trials `0..n` of the chunk whose unit draws are in
/// `scratch.draws`, for configuration `config`. Responses land in
/// `scratch.out`, feasibility in `scratch.ok`; returns the infeasible count.
pub fn evaluate(
    plan: &Plan,
    config: usize,
    nominal: &Nominal,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { evaluate_avx2(plan, config, nominal, scratch, n) };
        }
    }
    evaluate_inline(plan, config, nominal, scratch, n)
}

/// The same code compiled for AVX2 (no FMA: every operation rounds as in
/// the baseline build, so both paths give the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn evaluate_avx2(
    plan: &Plan,
    config: usize,
    nominal: &Nominal,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    evaluate_inline(plan, config, nominal, scratch, n)
}

#[inline(always)]
fn evaluate_inline(
    plan: &Plan,
    config: usize,
    nominal: &Nominal,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    debug_assert!(n <= CHUNK);
    let feeds = scratch.feeds(plan, config, n);
    if plan.angles {
        trials::<true>(plan, nominal, scratch, &feeds, n)
    } else {
        trials::<false>(plan, nominal, scratch, &feeds, n)
    }
}

#[inline(always)]
fn trials<const ANGLES: bool>(
    plan: &Plan,
    nominal: &Nominal,
    scratch: &mut Scratch,
    feeds: &[Feed; quantity::COUNT],
    n: usize,
) -> usize {
    use quantity::*;
    let robot = &plan.robot;
    let (draws, deltas, zeros) = (&scratch.draws, &scratch.deltas, &scratch.zeros);
    let row = |q: usize| feed(draws, deltas, zeros, feeds[q], q, n);
    let (dl, ds, dr, da, dq) = (
        [row(LINK), row(LINK + 1), row(LINK + 2)],
        [row(RAIL_RADIUS), row(RAIL_RADIUS + 1), row(RAIL_RADIUS + 2)],
        [
            row(PLATFORM_RADIUS),
            row(PLATFORM_RADIUS + 1),
            row(PLATFORM_RADIUS + 2),
        ],
        [row(RAIL_ANGLE), row(RAIL_ANGLE + 1), row(RAIL_ANGLE + 2)],
        [row(SLIDER), row(SLIDER + 1), row(SLIDER + 2)],
    );
    let dh = row(WRIST_OFFSET);
    let joint_cs: [(f64, f64); 3] = std::array::from_fn(|i| robot.joint_angle_rad[i].sin_cos());
    let target = nominal.target.p_mm;
    let q = nominal.q_mm;
    let h = robot.wrist_offset_mm;
    let (out, rest) = scratch.out.split_at_mut(4 * CHUNK);
    let (ex, rest_a) = out.split_at_mut(CHUNK);
    let (ey, rest_b) = rest_a.split_at_mut(CHUNK);
    let (ez, et) = rest_b.split_at_mut(CHUNK);
    let (roll, rest) = rest.split_at_mut(CHUNK);
    let (pitch, rest) = rest.split_at_mut(CHUNK);
    let (shift, _) = rest.split_at_mut(CHUNK);
    let (ratio_roll, ratio_pitch) = scratch.ratios.split_at_mut(CHUNK);
    let ok = &mut scratch.ok[..n];
    let (ex, ey, ez, et) = (&mut ex[..n], &mut ey[..n], &mut ez[..n], &mut et[..n]);
    let (roll, pitch, shift) = (&mut roll[..n], &mut pitch[..n], &mut shift[..n]);
    let (ratio_roll, ratio_pitch) = (&mut ratio_roll[..n], &mut ratio_pitch[..n]);
    let mut infeasible = 0usize;
    let mut large = 0usize;
    for t in 0..n {
        let mut c = [[0.0f64; 3]; 3];
        let mut l = [0.0f64; 3];
        for i in 0..3 {
            l[i] = robot.link_mm[i] + dl[i].1 * dl[i].0[t];
            let rail = robot.rail_radius_mm[i] + ds[i].1 * ds[i].0[t];
            let plat = robot.platform_radius_mm[i] + dr[i].1 * dr[i].0[t];
            let (sj, cj) = joint_cs[i];
            let angle = if ANGLES { da[i].1 * da[i].0[t] } else { 0.0 };
            if ANGLES && angle != 0.0 {
                let (sr, cr) = (robot.rail_angle_rad[i] + angle).sin_cos();
                c[i][0] = rail * cr - plat * cj;
                c[i][1] = rail * sr - plat * sj;
            } else {
                let rho = rail - plat;
                c[i][0] = rho * cj;
                c[i][1] = rho * sj;
            }
            c[i][2] = q[i] + dq[i].1 * dq[i].0[t];
        }
        let (p, solved) = delta::intersect_spheres_unchecked(c, l);
        let feasible = solved & (p[2] > c[0][2]) & (p[2] > c[1][2]) & (p[2] > c[2][2]);
        ok[t] = feasible;
        infeasible += usize::from(!feasible);
        let e0 = p[0] - target[0];
        let e1 = p[1] - target[1];
        let e2 = p[2] - target[2];
        let pz = p[2];
        ex[t] = e0 * UM_PER_MM;
        ey[t] = e1 * UM_PER_MM;
        ez[t] = e2 * UM_PER_MM;
        et[t] = (e0 * e0 + e1 * e1 + e2 * e2).sqrt() * UM_PER_MM;
        let xr = e1 / pz;
        let xp = e0 / pz;
        ratio_roll[t] = xr;
        ratio_pitch[t] = xp;
        large +=
            usize::from(xr.abs() >= ATAN_SERIES_LIMIT) + usize::from(xp.abs() >= ATAN_SERIES_LIMIT);
        roll[t] = atan_series(xr) * ARCSEC_PER_RAD;
        pitch[t] = atan_series(xp) * ARCSEC_PER_RAD;
        let lateral2 = e0 * e0 + e1 * e1;
        let norm = (lateral2 + pz * pz).sqrt();
        let one_minus_nz = lateral2 / (norm * (norm + pz));
        let hr = h + dh.1 * dh.0[t];
        let dhh = hr - h;
        shift[t] = (dhh * dhh + 2.0 * h * hr * one_minus_nz).sqrt() * UM_PER_MM;
    }
    if large > 0 {
        for t in 0..n {
            if ratio_roll[t].abs() >= ATAN_SERIES_LIMIT {
                roll[t] = ratio_roll[t].atan() * ARCSEC_PER_RAD;
            }
            if ratio_pitch[t].abs() >= ATAN_SERIES_LIMIT {
                pitch[t] = ratio_pitch[t].atan() * ARCSEC_PER_RAD;
            }
        }
    }
    if plan.wrist {
        let d1 = row(WRIST_JOINT);
        let d2 = row(WRIST_JOINT + 1);
        let (t1, t2) = nominal.theta_rad;
        let (alpha, beta) = (nominal.target.alpha_rad, nominal.target.beta_rad);
        let (wr, wp) = scratch.out[7 * CHUNK..9 * CHUNK].split_at_mut(CHUNK);
        for t in 0..n {
            let (a, b) = wrist::forward(t1 + d1.1 * d1.0[t], t2 + d2.1 * d2.0[t]);
            wr[t] = (a - alpha) * ARCSEC_PER_RAD;
            wp[t] = (b - beta) * ARCSEC_PER_RAD;
        }
    }
    infeasible
}

/// Adds the chunk's feasible values of every response to `moments[r]` and
/// to the `[under, BINS, over]` histograms `counts[r]`. The arithmetic is in
/// [`chunk_pass`], which picks its SIMD path itself; what is left here is a
/// copy and integer increments.
pub fn accumulate_all(
    scratch: &mut Scratch,
    rows: &[usize],
    n: usize,
    infeasible: usize,
    moments: &mut [Moments],
    counts: &mut [u64],
    ranges: &[(f64, f64)],
) {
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
        let (lo, hi) = ranges[ri];
        let inv = BINS as f64 / (hi - lo);
        let idx = &mut scratch.slots[..values.len()];
        moments[ri].merge(&chunk_pass(values, lo, inv, idx));
        let h = &mut counts[ri * (BINS + 2)..(ri + 1) * (BINS + 2)];
        for &s in idx.iter() {
            h[s as usize] += 1;
        }
    }
}
