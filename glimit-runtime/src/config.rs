//! The numeric configuration of an isolation system: what the reference evaluator and the
//! truth model evaluate. The spec reader resolves a spec (and its runtime parameters) into
//! one of these.
//!
//! All points are in platform body coordinates, from the platform origin (the TM's r_c,
//! r_d, r_u, r_f, r_a, r_p); SI units.

use alloc::string::String;
use alloc::vec::Vec;

use nalgebra::{Matrix3, Vector3};

use crate::error::ModelError;
use crate::skew::module_rotation;

/// A rigid body: mass M, centre of mass r_c and inertia I_m about the CM.
///
/// `inertia` is the TM's I_m of eq. (18), `[[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz,
/// Izz]]`: the ordinary inertia tensor, whose off-diagonal entries are minus the products of
/// inertia.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBody {
    /// M (kg).
    pub mass: f64,
    /// r_c (m), platform coordinates.
    pub cm: Vector3<f64>,
    /// I_m (kg m^2), about the body's own CM, platform axes.
    pub inertia: Matrix3<f64>,
}

impl RigidBody {
    /// The composite of several bodies fixed together: total mass, mass-weighted CM, and the
    /// inertia about the composite CM by the parallel-axis theorem,
    /// `J = sum_i J_i + m_i (|d_i|^2 I - d_i d_i^T)`, `d_i = r_ci - r_c`.
    pub fn composite(bodies: &[RigidBody]) -> RigidBody {
        let mass: f64 = bodies.iter().map(|b| b.mass).sum();
        let cm = bodies
            .iter()
            .fold(Vector3::zeros(), |acc, b| acc + b.cm * b.mass)
            / mass;
        let inertia = bodies.iter().fold(Matrix3::zeros(), |acc, b| {
            let d = b.cm - cm;
            acc + b.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        });
        RigidBody { mass, cm, inertia }
    }

    /// Checks mass > 0, finiteness, and that I_m is symmetric positive definite.
    pub fn validate(&self) -> Result<(), ModelError> {
        if !self.mass.is_finite() {
            return Err(ModelError::NonFinite { what: "the mass" });
        }
        if self.mass <= 0.0 {
            return Err(ModelError::NonPositiveMass(self.mass));
        }
        if !self.cm.iter().all(|x| x.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "the centre of mass",
            });
        }
        validate_inertia(&self.inertia)
    }
}

pub use crate::validate::validate_inertia;

/// One isolator module (IM): a dual-axis actuator, two accelerometers, two position sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Module {
    /// sin theta_m of the azimuth (eq. 24), from [`crate::trig`].
    pub sin: f64,
    /// cos theta_m.
    pub cos: f64,
    /// r_f (m): where the actuator force acts.
    pub actuator: Vector3<f64>,
    /// r_a (m): the accelerometers.
    pub accelerometer: Vector3<f64>,
    /// r_p (m): the position sensors.
    pub position_sensor: Vector3<f64>,
}

impl Module {
    /// C_m of eq. (24): module axes to platform axes.
    pub fn rotation(&self) -> Matrix3<f64> {
        module_rotation(self.sin, self.cos)
    }
}

/// One umbilical: a spring and damper between an attach point on the platform and one on
/// the base (eqs. 29-37). K_u and C_u act in inertial axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Umbilical {
    /// r_u (m): the attach point on the platform.
    pub attach: Vector3<f64>,
    /// K_u (N/m).
    pub stiffness: Matrix3<f64>,
    /// C_u (N s/m).
    pub damping: Matrix3<f64>,
}

/// A numeric configuration: one platform (the composite body), N >= 1 modules, U >= 0
/// umbilicals, the disturbance point and the uncertain umbilical of section 4.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Free text, from the spec's `name`.
    pub name: String,
    /// The composite rigid body: the TM's M, r_c and I_m.
    pub body: RigidBody,
    /// r_d (m): where the direct disturbance force f_d acts.
    pub disturbance: Vector3<f64>,
    /// The modules, m = 1..N, in input/output order.
    pub modules: Vec<Module>,
    /// The umbilicals, i = 1..U.
    pub umbilicals: Vec<Umbilical>,
    /// The umbilical carrying Delta K_u and Delta C_u (0-based), if any.
    pub uncertain_umbilical: Option<usize>,
}

impl Config {
    /// Checks everything the model assumes: a valid body, at least one module, finite
    /// geometry and coefficients, an uncertain umbilical that exists, and no number of the
    /// model at rest beyond f64 ([`Config::check_overflow`]).
    pub fn validate(&self) -> Result<(), ModelError> {
        self.validate_at(&Vector3::zeros())
    }

    /// [`Config::validate`] with the overflow check at the attitude `theta` (rad): what a
    /// model evaluated at `theta` needs. The bound grows with `|theta|`, so this implies
    /// [`Config::validate`].
    pub fn validate_at(&self, theta: &Vector3<f64>) -> Result<(), ModelError> {
        self.body.validate()?;
        if self.modules.is_empty() {
            return Err(ModelError::NoModules);
        }
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !finite(&self.disturbance) {
            return Err(ModelError::NonFinite {
                what: "the disturbance point",
            });
        }
        for m in &self.modules {
            if !(m.sin.is_finite() && m.cos.is_finite()) {
                return Err(ModelError::NonFinite {
                    what: "a module azimuth",
                });
            }
            if !(finite(&m.actuator) && finite(&m.accelerometer) && finite(&m.position_sensor)) {
                return Err(ModelError::NonFinite {
                    what: "a module point",
                });
            }
        }
        for u in &self.umbilicals {
            if !finite(&u.attach) {
                return Err(ModelError::NonFinite {
                    what: "an umbilical attach point",
                });
            }
            if !(u.stiffness.iter().all(|x| x.is_finite())
                && u.damping.iter().all(|x| x.is_finite()))
            {
                return Err(ModelError::NonFinite {
                    what: "an umbilical coefficient",
                });
            }
        }
        if let Some(i) = self.uncertain_umbilical
            && i >= self.umbilicals.len()
        {
            return Err(ModelError::NoSuchUmbilical {
                index: i + 1,
                count: self.umbilicals.len(),
            });
        }
        self.check_overflow(theta)
    }

    /// `log2` of a bound on the magnitude of every number the model of this configuration
    /// forms at the attitude `theta` (rad); `+inf` when an ingredient is not finite. See
    /// [`Config::check_overflow`] for what it bounds and how.
    ///
    /// It is computed from the ingredients' magnitudes alone, without evaluating a matrix of
    /// the model, and in `log2` so that the bound itself cannot overflow.
    pub fn magnitude_bound(&self, theta: &Vector3<f64>) -> f64 {
        // Every ingredient is clamped below at 1, so that a product of the bounds also bounds
        // each of its partial products (the order of evaluation does not matter).
        let log = |x: f64| libm::log2(x.max(1.0));
        let norm = |m: &Matrix3<f64>| -> f64 {
            (0..3)
                .map(|i| m.row(i).iter().map(|x| x.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let body = &self.body;
        // mu: M (in M_X, eq. 60a) and 1/M (in M_X^-1, eq. 83).
        let mu = body.mass.max(1.0 / body.mass);
        // iota: I_m and I_M^-1 (eqs. 60a, 83); computing I_M^-1 forms products of three
        // entries of I_m (the determinant), hence iota^3 below.
        let inverse = body
            .inertia
            .try_inverse()
            .map_or(f64::INFINITY, |inv| norm(&inv));
        let iota = norm(&body.inertia).max(inverse);
        // a: the skew matrix of any arm, a point or a difference of two points (r_u - r_c,
        // r_f - r_c, r_d - r_c): ||r~|| <= 2 ||r||, ||r_1 - r_2|| <= 2 rho.
        let points = core::iter::once(&body.cm)
            .chain(core::iter::once(&self.disturbance))
            .chain(
                self.modules
                    .iter()
                    .flat_map(|m| [&m.actuator, &m.accelerometer, &m.position_sensor]),
            )
            .chain(self.umbilicals.iter().map(|u| &u.attach));
        let rho = points
            .flat_map(|p| p.iter())
            .fold(0.0f64, |acc, x| acc.max(x.abs()));
        let arm = 4.0 * rho;
        // kappa: K_X and C_X sum K_u and C_u over the umbilicals (eqs. 60b-c).
        let kappa = {
            let k: f64 = self.umbilicals.iter().map(|u| norm(&u.stiffness)).sum();
            let c: f64 = self.umbilicals.iter().map(|u| norm(&u.damping)).sum();
            k.max(c)
        };
        // sigma: ||C_m|| <= |cos| + |sin| + 1 (eq. 24); t: ||I + theta~|| <= 1 + 2 |theta|,
        // and ||R~|| <= a t^2 (eq. 57).
        let sigma = self
            .modules
            .iter()
            .map(|m| m.sin.abs() + m.cos.abs() + 1.0)
            .fold(1.0, f64::max);
        let t = 1.0 + 2.0 * theta.amax();
        let n = self.modules.len() as f64 + 1.0;
        let bound = 4.0
            + libm::log2(n)
            + 4.0 * log(arm)
            + 2.0 * log(mu)
            + 3.0 * log(iota)
            + log(kappa)
            + 2.0 * log(t)
            + 2.0 * log(sigma);
        if bound.is_nan() { f64::INFINITY } else { bound }
    }

    /// Checks that no number the model forms can overflow f64 arithmetic, from the
    /// magnitudes of the configuration's ingredients and without evaluating the model;
    /// [`ModelError::Overflow`] otherwise.
    ///
    /// With `||.||` the maximum absolute row sum (which bounds every entry and is
    /// submultiplicative) and every ingredient clamped below at 1: mu = max(M, 1/M),
    /// iota = max(||I_m||, ||I_M^-1||), a = 4 max |coordinate of a point| (the skew matrix of
    /// any arm), kappa = max(sum ||K_u||, sum ||C_u||), sigma = max ||C_m||,
    /// t = 1 + 2 |theta|. Following the reference evaluator's products, ||M_X^-1|| <= 3 a mu
    /// iota (eq. 83), ||K_X|| <= 2 a^2 kappa (eq. 60c), ||A_p|| <= 13 a^3 mu iota kappa
    /// (eq. 76), the deepest product `c_sensor` = T_X^A M_X^-1 K_X is at most
    /// 12 a^4 mu iota kappa sigma, `d1_sensor` 13 a^3 mu^2 iota t^2 sigma, `d2_sensor`
    /// 6 N a^3 mu iota t^2 sigma^2, the factors of eqs. (91)-(94) at most 2 a^2 iota t^2
    /// sigma, and the determinant inside I_M^-1 6 iota^3. So every entry, and every partial
    /// sum and product on the way to it, is at most
    ///
    /// `B = 16 (N + 1) a^4 mu^2 iota^3 kappa t^2 sigma^2`,
    ///
    /// and the check asks `B < 2^1023`, half of `f64::MAX`, which leaves room for the
    /// rounding of the sums. The truth model's Newton-Euler terms near rest are the same
    /// products. The bound is conservative by the constants and by treating every arm as
    /// the longest: it rejects nothing a physical isolator comes near (an arm of 1e70 m
    /// with unit mass, inertia and stiffness still passes).
    pub fn check_overflow(&self, theta: &Vector3<f64>) -> Result<(), ModelError> {
        if self.magnitude_bound(theta) < f64::from(f64::MAX_EXP - 1) {
            Ok(())
        } else {
            Err(ModelError::Overflow)
        }
    }

    /// N, the number of isolator modules.
    pub fn module_count(&self) -> usize {
        self.modules.len()
    }

    /// U, the number of umbilicals.
    pub fn umbilical_count(&self) -> usize {
        self.umbilicals.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(mass: f64, cm: [f64; 3], diag: [f64; 3]) -> RigidBody {
        RigidBody {
            mass,
            cm: Vector3::from(cm),
            inertia: Matrix3::from_diagonal(&Vector3::from(diag)),
        }
    }

    #[test]
    fn composite_of_two_point_masses_is_the_dumbbell() {
        let c = RigidBody::composite(&[
            body(1.0, [1.0, 0.0, 0.0], [0.0; 3]),
            body(1.0, [-1.0, 0.0, 0.0], [0.0; 3]),
        ]);
        assert_eq!(c.mass, 2.0);
        assert_eq!(c.cm, Vector3::zeros());
        assert_eq!(
            c.inertia,
            Matrix3::from_diagonal(&Vector3::new(0.0, 2.0, 2.0))
        );
    }

    #[test]
    fn composite_of_one_body_is_itself() {
        let b = body(3.0, [0.1, 0.2, 0.3], [1.0, 2.0, 3.0]);
        let c = RigidBody::composite(&[b]);
        assert!((c.inertia - b.inertia).amax() < 1e-15);
        assert!((c.cm - b.cm).amax() < 1e-15);
    }

    #[test]
    fn validation_catches_bad_bodies() {
        assert_eq!(
            body(-1.0, [0.0; 3], [1.0; 3]).validate(),
            Err(ModelError::NonPositiveMass(-1.0))
        );
        assert_eq!(
            body(1.0, [0.0; 3], [1.0, -1.0, 1.0]).validate(),
            Err(ModelError::InertiaNotPositiveDefinite)
        );
        let mut b = body(1.0, [0.0; 3], [1.0; 3]);
        b.inertia[(0, 1)] = 0.5;
        assert_eq!(b.validate(), Err(ModelError::InertiaNotSymmetric));
        b.inertia[(0, 1)] = f64::NAN;
        assert_eq!(
            b.validate(),
            Err(ModelError::NonFinite {
                what: "the inertia"
            })
        );
        assert_eq!(body(1.0, [0.0; 3], [1.0; 3]).validate(), Ok(()));
    }
}
