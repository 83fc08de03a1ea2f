//! The Sobol chunks of a calibrated study: a sample is a robot and one
//! target; every evaluation builds its robot, probes and fits it, and
//! commands the target with the fitted geometry (the calibrated error).
//!
//! A robot's inputs are its sources, each drawn per sample: a geometric
//! error, endstop, tower angle or bed tilt once; an encoder's reading
//! errors at the target and at every probe point (one input: the encoder);
//! the probe noise at every probe point (one input). The target is the
//! position input. A matrix AB that swaps any robot input is a new robot,
//! fitted again; so an evaluation costs a fit, about 10× a run's trial,
//! which shares its robot's fit over all its targets. `ed` (the error
//! after the best rigid motion over all of a robot's targets) is no
//! function of one target and has no indices. A sample whose fit does not
//! converge in some evaluation is left out, as an infeasible one is.

use std::ops::Range;

use super::robot::{self, Platform, Work};
use crate::analysis::sobol::{CHUNK, ChunkSums, Pilot, SobolSums, keeps};
use crate::calibration::fast::MAX_POINTS;
use crate::mc::pickfreeze::{SobolEval, SobolSetup, sobol_key};
use crate::mc::plan::Plan;
use crate::mc::plan::calibrated::{CalibratedPlan, Role};
use crate::mc::sampling::{self, TARGET, Target};

/// What every block of a calibrated Sobol run shares.
pub(crate) struct CalibratedJob<'a, P> {
    pub plan: &'a Plan,
    pub cal: &'a CalibratedPlan,
    /// The robot's platform: the parallelogram's, or the pose model's.
    pub platform: &'a P,
    pub setup: &'a SobolSetup,
    pub samples: u64,
    /// Draws per sample of each source, and where its draws start in a
    /// matrix's `[source][CHUNK][width]`.
    widths: Vec<usize>,
    offsets: Vec<usize>,
    /// Per matrix AB, whether each source comes from B.
    from_b: Vec<Vec<bool>>,
    /// Probe points of the pattern.
    points: usize,
}

/// A worker's buffers.
pub(crate) struct CalibratedBuffers {
    /// One robot with one target.
    work: Work,
    /// Unit draws of A and B.
    units: [Vec<f64>; 2],
    targets: [Vec<Target>; 2],
    /// Values of A, B and every matrix AB, `[response][CHUNK]` each.
    y: [Vec<f64>; 2],
    yc: Vec<f64>,
    z: [Vec<f64>; 2],
    keep: Vec<bool>,
    sums: ChunkSums,
}

impl<'a, P: Platform> CalibratedJob<'a, P> {
    pub fn new(
        plan: &'a Plan,
        cal: &'a CalibratedPlan,
        platform: &'a P,
        setup: &'a SobolSetup,
        samples: u64,
    ) -> Self {
        let points = cal.fit.as_ref().map_or(0, |f| f.points());
        let widths: Vec<usize> = cal
            .roles
            .iter()
            .map(|role| match role {
                Role::Robot => 1,
                Role::Reading => 1 + points,
                Role::Probe => points,
            })
            .collect();
        let offsets = widths
            .iter()
            .scan(0, |at, w| {
                let here = *at;
                *at += w * CHUNK;
                Some(here)
            })
            .collect();
        let from_b = setup
            .swaps
            .iter()
            .map(|swap| {
                (0..plan.sources.len())
                    .map(|s| swap.sources.contains(&s))
                    .collect()
            })
            .collect();
        CalibratedJob {
            plan,
            cal,
            platform,
            setup,
            samples,
            widths,
            offsets,
            from_b,
            points,
        }
    }

    fn make_buffers(&self) -> CalibratedBuffers {
        let rows = self.setup.rows.len() * CHUNK;
        let units = self.widths.iter().sum::<usize>() * CHUNK;
        let target = Target {
            p_mm: [0.0; 3],
            alpha_rad: 0.0,
            beta_rad: 0.0,
        };
        CalibratedBuffers {
            work: Work::new(self.plan, self.cal, 1),
            units: [vec![0.0; units], vec![0.0; units]],
            targets: [vec![target; CHUNK], vec![target; CHUNK]],
            y: [vec![0.0; rows], vec![0.0; rows]],
            yc: vec![0.0; self.setup.swaps.len() * rows],
            z: [vec![0.0; rows], vec![0.0; rows]],
            keep: vec![true; CHUNK],
            sums: ChunkSums::new(self.setup.rows.len(), self.setup.columns.len()),
        }
    }

    fn len_of(&self, chunk: u64) -> usize {
        (self.samples - chunk * CHUNK as u64).min(CHUNK as u64) as usize
    }

    /// Chunk `chunk`'s draws of A and B: every source's `width` per sample
    /// from its own stream, and the targets (keyed as the plain chunks').
    fn draw(&self, b: &mut CalibratedBuffers, chunk: u64, n: usize) {
        let plan = self.plan;
        for m in 0..2 {
            for (s, source) in plan.sources.iter().enumerate() {
                let (at, w) = (self.offsets[s], self.widths[s]);
                let mut rng = sampling::chunk_stream(
                    plan.seed,
                    0,
                    m as u32,
                    chunk as u32,
                    sobol_key(source.key),
                    None,
                );
                sampling::fill_unit(
                    source.distribution,
                    &mut rng,
                    &mut b.units[m][at..at + w * n],
                );
            }
            if let Some(t) = self.setup.fixed_target {
                b.targets[m][..n].fill(t);
                continue;
            }
            let mut rng = sampling::chunk_stream(
                plan.seed,
                0,
                m as u32,
                chunk as u32,
                sobol_key(TARGET),
                None,
            );
            for target in &mut b.targets[m][..n] {
                *target = sampling::target(
                    &mut rng,
                    plan.radius_mm,
                    plan.z_min_mm,
                    plan.z_max_mm,
                    plan.wrist_tilt_rad,
                );
            }
        }
    }

    /// Sample `t` with each source from A or B (`from_b`) and the target
    /// from B or A: its calibrated responses into `y[r·CHUNK + t]`, and
    /// whether the fit converged and the target was reached.
    fn evaluate(
        &self,
        b: &mut CalibratedBuffers,
        t: usize,
        from_b: &dyn Fn(usize) -> bool,
        target_from_b: bool,
        into: Dest,
    ) -> bool {
        let points = self.points;
        let mut reading = 0;
        for (s, role) in self.cal.roles.iter().enumerate() {
            let w = self.widths[s];
            let at = self.offsets[s] + t * w;
            let u = &b.units[usize::from(from_b(s))][at..at + w];
            match role {
                Role::Robot => b.work.unit_robot[s] = u[0],
                Role::Reading => {
                    b.work.unit_reading[reading] = u[0];
                    reading += 1;
                    b.work.unit_probe[s * MAX_POINTS..s * MAX_POINTS + points]
                        .copy_from_slice(&u[1..]);
                }
                Role::Probe => {
                    b.work.unit_probe[s * MAX_POINTS..s * MAX_POINTS + points].copy_from_slice(u)
                }
            }
        }
        let target = b.targets[usize::from(target_from_b)][t];
        b.work.set_target(self.plan, 0, &target);
        b.work.n = 1;
        let outcome = robot::evaluate(
            self.plan,
            self.cal,
            self.platform,
            &mut b.work,
            self.setup.config,
        );
        let out = match into {
            Dest::Matrix(m) => &mut b.y[m],
            Dest::Column(c) => {
                let rows = self.setup.rows.len() * CHUNK;
                &mut b.yc[c * rows..(c + 1) * rows]
            }
        };
        for (r, &row) in self.setup.rows.iter().enumerate() {
            out[r * CHUNK + t] = b.work.row(0, row)[0];
        }
        outcome.converged && b.work.ok[0]
    }

    /// The pilot: chunk 0's A, its converged and feasible samples.
    fn pilot_of(&self, b: &mut CalibratedBuffers) -> Pilot {
        let n = self.len_of(0);
        self.draw(b, 0, n);
        let r = self.setup.rows.len();
        for t in 0..n {
            if !self.evaluate(b, t, &|_| false, false, Dest::Matrix(0)) {
                for k in 0..r {
                    b.y[0][k * CHUNK + t] = f64::NAN;
                }
            }
        }
        Pilot::of(&b.y[0], CHUNK, n, r)
    }

    /// The sums of `chunks`.
    fn block_of(&self, chunks: Range<u64>, pilot: &Pilot, b: &mut CalibratedBuffers) -> SobolSums {
        let r = self.setup.rows.len();
        let mut out = SobolSums::new(r, self.setup.columns.len());
        for chunk in chunks {
            let n = self.len_of(chunk);
            self.draw(b, chunk, n);
            b.keep[..n].fill(true);
            for t in 0..n {
                let mut ok = true;
                for m in 0..2 {
                    ok &= self.evaluate(b, t, &|_| m == 1, m == 1, Dest::Matrix(m));
                }
                for (c, swap) in self.setup.swaps.iter().enumerate() {
                    if swap.skip {
                        continue;
                    }
                    let from_b = &self.from_b[c];
                    ok &= self.evaluate(b, t, &|s| from_b[s], swap.position, Dest::Column(c));
                }
                b.keep[t] = ok;
            }
            // the kept samples: every value finite and within the limit
            for k in 0..r {
                let (centre, inv) = pilot.of_response(k);
                for t in 0..n {
                    let at = k * CHUNK + t;
                    b.z[0][at] = (b.y[0][at] - centre) * inv;
                    b.z[1][at] = (b.y[1][at] - centre) * inv;
                    b.keep[t] &= keeps(b.z[0][at]) && keeps(b.z[1][at]);
                    for (c, swap) in self.setup.swaps.iter().enumerate() {
                        if !swap.skip {
                            let y = b.yc[(c * r + k) * CHUNK + t];
                            b.keep[t] &= keeps((y - centre) * inv - b.z[0][at]);
                        }
                    }
                }
            }
            b.sums.clear(n);
            for k in 0..r {
                let row = k * CHUNK..(k + 1) * CHUNK;
                let z = (&b.z[0][row.clone()], &b.z[1][row]);
                b.sums.base_kept(k, z.0, z.1, &b.keep);
                for (c, swap) in self.setup.swaps.iter().enumerate() {
                    if !swap.skip {
                        let y = &b.yc[(c * r + k) * CHUNK..(c * r + k + 1) * CHUNK];
                        b.sums
                            .column_kept(k, c, z, y, pilot.of_response(k), &b.keep);
                    }
                }
            }
            let kept = b.keep[..n].iter().filter(|&&k| k).count();
            b.sums.n = kept;
            out.left_out += (n - kept) as u64;
            out.add_chunk(chunk, &b.sums);
        }
        out
    }
}

/// Where an evaluation's values go.
#[derive(Clone, Copy)]
enum Dest {
    /// A (0) or B (1).
    Matrix(usize),
    Column(usize),
}

impl<P: Platform> SobolEval for CalibratedJob<'_, P> {
    type Buffers = CalibratedBuffers;
    fn buffers(&self) -> CalibratedBuffers {
        self.make_buffers()
    }
    fn pilot(&self, buffers: &mut CalibratedBuffers) -> Pilot {
        self.pilot_of(buffers)
    }
    fn block(
        &self,
        chunks: Range<u64>,
        pilot: &Pilot,
        buffers: &mut CalibratedBuffers,
    ) -> SobolSums {
        self.block_of(chunks, pilot, buffers)
    }
}
