//! The pose model's kernels on AVX2 against the baseline, bit for bit:
//! a block of the position-major model (six rods on the nominal rails,
//! and on rails that move) and of the robot-major one.

use crate::mc::calibrated::CalibratedBlock;
use crate::mc::calibrated::robot::{Work, robots_of};
use crate::mc::kernel::Scratch;
use crate::mc::plain::RunBlock;
use crate::mc::plan::{ModelPlan, Plan};
use crate::mc::schedule::{Block, chunks_per_position};
use crate::mc::simd;
use crate::mc::uncertainty::BatchSums;
use crate::study::{CalibrationSettings, Distribution, Model, Param, Study, Tolerance};

fn tolerance(param: Param, half_width: f64, distribution: Distribution) -> Tolerance {
    Tolerance {
        param,
        half_width,
        distribution,
    }
}

/// A six-rod study with a mismatch, spacing errors and wrist encoders
/// (the wrist composed with the rotation); `moving` adds a rail angle
/// and a lean (the trials build their own rails).
fn six_rod(moving: bool) -> Study {
    six_rod_of(moving, 300)
}

/// [`six_rod`] with `samples` trials per position.
fn six_rod_of(moving: bool, samples: u32) -> Study {
    let mut s = Study {
        tolerances: vec![
            tolerance(Param::RodMismatch(Some(0)), 0.05, Distribution::Uniform),
            tolerance(Param::PlatformSpacing(None), 0.1, Distribution::Normal),
            tolerance(Param::LinkLength(Some(2)), 0.05, Distribution::Triangular),
        ],
        ..Study::default()
    };
    if moving {
        s.tolerances.extend([
            tolerance(Param::RailAngle(1), 0.01, Distribution::Uniform),
            tolerance(Param::RailLeanRadial(None), 0.05, Distribution::Uniform),
        ]);
    }
    s.geometry.model = Some(Model::SixRod);
    s.geometry.rod_spacing_mm = Some([40.0; 3]);
    s.encoders.slider_mm = 0.005;
    s.encoders.wrist_deg = 5.0 / 3600.0;
    s.monte_carlo.samples = samples;
    s
}

#[test]
fn avx2_and_the_baseline_give_a_six_rod_block_the_same_bits() {
    let test = "pose::tests::avx2_and_the_baseline_give_a_six_rod_block_the_same_bits";
    let Some(isas) = simd::avx2_against_baseline(test) else {
        return;
    };
    // 300 trials per position: chunks of 256 and 44, whole groups of four
    // trials; 303: a last group of three (its fourth lane unused), and 301:
    // of one
    for (moving, samples) in [(false, 300), (true, 300), (false, 303), (false, 301)] {
        let plan = Plan::new(&six_rod_of(moving, samples));
        let ModelPlan::Posed(pose) = &plan.model else {
            panic!("a six-rod study takes the pose model");
        };
        assert_eq!(pose.fixed_frames().is_none(), moving);
        let layout = plan.layout();
        let ranges = crate::mc::pilot_ranges(&plan);
        let block = Block {
            rep: 0,
            units: 1..5,
        };
        let [baseline, avx2] = isas.map(|isa| {
            let mut counts = vec![0u32; layout.counts_len()];
            let mut batches = BatchSums::new(layout.configs, layout.responses);
            let mut scratch = Scratch::new(&plan);
            let kernel = RunBlock {
                model: &**pose,
                plan: &plan,
                block: &block,
                ranges: &ranges,
                counts: &mut counts,
                batches: &mut batches,
                scratch: &mut scratch,
            };
            (isa.run(kernel), counts, batches)
        });
        assert!(baseline.0.trials > 0 && baseline.1.iter().any(|&c| c > 0));
        assert_eq!(avx2, baseline, "moving rails: {moving}, {samples} samples");
    }
}

#[test]
fn avx2_and_the_baseline_give_a_calibrated_six_rod_block_the_same_bits() {
    let test = "pose::tests::avx2_and_the_baseline_give_a_calibrated_six_rod_block_the_same_bits";
    let Some(isas) = simd::avx2_against_baseline(test) else {
        return;
    };
    let mut s = six_rod(false);
    s.calibration = Some(CalibrationSettings {
        method: crate::calibration::Method::Standard6,
        probe_offset_mm: Some([0.0, 10.0, -20.0]),
        ..CalibrationSettings::default()
    });
    s.monte_carlo.positions = 300; // targets per robot: a partial last chunk
    s.monte_carlo.samples = 6;
    let plan = Plan::new(&s);
    let ModelPlan::CalibratedPosed(both) = &plan.model else {
        panic!("a calibrated six-rod study takes the calibrated pose model");
    };
    let layout = plan.layout();
    let ranges = crate::mc::pilot_ranges(&plan);
    let chunks = chunks_per_position(plan.trials_per_cluster);
    let block = Block {
        rep: 0,
        units: chunks..3 * chunks,
    };
    assert_eq!(robots_of(&plan, &block), 1..3);
    let [baseline, avx2] = isas.map(|isa| {
        let mut counts = vec![0u32; layout.counts_len()];
        let mut batches = BatchSums::new(layout.configs, layout.responses);
        let mut work = Work::new(&plan, &both.cal, plan.trials_per_cluster as usize);
        let kernel = CalibratedBlock {
            plan: &plan,
            cal: &both.cal,
            platform: &both.pose,
            block: &block,
            ranges: &ranges,
            counts: &mut counts,
            batches: &mut batches,
            work: &mut work,
        };
        (isa.run(kernel), counts, batches)
    });
    assert_eq!(baseline.0.trials, 2 * 300);
    assert!(baseline.1.iter().any(|&c| c > 0) && baseline.2.n.iter().any(|&n| n > 0));
    assert_eq!(avx2, baseline);
}

#[test]
fn avx2_and_the_baseline_give_a_calibrated_six_rods_targets_the_same_bits() {
    use super::calibrated::Targets;
    use crate::calibration::fast::Spheres;
    use crate::mc::calibrated::robot::{self, Platform, real_machine, robot_deltas};
    let test =
        "pose::tests::avx2_and_the_baseline_give_a_calibrated_six_rods_targets_the_same_bits";
    let Some(isas) = simd::avx2_against_baseline(test) else {
        return;
    };
    // targets calibrated and uncalibrated, four poses per fast solve: 7
    // targets leave a last group of one target (two poses); larger errors
    // leave some poses to Newton
    let mut s = six_rod_of(false, 6);
    s.tolerances.extend([
        tolerance(Param::RodMismatch(None), 2.0, Distribution::Uniform),
        tolerance(Param::CarriageSpacing(None), 3.0, Distribution::Uniform),
    ]);
    s.encoders.slider_mm = 0.05;
    s.calibration = Some(CalibrationSettings {
        method: crate::calibration::Method::Standard6,
        probe_offset_mm: Some([0.0, 10.0, -20.0]),
        ..CalibrationSettings::default()
    });
    s.monte_carlo.positions = 7;
    let plan = Plan::new(&s);
    let ModelPlan::CalibratedPosed(both) = &plan.model else {
        panic!("a calibrated six-rod study takes the calibrated pose model");
    };
    let mut work = Work::new(&plan, &both.cal, 7);
    let mut checked = 0;
    robot::visit(
        &plan,
        &both.cal,
        &both.pose,
        0,
        0..6,
        7,
        0..plan.configs,
        &mut work,
        |config, _, work, _| {
            let deltas = robot_deltas(&plan, &both.cal, work, config);
            let (real, hr) = real_machine(&plan, &deltas);
            let real = Spheres::of(&real);
            let machine = both.pose.machine(&deltas);
            let [baseline, avx2] = isas.map(|isa| {
                isa.run(Targets {
                    plan: &both.pose,
                    wrist: plan.wrist,
                    work: &mut *work,
                    machine: &machine,
                    real: &real,
                    belief: &real,
                    h: plan.robot.wrist_offset_mm,
                    hr,
                });
                let bits: Vec<u64> = work.out.iter().map(|x| x.to_bits()).collect();
                (bits, work.ok.clone())
            });
            assert_eq!(avx2, baseline, "config {config}");
            checked += usize::from(baseline.1.iter().any(|&ok| ok));
        },
    );
    assert!(checked > 0, "no robot reached a target");
}
