//! The command line under mutation (issue 27): presets, state files and
//! CSVs mutated by a seeded generator, each given to the `deltatol` binary,
//! which must keep its exit-code contract:
//!
//! - no panic and no abort: the exit is 0, 1, 2 or 3;
//! - every JSON written parses and holds no NaN or infinity;
//! - after an exit 2, no output file and no temporary file is left;
//! - every message line is cut at 400 characters, and no line is cut
//!   after a number printed in full (it would push the reason out).
//!
//! The cases are the same on every run: `DELTATOL_FUZZ_SEED` (default 27)
//! seeds them, `DELTATOL_FUZZ_CASES` sets how many (default 3,000 in CI,
//! where `.ci/run` sets `DELTATOL_CI`, and 300 in a plain `cargo test`,
//! which a newcomer runs first: 40 % presets, 20 % state files, 40 % CSVs;
//! 3,000 take about a minute and a half of a debug build on two cores). A failure names the family, the case and the command, and
//! keeps the input in the system's temporary directory.

use crate::support;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

use assert_cmd::Command;
use deltatol::state::{FORMAT, State};
use serde_json::Value;
use sha2::{Digest, Sha256};
use support::mutate::{NASTY, Rng, apply};

/// Trials (all configurations) above which a mutated preset is not run:
/// it would cost more than the fuzzing's budget (it is still parsed).
const RUN_BUDGET: u64 = 100_000;

/// The cases of a family with `share` of them: `DELTATOL_FUZZ_CASES` in
/// all (default 3,000 in CI, 300 otherwise).
fn cases(share: f64) -> usize {
    let default = if std::env::var_os("DELTATOL_CI").is_some() {
        3000
    } else {
        300
    };
    let all: usize = std::env::var("DELTATOL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    (all as f64 * share).round() as usize
}

fn rng(family: u64) -> Rng {
    let seed: u64 = std::env::var("DELTATOL_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(27);
    Rng::new(seed ^ family.wrapping_mul(0x1000_0000_01b3))
}

/// One case: the input files (name, bytes) written to a fresh directory,
/// the arguments (`{dir}` stands for it), the outputs asked for.
struct Case {
    inputs: Vec<(String, Vec<u8>)>,
    args: Vec<String>,
    outputs: Vec<&'static str>,
}

/// Runs `case` and checks the contract: its exit code, or what broke.
fn check(case: &Case) -> Result<u8, String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let d = dir.path();
    for (name, bytes) in &case.inputs {
        std::fs::write(d.join(name), bytes).map_err(|e| e.to_string())?;
    }
    let at = |a: &String| a.replace("{dir}", d.to_str().unwrap_or("."));
    let out: Output = Command::new(env!("CARGO_BIN_EXE_deltatol"))
        .args(case.args.iter().map(at))
        .current_dir(d)
        .timeout(Duration::from_secs(60))
        .output()
        .map_err(|e| e.to_string())?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code();
    if !matches!(code, Some(0..=3)) || stderr.contains("panicked") {
        return Err(format!("exit {code:?}: {stderr}"));
    }
    let left: Vec<String> = std::fs::read_dir(d)
        .map_err(|e| e.to_string())?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".deltatol-"))
        .collect();
    if !left.is_empty() {
        return Err(format!("exit {code:?} left {left:?}: {stderr}"));
    }
    for name in &case.outputs {
        let path = d.join(name);
        match (code, path.exists()) {
            (Some(2), true) => return Err(format!("exit 2 left {name}: {stderr}")),
            (Some(0 | 1), true) if name.ends_with(".json") => {
                let text = std::fs::read_to_string(&path).map_err(|e| e.to_string())?;
                let v: Value =
                    serde_json::from_str(&text).map_err(|e| format!("{name} is not JSON ({e})"))?;
                if has_non_finite(&v) || text.contains("NaN") || text.contains("Infinity") {
                    return Err(format!("{name} holds a non-finite number"));
                }
            }
            _ => {}
        }
    }
    // "deltatol: ", the line's characters and the ellipsis of a cut
    let longest = "deltatol: ".len() + deltatol::error::MESSAGE_LINE_CHARS + 1;
    for line in stderr.lines() {
        if line.chars().count() > longest {
            return Err(format!(
                "a message line of {} characters",
                line.chars().count()
            ));
        }
        if line.ends_with('…') && has_long_number(line) {
            return Err(format!(
                "a number printed in full cut the message: {stderr}"
            ));
        }
    }
    Ok(code.and_then(|c| u8::try_from(c).ok()).unwrap_or(u8::MAX))
}

/// A run of more than 20 digits: a number printed in full.
fn has_long_number(line: &str) -> bool {
    line.split(|c: char| !c.is_ascii_digit())
        .any(|digits| digits.len() > 20)
}

fn has_non_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(|x| !x.is_finite()),
        Value::Array(a) => a.iter().any(has_non_finite),
        Value::Object(o) => o.values().any(has_non_finite),
        _ => false,
    }
}

/// Runs every case `make` draws; fails with the first broken contract,
/// keeping its input.
fn fuzz(family: &str, id: u64, share: f64, mut make: impl FnMut(&mut Rng) -> Option<Case>) {
    let mut rng = rng(id);
    let (mut exits, mut skipped) = ([0usize; 4], 0usize);
    let cases = cases(share);
    for i in 0..cases {
        let Some(case) = make(&mut rng) else {
            skipped += 1;
            continue;
        };
        let why = match check(&case) {
            Ok(code) => {
                exits[usize::from(code.min(3))] += 1;
                continue;
            }
            Err(why) => why,
        };
        let kept: Vec<PathBuf> = case
            .inputs
            .iter()
            .map(|(name, bytes)| {
                let p = std::env::temp_dir().join(format!("deltatol-fuzz-{family}-{i}-{name}"));
                let _ = std::fs::write(&p, bytes);
                p
            })
            .collect();
        panic!(
            "{family} case {i}: deltatol {}: {why}\ninputs kept: {kept:?}",
            case.args.join(" ")
        );
    }
    let run: usize = exits.iter().sum();
    eprintln!(
        "{family}: {run} cases run (exit 0: {}, 1: {}, 2: {}, 3: {}), {skipped} too large to run",
        exits[0], exits[1], exits[2], exits[3]
    );
    assert!(
        run >= cases / 2,
        "{family}: only {run} of {cases} cases ran"
    );
}

fn strings(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// `text` with `positions` positions and `samples` samples.
fn shrunk(text: &str, positions: u32, samples: u32) -> String {
    text.lines()
        .map(|l| {
            if l.starts_with("positions =") {
                format!("positions = {positions}")
            } else if l.starts_with("samples =") {
                format!("samples = {samples}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The presets mutated: the embedded ones, the costs example and the
/// 26-factor fraction, shrunk to a few positions and samples.
fn preset_sources() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out: Vec<String> = deltatol::preset::embedded()
        .iter()
        .map(|(_, t)| t.to_string())
        .collect();
    for file in [
        "examples/thesis-costs.toml",
        "tests/data/design-26-factors.toml",
    ] {
        out.push(std::fs::read_to_string(root.join(file)).unwrap());
    }
    out.iter().map(|t| shrunk(t, 2, 20)).collect()
}

#[test]
fn mutated_presets_keep_the_exit_code_contract() {
    let sources = preset_sources();
    fuzz("preset", 1, 0.4, |rng| {
        let mut text = rng.pick(&sources).clone();
        // mostly one mutation: more of them are read and run
        for _ in 0..*rng.pick(&[1, 1, 1, 2, 2, 3]) {
            text = apply(&text, &rng.mutation());
        }
        // what would run long is only parsed (in the fuzz target of issue 16)
        if let Ok(study) = deltatol::preset::parse(&text, "p.toml")
            && study.total_trials() > RUN_BUDGET
        {
            return None;
        }
        let (args, outputs) = if rng.below(8) == 0 {
            (
                strings(&["run", "p.toml", "-q", "--threads", "1", "--shard"])
                    .into_iter()
                    .chain([
                        format!("{}/2", rng.below(2)),
                        "--state".into(),
                        "s.state".into(),
                    ])
                    .collect(),
                vec!["s.state"],
            )
        } else {
            (
                strings(&[
                    "run",
                    "p.toml",
                    "-q",
                    "--threads",
                    "1",
                    "--json",
                    "r.json",
                    "--csv",
                    "r.csv",
                ]),
                vec!["r.json", "r.csv"],
            )
        };
        Some(Case {
            inputs: vec![("p.toml".into(), text.into_bytes())],
            args,
            outputs,
        })
    });
}

/// A state file around `payload`, with a correct header and checksum.
fn framed(payload: &[u8]) -> Vec<u8> {
    let mut out = b"deltatol state\n\x00".to_vec();
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&Sha256::digest(payload));
    out.extend_from_slice(payload);
    out
}

/// Valid states to mutate: two shards and the whole of small `wrist`,
/// `thesis` and `calibrated` studies.
fn base_states() -> Vec<Vec<Vec<u8>>> {
    let dir = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    for name in ["wrist", "thesis", "calibrated"] {
        let preset = dir.path().join(format!("{name}.toml"));
        let text = deltatol::preset::embedded()
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| shrunk(t, 3, 4))
            .unwrap();
        std::fs::write(&preset, text).unwrap();
        let mut set = Vec::new();
        for spec in ["0/2", "1/2", "0/1"] {
            let path = dir.path().join(format!("{name}.state"));
            let out = Command::new(env!("CARGO_BIN_EXE_deltatol"))
                .args(["run", preset.to_str().unwrap(), "-q", "--threads", "1"])
                .args(["--shard", spec, "--state"])
                .arg(&path)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            set.push(std::fs::read(&path).unwrap());
        }
        out.push(set);
    }
    out
}

/// A numeric field of a decoded state set to a value that has broken
/// something before.
fn forge(state: &mut State, rng: &mut Rng) {
    let f = [
        0.0,
        -1.0,
        -0.0,
        1e300,
        -1e300,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        5e-324,
        1e17,
    ];
    let u = [
        0u64,
        1,
        2,
        3,
        65_535,
        65_536,
        65_537,
        1 << 32,
        u64::MAX / 2,
        u64::MAX,
    ];
    let r = &mut state.result;
    match rng.below(11) {
        0 => r.seconds = *rng.pick(&f),
        1 => r.threads = *rng.pick(&u) as usize,
        2 => state.shards = *rng.pick(&u) as u32,
        3 => state.seed = *rng.pick(&u),
        4 => state.covers = vec![*rng.pick(&u) as u32; 1 + rng.below(2)],
        5 if !r.ranges.is_empty() => {
            let i = rng.below(r.ranges.len());
            r.ranges[i] = (*rng.pick(&f), *rng.pick(&f));
        }
        6 if !r.counts.is_empty() => {
            let i = rng.below(r.counts.len());
            r.counts[i] = *rng.pick(&u);
        }
        7 if !r.batches.n.is_empty() => {
            let i = rng.below(r.batches.n.len());
            r.batches.n[i] = *rng.pick(&u);
        }
        8 => r.batches.configs = *rng.pick(&u) as usize,
        9 => state.source = rng.pick(&["", "\u{1b}[2J", "x\ny", "thesis"]).to_string(),
        _ => {
            r.counts.truncate(rng.below(r.counts.len() + 1));
        }
    }
}

/// A byte-level mutation of `bytes`: flipped, set, inserted or removed
/// bytes, or a cut.
fn mutate_bytes(bytes: &mut Vec<u8>, rng: &mut Rng) {
    for _ in 0..1 + rng.below(3) {
        let at = rng.below(bytes.len().max(1));
        match rng.below(5) {
            0 if !bytes.is_empty() => bytes[at] ^= 1 << rng.below(8),
            1 if !bytes.is_empty() => bytes[at] = *rng.pick(&[0x00, 0x01, 0x7f, 0x80, 0xff]),
            2 => bytes.insert(at.min(bytes.len()), rng.next() as u8),
            3 if !bytes.is_empty() => {
                bytes.remove(at);
            }
            _ => bytes.truncate(at),
        }
    }
}

#[test]
fn mutated_state_files_keep_the_exit_code_contract() {
    let bases = base_states();
    fuzz("state", 2, 0.2, |rng| {
        let set = rng.pick(&bases);
        let which = rng.below(3);
        let good = &set[which];
        let bad = match rng.below(3) {
            // damaged: the checksum or the header catches it
            0 => {
                let mut b = good.clone();
                mutate_bytes(&mut b, rng);
                b
            }
            // forged bytes, checksum recomputed
            1 => {
                let mut payload = good[60..].to_vec();
                mutate_bytes(&mut payload, rng);
                framed(&payload)
            }
            // a decoded field forged, re-encoded
            _ => {
                let mut state = State::decode(good, Path::new("s")).unwrap();
                forge(&mut state, rng);
                state.encode().unwrap()
            }
        };
        let mut inputs = vec![("bad.state".to_string(), bad)];
        if which < 2 {
            // with the other shard beside it
            inputs.push(("other.state".into(), set[1 - which].clone()));
        }
        let mut args = strings(&["merge"]);
        args.extend(inputs.iter().map(|(n, _)| n.clone()));
        args.extend(strings(&["--partial", "-q", "--json", "m.json"]));
        // the JSON always (it is checked); a second output of the set in turn
        // (each costs a report's writing in a debug build)
        let (flag, second) = *rng.pick(&[("--csv", "m.csv"), ("--state", "m.state")]);
        args.extend(strings(&[flag, second]));
        Some(Case {
            inputs,
            args,
            outputs: vec!["m.json", second],
        })
    });
}

/// CSVs to mutate: full designs of 2 to 5 factors (replicated or not) and
/// the 26-factor fraction.
fn base_csvs(rng: &mut Rng) -> Vec<String> {
    let mut out = vec![
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/analyze-26-factors.csv"),
        )
        .unwrap(),
    ];
    for k in 2..=5usize {
        for replicates in [1usize, 2] {
            let mut text: Vec<String> = (0..k).map(|j| format!("x{j}")).collect();
            if replicates > 1 {
                text.push("replicate".into());
            }
            text.extend(["y".to_string(), "z".to_string()]);
            let mut csv = text.join(",") + "\n";
            for r in 0..replicates {
                for c in 0..1usize << k {
                    let mut row: Vec<String> = (0..k)
                        .map(|j| if c >> j & 1 == 1 { "1" } else { "-1" }.to_string())
                        .collect();
                    if replicates > 1 {
                        row.push((r + 1).to_string());
                    }
                    row.push(format!("{:.4}", (rng.next() % 10_000) as f64 / 100.0));
                    row.push(format!("{}", (rng.next() % 7) as i64 - 3));
                    csv.push_str(&(row.join(",") + "\n"));
                }
            }
            out.push(csv);
        }
    }
    out
}

/// A mutation of a CSV: a cell, a row or a column changed, or the text cut.
fn mutate_csv(text: &str, rng: &mut Rng) -> String {
    let mut rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let cells = [
        "", "x", "1e309", "-1e309", "+1", "low", "HIGH", "0", "2", "nan", "inf", "\"7\"", "1,5",
        "-0", "I", "Error",
    ];
    // half the cases: responses only, so the design stays and the
    // analysis sees the values
    if rng.below(2) == 0 {
        let values = [
            "1e149",
            "-1e149",
            "1e100",
            "5e-324",
            "0",
            "-0",
            "1e-300",
            "123456789",
        ];
        for _ in 0..1 + rng.below(4) {
            let r = 1 + rng.below(rows.len().saturating_sub(1).max(1));
            if let Some(row) = rows.get_mut(r) {
                let c = row.len().saturating_sub(1 + rng.below(2));
                row[c] = rng.pick(&values).to_string();
            }
        }
        return rows.iter().map(|r| r.join(",") + "\n").collect();
    }
    for _ in 0..1 + rng.below(3) {
        let r = rng.below(rows.len());
        match rng.below(7) {
            0 | 1 => {
                let c = rng.below(rows[r].len());
                rows[r][c] = if rng.below(2) == 0 {
                    rng.pick(&cells).to_string()
                } else {
                    rng.pick(NASTY).to_string()
                };
            }
            2 if rows.len() > 1 => {
                rows.remove(r);
            }
            3 => {
                let row = rows[r].clone();
                rows.insert(r, row);
            }
            4 => {
                let c = rng.below(rows[0].len());
                for row in &mut rows {
                    if c < row.len() {
                        row.remove(c);
                    }
                }
            }
            5 => {
                let (a, b) = (rng.below(rows.len()), rng.below(rows.len()));
                rows.swap(a, b);
            }
            _ => rows.truncate(r.max(1)),
        }
    }
    rows.iter().map(|r| r.join(",") + "\n").collect()
}

#[test]
fn mutated_csvs_keep_the_exit_code_contract() {
    let bases = base_csvs(&mut rng(30));
    fuzz("csv", 3, 0.4, |rng| {
        let base: &String = rng.pick(&bases);
        let text = mutate_csv(base, rng);
        let mut args = strings(&["analyze", "d.csv", "--json", "a.json"]);
        match rng.below(6) {
            0 => args.extend([
                "--pool-order".into(),
                rng.pick(&["0", "1", "2", "7", "99"]).to_string(),
            ]),
            1 => args.extend([
                "--alpha".into(),
                rng.pick(&["0.5", "1e-300", "1", "0.0001"]).to_string(),
            ]),
            2 => args.extend([
                "--factors".into(),
                rng.pick(&["x0,x1", "x1,x0", "y", "x0,x0", "F0,F1,F2"])
                    .to_string(),
            ]),
            _ => {}
        }
        Some(Case {
            inputs: vec![("d.csv".into(), text.into_bytes())],
            args,
            outputs: vec!["a.json"],
        })
    });
}
