//! Normal mode: what a key does to the panes, the run and the choice.

use super::{App, Command, Mode, Overlay, Pane};
use crate::analysis::ParetoKind;
use crate::tui::event::WriteKind;
use crate::tui::export;
use crate::tui::keymap::{self, Action};
use crate::tui::view::ParetoRank;

impl App {
    /// Carries out a key of normal mode.
    pub(super) fn act(&mut self, action: Action, out: &mut Vec<Command>) {
        if matches!(
            action,
            Action::Edit | Action::AddFactor | Action::DeleteFactor | Action::Run
        ) && self.refuse_read_only()
        {
            return;
        }
        match action {
            Action::Quit => self.ask_quit(out),
            Action::OpenHelp => {
                self.help = true;
                self.view.help.reset();
            }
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
            Action::DeleteFactor => self.delete_factor(false, out),
            Action::Undo => self.undo(out),
            Action::Redo => self.redo(out),
            Action::OpenLog => {
                self.log_open = true;
                // the newest messages first in view
                self.view.log.scroll_to_end();
            }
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
                let responses = self.session.responses();
                match responses.get(usize::from(i)) {
                    Some(r) => {
                        self.view.response = *r;
                        self.reorder_configs();
                    }
                    None => self.set_error(format!(
                        "no response {}: the study has {} ({})",
                        i + 1,
                        responses.len(),
                        responses
                            .iter()
                            .enumerate()
                            .map(|(n, r)| format!("{} {r}", n + 1))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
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
            Action::Mark => self.mark(out),
            Action::Filter => {
                let text = self
                    .view
                    .configs
                    .filter
                    .as_ref()
                    .map_or_else(String::new, |f| f.text.clone());
                self.line_cursor = None;
                self.mode = Mode::Filter { buffer: text };
            }
            Action::JumpWorst => self.jump_to_worst(),
            Action::ToggleTheme => {
                self.light = !self.light;
                self.set_info(if self.light {
                    "colours for a light background (T: dark)"
                } else {
                    "colours for a dark background (T: light)"
                });
            }
            Action::Export => self.start_export(),
            Action::WritePreset => {
                self.line_cursor = None;
                self.mode = Mode::Prompt {
                    kind: WriteKind::Preset,
                    buffer: export::preset_name(&self.session.source),
                };
            }
            Action::Report => self.start_report(),
            Action::OpenChecks => self.view.overlay = Some(Overlay::Checks),
            Action::OpenAnalysis => self.view.overlay = Some(Overlay::Analysis),
            Action::OpenMap => self.open_map(out),
            Action::OpenSobol => self.open_sobol(out),
            Action::OpenCalibration => self.view.overlay = Some(Overlay::Calibration),
            Action::Optimize => self.optimize(out),
            Action::ToggleInteractions => self.view.toggle_interactions(),
            Action::TogglePooled => self.view.histogram.pooled = !self.view.histogram.pooled,
            Action::CycleParetoRank => self.cycle_pareto_rank(),
            Action::ToggleCalibration => {
                if self.session.toggle_calibration(out) {
                    self.reorder_configs();
                    self.set_info(if self.session.uncalibrated {
                        "showing the same robots uncalibrated"
                    } else {
                        "showing the robots calibrated"
                    });
                } else {
                    self.set_info(
                        "the results are not of a calibrated study (set [calibration] method)",
                    );
                }
            }
            // Keys of the editors, questions and the help overlay.
            Action::CloseHelp
            | Action::CloseLog
            | Action::Submit
            | Action::Cancel
            | Action::DeleteChar
            | Action::TypeIntoCell
            | Action::DeleteForward
            | Action::CursorLeft
            | Action::CursorRight
            | Action::CursorHome
            | Action::CursorEnd
            | Action::ClearLine
            | Action::Yes
            | Action::No
            | Action::Interrupt
            | Action::CloseView
            | Action::ToggleGroups
            | Action::MapDelta
            | Action::ApplyAllocation
            | Action::CancelOptimize
            | Action::AddCheck
            | Action::DeleteCheck
            | Action::Redraw
            | Action::Suspend => {}
        }
    }

    /// In a report opened read-only: says so and returns true.
    pub(super) fn refuse_read_only(&mut self) -> bool {
        let Some(what) = &self.session.read_only else {
            return false;
        };
        let m = format!(
            "{what} is a finished run, open read-only: to edit and run, open its preset (`deltatol tui PRESET`)"
        );
        self.set_error(m);
        true
    }

    /// The configurations in the pane's order for the statistic and response shown.
    pub(super) fn reorder_configs(&mut self) {
        let n = self
            .session
            .results
            .as_ref()
            .map_or(0, |r| r.digest.configs);
        let value: Vec<f64> = (0..n).map(|c| self.config_value(c)).collect();
        let results = self.session.results.as_ref();
        let pass = results.map_or(&[][..], |r| &r.digest.pass);
        let filter = self.view.configs.filter.clone();
        let listed = |c: usize| match (&filter, results) {
            (Some(f), Some(r)) => f.keeps(&r.digest, c),
            _ => true,
        };
        self.view.configs.reorder(&value, pass, &listed);
    }

    pub(super) fn step_response(&mut self, d: isize) {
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
    pub(super) fn move_cursor(&mut self, dx: isize, dy: isize) {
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
            Pane::Effects => self.view.effects.scroll.by(dy),
            Pane::Pareto => {
                if dx != 0 {
                    self.step_response(dx);
                }
                self.view.pareto.by(dy);
            }
        }
    }

    /// `r`: starts a run, asking first when it is expected to take long.
    pub(super) fn start_run(&mut self, out: &mut Vec<Command>) {
        if let Err(e) = self.session.study.validate() {
            self.set_error(format!("cannot run: {e}"));
            return;
        }
        if self.session.estimate().is_long() {
            self.mode = Mode::ConfirmRun { restart: false };
            self.message = None;
            return;
        }
        self.start_run_now(out);
    }

    pub(super) fn start_run_now(&mut self, out: &mut Vec<Command>) {
        match self.session.start_run(out) {
            Ok(generation) => self.set_info(format!("run {generation} started")),
            Err(e) => self.set_error(format!("cannot run: {e}")),
        }
    }

    /// `m`: marks the configuration under the cursor, or unmarks it.
    pub(super) fn mark(&mut self, out: &mut Vec<Command>) {
        self.mark_configuration();
        if self.view.configs.marked.is_none() {
            self.view.map.delta = false;
        }
        self.refresh_marked_map(out);
    }

    fn mark_configuration(&mut self) {
        let (Some(c), Some(r)) = (self.view.configs.selected(), &self.session.results) else {
            return self.set_error(format!(
                "no configurations yet: press {} to run",
                keymap::normal_key(Action::Run)
            ));
        };
        let label = r.digest.label(c).to_string();
        let key = keymap::normal_key(Action::Mark);
        if self.view.configs.marked == Some(c) {
            self.view.configs.marked = None;
            return self.set_info(format!("unmarked {label}"));
        }
        self.view.configs.marked = Some(c);
        let pairing = if r.snapshot.study.monte_carlo.common_random_numbers {
            "paired: the configurations share their targets and draws"
        } else {
            "not paired: common random numbers are off, so u(Δ) is that of independent runs"
        };
        self.set_info(format!(
            "marked {label}: Δ = each configuration − {label} ± u(Δ), {pairing}; \
             {key} on {label} unmarks"
        ));
    }

    pub(super) fn choose(&mut self) {
        match (self.view.configs.selected(), &self.session.results) {
            (Some(c), Some(r)) => {
                self.view.configs.chosen = Some(c);
                let label = r.digest.label(c).to_string();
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

    /// `P`: the Pareto pane's next ranking.
    pub(super) fn cycle_pareto_rank(&mut self) {
        let standardized = self.session.analysis().is_none_or(|(a, _)| {
            a.first()
                .is_none_or(|a| a.pareto.kind == ParetoKind::Standardized)
        });
        let rank = self.view.pareto_rank.next(standardized);
        self.view.pareto_rank = rank;
        self.view.pareto.reset();
        self.set_info(match rank {
            ParetoRank::Analysis if standardized => "Pareto: ranked by |t| against t crit",
            ParetoRank::Analysis => "Pareto: ranked by |effect| against Lenth's ME",
            ParetoRank::Effect => "Pareto: ranked by |effect|, the reference line t crit × se",
            ParetoRank::Percent => {
                "Pareto: ranked by % of the total sum of squares (no reference line)"
            }
        });
    }
}
