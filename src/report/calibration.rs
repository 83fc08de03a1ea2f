//! What the reports say about a calibrated study: the calibration itself
//! (method, pattern, condition number), and per configuration the same
//! robots uncalibrated, the post-fit probe residual, the unconverged fits
//! and the fitted − true scatter of every fitted parameter. The JSON types
//! are the schema of docs/REFERENCE.md; the text section compares calibrated and
//! uncalibrated response by response.

use std::fmt::Write;

use serde::Serialize;

use crate::analysis::Analysis;
use crate::calibration::probe::Pattern;
use crate::mc::analyze::analyze_table;
use crate::mc::calibrated::view::{CalibrationSummary, calibration_summary, uncalibrated_table};
use crate::mc::{Snapshot, StatsTable};
use crate::report::fields::{ByResponse, StatsReport};
use crate::report::number::{sig, sig_u};
use crate::study::{ProbeNoise, Statistic, Study};

/// `"calibration"` at the top of a calibrated study's report.
#[derive(Serialize)]
pub struct CalibrationReport {
    pub method: &'static str,
    /// `rrf10`, `klipper7` or `points`.
    pub pattern: &'static str,
    /// The probe points, mm.
    pub probe_points: Vec<[f64; 2]>,
    /// Radius of a named pattern, mm.
    pub probe_radius: f64,
    /// σ of one reading, mm, as simulated: `[calibration] probe_noise`, or
    /// the tolerance naming `probe_noise` (its half-width times its
    /// distribution's σ of a unit half-width); `null` when a factor varies
    /// it (see `probe_noise_source`).
    pub probe_noise: f64,
    /// The tolerance or factor naming `probe_noise`, which replaces
    /// `[calibration] probe_noise` (absent: the setting is simulated).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probe_noise_source: Option<ProbeNoiseSource>,
    pub probe_bias: f64,
    /// The bed plane's height, mm.
    pub bed_z: f64,
    /// The fitted parameters, in order, with their output units.
    pub parameters: Vec<String>,
    pub units: Vec<&'static str>,
    /// Condition number of the fit's scaled nominal Jacobian.
    pub condition: f64,
    /// Robots per configuration and replicate, and targets per robot.
    pub robots: u32,
    pub targets_per_robot: u32,
}

/// `"probe_noise_source"`: the tolerance or factor that sets the probe noise.
#[derive(Serialize)]
pub struct ProbeNoiseSource {
    /// `tolerance` or `factor`.
    pub kind: &'static str,
    /// The factor's name (a factor only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub factor: Option<String>,
    pub distribution: &'static str,
    /// The tolerance's half-width and σ, mm (a tolerance only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_width: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// The factor's half-widths at its low and high level and their σ, mm
    /// (a factor only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub low: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub high: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_low: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_high: Option<f64>,
}

impl ProbeNoiseSource {
    fn of(noise: ProbeNoise) -> Option<ProbeNoiseSource> {
        let (sigma_low, sigma_high) = noise.sigma_mm();
        let none = ProbeNoiseSource {
            kind: "",
            factor: None,
            distribution: "",
            half_width: None,
            sigma: None,
            low: None,
            high: None,
            sigma_low: None,
            sigma_high: None,
        };
        match noise {
            ProbeNoise::Setting { .. } => None,
            ProbeNoise::Tolerance(t) => Some(ProbeNoiseSource {
                kind: "tolerance",
                distribution: t.distribution.name(),
                half_width: Some(t.half_width),
                sigma: Some(sigma_low),
                ..none
            }),
            ProbeNoise::Factor(f) => Some(ProbeNoiseSource {
                kind: "factor",
                factor: Some(f.name.clone()),
                distribution: f.distribution.name(),
                low: Some(f.low),
                high: Some(f.high),
                sigma_low: Some(sigma_low),
                sigma_high: Some(sigma_high),
                ..none
            }),
        }
    }
}

/// The probe noise in words: `σ 0.005000 mm`, `σ 0.1732 mm (tolerance
/// ±0.3 mm, uniform)`, `σ 0.001225–0.01225 mm (factor noise: ±0.003–0.03 mm,
/// triangular)`.
pub fn probe_noise_text(noise: ProbeNoise) -> String {
    let (lo, hi) = noise.sigma_mm();
    match noise {
        ProbeNoise::Setting { .. } => format!("σ {} mm", sig(lo)),
        ProbeNoise::Tolerance(t) => format!(
            "σ {} mm (tolerance ±{} mm, {})",
            sig(lo),
            sig(t.half_width),
            t.distribution.name()
        ),
        ProbeNoise::Factor(f) => format!(
            "σ {}–{} mm (factor {}: ±{}–{} mm, {})",
            sig(lo),
            sig(hi),
            f.name,
            sig(f.low),
            sig(f.high),
            f.distribution.name()
        ),
    }
}

/// `"calibration"` of one configuration.
#[derive(Serialize)]
pub struct ConfigCalibrationReport {
    /// Robots probed and fitted (all replicates), and those whose fit did
    /// not converge (their trials are counted infeasible).
    pub robots: u64,
    pub unconverged: u64,
    pub iterations: IterationsReport,
    pub condition: f64,
    pub probe_residual: ResidualReport,
    pub parameters: Vec<ParameterReport>,
}

#[derive(Serialize)]
pub struct IterationsReport {
    pub mean: f64,
    pub max: f64,
}

/// The post-fit probe residual, µm: `rms` over every residual of every
/// robot, `max` the largest robot's RMS.
#[derive(Serialize)]
pub struct ResidualReport {
    pub rms: f64,
    pub max: f64,
    pub unit: &'static str,
    pub u: ResidualUncertainty,
}

#[derive(Serialize)]
pub struct ResidualUncertainty {
    pub rms: f64,
}

/// Fitted − true of one parameter over the robots (µm or arcsec).
#[derive(Serialize)]
pub struct ParameterReport {
    pub parameter: String,
    pub unit: &'static str,
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    pub n: u64,
    pub u: ParameterUncertainty,
}

#[derive(Serialize)]
pub struct ParameterUncertainty {
    pub mean: f64,
    pub std: f64,
}

fn pattern_name(p: &Pattern) -> &'static str {
    match p {
        Pattern::Rrf10 => "rrf10",
        Pattern::Klipper7 => "klipper7",
        Pattern::Points(_) => "points",
    }
}

/// The condition number of `study`'s fit (NaN without one).
fn condition(study: &Study) -> f64 {
    match study.calibration_setup() {
        Some(Ok(c)) => c.condition,
        _ => f64::NAN,
    }
}

/// The top-level calibration report of `study` (`None`: not calibrated).
pub fn calibration_report(study: &Study) -> Option<CalibrationReport> {
    let c = study.calibrated()?;
    let setup = study.calibration_setup()?.ok();
    let noise = study.probe_noise()?;
    let params = c.method.parameters();
    Some(CalibrationReport {
        method: c.method.into(),
        pattern: pattern_name(&c.pattern),
        probe_points: setup.as_ref().map(|s| s.points.clone()).unwrap_or_default(),
        probe_radius: c.probe_radius(study),
        probe_noise: match noise {
            ProbeNoise::Factor(_) => f64::NAN,
            _ => noise.sigma_mm().0,
        },
        probe_noise_source: ProbeNoiseSource::of(noise),
        probe_bias: c.bias_mm(),
        bed_z: study.bed_z_mm(),
        parameters: params.iter().map(|p| p.name()).collect(),
        units: params.iter().map(|p| p.unit()).collect(),
        condition: setup.map_or(f64::NAN, |s| s.condition),
        robots: study.monte_carlo.samples,
        targets_per_robot: study.monte_carlo.positions,
    })
}

/// What a calibrated study's report adds to each configuration.
pub struct ConfigExtras {
    pub uncalibrated: Option<ByResponse<StatsReport>>,
    pub calibration: Option<ConfigCalibrationReport>,
}

/// The additions of every configuration of `snapshot` (empty ones for a
/// study without calibration).
pub fn config_extras(snapshot: &Snapshot) -> Vec<ConfigExtras> {
    let study = &snapshot.study;
    let table = &snapshot.table;
    let Some(uncal) = uncalibrated_table(study, table) else {
        return (0..table.configs)
            .map(|_| ConfigExtras {
                uncalibrated: None,
                calibration: None,
            })
            .collect();
    };
    let condition = condition(study);
    (0..table.configs)
        .map(|c| ConfigExtras {
            uncalibrated: Some(ByResponse(
                uncal
                    .responses
                    .iter()
                    .enumerate()
                    .map(|(ri, r)| (r.name().to_string(), uncal.summary(c, ri).into()))
                    .collect(),
            )),
            calibration: calibration_summary(study, table, c).map(|s| config_report(&s, condition)),
        })
        .collect()
}

fn config_report(s: &CalibrationSummary, condition: f64) -> ConfigCalibrationReport {
    ConfigCalibrationReport {
        robots: s.robots,
        unconverged: s.unconverged,
        iterations: IterationsReport {
            mean: s.iterations_mean,
            max: s.iterations_max,
        },
        condition,
        probe_residual: ResidualReport {
            rms: s.residual_rms_um,
            max: s.residual_max_um,
            unit: "um",
            u: ResidualUncertainty {
                rms: s.residual_rms_u,
            },
        },
        parameters: s
            .parameters
            .iter()
            .map(|p| ParameterReport {
                parameter: p.param.name(),
                unit: p.param.unit(),
                mean: p.mean,
                std: p.std,
                min: p.min,
                max: p.max,
                n: p.n,
                u: ParameterUncertainty {
                    mean: if p.n > 0 {
                        p.std / (p.n as f64).sqrt()
                    } else {
                        f64::NAN
                    },
                    std: p.u_std,
                },
            })
            .collect(),
    }
}

/// Configurations listed in the text report's comparison table.
const LISTED: usize = 16;

/// The largest main effects of `a`, `name effect` by |effect|.
fn top_effects(a: &Analysis, count: usize) -> String {
    let mut effects: Vec<_> = a.main_effects.iter().collect();
    effects.sort_by(|x, y| y.effect.abs().total_cmp(&x.effect.abs()));
    effects
        .iter()
        .take(count)
        .map(|m| format!("{} {}", m.factor, sig(m.effect)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The mean over configurations of `statistic` of response `ri`.
fn mean_over_configs(table: &StatsTable, ri: usize, statistic: Statistic) -> f64 {
    let values: Vec<f64> = (0..table.configs)
        .map(|c| table.summary(c, ri).get(statistic))
        .collect();
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

/// The text report's calibration section (empty without calibration).
pub fn text_section(snapshot: &Snapshot, out: &mut String) {
    let study = &snapshot.study;
    let table = &snapshot.table;
    let Some(report) = calibration_report(study) else {
        return;
    };
    let Some(uncal) = uncalibrated_table(study, table) else {
        return;
    };
    let statistic = study.analysis.statistic;
    let _ = writeln!(
        out,
        "\nCalibration: {} fits {} from {} ({} points, radius {} mm, on the bed at z = {} mm), \
         probe noise {}, bias {} mm; condition number {}",
        report.method,
        report.parameters.join(", "),
        report.pattern,
        report.probe_points.len(),
        sig(report.probe_radius),
        sig(report.bed_z),
        study
            .probe_noise()
            .map_or_else(String::new, probe_noise_text),
        sig(report.probe_bias),
        sig(report.condition),
    );
    let summaries: Vec<CalibrationSummary> = (0..table.configs)
        .filter_map(|c| calibration_summary(study, table, c))
        .collect();
    let robots: u64 = summaries.iter().map(|s| s.robots).sum();
    let unconverged: u64 = summaries.iter().map(|s| s.unconverged).sum();
    let iterations = summaries
        .iter()
        .map(|s| s.iterations_mean * s.robots as f64)
        .sum::<f64>()
        / robots.max(1) as f64;
    let _ = writeln!(
        out,
        "  {} robots × {} targets per configuration and replicate; {} fits, {} iterations on average; {}",
        report.robots,
        report.targets_per_robot,
        robots,
        sig(iterations),
        if unconverged == 0 {
            "every fit converged".to_string()
        } else {
            format!(
                "{unconverged} fits did NOT converge: their robots' trials are counted infeasible"
            )
        }
    );
    let uncal_analysis = if snapshot.analysis.is_empty() {
        Vec::new()
    } else {
        analyze_table(study, &uncal, statistic).unwrap_or_default()
    };
    let _ = writeln!(
        out,
        "  The same robots calibrated and uncalibrated, {statistic} (mean over configurations{}):",
        if uncal_analysis.is_empty() {
            ""
        } else {
            "; largest main effects"
        }
    );
    for (ri, r) in table.responses.iter().enumerate() {
        let (a, b) = (
            mean_over_configs(table, ri, statistic),
            mean_over_configs(&uncal, ri, statistic),
        );
        let effects = match (snapshot.analysis.get(ri), uncal_analysis.get(ri)) {
            (Some(x), Some(y)) => format!(
                "; {} | uncalibrated {}",
                top_effects(x, 3),
                top_effects(y, 3)
            ),
            _ => String::new(),
        };
        let _ = writeln!(
            out,
            "    {:<12} calibrated {:>10} {unit}, uncalibrated {:>10} {unit}{effects}",
            r.name(),
            sig(a),
            sig(b),
            unit = r.unit()
        );
    }
    let et = table.response_index(crate::study::Response::Et);
    let ed = table.response_index(crate::study::Response::Ed);
    let labels = study.labels();
    let _ = writeln!(
        out,
        "  per configuration ({statistic}; µm): et calibrated / uncalibrated, ed calibrated, probe residual rms, unconverged"
    );
    for (c, s) in summaries.iter().enumerate().take(LISTED) {
        let value = |t: &StatsTable, ri: Option<usize>| {
            ri.map_or(f64::NAN, |ri| t.summary(c, ri).get(statistic))
        };
        let u = |t: &StatsTable, ri: Option<usize>| {
            ri.map_or(f64::NAN, |ri| t.summary(c, ri).u_of(statistic))
        };
        let _ = writeln!(
            out,
            "    {:<10} et {:>16} / {:>16}  ed {:>16}  probe {:>14}  {}",
            labels.get(c).map_or("?", String::as_str),
            sig_u(value(table, et), u(table, et)),
            sig_u(value(&uncal, et), u(&uncal, et)),
            sig_u(value(table, ed), u(table, ed)),
            sig_u(s.residual_rms_um, s.residual_rms_u),
            s.unconverged
        );
    }
    if summaries.len() > LISTED {
        let _ = writeln!(
            out,
            "    … {} more configurations (the JSON has every one, with the fitted − true scatter)",
            summaries.len() - LISTED
        );
    }
    if let Some(first) = summaries.first() {
        let scatter: Vec<String> = first
            .parameters
            .iter()
            .map(|p| format!("{} {} {}", p.param, sig_u(p.std, p.u_std), p.param.unit()))
            .collect();
        let _ = writeln!(
            out,
            "  fitted − true scatter (std) in configuration {}: {}",
            labels.first().map_or("?", String::as_str),
            scatter.join(", ")
        );
    }
}
