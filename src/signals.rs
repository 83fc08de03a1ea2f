//! SIGINT, SIGTERM and SIGHUP in a headless run.
//!
//! The first signal asks the run to stop: the engine sees the flag between
//! blocks and ends with a `cancelled` snapshot, which is reported (and
//! written, if outputs were asked for) before the process exits with
//! 128 + the signal's number. A second signal exits at once.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::error::Error;

/// The signals that stop a run, with their exit codes (128 + number).
#[cfg(unix)]
const STOPPING: [(i32, usize); 3] = [
    (signal_hook::consts::SIGINT, 130),
    (signal_hook::consts::SIGTERM, 143),
    (signal_hook::consts::SIGHUP, 129),
];

/// Signal handlers for one run; they stay installed until the process ends.
pub struct Stop {
    flag: Arc<AtomicBool>,
    code: Arc<AtomicUsize>,
}

impl Stop {
    /// Installs the handlers.
    pub fn install() -> Result<Stop, Error> {
        let stop = Stop {
            flag: Arc::new(AtomicBool::new(false)),
            code: Arc::new(AtomicUsize::new(0)),
        };
        #[cfg(unix)]
        for (signal, code) in STOPPING {
            let failed = |e: std::io::Error| {
                Error::internal(format!("cannot install a signal handler: {e}"))
            };
            // in this order: a signal that finds the flag already set exits
            // at once; the first one only records its code and sets the flag
            signal_hook::flag::register_conditional_shutdown(
                signal,
                code as i32,
                stop.flag.clone(),
            )
            .map_err(failed)?;
            signal_hook::flag::register_usize(signal, stop.code.clone(), code).map_err(failed)?;
            signal_hook::flag::register(signal, stop.flag.clone()).map_err(failed)?;
        }
        Ok(stop)
    }

    /// Set by the first signal: the engine's cancel flag.
    pub fn flag(&self) -> &AtomicBool {
        &self.flag
    }

    /// The exit code the first signal asks for, if one arrived.
    pub fn exit_code(&self) -> Option<u8> {
        match self.code.load(Ordering::SeqCst) {
            0 => None,
            code => u8::try_from(code).ok(),
        }
    }
}
