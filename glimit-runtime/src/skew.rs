//! The TM's small building blocks: the skew matrix of eq. (8), the axis selector S of
//! eqs. (27)/(68), the module rotation C_m of eq. (24), and R~ of eq. (57).

use nalgebra::{Matrix2x3, Matrix3, RealField, Vector3};

/// r~, the skew (cross-product) matrix of eq. (8): `skew(r) * v == r.cross(&v)`.
#[inline]
pub fn skew<T: RealField + Copy>(r: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -r.z, r.y, r.z, z, -r.x, -r.y, r.x, z)
}

/// S = [[1 0 0], [0 0 1]]: picks a module's local x and z axes (eqs. 27, 68, 73).
///
/// Its transpose S^T is the 3x2 block of U_T (eq. 42, errata E3).
#[inline]
pub fn axis_selector<T: RealField + Copy>() -> Matrix2x3<T> {
    let (o, z) = (T::one(), T::zero());
    Matrix2x3::new(o, z, z, z, z, o)
}

/// C_m of eq. (24): the rotation by the azimuth theta_m about +z, from sin and cos.
#[inline]
pub fn module_rotation<T: RealField + Copy>(sin: T, cos: T) -> Matrix3<T> {
    let (o, z) = (T::one(), T::zero());
    Matrix3::new(cos, -sin, z, sin, cos, z, z, z, o)
}

/// R~ of eq. (57) (and of errata E12 for r_c0): `r~ + r~ theta~ - (r theta~)~`.
///
/// The TM's row vector `r theta~` is the column vector `theta~^T r = r x theta`; at
/// `theta = 0` the result is `r~`.
#[inline]
pub fn attitude_skew<T: RealField + Copy>(r: &Vector3<T>, theta: &Vector3<T>) -> Matrix3<T> {
    let r_skew = skew(r);
    r_skew + r_skew * skew(theta) - skew(&r.cross(theta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skew_is_the_cross_product() {
        let r = Vector3::new(0.3, -1.2, 2.5);
        let v = Vector3::new(-0.7, 0.4, 1.1);
        assert!((skew(&r) * v - r.cross(&v)).norm() < 1e-15);
        assert_eq!(skew(&r).transpose(), -skew(&r));
    }

    #[test]
    fn attitude_skew_is_first_order_rotation_of_the_moment_arm() {
        // (C r) x (C f) = C (r x f): with C = I + theta~, the TM's R~ is the first-order
        // moment of a platform-axis force about a rotated arm, expressed in inertial axes.
        let r = Vector3::new(0.2, -0.1, 0.3);
        let theta = Vector3::new(1e-4, -2e-4, 3e-4);
        let f = Vector3::new(1.0, 2.0, -0.5);
        let c = Matrix3::identity() + skew(&theta);
        let exact = (c * r).cross(&(c * f));
        let tm = attitude_skew(&r, &theta) * f;
        assert!((exact - tm).norm() < 1e-7 * f.norm());
        assert_eq!(attitude_skew(&r, &Vector3::zeros()), skew(&r));
    }
}
