//! The plain model's Sobol samples: per chunk of 256 samples, the draws of
//! A and B, then A, B and every matrix AB through the run's kernel, summed
//! into the block's batch sums. No allocation per chunk or evaluation: a
//! worker's [`Buffers`] are made once per pool thread.

use std::ops::Range;

use crate::analysis::sobol::{CHUNK, ChunkSums, Pilot, SobolSums, keeps};
use crate::mc::aim::Aims;
use crate::mc::kernel::{Scratch, Trials};
use crate::mc::pickfreeze::{SobolEval, SobolSetup, sobol_key};
use crate::mc::plan::Plan;
use crate::mc::sampling::{self, TARGET};
use crate::mc::simd::{self, Isa, Kernel};

/// What every block of a position-major Sobol run shares: the model's
/// chunk evaluation (the plain kernel, or the pose model's).
pub(crate) struct Job<'a, T> {
    pub trials: &'a T,
    pub plan: &'a Plan,
    /// The plan without the wrist, for the matrices whose wrist responses
    /// are A's ([`crate::mc::pickfreeze::Swap::wrist`]); `None` when the
    /// plan has no wrist.
    pub platform: Option<Plan>,
    pub setup: &'a SobolSetup,
    /// Samples in all (the last chunk may be partial).
    pub samples: u64,
}

impl<'a, T: Trials> Job<'a, T> {
    pub fn new(trials: &'a T, plan: &'a Plan, setup: &'a SobolSetup, samples: u64) -> Self {
        let platform = plan.wrist.then(|| {
            let mut platform = plan.clone();
            platform.wrist = false;
            platform
        });
        Job {
            trials,
            plan,
            platform,
            setup,
            samples,
        }
    }
}

impl<T: Trials> SobolEval for Job<'_, T> {
    type Buffers = Buffers;
    fn buffers(&self) -> Buffers {
        Buffers::new(self)
    }
    fn pilot(&self, buffers: &mut Buffers) -> Pilot {
        simd::dispatch(PilotChunk { job: self, buffers })
    }
    fn block(&self, chunks: Range<u64>, pilot: &Pilot, buffers: &mut Buffers) -> SobolSums {
        simd::dispatch(SobolBlock {
            job: self,
            pilot,
            chunks,
            buffers,
        })
    }
}

/// A worker's buffers.
pub(crate) struct Buffers {
    scratch: Scratch,
    /// Unit draws of A and B, `[source][CHUNK]` each.
    draws: [Vec<f64>; 2],
    /// Targets of A and B.
    aims: [Box<Aims>; 2],
    /// A's and B's centred, scaled values, `[response][CHUNK]`.
    z: [Vec<f64>; 2],
    keep: Vec<bool>,
    sums: ChunkSums,
}

impl Buffers {
    pub fn new<T>(job: &Job<'_, T>) -> Buffers {
        let (plan, setup) = (job.plan, job.setup);
        let sources = plan.sources.len().max(1) * CHUNK;
        let rows = setup.rows.len() * CHUNK;
        let mut aims = [Aims::new(), Aims::new()];
        if let Some(target) = &setup.fixed_target {
            for a in aims.iter_mut() {
                for t in 0..CHUNK {
                    a.set(plan, t, target);
                }
            }
        }
        Buffers {
            scratch: Scratch::new(plan),
            draws: [vec![0.0; sources], vec![0.0; sources]],
            aims,
            z: [vec![0.0; rows], vec![0.0; rows]],
            keep: vec![true; CHUNK],
            sums: ChunkSums::new(setup.rows.len(), setup.columns.len()),
        }
    }
}

/// How a pass over a chunk's evaluations treats them.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// Sum every sample; say whether all were kept.
    All,
    /// Mark the samples to keep (an evaluation infeasible, not finite or
    /// beyond the limit drops its sample).
    Mark,
    /// Sum the marked samples only.
    Kept,
}

impl<T: Trials> Job<'_, T> {
    /// Samples in chunk `chunk`.
    fn len_of(&self, chunk: u64) -> usize {
        (self.samples - chunk * CHUNK as u64).min(CHUNK as u64) as usize
    }

    /// Draws chunk `chunk`'s A and B: the unit draws of every source not
    /// exact here, and the targets (unless fixed).
    fn draw(&self, b: &mut Buffers, chunk: u64, n: usize) {
        let plan = self.plan;
        let config = self.setup.config;
        for (m, draws) in b.draws.iter_mut().enumerate() {
            for (s, source) in plan.sources.iter().enumerate() {
                if source.scale[config] == 0.0 {
                    continue;
                }
                let key = sobol_key(source.key);
                let mut rng =
                    sampling::chunk_stream(plan.seed, 0, m as u32, chunk as u32, key, None);
                sampling::fill_unit(
                    source.distribution,
                    &mut rng,
                    &mut draws[s * CHUNK..s * CHUNK + n],
                );
            }
        }
        if self.setup.fixed_target.is_some() {
            return;
        }
        for (m, aims) in b.aims.iter_mut().enumerate() {
            let key = sobol_key(TARGET);
            let mut rng = sampling::chunk_stream(plan.seed, 0, m as u32, chunk as u32, key, None);
            for t in 0..n {
                let target = sampling::target(
                    &mut rng,
                    plan.radius_mm,
                    plan.z_min_mm,
                    plan.z_max_mm,
                    plan.wrist_tilt_rad,
                );
                aims.set(plan, t, &target);
            }
        }
    }

    /// Copies the rows `sources` of matrix `m`'s draws into the kernel's.
    fn load(b: &mut Buffers, m: usize, sources: impl Iterator<Item = usize>, n: usize) {
        for s in sources {
            let row = s * CHUNK..s * CHUNK + n;
            b.scratch.draws[row.clone()].copy_from_slice(&b.draws[m][row]);
        }
    }

    /// The pilot: the centre and scale of every response from chunk 0's A
    /// (its feasible trials).
    fn pilot_of<I: Isa>(&self, isa: I, b: &mut Buffers) -> Pilot {
        let n = self.len_of(0);
        self.draw(b, 0, n);
        let all = 0..self.plan.sources.len();
        Self::load(b, 0, all, n);
        isa.evaluate(
            self.trials,
            self.plan,
            self.setup.config,
            &*b.aims[0],
            &mut b.scratch,
            n,
        );
        let rows = &self.setup.rows;
        for (r, &row) in rows.iter().enumerate() {
            for t in 0..n {
                let v = b.scratch.out[row * CHUNK + t];
                b.z[0][r * CHUNK + t] = if b.scratch.ok[t] { v } else { f64::NAN };
            }
        }
        Pilot::of(&b.z[0], CHUNK, n, rows.len())
    }

    /// Chunk `chunk`'s sums, added to `out`.
    #[inline(always)]
    fn chunk<I: Isa>(
        &self,
        isa: I,
        pilot: &Pilot,
        b: &mut Buffers,
        chunk: u64,
        out: &mut SobolSums,
    ) {
        let n = self.len_of(chunk);
        self.draw(b, chunk, n);
        if !self.pass(isa, pilot, b, n, Pass::All) {
            // some sample is to be left out: find them, then sum the others
            b.keep[..n].fill(true);
            self.pass(isa, pilot, b, n, Pass::Mark);
            self.pass(isa, pilot, b, n, Pass::Kept);
            let kept = b.keep[..n].iter().filter(|&&k| k).count();
            b.sums.n = kept;
            out.left_out += (n - kept) as u64;
        }
        out.add_chunk(chunk, &b.sums);
    }

    /// Evaluates A, B and every matrix AB of the drawn chunk; with
    /// [`Pass::All`], returns whether every sample was kept.
    #[inline(always)]
    fn pass<I: Isa>(&self, isa: I, pilot: &Pilot, b: &mut Buffers, n: usize, pass: Pass) -> bool {
        let (plan, setup) = (self.plan, self.setup);
        let config = setup.config;
        let rows = &setup.rows;
        let sources = plan.sources.len();
        let mut all_ok = true;
        // A and B: their values centred and scaled, kept for every AB
        for m in [1, 0] {
            Self::load(b, m, 0..sources, n);
            let bad = isa.evaluate(self.trials, plan, config, &*b.aims[m], &mut b.scratch, n);
            all_ok &= bad == 0;
            for (r, &row) in rows.iter().enumerate() {
                let (centre, inv) = pilot.of_response(r);
                let y = &b.scratch.out[row * CHUNK..row * CHUNK + n];
                let z = &mut b.z[m][r * CHUNK..r * CHUNK + n];
                for (z, y) in z.iter_mut().zip(y) {
                    *z = (y - centre) * inv;
                }
                if pass == Pass::Mark {
                    for ((keep, ok), z) in b.keep.iter_mut().zip(&b.scratch.ok).zip(z.iter()) {
                        *keep &= *ok && keeps(*z);
                    }
                }
            }
        }
        // the kernel's draws are A's now
        b.sums.clear(n);
        for (c, swap) in setup.swaps.iter().enumerate() {
            if swap.skip {
                continue;
            }
            Self::load(b, 1, swap.sources.iter().copied(), n);
            let aims = &*b.aims[usize::from(swap.position)];
            let kernel_plan = match &self.platform {
                Some(platform) if !swap.wrist => platform,
                _ => plan,
            };
            let bad = isa.evaluate(self.trials, kernel_plan, config, aims, &mut b.scratch, n);
            all_ok &= bad == 0;
            Self::load(b, 0, swap.sources.iter().copied(), n);
            let (za, zb, out) = (&b.z[0], &b.z[1], &b.scratch.out);
            for (r, &row) in rows.iter().enumerate() {
                if setup.wrist_rows[r] && !swap.wrist {
                    continue; // A's values: d = 0, the sums stay 0
                }
                let z = (&za[r * CHUNK..r * CHUNK + n], &zb[r * CHUNK..r * CHUNK + n]);
                let y = &out[row * CHUNK..row * CHUNK + n];
                let scale = pilot.of_response(r);
                match pass {
                    Pass::All => b.sums.column(r, c, z, y, scale),
                    Pass::Kept => b.sums.column_kept(r, c, z, y, scale, &b.keep),
                    Pass::Mark => {
                        let ok = &b.scratch.ok[..n];
                        for (((keep, ok), y), za) in b.keep.iter_mut().zip(ok).zip(y).zip(z.0) {
                            *keep &= *ok && keeps((y - scale.0) * scale.1 - za);
                        }
                    }
                }
            }
        }
        for r in 0..rows.len() {
            let (za, zb) = (&b.z[0][r * CHUNK..], &b.z[1][r * CHUNK..]);
            match pass {
                Pass::All => b.sums.base(r, za, zb),
                Pass::Kept => b.sums.base_kept(r, za, zb, &b.keep),
                Pass::Mark => {}
            }
        }
        pass == Pass::All && all_ok && b.sums.in_range()
    }
}

/// A block of chunks, compiled per instruction set.
pub(crate) struct SobolBlock<'a, T> {
    pub job: &'a Job<'a, T>,
    pub pilot: &'a Pilot,
    pub chunks: Range<u64>,
    pub buffers: &'a mut Buffers,
}

impl<T: Trials> Kernel for SobolBlock<'_, T> {
    type Output = SobolSums;

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) -> SobolSums {
        let setup = self.job.setup;
        let mut out = SobolSums::new(setup.rows.len(), setup.columns.len());
        for chunk in self.chunks {
            self.job
                .chunk(isa, self.pilot, self.buffers, chunk, &mut out);
        }
        out
    }
}

/// The pilot of a run, compiled per instruction set.
pub(crate) struct PilotChunk<'a, T> {
    pub job: &'a Job<'a, T>,
    pub buffers: &'a mut Buffers,
}

impl<T: Trials> Kernel for PilotChunk<'_, T> {
    type Output = Pilot;

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) -> Pilot {
        self.job.pilot_of(isa, self.buffers)
    }
}
