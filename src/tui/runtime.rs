//! Carries out the app's [`Command`]s: runs the engine on background
//! threads, digests each snapshot on a worker thread, makes the map view's
//! map beside the run, re-analyses off the UI thread, and writes files. Results come back as [`Event`]s on the one
//! channel the main loop blocks on.

use std::panic::AssertUnwindSafe;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Sender};
use std::thread::JoinHandle;

use crate::fsutil::write_atomic;
use crate::mc::Snapshot;
use crate::mc::analyze::analyze_table;
use crate::mc::map::{MapSpec, WorkspaceMap};
use crate::mc::sobol::{SobolSnapshot, SobolSpec};
use crate::mc::{Engine, EngineError, RunHandle};

use super::app::Command;
use super::digest::Digest;
use super::event::{Event, WriteOutcome};

pub struct Runtime {
    tx: Sender<Event>,
    run: Option<RunHandle>,
    /// Worker threads of the engine (`None`: one per core).
    threads: Option<usize>,
    /// Started with the first run (or map) and kept: its threads and
    /// buffers serve every run after it.
    engine: Option<Arc<Engine>>,
    /// The map job, on the engine's pool beside the run.
    map: Option<JobHandle>,
    /// The Sobol view's job, on the same pool.
    sobol: Option<JobHandle>,
    /// The marked configuration's map job (the map view's Δ), beside it.
    marked_map: Option<JobHandle>,
    /// The stop flag of the tolerance allocation going, if one is.
    allocation: Option<Arc<AtomicBool>>,
}

/// A map or Sobol job on its own thread.
struct JobHandle {
    cancel: Arc<AtomicBool>,
    /// Detached when dropped: the job ends after the blocks in progress.
    _thread: JoinHandle<()>,
}

/// Runs `work` (a map or Sobol job, `what`) on a thread of its own with a
/// stop flag; `failed` gets its error, or word that it panicked.
fn spawn_job(
    what: &'static str,
    work: impl FnOnce(&AtomicBool) -> Result<(), String> + Send + 'static,
    failed: impl FnOnce(String) + Send + 'static,
) -> Result<JobHandle, String> {
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    let thread = std::thread::Builder::new()
        .name(format!("tui-{}", what.to_lowercase()))
        .spawn(move || {
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| work(&flag)));
            match outcome {
                Ok(Ok(())) => {}
                Ok(Err(message)) => failed(message),
                Err(_) => failed(format!("the {what} job panicked")),
            }
        })
        .map_err(|e| format!("cannot start the {what} thread: {e}"))?;
    Ok(JobHandle {
        cancel,
        _thread: thread,
    })
}

/// Stops the job of `slot` (a map or Sobol job), if any, without waiting
/// for it.
fn cancel_job(slot: &mut Option<JobHandle>) {
    if let Some(h) = slot.take() {
        h.cancel.store(true, Ordering::Relaxed);
    }
}

/// Writes a file for `e` / `w`: refuses a directory, and an existing file
/// unless `overwrite`.
pub fn write_file(path: &Path, contents: &str, overwrite: bool) -> WriteOutcome {
    if path.is_dir() {
        return WriteOutcome::Failed(format!(
            "{} is a directory: type a file name",
            path.display()
        ));
    }
    if !overwrite && path.exists() {
        return WriteOutcome::Exists;
    }
    match write_atomic(path, contents.as_bytes(), overwrite) {
        Ok(()) => WriteOutcome::Written,
        Err(e) => WriteOutcome::Failed(without_temporary_name(&e.to_string())),
    }
}

/// `message` without the name of the temporary file the write went
/// through (the user never asked for that file).
fn without_temporary_name(message: &str) -> String {
    let mut out = message.to_string();
    while let Some(i) = out.find(" at path \"") {
        let rest = &out[i + " at path \"".len()..];
        let end = rest
            .find('"')
            .map_or(out.len(), |j| i + " at path \"".len() + j + 1);
        out.replace_range(i..end, "");
    }
    if out.contains(".deltatol-") {
        out = out
            .split(' ')
            .map(|w| {
                if w.contains(".deltatol-") {
                    "a temporary file"
                } else {
                    w
                }
            })
            .collect::<Vec<_>>()
            .join(" ");
    }
    out
}

impl Runtime {
    pub fn new(tx: Sender<Event>) -> Runtime {
        Runtime::with_threads(tx, None)
    }

    /// With `threads` worker threads (tests limit them).
    pub fn with_threads(tx: Sender<Event>, threads: Option<usize>) -> Runtime {
        Runtime {
            tx,
            run: None,
            threads,
            engine: None,
            map: None,
            sobol: None,
            marked_map: None,
            allocation: None,
        }
    }

    pub fn execute(&mut self, command: Command) {
        match command {
            Command::StartRun { generation, study } => {
                self.cancel();
                match self.spawn_run(generation, *study) {
                    Ok(handle) => self.run = Some(handle),
                    Err(e) => {
                        let _ = self.tx.send(Event::RunFailed {
                            generation,
                            message: e.to_string(),
                        });
                    }
                }
            }
            Command::CancelRun => {
                if let Some(h) = &self.run {
                    h.cancel();
                }
            }
            Command::Analyze {
                generation,
                round,
                study,
                table,
                statistic,
            } => {
                let tx = self.tx.clone();
                let spawned = std::thread::Builder::new()
                    .name("tui-analysis".into())
                    .spawn(move || {
                        let result =
                            analyze_table(&study, &table, statistic).map_err(|e| e.to_string());
                        let _ = tx.send(Event::Analysis {
                            generation,
                            round,
                            statistic,
                            result,
                        });
                    });
                if let Err(e) = spawned {
                    let _ = self.tx.send(Event::Analysis {
                        generation,
                        round,
                        statistic,
                        result: Err(format!("cannot start the analysis thread: {e}")),
                    });
                }
            }
            Command::Write {
                kind,
                path,
                contents,
                overwrite,
            } => {
                let outcome = write_file(&path, &contents, overwrite);
                let _ = self.tx.send(Event::Written {
                    kind,
                    path,
                    outcome,
                });
            }
            Command::StartMap {
                job,
                study,
                config,
                spec,
            } => {
                self.cancel_map();
                match self.spawn_map(job, study, config, spec) {
                    Ok(handle) => self.map = Some(handle),
                    Err(message) => {
                        let _ = self.tx.send(Event::MapFailed { job, message });
                    }
                }
            }
            Command::CancelMap => self.cancel_map(),
            Command::StartSobol { job, study, spec } => {
                self.cancel_sobol();
                match self.spawn_sobol(job, study, *spec) {
                    Ok(handle) => self.sobol = Some(handle),
                    Err(message) => {
                        let _ = self.tx.send(Event::SobolFailed { job, message });
                    }
                }
            }
            Command::CancelSobol => self.cancel_sobol(),
            Command::StartMarkedMap {
                job,
                study,
                config,
                spec,
            } => {
                cancel_job(&mut self.marked_map);
                match self.spawn_map(job, study, config, spec) {
                    Ok(handle) => self.marked_map = Some(handle),
                    Err(message) => {
                        let _ = self.tx.send(Event::MapFailed { job, message });
                    }
                }
            }
            Command::CancelMarkedMap => cancel_job(&mut self.marked_map),
            Command::Optimize { job, study } => {
                self.cancel_allocation();
                let flag = Arc::new(AtomicBool::new(false));
                if let Err(message) = self.spawn_allocation(job, *study, Arc::clone(&flag)) {
                    let _ = self.tx.send(Event::Allocation {
                        job,
                        result: Err(message),
                    });
                }
                self.allocation = Some(flag);
            }
            Command::CancelOptimize => self.cancel_allocation(),
            Command::Quit => {
                self.cancel();
                self.cancel_map();
                self.cancel_sobol();
                cancel_job(&mut self.marked_map);
                self.cancel_allocation();
            }
            // the terminal's, done by the main loop's caller
            Command::Redraw | Command::Suspend => {}
        }
    }

    /// Cancels the current run without waiting for it (dropping a
    /// [`RunHandle`] cancels and detaches; the engine's threads end after
    /// the blocks they are on, and late snapshots carry an old generation).
    fn cancel(&mut self) {
        if let Some(h) = self.run.take() {
            h.cancel();
        }
    }

    /// Stops the map job without waiting for it.
    fn cancel_map(&mut self) {
        cancel_job(&mut self.map);
    }

    /// Stops the Sobol job without waiting for it.
    fn cancel_sobol(&mut self) {
        cancel_job(&mut self.sobol);
    }

    fn cancel_allocation(&mut self) {
        if let Some(flag) = self.allocation.take() {
            flag.store(true, Ordering::Relaxed);
        }
    }

    /// The engine of the runs, started if needed.
    fn engine(&mut self) -> Result<Arc<Engine>, EngineError> {
        Ok(match &self.engine {
            Some(engine) => Arc::clone(engine),
            None => Arc::clone(self.engine.insert(Arc::new(Engine::new(self.threads)?))),
        })
    }

    /// Starts map job `job` on a thread of its own; its maps (with their
    /// summaries) and its failure come back as events.
    fn spawn_map(
        &mut self,
        job: u64,
        study: Arc<crate::study::Study>,
        config: usize,
        spec: MapSpec,
    ) -> Result<JobHandle, String> {
        let engine = self.engine().map_err(|e| e.to_string())?;
        let (tx, failed) = (self.tx.clone(), self.tx.clone());
        spawn_job(
            "map",
            move |flag| {
                let mut publish = |m: &WorkspaceMap| {
                    let summaries = Arc::new(m.summaries());
                    let _ = tx.send(Event::Map {
                        job,
                        map: Arc::new(m.clone()),
                        summaries,
                    });
                };
                engine
                    .map(&study, config, spec, flag, &mut publish)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
            move |message| {
                let _ = failed.send(Event::MapFailed { job, message });
            },
        )
    }

    /// Starts Sobol job `job` on a thread of its own: a snapshot per round
    /// (the last one done or cancelled) and its failure come back as events.
    fn spawn_sobol(
        &mut self,
        job: u64,
        study: Arc<crate::study::Study>,
        spec: SobolSpec,
    ) -> Result<JobHandle, String> {
        let engine = self.engine().map_err(|e| e.to_string())?;
        let (tx, failed) = (self.tx.clone(), self.tx.clone());
        spawn_job(
            "Sobol",
            move |flag| {
                let mut publish = |s: &SobolSnapshot| {
                    let _ = tx.send(Event::Sobol {
                        job,
                        snapshot: Arc::new(s.clone()),
                    });
                };
                engine
                    .sobol(&study, &spec, flag, &mut publish)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
            move |message| {
                let _ = failed.send(Event::SobolFailed { job, message });
            },
        )
    }

    /// Runs the allocation of `study` on a thread of its own (its Monte
    /// Carlo runs share the engine's pool with the explorer's run), sending
    /// its progress and answer as events of job `job`.
    fn spawn_allocation(
        &mut self,
        job: u64,
        study: crate::study::Study,
        cancel: Arc<AtomicBool>,
    ) -> Result<(), String> {
        let engine = self.engine().map_err(|e| e.to_string())?;
        let tx = self.tx.clone();
        std::thread::Builder::new()
            .name("tui-allocation".into())
            .spawn(move || {
                let progress_tx = tx.clone();
                let mut progress = move |progress| {
                    let _ = progress_tx.send(Event::AllocationProgress { job, progress });
                };
                let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    crate::optimize::allocate(&study, &engine, &cancel, &mut progress)
                }));
                let result = match outcome {
                    Ok(Ok(a)) => Ok(Arc::new(a)),
                    // stopped by `x` or a newer job: nobody waits for it
                    Ok(Err(crate::optimize::OptimizeError::Cancelled)) => return,
                    Ok(Err(e)) => Err(e.to_string()),
                    Err(_) => Err("the allocation failed (a thread panicked)".into()),
                };
                let _ = tx.send(Event::Allocation { job, result });
            })
            .map(|_| ())
            .map_err(|e| format!("cannot start the allocation thread: {e}"))
    }

    fn spawn_run(
        &mut self,
        generation: u64,
        study: crate::study::Study,
    ) -> Result<RunHandle, EngineError> {
        let engine = self.engine()?;
        // Snapshots go to a digest worker that keeps only the newest one
        // when it falls behind, so a slow digest never delays the engine.
        let (snap_tx, snap_rx) = mpsc::channel::<Snapshot>();
        let tx = self.tx.clone();
        let _ = std::thread::Builder::new()
            .name("tui-digest".into())
            .spawn(move || {
                while let Ok(mut snapshot) = snap_rx.recv() {
                    while let Ok(newer) = snap_rx.try_recv() {
                        snapshot = newer;
                    }
                    let digest = Arc::new(Digest::of(&snapshot));
                    let event = Event::Snapshot {
                        generation,
                        snapshot: Arc::new(snapshot),
                        digest,
                    };
                    if tx.send(event).is_err() {
                        return;
                    }
                }
            });
        let err_tx = self.tx.clone();
        crate::mc::spawn(
            engine,
            study,
            move |s| {
                let _ = snap_tx.send(s);
            },
            move |e| {
                let _ = err_tx.send(Event::RunFailed {
                    generation,
                    message: e.to_string(),
                });
            },
        )
    }
}

impl Drop for Runtime {
    fn drop(&mut self) {
        self.cancel();
        self.cancel_map();
        self.cancel_sobol();
        self.cancel_allocation();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_temporary_file_is_never_named() {
        assert_eq!(
            without_temporary_name(
                "/x/a.toml: cannot create a file in /x: No such file or directory (os error 2) at path \"/x/.deltatol-j4KO3o\""
            ),
            "/x/a.toml: cannot create a file in /x: No such file or directory (os error 2)"
        );
        assert_eq!(
            without_temporary_name("cannot rename /x/.deltatol-ab12 to /x/a"),
            "cannot rename a temporary file to /x/a"
        );
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no/such/dir/a.toml");
        match write_file(&missing, "x", false) {
            WriteOutcome::Failed(e) => {
                assert!(!e.contains(".deltatol-") && e.contains("a.toml"), "{e}")
            }
            o => panic!("{o:?}"),
        }
        match write_file(dir.path(), "x", true) {
            WriteOutcome::Failed(e) => assert!(e.contains("is a directory"), "{e}"),
            o => panic!("{o:?}"),
        }
    }
}
