//! A calibrated robot with a pose plan: what the firmware's probe reads on
//! it, and its calibrated and uncalibrated errors at its targets. The fit
//! is the firmware's single-link model, exactly as for any calibrated
//! study (`calibration::fast`); only the real machine is the pose model's.
//!
//! **Probing.** The pattern's points are where the firmware puts the
//! platform's reference point; the probe's tip is at P + R·o (o the
//! `probe_offset`, platform frame). The firmware knows o and compensates
//! it as if the platform did not rotate: it commands the reference point
//! to the point at the bed's height minus o_z and descends by Δ until the
//! tip touches the bed under it; the reading is Δ (0 on the nominal
//! machine, as `FastFit::read`'s). On a rotating platform the tip is off by
//! (R − I)·o, so a tilt enters the readings as on a real effector. The
//! descent is solved by the secant method on
//! g(Δ) = tip_z − (bed_z + bed(tip_x, tip_y)), whose slope is 1 up
//! to the rails' lean and the tilt's change: from Δ = 0 it converges in
//! two or three pose solves.

use super::{WristTrial, machine, pose, responses};
use crate::calibration::fast::{FastFit, Spheres};
use crate::kinematics::CHAINS;
use crate::kinematics::rail::RailFrame;
use crate::kinematics::real::Real;
use crate::kinematics::rotation;
use crate::kinematics::six_rod::fast::PairOf;
use crate::kinematics::six_rod::{Joints, SixRod};
use crate::mc::calibrated::robot::{Platform, Work};
use crate::mc::kernel::ROWS;
use crate::mc::plan::calibrated::SIDE;
use crate::mc::plan::{Plan, PosePlan, quantity};
use crate::mc::simd::{self, Isa, Kernel, LANES, SixRodLanes};
use crate::study::Model;

impl Platform for PosePlan {
    /// The as-built robot on six rods (or a parallelogram on leaning rails).
    type Machine = SixRod;

    #[inline(always)]
    fn machine(&self, deltas: &[f64; quantity::ALL]) -> SixRod {
        machine(self, deltas)
    }

    #[inline(always)]
    fn read(
        &self,
        fit: &FastFit,
        machine: &SixRod,
        real: &Spheres,
        carriage: &[[f64; CHAINS]],
        out: &mut [f64],
    ) -> bool {
        read(self, fit, machine, real, carriage, out)
    }

    #[inline(always)]
    fn targets(
        &self,
        plan: &Plan,
        work: &mut Work,
        machine: &SixRod,
        real: &Spheres,
        belief: &Spheres,
        hr: f64,
    ) {
        let h = plan.robot.wrist_offset_mm;
        targets(self, plan.wrist, work, machine, real, belief, h, hr);
    }
}

/// The descent has found the bed when a secant step is below this, mm.
const DESCENT_TOL_MM: f64 = 1e-10;
/// Secant steps of a descent at the most.
const DESCENT_STEPS: usize = 20;

/// What the firmware reads at every probe point of the real `machine`
/// (its endstops and bed in `real`), noise-free, into `out`;
/// `carriage[k]`, where given, is the carriages' reading error at point k.
/// `false` when a point is not reached.
pub(crate) fn read(
    plan: &PosePlan,
    fit: &FastFit,
    machine: &SixRod,
    real: &Spheres,
    carriage: &[[f64; CHAINS]],
    out: &mut [f64],
) -> bool {
    let (rails, joints) = plan.frames(machine);
    let o = plan.probe_offset_mm;
    let bed_z = fit.bed_z_mm();
    for (k, reading) in out.iter_mut().enumerate().take(fit.points()) {
        let dq = carriage.get(k).copied().unwrap_or([0.0; CHAINS]);
        let command = fit.command(k);
        let base: [f64; CHAINS] =
            std::array::from_fn(|i| command[i] - o[2] + real.endstop_mm[i] + dq[i]);
        let gap = |delta: f64| -> Option<f64> {
            let q = base.map(|b| b + delta);
            let p = pose(plan.model, machine, &rails, &joints, q)?;
            let arm = rotation::apply(&p.r, o);
            let tip = [p.p_mm[0] + arm[0], p.p_mm[1] + arm[1], p.p_mm[2] + arm[2]];
            Some(tip[2] - (bed_z + real.bed(tip[0], tip[1])))
        };
        let Some(found) = descend(gap) else {
            return false;
        };
        *reading = found;
    }
    true
}

/// The root of `gap` (slope near 1) by the secant method from 0.
fn descend(gap: impl Fn(f64) -> Option<f64>) -> Option<f64> {
    let (mut a, mut ga) = (0.0, gap(0.0)?);
    let mut slope = 1.0;
    for _ in 0..DESCENT_STEPS {
        let step = -ga / slope;
        let b = a + step;
        if !b.is_finite() {
            return None;
        }
        if step.abs() <= DESCENT_TOL_MM {
            return Some(b);
        }
        let gb = gap(b)?;
        let secant = (gb - ga) / (b - a);
        slope = if secant.is_finite() && secant != 0.0 {
            secant
        } else {
            1.0
        };
        (a, ga) = (b, gb);
    }
    None
}

/// Every target of the robot in `work` (its reading errors set), into
/// `work.out` and `work.ok`: commanded with the `belief` (calibrated) and
/// with the nominal geometry (uncalibrated), as `robot::targets` commands
/// them, the platform where the pose model puts it, the errors against the
/// real bed. `h`, `hr`: nominal and real wrist offsets. On six rods the
/// fast solve takes two targets' four poses at a time, on the CPU's best
/// instruction set (`simd::dispatch`: the same bits on every one).
#[allow(clippy::too_many_arguments)] // the robot's pieces, all needed
pub(crate) fn targets(
    plan: &PosePlan,
    wrist: bool,
    work: &mut Work,
    machine: &SixRod,
    real: &Spheres,
    belief: &Spheres,
    h: f64,
    hr: f64,
) {
    simd::dispatch(Targets {
        plan,
        wrist,
        work,
        machine,
        real,
        belief,
        h,
        hr,
    });
}

/// [`targets`]' work, compiled for each instruction set.
pub(super) struct Targets<'a> {
    pub(super) plan: &'a PosePlan,
    pub(super) wrist: bool,
    pub(super) work: &'a mut Work,
    pub(super) machine: &'a SixRod,
    pub(super) real: &'a Spheres,
    pub(super) belief: &'a Spheres,
    pub(super) h: f64,
    pub(super) hr: f64,
}

/// Four poses of one machine: lane l at the travels `q_mm[i][l]`.
struct Poses<'a> {
    machine: &'a SixRod,
    rails: &'a [RailFrame; CHAINS],
    joints: &'a Joints,
    q_mm: [[f64; LANES]; CHAINS],
}

impl SixRodLanes for Poses<'_> {
    #[inline(always)]
    fn pairs<T: Real>(&self, lane: usize) -> [PairOf<T>; CHAINS] {
        let q = [
            T::load(&self.q_mm[0][lane..]),
            T::load(&self.q_mm[1][lane..]),
            T::load(&self.q_mm[2][lane..]),
        ];
        self.machine.pairs_on_of(self.rails, self.joints, q)
    }
}

/// Targets per group of [`LANES`] poses (each commanded two ways).
const PER_GROUP: usize = LANES / 2;

impl Kernel for Targets<'_> {
    type Output = ();

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) {
        let Targets {
            plan,
            wrist,
            work,
            machine,
            real,
            belief,
            h,
            hr,
        } = self;
        let (n, stride) = (work.n, work.tx.len());
        let (rails, joints) = plan.frames(machine);
        for t0 in (0..n).step_by(PER_GROUP) {
            let count = (n - t0).min(PER_GROUP);
            // the travels of each target (a short group repeats its last),
            // calibrated (lane 2k) and uncalibrated (lane 2k + 1)
            let mut q_mm = [[0.0; LANES]; CHAINS];
            let mut reach = [true; PER_GROUP];
            for (k, reach) in reach.iter_mut().enumerate() {
                let t = t0 + k.min(count - 1);
                let (qc, qu, r) = travels(work, real, belief, t);
                *reach = r;
                for i in 0..CHAINS {
                    q_mm[i][2 * k] = qc[i];
                    q_mm[i][2 * k + 1] = qu[i];
                }
            }
            let mut fast = [None; LANES];
            if plan.model == Model::SixRod {
                let group = Poses {
                    machine,
                    rails: &rails,
                    joints: &joints,
                    q_mm,
                };
                for (f, s) in fast.iter_mut().zip(isa.six_rod_fast(&group)) {
                    *f = s.accepted();
                }
            }
            for (k, &reach) in reach.iter().enumerate().take(count) {
                let t = t0 + k;
                let (px, py, pz) = (work.tx[t], work.ty[t], work.tz[t]);
                let ideal = pz + real.bed(px, py);
                let w = wrist.then(|| WristTrial {
                    target: (work.alpha[t], work.beta[t]),
                    theta: (
                        work.theta[0][t] + work.dw[0][t],
                        work.theta[1][t] + work.dw[1][t],
                    ),
                });
                // the pose and, from the fast solve, its ratios
                let solve = |lane: usize| {
                    let q = [q_mm[0][lane], q_mm[1][lane], q_mm[2][lane]];
                    match (plan.model, fast[lane]) {
                        (Model::SixRod, Some((pose, ratios))) => Some((pose, Some(ratios))),
                        (Model::SixRod, None) => {
                            machine.pose_newton(&rails, &joints, q).map(|p| (p, None))
                        }
                        _ => pose(plan.model, machine, &rails, &joints, q).map(|p| (p, None)),
                    }
                };
                let mut sides = [[f64::NAN; ROWS]; 2];
                let at = [px, py, ideal];
                let ok = match (solve(2 * k), solve(2 * k + 1)) {
                    (Some((c, qc)), Some((u, qu))) if reach => {
                        let (m, sides) = (plan.model, &mut sides);
                        responses(m, &c, qc.as_ref(), at, h, hr, w, &mut sides[0]);
                        responses(m, &u, qu.as_ref(), at, h, hr, w, &mut sides[1]);
                        true
                    }
                    _ => false,
                };
                for (side, rows) in sides.iter().enumerate() {
                    for (r, v) in rows.iter().enumerate() {
                        work.out[(side * SIDE + r) * stride + t] = *v;
                    }
                }
                work.ok[t] = ok;
            }
        }
    }
}

/// Target `t`'s travels commanded with the `belief` and with the nominal
/// geometry (mm), and whether the belief reaches it.
#[inline(always)]
fn travels(
    work: &Work,
    real: &Spheres,
    belief: &Spheres,
    t: usize,
) -> ([f64; CHAINS], [f64; CHAINS], bool) {
    let (px, py, pz) = (work.tx[t], work.ty[t], work.tz[t]);
    let command = pz + belief.bed(px, py);
    let mut reach = true;
    // loops, not `array::from_fn` (which is not inlined)
    let (mut qu, mut qc) = ([0.0; CHAINS], [0.0; CHAINS]);
    for i in 0..CHAINS {
        let dq = work.dq[i][t];
        qu[i] = work.q0[i][t] + real.endstop_mm[i] + dq;
        let dx = px - belief.centre[i][0];
        let dy = py - belief.centre[i][1];
        let h2 = belief.link_mm[i] * belief.link_mm[i] - dx * dx - dy * dy;
        reach &= h2 > 0.0;
        qc[i] = (command - h2.max(0.0).sqrt()) - belief.endstop_mm[i] + real.endstop_mm[i] + dq;
    }
    (qc, qu, reach)
}
