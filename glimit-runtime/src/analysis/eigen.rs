//! Eigenvalues in bounded time: a real Schur decomposition with an iteration cap, so that no
//! input (however ill-conditioned) can make a command hang.

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix, Schur};

/// The largest QR iteration cap of [`eigenvalues`] (per attempt): far above what a
/// convergent problem of the crate's sizes needs, low enough to return in milliseconds when
/// it fails.
pub const MAX_ITERATIONS: usize = 10_000;

/// The QR iteration cap of one attempt on an `n x n` matrix: LAPACK's (`dlahqr`'s
/// `ITMAX = 30 max(10, n)`: a convergent QR iteration deflates an eigenvalue in a few
/// sweeps, so an attempt that has not converged by then stalls at its threshold, and the
/// next threshold is tried at once), at most [`MAX_ITERATIONS`].
pub fn iteration_cap(n: usize) -> usize {
    (30 * n.max(10)).min(MAX_ITERATIONS)
}

/// Why the eigenvalues could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EigenError {
    /// The Schur decomposition did not converge within [`iteration_cap`] at any threshold.
    #[error("the eigenvalue solver did not converge within {MAX_ITERATIONS} iterations")]
    NoConvergence,
    /// The matrix has non-finite entries.
    #[error("the state matrix has non-finite entries")]
    NonFinite,
    /// The matrix is not square.
    #[error("the state matrix is {0}x{1}, not square")]
    NotSquare(usize, usize),
}

/// The convergence thresholds tried in turn: nalgebra's QR iteration at machine precision
/// occasionally stalls on a balanced matrix with a defective (rigid-body) eigenvalue; a
/// slightly looser threshold then converges, still far below the eigenvalues' own
/// sensitivity there.
const THRESHOLDS: [f64; 4] = [f64::EPSILON, 1e-14, 1e-12, 1e-10];

/// The largest factor one balancing step applies to a row or column.
const MAX_BALANCE: f64 = 18_446_744_073_709_551_616.0; // 2^64

/// Parlett-Reinsch balancing: `D^-1 A D` with `D` diagonal powers of two (so exactly
/// similar, eigenvalues unchanged) making each row and column of comparable norm, which the
/// closed loops need (their states span seconds to hours).
pub fn balance(a: &DMatrix<f64>) -> DMatrix<f64> {
    let d = balancing(a);
    let b = DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * d[j] / d[i]);
    if b.iter().all(|x| x.is_finite()) {
        b
    } else {
        a.clone()
    }
}

/// The diagonal `d` of [`balance`]'s `D` (powers of two; all ones when balancing would not
/// stay finite).
pub fn balancing(a: &DMatrix<f64>) -> nalgebra::DVector<f64> {
    balancing_with(a, &[], &[])
}

/// [`balancing`] of a system: the rows of the `inputs` (`B` matrices, `D^-1 B`) count in each
/// state's row norm and the columns of the `outputs` (`C` matrices, `C D`) in its column
/// norm, as SLICOT's TB01ID balances `[[A, B], [C, 0]]` with the inputs' and outputs' own
/// scaling left alone. Without them, [`balancing`] exactly.
pub fn balancing_with(
    a: &DMatrix<f64>,
    inputs: &[&DMatrix<f64>],
    outputs: &[&DMatrix<f64>],
) -> nalgebra::DVector<f64> {
    let n = a.nrows();
    let mut b = a.clone();
    let mut rows: alloc::vec::Vec<DMatrix<f64>> = inputs.iter().map(|m| (*m).clone()).collect();
    let mut cols: alloc::vec::Vec<DMatrix<f64>> = outputs.iter().map(|m| (*m).clone()).collect();
    let mut d = nalgebra::DVector::from_element(n, 1.0);
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += b[(j, i)].abs();
                    r += b[(i, j)].abs();
                }
            }
            for m in &rows {
                r += m.row(i).iter().map(|x| x.abs()).sum::<f64>();
            }
            for m in &cols {
                c += m.column(i).iter().map(|x| x.abs()).sum::<f64>();
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            // Scale factors stay within 2^-64..2^64 (a nearly decoupled row or column must
            // not drive them to overflow).
            let (mut f, s) = (1.0f64, c + r);
            while c < r / 2.0 && f < MAX_BALANCE {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 && f > 1.0 / MAX_BALANCE {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if (c + r) < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
                for m in &mut rows {
                    m.row_mut(i).scale_mut(1.0 / f);
                }
                for m in &mut cols {
                    m.column_mut(i).scale_mut(f);
                }
            }
        }
        if converged {
            break;
        }
    }
    if b.iter().all(|x| x.is_finite()) && d.iter().all(|x| x.is_finite() && *x > 0.0) {
        d
    } else {
        nalgebra::DVector::from_element(n, 1.0)
    }
}

/// The eigenvalues of a square real matrix (in no particular order): balanced, then the real
/// Schur form with an iteration cap (see `THRESHOLDS` for the retries); [`RealSchur`]'s.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, EigenError> {
    RealSchur::new(a).map(|s| s.eigenvalues)
}

/// A real Schur decomposition of a balanced matrix, `A = D Q T Q^T D^-1`: `D` the diagonal
/// [`balancing`] (powers of two), `Q` orthogonal, `T` upper quasi-triangular (1x1 and 2x2
/// diagonal blocks), with the eigenvalues read from `T`'s blocks. The frequency response
/// reuses it ([`crate::analysis::freq::Triangular`]): one decomposition serves a closed
/// loop's stability and its transmissibility.
#[derive(Clone, Debug)]
pub struct RealSchur {
    /// `D`'s diagonal (all ones when the balanced matrix did not converge and `A` was
    /// decomposed as given).
    pub balancing: nalgebra::DVector<f64>,
    /// `Q`.
    pub q: DMatrix<f64>,
    /// `T`.
    pub t: DMatrix<f64>,
    /// The eigenvalues, in `T`'s order (finite).
    pub eigenvalues: Vec<Complex<f64>>,
    /// The QR iteration's convergence threshold that succeeded (machine precision unless
    /// it stalled there: then `T` is only accurate to this relative level).
    pub threshold: f64,
}

impl RealSchur {
    /// Balanced first, then as given, each at the thresholds in turn; an attempt whose
    /// eigenvalues are not all finite counts as not converged.
    pub fn new(a: &DMatrix<f64>) -> Result<RealSchur, EigenError> {
        if !a.is_square() {
            return Err(EigenError::NotSquare(a.nrows(), a.ncols()));
        }
        if !a.iter().all(|x| x.is_finite()) {
            return Err(EigenError::NonFinite);
        }
        let n = a.nrows();
        let ones = nalgebra::DVector::from_element(n, 1.0);
        let d = balancing(a);
        let b = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
        // The balanced matrix (as given when balancing would not stay finite), then as given.
        let balanced = if b.iter().all(|x| x.is_finite()) {
            (&b, &d)
        } else {
            (a, &ones)
        };
        for (m, d) in [balanced, (a, &ones)] {
            for eps in THRESHOLDS {
                if let Some(schur) = Schur::try_new(m.clone(), eps, iteration_cap(n)) {
                    let eig = schur.complex_eigenvalues();
                    if eig.iter().all(|l| l.re.is_finite() && l.im.is_finite()) {
                        let eigenvalues = eig.iter().copied().collect();
                        let (q, t) = schur.unpack();
                        return Ok(RealSchur {
                            balancing: d.clone(),
                            q,
                            t,
                            eigenvalues,
                            threshold: eps,
                        });
                    }
                }
            }
        }
        Err(EigenError::NoConvergence)
    }

    /// Whether the decomposition is accurate to machine precision (converged at the first
    /// threshold).
    pub fn is_exact(&self) -> bool {
        self.threshold == THRESHOLDS[0]
    }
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
    fn balancing_keeps_the_eigenvalues_and_never_overflows() {
        let mut a =
            DMatrix::from_row_slice(3, 3, &[1.0, 1e6, 0.0, 1e-6, 2.0, 1e-300, 0.0, 1e300, 3.0]);
        let b = balance(&a);
        assert!(b.iter().all(|x| x.is_finite()));
        let mut e: Vec<f64> = eigenvalues(&a).unwrap().iter().map(|l| l.re).collect();
        e.sort_by(f64::total_cmp);
        // Diagonally similar to the symmetric [[1, 1, 0], [1, 2, 1], [0, 1, 3]], whose
        // eigenvalues are 2 and 2 +- sqrt(3) (unbalanced, the QR iteration misses them).
        let r3 = 3f64.sqrt();
        let d = [2.0 - r3, 2.0, 2.0 + r3];
        for (x, y) in e.iter().zip(&d) {
            assert!((x - y).abs() < 1e-6 * y.abs().max(1.0), "{e:?} vs {d:?}");
        }
        // A row of zeros (a dead actuator's column, say) is left alone.
        a.row_mut(1).fill(0.0);
        assert!(eigenvalues(&a).is_ok());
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
