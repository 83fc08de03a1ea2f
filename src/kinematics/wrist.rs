//! Agile-eye spherical wrist (thesis 3.2).
//!
//! Inverse (eq. 3.7): θ1 = atan(cos α · tan β), θ2 = α.
//! Forward (eq. 3.8): α = θ2, β = atan(tan θ1 / cos θ2).
//! α is the roll (about x), β the pitch (about y), both in radians. The
//! forward map inverts the inverse map exactly: tan θ1 / cos θ2 =
//! cos α tan β / cos α = tan β.

/// Motor angles (θ1, θ2) for roll α and pitch β.
pub fn inverse(alpha: f64, beta: f64) -> (f64, f64) {
    ((alpha.cos() * beta.tan()).atan(), alpha)
}

/// Roll and pitch (α, β) for motor angles (θ1, θ2).
pub fn forward(theta1: f64, theta2: f64) -> (f64, f64) {
    (theta2, (theta1.tan() / theta2.cos()).atan())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_over_the_tilt_range() {
        let range = 60f64.to_radians();
        let mut worst: f64 = 0.0;
        for i in 0..=60 {
            for j in 0..=60 {
                let alpha = -range + 2.0 * range * i as f64 / 60.0;
                let beta = -range + 2.0 * range * j as f64 / 60.0;
                let (t1, t2) = inverse(alpha, beta);
                let (a, b) = forward(t1, t2);
                worst = worst.max((a - alpha).abs()).max((b - beta).abs());
            }
        }
        assert!(worst < 1e-14, "{worst}");
    }

    #[test]
    fn encoder_error_on_theta2_is_a_pure_roll_error_at_zero_pitch() {
        let (t1, t2) = inverse(0.2, 0.0);
        let (a, b) = forward(t1, t2 + 1e-5);
        assert!((a - 0.2 - 1e-5).abs() < 1e-15);
        assert!(b.abs() < 1e-15);
        // and on θ1 at zero roll a pure pitch error of the same size
        let (t1, t2) = inverse(0.0, 0.3);
        let (a, b) = forward(t1 + 1e-5, t2);
        assert_eq!(a, 0.0);
        assert!((b - 0.3 - 1e-5).abs() < 1e-12);
    }
}
