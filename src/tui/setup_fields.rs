//! The editable fields of the setup pane: which rows exist for a study,
//! how each cell reads as text, and how an edit is parsed into a new study.
//! Validation is `Study::validate`'s, never rules of our own; this module
//! only parses text into numbers, names, parameters and distributions.

use crate::study::{Distribution, Factor, Param, Study};

/// One editable cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    FactorName(usize),
    FactorParam(usize),
    FactorLow(usize),
    FactorHigh(usize),
    FactorDist(usize),
    EncoderSlider,
    EncoderWrist,
    ToleranceWidth(usize),
    ToleranceDist(usize),
    Positions,
    Samples,
    Replicates,
    Seed,
    CommonRandomNumbers,
    LinkLength(usize),
    RailRadius(usize),
    PlatformRadius(usize),
    RailAngle(usize),
    WristOffset,
    WorkspaceRadius,
    ZMin,
    ZMax,
    WristTilt,
}

/// A row of the setup pane: a section title (no cells) or a label with cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub label: String,
    pub cells: Vec<Field>,
    pub section: bool,
}

fn section(label: impl Into<String>) -> Row {
    Row {
        label: label.into(),
        cells: Vec::new(),
        section: true,
    }
}

fn row(label: impl Into<String>, cells: Vec<Field>) -> Row {
    Row {
        label: label.into(),
        cells,
        section: false,
    }
}

/// The rows of the setup pane for `study`, top to bottom.
pub fn rows(study: &Study) -> Vec<Row> {
    let mut out = vec![section(format!(
        "Factors: {} → {} configurations (a add, d delete)",
        study.factors.len(),
        study.configurations()
    ))];
    for i in 0..study.factors.len() {
        out.push(row(
            format!("{}", char::from(b'a' + (i as u8 % 26))),
            vec![
                Field::FactorName(i),
                Field::FactorParam(i),
                Field::FactorLow(i),
                Field::FactorHigh(i),
                Field::FactorDist(i),
            ],
        ));
    }
    let varied = |p: Param| study.factors.iter().find(|f| f.param.conflicts_with(p));
    let note = match (
        varied(Param::SliderEncoder(None)),
        varied(Param::WristEncoder(None)),
    ) {
        (None, None) => "a: make one a factor".to_string(),
        (s, w) => s
            .into_iter()
            .chain(w)
            .map(|f| format!("{} varies {}", f.name, f.param))
            .collect::<Vec<_>>()
            .join(", "),
    };
    out.push(section(format!("Encoders ± ({note})")));
    out.push(row("slider mm", vec![Field::EncoderSlider]));
    out.push(row("wrist deg", vec![Field::EncoderWrist]));
    if !study.tolerances.is_empty() {
        out.push(section("Fixed tolerances ±"));
        for (i, t) in study.tolerances.iter().enumerate() {
            out.push(row(
                t.param.to_string(),
                vec![Field::ToleranceWidth(i), Field::ToleranceDist(i)],
            ));
        }
    }
    out.push(section("Monte Carlo"));
    out.push(row("positions", vec![Field::Positions]));
    out.push(row("samples", vec![Field::Samples]));
    out.push(row("replicates", vec![Field::Replicates]));
    out.push(row("seed", vec![Field::Seed]));
    out.push(row("common rn", vec![Field::CommonRandomNumbers]));
    out.push(section("Nominal geometry (mm, deg)"));
    out.push(row("link_length", (0..3).map(Field::LinkLength).collect()));
    out.push(row("rail_radius", (0..3).map(Field::RailRadius).collect()));
    out.push(row(
        "platform_rad",
        (0..3).map(Field::PlatformRadius).collect(),
    ));
    out.push(row("rail_angle", (0..3).map(Field::RailAngle).collect()));
    out.push(row("wrist_offset", vec![Field::WristOffset]));
    out.push(section("Working volume (mm, deg)"));
    out.push(row("radius", vec![Field::WorkspaceRadius]));
    out.push(row("z_min", vec![Field::ZMin]));
    out.push(row("z_max", vec![Field::ZMax]));
    out.push(row("wrist_tilt", vec![Field::WristTilt]));
    out
}

/// Whether Enter cycles the value instead of opening a text editor.
pub fn is_choice(field: Field) -> bool {
    matches!(
        field,
        Field::FactorDist(_) | Field::ToleranceDist(_) | Field::CommonRandomNumbers
    )
}

/// Numbers as the preset files write them: shortest round-trip form.
pub fn num(x: f64) -> String {
    format!("{x}")
}

/// The text of a cell.
pub fn text(study: &Study, field: Field) -> String {
    let g = &study.geometry;
    let w = &study.workspace;
    let mc = &study.monte_carlo;
    let factor = |i: usize| study.factors.get(i);
    let tol = |i: usize| study.tolerances.get(i);
    match field {
        Field::FactorName(i) => factor(i).map(|f| f.name.clone()).unwrap_or_default(),
        Field::FactorParam(i) => factor(i).map(|f| f.param.to_string()).unwrap_or_default(),
        Field::FactorLow(i) => factor(i).map(|f| num(f.low)).unwrap_or_default(),
        Field::FactorHigh(i) => factor(i).map(|f| num(f.high)).unwrap_or_default(),
        Field::FactorDist(i) => factor(i)
            .map(|f| f.distribution.name().to_string())
            .unwrap_or_default(),
        Field::EncoderSlider => num(study.encoders.slider_mm),
        Field::EncoderWrist => num(study.encoders.wrist_deg),
        Field::ToleranceWidth(i) => tol(i).map(|t| num(t.half_width)).unwrap_or_default(),
        Field::ToleranceDist(i) => tol(i)
            .map(|t| t.distribution.name().to_string())
            .unwrap_or_default(),
        Field::Positions => mc.positions.to_string(),
        Field::Samples => mc.samples.to_string(),
        Field::Replicates => mc.replicates.to_string(),
        Field::Seed => mc.seed.to_string(),
        Field::CommonRandomNumbers => if mc.common_random_numbers {
            "yes"
        } else {
            "no"
        }
        .to_string(),
        Field::LinkLength(i) => num(g.link_length_mm[i.min(2)]),
        Field::RailRadius(i) => num(g.rail_radius_mm[i.min(2)]),
        Field::PlatformRadius(i) => num(g.platform_radius_mm[i.min(2)]),
        Field::RailAngle(i) => num(g.rail_angle_deg[i.min(2)]),
        Field::WristOffset => num(g.wrist_offset_mm),
        Field::WorkspaceRadius => num(w.radius_mm),
        Field::ZMin => num(w.z_min_mm),
        Field::ZMax => num(w.z_max_mm),
        Field::WristTilt => num(w.wrist_tilt_deg),
    }
}

fn parse_f64(text: &str) -> Result<f64, String> {
    let t = text.trim();
    t.parse::<f64>()
        .map_err(|_| format!("`{t}` is not a number"))
}

fn parse_u32(text: &str) -> Result<u32, String> {
    let t = text.trim();
    t.parse::<u32>()
        .map_err(|_| format!("`{t}` is not a whole number in 0..={}", u32::MAX))
}

fn next_distribution(d: Distribution) -> Distribution {
    let all = Distribution::ALL;
    let i = all.iter().position(|x| *x == d).unwrap_or(0);
    all[(i + 1) % all.len()]
}

/// Writes `text` into `field` of `study`. Only parsing errors come back
/// here; the caller validates the whole study afterwards.
pub fn apply(study: &mut Study, field: Field, text: &str) -> Result<(), String> {
    let missing = || "that row no longer exists".to_string();
    match field {
        Field::FactorName(i) => {
            study.factors.get_mut(i).ok_or_else(missing)?.name = text.trim().to_string();
        }
        Field::FactorParam(i) => {
            let p = Param::parse(text)?;
            study.factors.get_mut(i).ok_or_else(missing)?.param = p;
        }
        Field::FactorLow(i) => {
            let x = parse_f64(text)?;
            study.factors.get_mut(i).ok_or_else(missing)?.low = x;
        }
        Field::FactorHigh(i) => {
            let x = parse_f64(text)?;
            study.factors.get_mut(i).ok_or_else(missing)?.high = x;
        }
        Field::FactorDist(i) => {
            let f = study.factors.get_mut(i).ok_or_else(missing)?;
            f.distribution = next_distribution(f.distribution);
        }
        Field::ToleranceDist(i) => {
            let t = study.tolerances.get_mut(i).ok_or_else(missing)?;
            t.distribution = next_distribution(t.distribution);
        }
        Field::ToleranceWidth(i) => {
            let x = parse_f64(text)?;
            study.tolerances.get_mut(i).ok_or_else(missing)?.half_width = x;
        }
        Field::EncoderSlider => study.encoders.slider_mm = parse_f64(text)?,
        Field::EncoderWrist => study.encoders.wrist_deg = parse_f64(text)?,
        Field::Positions => study.monte_carlo.positions = parse_u32(text)?,
        Field::Samples => study.monte_carlo.samples = parse_u32(text)?,
        Field::Replicates => study.monte_carlo.replicates = parse_u32(text)?,
        Field::Seed => {
            let t = text.trim();
            study.monte_carlo.seed = t
                .parse::<u64>()
                .map_err(|_| format!("`{t}` is not a whole number in 0..={}", u64::MAX))?;
        }
        Field::CommonRandomNumbers => {
            study.monte_carlo.common_random_numbers = !study.monte_carlo.common_random_numbers;
        }
        Field::LinkLength(i) => study.geometry.link_length_mm[i.min(2)] = parse_f64(text)?,
        Field::RailRadius(i) => study.geometry.rail_radius_mm[i.min(2)] = parse_f64(text)?,
        Field::PlatformRadius(i) => study.geometry.platform_radius_mm[i.min(2)] = parse_f64(text)?,
        Field::RailAngle(i) => study.geometry.rail_angle_deg[i.min(2)] = parse_f64(text)?,
        Field::WristOffset => study.geometry.wrist_offset_mm = parse_f64(text)?,
        Field::WorkspaceRadius => study.workspace.radius_mm = parse_f64(text)?,
        Field::ZMin => study.workspace.z_min_mm = parse_f64(text)?,
        Field::ZMax => study.workspace.z_max_mm = parse_f64(text)?,
        Field::WristTilt => study.workspace.wrist_tilt_deg = parse_f64(text)?,
    }
    Ok(())
}

fn unique_name(study: &Study, base: &str) -> String {
    if !study.factors.iter().any(|f| f.name == base) {
        return base.to_string();
    }
    (2..)
        .map(|n| format!("{base}{n}"))
        .find(|n| !study.factors.iter().any(|f| f.name == *n))
        .unwrap_or_else(|| base.to_string())
}

/// The factor `a` adds on `field`: an encoder row turns that encoder class
/// into a factor (low = its fixed value, high = twice it, or a small default
/// when it is 0); anywhere else the first parameter no factor or tolerance
/// varies yet.
pub fn new_factor(study: &Study, field: Option<Field>) -> Factor {
    let (param, base, fixed, default_high) = match field {
        Some(Field::EncoderSlider) => (
            Param::SliderEncoder(None),
            "enc_slider",
            study.encoders.slider_mm,
            0.01,
        ),
        Some(Field::EncoderWrist) => (
            Param::WristEncoder(None),
            "enc_wrist",
            study.encoders.wrist_deg,
            0.01,
        ),
        _ => {
            let mut candidates: Vec<Param> = Vec::new();
            for i in 0..3u8 {
                candidates.push(Param::LinkLength(Some(i)));
            }
            for i in 0..3u8 {
                candidates.push(Param::RailRadius(Some(i)));
            }
            for i in 0..3u8 {
                candidates.push(Param::PlatformRadius(Some(i)));
            }
            for i in 0..3u8 {
                candidates.push(Param::RailAngle(i));
            }
            candidates.push(Param::WristOffset);
            let used = |p: Param| {
                study.factors.iter().any(|f| f.param.conflicts_with(p))
                    || study.tolerances.iter().any(|t| t.param.conflicts_with(p))
            };
            let param = candidates
                .into_iter()
                .find(|p| !used(*p))
                .unwrap_or(Param::WristOffset);
            let low = 0.01;
            return Factor {
                name: unique_name(study, &format!("f{}", study.factors.len() + 1)),
                param,
                low,
                high: 0.05,
                distribution: Distribution::Uniform,
            };
        }
    };
    let (low, high) = if fixed > 0.0 {
        (fixed, 2.0 * fixed)
    } else {
        (0.0, default_high)
    };
    Factor {
        name: unique_name(study, base),
        param,
        low,
        high,
        distribution: Distribution::Uniform,
    }
}
