//! The closed loop as a linear fractional transformation over the uncertainty set (the TM's
//! section 4 factors, generalised to every parameter of an [`UncertaintySet`]).
//!
//! Each parameter `j` moves the plant's matrices `S = [A_p B_2p; C_s D_2s]` by
//! `delta_j * Delta S_j`, `delta_j` in `[-1, 1]` its normalised value, `Delta S_j` the
//! central difference of the exact plant across its range (so for the umbilical stiffness and
//! damping, the actuator gains and the mass, on which `S` is affine in the set's
//! parametrisation, the factorisation is exact; for the centre of mass it is first order, like
//! the TM's eqs. 91-94). Factored by an
//! SVD as `Delta S_j = L_j R_j` (rank `r_j`), it becomes the loop
//!
//! ```text
//! x_p' = A x_p + B_2 u + L_x q        p = R_x x_p + R_u u
//! y_s  = C_s x_p + D_2s u + L_y q     q = Delta p,  Delta = blockdiag(delta_j I_{r_j})
//! ```
//!
//! closed through the controller. [`Lft::m`] is the transfer function `M(s)` from `q` to `p`
//! seen by `Delta`; the closed loop is robustly stable over the box when `det(I - M Delta)`
//! never vanishes on the imaginary axis for any allowed `Delta`, which the structured
//! singular value bounds ([`super::mu`]).

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix};

use super::set::UncertaintySet;
use crate::analysis::control::Controller;
use crate::config::Config;
use crate::error::ModelError;
use crate::matrices::Matrices;

/// Relative singular-value threshold below which a direction of `Delta S_j` is dropped
/// (numerical noise of the central difference).
const RANK_TOLERANCE: f64 = 1e-9;

/// The closed loop `[x_p; x_c]` with the uncertainty channels `q -> p`.
#[derive(Clone, Debug, PartialEq)]
pub struct Lft {
    /// The closed loop's state matrix at the centre of the box.
    pub a: DMatrix<f64>,
    /// From q to the state.
    pub b_q: DMatrix<f64>,
    /// From the state to p.
    pub c_p: DMatrix<f64>,
    /// From q to p (non-zero when a parameter moves B_2p: the actuator gains, the mass).
    pub d_pq: DMatrix<f64>,
    /// The size r_j of each parameter's block, in the set's order.
    pub blocks: Vec<usize>,
}

/// Why the LFT cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LftError {
    /// A point of the box has no model (a mass scale that leaves no mass, say).
    #[error("the plant at {at} cannot be built: {source}")]
    Model {
        /// The point, described.
        at: alloc::string::String,
        /// Why.
        source: ModelError,
    },
    /// The controller's feedthrough makes the loop algebraically singular.
    #[error("the loop u = Dc y_s is algebraically singular (I - Dc D_2s has no inverse)")]
    AlgebraicLoop,
    /// An SVD did not converge.
    #[error("an SVD did not converge")]
    NoConvergence,
}

/// `[A B2; Cs D2s]` of a plant.
fn stacked(m: &Matrices) -> DMatrix<f64> {
    let (n, nu, ny) = (m.a.nrows(), m.b2.ncols(), m.c_sensor.nrows());
    let mut s = DMatrix::zeros(n + ny, n + nu);
    s.view_mut((0, 0), (n, n)).copy_from(&m.a);
    s.view_mut((0, n), (n, nu)).copy_from(&m.b2);
    s.view_mut((n, 0), (ny, n)).copy_from(&m.c_sensor);
    s.view_mut((n, n), (ny, nu)).copy_from(&m.d2_sensor);
    s
}

/// The uncertainty channels of the plant alone (module docs): `Delta S_j = L_j R_j` for
/// every parameter, stacked, around the centre of the box.
#[derive(Clone, Debug, PartialEq)]
pub struct Channels {
    /// The plant at the centre of the box.
    pub centre: Matrices,
    /// `L_x`: from q to the plant's state.
    pub lx: DMatrix<f64>,
    /// `L_y`: from q to the sensors.
    pub ly: DMatrix<f64>,
    /// `R_x`: from the plant's state to p.
    pub rx: DMatrix<f64>,
    /// `R_u`: from the actuator forces to p.
    pub ru: DMatrix<f64>,
    /// The size r_j of each parameter's block, in the set's order.
    pub blocks: Vec<usize>,
}

impl Channels {
    /// The channels of the plants of `set` around `config`.
    pub fn new(config: &Config, set: &UncertaintySet) -> Result<Channels, LftError> {
        let centre = set.centre();
        let plant = |values: &[f64]| {
            set.plant(config, values).map_err(|source| LftError::Model {
                at: set.describe(values),
                source,
            })
        };
        let m0 = plant(&centre)?;
        let (n, nu, ny) = (m0.a.nrows(), m0.b2.ncols(), m0.c_sensor.nrows());
        // Delta S_j = (S(c + h e_j) - S(c - h e_j)) / 2, h the half-width: delta_j = +-1 at
        // the bounds.
        let mut lefts = Vec::new();
        let mut rights = Vec::new();
        let mut blocks = Vec::new();
        for j in 0..set.len() {
            let mut unit = alloc::vec![0.0; set.len()];
            unit[j] = 1.0;
            let up = set.at(&unit);
            unit[j] = -1.0;
            let down = set.at(&unit);
            let ds = (stacked(&plant(&up)?) - stacked(&plant(&down)?)) * 0.5;
            let svd = nalgebra::linalg::SVD::try_new(ds, true, true, f64::EPSILON, 10_000)
                .ok_or(LftError::NoConvergence)?;
            let (u, vt) = (
                svd.u.ok_or(LftError::NoConvergence)?,
                svd.v_t.ok_or(LftError::NoConvergence)?,
            );
            let smax = svd.singular_values.max();
            let mut r = 0;
            for (k, s) in svd.singular_values.iter().enumerate() {
                if *s > RANK_TOLERANCE * smax && *s > 0.0 {
                    let root = s.sqrt();
                    lefts.push(u.column(k) * root);
                    rights.push(vt.row(k) * root);
                    r += 1;
                }
            }
            blocks.push(r);
        }
        let nq = lefts.len();
        let mut l = DMatrix::zeros(n + ny, nq);
        let mut rt = DMatrix::zeros(nq, n + nu);
        for (k, (lk, rk)) in lefts.iter().zip(&rights).enumerate() {
            l.set_column(k, lk);
            rt.set_row(k, rk);
        }
        Ok(Channels {
            lx: l.rows(0, n).into_owned(),
            ly: l.rows(n, ny).into_owned(),
            rx: rt.columns(0, n).into_owned(),
            ru: rt.columns(n, nu).into_owned(),
            centre: m0,
            blocks,
        })
    }
}

impl Lft {
    /// The LFT of the closed loop of `controller` (designed on any model) with the plants of
    /// `set` around `config`.
    pub fn new(
        config: &Config,
        set: &UncertaintySet,
        controller: &Controller,
    ) -> Result<Lft, LftError> {
        let Channels {
            centre: m0,
            lx,
            ly,
            rx,
            ru,
            blocks,
        } = Channels::new(config, set)?;
        let (n, nu, nq) = (m0.a.nrows(), m0.b2.ncols(), lx.ncols());
        let k = controller;
        let nc = k.ac.nrows();
        // u = E (Dc Cs x + Cc xc + Dc Ly q), E = (I - Dc D2s)^-1.
        let e = (DMatrix::<f64>::identity(nu, nu) - &k.dc * &m0.d2_sensor)
            .try_inverse()
            .ok_or(LftError::AlgebraicLoop)?;
        let ku_x = &e * &k.dc * &m0.c_sensor;
        let ku_c = &e * &k.cc;
        let ku_q = &e * &k.dc * &ly;
        let mut a = DMatrix::zeros(n + nc, n + nc);
        a.view_mut((0, 0), (n, n))
            .copy_from(&(&m0.a + &m0.b2 * &ku_x));
        a.view_mut((0, n), (n, nc)).copy_from(&(&m0.b2 * &ku_c));
        a.view_mut((n, 0), (nc, n))
            .copy_from(&(&k.bc * (&m0.c_sensor + &m0.d2_sensor * &ku_x)));
        a.view_mut((n, n), (nc, nc))
            .copy_from(&(&k.ac + &k.bc * &m0.d2_sensor * &ku_c));
        let mut b_q = DMatrix::zeros(n + nc, nq);
        b_q.view_mut((0, 0), (n, nq))
            .copy_from(&(&lx + &m0.b2 * &ku_q));
        b_q.view_mut((n, 0), (nc, nq))
            .copy_from(&(&k.bc * (&ly + &m0.d2_sensor * &ku_q)));
        let mut c_p = DMatrix::zeros(nq, n + nc);
        c_p.view_mut((0, 0), (nq, n))
            .copy_from(&(&rx + &ru * &ku_x));
        c_p.view_mut((0, n), (nq, nc)).copy_from(&(&ru * &ku_c));
        let d_pq = &ru * &ku_q;
        Ok(Lft {
            a,
            b_q,
            c_p,
            d_pq,
            blocks,
        })
    }

    /// The number of uncertainty channels, sum of r_j.
    pub fn channels(&self) -> usize {
        self.blocks.iter().sum()
    }

    /// `M(j 2 pi hz) = C_p (j w I - A)^-1 B_q + D_pq`, or `None` where `j w` is an eigenvalue
    /// of the closed loop.
    pub fn m(&self, hz: f64) -> Option<DMatrix<Complex<f64>>> {
        let n = self.a.nrows();
        let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
        let mut s = self.a.map(|x| Complex::new(-x, 0.0));
        for i in 0..n {
            s[(i, i)] += jw;
        }
        let x = s.lu().solve(&self.b_q.map(|x| Complex::new(x, 0.0)))?;
        let m =
            self.c_p.map(|x| Complex::new(x, 0.0)) * x + self.d_pq.map(|x| Complex::new(x, 0.0));
        m.iter()
            .all(|z| z.re.is_finite() && z.im.is_finite())
            .then_some(m)
    }

    /// The closed loop's state matrix with the loop `q = Delta p` closed:
    /// `A + B_q Delta (I - D_pq Delta)^-1 C_p`, or `None` when `I - D_pq Delta` is singular.
    pub fn closed(&self, delta: &DMatrix<Complex<f64>>) -> Option<DMatrix<Complex<f64>>> {
        let c = |m: &DMatrix<f64>| m.map(|x| Complex::new(x, 0.0));
        let nq = self.channels();
        let i_dd = DMatrix::<Complex<f64>>::identity(nq, nq) - c(&self.d_pq) * delta;
        let inner = i_dd.lu().solve(&c(&self.c_p))?;
        Some(c(&self.a) + c(&self.b_q) * delta * inner)
    }

    /// The block-diagonal `Delta = blockdiag(delta_j I_{r_j})` of normalised real values.
    pub fn real_delta(&self, delta: &[f64]) -> DMatrix<Complex<f64>> {
        let nq = self.channels();
        let mut d = DMatrix::zeros(nq, nq);
        let mut k = 0;
        for (r, v) in self.blocks.iter().zip(delta) {
            for _ in 0..*r {
                d[(k, k)] = Complex::new(*v, 0.0);
                k += 1;
            }
        }
        d
    }
}
