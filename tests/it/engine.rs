//! The Monte Carlo engine against the scalar reference, across thread
//! counts, under cancellation, and for an exported configuration.

use crate::support::reference;

use std::sync::atomic::{AtomicBool, Ordering};

use deltatol::mc::{self, CountWidth, Engine, RunState, Snapshot, StatsTable};
use deltatol::study::{Check, Distribution, Factor, Param, Response, Statistic, Study, Tolerance};

fn factor(name: &str, param: Param, low: f64, high: f64, distribution: Distribution) -> Factor {
    Factor {
        name: name.into(),
        param,
        low,
        high,
        distribution,
        ..Default::default()
    }
}

fn tolerance(param: Param, half_width: f64, distribution: Distribution) -> Tolerance {
    Tolerance {
        param,
        half_width,
        distribution,
    }
}

/// Small studies that between them touch every code path of the kernel.
fn studies() -> Vec<Study> {
    let mut a = Study {
        name: "geometry".into(),
        factors: vec![
            factor(
                "l1",
                Param::LinkLength(Some(0)),
                0.01,
                0.1,
                Distribution::Uniform,
            ),
            factor(
                "Rp",
                Param::PlatformRadius(None),
                0.015,
                0.15,
                Distribution::Normal,
            ),
            factor("h", Param::WristOffset, 0.01, 0.1, Distribution::Triangular),
        ],
        tolerances: vec![tolerance(
            Param::RailRadius(None),
            0.02,
            Distribution::Uniform,
        )],
        ..Study::default()
    };
    a.monte_carlo.positions = 5;
    a.monte_carlo.samples = 300; // a partial last chunk
    a.monte_carlo.replicates = 2;
    a.encoders.slider_mm = 0.005;

    let mut b = a.clone();
    b.name = "independent".into();
    b.monte_carlo.common_random_numbers = false;
    b.monte_carlo.replicates = 1;

    let mut c = Study {
        name: "angles-and-wrist".into(),
        factors: vec![
            factor(
                "t1",
                Param::WristEncoder(Some(0)),
                5.0 / 3600.0,
                10.0 / 3600.0,
                Distribution::Uniform,
            ),
            factor(
                "q",
                Param::SliderEncoder(None),
                0.005,
                0.015,
                Distribution::Uniform,
            ),
        ],
        tolerances: vec![
            tolerance(Param::RailAngle(1), 0.01, Distribution::Normal),
            tolerance(Param::LinkLength(None), 0.01, Distribution::Uniform),
            tolerance(Param::LinkLength(Some(2)), 0.02, Distribution::Triangular),
        ],
        ..Study::default()
    };
    c.encoders.wrist_deg = 5.0 / 3600.0;
    c.monte_carlo.positions = 4;
    c.monte_carlo.samples = 257;

    // independent streams and a factor whose low level is exact (0): the
    // exported low configuration has no such source at all
    let mut d = b.clone();
    d.name = "independent-zero-level".into();
    d.factors[0].low = 0.0;
    vec![a, b, c, d]
}

fn engine(threads: usize) -> Engine {
    Engine::new(Some(threads)).unwrap()
}

fn run(study: &Study, threads: usize) -> Snapshot {
    let cancel = AtomicBool::new(false);
    engine(threads).run(study, &cancel, &mut |_| {}).unwrap()
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(scale)
}

fn assert_tables_agree(fast: &StatsTable, slow: &StatsTable, what: &str) {
    assert_eq!(fast.infeasible, slow.infeasible, "{what}: infeasible");
    for (i, (f, s)) in fast.moments.iter().zip(&slow.moments).enumerate() {
        assert_eq!(f.n, s.n, "{what} slot {i}: n");
        let scale = f.std().max(s.std());
        assert!(
            close(f.mean, s.mean, scale),
            "{what} slot {i}: mean {} vs {}",
            f.mean,
            s.mean
        );
        assert!(
            close(f.std(), s.std(), scale),
            "{what} slot {i}: std {} vs {}",
            f.std(),
            s.std()
        );
        assert!(
            close(f.rms(), s.rms(), scale),
            "{what} slot {i}: rms {} vs {}",
            f.rms(),
            s.rms()
        );
        assert!(
            close(f.min, s.min, scale) && close(f.max, s.max, scale),
            "{what} slot {i}: min/max"
        );
    }
    assert_eq!(fast.counts, slow.counts, "{what}: histogram counts");
    for c in 0..fast.configs {
        for r in 0..fast.responses.len() {
            let (a, b) = (fast.summary(c, r), slow.summary(c, r));
            assert!(
                close(a.p95, b.p95, a.std),
                "{what} p95 {} vs {}",
                a.p95,
                b.p95
            );
            assert!(
                close(a.ci95.0, b.ci95.0, a.std) && close(a.ci95.1, b.ci95.1, a.std),
                "{what} ci95"
            );
        }
    }
}

#[test]
fn engine_agrees_with_the_scalar_reference() {
    for study in studies() {
        let fast = run(&study, 2);
        assert_eq!(fast.state, RunState::Done);
        let slow = reference::run(&study);
        assert_tables_agree(&fast.table, &slow, &study.name);
        // the statistics are not trivially zero
        let et = fast.table.response_index(Response::Et).unwrap();
        assert!(fast.table.summary(0, et).std > 0.1, "{}", study.name);
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    for study in studies() {
        let one = run(&study, 1);
        for threads in [2, 3] {
            let other = run(&study, threads);
            assert_eq!(
                *one.table, *other.table,
                "{} with {threads} threads",
                study.name
            );
            assert_eq!(one.analysis, other.analysis, "{}", study.name);
            assert_eq!(one.trials_done, other.trials_done);
        }
    }
}

#[test]
fn wrist_responses_appear_with_wrist_encoders() {
    let s = &studies()[2];
    let snap = run(s, 2);
    let wr = snap.table.response_index(Response::WristRoll).unwrap();
    let wp = snap.table.response_index(Response::WristPitch).unwrap();
    // θ2 error is a pure roll error: uniform ±5″ fixed encoder, std = 5/√3
    let roll = snap.table.summary(0, wr);
    assert!((roll.std - 5.0 / 3f64.sqrt()).abs() < 0.1, "{}", roll.std);
    assert!(roll.max <= 5.0 + 1e-9 && roll.min >= -5.0 - 1e-9);
    // the θ1 factor at its high level (config 1) widens the pitch error
    assert!(snap.table.summary(1, wp).std > 1.5 * snap.table.summary(0, wp).std);
}

#[test]
fn an_exported_configuration_reproduces_its_statistics() {
    for study in studies() {
        let full = run(&study, 2);
        for config in [0, full.table.configs - 1, 2] {
            let single = study.configuration_study(config);
            assert!(single.factors.is_empty());
            let one = run(&single, 1);
            for r in 0..full.table.responses.len() {
                for rep in 0..full.table.replicates {
                    let a = full.table.moments[full.table.slot(rep, config, r)];
                    let b = one.table.moments[one.table.slot(rep, 0, r)];
                    assert_eq!(a, b, "{} config {config} response {r}", study.name);
                }
                assert_eq!(full.table.histogram(config, r), one.table.histogram(0, r));
            }
        }
    }
}

#[test]
fn rounds_progress_and_cancel_leaves_consistent_partial_results() {
    let mut study = studies()[0].clone();
    // enough work for six rounds (each round ≥ 64k trials per configuration)
    study.monte_carlo.positions = 3000;
    study.monte_carlo.samples = 100;
    assert_eq!(mc::schedule(3000, 100, 1).len(), 6);
    let mut seen: Vec<(u64, RunState)> = Vec::new();
    let cancel = AtomicBool::new(false);
    let last = engine(2)
        .run(&study, &cancel, &mut |s| {
            seen.push((s.trials_done, s.state));
            // every snapshot covers every configuration, and its histograms
            // hold exactly the samples of its moments: none of a round the
            // workers have started but the snapshot does not include
            for c in 0..s.table.configs {
                assert!(s.table.samples_config(c) > 0);
                for r in 0..s.table.responses.len() {
                    assert_eq!(s.table.histogram(c, r).total(), s.table.samples_config(c));
                }
            }
            if seen.len() == 1 {
                // a slow subscriber: the workers run ahead meanwhile, as far
                // as the engine lets them
                std::thread::sleep(std::time::Duration::from_millis(60));
            }
            if seen.len() == 3 {
                cancel.store(true, Ordering::Relaxed);
            }
        })
        .unwrap();
    assert_eq!(last.state, RunState::Cancelled);
    assert!(last.is_partial());
    assert!(last.trials_done < last.trials_total);
    assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0));
    assert_eq!(seen.last().map(|s| s.1), Some(RunState::Cancelled));
    // counts and moments describe the same samples
    let t = &last.table;
    let counted: u64 = (0..t.configs)
        .map(|c| t.samples_config(c) + t.infeasible_config(c))
        .sum();
    assert_eq!(counted, last.trials_done);
    for c in 0..t.configs {
        assert_eq!(t.histogram(c, 0).total(), t.samples_config(c));
    }
    // a complete run ends Done with every sample
    cancel.store(false, Ordering::Relaxed);
    let done = run(&study, 2);
    assert_eq!(done.state, RunState::Done);
    assert_eq!(done.trials_done, study.total_trials());
    assert_eq!(done.clusters_done, 3000);
}

#[test]
fn infeasible_samples_are_counted_never_averaged() {
    // A ±150 mm link tolerance is far outside what validation accepts: short
    // links cannot reach the other two spheres.
    let mut study = Study {
        name: "edge".into(),
        tolerances: vec![tolerance(
            Param::LinkLength(Some(0)),
            150.0,
            Distribution::Uniform,
        )],
        ..Study::default()
    };
    study.workspace.radius_mm = 100.0;
    study.monte_carlo.positions = 50;
    study.monte_carlo.samples = 300;
    assert!(study.validate().is_err());
    let cancel = AtomicBool::new(false);
    let snap = engine(2)
        .run_unchecked(&study, &cancel, &mut |_| {})
        .unwrap();
    let t = &snap.table;
    assert!(t.infeasible_total() > 0, "expected unreachable samples");
    assert!(t.samples_config(0) > 0);
    assert_eq!(
        t.samples_config(0) + t.infeasible_total(),
        study.total_trials()
    );
    for r in 0..t.responses.len() {
        let s = t.summary(0, r);
        assert!(
            s.mean.is_finite() && s.std.is_finite() && s.p95.is_finite(),
            "{r}: {s:?}"
        );
    }
    assert_tables_agree(t, &reference::run(&study), "edge");
}

#[test]
fn zero_tolerances_give_zero_error() {
    let mut study = Study {
        name: "exact".into(),
        ..Study::default()
    };
    study.monte_carlo.positions = 3;
    study.monte_carlo.samples = 10;
    let snap = run(&study, 1);
    let et = snap.table.summary(0, 3);
    assert!(et.max < 1e-6, "exact robot, error {} µm", et.max);
    assert!(snap.analysis.is_empty());
    let _ = Check {
        response: Response::Et,
        statistic: Statistic::Std,
        limit: 1.0,
    };
}

#[test]
fn a_panicking_subscriber_does_not_hang_the_worker_threads() {
    let mut study = studies()[0].clone();
    study.monte_carlo.positions = 3000;
    study.monte_carlo.samples = 100;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let outcome = std::panic::catch_unwind(|| {
            let cancel = AtomicBool::new(false);
            engine(2).run(&study, &cancel, &mut |_| panic!("subscriber failed"))
        });
        let _ = tx.send(outcome.is_err());
    });
    let panicked = rx
        .recv_timeout(std::time::Duration::from_secs(20))
        .expect("the run hung after its subscriber panicked");
    assert!(panicked, "the panic is passed on to the caller");
}

#[test]
fn narrow_and_wide_histogram_buffers_count_alike() {
    // u32 buffers are chosen unless a round could reach 2³² trials per
    // configuration; the wide ones must give the same table
    for study in studies() {
        let table = |width| {
            let cancel = AtomicBool::new(false);
            engine(2)
                .with_count_width(width)
                .run(&study, &cancel, &mut |_| {})
                .unwrap()
                .table
        };
        assert_eq!(
            table(CountWidth::Narrow),
            table(CountWidth::Wide),
            "{}",
            study.name
        );
    }
}

#[test]
fn a_cancelled_run_leaves_nothing_behind_for_the_next() {
    // An engine hands a run's worker buffers on to its next run of the same
    // shape, marked stale: a cancelled run's still hold counts, which the
    // next run must zero before it counts, and never drain.
    let mut study = studies()[0].clone();
    study.monte_carlo.positions = 3000;
    study.monte_carlo.samples = 100;
    let kept = engine(2);
    let once = |cancel_after_first: bool| {
        let cancel = AtomicBool::new(false);
        let mut first = true;
        std::thread::scope(|scope| {
            kept.run(&study, &cancel, &mut |_| {
                if cancel_after_first && std::mem::take(&mut first) {
                    // cancelled in the middle of the next round, when its
                    // blocks have counted into the buffers
                    scope.spawn(|| {
                        std::thread::sleep(std::time::Duration::from_millis(4));
                        cancel.store(true, Ordering::Relaxed);
                    });
                }
            })
            .unwrap()
        })
    };
    let full = run(&study, 2);
    assert_eq!(full.state, RunState::Done);
    for _ in 0..2 {
        assert_eq!(once(true).state, RunState::Cancelled);
        for _ in 0..2 {
            let again = once(false);
            assert_eq!(*again.table, *full.table);
            assert_eq!(again.analysis, full.analysis);
        }
    }
}

#[test]
fn a_panic_in_a_spawned_run_is_reported_and_the_engine_runs_on() {
    let mut study = studies()[0].clone();
    study.monte_carlo.positions = 3000;
    study.monte_carlo.samples = 100;
    let shared = std::sync::Arc::new(engine(2));
    let (tx, rx) = std::sync::mpsc::channel();
    let handle = mc::spawn(
        std::sync::Arc::clone(&shared),
        study.clone(),
        |_| panic!("subscriber failed"),
        move |e| {
            let _ = tx.send(e.to_string());
        },
    )
    .unwrap();
    let message = rx
        .recv_timeout(std::time::Duration::from_secs(20))
        .expect("the run hung after its subscriber panicked");
    assert!(message.contains("subscriber failed"), "{message}");
    handle.join();
    // the pool survives: the next run on it completes
    let cancel = AtomicBool::new(false);
    let again = shared.run(&study, &cancel, &mut |_| {}).unwrap();
    assert_eq!(again.state, RunState::Done);
    assert_eq!(*again.table, *run(&study, 2).table);
}
