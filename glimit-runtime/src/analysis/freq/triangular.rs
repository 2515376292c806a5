//! The frequency response from a real Schur form: `C (j w I - A)^-1 B + D` with
//! `A = D Q T Q^T D^-1` ([`RealSchur`]), each frequency one back substitution in the
//! quasi-triangular `j w I - T`, whose entries off the diagonal stay real.

use alloc::vec::Vec;

use nalgebra::{Complex, ComplexField, DMatrix};

use super::{largest_off_diagonal, row_major};
use crate::analysis::eigen::RealSchur;

/// A state-space system `(A, B, C, D)` in the coordinates of a real Schur form of `A`: each
/// frequency costs one back substitution in `j w I - T` (no elimination, and real products
/// off the diagonal: about half the arithmetic of [`super::Hessenberg::at`]'s solve, and no
/// working copy of the matrix), and below [`REFINE_BELOW`] of the fastest pole one step of
/// iterative refinement against the Schur form's own backward error.
#[derive(Clone, Debug, PartialEq)]
pub struct Triangular {
    /// The number of states.
    n: usize,
    /// `T`, row-major (`t[i * n + j]`), upper quasi-triangular.
    t: Vec<f64>,
    /// The first row of each diagonal block (1x1 or 2x2), in order.
    blocks: Vec<usize>,
    /// `Q^T D^-1 B`, row-major (`n x k`).
    b: Vec<f64>,
    /// `C D Q`, row-major (`p x n`).
    c: Vec<f64>,
    d: DMatrix<f64>,
    /// The Schur form's backward error in its own coordinates, `W = Q^T (A~ Q - Q T)`,
    /// `A~ = D^-1 A D` (row-major): what `T` leaves out of `Q^T A~ Q`.
    w: Vec<f64>,
    /// The angular frequency (rad/s) below which [`Triangular::at`] refines.
    refine_below: f64,
    /// The largest |t_ij| off the diagonal: with the diagonal's |j w - t_ii|, the largest
    /// modulus of `j w I - T`, the scale of the singularity test.
    off_diagonal: f64,
}

/// [`Triangular::at`] refines its solve at angular frequencies below this fraction of the
/// largest eigenvalue modulus. A Schur form is exact for `A + E` with `|E|` about `eps |A|`:
/// far below the fastest pole that is large against `j w I - A` near the slow poles, and the
/// g-LIMIT loops' transmissibility lost up to 1e-8 of its value at 1 mHz without the
/// refinement (3e-4 left 6e-11 just above it; docs/analysis.md, "Frequency response").
pub const REFINE_BELOW: f64 = 1e-3;

/// `out[j] += sum_l coefficients[l] x[l * k + j]` for the `k` columns of the row-major `x`
/// (`k` = 3, the base acceleration's axes, unrolled).
fn accumulate(coefficients: &[f64], x: &[Complex<f64>], out: &mut [Complex<f64>]) {
    let k = out.len();
    if k == 3 {
        let mut acc = [out[0], out[1], out[2]];
        for (c, xl) in coefficients.iter().zip(x.chunks_exact(3)) {
            acc[0] += xl[0] * *c;
            acc[1] += xl[1] * *c;
            acc[2] += xl[2] * *c;
        }
        out.copy_from_slice(&acc);
    } else {
        for (c, xl) in coefficients.iter().zip(x.chunks_exact(k)) {
            for (o, v) in out.iter_mut().zip(xl) {
                *o += v * *c;
            }
        }
    }
}

impl Triangular {
    /// `(A, B, C, D)` in the coordinates of `schur`, a decomposition of `A`; `None` when
    /// `schur` is not accurate to machine precision ([`RealSchur::is_exact`]) or `T` is not
    /// quasi-triangular (the caller then solves in Hessenberg form: never a less accurate
    /// response).
    pub fn new(
        a: &DMatrix<f64>,
        schur: &RealSchur,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        d: &DMatrix<f64>,
    ) -> Option<Triangular> {
        let n = schur.t.nrows();
        if !schur.is_exact() || a.shape() != (n, n) || b.nrows() != n || c.ncols() != n {
            return None;
        }
        let t = &schur.t;
        // Quasi-triangular: nothing below the first sub-diagonal, and no two sub-diagonal
        // entries in a row (the blocks are 1x1 or 2x2).
        let mut blocks = Vec::with_capacity(n);
        let mut i = 0;
        while i < n {
            if (i + 2..n).any(|r| t[(r, i)] != 0.0) {
                return None;
            }
            blocks.push(i);
            if i + 1 < n && t[(i + 1, i)] != 0.0 {
                if i + 2 < n && t[(i + 2, i + 1)] != 0.0 {
                    return None;
                }
                i += 2;
            } else {
                i += 1;
            }
        }
        let (s, q) = (&schur.balancing, &schur.q);
        let balanced = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * s[j] / s[i]);
        let w = q.transpose() * (&balanced * q - q * t);
        let b = DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] / s[i]);
        let c = DMatrix::from_fn(c.nrows(), n, |i, j| c[(i, j)] * s[j]);
        let fastest = schur
            .eigenvalues
            .iter()
            .map(|l| l.modulus())
            .fold(0.0, f64::max);
        Some(Triangular {
            n,
            t: row_major(t),
            blocks,
            b: row_major(&(q.transpose() * &b)),
            c: row_major(&(c * q)),
            d: d.clone(),
            w: row_major(&w),
            refine_below: REFINE_BELOW * fastest,
            off_diagonal: largest_off_diagonal(t),
        })
    }

    /// `C (j w I - A)^-1 B + D` at `hz`, or `None` where `j w` is (numerically) an eigenvalue
    /// or the result is not finite.
    ///
    /// `x = (j w I - T)^-1 Q^T D^-1 B` by back substitution; below
    /// [`REFINE_BELOW`] times the fastest pole, one step of iterative refinement,
    /// `x += (j w I - T)^-1 W x` (the residual of `(j w I - T - W) x = Q^T D^-1 B`, the system
    /// the Schur form stands for); then `C D Q x + D`.
    pub fn at(&self, hz: f64) -> Option<DMatrix<Complex<f64>>> {
        let (n, k, p) = (self.n, self.d.ncols(), self.d.nrows());
        let zero = Complex::new(0.0, 0.0);
        let w = core::f64::consts::TAU * hz;
        let mut x: Vec<Complex<f64>> = self.b.iter().map(|b| Complex::new(*b, 0.0)).collect();
        self.solve(w, &mut x)?;
        if w < self.refine_below {
            let mut r = alloc::vec![zero; n * k];
            for (i, row) in r.chunks_exact_mut(k).enumerate() {
                accumulate(&self.w[i * n..(i + 1) * n], &x, row);
            }
            self.solve(w, &mut r)?;
            for (x, d) in x.iter_mut().zip(&r) {
                *x += d;
            }
        }
        let mut g = DMatrix::from_fn(p, k, |i, j| Complex::new(self.d[(i, j)], 0.0));
        let mut row = alloc::vec![zero; k];
        for i in 0..p {
            for (j, v) in row.iter_mut().enumerate() {
                *v = g[(i, j)];
            }
            accumulate(&self.c[i * n..(i + 1) * n], &x, &mut row);
            for (j, v) in row.iter().enumerate() {
                g[(i, j)] = *v;
            }
        }
        g.iter()
            .all(|z| z.re.is_finite() && z.im.is_finite())
            .then_some(g)
    }

    /// `x = (j w I - T)^-1 x` in place (`x` row-major `n x k`), block by block from the last:
    /// `x_i = (j w - t_ii)^-1 (x_i + sum_{l > i} t_il x_l)`, a 2x2 block by Gaussian
    /// elimination with partial pivoting. A pivot (or a 2x2 block's second pivot) at most
    /// 1e-14 of the largest modulus of `j w I - T` is singular (`None`), as in
    /// [`super::Hessenberg::at`].
    fn solve(&self, w: f64, x: &mut [Complex<f64>]) -> Option<()> {
        let (n, k) = (self.n, self.d.ncols());
        let diagonal = |i: usize| Complex::new(-self.t[i * n + i], w);
        let scale_sq = (0..n)
            .map(|i| diagonal(i).norm_sqr())
            .fold(self.off_diagonal * self.off_diagonal, f64::max);
        let tiny_sq = 1e-28 * scale_sq; // (1e-14 scale)^2
        let singular = |z: Complex<f64>| {
            let q = z.norm_sqr();
            q.is_nan() || q <= tiny_sq
        };
        // x_i += sum_{l >= from} t_il x_l, for every column.
        let gather = |x: &mut [Complex<f64>], i: usize, from: usize| {
            let (head, tail) = x.split_at_mut(from * k);
            accumulate(
                &self.t[i * n + from..(i + 1) * n],
                tail,
                &mut head[i * k..(i + 1) * k],
            );
        };
        for (b, &i) in self.blocks.iter().enumerate().rev() {
            let size = self.blocks.get(b + 1).unwrap_or(&n) - i;
            gather(x, i, i + size);
            if size == 1 {
                let pivot = diagonal(i);
                if singular(pivot) {
                    return None;
                }
                let inv = Complex::new(1.0, 0.0) / pivot;
                for xi in &mut x[i * k..(i + 1) * k] {
                    *xi *= inv;
                }
                continue;
            }
            gather(x, i + 1, i + 2);
            // [[a, b], [c, d]] [x_i; x_i+1] = [r; s], the equations swapped when |c| > |a|.
            let (mut a, mut bb) = (diagonal(i), Complex::new(-self.t[i * n + i + 1], 0.0));
            let (mut c, mut d) = (Complex::new(-self.t[(i + 1) * n + i], 0.0), diagonal(i + 1));
            let swapped = c.norm_sqr() > a.norm_sqr();
            if swapped {
                core::mem::swap(&mut a, &mut c);
                core::mem::swap(&mut bb, &mut d);
            }
            if singular(a) {
                return None;
            }
            let f = c / a;
            let d2 = d - f * bb;
            if singular(d2) {
                return None;
            }
            let (inv_a, inv_d2) = (Complex::new(1.0, 0.0) / a, Complex::new(1.0, 0.0) / d2);
            let (top, bottom) = x.split_at_mut((i + 1) * k);
            for (first, second) in top[i * k..].iter_mut().zip(&mut bottom[..k]) {
                let (r, s) = if swapped {
                    (*second, *first)
                } else {
                    (*first, *second)
                };
                let x2 = (s - f * r) * inv_d2;
                *first = (r - bb * x2) * inv_a;
                *second = x2;
            }
        }
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::freq::Hessenberg;
    use nalgebra::ComplexField;

    fn dense(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        d: &DMatrix<f64>,
        hz: f64,
    ) -> DMatrix<Complex<f64>> {
        let z = |m: &DMatrix<f64>| m.map(|x| Complex::new(x, 0.0));
        let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
        let m = DMatrix::<Complex<f64>>::identity(a.nrows(), a.nrows()) * jw - z(a);
        z(c) * m.lu().solve(&z(b)).unwrap() + z(d)
    }

    fn largest(m: &DMatrix<Complex<f64>>) -> f64 {
        m.iter().map(|z| z.modulus()).fold(0.0, f64::max)
    }

    /// Two lightly damped pairs (2x2 blocks), a real pole and a pair of real poles 1e-6
    /// apart, coupled, in a basis that mixes them; 3 inputs, 2 outputs, feedthrough.
    fn system() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let mut a = DMatrix::zeros(7, 7);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -3.0;
        a[(1, 1)] = -0.02;
        a[(2, 3)] = 1.0;
        a[(3, 2)] = -400.0;
        a[(3, 3)] = -0.4;
        a[(4, 4)] = -0.05;
        a[(5, 5)] = -2.0;
        a[(6, 6)] = -2.000002;
        a[(1, 2)] = 0.7;
        a[(4, 0)] = 0.3;
        a[(5, 6)] = 5.0;
        let mix = DMatrix::from_fn(7, 7, |i, j| {
            if i == j {
                1.0
            } else {
                0.1 * ((i * 7 + j) as f64).sin()
            }
        });
        let a = &mix * a * mix.clone().try_inverse().unwrap();
        let b = DMatrix::from_fn(7, 3, |i, j| ((i + 2 * j) as f64).cos());
        let c = DMatrix::from_fn(2, 7, |i, j| ((3 * i + j) as f64).sin());
        let d = DMatrix::from_fn(2, 3, |i, j| 0.1 * (i + j) as f64);
        (a, b, c, d)
    }

    #[test]
    fn the_schur_response_matches_the_dense_solve_and_the_hessenberg_one() {
        let (a, b, c, d) = system();
        let schur = RealSchur::new(&a).unwrap();
        let t = Triangular::new(&a, &schur, &b, &c, &d).expect("exact and quasi-triangular");
        // Both kinds of block are there: the test covers the 2x2 solve.
        assert!(t.blocks.len() < 7 && t.blocks.len() > 3, "{:?}", t.blocks);
        let h = Hessenberg::new(&a, &b, &c, &d);
        let mut hz = 1e-4;
        while hz < 1e3 {
            for f in [hz, 0.2757, 3.183, 0.2756] {
                let exact = dense(&a, &b, &c, &d, f);
                let ours = t.at(f).unwrap();
                let err = largest(&(ours - &exact));
                assert!(err <= 1e-12 * largest(&exact), "{f} Hz: {err:e}");
                let theirs = h.at(f).unwrap();
                let err = largest(&(theirs - &exact));
                assert!(err <= 1e-12 * largest(&exact), "{f} Hz: {err:e}");
            }
            hz *= 1.7;
        }
    }

    #[test]
    fn a_pole_on_the_axis_is_singular_and_an_inexact_form_is_refused() {
        // Undamped pair at 1 rad/s and an integrator.
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let (b, c) = (
            DMatrix::from_element(3, 1, 1.0),
            DMatrix::from_element(1, 3, 1.0),
        );
        let d = DMatrix::zeros(1, 1);
        let mut schur = RealSchur::new(&a).unwrap();
        let t = Triangular::new(&a, &schur, &b, &c, &d).unwrap();
        assert!(t.at(0.0).is_none(), "the integrator");
        assert!(t.at(1.0 / core::f64::consts::TAU).is_none(), "the pair");
        assert!(t.at(0.1).is_some());
        // A decomposition at a looser threshold is not used.
        schur.threshold = 1e-12;
        assert!(Triangular::new(&a, &schur, &b, &c, &d).is_none());
    }

    #[test]
    fn a_matrix_not_quasi_triangular_is_refused() {
        let (a, b, c, d) = system();
        let mut schur = RealSchur::new(&a).unwrap();
        let n = a.nrows();
        schur.t[(n - 1, n - 3)] = 1e-3;
        assert!(Triangular::new(&a, &schur, &b, &c, &d).is_none());
    }
}
