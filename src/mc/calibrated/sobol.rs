//! The Sobol chunks of a calibrated study: a sample is a robot and one
//! target; an evaluation builds its robot, probes and fits it, and
//! commands the target with the fitted geometry (the calibrated error).
//!
//! A robot's inputs are its sources: a geometric error, endstop, tower
//! angle or bed tilt (one draw); an encoder (its reading errors at the
//! probe points and at the target: one input); the probe noise (its
//! readings at every probe point). The target is the position input.
//!
//! **Clusters.** The samples of a chunk come in clusters of
//! [`SobolSetup::cluster`] (M) consecutive samples, the first at the
//! chunk's start, the last of a chunk shorter: the samples of a cluster
//! share their robot draws (each source's per-robot part, in A and in B)
//! and have their own targets and target readings. Each sample (A_j, B_j,
//! AB_j) keeps the distribution of the unclustered design, so the
//! estimators are unbiased; the samples of a cluster are correlated, and
//! the batches see it, as a cluster never crosses a chunk. A matrix's robot
//! of a cluster is then probed and fitted once and commanded to the M
//! targets, as a run shares one fit over its robot's targets; matrices
//! whose robots are the same (AB of the position is A's robot; a source
//! exact in this configuration changes no robot) share one fit ([`Fit`]);
//! docs/sobol.md says why u stays right. `ed` (the
//! error after the best rigid motion over all of a robot's targets) is no
//! function of one target and has no indices. A sample whose fit does not
//! converge in some evaluation is left out, as an infeasible one is.

use std::ops::Range;

use super::robot::{self, Platform, Work};
use crate::analysis::sobol::{CHUNK, ChunkSums, Pilot, SobolSums, keeps};
use crate::calibration::fast::MAX_POINTS;
use crate::mc::pickfreeze::{SobolEval, SobolSetup, sobol_key};
use crate::mc::plan::Plan;
use crate::mc::plan::calibrated::{CalibratedPlan, Role};
use crate::mc::sampling::{self, TARGET};
use crate::mc::simd::{self, Isa, Kernel};

/// What every block of a calibrated Sobol run shares.
pub(crate) struct CalibratedJob<'a, P> {
    pub plan: &'a Plan,
    pub cal: &'a CalibratedPlan,
    /// The robot's platform: the parallelogram's, or the pose model's.
    pub platform: &'a P,
    pub setup: &'a SobolSetup,
    pub samples: u64,
    /// Samples per robot (M).
    cluster: usize,
    /// Per source, its per-robot draws (1, or one per probe point) and
    /// where they start in a matrix's units, `[source][cluster][width]`.
    robot_widths: Vec<usize>,
    robot_offsets: Vec<usize>,
    /// Per reading source (`cal.reading`, in its order), where its
    /// per-target draws start, `[CHUNK]` each after the robots' draws.
    target_offsets: Vec<usize>,
    /// Per matrix AB, whether each source comes from B.
    from_b: Vec<Vec<bool>>,
    /// The fits of a cluster (A's first), and the pilot's (A alone).
    fits: Vec<Fit>,
    pilot_fit: Fit,
    /// Probe points of the pattern.
    points: usize,
}

/// One robot of a cluster, probed and fitted once, and the matrices whose
/// samples it serves (their robots are the same).
struct Fit {
    /// Whether each source's robot draws come from B.
    robot_b: Vec<bool>,
    members: Vec<Member>,
}

/// A matrix served by a [`Fit`].
struct Member {
    into: Dest,
    /// The targets come from B.
    target_b: bool,
    /// Where the matrix's target readings come from.
    readings: Readings,
}

/// The target readings of a matrix: every source's from A, from B, or as
/// matrix AB `c` takes them (`from_b[c]`).
#[derive(Clone, Copy)]
enum Readings {
    A,
    B,
    Column(usize),
}

/// The fits of a cluster: A's robot, B's, and each matrix AB's, one per
/// distinct robot (a source exact in this configuration adds nothing to
/// it, whichever matrix it comes from), each serving every matrix whose
/// robot it is, in the order A, B, the matrices AB.
fn fits(plan: &Plan, setup: &SobolSetup, from_b: &[Vec<bool>]) -> Vec<Fit> {
    let live = |s: usize| plan.sources[s].scale[setup.config] != 0.0;
    let sources = plan.sources.len();
    let mut out: Vec<Fit> = Vec::new();
    let mut place =
        |robot_b: Vec<bool>, member: Member| match out.iter_mut().find(|f| f.robot_b == robot_b) {
            Some(fit) => fit.members.push(member),
            None => out.push(Fit {
                robot_b,
                members: vec![member],
            }),
        };
    place(
        vec![false; sources],
        Member {
            into: Dest::Matrix(0),
            target_b: false,
            readings: Readings::A,
        },
    );
    place(
        (0..sources).map(live).collect(),
        Member {
            into: Dest::Matrix(1),
            target_b: true,
            readings: Readings::B,
        },
    );
    for (c, swap) in setup.swaps.iter().enumerate() {
        if swap.skip {
            continue;
        }
        place(
            (0..sources).map(|s| from_b[c][s] && live(s)).collect(),
            Member {
                into: Dest::Column(c),
                target_b: swap.position,
                readings: Readings::Column(c),
            },
        );
    }
    out
}

/// A worker's buffers.
pub(crate) struct CalibratedBuffers {
    /// One robot with the targets of its cluster in every matrix it serves.
    work: Work,
    /// Unit draws of A and B: per-robot draws, then per-target ones.
    units: [Vec<f64>; 2],
    /// The targets of A and B with their nominal commands, `[CHUNK]`.
    targets: [Work; 2],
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
        let cluster = setup.cluster.clamp(1, CHUNK);
        let clusters = CHUNK.div_ceil(cluster);
        let robot_widths: Vec<usize> = cal
            .roles
            .iter()
            .map(|role| match role {
                Role::Robot => 1,
                Role::Reading | Role::Probe => points,
            })
            .collect();
        let mut at = 0;
        let robot_offsets = robot_widths
            .iter()
            .map(|w| {
                let here = at;
                at += w * clusters;
                here
            })
            .collect();
        let target_offsets = (0..cal.reading.len()).map(|r| at + r * CHUNK).collect();
        let from_b: Vec<Vec<bool>> = setup
            .swaps
            .iter()
            .map(|swap| {
                (0..plan.sources.len())
                    .map(|s| swap.sources.contains(&s))
                    .collect()
            })
            .collect();
        let fits = fits(plan, setup, &from_b);
        let pilot_fit = Fit {
            robot_b: vec![false; plan.sources.len()],
            members: vec![Member {
                into: Dest::Matrix(0),
                target_b: false,
                readings: Readings::A,
            }],
        };
        CalibratedJob {
            plan,
            cal,
            platform,
            setup,
            samples,
            cluster,
            robot_widths,
            robot_offsets,
            target_offsets,
            from_b,
            fits,
            pilot_fit,
            points,
        }
    }

    fn make_buffers(&self) -> CalibratedBuffers {
        let rows = self.setup.rows.len() * CHUNK;
        let clusters = CHUNK.div_ceil(self.cluster);
        let units =
            self.robot_widths.iter().sum::<usize>() * clusters + self.cal.reading.len() * CHUNK;
        let served = self.fits.iter().map(|f| f.members.len()).max().unwrap_or(1);
        CalibratedBuffers {
            work: Work::new(self.plan, self.cal, self.cluster * served),
            units: [vec![0.0; units], vec![0.0; units]],
            targets: [0, 1].map(|_| Work::new(self.plan, self.cal, CHUNK)),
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

    /// Chunk `chunk`'s draws of A and B: every source's per-robot draws of
    /// a whole chunk's clusters (so that a short last chunk's draws are the
    /// first of a whole one's), then a reading source's per-target draws,
    /// from the source's own stream; and the targets (keyed as the plain
    /// chunks').
    fn draw(&self, b: &mut CalibratedBuffers, chunk: u64, n: usize) {
        let plan = self.plan;
        let clusters = CHUNK.div_ceil(self.cluster);
        for m in 0..2 {
            let mut reading = self.target_offsets.iter();
            for (s, source) in plan.sources.iter().enumerate() {
                let (at, w) = (self.robot_offsets[s], self.robot_widths[s]);
                let mut rng = sampling::chunk_stream(
                    plan.seed,
                    0,
                    m as u32,
                    chunk as u32,
                    sobol_key(source.key),
                    None,
                );
                let units = &mut b.units[m];
                sampling::fill_unit(
                    source.distribution,
                    &mut rng,
                    &mut units[at..at + w * clusters],
                );
                // the reading sources in `cal.reading`'s order
                if self.cal.roles[s] == Role::Reading
                    && let Some(&at) = reading.next()
                {
                    sampling::fill_unit(source.distribution, &mut rng, &mut units[at..at + n]);
                }
            }
            if let Some(t) = &self.setup.fixed_target {
                for i in 0..n {
                    b.targets[m].set_target(plan, i, t);
                }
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
            for i in 0..n {
                let target = sampling::target(
                    &mut rng,
                    plan.radius_mm,
                    plan.z_min_mm,
                    plan.z_max_mm,
                    plan.wrist_tilt_rad,
                );
                b.targets[m].set_target(plan, i, &target);
            }
        }
    }

    /// Whether source `s` of `readings` comes from B.
    #[inline(always)]
    fn reading_b(&self, readings: Readings, s: usize) -> bool {
        match readings {
            Readings::A => false,
            Readings::B => true,
            Readings::Column(c) => self.from_b[c][s],
        }
    }

    /// Cluster `cl` (samples `start..start + m` of the chunk) in `fit`: its
    /// robot built, probed and fitted once and commanded to the cluster's
    /// targets of every matrix the fit serves; their calibrated responses
    /// into `y[r·CHUNK + t]`, and `keep[t]` cleared where the fit did not
    /// converge or the target was not reached.
    #[inline(always)]
    fn evaluate(&self, b: &mut CalibratedBuffers, fit: &Fit, cl: usize, start: usize, m: usize) {
        let points = self.points;
        for (s, role) in self.cal.roles.iter().enumerate() {
            let w = self.robot_widths[s];
            let at = self.robot_offsets[s] + cl * w;
            let u = &b.units[usize::from(fit.robot_b[s])][at..at + w];
            match role {
                Role::Robot => b.work.unit_robot[s] = u[0],
                Role::Reading | Role::Probe => {
                    b.work.unit_probe[s * MAX_POINTS..s * MAX_POINTS + points].copy_from_slice(u)
                }
            }
        }
        let stride = b.work.tx.len();
        for (k, member) in fit.members.iter().enumerate() {
            let targets = &b.targets[usize::from(member.target_b)];
            b.work.copy_targets(k * m, targets, start, m);
            for (r, &s) in self.cal.reading.iter().enumerate() {
                let from = &b.units[usize::from(self.reading_b(member.readings, s))];
                let at = self.target_offsets[r] + start;
                let to = r * stride + k * m;
                b.work.unit_reading[to..to + m].copy_from_slice(&from[at..at + m]);
            }
        }
        b.work.n = fit.members.len() * m;
        let outcome = robot::evaluate(
            self.plan,
            self.cal,
            self.platform,
            &mut b.work,
            self.setup.config,
        );
        let rows = self.setup.rows.len() * CHUNK;
        for (k, member) in fit.members.iter().enumerate() {
            let out = match member.into {
                Dest::Matrix(x) => &mut b.y[x][..],
                Dest::Column(c) => &mut b.yc[c * rows..(c + 1) * rows],
            };
            for (r, &row) in self.setup.rows.iter().enumerate() {
                let values = &b.work.row(0, row)[k * m..(k + 1) * m];
                out[r * CHUNK + start..r * CHUNK + start + m].copy_from_slice(values);
            }
            for t in 0..m {
                b.keep[start + t] &= outcome.converged && b.work.ok[k * m + t];
            }
        }
    }

    /// Every cluster of a chunk of `n` samples in every one of `fits`.
    #[inline(always)]
    fn evaluate_chunk(&self, b: &mut CalibratedBuffers, fits: &[Fit], n: usize) {
        b.keep[..n].fill(true);
        let mut start = 0;
        for cl in 0..n.div_ceil(self.cluster) {
            let m = (n - start).min(self.cluster);
            for fit in fits {
                self.evaluate(b, fit, cl, start, m);
            }
            start += m;
        }
    }

    /// The pilot: chunk 0's A, its converged and feasible samples.
    #[inline(always)]
    fn pilot_of(&self, b: &mut CalibratedBuffers) -> Pilot {
        let n = self.len_of(0);
        self.draw(b, 0, n);
        self.evaluate_chunk(b, std::slice::from_ref(&self.pilot_fit), n);
        let r = self.setup.rows.len();
        for t in (0..n).filter(|&t| !b.keep[t]) {
            for k in 0..r {
                b.y[0][k * CHUNK + t] = f64::NAN;
            }
        }
        Pilot::of(&b.y[0], CHUNK, n, r)
    }

    /// The sums of `chunks`.
    #[inline(always)]
    fn block_of(&self, chunks: Range<u64>, pilot: &Pilot, b: &mut CalibratedBuffers) -> SobolSums {
        let r = self.setup.rows.len();
        let mut out = SobolSums::new(r, self.setup.columns.len());
        for chunk in chunks {
            let n = self.len_of(chunk);
            self.draw(b, chunk, n);
            self.evaluate_chunk(b, &self.fits, n);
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
            // every sample kept (a valid study): the four-lane sums
            let all = b.keep[..n].iter().all(|&k| k);
            for k in 0..r {
                let row = k * CHUNK..(k + 1) * CHUNK;
                let z = (&b.z[0][row.clone()], &b.z[1][row]);
                if all {
                    b.sums.base(k, z.0, z.1);
                } else {
                    b.sums.base_kept(k, z.0, z.1, &b.keep);
                }
                for (c, swap) in self.setup.swaps.iter().enumerate() {
                    if !swap.skip {
                        let y = &b.yc[(c * r + k) * CHUNK..(c * r + k + 1) * CHUNK];
                        let scale = pilot.of_response(k);
                        if all {
                            b.sums.column(k, c, z, y, scale);
                        } else {
                            b.sums.column_kept(k, c, z, y, scale, &b.keep);
                        }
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
        simd::dispatch(CalibratedPilot { job: self, buffers })
    }
    fn block(
        &self,
        chunks: Range<u64>,
        pilot: &Pilot,
        buffers: &mut CalibratedBuffers,
    ) -> SobolSums {
        simd::dispatch(CalibratedSobolBlock {
            job: self,
            chunks,
            pilot,
            buffers,
        })
    }
}

/// The pilot of a calibrated Sobol run, compiled per instruction set as a
/// run's block is (the fits, the targets and the sums inlined into it).
pub(crate) struct CalibratedPilot<'a, P> {
    pub job: &'a CalibratedJob<'a, P>,
    pub buffers: &'a mut CalibratedBuffers,
}

impl<P: Platform> Kernel for CalibratedPilot<'_, P> {
    type Output = Pilot;

    #[inline(always)]
    fn run<I: Isa>(self, _isa: I) -> Pilot {
        self.job.pilot_of(self.buffers)
    }
}

/// The sums of `chunks` of a calibrated Sobol run, compiled per
/// instruction set.
pub(crate) struct CalibratedSobolBlock<'a, P> {
    pub job: &'a CalibratedJob<'a, P>,
    pub chunks: Range<u64>,
    pub pilot: &'a Pilot,
    pub buffers: &'a mut CalibratedBuffers,
}

impl<P: Platform> Kernel for CalibratedSobolBlock<'_, P> {
    type Output = SobolSums;

    #[inline(always)]
    fn run<I: Isa>(self, _isa: I) -> SobolSums {
        self.job.block_of(self.chunks, self.pilot, self.buffers)
    }
}
