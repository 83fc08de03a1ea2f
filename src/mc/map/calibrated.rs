//! The map of a calibrated study: each robot's targets, calibrated and
//! uncalibrated, binned into the cells of their positions.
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
//! While running, the map is *wide* ([`WorkspaceMap::empty`]): its rows
//! are the study's responses calibrated, then uncalibrated. What is
//! published is [`shown`]: the calibrated map, with the uncalibrated one
//! beside it.

use std::borrow::Cow;

use super::WorkspaceMap;
use super::run::{BlockCells, CellCounts, MapJob};
use crate::mc::calibrated::robot::{self, Work};
use crate::mc::calibrated::robots_of;
use crate::mc::kernel::Count;
use crate::mc::schedule::Block;
use crate::mc::stats::{BINS, slot};
use crate::mc::table::Layout;
use crate::mc::uncertainty::{BatchSums, FixedPoint};

use super::Robots;

/// [`shown`] of a map given away: a plain map is returned as it is.
pub(super) fn into_shown(map: WorkspaceMap) -> WorkspaceMap {
    match shown(&map) {
        Cow::Borrowed(_) => map,
        Cow::Owned(split) => split,
    }
}

/// The map as published: a plain map as it is; a wide one split into the
/// calibrated map with the uncalibrated one in
/// [`WorkspaceMap::uncalibrated`].
pub(super) fn shown(map: &WorkspaceMap) -> Cow<'_, WorkspaceMap> {
    if map.robots.is_none() {
        return Cow::Borrowed(map);
    }
    let r = map.responses.len() / 2;
    let side = |s: usize, robots: Robots| {
        let rows = s * r..(s + 1) * r;
        let cells = map.grid.cells();
        let mut moments = Vec::with_capacity(cells * r);
        let mut counts = Vec::with_capacity(cells * r * Layout::HISTOGRAM);
        for c in 0..cells {
            let wide = c * 2 * r;
            moments.extend_from_slice(&map.moments[wide + rows.start..wide + rows.end]);
            counts.extend_from_slice(
                &map.counts[(wide + rows.start) * Layout::HISTOGRAM
                    ..(wide + rows.end) * Layout::HISTOGRAM],
            );
        }
        WorkspaceMap {
            batches: map.batches.select(rows.clone()),
            responses: map.responses[rows.clone()].to_vec(),
            ranges: map.ranges[rows].to_vec(),
            moments,
            counts,
            robots: Some(robots),
            uncalibrated: None,
            ..map.clone_header()
        }
    };
    let mut calibrated = side(0, Robots::Calibrated);
    calibrated.uncalibrated = Some(Box::new(side(1, Robots::Uncalibrated)));
    Cow::Owned(calibrated)
}

impl WorkspaceMap {
    /// Everything but the cells' statistics (left empty).
    fn clone_header(&self) -> WorkspaceMap {
        WorkspaceMap {
            config: self.config,
            grid: self.grid,
            responses: Vec::new(),
            ranges: Vec::new(),
            moments: Vec::new(),
            counts: Vec::new(),
            infeasible: self.infeasible.clone(),
            batches: BatchSums::default(),
            samples_per_position: self.samples_per_position,
            robots: self.robots,
            uncalibrated: None,
            state: self.state,
            round: self.round,
            rounds: self.rounds,
            samples_done: self.samples_done,
            samples_total: self.samples_total,
            elapsed: self.elapsed,
            threads: self.threads,
        }
    }
}

/// The robots of `block` in the mapped configuration, every target into
/// its cell (`counts`: this thread's; `ranges`: the wide map's rows).
pub(super) fn block<C: Count>(
    job: &MapJob<'_>,
    block: &Block,
    ranges: &[(f64, f64)],
    counts: &mut CellCounts<C>,
    slots: &mut [u32],
) -> BlockCells {
    let mut out = BlockCells::new(job.rows.len());
    let plan = job.plan;
    let Some(cal) = plan.calibration.as_deref() else {
        return out;
    };
    let rows = &job.rows[..];
    let inv: Vec<f64> = ranges
        .iter()
        .map(|&(lo, hi)| BINS as f64 / (hi - lo))
        .collect();
    let fixed: Vec<FixedPoint> = ranges.iter().map(|&r| FixedPoint::of(r)).collect();
    let mut work = Work::new(plan, cal, plan.samples as usize);
    robot::visit(
        plan,
        cal,
        block.rep,
        robots_of(plan, block),
        plan.samples,
        job.config..job.config + 1,
        &mut work,
        |_, robot, work, outcome| {
            out.samples += u64::from(plan.samples);
            let stride = work.tx.len();
            for t in 0..work.n {
                let cell = job.grid.locate([work.tx[t], work.ty[t], work.tz[t]]);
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
