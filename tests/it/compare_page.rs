//! `deltatol compare … --html F`: the comparison as one page, its
//! figures' numbers those of the JSON, written with the other outputs as
//! one set.

use crate::support::compare as support;

use scraper::{Html, Selector};
use serde_json::Value;
use support::{deltatol, small, write};

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// The same number, as the page writes it at full precision.
fn same(page: f64, json: f64, what: &str) {
    assert!(
        page == json || (page.is_nan() && json.is_nan()),
        "{what}: page {page}, JSON {json}"
    );
}

fn attr(e: &scraper::ElementRef, name: &str) -> f64 {
    e.value()
        .attr(name)
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

#[test]
fn the_page_draws_the_json_differences_histograms_and_map() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(
        dir.path(),
        "s.toml",
        &small("", 1)
            .replace("positions = 64", "positions = 800")
            .replace("samples = 48", "samples = 8"),
    );
    let (html, json) = (dir.path().join("c.html"), dir.path().join("c.json"));
    let out = deltatol()
        .args(["compare", &p, &p, "--config", "(1)", "--config", "a"])
        .args(["--map", "--rings", "2", "--sectors", "3", "--layers", "2"])
        .arg("--html")
        .arg(&html)
        .arg("--json")
        .arg(&json)
        .args(["--threads", "2", "-q"])
        .output()
        .expect("run deltatol");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&std::fs::read(&json).expect("JSON")).expect("JSON");
    let page = std::fs::read_to_string(&html).expect("the page");
    let doc = Html::parse_document(&page);
    for f in doc.select(&Selector::parse("figure svg").unwrap()) {
        roxmltree::Document::parse(&f.html()).expect("each figure is XML");
    }
    for tag in ["<img", "<link", "src=\"http", "href=\"http"] {
        assert!(!page.contains(tag), "self-contained: no {tag}");
    }

    // one bar per response and statistic, its Δ and u those of the JSON
    let deltas = v["views"][0]["deltas"].as_array().expect("deltas");
    let bars: Vec<_> = doc
        .select(&Selector::parse("figure[id^=fig-delta-] rect[data-delta]").unwrap())
        .collect();
    assert_eq!(bars.len(), deltas.len());
    for d in deltas {
        let (r, s) = (
            d["response"].as_str().unwrap(),
            d["statistic"].as_str().unwrap(),
        );
        let fig = Selector::parse(&format!(
            "figure#fig-delta-as-built-{r} rect[data-statistic=\"{s}\"]"
        ))
        .unwrap();
        let bar = doc.select(&fig).next().unwrap_or_else(|| panic!("{r} {s}"));
        same(
            attr(&bar, "data-delta"),
            num(&d["delta"]),
            &format!("{r} {s} Δ"),
        );
        same(
            attr(&bar, "data-u"),
            num(&d["u_delta"]),
            &format!("{r} {s} u"),
        );
        // beyond 2u reads as the JSON says
        let dark = bar.value().attr("fill") == Some("#0072b2");
        assert_eq!(dark, d["significant"] == true, "{r} {s}");
    }

    // two histograms per response, of the sides' trials
    let responses = v["views"][0]["deltas"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["statistic"] == "p95")
        .count();
    let hist = Selector::parse("figure[id$=-histograms] path[data-n]").unwrap();
    let paths: Vec<_> = doc.select(&hist).collect();
    assert_eq!(paths.len(), 2 * responses);
    for p in &paths {
        same(
            attr(p, "data-n"),
            num(&v["a"]["samples"]),
            "trials of a side",
        );
    }

    // the map: every cell, with the JSON's Δ; et by default
    assert_eq!(v["map"]["response"], "et");
    let cells = v["map"]["cells"].as_array().expect("cells");
    let drawn: Vec<_> = doc
        .select(&Selector::parse("figure#fig-delta-map path[data-delta]").unwrap())
        .collect();
    assert_eq!(drawn.len(), cells.len());
    for c in cells {
        let e = drawn
            .iter()
            .find(|e| {
                ["ring", "sector", "layer"]
                    .iter()
                    .all(|k| attr(e, &format!("data-{k}")) == num(&c[*k]))
            })
            .unwrap_or_else(|| panic!("cell {c} drawn"));
        same(attr(e, "data-delta"), num(&c["delta"]), "cell Δ");
        same(attr(e, "data-n"), num(&c["positions"]), "cell positions");
    }
    assert!(
        v["map"]["beyond_2u"].as_u64().unwrap() > 0,
        "a looser link shows"
    );
    let signed = doc
        .select(&Selector::parse("figure#fig-delta-map text").unwrap())
        .filter(|t| matches!(t.text().collect::<String>().as_str(), "+" | "−"))
        .count();
    assert_eq!(signed as u64, v["map"]["beyond_2u"].as_u64().unwrap());
}

#[test]
fn an_html_path_that_cannot_be_written_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = write(dir.path(), "s.toml", &small("", 1));
    let json = dir.path().join("c.json");
    let out = deltatol()
        .args(["compare", &p, &p, "--config", "(1)", "--config", "a"])
        .arg("--json")
        .arg(&json)
        .args(["--html", "/nonexistent-dir/c.html", "-q"])
        .output()
        .expect("run deltatol");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--html"), "{err}");
    assert!(!json.exists(), "no partial set");
}
