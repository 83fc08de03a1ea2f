//! What the compare tests share: a small study, writing a fixture, the
//! binary and its JSON.
//!
//! Included by `tests/it/compare.rs` and `tests/it/compare_page.rs` with
//! `#[path]`; each uses part of it.

#![allow(dead_code)]

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

/// A small study: 3 factors (8 configurations), 64 positions × 48 trials.
pub fn small(extra: &str, seed: u64) -> String {
    format!(
        r#"
name = "small"
[geometry]
link_length = 215.0
rail_radius = 125.5
platform_radius = 19.9
wrist_offset = 50.0
[workspace]
radius = 80.0
z_min = 200.0
z_max = 400.0
wrist_tilt = 30.0
[monte_carlo]
positions = 64
samples = 48
seed = {seed}
[encoders]
wrist = 0.001
[[factor]]
name = "l1"
parameter = "link_length[1]"
low = 0.01
high = 0.1
[[factor]]
name = "s"
parameter = "rail_radius"
low = 0.02
high = 0.2
[[factor]]
name = "h"
parameter = "wrist_offset"
low = 0.01
high = 0.1
[[check]]
response = "et"
statistic = "p95"
max_um = 150.0
{extra}
"#
    )
}

pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write the fixture");
    path.to_string_lossy().into_owned()
}

pub fn deltatol() -> Command {
    Command::cargo_bin("deltatol").expect("the binary")
}

/// The JSON of `deltatol compare ARGS --json -`.
pub fn compare(args: &[&str]) -> Value {
    let out = deltatol()
        .arg("compare")
        .args(args)
        .args(["--json", "-", "--threads", "2"])
        .output()
        .expect("run deltatol");
    assert!(
        out.status.success(),
        "compare {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}
