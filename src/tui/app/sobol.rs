//! The Sobol view (`S`): which configuration's indices are wanted (the
//! results' study, the configuration under the cursor of the
//! configurations pane), the Sobol job that estimates them and its latest
//! snapshot, and the view's keys.
//!
//! The job is `deltatol sobol PRESET --config LABEL` of the results'
//! study: the same inputs, groups, responses (every one but `ed`), seed
//! and samples ([`App::sobol_samples`], the command's default), on the
//! runtime's engine (the session's threads), so its numbers are the
//! command's. It runs in the background and publishes a snapshot after
//! every round; a new job starts whenever the results come from another
//! run (not a mere re-analysis) or the cursor is on another configuration.
//! Every response is estimated at once, so `[ ]` needs no new job.
//! Closing the view (`S`, `q`, Esc) or opening another one stops a job
//! that is still running.

use std::sync::Arc;

use super::{App, Command, Overlay};
use crate::mc::RunState;
use crate::mc::sobol::{SobolSnapshot, SobolSpec};
use crate::study::Study;
use crate::study::sobol::default_responses;
use crate::tui::keymap::{Action, normal_key};
use crate::tui::reanalyse::same_run;

/// A Sobol job of the view and what it has published.
#[derive(Clone, Debug)]
pub struct SobolJob {
    /// The job's number (events of other jobs are ignored).
    pub job: u64,
    /// The study of the results it estimates.
    pub study: Arc<Study>,
    pub spec: SobolSpec,
    /// The latest snapshot.
    pub snapshot: Option<Arc<SobolSnapshot>>,
    pub error: Option<String>,
}

impl SobolJob {
    pub fn config(&self) -> usize {
        self.spec.config
    }

    /// The job has published its last snapshot (or failed).
    pub fn finished(&self) -> bool {
        self.error.is_some()
            || self
                .snapshot
                .as_ref()
                .is_some_and(|s| s.state != RunState::Running)
    }
}

impl App {
    /// The indices the view wants: of the results' study, the
    /// configuration under the cursor.
    fn wanted_sobol(&self) -> Option<(Arc<Study>, usize)> {
        let r = self.session.results.as_ref()?;
        let config = self.view.configs.selected()?;
        Some((Arc::clone(&r.snapshot.study), config))
    }

    /// Why the view has no job to start, if it has none: no results yet.
    pub fn sobol_unavailable(&self) -> Option<String> {
        if self.session.results.is_none() {
            return Some(format!(
                "no results yet: {} runs the study, then the Sobol view estimates the \
                 configuration under the cursor",
                normal_key(Action::Run)
            ));
        }
        if self.view.configs.selected().is_none() {
            return Some(
                "no configuration under the cursor (the filter lists none: / clears it)".into(),
            );
        }
        None
    }

    /// Starts the Sobol job the open view needs, unless it has it.
    pub(super) fn refresh_sobol(&mut self, out: &mut Vec<Command>) {
        if self.view.overlay != Some(Overlay::Sobol) {
            return;
        }
        let Some((study, config)) = self.wanted_sobol() else {
            return;
        };
        if let Some(j) = &self.sobol
            && j.config() == config
            && j.spec.samples == self.sobol_samples
            && (Arc::ptr_eq(&j.study, &study) || same_run(&j.study, &study))
        {
            return;
        }
        if self.sobol.as_ref().is_some_and(|j| !j.finished()) {
            out.push(Command::CancelSobol);
        }
        self.sobol_jobs += 1;
        let spec = SobolSpec::new(config, default_responses(&study), self.sobol_samples, None);
        self.sobol = Some(SobolJob {
            job: self.sobol_jobs,
            study: Arc::clone(&study),
            spec: spec.clone(),
            snapshot: None,
            error: None,
        });
        self.view.sobol.scroll.reset();
        out.push(Command::StartSobol {
            job: self.sobol_jobs,
            study,
            spec: Box::new(spec),
        });
    }

    pub(super) fn open_sobol(&mut self, out: &mut Vec<Command>) {
        self.view.overlay = Some(Overlay::Sobol);
        if let Some(why) = self.sobol_unavailable() {
            self.set_info(format!("Sobol view: {why}"));
            return;
        }
        self.refresh_sobol(out);
    }

    /// The view is no longer open (closed, or another view took its
    /// place): a job still running is stopped (finished indices are kept
    /// for the next time).
    pub(super) fn left_sobol(&mut self, out: &mut Vec<Command>) {
        if self.view.overlay != Some(Overlay::Sobol)
            && self.sobol.as_ref().is_some_and(|j| !j.finished())
        {
            self.sobol = None;
            out.push(Command::CancelSobol);
            self.set_info("Sobol job stopped");
        }
    }

    /// A snapshot of Sobol job `job`.
    pub(super) fn on_sobol(&mut self, job: u64, snapshot: Arc<SobolSnapshot>) {
        let Some(j) = self.sobol.as_mut().filter(|j| j.job == job) else {
            return;
        };
        let done = snapshot.state == RunState::Done;
        let message = done.then(|| {
            format!(
                "Sobol indices done: {} samples, {} evaluations in {:.1} s",
                snapshot.samples_done,
                snapshot.evaluations,
                snapshot.elapsed.as_secs_f64()
            )
        });
        j.snapshot = Some(snapshot);
        j.error = None;
        if let Some(m) = message {
            self.set_info(m);
        }
    }

    /// Sobol job `job` failed.
    pub(super) fn on_sobol_failed(&mut self, job: u64, message: String) {
        if let Some(j) = self.sobol.as_mut().filter(|j| j.job == job) {
            j.error = Some(message.clone());
            self.set_error(format!("Sobol indices failed: {message}"));
        }
    }

    /// A key of the Sobol view; false when it is not the view's own.
    pub(super) fn on_sobol_key(&mut self, action: Action, out: &mut Vec<Command>) -> bool {
        let dy = match action {
            Action::CloseView => {
                self.view.overlay = None;
                self.left_sobol(out);
                return true;
            }
            Action::ToggleGroups => {
                self.view.sobol.unfolded = !self.view.sobol.unfolded;
                return true;
            }
            // the configuration is the one the view was opened on
            Action::Left | Action::Right => return true,
            Action::Up => -1,
            Action::Down => 1,
            Action::PageUp => -10,
            Action::PageDown => 10,
            Action::First => -1_000_000,
            Action::Last => 1_000_000,
            _ => return false,
        };
        self.view.sobol.scroll.by(dy);
        true
    }
}
