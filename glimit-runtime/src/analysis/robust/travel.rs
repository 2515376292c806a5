//! The travel budget: how far the platform moves relative to its base (at the position
//! sensors) for the slow disturbances an isolator must ride out.
//!
//! - **Accelerometer bias**: every accelerometer reads a platform acceleration of 1 micro-g
//!   along x, y or z that is not there (`A += T_X^A [b e_axis; 0]`, eq. 69); the
//!   acceleration loop integrates it (leakily) and pushes the platform until the position
//!   loop holds it.
//! - **Quasi-steady base acceleration**: a 1 micro-g step of `R0''` along an axis.
//!
//! Each is a step response of the closed loop, computed exactly (zero-order hold of a step is
//! exact) on time segments of growing step size, so that both the fast (seconds) and the slow
//! (leak, hours) parts are resolved.

use alloc::vec::Vec;

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector, SMatrix};

use crate::analysis::control::{ClosedLoop, Controller};
use crate::analysis::discrete::hold;
use crate::analysis::eigen::{EigenError, eigenvalues};
use crate::matrices::Matrices;

/// 1 micro-g (m/s^2): standard gravity times 1e-6.
pub const MICRO_G: f64 = 9.80665e-6;

/// The closed loop's state dimension with the g-LIMIT loops (12 plant + 12 controller
/// states), computed on the stack; another controller's loop runs the same code on the heap.
const N: usize = 24;

/// Steps per time segment of a step response.
const STEPS: usize = 500;

/// The peak travel of one step response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Travel {
    /// The largest |dP| over every position sensor and all time (m).
    pub peak: f64,
    /// The axis (0 x, 1 y, 2 z) of the worst step.
    pub axis: usize,
    /// When the peak occurs (s).
    pub at: f64,
}

/// The travel of the design against both disturbances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TravelBudget {
    /// A 1 micro-g accelerometer bias, worst axis.
    pub bias: Travel,
    /// A 1 micro-g quasi-steady base acceleration step, worst axis.
    pub base: Travel,
}

/// Why the travel cannot be computed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum TravelError {
    /// The closed loop is not stable ([`crate::analysis::stability`]'s rule): a step
    /// response grows without bound, or (marginal) need not settle.
    #[error(
        "the closed loop is {} (largest real part {:.3e} 1/s): the travel is unbounded",
        .0.words(),
        .0.abscissa()
    )]
    NotStable(crate::analysis::stability::Stability),
    /// The eigenvalues could not be computed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
    /// The discretization failed (non-finite matrices).
    #[error("the closed loop cannot be discretized")]
    Discretization,
}

/// The input column of an accelerometer bias `b` (4N sensor channels, accelerometers in the
/// second half): `x_c' += Bc b`, `u += Dc b` (then through the plant).
fn bias_input(m: &Matrices, k: &Controller, bias: &DMatrix<f64>) -> DMatrix<f64> {
    // With u = Cc x_c + Dc (y_s + b): x_p' gets B2 Dc b, and y_s gets D2s Dc b, which the
    // controller sees through Bc.
    let u = &k.dc * bias;
    let (np, nk) = (m.a.nrows(), k.ac.nrows());
    let mut col = DMatrix::zeros(np + nk, 1);
    col.view_mut((0, 0), (np, 1)).copy_from(&(&m.b2 * &u));
    col.view_mut((np, 0), (nk, 1))
        .copy_from(&(&k.bc * (bias + &m.d2_sensor * &u)));
    col
}

/// The peak of `max_i |C_pos x|` over the step response of `x' = A x + b`, from rest, and
/// when it occurs, for each of `inputs` (one hold per time segment serves them all).
fn peaks<D: Dim>(
    a: &OMatrix<f64, D, D>,
    inputs: &[OVector<f64, D>],
    c: &DMatrix<f64>,
    horizon: f64,
) -> Result<Vec<(f64, f64)>, TravelError>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let (dim, _) = a.shape_generic();
    let rows: Vec<OVector<f64, D>> = c
        .row_iter()
        .map(|r| OVector::<f64, D>::from_iterator_generic(dim, Const::<1>, r.iter().copied()))
        .collect();
    if inputs.is_empty() {
        return Ok(Vec::new());
    }
    let mut x = alloc::vec![OVector::<f64, D>::zeros_generic(dim, Const::<1>); inputs.len()];
    let mut out = alloc::vec![(0.0f64, 0.0f64); inputs.len()];
    let mut t0 = 0.0;
    // Segments of STEPS steps, each ten times longer than the last: 0.2 s steps to 100 s,
    // then 2 s to 1000 s, and so on to the horizon (the displacement peaks after tens of
    // seconds or more: the position loop's corner is below 0.1 Hz).
    let mut h = 100.0 / STEPS as f64;
    while t0 < horizon {
        let (ad, psi) = hold(a, h).ok_or(TravelError::Discretization)?;
        if !ad.iter().all(|v| v.is_finite()) {
            return Err(TravelError::Discretization);
        }
        let mut t_end = t0;
        for ((b, x), (best, when)) in inputs.iter().zip(&mut x).zip(&mut out) {
            // Bd = Psi b, exactly zoh's.
            let bd = &psi * b;
            if !bd.iter().all(|v| v.is_finite()) {
                return Err(TravelError::Discretization);
            }
            let mut t = t0;
            for _ in 0..STEPS {
                *x = &ad * &*x + &bd;
                t += h;
                let worst = rows.iter().map(|r| r.dot(x).abs()).fold(0.0, f64::max);
                if !worst.is_finite() {
                    return Err(TravelError::Discretization);
                }
                if worst > *best {
                    *best = worst;
                    *when = t;
                }
            }
            t_end = t;
        }
        t0 = t_end;
        h *= 10.0;
    }
    Ok(out)
}

/// A closed loop prepared for step responses.
struct Steps {
    cl: ClosedLoop,
    /// The state matrix on the stack, when the loop has [`N`] states.
    fixed: Option<SMatrix<f64, N, N>>,
    c_pos: DMatrix<f64>,
    horizon: f64,
}

impl Steps {
    fn new(m: &Matrices, k: &Controller) -> Result<Steps, TravelError> {
        let cl = ClosedLoop::new(m, k);
        let eig = eigenvalues(&cl.a)?;
        let stability = crate::analysis::stability::Stability::of(&eig);
        if !stability.is_stable() {
            return Err(TravelError::NotStable(stability));
        }
        // Ten time constants of the slowest mode, at least 1000 s, at most 10^6 s.
        let slowest = eig.iter().map(|l| -l.re).fold(f64::INFINITY, f64::min);
        let horizon = (10.0 / slowest).clamp(1e3, 1e6);
        let fixed =
            (cl.a.nrows() == N).then(|| SMatrix::<f64, N, N>::from_iterator(cl.a.iter().copied()));
        let c_pos = cl.c_sensor.rows(0, 2 * m.module_count()).into_owned();
        Ok(Steps {
            cl,
            fixed,
            c_pos,
            horizon,
        })
    }

    /// The worst axis of each group of three step responses, one per axis, of `columns`
    /// (three per group; one hold per time segment serves them all).
    fn worst(&self, columns: &[DMatrix<f64>]) -> Result<Vec<Travel>, TravelError> {
        let peaks = match &self.fixed {
            Some(a) => {
                let inputs: Vec<OVector<f64, Const<N>>> = columns
                    .iter()
                    .map(|b| OVector::<f64, Const<N>>::from_column_slice(b.as_slice()))
                    .collect();
                peaks(a, &inputs, &self.c_pos, self.horizon)?
            }
            None => {
                let inputs: Vec<DVector<f64>> = columns
                    .iter()
                    .map(|b| DVector::from_column_slice(b.as_slice()))
                    .collect();
                peaks::<Dyn>(&self.cl.a, &inputs, &self.c_pos, self.horizon)?
            }
        };
        Ok(peaks
            .chunks(3)
            .map(|group| {
                let mut out = Travel {
                    peak: 0.0,
                    axis: 0,
                    at: 0.0,
                };
                for (axis, (p, at)) in group.iter().enumerate() {
                    if *p > out.peak {
                        out = Travel {
                            peak: *p,
                            axis,
                            at: *at,
                        };
                    }
                }
                out
            })
            .collect())
    }

    /// The input columns of a 1 micro-g accelerometer bias along each axis.
    fn bias_columns(m: &Matrices, k: &Controller) -> Vec<DMatrix<f64>> {
        let n = m.module_count();
        (0..3)
            .map(|axis| {
                let mut xdd = DMatrix::zeros(6, 1);
                xdd[axis] = MICRO_G;
                let mut b = DMatrix::zeros(4 * n, 1);
                b.view_mut((2 * n, 0), (2 * n, 1))
                    .copy_from(&(&m.accel_sensor * xdd));
                bias_input(m, k, &b)
            })
            .collect()
    }

    /// The input columns of a 1 micro-g base acceleration step along each axis.
    fn base_columns(&self) -> Vec<DMatrix<f64>> {
        (0..3)
            .map(|axis| self.cl.b.columns(axis, 1) * MICRO_G)
            .collect()
    }
}

/// The travel for a 1 micro-g accelerometer bias alone (worst axis).
pub fn bias_travel(m: &Matrices, k: &Controller) -> Result<Travel, TravelError> {
    let steps = Steps::new(m, k)?;
    Ok(steps.worst(&Steps::bias_columns(m, k))?[0])
}

/// The travel budget of a closed loop of plant `m` and controller `k`: the bias's and the
/// base step's six responses in one pass (the same holds).
pub fn travel(m: &Matrices, k: &Controller) -> Result<TravelBudget, TravelError> {
    let steps = Steps::new(m, k)?;
    let mut columns = Steps::bias_columns(m, k);
    columns.extend(steps.base_columns());
    let worst = steps.worst(&columns)?;
    Ok(TravelBudget {
        bias: worst[0],
        base: worst[1],
    })
}
