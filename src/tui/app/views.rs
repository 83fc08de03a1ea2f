//! The checks, analysis and map views: their keys (their own first, then
//! normal mode's, so `r`, `s`, `[ ]`, `?` and quitting work in them too),
//! adding and deleting checks, and opening the cell editor on their
//! settings. The map view's own keys are in `map`.

use crossterm::event::KeyEvent;

use super::{App, Command, EditField, Overlay};
use crate::tui::keymap::{self, Action, Context};
use crate::tui::setup_fields::{self as fields, Field};

impl App {
    pub(super) fn on_view_key(&mut self, overlay: Overlay, key: KeyEvent, out: &mut Vec<Command>) {
        let context = match overlay {
            Overlay::Checks => Context::Checks,
            Overlay::Analysis => Context::Analysis,
            Overlay::Map => Context::Map,
            Overlay::Allocation => Context::Allocation,
            Overlay::Calibration => Context::Calibration,
            Overlay::Sobol => Context::Sobol,
        };
        let Some(action) = keymap::action(&[context, Context::Normal], &key) else {
            return;
        };
        if overlay == Overlay::Map {
            if !self.on_map_key(action, out) {
                if matches!(action, Action::NextPane | Action::PrevPane) {
                    self.view.overlay = None;
                }
                self.act(action, out);
                // another view (C, A) may have taken its place
                self.left_map(out);
                self.map_shown_changed();
            }
            return;
        }
        if overlay == Overlay::Sobol {
            if !self.on_sobol_key(action, out) {
                if matches!(action, Action::NextPane | Action::PrevPane) {
                    self.view.overlay = None;
                }
                self.act(action, out);
                // another view (M, C, A) may have taken its place
                self.left_sobol(out);
            }
            return;
        }
        let step = |a: Action| -> Option<(isize, isize)> {
            Some(match a {
                Action::Up => (0, -1),
                Action::Down => (0, 1),
                Action::Left => (-1, 0),
                Action::Right => (1, 0),
                Action::PageUp => (0, -10),
                Action::PageDown => (0, 10),
                Action::First => (0, -1_000_000),
                Action::Last => (0, 1_000_000),
                _ => return None,
            })
        };
        if matches!(
            action,
            Action::Edit | Action::AddCheck | Action::DeleteCheck
        ) && self.refuse_read_only()
        {
            return;
        }
        match (overlay, action) {
            (_, Action::CloseView) => self.view.overlay = None,
            // Tab leaves the view for the panes
            (_, Action::NextPane | Action::PrevPane) => {
                self.view.overlay = None;
                self.act(action, out);
            }
            (Overlay::Checks, a) if step(a).is_some() => {
                let (dx, dy) = step(a).unwrap_or_default();
                let n = self.session.study.checks.len();
                self.view.checks.move_by(dx, dy, n);
            }
            (Overlay::Checks, Action::Edit) => match self.check_cell() {
                Some(cell) => self.start_editing(EditField::View(cell), out),
                None => self.set_error(format!(
                    "no checks: {} adds one",
                    keymap::key_name(&[Context::Checks], Action::AddCheck)
                )),
            },
            (Overlay::Checks, Action::AddCheck) => self.add_check(out),
            (Overlay::Checks, Action::DeleteCheck) => self.delete_check(false, out),
            (Overlay::Analysis, Action::Left | Action::Right) => {
                let d = if action == Action::Left { -1 } else { 1 };
                let n = fields::analysis_fields().len() as isize;
                self.view.analysis.setting =
                    (self.view.analysis.setting as isize + d).clamp(0, n - 1) as usize;
            }
            (Overlay::Analysis, a) if step(a).is_some() => {
                let (_, dy) = step(a).unwrap_or_default();
                self.view.analysis.scroll.by(dy);
            }
            (Overlay::Allocation, Action::ApplyAllocation) => self.apply_allocation(false, out),
            (Overlay::Allocation, Action::CancelOptimize) => self.cancel_optimize(out),
            (Overlay::Allocation, Action::Left | Action::Right) => {
                self.step_allocation_check(if action == Action::Left { -1 } else { 1 })
            }
            (Overlay::Allocation, a) if step(a).is_some() => {
                let (_, dy) = step(a).unwrap_or_default();
                self.view.allocation.scroll.by(dy);
            }
            (Overlay::Calibration, a) if step(a).is_some() => {
                let (_, dy) = step(a).unwrap_or_default();
                self.view.calibration.by(dy);
            }
            (Overlay::Analysis, Action::Edit) => {
                let settings = fields::analysis_fields();
                let at = self
                    .view
                    .analysis
                    .setting
                    .min(settings.len().saturating_sub(1));
                if let Some(&setting) = settings.get(at) {
                    self.start_editing(EditField::View(setting), out);
                }
            }
            (_, action) => self.act(action, out),
        }
    }

    /// The checks view's cell under the cursor.
    pub fn check_cell(&self) -> Option<Field> {
        let v = self.view.checks;
        (v.row < self.session.study.checks.len()).then(|| fields::check_cells(v.row)[v.col.min(2)])
    }

    fn add_check(&mut self, out: &mut Vec<Command>) {
        let mut candidate = self.session.study.clone();
        candidate.checks.push(fields::new_check(&candidate, None));
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot add a check: {e}"));
            return;
        }
        let n = candidate.checks.len();
        let what = match candidate.checks.last() {
            Some(c) => format!("added check {}", fields::check_name(n - 1, c)),
            None => "added a check".into(),
        };
        self.record_edit(candidate, what, out);
        // the cursor onto the new check's limit
        self.view.checks.row = n - 1;
        self.view.checks.col = 2;
    }

    /// `d` in the checks view: asks, then (`confirmed`) deletes the check.
    pub(super) fn delete_check(&mut self, confirmed: bool, out: &mut Vec<Command>) {
        let i = self.view.checks.row;
        if i >= self.session.study.checks.len() {
            self.set_error("no check to delete");
            return;
        }
        let mut candidate = self.session.study.clone();
        let c = candidate.checks.remove(i);
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot delete the check: {e}"));
            return;
        }
        let what = format!("deleted check {}", fields::check_name(i, &c));
        if !confirmed {
            return self.confirm(super::Destructive::DeleteCheck, super::edits::ask(&what));
        }
        let n = candidate.checks.len();
        self.record_edit(candidate, what, out);
        self.view.checks.move_by(0, 0, n);
    }
}
