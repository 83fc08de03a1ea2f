use deltatol::mc::{self, RunOptions};
use deltatol::study::*;
use std::sync::atomic::AtomicBool;
fn f(name: &str, param: Param, low: f64, high: f64) -> Factor {
    Factor {
        name: name.into(),
        param,
        low,
        high,
        distribution: Distribution::Uniform,
    }
}
#[test]
fn perf() {
    let mut s = Study {
        name: "thesis".into(),
        factors: vec![
            f("l1", Param::LinkLength(Some(0)), 0.01, 0.1),
            f("l2", Param::LinkLength(Some(1)), 0.01, 0.1),
            f("l3", Param::LinkLength(Some(2)), 0.01, 0.1),
            f("Rp", Param::PlatformRadius(None), 0.015, 0.15),
            f("s", Param::RailRadius(None), 0.02, 0.2),
            f("h", Param::WristOffset, 0.01, 0.1),
        ],
        ..Study::default()
    };
    s.factors.truncate(0);
    s.monte_carlo.positions = std::env::var("P")
        .map(|v| v.parse().unwrap())
        .unwrap_or(100);
    let th: usize = std::env::var("T").map(|v| v.parse().unwrap()).unwrap_or(2);
    let cancel = AtomicBool::new(false);
    // 64 copies of a zero-factor run to emulate 2^6 until analysis lands
    let t0 = std::time::Instant::now();
    let mut n = 0;
    let mut sf = s.clone();
    sf.monte_carlo.positions *= 64;
    let snap = mc::run(&sf, &RunOptions { threads: Some(th) }, &cancel, &mut |_| {}).unwrap();
    n += snap.samples_done;
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "PERF threads={th} samples={n} {:.3}s {:.1} Msamples/s",
        dt,
        n as f64 / dt / 1e6
    );
}
