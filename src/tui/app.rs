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

use std::path::PathBuf;
use std::sync::Arc;

use crossterm::event::KeyEvent;

use crate::design::treatment_label;
use crate::mc::{Snapshot, StatsTable};
use crate::study::{Statistic, Study};

use super::event::{Event, WriteKind, WriteOutcome};
use super::export;
use super::keymap::{self, Action, Context};
use super::setup_fields::{self as fields, Field};

pub use super::session::{Reanalysis, Results, RunStatus, Session};
pub use super::view::{ConfigsView, EffectsView, HistogramView, Pane, SetupView, SortMode, View};

/// What the runtime is asked to do.
#[derive(Clone, Debug)]
pub enum Command {
    /// Cancel any previous run and start `study` as run `generation`.
    StartRun {
        generation: u64,
        study: Box<Study>,
    },
    CancelRun,
    /// Re-analyse `table` of run `generation` on `statistic` (off the UI thread).
    Analyze {
        generation: u64,
        round: usize,
        study: Arc<Study>,
        table: Arc<StatsTable>,
        statistic: Statistic,
    },
    /// Write `contents` to `path` atomically; refuse an existing file unless `overwrite`.
    Write {
        kind: WriteKind,
        path: PathBuf,
        contents: String,
        overwrite: bool,
    },
    Quit,
}

/// Modal input state.
#[derive(Clone, Debug, PartialEq)]
pub enum Mode {
    Normal,
    /// Editing a setup cell; `error` is the reason the last Enter was refused.
    Edit {
        field: Field,
        buffer: String,
        error: Option<String>,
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
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Error,
}

#[derive(Clone, Debug)]
struct PendingWrite {
    kind: WriteKind,
    path: PathBuf,
    contents: String,
    /// For `w`: the study that becomes "saved" once written.
    study: Option<Study>,
}

pub struct App {
    pub session: Session,
    pub view: View,
    pub mode: Mode,
    /// The help overlay is open (over whatever mode).
    pub help: bool,
    pub message: Option<(Level, String)>,
    pending_write: Option<PendingWrite>,
    pub no_color: bool,
    pub quit: bool,
}

/// What a key did to a one-line editor (cell editor and path prompt).
enum Line {
    Changed,
    Unchanged,
    Submit,
    Cancel,
    /// Ctrl-C: leave the editor and ask to quit.
    Interrupt,
}

fn edit_line(key: &KeyEvent, buffer: &mut String) -> Line {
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
    pub fn new(study: Study, source: impl Into<String>, no_color: bool) -> App {
        let mut app = App {
            session: Session::new(study, source),
            view: View::default(),
            mode: Mode::Normal,
            help: false,
            message: None,
            pending_write: None,
            no_color,
            quit: false,
        };
        let rows = app.setup_rows();
        app.view.setup.clamp(&rows, true);
        app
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

    pub fn setup_rows(&self) -> Vec<fields::Row> {
        fields::rows(&self.session.study)
    }

    /// The setup cell under the cursor.
    pub fn setup_field(&self) -> Option<Field> {
        self.view.setup.field(&self.setup_rows())
    }

    /// The y/n question of a confirmation mode.
    pub fn question(&self) -> Option<String> {
        match self.mode {
            Mode::ConfirmOverwrite => Some(match &self.pending_write {
                Some(p) => format!("{} exists: overwrite it? (y/n)", p.path.display()),
                None => "the file exists: overwrite it? (y/n)".into(),
            }),
            Mode::ConfirmQuit => Some(format!(
                "unsaved edits ({} writes them): quit anyway? (y/n)",
                keymap::normal_key(Action::WritePreset)
            )),
            _ => None,
        }
    }

    // ----- update ----------------------------------------------------------

    /// Applies one event; returns what the runtime must do.
    pub fn update(&mut self, event: Event) -> Vec<Command> {
        let mut out = Vec::new();
        match event {
            Event::Key(key) => self.on_key(key, &mut out),
            Event::Resize(..) => {}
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
                }
            }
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
            Event::InputClosed(why) => {
                self.quit = true;
                self.set_error(format!("input closed: {why}"));
                out.push(Command::Quit);
            }
        }
        out
    }

    fn set_info(&mut self, m: impl Into<String>) {
        self.message = Some((Level::Info, m.into()));
    }

    fn set_error(&mut self, m: impl Into<String>) {
        self.message = Some((Level::Error, m.into()));
    }

    fn on_key(&mut self, key: KeyEvent, out: &mut Vec<Command>) {
        if self.help {
            if keymap::action(&[Context::Help], &key) == Some(Action::CloseHelp) {
                self.help = false;
            }
            return;
        }
        match self.mode.clone() {
            Mode::Normal => {
                if let Some(action) = keymap::action(&keymap::normal(self.view.focus), &key) {
                    self.act(action, out);
                }
            }
            Mode::Edit { field, buffer, .. } => self.on_edit_key(key, field, buffer, out),
            Mode::Prompt { kind, buffer } => self.on_prompt_key(key, kind, buffer, out),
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

    /// Carries out a key of normal mode.
    fn act(&mut self, action: Action, out: &mut Vec<Command>) {
        match action {
            Action::Quit => self.ask_quit(out),
            Action::OpenHelp => self.help = true,
            Action::NextPane => self.view.set_focus(self.view.focus.step(true)),
            Action::PrevPane => self.view.set_focus(self.view.focus.step(false)),
            Action::Up => self.move_cursor(0, -1),
            Action::Down => self.move_cursor(0, 1),
            Action::Left => self.move_cursor(-1, 0),
            Action::Right => self.move_cursor(1, 0),
            Action::PageUp => self.move_cursor(0, -10),
            Action::PageDown => self.move_cursor(0, 10),
            Action::First => self.move_cursor(0, -1_000_000),
            Action::Last => self.move_cursor(0, 1_000_000),
            Action::Dismiss => self.message = None,
            Action::Edit => self.start_edit(out),
            Action::AddFactor => self.add_factor(out),
            Action::DeleteFactor => self.delete_factor(out),
            Action::Run => self.start_run(out),
            Action::CancelRun => {
                if self.session.cancel_run(out) {
                    self.set_info("cancelling the run");
                } else {
                    self.set_info("no run to cancel");
                }
            }
            Action::PrevResponse => self.step_response(-1),
            Action::NextResponse => self.step_response(1),
            Action::Response(i) => {
                if let Some(r) = self.session.responses().get(usize::from(i)) {
                    self.view.response = *r;
                    self.reorder_configs();
                }
            }
            Action::CycleStatistic => {
                self.session.cycle_statistic(out);
                self.reorder_configs();
            }
            Action::CycleSort => {
                self.view.configs.sort = self.view.configs.sort.next();
                self.reorder_configs();
            }
            Action::Choose => self.choose(),
            Action::Export => self.start_export(),
            Action::WritePreset => {
                self.mode = Mode::Prompt {
                    kind: WriteKind::Preset,
                    buffer: export::preset_name(&self.session.source),
                };
            }
            Action::ToggleInteractions => self.view.toggle_interactions(),
            Action::TogglePooled => self.view.histogram.pooled = !self.view.histogram.pooled,
            // Keys of the editors, questions and the help overlay.
            Action::CloseHelp
            | Action::Submit
            | Action::Cancel
            | Action::DeleteChar
            | Action::ClearLine
            | Action::Yes
            | Action::No
            | Action::Interrupt => {}
        }
    }

    fn refuse_overwrite(&mut self) {
        let path = self.pending_write.take().map(|p| p.path);
        self.mode = Mode::Normal;
        self.set_info(match path {
            Some(p) => format!("not overwritten: {}", p.display()),
            None => "not overwritten".into(),
        });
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

    /// The configurations in the pane's order for the statistic and response shown.
    fn reorder_configs(&mut self) {
        let n = self
            .session
            .results
            .as_ref()
            .map_or(0, |r| r.digest.configs);
        let value: Vec<f64> = (0..n).map(|c| self.config_value(c)).collect();
        let pass = self
            .session
            .results
            .as_ref()
            .map_or(&[][..], |r| &r.digest.pass);
        self.view.configs.reorder(&value, pass);
    }

    fn step_response(&mut self, d: isize) {
        let rs = self.session.responses();
        if rs.is_empty() {
            return;
        }
        let n = rs.len() as isize;
        let i = (self.response_index() as isize + d).rem_euclid(n) as usize;
        self.view.response = rs[i];
        self.reorder_configs();
    }

    /// Arrows and pages in the focused pane.
    fn move_cursor(&mut self, dx: isize, dy: isize) {
        match self.view.focus {
            Pane::Setup => {
                let rows = self.setup_rows();
                self.view.setup.move_by(&rows, dx, dy);
            }
            Pane::Configs | Pane::Histogram => {
                self.view.configs.move_by(dy);
                if self.view.focus == Pane::Histogram && dx != 0 {
                    self.step_response(dx);
                }
            }
            Pane::Effects => {
                let interactions = self.view.effects.interactions;
                let len = self
                    .session
                    .analysis()
                    .and_then(|(a, _)| a.get(self.response_index()))
                    .map_or(0, |a| {
                        if interactions {
                            a.interactions.len()
                        } else {
                            a.main_effects.len()
                        }
                    });
                self.view.effects.scroll_by(dy, len);
            }
            Pane::Pareto => {
                if dx != 0 {
                    self.step_response(dx);
                }
            }
        }
    }

    // ----- setup edits -----------------------------------------------------

    fn start_edit(&mut self, out: &mut Vec<Command>) {
        let Some(field) = self.setup_field() else {
            return;
        };
        if fields::is_choice(field) {
            self.commit(field, "", out);
            return;
        }
        self.mode = Mode::Edit {
            field,
            buffer: fields::text(&self.session.study, field),
            error: None,
        };
    }

    /// Applies `text` to `field` of a copy, validates it with
    /// `Study::validate` and keeps it only when valid. Returns the reason
    /// when refused.
    fn commit(&mut self, field: Field, text: &str, out: &mut Vec<Command>) -> Option<String> {
        let mut candidate = self.session.study.clone();
        let refused = match fields::apply(&mut candidate, field, text) {
            Err(e) => Some(e),
            Ok(()) => candidate.validate().err().map(|e| e.to_string()),
        };
        if let Some(e) = refused {
            self.set_error(format!("refused, old value kept: {e}"));
            return Some(e);
        }
        self.set_study(candidate, out);
        None
    }

    /// Takes a validated edit: results become stale and a running run restarts.
    fn set_study(&mut self, study: Study, out: &mut Vec<Command>) {
        use super::session::StudyChange;
        match self.session.set_study(study, out) {
            StudyChange::Unchanged => {}
            StudyChange::Changed => self.message = None,
            StudyChange::Restarted => self.set_info("settings changed: run restarted"),
        }
    }

    fn on_edit_key(
        &mut self,
        key: KeyEvent,
        field: Field,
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
                None => self.mode = Mode::Normal,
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

    fn add_factor(&mut self, out: &mut Vec<Command>) {
        let field = self.setup_field();
        let study = &self.session.study;
        let mut candidate = study.clone();
        candidate.factors.push(fields::new_factor(study, field));
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot add a factor: {e}"));
            return;
        }
        let n = candidate.factors.len();
        self.set_study(candidate, out);
        // Cursor onto the new factor row (row 0 is the section title).
        self.view.setup = SetupView { row: n, col: 0 };
    }

    fn delete_factor(&mut self, out: &mut Vec<Command>) {
        let Some(
            Field::FactorName(i)
            | Field::FactorParam(i)
            | Field::FactorLow(i)
            | Field::FactorHigh(i)
            | Field::FactorDist(i),
        ) = self.setup_field()
        else {
            self.set_error(format!(
                "{} deletes a factor row: move onto one first",
                keymap::normal_key(Action::DeleteFactor)
            ));
            return;
        };
        let mut candidate = self.session.study.clone();
        candidate.factors.remove(i);
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot delete the factor: {e}"));
            return;
        }
        self.set_study(candidate, out);
        let rows = self.setup_rows();
        self.view.setup.clamp(&rows, false);
    }

    // ----- runs, choosing, files -------------------------------------------

    fn start_run(&mut self, out: &mut Vec<Command>) {
        match self.session.start_run(out) {
            Ok(generation) => self.set_info(format!("run {generation} started")),
            Err(e) => self.set_error(format!("cannot run: {e}")),
        }
    }

    fn choose(&mut self) {
        match (self.view.configs.selected(), &self.session.results) {
            (Some(c), Some(r)) => {
                self.view.configs.chosen = Some(c);
                let label = treatment_label(c, r.snapshot.study.factors.len());
                self.set_info(format!(
                    "chose configuration {label} ({} exports it)",
                    keymap::normal_key(Action::Export)
                ));
            }
            _ => self.set_error(format!(
                "no configurations yet: press {} to run",
                keymap::normal_key(Action::Run)
            )),
        }
    }

    fn start_export(&mut self) {
        let label = self.session.results.as_ref().and_then(|r| {
            let chosen = self.view.configs.chosen?;
            Some(treatment_label(chosen, r.snapshot.study.factors.len()))
        });
        let Some(label) = label else {
            self.set_error(format!(
                "choose a configuration first ({} in the configurations pane)",
                keymap::normal_key(Action::Choose)
            ));
            return;
        };
        self.mode = Mode::Prompt {
            kind: WriteKind::Export,
            buffer: export::export_name(&self.session.source, &label),
        };
    }

    fn on_prompt_key(
        &mut self,
        key: KeyEvent,
        kind: WriteKind,
        mut buffer: String,
        out: &mut Vec<Command>,
    ) {
        match edit_line(&key, &mut buffer) {
            Line::Cancel => {
                self.mode = Mode::Normal;
                self.set_info("not written");
            }
            Line::Interrupt => {
                self.mode = Mode::Normal;
                self.ask_quit(out);
            }
            Line::Submit => {
                let path = buffer.trim();
                if path.is_empty() {
                    self.set_error("type a file name");
                    return;
                }
                self.mode = Mode::Normal;
                self.write(kind, PathBuf::from(path), out);
            }
            Line::Changed => self.mode = Mode::Prompt { kind, buffer },
            Line::Unchanged => {}
        }
    }

    fn write(&mut self, kind: WriteKind, path: PathBuf, out: &mut Vec<Command>) {
        let (contents, study) = match kind {
            WriteKind::Export => {
                let contents = self
                    .view
                    .configs
                    .chosen
                    .and_then(|c| export::configuration(&self.session, c));
                match contents {
                    Some(c) => (c, None),
                    None => {
                        self.set_error("nothing to export: choose a configuration first");
                        return;
                    }
                }
            }
            WriteKind::Preset => (
                export::edited_study(&self.session),
                Some(self.session.study.clone()),
            ),
        };
        if contents.trim().is_empty() {
            self.set_error("the preset writer returned nothing (preset::to_toml not available)");
            return;
        }
        self.pending_write = Some(PendingWrite {
            kind,
            path: path.clone(),
            contents: contents.clone(),
            study,
        });
        out.push(Command::Write {
            kind,
            path,
            contents,
            overwrite: false,
        });
    }

    fn on_written(&mut self, kind: WriteKind, path: PathBuf, outcome: WriteOutcome) {
        match outcome {
            WriteOutcome::Written => {
                if let Some(p) = self.pending_write.take()
                    && let Some(study) = p.study
                {
                    self.session.mark_saved(study);
                }
                let partial = self
                    .session
                    .results
                    .as_ref()
                    .is_some_and(|r| r.snapshot.is_partial());
                let mut text = match kind {
                    WriteKind::Export => format!("exported {}", path.display()),
                    WriteKind::Preset => {
                        format!("wrote the edited preset to {}", path.display())
                    }
                };
                if kind == WriteKind::Export && partial {
                    text.push_str(" (from partial results: a full run may differ)");
                }
                if kind == WriteKind::Export && self.session.stale() {
                    text.push_str(" (the settings of the results on screen, not the newer edits)");
                }
                self.set_info(text);
                self.mode = Mode::Normal;
            }
            WriteOutcome::Exists => {
                self.mode = Mode::ConfirmOverwrite;
                self.message = None;
            }
            WriteOutcome::Failed(e) => {
                self.pending_write = None;
                self.mode = Mode::Normal;
                self.set_error(format!("not written: {e}"));
            }
        }
    }
}

/// "run 3 done: 640000 samples in 1.2 s".
fn finished_message(generation: u64, snapshot: &Snapshot) -> String {
    format!(
        "run {generation} {}: {} samples in {:.1} s",
        snapshot.state.name(),
        snapshot.samples_done,
        snapshot.elapsed.as_secs_f64()
    )
}
