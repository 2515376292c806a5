//! Classical margins of the loop broken at the actuators, one channel at a time with every
//! other channel closed: gain, phase, delay and disk margins, as python-control's
//! `stability_margins` and `disk_margins` and MATLAB's `allmargin` define them.
//!
//! With the controller's positive-feedback convention `u = K y_s` and the plant
//! `y_s = G u` (`G = C_s (sI - A_p)^-1 B_2p + D_2s`), the loop at the plant input is
//! `L_in = K G` (2N x 2N). Breaking channel `i` (input `e` in place of `u_i`, the other
//! channels closed through the selector `S`) gives `v = (I - L_in S)^-1 L_in e_i e`, and the
//! loop gain in the usual negative-feedback sense is `l_i = -v_i / e` (closing the loop is
//! `1 + l_i = 0`).
//!
//! The crossovers are bracketed on 40 points per decade from 1e-5 to 1e3 Hz and each is then
//! refined by bisection on `log f` to [`REFINED`] relative in frequency:
//!
//! - a **phase crossover** is a root of `Im l` where `Re l < 0` (`arg l = 180 deg`); its gain
//!   margin is `1 / |l|`, above 1 (the gain may grow by that much) or below 1 (it may shrink
//!   by that much);
//! - a **gain crossover** is a root of `|l| = 1`; its phase margin is `180 deg + arg l`
//!   wrapped into (-180, 180], and the delay it tolerates is
//!   `((180 deg + arg l) mod 360 deg) / w` (a delay only lags, so a crossover whose phase
//!   leads is reached by going round the rest of the turn);
//! - the **phase margin** is the one of smallest magnitude, the **delay margin** the smallest
//!   delay over *every* gain crossover;
//! - the symmetric **disk margin** `alpha = 2 / sup_w |(1 - l) / (1 + l)|` (Seiler, Packard
//!   & Gahinet 2020), the supremum taken over the grid's local maxima, each refined by
//!   golden-section search, and over infinite frequency, where `l` tends to its feedthrough
//!   (`|(1 - 0)/(1 + 0)| = 1` for a strictly proper loop, so `alpha <= 2`); its gain interval
//!   `[(2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha)]` and phase `2 atan(alpha / 2)` hold
//!   for simultaneous gain and phase variations.

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix};

use crate::analysis::control::Controller;
use crate::analysis::freq::{dense_response, log_grid};
use crate::matrices::Matrices;

/// The relative width in frequency to which every crossover and disk-margin peak is refined.
pub const REFINED: f64 = 1e-10;

/// A phase crossover (`arg l = 180 deg`) and its gain margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseCrossover {
    /// Where (Hz).
    pub hz: f64,
    /// `1 / |l|`: the factor the channel's gain may grow by (above 1) or shrink to (below 1).
    pub gain_margin: f64,
}

/// A gain crossover (`|l| = 1`), its phase margin and the delay it tolerates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainCrossover {
    /// Where (Hz).
    pub hz: f64,
    /// `180 deg + arg l`, wrapped into (-180, 180] (deg); negative where the loop's phase
    /// leads.
    pub phase_margin_deg: f64,
    /// `((180 deg + arg l) mod 360 deg) / w` (s): the smallest pure delay that moves this
    /// crossover onto -1.
    pub delay_margin_s: f64,
}

/// The symmetric disk margin and where it is decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskMargin {
    /// `alpha = 2 / sup |(1 - l) / (1 + l)|`, at most 2 for a strictly proper loop.
    pub alpha: f64,
    /// The frequency of the supremum (Hz); `None` when it is reached at infinite frequency
    /// (the loop gain has vanished: every gain passes).
    pub hz: Option<f64>,
}

/// The margins of one actuator channel: every crossover, as `allmargin` lists them.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelMargins {
    /// The channel, 0-based (`F_1x F_1z F_2x ...`).
    pub channel: usize,
    /// Every phase crossover from 1e-5 to 1e3 Hz, by frequency.
    pub phase_crossovers: Vec<PhaseCrossover>,
    /// Every gain crossover from 1e-5 to 1e3 Hz, by frequency.
    pub gain_crossovers: Vec<GainCrossover>,
    /// The disk margin.
    pub disk: DiskMargin,
}

impl ChannelMargins {
    /// The smallest gain margin above 1 (the gain may grow by that factor); `None`: no phase
    /// crossover with `|l| < 1`.
    pub fn gain_up(&self) -> Option<&PhaseCrossover> {
        self.phase_crossovers
            .iter()
            .filter(|c| c.gain_margin > 1.0)
            .min_by(|a, b| a.gain_margin.total_cmp(&b.gain_margin))
    }

    /// The largest gain margin below 1 (the gain may shrink to that factor); `None`: no phase
    /// crossover with `|l| > 1`.
    pub fn gain_down(&self) -> Option<&PhaseCrossover> {
        self.phase_crossovers
            .iter()
            .filter(|c| c.gain_margin < 1.0)
            .max_by(|a, b| a.gain_margin.total_cmp(&b.gain_margin))
    }

    /// The phase margin: the gain crossover whose margin is smallest in magnitude
    /// (python-control's `stability_margins`, MATLAB's `margin`); `None`: no crossover.
    pub fn phase(&self) -> Option<&GainCrossover> {
        self.gain_crossovers.iter().min_by(|a, b| {
            a.phase_margin_deg
                .abs()
                .total_cmp(&b.phase_margin_deg.abs())
        })
    }

    /// The delay margin: the gain crossover that tolerates the smallest delay; `None`: no
    /// crossover (any delay).
    pub fn delay(&self) -> Option<&GainCrossover> {
        self.gain_crossovers
            .iter()
            .min_by(|a, b| a.delay_margin_s.total_cmp(&b.delay_margin_s))
    }

    /// The disk margin's gain interval `[low, high]`.
    pub fn disk_gains(&self) -> (f64, f64) {
        let a = self.disk.alpha.min(2.0 - 1e-12);
        ((2.0 - a) / (2.0 + a), (2.0 + a) / (2.0 - a))
    }

    /// The disk margin's phase (deg).
    pub fn disk_phase_deg(&self) -> f64 {
        2.0 * libm::atan(self.disk.alpha / 2.0).to_degrees()
    }
}

/// `L_in = K G` at `hz`.
fn input_loop(m: &Matrices, k: &Controller, hz: f64) -> Option<DMatrix<Complex<f64>>> {
    let g = dense_response(&m.a, &m.b2, &m.c_sensor, &m.d2_sensor, hz)?;
    let kk = dense_response(&k.ac, &k.bc, &k.cc, &k.dc, hz)?;
    Some(kk * g)
}

/// Channel `i`'s loop gain from `L_in`: `-[(I - L_in S_i)^-1 L_in e_i]_i`.
fn broken_at(l_in: &DMatrix<Complex<f64>>, i: usize) -> Option<Complex<f64>> {
    let n = l_in.nrows();
    let mut ls = l_in.clone();
    ls.column_mut(i).fill(Complex::new(0.0, 0.0));
    let lhs = DMatrix::<Complex<f64>>::identity(n, n) - ls;
    let v = lhs.lu().solve(&l_in.columns(i, 1).into_owned())?;
    let l = -v[i];
    (l.re.is_finite() && l.im.is_finite()).then_some(l)
}

/// `l_i(j w)` for every channel at `hz` (`inf`: the feedthrough), or `None` at a pole of the
/// plant or controller.
pub fn loop_gains(m: &Matrices, k: &Controller, hz: f64) -> Option<Vec<Complex<f64>>> {
    let l_in = input_loop(m, k, hz)?;
    (0..l_in.nrows()).map(|i| broken_at(&l_in, i)).collect()
}

/// Channel `i`'s `l_i(j w)` at `hz`.
pub fn loop_gain(m: &Matrices, k: &Controller, i: usize, hz: f64) -> Option<Complex<f64>> {
    broken_at(&input_loop(m, k, hz)?, i)
}

/// The margins of every channel: crossovers bracketed on 40 points per decade from 1e-5 to
/// 1e3 Hz and refined to [`REFINED`].
pub fn margins(m: &Matrices, k: &Controller) -> Vec<ChannelMargins> {
    let grid = log_grid(1e-5, 1e3, 40);
    let samples: Vec<(f64, Vec<Complex<f64>>)> = grid
        .iter()
        .filter_map(|&f| loop_gains(m, k, f).map(|l| (f, l)))
        .collect();
    let at_infinity = loop_gains(m, k, f64::INFINITY);
    let channels = samples.first().map_or(0, |s| s.1.len());
    (0..channels)
        .map(|i| {
            let l: Vec<(f64, Complex<f64>)> = samples.iter().map(|(f, v)| (*f, v[i])).collect();
            let l_inf = at_infinity.as_ref().map(|v| v[i]);
            channel(i, &l, l_inf, |f| loop_gain(m, k, i, f))
        })
        .collect()
}

/// The root of `g` on `log f` in `[f0, f1]` (`g(f0)` and `g(f1)` of opposite signs or zero)
/// by bisection to [`REFINED`], or `None` where `l` cannot be evaluated.
fn bisect(
    f0: f64,
    f1: f64,
    l: &impl Fn(f64) -> Option<Complex<f64>>,
    g: impl Fn(Complex<f64>) -> f64,
) -> Option<(f64, Complex<f64>)> {
    let (mut lo, mut hi) = (libm::log(f0), libm::log(f1));
    let mut g_lo = g(l(f0)?);
    // Sixty halvings bound the work; the loop ends far earlier (REFINED from 6 %: 30).
    for _ in 0..60 {
        if hi - lo <= REFINED {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let g_mid = g(l(libm::exp(mid))?);
        if g_mid == 0.0 {
            lo = mid;
            hi = mid;
            break;
        }
        if (g_mid < 0.0) == (g_lo < 0.0) {
            lo = mid;
            g_lo = g_mid;
        } else {
            hi = mid;
        }
    }
    let f = libm::exp(0.5 * (lo + hi));
    Some((f, l(f)?))
}

/// The maximum of `h` on `log f` in `[f0, f1]` by golden-section search to [`REFINED`].
fn golden_max(f0: f64, f1: f64, h: &impl Fn(f64) -> Option<f64>) -> Option<(f64, f64)> {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let (mut a, mut b) = (libm::log(f0), libm::log(f1));
    let mut c = b - INV_PHI * (b - a);
    let mut d = a + INV_PHI * (b - a);
    let (mut hc, mut hd) = (h(libm::exp(c))?, h(libm::exp(d))?);
    // A hundred steps bound the work; 45 reach REFINED from a two-step bracket.
    for _ in 0..100 {
        if b - a <= REFINED {
            break;
        }
        if hc > hd {
            b = d;
            d = c;
            hd = hc;
            c = b - INV_PHI * (b - a);
            hc = h(libm::exp(c))?;
        } else {
            a = c;
            c = d;
            hc = hd;
            d = a + INV_PHI * (b - a);
            hd = h(libm::exp(d))?;
        }
    }
    let f = libm::exp(0.5 * (a + b));
    Some((f, h(f)?))
}

/// Whether a root lies in `(x0, x1]`: the signs differ, or the window ends on a zero (a zero
/// on a sample is counted once, in the window it ends).
fn changes_sign(x0: f64, x1: f64) -> bool {
    x0 != 0.0 && (x1 == 0.0 || (x0 < 0.0) != (x1 < 0.0))
}

/// `180 deg + arg l`, wrapped into (-180, 180].
fn phase_margin_deg(l: Complex<f64>) -> f64 {
    let pm = 180.0 + libm::atan2(l.im, l.re).to_degrees();
    if pm > 180.0 { pm - 360.0 } else { pm }
}

/// `|(1 - l) / (1 + l)|`, the disk margin's `|S - T|`.
fn s_minus_t(l: Complex<f64>) -> f64 {
    ((Complex::new(1.0, 0.0) - l) / (Complex::new(1.0, 0.0) + l)).norm()
}

/// The margins of one channel from its sampled loop gain `l` (bracketing), its feedthrough
/// `l_inf` and its exact loop gain `exact` (refining).
fn channel(
    i: usize,
    l: &[(f64, Complex<f64>)],
    l_inf: Option<Complex<f64>>,
    exact: impl Fn(f64) -> Option<Complex<f64>>,
) -> ChannelMargins {
    let mut phase_crossovers = Vec::new();
    let mut gain_crossovers = Vec::new();
    for w in l.windows(2) {
        let ((f0, z0), (f1, z1)) = (w[0], w[1]);
        // Phase crossover: Im l changes sign where Re l < 0.
        let phase = (changes_sign(z0.im, z1.im) && (z0.re < 0.0 || z1.re < 0.0))
            .then(|| bisect(f0, f1, &exact, |z| z.im))
            .flatten();
        if let Some((hz, z)) = phase.filter(|(_, z)| z.re < 0.0) {
            phase_crossovers.push(PhaseCrossover {
                hz,
                gain_margin: 1.0 / z.norm(),
            });
        }
        // Gain crossover: log |l| changes sign.
        let (a0, a1) = (libm::log(z0.norm()), libm::log(z1.norm()));
        let gain = changes_sign(a0, a1)
            .then(|| bisect(f0, f1, &exact, |z| libm::log(z.norm())))
            .flatten();
        if let Some((hz, z)) = gain {
            let pm = phase_margin_deg(z);
            gain_crossovers.push(GainCrossover {
                hz,
                phase_margin_deg: pm,
                delay_margin_s: pm.rem_euclid(360.0).to_radians() / (core::f64::consts::TAU * hz),
            });
        }
    }
    ChannelMargins {
        channel: i,
        phase_crossovers,
        gain_crossovers,
        disk: disk_margin(l, l_inf, &|f| exact(f).map(s_minus_t)),
    }
}

/// The disk margin: the supremum of `|S - T|` over the refined local maxima of the grid and
/// infinite frequency.
fn disk_margin(
    l: &[(f64, Complex<f64>)],
    l_inf: Option<Complex<f64>>,
    h: &impl Fn(f64) -> Option<f64>,
) -> DiskMargin {
    let st: Vec<f64> = l.iter().map(|(_, z)| s_minus_t(*z)).collect();
    let mut peak: (f64, Option<f64>) = (l_inf.map_or(0.0, s_minus_t), None);
    for k in 0..st.len() {
        let left = k == 0 || st[k] >= st[k - 1];
        let right = k + 1 == st.len() || st[k] >= st[k + 1];
        if !(left && right) {
            continue;
        }
        let (f0, f1) = (l[k.saturating_sub(1)].0, l[(k + 1).min(st.len() - 1)].0);
        let (hz, value) = golden_max(f0, f1, h).unwrap_or((l[k].0, st[k]));
        let (hz, value) = if value >= st[k] {
            (hz, value)
        } else {
            (l[k].0, st[k])
        };
        if value > peak.0 {
            peak = (value, Some(hz));
        }
    }
    DiskMargin {
        alpha: if peak.0 > 0.0 {
            2.0 / peak.0
        } else {
            f64::INFINITY
        },
        hz: peak.1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The margins of the loop `l(f)` on the module's grid.
    fn of(l: impl Fn(f64) -> Complex<f64>, l_inf: Complex<f64>) -> ChannelMargins {
        let exact = |f: f64| Some(l(f));
        let samples: Vec<(f64, Complex<f64>)> =
            log_grid(1e-5, 1e3, 40).iter().map(|&f| (f, l(f))).collect();
        channel(0, &samples, Some(l_inf), exact)
    }

    fn s(f: f64) -> Complex<f64> {
        Complex::new(0.0, core::f64::consts::TAU * f)
    }

    const ZERO: Complex<f64> = Complex::new(0.0, 0.0);

    #[test]
    fn an_integrator_crosses_once_with_90_degrees_and_a_quarter_period_of_delay() {
        // l = w_c / s with w_c at 1.2345 Hz (between grid points).
        let fc = 1.2345;
        let m = of(
            |f| Complex::new(core::f64::consts::TAU * fc, 0.0) / s(f),
            ZERO,
        );
        assert_eq!(m.gain_crossovers.len(), 1, "{m:?}");
        let c = m.gain_crossovers[0];
        assert!((c.hz - fc).abs() <= 1e-9 * fc, "{c:?}");
        assert!((c.phase_margin_deg - 90.0).abs() < 1e-7, "{c:?}");
        assert!((c.delay_margin_s - 0.25 / fc).abs() < 1e-9 / fc, "{c:?}");
        assert!(m.phase_crossovers.is_empty() && m.gain_up().is_none());
        // |1 - j x| = |1 + j x|: |S - T| = 1 everywhere, alpha exactly 2 (any gain).
        assert!(
            (m.disk.alpha - 2.0).abs() < 1e-12 && m.disk.alpha <= 2.0,
            "{m:?}"
        );
    }

    #[test]
    fn a_leading_crossover_has_a_negative_phase_margin_and_the_rest_of_the_turn_as_delay() {
        // |l| = (f_c / f)^2 with arg l = +100 deg throughout: 180 + 100 = 280, wrapped -80.
        let fc = 0.0123;
        let lead = Complex::from_polar(1.0, 100f64.to_radians());
        let m = of(|f| lead * (fc / f) * (fc / f), ZERO);
        let c = m.phase().unwrap();
        assert!((c.hz - fc).abs() <= 1e-9 * fc, "{c:?}");
        assert!((c.phase_margin_deg + 80.0).abs() < 1e-7, "{c:?}");
        // The delay goes round the rest of the turn (280 deg), not the 80 it would skip.
        let want = (280.0 / 360.0) / fc;
        assert!(
            (m.delay().unwrap().delay_margin_s - want).abs() < 1e-9 * want,
            "{m:?}"
        );
    }

    #[test]
    fn the_delay_margin_is_the_smallest_over_every_crossover() {
        // A conditionally stable profile with three crossovers: a leading one at 10 mHz
        // (arg l = +80 deg: PM -100, delay 260 deg / w = 72 s), then two lagging ones at
        // 0.1 and 1 Hz (arg l = -150 deg: PM 30, delays 0.83 s and 1/12 s). The delay margin
        // is the last one's; the phase margin the smallest |PM|, 30 deg.
        let l = |f: f64| {
            let mag = (0.01 / f).powi(2).max((f / 0.1).min((1.0 / f).powi(2)));
            let arg: f64 = if f < 0.05 { 80.0 } else { -150.0 };
            Complex::from_polar(mag, arg.to_radians())
        };
        let m = of(l, ZERO);
        assert_eq!(m.gain_crossovers.len(), 3, "{m:?}");
        assert!(
            (m.phase().unwrap().phase_margin_deg - 30.0).abs() < 1e-7,
            "{m:?}"
        );
        let d = m.delay().unwrap();
        assert!((d.hz - 1.0).abs() < 1e-9 && (d.delay_margin_s - 1.0 / 12.0).abs() < 1e-9);
        let lead = m.gain_crossovers[0];
        assert!((lead.phase_margin_deg + 100.0).abs() < 1e-7, "{lead:?}");
        assert!(
            (lead.delay_margin_s - (260.0 / 360.0) / 0.01).abs() < 1e-6,
            "{lead:?}"
        );
        let middle = m.gain_crossovers[1];
        assert!(
            (middle.delay_margin_s - (30.0 / 360.0) / 0.1).abs() < 1e-8,
            "{middle:?}"
        );
    }

    /// `k / (s (s + 1) (s + 2))` (s in rad/s): its phase crossover is at sqrt(2) rad/s with
    /// `|l| = k / 6`.
    fn third_order(k: f64) -> impl Fn(f64) -> Complex<f64> {
        move |f: f64| Complex::new(k, 0.0) / (s(f) * (s(f) + 1.0) * (s(f) + 2.0))
    }

    #[test]
    fn gain_margins_up_and_down_at_the_exact_phase_crossover() {
        let wpc_hz = core::f64::consts::SQRT_2 / core::f64::consts::TAU;
        // k = 3: the gain may double before the loop reaches -1.
        let up = of(third_order(3.0), ZERO);
        let c = up.gain_up().unwrap();
        assert!((c.hz - wpc_hz).abs() < 1e-9 * wpc_hz, "{up:?}");
        assert!((c.gain_margin - 2.0).abs() < 1e-8, "{up:?}");
        assert!(up.gain_down().is_none(), "{up:?}");
        // k = 12: |l| = 2 there, the other side: the gain must halve.
        let down = of(third_order(12.0), ZERO);
        let c = down.gain_down().unwrap();
        assert!((c.gain_margin - 0.5).abs() < 1e-8, "{down:?}");
        assert!(down.gain_up().is_none(), "{down:?}");
    }

    #[test]
    fn the_disk_margin_is_the_refined_supremum_never_above_two() {
        let l = third_order(3.0);
        let m = of(&l, ZERO);
        // Brute force on a grid 250 times finer around the whole band.
        let sup = log_grid(1e-5, 1e3, 10_000)
            .iter()
            .map(|&f| s_minus_t(l(f)))
            .fold(1.0f64, f64::max);
        assert!(
            m.disk.alpha <= 2.0 / sup * (1.0 + 1e-12),
            "{m:?} vs {}",
            2.0 / sup
        );
        assert!(
            m.disk.alpha >= 2.0 / sup * (1.0 - 1e-7),
            "{m:?} vs {}",
            2.0 / sup
        );
        assert!(m.disk.hz.is_some());
        // A loop whose |S - T| stays under 1 except at infinite frequency: alpha is 2, there.
        let small = of(|f| Complex::new(1e-3, 0.0) / (s(f) + 1.0), ZERO);
        assert!(
            small.disk.alpha == 2.0 && small.disk.hz.is_none(),
            "{small:?}"
        );
        assert!(small.disk_gains().0 < 1e-11 && small.disk_gains().1 > 1e11);
    }
}
