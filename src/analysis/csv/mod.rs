//! Reading a factorial experiment from CSV text (`deltatol analyze
//! <CSV>`): a small RFC 4180 reader (quotes, `""` escapes, CRLF), factor
//! detection (−1/+1 or low/high columns, or the columns named by
//! `--factors`), `replicate`/`block` columns, the design the rows form —
//! the full 2^k design or a regular 2^(k−p) fraction, whose defining
//! relation is read off the rows ([`detect_fraction`]) — and the mapping
//! of the rows, in any order, to the design's run order (Yates order for a
//! full design). One [`FactorialData`] per response column.
//!
//! Every error is [`Error::Input`] and names the origin, and where it
//! applies the line and the column.

use std::collections::HashMap;

mod cells;

use cells::{Record, number, plus_minus, records, word};

use super::FactorialData;
use crate::design::{
    FractionalDesign, MAX_DESIGN_FACTORS, NotRegular, Term, detect_fraction, treatment_label,
};
use crate::error::Error;

/// Largest |value| of a response: the sums of squares must not overflow.
const MAX_VALUE: f64 = 1e150;

/// A column read as a response whose cells are nearly all levels is a
/// factor with a mistyped level: refused, naming the first cell that is not
/// a level, rather than silently analysed as a design with one factor less.
fn refuse_mistyped_level(
    rows: &[Record],
    col: usize,
    name: &str,
    origin: &str,
) -> Result<(), Error> {
    let is_level = |r: &Record| {
        let cell = r.fields[col].as_str();
        plus_minus(cell).or_else(|| word(cell)).is_some()
    };
    let levels = rows.iter().filter(|r| is_level(r)).count();
    // at least three quarters levels, and at least two of them
    if levels >= 2
        && 4 * levels >= 3 * rows.len()
        && let Some(bad) = rows.iter().find(|r| !is_level(r))
    {
        return Err(Error::input(format!(
            "{origin}:{}: column {name:?}: {:?} is not a level, but {levels} of the column's {} cells are \
             -1/+1: fix the level, or name the factors with --factors",
            bad.line,
            bad.fields[col],
            rows.len()
        )));
    }
    Ok(())
}

/// A factor column: its name, display labels and the level of every row.
struct Factor {
    name: String,
    low: String,
    high: String,
    high_in_row: Vec<bool>,
}

fn quote_list(values: &[&str]) -> String {
    values
        .iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads the levels of column `col` as a factor; `None` if it is not a
/// −1/+1 or low/high column. With `numbers`, two distinct numbers are also
/// accepted (the smaller is low) and anything else is an error.
fn read_factor(
    rows: &[Record],
    col: usize,
    name: &str,
    origin: &str,
    numbers: bool,
) -> Result<Option<Factor>, Error> {
    let cells = || rows.iter().map(|r| r.fields[col].as_str());
    if let Some(levels) = cells().map(plus_minus).collect::<Option<Vec<bool>>>() {
        return Ok(Some(Factor {
            name: name.to_string(),
            low: "-1".into(),
            high: "+1".into(),
            high_in_row: levels,
        }));
    }
    if let Some(levels) = cells().map(word).collect::<Option<Vec<bool>>>() {
        return Ok(Some(Factor {
            name: name.to_string(),
            low: "low".into(),
            high: "high".into(),
            high_in_row: levels,
        }));
    }
    if !numbers {
        return Ok(None);
    }
    // Two distinct numbers, each remembered with its first spelling.
    let mut distinct: Vec<(f64, &str)> = Vec::new();
    let mut values = Vec::with_capacity(rows.len());
    for row in rows {
        let cell = row.fields[col].as_str();
        let v = number(cell).filter(|v| v.is_finite()).ok_or_else(|| {
            Error::input(format!(
                "{origin}:{}: column {name:?}: {cell:?} is not a level (a factor's values are -1/+1, low/high or two numbers)",
                row.line
            ))
        })?;
        if !distinct.iter().any(|(d, _)| *d == v) {
            distinct.push((v, cell));
        }
        values.push(v);
    }
    if distinct.len() != 2 {
        let shown: Vec<&str> = distinct.iter().take(5).map(|(_, s)| *s).collect();
        let more = if distinct.len() > 5 { ", ..." } else { "" };
        return Err(Error::input(format!(
            "{origin}: factor column {name:?} has {} distinct values ({}{more}); a factor needs exactly two",
            distinct.len(),
            quote_list(&shown)
        )));
    }
    distinct.sort_by(|a, b| a.0.total_cmp(&b.0));
    let high_value = distinct[1].0;
    Ok(Some(Factor {
        name: name.to_string(),
        low: distinct[0].1.to_string(),
        high: distinct[1].1.to_string(),
        high_in_row: values.iter().map(|v| *v == high_value).collect(),
    }))
}

/// `configuration "ab" (A=+1, B=+1)`.
fn describe(config: usize, factors: &[Factor]) -> String {
    let levels: Vec<String> = factors
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let level = if config >> j & 1 == 1 {
                &f.high
            } else {
                &f.low
            };
            format!("{}={level}", f.name)
        })
        .collect();
    format!(
        "configuration \"{}\" ({})",
        treatment_label(config, factors.len()),
        levels.join(", ")
    )
}

/// A parsed experiment: the design the rows form and, per response column
/// (in column order), its observations in the design's run order.
#[derive(Clone, Debug)]
pub struct CsvExperiment {
    pub design: FractionalDesign,
    pub responses: Vec<(String, FactorialData)>,
}

/// Parses a full 2^k experiment; see the module doc. `factors` (from
/// `--factors`) names the factor columns, in the order that gives their bit
/// in the configuration index; without it, factors are the −1/+1 and
/// low/high columns in column order. Returns (column name, data) per
/// response column, in column order. Rows that form a fraction are
/// refused here; [`parse_experiment`] takes them.
pub fn parse_csv(
    text: &str,
    origin: &str,
    factors: Option<&[String]>,
) -> Result<Vec<(String, FactorialData)>, Error> {
    let experiment = parse_experiment(text, origin, factors)?;
    if !experiment.design.is_full() {
        return Err(Error::input(format!(
            "{origin}: the rows form a {} ({}), not a full design",
            experiment.design.headline(),
            experiment.design.defining_relation_text()
        )));
    }
    Ok(experiment.responses)
}

/// Parses a full or regular fractional experiment; see [`parse_csv`] for
/// the columns. A fraction's base factors are its first independent factor
/// columns.
pub fn parse_experiment(
    text: &str,
    origin: &str,
    factors: Option<&[String]>,
) -> Result<CsvExperiment, Error> {
    let mut all = records(text, origin)?;
    if all.is_empty() {
        return Err(Error::input(format!(
            "{origin}: empty file: a header row is needed"
        )));
    }
    let header_record = all.remove(0);
    let header = header_record.fields;
    let hl = header_record.line;
    // one pass with a map (a quadratic scan took 26 s on 200k columns); the
    // replicate and block columns are one name in any case
    let mut seen: HashMap<String, usize> = HashMap::with_capacity(header.len());
    for (i, name) in header.iter().enumerate() {
        if name.is_empty() {
            return Err(Error::input(format!(
                "{origin}:{hl}: column {} has no name",
                i + 1
            )));
        }
        let key = if ["replicate", "block"]
            .iter()
            .any(|w| w.eq_ignore_ascii_case(name))
        {
            name.to_ascii_lowercase()
        } else {
            name.clone()
        };
        if let Some(j) = seen.insert(key.clone(), i) {
            return Err(Error::input(format!(
                "{origin}:{hl}: column {key:?} appears twice (columns {} and {})",
                j + 1,
                i + 1
            )));
        }
    }
    let rows = all;
    if rows.is_empty() {
        return Err(Error::input(format!(
            "{origin}: no data rows after the header"
        )));
    }
    for row in &rows {
        if row.fields.len() != header.len() {
            return Err(Error::input(format!(
                "{origin}:{}: {} fields, but the header has {}",
                row.line,
                row.fields.len(),
                header.len()
            )));
        }
    }

    let is_named = |i: usize| factors.is_some_and(|f| f.iter().any(|n| *n == header[i]));
    let special = |word: &str| {
        header
            .iter()
            .enumerate()
            .position(|(i, h)| h.eq_ignore_ascii_case(word) && !is_named(i))
    };
    let replicate_col = special("replicate");
    let block_col = special("block");
    if replicate_col.is_some() && block_col.is_some() {
        return Err(Error::input(format!(
            "{origin}: both a \"replicate\" and a \"block\" column: use one of them"
        )));
    }
    let group_col = replicate_col.or(block_col);

    // Factor columns.
    let mut factor_cols: Vec<(usize, Factor)> = Vec::new();
    match factors {
        Some(names) => {
            for (i, name) in names.iter().enumerate() {
                if names[..i].contains(name) {
                    return Err(Error::input(format!(
                        "{origin}: --factors names {name:?} twice"
                    )));
                }
                let col = header.iter().position(|h| h == name).ok_or_else(|| {
                    Error::input(format!(
                        "{origin}: --factors names {name:?}, which is not a column (columns: {})",
                        header.join(", ")
                    ))
                })?;
                if let Some(f) = read_factor(&rows, col, name, origin, true)? {
                    factor_cols.push((col, f));
                }
            }
        }
        None => {
            for (col, name) in header.iter().enumerate() {
                if Some(col) == group_col {
                    continue;
                }
                if let Some(f) = read_factor(&rows, col, name, origin, false)? {
                    factor_cols.push((col, f));
                }
            }
        }
    }
    for (col, f) in &factor_cols {
        super::names::check_name(&f.name)
            .map_err(|m| Error::input(format!("{origin}:{hl}: column {}: {m}", col + 1)))?;
    }
    if factor_cols.is_empty() {
        return Err(Error::input(format!(
            "{origin}: no factor column (a factor column holds only -1/+1 or low/high; name others with --factors)"
        )));
    }
    let k = factor_cols.len();
    let column_list = || {
        let names: Vec<&str> = factor_cols.iter().map(|(_, f)| f.name.as_str()).collect();
        format!("{k} factor columns ({})", names.join(", "))
    };
    if k > MAX_DESIGN_FACTORS {
        return Err(Error::input(format!(
            "{origin}: {}; at most {MAX_DESIGN_FACTORS} are supported",
            column_list()
        )));
    }

    // Response columns and their values.
    let response_cols: Vec<usize> = (0..header.len())
        .filter(|c| Some(*c) != group_col && !factor_cols.iter().any(|(fc, _)| fc == c))
        .collect();
    if factors.is_none() {
        for &col in &response_cols {
            refuse_mistyped_level(&rows, col, &header[col], origin)?;
        }
    }
    if response_cols.is_empty() {
        return Err(Error::input(format!("{origin}: no response column")));
    }
    let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.len()); response_cols.len()];
    for row in &rows {
        for (v, &col) in values.iter_mut().zip(&response_cols) {
            let cell = &row.fields[col];
            let x = number(cell).ok_or_else(|| {
                Error::input(format!(
                    "{origin}:{}: column {:?}: {cell:?} is not a number",
                    row.line, header[col]
                ))
            })?;
            if !x.is_finite() {
                return Err(Error::input(format!(
                    "{origin}:{}: column {:?}: {cell:?} is not a finite number",
                    row.line, header[col]
                )));
            }
            if x.abs() >= MAX_VALUE {
                return Err(Error::input(format!(
                    "{origin}:{}: column {:?}: {cell} is too large: |value| must be below \
                     {MAX_VALUE:e}, or its square overflows (rescale the column)",
                    row.line, header[col]
                )));
            }
            v.push(x);
        }
    }

    let columns = column_list();
    let factor_list: Vec<Factor> = factor_cols.into_iter().map(|(_, f)| f).collect();
    let config_of: Vec<Term> = (0..rows.len())
        .map(|i| {
            factor_list
                .iter()
                .enumerate()
                .filter(|(_, f)| f.high_in_row[i])
                .fold(Term::IDENTITY, |t, (j, _)| t * Term::factor(j))
        })
        .collect();
    let names: Vec<String> = factor_list.iter().map(|f| f.name.clone()).collect();

    // Replicate or block labels: none empty, no configuration twice in one
    // group (checked before the design, as the rows name the problem).
    let groups = match group_col {
        Some(gc) => {
            let what = &header[gc];
            let mut labels: Vec<&str> = Vec::new();
            let mut label_of_row = Vec::with_capacity(rows.len());
            for row in &rows {
                let label = row.fields[gc].as_str();
                if label.is_empty() {
                    return Err(Error::input(format!(
                        "{origin}:{}: column {what:?} is empty",
                        row.line
                    )));
                }
                if !labels.contains(&label) {
                    labels.push(label);
                }
                label_of_row.push(label);
            }
            let numeric: Option<Vec<f64>> = labels.iter().map(|l| number(l)).collect();
            if let Some(nums) = numeric {
                let mut order: Vec<usize> = (0..labels.len()).collect();
                order.sort_by(|&a, &b| nums[a].total_cmp(&nums[b]));
                labels = order.into_iter().map(|i| labels[i]).collect();
            }
            let index: HashMap<&str, usize> =
                labels.iter().enumerate().map(|(i, l)| (*l, i)).collect();
            let group_of_row: Vec<usize> = label_of_row
                .iter()
                .map(|l| index.get(l).copied().unwrap_or_default())
                .collect();
            let mut first_row: HashMap<(Term, usize), usize> = HashMap::new();
            for (i, row) in rows.iter().enumerate() {
                let key = (config_of[i], group_of_row[i]);
                if let Some(&first) = first_row.get(&key) {
                    return Err(Error::input(format!(
                        "{origin}:{}: {} appears twice in {what} {:?} (also on line {})",
                        row.line,
                        describe(config_of[i].mask() as usize, &factor_list),
                        labels[group_of_row[i]],
                        rows[first].line
                    )));
                }
                first_row.insert(key, i);
            }
            Some((what, labels, group_of_row))
        }
        None => None,
    };

    let detected = detect_fraction(names.clone(), &config_of)
        .map_err(|e| not_regular(e, origin, &columns, &factor_list))?;
    let design = detected.design;
    let run_of = detected.run_of;
    let configs = design.runs();
    let describe_run = |r: usize| describe(design.configuration(r).mask() as usize, &factor_list);

    // slots[run][r] = row index.
    let slots: Vec<Vec<usize>> = match groups {
        Some((what, labels, group_of_row)) => {
            let mut grid: Vec<Vec<Option<usize>>> = vec![vec![None; labels.len()]; configs];
            for (i, &g) in group_of_row.iter().enumerate() {
                grid[run_of[i]][g] = Some(i);
            }
            let mut slots = Vec::with_capacity(configs);
            for (c, row) in grid.into_iter().enumerate() {
                let mut filled = Vec::with_capacity(row.len());
                for (r, slot) in row.into_iter().enumerate() {
                    match slot {
                        Some(i) => filled.push(i),
                        None => {
                            return Err(Error::input(format!(
                                "{origin}: {} is missing from {what} {:?}",
                                describe_run(c),
                                labels[r]
                            )));
                        }
                    }
                }
                slots.push(filled);
            }
            slots
        }
        None => {
            let mut slots: Vec<Vec<usize>> = vec![Vec::new(); configs];
            for (i, &c) in run_of.iter().enumerate() {
                slots[c].push(i);
            }
            // Every run is present (the design was found from the rows).
            let n = slots[0].len();
            if let Some(c) = slots.iter().position(|s| s.len() != n) {
                return Err(Error::input(format!(
                    "{origin}: {} appears {} times but {} {n} times; every configuration needs the same number of replicates",
                    describe_run(c),
                    slots[c].len(),
                    describe_run(0)
                )));
            }
            slots
        }
    };

    let blocked = block_col.is_some();
    let responses = response_cols
        .iter()
        .zip(&values)
        .map(|(&col, v)| {
            let y = slots
                .iter()
                .map(|s| s.iter().map(|&i| v[i]).collect())
                .collect();
            (
                header[col].clone(),
                FactorialData {
                    factors: names.clone(),
                    y,
                    blocked,
                },
            )
        })
        .collect();
    Ok(CsvExperiment { design, responses })
}

/// The message for rows that are not a usable regular design.
fn not_regular(e: NotRegular, origin: &str, columns: &str, factors: &[Factor]) -> Error {
    let name = |j: usize| factors.get(j).map_or("?", |f| f.name.as_str());
    let k = factors.len();
    Error::input(match e {
        NotRegular::MissingFromFull { missing } => {
            format!(
                "{origin}: {} is missing",
                describe(missing.mask() as usize, factors)
            )
        }
        NotRegular::MissingFromFraction {
            runs,
            present,
            missing,
        } => format!(
            "{origin}: the {columns} are neither the full 2^{k} design nor a regular fraction of it: \
             their {present} distinct runs lie in a regular fraction of {runs} runs, from which {} is missing",
            describe(missing.mask() as usize, factors)
        ),
        NotRegular::Constant { factor } => {
            let f = &factors[factor.min(k.saturating_sub(1))];
            let level = if f.high_in_row.first().copied().unwrap_or(false) {
                &f.high
            } else {
                &f.low
            };
            format!(
                "{origin}: the {columns} are not a usable design: factor {:?} is {level} in every row",
                name(factor)
            )
        }
        NotRegular::Identical { a, b, opposite } => format!(
            "{origin}: the {columns} are not a usable design: factors {:?} and {:?} are {} in every row, so their effects cannot be told apart",
            name(a),
            name(b),
            if opposite { "opposite" } else { "equal" }
        ),
        NotRegular::Design(e) => format!("{origin}: the {columns}: {e}"),
        NotRegular::TooManyFactors { .. } | NotRegular::Empty => {
            format!("{origin}: the {columns} are not a usable design")
        }
    })
}

#[cfg(test)]
mod tests;
