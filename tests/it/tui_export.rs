//! The exported TOML says what runs (issue 26, item 2): the slider encoder
//! set to 0.5 mm, then made a factor with levels 0.005/0.02, run, chosen,
//! exported: the file holds no `[encoders] slider` beside the factor's
//! tolerance, none of the source preset's comments (now false), and runs
//! to the numbers the explorer showed. `run` warns of a setting that a
//! factor overrides, naming the key.

use crate::support;

use std::sync::atomic::AtomicBool;
use std::sync::mpsc;

use crate::support::tui::{goto, press, until};
use assert_cmd::Command as Cmd;
use crossterm::event::KeyCode;
use deltatol::mc::Engine;
use deltatol::study::Param;
use deltatol::tui::app::{App, Pane, RunStatus};
use deltatol::tui::runtime::Runtime;
use deltatol::tui::setup_fields::Field;
use support::tui::{chars, ctrl, key};

/// How long a run of the thesis-sized study may take on a debug build.
const WITHIN: std::time::Duration = std::time::Duration::from_secs(120);

fn edit(app: &mut App, rt: &mut Runtime, field: Field, text: &str) {
    goto(app, field);
    let mut ev = vec![key(KeyCode::Enter), ctrl('u')];
    ev.extend(chars(text));
    ev.push(key(KeyCode::Enter));
    press(app, rt, ev);
    assert_eq!(
        deltatol::tui::setup_fields::text(&app.session.study, field),
        text
    );
}

/// The comments of `presets/thesis.toml` that are false of a configuration
/// with a slider encoder factor.
const FALSE_COMMENTS: [&str; 4] = [
    "Encoders are taken as exact",
    "# none",
    "2^6",
    "in every configuration",
];

#[test]
fn the_export_of_an_encoder_factor_holds_what_runs_and_its_comments_are_true() {
    let (mut study, origin) = deltatol::preset::load_source("thesis").unwrap();
    study.monte_carlo.positions = 4;
    study.monte_carlo.samples = 30;
    let (tx, rx) = mpsc::channel();
    let mut rt = Runtime::with_threads(tx, Some(2));
    let mut app = App::new(study, "thesis", true);
    app.session.origin = Some(origin);

    // slider 0.5 mm, `a` on its row, levels 0.005 / 0.02
    edit(&mut app, &mut rt, Field::EncoderSlider, "0.5");
    goto(&mut app, Field::EncoderSlider);
    press(&mut app, &mut rt, chars("a"));
    let j = app.session.study.factors.len() - 1;
    assert_eq!(
        app.session.study.factors[j].param,
        Param::SliderEncoder(None)
    );
    // the explorer says at once that the 0.5 no longer does anything
    let m = app.message.clone().unwrap().1;
    assert!(
        m.contains(
            "[encoders] slider = 0.5 has no effect: factor enc_slider varies slider_encoder"
        ),
        "{m}"
    );
    let setup = support::tui::pane_words(&support::tui::screen(&app, 100, 32), "Setup").join(" ");
    assert!(setup.contains("slider mm has no effect"), "{setup}");
    assert!(!setup.contains("hold elsewhere"), "{setup}");
    edit(&mut app, &mut rt, Field::FactorLow(j), "0.005");
    edit(&mut app, &mut rt, Field::FactorHigh(j), "0.02");
    assert_eq!(app.session.study.encoders.slider_mm, 0.5);

    press(&mut app, &mut rt, chars("r"));
    until(&mut app, &mut rt, &rx, WITHIN, |a| {
        a.session.run == RunStatus::Finished
    });
    let res = app.session.results.clone().unwrap();

    // the last configuration: every factor high, the encoder at 0.02
    app.view.focus = Pane::Configs;
    press(&mut app, &mut rt, vec![key(KeyCode::End)]);
    let chosen = app.view.configs.selected().unwrap();
    assert_eq!(chosen, 127);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chosen.toml");
    let mut ev = chars("ce");
    ev.push(ctrl('u'));
    ev.extend(chars(path.to_str().unwrap()));
    ev.push(key(KeyCode::Enter));
    press(&mut app, &mut rt, ev);
    until(&mut app, &mut rt, &rx, WITHIN, |a| {
        a.message
            .as_ref()
            .is_some_and(|(_, m)| m.contains("exported"))
    });

    let text = std::fs::read_to_string(&path).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    let encoders = doc.get("encoders").and_then(|e| e.as_table());
    assert!(
        encoders.is_none_or(|e| !e.contains_key("slider")),
        "no slider setting beside the encoder's tolerance:\n{text}"
    );
    assert_eq!(
        doc["tolerances"]["slider_encoder"]["half_width"].as_float(),
        Some(0.02),
        "{text}"
    );
    for false_comment in FALSE_COMMENTS {
        assert!(
            !text.contains(false_comment),
            "{false_comment:?} in\n{text}"
        );
    }
    // every comment is the generated header, before the first key
    let first_key = text
        .lines()
        .position(|l| !l.starts_with('#') && !l.trim().is_empty())
        .unwrap();
    assert!(
        text.lines().skip(first_key).all(|l| !l.contains('#')),
        "a comment below the header:\n{text}"
    );
    assert!(text.contains("Left out, as the tolerances set their quantity: [encoders] slider"));
    assert!(text.contains("enc_slider = ±0.02 mm (high)"), "{text}");
    let description = doc["description"].as_str().unwrap();
    assert!(
        description.starts_with("configuration abcdefg of the study \"thesis\""),
        "{description}"
    );

    // and it runs to the numbers the explorer showed
    let loaded = deltatol::preset::load(path.to_str().unwrap()).unwrap();
    assert!(loaded.factors.is_empty());
    let last = Engine::new(None)
        .unwrap()
        .run(&loaded, &AtomicBool::new(false), &mut |_| {})
        .unwrap();
    for (r, resp) in res.snapshot.table.responses.iter().enumerate() {
        let shown = res.digest.summary(chosen, r).unwrap();
        let again = last
            .table
            .summary(0, last.table.response_index(*resp).unwrap());
        assert_eq!(shown.n, again.n, "{resp}");
        assert_eq!(shown.mean.to_bits(), again.mean.to_bits(), "{resp}");
        assert_eq!(shown.std.to_bits(), again.std.to_bits(), "{resp}");
        assert_eq!(shown.p95.to_bits(), again.p95.to_bits(), "{resp}");
    }
}

/// `thesis` with `[encoders] slider = 0.5` and a seventh factor on the
/// slider encoders, small.
fn overridden_preset(dir: &std::path::Path) -> std::path::PathBuf {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "thesis")
        .map(|(_, t)| t.to_string())
        .unwrap()
        .replace("positions = 100", "positions = 2")
        .replace("samples = 1000", "samples = 10")
        .replace("slider = 0.0", "slider = 0.5")
        .replace(
            "[[check]]",
            "[[factor]]\nname = \"enc\"\nparameter = \"slider_encoder\"\nlow = 0.005\nhigh = 0.02\n\n[[check]]",
        );
    let path = dir.join("x.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn run_warns_of_a_setting_a_factor_overrides_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = overridden_preset(dir.path());
    let p = path.to_str().unwrap();
    let wanted = format!(
        "warning: {p}: [encoders] slider = 0.5 has no effect: factor enc varies slider_encoder \
         (levels 0.005, 0.02)"
    );
    let out = Cmd::new(env!("CARGO_BIN_EXE_deltatol"))
        .args(["run", p, "--json", "-"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() || out.status.code() == Some(1),
        "a warning, not a refusal: {stderr}"
    );
    assert!(stderr.contains(&wanted), "{stderr}");
    // the embedded presets say nothing of the kind (`presets` reads each)
    let out = Cmd::new(env!("CARGO_BIN_EXE_deltatol"))
        .arg("presets")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
