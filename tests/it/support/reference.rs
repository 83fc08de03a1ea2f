//! The plain scalar reference: the same model evaluated one sample at a
//! time with the functions of `deltatol::kinematics` and Welford's update,
//! no batching, no chunked moments. The tests hold the engine to it.

use deltatol::kinematics::{ARCSEC_PER_RAD, delta, tilt, wrist};
use deltatol::mc::plan::{Plan, quantity};
use deltatol::mc::sampling::{self, TARGET};
use deltatol::mc::stats::{BINS, slot};
use deltatol::mc::{CHUNK, Layout, StatsTable, pilot_ranges};
use deltatol::study::Study;

/// Runs the whole study sample by sample (slow; for tests).
#[allow(clippy::needless_range_loop)] // indices mirror the formulas
pub fn run(study: &Study) -> StatsTable {
    let plan = Plan::new(study);
    let ranges = pilot_ranges(&plan);
    let r = plan.responses.len();
    let layout = Layout {
        replicates: plan.replicates as usize,
        configs: plan.configs,
        responses: r,
    };
    let mut table = StatsTable::new(
        plan.configs,
        plan.replicates as usize,
        plan.responses.clone(),
        ranges,
    );
    let trials_per_position = plan.trials_per_cluster as usize;
    for rep in 0..plan.replicates {
        for pos in 0..plan.clusters {
            for config in 0..plan.configs {
                let key = (!plan.common_random_numbers).then(|| plan.config_keys[config]);
                let mut rng = sampling::stream(plan.seed, rep, pos, TARGET, key);
                let target = sampling::target(
                    &mut rng,
                    plan.radius_mm,
                    plan.z_min_mm,
                    plan.z_max_mm,
                    plan.wrist_tilt_rad,
                );
                let draws: Vec<Vec<f64>> = plan
                    .sources
                    .iter()
                    .map(|s| {
                        let mut v = vec![0.0; trials_per_position];
                        for (chunk, part) in v.chunks_mut(CHUNK).enumerate() {
                            let mut rng = sampling::chunk_stream(
                                plan.seed,
                                rep,
                                pos,
                                chunk as u32,
                                s.key,
                                key,
                            );
                            sampling::fill_unit(s.distribution, &mut rng, part);
                        }
                        v
                    })
                    .collect();
                let q = delta::inverse(&plan.robot, target.p_mm);
                let theta = wrist::inverse(target.alpha_rad, target.beta_rad);
                for t in 0..trials_per_position {
                    let mut robot = plan.robot;
                    let mut d = [0.0f64; quantity::COUNT];
                    for (s, source) in plan.sources.iter().enumerate() {
                        for &qi in &source.quantities {
                            d[qi] += source.scale[config] * draws[s][t];
                        }
                    }
                    for i in 0..3 {
                        robot.link_mm[i] += d[quantity::LINK + i];
                        robot.rail_radius_mm[i] += d[quantity::RAIL_RADIUS + i];
                        robot.platform_radius_mm[i] += d[quantity::PLATFORM_RADIUS + i];
                        robot.rail_angle_rad[i] += d[quantity::RAIL_ANGLE + i];
                    }
                    robot.wrist_offset_mm += d[quantity::WRIST_OFFSET];
                    let actual = q.and_then(|q| {
                        let q_real = std::array::from_fn(|i| q[i] + d[quantity::SLIDER + i]);
                        delta::forward(&robot, q_real)
                    });
                    let Some(actual) = actual else {
                        table.infeasible[layout.cell(rep as usize, config)] += 1;
                        continue;
                    };
                    let e = tilt::platform_errors(
                        target.p_mm,
                        actual,
                        plan.robot.wrist_offset_mm,
                        robot.wrist_offset_mm,
                    );
                    let (a, b) = wrist::forward(
                        theta.0 + d[quantity::WRIST_JOINT],
                        theta.1 + d[quantity::WRIST_JOINT + 1],
                    );
                    let values = [
                        e.ex_um,
                        e.ey_um,
                        e.ez_um,
                        e.et_um,
                        e.roll_arcsec,
                        e.pitch_arcsec,
                        e.shift_um,
                        (a - target.alpha_rad) * ARCSEC_PER_RAD,
                        (b - target.beta_rad) * ARCSEC_PER_RAD,
                    ];
                    for ri in 0..r {
                        let x = values[plan.responses[ri].index()];
                        let s = layout.slot(rep as usize, config, ri);
                        table.moments[s].push(x);
                        let (lo, hi) = table.ranges[layout.range(config, ri)];
                        let bin = slot(x, lo, BINS as f64 / (hi - lo));
                        table.counts[layout.counts(s).start + bin] += 1;
                    }
                }
            }
        }
    }
    table
}
