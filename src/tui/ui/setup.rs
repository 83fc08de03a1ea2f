//! The setup pane: the editable table of factors, encoders, fixed
//! tolerances (one row per parameter, its chains side by side), Monte
//! Carlo settings, nominal geometry, working volume and the factors'
//! costs, with the cell under the cursor highlighted, the inline editor,
//! and the reason an edit was refused.
//!
//! Everything is fitted to the pane's width: section titles and notes
//! wrap, columns narrow (a parameter keeps its `[i]`), and a line that
//! still does not fit ends in `…`; a number is never cut.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};

use super::{Theme, cut, fit_spans, pad, pane_block, screen_text, wrap};
use crate::study::{FactorKey, Param, Study, StudyKey};
use crate::tui::app::{App, EditField, Mode, Pane, with_cursor};
use crate::tui::setup_fields::{self as fields, Field, Row};

/// The factor columns' widths for a pane `width` wide.
struct Columns {
    name: usize,
    param: usize,
    /// low and high
    num: usize,
    dist: usize,
    /// Distribution names shortened to 4 letters.
    short_dist: bool,
}

impl Columns {
    fn fit(study: &Study, width: usize) -> Columns {
        let k = study.factors.len();
        let widest = |f: &dyn Fn(usize) -> Field, min: usize| {
            (0..k)
                .map(|i| fields::text(study, f(i)).chars().count())
                .max()
                .unwrap_or(min)
                .max(min)
        };
        let mut c = Columns {
            name: widest(&Field::FactorName, 4).min(10),
            param: widest(&Field::FactorParam, 9).min(18),
            // numbers are never cut: as wide as the widest, and the title
            num: widest(&Field::FactorLow, 4)
                .max(widest(&Field::FactorHigh, 4))
                .max(4),
            dist: 10,
            short_dist: false,
        };
        let total = |c: &Columns| 2 + c.name + 1 + c.param + 1 + 2 * (c.num + 1) + c.dist;
        // Wide: up to three spaces more per number; narrow: short
        // distributions, then a shorter parameter, then a shorter name.
        for _ in 0..3 {
            if total(&c) + 2 <= width {
                c.num += 1;
            }
        }
        if total(&c) > width {
            c.dist = 4;
            c.short_dist = true;
        }
        while total(&c) > width && c.param > 7 {
            c.param -= 1;
        }
        while total(&c) > width && c.name > 3 {
            c.name -= 1;
        }
        c
    }
}

/// The fixed tolerances' columns: one row per parameter, the chains'
/// half-widths then their distributions (`link_length 1 2 3  0.01 0.01
/// 0.01  uniform uniform uniform`).
struct ToleranceColumns {
    label: usize,
    num: usize,
    /// The distributions' width in the widest row.
    dist: usize,
    /// The names' width at full length.
    full_dist: usize,
    width: usize,
}

impl ToleranceColumns {
    fn fit(study: &Study, rows: &[Row], width: usize) -> ToleranceColumns {
        let tolerance_rows = || rows.iter().filter(|r| is_tolerance_row(r));
        let label = tolerance_rows()
            .map(|r| r.label.chars().count())
            .max()
            .unwrap_or(0);
        let widest = |f: fn(&Field) -> bool| {
            tolerance_rows()
                .flat_map(|r| r.cells.iter().filter(|c| f(c)))
                .map(|c| short_number(&fields::text(study, *c)).chars().count())
                .max()
                .unwrap_or(0)
        };
        let chains = tolerance_rows()
            .map(|r| r.cells.len() / 2)
            .max()
            .unwrap_or(1);
        let full_dist = widest(|f| matches!(f, Field::ToleranceDist(_))).max(4);
        let mut c = ToleranceColumns {
            label,
            num: widest(|f| matches!(f, Field::ToleranceWidth(_))).max(4),
            dist: full_dist,
            full_dist,
            width,
        };
        let total = |c: &ToleranceColumns| c.label + 1 + chains * (c.num + 1 + c.dist + 1);
        // narrow: the distributions shorten (`unif`, then `u`) before a
        // parameter's name is cut
        for short in [4, 1] {
            if total(&c) > width {
                c.dist = short;
            }
        }
        while total(&c) > width && c.label > 8 {
            c.label -= 1;
        }
        c
    }

    /// The distributions' width in a row of `chains` tolerances: a row of
    /// fewer than the widest has room for longer names.
    fn dist_in(&self, chains: usize) -> usize {
        let room = self
            .width
            .saturating_sub(self.label + 1 + chains * (self.num + 1));
        [self.full_dist, 4, 1]
            .into_iter()
            .find(|d| chains * (d + 1) <= room)
            .unwrap_or(1)
            .max(self.dist)
    }
}

fn is_tolerance_row(row: &Row) -> bool {
    matches!(row.cells.first(), Some(Field::ToleranceWidth(_)))
}

fn is_cost_row(row: &Row) -> bool {
    matches!(row.cells.first(), Some(Field::FactorCost(..)))
}

/// The costs' columns: the factor's name, then one column per setting of
/// the allocation, as wide as its widest value or its title; the grade
/// costs narrow first when the pane is narrow.
struct CostColumns {
    label: usize,
    keys: Vec<FactorKey>,
    widths: Vec<usize>,
}

impl CostColumns {
    fn fit(study: &Study, rows: &[Row], width: usize, ascii: bool) -> CostColumns {
        let keys = crate::study::cost::cost_keys();
        let cost_rows: Vec<&Row> = rows.iter().filter(|r| is_cost_row(r)).collect();
        let label = cost_rows
            .iter()
            .map(|r| r.label.chars().count())
            .max()
            .unwrap_or(1)
            .clamp(2, 10);
        let mut widths: Vec<usize> = keys
            .iter()
            .map(|k| {
                cost_rows
                    .iter()
                    .filter_map(|r| r.cells.iter().find(|c| **c == cost_cell(r, *k)))
                    .map(|c| cost_text(study, *c, ascii).chars().count())
                    .max()
                    .unwrap_or(1)
                    .max(fields::cost_title(*k).chars().count())
            })
            .collect();
        let total = |w: &[usize]| label + 1 + w.iter().map(|x| x + 1).sum::<usize>();
        if let Some(g) = keys.iter().position(|k| *k == FactorKey::GradeCosts) {
            while total(&widths) > width && widths[g] > 6 {
                widths[g] -= 1;
            }
        }
        CostColumns {
            label,
            keys,
            widths,
        }
    }

    fn width_of(&self, key: FactorKey) -> usize {
        self.keys
            .iter()
            .position(|k| *k == key)
            .and_then(|i| self.widths.get(i))
            .copied()
            .unwrap_or(1)
    }

    /// The column titles, under the section title.
    fn titles(&self) -> String {
        let mut t = pad("", self.label + 1);
        for (k, w) in self.keys.iter().zip(&self.widths) {
            t.push_str(&pad(fields::cost_title(*k), *w));
            t.push(' ');
        }
        t.trim_end().to_string()
    }
}

/// The cell of `key` in the cost row `row` (its factor's).
fn cost_cell(row: &Row, key: FactorKey) -> Field {
    match row.cells.first() {
        Some(Field::FactorCost(i, _)) => Field::FactorCost(*i, key),
        _ => Field::FactorCost(usize::MAX, key),
    }
}

/// A cost cell's text: `—` when the setting is unset (`--` in ASCII,
/// converted before the columns are laid out).
fn cost_text(study: &Study, field: Field, ascii: bool) -> String {
    let t = fields::text(study, field);
    if t.is_empty() {
        screen_text(ascii, "—")
    } else if t.contains(' ') {
        t
    } else {
        short_number(&t)
    }
}

/// A tolerance row's label cut to `w`, keeping its chains (`link_le… 1 2
/// 3`) or its index (`link_l…[1]`).
fn cut_tolerance_label(label: &str, w: usize) -> String {
    match label.split_once(' ') {
        Some((base, chains)) if w > chains.chars().count() + 2 => {
            format!("{} {chains}", cut(base, w - chains.chars().count() - 1))
        }
        _ => cut_keeping_index(label, w),
    }
}

/// `text` cut to `w` characters keeping an index suffix: `link_length[1]`
/// → `link_l…[1]`.
fn cut_keeping_index(text: &str, w: usize) -> String {
    if text.chars().count() <= w {
        return text.to_string();
    }
    match text.rfind('[') {
        Some(i) if text.ends_with(']') && w > text[i..].chars().count() + 1 => {
            let suffix = &text[i..];
            format!("{}{suffix}", cut(&text[..i], w - suffix.chars().count()))
        }
        _ => cut(text, w),
    }
}

/// The encoders' section title, naming every factor that varies an encoder.
fn encoders_title(study: &Study) -> String {
    let varying: Vec<String> = study
        .factors
        .iter()
        .filter(|f| {
            f.param.conflicts_with(Param::SliderEncoder(None))
                || f.param.conflicts_with(Param::WristEncoder(None))
        })
        .map(|f| format!("{} varies {}", f.name, f.param))
        .collect();
    // the settings the factors and tolerances override everywhere
    let unused: Vec<String> = study
        .overridden()
        .iter()
        .filter(|o| matches!(o.key, StudyKey::Encoders(_)))
        .map(|o| fields::label(study, Field::Setting(o.key, 0)))
        .collect();
    if varying.is_empty() && unused.is_empty() {
        "Encoders ± (a: make one a factor)".into()
    } else if unused.is_empty() {
        format!(
            "Encoders ± ({}; the values below hold elsewhere)",
            varying.join(", ")
        )
    } else {
        let (verb, pronoun) = if unused.len() == 1 {
            ("has", "it")
        } else {
            ("have", "them")
        };
        let varying = if varying.is_empty() {
            String::new()
        } else {
            format!("{}; ", varying.join(", "))
        };
        format!(
            "Encoders ± ({varying}{} {verb} no effect: factors or tolerances set {pronoun})",
            unused.join(" and ")
        )
    }
}

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let title = if app.session.unsaved() {
        format!("Setup: {} (edited)", app.session.study.name)
    } else {
        format!("Setup: {}", app.session.study.name)
    };
    let block = pane_block(title, Pane::Setup, app, theme, area.width);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if inner.height == 0 || inner.width == 0 {
        return;
    }
    let width = inner.width as usize;

    // The refusal reason takes the bottom lines while editing, as many as
    // it wraps to (one line is left for the cell being edited).
    let error = error_lines(app, width, inner.height);
    let table = Rect {
        height: inner.height - error.len() as u16,
        ..inner
    };

    // Every line of the pane with its row; the cursor's row is centred.
    let rows = app.setup_rows();
    let lines = all_lines(app, &rows, width, theme);
    let h = table.height as usize;
    let cursor = lines
        .iter()
        .position(|(r, _)| *r == app.view.setup.row)
        .unwrap_or(0);
    let offset = cursor
        .saturating_sub(h / 2)
        .min(lines.len().saturating_sub(h));
    let shown: Vec<Line> = lines
        .into_iter()
        .skip(offset)
        .take(h)
        .map(|(_, l)| l)
        .collect();
    frame.render_widget(Paragraph::new(shown), table);

    if !error.is_empty() {
        let r = Rect {
            y: inner.y + table.height,
            height: error.len() as u16,
            ..inner
        };
        let lines: Vec<Line> = error
            .into_iter()
            .map(|l| Line::styled(l, theme.error()))
            .collect();
        frame.render_widget(Paragraph::new(lines), r);
    }
}

/// The lines of every row, `width` wide, each with the index of its row.
fn all_lines(app: &App, rows: &[Row], width: usize, theme: &Theme) -> Vec<(usize, Line<'static>)> {
    let study = &app.session.study;
    let cols = Columns::fit(study, width);
    let tols = ToleranceColumns::fit(study, rows, width);
    let costs = CostColumns::fit(study, rows, width, app.ascii);
    let k = study.factors.len();
    let editing = match &app.mode {
        Mode::Edit {
            field: EditField::Setup(field),
            buffer,
            ..
        } => Some((*field, buffer.as_str())),
        _ => None,
    };
    let focused = app.view.focus == Pane::Setup;
    let mut out = Vec::with_capacity(rows.len() + 8);
    for (i, row) in rows.iter().enumerate() {
        if row.section {
            let title = if row.label.starts_with("Encoders") {
                encoders_title(study)
            } else {
                row.label.clone()
            };
            for l in wrap(&title, width) {
                out.push((i, Line::styled(pad(&l, width), theme.header())));
            }
            if row.label.starts_with("Factors") && k > 0 {
                // Column titles under the factors' section title.
                let t = format!(
                    "  {} {} {} {} dist",
                    pad("name", cols.name),
                    pad("parameter", cols.param),
                    pad("low", cols.num),
                    pad("high", cols.num)
                );
                out.push((i, Line::styled(cut(&t, width), theme.dim())));
            }
            if row.label == fields::COSTS_TITLE {
                out.push((i, Line::styled(cut(&costs.titles(), width), theme.dim())));
            }
            continue;
        }
        let mut spans: Vec<Span<'static>> = Vec::new();
        let is_factor = matches!(row.cells.first(), Some(Field::FactorName(_)));
        // other rows: the label narrows before a value is cut
        let cell_w = |field: &Field, tight: bool| {
            let n = fields::text(study, *field).chars().count();
            if tight { n.max(1) } else { n.max(7) }
        };
        let (is_tolerance, is_cost) = (is_tolerance_row(row), is_cost_row(row));
        let label_w = if is_factor {
            2
        } else if is_tolerance {
            tols.label + 1
        } else if is_cost {
            costs.label + 1
        } else {
            let loose: usize = row.cells.iter().map(|f| cell_w(f, false) + 1).sum();
            let tight: usize = row.cells.iter().map(|f| cell_w(f, true) + 1).sum();
            if 13 + loose <= width {
                13
            } else {
                width.saturating_sub(tight).clamp(6, 13)
            }
        };
        let tight = !is_factor && !is_tolerance && !is_cost && label_w < 13;
        // the label ends in the space before the first cell
        let label = if is_tolerance {
            cut_tolerance_label(&row.label, label_w - 1)
        } else {
            cut(&row.label, label_w - 1)
        };
        spans.push(Span::raw(pad(&label, label_w)));
        for (j, field) in row.cells.iter().enumerate() {
            let w = match field {
                Field::FactorName(_) => cols.name,
                Field::FactorParam(_) => cols.param,
                Field::FactorLow(_) | Field::FactorHigh(_) => cols.num,
                Field::FactorDist(_) => cols.dist,
                Field::ToleranceWidth(_) => tols.num,
                Field::ToleranceDist(_) => tols.dist_in(row.cells.len() / 2),
                Field::FactorCost(_, key) => costs.width_of(*key),
                f => cell_w(f, tight),
            };
            let here = focused
                && i == app.view.setup.row
                && j == app.view.setup.col.min(row.cells.len().saturating_sub(1));
            let edited = here && editing.is_some_and(|(f, _)| f == *field);
            let cell = match editing {
                Some((_, buffer)) if edited => {
                    // The editor may grow past the column.
                    let text = with_cursor(buffer, app.line_cursor);
                    let room = width.saturating_sub(spans.iter().map(|s| s.width()).sum());
                    pad(&text, w.max(text.chars().count()).min(room))
                }
                _ => {
                    let t = fields::text(study, *field);
                    match field {
                        Field::FactorDist(_) | Field::ToleranceDist(_) if w < 10 => {
                            pad(&t.chars().take(w).collect::<String>(), w)
                        }
                        Field::FactorParam(_) => pad(&cut_keeping_index(&t, w), w),
                        Field::FactorCost(..) => pad(&cost_text(study, *field, app.ascii), w),
                        _ => pad(&short_number(&t), w),
                    }
                }
            };
            let style = if here {
                theme.selected()
            } else {
                Style::default()
            };
            if j > 0 {
                spans.push(Span::raw(" "));
            }
            spans.push(Span::styled(cell, style));
        }
        out.push((i, Line::from(fit_spans(spans, width))));
    }
    out
}

/// The refusal reason of the open editor wrapped to `width`, at most
/// `height - 1` lines; the last ends in `…` when it had to be cut.
fn error_lines(app: &App, width: usize, height: u16) -> Vec<String> {
    let Mode::Edit {
        field: EditField::Setup(_),
        error: Some(e),
        ..
    } = &app.mode
    else {
        return Vec::new();
    };
    let mut lines = wrap(&format!("✗ {e}"), width);
    let room = usize::from(height.saturating_sub(1));
    if lines.len() > room {
        lines.truncate(room);
        if let Some(last) = lines.last_mut() {
            *last = cut(&format!("{last} …"), width);
            if !last.ends_with('…') {
                last.pop();
                last.push('…');
            }
        }
    }
    lines
}

/// Whether the setup pane of `area` shows the open editor's refusal reason
/// whole (else the status lines show it too).
pub fn error_fits(app: &App, area: Rect) -> bool {
    let inner = Block::default().borders(Borders::ALL).inner(area);
    match &app.mode {
        Mode::Edit {
            field: EditField::Setup(_),
            error: Some(e),
            ..
        } => wrap(&format!("✗ {e}"), usize::from(inner.width)).len() < usize::from(inner.height),
        _ => true,
    }
}

/// A number's text as a cell shows it: a long one (a wrist level of 5
/// arcsec is 0.001388888888888889 deg) to four significant digits; the
/// editor shows it in full.
fn short_number(text: &str) -> String {
    match text.parse::<f64>() {
        Ok(x) if text.chars().count() > 9 && x.is_finite() => crate::report::number::sig(x),
        _ => text.to_string(),
    }
}
