//! The Monte Carlo standard uncertainty against what it estimates: the
//! spread of each statistic over independent runs (other seeds).

use std::sync::atomic::AtomicBool;

use deltatol::mc::{Engine, Snapshot};
use deltatol::study::{Distribution, Factor, Param, Response, Statistic, Study};

fn study(seed: u64, statistic: Statistic) -> Study {
    let mut s = Study {
        name: "uncertainty".into(),
        factors: vec![
            Factor {
                name: "l1".into(),
                param: Param::LinkLength(Some(0)),
                low: 0.01,
                high: 0.1,
                distribution: Distribution::Uniform,
                ..Default::default()
            },
            Factor {
                name: "Rp".into(),
                param: Param::PlatformRadius(None),
                low: 0.015,
                high: 0.15,
                distribution: Distribution::Normal,
                ..Default::default()
            },
        ],
        ..Study::default()
    };
    s.encoders.slider_mm = 0.01;
    s.monte_carlo.positions = 96;
    s.monte_carlo.samples = 100;
    s.monte_carlo.seed = seed;
    s.analysis.statistic = statistic;
    s
}

fn run(study: &Study) -> Snapshot {
    let engine = Engine::new(Some(2)).unwrap();
    engine
        .run(study, &AtomicBool::new(false), &mut |_| {})
        .unwrap()
}

/// Sample standard deviation.
fn spread(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Root mean square.
fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn reported_uncertainties_match_the_spread_over_seeds() {
    const SEEDS: u64 = 40;
    // (statistic, config value, its u, effect of l1, its u), per seed
    for statistic in [
        Statistic::Mean,
        Statistic::Std,
        Statistic::Rms,
        Statistic::P95,
    ] {
        let mut values = Vec::new();
        let mut us = Vec::new();
        let mut effects = Vec::new();
        let mut effect_us = Vec::new();
        for seed in 1..=SEEDS {
            let snap = run(&study(seed, statistic));
            let ri = snap.table.response_index(Response::Et).unwrap();
            let s = snap.table.summary(3, ri);
            values.push(s.get(statistic));
            us.push(s.u_of(statistic));
            let e = &snap.analysis[ri].effects[0];
            assert_eq!(e.term, "l1");
            effects.push(e.effect);
            effect_us.push(e.u.expect("an effect's uncertainty"));
        }
        // 40 seeds: the spread is known to about ±12 %; the estimator's own
        // scatter averages out
        let ratio = rms(&us) / spread(&values);
        eprintln!(
            "{statistic}: value u/spread {ratio:.3}, effect {:.3}",
            rms(&effect_us) / spread(&effects)
        );
        assert!(
            (0.7..1.45).contains(&ratio),
            "{statistic}: reported u {} vs spread {} (ratio {ratio})",
            rms(&us),
            spread(&values)
        );
        let ratio = rms(&effect_us) / spread(&effects);
        // p95 effects combine the configurations as if independent: with
        // common random numbers an upper bound
        let range = if statistic == Statistic::P95 {
            0.7..2.5
        } else {
            0.7..1.45
        };
        assert!(
            range.contains(&ratio),
            "{statistic} effect of l1: reported u {} vs spread {} (ratio {ratio})",
            rms(&effect_us),
            spread(&effects)
        );
    }
}

#[test]
fn uncertainty_shrinks_as_one_over_root_n_and_is_unknown_from_one_position() {
    let mut small = study(5, Statistic::Std);
    small.monte_carlo.positions = 64;
    let mut big = small.clone();
    big.monte_carlo.positions = 1024;
    let u = |s: &Study| {
        let snap = run(s);
        let ri = snap.table.response_index(Response::Et).unwrap();
        snap.table.summary(0, ri).u
    };
    let (a, b) = (u(&small), u(&big));
    // 16 × the positions: a quarter of the uncertainty, within the
    // estimators' scatter
    for (x, y, what) in [
        (a.mean, b.mean, "mean"),
        (a.std, b.std, "std"),
        (a.p95, b.p95, "p95"),
    ] {
        let r = x / y;
        assert!((2.5..6.5).contains(&r), "{what}: {x} / {y} = {r}");
    }
    let mut one = small.clone();
    one.monte_carlo.positions = 1;
    let u1 = u(&one);
    assert!(u1.mean.is_nan() && u1.std.is_nan() && u1.p95.is_nan());
}

/// Slider encoders only, one configuration: ez's mean is known to be 0.
fn encoders_only(cap: u32, tolerance_um: f64) -> Study {
    let mut s = Study {
        name: "until".into(),
        ..Study::default()
    };
    s.encoders.slider_mm = 0.01;
    s.monte_carlo.positions = cap;
    s.monte_carlo.samples = 100;
    s.monte_carlo.until = Some(deltatol::study::Until {
        response: Response::Ez,
        statistic: Statistic::Mean,
        tolerance_um: Some(tolerance_um),
        tolerance_arcsec: None,
    });
    s
}

fn run_recording(
    study: &Study,
    threads: usize,
) -> (Snapshot, Vec<deltatol::mc::until::UntilStatus>) {
    let engine = Engine::new(Some(threads)).unwrap();
    let mut seen = Vec::new();
    let snap = engine
        .run(study, &AtomicBool::new(false), &mut |s| {
            if let Some(u) = s.until {
                seen.push(u);
            }
        })
        .unwrap();
    (snap, seen)
}

#[test]
fn until_stops_at_the_first_round_within_the_tolerance_and_finds_the_known_answer() {
    let study = encoders_only(20_000, 0.05);
    let (snap, seen) = run_recording(&study, 2);
    let u = snap.until.expect("until status");
    assert_eq!(snap.state, deltatol::mc::RunState::Done);
    assert!(u.reached && u.half_width <= 0.05, "{u:?}");
    // it stopped early, at the first round within the tolerance
    assert!(snap.clusters_done < 20_000, "{}", snap.clusters_done);
    assert_eq!(seen.last(), Some(&u));
    assert!(seen.len() >= 2, "{seen:?}");
    assert!(
        seen[..seen.len() - 1].iter().all(|s| !s.reached),
        "{seen:?}"
    );
    // the known answer, 0, is inside the interval
    let ri = snap.table.response_index(Response::Ez).unwrap();
    let s = snap.table.summary(0, ri);
    assert!(
        s.mean.abs() <= 1.5 * u.half_width,
        "mean {} ± {}",
        s.mean,
        u.half_width
    );
    // and it took about the trials the textbook says: (2σ/δ)², within the
    // doubling of the rounds and the clustering by position
    let needed = (2.0 * s.std / 0.05).powi(2);
    let done = snap.trials_done as f64;
    assert!(
        done >= 0.5 * needed && done <= 8.0 * needed,
        "{done} trials for {needed}"
    );
    // the same stop on one thread
    let (one, _) = run_recording(&study, 1);
    assert_eq!(one.clusters_done, snap.clusters_done);
    assert_eq!(one.table.moments, snap.table.moments);
}

#[test]
fn until_not_reached_runs_to_the_cap_and_says_so() {
    let study = encoders_only(300, 1e-6);
    let (snap, _) = run_recording(&study, 2);
    let u = snap.until.unwrap();
    assert!(!u.reached);
    assert_eq!(snap.clusters_done, 300);
    assert_eq!(snap.state, deltatol::mc::RunState::Done);
    let text = deltatol::report::text::run_report(&snap, "until");
    assert!(
        text.contains("NOT reached within the cap of 300 positions"),
        "{text}"
    );
    let json =
        deltatol::report::json::to_string(&deltatol::report::json::RunReport::new(&snap, "until"));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["until"]["reached"], false);
    assert_eq!(v["until"]["tolerance"], 1e-6);
}
