//! The loop on checked values given in closed form (no Monte Carlo): one
//! that falls as a half-width grows, against an exhaustive grid, and one
//! whose models miss the run of the factorial that passes.

use super::*;
use crate::optimize::cost::Domain;
use crate::study::{Param, Reciprocal};

fn factor(name: &str, min: f64, max: f64, b: f64) -> FactorCost {
    FactorCost {
        name: name.into(),
        param: Param::WristOffset,
        domain: Domain::Continuous {
            min,
            max,
            model: Reciprocal { a: 1.0, b, k: 1.0 },
        },
    }
}

/// The runs of a full two-level factorial of `levels`, first factor fastest.
fn factorial(levels: &[(f64, f64)]) -> Vec<Vec<f64>> {
    (0..1usize << levels.len())
        .map(|mask| {
            levels
                .iter()
                .enumerate()
                .map(|(j, &(lo, hi))| if mask >> j & 1 == 1 { hi } else { lo })
                .collect()
        })
        .collect()
}

/// Runs the loop for one check `statistic ≤ limit` whose value (and u) at
/// t is `truth(t)`, the factorial at `levels`: the outcome and the runs.
fn allocate(
    factors: &[FactorCost],
    levels: &[(f64, f64)],
    limit: f64,
    truth: &dyn Fn(&[f64]) -> (f64, f64),
) -> (Outcome, Vec<Corner>) {
    let runs_t = factorial(levels);
    let (y, u): (Vec<f64>, Vec<f64>) = runs_t.iter().map(|t| truth(t)).unzip();
    let mut corners: Vec<Corner> = runs_t
        .iter()
        .enumerate()
        .filter(|(r, _)| upper(y[*r], u[*r]) <= limit)
        .map(|(r, t)| Corner {
            label: format!("run {r}"),
            cost: search::total_cost(factors, t),
            half_widths: t.clone(),
        })
        .collect();
    corners.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    let values = vec![(y, u)];
    let start = Start {
        factors,
        statistics: vec![Statistic::Std],
        limits: vec![limit],
        runs_t: &runs_t,
        values: &values,
        corners: &corners,
        common_random_numbers: true,
    };
    let outcome = run(&start, &mut |t, binding| {
        let (value, u) = truth(&t);
        Ok(Verified {
            pass: vec![upper(value, u) <= limit],
            values: vec![value],
            u: vec![u],
            t,
            binding,
        })
    })
    .unwrap();
    (outcome, corners)
}

/// The cheapest point of an `n`-per-factor grid, even in ln t over the
/// ranges, whose value + 2u is within `limit`.
fn grid_cheapest(
    factors: &[FactorCost],
    n: usize,
    limit: f64,
    truth: &dyn Fn(&[f64]) -> (f64, f64),
) -> f64 {
    let axes: Vec<Vec<f64>> = factors
        .iter()
        .map(|f| {
            let (lo, hi) = f.range();
            (0..n)
                .map(|i| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (n - 1) as f64).exp())
                .collect()
        })
        .collect();
    let mut best = f64::INFINITY;
    let mut index = vec![0usize; factors.len()];
    loop {
        let t: Vec<f64> = index.iter().enumerate().map(|(j, &i)| axes[j][i]).collect();
        let (value, u) = truth(&t);
        if upper(value, u) <= limit {
            best = best.min(search::total_cost(factors, &t));
        }
        let mut j = 0;
        loop {
            if j == index.len() {
                return best;
            }
            index[j] += 1;
            if index[j] < n {
                break;
            }
            index[j] = 0;
            j += 1;
        }
    }
}

/// Calibration absorbing an error with another: y² = 144 + 5000·(t1 −
/// t2/2)² − 2000·t2² + 1000·t3² (µm², t in mm). The tightest point (12 µm)
/// and every run of the factorial but one break 10 µm; looser points in
/// between meet it.
fn absorbed(t: &[f64]) -> (f64, f64) {
    let y2 =
        144.0 + 5000.0 * (t[0] - 0.5 * t[1]).powi(2) - 2000.0 * t[1] * t[1] + 1000.0 * t[2] * t[2];
    (y2.max(0.0).sqrt(), 0.0)
}

#[test]
fn a_value_that_falls_as_a_half_width_grows_is_allocated_as_an_exhaustive_grid() {
    let factors = vec![
        factor("t1", 0.01, 0.2, 0.05),
        factor("t2", 0.01, 0.2, 0.02),
        factor("t3", 0.01, 0.2, 0.05),
    ];
    let levels = [(0.02, 0.2); 3];
    let (outcome, corners) = allocate(&factors, &levels, 10.0, &absorbed);
    assert_eq!(outcome.verdict, Verdict::Found);
    assert!(outcome.answer.passes());
    let cost = search::total_cost(&factors, &outcome.answer.t);
    let grid = grid_cheapest(&factors, 60, 10.0, &absorbed);
    eprintln!(
        "loop {cost} at {:?} in {} runs, grid {grid}, corner {:?}",
        outcome.answer.t,
        outcome.verified.len(),
        corners.first().map(|c| c.cost)
    );
    assert_eq!(corners.len(), 1, "one run of the factorial passes");
    assert!(cost < corners[0].cost);
    // within 1 % of the grid (the answer's 3 digits, rounded down, and its
    // aim a little inside the limit cost a little)
    assert!(cost <= 1.01 * grid, "loop {cost}, grid {grid}");
    assert!(outcome.verified.len() <= MAX_RUNS);
}

#[test]
fn a_passing_run_of_the_factorial_the_models_miss_is_the_answer() {
    // y² through 400, 400, 400 and 9.99² at the runs of the box's
    // corners, exactly a square model: the models know it, and aim just
    // inside the limit, which they find nowhere; the tightest point fails
    let (lo, hi) = (0.01, 0.1);
    let c12 = (9.99f64 * 9.99 - 400.0) / ((hi - lo) * (hi - lo));
    let c1 = -c12 * lo / (hi + lo);
    let c0 = 400.0 - 2.0 * c1 * lo * lo - c12 * lo * lo;
    let truth = move |t: &[f64]| -> (f64, f64) {
        let y2 = c0 + c1 * (t[0] * t[0] + t[1] * t[1]) + c12 * t[0] * t[1];
        (y2.max(0.0).sqrt(), 0.0)
    };
    for t in factorial(&[(lo, hi); 2]) {
        let want = if t == [hi, hi] { 9.99 } else { 20.0 };
        assert!((truth(&t).0 - want).abs() < 1e-9, "{t:?}");
    }
    let factors = vec![factor("a", lo, hi, 0.05), factor("b", lo, hi, 0.05)];
    let (outcome, corners) = allocate(&factors, &[(lo, hi); 2], 10.0, &truth);
    assert_eq!(corners.len(), 1);
    assert_eq!(
        outcome.verdict,
        Verdict::Found,
        "a run of the factorial passes"
    );
    assert_eq!(outcome.answer.t, corners[0].half_widths);
    let fallback = outcome.fallback.expect("fell back to the run");
    assert_eq!(fallback.corner, corners[0].label);
    assert_eq!(fallback.searched_cost, None, "the search verified no pass");
}
