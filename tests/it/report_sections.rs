//! `deltatol report`'s sections beyond the effects: a calibrated study's
//! figures and `--allocation`'s, their numbers against the JSON reports.

use scraper::Html;

use crate::support::report as support;
use support::*;

#[test]
fn the_allocation_is_drawn_with_its_contributions_and_cost() {
    let dir = tempfile::tempdir().unwrap();
    let costs = TINY
        .replace(
            "high = 0.1\n",
            "high = 0.1\ncost = { a = 1.0, b = 0.05, k = 1.0 }\n",
        )
        .replace(
            "high = 0.2\n",
            "high = 0.2\ncost = { a = 1.0, b = 0.05, k = 1.0 }\n",
        )
        .replace(
            "high = 0.15\n",
            "high = 0.15\ncost = { a = 1.0, b = 0.05, k = 1.0 }\n",
        )
        .replace("max_um = 300.0", "max_um = 150.0");
    let preset = dir.path().join("costs.toml");
    std::fs::write(&preset, costs).unwrap();
    let figures = dir.path().join("svg");
    std::fs::create_dir(&figures).unwrap();
    let html = dir.path().join("a.html");
    let answer = dir.path().join("a.json");
    report_ok(&[
        preset.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
        "--svg",
        figures.to_str().unwrap(),
        "--allocation",
        "--response",
        "et",
        "-q",
    ]);
    let out = deltatol()
        .arg("optimize")
        .arg(&preset)
        .args(["-q", "--json"])
        .arg(&answer)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let a = json_of(&answer);
    let files = svgs(&figures);
    let bars = Html::parse_fragment(&files["allocation-c1.svg"]);
    for f in a["factors"].as_array().unwrap() {
        let name = f["name"].as_str().unwrap();
        let bar = &data_of(&bars, &format!("rect[data-factor=\"{name}\"]"))[0];
        same(
            attr(bar, "data-percent").parse().unwrap(),
            num(&f["contributions"][0]),
            "contribution",
        );
    }
    let cost = Html::parse_fragment(&files["allocation-cost.svg"]);
    let total = &data_of(&cost, "rect[data-bar=\"allocation\"]")[0];
    same(
        attr(total, "data-cost").parse().unwrap(),
        num(&a["total_cost"]),
        "cost",
    );
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("Tolerance allocation"));
    let errors = Html::parse_document(&page).errors;
    assert!(errors.is_empty(), "HTML parse errors: {errors:?}");
}

#[test]
fn a_calibrated_studys_scatter_and_fits_are_the_jsons() {
    let dir = tempfile::tempdir().unwrap();
    let calibrated = TINY
        .replace("positions = 48", "positions = 12")
        .replace("samples = 64", "samples = 40")
        + "\n[calibration]\nmethod = \"standard6\"\n";
    let preset = dir.path().join("cal.toml");
    std::fs::write(&preset, calibrated).unwrap();
    let figures = dir.path().join("svg");
    std::fs::create_dir(&figures).unwrap();
    let (html, json) = (dir.path().join("c.html"), dir.path().join("c.json"));
    report_ok(&[
        preset.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
        "--svg",
        figures.to_str().unwrap(),
        "-q",
    ]);
    let out = deltatol()
        .arg("run")
        .arg(&preset)
        .args(["-q", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let j = json_of(&json);
    let configs = j["configs"].as_array().unwrap();
    let files = svgs(&figures);
    let scatter = Html::parse_fragment(&files["et-calibrated-scatter.svg"]);
    let points = data_of(&scatter, "circle[data-config]");
    assert_eq!(points.len(), configs.len());
    for p in &points {
        let c = configs
            .iter()
            .find(|c| c["label"] == attr(p, "data-config").as_str())
            .unwrap();
        same(
            attr(p, "data-calibrated").parse().unwrap(),
            num(&c["stats"]["et"]["p95"]),
            "calibrated",
        );
        same(
            attr(p, "data-uncalibrated").parse().unwrap(),
            num(&c["uncalibrated"]["et"]["p95"]),
            "uncalibrated",
        );
    }
    let fit = Html::parse_fragment(&files["calibration-fit.svg"]);
    let bars = data_of(&fit, "rect[data-parameter]");
    assert!(!bars.is_empty());
    for b in &bars {
        let c = configs
            .iter()
            .find(|c| c["label"] == attr(b, "data-config").as_str())
            .unwrap();
        let p = c["calibration"]["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["parameter"] == attr(b, "data-parameter").as_str())
            .unwrap();
        for key in ["mean", "std", "min", "max"] {
            same(
                attr(b, &format!("data-{key}")).parse().unwrap(),
                num(&p[key]),
                key,
            );
        }
    }
    // calibrated and uncalibrated histograms of the same robots
    let hist = Html::parse_fragment(&files["et-calibrated-histogram.svg"]);
    let paths = data_of(&hist, "path[data-config]");
    assert_eq!(paths.len(), 2);
    let worst = j["checks"][0]["config"].as_str().unwrap();
    let c = configs.iter().find(|c| c["label"] == worst).unwrap();
    same(
        attr(&paths[0], "data-p95").parse().unwrap(),
        num(&c["stats"]["et"]["p95"]),
        "cal p95",
    );
    same(
        attr(&paths[1], "data-p95").parse().unwrap(),
        num(&c["uncalibrated"]["et"]["p95"]),
        "uncal p95",
    );
    let page = std::fs::read_to_string(&html).unwrap();
    let errors = Html::parse_document(&page).errors;
    assert!(errors.is_empty(), "HTML parse errors: {errors:?}");
}
