//! Unit tests of the six-rod geometry and its pose solve.
#![allow(clippy::needless_range_loop)] // coordinates and matrix entries by index

use super::solve::{self, POSITION_TOL_MM, solve6, system};
use super::*;
use crate::kinematics::delta;
use crate::kinematics::rotation::{Angles, angles, apply, exp, from_angles, rot_z, tilt};
use rand::{RngExt, SeedableRng};

/// The robot of the issue's centre check: carriages at 130 mm, effector
/// joints at 25 mm, rods 215 mm, pairs 50 mm apart.
fn check_robot() -> SixRod {
    SixRod {
        robot: Robot::from_mm_deg(
            [215.0; 3],
            [130.0; 3],
            [25.0; 3],
            crate::kinematics::thesis::RAIL_ANGLE_DEG,
            crate::kinematics::thesis::WRIST_OFFSET_MM,
        ),
        leans: [Lean::default(); 3],
        pairs: Pairs {
            spacing_mm: [50.0; 3],
            ..Pairs::default()
        },
    }
}

fn thesis() -> SixRod {
    SixRod {
        robot: Robot::thesis(),
        leans: [Lean::default(); 3],
        pairs: Pairs {
            spacing_mm: [50.0; 3],
            ..Pairs::default()
        },
    }
}

fn uniform(rng: &mut impl rand::Rng, half: f64) -> f64 {
    half * (2.0 * rng.random::<f64>() - 1.0)
}

/// A thesis robot with every error of the six-rod model drawn within ±`mm`
/// (lengths) and ±`deg` (angles).
fn perturbed(rng: &mut impl rand::Rng, mm: f64, deg: f64) -> SixRod {
    let mut s = thesis();
    let rad = deg.to_radians();
    for i in 0..3 {
        s.robot.link_mm[i] += uniform(rng, mm);
        s.robot.rail_radius_mm[i] += uniform(rng, mm);
        s.robot.platform_radius_mm[i] += uniform(rng, mm);
        s.robot.rail_angle_rad[i] += uniform(rng, rad);
        s.leans[i] = Lean {
            radial_rad: uniform(rng, rad),
            tangential_rad: uniform(rng, rad),
        };
        s.pairs.mismatch_mm[i] = uniform(rng, mm);
        s.pairs.carriage_spacing_mm[i] = uniform(rng, mm);
        s.pairs.platform_spacing_mm[i] = uniform(rng, mm);
    }
    s.robot.wrist_offset_mm += uniform(rng, mm);
    s
}

fn workspace_point(rng: &mut impl rand::Rng) -> [f64; 3] {
    let rad = 80.0 * rng.random::<f64>().sqrt();
    let th = std::f64::consts::TAU * rng.random::<f64>();
    [
        rad * th.cos(),
        rad * th.sin(),
        200.0 + 200.0 * rng.random::<f64>(),
    ]
}

/// The firmware's command for `p`: the nominal single-link inverse
/// kinematics of the robot `s` was drawn about.
fn command(nominal: &SixRod, p: [f64; 3]) -> [f64; 3] {
    delta::inverse(&nominal.robot, p).unwrap()
}

fn rotation_angle(r: &Mat3) -> f64 {
    let trace = r[0][0] + r[1][1] + r[2][2];
    // sin θ from the skew part: accurate for small θ
    let s = 0.5
        * ((r[2][1] - r[1][2]).powi(2) + (r[0][2] - r[2][0]).powi(2) + (r[1][0] - r[0][1]).powi(2))
            .sqrt();
    s.atan2(0.5 * (trace - 1.0))
}

#[test]
fn the_jacobian_is_the_derivative_of_the_residuals() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
    for _ in 0..50 {
        let s = perturbed(&mut rng, 0.5, 0.5);
        let p = workspace_point(&mut rng);
        let rods = s.rods(command(&thesis(), p));
        let pose = Pose {
            p_mm: [p[0] + 0.3, p[1] - 0.2, p[2] + 0.1],
            r: exp([0.01, -0.02, 0.015]),
        };
        let (_, j) = system(&rods, &pose);
        let h = 1e-6;
        for c in 0..6 {
            let moved = |sign: f64| {
                let mut q = pose;
                if c < 3 {
                    q.p_mm[c] += sign * h;
                } else {
                    let mut w = [0.0; 3];
                    w[c - 3] = sign * h;
                    q.r = rotation::mul(&exp(w), &q.r);
                }
                system(&rods, &q).0
            };
            let (up, down) = (moved(1.0), moved(-1.0));
            for k in 0..RODS {
                let numeric = (up[k] - down[k]) / (2.0 * h);
                assert!(
                    (numeric - j[k][c]).abs() < 1e-6 * (1.0 + j[k][c].abs()),
                    "rod {k} column {c}: {numeric} vs {}",
                    j[k][c]
                );
            }
        }
    }
}

#[test]
fn the_linear_solve_matches_nalgebra() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
    for _ in 0..200 {
        let a: [[f64; 6]; 6] =
            std::array::from_fn(|_| std::array::from_fn(|_| uniform(&mut rng, 1.0)));
        let b: [f64; 6] = std::array::from_fn(|_| uniform(&mut rng, 1.0));
        let x = solve6(a, b).unwrap();
        let m = nalgebra::SMatrix::<f64, 6, 6>::from_fn(|i, j| a[i][j]);
        let y = m.lu().solve(&nalgebra::SVector::<f64, 6>::from(b)).unwrap();
        for i in 0..6 {
            assert!(
                (x[i] - y[i]).abs() < 1e-9 * (1.0 + y[i].abs()),
                "{x:?} {y:?}"
            );
        }
    }
    let mut singular = [[0.0; 6]; 6];
    for (i, row) in singular.iter_mut().enumerate().take(5) {
        row[i] = 1.0;
    }
    assert!(solve6(singular, [1.0; 6]).is_none());
}

#[test]
fn equal_rods_and_spacings_are_the_parallelogram() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(17);
    let mut worst: f64 = 0.0;
    let mut worst_angle: f64 = 0.0;
    for _ in 0..2000 {
        let mut s = perturbed(&mut rng, 0.5, 0.5);
        // every pair a parallelogram: equal rods, equal ends, the carriage's
        // cross axis the platform's (no rail-angle error, no tangential
        // lean); a radial lean keeps it one
        for i in 0..3 {
            s.pairs.mismatch_mm[i] = 0.0;
            s.pairs.platform_spacing_mm[i] = s.pairs.carriage_spacing_mm[i];
            s.robot.rail_angle_rad[i] = s.robot.joint_angle_rad[i];
            s.leans[i].tangential_rad = 0.0;
        }
        let q = command(&thesis(), workspace_point(&mut rng));
        let parallelogram = forward_on_rails(&s.robot, &s.rails(), &s.joints(), q).unwrap();
        let pose = s.pose(q).unwrap();
        for k in 0..3 {
            worst = worst.max((pose.p_mm[k] - parallelogram[k]).abs());
        }
        worst_angle = worst_angle.max(rotation_angle(&pose.r).abs());
    }
    assert!(worst <= 1e-9, "{worst} mm from the parallelogram");
    assert!(worst_angle <= 1e-12, "rotation {worst_angle} rad");
}

#[test]
fn on_vertical_rails_the_start_is_the_delta_forward_kinematics() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(23);
    for _ in 0..500 {
        let mut s = perturbed(&mut rng, 0.5, 0.5);
        s.leans = [Lean::default(); 3];
        let q = command(&thesis(), workspace_point(&mut rng));
        let a = forward_on_rails(&s.robot, &s.rails(), &s.joints(), q).unwrap();
        let b = delta::forward(&s.robot, q).unwrap();
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-10, "{a:?} {b:?}");
        }
    }
}

#[test]
fn every_pose_satisfies_all_six_rods() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(29);
    let mut iterations = 0;
    for _ in 0..5000 {
        let s = perturbed(&mut rng, 0.5, 0.5);
        let q = command(&thesis(), workspace_point(&mut rng));
        let rods = s.rods(q);
        let start = forward_on_rails(&s.robot, &s.rails(), &s.joints(), q).unwrap();
        let solved = solve::solve(&rods, start).unwrap();
        iterations = iterations.max(solved.iterations);
        for r in solved.pose.residuals_mm(&rods) {
            assert!(r.abs() <= POSITION_TOL_MM, "{r} mm");
        }
        // and the rods as written: a on the +t̂ side, l + m/2
        for i in 0..3 {
            let rail = &s.rails()[i];
            let (a, b) = (rods.carriage[2 * i], rods.carriage[2 * i + 1]);
            let across = (0..3).map(|k| (a[k] - b[k]) * rail.cross[k]).sum::<f64>();
            let spacing = s.pairs.spacing_mm[i] + s.pairs.carriage_spacing_mm[i];
            assert!((across - spacing).abs() < 1e-12);
            let mismatch = rods.length[2 * i] - rods.length[2 * i + 1];
            assert!((mismatch - s.pairs.mismatch_mm[i]).abs() < 1e-12);
        }
    }
    assert!(iterations <= 5, "{iterations} Newton steps");
}

/// An independent solve: Newton on (P, roll, pitch, twist) with a
/// numerical Jacobian of |v| − l and nalgebra's LU.
fn independent(s: &SixRod, q: [f64; 3], start: [f64; 3]) -> Pose {
    let rods = s.rods(q);
    let residual = |x: &nalgebra::SVector<f64, 6>| {
        let pose = Pose {
            p_mm: [x[0], x[1], x[2]],
            r: from_angles(Angles {
                roll: x[3],
                pitch: x[4],
                twist: x[5],
            }),
        };
        nalgebra::SVector::<f64, 6>::from(pose.residuals_mm(&rods))
    };
    let mut x = nalgebra::SVector::<f64, 6>::new(start[0], start[1], start[2], 0.0, 0.0, 0.0);
    for _ in 0..30 {
        let f = residual(&x);
        let j = nalgebra::SMatrix::<f64, 6, 6>::from_fn(|r, c| {
            let mut up = x;
            up[c] += 1e-7;
            let mut down = x;
            down[c] -= 1e-7;
            (residual(&up)[r] - residual(&down)[r]) / 2e-7
        });
        x -= j.lu().solve(&f).unwrap();
    }
    Pose {
        p_mm: [x[0], x[1], x[2]],
        r: from_angles(Angles {
            roll: x[3],
            pitch: x[4],
            twist: x[5],
        }),
    }
}

#[test]
fn the_pose_matches_an_independent_solve() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(31);
    for _ in 0..300 {
        let s = perturbed(&mut rng, 1.0, 1.0);
        let target = workspace_point(&mut rng);
        let q = command(&thesis(), target);
        let pose = s.pose(q).unwrap();
        let other = independent(&s, q, target);
        for k in 0..3 {
            assert!((pose.p_mm[k] - other.p_mm[k]).abs() < 1e-9);
            for c in 0..3 {
                assert!((pose.r[k][c] - other.r[k][c]).abs() < 1e-11);
            }
        }
    }
}

/// The first-order solution at the centre (docs/six-rod.md, "The centre
/// check"): with c = s − Rp and h = √(l² − c²), a mismatch m of pair 1
/// alone turns the platform by ω_z = l·m/(3·d·c), tilts it by
/// ω_x = 2·l·m/(3·d·h) about the pair's radial axis, and moves it by
/// 2·Rp·l·m/(3·d·c) along the pair's tangent.
#[test]
fn the_centre_check_of_the_issue() {
    let mut s = check_robot();
    let m = 0.1;
    s.pairs.mismatch_mm[0] = m;
    let (l, d, rp) = (215.0f64, 50.0f64, 25.0f64);
    let c = 130.0 - rp;
    let h = (l * l - c * c).sqrt();
    let twist_1 = l * m / (3.0 * d * c);
    let tilt_1 = 2.0 * l * m / (3.0 * d * h);
    let moved_1 = 2.0 * rp * l * m / (3.0 * d * c);
    let target = [0.0, 0.0, 300.0];
    let pose = s.pose(command(&check_robot(), target)).unwrap();
    let a = angles(&pose.r);
    let e = [
        pose.p_mm[0] - target[0],
        pose.p_mm[1] - target[1],
        pose.p_mm[2] - target[2],
    ];
    let moved = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    let within = |x: f64, y: f64| (x - y).abs() <= 0.01 * y.abs();
    assert!(
        within(tilt(&pose.r), tilt_1),
        "tilt {} vs {tilt_1}",
        tilt(&pose.r)
    );
    assert!(within(a.twist, twist_1), "twist {} vs {twist_1}", a.twist);
    assert!(within(moved, moved_1), "moved {moved} vs {moved_1}");
    // the issue's numbers: 1.53 mrad, 1.37 mrad, 68 µm
    assert!(within(tilt(&pose.r), 1.53e-3));
    assert!(within(a.twist, 1.37e-3));
    assert!(within(moved, 0.068));
    // the signs: a longer rod a (on +y for chain 1) rolls the platform
    // about +x, turns it counter-clockwise and moves it towards +y
    assert!(a.roll > 0.0 && a.pitch.abs() < 1e-2 * a.roll, "{a:?} {e:?}");
    assert!(e[1] > 0.0 && e[0].abs() < 1e-2 * e[1]);
}

#[test]
fn the_model_has_the_robots_120_degree_symmetry() {
    let turn = rot_z(120f64.to_radians());
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(37);
    for _ in 0..100 {
        let m = uniform(&mut rng, 0.3);
        let target = workspace_point(&mut rng);
        let mut one = check_robot();
        one.pairs.mismatch_mm[0] = m;
        one.pairs.platform_spacing_mm[0] = 0.2;
        one.leans[0].tangential_rad = 0.1f64.to_radians();
        // the same robot turned by 120°: chain 1's errors on chain 2
        let mut two = check_robot();
        two.pairs.mismatch_mm[1] = m;
        two.pairs.platform_spacing_mm[1] = 0.2;
        two.leans[1].tangential_rad = 0.1f64.to_radians();
        let a = one.pose(command(&check_robot(), target)).unwrap();
        let b = two
            .pose(command(&check_robot(), apply(&turn, target)))
            .unwrap();
        let p = apply(&turn, a.p_mm);
        let r = rotation::mul(&turn, &rotation::mul(&a.r, &rot_z(-120f64.to_radians())));
        for k in 0..3 {
            assert!((b.p_mm[k] - p[k]).abs() < 1e-9, "{:?} vs {p:?}", b.p_mm);
            for c in 0..3 {
                assert!((b.r[k][c] - r[k][c]).abs() < 1e-12);
            }
        }
        assert!((tilt(&a.r) - tilt(&b.r)).abs() < 1e-12);
    }
}

#[test]
fn one_pair_breaks_the_symmetry_three_equal_pairs_keep_it() {
    let target = [0.0, 0.0, 300.0];
    let m = 0.1;
    let mut all = check_robot();
    all.pairs.mismatch_mm = [m; 3];
    let pose = all.pose(command(&check_robot(), target)).unwrap();
    // symmetric: no tilt, the platform stays on the axis and only turns,
    // by l·m/(d·c) to first order
    assert!(tilt(&pose.r) < 1e-12, "{}", tilt(&pose.r));
    assert!(pose.p_mm[0].hypot(pose.p_mm[1]) < 1e-9);
    let twist_1 = 215.0 * m / (50.0 * 105.0);
    assert!((angles(&pose.r).twist - twist_1).abs() < 0.01 * twist_1);
    // one pair: tilted, off the axis, and not the same turned by 120°
    let mut one = check_robot();
    one.pairs.mismatch_mm[0] = m;
    let a = one.pose(command(&check_robot(), target)).unwrap();
    assert!(tilt(&a.r) > 1e-3);
    assert!(a.p_mm[0].hypot(a.p_mm[1]) > 0.05);
    let turned = apply(&rot_z(120f64.to_radians()), a.p_mm);
    assert!((turned[0] - a.p_mm[0]).hypot(turned[1] - a.p_mm[1]) > 0.05);
}

#[test]
fn unreachable_rods_have_no_pose() {
    let s = thesis();
    // carriages so far apart that the rods cannot meet
    assert!(s.pose([0.0, 500.0, 1000.0]).is_none());
    // carriages above the platform's reach: no root above them
    let mut short = thesis();
    short.robot.link_mm = [50.0; 3];
    assert!(short.pose([100.0, 100.0, 100.0]).is_none());
}

/// docs/six-rod.md: a spacing error, a tangential lean and a rail-angle
/// error rotate the platform as a rod mismatch of (δc − δp)·(u·t̂)/l,
/// −d·θt·ĥ/l and d·c·δφ/l does (to first order).
#[test]
fn other_pair_errors_act_as_a_mismatch() {
    let (l, d) = (215.0f64, 50.0f64);
    let c = 130.0 - 25.0;
    let h = (l * l - c * c).sqrt();
    let rotation_of = |s: &SixRod, target: [f64; 3]| {
        let pose = s.pose(command(&check_robot(), target)).unwrap();
        (tilt(&pose.r), angles(&pose.r).twist)
    };
    let matches = |a: (f64, f64), b: (f64, f64)| {
        (a.0 - b.0).abs() <= 0.02 * b.0.abs() && (a.1 - b.1).abs() <= 0.02 * b.1.abs()
    };
    let centre = [0.0, 0.0, 300.0];
    let with_mismatch = |m: f64, target: [f64; 3]| {
        let mut s = check_robot();
        s.pairs.mismatch_mm[0] = m;
        rotation_of(&s, target)
    };
    // tangential lean of rail 1
    let theta = 0.1f64.to_radians();
    let mut lean = check_robot();
    lean.leans[0].tangential_rad = theta;
    let m = -d * theta * h / l;
    assert!(matches(
        rotation_of(&lean, centre),
        with_mismatch(m, centre)
    ));
    // rail-angle error of rail 1
    let dphi = 0.05f64.to_radians();
    let mut turned = check_robot();
    turned.robot.rail_angle_rad[0] += dphi;
    let m = d * c * dphi / l;
    assert!(matches(
        rotation_of(&turned, centre),
        with_mismatch(m, centre)
    ));
    // a wider platform end of pair 1: nothing at the centre, and off it
    // the mismatch of its rods' sideways component
    let mut wide = check_robot();
    wide.pairs.platform_spacing_mm[0] = 0.5;
    assert!(rotation_of(&wide, centre).0 < 1e-6);
    let aside = [0.0, 60.0, 300.0];
    let q = command(&check_robot(), aside);
    let rail = wide.rails()[0];
    let joint = [25.0 + aside[0], aside[1], aside[2]];
    let carriage = rail.carriage(130.0, q[0]);
    let u_t = (0..3)
        .map(|k| (joint[k] - carriage[k]) * rail.tangential[k])
        .sum::<f64>();
    let m = (0.0 - 0.5) * u_t / l;
    assert!(u_t > 10.0, "{u_t}");
    assert!(matches(rotation_of(&wide, aside), with_mismatch(m, aside)));
}

#[test]
fn the_fast_solve_is_the_newton_solve() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(41);
    let mut refused = 0;
    let trials = 5000;
    for k in 0..trials {
        // tolerance-sized robots, and every tenth ten times worse
        let (mm, deg) = if k % 10 == 0 { (1.0, 1.0) } else { (0.1, 0.1) };
        let s = perturbed(&mut rng, mm, deg);
        let q = command(&thesis(), workspace_point(&mut rng));
        let (rails, joints) = (s.rails(), s.joints());
        let (pose, ok) = super::fast::solve(&s.pairs_on(&rails, &joints, q));
        let newton = s.pose(q).unwrap();
        if !ok {
            refused += 1;
            assert!(k % 10 == 0, "a tolerance-sized robot refused");
            continue;
        }
        for r in pose.residuals_mm(&s.rods(q)) {
            assert!(r.abs() <= POSITION_TOL_MM, "{r} mm");
        }
        for i in 0..3 {
            assert!((pose.p_mm[i] - newton.p_mm[i]).abs() < 1e-9);
            for j in 0..3 {
                // both within their 1e-9 rad stop of the root
                assert!((pose.r[i][j] - newton.r[i][j]).abs() < 1e-10);
            }
        }
        // and what the kernel calls gives the Newton pose either way
        let either = s.pose_fast(&rails, &joints, q).unwrap();
        assert!((either.p_mm[2] - newton.p_mm[2]).abs() < 1e-9);
    }
    // the ten times worse (1 mm, 1°: rotations of 10⁻² rad) are left to Newton
    assert!(refused <= trials / 10, "{refused} refused");
}

/// Trial kinds for the lanes test: exact pairs (no chord step), a
/// tolerance-sized robot (two to four steps), ten and fifty times worse
/// (many run out of steps or rotate too far), and pairs with no pose
/// (rods too short for the spheres to meet, or no spacing: M singular).
pub(crate) fn lanes_trial(rng: &mut impl rand::Rng, kind: usize) -> [fast::Pair; CHAINS] {
    let mut s = match kind {
        0 => {
            let mut s = thesis();
            for i in 0..3 {
                s.robot.link_mm[i] += uniform(rng, 0.1);
                s.robot.platform_radius_mm[i] += uniform(rng, 0.1);
            }
            s
        }
        1 => perturbed(rng, 0.1, 0.1),
        2 => perturbed(rng, 1.0, 1.0),
        3 => perturbed(rng, 5.0, 3.0),
        _ => perturbed(rng, 0.1, 0.1),
    };
    let q = command(&thesis(), workspace_point(rng));
    let (rails, joints) = (s.rails(), s.joints());
    let mut pairs = s.pairs_on(&rails, &joints, q);
    if kind == 4 {
        pairs[1].length = 20.0;
    } else if kind == 5 {
        s.pairs.spacing_mm = [0.0; 3];
        pairs = s.pairs_on(&rails, &joints, q);
    }
    pairs
}
