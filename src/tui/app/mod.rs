//! The explorer's state and its pure `update(event) -> commands`: no I/O,
//! no threads, no clock.
//!
//! An [`App`] is a [`Session`] (the study, its runs and results), a
//! [`View`] (what each pane shows) and the modal state: the editor or
//! question that is open, the help overlay and the status message.
//!
//! Keys become actions through the keymap; everything that must happen
//! outside (start or cancel a run, re-analyse on another statistic, write a
//! file, quit) comes back as a [`Command`] for the runtime. Tests drive
//! this with key sequences.
//!
//! This file dispatches events and keys by mode; what the keys do is in
//! `panes` (normal mode), `edits` (changing the study) and `files` (the
//! path prompt and writes).

use std::path::PathBuf;
use std::sync::Arc;

use crossterm::event::KeyEvent;

use crate::mc::Snapshot;
use crate::report::infeasible::withheld_reason;
use crate::report::number::sig;
use crate::study::Study;

use super::event::{Event, WriteKind};
use super::keymap::{self, Action, Context};
use super::setup_fields::{self as fields, Field};

mod allocation;
mod edits;
mod files;
mod filter;
mod history;
mod map;
mod panes;
mod sobol;
mod views;

pub use edits::with_cursor;
pub use history::{Destructive, History};
pub use map::MapJob;
pub use sobol::SobolJob;

pub use super::command::Command;
pub use super::session::{Reanalysis, Results, RunStatus, Session};
pub use super::view::{
    AllocationView, ConfigsView, EffectsView, HistogramView, MapView, Overlay, Pane, SetupView,
    SobolView, SortMode, View,
};
pub use allocation::{AllocationJob, AllocationStatus};

/// What the one-line cell editor edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EditField {
    /// A setup cell.
    Setup(Field),
    /// A cell of the checks or analysis view.
    View(Field),
}

/// Modal input state.
#[derive(Clone, Debug, PartialEq)]
pub enum Mode {
    Normal,
    /// Editing a cell; `error` is the reason the last Enter was refused.
    Edit {
        field: EditField,
        buffer: String,
        error: Option<String>,
    },
    /// The configurations filter's one-line editor (`/`).
    Filter {
        buffer: String,
    },
    /// The one-line path prompt of `e` / `w`.
    Prompt {
        kind: WriteKind,
        buffer: String,
    },
    /// The file exists: overwrite it (y/n)?
    ConfirmOverwrite,
    /// Unsaved edits: quit anyway (y/n)?
    ConfirmQuit,
    /// The run is expected to take long: start it (y/n)? `restart`: an
    /// edit during a run asks to restart it with the new settings.
    ConfirmRun {
        restart: bool,
    },
    /// A key that throws work away: do it (y/n)?
    ConfirmDestructive {
        what: Destructive,
        question: String,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Error,
}

#[derive(Clone, Debug)]
struct PendingWrite {
    kind: WriteKind,
    /// The path as typed, for the prompt when the write fails.
    typed: String,
    path: PathBuf,
    contents: String,
    /// For `w`: the study that becomes "saved" once written.
    study: Option<Study>,
}

pub struct App {
    pub session: Session,
    pub view: View,
    pub mode: Mode,
    /// The tolerance allocation (`O`) and its answer.
    pub allocation: AllocationJob,
    /// The help overlay is open (over whatever mode).
    pub help: bool,
    pub message: Option<(Level, String)>,
    pending_write: Option<PendingWrite>,
    pub no_color: bool,
    /// A plain terminal: draw ASCII only.
    pub ascii: bool,
    /// The home directory a typed `~` stands for.
    pub home: Option<PathBuf>,
    pub quit: bool,
    /// The exit code asked for by a signal (128 + its number).
    pub exit_code: Option<u8>,
    /// The map view's job and its latest map.
    pub map: Option<MapJob>,
    /// The marked configuration's map, for the map view's Δ (`d`).
    pub marked_map: Option<MapJob>,
    /// Map jobs started so far (the last one's number).
    map_jobs: u64,
    /// The Sobol view's job and its latest snapshot.
    pub sobol: Option<SobolJob>,
    /// Sobol jobs started so far (the last one's number).
    sobol_jobs: u64,
    /// Samples (rows of A and B) of the Sobol view's jobs: `deltatol
    /// sobol`'s default, [`crate::mc::sobol::DEFAULT_SAMPLES`].
    pub sobol_samples: u64,
    /// The edits of the study, for undo and redo.
    pub history: History,
    /// Every message so far, oldest first (`L` shows them).
    pub log: Vec<(Level, String)>,
    /// The message log is open (over whatever mode).
    pub log_open: bool,
    /// The one-line editor's cursor: before this character (`None`: at
    /// the end of the line).
    pub line_cursor: Option<usize>,
    /// Colours for a light terminal background (`T`, `DELTATOL_THEME`).
    pub light: bool,
}

impl App {
    pub fn new(study: Study, source: impl Into<String>, no_color: bool) -> App {
        let mut app = App {
            session: Session::new(study, source),
            view: View::default(),
            mode: Mode::Normal,
            allocation: AllocationJob::default(),
            help: false,
            message: None,
            pending_write: None,
            no_color,
            ascii: false,
            home: None,
            quit: false,
            exit_code: None,
            map: None,
            marked_map: None,
            map_jobs: 0,
            sobol: None,
            sobol_jobs: 0,
            sobol_samples: crate::mc::sobol::DEFAULT_SAMPLES,
            history: History::default(),
            log: Vec::new(),
            log_open: false,
            line_cursor: None,
            light: false,
        };
        let rows = app.setup_rows();
        app.view.setup.clamp(&rows, true);
        app
    }

    /// Shows `snapshot`, a finished run read from a report, read-only:
    /// nothing can be edited or run. `what` names it (the file).
    pub fn open_report(&mut self, snapshot: Snapshot, what: String) -> Vec<Command> {
        let mut out = Vec::new();
        self.session.read_only = Some(what.clone());
        let snapshot = Arc::new(snapshot);
        let digest = Arc::new(crate::tui::digest::Digest::of(&snapshot));
        let generation = self.session.generation;
        if self
            .session
            .on_snapshot(generation, snapshot, digest, &mut out)
            .is_some()
        {
            self.view.configs.reset();
            self.reorder_configs();
        }
        self.set_info(format!("{what}: a finished run, read-only"));
        out
    }

    // ----- derived state -------------------------------------------------

    /// Index of the selected response in the results' table.
    pub fn response_index(&self) -> usize {
        self.session
            .responses()
            .iter()
            .position(|r| *r == self.view.response)
            .unwrap_or(0)
    }

    /// The configuration's value of the selected statistic and response.
    pub fn config_value(&self, config: usize) -> f64 {
        self.session
            .results
            .as_ref()
            .and_then(|r| r.digest.summary(config, self.response_index()))
            .map_or(f64::NAN, |s| s.get(self.session.statistic))
    }

    /// `config` − the marked configuration, of the selected response and
    /// statistic, with u(Δ) paired when the run's configurations share
    /// their random numbers (`None` without a mark or results).
    pub fn config_delta(&self, config: usize) -> Option<crate::compare::Delta> {
        let marked = self.view.configs.marked?;
        let r = self.session.results.as_ref()?;
        let table = &r.snapshot.table;
        let ri = self.response_index();
        if ri >= table.responses.len() || config >= r.digest.configs || marked >= r.digest.configs {
            return None;
        }
        let side = |config| crate::compare::Side { table, config };
        Some(crate::compare::delta(
            side(marked),
            side(config),
            (self.view.response, ri, ri),
            self.session.statistic,
            r.snapshot.study.monte_carlo.common_random_numbers,
        ))
    }

    /// The Monte Carlo standard uncertainty of [`App::config_value`].
    pub fn config_u(&self, config: usize) -> f64 {
        self.session
            .results
            .as_ref()
            .and_then(|r| r.digest.summary(config, self.response_index()))
            .map_or(f64::NAN, |s| s.u_of(self.session.statistic))
    }

    /// Why no effect of the results is called significant: a configuration
    /// has too many infeasible trials.
    pub fn significance_withheld(&self) -> Option<String> {
        let r = self.session.results.as_ref()?;
        let worst = r.digest.withheld.as_ref()?;
        Some(withheld_reason(worst, r.digest.label(worst.config)))
    }

    pub fn setup_rows(&self) -> Vec<fields::Row> {
        fields::rows(&self.session.study)
    }

    /// The setup cell under the cursor.
    pub fn setup_field(&self) -> Option<Field> {
        self.view.setup.field(&self.setup_rows())
    }

    /// The y/n question of a confirmation mode.
    pub fn question(&self) -> Option<String> {
        match &self.mode {
            Mode::ConfirmDestructive { question, .. } => Some(question.clone()),
            Mode::ConfirmOverwrite => Some(match &self.pending_write {
                Some(p) => format!("{} exists: overwrite it? (y/n)", p.path.display()),
                None => "the file exists: overwrite it? (y/n)".into(),
            }),
            Mode::ConfirmQuit => Some(format!(
                "unsaved edits ({} writes them): quit anyway? (y/n)",
                keymap::normal_key(Action::WritePreset)
            )),
            &Mode::ConfirmRun { restart } => {
                let e = self.session.estimate();
                let what = if restart {
                    "settings changed: a run of them"
                } else {
                    "this run"
                };
                Some(format!(
                    "{what} takes about {} ({} samples at {} samples/s, {}): {}? (y/n)",
                    about(e.seconds()),
                    amount(e.samples as f64),
                    amount(e.samples_per_second),
                    if e.measured {
                        "as fast as the last run"
                    } else {
                        "an assumed speed"
                    },
                    if restart {
                        "restart with them"
                    } else {
                        "start it"
                    }
                ))
            }
            _ => None,
        }
    }

    // ----- update ----------------------------------------------------------

    /// Applies one event; returns what the runtime must do.
    pub fn update(&mut self, event: Event) -> Vec<Command> {
        let mut out = Vec::new();
        match event {
            Event::Key(key) => self.on_key(key, &mut out),
            // a resize can leave fragments of the old frame: repaint all
            Event::Resize(..) | Event::Continued => out.push(Command::Redraw),
            Event::Suspend => out.push(Command::Suspend),
            Event::Signal(n) => {
                self.quit = true;
                self.exit_code = Some(u8::try_from(128 + n).unwrap_or(u8::MAX));
                out.push(Command::Quit);
            }
            Event::Snapshot {
                generation,
                snapshot,
                digest,
            } => {
                if let Some(arrival) = self
                    .session
                    .on_snapshot(generation, snapshot, digest, &mut out)
                {
                    if arrival.new_design {
                        self.view.configs.reset();
                    }
                    if arrival.finished
                        && let Some(r) = &self.session.results
                    {
                        self.set_info(finished_message(generation, &r.snapshot));
                    }
                    self.reorder_configs();
                    self.refresh_map(&mut out);
                    self.refresh_sobol(&mut out);
                }
            }
            Event::Map {
                job,
                map,
                summaries,
            } => self.on_map(job, map, summaries),
            Event::MapFailed { job, message } => self.on_map_failed(job, message),
            Event::Sobol { job, snapshot } => self.on_sobol(job, snapshot),
            Event::SobolFailed { job, message } => self.on_sobol_failed(job, message),
            Event::RunFailed {
                generation,
                message,
            } => {
                if self.session.on_run_failed(generation, &message) {
                    self.set_error(format!("run failed: {message}"));
                }
            }
            Event::Analysis {
                generation,
                round,
                statistic,
                result,
            } => {
                if let Err(e) = self
                    .session
                    .on_analysis(generation, round, statistic, result, &mut out)
                {
                    self.set_error(format!("analysis on {statistic} failed: {e}"));
                }
            }
            Event::Written {
                kind,
                path,
                outcome,
            } => self.on_written(kind, path, outcome),
            Event::AllocationProgress { job, progress } => {
                self.on_allocation_progress(job, progress)
            }
            Event::Allocation { job, result } => self.on_allocation(job, result),
            Event::InputClosed(why) => {
                self.quit = true;
                self.set_error(format!("input closed: {why}"));
                out.push(Command::Quit);
            }
        }
        out
    }

    fn set_info(&mut self, m: impl Into<String>) {
        self.say(Level::Info, m.into());
    }

    fn set_error(&mut self, m: impl Into<String>) {
        self.say(Level::Error, m.into());
    }

    /// A warning about the study as it was read (a setting that has no
    /// effect), on the status line and in the log.
    pub fn warn(&mut self, m: impl Into<String>) {
        self.say(Level::Error, m.into());
    }

    fn on_key(&mut self, key: KeyEvent, out: &mut Vec<Command>) {
        match keymap::action(&[Context::Anywhere], &key) {
            Some(Action::Redraw) => return out.push(Command::Redraw),
            Some(Action::Suspend) => return out.push(Command::Suspend),
            _ => {}
        }
        if self.help {
            let help = &mut self.view.help;
            match keymap::action(&[Context::Help], &key) {
                Some(Action::CloseHelp) => self.help = false,
                Some(Action::Up) => help.by(-1),
                Some(Action::Down) => help.by(1),
                Some(Action::PageUp) => help.by(-10),
                Some(Action::PageDown) => help.by(10),
                Some(Action::First) => help.by(-1_000_000),
                Some(Action::Last) => help.by(1_000_000),
                _ => {}
            }
            return;
        }
        if self.log_open {
            let log = &mut self.view.log;
            match keymap::action(&[Context::Log, Context::Help], &key) {
                Some(Action::CloseLog | Action::CloseHelp) => self.log_open = false,
                Some(Action::Up) => log.by(-1),
                Some(Action::Down) => log.by(1),
                Some(Action::PageUp) => log.by(-10),
                Some(Action::PageDown) => log.by(10),
                Some(Action::First) => log.by(-1_000_000),
                Some(Action::Last) => log.by(1_000_000),
                _ => {}
            }
            return;
        }
        match self.mode.clone() {
            Mode::Normal => match self.view.overlay {
                Some(overlay) => self.on_view_key(overlay, key, out),
                None => match keymap::action(&keymap::normal(self.view.focus), &key) {
                    Some(Action::TypeIntoCell) => self.type_into_cell(&key),
                    Some(action) => self.act(action, out),
                    None => {}
                },
            },
            Mode::Edit { field, buffer, .. } => self.on_edit_key(key, field, buffer, out),
            Mode::Prompt { kind, buffer } => self.on_prompt_key(key, kind, buffer, out),
            Mode::Filter { buffer } => self.on_filter_key(key, buffer, out),
            Mode::ConfirmOverwrite => match keymap::action(&[Context::Confirm], &key) {
                Some(Action::Yes) => {
                    if let Some(p) = &self.pending_write {
                        out.push(Command::Write {
                            kind: p.kind,
                            path: p.path.clone(),
                            contents: p.contents.clone(),
                            overwrite: true,
                        });
                    }
                    self.mode = Mode::Normal;
                }
                Some(Action::No | Action::Interrupt) => self.refuse_overwrite(),
                _ => {}
            },
            Mode::ConfirmRun { restart } => {
                match keymap::action(&[Context::Confirm], &key) {
                    Some(Action::Yes) => {
                        self.mode = Mode::Normal;
                        self.start_run_now(out);
                    }
                    Some(Action::No | Action::Interrupt) => {
                        self.mode = Mode::Normal;
                        let run = keymap::normal_key(Action::Run);
                        self.set_info(if restart {
                        format!("not restarted: the run goes on with the old settings ({run} restarts)")
                    } else {
                        format!("not started ({run} asks again)")
                    });
                    }
                    Some(Action::Quit) => self.ask_quit(out),
                    _ => {}
                }
            }
            Mode::ConfirmDestructive { what, .. } => {
                match keymap::action(&[Context::Confirm], &key) {
                    Some(Action::Yes) => self.on_confirmed(what, true, out),
                    Some(Action::No | Action::Interrupt) => self.on_confirmed(what, false, out),
                    _ => {}
                }
            }
            Mode::ConfirmQuit => match keymap::action(&[Context::Confirm], &key) {
                Some(Action::Yes | Action::Quit | Action::Interrupt) => {
                    self.quit = true;
                    out.push(Command::Quit);
                }
                Some(Action::No) => {
                    self.mode = Mode::Normal;
                    self.message = None;
                }
                _ => {}
            },
        }
    }

    fn ask_quit(&mut self, out: &mut Vec<Command>) {
        if self.session.unsaved() {
            self.mode = Mode::ConfirmQuit;
            self.message = None;
        } else {
            self.quit = true;
            out.push(Command::Quit);
        }
    }
}

/// A duration as people plan with it: `40 s`, `12 min`, `8777 h`, `31 years`.
pub fn about(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "forever".into();
    }
    let hours = seconds / 3600.0;
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if hours < 2.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if hours < 24.0 * 365.0 * 2.0 {
        format!("{hours:.0} h")
    } else {
        format!("{:.0} years", hours / (24.0 * 365.25))
    }
}

/// A large count in short: `950`, `21.1 k`, `100 M`, `2.7e14`.
pub fn amount(x: f64) -> String {
    if x >= 1e12 {
        format!("{x:.1e}")
    } else if x >= 1e9 {
        format!("{} G", sig(x / 1e9))
    } else if x >= 1e6 {
        format!("{} M", sig(x / 1e6))
    } else if x >= 1e3 {
        format!("{} k", sig(x / 1e3))
    } else {
        format!("{x:.0}")
    }
}

/// "run 3 done: 640000 samples in 1.2 s".
fn finished_message(generation: u64, snapshot: &Snapshot) -> String {
    format!(
        "run {generation} {}: {} samples in {:.1} s",
        snapshot.state.name(),
        snapshot.trials_done,
        snapshot.elapsed.as_secs_f64()
    )
}
