//! The editable fields of the explorer: the setup pane's rows, the checks
//! view's cells and the analysis view's settings; how each cell reads as
//! text, and how an edit is parsed into a new study.
//!
//! The sections, their order, row labels and cells come from the study's
//! definitions (`crate::study::schema`: a table's `Def::section` title and
//! rank, a setting's `Def::tui` label; the analysis view shows the
//! `[analysis]` settings with a label; a check's cells are its
//! [`CheckKey`]s); only the lists (factors, fixed tolerances, checks) are
//! laid out here, and the factors' costs (their [`FactorKey::is_cost`]
//! settings), one row per factor after the sections. Parsing a cell is the
//! setting type's (`Value::set_cell`), but for two editing conventions of
//! the costs: an empty `a`, `b` or `k` removes the cost model, and Enter
//! on `grades` goes through the grade systems and back to none;
//! validation is `Study::validate`'s, never rules of our own.

use crate::study::cost::cost_keys;
use crate::study::schema::{Cell, Choice, Def, KeyPath, Table, Value, number_text};
use crate::study::{
    Check, CheckKey, Distribution, EncodersKey, Factor, FactorKey, GradeSystem, MonteCarloKey,
    Param, Response, Statistic, Study, StudyKey,
};

/// One editable cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    FactorName(usize),
    FactorParam(usize),
    FactorLow(usize),
    FactorHigh(usize),
    FactorDist(usize),
    /// A setting of the allocation of factor `.0` (a [`FactorKey::is_cost`]
    /// key: `cost` a, b, k, `grades`, `grade_costs`, `min`, `max`).
    FactorCost(usize, FactorKey),
    ToleranceWidth(usize),
    ToleranceDist(usize),
    /// Cell `.1` of a setting of the study's tables (per-chain values have
    /// three cells, 0..3; others one).
    Setting(StudyKey, u8),
    /// A setting of check `.0` (0-based), in the checks view.
    Check(usize, CheckKey),
}

/// The settings the explorer and its tests name directly.
#[allow(non_upper_case_globals)]
impl Field {
    pub const EncoderSlider: Field = Field::Setting(StudyKey::Encoders(EncodersKey::Slider), 0);
    pub const EncoderWrist: Field = Field::Setting(StudyKey::Encoders(EncodersKey::Wrist), 0);
    pub const Positions: Field = Field::Setting(StudyKey::MonteCarlo(MonteCarloKey::Positions), 0);
    pub const Samples: Field = Field::Setting(StudyKey::MonteCarlo(MonteCarloKey::Samples), 0);
    pub const Replicates: Field =
        Field::Setting(StudyKey::MonteCarlo(MonteCarloKey::Replicates), 0);
    pub const Seed: Field = Field::Setting(StudyKey::MonteCarlo(MonteCarloKey::Seed), 0);
    pub const CommonRandomNumbers: Field =
        Field::Setting(StudyKey::MonteCarlo(MonteCarloKey::CommonRandomNumbers), 0);
}

/// A row of the setup pane: a section title (no cells) or a label with cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub label: String,
    pub cells: Vec<Field>,
    pub section: bool,
}

fn section(label: impl Into<String>) -> Row {
    Row {
        label: label.into(),
        cells: Vec::new(),
        section: true,
    }
}

fn row(label: impl Into<String>, cells: Vec<Field>) -> Row {
    Row {
        label: label.into(),
        cells,
        section: false,
    }
}

/// The sections of the study shown in the explorer, by rank: each
/// top-level definition with a title, and the settings under it.
fn sections() -> Vec<(&'static Def, Vec<StudyKey>)> {
    let mut out: Vec<(&'static Def, Vec<StudyKey>)> = Vec::new();
    for leaf in Study::leaves() {
        let mut defs = Vec::new();
        Study::defs_to(leaf, &mut defs);
        let Some(top) = defs.first().copied() else {
            continue;
        };
        match out.iter_mut().find(|(d, _)| std::ptr::eq(*d, top)) {
            Some((_, leaves)) => leaves.push(leaf),
            None => out.push((top, vec![leaf])),
        }
    }
    out.retain(|(d, _)| d.tui.is_some());
    out.sort_by_key(|(d, _)| d.rank);
    out
}

/// The label of a setting in the explorer (`None`: not shown).
fn label_of(key: StudyKey) -> Option<&'static str> {
    let mut defs = Vec::new();
    Study::defs_to(key, &mut defs);
    defs.last().and_then(|d| d.tui)
}

/// The label of a field of the checks or analysis view: its setting's
/// explorer label, or a check's key.
pub fn label(study: &Study, field: Field) -> String {
    match field {
        Field::Setting(key, _) => label_of(key).unwrap_or_default().to_string(),
        Field::Check(i, key) => study
            .checks
            .get(i)
            .map_or("", |c| c.def(key).key)
            .to_string(),
        _ => String::new(),
    }
}

/// The settings the analysis view edits: those of `[analysis]` with an
/// explorer label, in the schema's order.
pub fn analysis_fields() -> Vec<Field> {
    Study::leaves()
        .into_iter()
        .filter(|k| matches!(k, StudyKey::Analysis(_)) && label_of(*k).is_some())
        .map(|k| Field::Setting(k, 0))
        .collect()
}

/// `1 et p95 ≤ 300 um`: check `i` (0-based) as the panes number it.
pub fn check_name(i: usize, c: &crate::study::Check) -> String {
    format!(
        "{} {} {} ≤ {} {}",
        i + 1,
        c.response,
        c.statistic,
        crate::report::number::sig(c.limit),
        c.response.unit()
    )
}

/// The cells of check `i`, left to right.
pub fn check_cells(i: usize) -> [Field; 3] {
    CheckKey::ALL.map(|k| Field::Check(i, k))
}

/// The check `a` adds: the first response the study simulates that no
/// check covers yet (`et` first), on p95, limited to `limit` (the caller
/// passes the worst value on screen), else 100 µm or arcsec.
pub fn new_check(study: &Study, limit: Option<f64>) -> Check {
    let responses = study.responses();
    let uncovered = |r: &&Response| !study.checks.iter().any(|c| c.response == **r);
    let response = responses
        .iter()
        .filter(uncovered)
        .find(|r| **r == Response::Et)
        .or_else(|| responses.iter().find(uncovered))
        .copied()
        .unwrap_or(Response::Et);
    Check {
        response,
        statistic: Statistic::P95,
        limit: limit.filter(|l| l.is_finite() && *l > 0.0).unwrap_or(100.0),
    }
}

/// The rows of the setup pane for `study`, top to bottom: the sections of
/// the schema by rank, then the costs of the factors (the allocation's
/// settings, for `O`).
pub fn rows(study: &Study) -> Vec<Row> {
    let mut out = sections_rows(study);
    cost_rows(study, &mut out);
    out
}

/// The title of the costs section.
pub const COSTS_TITLE: &str = "Costs for the allocation (O): a + b/t^k, or grades";

/// One row per factor: its allocation settings, labelled by its name.
fn cost_rows(study: &Study, out: &mut Vec<Row>) {
    if study.factors.is_empty() {
        return;
    }
    out.push(section(COSTS_TITLE));
    let keys = cost_keys();
    for (i, f) in study.factors.iter().enumerate() {
        out.push(row(
            f.name.clone(),
            keys.iter().map(|k| Field::FactorCost(i, *k)).collect(),
        ));
    }
}

/// The column title of an allocation setting: its key (`a`, `grades`).
pub fn cost_title(key: FactorKey) -> &'static str {
    let mut defs = Vec::new();
    Factor::defs_to(key, &mut defs);
    defs.last().map_or("", |d| d.key)
}

/// `cost.b`: an allocation setting's key under its factor.
pub fn cost_key_path(key: FactorKey) -> KeyPath {
    KeyPath::root().then::<Factor>(key)
}

fn sections_rows(study: &Study) -> Vec<Row> {
    let mut out = Vec::new();
    for (def, leaves) in sections() {
        let title = def.tui.unwrap_or(def.key);
        match leaves.as_slice() {
            [StudyKey::Factors] => factor_rows(study, title, &mut out),
            [StudyKey::Tolerances] => tolerance_rows(study, title, &mut out),
            _ => {
                if matches!(leaves.first(), Some(StudyKey::Encoders(_))) {
                    out.push(section(format!("{title} ({})", encoder_note(study))));
                } else if matches!(leaves.first(), Some(StudyKey::Design(_))) {
                    out.push(section(design_title(study)));
                } else if matches!(leaves.first(), Some(StudyKey::Calibration(_))) {
                    out.push(section(calibration_title(study)));
                } else {
                    out.push(section(title));
                }
                for key in leaves {
                    let Some(label) = label_of(key) else { continue };
                    let n = study.cell(key).map_or(1, |c| c.texts().len().max(1));
                    let cells = (0..n.min(usize::from(u8::MAX)))
                        .map(|c| Field::Setting(key, c as u8))
                        .collect();
                    out.push(row(label, cells));
                }
            }
        }
    }
    out
}

/// The calibration section's title: the method the study runs now, its
/// probe pattern and the fit's condition number.
fn calibration_title(study: &Study) -> String {
    match crate::report::calibration::calibration_report(study) {
        Some(r) => format!(
            "Calibration: method {} ({} parameters) from {}, condition number {}",
            r.method,
            r.parameters.len(),
            r.pattern,
            crate::report::number::sig(r.condition)
        ),
        None => "Calibration: method none, the robots uncalibrated".into(),
    }
}

/// The design section's title: what the study runs now.
fn design_title(study: &Study) -> String {
    match study.design() {
        Ok(d) if d.is_full() => format!(
            "Design: full {} (set runs, resolution or generators for a fraction)",
            d.fraction_name()
        ),
        Ok(d) => {
            let gens: Vec<String> = d.generators().iter().map(|g| g.text(d.factors())).collect();
            format!("Design: {}; {}", d.headline(), gens.join(", "))
        }
        Err(e) => format!("Design: {}", e.message),
    }
}

fn factor_rows(study: &Study, title: &str, out: &mut Vec<Row>) {
    out.push(section(format!(
        "{title}: {} → {} configurations (a add, d delete)",
        study.factors.len(),
        study.configurations()
    )));
    for i in 0..study.factors.len() {
        out.push(row(
            format!("{}", char::from(b'a' + (i as u8 % 26))),
            vec![
                Field::FactorName(i),
                Field::FactorParam(i),
                Field::FactorLow(i),
                Field::FactorHigh(i),
                Field::FactorDist(i),
            ],
        ));
    }
}

/// The fixed tolerances, one row per parameter: the chains of a per-chain
/// parameter share a row (`link_length 1 2 3`), their half-widths first,
/// then their distributions; each cell is still its own tolerance's.
fn tolerance_rows(study: &Study, title: &str, out: &mut Vec<Row>) {
    if study.tolerances.is_empty() {
        return;
    }
    out.push(section(title));
    // (base name, members), in the order of each base's first tolerance
    let mut groups: Vec<(&'static str, Vec<usize>)> = Vec::new();
    for (i, t) in study.tolerances.iter().enumerate() {
        let chained = t.param.index().is_some();
        match groups
            .iter_mut()
            .find(|(base, m)| chained && *base == t.param.base_name() && is_chained(study, m))
        {
            Some((_, members)) => members.push(i),
            None => groups.push((t.param.base_name(), vec![i])),
        }
    }
    for (_, mut members) in groups {
        members.sort_by_key(|i| study.tolerances[*i].param.index());
        let label = match members.as_slice() {
            [one] => study.tolerances[*one].param.to_string(),
            _ => {
                let indices: Vec<String> = members
                    .iter()
                    .filter_map(|i| study.tolerances[*i].param.index())
                    .map(|c| (c + 1).to_string())
                    .collect();
                format!(
                    "{} {}",
                    study.tolerances[members[0]].param.base_name(),
                    indices.join(" ")
                )
            }
        };
        let cells = members
            .iter()
            .map(|i| Field::ToleranceWidth(*i))
            .chain(members.iter().map(|i| Field::ToleranceDist(*i)))
            .collect();
        out.push(row(label, cells));
    }
}

/// Whether the tolerances `members` are of a per-chain parameter.
fn is_chained(study: &Study, members: &[usize]) -> bool {
    members
        .iter()
        .all(|i| study.tolerances[*i].param.index().is_some())
}

/// Which factors vary the encoders, or how to make one.
fn encoder_note(study: &Study) -> String {
    let varied = |p: Param| study.factors.iter().find(|f| f.param.conflicts_with(p));
    match (
        varied(Param::SliderEncoder(None)),
        varied(Param::WristEncoder(None)),
    ) {
        (None, None) => "a: make one a factor".to_string(),
        (s, w) => s
            .into_iter()
            .chain(w)
            .map(|f| format!("{} varies {}", f.name, f.param))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The factor setting a factor cell edits.
fn factor_key(field: Field) -> Option<(usize, FactorKey)> {
    match field {
        Field::FactorName(i) => Some((i, FactorKey::Name)),
        Field::FactorParam(i) => Some((i, FactorKey::Param)),
        Field::FactorLow(i) => Some((i, FactorKey::Low)),
        Field::FactorHigh(i) => Some((i, FactorKey::High)),
        Field::FactorDist(i) => Some((i, FactorKey::Distribution)),
        Field::FactorCost(i, key) => Some((i, key)),
        _ => None,
    }
}

/// Whether Enter cycles the value instead of opening a text editor.
pub fn is_choice(field: Field) -> bool {
    match field {
        Field::ToleranceDist(_) => true,
        Field::ToleranceWidth(_) => false,
        Field::Setting(key, _) => Study::default()
            .cell_mut(key)
            .is_some_and(|c| c.is_choice()),
        Field::Check(_, key) => new_check(&Study::default(), None).cell(key).is_choice(),
        _ => factor_key(field)
            .is_some_and(|(_, k)| Factor::default().cell(k).is_some_and(|c| c.is_choice())),
    }
}

/// Numbers as the preset files write them: shortest round-trip form.
pub fn num(x: f64) -> String {
    number_text(x)
}

fn first(texts: Vec<String>) -> String {
    texts.into_iter().next().unwrap_or_default()
}

/// The text of a cell.
pub fn text(study: &Study, field: Field) -> String {
    match field {
        Field::ToleranceWidth(i) => study
            .tolerances
            .get(i)
            .map(|t| first(t.half_width.cells()))
            .unwrap_or_default(),
        Field::ToleranceDist(i) => study
            .tolerances
            .get(i)
            .map(|t| first(t.distribution.cells()))
            .unwrap_or_default(),
        Field::Setting(key, cell) => study
            .cell(key)
            .and_then(|c| c.texts().into_iter().nth(usize::from(cell)))
            .unwrap_or_default(),
        Field::Check(i, key) => study
            .checks
            .get(i)
            .map(|c| first(c.cell(key).texts()))
            .unwrap_or_default(),
        _ => factor_key(field)
            .and_then(|(i, k)| study.factors.get(i)?.cell(k))
            .map(|c| first(c.texts()))
            .unwrap_or_default(),
    }
}

/// Types `text` into `cell` of `value`, or cycles it if it is a choice.
fn edit(value: &mut dyn Cell, cell: usize, text: &str) -> Result<(), String> {
    if value.is_choice() {
        value.cycle();
        Ok(())
    } else {
        value.set_text(cell, text)
    }
}

/// Writes `text` into `field` of `study`. Only parsing errors come back
/// here; the caller validates the whole study afterwards.
pub fn apply(study: &mut Study, field: Field, text: &str) -> Result<(), String> {
    let missing = || "that row no longer exists".to_string();
    match field {
        Field::ToleranceWidth(i) => {
            let t = study.tolerances.get_mut(i).ok_or_else(missing)?;
            edit(&mut t.half_width, 0, text)
        }
        Field::ToleranceDist(i) => {
            let t = study.tolerances.get_mut(i).ok_or_else(missing)?;
            edit(&mut t.distribution, 0, text)
        }
        Field::Setting(key, cell) => {
            let value = study.cell_mut(key).ok_or_else(missing)?;
            edit(value, usize::from(cell), text)
        }
        Field::Check(i, CheckKey::Response) => {
            // the responses this study simulates, in turn (a check on
            // another is refused by the rules)
            let responses = study.responses();
            let c = study.checks.get_mut(i).ok_or_else(missing)?;
            let at = responses.iter().position(|r| *r == c.response);
            let next = at.map_or(0, |at| (at + 1) % responses.len());
            c.response = responses.get(next).copied().unwrap_or(c.response);
            Ok(())
        }
        Field::Check(i, key) => {
            let c = study.checks.get_mut(i).ok_or_else(missing)?;
            edit(c.cell_mut(key), 0, text)
        }
        Field::FactorCost(i, key) => {
            let f = study.factors.get_mut(i).ok_or_else(missing)?;
            match key {
                // an empty a, b or k: no cost model
                FactorKey::Cost(_) if text.trim().is_empty() => {
                    f.cost = None;
                    Ok(())
                }
                // Enter goes through the grade systems, then none
                FactorKey::Grades => {
                    let all = GradeSystem::all();
                    f.grades = match f.grades {
                        None => all.first().copied(),
                        Some(g) => all
                            .iter()
                            .position(|x| *x == g)
                            .and_then(|i| all.get(i + 1))
                            .copied(),
                    };
                    Ok(())
                }
                _ => {
                    let name = f.name.clone();
                    let value = f.cell_mut(key).ok_or_else(missing)?;
                    edit(value, 0, text)
                        .map_err(|e| format!("factor {name}: `{}`: {e}", cost_key_path(key)))
                }
            }
        }
        _ => {
            let (i, key) = factor_key(field).ok_or_else(missing)?;
            let value = study
                .factors
                .get_mut(i)
                .and_then(|f| f.cell_mut(key))
                .ok_or_else(missing)?;
            edit(value, 0, text)
        }
    }
}

fn unique_name(study: &Study, base: &str) -> String {
    if !study.factors.iter().any(|f| f.name == base) {
        return base.to_string();
    }
    (2..)
        .map(|n| format!("{base}{n}"))
        .find(|n| !study.factors.iter().any(|f| f.name == *n))
        .unwrap_or_else(|| base.to_string())
}

/// The factor `a` adds on `field`: an encoder row turns that encoder class
/// into a factor (low = its fixed value, high = twice it, or a small default
/// when it is 0); anywhere else the first parameter no factor or tolerance
/// varies yet.
pub fn new_factor(study: &Study, field: Option<Field>) -> Factor {
    let (param, base, fixed, default_high) = match field {
        Some(Field::EncoderSlider) => (
            Param::SliderEncoder(None),
            "enc_slider",
            study.encoders.slider_mm,
            0.01,
        ),
        Some(Field::EncoderWrist) => (
            Param::WristEncoder(None),
            "enc_wrist",
            study.encoders.wrist_deg,
            0.01,
        ),
        _ => {
            let mut candidates: Vec<Param> = Vec::new();
            for i in 0..3u8 {
                candidates.push(Param::LinkLength(Some(i)));
            }
            for i in 0..3u8 {
                candidates.push(Param::RailRadius(Some(i)));
            }
            for i in 0..3u8 {
                candidates.push(Param::PlatformRadius(Some(i)));
            }
            for i in 0..3u8 {
                candidates.push(Param::RailAngle(i));
            }
            candidates.push(Param::WristOffset);
            let used = |p: Param| {
                study.factors.iter().any(|f| f.param.conflicts_with(p))
                    || study.tolerances.iter().any(|t| t.param.conflicts_with(p))
            };
            let param = candidates
                .into_iter()
                .find(|p| !used(*p))
                .unwrap_or(Param::WristOffset);
            let low = 0.01;
            return Factor {
                name: unique_name(study, &format!("f{}", study.factors.len() + 1)),
                param,
                low,
                high: 0.05,
                distribution: Distribution::Uniform,
                ..Factor::default()
            };
        }
    };
    let (low, high) = if fixed > 0.0 {
        (fixed, 2.0 * fixed)
    } else {
        (0.0, default_high)
    };
    Factor {
        name: unique_name(study, base),
        param,
        low,
        high,
        distribution: Distribution::Uniform,
        ..Factor::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checks view's cells are the check's schema settings: their keys,
    /// texts, choices and parsing are the types'.
    #[test]
    fn check_cells_come_from_the_schema() {
        let mut s = Study::default();
        s.checks.push(new_check(&s, None));
        assert_eq!(s.checks[0].response, Response::Et);
        assert_eq!(s.checks[0].limit, 100.0);
        let [response, statistic, limit] = check_cells(0);
        assert_eq!(label(&s, limit), "max_um");
        assert_eq!(
            s.checks[0].key_path(0, CheckKey::Limit).to_string(),
            "check[1].max_um"
        );
        assert!(is_choice(response) && is_choice(statistic) && !is_choice(limit));
        // p95 → std: the statistics in their schema order
        apply(&mut s, statistic, "").unwrap();
        assert_eq!(s.checks[0].statistic, Statistic::Std);
        assert_eq!(text(&s, statistic), "std");
        // the responses this study simulates, in turn
        apply(&mut s, response, "").unwrap();
        assert_ne!(s.checks[0].response, Response::Et);
        assert!(s.responses().contains(&s.checks[0].response));
        apply(&mut s, limit, " 12.5 ").unwrap();
        assert_eq!(text(&s, limit), "12.5");
        assert_eq!(
            apply(&mut s, limit, "x").unwrap_err(),
            "`x` is not a number"
        );
        assert!(apply(&mut s, Field::Check(3, CheckKey::Limit), "1").is_err());
    }

    #[test]
    fn the_analysis_view_edits_alpha_and_pool_order_through_the_schema() {
        let mut s = Study::default();
        let fields = analysis_fields();
        let labels: Vec<String> = fields.iter().map(|f| label(&s, *f)).collect();
        assert_eq!(labels, ["alpha", "pool_order"]);
        assert_eq!(text(&s, fields[0]), "0.05");
        apply(&mut s, fields[1], "4").unwrap();
        assert_eq!(s.analysis.pool_order, 4);
        assert!(
            apply(&mut s, fields[0], "x")
                .unwrap_err()
                .contains("not a number")
        );
    }
}
