//! `deltatol map` of a study with `[monte_carlo] until` (issue 27, item
//! 3): the run stops early, and the map follows the same stop, so that its
//! cells pool back to the run's statistics of the configuration.

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

fn deltatol() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deltatol"))
}

/// The embedded preset `name` with its first two factors (4
/// configurations) and `until` on the mean of et within ±`tolerance_um`.
fn stopping(name: &str, tolerance_um: f64) -> String {
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| t.to_string())
        .unwrap();
    let first = text.find("[[factor]]").unwrap();
    let end = text[first..]
        .find("\n[calibration]")
        .or_else(|| text[first..].find("\n[[check]]"))
        .map_or(text.len(), |e| first + e + 1);
    let kept: Vec<&str> = text[first..end].split_inclusive("\n\n").take(2).collect();
    let until = format!(
        "common_random_numbers = true\nuntil = {{ response = \"et\", statistic = \"mean\", tolerance_um = {tolerance_um} }}"
    );
    format!("{}{}{}", &text[..first], kept.concat(), &text[end..]).replacen(
        "common_random_numbers = true",
        &until,
        1,
    )
}

fn json_of(dir: &Path, args: &[&str]) -> Value {
    let out = deltatol()
        .current_dir(dir)
        .args(args)
        .args(["--json", "-", "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    // 1: a check of the study fails, which does not matter here
    assert!(matches!(out.status.code(), Some(0 | 1)), "{args:?}: {err}");
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {err}"))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// The run stops early; the map of every configuration pools back to it,
/// and says where it stopped. `positions` is the key of the schedule's
/// positions in the preset (robots: `samples` in a calibrated study).
fn the_map_follows_the_stop(name: &str, positions: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("{name}-until.toml"));
    std::fs::write(&path, stopping(name, 5.0)).unwrap();
    let path = path.to_str().unwrap();
    let run = json_of(dir.path(), &["run", path]);
    let planned = run["monte_carlo"][positions].as_u64().unwrap();
    let configs = run["configs"].as_array().unwrap();
    let n = configs[0]["stats"]["et"]["n"].as_u64().unwrap();
    let per_position = run["monte_carlo"][if positions == "samples" {
        "positions"
    } else {
        "samples"
    }]
    .as_u64()
    .unwrap();
    let done = n / per_position;
    assert!(done < planned, "{name}: until did not stop the run early");
    for c in configs {
        let label = c["label"].as_str().unwrap();
        let map = json_of(dir.path(), &["map", path, "--config", label]);
        let what = format!("{name} {label}");
        for response in ["et", "ez", "roll"] {
            let (m, r) = (&map["overall"][response], &c["stats"][response]);
            assert_eq!(m["n"], r["n"], "{what} {response}: n");
            for key in ["mean", "std", "rms", "min", "max"] {
                let (a, b) = (m[key].as_f64().unwrap(), r[key].as_f64().unwrap());
                assert!(close(a, b), "{what} {response} {key}: map {a}, run {b}");
            }
        }
        assert_eq!(
            map["until"]["positions_done"].as_u64(),
            Some(done),
            "{what}"
        );
        assert_eq!(map["until"]["positions"].as_u64(), Some(planned), "{what}");
        assert_eq!(map["monte_carlo"][positions].as_u64(), Some(done), "{what}");
    }
    // the worst configuration's value is the map's own overall value
    let map = json_of(dir.path(), &["map", path, "--statistic", "std"]);
    let value = map["config"]["value"].as_f64().unwrap();
    let overall = map["overall"]["et"]["std"].as_f64().unwrap();
    assert!(
        close(value, overall),
        "{name}: config {value}, overall {overall}"
    );
}

#[test]
fn the_map_of_a_calibrated_study_follows_where_until_stopped_its_robots() {
    // 1000 robots: rounds of 1, 656, … robots; the mean is known within
    // ±5 µm after the second
    the_map_follows_the_stop("calibrated", "samples");
}

#[test]
fn the_map_of_a_study_follows_where_until_stopped_its_positions() {
    the_map_follows_the_stop("thesis", "positions");
}

#[test]
fn a_map_without_until_is_of_every_position() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wrist.toml");
    let text = deltatol::preset::embedded()
        .iter()
        .find(|(n, _)| *n == "wrist")
        .map(|(_, t)| t.replace("positions = 100", "positions = 10"))
        .unwrap();
    std::fs::write(&path, text).unwrap();
    let map = json_of(dir.path(), &["map", path.to_str().unwrap()]);
    assert!(map.get("until").is_none(), "{}", map["until"]);
    assert_eq!(map["monte_carlo"]["positions"].as_u64(), Some(10));
}
