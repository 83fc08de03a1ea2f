//! Bad preset files: every class of input error with its file, line,
//! column and key (syntax, unknown keys, wrong types, missing keys, unknown
//! parameters and distributions, semantic rules, factor rules).

use crate::presets::{MINIMAL, assert_at, input_error, replace};

#[test]
fn syntax_error() {
    let m = input_error(&replace("samples = 1000", "samples = = 1000"));
    assert_at(&m, 14, 11, &["`monte_carlo.samples`", "syntax error"]);
    let m = input_error(&replace(
        "positions = 100",
        "positions = 100\npositions = 1",
    ));
    assert_at(&m, 14, 1, &["duplicate key `positions`"]);
    let m = input_error(&replace("wrist_offset = 50", "wrist_offset = [50"));
    assert_at(&m, 7, 1, &["syntax error", "comma"]);
}

#[test]
fn unknown_key_top_level_and_nested() {
    let m = input_error(&format!("nmae = \"x\"\n{MINIMAL}"));
    assert_at(
        &m,
        1,
        1,
        &["`nmae`", "unknown field `nmae`", "expected one of"],
    );
    let m = input_error(&replace("samples = 1000", "sample = 1000"));
    assert_at(
        &m,
        14,
        1,
        &["`monte_carlo.sample`", "unknown field `sample`"],
    );
    let m = input_error(&format!(
        "{MINIMAL}[tolerances]\n\"wrist_offset\" = {{ half_width = 0.1, dist = \"normal\" }}\n"
    ));
    assert_at(
        &m,
        16,
        38,
        &["`tolerances.\"wrist_offset\".dist`", "unknown field `dist`"],
    );
    let m = input_error(&format!(
        "{MINIMAL}[[factor]]\nname = \"a\"\nparameter = \"wrist_offset\"\nlow = 0.01\nhigh = 0.1\nlevel = 3\n"
    ));
    assert_at(&m, 20, 1, &["factor a: `level`", "unknown field `level`"]);
}

#[test]
fn wrong_type() {
    let m = input_error(&replace("samples = 1000", "samples = \"1000\""));
    assert_at(&m, 14, 11, &["`monte_carlo.samples`", "invalid type"]);
    let m = input_error(&replace("samples = 1000", "samples = 1000.0"));
    assert_at(&m, 14, 11, &["`monte_carlo.samples`", "integer"]);
    let m = input_error(&replace("link_length = 215", "link_length = [215, 215]"));
    assert_at(&m, 3, 15, &["`geometry.link_length`", "array of 3"]);
    let m = input_error(&replace(
        "rail_radius = 125.5",
        "rail_radius = [125.5, \"x\", 1]",
    ));
    assert_at(&m, 4, 23, &["`geometry.rail_radius[2]`", "invalid type"]);
    let m = input_error(&replace("samples = 1000", "samples = 1000\nseed = -1"));
    assert_at(&m, 15, 8, &["`monte_carlo.seed`", "integer from 0 to "]);
    let m = input_error(&replace(
        "samples = 1000",
        "samples = 1000\ncommon_random_numbers = 1",
    ));
    assert_at(
        &m,
        15,
        25,
        &["`monte_carlo.common_random_numbers`", "boolean"],
    );
}

#[test]
fn missing_required_key() {
    let m = input_error(&replace("samples = 1000\n", ""));
    assert_at(
        &m,
        12,
        1,
        &["`monte_carlo.samples`", "missing required key"],
    );
    let m = input_error(&replace("name = \"m\"\n", ""));
    assert_at(&m, 1, 1, &["`name`", "missing required key"]);
    let m = input_error(&format!(
        "{MINIMAL}[[factor]]\nname = \"a\"\nparameter = \"wrist_offset\"\nhigh = 0.1\n"
    ));
    assert_at(&m, 15, 1, &["factor a: `low`", "missing required key"]);
    let m = input_error(&format!(
        "{MINIMAL}[[check]]\nresponse = \"et\"\nstatistic = \"std\"\n"
    ));
    assert_at(&m, 15, 1, &["`check[1]`", "missing required key `max_um`"]);
}

fn with_factor(parameter: &str, extra: &str) -> String {
    format!(
        "{MINIMAL}[[factor]]\nname = \"a\"\nparameter = \"{parameter}\"\nlow = 0.01\nhigh = 0.1\n{extra}"
    )
}

#[test]
fn unknown_parameter() {
    let m = input_error(&with_factor("link_lenght[1]", ""));
    assert_at(
        &m,
        17,
        13,
        &[
            "factor a: `parameter`",
            "unknown parameter `link_lenght[1]`",
            "wrist_offset",
        ],
    );
    let m = input_error(&format!(
        "{MINIMAL}[tolerances]\n\"link_length[4]\" = 0.01\n"
    ));
    assert_at(&m, 16, 1, &["out of range 1..3"]);
}

#[test]
fn unknown_distribution() {
    let m = input_error(&with_factor("wrist_offset", "distribution = \"gauss\"\n"));
    assert_at(
        &m,
        20,
        16,
        &[
            "factor a: `distribution`",
            "unknown distribution `gauss`",
            "triangular",
        ],
    );
}

#[test]
fn unknown_response_and_wrong_limit_key() {
    let m = input_error(&format!(
        "{MINIMAL}[[check]]\nresponse = \"ee\"\nstatistic = \"std\"\nmax_um = 1.0\n"
    ));
    assert_at(&m, 16, 12, &["unknown response `ee`", "wrist_pitch"]);
    let m = input_error(&format!(
        "{MINIMAL}[[check]]\nresponse = \"roll\"\nstatistic = \"std\"\nmax_um = 1.0\n"
    ));
    assert_at(&m, 18, 1, &["`check[1].max_um`", "angle", "max_arcsec"]);
    let m = input_error(&format!(
        "{MINIMAL}[[check]]\nresponse = \"et\"\nstatistic = \"std\"\nmax_um = 1.0\nmax_arcsec = 1.0\n"
    ));
    assert_at(&m, 19, 1, &["`check[1].max_arcsec`", "length", "max_um"]);
}

#[test]
fn semantic_errors_point_at_their_key() {
    // Negative value.
    let m = input_error(&replace("radius = 80.0", "radius = -5"));
    assert_at(&m, 8, 1, &["`workspace.radius`", "from 0 to 10000"]);
    // Zero positions.
    let m = input_error(&replace("positions = 100", "positions = 0"));
    assert_at(&m, 13, 1, &["`monte_carlo.positions`", "≥ 1"]);
    // z_min ≥ z_max.
    let m = input_error(&replace("z_min = 200.0", "z_min = 400.0"));
    assert_at(&m, 9, 1, &["`workspace.z_min`", "below"]);
    // Unreachable workspace.
    let m = input_error(&replace("radius = 80.0", "radius = 150.0"));
    assert_at(&m, 8, 1, &["`workspace.radius`", "cannot reach"]);
    // An element of a per-chain array.
    let m = input_error(&replace(
        "link_length = 215",
        "link_length = [215, -1, 215]",
    ));
    assert_at(&m, 3, 21, &["`geometry.link_length[2]`", "0 < link_length"]);
    // Negative tolerance, in a quoted key.
    let m = input_error(&format!(
        "{MINIMAL}[tolerances]\n\"link_length[1]\" = -0.01\n"
    ));
    assert_at(&m, 16, 1, &["`tolerances.\"link_length[1]\"`", "≥ 0"]);
    // Negative factor level.
    let m = input_error(&with_factor("wrist_offset", "").replace("low = 0.01", "low = -0.01"));
    assert_at(&m, 18, 1, &["factor a: `low`", "≥ 0"]);
}

#[test]
fn semantic_error_on_a_defaulted_key_points_at_its_table() {
    // Rails on the platform circle: the (defaulted) rail angles are the key,
    // located at their table's header.
    let m = input_error(&replace("rail_radius = 125.5", "rail_radius = 19.9"));
    assert!(
        m.starts_with("bad.toml:2:2: `geometry.rail_angle`: ") && m.contains("collinear"),
        "{m}"
    );
    assert!(m.contains(" 2 | [geometry]"), "{m}");
    // Written out, it is found.
    let m = input_error(&replace(
        "rail_radius = 125.5",
        "rail_radius = 19.9\nrail_angle = [0, 120, 240]",
    ));
    assert_at(&m, 5, 1, &["`geometry.rail_angle`", "collinear"]);
}

#[test]
fn factor_rules() {
    // Duplicate names.
    let two = format!(
        "{}[[factor]]\nname = \"a\"\nparameter = \"link_length[1]\"\nlow = 0.01\nhigh = 0.1\n",
        with_factor("wrist_offset", "")
    );
    let m = input_error(&two);
    assert_at(
        &m,
        21,
        1,
        &["factor a: `name`", "duplicate factor name `a`"],
    );
    // 13 factors.
    let mut text = MINIMAL.to_string();
    for i in 0..13 {
        text.push_str(&format!(
            "[[factor]]\nname = \"f{i}\"\nparameter = \"link_length\"\nlow = 0.01\nhigh = 0.1\n"
        ));
    }
    let m = input_error(&text);
    assert_at(&m, 15, 3, &["`factor`", "at most 12"]);
    // A factor that is also a fixed tolerance.
    let m = input_error(&with_factor(
        "wrist_offset",
        "[tolerances]\nwrist_offset = 0.01\n",
    ));
    assert_at(
        &m,
        17,
        1,
        &[
            "factor a: `parameter`",
            "both a factor and a fixed tolerance",
        ],
    );
}
