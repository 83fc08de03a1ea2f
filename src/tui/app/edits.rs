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

pub(super) fn edit_line(key: &KeyEvent, buffer: &mut String) -> Line {
    match keymap::action(&[Context::Prompt], key) {
        Some(Action::Cancel) => Line::Cancel,
        Some(Action::Submit) => Line::Submit,
        Some(Action::Quit) => Line::Interrupt,
        Some(Action::DeleteChar) => {
            buffer.pop();
            Line::Changed
        }
        Some(Action::ClearLine) => {
            buffer.clear();
            Line::Changed
        }
        Some(_) => Line::Unchanged,
        None => match keymap::typed(key) {
            Some(c) => {
                buffer.push(c);
                Line::Changed
            }
            None => Line::Unchanged,
        },
    }
}

impl App {
    pub(super) fn start_edit(&mut self, out: &mut Vec<Command>) {
        let Some(field) = self.setup_field() else {
            return;
        };
        self.start_editing(EditField::Setup(field), out);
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
            Ok(()) => candidate.validate().err().map(|e| e.to_string()),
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
        match edit_line(&key, &mut buffer) {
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
        let what = match candidate.factors.last() {
            Some(f) => format!("added factor {} on {}", f.name, f.param),
            None => "added a factor".into(),
        };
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
/// `Rp`, `ra3`, `h`, `q1`, `w2`.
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
