//! Open-loop modes of the plant: natural frequency and damping ratio of each of the six
//! second-order modes of A_p (eq. 76).

use alloc::vec::Vec;

use nalgebra::{Complex, SMatrix, Schur};

/// One mode of A_p.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Natural frequency omega_n / 2 pi (Hz).
    pub frequency_hz: f64,
    /// Damping ratio zeta (dimensionless): `-Re(lambda) / |lambda|` for a complex pair;
    /// for a pair of real eigenvalues, `-(l1 + l2) / (2 sqrt(l1 l2))` (> 1: overdamped).
    pub damping_ratio: f64,
    /// The eigenvalues of the mode (1/s): a conjugate pair, or two real roots.
    pub eigenvalues: [Complex<f64>; 2],
    /// A rigid-body mode: both eigenvalues are zero to solver precision (see the errata on
    /// the reference configuration's double zero eigenvalue).
    pub rigid: bool,
}

/// Why the modes could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ModesError {
    /// The Schur decomposition did not converge.
    #[error("the eigenvalue solver did not converge")]
    NoConvergence,
    /// A_p has non-finite entries.
    #[error("the state matrix has non-finite entries")]
    NonFinite,
}

/// The six modes of a 12x12 state matrix, sorted by natural frequency.
///
/// Eigenvalues whose modulus is below `1e-7` times the largest modulus count as zero
/// (the solver returns an exact double zero as about +-1e-8 relative), and a pair of them is
/// reported as a rigid-body mode with frequency 0.
pub fn modes(a: &SMatrix<f64, 12, 12>) -> Result<Vec<Mode>, ModesError> {
    if !a.iter().all(|x| x.is_finite()) {
        return Err(ModesError::NonFinite);
    }
    let schur = Schur::try_new(*a, f64::EPSILON, 100_000).ok_or(ModesError::NoConvergence)?;
    let eig = schur.complex_eigenvalues();
    let scale = eig
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let zero = 1e-7 * scale;
    let mut complex: Vec<Complex<f64>> = Vec::new();
    let mut real: Vec<f64> = Vec::new();
    for l in eig.iter() {
        if l.im.abs() > zero {
            if l.im > 0.0 {
                complex.push(*l);
            }
        } else {
            real.push(if l.norm() <= zero { 0.0 } else { l.re });
        }
    }
    let mut out: Vec<Mode> = complex
        .iter()
        .map(|l| Mode {
            frequency_hz: l.norm() / core::f64::consts::TAU,
            damping_ratio: -l.re / l.norm(),
            eigenvalues: [*l, l.conj()],
            rigid: false,
        })
        .collect();
    real.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
    for pair in real.chunks(2) {
        let (l1, l2) = (pair[0], *pair.get(1).unwrap_or(&pair[0]));
        let rigid = l1 == 0.0 && l2 == 0.0;
        let wn = libm::sqrt((l1 * l2).abs());
        out.push(Mode {
            frequency_hz: wn / core::f64::consts::TAU,
            damping_ratio: if wn > 0.0 {
                -(l1 + l2) / (2.0 * wn)
            } else {
                f64::NAN
            },
            eigenvalues: [Complex::new(l1, 0.0), Complex::new(l2, 0.0)],
            rigid,
        });
    }
    out.sort_by(|x, y| x.frequency_hz.total_cmp(&y.frequency_hz));
    Ok(out)
}

impl crate::matrices::Matrices {
    /// The six open-loop modes of A_p ([`modes`]).
    pub fn modes(&self) -> Result<Vec<Mode>, ModesError> {
        if self.a.shape() != (12, 12) {
            return Err(ModesError::NonFinite);
        }
        modes(&SMatrix::<f64, 12, 12>::from_iterator(
            self.a.iter().copied(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;

    /// Six decoupled oscillators x'' + 2 zeta w x' + w^2 x = 0.
    fn oscillators(w: [f64; 6], zeta: [f64; 6]) -> SMatrix<f64, 12, 12> {
        let mut a = SMatrix::<f64, 12, 12>::zeros();
        a.fixed_view_mut::<6, 6>(0, 6)
            .copy_from(&Matrix6::identity());
        for i in 0..6 {
            a[(6 + i, i)] = -w[i] * w[i];
            a[(6 + i, 6 + i)] = -2.0 * zeta[i] * w[i];
        }
        a
    }

    #[test]
    fn recovers_frequencies_and_damping() {
        let w = [1.0, 2.0, 3.0, 5.0, 8.0, 13.0];
        let zeta = [0.01, 0.05, 0.1, 0.3, 0.5, 2.0];
        let m = modes(&oscillators(w, zeta)).unwrap();
        assert_eq!(m.len(), 6);
        for (mode, (w, z)) in m.iter().zip(w.iter().zip(zeta)) {
            assert!((mode.frequency_hz * core::f64::consts::TAU - w).abs() < 1e-9 * w);
            assert!((mode.damping_ratio - z).abs() < 1e-9, "{mode:?} vs {z}");
            assert!(!mode.rigid);
        }
    }

    #[test]
    fn a_free_direction_is_a_rigid_mode() {
        let mut a = oscillators(
            [0.0, 2.0, 3.0, 5.0, 8.0, 13.0],
            [0.0, 0.1, 0.1, 0.1, 0.1, 0.1],
        );
        a[(6, 6)] = 0.0;
        let m = modes(&a).unwrap();
        assert!(m[0].rigid && m[0].frequency_hz == 0.0);
        assert!(m[1..].iter().all(|m| !m.rigid));
    }

    #[test]
    fn non_finite_input_is_an_error() {
        let mut a = oscillators([1.0; 6], [0.1; 6]);
        a[(0, 0)] = f64::NAN;
        assert_eq!(modes(&a), Err(ModesError::NonFinite));
    }
}
