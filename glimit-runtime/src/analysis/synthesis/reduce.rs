//! Balanced truncation: a controller of lower order with a bounded error.
//!
//! A stable system's controllability and observability Gramians `P`, `Q`
//! (`A P + P A' + B B' = 0`, `A' Q + Q A + C' C = 0`) are equal and diagonal in its balanced
//! realization, with the Hankel singular values `sigma_1 >= sigma_2 >= ...` on the diagonal.
//! Keeping the first `r` balanced states gives a stable system whose error is bounded,
//! `||G - G_r||_inf <= 2 (sigma_{r+1} + ... + sigma_n)` (Enns 1984, Glover 1984). The
//! square-root method (Laub et al. 1987) computes it from factors `P = Lp Lp'`,
//! `Q = Lq Lq'` and the SVD `Lq' Lp = U S V'`: `T = Lp V_r S_r^-1/2`,
//! `T_i = S_r^-1/2 U_r' Lq'`, `A_r = T_i A T`, `B_r = T_i B`, `C_r = C T`.
//!
//! An unstable system is split first into its stable and antistable parts with the spectral
//! projector of the sign function, `(I - sign(A)) / 2`: the antistable part is kept whole
//! and only the stable part is truncated.

use alloc::vec::Vec;
use nalgebra::DMatrix;

use super::Lti;
use super::sign::{SolveError, lyap, sign};

/// Why a system could not be reduced.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ReduceError {
    /// A Gramian or the stable/antistable split could not be computed.
    #[error("{0}")]
    Solve(#[from] SolveError),
    /// The SVD of a Gramian factor product did not converge.
    #[error("the SVD did not converge")]
    Svd,
    /// The requested order is below the number of antistable states, which are kept.
    #[error("order {order} is below the {unstable} unstable states, which are kept")]
    BelowUnstable {
        /// The order asked for.
        order: usize,
        /// The unstable states.
        unstable: usize,
    },
}

/// The Hankel singular values of a stable system, largest first.
pub fn hankel_singular_values(sys: &Lti) -> Result<Vec<f64>, ReduceError> {
    let (lp, lq) = gramian_factors(&diagonally_balanced(sys))?;
    let svd = (lq.transpose() * lp).svd(false, false);
    let mut s: Vec<f64> = svd.singular_values.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    Ok(s)
}

/// The system split into its stable part and its antistable part, `G = G_s + G_u`
/// (`D` stays with the stable part).
pub fn split(sys: &Lti) -> Result<(Lti, Lti), ReduceError> {
    let n = sys.order();
    let (s, _) = sign(&sys.a)?;
    let stable_projector = (DMatrix::identity(n, n) - &s) * 0.5;
    let unstable_projector = (DMatrix::identity(n, n) + &s) * 0.5;
    let vs = range(&stable_projector)?;
    let vu = range(&unstable_projector)?;
    let (ns, nu) = (vs.ncols(), vu.ncols());
    if ns + nu != n {
        return Err(ReduceError::Solve(SolveError::Singular(0)));
    }
    let mut t = DMatrix::zeros(n, n);
    t.view_mut((0, 0), (n, ns)).copy_from(&vs);
    t.view_mut((0, ns), (n, nu)).copy_from(&vu);
    let ti = t
        .clone()
        .try_inverse()
        .ok_or(ReduceError::Solve(SolveError::Singular(0)))?;
    let a = &ti * &sys.a * &t;
    let b = &ti * &sys.b;
    let c = &sys.c * &t;
    let stable = Lti {
        a: a.view((0, 0), (ns, ns)).into_owned(),
        b: b.rows(0, ns).into_owned(),
        c: c.columns(0, ns).into_owned(),
        d: sys.d.clone(),
    };
    let unstable = Lti {
        a: a.view((ns, ns), (nu, nu)).into_owned(),
        b: b.rows(ns, nu).into_owned(),
        c: c.columns(ns, nu).into_owned(),
        d: DMatrix::zeros(sys.d.nrows(), sys.d.ncols()),
    };
    Ok((stable, unstable))
}

/// `sys` reduced to (at most) `order` states: its antistable part whole, its stable part by
/// balanced truncation (module docs), balanced first ([`diagonally_balanced`]); fewer
/// states when fewer have a Hankel singular value above rounding.
pub fn balanced_truncation(sys: &Lti, order: usize) -> Result<Lti, ReduceError> {
    if order >= sys.order() {
        return Ok(sys.clone());
    }
    Balanced::new(sys)?.truncate(order)
}

/// A system in balanced form, from which every truncation is its leading states.
#[derive(Clone, Debug, PartialEq)]
pub struct Balanced {
    /// The stable part's balanced realization, its states in decreasing Hankel singular
    /// value (only those above 1e-12 of the largest: the others are uncontrollable or
    /// unobservable).
    pub stable: Lti,
    /// The antistable part, kept whole.
    pub unstable: Lti,
    /// The stable part's Hankel singular values, largest first (every one).
    pub hankel: Vec<f64>,
}

impl Balanced {
    /// The balanced form of `sys` (module docs).
    pub fn new(sys: &Lti) -> Result<Balanced, ReduceError> {
        let (stable, unstable) = split(&diagonally_balanced(sys))?;
        let (lp, lq) = gramian_factors(&stable)?;
        let svd = (lq.transpose() * &lp).svd(true, true);
        let (u, vt) = (
            svd.u.ok_or(ReduceError::Svd)?,
            svd.v_t.ok_or(ReduceError::Svd)?,
        );
        let mut order_of: Vec<usize> = (0..svd.singular_values.len()).collect();
        order_of.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
        let hankel: Vec<f64> = order_of.iter().map(|i| svd.singular_values[*i]).collect();
        // States of a Hankel singular value below rounding (1e-12 of the largest) are
        // uncontrollable or unobservable: never kept, whatever the order asked.
        let floor = 1e-12 * svd.singular_values.max();
        let kept: Vec<usize> = order_of
            .into_iter()
            .filter(|i| svd.singular_values[*i] > floor)
            .collect();
        let scale: Vec<f64> = kept
            .iter()
            .map(|i| 1.0 / libm::sqrt(svd.singular_values[*i]))
            .collect();
        let n = stable.order();
        let t = DMatrix::from_fn(n, kept.len(), |row, j| {
            (0..vt.ncols())
                .map(|k| lp[(row, k)] * vt[(kept[j], k)])
                .sum::<f64>()
                * scale[j]
        });
        let lq_t = lq.transpose();
        let ti = DMatrix::from_fn(kept.len(), n, |j, col| {
            (0..u.nrows())
                .map(|k| u[(k, kept[j])] * lq_t[(k, col)])
                .sum::<f64>()
                * scale[j]
        });
        Ok(Balanced {
            stable: Lti {
                a: &ti * &stable.a * &t,
                b: &ti * &stable.b,
                c: &stable.c * &t,
                d: stable.d.clone(),
            },
            unstable,
            hankel,
        })
    }

    /// The truncation to (at most) `order` states: the antistable part and the leading
    /// `order - unstable` balanced states.
    pub fn truncate(&self, order: usize) -> Result<Lti, ReduceError> {
        let nu = self.unstable.order();
        if order < nu {
            return Err(ReduceError::BelowUnstable {
                order,
                unstable: nu,
            });
        }
        let r = (order - nu).min(self.stable.order());
        let s = &self.stable;
        let leading = Lti {
            a: s.a.view((0, 0), (r, r)).into_owned(),
            b: s.b.rows(0, r).into_owned(),
            c: s.c.columns(0, r).into_owned(),
            d: s.d.clone(),
        };
        Ok(sum(&leading, &self.unstable))
    }
}

/// The same system with its states scaled by the powers of two of
/// [`crate::analysis::eigen::balancing`] (`D^-1 A D`, `D^-1 B`, `C D`): a synthesized
/// controller's states differ in scale by many decades, which the Gramians' accuracy does
/// not survive.
pub fn diagonally_balanced(sys: &Lti) -> Lti {
    let d = crate::analysis::eigen::balancing(&sys.a);
    let a = &sys.a;
    Lti {
        a: DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * d[j] / d[i]),
        b: DMatrix::from_fn(sys.b.nrows(), sys.b.ncols(), |i, j| sys.b[(i, j)] / d[i]),
        c: DMatrix::from_fn(sys.c.nrows(), sys.c.ncols(), |i, j| sys.c[(i, j)] * d[j]),
        d: sys.d.clone(),
    }
}

/// The parallel connection `G1 + G2` (same inputs, outputs added).
pub fn sum(g1: &Lti, g2: &Lti) -> Lti {
    let (n1, n2) = (g1.order(), g2.order());
    let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
    a.view_mut((0, 0), (n1, n1)).copy_from(&g1.a);
    a.view_mut((n1, n1), (n2, n2)).copy_from(&g2.a);
    let mut b = DMatrix::zeros(n1 + n2, g1.b.ncols());
    b.view_mut((0, 0), g1.b.shape()).copy_from(&g1.b);
    b.view_mut((n1, 0), g2.b.shape()).copy_from(&g2.b);
    let mut c = DMatrix::zeros(g1.c.nrows(), n1 + n2);
    c.view_mut((0, 0), g1.c.shape()).copy_from(&g1.c);
    c.view_mut((0, n1), g2.c.shape()).copy_from(&g2.c);
    Lti {
        a,
        b,
        c,
        d: &g1.d + &g2.d,
    }
}

/// Factors `Lp`, `Lq` of the Gramians of a stable system, from their symmetric
/// eigendecompositions (they may be singular; negative rounding is clipped to zero).
fn gramian_factors(sys: &Lti) -> Result<(DMatrix<f64>, DMatrix<f64>), ReduceError> {
    let p = lyap(&sys.a, &(&sys.b * sys.b.transpose()))?;
    let q = lyap(&sys.a.transpose(), &(sys.c.transpose() * &sys.c))?;
    Ok((factor(&p), factor(&q)))
}

fn factor(p: &DMatrix<f64>) -> DMatrix<f64> {
    let eig = p.clone().symmetric_eigen();
    let mut l = eig.eigenvectors.clone();
    for (j, lambda) in eig.eigenvalues.iter().enumerate() {
        let s = libm::sqrt(lambda.max(0.0));
        l.column_mut(j).scale_mut(s);
    }
    l
}

/// An orthonormal basis of the range of a projector (its rank by the SVD).
fn range(p: &DMatrix<f64>) -> Result<DMatrix<f64>, ReduceError> {
    let svd = p.clone().svd(true, false);
    let u = svd.u.ok_or(ReduceError::Svd)?;
    let largest = svd.singular_values.max().max(1.0);
    let mut columns: Vec<usize> = (0..svd.singular_values.len())
        .filter(|i| svd.singular_values[*i] > 1e-8 * largest)
        .collect();
    columns.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
    Ok(DMatrix::from_fn(p.nrows(), columns.len(), |i, j| {
        u[(i, columns[j])]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::synthesis::sign::tests::pseudo_random;

    fn stable_random(n: usize, seed: u64) -> Lti {
        let mut a = pseudo_random(n, n, seed) * 3.0;
        let abscissa = crate::analysis::eigen::spectral_abscissa(
            &crate::analysis::eigen::eigenvalues(&a).unwrap(),
        );
        for i in 0..n {
            a[(i, i)] -= abscissa + 0.05 * (1 + i) as f64;
        }
        Lti {
            a,
            b: pseudo_random(n, 2, seed + 1),
            c: pseudo_random(3, n, seed + 2),
            d: pseudo_random(3, 2, seed + 3) * 0.1,
        }
    }

    fn peak_error(g: &Lti, r: &Lti) -> f64 {
        crate::analysis::freq::log_grid(1e-3, 1e3, 40)
            .iter()
            .map(|f| {
                let e = g.response(*f).unwrap() - r.response(*f).unwrap();
                e.svd(false, false).singular_values.max()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_truncation_error_is_within_twice_the_discarded_hankel_values() {
        for seed in [1, 20, 300] {
            let g = stable_random(12, seed);
            let sigma = hankel_singular_values(&g).unwrap();
            for r in [2, 5, 9] {
                let reduced = balanced_truncation(&g, r).unwrap();
                assert_eq!(reduced.order(), r);
                assert!(reduced.is_stable(), "seed {seed}, order {r}");
                let bound = 2.0 * sigma[r..].iter().sum::<f64>();
                let error = peak_error(&g, &reduced);
                assert!(
                    error <= bound * (1.0 + 1e-9),
                    "seed {seed}, order {r}: {error} > {bound}"
                );
                // The bound is not vacuous: the error is at least the first discarded value
                // (a lower bound on any order-r approximation's Hankel-norm error).
                assert!(error >= 0.5 * sigma[r], "seed {seed}, order {r}");
            }
            // The balanced realization's Gramians are the Hankel values.
            let full = balanced_truncation(&g, 11).unwrap();
            let p = lyap(&full.a, &(&full.b * full.b.transpose())).unwrap();
            for i in 0..11 {
                assert!((p[(i, i)] - sigma[i]).abs() < 1e-8 * sigma[0], "{i}");
            }
        }
    }

    #[test]
    fn a_realization_scaled_over_twelve_decades_truncates_as_well() {
        // The same system with its states scaled by 1e-6 .. 1e6: the Gramians of the raw
        // realization span 24 decades, the balanced ones do not.
        let g = stable_random(12, 5);
        let d: Vec<f64> = (0..12).map(|i| libm::pow(10.0, i as f64 - 6.0)).collect();
        let scaled = Lti {
            a: DMatrix::from_fn(12, 12, |i, j| g.a[(i, j)] * d[j] / d[i]),
            b: DMatrix::from_fn(12, 2, |i, j| g.b[(i, j)] / d[i]),
            c: DMatrix::from_fn(3, 12, |i, j| g.c[(i, j)] * d[j]),
            d: g.d.clone(),
        };
        let sigma = hankel_singular_values(&g).unwrap();
        for r in [3, 6, 9] {
            let reduced = balanced_truncation(&scaled, r).unwrap();
            assert!(reduced.is_stable(), "order {r}");
            let bound = 2.0 * sigma[r..].iter().sum::<f64>();
            assert!(
                peak_error(&g, &reduced) <= bound * (1.0 + 1e-6),
                "order {r}"
            );
        }
        // States no input reaches are never kept: two of them, and 11 states asked for.
        let mut deaf = g.clone();
        for i in 0..2 {
            deaf.b.row_mut(i).fill(0.0);
            deaf.a.row_mut(i).fill(0.0);
            deaf.a[(i, i)] = -1.0 - i as f64;
        }
        let hsv = hankel_singular_values(&deaf).unwrap();
        assert!(hsv[10] < 1e-12 * hsv[0], "{hsv:?}");
        let kept = balanced_truncation(&deaf, 11).unwrap();
        assert_eq!(kept.order(), 10);
        assert!(peak_error(&deaf, &kept) < 1e-8 * hsv[0]);
    }

    #[test]
    fn an_unstable_system_keeps_its_unstable_part_whole() {
        let mut g = stable_random(8, 7);
        // Two unstable modes added in parallel.
        let unstable = Lti {
            a: DMatrix::from_row_slice(2, 2, &[0.5, 2.0, -2.0, 0.5]),
            b: pseudo_random(2, 2, 9),
            c: pseudo_random(3, 2, 10),
            d: DMatrix::zeros(3, 2),
        };
        g = sum(&g, &unstable);
        let (s, u) = split(&g).unwrap();
        assert_eq!((s.order(), u.order()), (8, 2));
        assert!(s.is_stable());
        for f in [0.01, 0.3, 5.0] {
            let whole = g.response(f).unwrap();
            let parts = s.response(f).unwrap() + u.response(f).unwrap();
            assert!((whole - parts).norm() < 1e-10 * (1.0 + g.response(f).unwrap().norm()));
        }
        let reduced = balanced_truncation(&g, 5).unwrap();
        assert_eq!(reduced.order(), 5);
        let eig = crate::analysis::eigen::eigenvalues(&reduced.a).unwrap();
        assert_eq!(eig.iter().filter(|l| l.re > 0.0).count(), 2);
        assert_eq!(
            balanced_truncation(&g, 1),
            Err(ReduceError::BelowUnstable {
                order: 1,
                unstable: 2
            })
        );
    }
}
