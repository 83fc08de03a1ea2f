//! The histogram ranges of a calibrated study: the uncalibrated pilot's
//! rule (the extremes of a few trials, widened) over the first robots of
//! replicate 0, with fewer targets each, for every row of the table.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::robot::{self, Outcome, Work};
use crate::mc::pilot::{Extremes, widen};
use crate::mc::plan::Plan;
use crate::mc::plan::calibrated::{CalibratedPlan, SIDE};

/// Robots of the pilot (replicate 0).
const PILOT_ROBOTS: u32 = 8;
/// Targets per pilot robot.
const PILOT_TARGETS: u32 = 32;

/// Per `[config][row]` histogram ranges, the pilot shared by the current
/// rayon pool's threads robot by robot; `None` if `cancel` is set before
/// every robot is taken. Min and max do not depend on the order, so the
/// ranges are the same bits however the pilot is shared.
pub(crate) fn pilot_ranges(
    plan: &Plan,
    cal: &CalibratedPlan,
    threads: usize,
    cancel: &AtomicBool,
) -> Option<Vec<(f64, f64)>> {
    let rows = cal.rows.count();
    let len = plan.configs * rows;
    let robots = plan.clusters.min(PILOT_ROBOTS);
    let targets = plan.trials_per_cluster.min(PILOT_TARGETS);
    let piece = |r: u32| -> Extremes {
        let mut work = Work::new(plan, cal, targets as usize);
        let mut all = Extremes::none(len);
        robot::visit(
            plan,
            cal,
            0,
            r..r + 1,
            targets,
            0..plan.configs,
            &mut work,
            |config, _, work, outcome| extremes(cal, work, outcome, config, &mut all),
        );
        all
    };
    let all = if threads > 1 {
        (0..robots)
            .into_par_iter()
            .with_max_len(1)
            .map(|r| (!cancel.load(Ordering::Relaxed)).then(|| piece(r)))
            .reduce(|| Some(Extremes::none(len)), |a, b| Some(a?.absorb(&b?)))?
    } else {
        let mut all = Extremes::none(len);
        for r in 0..robots {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            all = all.absorb(&piece(r));
        }
        all
    };
    Some(widen(&all))
}

/// Takes one robot's values into the extremes of its configuration.
fn extremes(
    cal: &CalibratedPlan,
    work: &Work,
    outcome: &Outcome,
    config: usize,
    all: &mut Extremes,
) {
    let rows = cal.rows;
    let at = config * rows.count();
    let mut take = |row: usize, x: f64| {
        if x.is_finite() {
            let i = at + row;
            all.lo[i] = all.lo[i].min(x);
            all.hi[i] = all.hi[i].max(x);
        }
    };
    take(rows.iterations(), outcome.iterations as f64);
    if !outcome.converged {
        return;
    }
    take(rows.residual(), outcome.residual_um);
    for k in 0..rows.params {
        take(rows.parameter(k), outcome.errors[k]);
    }
    for (ri, &row) in cal.out_rows.iter().enumerate() {
        let values = work.row(row / SIDE, row % SIDE);
        for (x, ok) in values.iter().zip(&work.ok) {
            if *ok {
                take(ri, *x);
            }
        }
    }
}
