//! The per-robot calibration of the Monte Carlo: the firmware's probing and
//! the chord fit of [`super::fit`], for a machine held as its three sphere
//! centres ([`Spheres`]), with fixed-size arrays (no allocation) and the
//! probe readings in closed form.
//!
//! A probe reading needs no iteration. The firmware descends vertically,
//! and raising the three carriages by h raises the effector by exactly h
//! (the inverse kinematics is z minus a term of x and y alone, and the
//! intersection of the three spheres moves with their centres), so the
//! effector's x, y do not change while it descends, and the height it
//! reads is `bed(p₀.xy) − p₀.z` with p₀ where the command at the bed's
//! height goes. [`super::probe::reading`]'s secant iteration converges to
//! the same value; a test holds the two to 1e-12 mm.
//!
//! [`FastFit::fit`] is [`super::fit::Calibration::fit`]'s chord iteration
//! on the same scaled nominal Jacobian, stopped at a looser step (10⁻⁷ mm
//! instead of 10⁻¹⁰: far below any probe noise) after at most 50 steps;
//! the residual after the last, tiny, step is taken to first order, so the
//! fit evaluates the model once per step but the last. Tests hold it to the
//! reference fit.

use super::fit::{Calibration, FitResult, MAX_FITTED};
use super::{Fitted, Machine};
use crate::kinematics::CHAINS;
use crate::kinematics::{Robot, delta};

/// Probe points of a pattern at the most (RepRapFirmware's limit).
pub const MAX_POINTS: usize = 32;
/// The fit has converged when no scaled parameter moves by more than this
/// (mm at the probe radius).
pub const CONVERGED_MM: f64 = 1e-7;
/// Chord steps at the most; a fit that needs more has not converged.
pub const MAX_ITERATIONS: usize = 50;
/// Probe points evaluated together.
const LANES: usize = 4;

/// A machine as the kinematics sees it: each chain's sphere centre in the
/// plane (the rail's position minus the effector's joint offset) and link,
/// the carriage endstop offsets and the bed's slope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spheres {
    /// Horizontal centre of chain i's sphere, mm.
    pub centre: [[f64; 2]; CHAINS],
    pub link_mm: [f64; CHAINS],
    /// Real carriage height minus the believed one after homing, mm.
    pub endstop_mm: [f64; CHAINS],
    /// The bed plane's dz/dx and dz/dy.
    pub bed_slope: [f64; 2],
}

impl Spheres {
    /// The spheres of `m` (bit for bit what [`Machine::reached`] uses).
    pub fn of(m: &Machine) -> Spheres {
        Spheres {
            centre: std::array::from_fn(|i| m.robot.centre_xy(i)),
            link_mm: m.robot.link_mm,
            endstop_mm: m.endstop_mm,
            bed_slope: m.bed_slope,
        }
    }

    /// Where the effector is for (real) carriage heights `q`, and whether
    /// that is a real solution above every carriage.
    #[inline(always)]
    pub fn forward(&self, q: [f64; CHAINS]) -> ([f64; 3], bool) {
        let c = std::array::from_fn(|i| [self.centre[i][0], self.centre[i][1], q[i]]);
        let (p, solved) = delta::intersect_spheres_unchecked(c, self.link_mm);
        (p, solved & (p[2] > q[0]) & (p[2] > q[1]) & (p[2] > q[2]))
    }

    /// The bed's height under (x, y), relative to the plane's origin height.
    #[inline(always)]
    pub fn bed(&self, x: f64, y: f64) -> f64 {
        self.bed_slope[0] * x + self.bed_slope[1] * y
    }

    /// The firmware parameter `param` of this machine relative to
    /// `nominal`, in the parameter's units (mm, rad, slope): what a perfect
    /// fit would find. Endstops and the bed slope are the machine's own;
    /// the radius and the rod are the mean over the chains (the firmware's
    /// are common to all three); a tower angle is the turn of its sphere
    /// centre about z relative to tower 3's, which no probing can tell from
    /// a turn of the whole machine.
    pub fn truth(&self, nominal: &Spheres, param: Fitted) -> f64 {
        let angle = |s: &Spheres, i: usize| s.centre[i][1].atan2(s.centre[i][0]);
        let turn = |i: usize| {
            let d = angle(self, i) - angle(nominal, i);
            d.sin().atan2(d.cos())
        };
        let radius = |s: &Spheres, i: usize| s.centre[i][0].hypot(s.centre[i][1]);
        let mean = |f: &dyn Fn(usize) -> f64| (0..CHAINS).map(f).sum::<f64>() / CHAINS as f64;
        match param {
            Fitted::Endstop(i) => self.endstop_mm[i] - nominal.endstop_mm[i],
            Fitted::Radius => mean(&|i| radius(self, i) - radius(nominal, i)),
            Fitted::TowerAngle(i) => {
                let d = turn(i) - turn(CHAINS - 1);
                d.sin().atan2(d.cos())
            }
            Fitted::Rod => mean(&|i| self.link_mm[i] - nominal.link_mm[i]),
            Fitted::TiltX => self.bed_slope[0] - nominal.bed_slope[0],
            Fitted::TiltY => self.bed_slope[1] - nominal.bed_slope[1],
        }
    }
}

/// A study's calibration set up for the Monte Carlo's robots: the probe
/// commands, the scaled pseudo-inverse and Jacobian in fixed arrays.
#[derive(Clone, Debug)]
pub struct FastFit {
    params: [Option<Fitted>; MAX_FITTED],
    p: usize,
    n: usize,
    bed_z_mm: f64,
    /// The nominal robot, whose parameters the fit adjusts.
    robot: Robot,
    /// The nominal machine's spheres.
    nominal: Spheres,
    /// The carriage commands of the nominal inverse kinematics at each
    /// probe point at the bed's height (before any endstop offset).
    command: [[f64; CHAINS]; MAX_POINTS],
    /// What the nominal machine reads there (0 up to rounding).
    nominal_reading: [f64; MAX_POINTS],
    /// Scaled (JᵀJ)⁻¹Jᵀ, parameters × points.
    pinv: [[f64; MAX_POINTS]; MAX_FITTED],
    /// Scaled J, points × parameters.
    jacobian: [[f64; MAX_FITTED]; MAX_POINTS],
    scale: [f64; MAX_FITTED],
    condition: f64,
    /// The nominal sphere centres' angles about z and distances from it.
    nominal_angle: [f64; CHAINS],
    nominal_radius: [f64; CHAINS],
}

/// `d` wrapped into (−π, π].
fn wrap(d: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if d > PI {
        d - TAU
    } else if d <= -PI {
        d + TAU
    } else {
        d
    }
}

impl FastFit {
    /// The fast form of `cal`; `None` with more than [`MAX_POINTS`] probe
    /// points or more than [`MAX_FITTED`] parameters, or a probe point the
    /// nominal robot cannot reach (validation refuses all three).
    pub fn new(cal: &Calibration) -> Option<FastFit> {
        let (n, p) = (cal.points.len(), cal.params.len());
        if n > MAX_POINTS || p > MAX_FITTED {
            return None;
        }
        let mut fit = FastFit {
            params: [None; MAX_FITTED],
            p,
            n,
            bed_z_mm: cal.bed_z_mm,
            robot: cal.nominal.robot,
            nominal: Spheres::of(&cal.nominal),
            command: [[0.0; CHAINS]; MAX_POINTS],
            nominal_reading: [0.0; MAX_POINTS],
            pinv: [[0.0; MAX_POINTS]; MAX_FITTED],
            jacobian: [[0.0; MAX_FITTED]; MAX_POINTS],
            scale: [1.0; MAX_FITTED],
            condition: cal.condition,
            nominal_angle: [0.0; CHAINS],
            nominal_radius: [0.0; CHAINS],
        };
        for i in 0..CHAINS {
            let c = fit.nominal.centre[i];
            fit.nominal_angle[i] = c[1].atan2(c[0]);
            fit.nominal_radius[i] = c[0].hypot(c[1]);
        }
        for (slot, param) in fit.params.iter_mut().zip(&cal.params) {
            *slot = Some(*param);
        }
        fit.scale[..p].copy_from_slice(cal.scales());
        let (pinv, jacobian) = (cal.scaled_pseudo_inverse(), cal.scaled_jacobian());
        for c in 0..p {
            for k in 0..n {
                fit.pinv[c][k] = pinv[(c, k)];
                fit.jacobian[k][c] = jacobian[(k, c)];
            }
        }
        for (k, xy) in cal.points.iter().enumerate() {
            fit.command[k] = delta::inverse(&fit.robot, [xy[0], xy[1], cal.bed_z_mm])?;
        }
        let mut h = [0.0; MAX_POINTS];
        if !fit.read(&fit.nominal, &[], &mut h[..n]) {
            return None;
        }
        fit.nominal_reading = h;
        Some(fit)
    }

    /// Probe points.
    pub fn points(&self) -> usize {
        self.n
    }

    /// The fitted parameters, in the method's order.
    pub fn params(&self) -> impl Iterator<Item = Fitted> + '_ {
        self.params[..self.p].iter().flatten().copied()
    }

    /// Condition number of the scaled nominal Jacobian.
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// The nominal machine's spheres.
    pub fn nominal(&self) -> &Spheres {
        &self.nominal
    }

    /// What the firmware (believing the nominal machine) reads at every
    /// probe point of `real`, noise-free, into `out` (mm above the bed
    /// plane's origin). `carriage[k]`, where given, is the carriages'
    /// reading error at point k (mm). `false` where a point is not reached.
    ///
    /// The points go in groups of four through local arrays, so the
    /// compiler vectorizes the forward kinematics over them; inlined, so
    /// it is compiled for the caller's instruction set.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // lane l of every chain's array
    pub fn read(&self, real: &Spheres, carriage: &[[f64; CHAINS]], out: &mut [f64]) -> bool {
        let n = self.n.min(out.len());
        let mut ok = true;
        let mut start = 0;
        while start < n {
            let m = (n - start).min(LANES);
            let mut q = [[0.0; LANES]; CHAINS];
            for l in 0..LANES {
                // a short last group repeats its last point
                let k = start + l.min(m - 1);
                let dq = carriage.get(k).copied().unwrap_or([0.0; CHAINS]);
                for i in 0..CHAINS {
                    q[i][l] = self.command[k][i] + real.endstop_mm[i] + dq[i];
                }
            }
            let mut h = [0.0; LANES];
            let mut reached = [false; LANES];
            for (l, (h, reached)) in h.iter_mut().zip(&mut reached).enumerate() {
                let (p, r) = real.forward([q[0][l], q[1][l], q[2][l]]);
                *reached = r;
                *h = (self.bed_z_mm + real.bed(p[0], p[1])) - p[2];
            }
            out[start..start + m].copy_from_slice(&h[..m]);
            ok &= reached[..m].iter().all(|r| *r);
            start += m;
        }
        ok
    }

    /// The machine the firmware believes in after fitting `theta` (the
    /// nominal one adjusted as [`Machine::adjusted`] does).
    #[inline(always)]
    pub fn believed(&self, theta: &[f64; MAX_FITTED]) -> Spheres {
        let mut robot = self.robot;
        let mut s = Spheres {
            endstop_mm: [0.0; CHAINS],
            bed_slope: [0.0; 2],
            ..self.nominal
        };
        for (param, &d) in self.params().zip(theta) {
            match param {
                Fitted::Endstop(i) => s.endstop_mm[i] += d,
                Fitted::Radius => robot.rail_radius_mm.iter_mut().for_each(|r| *r += d),
                Fitted::TowerAngle(i) => {
                    robot.rail_angle_rad[i] += d;
                    robot.joint_angle_rad[i] += d;
                }
                Fitted::Rod => robot.link_mm.iter_mut().for_each(|l| *l += d),
                Fitted::TiltX => s.bed_slope[0] += d,
                Fitted::TiltY => s.bed_slope[1] += d,
            }
        }
        s.centre = std::array::from_fn(|i| robot.centre_xy(i));
        s.link_mm = robot.link_mm;
        s
    }

    /// Fitted − true of every fitted parameter of `real` for the fitted
    /// `theta`, in the output units (µm, arcsec): [`Spheres::truth`] with
    /// the nominal machine's angles and radii computed once.
    pub fn errors(&self, real: &Spheres, theta: &[f64; MAX_FITTED]) -> [f64; MAX_FITTED] {
        let mut angle = [0.0; CHAINS];
        let mut radius = [0.0; CHAINS];
        for i in 0..CHAINS {
            let c = real.centre[i];
            angle[i] = wrap(c[1].atan2(c[0]) - self.nominal_angle[i]);
            radius[i] = c[0].hypot(c[1]) - self.nominal_radius[i];
        }
        let mean = |v: [f64; CHAINS]| v.iter().sum::<f64>() / CHAINS as f64;
        let mut out = [f64::NAN; MAX_FITTED];
        for (k, param) in self.params().enumerate() {
            let truth = match param {
                Fitted::Endstop(i) => real.endstop_mm[i] - self.nominal.endstop_mm[i],
                Fitted::Radius => mean(radius),
                Fitted::TowerAngle(i) => wrap(angle[i] - angle[CHAINS - 1]),
                Fitted::Rod => mean(std::array::from_fn(|i| {
                    real.link_mm[i] - self.nominal.link_mm[i]
                })),
                Fitted::TiltX => real.bed_slope[0] - self.nominal.bed_slope[0],
                Fitted::TiltY => real.bed_slope[1] - self.nominal.bed_slope[1],
            };
            out[k] = param.output_difference(theta[k], truth);
        }
        out
    }

    /// Fits `readings` (one per probe point) by chord steps on the scaled
    /// nominal Jacobian (inlined, for the caller's instruction set).
    #[inline(always)]
    pub fn fit(&self, readings: &[f64]) -> FitResult {
        let (n, p) = (self.n, self.p);
        let mut theta = [0.0; MAX_FITTED];
        let mut result = FitResult {
            theta,
            residual_rms_mm: f64::NAN,
            converged: false,
            iterations: 0,
        };
        if readings.len() < n {
            return result;
        }
        let mut r = [0.0; MAX_POINTS];
        for k in 0..n {
            r[k] = readings[k] - self.nominal_reading[k];
        }
        let mut predicted = [0.0; MAX_POINTS];
        for iteration in 1..=MAX_ITERATIONS {
            result.iterations = iteration;
            let mut step = [0.0; MAX_FITTED];
            let mut largest: f64 = 0.0;
            for c in 0..p {
                let s: f64 = (0..n).map(|k| self.pinv[c][k] * r[k]).sum();
                step[c] = s;
                largest = largest.max(s.abs());
                theta[c] += s / self.scale[c];
            }
            if !largest.is_finite() {
                return result;
            }
            if largest < CONVERGED_MM {
                // the residual after this last step, to first order in it
                let ss: f64 = (0..n)
                    .map(|k| {
                        let moved: f64 = (0..p).map(|c| self.jacobian[k][c] * step[c]).sum();
                        (r[k] - moved).powi(2)
                    })
                    .sum();
                result.converged = true;
                result.residual_rms_mm = (ss / n as f64).sqrt();
                result.theta = theta;
                return result;
            }
            let belief = self.believed(&theta);
            if !self.read(&belief, &[], &mut predicted[..n]) {
                return result;
            }
            for k in 0..n {
                r[k] = readings[k] - predicted[k];
            }
        }
        result.theta = theta;
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::probe::{self, Pattern};
    use crate::calibration::{Machine, Method};
    use rand::{RngExt, SeedableRng};

    const BED_Z_MM: f64 = 200.0;

    fn nominal() -> Machine {
        Machine::new(Robot::thesis())
    }

    fn calibration(method: Method) -> Calibration {
        Calibration::new(method, nominal(), &Pattern::Rrf10, 80.0, BED_Z_MM).unwrap()
    }

    fn perturbed(rng: &mut impl rand::Rng) -> Machine {
        let mut real = nominal();
        for i in 0..3 {
            real.robot.link_mm[i] += 0.2 * (rng.random::<f64>() - 0.5);
            real.robot.rail_radius_mm[i] += 0.4 * (rng.random::<f64>() - 0.5);
            real.robot.rail_angle_rad[i] += 0.004 * (rng.random::<f64>() - 0.5);
            real.endstop_mm[i] += 2.0 * (rng.random::<f64>() - 0.5);
        }
        real.bed_slope = [
            1e-3 * (rng.random::<f64>() - 0.5),
            1e-3 * (rng.random::<f64>() - 0.5),
        ];
        real
    }

    #[test]
    fn closed_form_readings_are_the_secant_iterations() {
        let cal = calibration(Method::Full9);
        let fast = FastFit::new(&cal).unwrap();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        for _ in 0..200 {
            let real = perturbed(&mut rng);
            let mut h = vec![0.0; fast.points()];
            assert!(fast.read(&Spheres::of(&real), &[], &mut h));
            for (k, xy) in cal.points.iter().enumerate() {
                let secant = probe::reading(&real, &cal.nominal, BED_Z_MM, *xy).unwrap();
                assert!((h[k] - secant).abs() < 1e-12, "{} vs {secant}", h[k]);
            }
        }
    }

    #[test]
    fn the_believed_machine_is_the_adjusted_one() {
        let cal = calibration(Method::Full9);
        let fast = FastFit::new(&cal).unwrap();
        let theta = [0.3, -0.2, 0.1, -0.7, 1e-3, -2e-3, 0.4, 2e-4, -1e-4];
        let adjusted = cal.nominal.adjusted(&cal.params, &theta);
        assert_eq!(fast.believed(&theta), Spheres::of(&adjusted));
        // and the truth of the adjusted machine is what it was adjusted by
        let errors = fast.errors(&Spheres::of(&adjusted), &theta);
        for (c, param) in fast.params().enumerate() {
            let t = Spheres::of(&adjusted).truth(fast.nominal(), param);
            assert!((t - theta[c]).abs() < 1e-12, "{param}: {t} vs {}", theta[c]);
            let e = param.output_difference(theta[c], t);
            assert!(
                (errors[c] - e).abs() < 1e-9,
                "{param}: {} vs {e}",
                errors[c]
            );
            assert!(errors[c].abs() < 1e-8, "{param}: {}", errors[c]);
        }
    }

    #[test]
    fn the_fast_fit_is_the_reference_fit() {
        for method in [Method::Endstops3, Method::Standard6, Method::Full9] {
            let cal = calibration(method);
            let fast = FastFit::new(&cal).unwrap();
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
            for _ in 0..50 {
                let real = perturbed(&mut rng);
                let mut h = vec![0.0; fast.points()];
                assert!(fast.read(&Spheres::of(&real), &[], &mut h));
                for v in &mut h {
                    *v += 0.01 * (rng.random::<f64>() - 0.5);
                }
                let quick = fast.fit(&h);
                let mut scratch = vec![0.0; h.len()];
                let reference = cal.fit(&h, &mut scratch);
                assert!(quick.converged && reference.converged, "{quick:?}");
                // the same fixed point, to the looser stop: a last step
                // below 1e-7 mm at the probe radius leaves a fraction of
                // it (full9's rod/radius valley converges slowest: 1.0e-8
                // mm measured, worst of these robots)
                for c in 0..cal.params.len() {
                    let scale = cal.scales()[c];
                    let d = (quick.theta[c] - reference.theta[c]) * scale;
                    assert!(d.abs() < 5e-8, "{method:?} {:?}: {d} mm", cal.params[c]);
                }
                let (a, b) = (quick.residual_rms_mm, reference.residual_rms_mm);
                assert!((a - b).abs() < 1e-9, "{method:?}: residual {a} vs {b}");
            }
        }
    }
}
