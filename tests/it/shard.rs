//! Sharded runs end to end: `run --shard I/N --state` in separate
//! processes, `merge` bit-identical to one `run`, and every refusal.

use std::path::{Path, PathBuf};
use std::process::Output;

use assert_cmd::Command;
use deltatol::state::State;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The JSON report without the fields that depend on time and threads.
fn without_timing(path: &Path) -> Value {
    let mut v: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in ["seconds", "samples_per_second", "threads"] {
        assert!(o.remove(k).is_some(), "missing {k}");
    }
    v
}

/// Runs shards `0..n` of `preset` as `n` processes at once (threads
/// alternating 1 and 2); their state files.
fn run_shards(dir: &Path, preset: &str, n: u32, extra: &[&str]) -> Vec<PathBuf> {
    let children: Vec<(PathBuf, std::process::Child)> = (0..n)
        .map(|i| {
            let path = dir.join(format!("{preset}-{i}-of-{n}.state"));
            let threads = (1 + i % 2).to_string();
            let child = std::process::Command::new(env!("CARGO_BIN_EXE_deltatol"))
                .args(["run", preset, "--quiet", "--threads", &threads])
                .args(["--shard", &format!("{i}/{n}"), "--state"])
                .arg(&path)
                .args(extra)
                .spawn()
                .unwrap();
            (path, child)
        })
        .collect();
    children
        .into_iter()
        .map(|(path, mut child)| {
            assert!(child.wait().unwrap().success(), "shard {}", path.display());
            path
        })
        .collect()
}

/// `merge` of `states` into `dir/NAME.json` and `.csv`; its output.
fn merge(states: &[PathBuf], dir: &Path, name: &str, extra: &[&str]) -> Output {
    deltatol()
        .arg("merge")
        .args(states)
        .arg("--json")
        .arg(dir.join(format!("{name}.json")))
        .arg("--csv")
        .arg(dir.join(format!("{name}.csv")))
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn one_two_three_and_seven_shards_of_full_merge_to_the_run_in_any_order() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // `full`'s 128 configurations at 20 of its 100 positions: the same
    // rounds and blocks to split, a fifth of the debug build's time
    let preset = small_preset(d, 20);
    let p = preset.to_str().unwrap();
    let run = deltatol()
        .args(["run", p, "--quiet", "--json"])
        .arg(d.join("run.json"))
        .arg("--csv")
        .arg(d.join("run.csv"))
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", text(&run));
    let expected = without_timing(&d.join("run.json"));
    let expected_csv = std::fs::read(d.join("run.csv")).unwrap();
    for n in [1u32, 2, 3, 7] {
        let mut states = run_shards(d, p, n, &[]);
        // given reversed, then rotated
        for order in 0..2 {
            if order == 0 {
                states.reverse();
            } else {
                states.rotate_left(1);
            }
            let name = format!("merged-{n}-{order}");
            let out = merge(&states, d, &name, &["--quiet"]);
            assert!(out.status.success(), "{n} shards: {}", text(&out));
            assert_eq!(
                without_timing(&d.join(format!("{name}.json"))),
                expected,
                "{n} shards, order {order}"
            );
            assert_eq!(
                std::fs::read(d.join(format!("{name}.csv"))).unwrap(),
                expected_csv,
                "{n} shards, order {order}: CSV"
            );
        }
    }
}

#[test]
fn a_merged_state_merges_again_and_the_text_report_is_the_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = small_preset(d, 7);
    let p = preset.to_str().unwrap();
    let states = run_shards(d, p, 4, &["--seed", "11"]);
    // two halves merged apart, then together
    let half = |range: std::ops::Range<usize>, name: &str| {
        let path = d.join(name);
        let out = deltatol()
            .arg("merge")
            .args(&states[range])
            .arg("--state")
            .arg(&path)
            .args(["--quiet", "--partial"])
            .output()
            .unwrap();
        assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
        assert!(text(&out).contains("2 of 4 shards missing"));
        path
    };
    let (a, b) = (half(0..2, "a.state"), half(2..4, "b.state"));
    let both = deltatol().args(["merge"]).arg(&a).arg(&b).output().unwrap();
    let run = deltatol()
        .args(["run", p, "--seed", "11"])
        .output()
        .unwrap();
    assert_eq!(both.status.code(), run.status.code());
    let strip = |o: &Output| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter(|l| !l.contains("samples/s") && !l.contains(" s on "))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&both), strip(&run));
    assert!(!strip(&run).is_empty());
}

/// `full` shrunk to `positions` positions, written to `dir`.
fn small_preset(dir: &Path, positions: u32) -> PathBuf {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "full")
        .map(|(_, t)| t.to_string())
        .unwrap()
        .replace("positions = 100", &format!("positions = {positions}"));
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `merge` on `states` expecting exit 2 with every one of `needles`
/// in its message.
fn refused(states: &[&Path], extra: &[&str], needles: &[&str]) {
    let out = deltatol()
        .arg("merge")
        .args(states)
        .args(extra)
        .output()
        .unwrap();
    let t = text(&out);
    assert_eq!(out.status.code(), Some(2), "{t}");
    for n in needles {
        assert!(t.contains(n), "{n:?} not in {t}");
    }
}

#[test]
fn merge_refuses_a_set_that_is_not_one_run_naming_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = small_preset(d, 5);
    let p = preset.to_str().unwrap();
    let s = run_shards(d, p, 3, &[]);
    let name = |p: &Path| p.display().to_string();
    // another seed
    let other_seed = d.join("seed.state");
    let out = deltatol()
        .args(["run", p, "--seed", "99", "--shard", "1/3", "--state"])
        .arg(&other_seed)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    refused(
        &[&s[0], &other_seed, &s[2]],
        &[],
        &["seeds", &name(&s[0]), &name(&other_seed)],
    );
    // another preset
    let other = d.join("thesis.state");
    let out = deltatol()
        .args(["run", "thesis", "--shard", "1/3", "--state"])
        .arg(&other)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    refused(&[&s[0], &other, &s[2]], &[], &["presets", &name(&other)]);
    // another cut
    let four = d.join("four.state");
    let out = deltatol()
        .args(["run", p, "--shard", "1/4", "--state"])
        .arg(&four)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    refused(&[&s[0], &four], &[], &["shards", &name(&four)]);
    // another version of deltatol
    let mut state = State::read(&s[1]).unwrap();
    state.deltatol = "0.0.1".into();
    let old = d.join("old.state");
    std::fs::write(&old, state.encode().unwrap()).unwrap();
    refused(&[&s[0], &old, &s[2]], &[], &["0.0.1", &name(&old)]);
    // a shard missing, then given with --partial
    refused(
        &[&s[0], &s[2]],
        &[],
        &["missing 1 of 3 shards: 1/3", "--partial"],
    );
    // a shard twice: the same file, or a copy
    refused(
        &[&s[0], &s[1], &s[1], &s[2]],
        &[],
        &["shard 1/3 is in both"],
    );
    let copy = d.join("copy.state");
    std::fs::copy(&s[1], &copy).unwrap();
    refused(&[&s[0], &s[1], &copy, &s[2]], &[], &[&name(&copy)]);
}

#[test]
fn merge_refuses_damaged_and_newer_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = small_preset(d, 3);
    let s = run_shards(d, preset.to_str().unwrap(), 1, &[]);
    let bytes = std::fs::read(&s[0]).unwrap();
    let write = |name: &str, b: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, b).unwrap();
        p
    };
    let truncated = write("truncated.state", &bytes[..bytes.len() * 2 / 3]);
    refused(&[&truncated], &[], &["truncated", "truncated.state"]);
    let header_only = write("short.state", &bytes[..30]);
    refused(&[&header_only], &[], &["truncated", "short.state"]);
    let mut flipped = bytes.clone();
    let at = flipped.len() - 100;
    flipped[at] ^= 0x10;
    let corrupted = write("corrupted.state", &flipped);
    refused(
        &[&corrupted],
        &[],
        &["corrupted", "checksum", "corrupted.state"],
    );
    let mut newer = bytes.clone();
    let next = deltatol::state::FORMAT + 1;
    newer[16..20].copy_from_slice(&next.to_le_bytes());
    let newer = write("newer.state", &newer);
    refused(
        &[&newer],
        &[],
        &[&format!("format {next}"), "newer", "newer.state"],
    );
    let json = write("report.json", b"{\"preset\": \"full\"}");
    refused(&[&json], &[], &["not a deltatol state file", "report.json"]);
    refused(
        &[&d.join("absent.state")],
        &[],
        &["absent.state", "cannot read"],
    );
    // nothing of a refused merge is written
    let out = d.join("never.json");
    refused(
        &[&truncated],
        &["--json", out.to_str().unwrap()],
        &["truncated"],
    );
    assert!(!out.exists());
}

#[test]
fn a_partial_merge_is_marked_and_names_the_missing_shards() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = small_preset(d, 6);
    let s = run_shards(d, preset.to_str().unwrap(), 4, &[]);
    let out = merge(&[s[0].clone(), s[3].clone()], d, "partial", &["--partial"]);
    let t = text(&out);
    assert!(matches!(out.status.code(), Some(0 | 1)), "{t}");
    assert!(t.contains("2 of 4 shards missing (1/4, 2/4)"), "{t}");
    let v = without_timing(&d.join("partial.json"));
    assert_eq!(v["partial"], Value::Bool(true));
    assert_eq!(v["state"], "cancelled");
    assert_eq!(v["missing_shards"], serde_json::json!([1, 2]));
    let done = v["samples"].as_u64().unwrap();
    let whole = merge(&s, d, "whole", &["--quiet"]);
    assert!(whole.status.success(), "{}", text(&whole));
    let w = without_timing(&d.join("whole.json"));
    assert!(done > 0 && done < w["samples"].as_u64().unwrap());
    assert!(w.get("missing_shards").is_none());
}

#[test]
fn shard_arguments_are_checked() {
    for (args, needle) in [
        (&["--shard", "3/3", "--state", "x.state"][..], "0 ≤ I < N"),
        (&["--shard", "0/0", "--state", "x.state"][..], "0 ≤ I < N"),
        (&["--shard", "one/3", "--state", "x.state"][..], "I/N"),
        (&["--shard", "0/3"][..], "--state"),
        (&["--state", "x.state"][..], "--shard"),
        (
            &["--shard", "0/3", "--state", "x.state", "--json", "-"][..],
            "--json",
        ),
    ] {
        let out = deltatol()
            .args(["run", "full"])
            .args(args)
            .output()
            .unwrap();
        let t = text(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {t}");
        assert!(t.contains(needle), "{args:?}: {needle:?} not in {t}");
    }
    assert!(!Path::new("x.state").exists());
}

#[cfg(unix)]
#[test]
fn a_shard_stopped_midway_leaves_no_state_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // about 10^10 trials: far from done when it is stopped
    let text_of = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "thesis")
        .map(|(_, t)| t.to_string())
        .unwrap()
        .replace("positions = 100", "positions = 100000");
    let preset = d.join("long.toml");
    std::fs::write(&preset, text_of).unwrap();
    for signal in ["TERM", "KILL"] {
        let path = d.join(format!("{signal}.state"));
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_deltatol"))
            .args(["run", preset.to_str().unwrap(), "--shard", "0/2", "--state"])
            .arg(&path)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(700));
        let kill = std::process::Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let out = child.wait_with_output().unwrap();
        assert!(!path.exists(), "{signal}: {}", text(&out));
        if signal == "TERM" {
            assert_eq!(out.status.code(), Some(143), "{}", text(&out));
            assert!(text(&out).contains("no state written"), "{}", text(&out));
        }
    }
}
