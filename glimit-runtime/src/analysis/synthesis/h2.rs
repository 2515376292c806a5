//! H2-optimal output feedback for a generalized plant.
//!
//! The generalized plant maps the exogenous inputs `w` and the control `u` to the weighted
//! outputs `z` and the measurements `y`:
//!
//! ```text
//! x' = A x + B1 w + B2 u
//! z  = C1 x + D11 w + D12 u
//! y  = C2 x + D21 w + D22 u
//! ```
//!
//! The controller minimizing the H2 norm of `w -> z` (with `D11 = 0`, `D12` of full column
//! rank, `D21` of full row rank, and no invariant zero on the imaginary axis) is an observer
//! with state feedback (Doyle, Glover, Khargonekar & Francis 1989; Zhou, Doyle & Glover,
//! *Robust and Optimal Control*, ch. 14), from two Riccati equations with `R1 = D12' D12`,
//! `R2 = D21 D21'`:
//!
//! ```text
//! control: (A - B2 R1^-1 D12' C1)' X + X (A - B2 R1^-1 D12' C1) - X B2 R1^-1 B2' X
//!          + C1' (I - D12 R1^-1 D12') C1 = 0,          F = -R1^-1 (B2' X + D12' C1)
//! filter:  (A - B1 D21' R2^-1 C2) Y + Y (A - B1 D21' R2^-1 C2)' - Y C2' R2^-1 C2 Y
//!          + B1 (I - D21' R2^-1 D21) B1' = 0,          L = -(Y C2' + B1 D21') R2^-1
//! K:       xk' = (A + B2 F + L C2 + L D22 F) xk - L y,   u = F xk
//! ```
//!
//! and the optimal norm is `trace(B1' X B1) + trace(R1 F Y F')` (squared), which the tests
//! hold against the closed loop's own norm from its Lyapunov equation.

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix};

use super::Lti;
use super::sign::{SolveError, care, symmetric};

/// A generalized plant (module docs).
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // the matrices of the module docs' state-space form
pub struct Generalized {
    pub a: DMatrix<f64>,
    pub b1: DMatrix<f64>,
    pub b2: DMatrix<f64>,
    pub c1: DMatrix<f64>,
    pub c2: DMatrix<f64>,
    pub d11: DMatrix<f64>,
    pub d12: DMatrix<f64>,
    pub d21: DMatrix<f64>,
    pub d22: DMatrix<f64>,
}

/// The H2-optimal controller and what it was built from.
#[derive(Clone, Debug, PartialEq)]
pub struct H2Design {
    /// The controller `y -> u`, strictly proper, of the plant's order.
    pub controller: Lti,
    /// The control Riccati solution.
    pub x: DMatrix<f64>,
    /// The filter Riccati solution.
    pub y: DMatrix<f64>,
    /// The state feedback `u = F x`.
    pub f: DMatrix<f64>,
    /// The observer gain.
    pub l: DMatrix<f64>,
    /// The optimal H2 norm of `w -> z`, from the Riccati solutions.
    pub norm: f64,
}

/// Why no H2 controller exists for a generalized plant.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum H2Error {
    /// The blocks do not conform.
    #[error("the generalized plant's blocks do not conform")]
    Dimensions,
    /// `D11` is not zero: the H2 norm of `w -> z` is infinite for every controller.
    #[error("D11 is not zero: the H2 norm is infinite")]
    Feedthrough,
    /// `D12` is rank-deficient: some control direction costs nothing.
    #[error("D12 does not have full column rank: some control is free")]
    FreeControl,
    /// `D21` is rank-deficient: some measurement is noiseless.
    #[error("D21 does not have full row rank: some measurement is noiseless")]
    ExactMeasurement,
    /// The control Riccati equation has no stabilizing solution.
    #[error("control Riccati equation: {0}")]
    Control(SolveError),
    /// The filter Riccati equation has no stabilizing solution.
    #[error("filter Riccati equation: {0}")]
    Filter(SolveError),
}

impl H2Design {
    /// The closed loop's poles on the plant `p` it was designed for, by the separation
    /// principle: the eigenvalues of `A + B2 F` and of `A + L C2` (each of the plant's order,
    /// far better conditioned than the closed loop of twice the order whose eigenvalues they
    /// are). Computed on demand: the reference's search synthesizes many and exports one.
    pub fn poles(&self, p: &Generalized) -> Vec<Complex<f64>> {
        let mut poles = Vec::new();
        for m in [&p.a + &p.b2 * &self.f, &p.a + &self.l * &p.c2] {
            if let Ok(e) = crate::analysis::eigen::eigenvalues(&crate::analysis::eigen::balance(&m))
            {
                poles.extend(e);
            }
        }
        poles
    }
}

impl Generalized {
    /// The numbers of states, exogenous inputs, controls, weighted outputs and measurements.
    pub fn dimensions(&self) -> (usize, usize, usize, usize, usize) {
        (
            self.a.nrows(),
            self.b1.ncols(),
            self.b2.ncols(),
            self.c1.nrows(),
            self.c2.nrows(),
        )
    }

    fn conforms(&self) -> bool {
        let (n, nw, nu, nz, ny) = self.dimensions();
        self.a.shape() == (n, n)
            && self.b1.nrows() == n
            && self.b2.nrows() == n
            && self.c1.ncols() == n
            && self.c2.ncols() == n
            && self.d11.shape() == (nz, nw)
            && self.d12.shape() == (nz, nu)
            && self.d21.shape() == (ny, nw)
            && self.d22.shape() == (ny, nu)
    }

    /// The closed loop `w -> z` with a strictly proper controller `y -> u`.
    pub fn close(&self, k: &Lti) -> Lti {
        let (n, _, _, _, _) = self.dimensions();
        let nk = k.order();
        let mut a = DMatrix::zeros(n + nk, n + nk);
        a.view_mut((0, 0), (n, n)).copy_from(&self.a);
        a.view_mut((0, n), (n, nk)).copy_from(&(&self.b2 * &k.c));
        a.view_mut((n, 0), (nk, n)).copy_from(&(&k.b * &self.c2));
        a.view_mut((n, n), (nk, nk))
            .copy_from(&(&k.a + &k.b * &self.d22 * &k.c));
        let mut b = DMatrix::zeros(n + nk, self.b1.ncols());
        b.view_mut((0, 0), self.b1.shape()).copy_from(&self.b1);
        b.view_mut((n, 0), (nk, self.b1.ncols()))
            .copy_from(&(&k.b * &self.d21));
        let mut c = DMatrix::zeros(self.c1.nrows(), n + nk);
        c.view_mut((0, 0), self.c1.shape()).copy_from(&self.c1);
        c.view_mut((0, n), (self.c1.nrows(), nk))
            .copy_from(&(&self.d12 * &k.c));
        Lti {
            a,
            b,
            c,
            d: self.d11.clone(),
        }
    }
}

/// The H2-optimal controller of `p` (module docs).
///
/// The equations are solved on an equivalent, better-scaled plant: the states scaled by
/// powers of two that balance the rows and columns of `[[A, B], [C, 0]]` (as SLICOT's TB01ID
/// does), the controls and measurements normalized (`u = L1^-T u~`, `y~ = L2^-1 y` with
/// `R1 = L1 L1'`, `R2 = L2 L2'`, so that `D12~' D12~ = I`, `D21~ D21~' = I`). Every result
/// is mapped back to `p`'s own coordinates and units.
pub fn h2syn(p: &Generalized) -> Result<H2Design, H2Error> {
    if !p.conforms() {
        return Err(H2Error::Dimensions);
    }
    if p.d11.iter().any(|x| *x != 0.0) {
        return Err(H2Error::Feedthrough);
    }
    let (_, _, nu, _, ny) = p.dimensions();
    let Scaled {
        plant: q,
        d,
        d_inv,
        l1_inv_t,
        l2_inv,
    } = scaled(p)?;
    let normalized = normalized_h2syn(&q)?;
    // Back: x = D x~, u = L1^-T u~, y~ = L2^-1 y.
    let k = &normalized.controller;
    let controller = Lti {
        a: &d * &k.a * &d_inv,
        b: &d * &k.b * &l2_inv,
        c: &l1_inv_t * &k.c * &d_inv,
        d: DMatrix::zeros(nu, ny),
    };
    let f = &l1_inv_t * &normalized.f * &d_inv;
    let l = &d * &normalized.l * &l2_inv;
    Ok(H2Design {
        controller,
        x: &d_inv * &normalized.x * &d_inv,
        y: &d * &normalized.y * &d,
        f,
        l,
        norm: normalized.norm,
    })
}

/// The equivalent plant [`h2syn`] solves, and the maps back to the original.
#[derive(Clone, Debug, PartialEq)]
pub struct Scaled {
    /// The plant with its states balanced (`x = D x~`) and its controls and measurements
    /// normalized (`u = L1^-T u~`, `y~ = L2^-1 y`): `D12~' D12~ = I`, `D21~ D21~' = I`.
    /// The same closed loops, norms and poles as the original for the controllers mapped
    /// back: any solver may take it instead.
    pub plant: Generalized,
    /// `D`.
    pub d: DMatrix<f64>,
    /// `D^-1`.
    pub d_inv: DMatrix<f64>,
    /// `L1^-T`.
    pub l1_inv_t: DMatrix<f64>,
    /// `L2^-1`.
    pub l2_inv: DMatrix<f64>,
}

/// [`Scaled`] of `p` (the checks of [`h2syn`] on `D12` and `D21` first).
pub fn scaled(p: &Generalized) -> Result<Scaled, H2Error> {
    let l1 = cholesky_lower(&(p.d12.transpose() * &p.d12)).ok_or(H2Error::FreeControl)?;
    let l2 = cholesky_lower(&(&p.d21 * p.d21.transpose())).ok_or(H2Error::ExactMeasurement)?;
    let l1_inv_t = l1
        .clone()
        .try_inverse()
        .ok_or(H2Error::FreeControl)?
        .transpose();
    let l2_inv = l2.try_inverse().ok_or(H2Error::ExactMeasurement)?;
    // The states balanced with the inputs and outputs counted (TB01ID's scaling).
    let scale = crate::analysis::eigen::balancing_with(&p.a, &[&p.b1, &p.b2], &[&p.c1, &p.c2]);
    let (d, d_inv) = (
        DMatrix::from_diagonal(&scale),
        DMatrix::from_diagonal(&scale.map(|x| 1.0 / x)),
    );
    let plant = Generalized {
        a: &d_inv * &p.a * &d,
        b1: &d_inv * &p.b1,
        b2: &d_inv * &p.b2 * &l1_inv_t,
        c1: &p.c1 * &d,
        c2: &l2_inv * &p.c2 * &d,
        d11: p.d11.clone(),
        d12: &p.d12 * &l1_inv_t,
        d21: &l2_inv * &p.d21,
        d22: &l2_inv * &p.d22 * &l1_inv_t,
    };
    Ok(Scaled {
        plant,
        d,
        d_inv,
        l1_inv_t,
        l2_inv,
    })
}

/// [`h2syn`]'s equations (module docs) with `R1 = I`, `R2 = I`.
fn normalized_h2syn(p: &Generalized) -> Result<H2Design, H2Error> {
    let (_, nw, nu, nz, ny) = p.dimensions();
    // Control.
    let ax = &p.a - &p.b2 * p.d12.transpose() * &p.c1;
    let gx = &p.b2 * p.b2.transpose();
    let qx = p.c1.transpose() * (DMatrix::identity(nz, nz) - &p.d12 * p.d12.transpose()) * &p.c1;
    let x = care(&ax, &symmetric(&gx), &symmetric(&qx)).map_err(H2Error::Control)?;
    let f = -(p.b2.transpose() * &x + p.d12.transpose() * &p.c1);
    // Filter: the dual equation.
    let ay = &p.a - &p.b1 * p.d21.transpose() * &p.c2;
    let gy = p.c2.transpose() * &p.c2;
    let qy = &p.b1 * (DMatrix::identity(nw, nw) - p.d21.transpose() * &p.d21) * p.b1.transpose();
    let y = care(&ay.transpose(), &symmetric(&gy), &symmetric(&qy)).map_err(H2Error::Filter)?;
    let l = -(&y * p.c2.transpose() + &p.b1 * p.d21.transpose());
    let controller = Lti {
        a: &p.a + &p.b2 * &f + &l * &p.c2 + &l * &p.d22 * &f,
        b: -&l,
        c: f.clone(),
        d: DMatrix::zeros(nu, ny),
    };
    let squared = (p.b1.transpose() * &x * &p.b1).trace() + (&f * &y * f.transpose()).trace();
    Ok(H2Design {
        controller,
        norm: libm::sqrt(squared.max(0.0)),
        x,
        y,
        f,
        l,
    })
}

/// `L` lower triangular with `L L' = m`, for a symmetric positive definite `m`; `None` when
/// it is not (numerically) positive definite.
fn cholesky_lower(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let largest = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let smallest = m.clone().symmetric_eigenvalues().min();
    if !(largest > 0.0 && smallest > 1e-12 * largest) {
        return None;
    }
    m.clone().cholesky().map(|c| c.l())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::synthesis::sign::tests::pseudo_random;

    fn random_plant(seed: u64) -> Generalized {
        let (n, nw, nu, ny) = (7, 3, 2, 2);
        let nz = 4;
        let a = pseudo_random(n, n, seed) * 2.0;
        let b1 = pseudo_random(n, nw, seed + 1);
        let b2 = pseudo_random(n, nu, seed + 2);
        let mut c1 = DMatrix::zeros(nz, n);
        c1.view_mut((0, 0), (2, n))
            .copy_from(&pseudo_random(2, n, seed + 3));
        let mut d12 = DMatrix::zeros(nz, nu);
        d12.view_mut((2, 0), (2, 2))
            .copy_from(&(DMatrix::identity(2, 2) * 0.3 + pseudo_random(2, 2, seed + 4) * 0.1));
        // Cross terms in both: a weighted output that sees the state and the control at once,
        // and measurement noise correlated with the process input.
        c1.view_mut((3, 0), (1, n))
            .copy_from(&(pseudo_random(1, n, seed + 5) * 0.5));
        let c2 = pseudo_random(ny, n, seed + 6);
        let mut d21 = pseudo_random(ny, nw, seed + 7) * 0.2;
        d21[(0, 1)] += 0.5;
        d21[(1, 2)] += 0.5;
        Generalized {
            a,
            b1,
            b2,
            c1,
            c2,
            d11: DMatrix::zeros(nz, nw),
            d12,
            d21,
            d22: pseudo_random(ny, nu, seed + 8) * 0.3,
        }
    }

    #[test]
    fn the_riccati_norm_is_the_closed_loops_own_h2_norm() {
        for seed in 0..5 {
            let p = random_plant(10 * seed);
            let design = h2syn(&p).unwrap();
            let cl = p.close(&design.controller);
            assert!(cl.is_stable(), "seed {seed}");
            let direct = cl.h2_norm();
            // The gains in the plant's own coordinates: the controller is the observer
            // `A + B2 F + L C2 + L D22 F`, `-L`, `F`.
            let k = &design.controller;
            assert!((&k.b + &design.l).norm() <= 1e-12 * k.b.norm());
            assert!((&k.c - &design.f).norm() <= 1e-12 * k.c.norm());
            // The poles by separation are the closed loop's.
            let mut ours: Vec<_> = design.poles(&p);
            let theirs = crate::analysis::eigen::eigenvalues(&cl.a).unwrap();
            assert_eq!(ours.len(), theirs.len());
            for z in &theirs {
                let (i, d) = ours
                    .iter()
                    .enumerate()
                    .map(|(i, p)| (i, (p - z).norm()))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap();
                assert!(
                    d < 1e-8 * (1.0 + z.norm()),
                    "seed {seed}: {z} unmatched ({d:e})"
                );
                ours.remove(i);
            }
            assert!(
                (direct - design.norm).abs() < 1e-9 * design.norm,
                "seed {seed}: {direct} vs {}",
                design.norm
            );
        }
    }

    #[test]
    fn no_other_controller_does_better() {
        // The optimum against perturbations of its own matrices: each raises the norm (or
        // destabilizes), and the closed loop of the optimum is the smallest.
        let p = random_plant(3);
        let design = h2syn(&p).unwrap();
        for (k, seed) in (0..8).map(|k| (k, 500 + k)) {
            let mut other = design.controller.clone();
            let scale = 1e-3 * other.a.norm();
            match k % 3 {
                0 => other.a += pseudo_random(7, 7, seed) * scale,
                1 => other.b += pseudo_random(7, 2, seed) * 1e-3 * other.b.norm(),
                _ => other.c += pseudo_random(2, 7, seed) * 1e-3 * other.c.norm(),
            }
            assert!(p.close(&other).h2_norm() > design.norm, "perturbation {k}");
        }
    }

    #[test]
    fn a_plant_the_theory_excludes_is_refused_by_name() {
        let p = random_plant(0);
        let mut d11 = p.clone();
        d11.d11[(0, 0)] = 1.0;
        assert_eq!(h2syn(&d11), Err(H2Error::Feedthrough));
        let mut free = p.clone();
        free.d12.fill(0.0);
        assert_eq!(h2syn(&free), Err(H2Error::FreeControl));
        let mut exact = p.clone();
        exact.d21.row_mut(1).fill(0.0);
        assert_eq!(h2syn(&exact), Err(H2Error::ExactMeasurement));
        let mut wrong = p;
        wrong.c2 = DMatrix::zeros(2, 3);
        assert_eq!(h2syn(&wrong), Err(H2Error::Dimensions));
    }
}
