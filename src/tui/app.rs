//! The explorer's state and its pure `update(event) -> commands`: no I/O,
//! no threads, no clock. Everything the user does goes through
//! [`App::update`]; everything that must happen outside (start or cancel a
//! run, re-analyse on another statistic, write a file, quit) comes back as a
//! [`Command`] for the runtime. Tests drive this with key sequences.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use crate::analysis::Analysis;
use crate::design::treatment_label;
use crate::mc::{RunState, Snapshot, StatsTable};
use crate::preset;
use crate::study::{Response, Statistic, Study};

use super::digest::Digest;
use super::event::{Event, WriteKind, WriteOutcome};
use super::setup_fields::{self as fields, Field};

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

/// The panes, in Tab order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pane {
    Setup,
    Pareto,
    Effects,
    Histogram,
    Configs,
}

impl Pane {
    pub const ALL: [Pane; 5] = [
        Pane::Setup,
        Pane::Pareto,
        Pane::Effects,
        Pane::Histogram,
        Pane::Configs,
    ];
    fn step(self, forward: bool) -> Pane {
        let i = Pane::ALL.iter().position(|p| *p == self).unwrap_or(0);
        let n = Pane::ALL.len();
        Pane::ALL[if forward {
            (i + 1) % n
        } else {
            (i + n - 1) % n
        }]
    }
}

/// Sort order of the configurations pane (`o` cycles).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SortMode {
    /// Standard (Yates) order.
    Yates,
    Ascending,
    Descending,
    /// Failing configurations first, then by value.
    FailingFirst,
}

impl SortMode {
    pub fn name(self) -> &'static str {
        match self {
            SortMode::Yates => "yates",
            SortMode::Ascending => "value ↑",
            SortMode::Descending => "value ↓",
            SortMode::FailingFirst => "fail first",
        }
    }
    fn next(self) -> SortMode {
        match self {
            SortMode::Yates => SortMode::Ascending,
            SortMode::Ascending => SortMode::Descending,
            SortMode::Descending => SortMode::FailingFirst,
            SortMode::FailingFirst => SortMode::Yates,
        }
    }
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

/// Where the engine is, as far as the UI knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStatus {
    Idle,
    Running,
    /// `x` was pressed; waiting for the last snapshot.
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
    /// Preset name or path the study came from.
    pub source: String,
    /// The document the study was read from, written into by `w` and `e`.
    pub origin: Option<preset::Source>,
    /// The edited study.
    pub study: Study,
    /// The study as last loaded or written with `w`.
    saved: Study,
    pub no_color: bool,
    pub focus: Pane,
    /// Which of Effects / Histogram shares the lower right at small sizes.
    pub lower_right: Pane,
    pub mode: Mode,
    pub help: bool,
    pub setup_row: usize,
    pub setup_col: usize,
    pub generation: u64,
    pub run: RunStatus,
    pub run_error: Option<String>,
    pub results: Option<Results>,
    /// The run `results` came from.
    pub results_generation: u64,
    pub reanalysis: Option<Reanalysis>,
    analysis_in_flight: bool,
    analysis_wanted: bool,
    /// Statistic shown in the configurations pane and analysed.
    pub statistic: Statistic,
    pub response: Response,
    pub sort: SortMode,
    /// Configuration indices in display order.
    pub config_order: Vec<usize>,
    /// Position of the cursor in `config_order`.
    pub config_cursor: usize,
    pub chosen: Option<usize>,
    pub pooled: bool,
    pub interactions: bool,
    /// First line of the effects pane (scrolling).
    pub effects_scroll: usize,
    pub message: Option<(Level, String)>,
    pending_write: Option<PendingWrite>,
    pub quit: bool,
}

fn key_char(key: &KeyEvent) -> Option<char> {
    match key.code {
        KeyCode::Char(c)
            if !key
                .modifiers
                .intersects(KeyModifiers::CONTROL | KeyModifiers::ALT) =>
        {
            Some(c)
        }
        _ => None,
    }
}

fn is_ctrl(key: &KeyEvent, c: char) -> bool {
    key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char(c)
}

/// What a key does to a one-line editor (cell editor and path prompt).
enum Line {
    Changed,
    Unchanged,
    Submit,
    Cancel,
    /// Ctrl-C: leave the editor and ask to quit.
    Interrupt,
}

fn edit_line(key: &KeyEvent, buffer: &mut String) -> Line {
    match key.code {
        KeyCode::Esc => Line::Cancel,
        KeyCode::Enter => Line::Submit,
        KeyCode::Backspace => {
            buffer.pop();
            Line::Changed
        }
        _ if is_ctrl(key, 'c') => Line::Interrupt,
        _ if is_ctrl(key, 'u') => {
            buffer.clear();
            Line::Changed
        }
        _ => match key_char(key) {
            Some(c) => {
                buffer.push(c);
                Line::Changed
            }
            None => Line::Unchanged,
        },
    }
}

/// `thesis` → `thesis`; `dir/my-study.toml` → `my-study`.
pub fn preset_stem(source: &str) -> String {
    let stem = Path::new(source)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("study");
    let clean: String = stem
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if clean.is_empty() {
        "study".into()
    } else {
        clean
    }
}

/// A treatment label as a file-name part: `(1)` → `1`.
pub fn label_for_file(label: &str) -> String {
    if label == "(1)" {
        "1".into()
    } else {
        label.to_string()
    }
}

impl App {
    pub fn new(study: Study, source: impl Into<String>, no_color: bool) -> App {
        App {
            source: source.into(),
            origin: None,
            saved: study.clone(),
            study,
            no_color,
            focus: Pane::Setup,
            lower_right: Pane::Histogram,
            mode: Mode::Normal,
            help: false,
            setup_row: 1,
            setup_col: 0,
            generation: 0,
            run: RunStatus::Idle,
            run_error: None,
            results: None,
            results_generation: 0,
            reanalysis: None,
            analysis_in_flight: false,
            analysis_wanted: false,
            statistic: Statistic::Std,
            response: Response::Et,
            sort: SortMode::Yates,
            config_order: Vec::new(),
            config_cursor: 0,
            chosen: None,
            pooled: false,
            interactions: false,
            effects_scroll: 0,
            message: None,
            pending_write: None,
            quit: false,
        }
        .init()
    }

    fn init(mut self) -> App {
        self.statistic = self.study.analysis.statistic;
        self.clamp_setup_cursor(true);
        self
    }

    // ----- derived state -------------------------------------------------

    /// The edited study differs from the last loaded / written one.
    pub fn unsaved(&self) -> bool {
        self.study != self.saved
    }

    /// The results on screen came from other settings than the edited ones.
    pub fn stale(&self) -> bool {
        self.results
            .as_ref()
            .is_some_and(|r| *r.snapshot.study != self.study)
    }

    /// Responses of the results (or of the edited study before any run).
    pub fn responses(&self) -> Vec<Response> {
        match &self.results {
            Some(r) => r.snapshot.table.responses.clone(),
            None => self.study.responses(),
        }
    }

    /// Index of the selected response in the results' table.
    pub fn response_index(&self) -> usize {
        self.responses()
            .iter()
            .position(|r| *r == self.response)
            .unwrap_or(0)
    }

    pub fn selected_config(&self) -> Option<usize> {
        self.config_order.get(self.config_cursor).copied()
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

    /// The configurations' value of the selected statistic and response.
    pub fn config_value(&self, config: usize) -> f64 {
        self.results
            .as_ref()
            .and_then(|r| r.digest.summary(config, self.response_index()))
            .map_or(f64::NAN, |s| s.get(self.statistic))
    }

    pub fn setup_rows(&self) -> Vec<fields::Row> {
        fields::rows(&self.study)
    }

    /// The y/n question of a confirmation mode.
    pub fn question(&self) -> Option<String> {
        match self.mode {
            Mode::ConfirmOverwrite => Some(match &self.pending_write {
                Some(p) => format!("{} exists: overwrite it? (y/n)", p.path.display()),
                None => "the file exists: overwrite it? (y/n)".into(),
            }),
            Mode::ConfirmQuit => Some("unsaved edits (w writes them): quit anyway? (y/n)".into()),
            _ => None,
        }
    }

    /// The setup cell under the cursor.
    pub fn setup_field(&self) -> Option<Field> {
        let rows = self.setup_rows();
        rows.get(self.setup_row)
            .and_then(|r| {
                r.cells
                    .get(self.setup_col.min(r.cells.len().saturating_sub(1)))
            })
            .copied()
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
            } => self.on_snapshot(generation, snapshot, digest, &mut out),
            Event::RunFailed {
                generation,
                message,
            } => {
                if generation == self.generation {
                    self.run = RunStatus::Failed;
                    self.run_error = Some(message.clone());
                    self.set_error(format!("run failed: {message}"));
                }
            }
            Event::Analysis {
                generation,
                round,
                statistic,
                result,
            } => self.on_analysis(generation, round, statistic, result, &mut out),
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

    fn on_snapshot(
        &mut self,
        generation: u64,
        snapshot: Arc<Snapshot>,
        digest: Arc<Digest>,
        out: &mut Vec<Command>,
    ) {
        if generation != self.generation {
            return; // an older run
        }
        let configs = snapshot.table.configs;
        let same_design = self
            .results
            .as_ref()
            .is_some_and(|r| r.snapshot.table.configs == configs);
        if !same_design {
            self.chosen = None;
            self.config_cursor = 0;
        }
        if snapshot.state != RunState::Running {
            self.run = RunStatus::Finished;
            self.set_info(format!(
                "run {generation} {}: {} samples in {:.1} s",
                snapshot.state.name(),
                snapshot.samples_done,
                snapshot.elapsed.as_secs_f64()
            ));
        }
        self.results = Some(Results { snapshot, digest });
        self.results_generation = generation;
        self.recompute_order();
        self.request_analysis(out);
    }

    fn on_analysis(
        &mut self,
        generation: u64,
        round: usize,
        statistic: Statistic,
        result: Result<Vec<Analysis>, String>,
        out: &mut Vec<Command>,
    ) {
        if generation != self.generation {
            return;
        }
        self.analysis_in_flight = false;
        match result {
            Ok(analysis) => {
                if statistic == self.statistic {
                    self.reanalysis = Some(Reanalysis {
                        statistic,
                        round,
                        analysis,
                    });
                }
            }
            Err(e) => self.set_error(format!("analysis on {statistic} failed: {e}")),
        }
        if self.analysis_wanted {
            self.analysis_wanted = false;
            self.request_analysis(out);
        }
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
        out.push(Command::Analyze {
            generation: self.generation,
            round: snap.round,
            study: Arc::clone(&snap.study),
            table: Arc::clone(&snap.table),
            statistic: self.statistic,
        });
    }

    fn recompute_order(&mut self) {
        let keep = self.selected_config();
        let n = self.results.as_ref().map_or(0, |r| r.digest.configs);
        let mut order: Vec<usize> = (0..n).collect();
        let value: Vec<f64> = (0..n).map(|c| self.config_value(c)).collect();
        let by_value = |a: &usize, b: &usize| {
            let (x, y) = (value[*a], value[*b]);
            // NaN (nothing counted yet) last.
            x.is_nan().cmp(&y.is_nan()).then(x.total_cmp(&y))
        };
        match self.sort {
            SortMode::Yates => {}
            SortMode::Ascending => order.sort_by(by_value),
            SortMode::Descending => order.sort_by(|a, b| {
                let (x, y) = (value[*a], value[*b]);
                x.is_nan().cmp(&y.is_nan()).then(y.total_cmp(&x))
            }),
            SortMode::FailingFirst => {
                let pass: Vec<Option<bool>> = self
                    .results
                    .as_ref()
                    .map(|r| r.digest.pass.clone())
                    .unwrap_or_default();
                let rank = |c: usize| match pass.get(c).copied().flatten() {
                    Some(false) => 0,
                    None => 1,
                    Some(true) => 2,
                };
                order.sort_by(|a, b| rank(*a).cmp(&rank(*b)).then(by_value(b, a)));
            }
        }
        self.config_order = order;
        self.config_cursor = keep
            .and_then(|k| self.config_order.iter().position(|c| *c == k))
            .unwrap_or(0)
            .min(n.saturating_sub(1));
    }

    fn on_written(&mut self, kind: WriteKind, path: PathBuf, outcome: WriteOutcome) {
        match outcome {
            WriteOutcome::Written => {
                if let Some(p) = self.pending_write.take()
                    && let Some(study) = p.study
                {
                    self.saved = study;
                }
                let partial = self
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
                if kind == WriteKind::Export && self.stale() {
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

    fn on_key(&mut self, key: KeyEvent, out: &mut Vec<Command>) {
        if self.help {
            if matches!(
                key.code,
                KeyCode::Esc | KeyCode::Char('?') | KeyCode::Char('q')
            ) || is_ctrl(&key, 'c')
            {
                self.help = false;
            }
            return;
        }
        match self.mode.clone() {
            Mode::Normal => self.on_normal_key(key, out),
            Mode::Edit { field, buffer, .. } => self.on_edit_key(key, field, buffer, out),
            Mode::Prompt { kind, buffer } => self.on_prompt_key(key, kind, buffer, out),
            Mode::ConfirmOverwrite => match key_char(&key) {
                Some('y' | 'Y') => {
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
                Some('n' | 'N') => self.refuse_overwrite(),
                _ if key.code == KeyCode::Esc || is_ctrl(&key, 'c') => self.refuse_overwrite(),
                _ => {}
            },
            Mode::ConfirmQuit => {
                if matches!(key_char(&key), Some('y' | 'Y' | 'q')) || is_ctrl(&key, 'c') {
                    self.quit = true;
                    out.push(Command::Quit);
                } else if matches!(key_char(&key), Some('n' | 'N')) || key.code == KeyCode::Esc {
                    self.mode = Mode::Normal;
                    self.message = None;
                }
            }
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
        if self.unsaved() {
            self.mode = Mode::ConfirmQuit;
            self.message = None;
        } else {
            self.quit = true;
            out.push(Command::Quit);
        }
    }

    fn on_normal_key(&mut self, key: KeyEvent, out: &mut Vec<Command>) {
        if is_ctrl(&key, 'c') {
            return self.ask_quit(out);
        }
        match key.code {
            KeyCode::Tab => return self.set_focus(self.focus.step(true)),
            KeyCode::BackTab => return self.set_focus(self.focus.step(false)),
            KeyCode::Up => return self.move_cursor(0, -1),
            KeyCode::Down => return self.move_cursor(0, 1),
            KeyCode::Left => return self.move_cursor(-1, 0),
            KeyCode::Right => return self.move_cursor(1, 0),
            KeyCode::PageUp => return self.move_cursor(0, -10),
            KeyCode::PageDown => return self.move_cursor(0, 10),
            KeyCode::Home => return self.move_cursor(0, -1_000_000),
            KeyCode::End => return self.move_cursor(0, 1_000_000),
            KeyCode::Enter => {
                if self.focus == Pane::Setup {
                    self.start_edit(out);
                } else if self.focus == Pane::Configs {
                    self.choose();
                }
                return;
            }
            KeyCode::Esc => {
                self.message = None;
                return;
            }
            _ => {}
        }
        let Some(c) = key_char(&key) else { return };
        match c {
            'q' => self.ask_quit(out),
            '?' => self.help = true,
            'k' => self.move_cursor(0, -1),
            'j' => self.move_cursor(0, 1),
            'h' => self.move_cursor(-1, 0),
            'l' => self.move_cursor(1, 0),
            'g' => self.move_cursor(0, -1_000_000),
            'G' => self.move_cursor(0, 1_000_000),
            'r' => self.start_run(out),
            'x' => {
                if self.run == RunStatus::Running {
                    self.run = RunStatus::Cancelling;
                    out.push(Command::CancelRun);
                    self.set_info("cancelling the run");
                } else {
                    self.set_info("no run to cancel");
                }
            }
            '[' => self.step_response(-1),
            ']' => self.step_response(1),
            '1'..='9' => {
                let i = c as usize - '1' as usize;
                if let Some(r) = self.responses().get(i) {
                    self.response = *r;
                    self.recompute_order();
                }
            }
            's' => {
                self.statistic = self.statistic.next();
                self.recompute_order();
                self.request_analysis(out);
            }
            'o' => {
                self.sort = self.sort.next();
                self.recompute_order();
            }
            'p' => self.pooled = !self.pooled,
            'i' => {
                self.interactions = !self.interactions;
                self.effects_scroll = 0;
                if self.focus != Pane::Effects {
                    self.lower_right = Pane::Effects;
                }
            }
            'c' => self.choose(),
            'e' => self.start_export(),
            'w' => {
                self.mode = Mode::Prompt {
                    kind: WriteKind::Preset,
                    buffer: format!("{}-edited.toml", preset_stem(&self.source)),
                };
            }
            'a' if self.focus == Pane::Setup => self.add_factor(out),
            'd' if self.focus == Pane::Setup => self.delete_factor(out),
            _ => {}
        }
    }

    fn set_focus(&mut self, pane: Pane) {
        self.focus = pane;
        if matches!(pane, Pane::Effects | Pane::Histogram) {
            self.lower_right = pane;
        }
    }

    fn step_response(&mut self, d: isize) {
        let rs = self.responses();
        if rs.is_empty() {
            return;
        }
        let n = rs.len() as isize;
        let i = (self.response_index() as isize + d).rem_euclid(n) as usize;
        self.response = rs[i];
        self.recompute_order();
    }

    fn move_cursor(&mut self, dx: isize, dy: isize) {
        match self.focus {
            Pane::Setup => {
                if dy != 0 {
                    self.move_setup_row(dy);
                }
                if dx != 0 {
                    let n = self
                        .setup_rows()
                        .get(self.setup_row)
                        .map_or(1, |r| r.cells.len().max(1));
                    self.setup_col =
                        (self.setup_col.min(n - 1) as isize + dx).clamp(0, n as isize - 1) as usize;
                }
            }
            Pane::Configs | Pane::Histogram => {
                let n = self.config_order.len();
                if n > 0 && dy != 0 {
                    self.config_cursor =
                        (self.config_cursor as isize + dy).clamp(0, n as isize - 1) as usize;
                }
                if self.focus == Pane::Histogram && dx != 0 {
                    self.step_response(dx);
                }
            }
            Pane::Effects => {
                let len = self
                    .analysis()
                    .and_then(|(a, _)| a.get(self.response_index()))
                    .map_or(0, |a| {
                        if self.interactions {
                            a.interactions.len()
                        } else {
                            a.main_effects.len()
                        }
                    });
                self.effects_scroll = (self.effects_scroll as isize + dy)
                    .clamp(0, len.saturating_sub(1) as isize)
                    as usize;
            }
            Pane::Pareto => {
                if dx != 0 {
                    self.step_response(dx);
                }
            }
        }
    }

    fn move_setup_row(&mut self, dy: isize) {
        let rows = self.setup_rows();
        let n = rows.len() as isize;
        let mut i = self.setup_row as isize;
        let step = dy.signum();
        let mut left = dy.abs();
        while left > 0 {
            let mut j = i + step;
            while j >= 0 && j < n && rows[j as usize].section {
                j += step;
            }
            if j < 0 || j >= n {
                break;
            }
            i = j;
            left -= 1;
        }
        self.setup_row = i as usize;
    }

    /// Keeps the cursor on an editable row after the rows changed.
    fn clamp_setup_cursor(&mut self, forward: bool) {
        let rows = self.setup_rows();
        if rows.is_empty() {
            return;
        }
        self.setup_row = self.setup_row.min(rows.len() - 1);
        if rows[self.setup_row].section {
            let found = if forward {
                (self.setup_row..rows.len()).find(|i| !rows[*i].section)
            } else {
                (0..=self.setup_row).rev().find(|i| !rows[*i].section)
            };
            if let Some(i) = found.or_else(|| (0..rows.len()).find(|i| !rows[*i].section)) {
                self.setup_row = i;
            }
        }
    }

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
            buffer: fields::text(&self.study, field),
            error: None,
        };
    }

    /// Applies `text` to `field` of a copy, validates it with
    /// `Study::validate` and keeps it only when valid. Returns the reason
    /// when refused.
    fn commit(&mut self, field: Field, text: &str, out: &mut Vec<Command>) -> Option<String> {
        let mut candidate = self.study.clone();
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
        if study == self.study {
            return;
        }
        self.study = study;
        self.message = None;
        if matches!(self.run, RunStatus::Running | RunStatus::Cancelling) {
            self.start_run(out);
            self.set_info("settings changed: run restarted");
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

    fn start_run(&mut self, out: &mut Vec<Command>) {
        if let Err(e) = self.study.validate() {
            self.set_error(format!("cannot run: {e}"));
            return;
        }
        if matches!(self.run, RunStatus::Running | RunStatus::Cancelling) {
            out.push(Command::CancelRun);
        }
        self.generation += 1;
        self.run = RunStatus::Running;
        self.run_error = None;
        self.reanalysis = None;
        self.analysis_in_flight = false;
        self.analysis_wanted = false;
        out.push(Command::StartRun {
            generation: self.generation,
            study: Box::new(self.study.clone()),
        });
        self.set_info(format!("run {} started", self.generation));
    }

    fn choose(&mut self) {
        match (self.selected_config(), &self.results) {
            (Some(c), Some(r)) => {
                self.chosen = Some(c);
                let label = treatment_label(c, r.snapshot.study.factors.len());
                self.set_info(format!("chose configuration {label} (e exports it)"));
            }
            _ => self.set_error("no configurations yet: press r to run"),
        }
    }

    fn chosen_label(&self) -> Option<String> {
        let r = self.results.as_ref()?;
        Some(treatment_label(
            self.chosen?,
            r.snapshot.study.factors.len(),
        ))
    }

    fn start_export(&mut self) {
        let Some(label) = self.chosen_label() else {
            self.set_error("choose a configuration first (c in the configurations pane)");
            return;
        };
        self.mode = Mode::Prompt {
            kind: WriteKind::Export,
            buffer: format!(
                "{}-{}.toml",
                preset_stem(&self.source),
                label_for_file(&label)
            ),
        };
    }

    /// The header and body of the export of the chosen configuration.
    pub fn export_contents(&self) -> Option<String> {
        let r = self.results.as_ref()?;
        let config = self.chosen?;
        let study = &r.snapshot.study;
        let k = study.factors.len();
        let label = treatment_label(config, k);
        let mc = &study.monte_carlo;
        let mut header = format!(
            "Configuration {label} of `{}` (study \"{}\"), exported by the deltatol explorer.\n",
            self.source, study.name
        );
        if k > 0 {
            let levels: Vec<String> = study
                .factors
                .iter()
                .enumerate()
                .map(|(j, f)| {
                    format!(
                        "{} = ±{} {} ({})",
                        f.name,
                        fields::num(study.factor_half_width(j, config)),
                        f.param.unit(),
                        if config >> j & 1 == 1 { "high" } else { "low" }
                    )
                })
                .collect();
            header.push_str(&format!("Factor levels: {}\n", levels.join(", ")));
        }
        header.push_str(&format!(
            "seed {}, {} positions x {} samples x {} replicates, common random numbers {}\n",
            mc.seed,
            mc.positions,
            mc.samples,
            mc.replicates,
            if mc.common_random_numbers {
                "on"
            } else {
                "off"
            }
        ));
        let snap = &r.snapshot;
        let key: Vec<String> = [Response::Et, Response::Roll, Response::Pitch]
            .into_iter()
            .filter_map(|resp| {
                let ri = snap.table.response_index(resp)?;
                let s = r.digest.summary(config, ri)?;
                Some(format!(
                    "{resp} std = {:.4} {u}, p95 = {:.4} {u}",
                    s.std,
                    s.p95,
                    u = resp.unit()
                ))
            })
            .collect();
        header.push_str(&format!(
            "Results in the explorer ({}, round {} of {}): {}\n",
            snap.state.name(),
            snap.round,
            snap.rounds,
            key.join("; ")
        ));
        header.push_str("Reproduce with: deltatol run <this file>");
        Some(preset::to_toml_from(
            self.origin.as_ref(),
            &study.configuration_study(config),
            &header,
        ))
    }

    fn write(&mut self, kind: WriteKind, path: PathBuf, out: &mut Vec<Command>) {
        let (contents, study) = match kind {
            WriteKind::Export => match self.export_contents() {
                Some(c) => (c, None),
                None => {
                    self.set_error("nothing to export: choose a configuration first");
                    return;
                }
            },
            WriteKind::Preset => {
                let header = format!(
                    "Study \"{}\" edited in the deltatol explorer, from `{}`.",
                    self.study.name, self.source
                );
                (
                    preset::to_toml_from(self.origin.as_ref(), &self.study, &header),
                    Some(self.study.clone()),
                )
            }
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

    fn add_factor(&mut self, out: &mut Vec<Command>) {
        let field = self.setup_field();
        let mut candidate = self.study.clone();
        candidate
            .factors
            .push(fields::new_factor(&self.study, field));
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot add a factor: {e}"));
            return;
        }
        let n = candidate.factors.len();
        self.set_study(candidate, out);
        // Cursor onto the new factor row (row 0 is the section title).
        self.setup_row = n;
        self.setup_col = 0;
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
            self.set_error("d deletes a factor row: move onto one first");
            return;
        };
        let mut candidate = self.study.clone();
        candidate.factors.remove(i);
        if let Err(e) = candidate.validate() {
            self.set_error(format!("cannot delete the factor: {e}"));
            return;
        }
        self.set_study(candidate, out);
        self.clamp_setup_cursor(false);
    }
}
