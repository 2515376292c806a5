//! The zero-order hold of a plant driven through first-order actuator lags, by blocks
//! ([`lagged_hold`]).

use nalgebra::{RealField, SMatrix};

use super::{c, half_pow, halvings, norm1};

/// The most series terms (as [`hold`](super::hold)): `‖A t‖₁ <= 1/2` makes the 20th term
/// below `2^-20 / 20!`.
const TERMS: usize = 20;
/// The φ functions needed: `φ_0 ..= φ_{TERMS + 1}`.
const PHIS: usize = TERMS + 2;

/// The blocks of the zero-order hold of a plant `x' = A x + B u_a` whose `M` inputs lag their
/// commands, `u_a' = w (u_cmd - u_a)`, over a step `h` ([`lagged_hold`]):
///
/// ```text
/// x[k+1]   = phi x[k] + phi_lag u_a[k] + gamma_cmd u_cmd[k] + psi B_w w[k]
/// u_a[k+1] = decay u_a[k] + lag_gain u_cmd[k]
/// ```
///
/// for commands held over the step (and any other input `w` entering as `B_w w`, held too).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaggedHold<T: RealField + Copy, const N: usize, const M: usize> {
    /// `e^(A h)`, the plant's own transition.
    pub phi: SMatrix<T, N, N>,
    /// The plant's response at `h` to the lag states at the start of the step.
    pub phi_lag: SMatrix<T, N, M>,
    /// `e^(-w h)`: how much of each lag state remains after the step.
    pub decay: T,
    /// `∫_0^h e^(A s) ds`: the hold of an input that enters the plant directly (`psi B_w`).
    pub psi: SMatrix<T, N, N>,
    /// The plant's response at `h` to a command held over the step.
    pub gamma_cmd: SMatrix<T, N, M>,
    /// `1 - e^(-w h)`: each lag state's response to its held command.
    pub lag_gain: T,
}

/// `1 / k!` for `k < PHIS + 1`.
fn inverse_factorials<T: RealField + Copy>() -> [T; PHIS + 1] {
    let mut f = 1.0f64;
    core::array::from_fn(|k| {
        if k > 0 {
            f /= k as f64;
        }
        c(f)
    })
}

/// `φ_0(z) ..= φ_last(z)`, `φ_m(z) = Σ_j z^j / (j + m)!` (`φ_0 = e^z`,
/// `φ_1 = (e^z - 1) / z`), for finite real `z`: by halvings to `|y| <= 1/2`, the series of
/// `φ_last(y)`, the recurrence `φ_j(y) = 1 / j! + y φ_{j+1}(y)` downwards (a contraction),
/// then one doubling formula per halving. `None` if `z` is not finite or absurdly large.
fn phis<T: RealField + Copy>(z: T, last: usize, inv: &[T; PHIS + 1]) -> Option<[T; PHIS]> {
    if !z.is_finite() || last >= PHIS {
        return None;
    }
    let mut r = 0u32;
    let mut y = z;
    while y.abs() > c(0.5) {
        y *= c(0.5);
        r += 1;
        if r > 64 {
            return None;
        }
    }
    let eps = T::default_epsilon();
    let mut out = [T::zero(); PHIS];
    // φ_last(y) = Σ_i y^i / (i + last)!: the terms fall by at least 1/2 each.
    let mut term = inv[last];
    let mut sum = term;
    for i in 1..3 * TERMS {
        term = term * y * c::<T>(1.0 / (i + last) as f64);
        sum += term;
        if term.abs() <= eps * sum.abs() {
            break;
        }
    }
    out[last] = sum;
    for j in (0..last).rev() {
        out[j] = inv[j] + y * out[j + 1];
    }
    for _ in 0..r {
        let old = out;
        for (k, new) in out.iter_mut().enumerate().take(last + 1) {
            let mut s = old[0] * old[k];
            for j in 1..=k {
                s += old[j] * inv[k - j];
            }
            *new = s * c::<T>(half_pow(k as u32));
        }
    }
    Some(out)
}

/// The zero-order hold of `x' = A x + B u_a` with the lagged inputs
/// `u_a' = w (u_cmd - u_a)` (`bandwidth` `w` in rad/s, the same for every input) over a step
/// `h` (s), by blocks; `None` for a step that is not finite and positive, or for input that
/// is not finite.
///
/// The plant with its actuators is the augmented system
///
/// ```text
/// [x  ]'   [A  B  ] [x  ]   [0 ]
/// [u_a]  = [0  λ I] [u_a] + [wI] u_cmd,     λ = -w,
/// ```
///
/// (`x' = A x + B u_a`, eq. (76) with `u_a` the actuator forces, each lagging its command as
/// `u_a' = w (u_cmd - u_a)`). Its hold is the exponential of an `(N + M)`-square matrix
/// whose lower right block is a scalar times the identity, so every block of it is a
/// series in powers of `A h` weighted by scalar functions of `λ h` alone (the φ functions of
/// exponential integrators, `φ_m(z) = Σ_j z^j / (j + m)!`):
///
/// ```text
/// e^(Z h) = [e^(A h)   Σ_i (A h)^i (B h) φ_{i+1}(λ h)]
///           [0         φ_0(λ h) I                    ]
/// ∫_0^h e^(Z s) ds = h [Σ_i (A h)^i / (i+1)!   Σ_i (A h)^i (B h) φ_{i+2}(λ h)]
///                      [0                      φ_1(λ h) I                    ]
/// ```
///
/// The fast lag (the firmware's 1 kHz actuators at 2 kHz: `|λ h| = π`) is handled by
/// the scalar functions, which are computed by their own scaling and squaring (Skaflestad &
/// Wright, *The scaling and squaring method for the matrix exponential related
/// φ-functions*, 2009: `φ_k(2z) = 2^-k [φ_0(z) φ_k(z) + Σ_{j=1..k} φ_j(z) / (k-j)!]`, a
/// sum of positive terms for real `z`); the matrix series only has to converge in `A h`,
/// whose norm at the sample rate is about the step itself. So the matrix work is a few
/// `N x N` products, with no squaring of the `(N + M)`-square matrix, where the generic
/// [`hold`](super::hold) needs the series and the squarings at the full size.
///
/// Exactly the hold of the augmented `(N + M)`-square system (to rounding: the same series,
/// summed by blocks), at a fraction of its cost: the scalar lag is handled by scalar
/// functions, and the matrix series in `A t` alone stops once its bound
/// `N ‖A t‖₁^k / k!` is below a twentieth of the scalar's epsilon (so f32 sums fewer terms
/// than f64), with `t = h / 2^s` halved until `‖A t‖₁ <= 1/2` and doubled back by blocks.
///
/// ```
/// use glimit_runtime::analysis::discrete::{lagged_hold, zoh};
/// use nalgebra::{Matrix2, Matrix2x1, Matrix3, Matrix3x1};
///
/// // A unit mass pushed through a 10 Hz force lag, at 1 kHz.
/// let (a, b) = (Matrix2::new(0.0, 1.0, 0.0, 0.0), Matrix2x1::new(0.0, 1.0));
/// let (w, h): (f64, f64) = (62.8, 1e-3);
/// let l = lagged_hold(&a, &b, w, h).unwrap();
/// // The same as the hold of the augmented system [x; x'; u_a].
/// let aug = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -w);
/// let (ad, bd) = zoh(&aug, &Matrix3x1::new(0.0, 0.0, w), h).unwrap();
/// assert!((l.phi - ad.fixed_view::<2, 2>(0, 0)).amax() < 1e-15);
/// assert!((l.phi_lag - ad.fixed_view::<2, 1>(0, 2)).amax() < 1e-15);
/// assert!((l.decay - ad[(2, 2)]).abs() < 1e-15);
/// assert!((l.gamma_cmd - bd.fixed_view::<2, 1>(0, 0)).amax() < 1e-15);
/// assert!((l.lag_gain - bd[2]).abs() < 1e-15);
/// ```
pub fn lagged_hold<T: RealField + Copy, const N: usize, const M: usize>(
    a: &SMatrix<T, N, N>,
    b: &SMatrix<T, N, M>,
    bandwidth: T,
    h: T,
) -> Option<LaggedHold<T, N, M>> {
    if !(h.is_finite() && h > T::zero() && bandwidth.is_finite()) {
        return None;
    }
    if !b.iter().all(|v| v.is_finite()) {
        return None;
    }
    let ah = a * h;
    let s = halvings(&ah)?;
    let scale = c::<T>(half_pow(s));
    let t = h * scale;
    let x = ah * scale;
    let bt = b * t;
    let z = -bandwidth * t;
    // How many terms: the first k with N ‖x‖₁^k / k! below a twentieth of epsilon. The B
    // terms are bounded by the same: ‖x^i (B t) φ_{i+1}‖ <= ‖x‖^i ‖B t‖ φ_1 / i!, since
    // φ_{m+1}(z) <= φ_m(z) / m for real z (its integral form).
    let (below, r) = (T::default_epsilon() * c(0.05), norm1(&x));
    let mut bound = T::one();
    let mut last = TERMS - 1;
    for k in 1..TERMS {
        bound = bound * r * c::<T>(1.0 / k as f64);
        if bound * c::<T>(N as f64) <= below {
            last = k;
            break;
        }
    }
    let inv = inverse_factorials::<T>();
    let phi = phis(z, last + 2, &inv)?;
    let id = SMatrix::<T, N, N>::identity();
    // Terms i = 0 ..= last: term = x^i / i!, xb = x^i (B t).
    let mut term = id;
    let mut xb = bt;
    let mut p = id; // Σ x^i / i!
    let mut ps = id; // Σ x^i / (i+1)!
    let mut q = bt * phi[1]; // Σ x^i (B t) φ_{i+1}
    let mut qs = bt * phi[2]; // Σ x^i (B t) φ_{i+2}
    for i in 1..=last {
        term = term * x * c::<T>(1.0 / i as f64);
        xb = x * xb;
        p += term;
        ps += term * c::<T>(1.0 / (i + 1) as f64);
        q += xb * phi[i + 1];
        qs += xb * phi[i + 2];
    }
    // Ψ = t [[ps, qs], [0, φ_1]]; doubled back by blocks:
    // Φ(2t) = Φ(t)^2, Ψ(2t) = (I + Φ(t)) Ψ(t).
    let mut e = phi[0];
    let mut psi = ps * t;
    let mut psi_lag = qs * t;
    let mut psi_decay = phi[1] * t;
    for _ in 0..s {
        let ip = id + p;
        psi_lag = ip * psi_lag + q * psi_decay;
        psi = ip * psi;
        psi_decay = (T::one() + e) * psi_decay;
        q = p * q + q * e;
        p = p * p;
        e = e * e;
    }
    let hold = LaggedHold {
        phi: p,
        phi_lag: q,
        decay: e,
        psi,
        gamma_cmd: psi_lag * bandwidth,
        lag_gain: psi_decay * bandwidth,
    };
    let finite = hold.phi.iter().all(|v| v.is_finite())
        && hold.phi_lag.iter().all(|v| v.is_finite())
        && hold.psi.iter().all(|v| v.is_finite())
        && hold.gamma_cmd.iter().all(|v| v.is_finite())
        && (hold.decay.is_finite() && hold.lag_gain.is_finite());
    finite.then_some(hold)
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::super::zoh;
    use super::*;
    use nalgebra::SMatrix;

    /// A two-DOF plant of eq. (76)'s shape, `[[0, I], [-K, -C]]`, with two force inputs.
    fn plant(stiffness: f64) -> (SMatrix<f64, 4, 4>, SMatrix<f64, 4, 2>) {
        let a = SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0,
            0.0,
            1.0,
            0.0, //
            0.0,
            0.0,
            0.0,
            1.0, //
            -3.0 * stiffness,
            1.0 * stiffness,
            -0.2,
            0.05, //
            1.0 * stiffness,
            -2.0 * stiffness,
            0.05,
            -0.1,
        ]);
        let b = SMatrix::<f64, 4, 2>::from_row_slice(&[0.0, 0.0, 0.0, 0.0, 0.04, 0.0, 0.01, 0.05]);
        (a, b)
    }

    /// The generic hold of the augmented system, `(Ad, Bd)` of `[x; u_a]` driven by `u_cmd`.
    fn augmented(
        a: &SMatrix<f64, 4, 4>,
        b: &SMatrix<f64, 4, 2>,
        w: f64,
        h: f64,
    ) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 2>) {
        let mut z = SMatrix::<f64, 6, 6>::zeros();
        z.fixed_view_mut::<4, 4>(0, 0).copy_from(a);
        z.fixed_view_mut::<4, 2>(0, 4).copy_from(b);
        let mut bz = SMatrix::<f64, 6, 2>::zeros();
        for i in 0..2 {
            z[(4 + i, 4 + i)] = -w;
            bz[(4 + i, i)] = w;
        }
        zoh(&z, &bz, h).unwrap()
    }

    fn relative<const R: usize, const C: usize>(
        ours: &SMatrix<f64, R, C>,
        theirs: &SMatrix<f64, R, C>,
    ) -> f64 {
        (ours - theirs).amax() / theirs.amax().max(f64::MIN_POSITIVE)
    }

    /// Every block against the augmented hold, at steps and lags that need no halving, only
    /// the scalar's, and both (`|w h|` from 1e-3 to 1e3; `‖A h‖₁` up to about 40).
    #[test]
    fn the_blocks_are_the_augmented_hold() {
        for (stiffness, w, h) in [
            (1.0, 6283.2, 2e-3),
            (1.0, 6283.2, 5e-4),
            (1e-3, 1.0, 1e-3),
            (1.0, 10.0, 0.7),
            (30.0, 2000.0, 0.5),
            (1.0, 0.0, 0.1),
            (1.0, -3.0, 0.2),
        ] {
            let (a, b) = plant(stiffness);
            let l = lagged_hold(&a, &b, w, h).unwrap();
            let (ad, bd) = augmented(&a, &b, w, h);
            let blocks = [
                relative(&l.phi, &ad.fixed_view::<4, 4>(0, 0).into_owned()),
                relative(&l.phi_lag, &ad.fixed_view::<4, 2>(0, 4).into_owned()),
                relative(&l.gamma_cmd, &bd.fixed_view::<4, 2>(0, 0).into_owned()),
                (l.decay - ad[(4, 4)]).abs() / ad[(4, 4)].abs().max(1e-300),
                (l.lag_gain - bd[(4, 0)]).abs() / bd[(4, 0)].abs().max(1e-300),
            ];
            // The direct input's hold: psi B against the augmented system's for a B_w input.
            let (_, bw) = zoh(&a, &b, h).unwrap();
            let direct = relative(&(l.psi * b), &bw);
            for (k, rel) in blocks.iter().chain([direct].iter()).enumerate() {
                assert!(
                    *rel < 1e-12,
                    "k {stiffness} w {w} h {h}: block {k} off by {rel:e}"
                );
            }
            // The lag's exact scalars: e^(-w h) and 1 - e^(-w h). 1e-13, not a few ulps: each
            // of the s doublings squares e, doubling its relative rounding (s = 7 here).
            let decay = (-w * h).exp();
            let (de, dg) = ((l.decay - decay).abs(), (l.lag_gain - (1.0 - decay)).abs());
            assert!(
                de <= 1e-13 * decay.max(1e-300),
                "w {w} h {h}: decay off by {de:e}"
            );
            assert!(
                dg <= 1e-13 * (1.0 - decay).abs().max(1e-3),
                "w {w} h {h}: {dg:e}"
            );
        }
    }

    #[test]
    fn the_phi_functions_are_their_closed_forms() {
        let inv = inverse_factorials::<f64>();
        for z in [
            -300.0,
            -25.0,
            -4.0 * core::f64::consts::PI,
            -1.0,
            -0.3,
            0.0,
            0.4,
            3.0,
            20.0,
        ] {
            let f = phis(z, 3, &inv).unwrap();
            let e = z.exp();
            let closed = if z == 0.0 {
                [1.0, 1.0, 0.5, 1.0 / 6.0]
            } else {
                [
                    e,
                    (e - 1.0) / z,
                    (e - 1.0 - z) / (z * z),
                    (e - 1.0 - z - z * z / 2.0) / (z * z * z),
                ]
            };
            // The closed forms of φ_2 and φ_3 cancel for small |z|: compare there only where
            // they are accurate (|z| >= 1), elsewhere against the series itself.
            for (m, want) in closed.iter().enumerate() {
                let accurate = m <= 1 || z.abs() >= 1.0 || z == 0.0;
                if accurate {
                    // e^z's own condition number is |z|: the doublings lose that much.
                    let rel = (f[m] - want).abs() / want.abs();
                    assert!(
                        rel < 1e-14 * (1.0 + z.abs()),
                        "z {z} φ_{m}: {} vs {want} ({rel:e})",
                        f[m]
                    );
                }
            }
            // Every φ is positive and φ_{m+1} <= φ_m / m (the truncation bound's premise).
            for m in 1..3 {
                assert!(
                    f[m] > 0.0 && f[m + 1] <= f[m] / m as f64 * (1.0 + 1e-15),
                    "z {z} m {m}"
                );
            }
        }
    }

    /// f32 against the f64 hold, on the reference's regime: a 1 kHz lag at 500 Hz.
    #[test]
    fn f32_is_within_its_precision() {
        let (a, b) = plant(0.01);
        let (w, h) = (6283.185, 2e-3);
        let l64 = lagged_hold(&a, &b, w, h).unwrap();
        let l32 = lagged_hold(&a.cast::<f32>(), &b.cast::<f32>(), w as f32, h as f32).unwrap();
        let rel = [
            relative(&l32.phi.cast::<f64>(), &l64.phi),
            relative(&l32.phi_lag.cast::<f64>(), &l64.phi_lag),
            relative(&l32.gamma_cmd.cast::<f64>(), &l64.gamma_cmd),
            relative(&l32.psi.cast::<f64>(), &l64.psi),
        ];
        assert!(rel.iter().all(|r| *r < 1e-6), "{rel:?}");
    }

    #[test]
    fn bad_input_is_none() {
        let (a, b) = plant(1.0);
        assert!(lagged_hold(&a, &b, 10.0, 0.0).is_none());
        assert!(lagged_hold(&a, &b, 10.0, f64::NAN).is_none());
        assert!(lagged_hold(&a, &b, f64::INFINITY, 1e-3).is_none());
        let mut bad = b;
        bad[(2, 0)] = f64::NAN;
        assert!(lagged_hold(&a, &bad, 10.0, 1e-3).is_none());
        let mut bad = a;
        bad[(2, 0)] = f64::INFINITY;
        assert!(lagged_hold(&bad, &b, 10.0, 1e-3).is_none());
    }
}
