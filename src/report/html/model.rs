//! What the HTML report reads: the run's JSON report (the README's schema,
//! [`crate::report::json::RunReport`]) read back into types, whether it
//! came from a file or from a run made just now (serialized and read back
//! in memory, so the figures of both are drawn from the same numbers the
//! JSON holds), and `optimize`'s JSON likewise.
//!
//! Unknown keys are ignored (a later section, say Sobol indices, adds its
//! own); the report's `deltatol` version decides whether a file is read.
//! `null` numbers (not finite) read as `None`; [`Nan::nan`] turns them
//! into NaN where a figure wants a number.

use std::collections::BTreeMap;

use serde::Deserialize;

/// A number the JSON may hold as `null`.
pub type Num = Option<f64>;

/// `None` as NaN.
pub trait Nan {
    fn nan(self) -> f64;
}

impl Nan for Num {
    fn nan(self) -> f64 {
        self.unwrap_or(f64::NAN)
    }
}

/// `deltatol run --json`.
#[derive(Clone, Debug, Deserialize)]
pub struct RunJson {
    /// The deltatol version that wrote it (absent before this report).
    #[serde(default)]
    pub deltatol: Option<String>,
    /// SHA-256 of the study as preset TOML.
    #[serde(default)]
    pub preset_sha256: Option<String>,
    pub preset: String,
    pub source: String,
    #[serde(default)]
    pub description: String,
    pub seed: u64,
    pub state: String,
    pub partial: bool,
    pub factors: Vec<FactorJson>,
    #[serde(default)]
    pub design: Option<DesignJson>,
    pub responses: Vec<String>,
    pub units: BTreeMap<String, String>,
    pub monte_carlo: MonteCarloJson,
    pub configs: Vec<ConfigJson>,
    pub analysis: BTreeMap<String, AnalysisJson>,
    pub checks: Vec<CheckJson>,
    pub samples: u64,
    pub infeasible: u64,
    pub threads: u64,
    #[serde(default)]
    pub missing_shards: Option<Vec<u32>>,
    #[serde(default)]
    pub until: Option<UntilJson>,
    #[serde(default)]
    pub calibration: Option<CalibrationJson>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct FactorJson {
    pub name: String,
    pub parameter: String,
    pub low: f64,
    pub high: f64,
    pub distribution: String,
    pub unit: String,
}

#[derive(Clone, Debug, Deserialize)]
pub struct DesignJson {
    pub fraction: String,
    pub runs: usize,
    pub generators: Vec<String>,
    pub folded: bool,
    pub defining_relation: Vec<String>,
    pub resolution: Option<u32>,
    pub word_length_pattern: Vec<u64>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct MonteCarloJson {
    pub positions: u64,
    pub samples: u64,
    pub replicates: u64,
    pub common_random_numbers: bool,
}

#[derive(Clone, Debug, Deserialize)]
pub struct ConfigJson {
    pub label: String,
    pub levels: Vec<i8>,
    pub infeasible: u64,
    pub stats: BTreeMap<String, StatsJson>,
    #[serde(default)]
    pub uncalibrated: Option<BTreeMap<String, StatsJson>>,
    #[serde(default)]
    pub calibration: Option<ConfigCalibrationJson>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct StatsJson {
    pub mean: Num,
    pub std: Num,
    pub rms: Num,
    pub p95: Num,
    pub min: Num,
    pub max: Num,
    pub n: u64,
    pub ci95: [Num; 2],
    pub u: UJson,
}

#[derive(Clone, Debug, Deserialize)]
pub struct UJson {
    pub mean: Num,
    pub std: Num,
    pub rms: Num,
    pub p95: Num,
}

impl StatsJson {
    /// The statistic named `std`, `mean`, `rms` or `p95` and its u.
    pub fn get(&self, statistic: &str) -> (f64, f64) {
        match statistic {
            "mean" => (self.mean.nan(), self.u.mean.nan()),
            "rms" => (self.rms.nan(), self.u.rms.nan()),
            "p95" => (self.p95.nan(), self.u.p95.nan()),
            _ => (self.std.nan(), self.u.std.nan()),
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
pub struct AnalysisJson {
    pub statistic: String,
    pub error_term: String,
    pub error_df: u64,
    pub lenth_pse: Num,
    pub lenth_me: Num,
    pub grand_mean: Num,
    pub effects: Vec<EffectJson>,
    pub main_effects: Vec<MainEffectJson>,
    pub interactions: Vec<InteractionJson>,
    pub anova: Vec<AnovaJson>,
    pub pareto: ParetoJson,
}

#[derive(Clone, Debug, Deserialize)]
pub struct EffectJson {
    pub term: String,
    pub order: u32,
    pub effect: Num,
    pub se: Num,
    pub t: Num,
    pub p: Num,
    pub percent: Num,
    pub pooled: bool,
    #[serde(default)]
    pub aliases: Vec<String>,
    #[serde(default)]
    pub u: Num,
}

#[derive(Clone, Debug, Deserialize)]
pub struct MainEffectJson {
    pub factor: String,
    pub low_mean: Num,
    pub high_mean: Num,
    pub effect: Num,
    pub p: Num,
}

#[derive(Clone, Debug, Deserialize)]
pub struct InteractionJson {
    pub a: String,
    pub b: String,
    pub means: [[Num; 2]; 2],
}

#[derive(Clone, Debug, Deserialize)]
pub struct AnovaJson {
    pub source: String,
    pub df: u64,
    pub ss: Num,
    pub ms: Num,
    pub f: Num,
    pub p: Num,
}

#[derive(Clone, Debug, Deserialize)]
pub struct ParetoJson {
    /// `standardized` (|t|) or `effect` (|effect|).
    pub kind: String,
    pub reference: Num,
    pub bars: Vec<BarJson>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct BarJson {
    pub term: String,
    pub value: Num,
    pub significant: bool,
}

#[derive(Clone, Debug, Deserialize)]
pub struct CheckJson {
    pub response: String,
    pub statistic: String,
    pub limit: f64,
    pub unit: String,
    pub value: Num,
    pub u: Num,
    pub config: String,
    pub pass: bool,
}

#[derive(Clone, Debug, Deserialize)]
pub struct UntilJson {
    pub response: String,
    pub statistic: String,
    pub unit: String,
    pub tolerance: f64,
    pub half_width: Num,
    pub config: String,
    pub reached: bool,
}

#[derive(Clone, Debug, Deserialize)]
pub struct CalibrationJson {
    pub method: String,
    pub pattern: String,
    pub probe_points: Vec<[f64; 2]>,
    pub probe_radius: f64,
    pub probe_noise: f64,
    pub probe_bias: f64,
    pub parameters: Vec<String>,
    pub units: Vec<String>,
    pub condition: Num,
    pub robots: u64,
    pub targets_per_robot: u64,
}

#[derive(Clone, Debug, Deserialize)]
pub struct ConfigCalibrationJson {
    pub robots: u64,
    pub unconverged: u64,
    pub probe_residual: ResidualJson,
    pub parameters: Vec<ParameterJson>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct ResidualJson {
    pub rms: Num,
}

#[derive(Clone, Debug, Deserialize)]
pub struct ParameterJson {
    pub parameter: String,
    pub unit: String,
    pub mean: Num,
    pub std: Num,
    pub min: Num,
    pub max: Num,
    pub n: u64,
}

/// `deltatol optimize --json`.
#[derive(Clone, Debug, Deserialize)]
pub struct AllocationJson {
    pub result: String,
    pub total_cost: Num,
    pub factors: Vec<AllocFactorJson>,
    pub checks: Vec<AllocCheckJson>,
    pub corner: Option<CornerJson>,
    pub verification_runs: u64,
}

#[derive(Clone, Debug, Deserialize)]
pub struct AllocFactorJson {
    pub name: String,
    pub parameter: String,
    pub unit: String,
    pub half_width: f64,
    pub grade: Option<String>,
    pub cost: Num,
    pub at: Option<String>,
    pub contributions: Vec<Num>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct AllocCheckJson {
    pub response: String,
    pub statistic: String,
    pub limit: f64,
    pub unit: String,
    pub value: Num,
    pub u: Num,
    pub pass: bool,
    pub binding: bool,
    pub model_value: Num,
    pub rest_percent: Num,
}

#[derive(Clone, Debug, Deserialize)]
pub struct CornerJson {
    pub label: String,
    pub cost: Num,
    pub saving_percent: Num,
}

impl RunJson {
    /// The unit of `response` (`um` unless the report says otherwise).
    pub fn unit(&self, response: &str) -> &str {
        self.units.get(response).map_or("um", String::as_str)
    }

    /// The configuration with the largest |statistic| of `response` (the
    /// first in design order of equal ones; the first if none has data),
    /// as `deltatol map` picks it.
    pub fn worst_config(&self, response: &str, statistic: &str) -> usize {
        self.extreme_config(response, statistic, true)
    }

    /// The configuration with the smallest |statistic| of `response`.
    pub fn best_config(&self, response: &str, statistic: &str) -> usize {
        self.extreme_config(response, statistic, false)
    }

    fn extreme_config(&self, response: &str, statistic: &str, largest: bool) -> usize {
        let mut best: Option<(usize, f64)> = None;
        for (c, config) in self.configs.iter().enumerate() {
            let Some(s) = config.stats.get(response) else {
                continue;
            };
            let v = s.get(statistic).0.abs();
            let better = best.is_none_or(|(_, b)| if largest { v > b } else { v < b });
            if v.is_finite() && better {
                best = Some((c, v));
            }
        }
        best.map_or(0, |(c, _)| c)
    }

    /// The statistic the analysis is of (`std` when there is no analysis:
    /// a study without factors).
    pub fn statistic(&self) -> &str {
        self.analysis
            .values()
            .next()
            .map_or("std", |a| a.statistic.as_str())
    }

    /// The index of the configuration labelled `label`.
    pub fn config_index(&self, label: &str) -> Option<usize> {
        self.configs.iter().position(|c| c.label == label)
    }

    /// The run's state as the manifest says it: finished, cancelled or
    /// partial (a merge with shards missing).
    pub fn completion(&self) -> &'static str {
        if self.missing_shards.as_ref().is_some_and(|m| !m.is_empty()) {
            "partial"
        } else if self.state == "done" && !self.partial {
            "finished"
        } else {
            "cancelled"
        }
    }
}
