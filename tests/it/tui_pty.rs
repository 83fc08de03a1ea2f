//! End to end: the real `deltatol` binary in a pseudo-terminal (100×32)
//! read through a vt100 parser. Press `r`, wait for Pareto bars, choose a
//! configuration, export it to the default path in a temporary working
//! directory, quit, and check the file parses and the terminal was restored
//! (alternate screen left, cursor shown).

use std::io::{Read, Write};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use portable_pty::{CommandBuilder, PtySize, native_pty_system};

struct Screen {
    parser: Arc<Mutex<vt100::Parser>>,
    raw: Arc<Mutex<Vec<u8>>>,
}

impl Screen {
    fn text(&self) -> String {
        self.parser.lock().unwrap().screen().contents()
    }
    fn wait_for(&self, what: &str, pred: impl Fn(&str) -> bool, secs: u64) -> String {
        let deadline = Instant::now() + Duration::from_secs(secs);
        loop {
            let t = self.text();
            if pred(&t) {
                return t;
            }
            assert!(
                Instant::now() < deadline,
                "timed out waiting for {what}:\n{t}"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

struct Session {
    screen: Screen,
    child: Box<dyn portable_pty::Child + Send + Sync>,
    writer: Box<dyn Write + Send>,
    master: Box<dyn portable_pty::MasterPty + Send>,
    pump: std::thread::JoinHandle<()>,
}

/// Starts `deltatol args...` in a 100×32 pty in `cwd`.
fn start(args: &[&str], cwd: &std::path::Path, no_color: bool) -> Session {
    start_with(args, cwd, no_color, &[("TERM", "xterm-256color")])
}

/// As [`start`], with these environment variables set.
fn start_with(
    args: &[&str],
    cwd: &std::path::Path,
    no_color: bool,
    env: &[(&str, &str)],
) -> Session {
    let pty = native_pty_system()
        .openpty(PtySize {
            rows: 32,
            cols: 100,
            pixel_width: 0,
            pixel_height: 0,
        })
        .unwrap();
    let mut cmd = CommandBuilder::new(env!("CARGO_BIN_EXE_deltatol"));
    cmd.args(args);
    cmd.cwd(cwd);
    for (k, v) in env {
        cmd.env(k, v);
    }
    if no_color {
        cmd.env("NO_COLOR", "1");
    } else {
        cmd.env_remove("NO_COLOR");
    }
    let child = pty.slave.spawn_command(cmd).unwrap();
    drop(pty.slave);
    let mut reader = pty.master.try_clone_reader().unwrap();
    let writer = pty.master.take_writer().unwrap();
    let screen = Screen {
        parser: Arc::new(Mutex::new(vt100::Parser::new(
            std::num::NonZeroU16::new(32).unwrap(),
            std::num::NonZeroU16::new(100).unwrap(),
            0,
        ))),
        raw: Arc::new(Mutex::new(Vec::new())),
    };
    let (parser, raw) = (Arc::clone(&screen.parser), Arc::clone(&screen.raw));
    let pump = std::thread::spawn(move || {
        let mut buf = [0u8; 8192];
        loop {
            match reader.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    parser.lock().unwrap().process(&buf[..n]);
                    raw.lock().unwrap().extend_from_slice(&buf[..n]);
                }
            }
        }
    });
    Session {
        screen,
        child,
        writer,
        master: pty.master,
        pump,
    }
}

impl Session {
    /// Sends signal `name` (`TERM`, `CONT`, …) to the explorer.
    fn signal(&self, name: &str) {
        let pid = self.child.process_id().expect("pid");
        let ok = std::process::Command::new("kill")
            .arg(format!("-{name}"))
            .arg(pid.to_string())
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill -{name} {pid}");
    }

    /// The raw output so far, from byte `from`.
    fn raw_since(&self, from: usize) -> String {
        let raw = self.screen.raw.lock().unwrap();
        String::from_utf8_lossy(&raw[from.min(raw.len())..]).into_owned()
    }

    fn raw_len(&self) -> usize {
        self.screen.raw.lock().unwrap().len()
    }

    fn send(&mut self, s: &str) {
        self.writer.write_all(s.as_bytes()).unwrap();
        self.writer.flush().unwrap();
    }

    /// Waits (≤ 10 s) for the exit; returns the raw output.
    fn finish(mut self) -> (portable_pty::ExitStatus, Screen) {
        let deadline = Instant::now() + Duration::from_secs(10);
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(
                Instant::now() < deadline,
                "did not exit:\n{}",
                self.screen.text()
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        drop(self.writer);
        drop(self.master);
        let _ = self.pump.join();
        (status, self.screen)
    }
}

#[test]
fn no_color_means_no_colour_escapes() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = start(&["tui", "thesis"], dir.path(), true);
    s.screen
        .wait_for("the explorer", |t| t.contains("Setup: thesis"), 20);
    s.send("q");
    let (status, screen) = s.finish();
    assert!(status.success(), "{status:?}");
    let raw = screen.raw.lock().unwrap();
    let raw = String::from_utf8_lossy(&raw);
    for sgr in ["38;5;", "48;5;", "38;2;", "48;2;"] {
        assert!(!raw.contains(sgr), "colour escape {sgr:?} with NO_COLOR");
    }
    assert!(raw.contains("\x1b[?1049l"), "alternate screen left");
}

#[test]
fn run_export_and_quit_in_a_pty() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = start(&["tui", "thesis"], dir.path(), false);
    s.screen
        .wait_for("the explorer", |t| t.contains("Setup: thesis"), 20);
    assert!(s.screen.parser.lock().unwrap().screen().alternate_screen());
    let started = Instant::now();
    s.send("r");
    s.screen.wait_for(
        "Pareto bars",
        |t| t.contains("Pareto: et std") && t.lines().any(|l| l.contains("██")),
        20,
    );
    let first = started.elapsed();
    // A key while the engine keeps both cores busy.
    let pressed = Instant::now();
    s.send("?");
    s.screen
        .wait_for("the help overlay", |t| t.contains("this help"), 5);
    let answered = pressed.elapsed();
    println!("first Pareto bars after r: {first:?}; key answered while running: {answered:?}");
    assert!(answered < Duration::from_millis(500), "{answered:?}");
    assert!(first < Duration::from_secs(5), "{first:?}");
    s.send("?");
    s.screen
        .wait_for("the help closed", |t| !t.contains("this help"), 5);
    // Let the run finish so its "done" message cannot hide the next ones.
    s.screen
        .wait_for("the run to finish", |t| t.contains("run 1 done"), 60);
    let pressed = Instant::now();
    s.send("?");
    s.screen
        .wait_for("the help overlay", |t| t.contains("this help"), 5);
    println!("key answered when idle: {:?}", pressed.elapsed());
    s.send("?");
    s.screen
        .wait_for("the help closed", |t| !t.contains("this help"), 5);
    // Configurations pane: Shift-Tab from Setup; choose the second row (a).
    s.send("\x1b[Z");
    s.send("j");
    s.send("c");
    s.screen
        .wait_for("chosen", |t| t.contains("chose configuration a"), 5);
    s.send("e");
    s.screen.wait_for(
        "the path prompt",
        |t| t.contains("export to: thesis-a.toml"),
        5,
    );
    s.send("\r");
    s.screen
        .wait_for("exported", |t| t.contains("exported thesis-a.toml"), 10);
    s.send("q");
    // No edits: q quits at once; answer the prompt if one shows anyway.
    std::thread::sleep(Duration::from_millis(300));
    if s.screen.text().contains("quit anyway") {
        s.send("y");
    }
    let (status, screen) = s.finish();
    assert!(status.success(), "{status:?}");

    let parser = screen.parser.lock().unwrap();
    assert!(!parser.screen().alternate_screen(), "alternate screen left");
    assert!(!parser.screen().hide_cursor(), "cursor shown again");
    let raw = screen.raw.lock().unwrap();
    let raw = String::from_utf8_lossy(&raw);
    assert!(
        raw.contains("\x1b[?1049l"),
        "leave-alternate-screen sequence seen"
    );
    assert!(!raw.contains("\x1b[?1000h"), "no mouse capture");
    assert!(
        !raw.contains("38;2;") && !raw.contains("48;2;"),
        "no RGB colours"
    );
    // crossterm writes even the 16 named colours as `38;5;N`: N must be < 16.
    for prefix in ["38;5;", "48;5;"] {
        for (i, _) in raw.match_indices(prefix) {
            let n: String = raw[i + prefix.len()..]
                .chars()
                .take_while(|c| c.is_ascii_digit())
                .collect();
            assert!(n.parse::<u32>().unwrap() < 16, "colour index {n}");
        }
    }

    let path = dir.path().join("thesis-a.toml");
    let text = std::fs::read_to_string(&path).expect("exported file");
    assert!(text.contains("Configuration a of `thesis`"), "{text}");
    let study = deltatol::preset::load(path.to_str().unwrap()).expect("parses");
    assert!(study.factors.is_empty());
    let thesis = deltatol::preset::load("thesis").unwrap();
    assert_eq!(study, thesis.configuration_study(1));
}

/// Asserts the terminal was given back: alternate screen left, cursor shown.
fn assert_restored(screen: &Screen) {
    let parser = screen.parser.lock().unwrap();
    assert!(!parser.screen().alternate_screen(), "alternate screen left");
    assert!(!parser.screen().hide_cursor(), "cursor shown again");
}

#[test]
fn sigterm_sighup_and_sigint_restore_the_terminal_and_exit_128_plus_n() {
    for (signal, code) in [("TERM", 143), ("HUP", 129), ("INT", 130)] {
        let dir = tempfile::tempdir().unwrap();
        let s = start(&["tui", "thesis"], dir.path(), false);
        s.screen
            .wait_for("the explorer", |t| t.contains("Setup: thesis"), 20);
        assert!(s.screen.parser.lock().unwrap().screen().alternate_screen());
        s.signal(signal);
        let (status, screen) = s.finish();
        assert_eq!(status.exit_code(), code, "SIG{signal}: {status:?}");
        assert_restored(&screen);
        let raw = screen.raw.lock().unwrap();
        let raw = String::from_utf8_lossy(&raw);
        let left = raw.rfind("\x1b[?1049l").expect("left the alternate screen");
        // the screen is cleared before it is left (no fragments in tmux)
        assert!(
            raw[..left].ends_with("\x1b[2J"),
            "{:?}",
            &raw[left.saturating_sub(40)..]
        );
    }
}

#[test]
fn ctrl_z_suspends_and_sigcont_resumes_and_ctrl_l_repaints() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = start(&["tui", "thesis"], dir.path(), false);
    s.screen
        .wait_for("the explorer", |t| t.contains("Setup: thesis"), 20);
    // Ctrl-L: a full repaint (the screen is cleared and drawn again)
    let from = s.raw_len();
    s.send("\x0c");
    let deadline = Instant::now() + Duration::from_secs(5);
    while !s.raw_since(from).contains("\x1b[2J") || !s.raw_since(from).contains("Setup: thesis") {
        assert!(
            Instant::now() < deadline,
            "no repaint after Ctrl-L: {:?}",
            s.raw_since(from)
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // Ctrl-Z: the terminal is given back and the process stops
    s.send("\x1a");
    let deadline = Instant::now() + Duration::from_secs(5);
    while s.screen.parser.lock().unwrap().screen().alternate_screen() {
        assert!(
            Instant::now() < deadline,
            "alternate screen not left on Ctrl-Z"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(!s.screen.parser.lock().unwrap().screen().hide_cursor());
    let pid = s.child.process_id().unwrap();
    let state = || {
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .ok()
            .and_then(|st| st.rsplit(')').next().map(|r| r.trim().chars().next()))
            .flatten()
    };
    let deadline = Instant::now() + Duration::from_secs(5);
    while state() != Some('T') {
        assert!(Instant::now() < deadline, "not stopped: {:?}", state());
        std::thread::sleep(Duration::from_millis(10));
    }
    // continued (as fg does): the screen is taken and repainted
    s.signal("CONT");
    s.screen
        .wait_for("the explorer again", |t| t.contains("Setup: thesis"), 10);
    let deadline = Instant::now() + Duration::from_secs(5);
    while !s.screen.parser.lock().unwrap().screen().alternate_screen() {
        assert!(
            Instant::now() < deadline,
            "alternate screen not entered again"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // and works: r runs
    s.send("r");
    s.screen.wait_for("a run", |t| t.contains("run 1 done"), 60);
    s.send("q");
    let (status, screen) = s.finish();
    assert!(status.success(), "{status:?}");
    assert_restored(&screen);
}

#[test]
fn lang_c_and_vt100_get_ascii_and_8_colour_codes() {
    for env in [
        [("TERM", "xterm-256color"), ("LANG", "C")],
        [("TERM", "vt100"), ("LANG", "en_US.UTF-8")],
    ] {
        let dir = tempfile::tempdir().unwrap();
        // `thesis` at 10 of its 100 positions: the same screens, a tenth
        // of the debug build's run
        let small = dir.path().join("thesis.toml");
        let text = deltatol::preset::embedded()
            .iter()
            .find(|(n, _)| *n == "thesis")
            .map(|(_, t)| t.replace("positions = 100", "positions = 10"))
            .unwrap();
        std::fs::write(&small, text).unwrap();
        let mut s = start_with(
            &["tui", small.to_str().unwrap()],
            dir.path(),
            false,
            &[env[0], env[1], ("LC_ALL", "")],
        );
        s.screen
            .wait_for("the explorer", |t| t.contains("Setup: thesis"), 20);
        s.send("r");
        s.screen
            .wait_for("the run", |t| t.contains("run 1 done"), 60);
        s.send("q");
        let (status, screen) = s.finish();
        assert!(status.success(), "{env:?}: {status:?}");
        let raw = screen.raw.lock().unwrap();
        assert!(raw.is_ascii(), "{env:?}: non-ASCII bytes written");
        let raw = String::from_utf8_lossy(&raw);
        assert!(!raw.contains("38;5;") && !raw.contains("48;5;"), "{env:?}");
        assert!(
            raw.contains("\x1b[36m") || raw.contains("\x1b[36;"),
            "{env:?}: the hints in classic cyan: {}",
            raw.chars().take(3000).collect::<String>().escape_debug()
        );
        assert!(raw.contains("+-"), "{env:?}: ASCII boxes");
    }
}
