//! The terminal's raw mode, alternate screen and cursor: entered by
//! [`TerminalGuard::enter`], restored by its `Drop` (so error returns restore
//! it too) and by a panic hook that restores before the panic message is
//! printed; left and entered again around a suspension ([`suspend`]). The
//! alternate screen is cleared before it is left: some terminals (tmux
//! after a resize) otherwise show fragments of the last frame. No mouse
//! capture: selecting text over SSH keeps working.

use std::io::{Write, stdout};
use std::sync::Once;
use std::sync::atomic::{AtomicBool, Ordering};

use crossterm::{cursor, execute, terminal};

/// Whether the terminal is currently in the explorer's state.
static ACTIVE: AtomicBool = AtomicBool::new(false);
static HOOK: Once = Once::new();

/// Leaves the alternate screen, shows the cursor and leaves raw mode; does
/// nothing when the explorer does not hold the terminal.
pub fn restore() {
    if ACTIVE.swap(false, Ordering::SeqCst) {
        let mut out = stdout();
        let _ = execute!(
            out,
            terminal::Clear(terminal::ClearType::All),
            terminal::LeaveAlternateScreen,
            cursor::Show
        );
        let _ = terminal::disable_raw_mode();
        let _ = out.flush();
    }
}

pub struct TerminalGuard(());

impl TerminalGuard {
    pub fn enter() -> std::io::Result<TerminalGuard> {
        HOOK.call_once(|| {
            let previous = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                restore();
                previous(info);
            }));
        });
        // From here on Drop restores whatever was entered.
        let guard = TerminalGuard(());
        enter_screen()?;
        Ok(guard)
    }
}

/// Raw mode, the alternate screen, no cursor.
fn enter_screen() -> std::io::Result<()> {
    terminal::enable_raw_mode()?;
    ACTIVE.store(true, Ordering::SeqCst);
    execute!(stdout(), terminal::EnterAlternateScreen, cursor::Hide)
}

/// Ctrl-Z: gives the terminal back as it was, stops the process as
/// SIGTSTP would (the shell reports the job stopped; `fg` continues it),
/// and takes the terminal again once continued. The caller repaints.
pub fn suspend() -> std::io::Result<()> {
    restore();
    // A SIGTSTP handler is installed (the signal thread), so the default
    // action is emulated: the process stops with SIGSTOP until SIGCONT.
    #[cfg(unix)]
    signal_hook::low_level::emulate_default_handler(signal_hook::consts::SIGTSTP)?;
    enter_screen()
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore();
    }
}
