//! Eigenvalues in bounded time: a real Schur decomposition with an iteration cap, so that no
//! input (however ill-conditioned) can make a command hang.

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix, Schur};

/// The QR iteration cap of [`eigenvalues`]: far above what a convergent 24x24 or 12x12
/// problem needs (tens of sweeps), low enough to return in milliseconds when it fails.
pub const MAX_ITERATIONS: usize = 10_000;

/// Why the eigenvalues could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EigenError {
    /// The Schur decomposition did not converge within [`MAX_ITERATIONS`].
    #[error("the eigenvalue solver did not converge within {MAX_ITERATIONS} iterations")]
    NoConvergence,
    /// The matrix has non-finite entries.
    #[error("the state matrix has non-finite entries")]
    NonFinite,
    /// The matrix is not square.
    #[error("the state matrix is {0}x{1}, not square")]
    NotSquare(usize, usize),
}

/// The eigenvalues of a square real matrix (in no particular order).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, EigenError> {
    if !a.is_square() {
        return Err(EigenError::NotSquare(a.nrows(), a.ncols()));
    }
    if !a.iter().all(|x| x.is_finite()) {
        return Err(EigenError::NonFinite);
    }
    let schur =
        Schur::try_new(a.clone(), f64::EPSILON, MAX_ITERATIONS).ok_or(EigenError::NoConvergence)?;
    let eig = schur.complex_eigenvalues();
    if !eig.iter().all(|l| l.re.is_finite() && l.im.is_finite()) {
        return Err(EigenError::NonFinite);
    }
    Ok(eig.iter().copied().collect())
}

/// The largest real part of a set of eigenvalues (the spectral abscissa); `-inf` for none.
pub fn spectral_abscissa(eig: &[Complex<f64>]) -> f64 {
    eig.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rotation_generator_has_imaginary_eigenvalues() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, -2.0, 2.0, 0.0]);
        let mut eig = eigenvalues(&a).unwrap();
        eig.sort_by(|x, y| x.im.total_cmp(&y.im));
        assert!((eig[0] - Complex::new(0.0, -2.0)).norm() < 1e-12);
        assert!((eig[1] - Complex::new(0.0, 2.0)).norm() < 1e-12);
        assert_eq!(spectral_abscissa(&eig), eig[0].re.max(eig[1].re));
    }

    #[test]
    fn bad_matrices_are_errors() {
        let mut a = DMatrix::<f64>::identity(3, 3);
        a[(1, 2)] = f64::NAN;
        assert_eq!(eigenvalues(&a), Err(EigenError::NonFinite));
        assert_eq!(
            eigenvalues(&DMatrix::zeros(2, 3)),
            Err(EigenError::NotSquare(2, 3))
        );
    }
}
