//! The least-squares fit of the firmware's parameters to probe readings.
//!
//! The model: a machine whose firmware parameters differ from nominal by θ
//! reads ĥ_k(θ) at probe point k when commanded with the nominal geometry
//! ([`probe::reading`]). The fit finds θ̂ = argmin Σ (h_k − ĥ_k(θ))².
//!
//! Columns are scaled to millimetres at the probe radius (angles and slopes
//! times the probe radius), so the condition number compares like with
//! like. The Jacobian J at θ = 0 is the same for every robot of a study, so
//! [`Calibration::fit`] iterates the chord (simplified Gauss–Newton) step
//! θ ← θ + (JᵀJ)⁻¹Jᵀ(h − ĥ(θ)) with that one J: no factorisation per robot.
//! It converges to the least-squares solution (its fixed point is where Jᵀr
//! = 0 with the nominal J, which differs from the exact normal equations by
//! the change of J over θ times the residual: below 1e-8 mm here).
//! [`Calibration::fit_levenberg_marquardt`], with a fresh Jacobian every
//! step, is the reference the tests hold it to.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use super::probe::{self, Pattern};
use super::{Fitted, Machine, Method};

/// Why a calibration cannot be set up for a study.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum CalibrationError {
    #[error(
        "{points} probe points cannot fit the {params} parameters of the method (at least {params} are needed)"
    )]
    TooFewPoints { points: usize, params: usize },
    #[error("probe point [{x}, {y}] mm is outside the reachable workspace of the nominal robot")]
    Unreachable { x: f64, y: f64 },
    #[error(
        "the probe points cannot tell the parameters apart (the fit is singular; condition number {condition:.3e})"
    )]
    Singular { condition: f64 },
}

/// Central-difference step of the Jacobian, in scaled units (mm).
const JACOBIAN_STEP_MM: f64 = 1e-4;
/// The fit has converged when no scaled parameter moves by more than this.
const CONVERGED_MM: f64 = 1e-10;
/// Chord or Levenberg–Marquardt iterations at the most.
const MAX_ITERATIONS: usize = 50;
/// Condition numbers above this make the fit meaningless: probe noise
/// would reach the parameters amplified 10⁵ times (the methods' own are
/// 2 to 500 with the built-in patterns).
const SINGULAR_CONDITION: f64 = 1e5;

/// Parameters a method fits at the most.
pub const MAX_FITTED: usize = 9;

/// A fitted calibration of one robot (no allocation: the Monte Carlo loop
/// fits one per robot).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitResult {
    /// Fitted parameter changes, in the units of [`Fitted`] (mm, rad, slope);
    /// the first `params.len()` entries are used.
    pub theta: [f64; MAX_FITTED],
    /// Root mean square of the probe residuals after the fit, mm.
    pub residual_rms_mm: f64,
    pub converged: bool,
    pub iterations: usize,
}

/// Everything about a study's calibration that is the same for every robot.
#[derive(Clone, Debug)]
pub struct Calibration {
    pub params: Vec<Fitted>,
    pub points: Vec<[f64; 2]>,
    pub bed_z_mm: f64,
    pub nominal: Machine,
    /// Column scale of each parameter: scaled = θ · scale (mm).
    scales: Vec<f64>,
    /// The scaled nominal Jacobian, points × parameters.
    jacobian: DMatrix<f64>,
    /// (JᵀJ)⁻¹Jᵀ of the scaled Jacobian, parameters × points.
    pseudo_inverse: DMatrix<f64>,
    /// Condition number of the scaled Jacobian.
    pub condition: f64,
}

impl Calibration {
    /// Sets up `method` with probe `pattern` at `probe_radius_mm` on the bed
    /// plane `bed_z_mm` of the nominal machine. The radius also scales the
    /// angle columns; for explicit points it should be theirs (see
    /// `CalibrationSettings::probe_radius`).
    pub fn new(
        method: Method,
        nominal: Machine,
        pattern: &Pattern,
        probe_radius_mm: f64,
        bed_z_mm: f64,
    ) -> Result<Calibration, CalibrationError> {
        let params = method.parameters();
        debug_assert!(params.len() <= MAX_FITTED);
        let points = pattern.points(nominal.robot.rail_angle_rad, probe_radius_mm);
        if points.len() < params.len() {
            return Err(CalibrationError::TooFewPoints {
                points: points.len(),
                params: params.len(),
            });
        }
        for p in &points {
            if probe::reading(&nominal, &nominal, bed_z_mm, *p).is_none() {
                return Err(CalibrationError::Unreachable { x: p[0], y: p[1] });
            }
        }
        // points all at the centre have no radius: unscaled (their angle
        // columns are 0, and the fit singular)
        let radius_mm = if probe_radius_mm > 0.0 {
            probe_radius_mm
        } else {
            1.0
        };
        let scales: Vec<f64> = params
            .iter()
            .map(|p| match p {
                Fitted::TowerAngle(_) | Fitted::TiltX | Fitted::TiltY => radius_mm,
                _ => 1.0,
            })
            .collect();
        let mut cal = Calibration {
            params,
            points,
            bed_z_mm,
            nominal,
            scales,
            jacobian: DMatrix::zeros(0, 0),
            pseudo_inverse: DMatrix::zeros(0, 0),
            condition: 1.0,
        };
        let zero = vec![0.0; cal.params.len()];
        let jacobian = cal
            .jacobian_at(&zero)
            .ok_or(CalibrationError::Unreachable { x: 0.0, y: 0.0 })?;
        let svd = jacobian.clone().svd(false, false);
        let (max, min) = (svd.singular_values.max(), svd.singular_values.min());
        cal.condition = if min > 0.0 { max / min } else { f64::INFINITY };
        if cal.params.is_empty() {
            cal.condition = 1.0;
        } else if cal.condition.is_nan() || cal.condition >= SINGULAR_CONDITION {
            return Err(CalibrationError::Singular {
                condition: cal.condition,
            });
        }
        let normal = jacobian.transpose() * &jacobian;
        let inverse = normal.try_inverse().ok_or(CalibrationError::Singular {
            condition: cal.condition,
        })?;
        cal.pseudo_inverse = inverse * jacobian.transpose();
        cal.jacobian = jacobian;
        Ok(cal)
    }

    /// Column scale of each parameter: scaled = θ · scale (mm).
    pub fn scales(&self) -> &[f64] {
        &self.scales
    }

    /// The scaled nominal Jacobian, points × parameters (mm per scaled mm).
    pub fn scaled_jacobian(&self) -> &DMatrix<f64> {
        &self.jacobian
    }

    /// (JᵀJ)⁻¹Jᵀ of the scaled Jacobian, parameters × points.
    pub fn scaled_pseudo_inverse(&self) -> &DMatrix<f64> {
        &self.pseudo_inverse
    }

    /// The machine the firmware believes in after fitting `theta`.
    pub fn believed(&self, theta: &[f64]) -> Machine {
        self.nominal.adjusted(&self.params, theta)
    }

    /// What the firmware reads at every probe point of `real`, without
    /// noise, into `out` (mm above the bed plane's origin). `false` where a
    /// point cannot be reached.
    pub fn readings(&self, real: &Machine, out: &mut [f64]) -> bool {
        for (h, p) in out.iter_mut().zip(&self.points) {
            match probe::reading(real, &self.nominal, self.bed_z_mm, *p) {
                Some(v) => *h = v,
                None => return false,
            }
        }
        true
    }

    /// The readings the model predicts for parameter changes `theta`.
    fn predicted(&self, theta: &[f64], out: &mut [f64]) -> bool {
        self.readings(&self.believed(theta), out)
    }

    /// The scaled Jacobian of the predicted readings at `theta`.
    fn jacobian_at(&self, theta: &[f64]) -> Option<DMatrix<f64>> {
        let (n, p) = (self.points.len(), self.params.len());
        let mut j = DMatrix::zeros(n, p);
        let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
        let mut t = theta.to_vec();
        for c in 0..p {
            let step = JACOBIAN_STEP_MM / self.scales[c];
            t[c] = theta[c] + step;
            let ok_plus = self.predicted(&t, &mut plus);
            t[c] = theta[c] - step;
            let ok_minus = self.predicted(&t, &mut minus);
            t[c] = theta[c];
            if !(ok_plus && ok_minus) {
                return None;
            }
            for r in 0..n {
                j[(r, c)] = (plus[r] - minus[r]) / (2.0 * JACOBIAN_STEP_MM);
            }
        }
        Some(j)
    }

    /// Fits `readings` by chord iterations on the nominal Jacobian.
    /// `scratch` holds one value per probe point.
    pub fn fit(&self, readings: &[f64], scratch: &mut [f64]) -> FitResult {
        let p = self.params.len();
        let mut theta = [0.0; MAX_FITTED];
        let mut result = FitResult {
            theta,
            residual_rms_mm: f64::NAN,
            converged: false,
            iterations: 0,
        };
        for iteration in 1..=MAX_ITERATIONS {
            result.iterations = iteration;
            if !self.predicted(&theta[..p], scratch) {
                return result;
            }
            for (s, h) in scratch.iter_mut().zip(readings) {
                *s = h - *s;
            }
            let mut largest: f64 = 0.0;
            for (c, t) in theta[..p].iter_mut().enumerate() {
                let step: f64 = (0..readings.len())
                    .map(|r| self.pseudo_inverse[(c, r)] * scratch[r])
                    .sum();
                largest = largest.max(step.abs());
                *t += step / self.scales[c];
            }
            if !largest.is_finite() {
                return result;
            }
            if largest < CONVERGED_MM {
                result.converged = true;
                break;
            }
        }
        result.residual_rms_mm = self.residual_rms(readings, &theta[..p], scratch);
        result.theta = theta;
        result
    }

    /// The reference fit: Levenberg–Marquardt with a fresh Jacobian at every
    /// step.
    pub fn fit_levenberg_marquardt(&self, readings: &[f64]) -> FitResult {
        let (n, p) = (self.points.len(), self.params.len());
        let mut theta = vec![0.0; p];
        let mut scratch = vec![0.0; n];
        let mut lambda = 1e-3;
        let mut result = FitResult {
            theta: [0.0; MAX_FITTED],
            residual_rms_mm: f64::NAN,
            converged: false,
            iterations: 0,
        };
        let mut cost = self.residual_rms(readings, &theta, &mut scratch);
        for iteration in 1..=MAX_ITERATIONS {
            result.iterations = iteration;
            let Some(j) = self.jacobian_at(&theta) else {
                return result;
            };
            self.predicted(&theta, &mut scratch);
            let r = DVector::from_iterator(n, readings.iter().zip(&scratch).map(|(h, s)| h - s));
            let jtj = j.transpose() * &j;
            let jtr = j.transpose() * r;
            let mut accepted = false;
            for _ in 0..20 {
                let mut damped = jtj.clone();
                for d in 0..p {
                    damped[(d, d)] *= 1.0 + lambda;
                }
                let Some(step) = damped.lu().solve(&jtr) else {
                    lambda *= 10.0;
                    continue;
                };
                let trial: Vec<f64> = (0..p)
                    .map(|c| theta[c] + step[c] / self.scales[c])
                    .collect();
                let trial_cost = self.residual_rms(readings, &trial, &mut scratch);
                if trial_cost <= cost {
                    theta = trial;
                    cost = trial_cost;
                    lambda = (lambda * 0.1).max(1e-12);
                    accepted = true;
                    if step.amax() < CONVERGED_MM {
                        result.converged = true;
                    }
                    break;
                }
                lambda *= 10.0;
            }
            if result.converged || !accepted {
                result.converged |= !accepted && cost.is_finite();
                break;
            }
        }
        result.residual_rms_mm = cost;
        result.theta[..p].copy_from_slice(&theta);
        result
    }

    fn residual_rms(&self, readings: &[f64], theta: &[f64], scratch: &mut [f64]) -> f64 {
        if !self.predicted(theta, scratch) {
            return f64::NAN;
        }
        let ss: f64 = readings
            .iter()
            .zip(scratch.iter())
            .map(|(h, s)| (h - s) * (h - s))
            .sum();
        (ss / readings.len() as f64).sqrt()
    }

    /// σ²(JᵀJ)⁻¹ in the parameters' own units: the covariance of the fitted
    /// parameters under probe noise of standard deviation `sigma_mm`.
    pub fn covariance(&self, sigma_mm: f64) -> DMatrix<f64> {
        let jtj = self.jacobian.transpose() * &self.jacobian;
        let p = self.params.len();
        let inverse = jtj.try_inverse().unwrap_or_else(|| DMatrix::zeros(p, p));
        DMatrix::from_fn(p, p, |a, b| {
            sigma_mm * sigma_mm * inverse[(a, b)] / (self.scales[a] * self.scales[b])
        })
    }
}
