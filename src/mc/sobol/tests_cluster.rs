//! A calibrated study's clusters of samples (`SobolSetup::cluster`): the
//! clustered estimator against the unclustered one (`SobolSpec::cluster =
//! Some(1)`), its reported u against the spread over seeds, and its bits on
//! one and two threads and in chunk ranges evaluated apart (a shard's).

use std::sync::atomic::AtomicBool;

use super::*;
use crate::analysis::sobol::{CHUNK, Index};
use crate::mc::Engine;
use crate::mc::plan::Plan;
use crate::study::{Response, Study};

/// `calibrated` with `[sobol] targets_per_robot = m` (the clusters' size;
/// not validated here, so a test can pass more than a chunk).
fn calibrated(m: u32) -> Study {
    let mut study = crate::preset::load("calibrated").unwrap();
    study
        .sobol
        .get_or_insert_with(Default::default)
        .targets_per_robot = Some(m);
    study
}

/// The all-high configuration's index.
fn all_high(study: &Study) -> usize {
    let k = study.factors.len();
    let levels = study.run_levels();
    levels
        .iter()
        .position(|&m| m == (1u64 << k) - 1)
        .unwrap_or(levels.len() - 1)
}

fn spec(study: &Study, samples: u64, cluster: Option<usize>) -> SobolSpec {
    let mut spec = SobolSpec::new(
        all_high(study),
        vec![Response::Et, Response::Ez],
        samples,
        None,
    );
    spec.cluster = cluster;
    spec
}

fn run(study: &Study, spec: &SobolSpec, threads: usize) -> SobolSnapshot {
    let engine = Engine::new(Some(threads)).unwrap();
    engine
        .sobol(study, spec, &AtomicBool::new(false), &mut |_| {})
        .unwrap()
}

/// Every (response, row, S or ST) of a run with its index.
fn every_index(s: &SobolSnapshot) -> Vec<(String, Index)> {
    let mut out = Vec::new();
    for (r, ix) in s.indices.iter().enumerate() {
        for row in 0..s.setup.subjects.rows() {
            let name = format!(
                "{} {}",
                s.setup.responses[r].name(),
                s.setup.subjects.name(row)
            );
            out.push((format!("{name} S"), ix.first[row]));
            out.push((format!("{name} ST"), ix.total[row]));
        }
    }
    out
}

#[test]
fn clusters_follow_targets_per_robot_within_a_chunk() {
    let setup = |study: &Study, cluster| {
        SobolSetup::new(study, &Plan::new(study), &spec(study, 1000, cluster)).unwrap()
    };
    // without the key: the default, whatever the run's targets per robot
    let preset = crate::preset::load("calibrated").unwrap();
    assert_eq!(preset.monte_carlo.positions, 100);
    let default = crate::study::sobol::DEFAULT_TARGETS_PER_ROBOT as usize;
    assert_eq!(setup(&preset, None).cluster, default);
    assert_eq!(setup(&preset, None).robots(256), 256 / default as u64);
    let study = calibrated(100);
    let s = setup(&study, None);
    assert!(s.calibrated);
    assert_eq!(s.cluster, 100);
    // 256 samples a chunk: clusters of 100, 100 and 56; then 232 = 100 + 100 + 32
    assert_eq!(s.robots(256), 3);
    assert_eq!(s.robots(1000), 3 * 3 + 3);
    assert_eq!(setup(&study, Some(1)).robots(1000), 1000);
    // at most a chunk
    assert_eq!(setup(&calibrated(1000), None).cluster, CHUNK);
    // a plain study: every sample its own
    let chains = crate::preset::load("chains").unwrap();
    let plain = setup(&chains, None);
    assert!(!plain.calibrated);
    assert_eq!(plain.cluster, 1);
}

#[test]
fn clustered_and_unclustered_calibrated_indices_agree_within_their_u() {
    // independent runs (other seeds): the difference of two unbiased
    // estimates, within 4 of its combined u
    let study = calibrated(32);
    let mut other = study.clone();
    other.monte_carlo.seed += 1000;
    let clustered = run(&study, &spec(&study, 8192, None), 2);
    let single = run(&other, &spec(&other, 2048, Some(1)), 2);
    assert_eq!(clustered.setup.cluster, 32);
    assert_eq!(single.setup.cluster, 1);
    assert_eq!((clustered.left_out, single.left_out), (0, 0));
    let (a, b) = (every_index(&clustered), every_index(&single));
    let mut informative = 0;
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        if x.u == 0.0 && y.u == 0.0 {
            // an input these responses do not see (the wrist offset): 0 in both
            assert_eq!((x.value, y.value), (0.0, 0.0), "{name}");
            continue;
        }
        let u = x.u.hypot(y.u);
        assert!(u.is_finite(), "{name}: {x:?} {y:?}");
        assert!(
            (x.value - y.value).abs() <= 4.0 * u,
            "{name}: clustered {x:?} against unclustered {y:?}"
        );
        informative += usize::from(x.value > 0.05 && u < 0.05);
    }
    // the indices that matter are resolved: the comparison can fail
    assert!(informative >= 4, "{informative} indices resolved");
}

#[test]
fn a_clustered_runs_u_matches_the_spread_over_seeds() {
    // the samples of a cluster share their robot: u from per-sample
    // variance would be too small by about √M for the robot's inputs; the
    // batches, whole chunks, see the clusters
    let seeds = 24;
    let mut values: Vec<Vec<f64>> = Vec::new();
    let mut u2: Vec<f64> = Vec::new();
    let mut names = Vec::new();
    for seed in 0..seeds {
        let mut study = calibrated(32);
        study.monte_carlo.seed = 500 + seed;
        let s = run(&study, &spec(&study, 4096, None), 2);
        assert_eq!(s.setup.cluster, 32);
        let all = every_index(&s);
        if names.is_empty() {
            names = all.iter().map(|(n, _)| n.clone()).collect();
            values = vec![Vec::new(); all.len()];
            u2 = vec![0.0; all.len()];
        }
        for (k, (_, ix)) in all.iter().enumerate() {
            values[k].push(ix.value);
            u2[k] += ix.u * ix.u / seeds as f64;
        }
    }
    let spread = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let mut ratios = Vec::new();
    for (k, name) in names.iter().enumerate() {
        if u2[k] == 0.0 {
            continue; // the wrist offset: 0 exactly, every seed
        }
        let ratio = spread(&values[k]) / u2[k].sqrt();
        ratios.push((ratio, name.clone()));
    }
    assert!(ratios.len() >= 8, "{ratios:?}");
    for (ratio, name) in &ratios {
        assert!(
            (0.6..1.6).contains(ratio),
            "{name}: spread over seeds / reported u = {ratio} (all: {ratios:?})"
        );
    }
}

#[test]
fn a_clustered_calibrated_run_has_the_same_bits_on_one_and_two_threads_and_in_parts() {
    use crate::mc::pickfreeze::SobolEval;
    // clusters of 7: a chunk's last one short (256 = 36 · 7 + 4), and a
    // short last chunk (200 = 28 · 7 + 4)
    let study = calibrated(7);
    let samples = 7 * CHUNK as u64 + 200;
    let spec = spec(&study, samples, None);
    let one = run(&study, &spec, 1);
    let two = run(&study, &spec, 2);
    assert_eq!(one.setup.cluster, 7);
    assert_eq!(format!("{:?}", one.indices), format!("{:?}", two.indices));
    assert_eq!(one.sums, two.sums);
    assert_eq!(one.samples_done, samples);
    // what shards hold: the sums of their chunks, exact integers
    let plan = Plan::new(&study);
    let setup = SobolSetup::new(&study, &plan, &spec).unwrap();
    let cal = plan.model.calibration().unwrap();
    let job = crate::mc::calibrated::sobol::CalibratedJob::new(
        &plan,
        cal,
        &crate::mc::calibrated::Translating,
        &setup,
        samples,
    );
    let mut buffers = job.buffers();
    let pilot = job.pilot(&mut buffers);
    let mut sums = |chunks: std::ops::Range<u64>| job.block(chunks, &pilot, &mut buffers);
    let whole = sums(0..8);
    let mut parts = sums(5..8);
    parts.add(&sums(0..2));
    parts.add(&sums(2..5));
    assert_eq!(parts, whole);
    assert_eq!(&whole, one.sums.as_ref());
}

#[test]
fn avx2_and_the_baseline_give_a_calibrated_sobol_block_the_same_bits() {
    use crate::mc::calibrated::sobol::{CalibratedJob, CalibratedPilot, CalibratedSobolBlock};
    use crate::mc::pickfreeze::SobolEval;
    use crate::mc::simd;
    let test = "mc::sobol::tests_cluster::avx2_and_the_baseline_give_a_calibrated_sobol_block_the_same_bits";
    let Some(isas) = simd::avx2_against_baseline(test) else {
        return;
    };
    // clusters of 7 and a short last chunk, as above
    let study = calibrated(7);
    let samples = 3 * CHUNK as u64 + 200;
    let spec = spec(&study, samples, None);
    let plan = Plan::new(&study);
    let setup = SobolSetup::new(&study, &plan, &spec).unwrap();
    let cal = plan.model.calibration().unwrap();
    let job = CalibratedJob::new(
        &plan,
        cal,
        &crate::mc::calibrated::Translating,
        &setup,
        samples,
    );
    let [baseline, avx2] = isas.map(|isa| {
        let mut buffers = job.buffers();
        let pilot = isa.run(CalibratedPilot {
            job: &job,
            buffers: &mut buffers,
        });
        let sums = isa.run(CalibratedSobolBlock {
            job: &job,
            chunks: 0..4,
            pilot: &pilot,
            buffers: &mut buffers,
        });
        (format!("{pilot:?}"), sums)
    });
    assert_eq!(baseline.0, avx2.0, "the pilots");
    assert_eq!(baseline.1, avx2.1, "the sums");
    assert!(baseline.1.left_out < samples);
}
