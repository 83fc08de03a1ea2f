//! Preset files through the public API: the embedded presets, the round trip
//! through `to_toml`, and every class of bad input with its position and key.

use deltatol::error::Error;
use deltatol::preset::{Source, embedded, key_table, load, load_source, parse, to_toml};
use deltatol::study::*;

pub(crate) const MINIMAL: &str = r#"name = "m"
[geometry]
link_length = 215
rail_radius = 125.5
platform_radius = 19.9
wrist_offset = 50
[workspace]
radius = 80.0
z_min = 200.0
z_max = 400.0
wrist_tilt = 30.0
[monte_carlo]
positions = 100
samples = 1000
"#;

/// The error message of a preset that must fail with `Error::Input`.
pub(crate) fn input_error(text: &str) -> String {
    match parse(text, "bad.toml") {
        Err(Error::Input(m)) => {
            eprintln!("{m}\n");
            m
        }
        other => panic!("expected an input error, got {other:?}"),
    }
}

/// `MINIMAL` with `line` replaced by `with` (which must exist).
pub(crate) fn replace(line: &str, with: &str) -> String {
    assert!(MINIMAL.contains(line), "{line}");
    MINIMAL.replacen(line, with, 1)
}

/// Asserts that the first line of `message` is `bad.toml:<line>:<col>: ` and
/// contains all of `parts`.
pub(crate) fn assert_at(message: &str, line: usize, col: usize, parts: &[&str]) {
    let first = message.lines().next().unwrap_or_default();
    let prefix = format!("bad.toml:{line}:{col}: ");
    assert!(
        first.starts_with(&prefix),
        "want {prefix:?}, got:\n{message}"
    );
    for p in parts {
        assert!(first.contains(p), "want {p:?} in:\n{message}");
    }
    assert!(message.lines().count() <= 4, "too long:\n{message}");
}

#[test]
fn minimal_preset_takes_the_defaults() {
    let s = parse(MINIMAL, "m.toml").unwrap();
    let d = Study {
        name: "m".into(),
        ..Study::default()
    };
    assert_eq!(s, d);
}

#[test]
fn embedded_presets_parse_and_validate() {
    let names: Vec<&str> = embedded().iter().map(|(n, _)| *n).collect();
    assert_eq!(
        names,
        [
            "thesis",
            "encoders",
            "wrist",
            "full",
            "chains",
            "calibrated",
            "six_rod"
        ]
    );
    let nominal = Geometry::default();
    // `six_rod` is the thesis geometry on six rods
    let six_rod = Geometry {
        model: Some(deltatol::study::Model::SixRod),
        rod_spacing_mm: Some([40.0; 3]),
        ..Geometry::default()
    };
    for (name, text) in embedded() {
        assert!(text.starts_with("# "), "{name} has no comment header");
        let s = parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        s.validate().unwrap();
        assert_eq!(s.name, *name);
        let geometry = if *name == "six_rod" {
            &six_rod
        } else {
            &nominal
        };
        assert_eq!(&s.geometry, geometry, "{name}");
        assert_eq!(s.workspace, Workspace::default(), "{name}");
        assert_eq!(s.monte_carlo, MonteCarlo::default(), "{name}");
        assert_eq!(s.analysis, AnalysisSettings::default(), "{name}");
        assert_eq!(load(name).unwrap(), s);
    }
}

type FactorRow = (String, String, f64, f64, Distribution);

fn factors(s: &Study) -> Vec<FactorRow> {
    s.factors
        .iter()
        .map(|f| {
            (
                f.name.clone(),
                f.param.to_string(),
                f.low,
                f.high,
                f.distribution,
            )
        })
        .collect()
}

const U: Distribution = Distribution::Uniform;

fn row(name: &str, param: &str, low: f64, high: f64) -> FactorRow {
    (name.into(), param.into(), low, high, U)
}

fn thesis_factors() -> Vec<FactorRow> {
    vec![
        row("l1", "link_length[1]", 0.01, 0.1),
        row("l2", "link_length[2]", 0.01, 0.1),
        row("l3", "link_length[3]", 0.01, 0.1),
        row("Rp", "platform_radius", 0.015, 0.15),
        row("s", "rail_radius", 0.02, 0.2),
        row("h", "wrist_offset", 0.01, 0.1),
    ]
}

#[test]
fn thesis_preset_is_the_chapter_5_design() {
    let s = load("thesis").unwrap();
    assert_eq!(factors(&s), thesis_factors());
    assert_eq!(s.encoders, Encoders::default());
    assert!(s.tolerances.is_empty());
    assert_eq!(
        s.checks,
        [Check {
            response: Response::Et,
            statistic: Statistic::P95,
            limit: 300.0,
        }]
    );
}

#[test]
fn encoders_preset_varies_the_slider_encoders() {
    let s = load("encoders").unwrap();
    assert_eq!(
        factors(&s),
        [
            row("q1", "slider_encoder[1]", 0.005, 0.015),
            row("q2", "slider_encoder[2]", 0.005, 0.015),
            row("q3", "slider_encoder[3]", 0.005, 0.015),
        ]
    );
    let tol: Vec<(String, f64, Distribution)> = s
        .tolerances
        .iter()
        .map(|t| (t.param.to_string(), t.half_width, t.distribution))
        .collect();
    assert_eq!(
        tol,
        [
            ("link_length".to_string(), 0.002, U),
            ("rail_radius".to_string(), 0.002, U),
            ("platform_radius".to_string(), 0.002, U),
        ]
    );
    assert_eq!(s.encoders, Encoders::default());
    assert_eq!(
        s.checks,
        [Check {
            response: Response::Et,
            statistic: Statistic::P95,
            limit: 50.0,
        }]
    );
}

#[test]
fn wrist_preset_varies_the_rotary_encoders() {
    let s = load("wrist").unwrap();
    assert_eq!(
        factors(&s),
        [
            row("t1", "wrist_encoder[1]", 5.0 / 3600.0, 10.0 / 3600.0),
            row("t2", "wrist_encoder[2]", 5.0 / 3600.0, 10.0 / 3600.0),
        ]
    );
    let tol: Vec<(String, f64)> = s
        .tolerances
        .iter()
        .map(|t| (t.param.to_string(), t.half_width))
        .collect();
    assert_eq!(
        tol,
        [
            ("link_length[1]".to_string(), 0.01),
            ("link_length[2]".to_string(), 0.01),
            ("link_length[3]".to_string(), 0.01),
            ("platform_radius".to_string(), 0.015),
            ("rail_radius".to_string(), 0.02),
            ("wrist_offset".to_string(), 0.01),
        ]
    );
    assert_eq!(s.encoders.slider_mm, 0.005);
    assert_eq!(s.encoders.wrist_deg, 0.0);
    let checks: Vec<_> = s
        .checks
        .iter()
        .map(|c| (c.response, c.statistic, c.limit))
        .collect();
    assert_eq!(
        checks,
        [
            (Response::WristPitch, Statistic::P95, 20.0),
            (Response::WristRoll, Statistic::P95, 20.0),
        ]
    );
}

#[test]
fn full_preset_adds_the_slider_encoder_class() {
    let s = load("full").unwrap();
    let mut want = thesis_factors();
    want.push(row("q", "slider_encoder", 0.005, 0.015));
    assert_eq!(factors(&s), want);
    assert_eq!(s.configurations(), 128);
    assert_eq!(
        s.checks,
        [Check {
            response: Response::Et,
            statistic: Statistic::P95,
            limit: 300.0,
        }]
    );
}

fn round_trip(s: &Study, header: &str) {
    let text = to_toml(s, header);
    match parse(&text, "x") {
        Ok(back) => {
            assert_eq!(&back, s, "\n{text}");
            // Bit-exact: `==` does not tell -0.0 from 0.0, `{:?}` does.
            assert_eq!(format!("{back:?}"), format!("{s:?}"), "\n{text}");
        }
        Err(e) => panic!("{e}\n{text}"),
    }
}

#[test]
fn embedded_presets_round_trip() {
    for (name, _) in embedded() {
        let s = load(name).unwrap();
        round_trip(&s, &format!("exported from {name}"));
    }
}

/// A study that uses every parameter kind, every distribution, normal
/// tolerances, checks in µm and arcsec, and floats that are easy to lose.
fn everything() -> Study {
    let mut s = Study {
        name: "every \"thing\" \\ µ ünïcode".into(),
        description: "line one\nline two # not a comment".into(),
        ..Study::default()
    };
    s.geometry.link_length_mm = [215.0, 215.1, 214.99999999999997];
    s.geometry.rail_radius_mm = [125.5, 125.5, 125.50000000000001];
    s.geometry.platform_radius_mm = [19.9, 20.000000000000004, 0.1 + 19.8];
    s.geometry.rail_angle_deg = [-0.0, 120.00000000000001, 240.0];
    s.geometry.wrist_offset_mm = 9999.125;
    s.geometry.model = Some(deltatol::study::Model::SixRod);
    s.geometry.rod_spacing_mm = Some([40.0, 40.5, 39.99999999999999]);
    s.workspace.radius_mm = 0.1;
    s.workspace.z_min_mm = 1e-7;
    s.workspace.z_max_mm = 9876.543;
    s.workspace.wrist_tilt_deg = 79.99999999999999;
    s.monte_carlo = MonteCarlo {
        positions: u32::MAX,
        samples: 7,
        replicates: 52, // × 128 configurations: at most 8192·9/11 sets for 11 responses
        // The largest TOML integer (TOML integers are i64).
        seed: i64::MAX as u64,
        common_random_numbers: false,
        until: Some(deltatol::study::Until {
            response: deltatol::study::Response::Roll,
            statistic: Statistic::Rms,
            tolerance_um: None,
            tolerance_arcsec: Some(0.25),
        }),
    };
    s.analysis = AnalysisSettings {
        statistic: Statistic::P95,
        pool_order: 2,
        alpha: 0.1,
        sobol: Some(true),
    };
    s.encoders = Encoders {
        slider_mm: 1.5e-6,
        wrist_deg: 1.0 / 3600.0,
    };
    let dists = Distribution::ALL;
    let tolerances = [
        Param::RailAngle(2),
        Param::LinkLength(None),
        Param::LinkLength(Some(0)),
        Param::PlatformRadius(Some(1)),
        Param::RailRadius(None),
        Param::WristOffset,
        Param::RodMismatch(Some(1)),
        Param::CarriageSpacing(Some(2)),
        Param::PlatformSpacing(None),
        Param::RailLeanRadial(Some(0)),
        Param::RailLeanTangential(None),
    ];
    s.tolerances = tolerances
        .iter()
        .enumerate()
        .map(|(i, p)| Tolerance {
            param: *p,
            half_width: [
                0.1, 1.25e-6, 0.3, 0.015, 2.5e-5, 0.0, 0.05, 0.1, 1e-3, 0.02, 0.1,
            ][i],
            distribution: dists[i % 3],
        })
        .collect();
    let factors = [
        Param::SliderEncoder(None),
        Param::WristEncoder(Some(0)),
        Param::WristEncoder(Some(1)),
        Param::RailAngle(0),
        Param::RailRadius(Some(2)),
        Param::PlatformRadius(None),
        Param::LinkLength(Some(1)),
    ];
    s.factors = factors
        .iter()
        .enumerate()
        .map(|(i, p)| Factor {
            name: format!("f{i}_x-y"),
            param: *p,
            low: [0.0, 5.0 / 3600.0, 1.75e-7, 0.1, 0.02, 0.015, 0.01][i],
            high: [0.015, 10.0 / 3600.0, 5.0, 0.2, 0.2, 0.15, 0.1][i],
            distribution: dists[(i + 1) % 3],
            ..Default::default()
        })
        .collect();
    // every response but `ed`, which needs a calibration (see below)
    s.checks = Response::ALL
        .iter()
        .filter(|r| **r != Response::Ed)
        .enumerate()
        .map(|(i, r)| Check {
            response: *r,
            statistic: Statistic::ALL[i % 4],
            limit: [
                0.1, 1e-300, 1e300, 60.0, 20.0, 1.5, 3.0, 0.3, 7.0, 2.5, 11.0,
            ][i],
        })
        .collect();
    // groups of `deltatol sobol`: a factor, a parameter, a class, the position
    s.sobol = Some(sobol::SobolSettings {
        groups: vec![
            sobol::SobolGroup {
                name: "near".into(),
                inputs: schema::StringList(vec![
                    "f0_x-y".into(),
                    "link_length".into(),
                    "position".into(),
                ]),
            },
            sobol::SobolGroup {
                name: "wrist".into(),
                inputs: schema::StringList(vec!["wrist_encoder".into()]),
            },
        ],
        targets_per_robot: Some(7),
    });
    s
}

/// A calibrated study with every calibration setting and parameter.
fn calibrated_everything() -> Study {
    let mut s = Study {
        name: "calibrated".into(),
        ..Study::default()
    };
    s.calibration = Some(deltatol::study::CalibrationSettings {
        method: deltatol::calibration::Method::Full9,
        pattern: deltatol::calibration::probe::Pattern::Points(vec![
            [0.0, 0.0],
            [70.0, 0.0],
            [-35.0, 60.5],
            [-35.0, -60.5],
            [35.0, 60.0],
            [-70.0, 0.25],
            [35.0, -60.0],
            [20.0, 10.0],
            [-10.0, 30.000000000000004],
            [1e-3, -40.0],
        ]),
        // explicit points carry their own radius: probe_radius is refused with them
        probe_radius_mm: None,
        probe_noise_mm: 0.0025,
        probe_bias_mm: Some(-0.0125),
        probe_offset_mm: Some([1.5, -2.0, -30.0]),
    });
    s.tolerances = vec![
        Tolerance {
            param: Param::Endstop(None),
            half_width: 0.5,
            distribution: Distribution::Normal,
        },
        Tolerance {
            param: Param::Endstop(Some(2)),
            half_width: 0.25,
            distribution: Distribution::Uniform,
        },
        Tolerance {
            param: Param::TowerAngle(1),
            half_width: 0.3,
            distribution: Distribution::Triangular,
        },
        Tolerance {
            param: Param::BedTilt(None),
            half_width: 0.05,
            distribution: Distribution::Uniform,
        },
    ];
    s.factors = vec![Factor {
        name: "noise".into(),
        param: Param::ProbeNoise,
        low: 0.003,
        high: 0.015,
        distribution: Distribution::Normal,
        ..Default::default()
    }];
    s.checks = vec![Check {
        response: Response::Ed,
        statistic: Statistic::P95,
        limit: 25.5,
    }];
    s
}

#[test]
fn a_calibrated_study_round_trips() {
    let s = calibrated_everything();
    s.validate().unwrap();
    round_trip(&s, "");
    let text = to_toml(&s, "");
    assert!(text.contains("[calibration]"), "{text}");
    // the calibration parameters need a method
    let mut none = s.clone();
    if let Some(c) = none.calibration.as_mut() {
        c.method = deltatol::calibration::Method::None;
    }
    let e = none.validate().unwrap_err();
    assert!(e.message.contains("calibration parameter"), "{e}");
}

#[test]
fn every_kind_of_study_round_trips() {
    let s = everything();
    s.validate().unwrap();
    round_trip(&s, "");
    round_trip(&s, "a header\nover two lines\n\nand a blank one");
    let text = to_toml(&s, "one\ntwo");
    assert!(text.starts_with("# one\n# two\n"), "{text}");
    assert!(text.contains("[[factor]]") && text.contains("max_arcsec"));
    assert!(text.contains("distribution = \"normal\""));
    assert!(text.contains("radius = 0.1\n"), "{text}");
    assert!(text.contains("[[sobol.group]]\nname = \"near\""), "{text}");
}

#[test]
fn zero_factor_exports_round_trip() {
    for (name, _) in embedded() {
        let s = load(name).unwrap();
        for config in [0, s.configurations() - 1] {
            let c = s.configuration_study(config);
            assert!(c.factors.is_empty());
            c.validate().unwrap();
            round_trip(&c, &format!("{name}, configuration {config}"));
        }
    }
    let c = everything().configuration_study(0b1010101);
    c.validate().unwrap();
    round_trip(&c, "everything");
}

#[test]
fn tolerances_keep_document_order_and_forms() {
    let s = parse(
        &format!(
            "{MINIMAL}[tolerances]\nwrist_offset = 0.01\n\"link_length[2]\" = {{ half_width = 0.01, distribution = \"normal\" }}\nlink_length = 1\n"
        ),
        "t",
    )
    .unwrap();
    assert_eq!(
        s.tolerances,
        [
            Tolerance {
                param: Param::WristOffset,
                half_width: 0.01,
                distribution: Distribution::Uniform
            },
            Tolerance {
                param: Param::LinkLength(Some(1)),
                half_width: 0.01,
                distribution: Distribution::Normal
            },
            Tolerance {
                param: Param::LinkLength(None),
                half_width: 1.0,
                distribution: Distribution::Uniform
            },
        ]
    );
}

#[test]
fn load_names_and_paths() {
    match load("thesys") {
        Err(Error::Input(m)) => assert_eq!(
            m,
            "unknown preset \"thesys\"; embedded presets: thesis, encoders, wrist, full, chains, \
             calibrated, six_rod (or give a path to a .toml file)"
        ),
        other => panic!("{other:?}"),
    }
    match load("/nonexistent-dir-xyz/p.toml") {
        Err(Error::Input(m)) => {
            assert!(m.starts_with("/nonexistent-dir-xyz/p.toml: "), "{m}");
            assert!(m.contains("No such file"), "{m}");
        }
        other => panic!("{other:?}"),
    }
    match load("missing.toml") {
        Err(Error::Input(m)) => assert!(m.starts_with("missing.toml: "), "{m}"),
        other => panic!("{other:?}"),
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.toml");
    let s = everything();
    std::fs::write(&path, to_toml(&s, "mine")).unwrap();
    assert_eq!(load(path.to_str().unwrap()).unwrap(), s);
    // Errors in a file name the file.
    std::fs::write(&path, "name = 1\n").unwrap();
    let p = path.to_str().unwrap();
    match load(p) {
        Err(Error::Input(m)) => assert!(m.starts_with(&format!("{p}:1:8: ")), "{m}"),
        other => panic!("{other:?}"),
    }
    // Embedded presets name themselves.
    let e = parse("name = 1", "<thesis>").unwrap_err();
    assert!(e.to_string().starts_with("<thesis>:1:8: "), "{e}");
    assert_eq!(e.exit_code(), 2);
}

/// A file of the documentation (`docs/NAME`), and its path.
fn doc(name: &str) -> (String, std::path::PathBuf) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("docs")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (text, path)
}

const KEYS_BEGIN: &str = "<!-- preset-keys:begin -->\n";
const KEYS_END: &str = "<!-- preset-keys:end -->";

/// The reference's key table is `preset::key_table()`, generated from the
/// definitions. `DELTATOL_BLESS=1` writes the current table into it.
#[test]
fn reference_key_table_is_generated_from_the_definitions() {
    let (text, path) = doc("REFERENCE.md");
    let begin = text
        .find(KEYS_BEGIN)
        .expect("docs/REFERENCE.md has the begin marker")
        + KEYS_BEGIN.len();
    let end = text
        .find(KEYS_END)
        .expect("docs/REFERENCE.md has the end marker");
    let table = key_table();
    if std::env::var_os("DELTATOL_BLESS").is_some() {
        std::fs::write(&path, format!("{}{table}{}", &text[..begin], &text[end..])).unwrap();
        return;
    }
    assert_eq!(
        &text[begin..end],
        table,
        "docs/REFERENCE.md's key table is out of date: run `DELTATOL_BLESS=1 cargo test --test it presets::key_table`"
    );
}

/// The guide's example preset is a valid preset, and the reference's
/// Parameters section lists every parameter form.
#[test]
fn guide_preset_example_parses() {
    let (guide, _) = doc("GUIDE.md");
    let section = &guide[guide.find("## Presets").unwrap()..];
    let start = section.find("```toml\n").unwrap() + "```toml\n".len();
    let example = &section[start..start + section[start..].find("```").unwrap()];
    let s = parse(example, "docs/GUIDE.md").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.name, "thesis");
    let forms = parameter_names();
    let forms = forms.split(" (").next().unwrap();
    let (reference, _) = doc("REFERENCE.md");
    let parameters = &reference[reference.find("### Parameters").unwrap()..];
    let parameters = &parameters[..parameters.find("### Rules").unwrap_or(parameters.len())];
    for form in forms.split(", ") {
        assert!(parameters.contains(&format!("`{form}`")), "{form} missing");
    }
}

#[test]
fn seeds_beyond_the_toml_integer_range_are_refused() {
    let m = input_error(&replace(
        "samples = 1000",
        "samples = 1000\nseed = 18446744073709551615",
    ));
    assert_at(&m, 15, 1, &["`monte_carlo.seed`", "9223372036854775807"]);
    let mut s = everything();
    s.monte_carlo.seed = u64::MAX;
    assert!(s.validate().is_err());
}

/// What the explorer's `w` and `e` write for a study read from a file:
/// the file's comments and order where nothing changed, and exactly the
/// edited study when read back.
#[test]
fn writing_into_the_source_keeps_its_comments_and_reads_back_exactly() {
    for (name, text) in embedded() {
        let (s, source) = load_source(name).unwrap();
        // Unchanged: the text itself, after the header.
        assert_eq!(source.to_toml(&s, "h"), format!("# h\n\n{text}"), "{name}");
        // Each exported configuration reads back as that configuration.
        for config in [0, s.configurations() - 1] {
            let c = s.configuration_study(config);
            let written = source.to_toml(&c, "exported");
            let back = parse(&written, "x").unwrap_or_else(|e| panic!("{e}\n{written}"));
            assert_eq!(format!("{back:?}"), format!("{c:?}"), "{name}\n{written}");
        }
    }
    let (s, source) = load_source("encoders").unwrap();
    let mut e = s.clone();
    e.factors.remove(1);
    e.monte_carlo.seed = 7;
    e.tolerances[0].half_width = 0.003;
    e.checks[0].response = Response::Roll;
    e.geometry.link_length_mm[2] = 214.5;
    let written = source.to_toml(&e, "edited");
    let back = parse(&written, "x").unwrap_or_else(|e| panic!("{e}\n{written}"));
    assert_eq!(format!("{back:?}"), format!("{e:?}"), "\n{written}");
    for kept in [
        "# Spec of a calibrated precision machine",
        "[tolerances]          # calibration residuals, uniform\n\"link_length\" = 0.003\n",
        "slider = 0.0          # every slider encoder is a factor",
        "link_length = [215.0, 215.0, 214.5]   # diagonal rods",
        "max_arcsec = 50.0",
    ] {
        assert!(written.contains(kept), "{kept:?} not in\n{written}");
    }
    assert!(
        !written.contains("max_um") && !written.contains("q2"),
        "{written}"
    );
    // A minimal file stays minimal: defaults are not written out.
    let m = parse(MINIMAL, "m").unwrap();
    let source = Source::default();
    assert!(
        source.to_toml(&m, "").contains("[analysis]"),
        "no document: all keys"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.toml");
    std::fs::write(&path, MINIMAL).unwrap();
    let (mut m, source) = load_source(path.to_str().unwrap()).unwrap();
    m.monte_carlo.samples = 50;
    let written = source.to_toml(&m, "");
    assert_eq!(written, MINIMAL.replace("samples = 1000", "samples = 50"));
}
