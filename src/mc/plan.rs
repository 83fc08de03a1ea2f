//! Compiles a [`Study`] into what the kernel evaluates: the nominal robot,
//! the independent sources of random error, and for every configuration the
//! half-width (scale) of every source.
//!
//! A source is one independent random variable: a geometric tolerance
//! (`link_length` is one common-mode source acting on three chains,
//! `link_length[2]` acts on one), or one encoder reading (the class form
//! `slider_encoder` becomes three independent sources with one half-width).
//! A perturbed quantity is the sum of its sources' contributions, each the
//! unit draw times the configuration's half-width.

use crate::kinematics::Robot;
use crate::mc::sampling::{key_of, mix64};
use crate::study::{CHAINS, Distribution, Param, Response, Study, WRIST_JOINTS};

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

/// What the kernels evaluate for a study.
///
/// For a calibrated study (robot-major, see [`crate::mc::calibrated`]) the
/// schedule's roles are swapped: `positions` holds the robots per
/// replicate (the study's `samples`) and `samples` the targets per robot
/// (the study's `positions`).
#[derive(Clone, Debug)]
pub struct Plan {
    pub robot: Robot,
    /// (sin, cos) of each platform joint angle, once per run.
    pub joint_sin_cos: [(f64, f64); 3],
    pub radius_mm: f64,
    pub z_min_mm: f64,
    pub z_max_mm: f64,
    pub wrist_tilt_rad: f64,
    pub responses: Vec<Response>,
    pub configs: usize,
    pub positions: u32,
    pub samples: u32,
    pub replicates: u32,
    pub seed: u64,
    pub common_random_numbers: bool,
    pub sources: Vec<Source>,
    /// Whether any rail angle is perturbed in any configuration (the kernel
    /// then evaluates the rail directions per trial).
    pub angles: bool,
    /// Whether wrist responses are evaluated.
    pub wrist: bool,
    /// Stream key of each configuration when common random numbers are off:
    /// a hash of every source's key, distribution and half-width in that
    /// configuration, so it names the configuration by content.
    pub config_keys: Vec<u64>,
    /// A calibrated study's calibration (`None`: the study is not
    /// calibrated).
    pub calibration: Option<Box<crate::mc::calibrated::CalibratedPlan>>,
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
pub(crate) fn atomic(param: Param) -> Vec<Param> {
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

impl Plan {
    /// Compiles a study that has passed [`Study::validate`].
    pub fn new(study: &Study) -> Plan {
        let configs = study.configurations();
        let mut sources: Vec<Source> = Vec::new();
        fn add(
            sources: &mut Vec<Source>,
            param: Param,
            distribution: Distribution,
            scale: Vec<f64>,
        ) {
            let units = to_kernel_units(param);
            for p in atomic(param) {
                sources.push(Source {
                    param: p,
                    key: key_of(&p.to_string()),
                    distribution,
                    quantities: quantities_of(p),
                    scale: scale.iter().map(|s| s * units).collect(),
                });
            }
        }
        for t in &study.tolerances {
            add(
                &mut sources,
                t.param,
                t.distribution,
                vec![t.half_width; configs],
            );
        }
        let run_levels = study.run_levels();
        for (j, f) in study.factors.iter().enumerate() {
            let scale = run_levels
                .iter()
                .map(|mask| f.half_width(mask >> j & 1 == 1))
                .collect();
            add(&mut sources, f.param, f.distribution, scale);
        }
        let named = |p: Param, sources: &[Source]| sources.iter().any(|s| s.param == p);
        for i in 0..CHAINS as u8 {
            let p = Param::SliderEncoder(Some(i));
            if !named(p, &sources) {
                add(
                    &mut sources,
                    p,
                    Distribution::Uniform,
                    vec![study.encoders.slider_mm; configs],
                );
            }
        }
        for j in 0..WRIST_JOINTS as u8 {
            let p = Param::WristEncoder(Some(j));
            if !named(p, &sources) {
                add(
                    &mut sources,
                    p,
                    Distribution::Uniform,
                    vec![study.encoders.wrist_deg; configs],
                );
            }
        }
        // A calibrated study's probe noise: `[calibration] probe_noise` is
        // the σ of a normal distribution (half-width 3σ), unless a factor
        // or tolerance names `probe_noise`.
        if let Some(c) = study.calibrated()
            && !named(Param::ProbeNoise, &sources)
        {
            add(
                &mut sources,
                Param::ProbeNoise,
                Distribution::Normal,
                vec![3.0 * c.probe_noise_mm; configs],
            );
        }
        // Sources that are exact everywhere draw nothing.
        sources.retain(|s| s.scale.iter().any(|x| *x != 0.0));
        let angles = sources.iter().any(|s| {
            s.quantities
                .iter()
                .any(|q| (quantity::RAIL_ANGLE..quantity::RAIL_ANGLE + CHAINS).contains(q))
        });
        let config_keys = (0..configs)
            .map(|c| {
                // a source at half-width 0 contributes nothing, and is absent
                // from the exported configuration: it must not enter the key
                let mut parts: Vec<(u64, u64)> = sources
                    .iter()
                    .filter(|s| s.scale[c] != 0.0)
                    .map(|s| (s.key ^ (s.distribution as u64) << 56, s.scale[c].to_bits()))
                    .collect();
                parts.sort_unstable();
                parts.iter().fold(0x636f_6e66_6967_0001u64, |h, (k, v)| {
                    mix64(mix64(h ^ k) ^ v)
                })
            })
            .collect();
        let responses = study.responses();
        let wrist = responses.contains(&Response::WristRoll);
        let w = &study.workspace;
        let mc = &study.monte_carlo;
        let calibration = crate::mc::calibrated::CalibratedPlan::new(study, &sources).map(Box::new);
        // robot-major: robots are the schedule's positions
        let (positions, samples) = if calibration.is_some() {
            (mc.samples, mc.positions)
        } else {
            (mc.positions, mc.samples)
        };
        Plan {
            joint_sin_cos: {
                let robot = Robot::nominal(&study.geometry);
                std::array::from_fn(|i| robot.joint_angle_rad[i].sin_cos())
            },
            robot: Robot::nominal(&study.geometry),
            radius_mm: w.radius_mm,
            z_min_mm: w.z_min_mm,
            z_max_mm: w.z_max_mm,
            wrist_tilt_rad: w.wrist_tilt_deg.to_radians(),
            responses,
            configs,
            positions,
            samples,
            replicates: mc.replicates,
            seed: mc.seed,
            common_random_numbers: mc.common_random_numbers,
            sources,
            angles,
            wrist,
            config_keys,
            calibration,
        }
    }

    /// Rows of the statistics table per configuration: the responses, and
    /// a calibrated study's further rows ([`crate::mc::calibrated::Rows`]).
    pub fn rows(&self) -> usize {
        self.calibration
            .as_ref()
            .map_or(self.responses.len(), |c| c.rows.count())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{Factor, Tolerance};

    #[test]
    fn encoder_classes_expand_and_factors_scale_per_configuration() {
        let study = Study {
            name: "t".into(),
            factors: vec![Factor {
                name: "q".into(),
                param: Param::SliderEncoder(None),
                low: 0.005,
                high: 0.015,
                distribution: Distribution::Uniform,
                ..Default::default()
            }],
            tolerances: vec![Tolerance {
                param: Param::LinkLength(None),
                half_width: 0.01,
                distribution: Distribution::Normal,
            }],
            ..Study::default()
        };
        let plan = Plan::new(&study);
        assert_eq!(plan.configs, 2);
        let link = plan
            .sources
            .iter()
            .find(|s| s.param == Param::LinkLength(None))
            .unwrap();
        assert_eq!(link.quantities, vec![0, 1, 2]);
        assert_eq!(link.scale, vec![0.01, 0.01]);
        let sliders: Vec<_> = plan
            .sources
            .iter()
            .filter(|s| matches!(s.param, Param::SliderEncoder(_)))
            .collect();
        assert_eq!(sliders.len(), 3);
        assert_eq!(sliders[1].scale, vec![0.005, 0.015]);
        assert_eq!(sliders[1].quantities, vec![quantity::SLIDER + 1]);
        assert!(!plan.wrist && !plan.angles);
    }

    #[test]
    fn degrees_become_radians() {
        let mut study = Study {
            name: "t".into(),
            ..Study::default()
        };
        study.encoders.wrist_deg = 1.0;
        study.tolerances.push(Tolerance {
            param: Param::RailAngle(1),
            half_width: 0.5,
            distribution: Distribution::Uniform,
        });
        let plan = Plan::new(&study);
        assert!(plan.wrist && plan.angles);
        let a = plan
            .sources
            .iter()
            .find(|s| s.param == Param::RailAngle(1))
            .unwrap();
        assert!((a.scale[0] - 0.5f64.to_radians()).abs() < 1e-18);
        let w = plan
            .sources
            .iter()
            .filter(|s| matches!(s.param, Param::WristEncoder(_)))
            .count();
        assert_eq!(w, 2);
    }
}
