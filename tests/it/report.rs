//! `deltatol report`: the HTML page parses as HTML, every figure as XML,
//! the numbers in the figures are the JSON report's, a small study's SVGs
//! are as snapshotted, the report of merged shards is the run's, and bad
//! input is refused naming the file with nothing left behind.

use std::path::Path;

use deltatol::report::html::svg::text_width;
use scraper::Html;
use serde_json::Value;

use crate::support::report as support;
use support::*;

#[test]
fn the_page_is_valid_html_its_figures_are_xml_and_their_numbers_are_the_jsons() {
    let dir = tempfile::tempdir().unwrap();
    let preset = write_tiny(dir.path());
    let figures = dir.path().join("svg");
    std::fs::create_dir(&figures).unwrap();
    let html_path = dir.path().join("tiny.html");
    let json_path = dir.path().join("tiny.json");
    report_ok(&[
        preset.to_str().unwrap(),
        "--html",
        html_path.to_str().unwrap(),
        "--svg",
        figures.to_str().unwrap(),
        "--config",
        "a",
        "--threads",
        "2",
        "-q",
    ]);
    let out = deltatol()
        .arg("run")
        .arg(&preset)
        .args(["-q", "--threads", "2", "--json"])
        .arg(&json_path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let page = std::fs::read_to_string(&html_path).unwrap();
    let doc = Html::parse_document(&page);
    assert!(doc.errors.is_empty(), "HTML parse errors: {:?}", doc.errors);
    assert!(
        !page.contains("http://") || !page.contains("src=\"http"),
        "no network"
    );
    assert!(
        !page.contains("<link") && !page.contains("<img"),
        "self-contained"
    );
    // every figure is a well-formed SVG file, and the page holds it inline
    let files = svgs(&figures);
    for name in [
        "et-pareto.svg",
        "et-half-normal.svg",
        "et-main-effects.svg",
        "et-histogram.svg",
        "workspace-map.svg",
    ] {
        assert!(
            files.contains_key(name),
            "{name} missing: {:?}",
            files.keys()
        );
    }
    for (name, svg) in &files {
        roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(page.contains(svg.as_str()), "{name} is not inline");
    }
    assert_eq!(data_of(&doc, "figure svg").len(), files.len());

    let json = json_of(&json_path);
    let analysis = &json["analysis"]["et"];
    // the Pareto chart's bars are the JSON's, in order
    let pareto = Html::parse_fragment(&files["et-pareto.svg"]);
    let bars = data_of(&pareto, "rect[data-term]");
    let expected = analysis["pareto"]["bars"].as_array().unwrap();
    assert_eq!(bars.len(), expected.len());
    for (b, e) in bars.iter().zip(expected) {
        assert_eq!(attr(b, "data-term"), e["term"].as_str().unwrap());
        same(
            attr(b, "data-value").parse().unwrap(),
            num(&e["value"]),
            "pareto bar",
        );
        assert_eq!(
            attr(b, "data-significant"),
            e["significant"].as_bool().unwrap().to_string()
        );
    }
    let reference = data_of(&pareto, "line[data-reference]");
    same(
        attr(&reference[0], "data-reference").parse().unwrap(),
        num(&analysis["pareto"]["reference"]),
        "reference line",
    );
    // the half-normal plot's points are |effect| of every non-zero effect
    let half = Html::parse_fragment(&files["et-half-normal.svg"]);
    let points = data_of(&half, "circle[data-term]");
    let effects = analysis["effects"].as_array().unwrap();
    assert_eq!(points.len(), effects.len());
    for p in &points {
        let term = attr(p, "data-term");
        let e = effects.iter().find(|e| e["term"] == term.as_str()).unwrap();
        same(
            attr(p, "data-effect").parse().unwrap(),
            num(&e["effect"]).abs(),
            "half-normal point",
        );
    }
    // main effects: the level means and the effects' u
    let mains = Html::parse_fragment(&files["et-main-effects.svg"]);
    for m in analysis["main_effects"].as_array().unwrap() {
        let factor = m["factor"].as_str().unwrap();
        let u = effects.iter().find(|e| e["term"] == factor).unwrap()["u"].clone();
        for (level, key) in [("-1", "low_mean"), ("1", "high_mean")] {
            let sel = format!("circle[data-factor=\"{factor}\"][data-level=\"{level}\"]");
            let p = &data_of(&mains, &sel)[0];
            same(attr(p, "data-value").parse().unwrap(), num(&m[key]), key);
            same(attr(p, "data-u").parse().unwrap(), num(&u) / 2.0, "u/2");
        }
    }
    // the checks' rows
    let rows = data_of(&doc, "tr[data-limit]");
    let checks = json["checks"].as_array().unwrap();
    assert_eq!(rows.len(), checks.len());
    for (r, c) in rows.iter().zip(checks) {
        same(
            attr(r, "data-value").parse().unwrap(),
            num(&c["value"]),
            "check",
        );
        same(attr(r, "data-u").parse().unwrap(), num(&c["u"]), "check u");
    }
    // the histograms: worst, best and the one asked for, with their p95
    let hist = Html::parse_fragment(&files["et-histogram.svg"]);
    let paths = data_of(&hist, "path[data-config]");
    let labels: Vec<String> = paths.iter().map(|p| attr(p, "data-config")).collect();
    assert!(labels.contains(&"a".to_string()), "{labels:?}");
    assert!(labels.len() >= 2, "{labels:?}");
    let configs = json["configs"].as_array().unwrap();
    for p in &paths {
        let c = configs
            .iter()
            .find(|c| c["label"] == attr(p, "data-config").as_str())
            .unwrap();
        same(
            attr(p, "data-p95").parse().unwrap(),
            num(&c["stats"]["et"]["p95"]),
            "p95",
        );
        same(
            attr(p, "data-n").parse().unwrap(),
            num(&c["stats"]["et"]["n"]),
            "n",
        );
    }
    // the map: of the worst configuration by the check (et p95), whose
    // top-view cells hold all its trials
    let worst = checks[0]["config"].as_str().unwrap();
    assert!(page.contains(&format!("for configuration {worst} (the worst by et p95)")));
    let map = Html::parse_fragment(&files["workspace-map.svg"]);
    let n: f64 = data_of(&map, "path[data-view=\"top\"]")
        .iter()
        .map(|p| attr(p, "data-n").parse::<f64>().unwrap())
        .sum();
    let c = configs.iter().find(|c| c["label"] == worst).unwrap();
    same(n, num(&c["stats"]["et"]["n"]), "map trials");
    // the manifest: this version and the preset's hash, as the JSON says
    assert!(page.contains(json["preset_sha256"].as_str().unwrap()));
    assert!(page.contains(&format!("<td>{}</td>", env!("CARGO_PKG_VERSION"))));
    assert!(page.contains("<strong>finished</strong>"));
}

/// The figures' text boxes, estimated as the writer estimates them.
fn text_boxes(svg: &str) -> Vec<(f64, f64, f64, f64, String)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text") && n.attribute("transform").is_none())
        .map(|n| {
            let x: f64 = n.attribute("x").unwrap().parse().unwrap();
            let y: f64 = n.attribute("y").unwrap().parse().unwrap();
            let size: f64 = n
                .attribute("font-size")
                .map_or(11.0, |s| s.parse().unwrap());
            let t = n.text().unwrap_or_default().to_string();
            let w = text_width(&t, size)
                * if n.attribute("font-weight").is_some() {
                    1.1
                } else {
                    1.0
                };
            let x0 = match n.attribute("text-anchor") {
                Some("middle") => x - w / 2.0,
                Some("end") => x - w,
                _ => x,
            };
            (x0, x0 + w, y - size * 0.8, y + size * 0.2, t)
        })
        .collect()
}

fn assert_no_overlap(name: &str, svg: &str) {
    let boxes = text_boxes(svg);
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[..i] {
            let overlap = a.0 < b.1 - 0.5 && b.0 < a.1 - 0.5 && a.2 < b.3 - 0.5 && b.2 < a.3 - 0.5;
            assert!(!overlap, "{name}: labels {:?} and {:?} overlap", a.4, b.4);
        }
    }
}

#[test]
fn a_twelve_factor_design_shows_its_largest_terms_without_overlapping_labels() {
    let dir = tempfile::tempdir().unwrap();
    let mut preset = TINY
        .replace("positions = 48", "positions = 16")
        .replace("samples = 64", "samples = 2");
    let mut factors = String::new();
    for (name, param) in [
        ("l2", "link_length[2]"),
        ("l3", "link_length[3]"),
        ("a1", "rail_angle[1]"),
        ("a2", "rail_angle[2]"),
        ("a3", "rail_angle[3]"),
        ("q1", "slider_encoder[1]"),
        ("q2", "slider_encoder[2]"),
        ("q3", "slider_encoder[3]"),
        ("h_with_a_long_name", "wrist_offset"),
    ] {
        factors.push_str(&format!(
            "\n[[factor]]\nname = \"{name}\"\nparameter = \"{param}\"\nlow = 0.005\nhigh = 0.05\n"
        ));
    }
    preset = preset.replace("[[check]]", &format!("{factors}\n[[check]]"));
    let path = dir.path().join("twelve.toml");
    std::fs::write(&path, preset).unwrap();
    let figures = dir.path().join("svg");
    std::fs::create_dir(&figures).unwrap();
    let html = dir.path().join("twelve.html");
    report_ok(&[
        path.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
        "--svg",
        figures.to_str().unwrap(),
        "--response",
        "et",
        "--response",
        "ez",
        "-q",
    ]);
    let page = std::fs::read_to_string(&html).unwrap();
    let errors = Html::parse_document(&page).errors;
    assert!(errors.is_empty(), "HTML parse errors: {errors:?}");
    assert!(page.contains("4096 configurations"));
    // the Pareto chart: the 30 largest of the model's terms, said so
    let files = svgs(&figures);
    let pareto = Html::parse_fragment(&files["et-pareto.svg"]);
    assert_eq!(data_of(&pareto, "rect[data-term]").len(), 30);
    assert!(page.contains("The 30 largest are shown;"), "caption");
    for (name, svg) in &files {
        roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_no_overlap(name, svg);
    }
}

#[test]
fn a_small_studys_figures_are_as_snapshotted() {
    let dir = tempfile::tempdir().unwrap();
    let preset = write_tiny(dir.path());
    let figures = dir.path().join("svg");
    std::fs::create_dir(&figures).unwrap();
    report_ok(&[
        preset.to_str().unwrap(),
        "--html",
        dir.path().join("t.html").to_str().unwrap(),
        "--svg",
        figures.to_str().unwrap(),
        "--response",
        "et",
        "-q",
    ]);
    let files = svgs(&figures);
    assert!(files.len() >= 5, "{:?}", files.keys());
    for (name, svg) in files {
        assert_no_overlap(&name, &svg);
        // one element per line, so a change reads as a diff
        let lines = svg.replace("><", ">\n<");
        insta::assert_snapshot!(name.trim_end_matches(".svg").replace('-', "_"), lines);
    }
}

#[test]
fn the_report_of_merged_shards_is_the_report_of_the_run_and_any_thread_count_gives_the_same_page() {
    let dir = tempfile::tempdir().unwrap();
    let preset = write_tiny(dir.path());
    let p = preset.to_str().unwrap();
    let single = dir.path().join("single.html");
    report_ok(&[
        p,
        "--html",
        single.to_str().unwrap(),
        "--threads",
        "2",
        "-q",
    ]);
    let mut states = Vec::new();
    for i in 0..3 {
        let state = dir.path().join(format!("s{i}.state"));
        let out = deltatol()
            .args([
                "run",
                p,
                "-q",
                "--threads",
                "2",
                "--shard",
                &format!("{i}/3"),
                "--state",
            ])
            .arg(&state)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", text(&out));
        states.push(state);
    }
    let merged = dir.path().join("merged.html");
    let mut args: Vec<&str> = states.iter().rev().map(|s| s.to_str().unwrap()).collect();
    args.extend(["--html", merged.to_str().unwrap(), "--threads", "2", "-q"]);
    report_ok(&args);
    let a = std::fs::read_to_string(&single).unwrap();
    let b = std::fs::read_to_string(&merged).unwrap();
    assert!(a == b, "the merged report differs from the run's");
    // two of the three: refused, unless --partial, which says so
    let two = [states[0].to_str().unwrap(), states[2].to_str().unwrap()];
    let partial = dir.path().join("partial.html");
    let out = deltatol()
        .arg("report")
        .args(two)
        .arg("--html")
        .arg(&partial)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(!partial.exists());
    report_ok(&[
        two[0],
        two[1],
        "--partial",
        "--html",
        partial.to_str().unwrap(),
        "-q",
    ]);
    let page = std::fs::read_to_string(&partial).unwrap();
    assert!(
        page.contains("<strong>partial</strong>: shards 1 missing"),
        "manifest"
    );
    assert!(page.contains("The merge is partial"), "map note");
    // one thread: the same page but for the manifest's thread count
    let one = dir.path().join("one.html");
    report_ok(&[p, "--html", one.to_str().unwrap(), "--threads", "1", "-q"]);
    let c = std::fs::read_to_string(&one).unwrap();
    let threads = |s: &str, n: u32| s.replace(&format!("<th>threads</th><td>{n}</td>"), "");
    assert_eq!(threads(&a, 2), threads(&c, 1));
}

#[test]
fn a_json_report_draws_the_same_effects_and_says_how_to_get_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let preset = write_tiny(dir.path());
    let json = dir.path().join("r.json");
    let out = deltatol()
        .arg("run")
        .arg(&preset)
        .args(["-q", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let (from_run, from_json) = (dir.path().join("run"), dir.path().join("json"));
    for d in [&from_run, &from_json] {
        std::fs::create_dir(d).unwrap();
    }
    let html = dir.path().join("j.html");
    report_ok(&[
        preset.to_str().unwrap(),
        "--html",
        dir.path().join("r.html").to_str().unwrap(),
        "--svg",
        from_run.to_str().unwrap(),
        "-q",
    ]);
    report_ok(&[
        json.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
        "--svg",
        from_json.to_str().unwrap(),
        "-q",
    ]);
    let (a, b) = (svgs(&from_run), svgs(&from_json));
    for (name, svg) in &b {
        assert_eq!(Some(svg), a.get(name), "{name} differs from the run's");
    }
    assert!(b.contains_key("et-pareto.svg") && !b.contains_key("workspace-map.svg"));
    let page = std::fs::read_to_string(&html).unwrap();
    let errors = Html::parse_document(&page).errors;
    assert!(errors.is_empty(), "HTML parse errors: {errors:?}");
    assert!(page.contains("A JSON report holds no map."), "map note");
    assert!(page.contains("deltatol map"), "how to make the map");
    assert!(
        page.contains("a JSON report does not hold"),
        "histogram note"
    );
}

/// `report` with `args` in `dir`: exit 2, `needles` in the message, and no
/// file left in `dir` but `keep`.
fn refused(dir: &Path, args: &[&str], needles: &[&str], keep: &[&str]) {
    let out = deltatol().arg("report").args(args).output().unwrap();
    let msg = text(&out);
    assert_eq!(out.status.code(), Some(2), "{msg}");
    for n in needles {
        assert!(msg.contains(n), "{n:?} not in {msg}");
    }
    let left: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?} ({msg})");
}

#[test]
fn bad_input_exits_2_naming_the_file_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = write_tiny(d);
    let json = d.join("r.json");
    let out = deltatol()
        .arg("run")
        .arg(&preset)
        .args(["-q", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success());
    let html = d.join("out.html");
    let h = html.to_str().unwrap();
    let keep = [
        "tiny.toml",
        "r.json",
        "old.json",
        "notes.txt",
        "blob.bin",
        "map.json",
        "figs",
    ];
    // a JSON report of another version, and of one before versions were written
    let mut v = json_of(&json);
    v["deltatol"] = Value::from("0.0.1");
    let old = d.join("old.json");
    std::fs::write(&old, serde_json::to_string(&v).unwrap()).unwrap();
    refused(
        d,
        &[old.to_str().unwrap(), "--html", h],
        &["old.json", "deltatol 0.0.1"],
        &keep,
    );
    v.as_object_mut().unwrap().remove("deltatol");
    std::fs::write(&old, serde_json::to_string(&v).unwrap()).unwrap();
    refused(
        d,
        &[old.to_str().unwrap(), "--html", h],
        &["old.json", "earlier deltatol"],
        &keep,
    );
    // another kind of JSON
    let map = d.join("map.json");
    std::fs::write(&map, r#"{"grid": {}, "cells": []}"#).unwrap();
    refused(
        d,
        &[map.to_str().unwrap(), "--html", h],
        &["map.json", "deltatol map"],
        &keep,
    );
    // an input that is none of the three kinds
    let notes = d.join("notes.txt");
    std::fs::write(&notes, "these are = not [ a preset\n").unwrap();
    refused(
        d,
        &[notes.to_str().unwrap(), "--html", h],
        &["notes.txt", "not a preset"],
        &keep,
    );
    let blob = d.join("blob.bin");
    std::fs::write(&blob, [0x89u8, b'P', b'N', b'G', 0, 0xff, 0xfe]).unwrap();
    refused(
        d,
        &[blob.to_str().unwrap(), "--html", h],
        &["blob.bin", "not UTF-8"],
        &keep,
    );
    refused(
        d,
        &["no-such-preset", "--html", h],
        &["no-such-preset"],
        &keep,
    );
    // several inputs that are not all state files
    refused(
        d,
        &[
            preset.to_str().unwrap(),
            json.to_str().unwrap(),
            "--html",
            h,
        ],
        &["tiny.toml", "not a state file"],
        &keep,
    );
    // output directories that do not exist
    let missing = d.join("missing").join("out.html");
    refused(
        d,
        &[
            preset.to_str().unwrap(),
            "--html",
            missing.to_str().unwrap(),
        ],
        &["missing", "does not exist"],
        &keep,
    );
    let no_dir = d.join("figures");
    refused(
        d,
        &[
            preset.to_str().unwrap(),
            "--html",
            h,
            "--svg",
            no_dir.to_str().unwrap(),
        ],
        &["--svg", "figures", "does not exist"],
        &keep,
    );
    // the page and a figure may not be one file
    let figs = d.join("figs");
    std::fs::create_dir(&figs).unwrap();
    let clash = figs.join("et-pareto.svg");
    refused(
        d,
        &[
            preset.to_str().unwrap(),
            "--html",
            clash.to_str().unwrap(),
            "--svg",
            figs.to_str().unwrap(),
        ],
        &["--html and --svg both name", "et-pareto.svg"],
        &keep,
    );
    assert_eq!(
        std::fs::read_dir(&figs).unwrap().count(),
        0,
        "a figure was written"
    );
    // the report may not replace its input
    refused(
        d,
        &[json.to_str().unwrap(), "--html", json.to_str().unwrap()],
        &["r.json", "input"],
        &keep,
    );
    // flags that need the preset, given a JSON report; unknown labels
    refused(
        d,
        &[json.to_str().unwrap(), "--html", h, "--allocation"],
        &["--allocation", "r.json"],
        &keep,
    );
    refused(
        d,
        &[preset.to_str().unwrap(), "--html", h, "--config", "xyz"],
        &["--config xyz", "no such configuration"],
        &keep,
    );
    refused(
        d,
        &[
            preset.to_str().unwrap(),
            "--html",
            h,
            "--response",
            "wrist_roll",
        ],
        &["--response wrist_roll", "not simulated"],
        &keep,
    );
}
