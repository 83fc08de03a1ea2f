//! Adaptive stopping (`[monte_carlo] until`, GUM Supplement 1 §7.9): after
//! each round, the watched statistic's 95 % half-width, 2u with u its Monte
//! Carlo standard uncertainty ([`crate::mc::uncertainty`]), is compared
//! with the tolerance in every configuration; the run stops after the first
//! round at which all are within it. The decision reads only merged rounds,
//! so it is the same for any thread count.

use crate::mc::{Snapshot, StatsTable};
use crate::study::{Response, Statistic, Study};

/// The coverage factor of the half-width (GUM S1 7.9.4: two standard
/// deviations).
pub const COVERAGE: f64 = 2.0;

/// Where the watched statistic is, after a round.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UntilStatus {
    pub response: Response,
    pub statistic: Statistic,
    /// The largest half-width over the configurations (infinite while some
    /// uncertainty is unknown), in the response's unit.
    pub half_width: f64,
    /// The configuration with it.
    pub config: usize,
    pub tolerance: f64,
    /// Every configuration's half-width is within the tolerance.
    pub reached: bool,
}

/// The status of `study`'s `until` on `table`; `None` without one.
pub fn status(study: &Study, table: &StatsTable) -> Option<UntilStatus> {
    let until = study.monte_carlo.until.as_ref()?;
    let tolerance = until.tolerance()?;
    let ri = table.response_index(until.response)?;
    let mut worst = (f64::NEG_INFINITY, 0);
    for c in 0..table.configs {
        let u = table.summary(c, ri).u_of(until.statistic);
        let half = if u.is_finite() {
            COVERAGE * u
        } else {
            f64::INFINITY
        };
        if half > worst.0 {
            worst = (half, c);
        }
    }
    Some(UntilStatus {
        response: until.response,
        statistic: until.statistic,
        half_width: worst.0,
        config: worst.1,
        tolerance,
        reached: worst.0 <= tolerance,
    })
}

/// The study whose run draws exactly the trials `snapshot` holds: the
/// first `positions_done` positions of the schedule (robots in a calibrated
/// study, whose schedule is robot-major; targets otherwise), each with all
/// its trials, and no `until`. Streams are keyed by position, so its map
/// pools back to the snapshot's statistics. With every position done, it is
/// the study without `until`.
pub fn stopped_study(snapshot: &Snapshot) -> Study {
    let mut study = (*snapshot.study).clone();
    study.monte_carlo.until = None;
    let done = snapshot.clusters_done;
    if done > 0 && done < schedule_positions(&study) {
        if study.calibrated().is_some() {
            study.monte_carlo.samples = done;
        } else {
            study.monte_carlo.positions = done;
        }
    }
    study
}

/// The positions of `study`'s schedule per replicate: its robots in a
/// calibrated study, else its targets.
pub fn schedule_positions(study: &Study) -> u32 {
    if study.calibrated().is_some() {
        study.monte_carlo.samples
    } else {
        study.monte_carlo.positions
    }
}
