//! Platform tilt and wrist shift from a position error (thesis 3.3).
//!
//! With e = p' − p the position error and p'_z the perturbed height, the
//! thesis defines pitch β = atan(e_x / p'_z) (eq. 3.9) and roll
//! α = atan(e_y / p'_z) (eq. 3.10). Both say the platform normal is
//! parallel to n = (e_x, e_y, p'_z) / N with N = |(e_x, e_y, p'_z)|: then
//! n_x/n_z = tan β and n_y/n_z = tan α.
//!
//! Shift. The transcribed eq. 3.11, h'·sqrt(cos²α + cos²β), equals √2·h at
//! zero error, so it cannot be an error quantity (it is the length of a
//! vector, not a displacement). What the section describes is how far the
//! wrist centre moves because the platform tilts and h is off: the wrist
//! centre sits at h'·n from the platform instead of h·ẑ, so
//!
//!   shift = |h'·n − h·ẑ| = sqrt((h' − h)² + 2·h·h'·(1 − n_z))
//!
//! with 1 − n_z = (e_x² + e_y²) / (N (N + p'_z)) written without
//! cancellation. For small tilts shift ≈ sqrt((h' − h)² + h²(α² + β²)).

use super::{ARCSEC_PER_RAD, UM_PER_MM};

/// The seven platform responses: ex, ey, ez, et, shift in µm; roll, pitch in arcsec.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlatformErrors {
    pub ex_um: f64,
    pub ey_um: f64,
    pub ez_um: f64,
    pub et_um: f64,
    pub roll_arcsec: f64,
    pub pitch_arcsec: f64,
    pub shift_um: f64,
}

/// Errors of the platform that should be at `target` and is at `actual`,
/// with nominal and as-built wrist offsets (mm).
pub fn platform_errors(
    target: [f64; 3],
    actual: [f64; 3],
    h_mm: f64,
    h_real_mm: f64,
) -> PlatformErrors {
    let e = [
        actual[0] - target[0],
        actual[1] - target[1],
        actual[2] - target[2],
    ];
    let pz = actual[2];
    let et = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    let lateral2 = e[0] * e[0] + e[1] * e[1];
    let norm = (lateral2 + pz * pz).sqrt();
    let one_minus_nz = lateral2 / (norm * (norm + pz));
    let dh = h_real_mm - h_mm;
    let shift = (dh * dh + 2.0 * h_mm * h_real_mm * one_minus_nz).sqrt();
    PlatformErrors {
        ex_um: e[0] * UM_PER_MM,
        ey_um: e[1] * UM_PER_MM,
        ez_um: e[2] * UM_PER_MM,
        et_um: et * UM_PER_MM,
        roll_arcsec: (e[1] / pz).atan() * ARCSEC_PER_RAD,
        pitch_arcsec: (e[0] / pz).atan() * ARCSEC_PER_RAD,
        shift_um: shift * UM_PER_MM,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_error_gives_zero_everywhere() {
        let p = [10.0, 20.0, 300.0];
        let e = platform_errors(p, p, 50.0, 50.0);
        assert_eq!(e.et_um, 0.0);
        assert_eq!(e.shift_um, 0.0);
        assert_eq!(e.roll_arcsec, 0.0);
    }

    #[test]
    fn tilt_follows_thesis_3_9_and_3_10() {
        let p = [0.0, 0.0, 250.0];
        let a = [0.01, -0.02, 250.005];
        let e = platform_errors(p, a, 50.0, 50.0);
        let beta = (0.01f64 / 250.005).atan() * ARCSEC_PER_RAD;
        let alpha = (-0.02f64 / 250.005).atan() * ARCSEC_PER_RAD;
        assert!((e.pitch_arcsec - beta).abs() < 1e-9);
        assert!((e.roll_arcsec - alpha).abs() < 1e-9);
        assert!((e.ez_um - 5.0).abs() < 1e-6);
    }

    #[test]
    fn shift_is_the_wrist_centre_displacement() {
        // direct vector form |h'·n − h·ẑ| against the cancellation-free form
        let p = [0.0, 0.0, 250.0];
        let a = [0.3, -0.4, 250.1];
        let (h, h2) = (50.0, 50.07);
        let e = platform_errors(p, a, h, h2);
        let v: [f64; 3] = [0.3, -0.4, 250.1];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let d = [h2 * v[0] / n, h2 * v[1] / n, h2 * v[2] / n - h];
        let direct = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() * UM_PER_MM;
        assert!(
            (e.shift_um - direct).abs() < 1e-6 * direct,
            "{} {}",
            e.shift_um,
            direct
        );
        // no tilt: shift is the offset error alone
        let e = platform_errors(p, [0.0, 0.0, 250.2], h, h2);
        assert!((e.shift_um - 70.0).abs() < 1e-9);
        // small tilt, exact offset: shift ≈ h·tilt
        let e = platform_errors(p, [0.01, 0.0, 250.0], h, h);
        let theta = (0.01f64 / 250.0).atan();
        let chord = 2.0 * h * (theta / 2.0).sin() * UM_PER_MM; // |h·n − h·ẑ| for a tilt θ
        assert!(
            (e.shift_um - chord).abs() < 1e-12 * chord,
            "{} {chord}",
            e.shift_um
        );
    }
}
