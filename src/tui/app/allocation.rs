//! The tolerance allocation in the explorer: `O` asks the runtime for it
//! on the edited study (in the background: the UI stays responsive and
//! `x` in its view stops it), progress and the answer come back as events,
//! and Enter in its view applies it: the edited study becomes the
//! allocation, the factor-less study of the allocated half-widths (the
//! preset `deltatol optimize --write` writes), and runs, so it can be
//! explored, written (`w`) or exported (`e`).

use std::sync::Arc;

use super::{App, Command, Overlay};
use crate::optimize::{Allocation, Progress, Verdict};
use crate::study::Study;
use crate::study::cost::has_cost;
use crate::tui::keymap::{self, Action, Context};

/// Where the allocation is.
#[derive(Clone, Debug, Default)]
pub enum AllocationStatus {
    /// None asked for yet.
    #[default]
    Idle,
    /// Going; the last progress heard.
    Running(Option<Progress>),
    Done(Arc<Allocation>),
    /// Refused or failed: why.
    Failed(String),
    /// Stopped by `x`.
    Cancelled,
}

/// The allocation of the session: its job number (answers of older jobs
/// are ignored), its status and the study it was asked for.
#[derive(Clone, Debug, Default)]
pub struct AllocationJob {
    pub job: u64,
    pub status: AllocationStatus,
    pub study: Option<Study>,
}

impl AllocationJob {
    pub fn running(&self) -> bool {
        matches!(self.status, AllocationStatus::Running(_))
    }

    /// The study was edited since the allocation was asked for.
    pub fn stale(&self, study: &Study) -> bool {
        self.study.as_ref().is_some_and(|s| s != study)
    }

    /// The answer, if there is one.
    pub fn answer(&self) -> Option<&Arc<Allocation>> {
        match &self.status {
            AllocationStatus::Done(a) => Some(a),
            _ => None,
        }
    }
}

/// Why the edited study cannot be allocated (before anything runs).
fn refusal(study: &Study) -> Option<String> {
    if let Err(e) = study.validate() {
        return Some(format!("the study is not valid: {e}"));
    }
    if study.factors.is_empty() {
        return Some("the study has no factors: there is nothing to allocate".into());
    }
    if study.checks.is_empty() {
        return Some(format!(
            "the study has no checks: add the spec in the checks view ({}) first",
            keymap::normal_key(Action::OpenChecks)
        ));
    }
    let uncosted: Vec<&str> = study
        .factors
        .iter()
        .filter(|f| !has_cost(f))
        .map(|f| f.name.as_str())
        .collect();
    if !uncosted.is_empty() {
        return Some(format!(
            "no cost on factor{} {}: give each factor `cost = {{ a, b, k }}` or `grades = \"iso286\"` \
             in the setup pane's Costs rows, or in the preset (see docs/GUIDE.md)",
            if uncosted.len() == 1 { "" } else { "s" },
            uncosted.join(", ")
        ));
    }
    None
}

impl App {
    /// `O`: opens the allocation view and starts the allocation of the
    /// edited study, unless one is going or the answer on screen is of it.
    pub(super) fn optimize(&mut self, out: &mut Vec<Command>) {
        if self.refuse_read_only() {
            return;
        }
        self.view.overlay = Some(Overlay::Allocation);
        let job = &self.allocation;
        if job.running() {
            return self.set_info(format!(
                "the allocation is going ({} in its view stops it)",
                keymap::key_name(&[Context::Allocation], Action::CancelOptimize)
            ));
        }
        if job.answer().is_some() && !job.stale(&self.session.study) {
            return;
        }
        if let Some(why) = refusal(&self.session.study) {
            self.allocation.status = AllocationStatus::Failed(why.clone());
            self.allocation.study = Some(self.session.study.clone());
            return self.set_error(format!("cannot allocate: {why}"));
        }
        self.allocation.job += 1;
        self.allocation.status = AllocationStatus::Running(None);
        self.allocation.study = Some(self.session.study.clone());
        self.view.allocation.check = 0;
        out.push(Command::Optimize {
            job: self.allocation.job,
            study: Box::new(self.session.study.clone()),
        });
        self.set_info("allocation started: the factorial run, then verification runs");
    }

    pub(super) fn on_allocation_progress(&mut self, job: u64, progress: Progress) {
        if job == self.allocation.job && self.allocation.running() {
            self.allocation.status = AllocationStatus::Running(Some(progress));
        }
    }

    pub(super) fn on_allocation(&mut self, job: u64, result: Result<Arc<Allocation>, String>) {
        if job != self.allocation.job || !self.allocation.running() {
            return;
        }
        match result {
            Ok(a) => {
                let apply = keymap::key_name(&[Context::Allocation], Action::ApplyAllocation);
                self.set_info(match a.verdict {
                    Verdict::Found => format!(
                        "allocation found: total cost {} after {} verification run{} ({apply} in its view applies it)",
                        crate::report::number::sig(a.total_cost),
                        a.runs.len(),
                        if a.runs.len() == 1 { "" } else { "s" }
                    ),
                    Verdict::Infeasible => {
                        "no allocation: a check fails even with every factor at its tightest".into()
                    }
                });
                self.allocation.status = AllocationStatus::Done(a);
            }
            Err(e) => {
                self.set_error(format!("allocation failed: {e}"));
                self.allocation.status = AllocationStatus::Failed(e);
            }
        }
    }

    /// `x` in the view: stops the allocation.
    pub(super) fn cancel_optimize(&mut self, out: &mut Vec<Command>) {
        if self.allocation.running() {
            out.push(Command::CancelOptimize);
            self.allocation.status = AllocationStatus::Cancelled;
            self.set_info("allocation stopped");
        } else {
            self.set_info("no allocation is going");
        }
    }

    /// ←→ in the view: the check whose contributions are drawn.
    pub(super) fn step_allocation_check(&mut self, d: isize) {
        let n = self
            .allocation
            .answer()
            .map_or(1, |a| a.checks.len().max(1)) as isize;
        let v = &mut self.view.allocation;
        v.check = (v.check as isize + d).rem_euclid(n) as usize;
    }

    /// Enter in the view: the edited study becomes the allocation (one
    /// configuration) and runs.
    pub(super) fn apply_allocation(&mut self, confirmed: bool, out: &mut Vec<Command>) {
        if self.refuse_read_only() {
            return;
        }
        let again = keymap::normal_key(Action::Optimize);
        let Some(a) = self.allocation.answer().cloned() else {
            return self.set_error(format!("no allocation to apply yet: {again} runs it"));
        };
        if a.verdict != Verdict::Found {
            return self.set_error(
                "there is no allocation to apply: a check fails even with every factor at its tightest",
            );
        }
        if self.allocation.stale(&self.session.study) {
            return self.set_error(format!(
                "the study was edited after this allocation: {again} allocates it again"
            ));
        }
        let study = a.allocated.clone();
        if let Err(e) = study.validate() {
            return self.set_error(format!("cannot apply the allocation: {e}"));
        }
        let what = format!(
            "applied the allocation: its {} factor(s) replace the {} of the study (total cost {})",
            study.factors.len(),
            self.session.study.factors.len(),
            crate::report::number::sig(a.total_cost)
        );
        if !confirmed {
            return self.confirm(
                super::Destructive::ApplyAllocation,
                format!(
                    "replace the {} factor(s) and costs of the study by the allocation (total cost {})? (y/n; {} undoes)",
                    self.session.study.factors.len(),
                    crate::report::number::sig(a.total_cost),
                    keymap::normal_key(Action::Undo)
                ),
            );
        }
        self.record_edit(study, what, out);
        self.view.overlay = None;
        if !self.session.running() {
            self.start_run(out);
        }
        if self.mode == super::Mode::Normal {
            self.set_info(format!(
                "applied: the edited study is the allocation, one configuration (total cost {}); \
                 {} writes it, {} exports it once chosen; the factors are in the preset file",
                crate::report::number::sig(a.total_cost),
                keymap::normal_key(Action::WritePreset),
                keymap::normal_key(Action::Export)
            ));
        }
    }
}
