//! Editing the study: the cell editor, validation of an edit by
//! `Study::validate`, adding and deleting factors.

use crossterm::event::KeyEvent;

use super::{App, Command, Destructive, EditField, Mode};
use crate::study::{Factor, Param, Study};
use crate::tui::keymap::{self, Action, Context};
use crate::tui::session::StudyChange;
use crate::tui::setup_fields::{self as fields, Field};
use crate::tui::view::SetupView;

/// What a key did to a one-line editor (cell editor and path prompt).
pub(super) enum Line {
    Changed,
    Unchanged,
    Submit,
    Cancel,
    /// Ctrl-C: leave the editor and ask to quit.
    Interrupt,
}

/// A key of a one-line editor on `buffer`, whose cursor is before the
/// character `cursor` (`None`: at the end).
pub(super) fn edit_line(key: &KeyEvent, buffer: &mut String, cursor: &mut Option<usize>) -> Line {
    let n = buffer.chars().count();
    let at = cursor.unwrap_or(n).min(n);
    // the byte offset of character `i`
    let byte = |b: &String, i: usize| b.char_indices().nth(i).map_or(b.len(), |(o, _)| o);
    let mut moved = |to: usize| {
        *cursor = (to < n).then_some(to);
        Line::Changed
    };
    match keymap::action(&[Context::Prompt], key) {
        Some(Action::Cancel) => Line::Cancel,
        Some(Action::Submit) => Line::Submit,
        Some(Action::Quit) => Line::Interrupt,
        Some(Action::DeleteChar) if at > 0 => {
            buffer.remove(byte(buffer, at - 1));
            *cursor = cursor.map(|_| at - 1);
            Line::Changed
        }
        Some(Action::DeleteForward) if at < n => {
            buffer.remove(byte(buffer, at));
            *cursor = (at + 1 < n).then_some(at);
            Line::Changed
        }
        Some(Action::CursorLeft) => moved(at.saturating_sub(1)),
        Some(Action::CursorRight) => moved((at + 1).min(n)),
        Some(Action::CursorHome) => moved(0),
        Some(Action::CursorEnd) => moved(n),
        Some(Action::ClearLine) => {
            buffer.clear();
            *cursor = None;
            Line::Changed
        }
        Some(_) => Line::Unchanged,
        None => match keymap::typed(key) {
            Some(c) => {
                buffer.insert(byte(buffer, at), c);
                *cursor = cursor.map(|_| at + 1);
                Line::Changed
            }
            None => Line::Unchanged,
        },
    }
}

/// `buffer` with the editor's cursor `▏` before character `cursor`
/// (`None`: at the end).
pub fn with_cursor(buffer: &str, cursor: Option<usize>) -> String {
    match cursor {
        Some(i) if i < buffer.chars().count() => {
            let mut out: String = buffer.chars().take(i).collect();
            out.push('▏');
            out.extend(buffer.chars().skip(i));
            out
        }
        _ => format!("{buffer}▏"),
    }
}

impl App {
    pub(super) fn start_edit(&mut self, out: &mut Vec<Command>) {
        let Some(field) = self.setup_field() else {
            return;
        };
        self.start_editing(EditField::Setup(field), out);
    }

    /// A digit, `.` or `-` typed on a setup cell: its editor opens with
    /// that character (a choice cannot be typed into: said so).
    pub(super) fn type_into_cell(&mut self, key: &KeyEvent) {
        if self.refuse_read_only() {
            return;
        }
        let Some(c) = keymap::typed(key) else {
            return;
        };
        let Some(field) = self.setup_field() else {
            return self.set_error(format!("no value on this row to type {c} into"));
        };
        if fields::is_choice(field) {
            return self.set_error(format!(
                "{} is a choice: {} cycles it",
                describe(&self.session.study, field),
                keymap::key_name(&[Context::Pane(super::Pane::Setup)], Action::Edit)
            ));
        }
        self.line_cursor = None;
        self.mode = Mode::Edit {
            field: EditField::Setup(field),
            buffer: c.to_string(),
            error: None,
        };
    }

    /// Opens the cell editor on `field` (a choice is cycled at once).
    pub(super) fn start_editing(&mut self, field: EditField, out: &mut Vec<Command>) {
        let study = &self.session.study;
        let (choice, text) = match field {
            EditField::Setup(f) | EditField::View(f) => {
                (fields::is_choice(f), fields::text(study, f))
            }
        };
        if choice {
            self.commit(field, "", out);
            return;
        }
        self.line_cursor = None;
        self.mode = Mode::Edit {
            field,
            buffer: text,
            error: None,
        };
    }

    /// Applies `text` to `field` of a copy, validates it with
    /// `Study::validate` and keeps it only when valid. Returns the reason
    /// when refused.
    pub(super) fn commit(
        &mut self,
        field: EditField,
        text: &str,
        out: &mut Vec<Command>,
    ) -> Option<String> {
        let mut candidate = self.session.study.clone();
        let applied = match field {
            EditField::Setup(f) | EditField::View(f) => fields::apply(&mut candidate, f, text),
        };
        let refused = match applied {
            Err(e) => Some(e),
            Ok(()) => levels_in_order(&candidate, field)
                .or_else(|| candidate.validate().err().map(|e| e.to_string())),
        };
        if let Some(e) = refused {
            self.set_error(format!("refused, old value kept: {e}"));
            return Some(e);
        }
        let what = match field {
            EditField::Setup(f) | EditField::View(f) => format!(
                "{}: {}",
                describe(&self.session.study, f),
                fields::text(&candidate, f)
            ),
        };
        self.record_edit(candidate, what, out);
        None
    }

    /// Takes a validated edit: results become stale and a running run restarts.
    pub(super) fn set_study(&mut self, study: Study, out: &mut Vec<Command>) -> StudyChange {
        let change = self.session.set_study(study, out);
        match change {
            StudyChange::Unchanged => {}
            StudyChange::Changed => self.message = None,
            StudyChange::Restarted => self.set_info("settings changed: run restarted"),
            StudyChange::RestartNeedsConfirmation => {
                self.mode = Mode::ConfirmRun { restart: true };
                self.message = None;
            }
            StudyChange::Reanalysed => {
                self.message = None;
                self.reorder_configs();
                self.refresh_map(out);
            }
            StudyChange::ReanalysisFailed => {
                let why = self.session.reanalysis_error.clone().unwrap_or_default();
                self.set_error(format!("re-analysis failed, the results are stale: {why}"));
            }
        }
        change
    }

    pub(super) fn on_edit_key(
        &mut self,
        key: KeyEvent,
        field: EditField,
        mut buffer: String,
        out: &mut Vec<Command>,
    ) {
        match edit_line(&key, &mut buffer, &mut self.line_cursor) {
            Line::Cancel => {
                self.mode = Mode::Normal;
                self.message = None;
            }
            Line::Interrupt => {
                self.mode = Mode::Normal;
                self.ask_quit(out);
            }
            Line::Submit => match self.commit(field, &buffer, out) {
                // taken (and maybe a question about restarting is open)
                None => {
                    if matches!(self.mode, Mode::Edit { .. }) {
                        self.mode = Mode::Normal;
                    }
                }
                Some(e) => {
                    self.mode = Mode::Edit {
                        field,
                        buffer,
                        error: Some(e),
                    }
                }
            },
            Line::Changed => {
                self.mode = Mode::Edit {
                    field,
                    buffer,
                    error: None,
                }
            }
            Line::Unchanged => {}
        }
    }

    pub(super) fn add_factor(&mut self, out: &mut Vec<Command>) {
        let field = self.setup_field();
        if let Some(Field::ToleranceWidth(i) | Field::ToleranceDist(i)) = field {
            return self.tolerance_to_factor(i, out);
        }
        let study = &self.session.study;
        let mut candidate = study.clone();
        candidate.factors.push(fields::new_factor(study, field));
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot add a factor: {e}"));
            return;
        }
        let n = candidate.factors.len();
        let mut what = match candidate.factors.last() {
            Some(f) => format!("added factor {} on {}", f.name, f.param),
            None => "added a factor".into(),
        };
        // a setting the new factor overrides is said to have no effect now
        let before = study.without_effect();
        for o in candidate.without_effect() {
            if !before.iter().any(|b| b.key == o.key) {
                what.push_str(&format!("; {o}"));
            }
        }
        self.record_edit(candidate, what, out);
        // Cursor onto the new factor row (row 0 is the section title).
        self.view.setup = SetupView { row: n, col: 0 };
    }

    /// `a` on a fixed tolerance: it becomes a factor on the same parameter
    /// and distribution, low = its half-width, high = twice it.
    fn tolerance_to_factor(&mut self, i: usize, out: &mut Vec<Command>) {
        let mut candidate = self.session.study.clone();
        if i >= candidate.tolerances.len() {
            return;
        }
        let t = candidate.tolerances.remove(i);
        let (low, high) = if t.half_width > 0.0 {
            (t.half_width, 2.0 * t.half_width)
        } else {
            (0.0, 0.01)
        };
        let name = unique_name(&candidate, &short_name(t.param));
        candidate.factors.push(Factor {
            name,
            param: t.param,
            low,
            high,
            distribution: t.distribution,
            ..Factor::default()
        });
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot make the tolerance a factor: {e}"));
            return;
        }
        let n = candidate.factors.len();
        self.record_edit(
            candidate,
            format!("made the tolerance on {} a factor", t.param),
            out,
        );
        self.view.setup = SetupView { row: n, col: 0 };
    }

    /// `d` on a fixed tolerance: the parameter becomes exact (after y).
    fn delete_tolerance(&mut self, i: usize, confirmed: bool, out: &mut Vec<Command>) {
        let mut candidate = self.session.study.clone();
        if i >= candidate.tolerances.len() {
            return;
        }
        let t = candidate.tolerances.remove(i);
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot delete the tolerance: {e}"));
            return;
        }
        let what = format!(
            "deleted the tolerance on {} (+/-{})",
            t.param,
            fields::num(t.half_width)
        );
        if !confirmed {
            return self.confirm(Destructive::DeleteRow, ask(&what));
        }
        self.record_edit(candidate, what, out);
        let rows = self.setup_rows();
        self.view.setup.clamp(&rows, false);
    }

    /// `d` on a factor or tolerance row: asks, then (`confirmed`) deletes it.
    pub(super) fn delete_factor(&mut self, confirmed: bool, out: &mut Vec<Command>) {
        if let Some(Field::ToleranceWidth(i) | Field::ToleranceDist(i)) = self.setup_field() {
            return self.delete_tolerance(i, confirmed, out);
        }
        let Some(
            Field::FactorName(i)
            | Field::FactorParam(i)
            | Field::FactorLow(i)
            | Field::FactorHigh(i)
            | Field::FactorDist(i),
        ) = self.setup_field()
        else {
            self.set_error(format!(
                "{} deletes a factor row or a tolerance row: move onto one first",
                keymap::normal_key(Action::DeleteFactor)
            ));
            return;
        };
        let mut candidate = self.session.study.clone();
        if i >= candidate.factors.len() {
            return;
        }
        let f = candidate.factors.remove(i);
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot delete the factor: {e}"));
            return;
        }
        let what = format!(
            "deleted factor {} on {} (levels {} and {})",
            f.name,
            f.param,
            fields::num(f.low),
            fields::num(f.high)
        );
        if !confirmed {
            return self.confirm(Destructive::DeleteRow, ask(&what));
        }
        self.record_edit(candidate, what, out);
        let rows = self.setup_rows();
        self.view.setup.clamp(&rows, false);
    }
}

/// The y/n question before the destructive `what` ("deleted factor l1 …").
pub(super) fn ask(what: &str) -> String {
    let what = what
        .strip_prefix("deleted ")
        .map_or_else(|| what.to_string(), |rest| format!("delete {rest}"));
    format!("{what}? (y/n; {} undoes)", keymap::normal_key(Action::Undo))
}

/// A setup cell as the log names it: `factor l1 low`, `slider mm`.
/// A factor's low or high level edited: refused when the low level is not
/// below the high one, naming the level edited (the study's own rule names
/// `high` whichever was typed, and takes low > high).
fn levels_in_order(study: &Study, field: EditField) -> Option<String> {
    let (EditField::Setup(f) | EditField::View(f)) = field;
    let (i, edited, other) = match f {
        Field::FactorLow(i) => (i, "low", "high"),
        Field::FactorHigh(i) => (i, "high", "low"),
        _ => return None,
    };
    let factor = study.factors.get(i)?;
    let (value, against) = if edited == "low" {
        (factor.low, factor.high)
    } else {
        (factor.high, factor.low)
    };
    if factor.low == factor.high {
        Some(format!(
            "factor {} {edited} {} is its {other} level too: a factor needs two different levels",
            factor.name, value
        ))
    } else if factor.low > factor.high {
        Some(format!(
            "factor {} {edited} {} would be {} its {other} level {}: low is the smaller half-width",
            factor.name,
            value,
            if edited == "low" { "above" } else { "below" },
            against
        ))
    } else {
        None
    }
}

fn describe(study: &Study, field: Field) -> String {
    let factor = |i: usize| study.factors.get(i).map_or("?", |f| f.name.as_str());
    let tolerance = |i: usize| {
        study
            .tolerances
            .get(i)
            .map_or_else(|| "?".to_string(), |t| t.param.to_string())
    };
    match field {
        Field::FactorName(i) => format!("factor {} name", factor(i)),
        Field::FactorParam(i) => format!("factor {} parameter", factor(i)),
        Field::FactorLow(i) => format!("factor {} low", factor(i)),
        Field::FactorHigh(i) => format!("factor {} high", factor(i)),
        Field::FactorDist(i) => format!("factor {} distribution", factor(i)),
        Field::FactorCost(i, key) => {
            format!("factor {} {}", factor(i), fields::cost_key_path(key))
        }
        Field::ToleranceWidth(i) => format!("tolerance on {} half-width", tolerance(i)),
        Field::ToleranceDist(i) => format!("tolerance on {} distribution", tolerance(i)),
        Field::Setting(..) => fields::rows(study)
            .into_iter()
            .find(|r| r.cells.contains(&field))
            .map(|r| r.label.trim().to_string())
            .unwrap_or_else(|| fields::label(study, field)),
        Field::Check(i, _) => format!("check {} {}", i + 1, fields::label(study, field)),
    }
}

/// A factor's name for `param`, as the presets name them: `l1`, `r2`,
/// `Rp`, `ra3`, `h`, `q1`, `w2`, `lr1` (lean), `m2` (rod mismatch), `dp3`
/// (platform spacing).
fn short_name(param: Param) -> String {
    let index = |i: Option<u8>| i.map_or(String::new(), |i| (i + 1).to_string());
    match param {
        Param::LinkLength(i) => format!("l{}", index(i)),
        Param::RailRadius(i) => format!("s{}", index(i)),
        Param::PlatformRadius(i) => format!("Rp{}", index(i)),
        Param::RailAngle(i) => format!("ra{}", i + 1),
        Param::WristOffset => "h".into(),
        Param::SliderEncoder(i) => format!("q{}", index(i)),
        Param::WristEncoder(i) => format!("w{}", index(i)),
        Param::RailLeanRadial(i) => format!("lr{}", index(i)),
        Param::RailLeanTangential(i) => format!("lt{}", index(i)),
        Param::RodMismatch(i) => format!("m{}", index(i)),
        Param::CarriageSpacing(i) => format!("dc{}", index(i)),
        Param::PlatformSpacing(i) => format!("dp{}", index(i)),
        Param::Endstop(i) => format!("e{}", index(i)),
        Param::TowerAngle(i) => format!("ta{}", i + 1),
        Param::BedTilt(i) => format!("tilt{}", index(i)),
        Param::ProbeNoise => "noise".into(),
    }
}

/// `base`, or `base2`, `base3`, … when a factor has that name.
fn unique_name(study: &Study, base: &str) -> String {
    let taken = |n: &str| study.factors.iter().any(|f| f.name == n);
    if !taken(base) {
        return base.to_string();
    }
    (2..)
        .map(|n| format!("{base}_{n}"))
        .find(|n| !taken(n))
        .unwrap_or_else(|| base.to_string())
}
