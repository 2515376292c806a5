//! Checks of runtime values that need no allocation: what generated code's
//! [`IsolatorModel::check`](crate::IsolatorModel::check) calls, and what
//! [`RigidBody::validate`](crate::RigidBody) uses.

use nalgebra::Matrix3;

use crate::error::ModelError;

/// Checks that an inertia matrix is finite, symmetric (to 1e-12 relative) and positive
/// definite (Sylvester's criterion on the leading minors).
pub fn validate_inertia(inertia: &Matrix3<f64>) -> Result<(), ModelError> {
    if !inertia.iter().all(|x| x.is_finite()) {
        return Err(ModelError::NonFinite {
            what: "the inertia",
        });
    }
    let scale = inertia.amax();
    if (inertia - inertia.transpose()).amax() > 1e-12 * scale {
        return Err(ModelError::InertiaNotSymmetric);
    }
    let m = inertia;
    let d1 = m[(0, 0)];
    let d2 = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    let d3 = m.determinant();
    let tiny = 1e-14;
    if d1 > tiny * scale && d2 > tiny * scale * scale && d3 > tiny * scale * scale * scale {
        Ok(())
    } else {
        Err(ModelError::InertiaNotPositiveDefinite)
    }
}

/// Checks one rigid body: a finite, positive mass and a valid inertia about its CM.
pub fn validate_body(mass: f64, inertia: &Matrix3<f64>) -> Result<(), ModelError> {
    if !mass.is_finite() {
        return Err(ModelError::NonFinite { what: "the mass" });
    }
    if mass <= 0.0 {
        return Err(ModelError::NonPositiveMass(mass));
    }
    validate_inertia(inertia)
}

/// `Ok` when every entry is finite, else [`ModelError::Overflow`]: finite inputs whose model
/// overflows f64 arithmetic.
pub fn finite<T: Copy + Into<f64>>(entries: &[T]) -> Result<(), ModelError> {
    if entries.iter().all(|x| (*x).into().is_finite()) {
        Ok(())
    } else {
        Err(ModelError::Overflow)
    }
}

/// `Ok` when a runtime parameter is finite, else [`ModelError::NonFinite`] naming it.
pub fn finite_parameter(value: f64, what: &'static str) -> Result<(), ModelError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::NonFinite { what })
    }
}
