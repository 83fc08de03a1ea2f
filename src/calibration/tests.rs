//! The calibration against the firmware documentation and the linear
//! theory (issue 10's list).

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::fit::Calibration;
use super::planar::PlanarSums;
use super::probe::Pattern;
use super::{Fitted, Machine, Method};
use crate::kinematics::Robot;

const BED_Z_MM: f64 = 200.0;
const PROBE_RADIUS_MM: f64 = 80.0;

fn nominal() -> Machine {
    Machine::new(Robot::thesis())
}

fn calibration(method: Method) -> Calibration {
    Calibration::new(
        method,
        nominal(),
        &Pattern::Rrf10,
        PROBE_RADIUS_MM,
        BED_Z_MM,
    )
    .unwrap()
}

/// Targets on a grid of the working cylinder (r ≤ 80 mm, z 200..400 mm).
fn workspace() -> Vec<[f64; 3]> {
    let mut v = Vec::new();
    for iz in 0..5 {
        let z = 200.0 + 50.0 * iz as f64;
        for ir in 0..5 {
            let r = 20.0 * ir as f64;
            let around = if ir == 0 { 1 } else { 12 };
            for it in 0..around {
                let (s, c) = (std::f64::consts::TAU * it as f64 / around as f64).sin_cos();
                v.push([r * c, r * s, z]);
            }
        }
    }
    v
}

/// Calibrates `real` without noise; returns the fit's probe residual (mm),
/// the largest |e| and the largest dimensional error over the workspace
/// (mm), and the fitted θ.
fn calibrate(method: Method, real: &Machine) -> (f64, f64, f64, Vec<f64>) {
    let cal = calibration(method);
    let mut h = vec![0.0; cal.points.len()];
    assert!(cal.readings(real, &mut h));
    let mut scratch = vec![0.0; h.len()];
    let fit = cal.fit(&h, &mut scratch);
    assert!(fit.converged, "{fit:?}");
    let belief = cal.believed(&fit.theta);
    let (worst, worst_d) = errors(real, &belief);
    (
        fit.residual_rms_mm,
        worst,
        worst_d,
        fit.theta[..cal.params.len()].to_vec(),
    )
}

/// Largest |e| and largest dimensional error of `real` commanded by `belief`.
fn errors(real: &Machine, belief: &Machine) -> (f64, f64) {
    let targets = workspace();
    let errors: Vec<[f64; 3]> = targets
        .iter()
        .map(|t| real.error(belief, *t).unwrap())
        .collect();
    let mut sums = PlanarSums::default();
    for (t, e) in targets.iter().zip(&errors) {
        sums.add([t[0], t[1]], [e[0], e[1]]);
    }
    let motion = sums.solve();
    let mut worst: f64 = 0.0;
    let mut worst_d: f64 = 0.0;
    for (t, e) in targets.iter().zip(&errors) {
        worst = worst.max((e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt());
        let r = motion.residual([t[0], t[1]], [e[0], e[1]]);
        worst_d = worst_d.max((r[0] * r[0] + r[1] * r[1] + e[2] * e[2]).sqrt());
    }
    (worst, worst_d)
}

#[test]
fn a_perfect_robot_stays_at_nominal() {
    for method in [Method::Endstops3, Method::Standard6, Method::Full9] {
        let (residual, worst, _, theta) = calibrate(method, &nominal());
        assert!(residual < 1e-9, "{method:?}: residual {residual}");
        assert!(worst < 1e-9, "{method:?}: error {worst}");
        assert!(theta.iter().all(|t| t.abs() < 1e-9), "{theta:?}");
    }
}

#[test]
fn errors_in_the_fitted_parameters_are_recovered() {
    let cal = calibration(Method::Standard6);
    let truth = [
        1.0,
        -0.7,
        0.4,
        -1.0,
        0.3f64.to_radians(),
        -0.3f64.to_radians(),
    ];
    let real = nominal().adjusted(&cal.params, &truth);
    let (residual, worst, _, theta) = calibrate(Method::Standard6, &real);
    for (param, (t, f)) in cal.params.iter().zip(truth.iter().zip(&theta)) {
        assert!((t - f).abs() < 1e-6, "{param:?}: {t} vs {f}");
    }
    assert!(residual < 1e-6, "{residual}");
    assert!(worst < 1e-3, "{worst} mm");
    // uncalibrated, the same robot is off by a millimetre
    let (raw, _) = errors(&real, &nominal());
    assert!(raw > 0.5, "{raw}");
}

#[test]
fn a_tower_rotation_is_a_rigid_motion_that_calibration_leaves() {
    // the third rail is placed 0.3° off; standard6 fixes tower 3's angle
    let mut real = nominal();
    real.robot.rail_angle_rad[2] += 0.3f64.to_radians();
    let (residual, worst, dimensional, _) = calibrate(Method::Standard6, &real);
    assert!(residual < 1e-6, "{residual}");
    assert!(worst > 0.1, "the absolute error stays large: {worst} mm");
    assert!(dimensional < 1e-3, "ed {dimensional} mm");
}

#[test]
fn a_common_rod_error_is_a_scale_error_unless_the_rod_is_fitted() {
    let mut real = nominal();
    real.robot.link_mm.iter_mut().for_each(|l| *l += 0.5);
    let (residual, worst, dimensional, _) = calibrate(Method::Standard6, &real);
    assert!(residual < 0.02, "probe residual small: {residual}");
    assert!(
        (0.05..0.3).contains(&dimensional),
        "xy scale error about 0.1 mm: {dimensional}"
    );
    assert!(worst > 0.05);
    let (residual, worst, dimensional, theta) = calibrate(Method::Rod7, &real);
    assert!(
        residual < 1e-6 && worst < 1e-3 && dimensional < 1e-3,
        "{residual} {worst}"
    );
    assert!((theta[6] - 0.5).abs() < 1e-6, "{theta:?}");
}

#[test]
fn an_error_outside_the_model_stays() {
    let mut real = nominal();
    real.robot.link_mm[0] += 0.3;
    let (raw, _) = errors(&real, &nominal());
    for method in [Method::Standard6, Method::Rod7, Method::Full9] {
        let (_, _, dimensional, _) = calibrate(method, &real);
        assert!(
            dimensional > 0.01,
            "{method:?}: ed {dimensional} mm (raw {raw})"
        );
    }
}

#[test]
fn the_chord_fit_agrees_with_levenberg_marquardt() {
    let cal = calibration(Method::Full9);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for _ in 0..20 {
        let mut real = nominal();
        for i in 0..3 {
            real.robot.link_mm[i] += 0.2 * (rng.random::<f64>() - 0.5);
            real.robot.rail_radius_mm[i] += 0.4 * (rng.random::<f64>() - 0.5);
            real.endstop_mm[i] += 2.0 * (rng.random::<f64>() - 0.5);
        }
        let mut h = vec![0.0; cal.points.len()];
        assert!(cal.readings(&real, &mut h));
        for v in &mut h {
            *v += 0.005 * (rng.random::<f64>() - 0.5);
        }
        let mut scratch = vec![0.0; h.len()];
        let chord = cal.fit(&h, &mut scratch);
        let lm = cal.fit_levenberg_marquardt(&h);
        assert!(chord.converged && lm.converged);
        // the chord's fixed point (J₀ᵀr = 0) differs from the exact one
        // (J(θ)ᵀr = 0) by the change of J over θ times the residual, along
        // the flat rod/radius valley of full9 (condition ~10³): with endstops
        // off by up to 1 mm, the robot then goes to within 0.21 µm of where
        // the exact fit sends it (measured, worst of these 20 robots), a
        // seventh of the probe noise σ = 1.4 µm used here
        let (a, b) = (cal.believed(&chord.theta), cal.believed(&lm.theta));
        for t in workspace() {
            let (ea, eb) = (real.error(&a, t).unwrap(), real.error(&b, t).unwrap());
            for k in 0..3 {
                assert!((ea[k] - eb[k]).abs() < 5e-4, "{ea:?} vs {eb:?}");
            }
        }
        // and leaves the same probe residual, to 10⁻⁴ of itself
        let rms = lm.residual_rms_mm;
        assert!(
            (chord.residual_rms_mm - rms).abs() < 1e-4 * rms,
            "{chord:?} {lm:?}"
        );
    }
}

#[test]
fn probe_noise_scatters_the_parameters_as_the_linear_theory_says() {
    let sigma = 0.005;
    let cal = calibration(Method::Standard6);
    let (n, p) = (cal.points.len(), cal.params.len());
    let covariance = cal.covariance(sigma);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let robots = 4000;
    let mut sum = vec![0.0; p];
    let mut sum2 = vec![0.0; p];
    let mut ss = 0.0;
    let mut h0 = vec![0.0; n];
    assert!(cal.readings(&nominal(), &mut h0));
    let mut scratch = vec![0.0; n];
    let normal = rand_distr::Normal::new(0.0, sigma).unwrap();
    for _ in 0..robots {
        let h: Vec<f64> = h0.iter().map(|v| v + rng.sample(normal)).collect();
        let fit = cal.fit(&h, &mut scratch);
        assert!(fit.converged);
        for c in 0..p {
            sum[c] += fit.theta[c];
            sum2[c] += fit.theta[c] * fit.theta[c];
        }
        ss += fit.residual_rms_mm.powi(2);
    }
    for c in 0..p {
        let mean = sum[c] / robots as f64;
        let var = sum2[c] / robots as f64 - mean * mean;
        let expected = covariance[(c, c)];
        // the sample variance of 4000 draws is within ±7 % (3σ: 3·sqrt(2/4000))
        assert!(
            (var / expected - 1.0).abs() < 0.07,
            "{:?}: {var} vs {expected}",
            cal.params[c]
        );
    }
    let rms = (ss / robots as f64).sqrt();
    let expected = sigma * ((n - p) as f64 / n as f64).sqrt();
    assert!((rms / expected - 1.0).abs() < 0.03, "{rms} vs {expected}");
}

#[test]
fn bad_setups_are_refused() {
    use super::fit::CalibrationError;
    let few = Pattern::Points(vec![[0.0, 0.0], [10.0, 0.0]]);
    let e = Calibration::new(Method::Standard6, nominal(), &few, 80.0, BED_Z_MM).unwrap_err();
    assert_eq!(
        e,
        CalibrationError::TooFewPoints {
            points: 2,
            params: 6
        }
    );
    let far = Pattern::Points(vec![[500.0, 0.0]; 6]);
    let e = Calibration::new(Method::Standard6, nominal(), &far, 80.0, BED_Z_MM).unwrap_err();
    assert!(matches!(e, CalibrationError::Unreachable { .. }), "{e}");
    // six points on a line cannot tell the tower angles from the radius
    let line = Pattern::Points((0..6).map(|i| [0.0, 10.0 * i as f64]).collect());
    let e = Calibration::new(Method::Standard6, nominal(), &line, 80.0, BED_Z_MM).unwrap_err();
    assert!(matches!(e, CalibrationError::Singular { .. }), "{e}");
    assert_eq!(Method::Full9.parameters().len(), 9);
    assert!(Method::Tilt8.parameters().contains(&Fitted::TiltY));
}

/// The cost of one robot's probing and fit: `cargo test --release --lib
/// fit_cost -- --ignored --nocapture`.
#[test]
#[ignore]
fn fit_cost() {
    let cal = calibration(Method::Standard6);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let robots: Vec<Machine> = (0..20_000)
        .map(|_| {
            let mut real = nominal();
            for i in 0..3 {
                real.robot.link_mm[i] += 0.2 * (rng.random::<f64>() - 0.5);
                real.robot.rail_radius_mm[i] += 0.4 * (rng.random::<f64>() - 0.5);
            }
            real
        })
        .collect();
    let mut h = vec![0.0; cal.points.len()];
    let mut scratch = vec![0.0; h.len()];
    let start = std::time::Instant::now();
    let mut iterations = 0;
    for real in &robots {
        cal.readings(real, &mut h);
        let fit = cal.fit(&h, &mut scratch);
        iterations += fit.iterations;
    }
    let each = start.elapsed().as_secs_f64() / robots.len() as f64;
    eprintln!(
        "probe + fit: {:.2} µs per robot, {:.1} chord iterations",
        each * 1e6,
        iterations as f64 / robots.len() as f64
    );
    // the Monte Carlo's form: closed-form readings, the fixed-size fit
    let fast = super::fast::FastFit::new(&cal).unwrap();
    let spheres: Vec<super::fast::Spheres> = robots.iter().map(super::fast::Spheres::of).collect();
    let start = std::time::Instant::now();
    let mut iterations = 0;
    for real in &spheres {
        fast.read(real, &[], &mut h);
        let fit = fast.fit(&h);
        let belief = fast.believed(&fit.theta);
        iterations += fit.iterations + usize::from(belief.link_mm[0] < 0.0);
    }
    let each = start.elapsed().as_secs_f64() / robots.len() as f64;
    eprintln!(
        "fast probe + fit + belief: {:.2} µs per robot, {:.1} chord iterations",
        each * 1e6,
        iterations as f64 / robots.len() as f64
    );
}
