//! Compiles a [`Study`] into what the kernels evaluate: the nominal robot,
//! the independent sources of random error (`mc::sources`), for
//! every configuration the half-width (scale) of every source, and the
//! model a trial is ([`ModelPlan`]), chosen here once.

pub(crate) mod calibrated;

use crate::kinematics::Robot;
use crate::mc::plan::calibrated::CalibratedPlan;
use crate::mc::sampling::mix64;
pub use crate::mc::sources::{Source, quantity};
use crate::mc::table::Layout;
use crate::study::{
    CHAINS, Distribution, MonteCarlo, Param, ProbeNoise, Response, Study, WRIST_JOINTS,
};

/// The model a study's trials are drawn from, decided when the study is
/// compiled: every job reaches its kernel through it
/// (the `Model` trait of `mc::model`, dispatched by `Plan::with_model`).
#[derive(Clone, Debug)]
pub enum ModelPlan {
    /// Position-major: a trial is a draw of every source at a target
    /// position (`mc::plain`).
    Plain(Plain),
    /// Robot-major: a trial is a robot, probed, fitted and commanded to its
    /// targets ([`crate::mc::calibrated`]).
    Calibrated(Box<CalibratedPlan>),
}

/// The plain model of the delta robot and its wrist (what it needs is in
/// the [`Plan`] itself).
#[derive(Clone, Copy, Debug)]
pub struct Plain;

impl ModelPlan {
    /// The model of `study`, with the plan's `sources`.
    fn of(study: &Study, sources: &[Source]) -> ModelPlan {
        match CalibratedPlan::new(study, sources) {
            Some(cal) => ModelPlan::Calibrated(Box::new(cal)),
            None => ModelPlan::Plain(Plain),
        }
    }

    /// (clusters, trials per cluster) of `mc`: positions and trials per
    /// position, or a calibrated study's robots and targets per robot.
    fn clusters(&self, mc: &MonteCarlo) -> (u32, u32) {
        match self {
            ModelPlan::Plain(_) => (mc.positions, mc.samples),
            ModelPlan::Calibrated(_) => (mc.samples, mc.positions),
        }
    }

    /// Rows of the statistics table per configuration for `responses`
    /// responses.
    fn rows(&self, responses: usize) -> usize {
        match self {
            ModelPlan::Plain(_) => responses,
            ModelPlan::Calibrated(cal) => cal.rows.count(),
        }
    }
}

/// What the kernels evaluate for a study.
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
    /// Independent clusters of trials per replicate, which the schedule cuts
    /// into rounds and blocks: the target positions (`monte_carlo.positions`),
    /// or a calibrated study's robots (`monte_carlo.samples`).
    pub clusters: u32,
    /// Trials per cluster: trials per position (`monte_carlo.samples`), or a
    /// calibrated study's targets per robot (`monte_carlo.positions`).
    pub trials_per_cluster: u32,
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
    /// The model of a trial.
    pub model: ModelPlan,
    /// Rows of the statistics table per configuration.
    rows: usize,
}

impl Plan {
    /// Compiles a study that has passed [`Study::validate`].
    pub fn new(study: &Study) -> Plan {
        let configs = study.configurations();
        let mut sources: Vec<Source> = Vec::new();
        for t in &study.tolerances {
            sources.extend(Source::of(
                t.param,
                t.distribution,
                &vec![t.half_width; configs],
            ));
        }
        let run_levels = study.run_levels();
        for (j, f) in study.factors.iter().enumerate() {
            let scale: Vec<f64> = run_levels
                .iter()
                .map(|mask| f.half_width(mask >> j & 1 == 1))
                .collect();
            sources.extend(Source::of(f.param, f.distribution, &scale));
        }
        let named = |p: Param, sources: &[Source]| sources.iter().any(|s| s.param == p);
        for i in 0..CHAINS as u8 {
            let p = Param::SliderEncoder(Some(i));
            if !named(p, &sources) {
                let scale = vec![study.encoders.slider_mm; configs];
                sources.extend(Source::of(p, Distribution::Uniform, &scale));
            }
        }
        for j in 0..WRIST_JOINTS as u8 {
            let p = Param::WristEncoder(Some(j));
            if !named(p, &sources) {
                let scale = vec![study.encoders.wrist_deg; configs];
                sources.extend(Source::of(p, Distribution::Uniform, &scale));
            }
        }
        // A calibrated study's probe noise: `[calibration] probe_noise` is
        // the σ of a normal distribution (half-width 3σ), unless a factor
        // or tolerance names `probe_noise`.
        if let Some(ProbeNoise::Setting { sigma_mm }) = study.probe_noise() {
            let scale = vec![3.0 * sigma_mm; configs];
            sources.extend(Source::of(Param::ProbeNoise, Distribution::Normal, &scale));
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
        let model = ModelPlan::of(study, &sources);
        let (clusters, trials_per_cluster) = model.clusters(mc);
        let rows = model.rows(responses.len());
        let robot = Robot::nominal(&study.geometry);
        Plan {
            joint_sin_cos: std::array::from_fn(|i| robot.joint_angle_rad[i].sin_cos()),
            robot,
            radius_mm: w.radius_mm,
            z_min_mm: w.z_min_mm,
            z_max_mm: w.z_max_mm,
            wrist_tilt_rad: w.wrist_tilt_deg.to_radians(),
            responses,
            configs,
            clusters,
            trials_per_cluster,
            replicates: mc.replicates,
            seed: mc.seed,
            common_random_numbers: mc.common_random_numbers,
            sources,
            angles,
            wrist,
            config_keys,
            model,
            rows,
        }
    }

    /// Rows of the statistics table per configuration: the responses, and
    /// a calibrated study's further rows ([`crate::mc::calibrated::Rows`]).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The statistics table's layout.
    pub fn layout(&self) -> Layout {
        Layout {
            replicates: self.replicates as usize,
            configs: self.configs,
            responses: self.rows,
        }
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
