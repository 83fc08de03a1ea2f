//! A rigid platform hung on six rods: two per chain (docs/six-rod.md).
//!
//! Chain i has a pair of rods, a and b. With r̂, t̂ the rail's radial and
//! tangential directions ([`super::rail`]): rod **a** is the one on the +t̂
//! side of the pair (towards increasing rail angle, counter-clockwise seen
//! from above), rod b the one on the −t̂ side. At the carriage the pair's
//! joints are at C_i(q) ± (d_i + δc_i)/2·w_i (w_i the carriage's cross axis,
//! t̂_i on a vertical rail), at the platform at b_i ± (d_i + δp_i)/2·t̂_i
//! in the platform frame, with b_i = Rp_i·r̂(ψ_i) the pair's centre (ψ_i the
//! joint angle). The rods are l_i ± m_i/2 long: `rod_mismatch` m_i is rod
//! a minus rod b and the pair's mean stays `link_length` l_i. A positive
//! `carriage_spacing` δc_i or `platform_spacing` δp_i widens that end.
//!
//! The platform's pose is its reference point P (the tool-centre point of
//! the parallelogram model) and its rotation R: rod k of chain i from
//! carriage joint A_ik to platform joint P + R·b_ik has length l_ik,
//!
//!   |P + R·b_ik − A_ik| = l_ik,   i = 1..3, k = a, b   (six equations)
//!
//! solved by [`solve::solve`]. When both rods of every pair are equal and
//! both ends equally spaced (and the carriage cross axes are the platform's
//! pair axes), every pair is a parallelogram: R = I and P is the
//! parallelogram model's solution, the start of the solve.

pub mod fast;
pub mod solve;

use super::Robot;
use super::delta::intersect_spheres;
use super::rail::{Lean, RailFrame};
use super::real::Real;
use super::rotation::{self, Mat3};
use crate::kinematics::CHAINS;

/// Rods of the platform: a and b of each chain.
pub const RODS: usize = 2 * CHAINS;

/// The index of rod a of chain i is `2i`, of rod b `2i + 1`; this is the
/// side of each (+1 for a, −1 for b).
pub const SIDE: [f64; 2] = [1.0, -1.0];

/// The pairs of rods of a six-rod robot, mm: nominal spacing and the errors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pairs {
    /// d_i: nominal centre-to-centre distance of the two rods of pair i, at
    /// the carriage and at the platform.
    pub spacing_mm: [f64; CHAINS],
    /// m_i: rod a minus rod b.
    pub mismatch_mm: [f64; CHAINS],
    /// δc_i: error of the spacing at the carriage.
    pub carriage_spacing_mm: [f64; CHAINS],
    /// δp_i: error of the spacing at the platform.
    pub platform_spacing_mm: [f64; CHAINS],
}

/// A six-rod robot (nominal or as built): the chains' geometry (the
/// `link_mm` of each chain is the mean of its pair), the rails' leans and
/// the pairs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SixRod {
    pub robot: Robot,
    pub leans: [Lean; CHAINS],
    pub pairs: Pairs,
}

/// The six rods at one set of carriage travels: each rod's carriage joint
/// (world frame), platform joint (platform frame, about P) and length, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rods {
    pub carriage: [[f64; 3]; RODS],
    pub platform: [[f64; 3]; RODS],
    pub length: [f64; RODS],
}

/// A pose of the platform: its reference point P (mm) and rotation R.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub p_mm: [f64; 3],
    pub r: Mat3,
}

/// What the responses need of a pose's rotation R, its divisions and
/// square roots: the ratios whose arctangents are the roll, pitch, twist
/// (`rotation::angles`) and tilt, and 1 − n_z of the normal n = R·ẑ
/// without cancellation; on any [`Real`] (one pose per lane, the same
/// operations and bits as on f64).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RatiosOf<T> {
    /// −R₁₂/R₂₂.
    pub roll: T,
    /// R₀₂/√(R₀₀² + R₀₁²).
    pub pitch: T,
    /// −R₀₁/R₀₀.
    pub twist: T,
    /// √(R₀₂² + R₁₂²)/R₂₂.
    pub tilt: T,
    /// (R₀₂² + R₁₂²)/(1 + R₂₂).
    pub one_minus_nz: T,
}

/// One pose's ratios.
pub type Ratios = RatiosOf<f64>;

impl<T: Real> RatiosOf<T> {
    /// The ratios of the rotation `r` (rows first).
    #[inline(always)]
    pub fn of(r: &[[T; 3]; 3]) -> RatiosOf<T> {
        let lateral2 = r[0][2] * r[0][2] + r[1][2] * r[1][2];
        RatiosOf {
            roll: -r[1][2] / r[2][2],
            pitch: r[0][2] / (r[0][0] * r[0][0] + r[0][1] * r[0][1]).sqrt(),
            twist: -r[0][1] / r[0][0],
            tilt: lateral2.sqrt() / r[2][2],
            one_minus_nz: lateral2 / (T::splat(1.0) + r[2][2]),
        }
    }
}

/// The fast solve's pose of one trial, its ratios, and whether the pose
/// is accepted ([`fast::solve`]; an unaccepted one is to be solved again).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    pub pose: Pose,
    pub ratios: Ratios,
    pub ok: bool,
}

impl Solved {
    /// No pose (not accepted): a trial the fast solve does not take.
    pub const REFUSED: Solved = Solved {
        pose: Pose {
            p_mm: [0.0; 3],
            r: [[0.0; 3]; 3],
        },
        ratios: RatiosOf {
            roll: 0.0,
            pitch: 0.0,
            twist: 0.0,
            tilt: 0.0,
            one_minus_nz: 0.0,
        },
        ok: false,
    };

    /// [`fast::solve`] of `pairs`, with the pose's ratios.
    #[inline(always)]
    pub fn of(pairs: &[fast::Pair; CHAINS]) -> Solved {
        let (pose, ok) = fast::solve(pairs);
        Solved {
            pose,
            ratios: Ratios::of(&pose.r),
            ok,
        }
    }

    /// The pose and its ratios where accepted.
    #[inline(always)]
    pub fn accepted(self) -> Option<(Pose, Ratios)> {
        self.ok.then_some((self.pose, self.ratios))
    }
}

/// (sin ψ_i, cos ψ_i) of each chain's platform joint angle.
pub type Joints = [(f64, f64); CHAINS];

impl SixRod {
    /// The rails of the robot, each leaning by its lean.
    pub fn rails(&self) -> [RailFrame; CHAINS] {
        std::array::from_fn(|i| RailFrame::new(self.robot.rail_angle_rad[i], self.leans[i]))
    }

    /// The directions of the platform's joints.
    pub fn joints(&self) -> Joints {
        self.robot.joint_angle_rad.map(f64::sin_cos)
    }

    /// The rods when the carriages have travelled `q_mm`.
    pub fn rods(&self, q_mm: [f64; CHAINS]) -> Rods {
        self.rods_on(&self.rails(), &self.joints(), q_mm)
    }

    /// [`SixRod::rods`] with the rails and joints already built.
    pub fn rods_on(
        &self,
        rails: &[RailFrame; CHAINS],
        joints: &Joints,
        q_mm: [f64; CHAINS],
    ) -> Rods {
        let mut rods = Rods {
            carriage: [[0.0; 3]; RODS],
            platform: [[0.0; 3]; RODS],
            length: [0.0; RODS],
        };
        let pairs = self.pairs_on(rails, joints, q_mm);
        for (i, pair) in pairs.iter().enumerate() {
            for (k, side) in SIDE.iter().enumerate() {
                let rod = 2 * i + k;
                let (c, hc) = (pair.carriage, pair.carriage_half);
                rods.carriage[rod] = [
                    c[0] + side * hc[0],
                    c[1] + side * hc[1],
                    c[2] + side * hc[2],
                ];
                let (b, hp) = (pair.joint, pair.joint_half);
                rods.platform[rod] = [b[0] + side * hp[0], b[1] + side * hp[1], 0.0];
                rods.length[rod] = pair.length + side * 0.5 * pair.mismatch;
            }
        }
        rods
    }

    /// The three pairs (centres, half-spacing vectors, mean rods and
    /// mismatches) when the carriages have travelled `q_mm`.
    #[inline(always)]
    pub fn pairs_on(
        &self,
        rails: &[RailFrame; CHAINS],
        joints: &Joints,
        q_mm: [f64; CHAINS],
    ) -> [fast::Pair; CHAINS] {
        self.pairs_on_of(rails, joints, q_mm)
    }

    /// [`SixRod::pairs_on`] at travels on any [`Real`] (one set per lane):
    /// the same operations.
    #[inline(always)]
    pub fn pairs_on_of<T: Real>(
        &self,
        rails: &[RailFrame; CHAINS],
        joints: &Joints,
        q_mm: [T; CHAINS],
    ) -> [fast::PairOf<T>; CHAINS] {
        let mut out = [self.pair_on(rails, joints, q_mm, 0); CHAINS];
        out[1] = self.pair_on(rails, joints, q_mm, 1);
        out[2] = self.pair_on(rails, joints, q_mm, 2);
        out
    }

    /// Pair `i` of [`SixRod::pairs_on_of`] (no closures or iterators: on a
    /// vector of lanes, everything is inlined into the caller).
    #[inline(always)]
    fn pair_on<T: Real>(
        &self,
        rails: &[RailFrame; CHAINS],
        joints: &Joints,
        q_mm: [T; CHAINS],
        i: usize,
    ) -> fast::PairOf<T> {
        let (r, p, c) = (&self.robot, &self.pairs, T::splat);
        let rail = &rails[i];
        let (sj, cj) = joints[i];
        let half_c = 0.5 * (p.spacing_mm[i] + p.carriage_spacing_mm[i]);
        let half_p = 0.5 * (p.spacing_mm[i] + p.platform_spacing_mm[i]);
        let w = rail.cross;
        fast::PairOf {
            carriage: rail.carriage_of(c(r.rail_radius_mm[i]), q_mm[i]),
            carriage_half: [c(half_c * w[0]), c(half_c * w[1]), c(half_c * w[2])],
            joint: [
                c(r.platform_radius_mm[i] * cj),
                c(r.platform_radius_mm[i] * sj),
            ],
            joint_half: [c(-half_p * sj), c(half_p * cj)],
            length: c(r.link_mm[i]),
            mismatch: c(p.mismatch_mm[i]),
        }
    }

    /// The pose at carriage travels `q_mm` by Newton's method
    /// ([`solve::solve`]), or `None` when the rods have no solution, the
    /// solve does not converge, or a rod does not rise from its carriage
    /// to the platform.
    pub fn pose(&self, q_mm: [f64; CHAINS]) -> Option<Pose> {
        let (rails, joints) = (self.rails(), self.joints());
        let start = forward_on_rails(&self.robot, &rails, &joints, q_mm)?;
        let rods = self.rods_on(&rails, &joints, q_mm);
        solve::solve(&rods, start).map(|s| s.pose)
    }

    /// The same pose by the Monte Carlo's fast solve ([`fast::solve`]),
    /// and by Newton's method where that does not accept its pose.
    #[inline(always)]
    pub fn pose_fast(
        &self,
        rails: &[RailFrame; CHAINS],
        joints: &Joints,
        q_mm: [f64; CHAINS],
    ) -> Option<Pose> {
        let (pose, ok) = fast::solve(&self.pairs_on(rails, joints, q_mm));
        if ok {
            return Some(pose);
        }
        self.pose_newton(rails, joints, q_mm)
    }

    /// The pose by Newton's method from the parallelogram's solution on
    /// the rails (where the fast solve does not accept its pose).
    #[inline(always)]
    pub fn pose_newton(
        &self,
        rails: &[RailFrame; CHAINS],
        joints: &Joints,
        q_mm: [f64; CHAINS],
    ) -> Option<Pose> {
        let start = forward_on_rails(&self.robot, rails, joints, q_mm)?;
        solve::solve(&self.rods_on(rails, joints, q_mm), start).map(|s| s.pose)
    }
}

/// The parallelogram model on leaning rails: each chain one link l_i from
/// the carriage centre C_i(q_i) to the platform joint, the platform not
/// rotating, so P lies on the sphere of radius l_i about C_i(q_i) − b_i.
/// The root above the carriages, or `None`.
#[inline(always)]
pub fn forward_on_rails(
    robot: &Robot,
    rails: &[RailFrame; CHAINS],
    joints: &Joints,
    q_mm: [f64; CHAINS],
) -> Option<[f64; 3]> {
    let c: [[f64; 3]; CHAINS] = std::array::from_fn(|i| {
        let carriage = rails[i].carriage(robot.rail_radius_mm[i], q_mm[i]);
        let (sj, cj) = joints[i];
        [
            carriage[0] - robot.platform_radius_mm[i] * cj,
            carriage[1] - robot.platform_radius_mm[i] * sj,
            carriage[2],
        ]
    });
    let p = intersect_spheres(c, robot.link_mm)?;
    c.iter().all(|ci| p[2] > ci[2]).then_some(p)
}

impl Pose {
    /// The platform joint of `rod` in the world frame, P + R·b.
    pub fn joint(&self, rods: &Rods, rod: usize) -> [f64; 3] {
        let b = rotation::apply(&self.r, rods.platform[rod]);
        [
            self.p_mm[0] + b[0],
            self.p_mm[1] + b[1],
            self.p_mm[2] + b[2],
        ]
    }

    /// |joint − carriage| − length of every rod, mm.
    pub fn residuals_mm(&self, rods: &Rods) -> [f64; RODS] {
        std::array::from_fn(|k| {
            let j = self.joint(rods, k);
            let a = rods.carriage[k];
            let d = [j[0] - a[0], j[1] - a[1], j[2] - a[2]];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - rods.length[k]
        })
    }
}

#[cfg(test)]
pub(crate) mod tests;
