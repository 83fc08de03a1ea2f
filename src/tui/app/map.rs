//! The map view (`M`): which map is wanted (the results' study and the
//! configuration under the cursor of the configurations pane), the map job
//! that makes it and its latest snapshot, and the view's keys.
//!
//! The job runs in the background and publishes a map after every round;
//! a new job starts whenever the results come from another run (not a mere
//! re-analysis: alpha, pool_order, checks) or the
//! cursor is on another configuration. All responses are mapped at once,
//! so another response or statistic needs no new job; so are a calibrated
//! study's robots calibrated and uncalibrated, so the view shows whichever
//! the panes show (`u` toggles both) without a new job.

use std::sync::Arc;

use super::{App, Command, Overlay};
use crate::mc::RunState;
use crate::mc::map::{MapSpec, MapSummaries, WorkspaceMap};
use crate::mc::until::stopped_study;
use crate::study::Study;
use crate::tui::keymap::{self, Action, Context};
use crate::tui::reanalyse::same_run;

/// A map job of the view and what it has published.
#[derive(Clone, Debug)]
pub struct MapJob {
    /// The job's number (events of other jobs are ignored).
    pub job: u64,
    /// The study of the results it maps.
    pub study: Arc<Study>,
    pub config: usize,
    pub spec: MapSpec,
    /// The latest snapshot and its summaries.
    pub map: Option<(Arc<WorkspaceMap>, Arc<MapSummaries>)>,
    pub error: Option<String>,
}

impl MapJob {
    /// The job has published its last map.
    pub fn finished(&self) -> bool {
        self.map
            .as_ref()
            .is_some_and(|(m, _)| m.state != RunState::Running)
    }
}

/// A new job in `slot` (numbered after `jobs`) for the map of `config` of
/// `study`, unless `slot` maps it already (of the same run): its number
/// and cut.
fn new_job(
    slot: &mut Option<MapJob>,
    jobs: &mut u64,
    study: &Arc<Study>,
    config: usize,
) -> Option<(u64, MapSpec)> {
    if let Some(j) = slot.as_ref()
        && j.config == config
        && (Arc::ptr_eq(&j.study, study) || same_run(&j.study, study))
    {
        return None;
    }
    *jobs += 1;
    let spec = MapSpec::default();
    *slot = Some(MapJob {
        job: *jobs,
        study: Arc::clone(study),
        config,
        spec,
        map: None,
        error: None,
    });
    Some((*jobs, spec))
}

impl App {
    /// The map the view wants: of the results' study, the configuration
    /// under the cursor. With `until`, of the positions the run did (as
    /// `deltatol map` does), so none while the run goes on: where it stops
    /// is not known yet.
    fn wanted_map(&self) -> Option<(Arc<Study>, usize)> {
        let r = self.session.results.as_ref()?;
        let config = self.view.configs.selected()?;
        if r.snapshot.study.monte_carlo.until.is_none() {
            return Some((Arc::clone(&r.snapshot.study), config));
        }
        if r.snapshot.state == RunState::Running {
            return None;
        }
        Some((Arc::new(stopped_study(&r.snapshot)), config))
    }

    /// The map view waits for the run: its study has `until`.
    pub fn map_waits_for_the_run(&self) -> bool {
        self.session.results.as_ref().is_some_and(|r| {
            r.snapshot.study.monte_carlo.until.is_some() && r.snapshot.state == RunState::Running
        })
    }

    /// Starts the map job the open view needs, unless it has it.
    pub(super) fn refresh_map(&mut self, out: &mut Vec<Command>) {
        if self.view.overlay != Some(Overlay::Map) {
            return;
        }
        self.refresh_marked_map(out);
        let Some((study, config)) = self.wanted_map() else {
            if self.map_waits_for_the_run() && self.map.take().is_some_and(|j| !j.finished()) {
                // a map of earlier results: it would not follow this run's stop
                out.push(Command::CancelMap);
            }
            return;
        };
        let Some((job, spec)) = new_job(&mut self.map, &mut self.map_jobs, &study, config) else {
            return;
        };
        self.view.map.follow = true;
        out.push(Command::StartMap {
            job,
            study,
            config,
            spec,
        });
    }

    /// The marked configuration the map view's Δ is against: while `d`
    /// is on and a configuration other than the one mapped is marked.
    pub fn map_delta_against(&self) -> Option<usize> {
        let marked = self.view.configs.marked?;
        (self.view.map.delta && self.view.configs.selected() != Some(marked)).then_some(marked)
    }

    /// Starts the marked configuration's map job the Δ needs, unless it
    /// has it, or stops the one it no longer needs.
    pub(super) fn refresh_marked_map(&mut self, out: &mut Vec<Command>) {
        let wanted = self
            .map_delta_against()
            .filter(|_| self.view.overlay == Some(Overlay::Map))
            .zip(self.wanted_map())
            .map(|(marked, (study, _))| (study, marked));
        let Some((study, config)) = wanted else {
            if self.marked_map.as_ref().is_some_and(|j| !j.finished()) {
                out.push(Command::CancelMarkedMap);
            }
            // a finished map of the configuration still marked is kept
            if self.marked_map.as_ref().map(|j| j.config) != self.view.configs.marked
                || self.marked_map.as_ref().is_some_and(|j| !j.finished())
            {
                self.marked_map = None;
            }
            return;
        };
        let Some((job, spec)) = new_job(&mut self.marked_map, &mut self.map_jobs, &study, config)
        else {
            return;
        };
        out.push(Command::StartMarkedMap {
            job,
            study,
            config,
            spec,
        });
    }

    /// `d` in the map view: Δ per cell against the marked configuration,
    /// or the map itself again.
    fn toggle_map_delta(&mut self, out: &mut Vec<Command>) {
        let mark = keymap::normal_key(Action::Mark);
        let (Some(marked), Some(r)) = (self.view.configs.marked, &self.session.results) else {
            self.view.map.delta = false;
            return self.set_error(format!(
                "no configuration marked: {mark} on a configuration (configurations pane)                  marks the one the map's Δ is against"
            ));
        };
        self.view.map.delta = !self.view.map.delta;
        let label = r.digest.label(marked).to_string();
        let key = keymap::key_name(&[Context::Map], Action::MapDelta);
        if self.view.map.delta {
            self.set_info(format!(
                "map: Δ = this configuration − {label} per cell ± u(Δ), as compare --map; \
                 = within 2u, shaded beyond it (reversed: lower); {key} shows the map itself"
            ));
        } else {
            self.set_info(format!(
                "map: the configuration itself ({key}: Δ vs {label})"
            ));
        }
        self.refresh_marked_map(out);
    }

    /// B − A of the response and statistic shown in map cell `cell`: the
    /// configuration mapped against the marked one (`None` without the
    /// Δ on, or before both maps hold data).
    pub fn map_cell_delta(&self, cell: usize) -> Option<crate::compare::Delta> {
        self.map_cells_delta(std::iter::once(cell))
    }

    /// [`App::map_cell_delta`] of `cells` pooled (a column, a ring and
    /// layer of the views).
    pub fn map_cells_delta(
        &self,
        cells: impl IntoIterator<Item = usize> + Clone,
    ) -> Option<crate::compare::Delta> {
        self.map_delta_against()?;
        let uncalibrated = self.session.uncalibrated;
        let (b, _) = self.map.as_ref()?.map.as_ref()?;
        let (a, _) = self.marked_map.as_ref()?.map.as_ref()?;
        let paired = self
            .marked_map
            .as_ref()?
            .study
            .monte_carlo
            .common_random_numbers;
        crate::compare::cells_delta(
            a.shown(uncalibrated),
            b.shown(uncalibrated),
            cells,
            (self.view.response, self.session.statistic),
            paired,
        )
    }

    pub(super) fn open_map(&mut self, out: &mut Vec<Command>) {
        self.view.overlay = Some(Overlay::Map);
        self.refresh_map(out);
    }

    /// Leaves the map view: a job still running is stopped (a finished
    /// map is kept for the next time).
    pub(super) fn close_map(&mut self, out: &mut Vec<Command>) {
        self.view.overlay = None;
        self.left_map(out);
    }

    /// The view is no longer open (closed, or another view took its
    /// place): a job still running is stopped.
    pub(super) fn left_map(&mut self, out: &mut Vec<Command>) {
        if self.view.overlay != Some(Overlay::Map)
            && self.map.as_ref().is_some_and(|j| !j.finished())
        {
            self.map = None;
            out.push(Command::CancelMap);
        }
        if self.view.overlay != Some(Overlay::Map) {
            self.refresh_marked_map(out);
        }
    }

    /// A snapshot of map job `job`.
    pub(super) fn on_map(
        &mut self,
        job: u64,
        map: Arc<WorkspaceMap>,
        summaries: Arc<MapSummaries>,
    ) {
        if let Some(j) = self.marked_map.as_mut().filter(|j| j.job == job) {
            j.map = Some((map, summaries));
            j.error = None;
            return;
        }
        let Some(j) = self.map.as_mut().filter(|j| j.job == job) else {
            return;
        };
        j.map = Some((map, summaries));
        j.error = None;
        if self.view.map.follow {
            self.cursor_to_worst();
        }
    }

    /// Map job `job` failed.
    pub(super) fn on_map_failed(&mut self, job: u64, message: String) {
        let marked = self.marked_map.as_mut().filter(|j| j.job == job);
        if let Some(j) = self.map.as_mut().filter(|j| j.job == job).or(marked) {
            j.error = Some(message.clone());
            self.set_error(format!("map failed: {message}"));
        }
    }

    /// Puts the cursor on the worst cell of the response and statistic
    /// shown (it keeps following it until moved).
    fn cursor_to_worst(&mut self) {
        let Some((map, sums)) = self.map.as_ref().and_then(|j| j.map.as_ref()) else {
            return;
        };
        let uncalibrated = self.session.uncalibrated;
        let (map, sums) = (map.shown(uncalibrated), sums.shown(uncalibrated));
        let Some(r) = map.response_index(self.view.response) else {
            return;
        };
        if let Some((cell, _)) = sums.worst(r, self.session.statistic) {
            self.view.map.cursor = map.grid.cell(cell);
        }
    }

    /// A key of the map view; false when it is not the view's own.
    pub(super) fn on_map_key(&mut self, action: Action, out: &mut Vec<Command>) -> bool {
        let spec = self.map.as_ref().map_or(MapSpec::default(), |j| j.spec);
        let (dx, dy, layers) = match action {
            Action::CloseView => {
                self.close_map(out);
                return true;
            }
            Action::Up => (0, 1, 0),
            Action::Down => (0, -1, 0),
            Action::Right => (1, 0, 0),
            Action::Left => (-1, 0, 0),
            Action::PageUp => (0, 0, 1),
            Action::PageDown => (0, 0, -1),
            Action::MapDelta => {
                self.toggle_map_delta(out);
                return true;
            }
            _ => return false,
        };
        self.view.map.move_by(spec, dx, dy, layers);
        true
    }

    /// After another response or statistic: a cursor that follows the
    /// worst cell follows it there.
    pub(super) fn map_shown_changed(&mut self) {
        if self.view.overlay == Some(Overlay::Map) && self.view.map.follow {
            self.cursor_to_worst();
        }
    }
}
