//! The dynamics the rigid-body model leaves out, as an input multiplicative uncertainty on
//! every actuator channel.
//!
//! The model of the TM is a rigid platform with ideal sensors and actuators; above some
//! frequency the real plant is not: structural modes of the platform and its payload, the
//! actuators' current loops and the sensors' own bandwidth. Each applied force is taken to
//! be `u_in,i = (1 + w(s) delta_i(s)) u_out,i` with `|delta_i(j w)| <= 1` (any stable,
//! complex, one per channel), and the weight
//!
//! `w(s) = (tau s + r_0) / ((tau / r_inf) s + 1)`,
//!
//! a relative uncertainty `r_0` at low frequency that reaches 100 % at `f_100` and
//! [`HIGH_FREQUENCY_LEVEL`] (200 %) far above it (`tau` fixed by `|w(j 2 pi f_100)| = 1`).
//!
//! With the loop broken at the applied forces, `delta` sees
//! `M(s) = k_x (s I - A_cl)^-1 B_u` (the input complementary sensitivity, with its sign),
//! and the loop stays stable for every such `delta` when `mu(w M) < 1` at every frequency
//! (the small-gain theorem, structured). This module bounds mu from above by the Perron
//! root of the moduli, `mu(w M) <= rho(|w M|)`: for a diagonal `delta` with
//! `|delta_i| <= 1`, `rho(M delta) <= rho(|M| |delta|) <= rho(|M|)` (Perron-Frobenius), so
//! the test is sufficient.

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix};

use crate::analysis::control::ClosedLoop;
use crate::analysis::freq::{Hessenberg, log_grid};

/// The weight's level far above `f_100`: 200 %.
pub const HIGH_FREQUENCY_LEVEL: f64 = 2.0;

/// The default low-frequency level: 10 %.
pub const DEFAULT_LEVEL: f64 = 0.1;

/// The default frequency where the weight reaches 100 % (Hz).
///
/// 100 Hz: a g-LIMIT-sized platform (tens of kg on a light frame) has its first structural
/// modes at one to a few hundred Hz; the voice-coil actuators' current loops close at one to
/// a few kHz (the sampled loop's assumed 1 kHz lag: 6 degrees of phase at 100 Hz, a tenth of
/// the weight's 100 %), and the position sensors' and accelerometers' bandwidths are a few
/// hundred Hz. The rigid-body model is taken as valid to within 10 % up to about 10 Hz
/// (the goal band's top) and as saying nothing above 100 Hz.
pub const DEFAULT_HZ: f64 = 100.0;

/// The lowest `f_100` a spec may declare (Hz; the bound the spec reader puts on
/// `design.unmodelled_hz`): the goal band's bottom (a model wrong by 100 % there is no model).
pub const MIN_HZ: f64 = 0.01;

/// The unmodelled-dynamics weight `w(s)` (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unmodelled {
    /// `r_0`: the relative uncertainty at low frequency, in `[0, 1)`.
    pub level: f64,
    /// `f_100` (Hz): where the weight reaches 100 %.
    pub hz: f64,
}

impl Default for Unmodelled {
    /// 10 % at low frequency, 100 % at 100 Hz ([`DEFAULT_LEVEL`], [`DEFAULT_HZ`]).
    fn default() -> Self {
        Unmodelled {
            level: DEFAULT_LEVEL,
            hz: DEFAULT_HZ,
        }
    }
}

impl Unmodelled {
    /// `tau` (s) of the weight: `|w(j 2 pi f_100)| = 1`.
    pub(crate) fn tau(&self) -> f64 {
        let r0 = self.level;
        let r_inf = HIGH_FREQUENCY_LEVEL;
        libm::sqrt((1.0 - r0 * r0) / (1.0 - 1.0 / (r_inf * r_inf)))
            / (core::f64::consts::TAU * self.hz)
    }

    /// `|w(j 2 pi hz)|`.
    pub fn weight(&self, hz: f64) -> f64 {
        let tau = self.tau();
        let w = core::f64::consts::TAU * hz;
        let (a, b) = (tau * w, tau * w / HIGH_FREQUENCY_LEVEL);
        libm::sqrt((a * a + self.level * self.level) / (b * b + 1.0))
    }

    /// The frequencies the test is made at: 10 per decade from `f_100 / 1000` (where the
    /// weight is within 0.2 % of its low-frequency level) to 30 `f_100` (within 1 % of its
    /// high-frequency level).
    pub fn grid(&self) -> Vec<f64> {
        log_grid(1e-3 * self.hz, 30.0 * self.hz, 10)
    }
}

/// An upper bound on the Perron root `rho(|m|)` of the moduli of a square complex matrix
/// (itself an upper bound on mu for scalar complex blocks): the Collatz-Wielandt bound
/// `max_i (|m| v)_i / v_i`, which holds for every positive `v`, at the vector of at most
/// [`PERRON_STEPS`] power-iteration steps (stopping at 1e-6 relative change): the bound is
/// never below the root, and the steps only tighten it.
pub fn perron_root(m: &DMatrix<Complex<f64>>) -> f64 {
    let n = m.nrows();
    let abs: DMatrix<f64> = m.map(|z| z.norm());
    // Shifted by the identity so that the iteration converges for every non-negative
    // matrix (the root of |m| + I is the root of |m| plus 1).
    let shifted = &abs + DMatrix::<f64>::identity(n, n);
    let mut v = nalgebra::DVector::from_element(n, 1.0);
    let mut root = 0.0;
    for _ in 0..PERRON_STEPS {
        let w = &shifted * &v;
        let norm = w.max();
        if !(norm > 0.0 && norm.is_finite()) {
            return if norm.is_finite() { 0.0 } else { f64::INFINITY };
        }
        let next = norm - 1.0;
        v = w / norm;
        if (next - root).abs() <= 1e-6 * next.abs().max(1e-300) {
            root = next;
            break;
        }
        root = next;
    }
    // The Collatz-Wielandt bound from the last vector: max_i (|m| v)_i / v_i >= rho.
    let w = &abs * &v;
    w.iter()
        .zip(v.iter())
        .filter(|(_, vi)| **vi > 0.0)
        .map(|(wi, vi)| wi / vi)
        .fold(root, f64::max)
}

/// The most power-iteration steps of [`perron_root`].
pub const PERRON_STEPS: usize = 40;

/// The worst `rho(|w M(j w)|)` of the loop `cl` over the weight's grid, and where (Hz):
/// below 1, the loop is stable for every unmodelled dynamics the weight allows. Infinite
/// at a pole on the imaginary axis.
pub fn small_gain(cl: &ClosedLoop, weight: &Unmodelled) -> (f64, f64) {
    let d = DMatrix::zeros(cl.k_x.nrows(), cl.b_u.ncols());
    let h = Hessenberg::new(&cl.a, &cl.b_u, &cl.k_x, &d);
    let mut worst = (0.0, f64::NAN);
    for hz in weight.grid() {
        let value = match h.at(hz) {
            Some(m) => weight.weight(hz) * perron_root(&m),
            None => f64::INFINITY,
        };
        if value > worst.0 || worst.1.is_nan() {
            worst = (value, hz);
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_weight_reaches_its_levels() {
        let w = Unmodelled::default();
        assert!((w.weight(DEFAULT_HZ) - 1.0).abs() < 1e-12);
        assert!((w.weight(1e-6) - DEFAULT_LEVEL).abs() < 1e-9);
        assert!((w.weight(1e9) - HIGH_FREQUENCY_LEVEL).abs() < 1e-6);
        // Monotone between.
        let g = w.grid();
        assert!(g.windows(2).all(|p| w.weight(p[1]) > w.weight(p[0])));
    }

    /// The Perron root against the eigenvalues of a non-negative matrix, and as an upper
    /// bound of the spectral radius of a complex one.
    #[test]
    fn the_perron_root_is_the_largest_eigenvalue_of_the_moduli() {
        let m = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 0.5, 1.0, 3.0, 0.0, 0.2, 0.1]);
        let rho = m
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        let z = m.map(|x| Complex::new(x, 0.0));
        // An upper bound, tight to the power iteration's stopping rule.
        let bound = perron_root(&z);
        assert!(
            bound >= rho * (1.0 - 1e-12) && bound <= rho * (1.0 + 1e-4),
            "{bound} vs {rho}"
        );
        // Phases change the spectral radius, not the bound.
        let c = DMatrix::from_fn(3, 3, |i, j| {
            Complex::from_polar(m[(i, j)], 0.7 * (i as f64) - 1.3 * (j as f64))
        });
        let spectral = c.clone().schur().eigenvalues().unwrap();
        assert!(spectral.iter().all(|l| l.norm() <= perron_root(&c) + 1e-12));
        assert_eq!(perron_root(&DMatrix::zeros(2, 2)), 0.0);
    }
}
