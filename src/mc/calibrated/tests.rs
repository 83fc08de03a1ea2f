//! The robot-major kernel against the plain calibration model: the same
//! robot, probed with the secant readings, fitted with the reference fit,
//! and commanded through `Machine::error`.

use super::robot::{self, Work, real_machine, robot_deltas, robots_of};
use super::{CalibratedPlan, Rows};
use crate::calibration::Machine;
use crate::calibration::fast::Spheres;
use crate::calibration::planar::PlanarSums;
use crate::calibration::probe::Pattern;
use crate::kinematics::UM_PER_MM;
use crate::mc::plan::{ModelPlan, Plan};
use crate::mc::schedule::{Block, chunks_per_position, round_blocks, schedule};
use crate::study::{CalibrationSettings, Distribution, Param, Response, Study, Tolerance};

/// The calibration of a calibrated study's plan.
fn calibrated(plan: &Plan) -> &CalibratedPlan {
    match &plan.model {
        ModelPlan::Calibrated(cal) => cal,
        ModelPlan::Plain(_) => panic!("the study is not calibrated"),
    }
}

fn tolerance(param: Param, half_width: f64) -> Tolerance {
    Tolerance {
        param,
        half_width,
        distribution: Distribution::Uniform,
    }
}

/// A calibrated study with errors in and outside the model, no noise.
fn study(method: crate::calibration::Method) -> Study {
    Study {
        name: "t".into(),
        tolerances: vec![
            tolerance(Param::LinkLength(Some(0)), 0.1),
            tolerance(Param::LinkLength(None), 0.2),
            tolerance(Param::RailRadius(None), 0.5),
            tolerance(Param::PlatformRadius(Some(2)), 0.05),
            tolerance(Param::RailAngle(1), 0.1),
            tolerance(Param::TowerAngle(0), 0.2),
            tolerance(Param::Endstop(None), 0.5),
            tolerance(Param::Endstop(Some(1)), 1.0),
            tolerance(Param::BedTilt(None), 0.05),
            tolerance(Param::WristOffset, 0.1),
        ],
        calibration: Some(CalibrationSettings {
            method,
            probe_noise_mm: 0.0,
            ..CalibrationSettings::default()
        }),
        ..Study::default()
    }
}

#[test]
fn every_robot_is_evaluated_by_exactly_one_block() {
    for targets in [1u32, 100, 256, 257, 1000] {
        let mut s = study(crate::calibration::Method::Standard6);
        s.monte_carlo.positions = targets;
        s.monte_carlo.samples = 777;
        let plan = Plan::new(&s);
        assert_eq!((plan.clusters, plan.trials_per_cluster), (777, targets));
        let rounds = schedule(plan.clusters, plan.trials_per_cluster, plan.replicates);
        let mut seen = vec![0u32; 777];
        for round in round_blocks(&rounds, plan.trials_per_cluster, plan.replicates) {
            for block in &round {
                for r in robots_of(&plan, block) {
                    seen[r as usize] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&n| n == 1), "{targets} targets: {seen:?}");
    }
    // a block inside one robot's units holds no robot
    let mut s = study(crate::calibration::Method::Standard6);
    s.monte_carlo.positions = 1000;
    let plan = Plan::new(&s);
    assert_eq!(chunks_per_position(plan.trials_per_cluster), 4);
    let block = Block {
        rep: 0,
        units: 5..7,
    };
    assert!(robots_of(&plan, &block).is_empty());
}

#[test]
fn the_kernel_is_the_plain_model() {
    for method in [
        crate::calibration::Method::Endstops3,
        crate::calibration::Method::Standard6,
        crate::calibration::Method::Full9,
    ] {
        let s = study(method);
        let plan = Plan::new(&s);
        let cal = calibrated(&plan);
        let reference = s.calibration_setup().unwrap().unwrap();
        let responses = s.responses();
        assert_eq!(*responses.last().unwrap(), Response::Ed);
        let rows = Rows::of(&s).unwrap();
        assert_eq!(rows.count(), plan.rows());
        let mut work = Work::new(&plan, cal, 50);
        let mut checked = 0;
        robot::visit(
            &plan,
            cal,
            0,
            0..6,
            50,
            0..1,
            &mut work,
            |config, _, work, outcome| {
                let deltas = robot_deltas(&plan, cal, work, config);
                let (real, _) = real_machine(&plan, &deltas);
                // the reference: secant readings, the reference fit
                let mut h = vec![0.0; reference.points.len()];
                assert!(reference.readings(&real, &mut h));
                let mut scratch = vec![0.0; h.len()];
                let fit = reference.fit(&h, &mut scratch);
                assert!(fit.converged && outcome.converged, "{method:?}");
                assert!(
                    outcome.iterations <= 8,
                    "{method:?}: {}",
                    outcome.iterations
                );
                let residual = fit.residual_rms_mm * UM_PER_MM;
                assert!(
                    (outcome.residual_um - residual).abs() < 1e-5,
                    "{method:?}: residual {} vs {residual} µm",
                    outcome.residual_um
                );
                let truth = Spheres::of(&real);
                let nominal = Spheres::of(&reference.nominal);
                for (k, param) in reference.params.iter().enumerate() {
                    let want = param.output_difference(fit.theta[k], truth.truth(&nominal, *param));
                    assert!(
                        (outcome.errors[k] - want).abs() < 1e-5,
                        "{method:?} {param}: {} vs {want}",
                        outcome.errors[k]
                    );
                }
                let belief = reference.believed(&fit.theta);
                let nominal_machine = Machine::new(plan.robot);
                let mut planar = [PlanarSums::default(), PlanarSums::default()];
                let mut errors = Vec::new();
                for t in 0..work.n {
                    assert!(work.ok[t]);
                    let target = [work.tx[t], work.ty[t], work.tz[t]];
                    let ec = real.error(&belief, target).unwrap();
                    let eu = real.error(&nominal_machine, target).unwrap();
                    for (side, e) in [ec, eu].iter().enumerate() {
                        let et = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
                        for (row, want) in [e[0], e[1], e[2], et].iter().enumerate() {
                            let got = work.row(side, row)[t];
                            assert!(
                                (got - want * UM_PER_MM).abs() < 1e-4,
                                "{method:?} side {side} row {row}: {got} vs {} µm",
                                want * UM_PER_MM
                            );
                        }
                        let a = [target[0] * UM_PER_MM, target[1] * UM_PER_MM];
                        planar[side].add(a, [e[0] * UM_PER_MM, e[1] * UM_PER_MM]);
                    }
                    errors.push((target, ec, eu));
                }
                let motions = [planar[0].solve(), planar[1].solve()];
                for (t, (target, ec, eu)) in errors.iter().enumerate() {
                    for (side, e) in [ec, eu].iter().enumerate() {
                        let a = [target[0] * UM_PER_MM, target[1] * UM_PER_MM];
                        let r = motions[side].residual(a, [e[0] * UM_PER_MM, e[1] * UM_PER_MM]);
                        let want = (r[0] * r[0] + r[1] * r[1] + (e[2] * UM_PER_MM).powi(2)).sqrt();
                        let got = work.row(side, crate::mc::plan::calibrated::SIDE - 1)[t];
                        assert!((got - want).abs() < 1e-4, "ed {got} vs {want}");
                    }
                }
                checked += 1;
            },
        );
        assert_eq!(checked, 6);
    }
}

#[test]
fn the_real_machine_is_the_nominal_one_plus_each_sources_draw() {
    let mut s = study(crate::calibration::Method::Standard6);
    s.tolerances = vec![
        tolerance(Param::LinkLength(Some(0)), 0.1),
        tolerance(Param::LinkLength(None), 0.2),
        tolerance(Param::TowerAngle(2), 0.3),
        tolerance(Param::Endstop(Some(1)), 1.0),
        tolerance(Param::BedTilt(Some(0)), 0.05),
    ];
    let plan = Plan::new(&s);
    let cal = calibrated(&plan);
    let mut work = Work::new(&plan, cal, 4);
    robot::visit(
        &plan,
        cal,
        0,
        3..4,
        4,
        0..1,
        &mut work,
        |config, _, work, _| {
            let unit = |p: Param| {
                let s = plan.sources.iter().position(|s| s.param == p).unwrap();
                (work.unit_robot[s], plan.sources[s].scale[config])
            };
            let (machine, _) = real_machine(&plan, &robot_deltas(&plan, cal, work, config));
            let (u1, s1) = unit(Param::LinkLength(Some(0)));
            let (u, sc) = unit(Param::LinkLength(None));
            assert_eq!(machine.robot.link_mm[0], 215.0 + (s1 * u1 + sc * u));
            assert_eq!(machine.robot.link_mm[1], 215.0 + sc * u);
            let (ut, st) = unit(Param::TowerAngle(2));
            let turned = 240f64.to_radians() + st * ut;
            assert_eq!(machine.robot.rail_angle_rad[2], turned);
            assert_eq!(machine.robot.joint_angle_rad[2], turned);
            let (ue, se) = unit(Param::Endstop(Some(1)));
            assert_eq!(machine.endstop_mm, [0.0, se * ue, 0.0]);
            let (ub, sb) = unit(Param::BedTilt(Some(0)));
            assert_eq!(machine.bed_slope, [(sb * ub).tan(), 0.0]);
            assert!((st - 0.3f64.to_radians()).abs() < 1e-18 && ut.abs() <= 1.0);
        },
    );
    // probe noise is a source of its own, normal with half-width 3σ
    let mut s = study(crate::calibration::Method::Standard6);
    if let Some(c) = s.calibration.as_mut() {
        c.probe_noise_mm = 0.005;
        c.pattern = Pattern::Klipper7;
    }
    let plan = Plan::new(&s);
    let noise = plan
        .sources
        .iter()
        .find(|s| s.param == Param::ProbeNoise)
        .unwrap();
    assert_eq!(noise.distribution, Distribution::Normal);
    assert!((noise.scale[0] - 0.015).abs() < 1e-15);
}

#[test]
fn avx2_and_the_baseline_give_a_calibrated_block_the_same_bits() {
    let test = "calibrated::tests::avx2_and_the_baseline_give_a_calibrated_block_the_same_bits";
    let Some(isas) = crate::mc::simd::avx2_against_baseline(test) else {
        return;
    };
    let mut s = study(crate::calibration::Method::Standard6);
    s.encoders.slider_mm = 0.005;
    s.encoders.wrist_deg = 5.0 / 3600.0;
    s.monte_carlo.positions = 300; // targets per robot: a partial last chunk
    s.monte_carlo.samples = 12;
    if let Some(c) = s.calibration.as_mut() {
        c.probe_noise_mm = 0.002;
    }
    let plan = Plan::new(&s);
    let cal = calibrated(&plan);
    let layout = plan.layout();
    let ranges = crate::mc::pilot_ranges(&plan);
    // robots 1 to 3, whole
    let chunks = chunks_per_position(plan.trials_per_cluster);
    let block = Block {
        rep: 0,
        units: chunks..4 * chunks,
    };
    assert_eq!(robots_of(&plan, &block), 1..4);
    let [baseline, avx2] = isas.map(|isa| {
        let mut counts = vec![0u32; layout.counts_len()];
        let mut batches = crate::mc::uncertainty::BatchSums::new(layout.configs, layout.responses);
        let mut work = Work::new(&plan, cal, plan.trials_per_cluster as usize);
        let kernel = super::CalibratedBlock {
            plan: &plan,
            cal,
            block: &block,
            ranges: &ranges,
            counts: &mut counts,
            batches: &mut batches,
            work: &mut work,
        };
        (isa.run(kernel), counts, batches)
    });
    assert_eq!(baseline.0.trials, 3 * 300);
    assert!(baseline.1.iter().any(|&c| c > 0) && baseline.2.n.iter().any(|&n| n > 0));
    assert_eq!(avx2, baseline);
}
