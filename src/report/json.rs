//! The JSON reports, as types: the schema of docs/REFERENCE.md is these
//! structs (and those of [`super::fields`]).
//!
//! Non-finite numbers are written as `null` (serde_json's rule for `f64`).
//! Everything except `seconds`, `samples_per_second` and `threads` is the
//! same for any thread count. Maps keyed by response keep the study's
//! response order.

use std::borrow::Cow;

use serde::Serialize;

use crate::analysis::{Analysis, FactorialData};
use crate::checks::evaluate_checks;
use crate::design::DesignSummary;
use crate::mc::Snapshot;
use crate::report::calibration::{
    CalibrationReport, ConfigCalibrationReport, calibration_report, config_extras,
};
use crate::report::fields::{ByResponse, StatsReport};
use crate::report::infeasible::{as_reported, significance_withheld};

/// The report of `deltatol run`.
#[derive(Serialize)]
pub struct RunReport<'a> {
    /// The deltatol version that made the run (`deltatol report` reads
    /// only its own version's reports).
    pub deltatol: &'static str,
    /// SHA-256 of the study as preset TOML (hex): the same study gives the
    /// same hash, whatever file or name it was read from.
    pub preset_sha256: String,
    pub preset: &'a str,
    pub source: &'a str,
    pub description: &'a str,
    pub seed: u64,
    /// `done`, or `cancelled` when the run was stopped.
    pub state: &'static str,
    pub partial: bool,
    pub factors: Vec<FactorReport<'a>>,
    /// The regular fraction run (absent for a full design).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design: Option<DesignSummary>,
    pub responses: Vec<&'static str>,
    pub units: ByResponse<&'static str>,
    pub monte_carlo: MonteCarloReport,
    pub configs: Vec<ConfigReport>,
    /// No Pareto bar is significant when a configuration has too many
    /// infeasible trials (the 1 % rule of `report::infeasible`).
    pub analysis: ByResponse<Cow<'a, Analysis>>,
    pub checks: Vec<CheckReport>,
    pub samples: u64,
    pub infeasible: u64,
    pub seconds: f64,
    pub samples_per_second: f64,
    pub threads: usize,
    /// A partial merge (`deltatol merge --partial`): the shards missing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub missing_shards: Option<Vec<u32>>,
    /// With `[monte_carlo] until`: where the watched statistic got to.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub until: Option<UntilReport>,
    /// A calibrated study: the calibration (method, pattern, condition).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration: Option<CalibrationReport>,
}

/// The adaptive stop of a run.
#[derive(Serialize)]
pub struct UntilReport {
    pub response: &'static str,
    pub statistic: &'static str,
    pub unit: &'static str,
    /// The tolerance on the 95 % half-width (2u).
    pub tolerance: f64,
    /// The largest half-width over the configurations (`null`: unknown).
    pub half_width: f64,
    /// The configuration with it.
    pub config: String,
    /// Every configuration within the tolerance: the run stopped there.
    pub reached: bool,
}

#[derive(Serialize)]
pub struct FactorReport<'a> {
    pub name: &'a str,
    pub parameter: String,
    /// Half-widths, mm or deg (`unit`).
    pub low: f64,
    pub high: f64,
    pub distribution: &'static str,
    pub unit: &'static str,
}

#[derive(Serialize)]
pub struct MonteCarloReport {
    pub positions: u32,
    pub samples: u32,
    pub replicates: u32,
    pub common_random_numbers: bool,
}

#[derive(Serialize)]
pub struct ConfigReport {
    /// Yates label: `(1)`, `a`, `ab`, …
    pub label: String,
    /// Coded levels −1/+1 of the factors, in preset order.
    pub levels: Vec<i8>,
    pub infeasible: u64,
    pub stats: ByResponse<StatsReport>,
    /// A calibrated study: the same robots' statistics uncalibrated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncalibrated: Option<ByResponse<StatsReport>>,
    /// A calibrated study: how the fits went.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration: Option<ConfigCalibrationReport>,
}

#[derive(Serialize)]
pub struct CheckReport {
    pub response: &'static str,
    pub statistic: &'static str,
    pub limit: f64,
    pub unit: &'static str,
    /// The worst configuration's value.
    pub value: f64,
    /// Its Monte Carlo standard uncertainty.
    pub u: f64,
    /// That configuration's label.
    pub config: String,
    pub pass: bool,
}

/// The report of `deltatol analyze`.
#[derive(Serialize)]
pub struct AnalyzeReport<'a> {
    pub source: &'a str,
    pub factors: &'a [String],
    pub responses: Vec<&'a str>,
    pub replicates: usize,
    pub blocked: bool,
    /// The regular fraction the rows form (absent for a full design).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design: Option<DesignSummary>,
    pub analysis: ByResponse<&'a Analysis>,
}

impl<'a> RunReport<'a> {
    /// The report of a run's snapshot; `source` is the preset name or path.
    pub fn new(snapshot: &'a Snapshot, source: &'a str) -> Self {
        let study = &snapshot.study;
        let table = &snapshot.table;
        let labels = study.labels();
        let levels = study.all_levels();
        let names = || table.responses.iter().map(|r| r.name().to_string());
        let factors = study
            .factors
            .iter()
            .map(|f| FactorReport {
                name: &f.name,
                parameter: f.param.to_string(),
                low: f.low,
                high: f.high,
                distribution: f.distribution.name(),
                unit: f.param.unit(),
            })
            .collect();
        let configs = config_extras(snapshot)
            .into_iter()
            .enumerate()
            .map(|(c, extras)| ConfigReport {
                label: labels[c].clone(),
                levels: levels[c].clone(),
                infeasible: table.infeasible_config(c),
                stats: ByResponse(
                    names()
                        .enumerate()
                        .map(|(ri, name)| (name, table.summary(c, ri).into()))
                        .collect(),
                ),
                uncalibrated: extras.uncalibrated,
                calibration: extras.calibration,
            })
            .collect();
        let checks = evaluate_checks(snapshot)
            .into_iter()
            .map(|c| CheckReport {
                response: c.response.name(),
                statistic: c.statistic.name(),
                limit: c.limit,
                unit: c.response.unit(),
                value: c.value,
                u: c.u,
                pass: c.pass(),
                config: c.config,
            })
            .collect();
        let mc = &study.monte_carlo;
        let withheld = significance_withheld(table).is_some();
        RunReport {
            deltatol: env!("CARGO_PKG_VERSION"),
            preset_sha256: crate::state::preset_identity(study).1,
            preset: &study.name,
            source,
            description: &study.description,
            seed: mc.seed,
            state: snapshot.state.name(),
            partial: snapshot.is_partial(),
            factors,
            design: study
                .design()
                .ok()
                .filter(|d| !d.is_full())
                .map(|d| d.summary()),
            responses: table.responses.iter().map(|r| r.name()).collect(),
            units: ByResponse(
                table
                    .responses
                    .iter()
                    .map(|r| (r.name().to_string(), r.unit()))
                    .collect(),
            ),
            monte_carlo: MonteCarloReport {
                positions: mc.positions,
                samples: mc.samples,
                replicates: mc.replicates,
                common_random_numbers: mc.common_random_numbers,
            },
            configs,
            analysis: ByResponse(
                names()
                    .zip(&snapshot.analysis)
                    .map(|(n, a)| (n, as_reported(a, withheld)))
                    .collect(),
            ),
            checks,
            samples: snapshot.trials_done,
            infeasible: table.infeasible_total(),
            seconds: snapshot.elapsed.as_secs_f64(),
            samples_per_second: snapshot.trials_per_second(),
            threads: snapshot.threads,
            missing_shards: None,
            until: snapshot.until.map(|u| UntilReport {
                response: u.response.name(),
                statistic: u.statistic.name(),
                unit: u.response.unit(),
                tolerance: u.tolerance,
                half_width: u.half_width,
                config: labels[u.config].clone(),
                reached: u.reached,
            }),
            calibration: calibration_report(study),
        }
    }
}

impl<'a> AnalyzeReport<'a> {
    /// The report of `analyze` on `datasets` (one per response column) and
    /// their `analyses`, in the same order.
    pub fn new(
        source: &'a str,
        datasets: &'a [(String, FactorialData)],
        analyses: &'a [Analysis],
    ) -> Self {
        let first = datasets.first().map(|(_, d)| d);
        AnalyzeReport {
            source,
            factors: first.map_or(&[], |d| d.factors.as_slice()),
            responses: datasets.iter().map(|(n, _)| n.as_str()).collect(),
            replicates: first.map_or(0, |d| d.y.first().map_or(0, Vec::len)),
            blocked: first.is_some_and(|d| d.blocked),
            design: None,
            analysis: ByResponse(
                datasets
                    .iter()
                    .map(|(n, _)| n.clone())
                    .zip(analyses)
                    .collect(),
            ),
        }
    }
}

/// Pretty JSON text with a final newline.
pub fn to_string(report: &impl Serialize) -> String {
    // serializing these types cannot fail: every map key is a string
    let mut s = serde_json::to_string_pretty(report).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}
