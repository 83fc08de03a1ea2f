//! What a calibrated study compiles to beyond its sources: the table's
//! rows, the fit, and the role of every source in a robot.

use crate::calibration::fast::FastFit;
use crate::calibration::{Fitted, Method};
use crate::mc::sources::Source;
use crate::study::{Param, Response, Study};

/// Output rows per side (calibrated, uncalibrated) of a robot:
/// `Response::index()` order, `ed` last.
pub(crate) const SIDE: usize = Response::ALL.len();

/// The rows a calibrated study's table keeps per configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rows {
    /// The study's responses (`ed` last).
    pub responses: usize,
    /// The method's fitted parameters.
    pub params: usize,
}

impl Rows {
    /// The rows of `study`; `None` when it is not calibrated.
    pub fn of(study: &Study) -> Option<Rows> {
        let c = study.calibrated()?;
        Some(Rows {
            responses: study.responses().len(),
            params: c.method.parameters().len(),
        })
    }

    /// Response `r` calibrated (the rows every report reads as responses).
    pub fn calibrated(self, r: usize) -> usize {
        r
    }

    /// Response `r` of the same robots, uncalibrated.
    pub fn uncalibrated(self, r: usize) -> usize {
        self.responses + r
    }

    /// The probe residual RMS after the fit, µm, one per converged robot.
    pub fn residual(self) -> usize {
        2 * self.responses
    }

    /// The fit's chord steps, one per robot (converged or not).
    pub fn iterations(self) -> usize {
        2 * self.responses + 1
    }

    /// Fitted − true of fitted parameter `k`, µm or arcsec, one per
    /// converged robot.
    pub fn parameter(self, k: usize) -> usize {
        2 * self.responses + 2 + k
    }

    /// Rows per configuration.
    pub fn count(self) -> usize {
        2 * self.responses + 2 + self.params
    }
}

/// How a source enters a calibrated trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    /// Drawn once per robot: geometry, endstops, tower angles, bed tilt.
    Robot,
    /// A reading error, drawn per target (and per probe point for the
    /// carriages): the encoders.
    Reading,
    /// The probe's noise, drawn per probe point.
    Probe,
}

impl Role {
    fn of(source: &Source) -> Role {
        match source.param {
            Param::SliderEncoder(_) | Param::WristEncoder(_) => Role::Reading,
            Param::ProbeNoise => Role::Probe,
            _ => Role::Robot,
        }
    }
}

/// What a plan holds of a calibrated study beyond the sources.
#[derive(Clone, Debug)]
pub struct CalibratedPlan {
    pub rows: Rows,
    pub method: Method,
    pub params: Vec<Fitted>,
    /// The fit (`None` only for a study validation refuses: then no robot
    /// calibrates, and every trial is counted infeasible).
    pub fit: Option<FastFit>,
    /// Added to every probe reading, mm.
    pub bias_mm: f64,
    /// The role of each of the plan's sources.
    pub(crate) roles: Vec<Role>,
    /// The plan's sources that are reading errors (the encoders).
    pub(crate) reading: Vec<usize>,
    /// Whether any carriage (slider) reading error exists.
    pub(crate) carriage_errors: bool,
    /// The table's response rows (calibrated, then uncalibrated) as rows
    /// of the robot's outputs (`side · SIDE + Response::index()`).
    pub(crate) out_rows: Vec<usize>,
}

impl CalibratedPlan {
    /// The calibration of `study` (calibrated) with the plan's `sources`.
    pub fn new(study: &Study, sources: &[Source]) -> Option<CalibratedPlan> {
        let settings = study.calibrated()?;
        let rows = Rows::of(study)?;
        let fit = study
            .calibration_setup()
            .and_then(Result::ok)
            .and_then(|cal| FastFit::new(&cal));
        let roles: Vec<Role> = sources.iter().map(Role::of).collect();
        let reading: Vec<usize> = (0..sources.len())
            .filter(|&s| roles[s] == Role::Reading)
            .collect();
        let carriage_errors = sources
            .iter()
            .any(|s| matches!(s.param, Param::SliderEncoder(_)));
        let responses = study.responses();
        let out_rows = (0..2)
            .flat_map(|side| responses.iter().map(move |r| side * SIDE + r.index()))
            .collect();
        Some(CalibratedPlan {
            rows,
            method: settings.method,
            params: settings.method.parameters(),
            fit,
            bias_mm: settings.bias_mm(),
            roles,
            reading,
            carriage_errors,
            out_rows,
        })
    }
}
