//! Fractional designs in a study (issue 11): the `[design]` table, the
//! `chains` preset, refusals by key, and a fraction against the full design.

use assert_cmd::Command;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

fn embedded(name: &str) -> String {
    deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| t.to_string())
        .unwrap()
}

/// The JSON report of `text` run as a preset (exit 0 or 1).
fn report(text: &str) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("study.toml");
    std::fs::write(&path, text).unwrap();
    let out = deltatol()
        .args(["run", path.to_str().unwrap(), "--json", "-"])
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `text` must be refused with exit 2, naming `key`, with `needle`.
fn refused(text: &str, key: &str, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out = deltatol()
        .args(["run", path.to_str().unwrap(), "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.toml:"), "no location: {err}");
    assert!(err.contains(key), "no key {key}: {err}");
    assert!(err.contains(needle), "no `{needle}`: {err}");
}

fn small(text: &str) -> String {
    text.replace("positions = 100", "positions = 12")
        .replace("samples = 1000", "samples = 300")
}

fn main_effects(report: &Value, response: &str) -> Vec<(String, f64)> {
    report["analysis"][response]["main_effects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["factor"].as_str().unwrap().to_string(),
                m["effect"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn a_half_fraction_of_thesis_gives_the_main_effects_of_the_full_design() {
    let full = small(&embedded("thesis"));
    let half = format!("{full}\n[design]\nruns = 32\n");
    let (full, half) = (report(&full), report(&half));
    assert_eq!(full["configs"].as_array().unwrap().len(), 64);
    assert_eq!(half["configs"].as_array().unwrap().len(), 32);
    assert_eq!(half["design"]["fraction"], "2^(6-1)");
    assert_eq!(half["design"]["resolution"], 6);
    // with common random numbers run r of the half is the configuration of
    // the full design with the same levels, to the bit, so each main effect
    // of the half is the full design's main effect plus its alias, the
    // five-factor interaction of the other factors (I = l1*l2*l3*Rp*s*h)
    let effect = |r: &Value, response: &str, term: &str| -> f64 {
        r["analysis"][response]["effects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["term"] == term)
            .unwrap_or_else(|| panic!("no term {term}"))["effect"]
            .as_f64()
            .unwrap()
    };
    let names = ["l1", "l2", "l3", "Rp", "s", "h"];
    for response in ["et", "ez", "ex", "roll", "shift"] {
        let largest = main_effects(&full, response)
            .iter()
            .fold(0.0f64, |m, (_, e)| m.max(e.abs()));
        for ((name, f), (name_h, h)) in main_effects(&full, response)
            .iter()
            .zip(main_effects(&half, response))
        {
            assert_eq!(name, &name_h);
            let others: Vec<&str> = names.iter().copied().filter(|n| n != name).collect();
            let alias = effect(&full, response, &others.join("*"));
            assert!(
                (f + alias - h).abs() <= 1e-9 * largest,
                "{response} {name}: full {f} + alias {alias} vs half {h}"
            );
            // and the aliases are small: within 1 % of the largest effect,
            // except for the generated factor h on a platform response, whose
            // own effect is structurally 0 (the wrist offset cannot move the
            // platform): its estimate is all alias, the five-factor
            // interaction of the other factors (9.4 % of the largest effect
            // for et at the preset's size; see the issue note)
            if *f != 0.0 || *name != "h" {
                assert!(
                    (f - h).abs() <= 0.01 * largest,
                    "{response} {name}: full {f}, half {h}, largest {largest}"
                );
            }
        }
    }
    // each estimate names its aliases up to order 3: in resolution VI the
    // main effects and two-factor interactions have none that short, the
    // three-factor interactions are aliased in pairs
    let effects = half["analysis"]["et"]["effects"].as_array().unwrap();
    assert_eq!(effects.len(), 31);
    let l1 = effects.iter().find(|e| e["term"] == "l1").unwrap();
    assert!(l1.get("aliases").is_none(), "{l1}");
    let three = effects.iter().find(|e| e["term"] == "l1*l2*l3").unwrap();
    assert_eq!(three["aliases"], serde_json::json!(["Rp*s*h"]));
    assert!(effects.iter().all(|e| e["term"] != "Rp*s*h"));
}

#[test]
fn the_chains_preset_screens_eighteen_parts_in_64_runs() {
    let r = report(&small(&embedded("chains")));
    assert_eq!(r["factors"].as_array().unwrap().len(), 18);
    assert_eq!(r["configs"].as_array().unwrap().len(), 64);
    assert_eq!(r["design"]["resolution"], 4);
    assert_eq!(r["infeasible"], 0);
    // a term aliased with a lower-order one is never reported separately
    let effects = r["analysis"]["et"]["effects"].as_array().unwrap();
    assert_eq!(effects.len(), 63);
    let terms: Vec<&str> = effects
        .iter()
        .map(|e| e["term"].as_str().unwrap())
        .collect();
    for (i, t) in terms.iter().enumerate() {
        assert!(!terms[..i].contains(t), "{t} twice");
    }
    // resolution IV: no main effect is aliased with a two-factor interaction
    for e in effects.iter().filter(|e| e["order"] == 1) {
        let aliases = e["aliases"].as_array().unwrap();
        assert!(
            aliases
                .iter()
                .all(|a| a.as_str().unwrap().matches('*').count() >= 2),
            "{e}"
        );
    }
    assert_eq!(effects.iter().filter(|e| e["order"] == 1).count(), 18);
}

#[test]
fn bad_designs_are_refused_by_key() {
    let thesis = small(&embedded("thesis"));
    refused(
        &format!("{thesis}\n[design]\ngenerators = [\"h = l1*l2*x\"]\n"),
        "design.generators",
        "unknown factor \"x\"",
    );
    refused(
        &format!("{thesis}\n[design]\ngenerators = [\"h = l1\"]\n"),
        "design.generators",
        "identical",
    );
    refused(
        &format!("{thesis}\n[design]\nruns = 4\n"),
        "design.runs",
        "at least",
    );
    refused(
        &format!("{thesis}\n[design]\nruns = 32\nresolution = 4\n"),
        "design.resolution",
        "not several",
    );
    refused(&format!("{thesis}\n[design]\nrun = 32\n"), "design", "run");
}

#[test]
fn a_fraction_lifts_the_twelve_factor_limit() {
    let thesis = small(&embedded("thesis"));
    let mut text = thesis.clone();
    for i in 0..7 {
        text.push_str(&format!(
            "\n[[factor]]\nname = \"x{i}\"\nparameter = \"slider_encoder[{}]\"\nlow = 0.001\nhigh = 0.002\n",
            i % 3 + 1
        ));
    }
    // 13 factors, and two of them name one encoder: with a design, the
    // conflict is found, not the factor count
    refused(
        &format!("{text}\n[design]\nresolution = 4\n"),
        "parameter",
        "already varied",
    );
    let mut ok = thesis;
    for (i, p) in [
        "slider_encoder[1]",
        "slider_encoder[2]",
        "slider_encoder[3]",
    ]
    .iter()
    .enumerate()
    {
        ok.push_str(&format!(
            "\n[[factor]]\nname = \"q{i}\"\nparameter = \"{p}\"\nlow = 0.001\nhigh = 0.002\n"
        ));
    }
    for (i, p) in [
        "rail_angle[1]",
        "rail_angle[2]",
        "rail_angle[3]",
        "wrist_encoder[1]",
    ]
    .iter()
    .enumerate()
    {
        ok.push_str(&format!(
            "\n[[factor]]\nname = \"w{i}\"\nparameter = \"{p}\"\nlow = 0.001\nhigh = 0.002\n"
        ));
    }
    refused(&ok, "factor", "at most 12 factors in a full design");
    let r = report(&format!("{ok}\n[design]\nresolution = 4\n"));
    assert_eq!(r["factors"].as_array().unwrap().len(), 13);
    assert_eq!(r["configs"].as_array().unwrap().len(), 32);
}
