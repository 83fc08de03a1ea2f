//! The cluster recipes (`recipes/`, shown in docs/GUIDE.md), run as far as
//! this machine allows: GNU parallel on this machine (`-S :`), the
//! Kubernetes Indexed Job's command once per index, and the Slurm array on
//! a single-node Slurm (opt-in: `.ci/slurm-single-node.sh` starts one, then
//! `cargo test --test it recipes:: -- --ignored`). Each merge must equal one run.
//!
//! Without GNU parallel its test is skipped and says so on the terminal;
//! under CI (`DELTATOL_CI` set, as `.ci/run` sets it, which installs GNU
//! parallel or stops) a missing tool fails it instead.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_deltatol");

fn recipe(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("recipes")
        .join(name)
}

/// PATH with this build's deltatol first.
fn path_env() -> String {
    let dir = Path::new(BIN).parent().unwrap().display().to_string();
    format!("{dir}:{}", std::env::var("PATH").unwrap_or_default())
}

fn has(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Whether `tool` is there to run test `test`. Without it: under CI a
/// failure; elsewhere `false`, and a line on the terminal saying the test
/// was skipped (written to stderr directly: the test harness captures only
/// the print macros, so the line shows in `cargo test`'s output).
fn needs(tool: &str, test: &str, install: &str) -> bool {
    match missing(
        tool,
        test,
        install,
        std::env::var_os("DELTATOL_CI").is_some(),
    ) {
        None => true,
        Some(skipped) => {
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "{skipped}");
            false
        }
    }
}

/// `None` when `tool` is installed; else, outside CI (`ci` false), the line
/// saying test `test` was skipped. In CI a missing tool fails the test.
fn missing(tool: &str, test: &str, install: &str, ci: bool) -> Option<String> {
    if has(tool) {
        return None;
    }
    assert!(
        !ci,
        "{test}: {tool} is not installed, and CI must run this test ({install})"
    );
    Some(format!(
        "SKIPPED {test}: {tool} is not installed ({install}); the test did not run"
    ))
}

fn report(path: &Path) -> Value {
    let mut v: Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    for k in ["seconds", "samples_per_second", "threads"] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

/// `full` at 20 of its 100 positions, as `small.toml` in `dir`: the recipes'
/// commands run on it (the same 128 configurations, rounds and shards) in a
/// fifth of the debug build's time.
fn small_full(dir: &Path) -> PathBuf {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "full")
        .map(|(_, t)| t.replace("positions = 100", "positions = 20"))
        .expect("the full preset");
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The report of one `run PRESET` (a preset name, or a path relative to
/// `dir` as the recipes name it: the report's `source` is that name).
fn single_run(dir: &Path, preset: &Path) -> Value {
    let out = dir.join("single.json");
    let status = Command::new(BIN)
        .current_dir(dir)
        .arg("run")
        .arg(preset)
        .args(["--quiet", "--json"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    report(&out)
}

#[test]
fn the_guide_shows_each_recipe_as_it_is() {
    let guide =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/GUIDE.md"))
            .unwrap();
    for name in [
        "slurm-array.sbatch",
        "parallel-ssh.sh",
        "k8s-indexed-job.yaml",
    ] {
        let text = std::fs::read_to_string(recipe(name)).unwrap();
        assert!(
            guide.contains(text.trim_end()),
            "docs/GUIDE.md does not show recipes/{name} as it is"
        );
    }
}

/// A missing tool skips a test (saying so) outside CI, and fails it in CI.
#[test]
fn a_missing_tool_skips_outside_ci_and_fails_in_ci() {
    let tool = "deltatol-no-such-tool";
    let skipped = missing(tool, "t", "apt-get install x", false).expect("skipped");
    assert!(skipped.starts_with("SKIPPED t: "), "{skipped}");
    assert_eq!(missing("sh", "t", "nothing", true), None);
    let ci = std::panic::catch_unwind(|| missing(tool, "t", "apt-get install x", true));
    let message = ci.expect_err("CI without the tool fails");
    let message = message
        .downcast_ref::<String>()
        .cloned()
        .unwrap_or_default();
    assert!(message.contains("CI must run this test"), "{message}");
}

#[test]
fn gnu_parallel_recipe_on_this_machine() {
    if !needs(
        "parallel",
        "gnu_parallel_recipe_on_this_machine",
        "apt-get install parallel",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    small_full(dir.path());
    let out = Command::new("sh")
        .arg(recipe("parallel-ssh.sh"))
        .args(["small.toml", "5", ":"])
        .current_dir(dir.path())
        .env("PATH", path_env())
        .env("HOME", dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        report(&dir.path().join("small.toml.json")),
        single_run(dir.path(), Path::new("small.toml"))
    );
}

#[test]
fn kubernetes_indexed_job_command_for_every_index() {
    let yaml = std::fs::read_to_string(recipe("k8s-indexed-job.yaml")).unwrap();
    let command = yaml
        .lines()
        .map(str::trim)
        .find_map(|l| l.strip_prefix("- exec deltatol"))
        .map(|rest| format!("exec deltatol{rest}"))
        .expect("the container command");
    let completions: u32 = yaml
        .lines()
        .find_map(|l| l.trim().strip_prefix("completions:"))
        .and_then(|n| n.trim().parse().ok())
        .expect("completions");
    let dir = tempfile::tempdir().unwrap();
    let states = dir.path().join("states");
    std::fs::create_dir(&states).unwrap();
    let command = command.replace("/states", &states.display().to_string());
    let preset = small_full(dir.path());
    assert!(command.contains("deltatol run full "), "{command}");
    let command = command.replace(
        "deltatol run full ",
        &format!("deltatol run {} ", preset.display()),
    );
    // the pods, all at once
    let pods: Vec<_> = (0..completions)
        .map(|i| {
            Command::new("sh")
                .args(["-c", &command])
                .env("JOB_COMPLETION_INDEX", i.to_string())
                .env("PATH", path_env())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut pod in pods {
        assert!(pod.wait().unwrap().success());
    }
    let merged = dir.path().join("full.json");
    let status = Command::new(BIN)
        .arg("merge")
        .args((0..completions).map(|i| states.join(format!("full-{i}.state"))))
        .args(["--quiet", "--json"])
        .arg(&merged)
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(report(&merged), single_run(dir.path(), &preset));
}

/// Needs a running Slurm (`ci/slurm-single-node.sh start`).
#[test]
#[ignore]
fn slurm_array_recipe_on_a_single_node_slurm() {
    assert!(has("sbatch"), "sbatch is not installed");
    // a shared directory: the node is this machine
    let dir = tempfile::tempdir_in(std::env::temp_dir()).unwrap();
    let d = dir.path();
    std::fs::copy(recipe("slurm-array.sbatch"), d.join("slurm-array.sbatch")).unwrap();
    let sbatch = |args: &[&str]| {
        let out = Command::new("sbatch")
            .args(args)
            .current_dir(d)
            .env("PATH", path_env())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    };
    std::fs::create_dir(d.join("states")).unwrap();
    let job = sbatch(&["--parsable", "--array=0-6", "slurm-array.sbatch", "full"]);
    let merge = format!("--dependency=afterok:{job}");
    sbatch(&[
        "--parsable",
        &merge,
        "--output=merge.log",
        "--wrap",
        "deltatol merge states/full-*.state --json full.json --quiet",
    ]);
    let merged = d.join("full.json");
    let start = Instant::now();
    while !merged.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the jobs did not finish"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    // the merge job renames its report into place: it is complete
    assert_eq!(report(&merged), single_run(d, Path::new("full")));
    let states = std::fs::read_dir(d.join("states"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "state"))
        })
        .count();
    assert_eq!(states, 7);
}
