//! The one event channel of the explorer: what can happen (a key, a resize,
//! a snapshot of a run or of a map, a re-analysis result, a file written) and the input
//! thread that turns terminal input into events. The engine side of the
//! channel lives in [`super::runtime`].

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::Sender;

use crossterm::event::{KeyEvent, KeyEventKind};

use crate::analysis::Analysis;
use crate::mc::Snapshot;
use crate::mc::map::{MapSummaries, WorkspaceMap};
use crate::mc::sobol::SobolSnapshot;
use crate::optimize::{Allocation, Progress};
use crate::study::Statistic;

use super::digest::Digest;

/// What a file write was for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WriteKind {
    /// `e`: the chosen configuration as a zero-factor study.
    Export,
    /// `w`: the whole edited study.
    Preset,
    /// `H`: the HTML design report of the results on screen.
    Report,
}

/// How a write ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WriteOutcome {
    Written,
    /// The file exists and overwriting was not confirmed; nothing was written.
    Exists,
    Failed(String),
}

/// Everything the main loop reacts to.
#[derive(Clone, Debug)]
pub enum Event {
    Key(KeyEvent),
    Resize(u16, u16),
    /// A snapshot of run `generation`, with its display digest (computed off
    /// the UI thread).
    Snapshot {
        generation: u64,
        snapshot: Arc<Snapshot>,
        digest: Arc<Digest>,
    },
    /// Run `generation` failed to start or stopped with an error.
    RunFailed {
        generation: u64,
        message: String,
    },
    /// Re-analysis of the table of run `generation` (at `round`) on `statistic`.
    Analysis {
        generation: u64,
        round: usize,
        statistic: Statistic,
        result: Result<Vec<Analysis>, String>,
    },
    Written {
        kind: WriteKind,
        path: PathBuf,
        outcome: WriteOutcome,
    },
    /// A snapshot of map job `job`, with its summaries (computed off the UI
    /// thread).
    Map {
        job: u64,
        map: Arc<WorkspaceMap>,
        summaries: Arc<MapSummaries>,
    },
    /// Map job `job` failed.
    MapFailed {
        job: u64,
        message: String,
    },
    /// A snapshot of Sobol job `job` (one per round, the last one done or
    /// cancelled).
    Sobol {
        job: u64,
        snapshot: Arc<SobolSnapshot>,
    },
    /// Sobol job `job` failed (or could not start).
    SobolFailed {
        job: u64,
        message: String,
    },
    /// Where tolerance allocation `job` is.
    AllocationProgress {
        job: u64,
        progress: Progress,
    },
    /// Tolerance allocation `job` ended: the answer, or why there is none.
    Allocation {
        job: u64,
        result: Result<Arc<Allocation>, String>,
    },
    /// The input thread stopped (terminal closed or a read error).
    InputClosed(String),
    /// SIGINT, SIGTERM or SIGHUP (the number): restore the terminal and
    /// exit with 128 + it.
    Signal(i32),
    /// SIGTSTP from outside (`kill -TSTP`): suspend as Ctrl-Z does.
    Suspend,
    /// SIGCONT: the terminal may have been used meanwhile; repaint it.
    Continued,
}

/// Starts the input thread: blocks in `crossterm::event::read` and forwards
/// key presses and resizes. It ends when the receiver is gone.
pub fn spawn_input(tx: Sender<Event>) -> std::io::Result<()> {
    std::thread::Builder::new()
        .name("tui-input".into())
        .spawn(move || {
            loop {
                let event = match crossterm::event::read() {
                    Ok(crossterm::event::Event::Key(k)) if k.kind != KeyEventKind::Release => {
                        Event::Key(k)
                    }
                    Ok(crossterm::event::Event::Resize(w, h)) => Event::Resize(w, h),
                    Ok(_) => continue,
                    Err(e) => {
                        let _ = tx.send(Event::InputClosed(e.to_string()));
                        return;
                    }
                };
                if tx.send(event).is_err() {
                    return;
                }
            }
        })
        .map(|_| ())
}

/// Starts the signal thread: SIGINT, SIGTERM and SIGHUP become
/// [`Event::Signal`], SIGTSTP [`Event::Suspend`], SIGCONT
/// [`Event::Continued`]. Should the main loop not end within
/// [`SIGNAL_GRACE`] after a terminating signal, the thread restores the
/// terminal and exits itself. Closing the returned handle ends the thread.
#[cfg(unix)]
pub fn spawn_signals(tx: Sender<Event>) -> std::io::Result<signal_hook::iterator::Handle> {
    use signal_hook::consts::{SIGCONT, SIGHUP, SIGINT, SIGTERM, SIGTSTP};
    let mut signals =
        signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP, SIGTSTP, SIGCONT])?;
    let handle = signals.handle();
    std::thread::Builder::new()
        .name("tui-signals".into())
        .spawn(move || {
            for signal in signals.forever() {
                let event = match signal {
                    SIGTSTP => Event::Suspend,
                    SIGCONT => Event::Continued,
                    n => Event::Signal(n),
                };
                let terminating = matches!(event, Event::Signal(_));
                if tx.send(event).is_err() {
                    return;
                }
                if terminating {
                    std::thread::sleep(SIGNAL_GRACE);
                    super::terminal::restore();
                    std::process::exit(128 + signal);
                }
            }
        })?;
    Ok(handle)
}

/// How long the main loop has to end after a terminating signal.
pub const SIGNAL_GRACE: std::time::Duration = std::time::Duration::from_secs(2);
