//! Where the trials of a chunk aim: the target and the commands the
//! controller sends for it (nominal inverse kinematics of delta and wrist).
//!
//! A run's chunk shares one position, its [`crate::mc::kernel::Nominal`]; a Sobol chunk has a
//! target per trial ([`Aims`], structure-of-arrays), since the position is
//! one of its inputs. The kernel is generic over [`Aim`] (defined beside
//! it), so both evaluate
//! the same formulas, and a run's loop, where every trial reads the same
//! values, compiles as it did.

use crate::kinematics::{delta, wrist};
use crate::mc::kernel::{Aim, CHUNK};
use crate::mc::plan::Plan;
use crate::mc::sampling::Target;

/// A target per trial of a chunk, `[coordinate][trial]`.
#[derive(Clone, Debug)]
pub(crate) struct Aims {
    q_mm: [[f64; CHUNK]; 3],
    p_mm: [[f64; CHUNK]; 3],
    theta_rad: [[f64; CHUNK]; 2],
    alpha_beta_rad: [[f64; CHUNK]; 2],
}

impl Aims {
    pub fn new() -> Box<Aims> {
        Box::new(Aims {
            q_mm: [[0.0; CHUNK]; 3],
            p_mm: [[0.0; CHUNK]; 3],
            theta_rad: [[0.0; CHUNK]; 2],
            alpha_beta_rad: [[0.0; CHUNK]; 2],
        })
    }

    /// Trial `t` aims at `target`. A target the nominal robot cannot reach
    /// (none in a valid study) gets NaN commands: its trial's responses are
    /// not finite, and the sample is left out.
    pub fn set(&mut self, plan: &Plan, t: usize, target: &Target) {
        let q = delta::inverse(&plan.robot, target.p_mm).unwrap_or([f64::NAN; 3]);
        for (i, (q, p)) in q.iter().zip(target.p_mm).enumerate() {
            self.q_mm[i][t] = *q;
            self.p_mm[i][t] = p;
        }
        let (t1, t2) = if plan.wrist {
            wrist::inverse(target.alpha_rad, target.beta_rad)
        } else {
            (0.0, 0.0)
        };
        self.theta_rad[0][t] = t1;
        self.theta_rad[1][t] = t2;
        self.alpha_beta_rad[0][t] = target.alpha_rad;
        self.alpha_beta_rad[1][t] = target.beta_rad;
    }
}

impl Aim for Aims {
    #[inline(always)]
    fn q_mm(&self, t: usize) -> [f64; 3] {
        [self.q_mm[0][t], self.q_mm[1][t], self.q_mm[2][t]]
    }
    #[inline(always)]
    fn p_mm(&self, t: usize) -> [f64; 3] {
        [self.p_mm[0][t], self.p_mm[1][t], self.p_mm[2][t]]
    }
    #[inline(always)]
    fn theta_rad(&self, t: usize) -> (f64, f64) {
        (self.theta_rad[0][t], self.theta_rad[1][t])
    }
    #[inline(always)]
    fn alpha_beta_rad(&self, t: usize) -> (f64, f64) {
        (self.alpha_beta_rad[0][t], self.alpha_beta_rad[1][t])
    }
}
