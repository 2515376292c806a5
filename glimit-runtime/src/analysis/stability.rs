//! The one stability rule of every verdict that says *stable*, *marginally stable* or
//! *unstable* (the open loop A_p, the nominal closed loop, every vertex and Monte Carlo
//! draw, the travel and residual computations, the warnings).
//!
//! An eigenvalue problem solved in floating point returns a simple eigenvalue to about
//! `eps rho` (`rho = max |lambda|`, the spectral radius), but a double zero (a rigid-body
//! mode: a free direction is a 2x2 Jordan block) split to about `sqrt(eps) rho`, into a
//! pair symmetric about 0: `+-d`, `+-i d` or `+-(a + i b)`. One of the pair has a
//! non-negative real part, which can be `+6e-9` 1/s on a configuration with payloads: a
//! sign test on the largest real part would call that rigid mode unstable. The rule:
//!
//! - an eigenvalue with `Re lambda > 0` is **unstable** unless it is within the rounding of
//!   a double zero, `|lambda| <= ZERO_RELATIVE * rho` (the bound the modes use to call a
//!   mode rigid, [`crate::analysis::modes`]), or on the imaginary axis to rounding,
//!   `Re lambda <= ZERO_RELATIVE * |lambda|` (a damping ratio below `1e-7`: an undamped
//!   oscillation, whose real part the solver returns with either sign); both of those are
//!   **marginal**;
//! - an eigenvalue with `Re lambda <= 0` is marginal when it is zero to the rounding of a
//!   simple eigenvalue, `|lambda| <= SIMPLE_ZERO_RELATIVE * rho` (a direction with damping
//!   but no stiffness), or on the axis, `|Re lambda| <= ZERO_RELATIVE * |lambda|`; it is
//!   **stable** otherwise: a slow pole that is resolved (a real `-2.5e-8` 1/s beside
//!   `rho = 1.6` 1/s is 1e4 times `SIMPLE_ZERO_RELATIVE * rho`) stays stable.
//!
//! The system is [`Stability::Unstable`] when some eigenvalue is unstable, else
//! [`Stability::Marginal`] when some eigenvalue is marginal, else [`Stability::Stable`].

use nalgebra::Complex;

/// The relative size below which an eigenvalue counts as zero (relative to the spectral
/// radius) and a real part as on the imaginary axis (relative to the eigenvalue's modulus).
pub const ZERO_RELATIVE: f64 = 1e-7;

/// The relative size (to the spectral radius) below which a simple eigenvalue is zero: a
/// thousand times the solver's `eps rho` rounding.
pub const SIMPLE_ZERO_RELATIVE: f64 = 1e-12;

/// The verdict on a set of eigenvalues, with the largest real part it was decided from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stability {
    /// Every eigenvalue has a negative real part beyond rounding.
    Stable {
        /// The largest real part (1/s).
        abscissa: f64,
    },
    /// None is unstable, but some are zero (rigid-body modes) or on the imaginary axis to
    /// rounding.
    Marginal {
        /// The largest real part (1/s), rounding included: it may be slightly positive.
        abscissa: f64,
    },
    /// Some eigenvalue has a positive real part beyond rounding.
    Unstable {
        /// The largest real part (1/s).
        abscissa: f64,
    },
}

impl Stability {
    /// The verdict on `eigenvalues` (see the module docs); an empty set is stable.
    pub fn of(eigenvalues: &[Complex<f64>]) -> Stability {
        let rho = eigenvalues
            .iter()
            .map(|l| libm::hypot(l.re, l.im))
            .fold(0.0, f64::max);
        let abscissa = eigenvalues
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut marginal = false;
        for l in eigenvalues {
            let modulus = libm::hypot(l.re, l.im);
            let on_axis =
                l.re.abs() <= ZERO_RELATIVE * modulus || modulus <= SIMPLE_ZERO_RELATIVE * rho;
            if l.re > 0.0 && !on_axis && modulus > ZERO_RELATIVE * rho {
                return Stability::Unstable { abscissa };
            }
            marginal |= l.re >= 0.0 || on_axis;
        }
        if marginal {
            Stability::Marginal { abscissa }
        } else {
            Stability::Stable { abscissa }
        }
    }

    /// The largest real part (1/s).
    pub fn abscissa(&self) -> f64 {
        match *self {
            Stability::Stable { abscissa }
            | Stability::Marginal { abscissa }
            | Stability::Unstable { abscissa } => abscissa,
        }
    }

    /// Whether every eigenvalue decays.
    pub fn is_stable(&self) -> bool {
        matches!(self, Stability::Stable { .. })
    }

    /// Whether some eigenvalue grows.
    pub fn is_unstable(&self) -> bool {
        matches!(self, Stability::Unstable { .. })
    }

    /// `stable`, `marginally stable` or `unstable`, as messages say it.
    pub fn words(&self) -> &'static str {
        match self {
            Stability::Stable { .. } => "stable",
            Stability::Marginal { .. } => "marginally stable",
            Stability::Unstable { .. } => "unstable",
        }
    }

    /// `stable`, `marginal` or `unstable`: the name `report.json` uses.
    pub fn name(&self) -> &'static str {
        match self {
            Stability::Stable { .. } => "stable",
            Stability::Marginal { .. } => "marginal",
            Stability::Unstable { .. } => "unstable",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex<f64> {
        Complex::new(re, im)
    }

    #[test]
    fn a_rigid_pair_split_by_rounding_is_marginal_not_unstable() {
        // The payload configuration's case: a double zero returned as +-2.2e-8 next to
        // umbilical modes of about 1 rad/s.
        let eig = [
            c(2.2e-8, 0.0),
            c(-2.2e-8, 0.0),
            c(-0.005, 0.58),
            c(-0.005, -0.58),
        ];
        let s = Stability::of(&eig);
        assert_eq!(s, Stability::Marginal { abscissa: 2.2e-8 });
        assert!(!s.is_unstable() && !s.is_stable());
    }

    #[test]
    fn a_real_positive_eigenvalue_is_unstable_however_slow_beside_a_fast_one() {
        // 1e-3 1/s next to rho = 10: far above rounding (1e-6), so it is a real instability.
        let eig = [c(1e-3, 0.0), c(-10.0, 0.0)];
        assert!(Stability::of(&eig).is_unstable());
        // and just under the relative rule it is taken as a zero.
        let eig = [c(0.9e-6, 0.0), c(-10.0, 0.0)];
        assert!(matches!(Stability::of(&eig), Stability::Marginal { .. }));
    }

    #[test]
    fn an_undamped_oscillation_is_marginal_and_a_growing_one_unstable() {
        let eig = [c(1e-15, 3.0), c(1e-15, -3.0), c(-1.0, 0.0)];
        assert!(matches!(Stability::of(&eig), Stability::Marginal { .. }));
        let eig = [c(1e-3, 3.0), c(1e-3, -3.0), c(-1.0, 0.0)];
        assert!(Stability::of(&eig).is_unstable());
    }

    #[test]
    fn slow_decaying_poles_are_stable_however_slow() {
        // A 0.001 Hz controller's closed loop: a real pole at -2.5e-8 1/s beside umbilical
        // modes at 1.6 rad/s is slow, but a simple eigenvalue, resolved to about 1e-16.
        let eig = [c(-2.49e-8, 0.0), c(-0.01, 1.6), c(-0.01, -1.6)];
        assert_eq!(
            Stability::of(&eig),
            Stability::Stable { abscissa: -2.49e-8 }
        );
        // A split double zero beside it is not: its positive half makes the loop marginal.
        let eig = [c(-2.49e-8, 0.0), c(3e-9, 0.0), c(-3e-9, 0.0), c(-0.01, 1.6)];
        assert!(matches!(Stability::of(&eig), Stability::Marginal { .. }));
        // A simple zero returned a rounding below 0 is marginal, not stable.
        let eig = [c(-1e-17, 0.0), c(-0.01, 1.6), c(-0.01, -1.6)];
        assert!(matches!(Stability::of(&eig), Stability::Marginal { .. }));
        // An exact zero is marginal, and a split into a complex pair is too.
        assert!(matches!(
            Stability::of(&[c(0.0, 0.0), c(-1.0, 0.0)]),
            Stability::Marginal { .. }
        ));
        let eig = [c(2e-9, 1e-9), c(-2e-9, -1e-9), c(-1.0, 0.0)];
        assert!(matches!(Stability::of(&eig), Stability::Marginal { .. }));
        assert!(Stability::of(&[]).is_stable());
    }
}
