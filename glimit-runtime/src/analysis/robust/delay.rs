//! The delay margin with every actuator delayed at once.
//!
//! The loop is broken at the applied actuator forces: with `u_in` the forces the actuators
//! apply and `u_out = k_x x` the controller's command, the closed loop of
//! [`ClosedLoop`] is `x' = (A_cl - B_u k_x) x + B_u u_in` (the accelerometers see the applied
//! force through `B_u`'s controller rows). A pure delay `e^(-s tau)` on every channel,
//! `u_in = e^(-s tau) u_out`, is replaced by its (3,3) Pade approximant, whose phase is
//! within 0.01 degree of the delay's up to `omega tau = 1.5` (about 50 Hz at 5 ms) and within
//! 1 degree up to `omega tau = 3`; the delayed loop is then a state space whose eigenvalues
//! decide stability by the crate's one rule ([`crate::analysis::stability`]).
//!
//! Unlike the per-channel delay margin of [`super::margins`] (the loop broken at one
//! actuator, the others closed without delay), this is the delay the whole controller can
//! take, as a processor's latency delays every output at once.

use nalgebra::DMatrix;

use crate::analysis::control::ClosedLoop;
use crate::analysis::eigen::eigenvalues;
use crate::analysis::stability::Stability;

/// The (3,3) Pade approximant of `e^(-sigma)` as a state space in `sigma = s tau`:
/// `(-sigma^3 + 12 sigma^2 - 60 sigma + 120) / (sigma^3 + 12 sigma^2 + 60 sigma + 120)`,
/// written `-1 + (24 sigma^2 + 240) / den`; controllable canonical form.
const PADE_A: [[f64; 3]; 3] = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-120.0, -60.0, -12.0]];
const PADE_C: [f64; 3] = [240.0, 0.0, 24.0];
const PADE_D: f64 = -1.0;

/// The closed loop `cl` with every actuator channel delayed by `tau` seconds (Pade (3,3)):
/// the state matrix, `24 + 3 * 2N` states.
pub fn delayed(cl: &ClosedLoop, tau: f64) -> DMatrix<f64> {
    let n = cl.a.nrows();
    let nu = cl.b_u.ncols();
    let nd = 3 * nu;
    // x' = A0 x + B_u u_in, A0 = A_cl - B_u k_x; xi' = A_d xi + B_d u_out; u_in = C_d xi + D_d u_out.
    let mut a = DMatrix::zeros(n + nd, n + nd);
    let bk = &cl.b_u * &cl.k_x;
    a.view_mut((0, 0), (n, n))
        .copy_from(&(&cl.a - &bk + &bk * PADE_D));
    for ch in 0..nu {
        let o = n + 3 * ch;
        for i in 0..3 {
            for j in 0..3 {
                a[(o + i, o + j)] = PADE_A[i][j] / tau;
            }
            // B_u C_d: the channel's applied force from its delay states.
            for r in 0..n {
                a[(r, o + i)] += cl.b_u[(r, ch)] * PADE_C[i];
            }
        }
        // B_d k_x: the command enters the last state (B = e_3 / tau).
        for c in 0..n {
            a[(o + 2, c)] = cl.k_x[(ch, c)] / tau;
        }
    }
    a
}

/// Whether `cl` stays stable with every actuator delayed by `tau` seconds; `false` when the
/// eigenvalues cannot be computed.
pub fn stable_with_delay(cl: &ClosedLoop, tau: f64) -> bool {
    if tau <= 0.0 {
        return eigenvalues(&cl.a).is_ok_and(|e| Stability::of(&e).is_stable());
    }
    eigenvalues(&delayed(cl, tau)).is_ok_and(|e| Stability::of(&e).is_stable())
}

/// The delay margin with every actuator delayed at once (s): the largest `tau` up to
/// `max` for which the loop is stable, bisected to 1e-3 relative (stability is assumed to
/// be lost once, as it is for a loop whose crossovers are all below the Pade's validity);
/// 0 when the undelayed loop is not stable, `max` when stable there.
pub fn simultaneous_delay_margin(cl: &ClosedLoop, max: f64) -> f64 {
    if !stable_with_delay(cl, 0.0) {
        return 0.0;
    }
    if stable_with_delay(cl, max) {
        return max;
    }
    let (mut lo, mut hi) = (0.0, max);
    // Bisection on a linear scale down to 1e-6 of max, then on the ratio.
    for _ in 0..60 {
        if hi - lo <= 1e-3 * hi {
            break;
        }
        let mid = if lo > 0.0 {
            libm::sqrt(lo * hi)
        } else {
            0.5 * hi
        };
        if stable_with_delay(cl, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    /// The Pade realisation against the rational function it stands for, and against
    /// `e^(-j w tau)` at a low `w tau`.
    #[test]
    fn the_pade_state_space_is_the_approximant() {
        let a = nalgebra::Matrix3::from_fn(|i, j| PADE_A[i][j]);
        let b = nalgebra::Vector3::new(0.0, 0.0, 1.0);
        let c = nalgebra::RowVector3::from_row_slice(&PADE_C);
        for sigma in [0.1, 0.7, 1.5, 3.0] {
            let s = Complex::new(0.0, sigma);
            let m = a.map(|x| Complex::new(-x, 0.0)) + nalgebra::Matrix3::identity() * s;
            let x = m.lu().solve(&b.map(|x| Complex::new(x, 0.0))).unwrap();
            let h = c.map(|x| Complex::new(x, 0.0)) * x;
            let h = h[(0, 0)] + PADE_D;
            let exact = (-s * s * s + s * s * 12.0 - s * 60.0 + 120.0)
                / (s * s * s + s * s * 12.0 + s * 60.0 + 120.0);
            assert!((h - exact).norm() < 1e-12, "{sigma}: {h} vs {exact}");
            // All-pass, and the delay's phase to 0.01 degree up to sigma 1.5.
            assert!((h.norm() - 1.0).abs() < 1e-12);
            if sigma <= 1.5 {
                let phase_error = (h * Complex::new(0.0, sigma).exp()).arg().to_degrees();
                assert!(phase_error.abs() < 0.01, "{sigma}: {phase_error} deg");
            }
        }
    }

    /// A scalar loop whose delay margin is known in closed form: an integrator `k / s`
    /// closed by unit feedback crosses over at `w = k` with 90 degrees of phase margin, so
    /// it goes unstable at `tau = (pi / 2) / k`.
    #[test]
    fn an_integrator_loses_stability_at_a_quarter_turn_of_delay() {
        let k = 20.0;
        // x' = u_in, u_out = -k x: A_cl = -k, B_u = 1, k_x = -k.
        let cl = ClosedLoop {
            a: DMatrix::from_element(1, 1, -k),
            b: DMatrix::zeros(1, 0),
            c_sensor: DMatrix::zeros(0, 1),
            d_sensor: DMatrix::zeros(0, 0),
            c_accel: DMatrix::zeros(0, 1),
            d_accel: DMatrix::zeros(0, 0),
            k_x: DMatrix::from_element(1, 1, -k),
            k_w: DMatrix::zeros(1, 0),
            b_u: DMatrix::from_element(1, 1, 1.0),
            d_sensor_u: DMatrix::zeros(0, 1),
        };
        let exact = core::f64::consts::FRAC_PI_2 / k;
        assert!(stable_with_delay(&cl, 0.95 * exact));
        assert!(!stable_with_delay(&cl, 1.05 * exact));
        let tau = simultaneous_delay_margin(&cl, 1.0);
        // w tau = pi / 2 at the crossing: the Pade's phase error there is below 0.02 deg.
        assert!((tau - exact).abs() < 2e-3 * exact, "{tau} vs {exact}");
    }
}
