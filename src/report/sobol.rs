//! The report of `deltatol sobol`: text, JSON (the types below are the
//! schema of docs/sobol.md) and CSV, all read from one [`SobolSnapshot`].

use serde::Serialize;

use crate::analysis::sobol::{Index, ResponseIndices, Sign};
use crate::mc::sobol::{InputKind, SobolSetup, SobolSnapshot};
use crate::report::fields::ByResponse;
use crate::report::number::{sig, sig_u};
use crate::study::Study;
pub use crate::study::sobol::Chosen;

/// What the report is of, besides the snapshot.
pub struct SobolSubject<'a> {
    pub study: &'a Study,
    pub source: &'a str,
    pub label: String,
    pub chosen: Chosen,
}

/// The sources of the estimators, as the report names them.
pub const FIRST_ORDER: &str = "Saltelli et al. 2010, table 2 (b)";
pub const TOTAL: &str = "Jansen 1999; Saltelli et al. 2010, table 2 (f)";
pub const UNCERTAINTY: &str = "16 interleaved batches of 256-sample chunks";

/// The JSON report of `deltatol sobol`.
#[derive(Serialize)]
pub struct SobolReport<'a> {
    pub preset: &'a str,
    pub source: &'a str,
    pub seed: u64,
    /// `done`, or `cancelled` when stopped.
    pub state: &'static str,
    pub config: ConfigReport,
    pub estimators: Estimators,
    /// Samples N (rows of A and B) summed, and the most asked for.
    pub samples: u64,
    pub samples_cap: u64,
    /// Samples left out (some evaluation infeasible or not finite).
    pub left_out: u64,
    pub evaluations: u64,
    pub evaluations_per_sample: u64,
    /// A calibrated study's clusters of samples that share a robot (see
    /// `docs/sobol.md`); absent in a plain study (every sample its own).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cluster: Option<ClusterReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub until: Option<UntilReport>,
    pub inputs: Vec<InputReport>,
    pub groups: Vec<GroupReport>,
    pub responses: ByResponse<ResponseReport>,
    pub seconds: f64,
    pub evaluations_per_second: f64,
    pub threads: usize,
}

#[derive(Serialize)]
pub struct ConfigReport {
    pub index: usize,
    pub label: String,
    pub levels: Vec<i8>,
    /// `all-high` (the default), `most-high`, `given` or `only`.
    pub chosen: &'static str,
}

#[derive(Serialize)]
pub struct Estimators {
    pub first_order: &'static str,
    pub total: &'static str,
    pub uncertainty: &'static str,
}

#[derive(Serialize)]
pub struct ClusterReport {
    /// Samples per robot (M; a chunk's last cluster can be shorter).
    pub samples: usize,
    /// Robots of A among the samples evaluated (left out ones included).
    pub robots: u64,
}

#[derive(Serialize)]
pub struct UntilReport {
    pub width: f64,
    /// The largest 2u of any index at the end.
    pub widest: f64,
    pub reached: bool,
}

#[derive(Serialize)]
pub struct InputReport {
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub factor: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distribution: Option<&'static str>,
    /// Half-width in this configuration, in `unit` (absent for the position).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_width: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<&'static str>,
}

#[derive(Serialize)]
pub struct GroupReport {
    pub name: String,
    /// Built in (`chain1` … `chain3`, `encoders`) or from `[[sobol.group]]`.
    pub builtin: bool,
    pub inputs: Vec<String>,
}

#[derive(Serialize)]
pub struct ResponseReport {
    pub unit: &'static str,
    pub mean: f64,
    /// Variance of the response, in unit².
    pub variance: f64,
    /// One per input, then one per group (`kind`).
    pub indices: Vec<IndexReport>,
    /// ΣS over the inputs.
    pub sum_first: ValueReport,
    /// 1 − ΣS: the share of the variance that is interaction.
    pub interaction: ValueReport,
}

#[derive(Serialize)]
pub struct IndexReport {
    pub name: String,
    /// `input` or `group`.
    pub kind: &'static str,
    #[serde(rename = "S")]
    pub first: f64,
    #[serde(rename = "S_u")]
    pub first_u: f64,
    #[serde(rename = "ST")]
    pub total: f64,
    #[serde(rename = "ST_u")]
    pub total_u: f64,
    /// `within u of 0` or `negative beyond u` for a negative S; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flag: Option<&'static str>,
}

#[derive(Serialize)]
pub struct ValueReport {
    pub value: f64,
    pub u: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flag: Option<&'static str>,
}

impl From<Index> for ValueReport {
    fn from(i: Index) -> Self {
        ValueReport {
            value: i.value,
            u: i.u,
            flag: i.sign().flag(),
        }
    }
}

/// Whether row `row` of the setup is an input.
fn is_input(setup: &SobolSetup, row: usize) -> bool {
    row < setup.inputs.len()
}

fn builtin(setup: &SobolSetup, study: &Study, g: usize) -> bool {
    let user = study.sobol.as_ref().map_or(0, |s| s.groups.len());
    g < setup.subjects.groups.len() - user
}

impl<'a> SobolReport<'a> {
    pub fn new(snapshot: &'a SobolSnapshot, subject: &'a SobolSubject<'a>) -> Self {
        let (setup, study) = (&*snapshot.setup, subject.study);
        let levels = study
            .all_levels()
            .get(setup.config)
            .cloned()
            .unwrap_or_default();
        SobolReport {
            preset: &study.name,
            source: subject.source,
            seed: study.monte_carlo.seed,
            state: snapshot.state.name(),
            config: ConfigReport {
                index: setup.config,
                label: subject.label.clone(),
                levels,
                chosen: subject.chosen.name(),
            },
            estimators: Estimators {
                first_order: FIRST_ORDER,
                total: TOTAL,
                uncertainty: UNCERTAINTY,
            },
            samples: snapshot.samples_done - snapshot.left_out,
            samples_cap: snapshot.samples_total,
            left_out: snapshot.left_out,
            evaluations: snapshot.evaluations,
            evaluations_per_sample: setup.evaluations_per_sample(),
            cluster: setup.calibrated.then(|| ClusterReport {
                samples: setup.cluster,
                robots: setup.robots(snapshot.samples_done),
            }),
            until: snapshot.until.map(|u| UntilReport {
                width: u.width,
                widest: u.widest,
                reached: u.reached,
            }),
            inputs: setup
                .inputs
                .iter()
                .map(|i| InputReport {
                    name: i.name.clone(),
                    factor: i.factor.clone(),
                    distribution: i.distribution.map(|d| d.name()),
                    half_width: i.half_width,
                    unit: match i.kind {
                        InputKind::Source(_) => Some(param_unit(&i.name)),
                        InputKind::Position => None,
                    },
                })
                .collect(),
            groups: setup
                .subjects
                .groups
                .iter()
                .enumerate()
                .map(|(g, group)| GroupReport {
                    name: group.name.clone(),
                    builtin: builtin(setup, study, g),
                    inputs: group
                        .members
                        .iter()
                        .map(|&m| setup.inputs[m].name.clone())
                        .collect(),
                })
                .collect(),
            responses: ByResponse(
                setup
                    .responses
                    .iter()
                    .zip(&snapshot.indices)
                    .map(|(r, ix)| (r.name().to_owned(), response_report(setup, r.unit(), ix)))
                    .collect(),
            ),
            seconds: snapshot.elapsed.as_secs_f64(),
            evaluations_per_second: snapshot.evaluations_per_second(),
            threads: snapshot.threads,
        }
    }
}

/// The unit of a parameter's half-width, from its name.
fn param_unit(name: &str) -> &'static str {
    crate::study::Param::parse(name).map_or("mm", |p| p.unit())
}

fn response_report(setup: &SobolSetup, unit: &'static str, ix: &ResponseIndices) -> ResponseReport {
    ResponseReport {
        unit,
        mean: ix.mean,
        variance: ix.variance,
        indices: (0..setup.subjects.rows())
            .map(|row| IndexReport {
                name: setup.subjects.name(row).to_owned(),
                kind: if is_input(setup, row) {
                    "input"
                } else {
                    "group"
                },
                first: ix.first[row].value,
                first_u: ix.first[row].u,
                total: ix.total[row].value,
                total_u: ix.total[row].u,
                flag: ix.first[row].sign().flag(),
            })
            .collect(),
        sum_first: ix.sum_first.into(),
        interaction: ix.interaction.into(),
    }
}

/// A value ± u, and its flag when negative.
fn shown(i: Index) -> (String, &'static str) {
    (sig_u(i.value, i.u), i.sign().flag().unwrap_or(""))
}

/// The text report.
pub fn text(snapshot: &SobolSnapshot, subject: &SobolSubject<'_>) -> String {
    let setup = &*snapshot.setup;
    let study = subject.study;
    let mut out = String::new();
    let chosen = match subject.chosen {
        Chosen::Given => String::new(),
        Chosen::AllHigh => " (every factor high)".to_owned(),
        Chosen::MostHigh => " (the most factors high)".to_owned(),
        Chosen::Only => " (the study's only one)".to_owned(),
    };
    out.push_str(&format!(
        "{}: Sobol indices of configuration {}{chosen}, seed {}{}\n",
        study.name,
        subject.label,
        study.monte_carlo.seed,
        if snapshot.state == crate::mc::RunState::Cancelled {
            " (cancelled: partial)"
        } else {
            ""
        }
    ));
    let samples = snapshot.samples_done - snapshot.left_out;
    out.push_str(&format!(
        "{samples} samples × {} evaluations = {} model evaluations, {:.2} s on {} thread{}{}\n",
        setup.evaluations_per_sample(),
        snapshot.evaluations,
        snapshot.elapsed.as_secs_f64(),
        snapshot.threads,
        if snapshot.threads == 1 { "" } else { "s" },
        if snapshot.left_out > 0 {
            format!(
                " ({} samples left out: infeasible or not finite)",
                snapshot.left_out
            )
        } else {
            String::new()
        }
    ));
    if setup.calibrated {
        let m = setup.cluster;
        out.push_str(&format!(
            "clusters of {m} sample{} share a robot: {} robots in A, each fitted at most once per matrix\n",
            if m == 1 { "" } else { "s" },
            setup.robots(snapshot.samples_done)
        ));
    }
    if let Some(u) = snapshot.until {
        out.push_str(&format!(
            "until: every 2u ≤ {}: {} (largest 2u {})\n",
            sig(u.width),
            if u.reached {
                "reached"
            } else {
                "not reached within --samples"
            },
            sig(u.widest)
        ));
    }
    out.push_str(&format!(
        "S first-order ({FIRST_ORDER}), ST total ({TOTAL}); ± the Monte Carlo standard uncertainty u ({UNCERTAINTY})\n"
    ));
    let width = (0..setup.subjects.rows())
        .map(|row| label(setup, row).chars().count())
        .max()
        .unwrap_or(0)
        .max(12);
    for (r, ix) in setup.responses.iter().zip(&snapshot.indices) {
        out.push_str(&format!(
            "\n{} ({}): mean {}, variance {} {}²\n",
            r.name(),
            r.unit(),
            sig(ix.mean),
            sig(ix.variance),
            r.unit()
        ));
        out.push_str(&format!("  {:width$}  {:<20}  ST\n", "input", "S"));
        for row in 0..setup.subjects.rows() {
            if row == setup.inputs.len() {
                out.push_str("  groups\n");
            }
            let (s, flag) = shown(ix.first[row]);
            let (st, _) = shown(ix.total[row]);
            let line = format!("  {:width$}  {s:<20}  {st:<20}  {flag}", label(setup, row));
            out.push_str(line.trim_end());
            out.push('\n');
        }
        let with_flag = |i: Index| match shown(i) {
            (v, "") => v,
            (v, flag) => format!("{v} ({flag})"),
        };
        out.push_str(&format!(
            "  ΣS {}; interaction 1 − ΣS {}\n",
            with_flag(ix.sum_first),
            with_flag(ix.interaction)
        ));
    }
    out
}

/// A row's name, with the factor that varies an input.
fn label(setup: &SobolSetup, row: usize) -> String {
    match setup.inputs.get(row).and_then(|i| i.factor.as_ref()) {
        Some(f) => format!("{} ({f})", setup.inputs[row].name),
        None => setup.subjects.name(row).to_owned(),
    }
}

/// The CSV: one row per response and index (inputs, groups, then ΣS and
/// 1 − ΣS).
pub fn csv(snapshot: &SobolSnapshot) -> String {
    let setup = &*snapshot.setup;
    let mut w = ::csv::Writer::from_writer(Vec::new());
    let header = [
        "response", "unit", "variance", "kind", "name", "factor", "S", "S_u", "ST", "ST_u", "flag",
    ];
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|h| (*h).to_owned()).collect()];
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x:?}")
        } else {
            String::new()
        }
    };
    for (r, ix) in setup.responses.iter().zip(&snapshot.indices) {
        let head = |kind: &str, name: &str, factor: &str| {
            vec![
                r.name().to_owned(),
                r.unit().to_owned(),
                num(ix.variance),
                kind.to_owned(),
                name.to_owned(),
                factor.to_owned(),
            ]
        };
        for row in 0..setup.subjects.rows() {
            let kind = if is_input(setup, row) {
                "input"
            } else {
                "group"
            };
            let factor = setup
                .inputs
                .get(row)
                .and_then(|i| i.factor.as_deref())
                .unwrap_or("");
            let mut line = head(kind, setup.subjects.name(row), factor);
            let (s, st) = (ix.first[row], ix.total[row]);
            line.extend([num(s.value), num(s.u), num(st.value), num(st.u)]);
            line.push(flag_of(s.sign()));
            rows.push(line);
        }
        for (kind, i) in [("sum_first", ix.sum_first), ("interaction", ix.interaction)] {
            let mut line = head(kind, kind, "");
            line.extend([num(i.value), num(i.u), String::new(), String::new()]);
            line.push(flag_of(i.sign()));
            rows.push(line);
        }
    }
    for row in rows {
        // writing to memory cannot fail
        let _ = w.write_record(&row);
    }
    w.into_inner()
        .ok()
        .and_then(|b| String::from_utf8(b).ok())
        .unwrap_or_default()
}

fn flag_of(sign: Sign) -> String {
    sign.flag().unwrap_or("").to_owned()
}
