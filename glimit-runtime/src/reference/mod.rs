//! The reference evaluator: the TM's equations transcribed block by block with fixed-size
//! nalgebra matrices, for any N >= 1 modules and U >= 0 umbilicals.
//!
//! It is deliberately plain: every method recomputes from the [`Config`], one equation at a
//! time, so that a reader can hold it against the TM line by line. It is the oracle for the
//! generated code, and it is itself checked against the nonlinear truth model
//! ([`crate::truth`]).
//!
//! Matrices whose size depends on N or U are written into caller storage by the `fill_*`
//! methods (any nalgebra storage of the right size: a `DMatrix` or an `SMatrix`; a wrong
//! size is a caller bug and panics in nalgebra's bounds checks); the
//! [`Matrices`](crate::Matrices) set and the typed [`ReferenceModel`] are built on them.

mod typed;

pub use typed::ReferenceModel;

use nalgebra::{
    Dim, Matrix, Matrix2x3, Matrix2x6, Matrix3, Matrix3x6, Matrix6, Matrix6x2, Matrix6x3, SMatrix,
    StorageMut, Vector3,
};

use crate::config::Config;
use crate::error::ModelError;
use crate::skew::{attitude_skew, axis_selector, skew};

/// A 12x12 matrix (A_p).
pub type Matrix12 = SMatrix<f64, 12, 12>;
/// A 12x6 matrix (B_1p).
pub type Matrix12x6 = SMatrix<f64, 12, 6>;
/// A 12x3 matrix (the left factors of eqs. 91-92).
pub type Matrix12x3 = SMatrix<f64, 12, 3>;
/// A 3x12 matrix (the right factors of eqs. 91-92).
pub type Matrix3x12 = SMatrix<f64, 3, 12>;

/// The reference evaluator of one numeric configuration.
///
/// By default it evaluates at the linearization point theta = 0. [`Reference::at_attitude`]
/// evaluates the TM's first-order attitude terms ((I + theta~), R~_Fa, R~_Fd of eq. 57 and
/// A_1 = S C_m^T (I - theta~) of eq. 69) at a given attitude, reproducing the TM literally.
/// Those matrices are *not* first-order-accurate Jacobians at that attitude (errata E13):
/// for the physically exact linearization at an attitude use
/// [`TruthModel::linearize`](crate::truth::TruthModel::linearize).
///
/// ```
/// # #[cfg(feature = "spec")] {
/// use glimit_runtime::Reference;
///
/// # let spec = glimit_runtime::spec::Spec::from_path("../specs/glimit.toml".as_ref()).unwrap();
/// # let config = spec.resolve_with(&[]).unwrap();
/// let r = Reference::new(config).unwrap();
/// // M_X (eq. 60a): the mass on the translational diagonal, the inertia below.
/// let m = r.mass_matrix();
/// assert_eq!(m[(0, 0)], 25.0);
/// assert_eq!(m[(3, 3)], 0.55);
/// // M_X^-1 K_X by the closed-form inverse of eq. (83) equals the numerical inverse.
/// let numeric = m.try_inverse().unwrap() * r.stiffness_matrix();
/// assert!((r.minv_k() - numeric).amax() < 1e-12 * numeric.amax());
/// # }
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    config: Config,
    theta: Vector3<f64>,
    /// I_M^-1, computed once per configuration (eq. 83 uses it in three blocks).
    inertia_inverse: Matrix3<f64>,
}

impl Reference {
    /// A reference evaluator for a validated configuration.
    ///
    /// Fails with the configuration's [`ModelError`] when it is invalid, including
    /// [`ModelError::Overflow`] when the values are finite but so large that a matrix of the
    /// model would not be ([`Config::check_overflow`]; never a silent NaN).
    pub fn new(config: Config) -> Result<Self, ModelError> {
        let inertia_inverse = checked(&config, &Vector3::zeros())?;
        Ok(Reference {
            config,
            theta: Vector3::zeros(),
            inertia_inverse,
        })
    }

    /// The same model with the TM's attitude terms evaluated at `theta` (rad), literally as
    /// the TM writes them; see the type's docs and errata E13. Fails when `theta` is not
    /// finite, or so large that the attitude terms overflow ([`Config::check_overflow`]).
    pub fn at_attitude(mut self, theta: Vector3<f64>) -> Result<Self, ModelError> {
        if !theta.iter().all(|x| x.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "the attitude theta",
            });
        }
        self.config.check_overflow(&theta)?;
        self.theta = theta;
        Ok(self)
    }

    /// The configuration evaluated.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Changes the configuration in place (for evaluating many parameter values without
    /// rebuilding the evaluator) and validates the result as [`Reference::new`] does; on an
    /// error the evaluator keeps its previous configuration. The module and umbilical
    /// counts may change here, but not under a [`ReferenceModel`], whose const sizes fix
    /// them.
    pub fn update(&mut self, change: impl FnOnce(&mut Config)) -> Result<(), ModelError> {
        self.update_if(change, |_| Ok(()))
    }

    /// [`Reference::update`], keeping the change only if `accept` also passes it.
    pub(crate) fn update_if(
        &mut self,
        change: impl FnOnce(&mut Config),
        accept: impl FnOnce(&Config) -> Result<(), ModelError>,
    ) -> Result<(), ModelError> {
        let mut config = self.config.clone();
        change(&mut config);
        accept(&config)?;
        let inertia_inverse = checked(&config, &self.theta)?;
        self.config = config;
        self.inertia_inverse = inertia_inverse;
        Ok(())
    }

    /// The attitude theta at which the attitude terms are evaluated (zero by default).
    pub fn theta(&self) -> Vector3<f64> {
        self.theta
    }

    /// N.
    pub fn module_count(&self) -> usize {
        self.config.modules.len()
    }

    /// U.
    pub fn umbilical_count(&self) -> usize {
        self.config.umbilicals.len()
    }

    fn r_c(&self) -> Vector3<f64> {
        self.config.body.cm
    }

    /// I_M^-1, the inverse of the inertia about the CM (validated positive definite, so
    /// it exists).
    pub fn inertia_inverse(&self) -> Matrix3<f64> {
        self.inertia_inverse
    }

    /// P_i = [I_3, -r~_ui] (eq. 31): X to the deformation of umbilical i.
    pub fn umbilical_deformation(&self, i: usize) -> Matrix3x6<f64> {
        rigid_point_map(&self.config.umbilicals[i].attach)
    }

    /// M_X of eq. (60a): [[M I, -M r~_c], [0, I_m]].
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        let m = self.config.body.mass;
        let mut mx = Matrix6::zeros();
        mx.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        mx.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-skew(&self.r_c()) * m));
        mx.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&self.config.body.inertia);
        mx
    }

    /// M_X^-1 in the closed form of eq. (83): [[M^-1 I, r~_c I_M^-1], [0, I_M^-1]].
    pub fn mass_matrix_inverse(&self) -> Matrix6<f64> {
        let i_inv = self.inertia_inverse();
        let mut inv = Matrix6::zeros();
        inv.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() / self.config.body.mass));
        inv.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(skew(&self.r_c()) * i_inv));
        inv.fixed_view_mut::<3, 3>(3, 3).copy_from(&i_inv);
        inv
    }

    /// `sum_i [G_i P_i; r~_Fui G_i P_i]`: the shape shared by C_X (60b) and K_X (60c).
    fn umbilical_sum(&self, coefficient: impl Fn(usize) -> Matrix3<f64>) -> Matrix6<f64> {
        let r_c = self.r_c();
        (0..self.umbilical_count()).fold(Matrix6::zeros(), |acc, i| {
            let u = &self.config.umbilicals[i];
            let gp = coefficient(i) * self.umbilical_deformation(i);
            let mut term = Matrix6::zeros();
            term.fixed_view_mut::<3, 6>(0, 0).copy_from(&gp);
            term.fixed_view_mut::<3, 6>(3, 0)
                .copy_from(&(skew(&(u.attach - r_c)) * gp));
            acc + term
        })
    }

    /// C_X of eq. (60b).
    pub fn damping_matrix(&self) -> Matrix6<f64> {
        self.umbilical_sum(|i| self.config.umbilicals[i].damping)
    }

    /// K_X of eq. (60c).
    pub fn stiffness_matrix(&self) -> Matrix6<f64> {
        self.umbilical_sum(|i| self.config.umbilicals[i].stiffness)
    }

    /// M_X^-1 K_X (eq. 75).
    pub fn minv_k(&self) -> Matrix6<f64> {
        self.mass_matrix_inverse() * self.stiffness_matrix()
    }

    /// M_X^-1 C_X (eq. 75).
    pub fn minv_c(&self) -> Matrix6<f64> {
        self.mass_matrix_inverse() * self.damping_matrix()
    }

    /// A_p of eq. (76): [[0, I], [-M_X^-1 K_X, -M_X^-1 C_X]].
    pub fn a(&self) -> Matrix12 {
        let mut a = Matrix12::zeros();
        a.fixed_view_mut::<6, 6>(0, 6)
            .copy_from(&Matrix6::identity());
        a.fixed_view_mut::<6, 6>(6, 0).copy_from(&-self.minv_k());
        a.fixed_view_mut::<6, 6>(6, 6).copy_from(&-self.minv_c());
        a
    }

    /// The lower half of B_1p (errata E1): X'' per unit w = [R0''; f_d],
    /// [-M_X^-1 [M I; 0], M_X^-1 [(I + theta~); R~_Fd]].
    pub fn disturbance_acceleration(&self) -> Matrix6<f64> {
        let inv = self.mass_matrix_inverse();
        let mut base = Matrix6x3::zeros();
        base.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.config.body.mass));
        let mut direct = Matrix6x3::zeros();
        direct
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() + skew(&self.theta)));
        direct
            .fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&attitude_skew(
                &(self.config.disturbance - self.r_c()),
                &self.theta,
            ));
        let mut lower = Matrix6::zeros();
        lower.fixed_view_mut::<6, 3>(0, 0).copy_from(&(-inv * base));
        lower
            .fixed_view_mut::<6, 3>(0, 3)
            .copy_from(&(inv * direct));
        lower
    }

    /// B_1p (12x6, errata E1).
    pub fn b1(&self) -> Matrix12x6 {
        let mut b1 = Matrix12x6::zeros();
        b1.fixed_view_mut::<6, 6>(6, 0)
            .copy_from(&self.disturbance_acceleration());
        b1
    }

    /// The generalized force of module m per unit [F_mx; F_mz] (eq. 60d):
    /// [(I + theta~) C_m S^T; R~_Fam C_m S^T].
    pub fn actuator_force(&self, m: usize) -> Matrix6x2<f64> {
        let module = &self.config.modules[m];
        let cs = module.rotation() * axis_selector::<f64>().transpose();
        let r_fa = module.actuator - self.r_c();
        let mut f = Matrix6x2::zeros();
        f.fixed_view_mut::<3, 2>(0, 0)
            .copy_from(&((Matrix3::identity() + skew(&self.theta)) * cs));
        f.fixed_view_mut::<3, 2>(3, 0)
            .copy_from(&(attitude_skew(&r_fa, &self.theta) * cs));
        f
    }

    /// X'' per unit [F_mx; F_mz]: M_X^-1 times [`Reference::actuator_force`] (the lower
    /// rows of B_2p's two columns for module m).
    pub fn actuator_acceleration(&self, m: usize) -> Matrix6x2<f64> {
        self.mass_matrix_inverse() * self.actuator_force(m)
    }

    /// Rows 2m, 2m+1 of T_X^P (eq. 74): S C_m^T [I, -r~_pm].
    pub fn position_rows(&self, m: usize) -> Matrix2x6<f64> {
        let module = &self.config.modules[m];
        axis_selector::<f64>()
            * module.rotation().transpose()
            * rigid_point_map(&module.position_sensor)
    }

    /// Rows 2m, 2m+1 of T_X^A (eq. 69): S C_m^T [I, -r~_am].
    pub fn accel_rows(&self, m: usize) -> Matrix2x6<f64> {
        let module = &self.config.modules[m];
        axis_selector::<f64>()
            * module.rotation().transpose()
            * rigid_point_map(&module.accelerometer)
    }

    /// Rows 2m, 2m+1 of A_1 (eq. 69): S C_m^T (I - theta~).
    pub fn accel_base_rows(&self, m: usize) -> Matrix2x3<f64> {
        let module = &self.config.modules[m];
        axis_selector::<f64>()
            * module.rotation().transpose()
            * (Matrix3::identity() - skew(&self.theta))
    }

    /// Writes T_X^P (2N x 6).
    pub fn fill_position_sensor<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        for m in 0..self.module_count() {
            out.fixed_view_mut::<2, 6>(2 * m, 0)
                .copy_from(&self.position_rows(m));
        }
    }

    /// Writes T_X^A (2N x 6).
    pub fn fill_accel_sensor<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        for m in 0..self.module_count() {
            out.fixed_view_mut::<2, 6>(2 * m, 0)
                .copy_from(&self.accel_rows(m));
        }
    }

    /// Writes A_1 (2N x 3).
    pub fn fill_accel_base<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        for m in 0..self.module_count() {
            out.fixed_view_mut::<2, 3>(2 * m, 0)
                .copy_from(&self.accel_base_rows(m));
        }
    }

    /// Writes B_2p (12 x 2N) of eq. (76): [0; M_X^-1 [F columns]] U_T.
    pub fn fill_b2<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        out.fill(0.0);
        for m in 0..self.module_count() {
            out.fixed_view_mut::<6, 2>(6, 2 * m)
                .copy_from(&self.actuator_acceleration(m));
        }
    }

    /// Writes C_p ((2N+6) x 12): [[T_X^P, 0], [-M_X^-1 K_X, -M_X^-1 C_X]].
    pub fn fill_c<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(&self, out: &mut Matrix<f64, R, C, S>) {
        out.fill(0.0);
        let rows = 2 * self.module_count();
        for m in 0..self.module_count() {
            out.fixed_view_mut::<2, 6>(2 * m, 0)
                .copy_from(&self.position_rows(m));
        }
        out.fixed_view_mut::<6, 6>(rows, 0)
            .copy_from(&-self.minv_k());
        out.fixed_view_mut::<6, 6>(rows, 6)
            .copy_from(&-self.minv_c());
    }

    /// Writes D_1p ((2N+6) x 6): [0; lower B_1p] (errata E1, E2).
    pub fn fill_d1<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        out.fill(0.0);
        let rows = 2 * self.module_count();
        out.fixed_view_mut::<6, 6>(rows, 0)
            .copy_from(&self.disturbance_acceleration());
    }

    /// Writes D_2p ((2N+6) x 2N): [0; lower B_2p] (errata E2).
    pub fn fill_d2<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        out.fill(0.0);
        let rows = 2 * self.module_count();
        for m in 0..self.module_count() {
            out.fixed_view_mut::<6, 2>(rows, 2 * m)
                .copy_from(&self.actuator_acceleration(m));
        }
    }

    /// Writes `c_sensor` (4N x 12): [[T_X^P, 0], [T_X^A (-M_X^-1 K_X), T_X^A (-M_X^-1 C_X)]],
    /// the accelerometers A = T_X^A X'' + A_1 R0'' with X'' from eq. (75).
    pub fn fill_c_sensor<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        let n = self.module_count();
        let (minv_k, minv_c) = (self.minv_k(), self.minv_c());
        out.fill(0.0);
        for m in 0..n {
            let ta = self.accel_rows(m);
            out.fixed_view_mut::<2, 6>(2 * m, 0)
                .copy_from(&self.position_rows(m));
            out.fixed_view_mut::<2, 6>(2 * n + 2 * m, 0)
                .copy_from(&(-ta * minv_k));
            out.fixed_view_mut::<2, 6>(2 * n + 2 * m, 6)
                .copy_from(&(-ta * minv_c));
        }
    }

    /// Writes `d1_sensor` (4N x 6): [0; T_X^A lower(B_1p) + [A_1, 0]].
    pub fn fill_d1_sensor<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        let n = self.module_count();
        let lower = self.disturbance_acceleration();
        out.fill(0.0);
        for m in 0..n {
            let mut rows = self.accel_rows(m) * lower;
            let mut base = rows.fixed_view_mut::<2, 3>(0, 0);
            base += self.accel_base_rows(m);
            out.fixed_view_mut::<2, 6>(2 * n + 2 * m, 0)
                .copy_from(&rows);
        }
    }

    /// Writes `d2_sensor` (4N x 2N): [0; T_X^A lower(B_2p)].
    pub fn fill_d2_sensor<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        let n = self.module_count();
        out.fill(0.0);
        for row in 0..n {
            let ta = self.accel_rows(row);
            for m in 0..n {
                out.fixed_view_mut::<2, 2>(2 * n + 2 * row, 2 * m)
                    .copy_from(&(ta * self.actuator_acceleration(m)));
            }
        }
    }

    /// The left factor shared by eqs. (91) and (92) (errata E8, E9):
    /// [0_6x3; -M_X^-1 [I; (r~_Fu)_0]] for the uncertain umbilical.
    fn umbilical_left(&self, i: usize) -> Matrix12x3 {
        let mut arm = Matrix6x3::zeros();
        arm.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        arm.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&skew(&(self.config.umbilicals[i].attach - self.r_c())));
        let mut left = Matrix12x3::zeros();
        left.fixed_view_mut::<6, 3>(6, 0)
            .copy_from(&(-self.mass_matrix_inverse() * arm));
        left
    }

    /// Delta A_K = left * Delta K_u * right (eq. 91, errata E8), for the uncertain umbilical.
    pub fn stiffness_uncertainty(&self) -> Option<(Matrix12x3, Matrix3x12)> {
        let i = self.config.uncertain_umbilical?;
        let mut right = Matrix3x12::zeros();
        right
            .fixed_view_mut::<3, 6>(0, 0)
            .copy_from(&self.umbilical_deformation(i));
        Some((self.umbilical_left(i), right))
    }

    /// Delta A_C = left * Delta C_u * right (eq. 92, errata E9), for the uncertain umbilical.
    pub fn damping_uncertainty(&self) -> Option<(Matrix12x3, Matrix3x12)> {
        let i = self.config.uncertain_umbilical?;
        let mut right = Matrix3x12::zeros();
        right
            .fixed_view_mut::<3, 6>(0, 6)
            .copy_from(&self.umbilical_deformation(i));
        Some((self.umbilical_left(i), right))
    }

    /// Writes the cg factors of eq. (93) generalised to U umbilicals (errata E10):
    /// left (12 x 3U) = [0; -[L_1 ... L_U]], L_i = [r~_c0 I_M^-1 ((r~_Fui)_0 - r~_c0);
    /// -I_M^-1 r~_c0]; right (3U x 12) = [[K_i P_i, C_i P_i]; ...].
    pub fn fill_cg_uncertainty<R1: Dim, C1: Dim, S1, R2: Dim, C2: Dim, S2>(
        &self,
        left: &mut Matrix<f64, R1, C1, S1>,
        right: &mut Matrix<f64, R2, C2, S2>,
    ) where
        S1: StorageMut<f64, R1, C1>,
        S2: StorageMut<f64, R2, C2>,
    {
        let r_c_skew = skew(&self.r_c());
        let i_inv = self.inertia_inverse();
        left.fill(0.0);
        right.fill(0.0);
        for (i, u) in self.config.umbilicals.iter().enumerate() {
            let r_fu_skew = skew(&(u.attach - self.r_c()));
            let top = r_c_skew * i_inv * (r_fu_skew - r_c_skew);
            let bottom = -i_inv * r_c_skew;
            left.fixed_view_mut::<3, 3>(6, 3 * i).copy_from(&-top);
            left.fixed_view_mut::<3, 3>(9, 3 * i).copy_from(&-bottom);
            let p = self.umbilical_deformation(i);
            right
                .fixed_view_mut::<3, 6>(3 * i, 0)
                .copy_from(&(u.stiffness * p));
            right
                .fixed_view_mut::<3, 6>(3 * i, 6)
                .copy_from(&(u.damping * p));
        }
    }

    /// The left factor of eq. (94) (errata E11): [0_6x6; [r~_c0 I_M^-1, 0; 0, -I_M^-1 R~_c0]],
    /// with R~_c0 of errata E12 at the model's attitude.
    pub fn cg_input_left(&self) -> Matrix12x6 {
        let i_inv = self.inertia_inverse();
        let mut left = Matrix12x6::zeros();
        left.fixed_view_mut::<3, 3>(6, 0)
            .copy_from(&(skew(&self.r_c()) * i_inv));
        left.fixed_view_mut::<3, 3>(9, 3)
            .copy_from(&(-i_inv * attitude_skew(&self.r_c(), &self.theta)));
        left
    }

    /// Writes the right factor of eq. (94) (6 x 2N, errata E11):
    /// [[((R~_Fa1)_0 - R~_c0) C_1 ...]; [C_1 ... C_N]] U_T.
    pub fn fill_cg_input_right<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        out: &mut Matrix<f64, R, C, S>,
    ) {
        let r_c_att = attitude_skew(&self.r_c(), &self.theta);
        for (m, module) in self.config.modules.iter().enumerate() {
            let cs = module.rotation() * axis_selector::<f64>().transpose();
            let r_fa = module.actuator - self.r_c();
            out.fixed_view_mut::<3, 2>(0, 2 * m)
                .copy_from(&((attitude_skew(&r_fa, &self.theta) - r_c_att) * cs));
            out.fixed_view_mut::<3, 2>(3, 2 * m).copy_from(&cs);
        }
    }
}

/// Validates `config` for a model evaluated at `theta` and inverts its inertia: I_M^-1, or
/// why the model cannot be built.
fn checked(config: &Config, theta: &Vector3<f64>) -> Result<Matrix3<f64>, ModelError> {
    config.validate_at(theta)?;
    config
        .body
        .inertia
        .try_inverse()
        .filter(|inv| inv.iter().all(|x| x.is_finite()))
        .ok_or(ModelError::InertiaNotPositiveDefinite)
}

/// [I_3, -r~] (eqs. 31, 67, 72): X to the small displacement of the platform point r.
pub fn rigid_point_map(r: &Vector3<f64>) -> Matrix3x6<f64> {
    let mut p = Matrix3x6::zeros();
    p.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    p.fixed_view_mut::<3, 3>(0, 3).copy_from(&-skew(r));
    p
}
