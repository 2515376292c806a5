//! The nonlinear truth model: an independent six-DOF rigid-body model of the isolator,
//! written from first principles (the role TREETOPS played for the TM's section 5), and its
//! numerical linearization.
//!
//! Nothing here uses the TM's matrices. The platform is a rigid body with the full rotation
//! matrix `C` (platform axes to inertial axes) and body angular velocity `omega` (`C' = C
//! omega~`); `r` is the displacement of the platform origin from its equilibrium place,
//! relative to the base, which translates (no rotation) with inertial acceleration `R0''`.
//!
//! - **Newton** for the centre of mass:
//!   `M (R0'' + r'' + C (omega' x r_c + omega x (omega x r_c))) = sum of inertial forces`.
//! - **Euler** about the centre of mass, in platform axes: `I omega' + omega x I omega =
//!   sum_k (r_k - r_c) x (C^T F_k)`.
//! - **Umbilicals**: a spring and damper in base (inertial) axes between the platform point
//!   `r_u` and the base point it sat on at equilibrium: deformation `d = r + (C - I) r_u`,
//!   rate `d' = r' + C (omega x r_u)`, force on the platform `-K_u d - C_u d'` at `r_u`.
//! - **Actuators**: module m pushes with `C C_m S^T [F_mx; F_mz]` at `r_f`: the module axes
//!   rotate with the platform. The direct disturbance `f_d` (platform axes) acts at `r_d`.
//! - **Position sensors** read the relative displacement of their base target in the
//!   module's own (rotating) x and z axes: `S C_m^T C^T (r + (C - I) r_p)`.
//! - **Accelerometers** read the inertial acceleration of the point `r_a` (no gravity: the
//!   platform is in microgravity) in the module's axes:
//!   `S C_m^T C^T (R0'' + r'' + C (omega' x r_a + omega x (omega x r_a)))`.
//!
//! [`TruthModel::linearize`] differentiates these numerically (central differences with one
//! Richardson extrapolation, truncation error O(h^4)) in the chart `C = C_0 exp(phi~)` around
//! an attitude `C_0 = exp(theta~)`, with state `[r; phi; r'; omega]`. At `theta = 0` the state
//! is the TM's `x_p = [X; X']` to first order, so the result is directly comparable with
//! eq. (76); the tests in `tests/truth.rs` do that for every spec and for random
//! configurations.

use alloc::vec::Vec;

use nalgebra::{DMatrix, DVector, Matrix2x3, Matrix3, Rotation3, Vector3};

use crate::config::Config;
use crate::contract;
use crate::error::ModelError;
use crate::skew::axis_selector;

/// The mechanical state of the platform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// r (m): displacement of the platform origin relative to the base, inertial axes.
    pub position: Vector3<f64>,
    /// C: platform axes to inertial axes (a rotation matrix).
    pub attitude: Matrix3<f64>,
    /// r' (m/s), inertial axes.
    pub velocity: Vector3<f64>,
    /// omega (rad/s): angular velocity, platform axes.
    pub angular_velocity: Vector3<f64>,
}

impl State {
    /// The equilibrium: at rest, at the attitude of rotation vector `theta` (rad).
    pub fn at_rest(theta: Vector3<f64>) -> State {
        State {
            position: Vector3::zeros(),
            attitude: Rotation3::new(theta).into_inner(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }
}

/// The inputs: base acceleration, direct disturbance and actuator forces.
#[derive(Clone, Debug, PartialEq)]
pub struct Inputs {
    /// R0'' (m/s^2), inertial axes.
    pub base_acceleration: Vector3<f64>,
    /// f_d (N), platform axes, acting at the disturbance point.
    pub direct_force: Vector3<f64>,
    /// u = [F_1x, F_1z, ..., F_Nx, F_Nz] (N), module axes.
    pub actuators: DVector<f64>,
}

impl Inputs {
    /// All inputs zero, for `modules` modules.
    pub fn zero(modules: usize) -> Inputs {
        Inputs {
            base_acceleration: Vector3::zeros(),
            direct_force: Vector3::zeros(),
            actuators: DVector::zeros(2 * modules),
        }
    }
}

/// The accelerations of the platform: r'' (inertial axes) and omega' (platform axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accelerations {
    /// r'' (m/s^2), relative to the base.
    pub linear: Vector3<f64>,
    /// omega' (rad/s^2), platform axes.
    pub angular: Vector3<f64>,
}

/// The numerical linearization, with the contract's names (`model-output.md`).
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // each field is the contract matrix of the same name
pub struct Linearization {
    pub position_sensor: DMatrix<f64>,
    pub accel_sensor: DMatrix<f64>,
    pub accel_base: DMatrix<f64>,
    pub a: DMatrix<f64>,
    pub b1: DMatrix<f64>,
    pub b2: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d1: DMatrix<f64>,
    pub d2: DMatrix<f64>,
    pub c_sensor: DMatrix<f64>,
    pub d1_sensor: DMatrix<f64>,
    pub d2_sensor: DMatrix<f64>,
}

crate::matrices::by_key!(
    /// The matrix of a contract key, `None` for a key the linearization does not give (the
    /// second-order matrices M_X, C_X, K_X and M_X^-1 K_X, M_X^-1 C_X, which a first-order
    /// state-space Jacobian does not separate).
    Linearization {
        position_sensor accel_sensor accel_base a b1 b2 c d1 d2 c_sensor d1_sensor d2_sensor
    }
);

impl Linearization {
    /// `(key, matrix)` for every contract matrix the linearization gives, in the
    /// contract's order.
    pub fn named(&self) -> Vec<(&'static str, &DMatrix<f64>)> {
        contract::MATRICES
            .iter()
            .filter_map(|e| self.get(e.key).map(|m| (e.key, m)))
            .collect()
    }
}

/// The nonlinear rigid-body model of one configuration.
///
/// ```
/// # #[cfg(feature = "spec")] {
/// use glimit_runtime::{Reference, TruthModel};
/// use nalgebra::Vector3;
///
/// # let spec = glimit_runtime::spec::Spec::from_path("../specs/glimit.toml".as_ref()).unwrap();
/// # let config = spec.resolve_with(&[]).unwrap();
/// let truth = TruthModel::new(config.clone()).unwrap();
/// let exact = truth.linearize(Vector3::zeros());
/// // The TM's analytic A_p (eq. 76) against the numerical Jacobian of the nonlinear model.
/// let a = Reference::new(config).unwrap().a();
/// let numeric = exact.get("a").unwrap();
/// let worst = (0..12)
///     .flat_map(|i| (0..12).map(move |j| (i, j)))
///     .map(|(i, j)| (a[(i, j)] - numeric[(i, j)]).abs())
///     .fold(0.0, f64::max);
/// assert!(worst < 1e-6 * a.amax());
/// # }
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TruthModel {
    config: Config,
    inertia_inverse: Matrix3<f64>,
}

fn selector() -> Matrix2x3<f64> {
    axis_selector::<f64>()
}

impl TruthModel {
    /// The truth model of a validated configuration.
    pub fn new(config: Config) -> Result<Self, ModelError> {
        config.validate()?;
        let inertia_inverse = config
            .body
            .inertia
            .try_inverse()
            .ok_or(ModelError::InertiaNotPositiveDefinite)?;
        Ok(TruthModel {
            config,
            inertia_inverse,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The accelerations of the platform in state `s` under `inputs` (Newton-Euler).
    pub fn accelerations(&self, s: &State, inputs: &Inputs) -> Accelerations {
        let body = &self.config.body;
        let c = &s.attitude;
        let omega = &s.angular_velocity;
        let mut force = Vector3::zeros(); // inertial axes
        let mut torque = Vector3::zeros(); // platform axes, about the CM
        let mut apply = |f_inertial: Vector3<f64>, point: &Vector3<f64>| {
            force += f_inertial;
            torque += (point - body.cm).cross(&(c.transpose() * f_inertial));
        };
        for u in &self.config.umbilicals {
            let d = s.position + (c - Matrix3::identity()) * u.attach;
            let d_rate = s.velocity + c * omega.cross(&u.attach);
            apply(-u.stiffness * d - u.damping * d_rate, &u.attach);
        }
        for (m, module) in self.config.modules.iter().enumerate() {
            let local = Vector3::new(inputs.actuators[2 * m], 0.0, inputs.actuators[2 * m + 1]);
            apply(c * module.rotation() * local, &module.actuator);
        }
        apply(c * inputs.direct_force, &self.config.disturbance);

        let angular = self.inertia_inverse * (torque - omega.cross(&(body.inertia * omega)));
        let cm_accel = force / body.mass;
        let linear = cm_accel
            - inputs.base_acceleration
            - c * (angular.cross(&body.cm) + omega.cross(&omega.cross(&body.cm)));
        Accelerations { linear, angular }
    }

    /// The position-sensor readings dP (2N), ordered `[1x 1z 2x 2z ...]`.
    pub fn position_readings(&self, s: &State) -> DVector<f64> {
        let c = &s.attitude;
        let mut out = DVector::zeros(2 * self.config.modules.len());
        for (m, module) in self.config.modules.iter().enumerate() {
            let d = s.position + (c - Matrix3::identity()) * module.position_sensor;
            let reading = selector() * module.rotation().transpose() * c.transpose() * d;
            out.fixed_rows_mut::<2>(2 * m).copy_from(&reading);
        }
        out
    }

    /// The accelerometer readings A (2N) in state `s`, with accelerations `acc` and base
    /// acceleration `base_acceleration`.
    pub fn accelerometer_readings(
        &self,
        s: &State,
        acc: &Accelerations,
        base_acceleration: &Vector3<f64>,
    ) -> DVector<f64> {
        let c = &s.attitude;
        let omega = &s.angular_velocity;
        let mut out = DVector::zeros(2 * self.config.modules.len());
        for (m, module) in self.config.modules.iter().enumerate() {
            let r = &module.accelerometer;
            let inertial = base_acceleration
                + acc.linear
                + c * (acc.angular.cross(r) + omega.cross(&omega.cross(r)));
            let reading = selector() * module.rotation().transpose() * c.transpose() * inertial;
            out.fixed_rows_mut::<2>(2 * m).copy_from(&reading);
        }
        out
    }

    fn modules(&self) -> usize {
        self.config.modules.len()
    }

    /// The state `[r; phi; r'; omega]` of the chart `C = C_0 exp(phi~)`.
    fn chart_state(&self, c0: &Matrix3<f64>, z: &DVector<f64>) -> State {
        let v = |i: usize| Vector3::new(z[i], z[i + 1], z[i + 2]);
        State {
            position: v(0),
            attitude: c0 * Rotation3::new(v(3)).into_inner(),
            velocity: v(6),
            angular_velocity: v(9),
        }
    }

    fn chart_inputs(&self, w: &DVector<f64>, u: &DVector<f64>) -> Inputs {
        Inputs {
            base_acceleration: Vector3::new(w[0], w[1], w[2]),
            direct_force: Vector3::new(w[3], w[4], w[5]),
            actuators: u.clone(),
        }
    }

    /// The state derivative `[r'; omega; r''; omega']` and the outputs `y_p = [dP; r'';
    /// omega']` and `y_s = [dP; A]` as functions of the stacked vector `[z; w; u]`.
    fn evaluate(&self, c0: &Matrix3<f64>, x: &DVector<f64>) -> DVector<f64> {
        let n = self.modules();
        let z = x.rows(0, 12).into_owned();
        let w = x.rows(12, 6).into_owned();
        let u = x.rows(18, 2 * n).into_owned();
        let s = self.chart_state(c0, &z);
        let inputs = self.chart_inputs(&w, &u);
        let acc = self.accelerations(&s, &inputs);
        let dp = self.position_readings(&s);
        let readings = self.accelerometer_readings(&s, &acc, &inputs.base_acceleration);
        let mut out = DVector::zeros(12 + 2 * n + 6 + 4 * n);
        out.fixed_rows_mut::<3>(0).copy_from(&s.velocity);
        out.fixed_rows_mut::<3>(3).copy_from(&s.angular_velocity);
        out.fixed_rows_mut::<3>(6).copy_from(&acc.linear);
        out.fixed_rows_mut::<3>(9).copy_from(&acc.angular);
        out.rows_mut(12, 2 * n).copy_from(&dp);
        out.fixed_rows_mut::<3>(12 + 2 * n).copy_from(&acc.linear);
        out.fixed_rows_mut::<3>(15 + 2 * n).copy_from(&acc.angular);
        out.rows_mut(18 + 2 * n, 2 * n).copy_from(&dp);
        out.rows_mut(18 + 4 * n, 2 * n).copy_from(&readings);
        out
    }

    /// The accelerometer readings as a function of `[r''; omega'; R0'']` at rest at `c0`:
    /// differentiated for T_X^A and A_1 of eq. (69).
    fn kinematic_readings(&self, c0: &Matrix3<f64>, x: &DVector<f64>) -> DVector<f64> {
        let s = State {
            position: Vector3::zeros(),
            attitude: *c0,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        let acc = Accelerations {
            linear: Vector3::new(x[0], x[1], x[2]),
            angular: Vector3::new(x[3], x[4], x[5]),
        };
        self.accelerometer_readings(&s, &acc, &Vector3::new(x[6], x[7], x[8]))
    }

    /// The Jacobians of the model at rest at attitude `theta` (rotation vector, rad), named
    /// as the contract's matrices. At `theta = 0` they are the exact linearization the TM's
    /// eq. (76) approximates analytically; at other attitudes they are the physically exact
    /// alternative to the TM's attitude terms (errata E13).
    pub fn linearize(&self, theta: Vector3<f64>) -> Linearization {
        let (n, u) = (self.modules(), self.config.umbilical_count());
        let c0 = Rotation3::new(theta).into_inner();
        // Rows of `evaluate`: [x_p' (12); y_p (2N+6); y_s (4N)]; columns: [x_p (12); w (6);
        // u (2N)]. Each block has its contract key's size.
        let j = jacobian(|x| self.evaluate(&c0, x), &DVector::zeros(18 + 2 * n), 1e-3);
        // Columns of `kinematic_readings`: [X'' (6); R0'' (3)].
        let k = jacobian(
            |x| self.kinematic_readings(&c0, x),
            &DVector::zeros(9),
            1e-3,
        );
        let (state, plant, sensor) = (0, 12, 12 + 2 * n + 6);
        let (x, w, input) = (0, 12, 18);
        let block = |m: &DMatrix<f64>, key: &str, row: usize, col: usize| {
            let e = contract::matrix(key).unwrap_or_else(|| panic!("`{key}` is a contract key"));
            m.view((row, col), (e.rows.of(n, u), e.cols.of(n, u)))
                .into_owned()
        };
        Linearization {
            position_sensor: block(&j, "position_sensor", plant, x),
            accel_sensor: block(&k, "accel_sensor", 0, 0),
            accel_base: block(&k, "accel_base", 0, 6),
            a: block(&j, "a", state, x),
            b1: block(&j, "b1", state, w),
            b2: block(&j, "b2", state, input),
            c: block(&j, "c", plant, x),
            d1: block(&j, "d1", plant, w),
            d2: block(&j, "d2", plant, input),
            c_sensor: block(&j, "c_sensor", sensor, x),
            d1_sensor: block(&j, "d1_sensor", sensor, w),
            d2_sensor: block(&j, "d2_sensor", sensor, input),
        }
    }
}

/// The Jacobian of `f` at `x0` by central differences with step `h` and `h/2`, combined by
/// one Richardson extrapolation: `(4 D(h/2) - D(h)) / 3`, truncation error O(h^4).
pub fn jacobian(
    f: impl Fn(&DVector<f64>) -> DVector<f64>,
    x0: &DVector<f64>,
    h: f64,
) -> DMatrix<f64> {
    let rows = f(x0).len();
    let mut j = DMatrix::zeros(rows, x0.len());
    let central = |i: usize, step: f64| {
        let (mut plus, mut minus) = (x0.clone(), x0.clone());
        plus[i] += step;
        minus[i] -= step;
        (f(&plus) - f(&minus)) / (2.0 * step)
    };
    for i in 0..x0.len() {
        let coarse = central(i, h);
        let fine = central(i, h / 2.0);
        j.set_column(i, &((fine * 4.0 - coarse) / 3.0));
    }
    j
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_linearization_names_every_first_order_contract_matrix() {
        let config = Config {
            name: alloc::string::String::from("test"),
            body: crate::config::RigidBody {
                mass: 20.0,
                cm: Vector3::new(0.01, 0.0, 0.05),
                inertia: Matrix3::from_diagonal(&Vector3::new(0.5, 0.6, 0.9)),
            },
            disturbance: Vector3::new(0.0, 0.0, 0.1),
            modules: (0..3)
                .map(|m| {
                    let (s, c) = libm::sincos(core::f64::consts::TAU * m as f64 / 3.0);
                    crate::config::Module {
                        sin: c,
                        cos: -s,
                        actuator: Vector3::new(0.2 * c, 0.2 * s, 0.0),
                        accelerometer: Vector3::new(0.2 * c, 0.2 * s, 0.03),
                        position_sensor: Vector3::new(0.22 * c, 0.22 * s, -0.02),
                    }
                })
                .collect(),
            umbilicals: alloc::vec![crate::config::Umbilical {
                attach: Vector3::new(0.1, 0.1, 0.0),
                stiffness: Matrix3::identity() * 10.0,
                damping: Matrix3::identity() * 0.2,
            }],
            uncertain_umbilical: None,
        };
        let l = TruthModel::new(config).unwrap().linearize(Vector3::zeros());
        let named = l.named();
        // The second-order matrices are the only ones left out, and the rest keep the
        // contract's order and sizes (N = 3, U = 1).
        let second_order = [
            "mass_matrix",
            "damping_matrix",
            "stiffness_matrix",
            "minv_k",
            "minv_c",
        ];
        let expected: Vec<&str> = contract::MATRICES
            .iter()
            .map(|e| e.key)
            .filter(|k| !second_order.contains(k))
            .collect();
        assert_eq!(named.iter().map(|(k, _)| *k).collect::<Vec<_>>(), expected);
        for (key, m) in named {
            let e = contract::matrix(key).unwrap();
            assert_eq!(m.shape(), (e.rows.of(3, 1), e.cols.of(3, 1)), "{key}");
        }
    }

    #[test]
    fn jacobian_of_a_smooth_map_is_accurate() {
        let f =
            |x: &DVector<f64>| DVector::from_vec(alloc::vec![libm::sin(x[0]) * x[1], x[1] * x[1]]);
        let x0 = DVector::from_vec(alloc::vec![0.3, 2.0]);
        let j = jacobian(f, &x0, 1e-3);
        let exact =
            DMatrix::from_row_slice(2, 2, &[libm::cos(0.3) * 2.0, libm::sin(0.3), 0.0, 4.0]);
        assert!((j - exact).amax() < 1e-11);
    }
}
