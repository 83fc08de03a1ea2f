//! Unit tests of the study's rules and of the definitions.

use super::schema::{Table, key_table};
use super::*;

fn base() -> Study {
    Study {
        name: "t".into(),
        ..Study::default()
    }
}

fn key_of(s: &Study) -> String {
    s.validate().unwrap_err().key.to_string()
}

#[test]
fn default_study_is_valid() {
    base().validate().unwrap();
}

#[test]
fn semantic_errors_name_the_key() {
    let mut s = base();
    s.workspace.z_min_mm = 500.0;
    assert_eq!(key_of(&s), "workspace.z_min");

    let mut s = base();
    s.monte_carlo.positions = 0;
    assert_eq!(key_of(&s), "monte_carlo.positions");

    let mut s = base();
    s.workspace.z_min_mm = -300.0;
    s.workspace.z_max_mm = -100.0;
    let e = s.validate().unwrap_err();
    assert_eq!(e.key.to_string(), "workspace.z_min");
    assert!(e.message.contains("> 0"), "{e}");

    let mut s = base();
    s.monte_carlo.replicates = 200;
    s.factors = (0..6)
        .map(|i| Factor {
            name: format!("f{i}"),
            param: Param::RailAngle((i % 3) as u8),
            low: 0.0,
            high: 0.01,
            distribution: Distribution::Uniform,
            ..Default::default()
        })
        .collect();
    assert_eq!(key_of(&s), "monte_carlo.replicates");

    // 5 % of the platform radius (19.9 mm), not of the rail radius
    let mut s = base();
    s.tolerances.push(Tolerance {
        param: Param::PlatformRadius(None),
        half_width: 5.0,
        distribution: Distribution::Uniform,
    });
    let e = s.validate().unwrap_err();
    assert!(e.message.contains("platform radius"), "{e}");

    let mut s = base();
    s.workspace.radius_mm = 150.0;
    let e = s.validate().unwrap_err();
    assert_eq!(e.key.to_string(), "workspace.radius");
    assert!(e.message.contains("cannot reach"), "{e}");

    let mut s = base();
    s.geometry.link_length_mm[1] = f64::NAN;
    assert_eq!(key_of(&s), "geometry.link_length[2]");

    let f = |name: &str, param| Factor {
        name: name.into(),
        param,
        low: 0.01,
        high: 0.1,
        distribution: Distribution::Uniform,
        ..Default::default()
    };
    let mut s = base();
    s.factors = vec![
        f("a", Param::LinkLength(Some(0))),
        f("a", Param::LinkLength(Some(1))),
    ];
    let e = s.validate().unwrap_err();
    assert!(e.message.contains("duplicate factor name"), "{e}");
    assert_eq!(e.to_string().split(':').next(), Some("factor a"), "{e}");

    let mut s = base();
    s.factors = vec![f("a", Param::LinkLength(Some(0)))];
    s.tolerances = vec![Tolerance {
        param: Param::LinkLength(Some(0)),
        half_width: 0.01,
        distribution: Distribution::Uniform,
    }];
    assert!(
        s.validate()
            .unwrap_err()
            .message
            .contains("both a factor and a fixed tolerance")
    );

    let mut s = base();
    s.factors = (0..13)
        .map(|i| f(&format!("f{i}"), Param::LinkLength(None)))
        .collect();
    assert!(s.validate().unwrap_err().message.contains("at most 12"));

    // A factor is named by its name, not its position.
    let mut s = base();
    s.factors = vec![f("l1", Param::LinkLength(Some(0)))];
    s.factors[0].low = -0.1;
    let e = s.validate().unwrap_err();
    assert_eq!(e.key.to_string(), "factor l1: low");
    assert!(e.to_string().starts_with("factor l1: `low`: "), "{e}");
    // Without a usable name, by its position.
    s.factors[0].name = " ".into();
    assert_eq!(key_of(&s), "factor[1].name");
}

#[test]
fn per_key_rules_word_their_range() {
    let mut s = base();
    s.monte_carlo.replicates = 5000;
    let e = s.validate().unwrap_err();
    assert_eq!(
        e.to_string(),
        "`monte_carlo.replicates`: must be from 1 to 1000 (got 5000)"
    );
    let mut s = base();
    s.workspace.wrist_tilt_deg = 80.0;
    assert_eq!(
        s.validate().unwrap_err().to_string(),
        "`workspace.wrist_tilt`: must be a finite number in 0 ≤ wrist_tilt < 80 deg (got 80.0)"
    );
    let mut s = base();
    s.analysis.alpha = 1.0;
    assert_eq!(
        s.validate().unwrap_err().to_string(),
        "`analysis.alpha`: must be a finite number from 0.0001 to 0.5 (got 1.0)"
    );
    let mut s = base();
    s.monte_carlo.seed = u64::MAX;
    assert!(
        s.validate()
            .unwrap_err()
            .message
            .contains("largest integer a TOML file holds")
    );
    s.monte_carlo.seed = i64::MAX as u64;
    s.validate().unwrap();
}

#[test]
fn wrist_responses_only_with_wrist_errors() {
    let mut s = base();
    assert_eq!(s.responses().len(), 7);
    s.encoders.wrist_deg = 0.001;
    assert_eq!(s.responses().len(), 9);
    // a wrist factor at a zero level keeps the wrist responses in the export
    let mut s = base();
    s.factors.push(Factor {
        name: "t1".into(),
        param: Param::WristEncoder(Some(0)),
        low: 0.0,
        high: 0.003,
        distribution: Distribution::Uniform,
        ..Default::default()
    });
    s.checks.push(Check {
        response: Response::WristPitch,
        statistic: Statistic::P95,
        limit: 20.0,
    });
    s.validate().unwrap();
    let exported = s.configuration_study(0);
    assert_eq!(exported.responses().len(), 9);
    exported.validate().unwrap();
}

#[test]
fn typed_keys_reach_every_setting() {
    let leaves = Study::leaves();
    assert!(leaves.contains(&StudyKey::MonteCarlo(MonteCarloKey::Seed)));
    assert!(leaves.contains(&StudyKey::Factors));
    let mut s = base();
    let seed = StudyKey::MonteCarlo(MonteCarloKey::Seed);
    assert_eq!(KeyPath::of::<Study>(seed).to_string(), "monte_carlo.seed");
    let cell = s.cell_mut(seed).unwrap();
    cell.set_text(0, " 42 ").unwrap();
    assert_eq!(s.monte_carlo.seed, 42);
    let link = StudyKey::Geometry(GeometryKey::LinkLength);
    assert_eq!(s.cell(link).unwrap().texts(), ["215", "215", "215"]);
    s.cell_mut(link).unwrap().set_text(1, "214.5").unwrap();
    assert_eq!(s.geometry.link_length_mm, [215.0, 214.5, 215.0]);
    assert!(
        s.cell_mut(link)
            .unwrap()
            .set_text(0, "x")
            .unwrap_err()
            .contains("not a number")
    );
}

#[test]
fn the_key_table_lists_every_setting() {
    let table = key_table::<Study>();
    for key in [
        "`name`",
        "`geometry.link_length`",
        "`monte_carlo.common_random_numbers`",
        "`analysis.alpha`",
        "`tolerances.\"parameter\".distribution`",
        "`factor.parameter`",
        "`check.max_arcsec`",
    ] {
        assert!(table.contains(key), "{key} missing:\n{table}");
    }
    assert!(
        table.contains("| `monte_carlo.replicates` | integer | `1` | from 1 to 1000 |"),
        "{table}"
    );
}

/// The one verdict of a check: on the value (report, explorer) or on
/// value + 2u (optimize, an unknown u counting 0); no value fails.
#[test]
fn a_check_passes_within_its_limit_and_fails_without_data() {
    let check = Check {
        response: Response::Et,
        statistic: Statistic::P95,
        limit: 10.0,
    };
    let v = |value, u, basis| check.verdict(value, u, basis);
    assert_eq!(v(Some(10.0), 1.0, Basis::Value), CheckVerdict::Pass);
    assert_eq!(v(Some(10.5), 0.0, Basis::Value), CheckVerdict::Exceeds);
    assert_eq!(v(Some(9.0), 0.4, Basis::ValuePlus2u), CheckVerdict::Pass);
    assert_eq!(v(Some(9.0), 0.6, Basis::ValuePlus2u), CheckVerdict::Exceeds);
    assert_eq!(
        v(Some(9.0), f64::NAN, Basis::ValuePlus2u),
        CheckVerdict::Pass
    );
    for basis in [Basis::Value, Basis::ValuePlus2u] {
        assert_eq!(v(None, 0.0, basis), CheckVerdict::NoData);
        assert_eq!(v(Some(f64::NAN), 0.0, basis), CheckVerdict::NoData);
        assert_eq!(v(Some(f64::INFINITY), 0.0, basis), CheckVerdict::NoData);
    }
    assert!(CheckVerdict::Pass.passes() && CheckVerdict::Pass.reason().is_none());
    assert_eq!(CheckVerdict::NoData.reason(), Some("no feasible trial"));
    // the worst of several: no data, then above the limit
    let worst = [
        CheckVerdict::Exceeds,
        CheckVerdict::NoData,
        CheckVerdict::Pass,
    ]
    .into_iter()
    .max();
    assert_eq!(worst, Some(CheckVerdict::NoData));
}
