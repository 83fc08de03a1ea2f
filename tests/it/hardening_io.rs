//! What a fuzzer found around outputs, state files, designs and messages
//! (issue 27, items 5–8): each test reproduces one finding.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Output, Stdio};
use std::time::{Duration, Instant};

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

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// Names of the files in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn temporaries(dir: &Path) -> Vec<String> {
    names(dir)
        .into_iter()
        .filter(|n| n.starts_with(".deltatol-"))
        .collect()
}

/// An embedded preset with `edit` applied, written to `dir/NAME`.
fn edited(dir: &Path, preset: &str, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == preset)
        .map(|(_, t)| t.to_string())
        .unwrap();
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// `thesis` with 2 positions of 50 samples: a run of a fraction of a second.
fn small(dir: &Path) -> PathBuf {
    edited(dir, "thesis", "small.toml", |t| {
        t.replace("positions = 100", "positions = 2")
            .replace("samples = 1000", "samples = 50")
    })
}

/// Shards `0..n` of `preset`; their state files.
fn shards(dir: &Path, preset: &Path, n: u32) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            let path = dir.join(format!("s{i}.state"));
            let out = deltatol()
                .args(["run", preset.to_str().unwrap(), "-q"])
                .args(["--shard", &format!("{i}/{n}"), "--state"])
                .arg(&path)
                .output()
                .unwrap();
            assert!(out.status.success(), "{}", text(&out));
            path
        })
        .collect()
}

#[cfg(unix)]
fn mkfifo(path: &Path) {
    let ok = Process::new("mkfifo").arg(path).status().unwrap();
    assert!(ok.success());
}

#[cfg(unix)]
fn signal(child: &Child, name: &str) {
    let ok = Process::new("kill")
        .args([format!("-{name}"), child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

/// Waits until a temporary file with content is staged in `dir`.
fn staged(dir: &Path) {
    let start = Instant::now();
    while !std::fs::read_dir(dir).unwrap().any(|e| {
        let e = e.unwrap();
        e.file_name().to_string_lossy().starts_with(".deltatol-")
            && e.metadata().is_ok_and(|m| m.len() > 0)
    }) {
        assert!(start.elapsed() < Duration::from_secs(120), "nothing staged");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Reads the FIFO `path` to its end (the writer then goes on).
fn drain(path: &Path) -> Vec<u8> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .unwrap()
        .read_to_end(&mut bytes)
        .unwrap();
    bytes
}

// --- 5. outputs as a set, and signals ---------------------------------

#[test]
fn merge_writes_its_state_json_and_csv_as_one_set() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = shards(d, &small(d), 2);
    let (csv, state) = (d.join("m.csv"), d.join("m.state"));
    let out = deltatol()
        .arg("merge")
        .args(&s)
        .args(["-q", "--json", "/dev/full", "--csv"])
        .arg(&csv)
        .arg("--state")
        .arg(&state)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", text(&out));
    assert!(!state.exists() && !csv.exists(), "{:?}", names(d));
    assert!(temporaries(d).is_empty(), "{:?}", names(d));
    // writable: all three
    let json = d.join("m.json");
    let out = deltatol()
        .arg("merge")
        .args(&s)
        .args(["-q", "--json"])
        .arg(&json)
        .arg("--csv")
        .arg(&csv)
        .arg("--state")
        .arg(&state)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert!(json.exists() && csv.exists());
    assert_eq!(State::read(&state).unwrap().covers, [0, 1]);
}

/// `args` with `--json FIFO` and one regular output (staged first, then
/// the FIFO is opened and waits for a reader); `signals` are sent while
/// it waits, then the FIFO is read. The output, the FIFO's bytes.
#[cfg(unix)]
fn stopped_in_write(dir: &Path, args: &[&str], signals: &[&str]) -> (Output, Vec<u8>) {
    let fifo = dir.join("fifo.json");
    mkfifo(&fifo);
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_deltatol"))
        .args(args)
        .arg("--json")
        .arg(&fifo)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    staged(dir);
    for s in signals {
        signal(&child, s);
        // the signals' thread must see each on its own (two alike that
        // arrive together are one), and before the write goes on
        std::thread::sleep(Duration::from_millis(500));
    }
    let bytes = drain(&fifo);
    let out = child.wait_with_output().unwrap();
    std::fs::remove_file(&fifo).unwrap();
    (out, bytes)
}

#[cfg(unix)]
#[test]
fn merge_stopped_in_its_write_leaves_all_or_nothing_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = shards(d, &small(d), 2);
    let state = d.join("m.state");
    let mut args = vec!["merge", "-q", "--state", state.to_str().unwrap()];
    args.extend(s.iter().map(|p| p.to_str().unwrap()));
    // one signal: the write completes, and the exit is 128 + 15
    let (out, json) = stopped_in_write(d, &args, &["TERM"]);
    assert_eq!(out.status.code(), Some(143), "{}", text(&out));
    assert!(temporaries(d).is_empty(), "{:?}", names(d));
    assert_eq!(State::read(&state).unwrap().covers, [0, 1]);
    let v: Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(v["state"], "done");
    // a second one: the write stops, nothing is replaced
    std::fs::remove_file(&state).unwrap();
    let (out, _) = stopped_in_write(d, &args, &["TERM", "INT"]);
    assert_eq!(out.status.code(), Some(130), "{}", text(&out));
    assert!(!state.exists(), "{:?}", names(d));
    assert!(temporaries(d).is_empty(), "{:?}", names(d));
    assert!(text(&out).contains("stopped by signal 2"), "{}", text(&out));
}

#[cfg(unix)]
#[test]
fn a_signal_during_the_final_write_of_a_run_ends_it_with_128_plus_n() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = small(d);
    let csv = d.join("r.csv");
    let args = [
        "run",
        preset.to_str().unwrap(),
        "-q",
        "--csv",
        csv.to_str().unwrap(),
    ];
    // the run is done: one signal lets the report be written, but the
    // process still ends with 128 + 15 (it ended with 0)
    let (out, json) = stopped_in_write(d, &args, &["TERM"]);
    assert_eq!(out.status.code(), Some(143), "{}", text(&out));
    assert!(csv.exists());
    let v: Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(v["state"], "done");
    // two: nothing is written, no temporary is left (the second signal
    // exited at once, leaving the staged CSV)
    std::fs::remove_file(&csv).unwrap();
    let (out, _) = stopped_in_write(d, &args, &["TERM", "TERM"]);
    assert_eq!(out.status.code(), Some(143), "{}", text(&out));
    assert!(!csv.exists(), "{:?}", names(d));
    assert!(temporaries(d).is_empty(), "{:?}", names(d));
}

// --- 6. state files are untrusted --------------------------------------

fn refused(states: &[&Path], needles: &[&str]) {
    let start = Instant::now();
    let out = deltatol()
        .arg("merge")
        .args(states)
        .args(["--partial", "-q"])
        .timeout(Duration::from_secs(60))
        .output()
        .unwrap();
    let t = text(&out);
    assert_eq!(out.status.code(), Some(2), "{t}");
    for n in needles {
        assert!(t.contains(n), "{n:?} not in {t}");
    }
    assert!(start.elapsed() < Duration::from_secs(30), "{t}");
}

#[cfg(unix)]
#[test]
fn a_state_must_be_a_regular_file_under_the_cap() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fifo = d.join("f.state");
    mkfifo(&fifo);
    refused(&[&fifo], &["f.state", "not a regular file"]);
    refused(
        &[Path::new("/dev/zero")],
        &["/dev/zero", "not a regular file"],
    );
    let sparse = d.join("sparse.state");
    std::fs::File::create(&sparse)
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
    refused(&[&sparse], &["sparse.state", "larger than the limit"]);
    // under the cap, zeros: the header is read first, not the whole file
    std::fs::File::create(&sparse)
        .unwrap()
        .set_len(900 << 20)
        .unwrap();
    refused(&[&sparse], &["sparse.state", "not a deltatol state file"]);
}

/// An edit of a decoded state.
type Forgery = dyn Fn(&mut State);

#[test]
fn every_decoded_field_of_a_state_is_checked_before_use() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = small(d);
    let s = shards(d, &preset, 2);
    let good = State::read(&s[0]).unwrap();
    let forged = |name: &str, edit: &dyn Fn(&mut State)| {
        let mut state = good.clone();
        edit(&mut state);
        let path = d.join(format!("{name}.state"));
        // re-checksummed: the checksum is no defence against intent
        std::fs::write(&path, state.encode().unwrap()).unwrap();
        path
    };
    let cases: [(&str, &Forgery, &[&str]); 9] = [
        (
            "seconds",
            &|s| s.result.seconds = 1e300,
            &["`seconds`", "1e300"],
        ),
        (
            "nan-seconds",
            &|s| s.result.seconds = f64::NAN,
            &["`seconds`"],
        ),
        (
            "shards",
            &|s| s.shards = u32::MAX,
            &["`shards`", "4294967295"],
        ),
        ("many-shards", &|s| s.shards = 100_000_000, &["`shards`"]),
        ("covers", &|s| s.covers = vec![1, 0], &["`covers`"]),
        ("threads", &|s| s.result.threads = 0, &["`threads`"]),
        ("seed", &|s| s.seed += 1, &["`seed`"]),
        ("counts", &|s| s.result.counts[0] = u64::MAX, &["`counts`"]),
        (
            "ranges",
            &|s| s.result.ranges[3] = (1.0, f64::INFINITY),
            &["`ranges[3]`"],
        ),
    ];
    for (name, edit, needles) in cases {
        let path = forged(name, edit);
        let mut all = vec![path.to_str().unwrap()];
        all.extend(needles.iter().copied());
        refused(&[&path], &all);
    }
    // the blocks of another shard than the one it claims
    let other = State::read(&s[1]).unwrap();
    let swapped = forged("swapped", &|s| s.result = other.result.clone());
    refused(&[&swapped], &["swapped.state", "`result`", "shard 1/2"]);
    // the forged file is named, not the good one beside it
    let seconds = d.join("seconds.state");
    refused(&[&s[1], &seconds], &["seconds.state: `result`: `seconds`"]);
    // and the real ones still merge
    let out = deltatol().arg("merge").args(&s).arg("-q").output().unwrap();
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
}

// --- 7. designs that explode -------------------------------------------

#[test]
fn a_fraction_of_twenty_generators_reports_its_relation_once_and_short() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("r.json");
    let start = Instant::now();
    let out = deltatol()
        .args([
            "run",
            data("design-26-factors.toml").to_str().unwrap(),
            "-q",
        ])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", text(&out));
    let size = std::fs::metadata(&json).unwrap().len();
    assert!(size < 4 << 20, "{size} bytes of JSON (was 690 MB)");
    let v: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let design = &v["design"];
    let listed = design["defining_relation"].as_array().unwrap();
    assert_eq!(listed.len(), deltatol::design::LISTED_WORDS);
    assert_eq!(design["defining_relation_words"], (1u64 << 20) - 1);
    let pattern: u64 = design["word_length_pattern"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert_eq!(pattern, (1 << 20) - 1);
    // every generator is a product of three base factors
    assert_eq!(design["resolution"], 4);
    // the shortest words come first
    assert_eq!(listed[0], "f0*f1*f2*f6");
    let lengths: Vec<usize> = listed
        .iter()
        .map(|w| w.as_str().unwrap().split('*').count())
        .collect();
    assert!(lengths.windows(2).all(|w| w[0] <= w[1]), "{lengths:?}");
    // as many of length 4 as the pattern counts
    let fours = lengths.iter().filter(|&&n| n == 4).count() as u64;
    assert_eq!(Some(fours), design["word_length_pattern"][1].as_u64());
    // written once: not in every analysis
    for (_, a) in v["analysis"].as_object().unwrap() {
        assert!(a.get("design").is_none());
    }
    assert!(start.elapsed() < Duration::from_secs(60));
}

#[test]
fn analyze_of_a_26_factor_fraction_writes_a_small_json() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("a.json");
    let out = deltatol()
        .args(["analyze", data("analyze-26-factors.csv").to_str().unwrap()])
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let size = std::fs::metadata(&json).unwrap().len();
    assert!(size < 1 << 20, "{size} bytes of JSON (was 122 MB)");
    let v: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(v["design"]["defining_relation_words"], (1u64 << 20) - 1);
    assert!(v["analysis"]["y"].get("design").is_none());
    // the text says how many words there are
    assert!(
        text(&out).contains("(1048575 words in all)"),
        "{}",
        text(&out)
    );
}

// --- 8. messages -------------------------------------------------------

/// Exit 2, every needle in the message, and no line cut at 400 characters.
fn message(out: &Output, needles: &[&str]) {
    let t = text(out);
    assert_eq!(out.status.code(), Some(2), "{t}");
    for n in needles {
        assert!(t.contains(n), "{n:?} not in {t}");
    }
    assert!(t.lines().all(|l| !l.ends_with('…')), "cut: {t}");
}

#[test]
fn optimize_only_rules_and_a_shard_with_until_are_located() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let no_cost = data("optimize-no-cost.toml");
    let shown = no_cost.display().to_string();
    let out = deltatol().args(["optimize", &shown]).output().unwrap();
    // factor s is the fifth [[factor]], at line 72
    message(&out, &[&format!("{shown}:72:1: factor s: has no cost")]);
    let until = edited(d, "thesis", "until.toml", |t| {
        t.replace(
            "seed = 1\n",
            "seed = 1\nuntil = { response = \"et\", statistic = \"std\", tolerance_um = 1.0 }\n",
        )
    });
    let line = std::fs::read_to_string(&until)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("until"))
        .unwrap()
        + 1;
    let out = deltatol()
        .args(["run", until.to_str().unwrap(), "--shard", "0/2", "--state"])
        .arg(d.join("x.state"))
        .output()
        .unwrap();
    message(
        &out,
        &[
            &format!("until.toml:{line}:"),
            "`monte_carlo.until`",
            "shard",
        ],
    );
    assert!(!d.join("x.state").exists());
}

#[test]
fn a_study_without_checks_is_refused_by_optimize_at_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let costs = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/thesis-costs.toml"),
    )
    .unwrap();
    let cut = costs.find("[[check]]").unwrap();
    let path = dir.path().join("nochecks.toml");
    std::fs::write(&path, &costs[..cut]).unwrap();
    let out = deltatol()
        .args(["optimize", path.to_str().unwrap()])
        .output()
        .unwrap();
    message(
        &out,
        &["nochecks.toml: `check`: the study has no [[check]]"],
    );
}

#[test]
fn huge_numbers_do_not_push_the_reason_out_of_the_message() {
    let dir = tempfile::tempdir().unwrap();
    for (cost, needle) in [
        ("{ a = 1.0, b = 0.05, k = 1e300 }", "is not a finite number"),
        (
            "{ a = 1e308, b = 1e308, k = 1.0 }",
            "is not a finite number",
        ),
    ] {
        let path = dir.path().join("cost.toml");
        let costs = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/thesis-costs.toml"),
        )
        .unwrap()
        .replacen(
            "cost = { a = 1.0, b = 0.05, k = 1.0 }",
            &format!("cost = {cost}"),
            1,
        );
        std::fs::write(&path, costs).unwrap();
        let out = deltatol()
            .args(["run", path.to_str().unwrap(), "-q"])
            .output()
            .unwrap();
        message(&out, &["`cost.k`", needle]);
    }
}

#[test]
fn design_messages_say_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 18 factors in 4096 runs: the catalogue has no design of that many runs
    let many = edited(d, "chains", "many.toml", |t| {
        t.replace("resolution = 4 ", "runs = 4096 ")
    });
    let out = deltatol()
        .args(["run", many.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    message(&out, &["no 4096-run designs", "4 to 128 runs"]);
    assert!(!text(&out).contains("up to 0 factors"), "{}", text(&out));
    let fold = edited(d, "thesis", "fold.toml", |t| {
        format!("{t}\n[design]\nfold = true\n")
    });
    let out = deltatol()
        .args(["run", fold.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    message(&out, &["`design.fold`", "full design"]);
    assert!(!text(&out).contains("(I)"), "{}", text(&out));
    let named_i = edited(d, "thesis", "i.toml", |t| {
        t.replacen("name = \"l1\"", "name = \"I\"", 1)
    });
    let out = deltatol()
        .args(["run", named_i.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    message(&out, &["factor I: `name`", "identity"]);
}

#[test]
fn usage_errors_are_cut_like_every_message() {
    let huge = format!("{}/3", "7".repeat(5000));
    let out = deltatol()
        .args(["run", "thesis", "--shard", &huge, "--state", "x.state"])
        .output()
        .unwrap();
    let t = text(&out);
    assert_eq!(out.status.code(), Some(2), "{t}");
    assert!(
        t.lines().all(|l| l.chars().count() <= 401),
        "{} bytes",
        t.len()
    );
    assert!(t.contains("expected I/N"), "{t}");
    assert!(!Path::new("x.state").exists());
}

#[test]
fn the_documented_state_format_is_the_one_written() {
    let reference =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/REFERENCE.md"))
            .unwrap();
    let lead = "`merge --state` write (format ";
    let at = reference.find(lead).unwrap() + lead.len();
    let documented: u32 = reference[at..]
        .split(|c: char| !c.is_ascii_digit())
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(documented, deltatol::state::FORMAT);
}
