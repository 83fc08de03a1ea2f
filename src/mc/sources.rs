//! The independent sources of random error of a study, in kernel units.
//!
//! A source is one independent random variable: a geometric tolerance
//! (`link_length` is one common-mode source acting on three chains,
//! `link_length[2]` acts on one), or one encoder reading (the class form
//! `slider_encoder` becomes three independent sources with one half-width).
//! A perturbed quantity is the sum of its sources' contributions, each the
//! unit draw times the configuration's half-width.

use crate::mc::sampling::key_of;
use crate::study::{CHAINS, Distribution, Param, WRIST_JOINTS};

/// Perturbed quantities, in kernel units (mm, rad).
pub mod quantity {
    pub const LINK: usize = 0;
    pub const RAIL_RADIUS: usize = 3;
    pub const PLATFORM_RADIUS: usize = 6;
    pub const RAIL_ANGLE: usize = 9;
    pub const WRIST_OFFSET: usize = 12;
    pub const SLIDER: usize = 13;
    pub const WRIST_JOINT: usize = 16;
    /// The uncalibrated kernel's quantities end here; those below exist
    /// only in a calibrated study.
    pub const COUNT: usize = 18;
    pub const ENDSTOP: usize = 18;
    pub const TOWER_ANGLE: usize = 21;
    pub const BED_TILT: usize = 24;
    pub const PROBE_NOISE: usize = 26;
    /// Every quantity, calibrated studies' included.
    pub const ALL: usize = 27;
}

#[derive(Clone, Debug)]
pub struct Source {
    /// The atomic parameter (encoder classes are expanded to single encoders).
    pub param: Param,
    /// Stream key, from the parameter name.
    pub key: u64,
    pub distribution: Distribution,
    /// Quantities this source adds to.
    pub quantities: Vec<usize>,
    /// Half-width per configuration, kernel units (mm or rad).
    pub scale: Vec<f64>,
}

impl Source {
    /// The sources of `param` (one, or one per encoder of a class) with
    /// half-widths `scale` per configuration in user units (mm, deg).
    pub(crate) fn of(param: Param, distribution: Distribution, scale: &[f64]) -> Vec<Source> {
        let units = to_kernel_units(param);
        atomic(param)
            .into_iter()
            .map(|p| Source {
                param: p,
                key: key_of(&p.to_string()),
                distribution,
                quantities: quantities_of(p),
                scale: scale.iter().map(|s| s * units).collect(),
            })
            .collect()
    }
}

fn quantities_of(param: Param) -> Vec<usize> {
    use quantity::*;
    let chains = |base: usize, i: Option<u8>| match i {
        Some(i) => vec![base + usize::from(i)],
        None => (0..CHAINS).map(|k| base + k).collect(),
    };
    match param {
        Param::LinkLength(i) => chains(LINK, i),
        Param::RailRadius(i) => chains(RAIL_RADIUS, i),
        Param::PlatformRadius(i) => chains(PLATFORM_RADIUS, i),
        Param::RailAngle(i) => vec![RAIL_ANGLE + usize::from(i)],
        Param::WristOffset => vec![WRIST_OFFSET],
        Param::SliderEncoder(i) => chains(SLIDER, i),
        Param::WristEncoder(Some(j)) => vec![WRIST_JOINT + usize::from(j)],
        Param::WristEncoder(None) => (0..WRIST_JOINTS).map(|j| WRIST_JOINT + j).collect(),
        Param::Endstop(i) => chains(ENDSTOP, i),
        Param::TowerAngle(i) => vec![TOWER_ANGLE + usize::from(i)],
        Param::BedTilt(Some(k)) => vec![BED_TILT + usize::from(k)],
        Param::BedTilt(None) => vec![BED_TILT, BED_TILT + 1],
        Param::ProbeNoise => vec![PROBE_NOISE],
    }
}

/// Expands an encoder class into single encoders; geometric params stay.
fn atomic(param: Param) -> Vec<Param> {
    match param {
        Param::SliderEncoder(None) => (0..CHAINS as u8)
            .map(|i| Param::SliderEncoder(Some(i)))
            .collect(),
        Param::WristEncoder(None) => (0..WRIST_JOINTS as u8)
            .map(|j| Param::WristEncoder(Some(j)))
            .collect(),
        Param::BedTilt(None) => (0..2u8).map(|k| Param::BedTilt(Some(k))).collect(),
        p => vec![p],
    }
}

/// Factor from user units (mm, deg) to kernel units (mm, rad).
fn to_kernel_units(param: Param) -> f64 {
    if param.is_angle() {
        std::f64::consts::PI / 180.0
    } else {
        1.0
    }
}
