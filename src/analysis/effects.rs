//! Input validation and the orthogonal decomposition of a 2^k design or a
//! regular 2^(k−p) fraction: the fast Walsh–Hadamard transform of the
//! run totals over the base design (one contrast per column, i.e. per term
//! of the [`Layout`]), effects, coefficients and sums of squares, the total,
//! block and pure-error sums of squares, and the main-effect and two-way
//! interaction mean tables.

use super::AnalysisError;
use super::layout::Layout;
use super::{FactorialData, Interaction, MainEffect};
use crate::design::{FractionalDesign, treatment_label};

/// Largest supported number of factors (the study's rule).
use super::MAX_FACTORS;

/// Checks the shape and values of `data` as a full 2^k design; returns (k, n).
pub fn validate(data: &FactorialData) -> Result<(usize, usize), AnalysisError> {
    let k = data.factors.len();
    if k > MAX_FACTORS {
        return Err(AnalysisError::TooManyFactors { k });
    }
    let configs = 1usize << k;
    if data.y.len() != configs {
        return Err(AnalysisError::WrongRunCount {
            got: data.y.len(),
            design: format!("2^{k}"),
            runs: configs,
        });
    }
    let n = check_observations(data, |c| treatment_label(c, k))?;
    Ok((k, n))
}

/// Checks the shape and values of `data` as the runs of `design` (in its
/// run order); returns n.
pub fn validate_design(
    data: &FactorialData,
    design: &FractionalDesign,
) -> Result<usize, AnalysisError> {
    if data.factors != design.factors() {
        return Err(AnalysisError::FactorsMismatch {
            data: data.factors.join(", "),
            design: design.factors().join(", "),
        });
    }
    if data.y.len() != design.runs() {
        return Err(AnalysisError::WrongRunCount {
            got: data.y.len(),
            design: design.fraction_name(),
            runs: design.runs(),
        });
    }
    check_observations(data, |r| design.label(r))
}

/// Every configuration has the same number n ≥ 1 of finite observations;
/// returns n.
fn check_observations(
    data: &FactorialData,
    label: impl Fn(usize) -> String,
) -> Result<usize, AnalysisError> {
    let n = data.y.first().map_or(0, Vec::len);
    if n == 0 {
        return Err(AnalysisError::NoObservations { config: label(0) });
    }
    for (c, row) in data.y.iter().enumerate() {
        if row.len() != n {
            return Err(AnalysisError::UnequalReplicates {
                config: label(c),
                replicates: row.len(),
                first: label(0),
                first_replicates: n,
            });
        }
        if let Some(r) = row.iter().position(|v| !v.is_finite()) {
            return Err(AnalysisError::NotFinite {
                config: label(c),
                replicate: r + 1,
                value: row[r],
            });
        }
    }
    Ok(n)
}

/// In-place transform from configuration values `v[c]` to contrasts
/// `Σ_c sign(c, mask) · v[c]`, where `sign` is the product of the coded
/// levels of the factors in `mask` (+1 high, −1 low). Index 0 gets the sum.
/// O(k · 2^k). `v.len()` must be a power of two.
pub fn contrasts_in_place(v: &mut [f64]) {
    let len = v.len();
    let mut h = 1;
    while h < len {
        for block in v.chunks_mut(2 * h) {
            let (lo, hi) = block.split_at_mut(h);
            for (a, b) in lo.iter_mut().zip(hi.iter_mut()) {
                let (x, y) = (*a, *b);
                *a = x + y;
                *b = y - x;
            }
        }
        h *= 2;
    }
}

/// The transpose of [`contrasts_in_place`]: from per-term values `v[mask]`
/// to `Σ_mask sign(c, mask) · v[mask]` per configuration `c`.
pub fn synthesize_in_place(v: &mut [f64]) {
    let len = v.len();
    let mut h = 1;
    while h < len {
        for block in v.chunks_mut(2 * h) {
            let (lo, hi) = block.split_at_mut(h);
            for (a, b) in lo.iter_mut().zip(hi.iter_mut()) {
                let (x, y) = (*a, *b);
                *a = x - y;
                *b = x + y;
            }
        }
        h *= 2;
    }
}

/// Everything the rest of the analysis derives from: all indexed by term
/// index of the layout (for a full design the term mask; index 0, the
/// grand total, is unused for effects and SS).
#[derive(Clone, Debug)]
pub struct Decomposition<'a> {
    pub layout: &'a Layout,
    pub k: usize,
    pub n: usize,
    pub grand_mean: f64,
    /// Mean of each configuration (run) over its replicates.
    pub config_means: Vec<f64>,
    pub contrasts: Vec<f64>,
    pub effects: Vec<f64>,
    pub coefs: Vec<f64>,
    pub ss: Vec<f64>,
    pub ss_total: f64,
    /// Zero unless blocked with n > 1.
    pub ss_blocks: f64,
    /// Pure-error SS (within-configuration, after blocks when blocked);
    /// zero when n = 1.
    pub ss_pure_error: f64,
}

/// Decomposes validated data (`n` from [`validate`] or [`validate_design`]).
pub fn decompose<'a>(data: &FactorialData, layout: &'a Layout, n: usize) -> Decomposition<'a> {
    let k = layout.k;
    let configs = layout.runs();
    let total_n = (n * configs) as f64;
    let mut totals: Vec<f64> = data.y.iter().map(|row| row.iter().sum()).collect();
    let grand_mean = totals.iter().sum::<f64>() / total_n;
    let config_means: Vec<f64> = totals.iter().map(|t| t / n as f64).collect();

    let ss_total: f64 = data
        .y
        .iter()
        .flatten()
        .map(|v| (v - grand_mean) * (v - grand_mean))
        .sum();

    let blocked = data.blocked && n > 1;
    let block_means: Vec<f64> = (0..n)
        .map(|r| data.y.iter().map(|row| row[r]).sum::<f64>() / configs as f64)
        .collect();
    let ss_blocks = if blocked {
        block_means
            .iter()
            .map(|b| configs as f64 * (b - grand_mean) * (b - grand_mean))
            .sum()
    } else {
        0.0
    };
    // Computed directly (not as a difference) so it is never negative.
    let ss_pure_error: f64 = if n > 1 {
        data.y
            .iter()
            .zip(&config_means)
            .map(|(row, m)| {
                row.iter()
                    .zip(&block_means)
                    .map(|(v, b)| {
                        let d = if blocked {
                            v - m - b + grand_mean
                        } else {
                            v - m
                        };
                        d * d
                    })
                    .sum::<f64>()
            })
            .sum()
    } else {
        0.0
    };

    contrasts_in_place(&mut totals);
    let contrasts = if layout.is_fraction() {
        // Per term: its column's contrast, with the sign of its name.
        (0..configs)
            .map(|t| {
                let c = totals[layout.column(t)];
                if layout.negative(t) { -c } else { c }
            })
            .collect()
    } else {
        totals
    };
    let half = if configs == 1 {
        1.0
    } else {
        (n * (configs / 2)) as f64
    };
    let mut effects: Vec<f64> = contrasts.iter().map(|c| c / half).collect();
    let mut ss: Vec<f64> = contrasts.iter().map(|c| c * c / total_n).collect();
    effects[0] = 0.0;
    ss[0] = 0.0;
    let coefs = effects.iter().map(|e| e / 2.0).collect();

    Decomposition {
        layout,
        k,
        n,
        grand_mean,
        config_means,
        contrasts,
        effects,
        coefs,
        ss,
        ss_total,
        ss_blocks,
        ss_pure_error,
    }
}

/// Per factor: the means at its low and high level and their difference.
/// `p` is filled in by the caller.
pub fn main_effects(dec: &Decomposition, names: &[String]) -> Vec<MainEffect> {
    match dec.layout.configurations() {
        None => main_effect_table(dec, names, |c| c),
        Some(configs) => main_effect_table(dec, names, |c| configs[c]),
    }
}

/// `config(c)`: the factors at their high level in run `c`.
fn main_effect_table(
    dec: &Decomposition,
    names: &[String],
    config: impl Fn(usize) -> usize,
) -> Vec<MainEffect> {
    let configs = dec.config_means.len();
    let half = (configs / 2).max(1) as f64;
    (0..dec.k)
        .map(|j| {
            let (mut low, mut high) = (0.0, 0.0);
            for (c, m) in dec.config_means.iter().enumerate() {
                if config(c) >> j & 1 == 1 {
                    high += m;
                } else {
                    low += m;
                }
            }
            let (low_mean, high_mean) = (low / half, high / half);
            MainEffect {
                factor: names[j].clone(),
                low_mean,
                high_mean,
                effect: high_mean - low_mean,
                p: None,
            }
        })
        .collect()
}

/// Every pair of factors a < b (a outer): means at the four level pairs.
/// In a fraction of resolution ≥ 3 every pair of levels has a quarter of
/// the runs.
pub fn interactions(dec: &Decomposition, names: &[String]) -> Vec<Interaction> {
    match dec.layout.configurations() {
        None => interaction_tables(dec, names, |c| c),
        Some(configs) => interaction_tables(dec, names, |c| configs[c]),
    }
}

fn interaction_tables(
    dec: &Decomposition,
    names: &[String],
    config: impl Fn(usize) -> usize,
) -> Vec<Interaction> {
    let quarter = (dec.config_means.len() / 4).max(1) as f64;
    let mut out = Vec::new();
    for a in 0..dec.k {
        for b in a + 1..dec.k {
            let mut sums = [[0.0; 2]; 2];
            for (c, m) in dec.config_means.iter().enumerate() {
                let x = config(c);
                sums[x >> a & 1][x >> b & 1] += m;
            }
            let means = sums.map(|row| row.map(|s| s / quarter));
            out.push(Interaction {
                a: names[a].clone(),
                b: names[b].clone(),
                means,
            });
        }
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Tiny deterministic generator (xorshift64*), uniform in [0, 1).
    pub(crate) struct Rng(u64);
    impl Rng {
        pub(crate) fn new(seed: u64) -> Self {
            Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
        }
        pub(crate) fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn names(k: usize) -> Vec<String> {
        (0..k).map(|j| format!("x{j}")).collect()
    }

    fn random_data(k: usize, n: usize, seed: u64, blocked: bool) -> FactorialData {
        let mut rng = Rng::new(seed);
        FactorialData {
            factors: names(k),
            y: (0..1 << k)
                .map(|_| (0..n).map(|_| 10.0 * rng.next() - 3.0).collect())
                .collect(),
            blocked,
        }
    }

    #[test]
    fn fwht_matches_naive_sign_table() {
        let (k, n) = (5, 3);
        let data = random_data(k, n, 7, false);
        let layout = Layout::full(k);
        let dec = decompose(&data, &layout, n);
        for mask in 1..1usize << k {
            let mut contrast = 0.0;
            for (c, row) in data.y.iter().enumerate() {
                let mut sign = 1.0;
                for j in 0..k {
                    if mask >> j & 1 == 1 {
                        sign *= if c >> j & 1 == 1 { 1.0 } else { -1.0 };
                    }
                }
                contrast += sign * row.iter().sum::<f64>();
            }
            let effect = contrast / (n as f64 * 16.0);
            assert!(
                (dec.effects[mask] - effect).abs() < 1e-12,
                "mask {mask}: {} vs {effect}",
                dec.effects[mask]
            );
            assert!((dec.ss[mask] - contrast * contrast / (n as f64 * 32.0)).abs() < 1e-9);
        }
    }

    #[test]
    fn synthesis_is_transpose_of_contrasts() {
        let mut rng = Rng::new(3);
        let x: Vec<f64> = (0..16).map(|_| rng.next()).collect();
        let z: Vec<f64> = (0..16).map(|_| rng.next()).collect();
        let (mut cx, mut sz) = (x.clone(), z.clone());
        contrasts_in_place(&mut cx);
        synthesize_in_place(&mut sz);
        // <S x, z> == <x, S^T z>
        let lhs: f64 = cx.iter().zip(&z).map(|(a, b)| a * b).sum();
        let rhs: f64 = x.iter().zip(&sz).map(|(a, b)| a * b).sum();
        assert!((lhs - rhs).abs() < 1e-12);
        // S^T S = 2^k I
        let mut back = cx.clone();
        synthesize_in_place(&mut back);
        for (a, b) in back.iter().zip(&x) {
            assert!((a / 16.0 - b).abs() < 1e-12);
        }
    }

    #[test]
    fn sums_of_squares_add_up_to_total() {
        for (k, n, blocked) in [(3, 3, false), (4, 2, true), (2, 5, true), (0, 4, false)] {
            let data = random_data(k, n, 11 + k as u64, blocked);
            let layout = Layout::full(k);
            let dec = decompose(&data, &layout, n);
            let sum: f64 = dec.ss.iter().sum::<f64>() + dec.ss_blocks + dec.ss_pure_error;
            assert!(
                (sum - dec.ss_total).abs() < 1e-9 * dec.ss_total.max(1.0),
                "k={k} n={n} blocked={blocked}: {sum} vs {}",
                dec.ss_total
            );
        }
    }

    #[test]
    fn main_effects_and_interaction_means_agree_with_effects() {
        let (k, n) = (4, 2);
        let data = random_data(k, n, 5, false);
        let layout = Layout::full(k);
        let dec = decompose(&data, &layout, n);
        let names = names(k);
        for (j, me) in main_effects(&dec, &names).iter().enumerate() {
            assert!((me.effect - dec.effects[1 << j]).abs() < 1e-12);
            assert!((me.low_mean + me.high_mean - 2.0 * dec.grand_mean).abs() < 1e-12);
        }
        let inter = interactions(&dec, &names);
        assert_eq!(inter.len(), 6);
        let first = &inter[0];
        assert_eq!((first.a.as_str(), first.b.as_str()), ("x0", "x1"));
        let m = first.means;
        // AB effect = ((hh − hl) − (lh − ll)) / 2
        let ab = (m[1][1] - m[1][0] - m[0][1] + m[0][0]) / 2.0;
        assert!((ab - dec.effects[0b11]).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_problem() {
        let mut d = random_data(2, 2, 1, false);
        d.y.pop();
        assert!(validate(&d).unwrap_err().to_string().contains("needs 4"));
        let mut d = random_data(2, 2, 1, false);
        d.y[3].push(1.0);
        assert!(
            validate(&d)
                .unwrap_err()
                .to_string()
                .contains("configuration ab has 3 replicates")
        );
        let mut d = random_data(2, 2, 1, false);
        d.y[1][1] = f64::NAN;
        assert!(
            validate(&d)
                .unwrap_err()
                .to_string()
                .contains("configuration a, replicate 2")
        );
        let mut d = random_data(1, 1, 1, false);
        d.y = vec![vec![], vec![]];
        assert!(
            validate(&d)
                .unwrap_err()
                .to_string()
                .contains("no observations")
        );
        let d = FactorialData {
            factors: names(13),
            y: vec![],
            blocked: false,
        };
        assert!(validate(&d).unwrap_err().to_string().contains("at most 12"));
    }
}
