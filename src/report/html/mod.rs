//! `deltatol report`: one self-contained HTML page (inline SVG and CSS, a
//! few lines of optional script to sort tables; no network, fonts or
//! files) with the study's figures, and each figure as its own SVG.
//!
//! The page is drawn from a [`Report`]: the run's JSON report read back
//! into types ([`model`]), whatever the input was (a preset run now, state
//! files merged, or a JSON file), plus what only a run's tables hold (the
//! histograms, [`Tables`]), the workspace map of the worst configuration
//! and `optimize`'s answer. `commands::report_input` makes a `Report` from the command's
//! input; [`render`] writes the page. Nothing in it depends on the time,
//! the machine or its fonts: the same input gives the same bytes.
//!
//! The sections are [`SECTIONS`], in order; each reads the `Report` and
//! writes into a [`Doc`]. A new kind of result (Sobol indices, a
//! comparison of two designs) adds its data to `Report` (read from its
//! JSON, as the run's is) and its section function to the list.

pub mod allocation;
pub mod axis;
pub mod colour;
pub mod compare;
pub mod distributions;
pub mod effects;
pub mod model;
pub mod sobol;
pub mod svg;
pub mod tables;
pub mod workspace;

use std::fmt::Write;
use std::sync::Arc;

use crate::mc::StatsTable;
use crate::study::Response;
use distributions::Series;
use model::{AllocationJson, Nan, RunJson};
use svg::escape;
use workspace::MapFigure;

const STYLE: &str = include_str!("style.css");
const SCRIPT: &str = include_str!("sort.js");

/// What the page is drawn from.
pub struct Report {
    pub run: RunJson,
    /// The deltatol version that made the run, and the SHA-256 of the
    /// study as preset TOML.
    pub version: String,
    pub preset_sha256: String,
    /// A run's tables (from a preset or state files; a JSON report has none).
    pub tables: Option<Tables>,
    /// The workspace map, or why there is none.
    pub map: Result<MapFigure, String>,
    /// `optimize`'s answer (`--allocation`), or why there is none (`None`:
    /// not asked for).
    pub allocation: Option<Result<AllocationJson, String>>,
}

impl Report {
    /// The report of a run's snapshot: its JSON report read back and its
    /// tables; `map` says why there is no map until one is made (the
    /// caller may make it), and there is no allocation.
    pub fn of_snapshot(
        snapshot: &crate::mc::Snapshot,
        source: &str,
        missing_shards: Option<&[u32]>,
        map: String,
    ) -> Result<Report, String> {
        let mut json = crate::report::json::RunReport::new(snapshot, source);
        json.missing_shards = missing_shards.map(<[u32]>::to_vec);
        let value = serde_json::to_value(&json).map_err(|e| format!("the report: {e}"))?;
        let run: RunJson =
            serde_json::from_value(value).map_err(|e| format!("the report read back: {e}"))?;
        let tables = Tables {
            table: Arc::clone(&snapshot.table),
            uncalibrated: crate::mc::calibrated::view::uncalibrated_table(
                &snapshot.study,
                &snapshot.table,
            ),
        };
        Ok(Report {
            version: run.deltatol.clone().unwrap_or_default(),
            preset_sha256: run.preset_sha256.clone().unwrap_or_default(),
            run,
            tables: Some(tables),
            map: Err(map),
            allocation: None,
        })
    }
}

/// The statistics tables of a run: histogram counts per configuration.
pub struct Tables {
    pub table: Arc<StatsTable>,
    /// A calibrated study's uncalibrated statistics of the same robots.
    pub uncalibrated: Option<StatsTable>,
}

/// What the command asked for.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Configurations whose histograms join the worst and the best (indices).
    pub configs: Vec<usize>,
    /// The responses drawn (empty: every response of the run).
    pub responses: Vec<String>,
}

/// One figure: its file name's stem, its SVG, and its caption (text).
pub struct Figure {
    pub id: String,
    pub svg: String,
    pub caption: String,
}

impl Figure {
    pub fn new(id: String, svg: String, caption: String) -> Figure {
        Figure { id, svg, caption }
    }
}

/// The page and its figures.
pub struct Rendered {
    pub html: String,
    pub figures: Vec<Figure>,
}

/// A unit as people read it.
pub fn unit_label(unit: &str) -> &str {
    match unit {
        "um" => "µm",
        other => other,
    }
}

/// The page being written: sections, their table of contents, figures.
pub struct Doc {
    body: String,
    toc: Vec<(String, String)>,
    figures: Vec<Figure>,
}

impl Doc {
    /// Starts a section (closing the one before).
    fn section(&mut self, id: &str, title: &str) {
        if !self.toc.is_empty() {
            self.body.push_str("</section>\n");
        }
        let _ = write!(self.body, "<section id=\"{id}\"><h2>{}</h2>", escape(title));
        self.toc.push((id.to_string(), title.to_string()));
    }

    fn h3(&mut self, title: &str) {
        let _ = write!(self.body, "<h3>{}</h3>", escape(title));
    }

    fn p(&mut self, text: &str) {
        let _ = write!(self.body, "<p>{}</p>", escape(text));
    }

    fn note(&mut self, text: &str) {
        let _ = write!(self.body, "<p class=\"note\">{}</p>", escape(text));
    }

    /// A figure, inline, with its caption; kept for `--svg`.
    fn figure(&mut self, f: Figure) {
        let _ = write!(
            self.body,
            "<figure id=\"fig-{}\">{}<figcaption>{}</figcaption></figure>",
            f.id,
            f.svg,
            escape(&f.caption)
        );
        self.figures.push(f);
    }
}

/// A section of the page.
type Section = fn(&Report, &Options, &mut Doc);

/// The sections, in order (see the module's documentation).
pub const SECTIONS: &[Section] = &[
    study_section,
    checks_section,
    response_sections,
    sobol_section,
    configurations_section,
    map_section,
    calibration_section,
    allocation_section,
];

/// The responses drawn: those asked for, else every response of the run.
fn responses(report: &Report, options: &Options) -> Vec<String> {
    if options.responses.is_empty() {
        report.run.responses.clone()
    } else {
        options.responses.clone()
    }
}

/// The response and statistic the map (and the calibrated comparison)
/// shows: the first asked-for response, else the first check's, else `et`
/// (or the first response); the check's statistic, else the analysis'.
pub fn map_subject(run: &RunJson, options: &Options) -> (String, String) {
    let analysed = run.statistic().to_string();
    if let Some(r) = options.responses.first() {
        return (r.clone(), analysed);
    }
    if let Some(c) = run.checks.first() {
        return (c.response.clone(), c.statistic.clone());
    }
    let r = if run.responses.iter().any(|r| r == "et") {
        "et".to_string()
    } else {
        run.responses
            .first()
            .cloned()
            .unwrap_or_else(|| "et".into())
    };
    (r, analysed)
}

/// Writes the page of `report`.
pub fn render(report: &Report, options: &Options) -> Rendered {
    let mut doc = Doc::new();
    for section in SECTIONS {
        section(report, options, &mut doc);
    }
    let run = &report.run;
    doc.page(
        &report.version,
        &format!("Tolerance study {}", run.preset),
        &run.description,
        "deltatol report",
    )
}

impl Doc {
    /// An empty page.
    pub(crate) fn new() -> Doc {
        Doc {
            body: String::with_capacity(1 << 20),
            toc: Vec::new(),
            figures: Vec::new(),
        }
    }

    /// The whole page: `heading` and `description` above the table of
    /// contents and the sections; `command` made it.
    pub(crate) fn page(
        mut self,
        version: &str,
        heading: &str,
        description: &str,
        command: &str,
    ) -> Rendered {
        // the last section's end
        if !self.toc.is_empty() {
            self.body.push_str("</section>\n");
        }
        let mut html = String::with_capacity(self.body.len() + 8192);
        let _ = write!(
            html,
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
             <meta name=\"generator\" content=\"deltatol {}\">\
             <title>deltatol report: {}</title><style>{STYLE}</style></head>\n<body>\
             <header><h1>{}</h1><p class=\"desc\">{}</p></header>\n<nav><ol>",
            escape(version),
            escape(heading),
            escape(heading),
            escape(description)
        );
        for (id, title) in &self.toc {
            let _ = write!(html, "<li><a href=\"#{id}\">{}</a></li>", escape(title));
        }
        html.push_str("</ol></nav>\n");
        html.push_str(&self.body);
        let _ = write!(
            html,
            "<footer><p>u is the Monte Carlo standard uncertainty (the spread of a value over \
             seeds, by batch means); a value is written with u to two significant digits. Made by \
             <code>{}</code>: every number in a figure is also in its elements' \
             <code>data-</code> attributes and tooltips.</p></footer>\n<script>",
            escape(command)
        );
        html.push_str(SCRIPT);
        html.push_str("</script></body></html>\n");
        Rendered {
            html,
            figures: self.figures,
        }
    }
}

fn study_section(r: &Report, _: &Options, doc: &mut Doc) {
    doc.section("study", "The study");
    tables::manifest(r, &mut doc.body);
    tables::study(&r.run, &mut doc.body);
}

fn checks_section(r: &Report, _: &Options, doc: &mut Doc) {
    doc.section("checks", "Checks");
    tables::checks(&r.run, &mut doc.body);
}

fn response_sections(r: &Report, options: &Options, doc: &mut Doc) {
    let run = &r.run;
    if run.factors.is_empty() {
        return;
    }
    for response in responses(r, options) {
        doc.section(
            &format!("response-{response}"),
            &format!("Effects on {response}"),
        );
        let Some(a) = run.analysis.get(&response) else {
            doc.note("No analysis: some configuration had no feasible trial.");
            continue;
        };
        if run.configs.iter().any(|c| {
            let n = c.stats.get(&response).map_or(0, |s| s.n);
            c.infeasible as f64 > 0.01 * (n + c.infeasible) as f64
        }) {
            doc.note(
                "More than 1 % of the trials of some configuration are infeasible: their \
                 statistics leave those trials out, so no effect should be read as significant.",
            );
        }
        doc.figure(effects::pareto(run, &response, a));
        doc.figure(effects::half_normal(run, &response, a));
        doc.figure(effects::main_effects(run, &response, a));
        match effects::interactions(run, &response, a) {
            Some(f) => doc.figure(f),
            None => doc.p("No two-factor interaction is significant: no interaction plot."),
        }
        doc.h3(&format!("ANOVA of {response} {}", a.statistic));
        tables::anova(a, &mut doc.body);
    }
}

/// The configurations whose histograms are drawn for `response`: the
/// worst, the best and those asked for (each once), with their names.
fn chosen(run: &RunJson, response: &str, options: &Options) -> Vec<(usize, String)> {
    let stat = run.statistic();
    let worst = run.worst_config(response, stat);
    let best = run.best_config(response, stat);
    if run.configs.len() == 1 {
        return vec![(0, format!("configuration {}", run.configs[0].label))];
    }
    let mut out = vec![(worst, format!("worst {}", run.configs[worst].label))];
    if best != worst {
        out.push((best, format!("best {}", run.configs[best].label)));
    }
    for &c in &options.configs {
        if out.iter().all(|(k, _)| *k != c) {
            out.push((c, format!("asked {}", run.configs[c].label)));
        }
    }
    out
}

fn histogram_series(
    run: &RunJson,
    table: &StatsTable,
    response: &str,
    configs: &[(usize, String)],
    uncalibrated: bool,
) -> Vec<Series> {
    let Some(ri) = Response::parse(response).and_then(|r| table.response_index(r)) else {
        return Vec::new();
    };
    configs
        .iter()
        .filter_map(|(c, name)| {
            let config = run.configs.get(*c)?;
            let stats = if uncalibrated {
                config.uncalibrated.as_ref()?.get(response)?
            } else {
                config.stats.get(response)?
            };
            Some(Series {
                name: name.clone(),
                config: config.label.clone(),
                histogram: table.histogram(*c, ri),
                p95: stats.p95.nan(),
                p95_u: stats.u.p95.nan(),
            })
        })
        .collect()
}

fn configurations_section(r: &Report, options: &Options, doc: &mut Doc) {
    let run = &r.run;
    doc.section("configurations", "Configurations");
    let stat = run.statistic();
    doc.p(&format!(
        "{} configuration{}, each response's {stat} ± u (click a column's header to sort; the \
         order is the design's).",
        run.configs.len(),
        if run.configs.len() == 1 { "" } else { "s" }
    ));
    doc.body.push_str("<div class=\"scroll\">");
    tables::configurations(run, &responses(r, options), &mut doc.body);
    doc.body.push_str("</div>");
    let Some(t) = &r.tables else {
        doc.note(
            "The histograms need the run's counts, which a JSON report does not hold: \
             `deltatol report PRESET` (or the run's state files) draws them.",
        );
        return;
    };
    for response in responses(r, options) {
        let configs = chosen(run, &response, options);
        let series = histogram_series(run, &t.table, &response, &configs, false);
        if series.is_empty() {
            continue;
        }
        let which = if run.configs.len() == 1 {
            "of the one configuration".to_string()
        } else {
            format!("of the worst and the best configuration by {stat}")
        };
        let caption = format!(
            "The error {response} {which}{}, as \
             densities (trials per {} per trial) on one axis; dashed verticals mark each one's \
             95th percentile of |{response}|{}.",
            if options.configs.is_empty() {
                ""
            } else {
                " and those asked for"
            },
            unit_label(run.unit(&response)),
            if distributions::is_magnitude(&response) {
                ""
            } else {
                " (at ±p95)"
            }
        );
        doc.figure(distributions::histograms(
            run.unit(&response),
            &response,
            &series,
            format!("{response}-histogram"),
            "Error histograms",
            caption,
        ));
    }
}

fn map_section(r: &Report, _: &Options, doc: &mut Doc) {
    doc.section("map", "Workspace map");
    match &r.map {
        Ok(m) => match workspace::map_figure(m) {
            Some(f) => doc.figure(f),
            None => doc.note("The map holds no such response."),
        },
        Err(why) => doc.note(why),
    }
}

fn calibration_section(r: &Report, options: &Options, doc: &mut Doc) {
    let run = &r.run;
    if run.calibration.is_none() {
        return;
    }
    doc.section("calibration", "Calibration");
    let (response, statistic) = map_subject(run, options);
    let worst = run.worst_config(&response, &statistic);
    let best = run.best_config(&response, &statistic);
    let mut shown = vec![(worst, "worst")];
    if best != worst {
        shown.push((best, "best"));
    }
    if let Some(t) = &r.tables
        && let Some(u) = &t.uncalibrated
    {
        for resp in responses(r, options) {
            let name = |what: &str| format!("{what} {}", run.configs[worst].label);
            let mut series =
                histogram_series(run, &t.table, &resp, &[(worst, name("calibrated"))], false);
            series.extend(histogram_series(
                run,
                u,
                &resp,
                &[(worst, name("uncalibrated"))],
                true,
            ));
            if series.len() < 2 {
                continue;
            }
            let caption = format!(
                "The error {resp} of configuration {} (the worst by {response} {statistic}), \
                 its robots calibrated and the same robots uncalibrated, on one axis; dashed \
                 verticals mark the 95th percentiles.",
                run.configs[worst].label
            );
            doc.figure(distributions::histograms(
                run.unit(&resp),
                &resp,
                &series,
                format!("{resp}-calibrated-histogram"),
                "Calibrated and uncalibrated",
                caption,
            ));
        }
    } else {
        doc.note(
            "The calibrated and uncalibrated histograms need the run's counts, which a JSON \
             report does not hold: `deltatol report PRESET` (or the run's state files) draws them.",
        );
    }
    if let Some(f) = distributions::calibrated_scatter(run, &response, &statistic) {
        doc.figure(f);
    }
    let roles: Vec<(usize, &str)> = shown.iter().map(|&(c, role)| (c, role)).collect();
    if let Some(f) = distributions::fit_scatter(run, &roles) {
        doc.figure(f);
    }
    doc.h3("The fits per configuration");
    doc.body.push_str("<div class=\"scroll\">");
    tables::calibration(run, &mut doc.body);
    doc.body.push_str("</div>");
}

fn allocation_section(r: &Report, _: &Options, doc: &mut Doc) {
    let Some(a) = &r.allocation else { return };
    doc.section("allocation", "Tolerance allocation");
    match a {
        Ok(a) => {
            allocation::tables(a, &mut doc.body);
            for k in 0..a.checks.len() {
                if let Some(f) = allocation::contributions(a, k) {
                    doc.figure(f);
                }
            }
            doc.figure(allocation::cost(a));
        }
        Err(why) => doc.note(why),
    }
}

/// `[analysis] sobol = true`: the Sobol indices beside the factorial analysis.
fn sobol_section(r: &Report, options: &Options, doc: &mut Doc) {
    let Some(s) = &r.run.sobol else { return };
    doc.section("sobol", "Sobol indices");
    let shown = responses(r, options);
    sobol::table(s, &shown, &mut doc.body);
    for response in &shown {
        if let Some(f) = sobol::bars(s, response) {
            doc.figure(f);
        }
    }
}
