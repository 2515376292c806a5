//! Exact zero-order-hold discretization of the plant, without `std` and without a heap:
//! the matrix exponential by Padé approximation with scaling and squaring, and the ZOH input
//! matrix by its series and the doubling formula. Fixed sizes, any `RealField` scalar.
//!
//! For `x' = A x + B u` with `u` held over a step `h`: `x[k+1] = Ad x[k] + Bd u[k]`,
//! `Ad = e^(A h)`, `Bd = (integral_0^h e^(A s) ds) B`. The integral is computed directly, so
//! a singular A (the reference spec's rigid-body mode) is fine.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix, RealField, SMatrix, SVector};

mod lagged;
pub use lagged::{LaggedHold, lagged_hold};

fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert::<f64, T>(x)
}

/// `2^-s`, exactly (no `powi` without `std`).
fn half_pow(s: u32) -> f64 {
    (0..s).fold(1.0, |f, _| f * 0.5)
}

/// The 1-norm (largest column sum of absolute values).
fn norm1<T: RealField + Copy, D: Dim>(a: &OMatrix<T, D, D>) -> T
where
    DefaultAllocator: Allocator<D, D>,
{
    let mut best = T::zero();
    for j in 0..a.ncols() {
        let mut s = T::zero();
        for i in 0..a.nrows() {
            s += a[(i, j)].abs();
        }
        if s > best {
            best = s;
        }
    }
    best
}

/// `D^-1 N` by Gaussian elimination with partial pivoting (nalgebra's LU needs type-level
/// sizes that a const-generic N does not provide). `None` if D is singular.
fn solve<T: RealField + Copy, const N: usize>(
    mut d: SMatrix<T, N, N>,
    mut n: SMatrix<T, N, N>,
) -> Option<SMatrix<T, N, N>> {
    for col in 0..N {
        let mut pivot = col;
        for row in col + 1..N {
            if d[(row, col)].abs() > d[(pivot, col)].abs() {
                pivot = row;
            }
        }
        if d[(pivot, col)] == T::zero() {
            return None;
        }
        d.swap_rows(col, pivot);
        n.swap_rows(col, pivot);
        for row in col + 1..N {
            let f = d[(row, col)] / d[(col, col)];
            for k in col..N {
                let v = d[(col, k)];
                d[(row, k)] -= f * v;
            }
            for k in 0..N {
                let v = n[(col, k)];
                n[(row, k)] -= f * v;
            }
        }
    }
    for col in (0..N).rev() {
        for k in 0..N {
            let mut v = n[(col, k)];
            for j in col + 1..N {
                v -= d[(col, j)] * n[(j, k)];
            }
            n[(col, k)] = v / d[(col, col)];
        }
    }
    Some(n)
}

/// How many halvings bring `‖A‖₁` to at most 1/2 (at most 64: beyond, the input is absurd).
fn halvings<T: RealField + Copy, D: Dim>(a: &OMatrix<T, D, D>) -> Option<u32>
where
    DefaultAllocator: Allocator<D, D>,
{
    let mut n = norm1(a);
    if !n.is_finite() {
        return None;
    }
    let mut s = 0;
    while n > c(0.5) {
        n *= c(0.5);
        s += 1;
        if s > 64 {
            return None;
        }
    }
    Some(s)
}

/// `e^A` by the [6/6] Padé approximant with scaling and squaring (`‖A / 2^s‖₁ <= 1/2`, where
/// the approximant's relative error is below 1e-16). `None` for non-finite input or if the
/// denominator is singular (it is not, at this norm, for finite input).
pub fn expm<T: RealField + Copy, const N: usize>(a: &SMatrix<T, N, N>) -> Option<SMatrix<T, N, N>> {
    let s = halvings(a)?;
    let x = a * c::<T>(half_pow(s));
    // Padé coefficients c_k = c_{k-1} (q - k + 1) / (k (2q - k + 1)), q = 6.
    let q = 6;
    let mut coef = [1.0f64; 7];
    for k in 1..=q {
        coef[k] = coef[k - 1] * (q - k + 1) as f64 / (k * (2 * q - k + 1)) as f64;
    }
    let id = SMatrix::<T, N, N>::identity();
    let mut power = id;
    let mut num = id;
    let mut den = id;
    for (k, ck) in coef.iter().enumerate().skip(1) {
        power *= x;
        let term = power * c::<T>(*ck);
        num += term;
        if k % 2 == 0 {
            den += term;
        } else {
            den -= term;
        }
    }
    let mut e = solve(den, num)?;
    for _ in 0..s {
        e = e * e;
    }
    e.iter().all(|v| v.is_finite()).then_some(e)
}

/// The zero-order-hold discretization `(Ad, Bd)` of `(A, B)` at step `h`.
///
/// ```
/// use glimit_runtime::analysis::discrete::{step, zoh};
/// use nalgebra::{Matrix2, Matrix2x1, Vector1, Vector2};
///
/// // A unit mass pushed by u (N): x'' = u, state [x; x'].
/// let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
/// let b = Matrix2x1::new(0.0, 1.0);
/// let (ad, bd) = zoh(&a, &b, 0.1).unwrap();
/// // Exact for a held force: x gains h^2 / 2, x' gains h.
/// assert!((ad - Matrix2::new(1.0, 0.1, 0.0, 1.0)).amax() < 1e-15);
/// assert!((bd - Matrix2x1::new(0.005, 0.1)).amax() < 1e-15);
/// let x = step(&ad, &bd, &Vector2::zeros(), &Vector1::new(1.0));
/// assert!((x - Vector2::new(0.005, 0.1)).amax() < 1e-15);
/// ```
///
/// `Phi(t) = e^(A t)` and `Psi(t) = integral_0^t e^(A s) ds` are summed as series at
/// `t = h / 2^s` (`‖A t‖₁ <= 1/2`, 20 terms: truncation below 1e-25), then doubled:
/// `Psi(2t) = (I + Phi(t)) Psi(t)`, `Phi(2t) = Phi(t)^2`.
pub fn zoh<T: RealField + Copy, const N: usize, const M: usize>(
    a: &SMatrix<T, N, N>,
    b: &SMatrix<T, N, M>,
    h: T,
) -> Option<(SMatrix<T, N, N>, SMatrix<T, N, M>)> {
    let (phi, psi) = hold(a, h)?;
    let bd = psi * b;
    (phi.iter().all(|v| v.is_finite()) && bd.iter().all(|v| v.is_finite())).then_some((phi, bd))
}

/// `(Phi(h), Psi(h))` of [`hold`].
pub type Hold<T, D> = (OMatrix<T, D, D>, OMatrix<T, D, D>);

/// The two matrices of [`zoh`] before the input is applied: `(Phi(h), Psi(h))`, with
/// `Ad = Phi(h)` and `Bd = Psi(h) B` for any `B` (so one hold serves several inputs, each
/// `Bd` exactly [`zoh`]'s); `None` for a step that is not finite and positive.
///
/// Generic in the dimension: the fixed sizes of the firmware and of [`zoh`]
/// (`SMatrix`), and the dynamic ones of the analysis (`DMatrix`, as the sampled loop's
/// discretization calls it), one algorithm for both. The series stops once the bound on a
/// term is below rounding (`n ‖x‖₁^k / k! <= 1e-17`, which bounds `n max|x^k / k!|`; with
/// `‖x‖₁ <= 1/2` the remaining terms sum to less than that term), at most 20 terms.
pub fn hold<T: RealField + Copy, D: Dim>(a: &OMatrix<T, D, D>, h: T) -> Option<Hold<T, D>>
where
    DefaultAllocator: Allocator<D, D>,
{
    if !(h.is_finite() && h > T::zero()) {
        return None;
    }
    let (rows, cols) = a.shape_generic();
    let n = a.nrows();
    let ah = a * h;
    let s = halvings(&ah)?;
    let scale = c::<T>(half_pow(s));
    let x = ah * scale;
    let t = h * scale;
    let id = OMatrix::<T, D, D>::identity_generic(rows, cols);
    // Phi = sum x^k / k!, Psi = t sum x^k / (k+1)!
    let mut term = id.clone(); // x^k / k!
    let mut phi = id.clone();
    let mut psi = id.clone(); // sum x^k / (k+1)!, times t below
    // The truncation bound, a scalar: `‖x^k / k!‖₁ <= ‖x‖₁^k / k!` (no pass over the matrix
    // per term, which costs the firmware more than the terms it saves).
    let (below, r) = (c::<T>(1e-17), norm1(&x));
    let mut bound = T::one();
    for k in 1..20 {
        term = &term * &x * c::<T>(1.0 / k as f64);
        phi += &term;
        psi += &term * c::<T>(1.0 / (k + 1) as f64);
        bound = bound * r * c::<T>(1.0 / k as f64);
        if bound * c::<T>(n as f64) <= below {
            break;
        }
    }
    let mut psi = psi * t;
    for _ in 0..s {
        psi = (&id + &phi) * &psi;
        phi = &phi * &phi;
    }
    Some((phi, psi))
}

/// One step of `x[k+1] = Ad x[k] + Bd u[k]`.
pub fn step<T: RealField + Copy, const N: usize, const M: usize>(
    ad: &SMatrix<T, N, N>,
    bd: &SMatrix<T, N, M>,
    x: &SVector<T, N>,
    u: &SVector<T, M>,
) -> SVector<T, N> {
    ad * x + bd * u
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Matrix2, SMatrix};

    fn sample() -> SMatrix<f64, 4, 4> {
        SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, //
            -3.0, 1.0, -0.2, 0.05, //
            1.0, -2.0, 0.05, -0.1,
        ])
    }

    #[test]
    fn pade_matches_nalgebra_exp() {
        for scale in [1e-3, 0.1, 1.0, 7.0, 40.0] {
            let a = sample() * scale;
            let ours = expm(&a).unwrap();
            let theirs = a.exp();
            let rel = (ours - theirs).amax() / theirs.amax();
            assert!(rel < 1e-13, "scale {scale}: {rel:e}");
        }
    }

    #[test]
    fn zoh_matches_the_augmented_exponential() {
        let a = sample();
        let b = SMatrix::<f64, 4, 2>::from_row_slice(&[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.3, 1.0]);
        for h in [1e-3, 0.01, 0.5, 3.0] {
            let (ad, bd) = zoh(&a, &b, h).unwrap();
            // exp([[A, B], [0, 0]] h) = [[Ad, Bd], [0, I]].
            let mut aug = DMatrix::zeros(6, 6);
            aug.view_mut((0, 0), (4, 4)).copy_from(&(a * h));
            aug.view_mut((0, 4), (4, 2)).copy_from(&(b * h));
            let e = aug.exp();
            let rel_a = (e.view((0, 0), (4, 4)) - ad).amax() / ad.amax();
            let rel_b = (e.view((0, 4), (4, 2)) - bd).amax() / bd.amax();
            assert!(rel_a < 1e-12 && rel_b < 1e-12, "h {h}: {rel_a:e} {rel_b:e}");
        }
    }

    #[test]
    fn singular_a_is_fine() {
        // A double integrator: Ad = [[1, h], [0, 1]], Bd = [h^2/2, h].
        let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
        let (ad, bd) = zoh(&a, &b, 0.1).unwrap();
        assert!((ad - Matrix2::new(1.0, 0.1, 0.0, 1.0)).amax() < 1e-15);
        assert!((bd - SMatrix::<f64, 2, 1>::new(0.005, 0.1)).amax() < 1e-15);
    }

    #[test]
    fn bad_input_is_none() {
        let mut a = sample();
        a[(0, 0)] = f64::NAN;
        assert!(expm(&a).is_none());
        let b = SMatrix::<f64, 4, 1>::zeros();
        assert!(zoh(&sample(), &b, -1.0).is_none());
        assert!(zoh(&a, &b, 0.1).is_none());
    }

    #[test]
    fn works_in_f32() {
        let a = sample().cast::<f32>();
        let e = expm(&a).unwrap();
        let reference = sample().exp();
        let rel = (e.cast::<f64>() - reference).amax() / reference.amax();
        assert!(rel < 1e-5, "{rel:e}");
    }
}
