//! What a study whose platform's pose is solved (a `six_rod` study, or a
//! parallelogram on leaning rails) compiles to beyond its sources: the
//! nominal robot on six rods, the nominal rails and joints, and the probe's
//! offset. The pose model's kernels are `crate::mc::pose`.

use crate::kinematics::rail::{Lean, RailFrame};
use crate::kinematics::six_rod::{Joints, Pairs, SixRod};
use crate::kinematics::{CHAINS, Robot};
use crate::mc::sources::{Source, quantity};
use crate::study::{Model, Study};

/// What a plan holds of a study that takes the pose model.
#[derive(Clone, Debug, PartialEq)]
pub struct PosePlan {
    pub model: Model,
    /// The nominal robot on six rods: the pairs' spacing, no errors, no
    /// lean (for a parallelogram, spacing 0: it is not read).
    pub nominal: SixRod,
    /// A calibrated study's probe tip from the reference point, platform frame, mm.
    pub probe_offset_mm: [f64; 3],
    /// The nominal rails and platform joints, and whether any source moves
    /// a rail (its angle, lean or tower) or turns the joints (a tower): the
    /// trials then build their own.
    rails: [RailFrame; CHAINS],
    joints: Joints,
    rails_move: bool,
    joints_turn: bool,
}

impl PosePlan {
    /// The pose plan of `study` with the plan's `sources`: `Some` for a
    /// `six_rod` study, and for a parallelogram one where any source
    /// leans a rail; `None` for a parallelogram on vertical rails (the
    /// plain or calibrated model, unchanged).
    pub fn new(study: &Study, sources: &[Source]) -> Option<PosePlan> {
        let model = study.geometry.model();
        let leans = sources.iter().any(|s| s.param.is_lean());
        if model == Model::Parallelogram && !leans {
            return None;
        }
        let nominal = SixRod {
            robot: Robot::nominal(&study.geometry),
            leans: [Lean::default(); CHAINS],
            pairs: Pairs {
                spacing_mm: study.geometry.rod_spacing_mm.unwrap_or([0.0; CHAINS]),
                ..Pairs::default()
            },
        };
        let moves = |range: std::ops::Range<usize>| {
            sources
                .iter()
                .any(|s| s.quantities.iter().any(|q| range.contains(q)))
        };
        use quantity::*;
        let joints_turn = moves(TOWER_ANGLE..TOWER_ANGLE + CHAINS);
        let rails_move = joints_turn
            || moves(RAIL_ANGLE..RAIL_ANGLE + CHAINS)
            || moves(LEAN_RADIAL..LEAN_TANGENTIAL + CHAINS);
        Some(PosePlan {
            model,
            rails: nominal.rails(),
            joints: nominal.joints(),
            nominal,
            probe_offset_mm: study.calibrated().map_or([0.0; 3], |c| c.probe_offset()),
            rails_move,
            joints_turn,
        })
    }

    /// The nominal rails and joints when no source moves a rail or turns
    /// the joints (every trial's are then these).
    #[inline(always)]
    pub fn fixed_frames(&self) -> Option<(&[RailFrame; CHAINS], &Joints)> {
        (!self.rails_move && !self.joints_turn).then_some((&self.rails, &self.joints))
    }

    /// The rails and joints of `machine`, one of this plan's: the nominal
    /// ones unless a source moves them.
    #[inline(always)]
    pub fn frames(&self, machine: &SixRod) -> ([RailFrame; CHAINS], Joints) {
        let rails = if self.rails_move {
            machine.rails()
        } else {
            self.rails
        };
        let joints = if self.joints_turn {
            machine.joints()
        } else {
            self.joints
        };
        (rails, joints)
    }
}
