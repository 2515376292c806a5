//! Model-based controller synthesis: the reference a fixed-structure design is measured
//! against.
//!
//! - [`sign`]: the matrix sign function, and the Riccati and Lyapunov equations solved by it;
//! - [`h2`]: a generalized plant and its H2-optimal controller (two Riccati equations);
//! - [`reduce`]: balanced truncation of the controller to an order the firmware runs.
//!
//! Everything here is dense linear algebra over nalgebra at the sizes of the platform's
//! weighted plants (tens of states), with every iteration capped.

pub mod h2;
pub mod reduce;
pub mod sign;

use nalgebra::{Complex, DMatrix};

pub use h2::{Generalized, H2Design, H2Error, h2syn};
pub use reduce::{Balanced, ReduceError, balanced_truncation};
pub use sign::{SolveError, care, lyap};

/// A linear time-invariant system `x' = A x + B u`, `y = C x + D u`.
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // the four matrices of the state-space form above
pub struct Lti {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

impl Lti {
    /// The number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// The frequency response `C (j 2 pi hz I - A)^-1 B + D`; `None` at a pole
    /// ([`crate::analysis::freq::dense_response`]).
    pub fn response(&self, hz: f64) -> Option<DMatrix<Complex<f64>>> {
        crate::analysis::freq::dense_response(&self.a, &self.b, &self.c, &self.d, hz)
    }

    /// The H2 norm `sqrt(trace(C P C'))` with `A P + P A' + B B' = 0`, for a stable system
    /// with `D = 0`; infinite otherwise (the Lyapunov solver finds an unstable `A` itself,
    /// [`sign::SolveError::NotStable`]).
    pub fn h2_norm(&self) -> f64 {
        if self.d.iter().any(|x| *x != 0.0) {
            return f64::INFINITY;
        }
        // Balanced first (an exact similarity): a closed loop's states span many decades.
        let s = reduce::diagonally_balanced(self);
        match lyap(&s.a, &(&s.b * s.b.transpose())) {
            Ok(p) => libm::sqrt((&s.c * p * s.c.transpose()).trace().max(0.0)),
            Err(_) => f64::INFINITY,
        }
    }

    /// Every eigenvalue of `A` in the open left half-plane.
    pub fn is_stable(&self) -> bool {
        crate::analysis::eigen::eigenvalues(&self.a)
            .map(|e| e.iter().all(|l| l.re < 0.0))
            .unwrap_or(false)
    }
}
