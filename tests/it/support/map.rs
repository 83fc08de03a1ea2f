//! What the map's tests share: a map's cells pooled against the run's
//! statistics of its configuration, and the study whose calibration fits
//! do not all converge.
//!
//! Included by `tests/it/map.rs`, `tests/it/map_calibrated.rs` and
//! `tests/it/calibration.rs` with `mod support;`; each uses part of it.

#![allow(dead_code)]

use deltatol::calibration::Method;
use deltatol::calibration::probe::Pattern;
use deltatol::mc::StatsTable;
use deltatol::mc::map::WorkspaceMap;
use deltatol::mc::stats::Moments;
use deltatol::study::{CalibrationSettings, Distribution, Param, Study, Tolerance};

/// Equal to 1e-9 of the larger.
pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300)
}

/// Every response of `map` pooled over its cells is `table`'s
/// configuration `config`: n, min, max, p95 and the histogram exactly, the
/// moments to 1e-9, the uncertainties to `u_relative` of the run's; and
/// the infeasible trials add up.
pub fn pools_back(
    map: &WorkspaceMap,
    table: &StatsTable,
    config: usize,
    u_relative: f64,
    what: &str,
) {
    let cells = map.grid.cells();
    assert_eq!(map.responses, table.responses, "{what}");
    let sums = map.summaries();
    for r in 0..map.responses.len() {
        let mut pooled = Moments::default();
        for c in 0..cells {
            pooled.merge(&map.moments[c * map.responses.len() + r]);
        }
        let want = table.moments_pooled(config, r);
        let what = format!("{what}, response {}", map.responses[r]);
        assert!(pooled.n > 0, "{what}");
        assert_eq!(pooled.n, want.n, "{what}");
        assert_eq!((pooled.min, pooled.max), (want.min, want.max), "{what}");
        assert!(close(pooled.mean, want.mean), "{what}: mean");
        assert!(close(pooled.std(), want.std()), "{what}: std");
        assert!(close(pooled.rms(), want.rms()), "{what}: rms");
        // the same histogram ranges, the same counts
        let h = map.histogram_of(0..cells, r);
        let t = table.histogram(config, r);
        assert_eq!((h.lo, h.hi), (t.lo, t.hi), "{what}: ranges");
        assert_eq!(
            (&h.bins, h.under, h.over),
            (&t.bins, t.under, t.over),
            "{what}: counts"
        );
        let run = table.summary(config, r);
        assert_eq!(sums.overall[r].p95, run.p95, "{what}");
        // the cells' batch sums pool back to the run's
        let u = sums.overall[r].u;
        for (a, b) in [
            (u.mean, run.u.mean),
            (u.std, run.u.std),
            (u.rms, run.u.rms),
            (u.p95, run.u.p95),
        ] {
            assert!(
                a > 0.0 && (a - b).abs() <= u_relative * b.abs(),
                "{what}: u {a} vs {b}"
            );
        }
    }
    assert_eq!(
        map.infeasible.iter().sum::<u64>(),
        table.infeasible_config(config),
        "{what}: infeasible"
    );
}

/// A calibrated study of `robots` robots × `targets` targets whose fits do
/// not all converge: errors far beyond any assembly (endstops ±10.7 mm,
/// towers ±5°, bed ±5°) and a pattern that tells the parameters apart
/// badly (condition number ~9300), so the chord steps on the nominal
/// Jacobian do not all converge within their 50 steps. No probe noise.
pub fn unconverged_study(robots: u32, targets: u32) -> Study {
    let tolerance = |param, half_width| Tolerance {
        param,
        half_width,
        distribution: Distribution::Uniform,
    };
    let mut s = Study {
        name: "calibration".into(),
        tolerances: vec![
            tolerance(Param::LinkLength(None), 10.7),
            tolerance(Param::LinkLength(Some(0)), 0.05),
            tolerance(Param::RailRadius(None), 6.2),
            tolerance(Param::Endstop(None), 10.7),
            tolerance(Param::TowerAngle(0), 5.0),
            tolerance(Param::TowerAngle(1), 5.0),
            tolerance(Param::BedTilt(None), 5.0),
        ],
        calibration: Some(CalibrationSettings {
            method: Method::Full9,
            probe_noise_mm: 0.0,
            pattern: Pattern::Points(vec![
                [0.0, 0.0],
                [80.0, 0.0],
                [-40.0, 69.0],
                [-40.0, -69.0],
                [40.0, 0.0],
                [-20.0, 34.0],
                [-20.0, -34.0],
                [0.0, 80.0],
                [10.0, 10.0],
            ]),
            ..CalibrationSettings::default()
        }),
        ..Study::default()
    };
    s.monte_carlo.samples = robots;
    s.monte_carlo.positions = targets;
    s
}
