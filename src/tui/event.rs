//! The one event channel of the explorer: what can happen (a key, a resize,
//! a snapshot of a run, a re-analysis result, a file written) and the input
//! thread that turns terminal input into events. The engine side of the
//! channel lives in [`super::runtime`].

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::Sender;

use crossterm::event::{KeyEvent, KeyEventKind};

use crate::analysis::Analysis;
use crate::mc::Snapshot;
use crate::study::Statistic;

use super::digest::Digest;

/// What a file write was for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WriteKind {
    /// `e`: the chosen configuration as a zero-factor study.
    Export,
    /// `w`: the whole edited study.
    Preset,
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
    /// The input thread stopped (terminal closed or a read error).
    InputClosed(String),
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
