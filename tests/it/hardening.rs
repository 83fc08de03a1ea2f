//! Faults around a run: output and input files that are not what they seem,
//! signals, limits, and messages that would echo unbounded input (issue 16).

use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use assert_cmd::Command;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// The embedded preset `name` with `positions` positions, written to `dir`.
fn preset_with_positions(dir: &Path, name: &str, positions: u32) -> PathBuf {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| t.to_string())
        .unwrap()
        .replace("positions = 100", &format!("positions = {positions}"));
    let path = dir.join(format!("{name}-{positions}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Names of the files in `dir`.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn one_file_for_two_outputs_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let x = dir.path().join("x");
    let xs = x.to_str().unwrap();
    let out = deltatol()
        .args(["run", "wrist", "--json", xs, "--csv", xs])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    assert!(
        stderr_of(&out).contains("--json and --csv both name"),
        "{}",
        stderr_of(&out)
    );
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
}

#[test]
fn the_input_preset_is_never_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let preset = preset_with_positions(dir.path(), "wrist", 5);
    let before = std::fs::read(&preset).unwrap();
    for flag in ["--json", "--csv"] {
        let out = deltatol()
            .args([
                "run",
                preset.to_str().unwrap(),
                flag,
                preset.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
        assert!(
            stderr_of(&out).contains("is the input file"),
            "{}",
            stderr_of(&out)
        );
    }
    assert_eq!(std::fs::read(&preset).unwrap(), before);
    // analyze: --json on its own CSV
    let csv = dir.path().join("d.csv");
    std::fs::write(&csv, "A,B,y\n-1,-1,1\n1,-1,2\n-1,1,3\n1,1,5\n").unwrap();
    let out = deltatol()
        .args([
            "analyze",
            csv.to_str().unwrap(),
            "--json",
            csv.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    assert!(std::fs::read_to_string(&csv).unwrap().starts_with("A,B,y"));
}

#[cfg(unix)]
#[test]
fn a_device_is_written_through_and_a_symlink_followed() {
    use std::os::unix::fs::FileTypeExt;
    deltatol()
        .args(["run", "wrist", "-q", "--json", "/dev/null"])
        .assert()
        .success();
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("report.json");
    std::fs::write(&target, "old").unwrap();
    let link = dir.path().join("latest.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    deltatol()
        .args(["run", "wrist", "-q", "--json", link.to_str().unwrap()])
        .assert()
        .success();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let report: Value = serde_json::from_slice(&std::fs::read(&target).unwrap()).unwrap();
    assert_eq!(report["preset"], "wrist");
    assert_eq!(names(dir.path()), ["latest.json", "report.json"]);
}

#[test]
fn an_unwritable_output_directory_is_found_before_the_run() {
    // /proc refuses new files even to root, who may write anywhere else
    let preset_dir = tempfile::tempdir().unwrap();
    let long = preset_with_positions(preset_dir.path(), "full", 100_000);
    let start = Instant::now();
    let out = deltatol()
        .args([
            "run",
            long.to_str().unwrap(),
            "--json",
            "/proc/deltatol-report.json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    assert!(
        stderr_of(&out).contains("cannot create a file in /proc"),
        "{}",
        stderr_of(&out)
    );
    // the run (minutes of work) never started
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
}

/// `deltatol COMMAND PATH` exits 2 at once with `needle` on stderr.
fn refused_input(command: &str, path: &str, needle: &str) {
    let start = Instant::now();
    let out = deltatol().args([command, path]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    assert!(stderr_of(&out).contains(needle), "{}", stderr_of(&out));
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
}

#[test]
fn inputs_that_are_not_regular_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    refused_input("analyze", dir.path().to_str().unwrap(), "is a directory");
    #[cfg(unix)]
    refused_input("analyze", "/dev/zero", "not a regular file");
}

#[test]
fn thread_counts_beyond_four_per_core_are_refused() {
    let out = deltatol()
        .args(["run", "wrist", "-q", "--threads", "65535"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr_of(&out).contains("--threads 65535: at most 4 ×"),
        "{}",
        stderr_of(&out)
    );
}

/// `deltatol ARGS` refuses its input (exit 2) in a message of at most a
/// few lines; returns the message.
fn refused_briefly(args: &[&str]) -> String {
    let out = deltatol().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        out.stderr.len() < 4_000,
        "{} bytes on stderr",
        out.stderr.len()
    );
    stderr_of(&out)
}

#[test]
fn error_messages_do_not_echo_unbounded_input() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.csv");
    let cell = "7".repeat(1_000_000);
    std::fs::write(&path, format!("A,y\n-1,{cell}x\n1,2\n")).unwrap();
    refused_briefly(&["analyze", path.to_str().unwrap()]);
    let preset = dir.path().join("huge.toml");
    std::fs::write(
        &preset,
        format!("name = \"x\"\n{} = 1\n", "k".repeat(1_000_000)),
    )
    .unwrap();
    let err = refused_briefly(&["run", preset.to_str().unwrap()]);
    assert!(err.contains("huge.toml"), "{err}");
}

/// Starts a long run writing JSON and CSV into `dir`, signals it with
/// `signal` once it has run for a moment, and returns its exit code.
#[cfg(unix)]
fn interrupted_run(dir: &Path, signal: &str) -> Option<i32> {
    let preset = preset_with_positions(dir, "full", 200_000);
    let mut child = Process::new(env!("CARGO_BIN_EXE_deltatol"))
        .args(["run", preset.to_str().unwrap(), "-q", "--json"])
        .arg(dir.join("r.json"))
        .arg("--csv")
        .arg(dir.join("r.csv"))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(700));
    let status = Process::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let start = Instant::now();
    let code = child.wait().unwrap().code();
    assert!(start.elapsed() < Duration::from_secs(10), "slow to stop");
    code
}

#[cfg(unix)]
#[test]
fn a_signal_stops_the_run_and_writes_a_cancelled_report() {
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(interrupted_run(dir.path(), signal), Some(code), "{signal}");
        let report: Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).unwrap()).unwrap();
        assert_eq!(report["state"], "cancelled", "{signal}");
        assert_eq!(report["partial"], true);
        let samples = report["samples"].as_u64().unwrap();
        assert!(samples > 0 && samples < 128 * 200_000 * 1000, "{samples}");
        let csv = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
        assert_eq!(csv.lines().count(), 129);
        // no temporary file left behind
        let mut left = names(dir.path());
        left.retain(|n| n.starts_with(".deltatol-"));
        assert!(left.is_empty(), "{left:?}");
    }
}

#[test]
fn a_preset_that_is_not_a_regular_file_is_named_for_what_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let adir = dir.path().join("adir");
    std::fs::create_dir(&adir).unwrap();
    refused_input(
        "run",
        adir.to_str().unwrap(),
        "is a directory, not a preset file",
    );
    #[cfg(unix)]
    {
        refused_input("run", "/dev/zero", "not a regular file");
        // a FIFO without a writer is refused, not waited on
        let fifo = dir.path().join("p.toml");
        assert!(
            Process::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        refused_input("run", fifo.to_str().unwrap(), "not a regular file");
    }
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, b"name = \"x\xff\"\n").unwrap();
    refused_input("run", bad.to_str().unwrap(), "bad.toml:1:10: invalid UTF-8");
}

/// The thesis preset with `edit` applied, run: its exit code and stderr.
fn run_edited(edit: impl Fn(String) -> String) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().unwrap();
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "thesis")
        .map(|(_, t)| t.to_string())
        .unwrap()
        .replace("positions = 100", "positions = 4")
        .replace("samples = 1000", "samples = 50");
    let edited = edit(text.clone());
    assert_ne!(edited, text, "the edit changed nothing");
    let path = dir.path().join("edited.toml");
    std::fs::write(&path, edited).unwrap();
    let out = deltatol()
        .args(["run", path.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    (out.status.code(), stderr_of(&out))
}

/// `edit` must be refused with exit 2, a line:column and every `needle`.
fn refused(edit: impl Fn(String) -> String, needles: &[&str]) {
    let (code, err) = run_edited(edit);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("edited.toml:"), "no location: {err}");
    for n in needles {
        assert!(err.contains(n), "missing `{n}` in: {err}");
    }
}

#[test]
fn dimensions_are_bounded_to_a_physical_range() {
    refused(
        |t| t.replace("link_length = 215.0", "link_length = 1e20"),
        &["geometry.link_length", "10000"],
    );
    refused(
        |t| t.replace("link_length = 215.0", "link_length = 1e308"),
        &["geometry.link_length"],
    );
    refused(
        |t| t.replace("z_max = 400.0", "z_max = 1e17"),
        &["`workspace.z_max`", "10000"],
    );
    refused(
        |t| t.replace("z_max = 400.0", "z_max = 1e20"),
        &["`workspace.z_max`"],
    );
}

#[test]
fn encoder_accuracies_follow_the_half_width_rule() {
    refused(
        |t| t.replace("slider = 0.0", "slider = 20.0"),
        &["`encoders.slider`", "5 % of the link length", "10.75"],
    );
    refused(
        |t| t.replace("slider = 0.0", "slider = 1e16"),
        &["`encoders.slider`"],
    );
    refused(
        |t| t.replace("wrist = 0.0", "wrist = 6.0"),
        &["`encoders.wrist`", "0 to 5 deg"],
    );
}

#[test]
fn tolerances_below_the_resolution_are_refused() {
    refused(
        |t| t.replacen("low = 0.01", "low = 1e-9", 1),
        &["factor l1: `low`", "below the resolution", "1e-6 mm"],
    );
}

#[test]
fn a_common_and_an_individual_tolerance_together_keep_within_5_percent() {
    // l1 high 10 mm alone is within 5 % of 215 mm; with a common 2 mm it is not
    refused(
        |t| {
            t.replacen("high = 0.1", "high = 10.0", 1)
                .replace("[tolerances]", "[tolerances]\n\"link_length\" = 2.0")
        },
        &["factor l1: `high`", "common-mode", "link_length"],
    );
}

#[test]
fn a_sane_alpha_is_required() {
    refused(
        |t| t.replace("alpha = 0.05", "alpha = 1e-300"),
        &["`analysis.alpha`", "0.0001"],
    );
    let out = deltatol()
        .args(["analyze", "x.csv", "--alpha", "1e-300"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr_of(&out).contains("--alpha"), "{}", stderr_of(&out));
}

#[test]
fn names_that_would_make_the_output_ambiguous_are_refused() {
    for bad in ["Error", "total", "Model", "Linear", "Blocks", "replicate"] {
        refused(
            |t| t.replacen("name = \"l1\"", &format!("name = \"{bad}\""), 1),
            &["is reserved"],
        );
    }
    for bad in ["l\\t1", "l\\n1", "l\\u00001", "l'1", "a*b", "1x", "a b"] {
        refused(
            |t| t.replacen("name = \"l1\"", &format!("name = \"{bad}\""), 1),
            &["a name is a letter"],
        );
    }
    refused(
        |t| t.replace("name = \"thesis\"", "name = \"the\\tsis\""),
        &["`name`", "control character"],
    );
}

#[test]
fn a_key_that_took_its_default_is_located_at_its_table() {
    // collinear rails from the platform radius, with rail_angle left out
    let (code, err) = run_edited(|t| {
        t.replace("rail_angle = [0.0, 120.0, 240.0]\n", "")
            .replace("rail_radius = 125.5", "rail_radius = [125.5, 19.9, 19.9]")
    });
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("geometry.rail_angle"), "{err}");
    assert!(err.contains("edited.toml:9:2"), "{err}");
}
