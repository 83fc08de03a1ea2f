//! The rules between settings, one validator per section. Each setting's
//! own rule (`≥ 0`, `from 1 to 1000`, …) is in its definition and checked
//! first, for the whole study; then these run in file order. Errors name
//! the key through the typed keys, and a factor by its name.

use super::calibration::MAX_PROBE_NOISE_MM;
use super::schema::{Def, InvalidStudy, KeyPath, Value};
use super::{
    CHAINS, Check, EncodersKey, Factor, FactorKey, GeometryKey, MAX_FACTORS, MAX_HISTOGRAM_SETS,
    MAX_SAMPLES, MonteCarloKey, Param, ROWS_PER_HISTOGRAM_SET, Study, StudyKey, WorkspaceKey,
};
use crate::analysis::names::check_name;
use crate::study::UntilKey;

/// Half-widths above this fraction of the dimension they perturb are refused:
/// they are not manufacturing tolerances any more and break the model.
const MAX_RELATIVE_TOLERANCE: f64 = 0.05;
/// Largest half-width of an angle (rail angle, wrist encoder), deg.
const MAX_ANGLE_DEG: f64 = 5.0;
/// Smallest non-zero half-width of a length, mm (1 nm): the errors are
/// differences of coordinates up to 10 m, resolved to about 10⁻¹² mm, so a
/// smaller tolerance would drown in rounding.
const MIN_HALF_WIDTH_MM: f64 = 1e-6;
/// Smallest non-zero half-width of an angle, deg (0.4 milliarcseconds).
const MIN_HALF_WIDTH_DEG: f64 = 1e-7;

/// A validator of the rules between the settings of one section.
type Validator = fn(&Study) -> Result<(), InvalidStudy>;

/// The section validators, in file order.
const SECTIONS: &[Validator] = &[
    names,
    geometry,
    super::six_rod::validate,
    workspace,
    monte_carlo,
    encoders,
    tolerances,
    factors,
    design,
    combined,
    super::calibration::validate,
    checks,
    costs,
    super::sobol::validate,
];

/// Most factors of a fractional design: one letter each in the labels.
const MAX_DESIGN_FACTORS: usize = 26;

/// The study's name and description are shown on terminals and written to
/// reports: no control characters (the description may have line breaks
/// and tabs).
fn names(study: &Study) -> Result<(), InvalidStudy> {
    for (key, text, allowed) in [
        (StudyKey::Name, &study.name, &[][..]),
        (StudyKey::Description, &study.description, &['\n', '\t'][..]),
    ] {
        if let Some(c) = text
            .chars()
            .find(|c| c.is_control() && !allowed.contains(c))
        {
            return Err(invalid(
                key,
                format!("contains the control character {c:?}; use plain text"),
            ));
        }
    }
    Ok(())
}

pub(super) fn validate(study: &Study) -> Result<(), InvalidStudy> {
    study.check(&Def::required(""), &KeyPath::root())?;
    SECTIONS.iter().try_for_each(|section| section(study))
}

fn at(key: StudyKey) -> KeyPath {
    KeyPath::of::<Study>(key)
}

fn invalid(key: StudyKey, message: impl Into<String>) -> InvalidStudy {
    InvalidStudy::new(at(key), message)
}

/// The rails must not be collinear: the three sphere centres would be on a
/// line and the forward kinematics degenerate.
fn geometry(study: &Study) -> Result<(), InvalidStudy> {
    let g = &study.geometry;
    let xy: Vec<(f64, f64)> = (0..CHAINS)
        .map(|i| {
            let a = g.rail_angle_deg[i].to_radians();
            let r = g.rail_radius_mm[i] - g.platform_radius_mm[i];
            (r * a.cos(), r * a.sin())
        })
        .collect();
    let area =
        (xy[1].0 - xy[0].0) * (xy[2].1 - xy[0].1) - (xy[2].0 - xy[0].0) * (xy[1].1 - xy[0].1);
    let scale = g.rail_radius_mm.iter().fold(0.0f64, |m, r| m.max(*r));
    if area.abs() < 1e-3 * scale * scale {
        return Err(invalid(
            StudyKey::Geometry(GeometryKey::RailAngle),
            "the three rails (minus the platform offsets) are collinear; the platform position is undetermined",
        ));
    }
    Ok(())
}

fn workspace(study: &Study) -> Result<(), InvalidStudy> {
    let (g, w) = (&study.geometry, &study.workspace);
    let z_min = StudyKey::Workspace(WorkspaceKey::ZMin);
    if w.z_min_mm <= 0.0 {
        return Err(invalid(
            z_min,
            format!(
                "must be > 0 mm (got {:?} mm): heights are measured up from the rail base, \
                 and the tilt angles atan(e / p'_z) need the platform above it",
                w.z_min_mm
            ),
        ));
    }
    if w.z_min_mm >= w.z_max_mm {
        return Err(invalid(
            z_min,
            format!(
                "must be below workspace.z_max (got z_min = {:?} mm, z_max = {:?} mm)",
                w.z_min_mm, w.z_max_mm
            ),
        ));
    }
    for (i, &reach) in study.worst_reach_mm().iter().enumerate() {
        // Keep the links at least ~10° above horizontal everywhere: near
        // 0° the forward kinematics is singular and errors explode.
        let max_reach = g.link_length_mm[i] * 10f64.to_radians().cos();
        if reach >= max_reach {
            return Err(invalid(
                StudyKey::Workspace(WorkspaceKey::Radius),
                format!(
                    "the nominal robot cannot reach the working volume: chain {} needs a horizontal \
                     reach of {:.2} mm (|rail_radius − platform_radius| + radius) but link_length = {} mm \
                     allows at most {:.2} mm (link 10° above horizontal); use radius < {:.2} mm",
                    i + 1,
                    reach,
                    g.link_length_mm[i],
                    max_reach,
                    (max_reach - (g.rail_radius_mm[i] - g.platform_radius_mm[i]).abs()).max(0.0)
                ),
            ));
        }
    }
    Ok(())
}

fn monte_carlo(study: &Study) -> Result<(), InvalidStudy> {
    let mc = &study.monte_carlo;
    let slots = u64::from(mc.replicates) * study.configurations() as u64;
    // a study of more responses than the bound is sized for (six rods and
    // the wrist: 11) is allowed proportionally fewer sets
    let rows = study.responses().len() as u64;
    let most = if rows > ROWS_PER_HISTOGRAM_SET {
        MAX_HISTOGRAM_SETS * ROWS_PER_HISTOGRAM_SET / rows
    } else {
        MAX_HISTOGRAM_SETS
    };
    if slots > most {
        return Err(invalid(
            StudyKey::MonteCarlo(MonteCarloKey::Replicates),
            format!(
                "replicates × configurations = {slots} is more than {most}: every one keeps \
                 a histogram per response (and two per worker thread), so use fewer replicates or factors"
            ),
        ));
    }
    if u128::from(mc.positions) * u128::from(mc.samples) * u128::from(slots)
        > u128::from(MAX_SAMPLES)
    {
        return Err(invalid(
            StudyKey::MonteCarlo(MonteCarloKey::Samples),
            format!(
                "configurations × replicates × positions × samples is more than {MAX_SAMPLES:e}"
            ),
        ));
    }
    if let Some(until) = &mc.until {
        let key = |k: UntilKey| StudyKey::MonteCarlo(MonteCarloKey::Until(k));
        let angle = until.response.unit() == "arcsec";
        if !study.responses().contains(&until.response) {
            return Err(invalid(
                key(UntilKey::Response),
                format!(
                    "{} is not a response of this study (it has {})",
                    until.response,
                    study
                        .responses()
                        .iter()
                        .map(|r| r.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
        let (given, wrong) = if angle {
            (until.tolerance_arcsec, until.tolerance_um)
        } else {
            (until.tolerance_um, until.tolerance_arcsec)
        };
        let (right_key, wrong_key) = if angle {
            (UntilKey::ToleranceArcsec, UntilKey::ToleranceUm)
        } else {
            (UntilKey::ToleranceUm, UntilKey::ToleranceArcsec)
        };
        if wrong.is_some() {
            return Err(invalid(
                key(wrong_key),
                format!(
                    "{} is in {}: give the tolerance as {}",
                    until.response,
                    until.response.unit(),
                    if angle {
                        "tolerance_arcsec"
                    } else {
                        "tolerance_um"
                    }
                ),
            ));
        }
        if given.is_none() {
            return Err(invalid(
                key(right_key),
                format!(
                    "missing: the largest 95 % half-width of {} {}, in {}",
                    until.response,
                    until.statistic,
                    until.response.unit()
                ),
            ));
        }
    }
    Ok(())
}

/// The fixed encoder accuracies follow the rule of every other half-width.
fn encoders(study: &Study) -> Result<(), InvalidStudy> {
    let e = &study.encoders;
    check_magnitude(
        study,
        &at(StudyKey::Encoders(EncodersKey::Slider)),
        Param::SliderEncoder(None),
        e.slider_mm,
    )?;
    check_magnitude(
        study,
        &at(StudyKey::Encoders(EncodersKey::Wrist)),
        Param::WristEncoder(None),
        e.wrist_deg,
    )
}

fn tolerances(study: &Study) -> Result<(), InvalidStudy> {
    for (i, t) in study.tolerances.iter().enumerate() {
        let key = at(StudyKey::Tolerances).param(t.param);
        check_magnitude(study, &key, t.param, t.half_width)?;
        if let Some(other) = study.tolerances[..i]
            .iter()
            .find(|o| o.param.conflicts_with(t.param))
        {
            return Err(InvalidStudy::new(
                key,
                format!("`{}` and `{}` name the same quantity", other.param, t.param),
            ));
        }
    }
    Ok(())
}

/// The path of `key` of factor `i`, named by the factor's name.
fn factor_key(study: &Study, i: usize, key: FactorKey) -> KeyPath {
    let label = study.factors.get(i).and_then(Factor::label);
    at(StudyKey::Factors).element(i, label).then::<Factor>(key)
}

fn factors(study: &Study) -> Result<(), InvalidStudy> {
    let factors = &study.factors;
    if study.design.is_none() && factors.len() > MAX_FACTORS {
        return Err(invalid(
            StudyKey::Factors,
            format!(
                "at most {MAX_FACTORS} factors in a full design (2^{MAX_FACTORS} configurations), got {}; \
                 a fraction ([design]) takes up to {MAX_DESIGN_FACTORS}",
                factors.len()
            ),
        ));
    }
    if factors.len() > MAX_DESIGN_FACTORS {
        return Err(invalid(
            StudyKey::Factors,
            format!(
                "at most {MAX_DESIGN_FACTORS} factors, got {}",
                factors.len()
            ),
        ));
    }
    for (i, f) in factors.iter().enumerate() {
        let key = |k| factor_key(study, i, k);
        check_name(&f.name).map_err(|m| InvalidStudy::new(key(FactorKey::Name), m))?;
        if let Some(j) = factors[..i].iter().position(|o| o.name == f.name) {
            return Err(InvalidStudy::new(
                key(FactorKey::Name),
                format!(
                    "duplicate factor name `{}` (factors {} and {} have it)",
                    f.name,
                    j + 1,
                    i + 1
                ),
            ));
        }
        check_magnitude(study, &key(FactorKey::Low), f.param, f.low)?;
        check_magnitude(study, &key(FactorKey::High), f.param, f.high)?;
        if f.low == f.high {
            return Err(InvalidStudy::new(
                key(FactorKey::High),
                format!(
                    "low and high are both {}; a factor needs two different levels",
                    f.low
                ),
            ));
        }
        if let Some(other) = factors[..i]
            .iter()
            .find(|o| o.param.conflicts_with(f.param))
        {
            return Err(InvalidStudy::new(
                key(FactorKey::Param),
                format!("`{}` is already varied by factor `{}`", f.param, other.name),
            ));
        }
        if let Some(t) = study
            .tolerances
            .iter()
            .find(|t| t.param.conflicts_with(f.param))
        {
            return Err(InvalidStudy::new(
                key(FactorKey::Param),
                format!(
                    "`{}` is both a factor and a fixed tolerance (`tolerances.\"{}\"`); remove one",
                    f.param, t.param
                ),
            ));
        }
    }
    Ok(())
}

/// A common-mode error (`link_length`) and a chain's own (`link_length[1]`)
/// add: together they must keep within the same 5 % as each alone.
fn combined(study: &Study) -> Result<(), InvalidStudy> {
    // the largest half-width of each parameter, and the key it comes from
    let mut largest: Vec<(Param, f64, KeyPath)> = study
        .tolerances
        .iter()
        .map(|t| {
            (
                t.param,
                t.half_width,
                at(StudyKey::Tolerances).param(t.param),
            )
        })
        .collect();
    for (i, f) in study.factors.iter().enumerate() {
        let (value, key) = if f.high >= f.low {
            (f.high, FactorKey::High)
        } else {
            (f.low, FactorKey::Low)
        };
        largest.push((f.param, value, factor_key(study, i, key)));
    }
    for (param, individual, key) in &largest {
        let common = match *param {
            Param::LinkLength(Some(_)) => Param::LinkLength(None),
            Param::RailRadius(Some(_)) => Param::RailRadius(None),
            Param::PlatformRadius(Some(_)) => Param::PlatformRadius(None),
            Param::Endstop(Some(_)) => Param::Endstop(None),
            Param::RailLeanRadial(Some(_)) => Param::RailLeanRadial(None),
            Param::RailLeanTangential(Some(_)) => Param::RailLeanTangential(None),
            Param::RodMismatch(Some(_)) => Param::RodMismatch(None),
            Param::CarriageSpacing(Some(_)) => Param::CarriageSpacing(None),
            Param::PlatformSpacing(Some(_)) => Param::PlatformSpacing(None),
            _ => continue,
        };
        if let Some((_, shared, shared_key)) = largest.iter().find(|(p, ..)| *p == common) {
            check_magnitude(study, key, *param, individual + shared).map_err(|e| {
                InvalidStudy::new(
                    key.clone(),
                    format!(
                        "together with the common-mode {} ({shared:?}), which adds to it: {}",
                        shared_key.quoted(),
                        e.message
                    ),
                )
            })?;
        }
    }
    Ok(())
}

/// The design must be buildable: its generators name known factors, its
/// runs are in the catalogue, and it has at most 2^12 configurations.
fn design(study: &Study) -> Result<(), InvalidStudy> {
    let design = study.design()?;
    if design.runs() > 1 << MAX_FACTORS {
        return Err(invalid(
            StudyKey::Design(super::design::DesignKey::Runs),
            format!(
                "{} runs: at most {} configurations",
                design.runs(),
                1 << MAX_FACTORS
            ),
        ));
    }
    Ok(())
}

fn checks(study: &Study) -> Result<(), InvalidStudy> {
    let simulated = study.responses();
    for (i, c) in study.checks.iter().enumerate() {
        if !simulated.contains(&c.response) {
            let why = if c.response == super::Response::Ed {
                "`ed` needs a calibration method"
            } else {
                "no wrist encoder error is set"
            };
            return Err(InvalidStudy::new(
                at(StudyKey::Checks)
                    .element(i, None)
                    .key(Check::response_def().key),
                format!("`{}` is not simulated by this study ({why})", c.response),
            ));
        }
    }
    Ok(())
}

/// The cost settings of the factors (`deltatol optimize`), see `cost.rs`.
fn costs(study: &Study) -> Result<(), InvalidStudy> {
    super::cost::costs(study, |key, param, half_width| {
        check_magnitude(study, key, param, half_width)
    })
}

/// A half-width of `param` must be a tolerance: at most 5 % of the
/// dimension it perturbs, or 5° for angles.
pub(super) fn check_magnitude(
    study: &Study,
    key: &KeyPath,
    param: Param,
    half_width: f64,
) -> Result<(), InvalidStudy> {
    let g = &study.geometry;
    let min_of = |v: &[f64; CHAINS], i: Option<u8>| match i {
        Some(i) => v[usize::from(i)],
        None => v.iter().fold(f64::INFINITY, |m, x| m.min(*x)),
    };
    let (reference, what) = match param {
        Param::LinkLength(i) => (min_of(&g.link_length_mm, i), "the link length"),
        Param::RailRadius(i) => (min_of(&g.rail_radius_mm, i), "the rail radius"),
        // the platform radius itself, unless it is 0 (joints at the centre)
        Param::PlatformRadius(i) if min_of(&g.platform_radius_mm, i) > 0.0 => {
            (min_of(&g.platform_radius_mm, i), "the platform radius")
        }
        Param::PlatformRadius(i) => (min_of(&g.rail_radius_mm, i), "the rail radius"),
        Param::WristOffset => (g.wrist_offset_mm, "the wrist offset"),
        Param::SliderEncoder(_) | Param::Endstop(_) => {
            (min_of(&g.link_length_mm, None), "the link length")
        }
        // rod a minus rod b: a fraction of the rods themselves
        Param::RodMismatch(i) => (min_of(&g.link_length_mm, i), "the link length"),
        // the six-rod rules (run before these) make sure a spacing exists
        Param::CarriageSpacing(i) | Param::PlatformSpacing(i) => (
            min_of(&g.rod_spacing_mm.unwrap_or([f64::INFINITY; CHAINS]), i),
            "the rod spacing",
        ),
        Param::ProbeNoise => {
            if half_width > MAX_PROBE_NOISE_MM {
                return Err(InvalidStudy::new(
                    key.clone(),
                    format!(
                        "must be from 0 to {MAX_PROBE_NOISE_MM} mm (got {half_width:?}): a probe that \
                         scatters more cannot calibrate"
                    ),
                ));
            }
            (f64::INFINITY, "")
        }
        Param::RailAngle(_)
        | Param::WristEncoder(_)
        | Param::TowerAngle(_)
        | Param::BedTilt(_)
        | Param::RailLeanRadial(_)
        | Param::RailLeanTangential(_) => {
            if half_width > MAX_ANGLE_DEG {
                return Err(InvalidStudy::new(
                    key.clone(),
                    format!("must be from 0 to {MAX_ANGLE_DEG} deg (got {half_width:?})"),
                ));
            }
            if half_width > 0.0 && half_width < MIN_HALF_WIDTH_DEG {
                return Err(InvalidStudy::new(
                    key.clone(),
                    format!(
                        "{half_width:?} deg is below the resolution of the computation; \
                         use 0 (exact) or at least {MIN_HALF_WIDTH_DEG:e} deg"
                    ),
                ));
            }
            return Ok(());
        }
    };
    if half_width > 0.0 && half_width < MIN_HALF_WIDTH_MM {
        return Err(InvalidStudy::new(
            key.clone(),
            format!(
                "{half_width:?} mm is below the resolution of the computation; \
                 use 0 (exact) or at least {MIN_HALF_WIDTH_MM:e} mm"
            ),
        ));
    }
    let max = MAX_RELATIVE_TOLERANCE * reference;
    if half_width > max {
        return Err(InvalidStudy::new(
            key.clone(),
            format!(
                "{half_width:?} mm is more than 5 % of {what} ({reference:?} mm); allowed 0 to {max:?} mm"
            ),
        ));
    }
    Ok(())
}
