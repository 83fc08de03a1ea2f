//! Whether two studies can be paired, and which sources they share.
//!
//! The pairing needs the same targets and the same unit draws: the same
//! seed, working volume and Monte Carlo sizes, common random numbers on both
//! sides (without them the draws are keyed per configuration), and the same
//! kind of batch (positions, or robots in a calibrated study). Sources are
//! keyed by parameter, so the parameters toleranced on both sides stay
//! paired and the others are independent draws.

use crate::mc::plan::Plan;
use crate::study::{Param, Study};

/// Why two studies cannot be paired.
#[derive(Clone, Debug, PartialEq)]
pub struct Unpaired {
    /// The setting that differs (a preset key, or `calibration`).
    pub key: &'static str,
    pub a: String,
    pub b: String,
}

impl std::fmt::Display for Unpaired {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}` is {} in A and {} in B", self.key, self.a, self.b)
    }
}

/// How the two sides are paired: the parameters with a random source on
/// both sides (paired draws) and on one side only (independent).
#[derive(Clone, Debug, PartialEq)]
pub struct Pairing {
    pub shared: Vec<Param>,
    pub only_a: Vec<Param>,
    pub only_b: Vec<Param>,
}

impl Pairing {
    /// Shared sources over all sources of either side (1 when neither has
    /// any: the targets alone are paired).
    pub fn shared_fraction(&self) -> f64 {
        let all = self.shared.len() + self.only_a.len() + self.only_b.len();
        if all == 0 {
            1.0
        } else {
            self.shared.len() as f64 / all as f64
        }
    }
}

/// The first setting that keeps `a` and `b` from being paired, if any.
pub fn unpaired(a: &Study, b: &Study) -> Option<Unpaired> {
    let differ =
        |key: &'static str, x: String, y: String| (x != y).then_some(Unpaired { key, a: x, b: y });
    let (ma, mb) = (&a.monte_carlo, &b.monte_carlo);
    let (wa, wb) = (&a.workspace, &b.workspace);
    let on_off = |crn: bool| if crn { "on" } else { "off" }.to_string();
    let kind = |s: &Study| {
        if s.calibrated().is_some() {
            "calibrated (robots in batches)".to_string()
        } else {
            "uncalibrated (positions in batches)".to_string()
        }
    };
    differ("monte_carlo.seed", ma.seed.to_string(), mb.seed.to_string())
        .or_else(|| {
            differ(
                "workspace.radius",
                wa.radius_mm.to_string(),
                wb.radius_mm.to_string(),
            )
        })
        .or_else(|| {
            differ(
                "workspace.z_min",
                wa.z_min_mm.to_string(),
                wb.z_min_mm.to_string(),
            )
        })
        .or_else(|| {
            differ(
                "workspace.z_max",
                wa.z_max_mm.to_string(),
                wb.z_max_mm.to_string(),
            )
        })
        .or_else(|| {
            differ(
                "workspace.wrist_tilt",
                wa.wrist_tilt_deg.to_string(),
                wb.wrist_tilt_deg.to_string(),
            )
        })
        .or_else(|| {
            differ(
                "monte_carlo.positions",
                ma.positions.to_string(),
                mb.positions.to_string(),
            )
        })
        .or_else(|| {
            differ(
                "monte_carlo.samples",
                ma.samples.to_string(),
                mb.samples.to_string(),
            )
        })
        .or_else(|| {
            differ(
                "monte_carlo.replicates",
                ma.replicates.to_string(),
                mb.replicates.to_string(),
            )
        })
        .or_else(|| {
            differ(
                "monte_carlo.common_random_numbers",
                on_off(ma.common_random_numbers),
                on_off(mb.common_random_numbers),
            )
        })
        .or_else(|| {
            (!ma.common_random_numbers).then(|| Unpaired {
                key: "monte_carlo.common_random_numbers",
                a: "off".into(),
                b: "off (the draws are keyed per configuration)".into(),
            })
        })
        .or_else(|| differ("calibration", kind(a), kind(b)))
}

/// The sources of `a` and `b` by parameter: shared, or on one side only.
pub fn pairing(a: &Study, b: &Study) -> Pairing {
    let params = |s: &Study| -> Vec<Param> {
        let mut p: Vec<Param> = Plan::new(s).sources.iter().map(|s| s.param).collect();
        p.dedup();
        p
    };
    let (pa, pb) = (params(a), params(b));
    Pairing {
        shared: pa.iter().copied().filter(|p| pb.contains(p)).collect(),
        only_a: pa.iter().copied().filter(|p| !pb.contains(p)).collect(),
        only_b: pb.iter().copied().filter(|p| !pa.contains(p)).collect(),
    }
}
