//! The files the explorer writes: a chosen configuration as a preset
//! without factors (`e`), and the whole edited study (`w`), with their
//! comment headers and default file names.
//!
//! Pure functions of the session; the runtime does the writing.

use std::path::Path;

use crate::preset;
use crate::report::html;
use crate::study::Response;

use super::session::Session;
use super::setup_fields;

/// `thesis` → `thesis`; `dir/my-study.toml` → `my-study`.
pub fn preset_stem(source: &str) -> String {
    let stem = Path::new(source)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("study");
    let clean: String = stem
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if clean.is_empty() {
        "study".into()
    } else {
        clean
    }
}

/// A treatment label as a file-name part: `(1)` → `1`.
pub fn label_for_file(label: &str) -> String {
    if label == "(1)" {
        "1".into()
    } else {
        label.to_string()
    }
}

/// The default path of the export of configuration `label`.
pub fn export_name(source: &str, label: &str) -> String {
    format!("{}-{}.toml", preset_stem(source), label_for_file(label))
}

/// The default path of the HTML design report.
pub fn report_name(source: &str) -> String {
    format!("{}-report.html", preset_stem(source))
}

/// The HTML design report of the results on screen (those so far, when
/// the run is still going or was stopped), without the workspace map,
/// which needs a run of its own: the page says how to make it.
pub fn report(session: &Session, chosen: Option<usize>) -> Result<String, String> {
    let Some(r) = session.results.as_ref() else {
        return Err("no results yet: run first".into());
    };
    let note = format!(
        "The explorer's report has no workspace map (it needs a run of its own): \
         `deltatol report {} --html FILE` makes the page with the map of the worst configuration.",
        session.source
    );
    let report = html::Report::of_snapshot(&r.snapshot, &session.source, None, note)?;
    let options = html::Options {
        configs: chosen.into_iter().collect(),
        responses: Vec::new(),
    };
    Ok(html::render(&report, &options).html)
}

/// The default path of the edited study.
pub fn preset_name(source: &str) -> String {
    format!("{}-edited.toml", preset_stem(source))
}

/// The export of configuration `config` of the results on screen: the
/// study the results came from, reduced to that configuration
/// (`Study::configuration_study`) and written afresh
/// ([`preset::export_toml`]: what the configuration uses, and none of the
/// source's comments, which tell of its design), with a generated header
/// naming the source, the levels, the seed and the key results.
pub fn configuration(session: &Session, config: usize) -> Option<String> {
    let r = session.results.as_ref()?;
    let study = &r.snapshot.study;
    let k = study.factors.len();
    let label = r.digest.label(config).to_string();
    let mc = &study.monte_carlo;
    let mut header = format!(
        "Configuration {label} of `{}` (study \"{}\"), exported by the deltatol explorer.\n",
        session.source, study.name
    );
    if k > 0 {
        let levels: Vec<String> = study
            .factors
            .iter()
            .enumerate()
            .map(|(j, f)| {
                format!(
                    "{} = ±{} {} ({})",
                    f.name,
                    setup_fields::num(study.factor_half_width(j, config)),
                    f.param.unit(),
                    if r.digest.high(config, j) {
                        "high"
                    } else {
                        "low"
                    }
                )
            })
            .collect();
        header.push_str(&format!("Factor levels: {}\n", levels.join(", ")));
    }
    header.push_str(&format!(
        "seed {}, {} positions x {} samples x {} replicates, common random numbers {}\n",
        mc.seed,
        mc.positions,
        mc.samples,
        mc.replicates,
        if mc.common_random_numbers {
            "on"
        } else {
            "off"
        }
    ));
    let snap = &r.snapshot;
    let key: Vec<String> = [Response::Et, Response::Roll, Response::Pitch]
        .into_iter()
        .filter_map(|resp| {
            let ri = snap.table.response_index(resp)?;
            let s = r.digest.summary(config, ri)?;
            Some(format!(
                "{resp} std = {:.4} {u}, p95 = {:.4} {u}",
                s.std,
                s.p95,
                u = resp.unit()
            ))
        })
        .collect();
    header.push_str(&format!(
        "Results in the explorer ({}, round {} of {}{}): {}\n",
        snap.state.name(),
        snap.round,
        snap.rounds,
        if session.uncalibrated {
            ", the robots uncalibrated"
        } else {
            ""
        },
        key.join("; ")
    ));
    let exported = study.configuration_study(config);
    if k > 0 {
        header.push_str(
            "The factors are the fixed tolerances of [tolerances] at these levels; \
             the rest is the source study's.\n",
        );
    }
    let omitted: Vec<String> = exported.overridden().iter().map(|o| o.key_name()).collect();
    if !omitted.is_empty() {
        header.push_str(&format!(
            "Left out, as the tolerances set their quantity: {}.\n",
            omitted.join(", ")
        ));
    }
    header.push_str(
        "Written afresh: the comments of the source preset tell of its design, not of one \
         configuration.\n",
    );
    header.push_str("Reproduce with: deltatol run <this file>");
    Some(preset::export_toml(&exported, &header))
}

/// The edited study as a preset.
pub fn edited_study(session: &Session) -> String {
    let header = format!(
        "Study \"{}\" edited in the deltatol explorer, from `{}`.",
        session.study.name, session.source
    );
    preset::to_toml_from(session.origin.as_ref(), &session.study, &header)
}
