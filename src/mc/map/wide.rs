//! A calibrated study's map while it runs is *wide*: its rows are the
//! study's responses calibrated, then uncalibrated. What is published is
//! [`shown`]: the calibrated map, with the uncalibrated one beside it
//! ([`WorkspaceMap::uncalibrated`]), so a view shows whichever its panes
//! show.

use std::borrow::Cow;

use super::{Robots, WorkspaceMap};
use crate::mc::table::Layout;
use crate::mc::uncertainty::BatchSums;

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
            trials_per_position: self.trials_per_position,
            robots: self.robots,
            uncalibrated: None,
            state: self.state,
            round: self.round,
            rounds: self.rounds,
            trials_done: self.trials_done,
            trials_total: self.trials_total,
            elapsed: self.elapsed,
            threads: self.threads,
        }
    }
}
