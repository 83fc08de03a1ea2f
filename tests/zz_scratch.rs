use deltatol::mc::{self, RunOptions, reference};
use deltatol::study::*;
use std::sync::atomic::AtomicBool;
fn factor(name: &str, param: Param, low: f64, high: f64, distribution: Distribution) -> Factor {
    Factor {
        name: name.into(),
        param,
        low,
        high,
        distribution,
    }
}
fn tolerance(param: Param, half_width: f64, distribution: Distribution) -> Tolerance {
    Tolerance {
        param,
        half_width,
        distribution,
    }
}
include!("/tmp/studies.rs");
#[test]
fn scratch() {
    for s in studies() {
        for c in 0..s.configurations() {
            let one = s.configuration_study(c);
            let cancel = AtomicBool::new(false);
            let f1 = mc::run(&one, &RunOptions { threads: Some(1) }, &cancel, &mut |_| {}).unwrap();
            let f2 = mc::run(&one, &RunOptions { threads: Some(2) }, &cancel, &mut |_| {}).unwrap();
            assert_eq!(*f1.table, *f2.table);
            let r = reference::run(&one);
            assert_eq!(f1.table.infeasible, r.infeasible);
            let diff: Vec<(usize, u64, u64)> = f1
                .table
                .counts
                .iter()
                .zip(&r.counts)
                .enumerate()
                .filter(|(_, (a, b))| a != b)
                .map(|(i, (a, b))| (i, *a, *b))
                .collect();
            if !diff.is_empty() {
                println!(
                    "{} {c}: diff {:?} (slot {} bin {})",
                    s.name,
                    diff,
                    diff[0].0 / 258,
                    diff[0].0 % 258
                );
            }
            for (a, b) in f1.table.moments.iter().zip(&r.moments) {
                let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(y.abs()).max(a.std());
                assert!(
                    rel(a.mean, b.mean) < 1e-12 && rel(a.std(), b.std()) < 1e-12,
                    "{} {c}: {:?} {:?} {} {}",
                    s.name,
                    a,
                    b,
                    rel(a.mean, b.mean),
                    rel(a.std(), b.std())
                );
            }
            println!(
                "{} config {c}: et std {:.4} um, shift mean {:.4}",
                s.name,
                f1.table.summary(0, 3).std,
                f1.table.summary(0, 6).mean
            );
        }
    }
}
