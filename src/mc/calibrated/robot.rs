//! One robot of a calibrated study: its draws and targets, and in each
//! configuration the real machine, the probing and fit, and the calibrated
//! and uncalibrated errors at every target (structure-of-arrays over the
//! robot's targets, no allocation after [`Work::new`]).

use std::ops::Range;

use crate::calibration::Machine;
use crate::calibration::fast::{FastFit, MAX_POINTS, Spheres};
use crate::calibration::fit::MAX_FITTED;
use crate::calibration::planar::PlanarSums;
use crate::kinematics::{ARCSEC_PER_RAD, UM_PER_MM, delta, wrist};
use crate::mc::kernel::{
    CHUNK, ROWS, SERIES_LIMIT, atan_series, one_minus_nz_exact, one_minus_nz_series,
};
use crate::mc::plan::calibrated::{CalibratedPlan, Role, SIDE};
use crate::mc::plan::{Plan, quantity};
use crate::mc::sampling::{self, mix64};
use crate::mc::schedule::{Block, chunks_per_position};
use crate::study::CHAINS;

/// Row of `ed` within a side (a side is the kernel's rows and `ed`).
const ED: usize = ROWS;
const _: () = assert!(SIDE == ROWS + 1);

/// Key of a robot's target streams (with the target's index).
const TARGETS: u64 = 0x726f_626f_7474_0001;
/// Key of a source's per-robot draw.
const ROBOT_DRAW: u64 = 0x726f_626f_7464_0001;
/// Key of a source's per-target reading draws.
const READING_DRAW: u64 = 0x7265_6164_696e_0001;
/// Key of a source's draws at the probe points.
const PROBE_DRAW: u64 = 0x7072_6f62_6564_0001;

/// What the fit of one robot in one configuration came to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Outcome {
    pub converged: bool,
    pub iterations: usize,
    /// Probe residual RMS after the fit, µm.
    pub residual_um: f64,
    /// Fitted − true of each fitted parameter, µm or arcsec.
    pub errors: [f64; MAX_FITTED],
}

impl Outcome {
    fn failed(iterations: usize) -> Outcome {
        Outcome {
            converged: false,
            iterations,
            residual_um: f64::NAN,
            errors: [f64::NAN; MAX_FITTED],
        }
    }
}

/// The platform of a calibrated robot: how its real machine is built from
/// the robot's errors, what the firmware's probe reads on it, and where its
/// platform goes at the robot's targets. The fit is the firmware's
/// single-link model whatever the platform ([`FastFit`]).
pub(crate) trait Platform: Sync {
    /// What the platform's kinematics need of the real machine beyond its
    /// spheres.
    type Machine;

    /// The real machine of a robot with perturbations `deltas`.
    fn machine(&self, deltas: &[f64; quantity::ALL]) -> Self::Machine;

    /// What the probe reads at every point of `fit`'s pattern on the real
    /// machine (`real`, `machine`), noise-free, into `out`; `carriage[k]`,
    /// where given, is the carriages' reading error at point k. `false`
    /// when a point is not reached.
    fn read(
        &self,
        fit: &FastFit,
        machine: &Self::Machine,
        real: &Spheres,
        carriage: &[[f64; CHAINS]],
        out: &mut [f64],
    ) -> bool;

    /// Every target of the robot in `work` (its reading errors set), into
    /// `work.out` and `work.ok`, commanded with the `belief` (calibrated)
    /// and the nominal geometry (uncalibrated); `hr` is the real wrist
    /// offset.
    #[allow(clippy::too_many_arguments)] // the robot's pieces, all needed
    fn targets(
        &self,
        plan: &Plan,
        work: &mut Work,
        machine: &Self::Machine,
        real: &Spheres,
        belief: &Spheres,
        hr: f64,
    );
}

/// The parallelogram on vertical rails: the platform only translates, to
/// the intersection of the real machine's spheres.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Translating;

impl Platform for Translating {
    type Machine = ();

    #[inline(always)]
    fn machine(&self, _: &[f64; quantity::ALL]) {}

    #[inline(always)]
    fn read(
        &self,
        fit: &FastFit,
        _: &(),
        real: &Spheres,
        carriage: &[[f64; CHAINS]],
        out: &mut [f64],
    ) -> bool {
        fit.read(real, carriage, out)
    }

    #[inline(always)]
    fn targets(
        &self,
        plan: &Plan,
        work: &mut Work,
        _: &(),
        real: &Spheres,
        belief: &Spheres,
        hr: f64,
    ) {
        targets(plan, work, real, belief, hr);
    }
}

/// A worker's buffers for the robots of a block.
pub(crate) struct Work {
    /// Targets evaluated per robot.
    pub n: usize,
    pub tx: Vec<f64>,
    pub ty: Vec<f64>,
    pub tz: Vec<f64>,
    pub(crate) alpha: Vec<f64>,
    pub(crate) beta: Vec<f64>,
    /// Nominal inverse kinematics of each target.
    pub(crate) q0: [Vec<f64>; CHAINS],
    /// Wrist motor commands of each target.
    pub(crate) theta: [Vec<f64>; 2],
    /// Unit draw of each source (its per-robot draw; unused for others).
    pub unit_robot: Vec<f64>,
    /// Per-target unit draws of the reading sources, `[reading][target]`.
    pub unit_reading: Vec<f64>,
    /// Unit draws at the probe points, `[source][MAX_POINTS]`.
    pub unit_probe: Vec<f64>,
    /// This configuration's carriage and wrist reading errors per target.
    pub(crate) dq: [Vec<f64>; CHAINS],
    pub(crate) dw: [Vec<f64>; 2],
    /// Outputs, `[side][SIDE][target]` (µm, arcsec).
    pub out: Vec<f64>,
    pub ok: Vec<bool>,
    /// Accumulation scratch: a compacted row, and histogram slots per row.
    pub compact: Vec<f64>,
    pub slots: Vec<i32>,
}

impl Work {
    /// Buffers for robots of `targets` targets.
    pub fn new(plan: &Plan, cal: &CalibratedPlan, targets: usize) -> Work {
        let t = targets.max(1);
        let v = || vec![0.0; t];
        Work {
            n: 0,
            tx: v(),
            ty: v(),
            tz: v(),
            alpha: v(),
            beta: v(),
            q0: [v(), v(), v()],
            theta: [v(), v()],
            unit_robot: vec![0.0; plan.sources.len()],
            unit_reading: vec![0.0; cal.reading.len() * t],
            unit_probe: vec![0.0; plan.sources.len() * MAX_POINTS],
            dq: [v(), v(), v()],
            dw: [v(), v()],
            out: vec![0.0; 2 * SIDE * t],
            ok: vec![false; t],
            compact: vec![0.0; CHUNK],
            slots: vec![0; 2 * SIDE * CHUNK],
        }
    }

    /// Row `row` of side `side` (0 calibrated, 1 uncalibrated), the
    /// targets evaluated.
    pub fn row(&self, side: usize, row: usize) -> &[f64] {
        let stride = self.tx.len();
        let start = (side * SIDE + row) * stride;
        &self.out[start..start + self.n]
    }

    /// Target `i` is `t`, with its nominal commands.
    #[inline(always)]
    pub fn set_target(&mut self, plan: &Plan, i: usize, t: &sampling::Target) {
        self.tx[i] = t.p_mm[0];
        self.ty[i] = t.p_mm[1];
        self.tz[i] = t.p_mm[2];
        self.alpha[i] = t.alpha_rad;
        self.beta[i] = t.beta_rad;
        // a target the nominal robot cannot reach (none in a valid
        // study) evaluates to NaN and is counted infeasible
        let q = delta::inverse(&plan.robot, t.p_mm).unwrap_or([f64::NAN; CHAINS]);
        for (row, qi) in self.q0.iter_mut().zip(q) {
            row[i] = qi;
        }
        if plan.wrist {
            let (t1, t2) = wrist::inverse(t.alpha_rad, t.beta_rad);
            self.theta[0][i] = t1;
            self.theta[1][i] = t2;
        }
    }

    /// Targets `at..at + m` of `from` (set by [`Work::set_target`]) as
    /// targets `to..to + m`, their nominal commands with them.
    #[inline(always)]
    pub fn copy_targets(&mut self, to: usize, from: &Work, at: usize, m: usize) {
        let (dst, src) = (to..to + m, at..at + m);
        self.tx[dst.clone()].copy_from_slice(&from.tx[src.clone()]);
        self.ty[dst.clone()].copy_from_slice(&from.ty[src.clone()]);
        self.tz[dst.clone()].copy_from_slice(&from.tz[src.clone()]);
        self.alpha[dst.clone()].copy_from_slice(&from.alpha[src.clone()]);
        self.beta[dst.clone()].copy_from_slice(&from.beta[src.clone()]);
        for (d, s) in self.q0.iter_mut().zip(&from.q0) {
            d[dst.clone()].copy_from_slice(&s[src.clone()]);
        }
        for (d, s) in self.theta.iter_mut().zip(&from.theta) {
            d[dst.clone()].copy_from_slice(&s[src.clone()]);
        }
    }

    /// Draws robot `robot` of replicate `rep`: its targets `0..targets`
    /// and the unit draws of every source; `key` is the configuration's
    /// own key without common random numbers.
    #[inline(always)]
    fn draw(
        &mut self,
        plan: &Plan,
        cal: &CalibratedPlan,
        rep: u32,
        robot: u32,
        targets: usize,
        key: Option<u64>,
    ) {
        let n = targets.min(self.tx.len());
        self.n = n;
        for i in 0..n {
            let target_key = mix64(TARGETS ^ mix64(i as u64 + 1));
            let mut rng = sampling::stream(plan.seed, rep, robot, target_key, key);
            let t = sampling::target(
                &mut rng,
                plan.radius_mm,
                plan.z_min_mm,
                plan.z_max_mm,
                plan.wrist_tilt_rad,
            );
            self.set_target(plan, i, &t);
        }
        let points = cal.fit.as_ref().map_or(0, |f| f.points());
        let stride = self.tx.len();
        for (s, source) in plan.sources.iter().enumerate() {
            let keyed = |k: u64| mix64(source.key ^ k);
            match cal.roles[s] {
                Role::Robot => {
                    let mut rng = sampling::stream(plan.seed, rep, robot, keyed(ROBOT_DRAW), key);
                    sampling::fill_unit(
                        source.distribution,
                        &mut rng,
                        &mut self.unit_robot[s..s + 1],
                    );
                }
                Role::Reading | Role::Probe => {
                    let mut rng = sampling::stream(plan.seed, rep, robot, keyed(PROBE_DRAW), key);
                    let at = s * MAX_POINTS;
                    sampling::fill_unit(
                        source.distribution,
                        &mut rng,
                        &mut self.unit_probe[at..at + points],
                    );
                }
            }
        }
        for (r, &s) in cal.reading.iter().enumerate() {
            let source = &plan.sources[s];
            let row = &mut self.unit_reading[r * stride..r * stride + n];
            for (chunk, part) in row.chunks_mut(CHUNK).enumerate() {
                let mut rng = sampling::chunk_stream(
                    plan.seed,
                    rep,
                    robot,
                    chunk as u32,
                    mix64(source.key ^ READING_DRAW),
                    key,
                );
                sampling::fill_unit(source.distribution, &mut rng, part);
            }
        }
    }
}

/// Robots of a block: those whose first work unit it holds (see the
/// module's documentation).
pub(crate) fn robots_of(plan: &Plan, block: &Block) -> Range<u32> {
    let chunks = chunks_per_position(plan.trials_per_cluster);
    let first = block.units.start.div_ceil(chunks);
    let end = block
        .units
        .end
        .div_ceil(chunks)
        .min(u64::from(plan.clusters));
    // robots are u32 (the study's samples)
    first as u32..end.max(first) as u32
}

/// The real machine of `config` from the per-robot unit draws, and its
/// wrist offset.
pub(crate) fn real_machine(plan: &Plan, deltas: &[f64; quantity::ALL]) -> (Machine, f64) {
    use quantity::*;
    let robot = as_built(plan.robot, deltas);
    let machine = Machine {
        robot,
        endstop_mm: std::array::from_fn(|i| deltas[ENDSTOP + i]),
        bed_slope: [deltas[BED_TILT].tan(), deltas[BED_TILT + 1].tan()],
    };
    (machine, plan.robot.wrist_offset_mm + deltas[WRIST_OFFSET])
}

/// `robot`'s chains with the perturbations `deltas` (mm, rad): links,
/// radii, and the rail turned on its own and with its whole tower (whose
/// joints turn too). The wrist offset is the caller's.
#[inline(always)]
pub(crate) fn as_built(
    mut robot: crate::kinematics::Robot,
    deltas: &[f64; quantity::ALL],
) -> crate::kinematics::Robot {
    use quantity::*;
    for i in 0..CHAINS {
        robot.link_mm[i] += deltas[LINK + i];
        robot.rail_radius_mm[i] += deltas[RAIL_RADIUS + i];
        robot.platform_radius_mm[i] += deltas[PLATFORM_RADIUS + i];
        robot.rail_angle_rad[i] += deltas[RAIL_ANGLE + i];
        robot.rail_angle_rad[i] += deltas[TOWER_ANGLE + i];
        robot.joint_angle_rad[i] += deltas[TOWER_ANGLE + i];
    }
    robot
}

/// Per-robot deltas of every quantity in `config`.
#[inline(always)]
pub(crate) fn robot_deltas(
    plan: &Plan,
    cal: &CalibratedPlan,
    work: &Work,
    config: usize,
) -> [f64; quantity::ALL] {
    let mut d = [0.0; quantity::ALL];
    for (s, source) in plan.sources.iter().enumerate() {
        if cal.roles[s] == Role::Robot {
            let v = source.scale[config] * work.unit_robot[s];
            for &q in &source.quantities {
                d[q] += v;
            }
        }
    }
    d
}

/// Visits every (robot, configuration) of `robots` of replicate `rep`,
/// `targets` targets each, on `platform`, in a fixed order (robot by
/// robot, then the configurations), handing each to
/// `sink(config, robot, work, outcome)`.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the visit's pieces, all needed
pub(crate) fn visit<P: Platform>(
    plan: &Plan,
    cal: &CalibratedPlan,
    platform: &P,
    rep: u32,
    robots: Range<u32>,
    targets: u32,
    configs: Range<usize>,
    work: &mut Work,
    mut sink: impl FnMut(usize, u32, &mut Work, &Outcome),
) {
    let crn = plan.common_random_numbers;
    let targets = targets as usize;
    for robot in robots {
        if crn {
            work.draw(plan, cal, rep, robot, targets, None);
        }
        for config in configs.clone() {
            if !crn {
                work.draw(
                    plan,
                    cal,
                    rep,
                    robot,
                    targets,
                    Some(plan.config_keys[config]),
                );
            }
            let outcome = evaluate(plan, cal, platform, work, config);
            sink(config, robot, work, &outcome);
        }
    }
}

/// The robot in `work` in `config`: built, probed, fitted, and (when the
/// fit converged) evaluated at its targets into `work.out` and `work.ok`.
#[inline(always)]
pub(crate) fn evaluate<P: Platform>(
    plan: &Plan,
    cal: &CalibratedPlan,
    platform: &P,
    work: &mut Work,
    config: usize,
) -> Outcome {
    let deltas = robot_deltas(plan, cal, work, config);
    let (machine, wrist_offset) = real_machine(plan, &deltas);
    let real = Spheres::of(&machine);
    let Some(fit) = cal.fit.as_ref() else {
        return Outcome::failed(0);
    };
    let points = fit.points();
    let mut carriage = [[0.0; CHAINS]; MAX_POINTS];
    let mut noise = [0.0; MAX_POINTS];
    for (s, source) in plan.sources.iter().enumerate() {
        let scale = source.scale[config];
        if cal.roles[s] == Role::Robot || scale == 0.0 {
            continue;
        }
        let unit = &work.unit_probe[s * MAX_POINTS..s * MAX_POINTS + points];
        for &q in &source.quantities {
            if (quantity::SLIDER..quantity::SLIDER + CHAINS).contains(&q) {
                for (c, u) in carriage.iter_mut().zip(unit) {
                    c[q - quantity::SLIDER] += scale * u;
                }
            } else if q == quantity::PROBE_NOISE {
                for (e, u) in noise.iter_mut().zip(unit) {
                    *e += scale * u;
                }
            }
        }
    }
    let mut readings = [0.0; MAX_POINTS];
    let carriage = if cal.carriage_errors {
        &carriage[..points]
    } else {
        &[]
    };
    let built = platform.machine(&deltas);
    let read = platform.read(fit, &built, &real, carriage, &mut readings[..points]);
    if !read {
        return Outcome::failed(0);
    }
    for (h, e) in readings.iter_mut().zip(&noise).take(points) {
        *h += e + cal.bias_mm;
    }
    let result = fit.fit(&readings[..points]);
    if !result.converged {
        return Outcome::failed(result.iterations);
    }
    let belief = fit.believed(&result.theta);
    let errors = fit.errors(&real, &result.theta);
    reading_errors(plan, cal, work, config);
    platform.targets(plan, work, &built, &real, &belief, wrist_offset);
    dimensional(work);
    Outcome {
        converged: true,
        iterations: result.iterations,
        residual_um: result.residual_rms_mm * UM_PER_MM,
        errors,
    }
}

/// This configuration's reading errors at every target: carriages (mm) and
/// wrist motors (rad).
#[inline(always)]
fn reading_errors(plan: &Plan, cal: &CalibratedPlan, work: &mut Work, config: usize) {
    let (n, stride) = (work.n, work.tx.len());
    for row in work.dq.iter_mut().chain(work.dw.iter_mut()) {
        row[..n].fill(0.0);
    }
    for (r, &s) in cal.reading.iter().enumerate() {
        let source = &plan.sources[s];
        let scale = source.scale[config];
        if scale == 0.0 {
            continue;
        }
        let unit = &work.unit_reading[r * stride..r * stride + n];
        for &q in &source.quantities {
            let row = if (quantity::SLIDER..quantity::SLIDER + CHAINS).contains(&q) {
                &mut work.dq[q - quantity::SLIDER]
            } else {
                &mut work.dw[q - quantity::WRIST_JOINT]
            };
            for (d, u) in row[..n].iter_mut().zip(unit) {
                *d += scale * u;
            }
        }
    }
}

/// Targets evaluated together: their inputs are copied into local arrays,
/// which nothing else can alias, so the compiler vectorizes the loop over
/// the lanes (a loop over the rows themselves would need more runtime
/// alias checks than it makes).
const LANES: usize = 4;

/// The inputs of a group of targets.
#[derive(Clone, Copy, Default)]
struct Group {
    px: [f64; LANES],
    py: [f64; LANES],
    pz: [f64; LANES],
    q0: [[f64; LANES]; CHAINS],
    dq: [[f64; LANES]; CHAINS],
}

/// The outputs of a group of targets.
#[derive(Clone, Copy)]
struct GroupOut {
    cal: [[f64; LANES]; 7],
    uncal: [[f64; LANES]; 7],
    ok: [bool; LANES],
    outside: [bool; LANES],
}

/// The robot's machines and wrist offsets, the same for all its targets.
struct Robot<'a> {
    real: &'a Spheres,
    belief: &'a Spheres,
    /// Nominal and real wrist offset, mm.
    h: f64,
    hr: f64,
}

/// One target's seven platform responses, calibrated and uncalibrated.
#[derive(Clone, Copy)]
struct Trial {
    cal: [f64; 7],
    uncal: [f64; 7],
    ok: bool,
    outside: bool,
}

/// ex, ey, ez, et (µm), roll, pitch (arcsec), shift (µm) of the error `e`
/// of the platform at `p`, as the uncalibrated kernel computes them; and
/// whether the series' range was left.
#[inline(always)]
fn platform<const SERIES: bool>(p: [f64; 3], e: [f64; 3], h: f64, hr: f64) -> ([f64; 7], bool) {
    let et = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    let (xr, xp, roll, pitch, outside);
    if SERIES {
        let inv_pz = 1.0 / p[2];
        xr = e[1] * inv_pz;
        xp = e[0] * inv_pz;
        roll = atan_series(xr);
        pitch = atan_series(xp);
        outside = (xr.abs() >= SERIES_LIMIT) | (xp.abs() >= SERIES_LIMIT);
    } else {
        xr = e[1] / p[2];
        xp = e[0] / p[2];
        roll = xr.atan();
        pitch = xp.atan();
        outside = false;
    }
    let u = xr * xr + xp * xp;
    let one_minus_nz = if SERIES {
        one_minus_nz_series(u)
    } else {
        one_minus_nz_exact(u)
    };
    let dh = hr - h;
    let shift = (dh * dh + 2.0 * h * hr * one_minus_nz).sqrt();
    (
        [
            e[0] * UM_PER_MM,
            e[1] * UM_PER_MM,
            e[2] * UM_PER_MM,
            et * UM_PER_MM,
            roll * ARCSEC_PER_RAD,
            pitch * ARCSEC_PER_RAD,
            shift * UM_PER_MM,
        ],
        outside,
    )
}

/// The target at `p` (nominal inverse kinematics `q0`, carriage reading
/// errors `dq`): the firmware commands it with the believed geometry
/// (calibrated) and with the nominal one (uncalibrated); the real robot
/// goes where its forward kinematics takes the carriages; the error is
/// measured against the real bed ([`Machine::error`], operation for
/// operation).
#[inline(always)]
fn trial<const SERIES: bool>(
    p: [f64; 3],
    q0: [f64; CHAINS],
    dq: [f64; CHAINS],
    robot: &Robot<'_>,
) -> Trial {
    let [px, py, pz] = p;
    let (real, belief) = (robot.real, robot.belief);
    let ideal = pz + real.bed_slope[0] * px + real.bed_slope[1] * py;
    // uncalibrated: the nominal belief has no endstop offsets and a level bed
    let mut qu = [0.0; CHAINS];
    for i in 0..CHAINS {
        qu[i] = q0[i] - 0.0 + real.endstop_mm[i] + dq[i];
    }
    let (pu, ok_u) = real.forward(qu);
    let eu = [pu[0] - px, pu[1] - py, pu[2] - ideal];
    // calibrated
    let command = pz + belief.bed_slope[0] * px + belief.bed_slope[1] * py;
    let mut reach = true;
    let mut qc = [0.0; CHAINS];
    for i in 0..CHAINS {
        let dx = px - belief.centre[i][0];
        let dy = py - belief.centre[i][1];
        let h2 = belief.link_mm[i] * belief.link_mm[i] - dx * dx - dy * dy;
        reach &= h2 > 0.0;
        qc[i] = (command - h2.max(0.0).sqrt()) - belief.endstop_mm[i] + real.endstop_mm[i] + dq[i];
    }
    let (pc, ok_c) = real.forward(qc);
    let ec = [pc[0] - px, pc[1] - py, pc[2] - ideal];
    let (cal, out_c) = platform::<SERIES>(pc, ec, robot.h, robot.hr);
    let (uncal, out_u) = platform::<SERIES>(pu, eu, robot.h, robot.hr);
    Trial {
        cal,
        uncal,
        ok: ok_u & ok_c & reach,
        outside: out_c | out_u,
    }
}

/// A group of targets, lane by lane.
#[inline(always)]
fn group(g: &Group, robot: &Robot<'_>) -> GroupOut {
    let mut out = GroupOut {
        cal: [[0.0; LANES]; 7],
        uncal: [[0.0; LANES]; 7],
        ok: [false; LANES],
        outside: [false; LANES],
    };
    for l in 0..LANES {
        let v = trial::<true>(
            [g.px[l], g.py[l], g.pz[l]],
            [g.q0[0][l], g.q0[1][l], g.q0[2][l]],
            [g.dq[0][l], g.dq[1][l], g.dq[2][l]],
            robot,
        );
        for r in 0..7 {
            out.cal[r][l] = v.cal[r];
            out.uncal[r][l] = v.uncal[r];
        }
        out.ok[l] = v.ok;
        out.outside[l] = v.outside;
    }
    out
}

/// Every target of the robot in `work`, into `work.out` and `work.ok`.
#[inline(always)]
fn targets(plan: &Plan, work: &mut Work, real: &Spheres, belief: &Spheres, hr: f64) {
    let (n, stride) = (work.n, work.tx.len());
    let robot = Robot {
        real,
        belief,
        h: plan.robot.wrist_offset_mm,
        hr,
    };
    let mut start = 0;
    while start < n {
        let m = (n - start).min(LANES);
        let mut g = Group::default();
        // a short last group repeats its last target in the spare lanes
        for l in 0..LANES {
            let t = start + l.min(m - 1);
            g.px[l] = work.tx[t];
            g.py[l] = work.ty[t];
            g.pz[l] = work.tz[t];
            for i in 0..CHAINS {
                g.q0[i][l] = work.q0[i][t];
                g.dq[i][l] = work.dq[i][t];
            }
        }
        let mut v = group(&g, &robot);
        for l in 0..m {
            if v.outside[l] {
                let t = start + l;
                let exact = trial::<false>(
                    [work.tx[t], work.ty[t], work.tz[t]],
                    [work.q0[0][t], work.q0[1][t], work.q0[2][t]],
                    [work.dq[0][t], work.dq[1][t], work.dq[2][t]],
                    &robot,
                );
                for r in 0..7 {
                    v.cal[r][l] = exact.cal[r];
                    v.uncal[r][l] = exact.uncal[r];
                }
            }
        }
        for r in 0..7 {
            let (c, u) = ((r * stride) + start, ((SIDE + r) * stride) + start);
            work.out[c..c + m].copy_from_slice(&v.cal[r][..m]);
            work.out[u..u + m].copy_from_slice(&v.uncal[r][..m]);
        }
        work.ok[start..start + m].copy_from_slice(&v.ok[..m]);
        start += m;
    }
    if plan.wrist {
        for t in 0..n {
            let (a, b) = wrist::forward(
                work.theta[0][t] + work.dw[0][t],
                work.theta[1][t] + work.dw[1][t],
            );
            let wr = (a - work.alpha[t]) * ARCSEC_PER_RAD;
            let wp = (b - work.beta[t]) * ARCSEC_PER_RAD;
            for side in 0..2 {
                let at = (side * SIDE + 7) * stride;
                work.out[at + t] = wr;
                work.out[at + stride + t] = wp;
            }
        }
    }
}

/// `ed` of both sides: the error left after the best rigid motion in the
/// bed plane, fitted over the robot's feasible targets.
#[inline(always)]
fn dimensional(work: &mut Work) {
    let (n, stride) = (work.n, work.tx.len());
    for side in 0..2 {
        let base = side * SIDE * stride;
        let mut sums = PlanarSums::default();
        for t in 0..n {
            if work.ok[t] {
                let a = [work.tx[t] * UM_PER_MM, work.ty[t] * UM_PER_MM];
                sums.add(a, [work.out[base + t], work.out[base + stride + t]]);
            }
        }
        let motion = sums.solve();
        for t in 0..n {
            let a = [work.tx[t] * UM_PER_MM, work.ty[t] * UM_PER_MM];
            let e = [work.out[base + t], work.out[base + stride + t]];
            let ez = work.out[base + 2 * stride + t];
            let r = motion.residual(a, e);
            work.out[base + ED * stride + t] = (r[0] * r[0] + r[1] * r[1] + ez * ez).sqrt();
        }
    }
}
