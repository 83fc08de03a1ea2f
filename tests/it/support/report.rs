//! What the report's tests share: the binary, a small study, and reading
//! a figure's data attributes.
//!
//! Included by `tests/it/report.rs` and `tests/it/report_sections.rs` with
//! `#[path]`; each uses part of it.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use assert_cmd::Command;
use scraper::{Html, Selector};
use serde_json::Value;

pub fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// A 2^3 study small enough to run in a test, with a check.
pub const TINY: &str = r#"
name = "tiny"
description = "three tolerances, a few trials"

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
positions = 48
samples = 64
seed = 7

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
name = "Rp"
parameter = "platform_radius"
low = 0.015
high = 0.15

[[check]]
response = "et"
statistic = "p95"
max_um = 300.0
"#;

pub fn write_tiny(dir: &Path) -> PathBuf {
    let path = dir.join("tiny.toml");
    std::fs::write(&path, TINY).unwrap();
    path
}

/// `report` with `args`, expecting success.
pub fn report_ok(args: &[&str]) -> Output {
    let out = deltatol().arg("report").args(args).output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    out
}

pub fn json_of(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// The `data-NAME` of every element matching `selector` in `svg`.
pub fn data_of<'a>(doc: &'a Html, selector: &str) -> Vec<scraper::ElementRef<'a>> {
    let s = Selector::parse(selector).unwrap();
    doc.select(&s).collect()
}

pub fn attr(e: &scraper::ElementRef, name: &str) -> String {
    e.value().attr(name).unwrap_or_default().to_string()
}

pub fn same(a: f64, b: f64, what: &str) {
    assert!(
        a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs()),
        "{what}: figure {a} vs JSON {b}"
    );
}

/// Every figure file of `dir`, by name.
pub fn svgs(dir: &Path) -> BTreeMap<String, String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect()
}
