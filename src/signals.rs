//! SIGINT, SIGTERM and SIGHUP in a headless command.
//!
//! The first signal asks the command to stop: a run sees the flag between
//! blocks and ends with a `cancelled` snapshot, which is reported (and
//! written, if outputs were asked for) before the process exits with
//! 128 + the signal's number. A second signal exits at once, except while
//! outputs are being written ([`Stop::write_outputs`]): then the write
//! stops after the chunk it is at, its temporary files are removed and
//! nothing is replaced, and the process exits with 128 + that signal's
//! number. A signal that arrives during the write of a finished run's
//! outputs lets the write complete and still ends the process with
//! 128 + its number.
//!
//! The signals are received by a thread of their own (signal-hook's
//! iterator), which decides under a lock shared with the writer, so no
//! exit can come between the creation of a temporary file and its removal.

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use crate::error::Error;
use crate::fsutil;

/// The signals that stop a command, with their exit codes (128 + number).
#[cfg(unix)]
const STOPPING: [(i32, u8); 3] = [
    (signal_hook::consts::SIGINT, 130),
    (signal_hook::consts::SIGTERM, 143),
    (signal_hook::consts::SIGHUP, 129),
];

#[derive(Default)]
struct Shared {
    /// Set by the first signal: the engine's cancel flag.
    cancel: AtomicBool,
    /// 128 + the first signal's number (0: none yet).
    code: AtomicU8,
    /// Set by a later signal while outputs are written: the write stops.
    abort: AtomicBool,
    /// 128 + that signal's number.
    abort_code: AtomicU8,
    /// Outputs are being written (temporary files may exist).
    writing: Mutex<bool>,
}

impl Shared {
    /// What a signal with exit code `code` does.
    fn receive(&self, code: u8) {
        if !self.cancel.load(Ordering::SeqCst) {
            self.code.store(code, Ordering::SeqCst);
            self.cancel.store(true, Ordering::SeqCst);
            return;
        }
        let writing = self.writing.lock().unwrap_or_else(PoisonError::into_inner);
        if *writing {
            self.abort_code.store(code, Ordering::SeqCst);
            self.abort.store(true, Ordering::SeqCst);
        } else {
            // under the lock: no temporary file can be created before this
            signal_hook::low_level::exit(i32::from(code));
        }
    }

    fn set_writing(&self, on: bool) {
        *self.writing.lock().unwrap_or_else(PoisonError::into_inner) = on;
    }
}

/// Signal handling for one command; it stays installed until the process
/// ends.
pub struct Stop {
    shared: Arc<Shared>,
}

impl Stop {
    /// Installs the handlers and starts the thread that receives them.
    pub fn install() -> Result<Stop, Error> {
        let shared = Arc::new(Shared::default());
        #[cfg(unix)]
        {
            let failed = |e: std::io::Error| {
                Error::internal(format!("cannot install a signal handler: {e}"))
            };
            let mut signals =
                signal_hook::iterator::Signals::new(STOPPING.map(|(s, _)| s)).map_err(failed)?;
            let receiver = shared.clone();
            std::thread::Builder::new()
                .name("signals".into())
                .spawn(move || {
                    for signal in signals.forever() {
                        if let Some((_, code)) = STOPPING.iter().find(|(s, _)| *s == signal) {
                            receiver.receive(*code);
                        }
                    }
                })
                .map_err(failed)?;
        }
        Ok(Stop { shared })
    }

    /// Set by the first signal: the engine's cancel flag.
    pub fn flag(&self) -> &AtomicBool {
        &self.shared.cancel
    }

    /// The exit code the first signal asks for, if one arrived.
    pub fn exit_code(&self) -> Option<u8> {
        match self.shared.code.load(Ordering::SeqCst) {
            0 => None,
            code => Some(code),
        }
    }

    /// [`fsutil::write_outputs`] under the signals' rule for a write: a
    /// signal after the first stops it, leaving nothing replaced and no
    /// temporary file ([`Error::Stopped`] with its exit code). A first
    /// signal lets it finish (see [`Stop::exit_code`]).
    pub fn write_outputs(&self, files: &[(&fsutil::Output, &[u8])]) -> Result<(), Error> {
        self.shared.set_writing(true);
        let written = fsutil::write_outputs_until(files, &self.shared.abort);
        self.shared.set_writing(false);
        let stopped = || Error::Stopped(self.shared.abort_code.load(Ordering::SeqCst));
        match written {
            Ok(true) if !self.shared.abort.load(Ordering::SeqCst) => Ok(()),
            // the files are in place, but the signal asked to end now
            Ok(_) => Err(stopped()),
            Err(e) => Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_first_signal_asks_a_later_one_during_a_write_stops_it() {
        let shared = Shared::default();
        shared.receive(143);
        assert!(shared.cancel.load(Ordering::SeqCst));
        assert_eq!(shared.code.load(Ordering::SeqCst), 143);
        assert!(!shared.abort.load(Ordering::SeqCst));
        shared.set_writing(true);
        // the second signal, during a write: the write is stopped (outside
        // one, it would end this test process)
        shared.receive(130);
        assert!(shared.abort.load(Ordering::SeqCst));
        assert_eq!(shared.abort_code.load(Ordering::SeqCst), 130);
        assert_eq!(shared.code.load(Ordering::SeqCst), 143);
    }
}
