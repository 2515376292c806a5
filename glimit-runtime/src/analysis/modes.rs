//! Open-loop modes of the plant: the eigenvalues of A_p (eq. 76), as oscillatory modes
//! (complex-conjugate pairs: natural frequency and damping ratio), real modes (one real
//! eigenvalue each: a time constant, or a doubling time when it is positive) and rigid-body
//! modes (zero eigenvalues).

use alloc::vec::Vec;

use nalgebra::{Complex, ComplexField, SMatrix, Schur};

/// One mode of A_p.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// A complex-conjugate pair `lambda`, `conj(lambda)`.
    Oscillatory {
        /// Natural frequency |lambda| / 2 pi (Hz).
        frequency_hz: f64,
        /// Damping ratio zeta = -Re(lambda) / |lambda| (negative: a growing oscillation).
        damping_ratio: f64,
        /// The eigenvalue with positive imaginary part (1/s).
        eigenvalue: Complex<f64>,
    },
    /// One real, nonzero eigenvalue (an overdamped or divergent motion).
    Real {
        /// The eigenvalue (1/s).
        eigenvalue: f64,
    },
    /// Zero eigenvalues to solver precision: a rigid-body mode (see the errata on the
    /// reference configuration's double zero eigenvalue).
    Rigid {
        /// How many zero eigenvalues the mode stands for: 2 (a free direction), or 1 (a
        /// direction with damping but no stiffness).
        multiplicity: usize,
    },
}

impl Mode {
    /// The natural frequency (Hz) of an oscillatory mode, 0 for a rigid one, `None` for a
    /// real one (which has no frequency).
    pub fn frequency_hz(&self) -> Option<f64> {
        match self {
            Mode::Oscillatory { frequency_hz, .. } => Some(*frequency_hz),
            Mode::Rigid { .. } => Some(0.0),
            Mode::Real { .. } => None,
        }
    }

    /// The damping ratio of an oscillatory mode.
    pub fn damping_ratio(&self) -> Option<f64> {
        match self {
            Mode::Oscillatory { damping_ratio, .. } => Some(*damping_ratio),
            _ => None,
        }
    }

    /// Whether the mode is a rigid-body mode.
    pub fn is_rigid(&self) -> bool {
        matches!(self, Mode::Rigid { .. })
    }

    /// Whether the mode grows: a positive real part.
    pub fn is_unstable(&self) -> bool {
        match self {
            Mode::Oscillatory { eigenvalue, .. } => eigenvalue.re > 0.0,
            Mode::Real { eigenvalue } => *eigenvalue > 0.0,
            Mode::Rigid { .. } => false,
        }
    }

    /// The time constant 1/|lambda| (s) of a decaying real mode.
    pub fn time_constant(&self) -> Option<f64> {
        match self {
            Mode::Real { eigenvalue } if *eigenvalue < 0.0 => Some(-1.0 / eigenvalue),
            _ => None,
        }
    }

    /// The doubling time ln 2 / lambda (s) of a growing real mode.
    pub fn doubling_time(&self) -> Option<f64> {
        match self {
            Mode::Real { eigenvalue } if *eigenvalue > 0.0 => {
                Some(core::f64::consts::LN_2 / eigenvalue)
            }
            _ => None,
        }
    }

    /// How many eigenvalues of A_p the mode stands for (2, 1, or the rigid multiplicity).
    pub fn eigenvalue_count(&self) -> usize {
        match self {
            Mode::Oscillatory { .. } => 2,
            Mode::Real { .. } => 1,
            Mode::Rigid { multiplicity } => *multiplicity,
        }
    }

    /// The ordering key: 0 for rigid modes, |lambda| otherwise.
    fn magnitude(&self) -> f64 {
        match self {
            Mode::Oscillatory { eigenvalue, .. } => eigenvalue.modulus(),
            Mode::Real { eigenvalue } => eigenvalue.abs(),
            Mode::Rigid { .. } => 0.0,
        }
    }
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
    /// A_p is not 12x12.
    #[error("the state matrix is {rows}x{cols}, not 12x12")]
    Shape {
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
    },
}

/// The modes of a 12x12 state matrix (eigenvalue counts summing to 12), sorted by
/// |lambda|: rigid modes first.
///
/// Eigenvalues whose modulus is below `1e-7` times the largest modulus count as zero
/// (the solver returns an exact double zero as about +-1e-8 relative); zeros are paired
/// into rigid-body modes (frequency 0), an odd one left as a rigid mode of multiplicity 1.
/// Complex eigenvalues are paired with their conjugates; every other real eigenvalue is a
/// mode of its own. Nothing here is NaN: a frequency and a damping ratio are given only
/// for a complex pair, whose modulus is not zero.
pub fn modes(a: &SMatrix<f64, 12, 12>) -> Result<Vec<Mode>, ModesError> {
    if !a.iter().all(|x| x.is_finite()) {
        return Err(ModesError::NonFinite);
    }
    // The solver runs on the balanced D^-1 A D / s, s = its largest entry, so that its norms
    // cannot overflow on a finite but extreme A, and a stiff umbilical next to the identity
    // block does not swamp the small eigenvalues (both are exact: eigenvalues scale with A
    // and are kept by the similarity). The iteration count caps the solver's time.
    let b = balance(a);
    let s = b.amax();
    let s = if s > 0.0 { s } else { 1.0 };
    // Deflation at machine epsilon can stall next to exact zeros (rigid modes); then a
    // tolerance of 1e-14 of the (unit) scale.
    let schur = Schur::try_new(b / s, f64::EPSILON, 100_000)
        .or_else(|| Schur::try_new(b / s, 1e-14, 100_000))
        .ok_or(ModesError::NoConvergence)?;
    let eig = schur.complex_eigenvalues().map(|l| l * s);
    if !eig.iter().all(|l| l.re.is_finite() && l.im.is_finite()) {
        return Err(ModesError::NonFinite);
    }
    let scale = eig
        .iter()
        .map(|l| l.modulus())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let zero = 1e-7 * scale;
    let mut out: Vec<Mode> = Vec::new();
    let mut zeros = 0usize;
    for l in eig.iter() {
        if l.modulus() <= zero {
            zeros += 1;
        } else if l.im.abs() > zero {
            if l.im > 0.0 {
                out.push(Mode::Oscillatory {
                    frequency_hz: l.modulus() / core::f64::consts::TAU,
                    damping_ratio: -l.re / l.modulus(),
                    eigenvalue: *l,
                });
            }
        } else {
            out.push(Mode::Real { eigenvalue: l.re });
        }
    }
    for _ in 0..zeros / 2 {
        out.push(Mode::Rigid { multiplicity: 2 });
    }
    if zeros % 2 == 1 {
        out.push(Mode::Rigid { multiplicity: 1 });
    }
    // Stable: rigid modes first, then by |lambda|, a real mode before a pair of the same
    // modulus.
    out.sort_by(|x, y| x.magnitude().total_cmp(&y.magnitude()));
    Ok(out)
}

/// D^-1 A D with D diagonal, of powers of 2 (exact), making each row and column of
/// similar norm (Parlett and Reinsch's balancing, as LAPACK's `gebal` without permutations);
/// at most 64 sweeps.
fn balance(a: &SMatrix<f64, 12, 12>) -> SMatrix<f64, 12, 12> {
    let mut b = *a;
    for _ in 0..64 {
        let mut done = true;
        for i in 0..12 {
            let (mut c, mut r) = (0.0f64, 0.0f64);
            for j in (0..12).filter(|&j| j != i) {
                c += b[(j, i)].abs();
                r += b[(i, j)].abs();
            }
            if c == 0.0 || r == 0.0 || !(c + r).is_finite() {
                continue;
            }
            let total = c + r;
            // Scale column i by f and row i by 1/f: c f and r / f. At most 1100 steps each
            // way, the span of f64 exponents.
            let mut f = 1.0f64;
            let mut g = r / 2.0;
            for _ in 0..1100 {
                if c >= g {
                    break;
                }
                f *= 2.0;
                c *= 2.0;
                r /= 2.0;
                g /= 2.0;
            }
            g = c / 2.0;
            for _ in 0..1100 {
                if g < r {
                    break;
                }
                f /= 2.0;
                c /= 2.0;
                g /= 2.0;
                r *= 2.0;
            }
            if c + r < 0.95 * total {
                done = false;
                for j in 0..12 {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
    b
}

impl crate::matrices::Matrices {
    /// The open-loop modes of A_p ([`modes`]).
    pub fn modes(&self) -> Result<Vec<Mode>, ModesError> {
        let (rows, cols) = self.a.shape();
        if (rows, cols) != (12, 12) {
            return Err(ModesError::Shape { rows, cols });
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
        let zeta = [0.01, 0.05, 0.1, 0.3, 0.5, 0.7];
        let m = modes(&oscillators(w, zeta)).unwrap();
        assert_eq!(m.len(), 6);
        for (mode, (w, z)) in m.iter().zip(w.iter().zip(zeta)) {
            let f = mode.frequency_hz().unwrap();
            assert!((f * core::f64::consts::TAU - w).abs() < 1e-9 * w);
            let d = mode.damping_ratio().unwrap();
            assert!((d - z).abs() < 1e-9, "{mode:?} vs {z}");
            assert!(!mode.is_rigid() && !mode.is_unstable());
        }
    }

    #[test]
    fn an_overdamped_mode_is_two_real_modes() {
        // zeta = 2, w = 13: lambda = -w (zeta -+ sqrt(zeta^2 - 1)).
        let m = modes(&oscillators(
            [1.0, 2.0, 3.0, 5.0, 8.0, 13.0],
            [0.1, 0.1, 0.1, 0.1, 0.1, 2.0],
        ))
        .unwrap();
        assert_eq!(m.len(), 7);
        assert_eq!(m.iter().map(Mode::eigenvalue_count).sum::<usize>(), 12);
        let real: Vec<f64> = m
            .iter()
            .filter_map(|m| match m {
                Mode::Real { eigenvalue } => Some(*eigenvalue),
                _ => None,
            })
            .collect();
        let s = libm::sqrt(3.0);
        assert_eq!(real.len(), 2);
        assert!((real[0] + 13.0 * (2.0 - s)).abs() < 1e-9, "{real:?}");
        assert!((real[1] + 13.0 * (2.0 + s)).abs() < 1e-9, "{real:?}");
        let tau = m.iter().find_map(Mode::time_constant).unwrap();
        assert!((tau - 1.0 / (13.0 * (2.0 - s))).abs() < 1e-9);
    }

    #[test]
    fn a_negative_stiffness_is_an_unstable_real_pair_not_a_frequency() {
        // x'' + 0.02 x' - 1.3 x = 0: lambda = -0.01 +- sqrt(1.3001), one of them > 0.
        let mut a = oscillators([1.0, 2.0, 3.0, 5.0, 8.0, 13.0], [0.1; 6]);
        a[(6, 0)] = 1.3;
        a[(6, 6)] = -0.02;
        let m = modes(&a).unwrap();
        assert_eq!(m.len(), 7);
        let up = m.iter().find(|m| m.is_unstable()).unwrap();
        let l = -0.01 + libm::sqrt(1.3001);
        assert_eq!(up.frequency_hz(), None);
        let t = up.doubling_time().unwrap();
        assert!((t - core::f64::consts::LN_2 / l).abs() < 1e-9, "{up:?}");
        assert_eq!(m.iter().filter(|m| m.is_unstable()).count(), 1);
    }

    #[test]
    fn a_free_direction_is_a_rigid_mode() {
        let mut a = oscillators(
            [0.0, 2.0, 3.0, 5.0, 8.0, 13.0],
            [0.0, 0.1, 0.1, 0.1, 0.1, 0.1],
        );
        a[(6, 6)] = 0.0;
        let m = modes(&a).unwrap();
        assert_eq!(m[0], Mode::Rigid { multiplicity: 2 });
        assert_eq!(m[0].frequency_hz(), Some(0.0));
        assert!(m[1..].iter().all(|m| !m.is_rigid()));
    }

    #[test]
    fn damping_without_stiffness_is_rigid_and_real_never_nan() {
        // x'' + 2 x' = 0 on every axis: lambda = 0 and -2, six times.
        let mut a = SMatrix::<f64, 12, 12>::zeros();
        a.fixed_view_mut::<6, 6>(0, 6)
            .copy_from(&Matrix6::identity());
        for i in 0..6 {
            a[(6 + i, 6 + i)] = -2.0;
        }
        let m = modes(&a).unwrap();
        assert_eq!(m.iter().map(Mode::eigenvalue_count).sum::<usize>(), 12);
        assert_eq!(m.iter().filter(|m| m.is_rigid()).count(), 3);
        for mode in &m {
            if let Mode::Real { eigenvalue } = mode {
                assert!((eigenvalue + 2.0).abs() < 1e-9);
                assert!((mode.time_constant().unwrap() - 0.5).abs() < 1e-9);
            }
        }
        assert_eq!(
            m.iter().filter(|m| matches!(m, Mode::Real { .. })).count(),
            6
        );
    }

    #[test]
    fn extreme_but_finite_matrices_give_true_modes() {
        // One oscillator at 1e6 rad/s (a stiffness of 1e12 per unit mass) next to the
        // identity block: balanced, the small modes keep their digits.
        let w = [1.0, 2.0, 3.0, 5.0, 8.0, 1e6];
        let m = modes(&oscillators(w, [0.1; 6])).unwrap();
        assert_eq!(m.len(), 6);
        for (mode, w) in m.iter().zip(w) {
            let f = mode.frequency_hz().unwrap();
            assert!(
                (f * core::f64::consts::TAU - w).abs() < 1e-9 * w,
                "{mode:?} vs {w}"
            );
            assert!(
                (mode.damping_ratio().unwrap() - 0.1).abs() < 1e-9,
                "{mode:?}"
            );
        }
        // At 1e100 rad/s the solver's norms would overflow unscaled; the others fall below
        // the zero threshold (1e-7 of the largest) and are rigid at that precision.
        let m = modes(&oscillators([1.0, 2.0, 3.0, 5.0, 8.0, 1e100], [0.1; 6])).unwrap();
        let top = m.last().unwrap();
        let f = top.frequency_hz().unwrap() * core::f64::consts::TAU;
        assert!((f - 1e100).abs() < 1e-9 * 1e100, "{top:?}");
        assert!(!m.iter().any(Mode::is_unstable), "{m:?}");
        assert_eq!(m.iter().map(Mode::eigenvalue_count).sum::<usize>(), 12);
    }

    #[test]
    fn a_bad_shape_is_its_own_error() {
        let e = ModesError::Shape { rows: 3, cols: 12 };
        assert_eq!(alloc::format!("{e}"), "the state matrix is 3x12, not 12x12");
    }

    #[test]
    fn non_finite_input_is_an_error() {
        let mut a = oscillators([1.0; 6], [0.1; 6]);
        a[(0, 0)] = f64::NAN;
        assert_eq!(modes(&a), Err(ModesError::NonFinite));
    }
}
