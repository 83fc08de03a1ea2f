//! Keyed random streams and the unit distributions.
//!
//! Every stream is keyed by what it is for, never by a thread or by work
//! order: (seed, replicate, position, chunk, source key) for the unit draws
//! of one source over one chunk of 256 trials of a position ([`chunk_stream`]),
//! (seed, replicate, position, TARGET) for the target position. Keying by
//! chunk lets any chunk be drawn on its own, so work can be cut finer than
//! a position and a run can later be extended by more trials without
//! changing the ones it has.
//!
//! Without common random numbers the key also holds the configuration's own
//! key ([`crate::mc::plan::Plan::config_keys`]: a hash of its sources and
//! half-widths, not of its index), so a configuration draws the same numbers
//! in a factorial run and exported on its own. Source keys are derived from
//! the parameter name, so a source draws the same numbers whatever else the
//! study contains: the exported single configuration sees exactly the draws
//! it saw in the factorial run.

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution as _, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::study::Distribution;

/// Key of the target-position stream.
pub const TARGET: u64 = 0x7461_7267_6574_0001;

/// SplitMix64's finalizer: a bijective 64-bit mixer.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Stable 64-bit key of a name (FNV-1a, then mixed).
pub fn key_of(name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    mix64(h)
}

/// The stream for (seed, replicate, position, key, configuration key or none).
pub fn stream(
    seed: u64,
    replicate: u32,
    position: u32,
    key: u64,
    config: Option<u64>,
) -> Xoshiro256PlusPlus {
    let mut h = mix64(seed ^ 0x6465_6c74_6174_6f6c);
    h = mix64(h ^ u64::from(replicate));
    h = mix64(h ^ (u64::from(position) << 1 | 1));
    h = mix64(h ^ key);
    if let Some(c) = config {
        h = mix64(h ^ c.wrapping_add(0x9e37_79b9_7f4a_7c15));
    }
    Xoshiro256PlusPlus::seed_from_u64(h)
}

/// The stream of unit draws of source `key` for trials
/// `chunk·CHUNK..(chunk + 1)·CHUNK` of a position.
pub fn chunk_stream(
    seed: u64,
    replicate: u32,
    position: u32,
    chunk: u32,
    key: u64,
    config: Option<u64>,
) -> Xoshiro256PlusPlus {
    let chunk_key = mix64(key ^ mix64(u64::from(chunk).wrapping_add(0x6368_756e_6b00_0001)));
    stream(seed, replicate, position, chunk_key, config)
}

/// A uniform double in [0, 1) from the top 53 bits.
#[inline(always)]
pub fn unit_f64(rng: &mut impl Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Fills `out` with draws of the unit (half-width 1) distribution.
pub fn fill_unit(distribution: Distribution, rng: &mut Xoshiro256PlusPlus, out: &mut [f64]) {
    match distribution {
        Distribution::Uniform => {
            for x in out.iter_mut() {
                *x = 2.0 * unit_f64(rng) - 1.0;
            }
        }
        Distribution::Normal => {
            for x in out.iter_mut() {
                let z: f64 = StandardNormal.sample(rng);
                *x = z * (1.0 / 3.0);
            }
        }
        Distribution::Triangular => {
            for x in out.iter_mut() {
                *x = unit_f64(rng) + unit_f64(rng) - 1.0;
            }
        }
    }
}

/// A target: TCP position uniform in the working cylinder (mm) and a wrist
/// orientation (roll α, pitch β, rad) uniform in ±tilt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub p_mm: [f64; 3],
    pub alpha_rad: f64,
    pub beta_rad: f64,
}

pub fn target(
    rng: &mut Xoshiro256PlusPlus,
    radius_mm: f64,
    z_min_mm: f64,
    z_max_mm: f64,
    tilt_rad: f64,
) -> Target {
    let r = radius_mm * unit_f64(rng).sqrt();
    let (s, c) = (std::f64::consts::TAU * unit_f64(rng)).sin_cos();
    let z = z_min_mm + (z_max_mm - z_min_mm) * unit_f64(rng);
    let alpha = tilt_rad * (2.0 * unit_f64(rng) - 1.0);
    let beta = tilt_rad * (2.0 * unit_f64(rng) - 1.0);
    Target {
        p_mm: [r * c, r * s, z],
        alpha_rad: alpha,
        beta_rad: beta,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(d: Distribution) -> (f64, f64, f64, f64) {
        let mut rng = stream(1, 0, 0, 42, None);
        let mut v = vec![0.0; 200_000];
        fill_unit(d, &mut rng, &mut v);
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (mean, std, min, max)
    }

    #[test]
    fn unit_distributions_have_the_documented_spread() {
        for d in Distribution::ALL {
            let (mean, std, min, max) = moments(d);
            assert!(mean.abs() < 0.005, "{d:?} mean {mean}");
            assert!(
                (std - d.unit_std()).abs() < 0.005,
                "{d:?} std {std} vs {}",
                d.unit_std()
            );
            if d != Distribution::Normal {
                assert!(min >= -1.0 && max <= 1.0, "{d:?} {min} {max}");
            }
        }
    }

    #[test]
    fn streams_depend_on_every_key_part_only() {
        let draw =
            |s: u64, r: u32, p: u32, k: u64, c: Option<u64>| stream(s, r, p, k, c).next_u64();
        let base = draw(1, 0, 0, 7, None);
        assert_eq!(base, draw(1, 0, 0, 7, None));
        for other in [
            draw(2, 0, 0, 7, None),
            draw(1, 1, 0, 7, None),
            draw(1, 0, 1, 7, None),
            draw(1, 0, 0, 8, None),
            draw(1, 0, 0, 7, Some(0)),
        ] {
            assert_ne!(base, other);
        }
        assert_ne!(key_of("link_length[1]"), key_of("link_length[2]"));
        let chunk = |c: u32, k: u64| chunk_stream(1, 0, 0, c, k, None).next_u64();
        assert_eq!(chunk(3, 7), chunk(3, 7));
        assert_ne!(chunk(3, 7), chunk(4, 7));
        assert_ne!(chunk(3, 7), chunk(3, 8));
        assert_ne!(chunk(0, 7), base);
    }

    #[test]
    fn targets_fill_the_cylinder_uniformly() {
        let mut rng = stream(3, 0, 0, TARGET, None);
        let n = 100_000;
        let mut inner = 0;
        for _ in 0..n {
            let t = target(&mut rng, 80.0, 200.0, 400.0, 0.5);
            let r = (t.p_mm[0].powi(2) + t.p_mm[1].powi(2)).sqrt();
            assert!(r <= 80.0 && t.p_mm[2] >= 200.0 && t.p_mm[2] < 400.0);
            assert!(t.alpha_rad.abs() <= 0.5 && t.beta_rad.abs() <= 0.5);
            if r < 40.0 {
                inner += 1;
            }
        }
        // area fraction of the inner half-radius disc is 1/4
        let f = inner as f64 / n as f64;
        assert!((f - 0.25).abs() < 0.01, "{f}");
    }
}
