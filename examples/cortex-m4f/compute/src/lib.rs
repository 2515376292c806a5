//! What the Cortex-M4F firmware computes and the host recomputes: generated W1 models (the
//! 14-symbol reference spec) in f64 and f32, evaluated for three parameter sets; their
//! sensor matrices; the zero-order-hold discretization of each plant; and 200 steps of a
//! discrete closed loop (decoupled PD on the six rigid-body DOF, commanded through the
//! actuator map B_2p, from an initial displacement). Every result is folded into a few
//! checksums, printed as exact bit patterns.
#![no_std]

use glimit::__private::nalgebra::{RealField, SMatrix, SVector};
use glimit::IsolatorModel;
use glimit::analysis::discrete::{step, zoh};

macro_rules! w1 {
    ($name:ident, $t:ty, $scalar:ident) => {
        /// W1: `specs/glimit-symbolic.toml`.
        #[derive(glimit::IsolatorModel, Clone, Copy)]
        #[isolator(spec = "../../../specs/glimit-symbolic.toml", scalar = $scalar)]
        pub struct $name {
            pub mass: $t,
            pub ixx: $t,
            pub iyy: $t,
            pub izz: $t,
            pub ixy: $t,
            pub ixz: $t,
            pub iyz: $t,
            pub cm_x: $t,
            pub cm_y: $t,
            pub cm_z: $t,
            pub k_scale_1: $t,
            pub k_scale_2: $t,
            pub c_scale_1: $t,
            pub c_scale_2: $t,
        }

        impl $name {
            /// Parameter set `k` (0, 1, 2): the reference values, then two variations.
            pub fn set(k: u32) -> Self {
                let d = k as $t;
                $name {
                    mass: 25.0 + 3.0 * d,
                    ixx: 0.55 + 0.05 * d,
                    iyy: 0.60,
                    izz: 0.95 - 0.1 * d,
                    ixy: 0.010,
                    ixz: -0.020 + 0.01 * d,
                    iyz: 0.015,
                    cm_x: 0.010 - 0.005 * d,
                    cm_y: -0.005,
                    cm_z: 0.080 + 0.01 * d,
                    k_scale_1: 1.0 + 0.2 * d,
                    k_scale_2: 1.0,
                    c_scale_1: 1.0,
                    c_scale_2: 1.0 - 0.1 * d,
                }
            }
        }
    };
}

w1!(W1, f64, f64);
w1!(W1f32, f32, f32);

/// Number of checksums per (scalar, parameter set).
pub const SUMS: usize = 6;

/// `sum v_k` and `sum (k + 1) v_k` of a matrix (the second catches misplaced entries).
fn fold<T: RealField + Copy, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
    acc: &mut [T; 2],
) {
    for (k, v) in m.iter().enumerate() {
        acc[0] += *v;
        acc[1] += *v * nalgebra_convert::<T>((k + 1) as f64);
    }
}

fn nalgebra_convert<T: RealField + Copy>(x: f64) -> T {
    glimit::__private::nalgebra::convert::<f64, T>(x)
}

/// The checksums of one model: plant, sensors, discretization, closed loop.
pub fn checksums<T, M>(m: &M) -> [T; SUMS]
where
    T: RealField + Copy,
    M: IsolatorModel<6, 12, 12, 6, Scalar = T>,
{
    let ss = m.state_space();
    let sensors = m.sensor_output();
    let mut plant = [T::zero(); 2];
    fold(&ss.a, &mut plant);
    fold(&ss.b1, &mut plant);
    fold(&ss.b2, &mut plant);
    fold(&ss.c, &mut plant);
    fold(&ss.d1, &mut plant);
    fold(&ss.d2, &mut plant);
    let mut sens = [T::zero(); 2];
    fold(&sensors.c, &mut sens);
    fold(&sensors.d1, &mut sens);
    fold(&sensors.d2, &mut sens);

    // The closed loop: X'' = -Kp X - Kd X' commanded through the actuators, u = -G x with
    // G = B2l^-1 [Kp I, Kd I] (B2l: the lower 6x6 block of B_2p, N = 3 modules).
    let h: T = nalgebra_convert(0.01);
    let (ad, bd) = match zoh(&ss.a, &ss.b2, h) {
        Some(x) => x,
        None => return [T::zero(); SUMS],
    };
    let mut disc = [T::zero(); 2];
    fold(&ad, &mut disc);
    fold(&bd, &mut disc);
    let b2l: SMatrix<T, 6, 6> = ss.b2.fixed_view::<6, 6>(6, 0).into_owned();
    let inv = match b2l.try_inverse() {
        Some(x) => x,
        None => return [T::zero(); SUMS],
    };
    let wn: T = nalgebra_convert(2.0 * core::f64::consts::PI * 0.5);
    let zeta: T = nalgebra_convert(0.7);
    let (kp, kd) = (wn * wn, nalgebra_convert::<T>(2.0) * zeta * wn);
    let mut gains = SMatrix::<T, 6, 12>::zeros();
    for i in 0..6 {
        gains[(i, i)] = kp;
        gains[(i, 6 + i)] = kd;
    }
    let g = inv * gains;
    let mut x = SVector::<T, 12>::zeros();
    x[0] = nalgebra_convert(1e-3);
    x[4] = nalgebra_convert(2e-3);
    let mut path = T::zero();
    for _ in 0..200 {
        let u = -(g * x);
        x = step(&ad, &bd, &x, &u);
        path += x.norm();
    }
    [
        plant[0],
        plant[1],
        sens[0] + sens[1],
        disc[0] + disc[1],
        path,
        x.norm(),
    ]
}

/// Every checksum: f64 for the three sets, then f32 for the three sets.
pub fn all() -> ([[f64; SUMS]; 3], [[f32; SUMS]; 3]) {
    let mut d = [[0.0; SUMS]; 3];
    let mut s = [[0.0; SUMS]; 3];
    for k in 0..3 {
        d[k as usize] = checksums(&W1::set(k));
        s[k as usize] = checksums(&W1f32::set(k));
    }
    (d, s)
}
