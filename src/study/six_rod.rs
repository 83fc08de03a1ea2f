//! The rules of `[geometry] model` and `rod_spacing` (docs/six-rod.md):
//! a `six_rod` study needs the pairs' spacing; the pairs of neighbouring
//! chains must not collide at the platform; and a pair's errors
//! (`rod_mismatch`, `carriage_spacing`, `platform_spacing`) mean nothing
//! in a `parallelogram` study, where each chain is one ideal link.
//! The parameters' magnitudes (5 % of the rod or of the spacing, 5° of
//! lean) are `validate::check_magnitude`'s, with every other half-width.

use super::schema::{InvalidStudy, KeyPath};
use super::{CHAINS, Factor, FactorKey, GeometryKey, Model, Param, Study, StudyKey};

fn spacing_key() -> KeyPath {
    KeyPath::of::<Study>(StudyKey::Geometry(GeometryKey::RodSpacing))
}

pub(super) fn validate(study: &Study) -> Result<(), InvalidStudy> {
    let g = &study.geometry;
    match (g.model(), &g.rod_spacing_mm) {
        (Model::SixRod, None) => {
            return Err(InvalidStudy::new(
                spacing_key(),
                "missing: a `six_rod` platform needs the centre-to-centre distance of each pair \
                 of rods (mm, one number or one per chain)",
            ));
        }
        (_, Some(spacing)) => collisions(study, spacing)?,
        (Model::Parallelogram, None) => {}
    }
    if g.model() == Model::Parallelogram {
        pair_parameters(study)?;
    }
    Ok(())
}

/// The angle (rad) about the platform's centre from pair i's centre line
/// to its outer joints: atan2(d/2, Rp).
fn half_angle(spacing_mm: f64, platform_radius_mm: f64) -> f64 {
    (0.5 * spacing_mm).atan2(platform_radius_mm)
}

/// Neighbouring pairs collide at the platform when their nearest joints
/// pass each other around its centre: the two half-angles of the pairs add
/// up to the angle between the chains or more.
fn collisions(study: &Study, spacing: &[f64; CHAINS]) -> Result<(), InvalidStudy> {
    let g = &study.geometry;
    let mut order: Vec<usize> = (0..CHAINS).collect();
    let angle = |i: usize| g.rail_angle_deg[i].rem_euclid(360.0);
    order.sort_by(|a, b| angle(*a).total_cmp(&angle(*b)));
    for k in 0..CHAINS {
        let (i, j) = (order[k], order[(k + 1) % CHAINS]);
        let gap_deg = (angle(j) - angle(i)).rem_euclid(360.0);
        let used = half_angle(spacing[i], g.platform_radius_mm[i])
            + half_angle(spacing[j], g.platform_radius_mm[j]);
        if used >= gap_deg.to_radians() {
            // equal pairs fit below 2·Rp·tan(gap/2)
            let rp = g.platform_radius_mm[i].min(g.platform_radius_mm[j]);
            let most = 2.0 * rp * (0.5 * gap_deg.to_radians()).tan();
            return Err(InvalidStudy::new(
                spacing_key(),
                format!(
                    "the pairs of chains {} and {} collide at the platform: their nearest joints \
                     are {:.1}° and {:.1}° from their chains' centre lines, which are {gap_deg:.1}° \
                     apart (platform_radius = {} and {} mm); use rod_spacing < {most:.2} mm",
                    i + 1,
                    j + 1,
                    half_angle(spacing[i], g.platform_radius_mm[i]).to_degrees(),
                    half_angle(spacing[j], g.platform_radius_mm[j]).to_degrees(),
                    g.platform_radius_mm[i],
                    g.platform_radius_mm[j],
                ),
            ));
        }
    }
    Ok(())
}

/// A parallelogram study names no error of a pair of rods.
fn pair_parameters(study: &Study) -> Result<(), InvalidStudy> {
    let message = |p: Param| {
        format!(
            "`{p}` is an error of a chain's pair of rods, which the parallelogram model does not \
             have: it needs `[geometry] model = \"six_rod\"` (and `rod_spacing`)"
        )
    };
    if let Some(t) = study.tolerances.iter().find(|t| t.param.is_six_rod()) {
        return Err(InvalidStudy::new(
            KeyPath::of::<Study>(StudyKey::Tolerances).param(t.param),
            message(t.param),
        ));
    }
    if let Some((i, f)) = study
        .factors
        .iter()
        .enumerate()
        .find(|(_, f)| f.param.is_six_rod())
    {
        return Err(InvalidStudy::new(
            KeyPath::of::<Study>(StudyKey::Factors)
                .element(i, Some(&f.name))
                .then::<Factor>(FactorKey::Param),
            message(f.param),
        ));
    }
    Ok(())
}
