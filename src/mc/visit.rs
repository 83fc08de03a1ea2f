//! A position-major model's visit of a block: every (chunk, configuration) of a
//! range of work units of one replicate, evaluated in a fixed order.
//! Nothing here depends on the thread that runs it.

use std::ops::Range;

use rand_xoshiro::Xoshiro256PlusPlus;

use crate::mc::kernel::{CHUNK, Nominal, Scratch, Trials};
use crate::mc::plan::Plan;
use crate::mc::sampling::{self, TARGET, Target};
use crate::mc::schedule::{Block, chunks_per_position};
use crate::mc::simd::Isa;

/// Where a chunk's trials are: their position's index and target (the
/// configuration's own target without common random numbers).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Place {
    pub position: u32,
    pub target: Target,
}

/// Visits every (chunk, configuration) of `block`, trials `0..trials` per
/// position, `configs` of the plan's, in a fixed order, handing the chunk
/// evaluated by `model` to `sink(config, scratch, n, infeasible, place)`.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the visit's pieces, all needed
pub(crate) fn visit<I: Isa, T: Trials>(
    isa: I,
    model: &T,
    plan: &Plan,
    block: &Block,
    trials: u32,
    configs: Range<usize>,
    scratch: &mut Scratch,
    mut sink: impl FnMut(usize, &mut Scratch, usize, usize, &Place),
) {
    let target_of = |rng: &mut Xoshiro256PlusPlus| {
        sampling::target(
            rng,
            plan.radius_mm,
            plan.z_min_mm,
            plan.z_max_mm,
            plan.wrist_tilt_rad,
        )
    };
    let crn = plan.common_random_numbers;
    // Without common random numbers every configuration has its own target and
    // streams; with them, one set serves all. Allocated per block, not per sample.
    let own = if crn { 0..1 } else { configs.clone() };
    let config_key = |k: usize| (!crn).then(|| plan.config_keys[k]);
    let mut nominals: Vec<Option<Nominal>> = vec![None; own.len()];
    let mut places: Vec<Place> = Vec::with_capacity(own.len());
    let (rep, units) = (block.rep, &block.units);
    let chunks = chunks_per_position(trials);
    let mut unit = units.start;
    while unit < units.end {
        let pos = (unit / chunks) as u32;
        let first = unit % chunks;
        let last = (units.end - u64::from(pos) * chunks).min(chunks);
        places.clear();
        for (k, nominal) in own.clone().zip(nominals.iter_mut()) {
            let mut rng = sampling::stream(plan.seed, rep, pos, TARGET, config_key(k));
            let target = target_of(&mut rng);
            places.push(Place {
                position: pos,
                target,
            });
            *nominal = Nominal::new(plan, target);
        }
        for chunk in first..last {
            let start = chunk as u32 * CHUNK as u32;
            let n = (trials - start).min(CHUNK as u32) as usize;
            for config in configs.clone() {
                let k = if crn { 0 } else { config };
                if config == configs.start || !crn {
                    let key = config_key(k);
                    for (s, source) in plan.sources.iter().enumerate() {
                        let mut rng = sampling::chunk_stream(
                            plan.seed,
                            rep,
                            pos,
                            chunk as u32,
                            source.key,
                            key,
                        );
                        sampling::fill_unit(
                            source.distribution,
                            &mut rng,
                            &mut scratch.draws[s * CHUNK..s * CHUNK + n],
                        );
                    }
                }
                let infeasible = match &nominals[k - own.start] {
                    Some(nominal) => isa.evaluate(model, plan, config, nominal, scratch, n),
                    None => {
                        scratch.ok[..n].fill(false);
                        n
                    }
                };
                sink(config, scratch, n, infeasible, &places[k - own.start]);
            }
        }
        unit = u64::from(pos) * chunks + last;
    }
}
