//! The pose model: the trials of a study whose platform's pose needs the
//! kinematics of `crate::kinematics::six_rod` (docs/six-rod.md), a
//! `six_rod` study or a parallelogram on leaning rails. `Plan::new`
//! decides it once: the plan's model is then `ModelPlan::Posed` (a
//! [`PosePlan`], position-major: its chunk evaluation is `chunk`, the
//! `Trials` of the position-major models) or `ModelPlan::CalibratedPosed`
//! (robot-major: the calibrated robot's `Platform`
//! is `calibrated`'s). Everything else (streams, draws, accumulation, the
//! fit, the pilot, the map) is the other models'.
//!
//! A trial: the as-built machine from the trial's perturbation of every
//! quantity ([`machine`]), the carriages at the firmware's commands, the
//! pose ([`pose`]), and the responses from it ([`responses`]). One trial at
//! a time, on the stack: no allocation.

pub(crate) mod calibrated;

use crate::kinematics::rail::{Lean, RailFrame};
use crate::kinematics::real::Real;
use crate::kinematics::rotation::{self, IDENTITY};
use crate::kinematics::six_rod::{Joints, Pose, Ratios, SixRod, Solved, fast, forward_on_rails};
use crate::kinematics::{ARCSEC_PER_RAD, CHAINS, UM_PER_MM, tilt, wrist};
use crate::mc::kernel::{Aim, CHUNK, ROWS, SERIES_LIMIT, Scratch, Trials, atan_series};
use crate::mc::plan::{Plan, PosePlan, quantity};
use crate::mc::simd::{Isa, LANES, SixRodLanes};
use crate::study::{Model, Response};

impl Trials for PosePlan {
    #[inline(always)]
    fn evaluate<I: Isa, A: Aim>(
        &self,
        isa: I,
        plan: &Plan,
        config: usize,
        aim: &A,
        scratch: &mut Scratch,
        n: usize,
    ) -> usize {
        chunk(isa, plan, self, config, aim, scratch, n)
    }
}

/// The as-built machine for the perturbation `d` of every quantity (mm,
/// rad): the nominal robot plus its errors, as `mc::calibrated::robot`'s
/// real machine adds them (a tower angle turns the rail and its joints).
#[inline(always)]
pub fn machine(pose: &PosePlan, d: &[f64; quantity::ALL]) -> SixRod {
    use quantity::*;
    let mut s = pose.nominal;
    s.robot = crate::mc::calibrated::robot::as_built(s.robot, d);
    for i in 0..CHAINS {
        s.leans[i] = Lean {
            radial_rad: d[LEAN_RADIAL + i],
            tangential_rad: d[LEAN_TANGENTIAL + i],
        };
        s.pairs.mismatch_mm[i] = d[ROD_MISMATCH + i];
        s.pairs.carriage_spacing_mm[i] = d[CARRIAGE_SPACING + i];
        s.pairs.platform_spacing_mm[i] = d[PLATFORM_SPACING + i];
    }
    s.robot.wrist_offset_mm += d[WRIST_OFFSET];
    s
}

/// The platform's pose on `machine` (its `rails` and `joints`) with the
/// carriages at travels `q_mm`: the parallelogram's solution on the rails,
/// or the six rods' (`SixRod::pose_fast`). `None`: no solution (infeasible).
#[inline(always)]
pub fn pose(
    model: Model,
    machine: &SixRod,
    rails: &[RailFrame; CHAINS],
    joints: &Joints,
    q_mm: [f64; CHAINS],
) -> Option<Pose> {
    match model {
        Model::Parallelogram => {
            forward_on_rails(&machine.robot, rails, joints, q_mm).map(|p| Pose {
                p_mm: p,
                r: IDENTITY,
            })
        }
        Model::SixRod => machine.pose_fast(rails, joints, q_mm),
    }
}

/// atan x, by its series inside the kernel's limit.
#[inline(always)]
fn small_atan(x: f64) -> f64 {
    if x.abs() < SERIES_LIMIT {
        atan_series(x)
    } else {
        x.atan()
    }
}

/// The wrist of a trial: its targets (α, β) and where its motors are,
/// commands plus reading errors (θ1, θ2), rad.
#[derive(Clone, Copy, Debug)]
pub struct WristTrial {
    pub target: (f64, f64),
    pub theta: (f64, f64),
}

/// Every response of a trial whose platform is at `pose` and should be
/// at `ideal` (mm), with nominal and real wrist offsets `h`, `hr` (mm),
/// into `out` (`Response::index` order, µm and arcsec). A six-rod pose
/// comes with its [`Ratios`] where the fast solve has them (`None`:
/// computed here, the same bits).
///
/// A parallelogram's responses are the thesis' (`kinematics::tilt`, the
/// tilt from the position error). A six-rod platform's are its true
/// rotation R = Rx(roll)·Ry(pitch)·Rz(twist), its tilt, the shift
/// |R·h′ẑ − h·ẑ|, and the wrist's orientation Rx(α′)·Ry(β′) composed with
/// R: the wrist responses are the angles of R·Rx(α′)·Ry(β′) in the same
/// convention minus the targets.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the trial's pieces, all needed
pub fn responses(
    model: Model,
    pose: &Pose,
    ratios: Option<&Ratios>,
    ideal: [f64; 3],
    h: f64,
    hr: f64,
    wrist: Option<WristTrial>,
    out: &mut [f64; ROWS],
) {
    let p = pose.p_mm;
    let e = [p[0] - ideal[0], p[1] - ideal[1], p[2] - ideal[2]];
    out[Response::Ex.index()] = e[0] * UM_PER_MM;
    out[Response::Ey.index()] = e[1] * UM_PER_MM;
    out[Response::Ez.index()] = e[2] * UM_PER_MM;
    out[Response::Et.index()] = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt() * UM_PER_MM;
    let (at, ap) = match wrist {
        Some(w) => wrist::forward(w.theta.0, w.theta.1),
        None => (0.0, 0.0),
    };
    match model {
        Model::Parallelogram => {
            let thesis = tilt::platform_errors(ideal, p, h, hr);
            out[Response::Roll.index()] = thesis.roll_arcsec;
            out[Response::Pitch.index()] = thesis.pitch_arcsec;
            out[Response::Shift.index()] = thesis.shift_um;
            if let Some(w) = wrist {
                out[Response::WristRoll.index()] = (at - w.target.0) * ARCSEC_PER_RAD;
                out[Response::WristPitch.index()] = (ap - w.target.1) * ARCSEC_PER_RAD;
            }
        }
        Model::SixRod => {
            // rotation::angles and tilt, by the series for small angles
            // (R₂₂ and R₀₀ are near 1)
            let r = &pose.r;
            let q = match ratios {
                Some(q) => *q,
                None => Ratios::of(r),
            };
            let roll = small_atan(q.roll);
            let pitch = small_atan(q.pitch);
            let twist = small_atan(q.twist);
            let tilt = small_atan(q.tilt);
            out[Response::Roll.index()] = roll * ARCSEC_PER_RAD;
            out[Response::Pitch.index()] = pitch * ARCSEC_PER_RAD;
            out[Response::Twist.index()] = twist * ARCSEC_PER_RAD;
            out[Response::Tilt.index()] = tilt * ARCSEC_PER_RAD;
            let dh = hr - h;
            let shift = (dh * dh + 2.0 * h * hr * q.one_minus_nz).sqrt();
            out[Response::Shift.index()] = shift * UM_PER_MM;
            if let Some(w) = wrist {
                let tool = rotation::mul(
                    r,
                    &rotation::mul(&rotation::rot_x(at), &rotation::rot_y(ap)),
                );
                let t = rotation::angles(&tool);
                out[Response::WristRoll.index()] = (t.roll - w.target.0) * ARCSEC_PER_RAD;
                out[Response::WristPitch.index()] = (t.pitch - w.target.1) * ARCSEC_PER_RAD;
            }
        }
    }
}

/// The perturbation of every quantity in trials `0..n` of the chunk whose
/// unit draws are `draws` (`[source][CHUNK]`), in `config`, into `rows`
/// (`[quantity][CHUNK]`): each quantity's sum over its sources in the
/// plan's order, from 0 (the rows of quantities no source touches are
/// left as they are, 0).
#[inline(always)]
fn quantities(plan: &Plan, config: usize, draws: &[f64], rows: &mut [f64], n: usize) {
    let mut begun = [false; quantity::ALL];
    for (s, source) in plan.sources.iter().enumerate() {
        let scale = source.scale[config];
        let draw = &draws[s * CHUNK..s * CHUNK + n];
        for &q in &source.quantities {
            let row = &mut rows[q * CHUNK..q * CHUNK + n];
            if begun[q] {
                for (d, u) in row.iter_mut().zip(draw) {
                    *d += scale * u;
                }
            } else {
                for (d, u) in row.iter_mut().zip(draw) {
                    *d = 0.0 + scale * u;
                }
                begun[q] = true;
            }
        }
    }
}

/// Trial `t`'s perturbations, read from the chunk's rows.
#[derive(Clone, Copy)]
struct Trial<'a> {
    rows: &'a [f64],
    t: usize,
}

impl Trial<'_> {
    /// The perturbation of quantity `q`, mm or rad.
    #[inline(always)]
    fn d(&self, q: usize) -> f64 {
        self.rows[q * CHUNK + self.t]
    }

    /// Every quantity's.
    #[inline(always)]
    fn all(&self) -> [f64; quantity::ALL] {
        std::array::from_fn(|q| self.d(q))
    }
}

/// The six-rod pairs of [`LANES`] trials from trial `t0` on the nominal
/// `rails` and `joints`, for the fast solve (`Isa::six_rod_fast`).
struct Group<'a> {
    pose_plan: &'a PosePlan,
    rails: &'a [RailFrame; CHAINS],
    joints: &'a Joints,
    rows: &'a [f64],
    t0: usize,
    /// Each chain's travel, lane by lane, mm.
    q_mm: [[f64; LANES]; CHAINS],
}

impl SixRodLanes for Group<'_> {
    /// The pairs of the as-built six-rod robot of the trials from `t0 +
    /// lane` on: what [`machine`] and then `SixRod::pairs_on` give,
    /// operation for operation, without building the machine (the trial's
    /// hot path when no source moves a rail). Past the chunk's last trial,
    /// the lanes read its rows' stale entries, and their poses are not
    /// used.
    #[inline(always)]
    fn pairs<T: Real>(&self, lane: usize) -> [fast::PairOf<T>; CHAINS] {
        // no closures: one is a function of its own, not compiled for the
        // instruction set of the lanes
        let mut out = [self.pair::<T>(lane, 0); CHAINS];
        out[1] = self.pair(lane, 1);
        out[2] = self.pair(lane, 2);
        out
    }
}

impl Group<'_> {
    /// Chain `i`'s pair of [`SixRodLanes::pairs`].
    #[inline(always)]
    fn pair<T: Real>(&self, lane: usize, i: usize) -> fast::PairOf<T> {
        use quantity::*;
        let t = self.t0 + lane;
        let rows = self.rows;
        let r = &self.pose_plan.nominal.robot;
        let spacing = T::splat(self.pose_plan.nominal.pairs.spacing_mm[i]);
        let rail = &self.rails[i];
        let (sj, cj) = (T::splat(self.joints[i].0), T::splat(self.joints[i].1));
        let half = T::splat(0.5);
        let half_c = half * (spacing + T::load(&rows[(CARRIAGE_SPACING + i) * CHUNK + t..]));
        let half_p = half * (spacing + T::load(&rows[(PLATFORM_SPACING + i) * CHUNK + t..]));
        let w = rail.cross;
        let rp =
            T::splat(r.platform_radius_mm[i]) + T::load(&rows[(PLATFORM_RADIUS + i) * CHUNK + t..]);
        let q = T::load(&self.q_mm[i][lane..]);
        let radius =
            T::splat(r.rail_radius_mm[i]) + T::load(&rows[(RAIL_RADIUS + i) * CHUNK + t..]);
        fast::PairOf {
            carriage: rail.carriage_of(radius, q),
            carriage_half: [
                half_c * T::splat(w[0]),
                half_c * T::splat(w[1]),
                half_c * T::splat(w[2]),
            ],
            joint: [rp * cj, rp * sj],
            joint_half: [-half_p * sj, half_p * cj],
            length: T::splat(r.link_mm[i]) + T::load(&rows[(LINK + i) * CHUNK + t..]),
            mismatch: T::load(&rows[(ROD_MISMATCH + i) * CHUNK + t..]),
        }
    }
}

/// Where trial `t` aims and its wrist: the carriages' travels (commands
/// plus slider errors), mm, and the wrist's targets and motors.
#[inline(always)]
fn commands<A: Aim>(plan: &Plan, aim: &A, trial: Trial<'_>) -> ([f64; CHAINS], Option<WristTrial>) {
    use quantity::*;
    let (t, d) = (trial.t, |q: usize| trial.d(q));
    let mut q = aim.q_mm(t);
    let (alpha_rad, beta_rad) = aim.alpha_beta_rad(t);
    let theta_rad = aim.theta_rad(t);
    for (i, qi) in q.iter_mut().enumerate() {
        *qi += d(SLIDER + i);
    }
    let wrist = plan.wrist.then(|| WristTrial {
        target: (alpha_rad, beta_rad),
        theta: (
            theta_rad.0 + d(WRIST_JOINT),
            theta_rad.1 + d(WRIST_JOINT + 1),
        ),
    });
    (q, wrist)
}

/// Trials `0..n` of a chunk of an uncalibrated plan with a pose plan:
/// responses into `scratch.out`, feasibility into `scratch.ok`; returns
/// the infeasible count (what `mc::kernel::evaluate` returns). Six rods on
/// the nominal rails take the fast solve [`LANES`] trials at a time
/// (`isa`'s; a short last group repeats its last trial); the machine is
/// built only for a trial it does not accept.
#[inline(always)]
pub(crate) fn chunk<I: Isa, A: Aim>(
    isa: I,
    plan: &Plan,
    pose_plan: &PosePlan,
    config: usize,
    aim: &A,
    scratch: &mut Scratch,
    n: usize,
) -> usize {
    let mut infeasible = 0;
    let h = plan.robot.wrist_offset_mm;
    let model = pose_plan.model;
    // six rods on the nominal rails: the fast solve straight from the
    // perturbations, the machine built only for a trial it does not accept
    let fixed = pose_plan.fixed_frames().filter(|_| model == Model::SixRod);
    quantities(plan, config, &scratch.draws, &mut scratch.quantities, n);
    for t0 in (0..n).step_by(LANES) {
        let lanes = (n - t0).min(LANES);
        let trial = |l: usize| Trial {
            rows: &scratch.quantities,
            t: t0 + l.min(lanes - 1),
        };
        let mut cmds = [([0.0; CHAINS], None); LANES];
        for (l, c) in cmds.iter_mut().enumerate() {
            *c = commands(plan, aim, trial(l));
        }
        // read in place, not copied (the lanes' stores would not forward
        // to wider loads)
        let fast = if let Some((rails, joints)) = fixed {
            let mut q_mm = [[0.0; LANES]; CHAINS];
            for (l, (q, _)) in cmds.iter().enumerate() {
                for i in 0..CHAINS {
                    q_mm[i][l] = q[i];
                }
            }
            let group = Group {
                pose_plan,
                rails,
                joints,
                rows: &scratch.quantities,
                t0,
                q_mm,
            };
            isa.six_rod_fast(&group)
        } else {
            [Solved::REFUSED; LANES]
        };
        for (l, fast) in fast.iter().enumerate().take(lanes) {
            let trial = trial(l);
            let t = trial.t;
            let (q, wrist) = cmds[l];
            let newton;
            let (solved, ratios) = if fast.ok {
                (Some(&fast.pose), Some(&fast.ratios))
            } else {
                let real = machine(pose_plan, &trial.all());
                let (rails, joints) = pose_plan.frames(&real);
                newton = pose(model, &real, &rails, &joints, q);
                (newton.as_ref(), None)
            };
            let mut out = [f64::NAN; ROWS];
            if let Some(p) = solved {
                let hr = h + trial.d(quantity::WRIST_OFFSET);
                responses(model, p, ratios, aim.p_mm(t), h, hr, wrist, &mut out);
            }
            for (r, v) in out.iter().enumerate() {
                scratch.out[r * CHUNK + t] = *v;
            }
            scratch.ok[t] = solved.is_some();
            infeasible += usize::from(solved.is_none());
        }
    }
    infeasible
}

#[cfg(test)]
mod tests;
