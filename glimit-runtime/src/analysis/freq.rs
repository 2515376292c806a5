//! Frequency response of the closed loop: transmissibility from base acceleration to the
//! platform's inertial acceleration, and the response to the direct force f_d, on a
//! logarithmic grid.

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix};

use crate::analysis::control::ClosedLoop;

/// The frequency response at one frequency.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// f (Hz).
    pub hz: f64,
    /// |T_ii|, base acceleration axis i to platform acceleration axis i (x, y, z).
    pub axes: [f64; 3],
    /// The largest singular value of the 3x3 transmissibility T (base to platform
    /// translational acceleration).
    pub max_sv: f64,
    /// The largest singular value of f_d (N) to platform translational acceleration
    /// (m/s^2 per N).
    pub direct_max_sv: f64,
}

/// `n_per_decade` logarithmically spaced frequencies from `lo` to `hi` Hz (both included).
pub fn log_grid(lo: f64, hi: f64, n_per_decade: usize) -> Vec<f64> {
    let decades = libm::log10(hi / lo);
    let n = (decades * n_per_decade as f64).round() as usize;
    (0..=n)
        .map(|k| lo * libm::pow(10.0, decades * k as f64 / n as f64))
        .collect()
}

/// `C (j w I - A)^-1 B + D` for the inertial-acceleration outputs (6 x 6).
pub fn response(cl: &ClosedLoop, hz: f64) -> Option<DMatrix<Complex<f64>>> {
    let n = cl.a.nrows();
    let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
    let mut m = cl.a.map(|x| Complex::new(-x, 0.0));
    for i in 0..n {
        m[(i, i)] += jw;
    }
    let b = cl.b.map(|x| Complex::new(x, 0.0));
    let x = m.lu().solve(&b)?;
    let c = cl.c_accel.map(|x| Complex::new(x, 0.0));
    Some(c * x + cl.d_accel.map(|x| Complex::new(x, 0.0)))
}

fn max_sv(m: DMatrix<Complex<f64>>) -> f64 {
    m.singular_values().iter().fold(0.0, |a, s| a.max(*s))
}

/// The transmissibility on a grid of frequencies. Frequencies where `j w I - A` is singular
/// (a pole on the imaginary axis) are skipped.
pub fn transmissibility(cl: &ClosedLoop, grid: &[f64]) -> Vec<Point> {
    grid.iter()
        .filter_map(|&hz| {
            let g = response(cl, hz)?;
            let t = g.view((0, 0), (3, 3)).into_owned();
            let d = g.view((0, 3), (3, 3)).into_owned();
            Some(Point {
                hz,
                axes: [t[(0, 0)].norm(), t[(1, 1)].norm(), t[(2, 2)].norm()],
                max_sv: max_sv(t),
                direct_max_sv: max_sv(d),
            })
        })
        .collect()
}

/// g-LIMIT's design goal (Calhoun & Hampton, AIAA 2002-5020): base acceleration passed
/// through below 0.01 Hz, then attenuated at 20 dB/decade to three orders of magnitude
/// (-60 dB) at 10 Hz. Returns the allowed |T| at `hz`.
pub fn goal(hz: f64) -> f64 {
    if hz <= 0.01 {
        1.0
    } else if hz >= 10.0 {
        1e-3
    } else {
        0.01 / hz
    }
}

/// In dB.
pub fn db(x: f64) -> f64 {
    20.0 * libm::log10(x)
}
