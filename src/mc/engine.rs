//! Runs a study in rounds on a rayon pool and publishes snapshots.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use crate::analysis::Analysis;
use crate::mc::{Snapshot, StatsTable};
use crate::study::{Statistic, Study};

#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Worker threads; `None` = all cores. Results do not depend on it.
    pub threads: Option<usize>,
}

/// Runs `study` to completion or until `cancel` is set, calling `publish`
/// after every round. Returns the last snapshot (state `Done` or `Cancelled`).
pub fn run(
    study: &Study,
    options: &RunOptions,
    cancel: &AtomicBool,
    publish: &mut dyn FnMut(&Snapshot),
) -> Result<Snapshot, String> {
    let _ = (study, options, cancel, publish);
    Err("engine not implemented yet".into())
}

/// The analysis of every response of `table` on `statistic` (what the engine
/// attaches to each snapshot; the TUI calls it off the UI thread when the
/// user switches the statistic).
pub fn analyze_table(
    study: &Study,
    table: &StatsTable,
    statistic: Statistic,
) -> Result<Vec<Analysis>, String> {
    let _ = (study, table, statistic);
    Err("not implemented yet".into())
}

/// A run on a background thread.
pub struct RunHandle {
    cancel: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl RunHandle {
    /// Asks the run to stop after the current round.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }
}

impl Drop for RunHandle {
    fn drop(&mut self) {
        self.cancel();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Starts `study` on a background thread. `sink` receives every snapshot;
/// the last one has state `Done` or `Cancelled`, or `sink_error` gets the
/// error message.
pub fn spawn(
    study: Study,
    options: RunOptions,
    sink: impl Fn(Snapshot) + Send + 'static,
    sink_error: impl FnOnce(String) + Send + 'static,
) -> RunHandle {
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    let thread = std::thread::spawn(move || {
        let mut publish = |s: &Snapshot| sink(s.clone());
        if let Err(e) = run(&study, &options, &flag, &mut publish) {
            sink_error(e);
        }
    });
    RunHandle {
        cancel,
        thread: Some(thread),
    }
}
