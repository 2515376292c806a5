//! The one implementation of the azimuth trigonometry.
//!
//! The derive macro, the reference evaluator, the truth model and the CLI all take the
//! module rotation C_m of eq. (24) from here, so the same spec gives bit-identical numbers
//! at compile time, at run time, on the host and on the target. Everything goes through
//! the `libm` crate, never the platform's own `sin`/`cos`.
//!
//! Angles in degrees are first reduced exactly (a multiple of 90 degrees is taken out
//! with exact arithmetic), so the azimuths engineers write, 0, 90, 180, 270 degrees, give
//! exact zeros and ones, and 30 and 330 degrees give values of identical magnitude.

/// `(sin, cos)` of an angle given in degrees, with exact quadrant reduction.
///
/// `sincos_deg(90.0) == (1.0, 0.0)` exactly; `sincos_deg(210.0).0 == -0.5` to the last bit of
/// `libm::sin(pi/6)`.
pub fn sincos_deg(degrees: f64) -> (f64, f64) {
    // Reduce to [0, 360): fmod is exact in floating point.
    let mut d = libm::fmod(degrees, 360.0);
    if d < 0.0 {
        d += 360.0;
    }
    // Nearest quadrant q, remainder r in [-45, 45]; d - 90 q is exact for |d| < 2^44.
    let q = libm::round(d / 90.0);
    let r = d - 90.0 * q;
    let (s, c) = sincos_small(r.to_radians());
    match (q as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `(sin, cos)` of an angle given in radians.
pub fn sincos_rad(radians: f64) -> (f64, f64) {
    (libm::sin(radians), libm::cos(radians))
}

/// sin of an angle in degrees, as [`sincos_deg`] (for runtime azimuths in generated code).
pub fn sin_deg(degrees: f64) -> f64 {
    sincos_deg(degrees).0
}

/// cos of an angle in degrees, as [`sincos_deg`].
pub fn cos_deg(degrees: f64) -> f64 {
    sincos_deg(degrees).1
}

/// sin of an angle in radians, as [`sincos_rad`].
pub fn sin_rad(radians: f64) -> f64 {
    sincos_rad(radians).0
}

/// cos of an angle in radians, as [`sincos_rad`].
pub fn cos_rad(radians: f64) -> f64 {
    sincos_rad(radians).1
}

fn sincos_small(radians: f64) -> (f64, f64) {
    // sin(-0.0) is -0.0; normalise so that reduced multiples of 90 degrees give +0.0.
    let s = libm::sin(radians);
    (if s == 0.0 { 0.0 } else { s }, libm::cos(radians))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_angles_are_exact() {
        assert_eq!(sincos_deg(0.0), (0.0, 1.0));
        assert_eq!(sincos_deg(90.0), (1.0, 0.0));
        assert_eq!(sincos_deg(180.0), (0.0, -1.0));
        assert_eq!(sincos_deg(270.0), (-1.0, 0.0));
        assert_eq!(sincos_deg(-90.0), (-1.0, 0.0));
        assert_eq!(sincos_deg(450.0), (1.0, 0.0));
    }

    #[test]
    fn symmetric_azimuths_have_equal_magnitudes() {
        let (s210, c210) = sincos_deg(210.0);
        let (s330, c330) = sincos_deg(330.0);
        assert_eq!(s210, s330);
        assert_eq!(c210, -c330);
        assert!((s210 + 0.5).abs() < 1e-16);
    }

    #[test]
    fn agrees_with_radians_elsewhere() {
        for k in -720..720 {
            let d = k as f64 * 0.7;
            let (s, c) = sincos_deg(d);
            let (sr, cr) = sincos_rad(d.to_radians());
            assert!((s - sr).abs() < 1e-14 && (c - cr).abs() < 1e-14, "{d}");
        }
    }
}
