//! What the explorer asks of its runtime: the [`Command`]s that
//! `App::update` and the session's methods return (start or cancel a run,
//! re-analyse, write a file, quit). The runtime carries them out.

use std::path::PathBuf;
use std::sync::Arc;

use crate::mc::StatsTable;
use crate::mc::map::MapSpec;
use crate::mc::sobol::SobolSpec;
use crate::study::{Statistic, Study};

use super::event::WriteKind;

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
    /// Start the tolerance allocation of `study` as job `job`, stopping any
    /// other (in the background; progress and answer come back as events).
    Optimize {
        job: u64,
        study: Box<Study>,
    },
    /// Stop the allocation that is going.
    CancelOptimize,
    /// Write `contents` to `path` atomically; refuse an existing file unless `overwrite`.
    Write {
        kind: WriteKind,
        path: PathBuf,
        contents: String,
        overwrite: bool,
    },
    /// Stop any map job and start one: the map of configuration `config`
    /// of `study`, cut by `spec`, as job `job`.
    StartMap {
        job: u64,
        study: Arc<Study>,
        config: usize,
        spec: MapSpec,
    },
    /// Stop the map job.
    CancelMap,
    /// Stop any Sobol job and start one: the indices of `spec` (its
    /// configuration, responses and samples) for `study`, as job `job`.
    StartSobol {
        job: u64,
        study: Arc<Study>,
        spec: Box<SobolSpec>,
    },
    /// Stop the Sobol job.
    CancelSobol,
    /// Stop any job of the marked configuration's map and start one (the
    /// map view's Δ, `d`): beside the map job, on the same executor.
    StartMarkedMap {
        job: u64,
        study: Arc<Study>,
        config: usize,
        spec: MapSpec,
    },
    /// Stop the marked configuration's map job.
    CancelMarkedMap,
    Quit,
    /// Repaint the whole screen (Ctrl-L, a resize, SIGCONT).
    Redraw,
    /// Give the terminal back and stop until continued (Ctrl-Z, SIGTSTP);
    /// the screen is repainted after.
    Suspend,
}
