//! The estimator against the exact indices of the Ishigami and the Sobol G
//! functions, its uncertainty against the spread over seeds, and the
//! orderings any estimate must keep (S ≤ ST, a group contains its members).

use std::f64::consts::PI;

use super::*;

/// Ishigami and Homma (1990): sin x1 + a sin² x2 + b x3⁴ sin x1, x uniform
/// in [−π, π)³.
struct Ishigami {
    a: f64,
    b: f64,
}

impl Model for Ishigami {
    fn dims(&self) -> usize {
        3
    }
    fn responses(&self) -> usize {
        1
    }
    fn transform(&self, u: &[f64], x: &mut [f64]) {
        for (x, u) in x.iter_mut().zip(u) {
            *x = -PI + 2.0 * PI * u;
        }
    }
    fn eval(&self, x: &[f64], y: &mut [f64]) {
        y[0] = x[0].sin() + self.a * x[1].sin().powi(2) + self.b * x[2].powi(4) * x[0].sin();
    }
}

impl Ishigami {
    /// The exact (V1, V2, V3, V13) and V.
    fn variances(&self) -> ([f64; 4], f64) {
        let (a, b) = (self.a, self.b);
        let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = 8.0 * b * b * PI.powi(8) / 225.0;
        ([v1, v2, 0.0, v13], v1 + v2 + v13)
    }
}

/// Sobol's G function: Π (|4x_i − 2| + a_i)/(1 + a_i), x uniform in [0, 1)^d.
struct SobolG {
    a: Vec<f64>,
}

impl Model for SobolG {
    fn dims(&self) -> usize {
        self.a.len()
    }
    fn responses(&self) -> usize {
        1
    }
    fn transform(&self, u: &[f64], x: &mut [f64]) {
        x.copy_from_slice(u);
    }
    fn eval(&self, x: &[f64], y: &mut [f64]) {
        y[0] = x
            .iter()
            .zip(&self.a)
            .map(|(x, a)| ((4.0 * x - 2.0).abs() + a) / (1.0 + a))
            .product();
    }
}

impl SobolG {
    fn partial(&self, i: usize) -> f64 {
        1.0 / (3.0 * (1.0 + self.a[i]).powi(2))
    }
    /// The exact closed first-order index of the inputs `set`.
    fn closed(&self, set: &[usize]) -> f64 {
        let all: f64 = (0..self.a.len()).map(|i| 1.0 + self.partial(i)).product();
        let part: f64 = set.iter().map(|&i| 1.0 + self.partial(i)).product();
        (part - 1.0) / (all - 1.0)
    }
    /// The exact total index of `set`: 1 − the closed index of the rest.
    fn total(&self, set: &[usize]) -> f64 {
        let rest: Vec<usize> = (0..self.a.len()).filter(|i| !set.contains(i)).collect();
        1.0 - self.closed(&rest)
    }
}

fn singles(d: usize) -> Vec<Vec<usize>> {
    (0..d).map(|i| vec![i]).collect()
}

fn subjects(d: usize, groups: &[(&str, &[usize])]) -> Subjects {
    Subjects::new(
        (1..=d).map(|i| format!("x{i}")).collect(),
        groups
            .iter()
            .map(|(name, members)| Group {
                name: (*name).to_owned(),
                members: members.to_vec(),
            })
            .collect(),
    )
    .unwrap()
}

/// |estimate − exact| within 3u, and u itself small enough to mean it.
fn assert_recovered(what: &str, got: Index, exact: f64, most_u: f64) {
    assert!(
        got.u > 0.0 && got.u < most_u,
        "{what}: u {} (at most {most_u})",
        got.u
    );
    assert!(
        (got.value - exact).abs() <= 3.0 * got.u,
        "{what}: {} ± {} against the exact {exact}",
        got.value,
        got.u
    );
}

#[test]
fn ishigami_indices_are_recovered_within_their_uncertainty() {
    let f = Ishigami { a: 7.0, b: 0.1 };
    let ([v1, v2, v3, v13], v) = f.variances();
    let subjects = subjects(3, &[("x1x3", &[0, 2]), ("x1x2", &[1, 0])]);
    let run = estimate_model(&f, &subjects, &singles(3), 1 << 16, 7);
    assert_eq!(run.indices.len(), 1);
    let ix = &run.indices[0];
    assert_eq!(ix.samples, 1 << 16);
    assert_eq!(run.sums.left_out, 0);
    // the literature's values: S = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437
    assert!((v1 / v - 0.3139).abs() < 1e-4 && (v2 / v - 0.4424).abs() < 1e-4);
    assert!(((v1 + v13) / v - 0.5576).abs() < 1e-4 && (v13 / v - 0.2437).abs() < 1e-4);
    let first = [v1 / v, v2 / v, v3 / v, (v1 + v13) / v, (v1 + v2) / v];
    let total = [(v1 + v13) / v, v2 / v, v13 / v, (v1 + v13) / v, 1.0];
    for row in 0..5 {
        let name = subjects.name(row);
        assert_recovered(&format!("S {name}"), ix.first[row], first[row], 0.02);
        // a group holding every input but none is exact: its total is 1
        if row == 4 {
            assert!((ix.total[row].value - 1.0).abs() < 0.02);
            continue;
        }
        assert_recovered(&format!("ST {name}"), ix.total[row], total[row], 0.02);
    }
    let interaction = v13 / v;
    assert_recovered("1 − ΣS", ix.interaction, interaction, 0.03);
    assert!(
        (ix.variance - v).abs() < 0.05 * v,
        "variance {}",
        ix.variance
    );
    assert!((ix.mean - 3.5).abs() < 0.05, "mean {}", ix.mean); // a/2
}

#[test]
fn g_function_indices_and_closed_group_indices_are_recovered() {
    let f = SobolG {
        a: vec![0.0, 1.0, 4.5, 9.0, 99.0, 99.0, 99.0, 99.0],
    };
    let groups: [(&str, &[usize]); 3] = [
        ("x1x2", &[0, 1]),
        ("tail", &[4, 5, 6, 7]),
        ("x3x4", &[2, 3]),
    ];
    let subjects = subjects(8, &groups);
    let run = estimate_model(&f, &subjects, &singles(8), 1 << 16, 11);
    let ix = &run.indices[0];
    // 8 inputs and 3 groups: 11 matrices AB besides A and B
    assert_eq!(run.columns.evaluations_per_sample(), 13);
    for i in 0..8 {
        assert_recovered(&format!("S x{}", i + 1), ix.first[i], f.closed(&[i]), 0.02);
        assert_recovered(&format!("ST x{}", i + 1), ix.total[i], f.total(&[i]), 0.02);
    }
    for (g, (name, members)) in groups.iter().enumerate() {
        let row = 8 + g;
        assert_recovered(&format!("S {name}"), ix.first[row], f.closed(members), 0.02);
        assert_recovered(&format!("ST {name}"), ix.total[row], f.total(members), 0.02);
    }
}

#[test]
fn first_order_is_below_total_and_groups_contain_their_members() {
    let f = SobolG {
        a: vec![0.0, 0.5, 3.0, 9.0, 99.0],
    };
    let groups: [(&str, &[usize]); 2] = [("head", &[0, 1, 2]), ("tail", &[3, 4])];
    let subjects = subjects(5, &groups);
    let run = estimate_model(&f, &subjects, &singles(5), 1 << 14, 3);
    let ix = &run.indices[0];
    let within = |a: Index, b: Index| 3.0 * (a.u * a.u + b.u * b.u).sqrt();
    for row in 0..subjects.rows() {
        let (s, st) = (ix.first[row], ix.total[row]);
        assert!(
            s.value <= st.value + within(s, st),
            "{}: S {s:?} above ST {st:?}",
            subjects.name(row)
        );
    }
    for (g, (name, members)) in groups.iter().enumerate() {
        let (sg, stg) = (ix.first[5 + g], ix.total[5 + g]);
        // the closed index holds its members' first-order indices and more
        let sum = members.iter().map(|&i| ix.first[i].value).sum::<f64>();
        let u_sum = members
            .iter()
            .map(|&i| ix.first[i].u.powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            sg.value + 3.0 * (sg.u.powi(2) + u_sum.powi(2)).sqrt() >= sum,
            "{name}"
        );
        for &i in members.iter() {
            let (s, st) = (ix.first[i], ix.total[i]);
            assert!(
                sg.value + within(sg, s) >= s.value,
                "{name} S vs x{}",
                i + 1
            );
            assert!(
                stg.value + within(stg, st) >= st.value,
                "{name} ST vs x{}",
                i + 1
            );
        }
    }
}

#[test]
fn the_reported_uncertainty_matches_the_spread_over_seeds() {
    let f = Ishigami { a: 7.0, b: 0.1 };
    let subjects = subjects(3, &[("x1x3", &[0, 2])]);
    let seeds = 48;
    let rows = subjects.rows();
    let mut first = vec![Vec::new(); rows];
    let mut total = vec![Vec::new(); rows];
    let mut u_first = vec![0.0; rows];
    let mut u_total = vec![0.0; rows];
    for seed in 0..seeds {
        let run = estimate_model(&f, &subjects, &singles(3), 4096, 1000 + seed);
        let ix = &run.indices[0];
        for row in 0..rows {
            first[row].push(ix.first[row].value);
            total[row].push(ix.total[row].value);
            u_first[row] += ix.first[row].u.powi(2) / seeds as f64;
            u_total[row] += ix.total[row].u.powi(2) / seeds as f64;
        }
    }
    let spread = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    for row in 0..rows {
        for (what, values, u2) in [
            ("S", &first[row], u_first[row]),
            ("ST", &total[row], u_total[row]),
        ] {
            let ratio = spread(values) / u2.sqrt();
            assert!(
                (0.7..1.4).contains(&ratio),
                "{what} {}: spread over seeds / reported u = {ratio}",
                subjects.name(row)
            );
        }
    }
    // S3 = 0: its estimates scatter about 0 and are never clipped
    assert!(first[2].iter().any(|&s| s < 0.0) && first[2].iter().any(|&s| s > 0.0));
}

#[test]
fn negative_estimates_are_flagged_not_clipped() {
    let at = |value, u| Index { value, u }.sign();
    assert_eq!(at(0.1, 0.01), Sign::NotNegative);
    assert_eq!(at(0.0, 0.01), Sign::NotNegative);
    assert_eq!(at(-0.005, 0.01), Sign::WithinU);
    assert_eq!(at(-0.01, 0.01), Sign::WithinU);
    assert_eq!(at(-0.02, 0.01), Sign::NegativeBeyondU);
    assert_eq!(at(-0.02, f64::NAN), Sign::NegativeBeyondU);
    assert_eq!(Sign::WithinU.flag(), Some("within u of 0"));
    assert_eq!(Sign::NegativeBeyondU.flag(), Some("negative beyond u"));
    assert_eq!(Sign::NotNegative.flag(), None);
}

#[test]
fn sums_add_exactly_in_any_order() {
    let mut chunk = ChunkSums::new(1, 1);
    let rows: Vec<Vec<f64>> = (0..6)
        .map(|k| {
            (0..CHUNK)
                .map(|t| ((t * 7 + k * 13) % 29) as f64 / 7.3 - 2.0)
                .collect()
        })
        .collect();
    let mut parts = Vec::new();
    for k in 0..6 {
        let mut s = SobolSums::new(1, 1);
        chunk.clear(CHUNK);
        let (za, zb, y) = (&rows[k], &rows[(k + 1) % 6], &rows[(k + 2) % 6]);
        chunk.base(0, za, zb);
        chunk.column(0, 0, (za, zb), y, (0.1, 1.3));
        s.add_chunk(k as u64, &chunk);
        parts.push(s);
    }
    let fold = |order: &[usize]| {
        let mut total = SobolSums::new(1, 1);
        for &k in order {
            total.add(&parts[k]);
        }
        total
    };
    let forward = fold(&[0, 1, 2, 3, 4, 5]);
    assert_eq!(forward, fold(&[5, 3, 1, 0, 4, 2]));
    assert_eq!(forward.samples(), 6 * CHUNK as u64);
    // the lanes' sums are those of a plain loop, to rounding
    let (za, zb, y) = (&rows[0], &rows[1], &rows[2]);
    chunk.clear(CHUNK);
    chunk.column(0, 0, (za, zb), y, (0.1, 1.3));
    let keep = vec![true; CHUNK];
    let mut plain = ChunkSums::new(1, 1);
    plain.clear(CHUNK);
    plain.column_kept(0, 0, (za, zb), y, (0.1, 1.3), &keep);
    let mut a = SobolSums::new(1, 1);
    let mut b = SobolSums::new(1, 1);
    a.add_chunk(0, &chunk);
    b.add_chunk(0, &plain);
    for (x, y) in a.sums.iter().zip(&b.sums) {
        assert!((x - y).abs() < 1 << 12, "{x} vs {y}");
    }
}

/// Ishigami beside a constant response.
struct WithConstant(Ishigami);

impl Model for WithConstant {
    fn dims(&self) -> usize {
        3
    }
    fn responses(&self) -> usize {
        2
    }
    fn transform(&self, u: &[f64], x: &mut [f64]) {
        self.0.transform(u, x);
    }
    fn eval(&self, x: &[f64], y: &mut [f64]) {
        self.0.eval(x, &mut y[..1]);
        y[1] = 4.25;
    }
}

#[test]
fn a_response_without_variance_has_no_indices_and_no_say_in_the_width() {
    let f = WithConstant(Ishigami { a: 7.0, b: 0.1 });
    let run = estimate_model(&f, &subjects(3, &[]), &singles(3), 4096, 5);
    let (varies, constant) = (&run.indices[0], &run.indices[1]);
    assert_eq!(constant.variance, 0.0);
    assert_eq!(constant.mean, 4.25);
    assert!(
        constant
            .first
            .iter()
            .chain(&constant.total)
            .all(|i| i.value.is_nan())
    );
    assert!(constant.widest().is_nan());
    assert_eq!(widest(&run.indices), varies.widest());
    assert!(varies.widest() > 0.0);
}
