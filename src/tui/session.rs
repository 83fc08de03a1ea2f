//! The study being explored and its runs: the edited and the saved study,
//! the run lifecycle (generation, status), the results on screen and the
//! re-analysis on another statistic.
//!
//! A session changes only through its methods, which push [`Command`]s for
//! the runtime and report what happened; wording it for the user is the
//! app's job. Snapshots and analyses of an older generation are ignored.

use std::sync::Arc;

use crate::analysis::Analysis;
use crate::mc::{RunState, Snapshot};
use crate::study::{Response, Statistic, Study};

use super::command::Command;
use super::digest::Digest;
use super::reanalyse;

/// Where the engine is, as far as the UI knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStatus {
    Idle,
    Running,
    /// A cancel was asked for; waiting for the last snapshot.
    Cancelling,
    Finished,
    Failed,
}

/// The results on screen: one snapshot and its digest.
#[derive(Clone, Debug)]
pub struct Results {
    pub snapshot: Arc<Snapshot>,
    pub digest: Arc<Digest>,
}

/// A re-analysis of the results on another statistic.
#[derive(Clone, Debug)]
pub struct Reanalysis {
    pub statistic: Statistic,
    pub round: usize,
    pub analysis: Vec<Analysis>,
}

/// What an edit of the study did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StudyChange {
    Unchanged,
    Changed,
    /// Changed while a run was going: the run restarted with it.
    Restarted,
    /// Changed while a run was going, but a run of the new settings is
    /// expected to take long: it waits to be confirmed (the old run goes on).
    RestartNeedsConfirmation,
    /// Only what reads the results changed (analysis settings, checks):
    /// the results on screen were re-analysed in memory, a run going on
    /// goes on.
    Reanalysed,
    /// As `Reanalysed`, but the analysis failed: the results are kept as
    /// they were (stale).
    ReanalysisFailed,
}

/// Samples per second assumed before a run of this session was measured:
/// two threads on the `thesis` preset (docs/PERFORMANCE.md).
pub const ASSUMED_SAMPLES_PER_SECOND: f64 = 1e8;

/// A run expected to take longer than this is started only when confirmed.
pub const CONFIRM_SECONDS: f64 = 180.0;

/// A snapshot measures the engine's speed once it has run this long.
const MEASURED_AFTER_SECONDS: f64 = 0.05;

/// How long a run of the edited study is expected to take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub samples: u64,
    pub samples_per_second: f64,
    /// The speed was measured on a run of this session (else assumed).
    pub measured: bool,
}

impl Estimate {
    pub fn seconds(&self) -> f64 {
        self.samples as f64 / self.samples_per_second
    }

    /// Too long to start without asking.
    pub fn is_long(&self) -> bool {
        self.seconds() > CONFIRM_SECONDS
    }
}

/// A snapshot of the current run was taken.
#[derive(Clone, Debug, PartialEq)]
pub struct Arrival {
    /// Another number of configurations than the results before.
    pub new_design: bool,
    /// The run ended (done or cancelled) with this snapshot.
    pub finished: bool,
}

#[derive(Clone, Debug)]
pub struct Session {
    /// Preset name or path the study came from.
    pub source: String,
    /// The document the study was read from: `w` and `e` write into it,
    /// keeping its comments and key order.
    pub origin: Option<crate::preset::Source>,
    /// The edited study.
    pub study: Study,
    /// The study as last loaded or written.
    saved: Study,
    /// Number of the current (or last) run; 0 before the first.
    pub generation: u64,
    pub run: RunStatus,
    pub run_error: Option<String>,
    pub results: Option<Results>,
    /// The run `results` came from.
    pub results_generation: u64,
    pub reanalysis: Option<Reanalysis>,
    analysis_in_flight: bool,
    analysis_wanted: bool,
    /// The statistic shown and analysed.
    pub statistic: Statistic,
    /// Samples per second of the last run that ran long enough to tell.
    measured_rate: Option<f64>,
    /// A finished report opened read-only (`tui --report`): what it is.
    pub read_only: Option<String>,
    /// A calibrated run is shown uncalibrated (the same robots).
    pub uncalibrated: bool,
    /// The run's own (calibrated) results while `results` shows their
    /// uncalibrated view.
    calibrated_results: Option<Results>,
    /// The view (uncalibrated or not) and the study of the re-analysis in
    /// flight: a toggle or an edit of the analysis settings can change the
    /// results on screen before it arrives.
    analysis_view: Option<(bool, Arc<Study>)>,
    /// The study of the run going on (or last started).
    run_study: Option<Study>,
    /// Why the last re-analysis in memory failed.
    pub reanalysis_error: Option<String>,
}

impl Session {
    pub fn new(study: Study, source: impl Into<String>) -> Session {
        Session {
            source: source.into(),
            origin: None,
            saved: study.clone(),
            statistic: study.analysis.statistic,
            study,
            generation: 0,
            run: RunStatus::Idle,
            run_error: None,
            results: None,
            results_generation: 0,
            reanalysis: None,
            analysis_in_flight: false,
            analysis_wanted: false,
            measured_rate: None,
            read_only: None,
            uncalibrated: false,
            calibrated_results: None,
            analysis_view: None,
            run_study: None,
            reanalysis_error: None,
        }
    }

    /// Shows `results`, or their uncalibrated view while that is chosen.
    fn show(&mut self, results: Results) {
        match (self.uncalibrated, results.digest.uncalibrated.clone()) {
            (true, Some(view)) => {
                self.results = Some(Results {
                    snapshot: view.snapshot,
                    digest: view.digest,
                });
                self.calibrated_results = Some(results);
            }
            _ => {
                self.uncalibrated = false;
                self.results = Some(results);
                self.calibrated_results = None;
            }
        }
    }

    /// Whether the results are a calibrated run's (they have two views).
    pub fn has_views(&self) -> bool {
        self.calibrated_results.is_some()
            || self
                .results
                .as_ref()
                .is_some_and(|r| r.digest.uncalibrated.is_some())
    }

    /// The digest of the view not on screen (a calibrated run's other
    /// statistics), for the panes that show both.
    pub fn other_view(&self) -> Option<&Digest> {
        match &self.calibrated_results {
            Some(own) => Some(&own.digest),
            None => self
                .results
                .as_ref()?
                .digest
                .uncalibrated
                .as_ref()
                .map(|v| &*v.digest),
        }
    }

    /// Toggles a calibrated run's results between calibrated and
    /// uncalibrated; `false` (nothing changes) for other results.
    pub fn toggle_calibration(&mut self, out: &mut Vec<Command>) -> bool {
        if !self.has_views() {
            return false;
        }
        let own = match self.calibrated_results.take() {
            Some(own) => own,
            None => match self.results.take() {
                Some(r) => r,
                None => return false,
            },
        };
        self.uncalibrated = !self.uncalibrated;
        self.show(own);
        self.reanalysis = None;
        self.request_analysis(out);
        true
    }

    /// How long a run of the edited study is expected to take, at the speed
    /// of the last run (or an assumed one before any).
    pub fn estimate(&self) -> Estimate {
        Estimate {
            samples: self.study.total_trials(),
            samples_per_second: self.measured_rate.unwrap_or(ASSUMED_SAMPLES_PER_SECOND),
            measured: self.measured_rate.is_some(),
        }
    }

    /// The edited study differs from the last loaded / written one.
    pub fn unsaved(&self) -> bool {
        self.study != self.saved
    }

    /// `study` was written: it is the saved one now.
    pub fn mark_saved(&mut self, study: Study) {
        self.saved = study;
    }

    /// The results on screen came from other settings than the edited ones.
    pub fn stale(&self) -> bool {
        self.results
            .as_ref()
            .is_some_and(|r| *r.snapshot.study != self.study)
    }

    /// Whether a run is going (or being cancelled).
    pub fn running(&self) -> bool {
        matches!(self.run, RunStatus::Running | RunStatus::Cancelling)
    }

    /// Responses of the results (or of the edited study before any run).
    pub fn responses(&self) -> Vec<Response> {
        match &self.results {
            Some(r) => r.snapshot.table.responses.clone(),
            None => self.study.responses(),
        }
    }

    /// The analysis to draw and whether a re-analysis on `self.statistic`
    /// is still on its way (then what is returned is on another statistic).
    pub fn analysis(&self) -> Option<(&[Analysis], bool)> {
        let r = self.results.as_ref()?;
        let snap = &r.snapshot;
        if snap.study.analysis.statistic == self.statistic {
            return Some((&snap.analysis, false));
        }
        match &self.reanalysis {
            Some(re) if re.statistic == self.statistic => {
                Some((&re.analysis, re.round != snap.round))
            }
            _ => Some((&snap.analysis, true)),
        }
    }

    /// Starts a run of the edited study (cancelling one that is going);
    /// its generation, or why the study cannot run.
    pub fn start_run(&mut self, out: &mut Vec<Command>) -> Result<u64, String> {
        if let Some(what) = &self.read_only {
            return Err(format!("{what} is open read-only"));
        }
        self.study.validate().map_err(|e| e.to_string())?;
        if self.running() {
            out.push(Command::CancelRun);
        }
        self.generation += 1;
        self.run = RunStatus::Running;
        self.run_error = None;
        self.reanalysis = None;
        self.analysis_in_flight = false;
        self.analysis_wanted = false;
        self.run_study = Some(self.study.clone());
        out.push(Command::StartRun {
            generation: self.generation,
            study: Box::new(self.study.clone()),
        });
        Ok(self.generation)
    }

    /// Asks the run to stop; false when none is running.
    pub fn cancel_run(&mut self, out: &mut Vec<Command>) -> bool {
        if self.run != RunStatus::Running {
            return false;
        }
        self.run = RunStatus::Cancelling;
        out.push(Command::CancelRun);
        true
    }

    /// Takes a validated edit: results become stale and a running run restarts.
    pub fn set_study(&mut self, study: Study, out: &mut Vec<Command>) -> StudyChange {
        if study == self.study {
            return StudyChange::Unchanged;
        }
        let reads_only = self.run_results().map_or_else(
            || self.running(),
            |r| reanalyse::same_run(&r.snapshot.study, &self.study),
        ) && self.run_study_is(&study);
        self.study = study;
        let adopted = self.adopt_analysis();
        self.request_analysis(out);
        if reads_only {
            return if adopted {
                StudyChange::Reanalysed
            } else {
                StudyChange::ReanalysisFailed
            };
        }
        let run_goes_on = self
            .run_study
            .as_ref()
            .is_some_and(|s| reanalyse::same_run(s, &self.study));
        if self.running() && run_goes_on {
            return StudyChange::Reanalysed;
        }
        if self.running() && self.estimate().is_long() {
            return StudyChange::RestartNeedsConfirmation;
        }
        if self.running() && self.start_run(out).is_ok() {
            StudyChange::Restarted
        } else {
            StudyChange::Changed
        }
    }

    /// Whether `study` is a run of the study of the run going on (when one
    /// is going).
    fn run_study_is(&self, study: &Study) -> bool {
        !self.running()
            || self
                .run_study
                .as_ref()
                .is_some_and(|s| reanalyse::same_run(s, study))
    }

    /// The results of the run: a calibrated run's own (calibrated) ones
    /// while their uncalibrated view is on screen.
    pub fn run_results(&self) -> Option<&Results> {
        self.calibrated_results.as_ref().or(self.results.as_ref())
    }

    /// The results on screen re-analysed in memory under the edited
    /// study's analysis settings and checks, when they differ; false when
    /// that failed (then they are kept and the reason is in
    /// `reanalysis_error`).
    fn adopt_analysis(&mut self) -> bool {
        let Some(own) = self.run_results() else {
            return true;
        };
        if !reanalyse::differs(&own.snapshot.study, &self.study) {
            return true;
        }
        match reanalyse::reanalysed(&own.snapshot, &own.digest, &self.study) {
            Ok((snapshot, digest)) => {
                self.reanalysis_error = None;
                self.show(Results { snapshot, digest });
                self.reanalysis = None;
                true
            }
            Err(e) => {
                self.reanalysis_error = Some(e.to_string());
                false
            }
        }
    }

    /// Steps the statistic and asks for its analysis when needed.
    pub fn cycle_statistic(&mut self, out: &mut Vec<Command>) {
        self.statistic = self.statistic.next();
        self.request_analysis(out);
    }

    /// Takes a snapshot of run `generation`; `None` when it is of an older run.
    pub fn on_snapshot(
        &mut self,
        generation: u64,
        snapshot: Arc<Snapshot>,
        digest: Arc<Digest>,
        out: &mut Vec<Command>,
    ) -> Option<Arrival> {
        if generation != self.generation {
            return None;
        }
        let configs = snapshot.table.configs;
        let new_design = self
            .results
            .as_ref()
            .is_none_or(|r| r.snapshot.table.configs != configs);
        let finished = snapshot.state != RunState::Running;
        if snapshot.elapsed.as_secs_f64() >= MEASURED_AFTER_SECONDS && snapshot.trials_done > 0 {
            self.measured_rate = Some(snapshot.trials_per_second());
        }
        if finished {
            self.run = RunStatus::Finished;
        }
        self.show(Results { snapshot, digest });
        self.results_generation = generation;
        // the run's analysis settings and checks may be older than the edited
        self.adopt_analysis();
        self.request_analysis(out);
        Some(Arrival {
            new_design,
            finished,
        })
    }

    /// Run `generation` failed; false when it is an older run.
    pub fn on_run_failed(&mut self, generation: u64, message: &str) -> bool {
        if generation != self.generation {
            return false;
        }
        self.run = RunStatus::Failed;
        self.run_error = Some(message.to_string());
        true
    }

    /// Takes a re-analysis; the error when it failed.
    pub fn on_analysis(
        &mut self,
        generation: u64,
        round: usize,
        statistic: Statistic,
        result: Result<Vec<Analysis>, String>,
        out: &mut Vec<Command>,
    ) -> Result<(), String> {
        if generation != self.generation {
            return Ok(());
        }
        self.analysis_in_flight = false;
        // it must be of the view on screen (calibrated or not) and of its
        // analysis settings
        let current = self.results.as_ref().map(|r| &r.snapshot.study);
        let of_screen = self
            .analysis_view
            .take()
            .is_some_and(|(view, study)| view == self.uncalibrated && Some(&study) == current);
        if !of_screen {
            self.analysis_wanted = false;
            self.request_analysis(out);
            return Ok(());
        }
        let taken = match result {
            Ok(analysis) => {
                if statistic == self.statistic {
                    self.reanalysis = Some(Reanalysis {
                        statistic,
                        round,
                        analysis,
                    });
                }
                Ok(())
            }
            Err(e) => Err(e),
        };
        if self.analysis_wanted {
            self.analysis_wanted = false;
            self.request_analysis(out);
        }
        taken
    }

    /// Asks for the analysis on `self.statistic` of the current results when
    /// the snapshot does not carry it; one at a time.
    fn request_analysis(&mut self, out: &mut Vec<Command>) {
        let Some(r) = &self.results else { return };
        let snap = &r.snapshot;
        if snap.study.analysis.statistic == self.statistic || snap.study.factors.is_empty() {
            return;
        }
        if self
            .reanalysis
            .as_ref()
            .is_some_and(|re| re.statistic == self.statistic && re.round == snap.round)
        {
            return;
        }
        if self.analysis_in_flight {
            self.analysis_wanted = true;
            return;
        }
        self.analysis_in_flight = true;
        self.analysis_view = Some((self.uncalibrated, Arc::clone(&snap.study)));
        out.push(Command::Analyze {
            generation: self.generation,
            round: snap.round,
            study: Arc::clone(&snap.study),
            table: Arc::clone(&snap.table),
            statistic: self.statistic,
        });
    }
}
