//! The pieces the JSON reports are built of: an object keyed by response,
//! and one response's statistics with their uncertainties (the run's
//! configurations, a calibrated study's uncalibrated view, the map's cells).

use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

use crate::mc::Summary;

/// One response's statistics in one configuration (µm or arcsec).
#[derive(Serialize)]
pub struct StatsReport {
    pub mean: f64,
    pub std: f64,
    pub rms: f64,
    pub p95: f64,
    pub min: f64,
    pub max: f64,
    pub n: u64,
    pub ci95: [f64; 2],
    /// Monte Carlo standard uncertainties (`null`: unknown).
    pub u: UncertaintyReport,
}

/// The standard uncertainties of mean, std, rms and p95.
#[derive(Serialize)]
pub struct UncertaintyReport {
    pub mean: f64,
    pub std: f64,
    pub rms: f64,
    pub p95: f64,
}

impl From<Summary> for StatsReport {
    fn from(s: Summary) -> Self {
        StatsReport {
            mean: s.mean,
            std: s.std,
            rms: s.rms,
            p95: s.p95,
            min: s.min,
            max: s.max,
            n: s.n,
            ci95: [s.ci95.0, s.ci95.1],
            u: UncertaintyReport {
                mean: s.u.mean,
                std: s.u.std,
                rms: s.u.rms,
                p95: s.u.p95,
            },
        }
    }
}

/// A JSON object keyed by response (or CSV column) name, in the given order.
pub struct ByResponse<T>(pub Vec<(String, T)>);

impl<T: Serialize> Serialize for ByResponse<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}
