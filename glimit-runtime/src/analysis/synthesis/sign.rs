//! The matrix sign function, and the algebraic Riccati and Lyapunov equations solved with it.
//!
//! For a matrix `Z` with no eigenvalue on the imaginary axis, `sign(Z)` has the eigenvectors
//! of `Z` and the eigenvalue `-1` for each of its eigenvalues in the left half-plane, `+1` for
//! each in the right. Newton's iteration `Z <- (c Z + (c Z)^-1) / 2` converges to it
//! quadratically (Roberts 1971, Denman & Beavers 1976); the scaling
//! `c = |det Z|^(-1/n)` (Byers 1987) makes the early steps fast when the eigenvalues span
//! many decades, as the platform's do (millihertz umbilical modes, kilohertz actuator lags).
//!
//! - **Riccati** ([`care`]): the stabilizing solution of `A' X + X A - X G X + Q = 0`
//!   spans the stable invariant subspace `[I; X]` of the Hamiltonian
//!   `H = [[A, -G], [-Q, -A']]`, so `(sign(H) + I) [I; X] = 0`, an overdetermined linear
//!   system for `X` solved in the least-squares sense (Byers 1987). One Newton-Kleinman step
//!   then refines `X` (a Lyapunov equation in the closed-loop matrix `A - G X`).
//! - **Lyapunov** ([`lyap`]): for a stable `A`, `sign([[A, Q], [0, -A']]) =
//!   [[-I, 2X], [0, I]]` with `A X + X A' + Q = 0`, and the iteration keeps the block
//!   triangular form, so it runs on `A` and `Q` alone.
//!
//! Every iteration is capped at [`MAX_ITERATIONS`]; hitting the cap is an error, never a
//! silently inaccurate answer.

use nalgebra::DMatrix;

/// The most Newton steps any sign iteration takes.
pub const MAX_ITERATIONS: usize = 100;

/// Why an equation could not be solved.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// A matrix was not square, or two did not conform.
    #[error("matrix dimensions do not conform")]
    Dimensions,
    /// A matrix had a NaN or an infinite entry.
    #[error("a matrix has a non-finite entry")]
    NonFinite,
    /// An iterate became singular: an eigenvalue on (or numerically at) the imaginary axis.
    #[error(
        "the sign iteration met a singular matrix at step {0} (an eigenvalue on the imaginary axis)"
    )]
    Singular(usize),
    /// `A` of a Lyapunov equation is not stable: its sign is not `-I`.
    #[error("the matrix is not stable (its sign is not -I)")]
    NotStable,
    /// The iteration did not converge within [`MAX_ITERATIONS`] steps.
    #[error("the sign iteration did not converge in {MAX_ITERATIONS} steps")]
    NoConvergence,
    /// The Hamiltonian's stable subspace is not a graph `[I; X]`: no stabilizing solution
    /// (the pair is not stabilizable, or not detectable, or a mode on the imaginary axis is
    /// unobservable).
    #[error("no stabilizing solution (the invariant subspace is not a graph)")]
    NoStabilizingSolution,
}

/// `sign(z)` by the scaled Newton iteration, with the number of steps it took.
pub fn sign(z: &DMatrix<f64>) -> Result<(DMatrix<f64>, usize), SolveError> {
    if !z.is_square() {
        return Err(SolveError::Dimensions);
    }
    if !z.iter().all(|x| x.is_finite()) {
        return Err(SolveError::NonFinite);
    }
    newton(z.clone(), &mut |_, _| {})
}

/// The scaled Newton iteration from `z` (square, finite), calling `step(inverse, c)` with each
/// step's `z^-1` and scaling `c` (the last step unscaled): the Lyapunov iteration carries its
/// second block along with it.
fn newton(
    mut z: DMatrix<f64>,
    step: &mut dyn FnMut(&DMatrix<f64>, f64),
) -> Result<(DMatrix<f64>, usize), SolveError> {
    let n = z.nrows();
    let mut scaling = true;
    for k in 1..=MAX_ITERATIONS {
        let (inverse, log_det) = inverse_and_log_det(&z).ok_or(SolveError::Singular(k))?;
        // Determinantal scaling while far from convergence; plain Newton near it, where the
        // scaling would only perturb the quadratic convergence.
        let c = if scaling {
            libm::exp(-log_det / n as f64)
        } else {
            1.0
        };
        step(&inverse, c);
        let next = (&z * c + inverse / c) * 0.5;
        let change = (&next - &z).norm();
        let size = next.norm();
        z = next;
        if !(change.is_finite() && size.is_finite()) {
            return Err(SolveError::NonFinite);
        }
        if change <= 1e-2 * size {
            scaling = false;
        }
        // Quadratic convergence: a change of sqrt(eps) means the next step is at eps.
        if change <= 1e-9 * size {
            let (inverse, _) = inverse_and_log_det(&z).ok_or(SolveError::Singular(k + 1))?;
            step(&inverse, 1.0);
            return Ok(((&z + inverse) * 0.5, k + 1));
        }
    }
    Err(SolveError::NoConvergence)
}

/// The inverse and `ln |det z|` from one LU factorization; `None` when singular.
fn inverse_and_log_det(z: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
    let lu = z.clone().lu();
    let log_det: f64 = lu.u().diagonal().iter().map(|u| libm::log(u.abs())).sum();
    if !log_det.is_finite() {
        return None;
    }
    let inverse = lu.try_inverse()?;
    inverse
        .iter()
        .all(|x| x.is_finite())
        .then_some((inverse, log_det))
}

/// The stabilizing solution `X = X'` of the continuous algebraic Riccati equation
/// `A' X + X A - X G X + Q = 0` (`G`, `Q` symmetric), so that `A - G X` is stable.
pub fn care(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>, SolveError> {
    let n = a.nrows();
    if !a.is_square() || g.shape() != (n, n) || q.shape() != (n, n) {
        return Err(SolveError::Dimensions);
    }
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&-g);
    h.view_mut((n, 0), (n, n)).copy_from(&-q);
    h.view_mut((n, n), (n, n)).copy_from(&-a.transpose());
    let (w, _) = sign(&h)?;
    // [W12; W22 + I] X = -[W11 + I; W21].
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + DMatrix::identity(n, n)));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&-(w.view((0, 0), (n, n)) + DMatrix::identity(n, n)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&-w.view((n, 0), (n, n)));
    let x = least_squares(&lhs, &rhs).ok_or(SolveError::NoStabilizingSolution)?;
    let mut x = symmetric(&x);
    // One Newton-Kleinman step: with A_c = A - G X and the residual R(X),
    // A_c' D + D A_c + R(X) = 0 gives X + D, the error squared.
    let closed = a - g * &x;
    if let Ok(d) = lyap(&closed.transpose(), &riccati_residual(a, g, q, &x)) {
        let refined = symmetric(&(&x + d));
        if riccati_residual(a, g, q, &refined).norm() < riccati_residual(a, g, q, &x).norm() {
            x = refined;
        }
    }
    Ok(x)
}

/// `A' X + X A - X G X + Q`.
pub fn riccati_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> DMatrix<f64> {
    let xa = x * a;
    &xa.transpose() + &xa - x * g * x + q
}

/// The solution of `A X + X A' + Q = 0` for a stable `A` (every eigenvalue in the open left
/// half-plane); an unstable `A` is [`SolveError::NotStable`], found by the iteration itself
/// (it converges to `sign(A)`, which is `-I` exactly when `A` is stable), so no eigenvalue
/// problem is needed.
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, SolveError> {
    let n = a.nrows();
    if !a.is_square() || q.shape() != (n, n) {
        return Err(SolveError::Dimensions);
    }
    if !(a.iter().all(|x| x.is_finite()) && q.iter().all(|x| x.is_finite())) {
        return Err(SolveError::NonFinite);
    }
    // The block iteration on [[A, Q], [0, -A']]: the (1, 2) block steps as
    // Q <- (c Q + A^-1 Q A^-T / c) / 2 beside A's own step.
    let mut qk = q.clone();
    let (sign, _) = newton(a.clone(), &mut |inverse, c| {
        qk = (&qk * c + inverse * &qk * inverse.transpose() / c) * 0.5;
    })?;
    if (sign + DMatrix::identity(n, n)).norm() > 1e-6 * libm::sqrt(n as f64) {
        return Err(SolveError::NotStable);
    }
    Ok(symmetric(&(qk * 0.5)))
}

/// `(x + x') / 2`.
pub fn symmetric(x: &DMatrix<f64>) -> DMatrix<f64> {
    (x + x.transpose()) * 0.5
}

/// The least-squares solution of a tall system of full column rank, by the SVD; `None` when
/// rank-deficient.
fn least_squares(lhs: &DMatrix<f64>, rhs: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let svd = lhs.clone().svd(true, true);
    let largest = svd.singular_values.max();
    let smallest = svd.singular_values.min();
    if !(largest > 0.0 && smallest > 1e-12 * largest) {
        return None;
    }
    let x = svd.solve(rhs, 0.0).ok()?;
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A deterministic pseudo-random matrix (a linear congruential sequence in [-1, 1]).
    pub(crate) fn pseudo_random(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        DMatrix::from_fn(rows, cols, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
    }

    fn spectral_abscissa(a: &DMatrix<f64>) -> f64 {
        crate::analysis::eigen::spectral_abscissa(&crate::analysis::eigen::eigenvalues(a).unwrap())
    }

    #[test]
    fn the_sign_of_a_diagonalizable_matrix_maps_each_eigenvalue_to_its_half_plane() {
        // V diag(-3, -0.001, 2, 500) V^-1: four decades of eigenvalues.
        let v = pseudo_random(4, 4, 1) + DMatrix::identity(4, 4) * 2.0;
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(alloc::vec![
            -3.0, -1e-3, 2.0, 500.0
        ]));
        let vi = v.clone().try_inverse().unwrap();
        let (s, steps) = sign(&(&v * d * &vi)).unwrap();
        let expected =
            &v * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(alloc::vec![
                -1.0, -1.0, 1.0, 1.0
            ])) * &vi;
        assert!((&s - &expected).norm() < 1e-12 * expected.norm(), "{s}");
        assert!(steps < 20, "{steps} steps");
        // An eigenvalue on the imaginary axis has no sign.
        let rotation = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        assert!(sign(&rotation).is_err());
        assert_eq!(sign(&DMatrix::zeros(2, 3)), Err(SolveError::Dimensions));
        let mut nan = DMatrix::identity(2, 2);
        nan[(0, 1)] = f64::NAN;
        assert_eq!(sign(&nan), Err(SolveError::NonFinite));
    }

    #[test]
    fn the_scalar_riccati_equation_has_its_closed_form() {
        // 2 a x - g x^2 + q = 0: x = (a + sqrt(a^2 + g q)) / g, for a stable and an unstable a.
        for a in [-2.0, 0.5, 30.0] {
            let (g, q) = (3.0, 0.7);
            let x = care(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, g),
                &DMatrix::from_element(1, 1, q),
            )
            .unwrap();
            let exact = (a + libm::sqrt(a * a + g * q)) / g;
            assert!(
                (x[(0, 0)] - exact).abs() < 1e-14 * exact,
                "{a}: {x} vs {exact}"
            );
        }
    }

    #[test]
    fn the_riccati_solution_stabilizes_and_solves_to_rounding() {
        for seed in 0..6 {
            let n = 8;
            let a = pseudo_random(n, n, seed) * 3.0;
            let b = pseudo_random(n, 2, seed + 100);
            let c = pseudo_random(3, n, seed + 200);
            let g = &b * b.transpose();
            let q = c.transpose() * &c;
            let x = care(&a, &g, &q).unwrap();
            let residual = riccati_residual(&a, &g, &q, &x).norm();
            let scale = (a.transpose() * &x).norm() + q.norm();
            assert!(
                residual < 1e-12 * scale,
                "seed {seed}: residual {residual:e}"
            );
            assert!((&x - x.transpose()).norm() == 0.0);
            assert!(spectral_abscissa(&(&a - &g * &x)) < 0.0, "seed {seed}");
            // Positive semidefinite: the cost of every initial state.
            assert!(x.clone().symmetric_eigenvalues().min() > -1e-10 * x.norm());
        }
        // An uncontrollable unstable mode: no stabilizing solution.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let g = &b * b.transpose();
        assert!(care(&a, &g, &DMatrix::identity(2, 2)).is_err());
    }

    #[test]
    fn the_lyapunov_solution_solves_its_equation() {
        for seed in 0..6 {
            let n = 10;
            // Shifted to be stable, with a slow mode a thousand times below the fast ones.
            let mut a = pseudo_random(n, n, seed) * 5.0;
            let shift = spectral_abscissa(&a) + 1e-2;
            for i in 0..n {
                a[(i, i)] -= shift;
            }
            let b = pseudo_random(n, 3, seed + 7);
            let q = &b * b.transpose();
            let x = lyap(&a, &q).unwrap();
            let residual = (&a * &x + &x * a.transpose() + &q).norm();
            assert!(
                residual < 1e-11 * (a.norm() * x.norm()),
                "seed {seed}: {residual:e}"
            );
        }
        // Diagonal: x_ij = -q_ij / (a_i + a_j).
        let a =
            DMatrix::from_diagonal(&nalgebra::DVector::from_vec(alloc::vec![-1.0, -1e-3, -1e3]));
        let q = DMatrix::from_element(3, 3, 1.0);
        let x = lyap(&a, &q).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let exact = -1.0 / (a[(i, i)] + a[(j, j)]);
                assert!((x[(i, j)] - exact).abs() < 1e-12 * exact.abs(), "{i} {j}");
            }
        }
    }
}
