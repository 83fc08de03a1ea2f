//! The search's tests: the closed Lagrange form, bounds, grades, and a
//! model that is not monotone against an exhaustive grid.

use super::*;
use crate::optimize::model::{Kind, Poly};
use crate::study::{Param, Reciprocal};

fn factor(name: &str, min: f64, max: f64, a: f64, b: f64, k: f64) -> FactorCost {
    FactorCost {
        name: name.into(),
        param: Param::WristOffset,
        domain: Domain::Continuous {
            min,
            max,
            model: Reciprocal { a, b, k },
        },
    }
}

/// y² = Σ c_j t_j² (pure RSS).
fn rss(c: &[f64]) -> Model {
    let k = c.len();
    let mut hess = vec![0.0; k * k];
    for j in 0..k {
        hess[j * k + j] = 2.0 * c[j];
    }
    Model {
        kind: Kind::Square,
        poly: Poly {
            c0: 0.0,
            lin: vec![0.0; k],
            hess,
        },
        cross: false,
        fit_error: 0.0,
    }
}

#[test]
fn the_pure_rss_case_is_the_closed_lagrange_form() {
    // minimise Σ b_j / t_j subject to Σ c_j t_j² ≤ L²: t_j³ = b_j / (2 λ c_j)
    let b = [0.05, 0.2, 0.1];
    let c = [900.0, 400.0, 2500.0];
    let factors: Vec<FactorCost> = (0..3)
        .map(|j| factor("f", 1e-4, 1.0, 1.0, b[j], 1.0))
        .collect();
    let model = rss(&c);
    let limit: f64 = 3.0;
    let cons = [Constraint {
        model: &model,
        bound: limit * limit,
    }];
    let s = solve(&factors, &cons).unwrap();
    let shape: Vec<f64> = (0..3).map(|j| (b[j] / c[j]).cbrt()).collect();
    let norm: f64 = (0..3)
        .map(|j| c[j] * shape[j] * shape[j])
        .sum::<f64>()
        .sqrt();
    for (j, sj) in shape.iter().enumerate() {
        let exact = sj * limit / norm;
        assert!(
            (s.t[j] - exact).abs() < 1e-6 * exact,
            "{j}: {} vs {exact}",
            s.t[j]
        );
    }
    assert!(model.value(&s.t) <= limit);
}

#[test]
fn bounds_and_free_factors() {
    // f2's cost does not depend on it and it does not enter the check:
    // it goes to its loosest; f1 hits its max
    let factors = vec![
        factor("f0", 0.001, 0.1, 0.0, 0.1, 1.0),
        factor("f1", 0.001, 0.01, 0.0, 0.1, 1.0),
        factor("f2", 0.001, 0.1, 2.0, 0.0, 1.0),
    ];
    let model = rss(&[100.0, 1.0, 0.0]);
    let cons = [Constraint {
        model: &model,
        bound: 0.25,
    }];
    let s = solve(&factors, &cons).unwrap();
    assert_eq!(s.t[1], 0.01);
    assert_eq!(s.t[2], 0.1);
    assert!((model.value(&s.t) - 0.5).abs() < 1e-9);
    assert_eq!(binding(&factors, &cons, &s.t), vec![true]);
    // a free factor that does enter the check is tightened: that is cheaper
    let model = rss(&[100.0, 1.0, 50.0]);
    let cons = [Constraint {
        model: &model,
        bound: 0.25,
    }];
    let s = solve(&factors, &cons).unwrap();
    assert!(s.t[2] < 0.0011, "{}", s.t[2]);
    // infeasible at the tightest point
    let cons = [Constraint {
        model: &model,
        bound: 1e-6,
    }];
    assert!(solve(&factors, &cons).is_none());
}

#[test]
fn grades_are_enumerated_or_searched() {
    use crate::iso286::grades;
    use crate::optimize::cost::GradeOption;
    let all: Vec<GradeOption> = grades(215.0)
        .unwrap()
        .iter()
        .map(|g| GradeOption {
            grade: *g,
            half_width: g.half_width_mm,
            cost: 0.1 / g.half_width_mm,
        })
        .collect();
    let graded = |name: &str| FactorCost {
        name: name.into(),
        param: Param::LinkLength(Some(0)),
        domain: Domain::Graded {
            options: all.clone(),
            all: all.clone(),
        },
    };
    let factors = vec![
        graded("a"),
        graded("b"),
        factor("c", 0.001, 0.2, 0.0, 0.1, 1.0),
    ];
    let model = rss(&[1.0, 4.0, 1.0]);
    let cons = [Constraint {
        model: &model,
        bound: 0.03f64.powi(2),
    }];
    let s = solve(&factors, &cons).unwrap();
    assert!(feasible(&cons, &s.t));
    // brute force over the grades, the continuous factor at its best
    let mut best = f64::INFINITY;
    for ga in &all {
        for gb in &all {
            let room = 0.03f64.powi(2) - ga.half_width.powi(2) - 4.0 * gb.half_width.powi(2);
            if room <= 1e-6 {
                continue;
            }
            let tc = room.sqrt().min(0.2);
            best = best.min(ga.cost + gb.cost + 0.1 / tc);
        }
    }
    assert!((s.cost - best).abs() < 1e-6 * best, "{} vs {best}", s.cost);
}

/// A checked value that falls as a half-width grows, as when calibration
/// absorbs one error with another: y² = 144 + 5000·(t1 − t2/2)² −
/// 2000·t2² + 1000·t3² (µm², t in mm). Loosening t1 towards t2/2, and t2,
/// lowers it; the tightest point (y = 12 µm) breaks a limit of 10 µm that
/// looser points meet.
fn absorbed() -> Model {
    let (a1, r, k, a3) = (5000.0, 0.5, 2000.0, 1000.0);
    #[rustfmt::skip]
    let hess = vec![
        2.0 * a1,      -2.0 * a1 * r,              0.0,
        -2.0 * a1 * r, 2.0 * (a1 * r * r - k),     0.0,
        0.0,           0.0,                        2.0 * a3,
    ];
    Model {
        kind: Kind::Square,
        poly: Poly {
            c0: 144.0,
            lin: vec![0.0; 3],
            hess,
        },
        cross: true,
        fit_error: 0.0,
    }
}

/// The cheapest point of `n`³ spread evenly in ln t over the ranges that
/// meets the constraints.
fn grid_cheapest(factors: &[FactorCost], cons: &[Constraint], n: usize) -> (f64, Vec<f64>) {
    let axis = |f: &FactorCost| -> Vec<f64> {
        let (lo, hi) = f.range();
        (0..n)
            .map(|i| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (n - 1) as f64).exp())
            .collect()
    };
    let axes: Vec<Vec<f64>> = factors.iter().map(axis).collect();
    let mut best = (f64::INFINITY, Vec::new());
    for &a in &axes[0] {
        for &b in &axes[1] {
            for &c in &axes[2] {
                let t = vec![a, b, c];
                let cost = total_cost(factors, &t);
                if feasible(cons, &t) && cost < best.0 {
                    best = (cost, t);
                }
            }
        }
    }
    best
}

#[test]
fn a_model_that_falls_as_a_half_width_grows_is_solved_as_an_exhaustive_grid() {
    let factors = vec![
        factor("t1", 0.01, 0.2, 1.0, 0.05, 1.0),
        factor("t2", 0.01, 0.2, 0.5, 0.02, 1.0),
        factor("t3", 0.01, 0.2, 1.0, 0.05, 1.0),
    ];
    let model = absorbed();
    let cons = [Constraint {
        model: &model,
        bound: model.bound(10.0),
    }];
    let tight = tightest(&factors);
    assert!(!feasible(&cons, &tight), "the tightest point breaks it");
    assert!(!monotone(&factors, &cons, &tight, &[0, 1, 2]));
    let s = solve(&factors, &cons).expect("looser points meet the limit");
    assert!(feasible(&cons, &s.t), "{:?}", s.t);
    let (grid, at) = grid_cheapest(&factors, &cons, 120);
    eprintln!("search {} at {:?}, grid {grid} at {at:?}", s.cost, s.t);
    assert!(grid.is_finite());
    // never dearer than the grid, and the grid is fine enough to be close
    assert!(s.cost <= grid * (1.0 + 1e-9), "{} vs {grid}", s.cost);
    assert!(s.cost >= grid * 0.99, "{} vs {grid}", s.cost);
}

#[test]
fn a_monotone_model_is_recognised_and_a_falling_one_is_not() {
    let factors = vec![
        factor("a", 0.01, 0.2, 1.0, 0.05, 1.0),
        factor("b", 0.01, 0.2, 1.0, 0.05, 1.0),
        factor("c", 0.01, 0.2, 1.0, 0.05, 1.0),
    ];
    let plain = rss(&[1.0, 2.0, 3.0]);
    let cons = [Constraint {
        model: &plain,
        bound: 1.0,
    }];
    let base = tightest(&factors);
    assert!(monotone(&factors, &cons, &base, &[0, 1, 2]));
    // a small negative cross term still grows everywhere in the box: at
    // the tightest a (0.01) and the loosest b, ∂P/∂a = 2·0.01 − 0.09·0.2 > 0
    let mut crossed = rss(&[1.0, 2.0, 3.0]);
    crossed.poly.hess[1] = -0.09;
    crossed.poly.hess[3] = -0.09;
    let cons = [Constraint {
        model: &crossed,
        bound: 1.0,
    }];
    assert!(monotone(&factors, &cons, &base, &[0, 1, 2]));
    crossed.poly.hess[1] = -0.2;
    crossed.poly.hess[3] = -0.2;
    let cons = [Constraint {
        model: &crossed,
        bound: 1.0,
    }];
    assert!(!monotone(&factors, &cons, &base, &[0, 1, 2]));
}

#[test]
fn the_halton_points_are_in_the_open_unit_interval_and_spread() {
    assert_eq!(nth_prime(0), 2);
    assert_eq!(nth_prime(5), 13);
    assert_eq!(halton(1, 0), 0.5);
    assert_eq!(halton(2, 0), 0.25);
    assert!((halton(1, 1) - 1.0 / 3.0).abs() < 1e-15);
    for d in 0..8 {
        let points: Vec<f64> = (1..=1000).map(|i| halton(i, d)).collect();
        assert!(points.iter().all(|u| *u > 0.0 && *u < 1.0));
        // every tenth of the interval holds about a tenth of them
        for bin in 0..10 {
            let n = points
                .iter()
                .filter(|u| (**u * 10.0) as usize == bin)
                .count();
            assert!((80..=120).contains(&n), "dimension {d}, bin {bin}: {n}");
        }
    }
}
