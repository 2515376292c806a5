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
    /// geometry and coefficients, and an uncertain umbilical that exists.
    pub fn validate(&self) -> Result<(), ModelError> {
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
        Ok(())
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
