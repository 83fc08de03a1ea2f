//! The interactive explorer: edit a study, watch a background run fill the
//! Pareto, effects, histogram and configuration panes, choose a
//! configuration and export it.
//!
//! [`app`] holds the state and the pure `update`: a session (study, runs,
//! results), the per-pane view state and the modal state; keys reach it
//! through one keymap, which also makes the help overlay and the reference's
//! key table.
//!
//! [`event`] is the event channel and the input thread; [`runtime`]
//! carries out commands (engine, re-analysis, file writes); [`digest`]
//! precomputes per-snapshot display statistics off the UI thread; the
//! drawing ([`draw`]) reads the app and changes nothing. The main loop
//! ([`run_loop`]) is generic over ratatui's `Backend`, so tests drive it
//! with `TestBackend`.

pub mod app;
mod command;
pub mod digest;
pub mod event;
mod export;
mod filter;
mod keymap;
pub mod plain;
mod reanalyse;
pub mod runtime;
mod session;
pub mod setup_fields;
mod terminal;
mod ui;
mod view;

pub use ui::draw;

use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use ratatui::Terminal;
use ratatui::backend::{Backend, CrosstermBackend};

use crate::error::Error;
use crate::study::Study;

use app::{App, Command};
use event::Event;

/// At most this many redraws per second.
const MAX_FPS: u64 = 20;

/// How `deltatol tui` starts the explorer.
pub struct TuiOptions {
    /// No colours at all (also when the `NO_COLOR` variable is non-empty).
    pub no_color: bool,
    /// Preset name or path, for headers and default file names.
    pub source: String,
    /// The document the study was read from: `w` and `e` write into it,
    /// keeping its comments and key order.
    pub origin: Option<crate::preset::Source>,
    /// A finished run to show read-only (`tui --report`), and its name.
    pub report: Option<(crate::mc::Snapshot, String)>,
}

/// Whether colours are off: `options.no_color` or a non-empty `NO_COLOR`.
pub fn colors_off(no_color: bool) -> bool {
    no_color || std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
}

/// The background `DELTATOL_THEME` names: `light` (true), `dark` or unset
/// (false); another value is refused, naming the variable.
pub fn light_theme(value: Option<&str>) -> Result<bool, Error> {
    match value.map(str::trim) {
        None | Some("") | Some("dark") => Ok(false),
        Some("light") => Ok(true),
        Some(other) => Err(Error::input(format!(
            "DELTATOL_THEME={other}: must be `light` or `dark`"
        ))),
    }
}

/// Runs the explorer on the terminal until the user quits; the exit code:
/// 0, or 128 + the number of the signal (SIGINT, SIGTERM, SIGHUP) that
/// ended it, after the terminal was restored.
pub fn run(study: Study, options: TuiOptions) -> Result<u8, Error> {
    let theme = std::env::var("DELTATOL_THEME").ok();
    let light = light_theme(theme.as_deref())?;
    let mut app = App::new(study, options.source, colors_off(options.no_color));
    app.light = light;
    app.session.origin = options.origin;
    // said on standard error too, before the screen was taken
    for w in crate::preset::warnings(&app.session.study, &app.session.source) {
        app.warn(w);
    }
    app.home = std::env::var_os("HOME")
        .filter(|h| !h.is_empty())
        .map(std::path::PathBuf::from);
    // LANG=C, TERM=vt100 …: ASCII symbols and 8-colour codes
    let plain = plain::from_env();
    app.ascii = plain;
    let guard = terminal::TerminalGuard::enter()
        .map_err(|e| Error::internal(format!("cannot set up the terminal: {e}")))?;
    let out = plain::Ansi8::new(std::io::stdout(), plain);
    let mut term = Terminal::new(CrosstermBackend::new(out))
        .map_err(|e| Error::internal(format!("cannot set up the terminal: {e}")))?;
    let (tx, rx) = mpsc::channel();
    event::spawn_input(tx.clone())
        .map_err(|e| Error::internal(format!("cannot start the input thread: {e}")))?;
    #[cfg(unix)]
    let signals = event::spawn_signals(tx.clone())
        .map_err(|e| Error::internal(format!("cannot install the signal handlers: {e}")))?;
    let mut rt = runtime::Runtime::new(tx);
    if let Some((snapshot, what)) = options.report {
        for c in app.open_report(snapshot, what) {
            rt.execute(c);
        }
    }
    let mut suspend_failed = None;
    let result = run_loop(&mut term, &mut app, &rx, |c| match c {
        Command::Suspend => {
            if let Err(e) = terminal::suspend() {
                suspend_failed = Some(e.to_string());
            }
        }
        c => rt.execute(c),
    });
    drop(rt);
    drop(guard);
    #[cfg(unix)]
    signals.close();
    result?;
    if let Some(e) = suspend_failed {
        return Err(Error::internal(format!("cannot suspend: {e}")));
    }
    Ok(app.exit_code.unwrap_or(0))
}

/// The main loop: draw, block on the channel, apply everything pending,
/// redraw (only after something arrived; at once after a key, else at most
/// `MAX_FPS` times a second).
/// Returns when the app quits or every sender is gone.
pub fn run_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    rx: &Receiver<Event>,
    mut execute: impl FnMut(Command),
) -> Result<(), Error> {
    let frame = Duration::from_millis(1000 / MAX_FPS);
    let draw = |terminal: &mut Terminal<B>, app: &App| {
        terminal
            .draw(|f| ui::draw(f, app))
            .map(|_| ())
            .map_err(|e| Error::internal(format!("cannot draw: {e}")))
    };
    draw(terminal, app)?;
    let mut last_draw = Instant::now();
    loop {
        let Ok(first) = rx.recv() else {
            return Ok(());
        };
        // ratatui resizes on the next draw; a resize also repaints all.
        // Keys are drawn at once (people type slower than 20 keys a second);
        // snapshots wait for the frame, so a fast run redraws ≤ MAX_FPS times.
        // Applies one event; tells whether it was a key.
        // Ctrl-L, a resize, a suspension: the next draw repaints everything.
        let mut repaint = false;
        let mut handle = |app: &mut App, e: Event| {
            let key = matches!(e, Event::Key(_));
            for c in app.update(e) {
                repaint |= matches!(c, Command::Redraw | Command::Suspend);
                execute(c);
            }
            key
        };
        let mut key_seen = handle(app, first);
        // Everything already pending, then more until the frame is due; a
        // flood past the due time is cut off so the screen still updates.
        let due = last_draw + frame;
        let mut late = 0;
        loop {
            if app.quit {
                return Ok(());
            }
            let now = Instant::now();
            let next = match rx.try_recv() {
                Ok(e) if now < due || late < 256 => {
                    late += usize::from(now >= due);
                    Some(e)
                }
                Ok(e) => {
                    key_seen |= handle(app, e);
                    None
                }
                Err(_) if now >= due || key_seen => None,
                Err(_) => match rx.recv_timeout(due - now) {
                    Ok(e) => Some(e),
                    Err(RecvTimeoutError::Timeout) => None,
                    Err(RecvTimeoutError::Disconnected) => return Ok(()),
                },
            };
            match next {
                Some(e) => key_seen |= handle(app, e),
                None => break,
            }
        }
        if repaint {
            // `resize` to the current size clears the screen and forgets the
            // last frame (`clear` would ask the terminal where its cursor
            // is, and the input thread would take the answer)
            let size = terminal
                .size()
                .map_err(|e| Error::internal(format!("cannot read the terminal size: {e}")))?;
            terminal
                .resize(ratatui::layout::Rect::new(0, 0, size.width, size.height))
                .map_err(|e| Error::internal(format!("cannot clear the screen: {e}")))?;
        }
        draw(terminal, app)?;
        last_draw = Instant::now();
    }
}
