//! Writing files: the path prompt of `e` and `w`, the overwrite question
//! and what the runtime reports back.

use std::path::PathBuf;

use crossterm::event::KeyEvent;

use super::edits::{Line, edit_line};
use super::{App, Command, Mode, PendingWrite};
use crate::tui::event::{WriteKind, WriteOutcome};
use crate::tui::export;
use crate::tui::keymap::{self, Action};

impl App {
    pub(super) fn start_export(&mut self) {
        let label = self.session.results.as_ref().and_then(|r| {
            let chosen = self.view.configs.chosen?;
            Some(r.digest.label(chosen).to_string())
        });
        let Some(label) = label else {
            self.set_error(format!(
                "choose a configuration first ({} in the configurations pane)",
                keymap::normal_key(Action::Choose)
            ));
            return;
        };
        self.line_cursor = None;
        self.mode = Mode::Prompt {
            kind: WriteKind::Export,
            buffer: export::export_name(&self.session.source, &label),
        };
    }

    pub(super) fn start_report(&mut self) {
        if self.session.results.is_none() {
            self.set_error(format!(
                "no results to report yet: run first ({})",
                keymap::normal_key(Action::Run)
            ));
            return;
        }
        self.mode = Mode::Prompt {
            kind: WriteKind::Report,
            buffer: export::report_name(&self.session.source),
        };
    }

    pub(super) fn on_prompt_key(
        &mut self,
        key: KeyEvent,
        kind: WriteKind,
        mut buffer: String,
        out: &mut Vec<Command>,
    ) {
        match edit_line(&key, &mut buffer, &mut self.line_cursor) {
            Line::Cancel => {
                self.mode = Mode::Normal;
                self.set_info("not written");
            }
            Line::Interrupt => {
                self.mode = Mode::Normal;
                self.ask_quit(out);
            }
            Line::Submit => {
                let typed = buffer.trim();
                if typed.is_empty() {
                    self.set_error("type a file name");
                    return;
                }
                let path = match self.expand_home(typed) {
                    Ok(p) => p,
                    Err(e) => {
                        self.set_error(e);
                        return;
                    }
                };
                self.mode = Mode::Normal;
                self.write(kind, typed.to_string(), path, out);
            }
            Line::Changed => self.mode = Mode::Prompt { kind, buffer },
            Line::Unchanged => {}
        }
    }

    /// `~` and `~/…` as the home directory.
    fn expand_home(&self, typed: &str) -> Result<PathBuf, String> {
        let rest = match typed.strip_prefix('~') {
            None => return Ok(PathBuf::from(typed)),
            Some(rest) if rest.is_empty() || rest.starts_with('/') => rest.trim_start_matches('/'),
            // `~user/…` is not expanded: a file name may start with `~`
            Some(_) => return Ok(PathBuf::from(typed)),
        };
        match &self.home {
            Some(home) => Ok(home.join(rest)),
            None => Err("`~` cannot be expanded: HOME is not set; type the whole path".into()),
        }
    }

    pub(super) fn write(
        &mut self,
        kind: WriteKind,
        typed: String,
        path: PathBuf,
        out: &mut Vec<Command>,
    ) {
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
            WriteKind::Report => match export::report(&self.session, self.view.configs.chosen) {
                Ok(html) => (html, None),
                Err(e) => {
                    self.set_error(format!("no report: {e}"));
                    return;
                }
            },
        };
        if contents.trim().is_empty() {
            self.set_error("the preset writer returned nothing (preset::to_toml not available)");
            return;
        }
        self.pending_write = Some(PendingWrite {
            kind,
            typed,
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

    pub(super) fn on_written(&mut self, kind: WriteKind, path: PathBuf, outcome: WriteOutcome) {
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
                    WriteKind::Report => format!(
                        "wrote the HTML report to {} (open it in a browser)",
                        path.display()
                    ),
                };
                let of_results = matches!(kind, WriteKind::Export | WriteKind::Report);
                if of_results && partial {
                    text.push_str(" (from partial results: a full run may differ)");
                }
                if of_results && self.session.stale() {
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
                // back to the prompt with the path as typed, to correct it
                let typed = self
                    .pending_write
                    .take()
                    .map_or_else(|| path.display().to_string(), |p| p.typed);
                self.line_cursor = None;
                self.mode = Mode::Prompt {
                    kind,
                    buffer: typed,
                };
                self.set_error(format!("not written: {e}"));
            }
        }
    }

    pub(super) fn refuse_overwrite(&mut self) {
        let path = self.pending_write.take().map(|p| p.path);
        self.mode = Mode::Normal;
        self.set_info(match path {
            Some(p) => format!("not overwritten: {}", p.display()),
            None => "not overwritten".into(),
        });
    }
}
