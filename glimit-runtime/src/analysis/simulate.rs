//! Time responses on the linear closed loop (exact zero-order-hold discretization,
//! [`crate::analysis::discrete`]) and on the nonlinear truth model with the same controller
//! (fixed-step RK4): any input history and initial state, as a [`Scenario`], and the
//! [`Trace`] of its sensor outputs.
//!
//! The TM's three verification cases of section 5 are in [`crate::analysis::cases`].
//!
//! ```
//! # #[cfg(feature = "spec")] {
//! use glimit_runtime::analysis::cases::{Case, run};
//! use glimit_runtime::analysis::control::Gains;
//! use glimit_runtime::{Matrices, Reference, TruthModel};
//!
//! # let spec = glimit_runtime::spec::Spec::from_path("../specs/glimit.toml".as_ref()).unwrap();
//! # let config = spec.resolve_with(&[]).unwrap();
//! let m = Matrices::from_reference(&Reference::new(config.clone()).unwrap());
//! let truth = TruthModel::new(config).unwrap();
//! // Case 1 of the TM's section 5: a direct force step, the loops open, on both models.
//! let cmp = run(&m, &truth, &Gains::default(), Case::DirectForce).unwrap();
//! assert_eq!(cmp.diverged_at(), None);
//! // The linear model tracks the nonlinear one to well under a percent.
//! let worst = cmp.worst_relative().into_iter().fold(0.0, f64::max);
//! assert!(worst < 1e-2, "{worst}");
//! # }
//! ```

use alloc::boxed::Box;
use alloc::vec::Vec;

use nalgebra::{DMatrix, DVector, Quaternion, SMatrix, UnitQuaternion, Vector3};

use crate::analysis::control::{ClosedLoop, Controller};
use crate::analysis::discrete::zoh;
use crate::truth::{Inputs, State, TruthModel};

/// What a simulation runs: any disturbance history and initial state, with w held over
/// each step (zero-order hold). [`Case::scenario`](crate::analysis::cases::Case::scenario) gives the TM's three.
pub struct Scenario<'a> {
    /// Duration (s).
    pub duration: f64,
    /// Step (s): the ZOH period of the linear model and the RK4 step of the nonlinear one.
    pub step: f64,
    /// x_p(0) = [X; X'] (m, rad, m/s, rad/s).
    pub initial_state: [f64; 12],
    /// w(t) = [R0'' (m/s^2, inertial); f_d (N, platform axes)].
    pub disturbance: Box<dyn Fn(f64) -> [f64; 6] + 'a>,
    /// Feedforward actuator forces u_ff(t) = [F_1x, F_1z, ...] (N, module axes), added to
    /// the controller's: the first ones of the 2N, the rest zero (an empty vector: none at
    /// that time); more than 2N is [`SimulateError::Feedforward`]. `None` for none.
    pub actuators: Option<Box<dyn Fn(f64) -> Vec<f64> + 'a>>,
}

/// The outputs of a simulation: times and the sensor outputs y_s = [dP; A] (4N).
///
/// A simulation that diverges (a state or an output that is no longer finite) stops there:
/// the trace holds the finite times only, and `diverged_at` the first time that was not.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// t (s).
    pub time: Vec<f64>,
    /// y_s at each time (rows: times; columns: the 4N sensor outputs).
    pub sensors: DMatrix<f64>,
    /// The rigid-body displacement X at each time (rows: times; 6 columns).
    pub displacement: DMatrix<f64>,
    /// The first time (s) at which the state or the outputs were not finite, if any: the
    /// trace ends just before it.
    pub diverged_at: Option<f64>,
}

impl Trace {
    /// A run's trace: the rows of the output matrices beyond the times reached (a run that
    /// diverged stops early) dropped.
    fn finished(
        time: Vec<f64>,
        sensors: DMatrix<f64>,
        displacement: DMatrix<f64>,
        diverged_at: Option<f64>,
    ) -> Trace {
        let mut trace = Trace {
            time,
            sensors,
            displacement,
            diverged_at,
        };
        let rows = trace.time.len();
        trace.truncate(rows);
        trace
    }

    /// The first `rows` rows of the trace.
    pub(crate) fn truncate(&mut self, rows: usize) {
        if rows < self.sensors.nrows() {
            self.time.truncate(rows);
            self.sensors = self.sensors.rows(0, rows).into_owned();
            self.displacement = self.displacement.rows(0, rows).into_owned();
        }
    }
}

/// Why a simulation cannot run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SimulateError {
    /// The closed loop could not be discretized (non-finite entries).
    #[error("the closed loop cannot be discretized")]
    Discretization,
    /// The feedforward gave more actuator forces than the model's 2N.
    #[error("the feedforward gives {found} actuator forces; the model has {expected} (2N)")]
    Feedforward {
        /// 2N.
        expected: usize,
        /// How many it gave.
        found: usize,
    },
}

fn to_fixed<const R: usize, const C: usize>(m: &DMatrix<f64>) -> SMatrix<f64, R, C> {
    SMatrix::<f64, R, C>::from_fn(|i, j| m[(i, j)])
}

/// The linear closed loop, discretized exactly with w held over each step.
pub fn linear(cl: &ClosedLoop, scenario: &Scenario<'_>) -> Result<Trace, SimulateError> {
    let (duration, h) = (scenario.duration, scenario.step);
    let a: SMatrix<f64, 24, 24> = to_fixed(&cl.a);
    // Psi = integral_0^h e^(A s) ds, once; then Bd = Psi B for w and for u_ff.
    let (ad, psi) =
        zoh(&a, &SMatrix::<f64, 24, 24>::identity(), h).ok_or(SimulateError::Discretization)?;
    let psi = DMatrix::from_column_slice(24, 24, psi.as_slice());
    let bd_w: SMatrix<f64, 24, 6> = to_fixed(&(&psi * &cl.b));
    let bd_u = &psi * &cl.b_u;
    let nu = cl.b_u.ncols();
    let steps = libm::round(duration / h) as usize;
    let ns = cl.c_sensor.nrows();
    let mut x = SMatrix::<f64, 24, 1>::zeros();
    for (i, v) in scenario.initial_state.iter().enumerate() {
        x[i] = *v;
    }
    let mut time = Vec::with_capacity(steps + 1);
    let mut sensors = DMatrix::zeros(steps + 1, ns);
    let mut displacement = DMatrix::zeros(steps + 1, 6);
    let mut diverged_at = None;
    for k in 0..=steps {
        let t = k as f64 * h;
        let w = SMatrix::<f64, 6, 1>::from((scenario.disturbance)(t));
        let u = feedforward(scenario, t, nu)?;
        let xd = DVector::from_column_slice(x.as_slice());
        let wd = DVector::from_column_slice(w.as_slice());
        let y = &cl.c_sensor * &xd + &cl.d_sensor * &wd + &cl.d_sensor_u * &u;
        if !(finite(x.iter()) && finite(y.iter())) {
            diverged_at = Some(t);
            break;
        }
        sensors.row_mut(k).copy_from(&y.transpose());
        displacement.row_mut(k).copy_from(&x.rows(0, 6).transpose());
        time.push(t);
        let bu = &bd_u * &u;
        x = ad * x + bd_w * w + SMatrix::<f64, 24, 1>::from_column_slice(bu.as_slice());
    }
    Ok(Trace::finished(time, sensors, displacement, diverged_at))
}

fn finite<'a>(mut xs: impl Iterator<Item = &'a f64>) -> bool {
    xs.all(|x| x.is_finite())
}

/// u_ff(t) as the model's 2N forces: the ones given, then zero (none given: no
/// feedforward); more than 2N is an error.
fn feedforward(scenario: &Scenario<'_>, t: f64, nu: usize) -> Result<DVector<f64>, SimulateError> {
    let given = scenario.actuators.as_ref().map_or_else(Vec::new, |f| f(t));
    if given.len() > nu {
        return Err(SimulateError::Feedforward {
            expected: nu,
            found: given.len(),
        });
    }
    Ok(DVector::from_fn(nu, |i, _| {
        given.get(i).copied().unwrap_or(0.0)
    }))
}

/// The nonlinear state with the controller's: platform state, quaternion attitude,
/// controller states.
#[derive(Clone, Copy)]
struct Full {
    r: Vector3<f64>,
    q: Quaternion<f64>,
    v: Vector3<f64>,
    w: Vector3<f64>,
    xc: SMatrix<f64, 12, 1>,
}

impl Full {
    fn is_finite(&self) -> bool {
        finite(self.r.iter())
            && finite(self.q.coords.iter())
            && finite(self.v.iter())
            && finite(self.w.iter())
            && finite(self.xc.iter())
    }

    fn add(&self, d: &Full, h: f64) -> Full {
        Full {
            r: self.r + d.r * h,
            q: self.q + d.q * h,
            v: self.v + d.v * h,
            w: self.w + d.w * h,
            xc: self.xc + d.xc * h,
        }
    }

    fn state(&self) -> State {
        let q = UnitQuaternion::from_quaternion(self.q);
        State {
            position: self.r,
            attitude: q.to_rotation_matrix().into_inner(),
            velocity: self.v,
            angular_velocity: self.w,
        }
    }
}

struct TruthLoop<'a> {
    truth: &'a TruthModel,
    k: &'a Controller,
}

impl TruthLoop<'_> {
    /// Derivative and sensor outputs at a full state under held w.
    fn eval(&self, s: &Full, w: &[f64; 6], u_ff: &DVector<f64>) -> (Full, DVector<f64>) {
        let st = s.state();
        let n = self.truth.config().module_count();
        let dp = self.truth.position_readings(&st);
        // u = Cc x_c + Dc y_s; Dc reads the position sensors only (zero feedthrough from u).
        let mut ys = DVector::zeros(4 * n);
        ys.rows_mut(0, 2 * n).copy_from(&dp);
        let xc = DVector::from_column_slice(s.xc.as_slice());
        let u = &self.k.cc * &xc + &self.k.dc * &ys + u_ff;
        let inputs = Inputs {
            base_acceleration: Vector3::new(w[0], w[1], w[2]),
            direct_force: Vector3::new(w[3], w[4], w[5]),
            actuators: u,
        };
        let acc = self.truth.accelerations(&st, &inputs);
        let a = self
            .truth
            .accelerometer_readings(&st, &acc, &inputs.base_acceleration);
        ys.rows_mut(2 * n, 2 * n).copy_from(&a);
        let xc_dot = &self.k.ac * &xc + &self.k.bc * &ys;
        let omega = Quaternion::new(0.0, s.w.x, s.w.y, s.w.z);
        let d = Full {
            r: s.v,
            q: s.q * omega * 0.5,
            v: acc.linear,
            w: acc.angular,
            xc: SMatrix::<f64, 12, 1>::from_column_slice(xc_dot.as_slice()),
        };
        (d, ys)
    }
}

/// The nonlinear truth model with the controller, integrated by RK4 at the scenario's step,
/// with w held over each step (as in the linear discretization).
pub fn nonlinear(truth: &TruthModel, k: &Controller, scenario: &Scenario<'_>) -> Trace {
    let (duration, h) = (scenario.duration, scenario.step);
    let steps = libm::round(duration / h) as usize;
    let x0 = scenario.initial_state;
    let theta = Vector3::new(x0[3], x0[4], x0[5]);
    let q0 = UnitQuaternion::from_scaled_axis(theta).into_inner();
    // X = [x; theta]: the origin's displacement and the small rotation; X' gives r' and
    // omega at rest (zero here).
    let mut s = Full {
        r: Vector3::new(x0[0], x0[1], x0[2]),
        q: q0,
        v: Vector3::new(x0[6], x0[7], x0[8]),
        w: Vector3::new(x0[9], x0[10], x0[11]),
        xc: SMatrix::zeros(),
    };
    let lp = TruthLoop { truth, k };
    let substeps = rk4_substeps(truth, k, h);
    let n = truth.config().module_count();
    let mut time = Vec::with_capacity(steps + 1);
    let mut sensors = DMatrix::zeros(steps + 1, 4 * n);
    let mut displacement = DMatrix::zeros(steps + 1, 6);
    let mut diverged_at = None;
    for step in 0..=steps {
        let t = step as f64 * h;
        if !s.is_finite() {
            diverged_at = Some(t);
            break;
        }
        let w = (scenario.disturbance)(t);
        // More forces than 2N is `linear`'s error (and `run`'s); this run, which cannot
        // fail, uses the first 2N.
        let u_ff = feedforward(scenario, t, 2 * n).unwrap_or_else(|_| {
            let given = scenario.actuators.as_ref().map_or_else(Vec::new, |f| f(t));
            DVector::from_fn(2 * n, |i, _| given[i])
        });
        let (k1, ys) = lp.eval(&s, &w, &u_ff);
        if !finite(ys.iter()) {
            diverged_at = Some(t);
            break;
        }
        sensors.row_mut(step).copy_from(&ys.transpose());
        let rot = UnitQuaternion::from_quaternion(s.q).scaled_axis();
        displacement
            .row_mut(step)
            .copy_from(&nalgebra::RowVector6::new(
                s.r.x, s.r.y, s.r.z, rot.x, rot.y, rot.z,
            ));
        time.push(t);
        if step == steps {
            break;
        }
        // RK4 substeps of h / substeps, w and u_ff held over the step (zero-order hold).
        let hs = h / substeps as f64;
        let mut k1 = k1;
        for sub in 0..substeps {
            if sub > 0 {
                k1 = lp.eval(&s, &w, &u_ff).0;
            }
            let (k2, _) = lp.eval(&s.add(&k1, hs / 2.0), &w, &u_ff);
            let (k3, _) = lp.eval(&s.add(&k2, hs / 2.0), &w, &u_ff);
            let (k4, _) = lp.eval(&s.add(&k3, hs), &w, &u_ff);
            let mut next = s.add(&k1, hs / 6.0);
            next = next.add(&k2, hs / 3.0);
            next = next.add(&k3, hs / 3.0);
            next = next.add(&k4, hs / 6.0);
            next.q = next.q.normalize();
            s = next;
        }
    }
    Trace::finished(time, sensors, displacement, diverged_at)
}

/// The RK4 substeps per output step `h` that keep `h_sub * rho <= 1/4`, `rho` the largest
/// eigenvalue modulus of the closed loop linearized at rest (RK4's local error is then
/// below 1e-5 of the state per substep, however fast the controller makes the loop); at
/// least 1, at most 1000.
pub fn rk4_substeps(truth: &TruthModel, k: &Controller, h: f64) -> usize {
    let l = truth.linearize(Vector3::zeros());
    let (n, nc) = (l.a.nrows(), k.ac.nrows());
    // The loop closed as in ClosedLoop::new (Dc reads the position sensors only, which have
    // no feedthrough from u).
    let dc_cs = &k.dc * &l.c_sensor;
    let mut a = DMatrix::zeros(n + nc, n + nc);
    a.view_mut((0, 0), (n, n))
        .copy_from(&(&l.a + &l.b2 * &dc_cs));
    a.view_mut((0, n), (n, nc)).copy_from(&(&l.b2 * &k.cc));
    a.view_mut((n, 0), (nc, n))
        .copy_from(&(&k.bc * (&l.c_sensor + &l.d2_sensor * &dc_cs)));
    a.view_mut((n, n), (nc, nc))
        .copy_from(&(&k.ac + &k.bc * &l.d2_sensor * &k.cc));
    // rho from the eigenvalues; should the solver fail, from the maximum absolute row sum,
    // which bounds every eigenvalue's modulus (more substeps, never too few).
    let rho = crate::analysis::eigen::eigenvalues(&a).map_or_else(
        |_| {
            a.row_iter()
                .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        },
        |e| {
            // `ComplexField::modulus`: |lambda| by hypot, without the overflow of
            // sqrt(re^2 + im^2).
            e.iter()
                .map(|l| nalgebra::ComplexField::modulus(*l))
                .fold(0.0, f64::max)
        },
    );
    let m = libm::ceil(h * rho / 0.25);
    if m.is_finite() && m >= 1.0 {
        (m as usize).min(1000)
    } else {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::cases::Case;

    /// A 24-state loop x' = 400 x on the first state: e^(400 t) overflows at t ~ 1.8 s.
    fn exploding() -> ClosedLoop {
        let mut a = DMatrix::zeros(24, 24);
        a[(0, 0)] = 400.0;
        ClosedLoop {
            a,
            b: DMatrix::zeros(24, 6),
            c_sensor: DMatrix::from_fn(4, 24, |i, j| if i == j { 1.0 } else { 0.0 }),
            d_sensor: DMatrix::zeros(4, 6),
            c_accel: DMatrix::zeros(6, 24),
            d_accel: DMatrix::zeros(6, 6),
            k_x: DMatrix::zeros(2, 24),
            k_w: DMatrix::zeros(2, 6),
            b_u: DMatrix::zeros(24, 2),
            d_sensor_u: DMatrix::zeros(4, 2),
        }
    }

    #[test]
    fn a_diverging_linear_run_stops_at_the_first_non_finite_state() {
        let mut scenario = Case::DirectForce.scenario();
        scenario.initial_state[0] = 1.0;
        let trace = linear(&exploding(), &scenario).unwrap();
        let t = trace.diverged_at.expect("diverges");
        // e^(400 t) > f64::MAX once 400 t > 709.8.
        assert!((1.7..1.9).contains(&t), "{t}");
        assert_eq!(trace.time.len(), trace.sensors.nrows());
        assert_eq!(trace.time.len(), trace.displacement.nrows());
        assert!(trace.sensors.iter().all(|x| x.is_finite()));
        assert!(*trace.time.last().unwrap() < t);
    }

    #[test]
    fn more_feedforward_forces_than_actuators_is_an_error() {
        let mut scenario = Case::DirectForce.scenario();
        scenario.actuators = Some(Box::new(|_| alloc::vec![1.0, 2.0, 3.0]));
        assert_eq!(
            linear(&exploding(), &scenario),
            Err(SimulateError::Feedforward {
                expected: 2,
                found: 3
            })
        );
        scenario.actuators = Some(Box::new(|_| alloc::vec![1.0]));
        let u = feedforward(&scenario, 0.0, 2).unwrap();
        assert_eq!(u.as_slice(), [1.0, 0.0]);
    }
}
