//! The map block of a calibrated study: each robot's targets, calibrated
//! and uncalibrated, binned into the cells of their positions.
//!
//! A block evaluates the same robots as in the run (`robots_of`), for the
//! one configuration mapped, with the run's robot visit, so the robots,
//! their fits and their targets are the run's. A robot's targets are
//! spread over the cylinder, so they are binned target by target. What is
//! left out follows the run's accumulation: every target of a robot whose
//! fit did not converge, and a target that is infeasible or has a value
//! that is not finite; each is counted infeasible in its own cell. Values
//! are pushed one at a time into their cell (the run merges chunks of 256,
//! so pooled moments agree to rounding); histogram slots are the run's
//! ([`slot`] on the same ranges), so the counts pool back exactly.
//!
//! While running, the map is *wide*: its rows are the study's responses
//! calibrated, then uncalibrated ([`crate::mc::map::wide`] splits it for
//! publishing).

use crate::mc::calibrated::robot::{self, Work, robots_of};
use crate::mc::cells::{BlockCells, CellCounts, Mapping};
use crate::mc::kernel::Count;
use crate::mc::plan::calibrated::CalibratedPlan;
use crate::mc::schedule::Block;
use crate::mc::stats::{BINS, slot};
use crate::mc::table::Layout;
use crate::mc::uncertainty::FixedPoint;

/// The robots of `block` in the mapped configuration, every target into
/// its cell (`counts`: this thread's; `ranges`: the wide map's rows).
pub(crate) fn block<C: Count>(
    cal: &CalibratedPlan,
    map: &Mapping<'_>,
    block: &Block,
    ranges: &[(f64, f64)],
    counts: &mut CellCounts<C>,
    work: &mut Work,
    slots: &mut [u32],
) -> BlockCells {
    let plan = map.plan;
    let rows = map.rows;
    let mut out = BlockCells::new(rows.len());
    let inv: Vec<f64> = ranges
        .iter()
        .map(|&(lo, hi)| BINS as f64 / (hi - lo))
        .collect();
    let fixed: Vec<FixedPoint> = ranges.iter().map(|&r| FixedPoint::of(r)).collect();
    let targets = plan.trials_per_cluster;
    robot::visit(
        plan,
        cal,
        block.rep,
        robots_of(plan, block),
        targets,
        map.config..map.config + 1,
        work,
        |_, robot, work, outcome| {
            out.trials += u64::from(targets);
            let stride = work.tx.len();
            for t in 0..work.n {
                let cell = map.grid.locate([work.tx[t], work.ty[t], work.tz[t]]);
                let e = out.entry(slots, cell);
                let used = outcome.converged
                    && work.ok[t]
                    && rows
                        .iter()
                        .all(|&row| work.out[row * stride + t].is_finite());
                if !used {
                    *e.infeasible += 1;
                    continue;
                }
                let (c, mut batch) = counts.of(cell, robot);
                for (ri, &row) in rows.iter().enumerate() {
                    let x = work.out[row * stride + t];
                    e.moments[ri].push(x);
                    let k = ri * Layout::HISTOGRAM + slot(x, ranges[ri].0, inv[ri]);
                    c[k].bump();
                    batch.add_value(ri, x, fixed[ri]);
                }
                batch.count(1);
            }
        },
    );
    out.clear(slots);
    out
}
