//! Nothing one key does is lost: every edit of the study is kept for undo
//! (`z`) and redo (`Z`), the keys that throw work away ask first, and every
//! message the keys leave is kept in a log (`L`) that scrolls.

use super::{App, Command, Level, Mode};
use crate::study::Study;
use crate::tui::keymap::{self, Action};
use crate::tui::session::StudyChange;

/// At most this many edits are kept for undo, and this many messages.
const KEPT: usize = 200;

/// A study before an edit and what the edit did.
#[derive(Clone, Debug)]
struct Entry {
    study: Study,
    what: String,
}

/// The edits that can be undone and redone.
#[derive(Clone, Debug, Default)]
pub struct History {
    undo: Vec<Entry>,
    redo: Vec<Entry>,
}

impl History {
    /// `before` was the study before the edit `what`; redo is forgotten.
    fn record(&mut self, before: Study, what: String) {
        if self.undo.len() == KEPT {
            self.undo.remove(0);
        }
        self.undo.push(Entry {
            study: before,
            what,
        });
        self.redo.clear();
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}

/// A key that throws work away, waiting for its y/n.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Destructive {
    /// Delete the setup's factor or tolerance row under the cursor.
    DeleteRow,
    /// Delete the check under the checks view's cursor.
    DeleteCheck,
    /// Replace the factors by the allocation's.
    ApplyAllocation,
}

impl App {
    /// Takes the edit `what` of the study, kept for undo.
    pub(super) fn record_edit(&mut self, study: Study, what: String, out: &mut Vec<Command>) {
        let before = self.session.study.clone();
        if study == before {
            return;
        }
        self.history.record(before, what.clone());
        let change = self.set_study(study, out);
        // a question (restart?) keeps the status line; else the edit is said
        let said = change == StudyChange::ReanalysisFailed;
        if !said && (self.mode == Mode::Normal || matches!(self.mode, Mode::Edit { .. })) {
            let restarted = match change {
                StudyChange::Restarted => "; run restarted",
                StudyChange::Reanalysed if self.session.results.is_some() => {
                    "; results re-analysed, no new run"
                }
                _ => "",
            };
            self.set_info(format!(
                "{what}{restarted} ({} undoes)",
                keymap::normal_key(Action::Undo)
            ));
        }
    }

    pub(super) fn undo(&mut self, out: &mut Vec<Command>) {
        if self.refuse_read_only() {
            return;
        }
        let Some(entry) = self.history.undo.pop() else {
            return self.set_info("nothing to undo");
        };
        self.history.redo.push(Entry {
            study: self.session.study.clone(),
            what: entry.what.clone(),
        });
        self.set_study(entry.study, out);
        self.after_history();
        if self.mode == Mode::Normal {
            self.set_info(format!(
                "undone: {} ({} redoes)",
                entry.what,
                keymap::normal_key(Action::Redo)
            ));
        }
    }

    pub(super) fn redo(&mut self, out: &mut Vec<Command>) {
        if self.refuse_read_only() {
            return;
        }
        let Some(entry) = self.history.redo.pop() else {
            return self.set_info("nothing to redo");
        };
        self.history.undo.push(Entry {
            study: self.session.study.clone(),
            what: entry.what.clone(),
        });
        self.set_study(entry.study, out);
        self.after_history();
        if self.mode == Mode::Normal {
            self.set_info(format!("redone: {}", entry.what));
        }
    }

    /// The cursors back inside the study undo or redo gave.
    fn after_history(&mut self) {
        let rows = self.setup_rows();
        self.view.setup.clamp(&rows, false);
        let n = self.session.study.checks.len();
        self.view.checks.move_by(0, 0, n);
    }

    /// Asks y/n before `what`.
    pub(super) fn confirm(&mut self, what: Destructive, question: String) {
        self.mode = Mode::ConfirmDestructive { what, question };
        self.message = None;
    }

    /// The y/n answer to a destructive key.
    pub(super) fn on_confirmed(&mut self, what: Destructive, yes: bool, out: &mut Vec<Command>) {
        self.mode = Mode::Normal;
        if !yes {
            return self.set_info("kept: nothing was changed");
        }
        match what {
            Destructive::DeleteRow => self.delete_factor(true, out),
            Destructive::DeleteCheck => self.delete_check(true, out),
            Destructive::ApplyAllocation => self.apply_allocation(true, out),
        }
    }

    /// A message for the status line, kept in the log.
    pub(super) fn say(&mut self, level: Level, m: String) {
        if self.log.len() == KEPT {
            self.log.remove(0);
        }
        self.log.push((level, m.clone()));
        self.message = Some((level, m));
    }
}
