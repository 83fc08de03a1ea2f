//! The estimator on any model f(x) → responses: a plain driver that draws
//! A and B, builds every matrix AB and sums them chunk by chunk (the
//! tests' Ishigami and G functions run through it; the robot has its own
//! vectorized driver, `crate::mc::sobol`, over the same sums).

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::sums::{ChunkSums, Pilot, SobolSums, keeps};
use super::{CHUNK, Columns, ResponseIndices, Subjects, estimate};

/// A model: x of `dims` coordinates, drawn by mapping unit uniforms, to
/// `responses` values.
pub trait Model {
    fn dims(&self) -> usize;
    fn responses(&self) -> usize;
    /// x from u, uniform in [0, 1)^dims (the inputs' distributions).
    fn transform(&self, u: &[f64], x: &mut [f64]);
    /// The responses at x.
    fn eval(&self, x: &[f64], y: &mut [f64]);
}

/// What [`estimate_model`] found.
#[derive(Clone, Debug)]
pub struct ModelEstimate {
    pub columns: Columns,
    pub pilot: Pilot,
    pub sums: SobolSums,
    /// Per response.
    pub indices: Vec<ResponseIndices>,
}

/// The stream of the unit draws of `matrix` (0: A, 1: B) for chunk `chunk`.
fn stream(seed: u64, chunk: u64, matrix: u64) -> Xoshiro256PlusPlus {
    let key = (chunk << 1 | matrix)
        .wrapping_add(1)
        .wrapping_mul(0x9e37_79b9_7f4a_7c15);
    Xoshiro256PlusPlus::seed_from_u64(seed.rotate_left(17) ^ key)
}

/// The indices of `model` over `samples` rows of A and B: input i of
/// `subjects` is the coordinates `coords[i]` of x (every coordinate in one
/// input), groups as `subjects` says.
pub fn estimate_model<M: Model>(
    model: &M,
    subjects: &Subjects,
    coords: &[Vec<usize>],
    samples: u64,
    seed: u64,
) -> ModelEstimate {
    let columns = Columns::new(subjects);
    let (d, r) = (model.dims(), model.responses());
    // the coordinates each matrix AB takes from B
    let from_b: Vec<Vec<usize>> = columns
        .sets
        .iter()
        .map(|set| {
            set.iter()
                .flat_map(|&i| coords[i].iter().copied())
                .collect()
        })
        .collect();
    let mut xa = vec![0.0; CHUNK * d];
    let mut xb = vec![0.0; CHUNK * d];
    let mut x = vec![0.0; d];
    let mut u = vec![0.0; d];
    let mut ya = vec![0.0; r * CHUNK];
    let mut yb = vec![0.0; r * CHUNK];
    // every matrix AB's values, `[column][response][sample]`
    let mut yc = vec![0.0; columns.len() * r * CHUNK];
    let mut za = vec![0.0; r * CHUNK];
    let mut zb = vec![0.0; r * CHUNK];
    let mut y = vec![0.0; r];
    let mut keep = vec![true; CHUNK];
    let mut chunk_sums = ChunkSums::new(r, columns.len());
    let mut sums = SobolSums::new(r, columns.len());
    let mut pilot = None;
    let chunks = samples.div_ceil(CHUNK as u64);
    for chunk in 0..chunks {
        let n = (samples - chunk * CHUNK as u64).min(CHUNK as u64) as usize;
        for (matrix, (xm, ym)) in [(&mut xa, &mut ya), (&mut xb, &mut yb)]
            .into_iter()
            .enumerate()
        {
            let mut rng = stream(seed, chunk, matrix as u64);
            for t in 0..n {
                for v in u.iter_mut() {
                    *v = rng.random::<f64>();
                }
                model.transform(&u, &mut xm[t * d..(t + 1) * d]);
                model.eval(&xm[t * d..(t + 1) * d], &mut y);
                for k in 0..r {
                    ym[k * CHUNK + t] = y[k];
                }
            }
        }
        for (c, coords_b) in from_b.iter().enumerate() {
            for t in 0..n {
                x.copy_from_slice(&xa[t * d..(t + 1) * d]);
                for &j in coords_b {
                    x[j] = xb[t * d + j];
                }
                model.eval(&x, &mut y);
                for k in 0..r {
                    yc[(c * r + k) * CHUNK + t] = y[k];
                }
            }
        }
        let pilot = pilot.get_or_insert_with(|| Pilot::of(&ya, CHUNK, n, r));
        // a sample is summed only if every value of it is kept
        keep[..n].fill(true);
        for k in 0..r {
            let (centre, inv) = pilot.of_response(k);
            for t in 0..n {
                let at = k * CHUNK + t;
                za[at] = (ya[at] - centre) * inv;
                zb[at] = (yb[at] - centre) * inv;
                keep[t] &= keeps(za[at]) && keeps(zb[at]);
                for c in 0..columns.len() {
                    let d = (yc[(c * r + k) * CHUNK + t] - centre) * inv - za[at];
                    keep[t] &= keeps(d);
                }
            }
        }
        chunk_sums.clear(n);
        for k in 0..r {
            let row = k * CHUNK..(k + 1) * CHUNK;
            let z = (&za[row.clone()], &zb[row.clone()]);
            chunk_sums.base_kept(k, z.0, z.1, &keep);
            for c in 0..columns.len() {
                let yc = &yc[(c * r + k) * CHUNK..(c * r + k + 1) * CHUNK];
                chunk_sums.column_kept(k, c, z, yc, pilot.of_response(k), &keep);
            }
        }
        let kept = keep[..n].iter().filter(|&&k| k).count();
        chunk_sums.n = kept;
        sums.left_out += (n - kept) as u64;
        sums.add_chunk(chunk, &chunk_sums);
    }
    let pilot = pilot.unwrap_or_else(|| Pilot::of(&ya, CHUNK, 0, r));
    let indices = estimate(&sums, &columns, &pilot);
    ModelEstimate {
        columns,
        pilot,
        sums,
        indices,
    }
}
