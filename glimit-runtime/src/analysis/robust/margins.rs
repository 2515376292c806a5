//! Classical margins of the loop broken at the actuators, one channel at a time with every
//! other channel closed: gain, phase, disk and delay margins.
//!
//! With the controller's positive-feedback convention `u = K y_s` and the plant
//! `y_s = G u` (`G = C_s (sI - A_p)^-1 B_2p + D_2s`), the loop at the plant input is
//! `L_in = K G` (2N x 2N). Breaking channel `i` (input `e` in place of `u_i`, the other
//! channels closed through the selector `S`) gives `v = (I - L_in S)^-1 L_in e_i e`, and the
//! loop gain in the usual negative-feedback sense is `l_i = -v_i / e` (closing the loop is
//! `1 + l_i = 0`). The margins are read off `l_i(j w)` on a dense logarithmic grid:
//!
//! - gain margins at the phase crossovers (`arg l = 180 deg`): `1 / |l|`, above 1 (the gain
//!   may grow by that much) or below 1 (it may shrink by that much);
//! - phase margin at the gain crossovers (`|l| = 1`): `180 deg + arg l`, the smallest;
//! - delay margin: the smallest `PM / w_c` over the gain crossovers;
//! - the symmetric disk margin `alpha = 2 / max_w |(1 - l) / (1 + l)|` (Seiler, Packard &
//!   Gahinet 2020), with its gain interval `[(2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha)]`
//!   and phase `2 atan(alpha / 2)`, which hold for simultaneous gain and phase variations.

use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix};

use crate::analysis::control::Controller;
use crate::analysis::freq::log_grid;
use crate::matrices::Matrices;

/// The margins of one actuator channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelMargins {
    /// The channel, 0-based (`F_1x F_1z F_2x ...`).
    pub channel: usize,
    /// The smallest factor above 1 by which the channel's gain may grow (`inf`: no phase
    /// crossover with |l| < 1), and where (Hz).
    pub gain_up: (f64, f64),
    /// The largest factor below 1 to which it may shrink (`0`: none), and where (Hz).
    pub gain_down: (f64, f64),
    /// The smallest phase margin (deg) over the gain crossovers, and where (Hz); `inf` with
    /// no crossover.
    pub phase: (f64, f64),
    /// The delay margin (s): the smallest `PM / w_c`; `inf` with no crossover.
    pub delay: f64,
    /// The symmetric disk margin alpha.
    pub disk: f64,
}

impl ChannelMargins {
    /// The disk margin's gain interval `[low, high]`.
    pub fn disk_gains(&self) -> (f64, f64) {
        let a = self.disk.min(2.0 - 1e-12);
        ((2.0 - a) / (2.0 + a), (2.0 + a) / (2.0 - a))
    }

    /// The disk margin's phase (deg).
    pub fn disk_phase_deg(&self) -> f64 {
        2.0 * libm::atan(self.disk / 2.0).to_degrees()
    }
}

/// `C (jw I - A)^-1 B + D` by a dense solve, or `None` at a pole.
fn response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    hz: f64,
) -> Option<DMatrix<Complex<f64>>> {
    let n = a.nrows();
    let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
    let m = DMatrix::<Complex<f64>>::identity(n, n) * jw - a.map(|x| Complex::new(x, 0.0));
    let x = m.lu().solve(&b.map(|x| Complex::new(x, 0.0)))?;
    Some(c.map(|x| Complex::new(x, 0.0)) * x + d.map(|x| Complex::new(x, 0.0)))
}

/// `l_i(j w)` for every channel at `hz`, or `None` at a pole of the plant or controller.
pub fn loop_gains(m: &Matrices, k: &Controller, hz: f64) -> Option<Vec<Complex<f64>>> {
    let g = response(&m.a, &m.b2, &m.c_sensor, &m.d2_sensor, hz)?;
    let kk = response(&k.ac, &k.bc, &k.cc, &k.dc, hz)?;
    let l_in = kk * g;
    let n = l_in.nrows();
    (0..n)
        .map(|i| {
            let mut ls = l_in.clone();
            ls.column_mut(i).fill(Complex::new(0.0, 0.0));
            let lhs = DMatrix::<Complex<f64>>::identity(n, n) - ls;
            let v = lhs.lu().solve(&l_in.columns(i, 1).into_owned())?;
            let l = -v[i];
            (l.re.is_finite() && l.im.is_finite()).then_some(l)
        })
        .collect()
}

/// The margins of every channel, from `l_i` on 40 points per decade from 1e-5 to 1e3 Hz.
pub fn margins(m: &Matrices, k: &Controller) -> Vec<ChannelMargins> {
    let grid = log_grid(1e-5, 1e3, 40);
    let samples: Vec<(f64, Vec<Complex<f64>>)> = grid
        .iter()
        .filter_map(|&f| loop_gains(m, k, f).map(|l| (f, l)))
        .collect();
    let channels = samples.first().map_or(0, |s| s.1.len());
    (0..channels)
        .map(|i| {
            let l: Vec<(f64, Complex<f64>)> = samples.iter().map(|(f, v)| (*f, v[i])).collect();
            channel(i, &l)
        })
        .collect()
}

/// The margins of one channel's sampled loop gain.
fn channel(i: usize, l: &[(f64, Complex<f64>)]) -> ChannelMargins {
    let mut out = ChannelMargins {
        channel: i,
        gain_up: (f64::INFINITY, f64::NAN),
        gain_down: (0.0, f64::NAN),
        phase: (f64::INFINITY, f64::NAN),
        delay: f64::INFINITY,
        disk: f64::INFINITY,
    };
    let mut worst_st = 0.0f64;
    for (_, z) in l {
        let st = ((Complex::new(1.0, 0.0) - z) / (Complex::new(1.0, 0.0) + z)).norm();
        worst_st = worst_st.max(st);
    }
    if worst_st > 0.0 {
        out.disk = 2.0 / worst_st;
    }
    for w in l.windows(2) {
        let ((f0, z0), (f1, z1)) = (w[0], w[1]);
        // Interpolation parameter on log f.
        let at = |t: f64| {
            let f = libm::exp(libm::log(f0) + t * (libm::log(f1) - libm::log(f0)));
            (f, z0 + (z1 - z0) * t)
        };
        // Phase crossover: Im l changes sign where Re l < 0 (arg l = 180 deg).
        if z0.im * z1.im <= 0.0 && z0.im != z1.im {
            let t = z0.im / (z0.im - z1.im);
            let (f, z) = at(t);
            if z.re < 0.0 {
                let g = 1.0 / z.norm();
                if g > 1.0 && g < out.gain_up.0 {
                    out.gain_up = (g, f);
                }
                if g < 1.0 && g > out.gain_down.0 {
                    out.gain_down = (g, f);
                }
            }
        }
        // Gain crossover: |l| = 1, interpolated on log |l|.
        let (a0, a1) = (libm::log(z0.norm()), libm::log(z1.norm()));
        if a0 * a1 <= 0.0 && a0 != a1 {
            let t = a0 / (a0 - a1);
            let (f, z) = at(t);
            // 180 + arg l, wrapped to (-180, 180].
            let mut pm = 180.0 + libm::atan2(z.im, z.re).to_degrees();
            if pm > 180.0 {
                pm -= 360.0;
            }
            if pm.abs() < out.phase.0.abs() {
                out.phase = (pm, f);
            }
            let delay = pm.to_radians() / (core::f64::consts::TAU * f);
            if delay >= 0.0 && delay < out.delay {
                out.delay = delay;
            }
        }
    }
    out
}
