//! The robot as the Sobol model: the linear regime against finite
//! differences, thread-count independence, the orderings, the groups and
//! their refusals, the rounds' cut.

use std::sync::atomic::AtomicBool;

use super::run::rounds;
use super::*;
use crate::analysis::sobol::CHUNK;
use crate::kinematics::{UM_PER_MM, delta};
use crate::mc::Engine;
use crate::mc::plan::Plan;
use crate::mc::plan::quantity;
use crate::mc::sampling::Target;
use crate::study::schema::StringList;
use crate::study::sobol::{SobolGroup, SobolSettings};
use crate::study::{Response, Study};

fn chains() -> Study {
    crate::preset::load("chains").unwrap()
}

/// The all-high configuration's index.
fn all_high(study: &Study) -> usize {
    let k = study.factors.len();
    let levels = study.run_levels();
    levels
        .iter()
        .position(|&m| m == (1u64 << k) - 1)
        .unwrap_or(levels.len() - 1)
}

fn run(study: &Study, spec: &SobolSpec, threads: usize) -> SobolSnapshot {
    let engine = Engine::new(Some(threads)).unwrap();
    engine
        .sobol(study, spec, &AtomicBool::new(false), &mut |_| {})
        .unwrap()
}

/// ez (µm) of `robot` commanded for `target` with its slider readings off by `dq`.
fn ez_um(
    nominal: &crate::kinematics::Robot,
    robot: &crate::kinematics::Robot,
    p: [f64; 3],
    dq: [f64; 3],
) -> f64 {
    let q = delta::inverse(nominal, p).unwrap();
    let q = std::array::from_fn(|i| q[i] + dq[i]);
    (delta::forward(robot, q).unwrap()[2] - p[2]) * UM_PER_MM
}

#[test]
fn in_the_linear_regime_first_order_indices_are_the_linear_variance_shares() {
    // chains with every half-width a thousandth of its own: errors of
    // 0.1 µm, where ez is linear in every source
    let mut study = chains();
    for f in &mut study.factors {
        f.low *= 1e-3;
        f.high *= 1e-3;
    }
    let config = all_high(&study);
    let plan = Plan::new(&study);
    let target = Target {
        p_mm: [31.0, -17.0, 290.0],
        alpha_rad: 0.0,
        beta_rad: 0.0,
    };
    let mut spec = SobolSpec::new(config, vec![Response::Ez], 1 << 14, None);
    spec.fixed_target = Some(target);
    let snapshot = run(&study, &spec, 2);
    let setup = &snapshot.setup;
    let ix = &snapshot.indices[0];
    assert_eq!(snapshot.left_out, 0);
    // the position is no input here
    assert!(setup.inputs.iter().all(|i| i.kind != InputKind::Position));
    // the finite-difference sensitivity of ez to each source's unit draw
    let nominal = plan.robot;
    let base = ez_um(&nominal, &nominal, target.p_mm, [0.0; 3]);
    let mut variance = Vec::new();
    for input in &setup.inputs {
        let InputKind::Source(s) = input.kind else {
            unreachable!()
        };
        let source = &plan.sources[s];
        let h = source.scale[config];
        let (mut robot, mut dq) = (nominal, [0.0; 3]);
        for &q in &source.quantities {
            match q {
                q if q < quantity::RAIL_RADIUS => robot.link_mm[q] += h,
                q if q < quantity::PLATFORM_RADIUS => robot.rail_radius_mm[q - 3] += h,
                q if q < quantity::RAIL_ANGLE => robot.platform_radius_mm[q - 6] += h,
                q if q < quantity::WRIST_OFFSET => robot.rail_angle_rad[q - 9] += h,
                q if q == quantity::WRIST_OFFSET => robot.wrist_offset_mm += h,
                q if q < quantity::WRIST_JOINT => dq[q - quantity::SLIDER] += h,
                _ => {} // the wrist encoders do not move the platform
            }
        }
        let slope = ez_um(&nominal, &robot, target.p_mm, dq) - base;
        let sigma = source.distribution.unit_std();
        variance.push((slope * sigma).powi(2));
    }
    let total: f64 = variance.iter().sum();
    assert!(
        (ix.variance - total).abs() < 0.05 * total,
        "variance {} against the linear {total}",
        ix.variance
    );
    let mut checked = 0;
    for (row, v) in variance.iter().enumerate() {
        let share = v / total;
        let s = ix.first[row];
        assert!(
            (s.value - share).abs() <= 3.0 * s.u + 1e-3,
            "{}: S {} ± {} against the linear share {share}",
            setup.inputs[row].name,
            s.value,
            s.u
        );
        // no interactions: the total index is the same share
        let st = ix.total[row];
        assert!(
            (st.value - share).abs() <= 3.0 * st.u + 1e-3,
            "{}",
            setup.inputs[row].name
        );
        checked += usize::from(share > 0.01);
    }
    // several sources matter, so the test can tell them apart
    assert!(checked >= 5, "{checked} sources above 1 %");
    assert!(ix.interaction.value.abs() <= 3.0 * ix.interaction.u + 1e-3);
}

#[test]
fn the_same_bits_on_one_and_two_threads() {
    let study = chains();
    let spec = SobolSpec::new(
        all_high(&study),
        vec![Response::Et, Response::Ey],
        20_000,
        None,
    );
    let one = run(&study, &spec, 1);
    let two = run(&study, &spec, 2);
    assert_eq!(format!("{:?}", one.indices), format!("{:?}", two.indices));
    assert_eq!(one.samples_done, 20_000);
    assert_eq!(one.rounds, two.rounds);
    assert!(one.rounds > 1);
}

#[test]
fn first_order_below_total_and_groups_contain_their_members() {
    let mut study = chains();
    study.sobol = Some(SobolSettings {
        groups: vec![SobolGroup {
            name: "links".into(),
            inputs: StringList(vec!["l1".into(), "link_length[2]".into(), "l3".into()]),
        }],
        ..Default::default()
    });
    let spec = SobolSpec::new(
        all_high(&study),
        vec![Response::Ey, Response::Et],
        1 << 13,
        None,
    );
    let snapshot = run(&study, &spec, 2);
    let setup = &snapshot.setup;
    let names: Vec<&str> = (0..setup.subjects.rows())
        .map(|r| setup.subjects.name(r))
        .collect();
    for g in ["chain1", "chain2", "chain3", "encoders", "links"] {
        assert!(names.contains(&g), "{g} in {names:?}");
    }
    assert_eq!(setup.inputs.len(), 19, "18 sources and the position");
    let k = setup.inputs.len();
    for ix in &snapshot.indices {
        for (row, name) in names.iter().enumerate() {
            let (s, st) = (ix.first[row], ix.total[row]);
            let within = 3.0 * (s.u.powi(2) + st.u.powi(2)).sqrt();
            assert!(s.value <= st.value + within, "{name}: {s:?} {st:?}");
        }
        for (g, group) in setup.subjects.groups.iter().enumerate() {
            let (sg, stg) = (ix.first[k + g], ix.total[k + g]);
            for &m in &group.members {
                let (s, st) = (ix.first[m], ix.total[m]);
                assert!(sg.value + 3.0 * (sg.u.powi(2) + s.u.powi(2)).sqrt() >= s.value);
                assert!(stg.value + 3.0 * (stg.u.powi(2) + st.u.powi(2)).sqrt() >= st.value);
            }
        }
        // the position matters to ey through the rail radii: S small, ST large
        let position = setup
            .inputs
            .iter()
            .position(|i| i.kind == InputKind::Position)
            .unwrap();
        assert!(ix.total[position].value > 0.0);
    }
}

#[test]
fn a_group_naming_what_the_study_does_not_draw_is_refused_at_its_key() {
    let mut study = chains();
    study.sobol = Some(SobolSettings {
        groups: vec![SobolGroup {
            name: "bed".into(),
            inputs: StringList(vec!["l1".into(), "link_length".into()]),
        }],
        ..Default::default()
    });
    study.validate().unwrap();
    let plan = Plan::new(&study);
    let spec = SobolSpec::new(0, vec![Response::Et], 1000, None);
    let e = SobolSetup::new(&study, &plan, &spec).unwrap_err();
    let text = e.to_string();
    assert!(
        text.starts_with("sobol.group bed: `inputs`")
            && text.contains("`link_length` is not an input"),
        "{text}"
    );
    // names that are no input at all are the study's error, at the same key
    study.sobol.as_mut().unwrap().groups[0].inputs = StringList(vec!["nothing".into()]);
    let e = study.validate().unwrap_err().to_string();
    assert!(
        e.contains("sobol.group") && e.contains("unknown input `nothing`"),
        "{e}"
    );
    study.sobol.as_mut().unwrap().groups[0].inputs = StringList(Vec::new());
    let e = study.validate().unwrap_err().to_string();
    assert!(e.contains("the group is empty"), "{e}");
}

#[test]
fn exact_inputs_cost_nothing_and_have_zero_indices() {
    let study = chains();
    // the all-low configuration has every factor at its low level; make one 0
    let mut study0 = study.clone();
    study0.factors[0].low = 0.0;
    let plan = Plan::new(&study0);
    let config = study0
        .run_levels()
        .iter()
        .position(|&m| m & 1 == 0)
        .unwrap();
    let spec = SobolSpec::new(config, vec![Response::Et], 4096, None);
    let setup = SobolSetup::new(&study0, &plan, &spec).unwrap();
    assert!(setup.inputs[0].exact());
    assert_eq!(
        setup.evaluations_per_sample(),
        2 + setup.columns.len() as u64 - 1
    );
    let snapshot = run(&study0, &spec, 1);
    let ix = &snapshot.indices[0];
    assert_eq!((ix.first[0].value, ix.total[0].value), (0.0, 0.0));
}

#[test]
fn until_stops_at_the_first_round_within_the_width() {
    let study = chains();
    let spec = SobolSpec::new(all_high(&study), vec![Response::Et], 1 << 17, Some(0.015));
    let snapshot = run(&study, &spec, 2);
    let until = snapshot.until.unwrap();
    assert!(until.reached && until.widest <= 0.015, "{until:?}");
    assert_eq!(snapshot.state, RunState::Done);
    assert!(snapshot.samples_done < 1 << 17 && snapshot.round > 1);
    assert_eq!(snapshot.samples_total, snapshot.samples_done);
    // the round before did not reach it: run to one round less
    // (the sums of a set of chunks do not depend on how a run cut them)
    let before: u64 = rounds(1 << 17)[..snapshot.round - 1]
        .iter()
        .flatten()
        .map(|b| b.end - b.start)
        .sum::<u64>()
        * CHUNK as u64;
    let shorter = SobolSpec::new(spec.config, spec.responses.clone(), before, None);
    let shorter = run(&study, &shorter, 2);
    let widest = crate::analysis::sobol::widest(&shorter.indices);
    assert!(widest > 0.015, "{widest} after {before} samples");
}

#[test]
fn rounds_cover_every_chunk_once_and_start_small() {
    for samples in [1u64, 255, 256, 4096, 5000, 1 << 20, 3_000_001] {
        let r = rounds(samples);
        let chunks = samples.div_ceil(CHUNK as u64);
        let blocks: Vec<&std::ops::Range<u64>> = r.iter().flatten().collect();
        assert_eq!(blocks.first().map(|b| b.start), Some(0));
        assert_eq!(blocks.last().map(|b| b.end), Some(chunks));
        assert!(blocks.windows(2).all(|w| w[0].end == w[1].start));
        let first: u64 = r[0].iter().map(|b| b.end - b.start).sum();
        assert_eq!(first, chunks.min(16), "{samples}");
        assert!(r.iter().all(|round| round.len() <= 64));
    }
    assert_eq!(rounds(1 << 20).len(), 20);
}

#[test]
fn the_wrist_responses_follow_the_wrist_inputs_only() {
    // `wrist`: the platform parts and the wrist encoders; the matrices that
    // swap a platform part skip the wrist (its responses are A's). The
    // agile eye's roll is θ2 itself (roll error = θ2's reading error, at any
    // target); its pitch depends on both motors and the target.
    let study = crate::preset::load("wrist").unwrap();
    let responses = vec![Response::Ez, Response::WristRoll, Response::WristPitch];
    let spec = SobolSpec::new(all_high(&study), responses, 4096, None);
    let snapshot = run(&study, &spec, 2);
    let setup = &snapshot.setup;
    let [ez, roll, pitch] = &snapshot.indices[..] else {
        panic!("three responses")
    };
    let at = |name: &str| setup.inputs.iter().position(|i| i.name == name).unwrap();
    let (t1, t2, position) = (
        at("wrist_encoder[1]"),
        at("wrist_encoder[2]"),
        at("position"),
    );
    for (i, input) in setup.inputs.iter().enumerate() {
        if ![t1, t2, position].contains(&i) {
            for ix in [roll, pitch] {
                assert_eq!(
                    (ix.first[i].value, ix.total[i].value),
                    (0.0, 0.0),
                    "{}",
                    input.name
                );
            }
        }
    }
    for t in [t1, t2] {
        assert_eq!(ez.total[t].value, 0.0);
        let st = pitch.total[t];
        assert!(st.value > 10.0 * st.u && st.u > 0.0, "{st:?}");
    }
    let s = roll.first[t2];
    assert!((s.value - 1.0).abs() <= 3.0 * s.u, "{s:?}");
    assert_eq!(roll.total[t1].value, 0.0);
}

#[test]
fn a_calibrated_study_fits_every_robot_and_keeps_the_bits() {
    // `calibrated`: standard6 fits the endstops, the delta radius and two
    // tower angles; the link lengths it does not fit
    let study = crate::preset::load("calibrated").unwrap();
    // 16 chunks: S ≤ ST is checked within 3 u, and a u from fewer chunks
    // is itself too rough for that
    let spec = SobolSpec::new(
        all_high(&study),
        vec![Response::Et, Response::Ez],
        4096,
        None,
    );
    let one = run(&study, &spec, 1);
    let two = run(&study, &spec, 2);
    assert_eq!(format!("{:?}", one.indices), format!("{:?}", two.indices));
    let setup = &one.setup;
    let at = |name: &str| setup.inputs.iter().position(|i| i.name == name).unwrap();
    assert_eq!(one.left_out, 0);
    let et = &one.indices[0];
    // the common-mode radii are calibrated away; the links are not
    for fitted in ["rail_radius", "platform_radius"] {
        assert!(
            et.total[at(fitted)].value < 0.01,
            "{fitted}: {:?}",
            et.total[at(fitted)]
        );
    }
    for link in ["link_length[1]", "link_length[2]", "link_length[3]"] {
        assert!(
            et.total[at(link)].value > 0.1,
            "{link}: {:?}",
            et.total[at(link)]
        );
    }
    // the probe's noise moves the fitted geometry, and so every target
    let ez = &one.indices[1];
    assert!(ez.total[at("probe_noise")].value > 0.3);
    for ix in &one.indices {
        for row in 0..setup.subjects.rows() {
            let (s, st) = (ix.first[row], ix.total[row]);
            assert!(
                s.value <= st.value + 3.0 * (s.u.powi(2) + st.u.powi(2)).sqrt(),
                "{} {s:?} {st:?}",
                setup.subjects.name(row)
            );
        }
    }
}

#[test]
fn chunk_ranges_evaluated_apart_add_up_to_the_whole() {
    // what a shard would hold: the sums of its chunks, exact integers
    use crate::mc::pickfreeze::SobolEval;
    let study = crate::preset::load("wrist").unwrap();
    let plan = Plan::new(&study);
    let spec = SobolSpec::new(
        all_high(&study),
        study.responses(),
        10 * CHUNK as u64 - 7,
        None,
    );
    let setup = SobolSetup::new(&study, &plan, &spec).unwrap();
    let job =
        crate::mc::plain::sobol::Job::new(&crate::mc::plan::Plain, &plan, &setup, spec.samples);
    let mut buffers = job.buffers();
    let pilot = job.pilot(&mut buffers);
    let mut sums = |chunks: std::ops::Range<u64>| job.block(chunks, &pilot, &mut buffers);
    let whole = sums(0..10);
    let mut parts = sums(7..10);
    parts.add(&sums(0..3));
    parts.add(&sums(3..7));
    assert_eq!(parts, whole);
    assert_eq!(whole.samples(), spec.samples);
}

#[test]
fn a_snapshot_per_round_and_cancel_keeps_the_rounds_merged() {
    use std::sync::atomic::Ordering;
    let study = chains();
    let spec = SobolSpec::new(all_high(&study), vec![Response::Ey], 1 << 16, None);
    let engine = Engine::new(Some(2)).unwrap();
    // live: one snapshot per round, samples growing, the last the result
    let mut seen = Vec::new();
    let done = engine
        .sobol(&study, &spec, &AtomicBool::new(false), &mut |s| {
            seen.push((s.round, s.samples_done, s.state));
        })
        .unwrap();
    assert_eq!(done.state, RunState::Done);
    assert_eq!(seen.len(), done.rounds);
    assert!(seen.len() > 2, "{seen:?}");
    assert!(
        seen.windows(2)
            .all(|w| w[0].0 + 1 == w[1].0 && w[0].1 < w[1].1)
    );
    assert_eq!(seen.last().map(|s| s.1), Some(spec.samples));
    // cancelled after the first snapshot: the rounds merged by then, marked so
    let cancel = AtomicBool::new(false);
    let mut first = None;
    let cancelled = engine
        .sobol(&study, &spec, &cancel, &mut |s| {
            first.get_or_insert(s.samples_done);
            cancel.store(true, Ordering::Relaxed);
        })
        .unwrap();
    assert_eq!(cancelled.state, RunState::Cancelled);
    assert!(cancelled.samples_done < spec.samples);
    assert!(cancelled.samples_done >= first.unwrap_or(u64::MAX));
    // its sums are exactly those of the rounds it merged
    assert_eq!(
        cancelled.sums.samples() + cancelled.sums.left_out,
        cancelled.samples_done
    );
}
