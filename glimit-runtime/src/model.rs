//! The [`IsolatorModel`] trait and the matrix sets it returns, named as in the contract
//! (`model-output.md`): every matrix of eqs. (60), (69), (74), (76) and (91)-(94).
//!
//! Sizes are const generics, so everything here is stack-allocated and `no_std`:
//! `NU = 2N` (control inputs, also the number of accelerometer and of position-sensor
//! outputs), `NY = 2N + 6` (the outputs y_p of eq. 76), `NS = 4N` (the sensor outputs
//! y_s = [dP; A]) and `NG = 3U` (one 3-block per umbilical in the cg factors of eq. 93).

use nalgebra::{Matrix6, RealField, SMatrix};

use crate::error::ModelError;

/// The plant of eq. (76): `x_p' = A x_p + B1 w + B2 u`, `y_p = C x_p + D1 w + D2 u`, with
/// `x_p = [X; X']`, `w = [R0''; f_d]`, `u = f_a` and `y_p = [dP; X'']`.
///
/// The names of every state, input and output, with units, are in [`crate::contract`].
///
/// ```
/// # #[cfg(feature = "spec")] {
/// use glimit_runtime::{IsolatorModel, Reference, ReferenceModel, StateSpace};
/// use nalgebra::SVector;
///
/// # let spec = glimit_runtime::spec::Spec::from_path("../specs/glimit.toml".as_ref()).unwrap();
/// # let config = spec.resolve_with(&[]).unwrap();
/// // N = 3 modules, U = 2 umbilicals: NU = 6, NY = 12, NS = 12, NG = 6.
/// let model = ReferenceModel::<6, 12, 12, 6>::new(Reference::new(config).unwrap()).unwrap();
/// let p: StateSpace<f64, 6, 12> = model.state_space();
///
/// // A 1 micro-g base acceleration along x, the platform at rest: y_p = D1 w.
/// let mut w = SVector::<f64, 6>::zeros();
/// w[0] = 9.81e-6; // m/s^2
/// let y = p.d1 * w;
/// // No spring is stretched yet and X is measured from the base, so the platform's relative
/// // acceleration X'' (rows 2N.. of y_p) is exactly -R0'': the base accelerates away from it.
/// assert_eq!(y[6], -9.81e-6);
/// assert!(y.rows(7, 5).amax() == 0.0);
/// # }
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateSpace<T, const NU: usize, const NY: usize> {
    /// A_p (12x12).
    pub a: SMatrix<T, 12, 12>,
    /// B_1p (12x6): disturbance input w = [R0'' (inertial axes); f_d (platform axes)] (errata E1).
    pub b1: SMatrix<T, 12, 6>,
    /// B_2p (12x2N): control input u = [F_1x F_1z ... F_Nx F_Nz] (eq. 41).
    pub b2: SMatrix<T, 12, NU>,
    /// C_p ((2N+6)x12) for y_p = [dP; X''].
    pub c: SMatrix<T, NY, 12>,
    /// D_1p ((2N+6)x6).
    pub d1: SMatrix<T, NY, 6>,
    /// D_2p ((2N+6)x2N).
    pub d2: SMatrix<T, NY, NU>,
}

impl<T, const NU: usize, const NY: usize> StateSpace<T, NU, NY> {
    /// The entries of the six matrices in contract order (A_p, B_1p, B_2p, C_p, D_1p, D_2p),
    /// each column-major, as nalgebra stores them: 576 for N = 3.
    pub fn as_slices(&self) -> [&[T]; 6] {
        [
            self.a.as_slice(),
            self.b1.as_slice(),
            self.b2.as_slice(),
            self.c.as_slice(),
            self.d1.as_slice(),
            self.d2.as_slice(),
        ]
    }

    /// [`StateSpace::as_slices`], mutable.
    pub fn as_mut_slices(&mut self) -> [&mut [T]; 6] {
        [
            self.a.as_mut_slice(),
            self.b1.as_mut_slice(),
            self.b2.as_mut_slice(),
            self.c.as_mut_slice(),
            self.d1.as_mut_slice(),
            self.d2.as_mut_slice(),
        ]
    }
}

/// The output map of the physical sensors, y_s = [dP; A] (eqs. 69, 74, 76): position
/// sensors first, then accelerometers, each ordered `[1x 1z 2x 2z ...]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorOutput<T, const NU: usize, const NS: usize> {
    /// `c_sensor` (4N x 12).
    pub c: SMatrix<T, NS, 12>,
    /// `d1_sensor` (4N x 6).
    pub d1: SMatrix<T, NS, 6>,
    /// `d2_sensor` (4N x 2N).
    pub d2: SMatrix<T, NS, NU>,
}

/// A perturbation in factored form, `left * Delta * right` (TM section 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Factor<T, const K: usize, const C: usize> {
    /// The left factor (12 x K).
    pub left: SMatrix<T, 12, K>,
    /// The right factor (K x C).
    pub right: SMatrix<T, K, C>,
}

/// The parametric uncertainty of TM section 4, as left/right factors.
///
/// To first order, `A_p(K0 + dK, C0 + dC, r_c0 (1 + d)) = A_0 + L_K dK R_K + L_C dC R_C
/// + L_cg (d I_3U) R_cg`, and `B_2p(r_c0 (1 + d)) = B_2p0 + L_B (d I_6) R_B`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Uncertainty<T, const NU: usize, const NG: usize> {
    /// Delta A_K for Delta K_u of the uncertain umbilical (eq. 91, errata E8); `None` when the
    /// spec names no `[uncertainty]` umbilical.
    pub stiffness: Option<Factor<T, 3, 12>>,
    /// Delta A_C for Delta C_u (eq. 92, errata E9); `None` as for `stiffness`.
    pub damping: Option<Factor<T, 3, 12>>,
    /// Delta A_cg for delta_cg I_3U, one 3-block per umbilical (eq. 93 generalised, errata E10).
    pub cg: Factor<T, NG, 12>,
    /// Delta B_2p for delta_cg I_6 (eq. 94, errata E11).
    pub cg_input: Factor<T, 6, NU>,
}

/// A linearized isolator model: what the derive macro generates and the reference
/// evaluator implements, so analysis code written against it runs on either.
///
/// All matrices are evaluated at the linearization point theta = 0 (see the crate docs on
/// the TM's attitude terms, errata E13). The const parameters are `NU = 2N`, `NY = 2N + 6`,
/// `NS = 4N` and `NG = 3U`.
///
/// The infallible methods assume the configuration is valid (mass > 0, inertia symmetric
/// positive definite, every value finite); [`IsolatorModel::check`] says whether it is.
/// With an invalid configuration they return non-finite or meaningless numbers, never panic.
///
/// Code written against the trait runs on generated models and on the reference evaluator
/// alike; the derive emits the const parameters of each model as associated constants.
///
/// ```
/// # #[cfg(feature = "spec")] {
/// use glimit_runtime::{IsolatorModel, Reference, ReferenceModel};
///
/// /// The undamped natural frequencies of the umbilical suspension, M_X^-1 K_X (eq. 75).
/// fn stiffness_eigenvalues<M, const NU: usize, const NY: usize, const NS: usize, const NG: usize>(
///     m: &M,
/// ) -> Result<nalgebra::Vector6<f64>, glimit_runtime::ModelError>
/// where
///     M: IsolatorModel<NU, NY, NS, NG, Scalar = f64>,
/// {
///     m.check()?;
///     Ok(m.minv_k().complex_eigenvalues().map(|z| z.re))
/// }
///
/// # let spec = glimit_runtime::spec::Spec::from_path("../specs/glimit.toml".as_ref()).unwrap();
/// # let config = spec.resolve_with(&[]).unwrap();
/// let model = ReferenceModel::<6, 12, 12, 6>::new(Reference::new(config).unwrap()).unwrap();
/// let ev = stiffness_eigenvalues(&model).unwrap();
/// // Two point umbilicals leave one rotation free: one eigenvalue is zero, the rest positive.
/// assert!(ev.iter().all(|&l| l > -1e-9));
/// assert!(ev.iter().filter(|&&l| l.abs() < 1e-9).count() == 1);
/// # }
/// ```
pub trait IsolatorModel<const NU: usize, const NY: usize, const NS: usize, const NG: usize> {
    /// The scalar type, `f64` or `f32`.
    type Scalar: RealField + Copy + Into<f64>;

    /// Checks the runtime configuration: the constraints the spec could not check when it was
    /// read because they depend on runtime parameters.
    fn check(&self) -> Result<(), ModelError>;

    /// M_X, the mass matrix of eq. (60a).
    fn mass_matrix(&self) -> Matrix6<Self::Scalar>;
    /// C_X, the damping matrix of eq. (60b).
    fn damping_matrix(&self) -> Matrix6<Self::Scalar>;
    /// K_X, the stiffness matrix of eq. (60c).
    fn stiffness_matrix(&self) -> Matrix6<Self::Scalar>;
    /// M_X^-1 K_X (eq. 75), with the closed-form inverse of eq. (83).
    fn minv_k(&self) -> Matrix6<Self::Scalar>;
    /// M_X^-1 C_X (eq. 75).
    fn minv_c(&self) -> Matrix6<Self::Scalar>;
    /// T_X^P, the position-sensor map dP = T_X^P X of eq. (74) (2N x 6).
    fn position_sensor(&self) -> SMatrix<Self::Scalar, NU, 6>;
    /// T_X^A, the accelerometer map of eq. (69): A = T_X^A X'' + A_1 R0'' (2N x 6).
    fn accel_sensor(&self) -> SMatrix<Self::Scalar, NU, 6>;
    /// A_1, the base-acceleration term of eq. (69) (2N x 3).
    fn accel_base(&self) -> SMatrix<Self::Scalar, NU, 3>;
    /// The plant of eq. (76).
    fn state_space(&self) -> StateSpace<Self::Scalar, NU, NY>;
    /// The sensor output map y_s = [dP; A] (eqs. 69, 74, 76).
    fn sensor_output(&self) -> SensorOutput<Self::Scalar, NU, NS>;
    /// The section 4 uncertainty factors (eqs. 91-94, errata E8-E11).
    fn uncertainty(&self) -> Uncertainty<Self::Scalar, NU, NG>;

    /// [`IsolatorModel::state_space`], after [`IsolatorModel::check`].
    fn try_state_space(&self) -> Result<StateSpace<Self::Scalar, NU, NY>, ModelError> {
        self.check()?;
        Ok(self.state_space())
    }
}
