//! The sampled-data loop: the controller running on a processor at a sample rate, with a
//! computation delay, driving actuators with a finite bandwidth.
//!
//! - **Plant**: the model's state equation (eq. 76) with a first-order lag per actuator
//!   (`u_a' = w_a (u_cmd - u_a)`, the force bandwidth of a voice-coil actuator on its
//!   current amplifier), discretized exactly by zero-order hold of the commanded force
//!   `u_cmd` (and of the base acceleration, so that the discrete transmissibility is that of
//!   the sampled base acceleration): `exp([[A T, B T], [0, 0]]) = [[Ad, Bd], [0, I]]`.
//! - **Controller**: the continuous controller of [`crate::analysis::control`] discretized
//!   by **Tustin's method with prewarping** at the acceleration loop's bandwidth `f_a`
//!   ([`Sampling::for_gains`]): `s = alpha (z - 1) / (z + 1)`,
//!   `alpha = w_p / tan(w_p T / 2)`. Chosen over the exact ZOH of the controller's state
//!   space because the controller's integrators (the leaky integral of the inertial
//!   acceleration, the position integral) then keep their -90 degrees of phase exactly at
//!   every frequency (ZOH adds half a sample of lag), and the prewarping makes the
//!   discrete controller's response exact at the crossover where the phase margin is
//!   decided; Tustin also maps the stable left half-plane onto the unit disc, so a stable
//!   controller stays stable at any rate.
//! - **Delay**: the command computed from the samples of step `k` is applied at step
//!   `k + d` (`d` samples of computation delay, default one: read, compute, write at the
//!   next tick).
//!
//! The discrete closed loop is stable iff every eigenvalue lies strictly inside the unit
//! circle; its frequency response at `z = e^(j w T)` up to Nyquist gives the transmissibility
//! at the same sites as [`crate::analysis::freq`]. [`slowest_robust_rate`] finds, by
//! bisection on the rate, the slowest sample rate at which the nominal plant and every vertex
//! of the uncertainty set (or the design's Monte Carlo draws beyond 2^12 vertices) stay stable.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix};
use rayon::prelude::*;

use crate::analysis::control::{ClosedLoop, Controller, Gains};
use crate::analysis::eigen::{EigenError, eigenvalues};
use crate::analysis::freq::site_map;
use crate::analysis::freq::{SiteResponse, db, max_sv3, sites};
use crate::analysis::noise::{NoiseError, Plant};
use crate::analysis::robust::design::{DESIGN_DRAWS, DESIGN_SEED};
use crate::analysis::robust::set::UncertaintySet;
use crate::analysis::robust::sweep::{Points, monte_carlo, vertices};
use crate::config::Config;
use crate::error::ModelError;
use crate::matrices::Matrices;

/// The default sample rate: 2 kHz, **assumed** (the TM gives none), chosen from what the
/// loop needs. Above its crossover the acceleration loop `L ~ -j f_a / f` is weak, and a
/// loop delay `tau` changes the transmissibility there by the factor
/// `|1 + L e^(-j w tau)| / |1 + L|`, whose square tends to `1 - 4 pi f_a tau` (independent
/// of f): to stay within 0.5 dB of the continuous design, `tau` must be below
/// `0.109 / (4 pi f_a)`, 1.1 ms for the designed 8 Hz loop. The sampled loop's equivalent
/// delay is `(d + 1/2) / f_s` (the computation delay and half a sample of hold) plus the
/// actuator lag `1 / (2 pi f_act)`: 0.91 ms at 2 kHz with one sample of delay and 1 kHz
/// actuators, 1.66 ms at 1 kHz (which measures 0.7 dB). On a Cortex-M4F the discretized
/// controller costs 2492 instructions per sample in f32 (counted under qemu,
/// `examples/cortex-m4f/run.sh`): about 15 us at 168 MHz, 3 % of the 500 us period.
pub const DEFAULT_SAMPLE_HZ: f64 = 2000.0;
/// The default computation delay: one sample.
pub const DEFAULT_DELAY_SAMPLES: usize = 1;
/// The default actuator force bandwidth: 1 kHz, **assumed**: a first-order lag for a
/// voice-coil (Lorentz) actuator on a transconductance (current-mode) amplifier, whose
/// current loop closes around the coil's `L/R` at one to a few kHz.
pub const DEFAULT_ACTUATOR_HZ: f64 = 1000.0;

/// How the controller is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// The sample rate (Hz).
    pub sample_hz: f64,
    /// Computation delay (samples).
    pub delay_samples: usize,
    /// The actuators' first-order force bandwidth (Hz); `None`: ideal actuators.
    pub actuator_hz: Option<f64>,
    /// Tustin's prewarping frequency (Hz), below Nyquist; `None`: plain Tustin.
    pub prewarp_hz: Option<f64>,
}

impl Default for Sampling {
    /// 2 kHz, one sample of delay, 1 kHz actuators, plain Tustin (use
    /// [`Sampling::for_gains`] to prewarp at a controller's crossover).
    fn default() -> Self {
        Sampling {
            sample_hz: DEFAULT_SAMPLE_HZ,
            delay_samples: DEFAULT_DELAY_SAMPLES,
            actuator_hz: Some(DEFAULT_ACTUATOR_HZ),
            prewarp_hz: None,
        }
    }
}

impl Sampling {
    /// The defaults, prewarped at the acceleration loop's bandwidth `f_a` of `gains`.
    pub fn for_gains(gains: &Gains) -> Sampling {
        Sampling {
            prewarp_hz: Some(gains.acceleration_hz),
            ..Sampling::default()
        }
    }

    /// The sample period (s).
    pub fn period(&self) -> f64 {
        1.0 / self.sample_hz
    }

    /// The Nyquist frequency (Hz).
    pub fn nyquist_hz(&self) -> f64 {
        0.5 * self.sample_hz
    }

    /// The same at another rate, the prewarping frequency capped at a quarter of it (where
    /// the prewarped map stays well conditioned); what the rate search probes.
    pub fn at_rate(&self, sample_hz: f64) -> Sampling {
        Sampling {
            sample_hz,
            prewarp_hz: self.prewarp_hz.map(|f| f.min(0.25 * sample_hz)),
            ..*self
        }
    }

    /// Checks the values: a positive finite rate, a positive finite actuator bandwidth and
    /// a prewarping frequency strictly between 0 and Nyquist.
    pub fn validate(&self) -> Result<(), SampledError> {
        let positive = |key: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(SampledError::Value { key, value })
            }
        };
        positive("sample_hz", self.sample_hz)?;
        if let Some(f) = self.actuator_hz {
            positive("actuator_hz", f)?;
        }
        if let Some(f) = self.prewarp_hz {
            positive("prewarp_hz", f)?;
            if f >= self.nyquist_hz() {
                return Err(SampledError::Prewarp {
                    hz: f,
                    nyquist: self.nyquist_hz(),
                });
            }
        }
        if self.delay_samples > MAX_DELAY {
            return Err(SampledError::Delay(self.delay_samples));
        }
        Ok(())
    }
}

/// The longest computation delay accepted (samples).
pub const MAX_DELAY: usize = 64;

/// Why a sampled-data analysis cannot be done.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SampledError {
    /// A value of [`Sampling`] is not positive and finite.
    #[error("sampling: `{key}` must be positive and finite, got {value}")]
    Value {
        /// The field (the spec key it would come from).
        key: &'static str,
        /// The value given.
        value: f64,
    },
    /// The prewarping frequency is not below Nyquist.
    #[error("sampling: `prewarp_hz` = {hz} Hz is not below the Nyquist frequency {nyquist} Hz")]
    Prewarp {
        /// The prewarping frequency.
        hz: f64,
        /// Nyquist.
        nyquist: f64,
    },
    /// The delay is absurd.
    #[error("sampling: `delay_samples` = {0} exceeds {MAX_DELAY}")]
    Delay(usize),
    /// The plant and controller do not fit, or their algebraic loop is singular.
    #[error(transparent)]
    Loop(#[from] NoiseError),
    /// The discretization produced non-finite or singular matrices.
    #[error("the {0} cannot be discretized at this sample rate (non-finite or singular)")]
    Discretization(&'static str),
    /// The eigenvalues could not be computed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
    /// A plant of the uncertainty set cannot be built.
    #[error("the plant at {at} cannot be built: {source}")]
    Model {
        /// The point, described.
        at: String,
        /// Why.
        source: ModelError,
    },
    /// The rate search's bracket is not a pair of increasing positive rates.
    #[error("the rate search bracket [{0}, {1}] Hz is not increasing and positive")]
    Bracket(f64, f64),
    /// The loop is not stable over the set even at the top of the bracket.
    #[error(
        "the sampled loop is not stable over the set even at {hz} Hz (eigenvalue modulus {modulus:.6} at {at})"
    )]
    UnstableAtTop {
        /// The top of the bracket.
        hz: f64,
        /// The largest eigenvalue modulus there.
        modulus: f64,
        /// The worst point, described.
        at: String,
    },
}

/// A discrete state space `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]`.
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // the four matrices of the form above
pub struct DiscreteSystem {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

/// Tustin's discretization of a controller at period `t`, prewarped at `prewarp_hz`:
/// `s = alpha (z - 1) / (z + 1)` with `alpha = 2 / T`, or `w_p / tan(w_p T / 2)` when
/// prewarped. With `M = (alpha I - Ac)^-1`: `Ad = M (alpha I + Ac)`, `Bd = 2 M Bc`,
/// `Cd = alpha Cc M`, `Dd = Dc + Cc M Bc`.
pub fn tustin(
    k: &Controller,
    t: f64,
    prewarp_hz: Option<f64>,
) -> Result<DiscreteSystem, SampledError> {
    let alpha = match prewarp_hz {
        None => 2.0 / t,
        Some(f) => {
            let w = core::f64::consts::TAU * f;
            w / libm::tan(0.5 * w * t)
        }
    };
    let n = k.ac.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let m = (&id * alpha - &k.ac)
        .try_inverse()
        .ok_or(SampledError::Discretization("controller"))?;
    let ad = &m * (&id * alpha + &k.ac);
    let bd = &m * &k.bc * 2.0;
    let cd = &k.cc * &m * alpha;
    let dd = &k.dc + &k.cc * &m * &k.bc;
    let out = DiscreteSystem {
        a: ad,
        b: bd,
        c: cd,
        d: dd,
    };
    finite(&out, "controller")
}

fn finite(s: &DiscreteSystem, what: &'static str) -> Result<DiscreteSystem, SampledError> {
    if [&s.a, &s.b, &s.c, &s.d]
        .iter()
        .all(|m| m.iter().all(|x| x.is_finite()))
    {
        Ok(s.clone())
    } else {
        Err(SampledError::Discretization(what))
    }
}

/// The zero-order-hold discretization `(Ad, Bd)` of `(A, B)` at period `t`:
/// `Ad = e^(A t)`, `Bd = (integral_0^t e^(A s) ds) B`, the blocks of
/// `exp([[A, B], [0, 0]] t) = [[Ad, Bd], [0, I]]`: [`crate::analysis::discrete::hold`]'s
/// series and doubling (the firmware's algorithm, here on dynamic sizes), a tenth of the
/// cost of nalgebra's general `exp` of the augmented matrix, which the tests compare it with.
pub fn zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    t: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), SampledError> {
    let fail = SampledError::Discretization("plant");
    let (phi, psi) = crate::analysis::discrete::hold(a, t).ok_or(fail.clone())?;
    let bd = psi * b;
    if phi.iter().chain(bd.iter()).all(|v| v.is_finite()) {
        Ok((phi, bd))
    } else {
        Err(fail)
    }
}

/// The discrete closed loop: state `[x_a; x_c; q_1..q_d]` (the plant with its actuator
/// states, the controller, the commands in flight), input the sampled base acceleration,
/// output the mapped platform accelerations at the sample instants.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteLoop {
    /// The state space.
    pub system: DiscreteSystem,
    /// The sampling it was built with.
    pub sampling: Sampling,
}

/// The stability of a discrete loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stability {
    /// The largest eigenvalue modulus.
    pub max_modulus: f64,
    /// `ln(max modulus) / T` (1/s): the equivalent continuous spectral abscissa.
    pub abscissa: f64,
}

impl Stability {
    /// Stable iff every eigenvalue is strictly inside the unit circle.
    pub fn stable(&self) -> bool {
        self.max_modulus < 1.0
    }
}

impl DiscreteLoop {
    /// Closes the Tustin-discretized `k` around the ZOH-discretized `p` (with actuator lag
    /// and delay as `sampling` says); `outputs` maps the plant's inertial accelerations to
    /// the outputs.
    ///
    /// With `y = C_y x_a + D_yw w + D_yu u_cmd` the sampled sensors and
    /// `u_c = Cd x_c + Dd y` the controller's output: `q_1[k+1] = u_c[k]`,
    /// `q_i[k+1] = q_(i-1)[k]`, `u_cmd = q_d` (`u_c` itself, through the algebraic loop
    /// `(I - Dd D_yu)^-1`, when `d = 0`), `x_a[k+1] = Ad x_a + Bd_u u_cmd + Bd_w w`,
    /// `x_c[k+1] = Ad_c x_c + Bd_c y`.
    pub fn new(
        p: &Plant,
        k: &Controller,
        sampling: &Sampling,
        outputs: &DMatrix<f64>,
    ) -> Result<DiscreteLoop, SampledError> {
        sampling.validate()?;
        // Shapes and the continuous algebraic loop are checked by the noise loop's law.
        crate::analysis::noise::control_law(p, k)?;
        if outputs.ncols() != p.c_a.nrows() {
            return Err(NoiseError::Shape(format!(
                "the output map has {} columns for {} plant accelerations",
                outputs.ncols(),
                p.c_a.nrows()
            ))
            .into());
        }
        let t = sampling.period();
        let (n, nw, nu, ns, np) = (
            p.a.nrows(),
            p.b_w.ncols(),
            p.b_u.ncols(),
            p.c_s.nrows(),
            p.c_a.nrows(),
        );
        // The plant with its actuators: x_a = [x; u_a], inputs [u_cmd; w].
        let lag = sampling.actuator_hz.map(|f| core::f64::consts::TAU * f);
        let na = n + if lag.is_some() { nu } else { 0 };
        let mut a_aug = DMatrix::zeros(na, na);
        let mut b_aug = DMatrix::zeros(na, nu + nw);
        a_aug.view_mut((0, 0), (n, n)).copy_from(&p.a);
        b_aug.view_mut((0, nu), (n, nw)).copy_from(&p.b_w);
        let mut c_y = DMatrix::zeros(ns, na);
        c_y.view_mut((0, 0), (ns, n)).copy_from(&p.c_s);
        let mut c_acc = DMatrix::zeros(np, na);
        c_acc.view_mut((0, 0), (np, n)).copy_from(&p.c_a);
        let (d_yu, d_au) = match lag {
            Some(w) => {
                a_aug.view_mut((0, n), (n, nu)).copy_from(&p.b_u);
                a_aug.view_mut((n, n), (nu, nu)).fill_diagonal(-w);
                b_aug.view_mut((n, 0), (nu, nu)).fill_diagonal(w);
                c_y.view_mut((0, n), (ns, nu)).copy_from(&p.d_su);
                c_acc.view_mut((0, n), (np, nu)).copy_from(&p.d_au);
                (DMatrix::zeros(ns, nu), DMatrix::zeros(np, nu))
            }
            None => {
                b_aug.view_mut((0, 0), (n, nu)).copy_from(&p.b_u);
                (p.d_su.clone(), p.d_au.clone())
            }
        };
        let (phi, gamma) = zoh(&a_aug, &b_aug, t)?;
        let (g_u, g_w) = (gamma.columns(0, nu), gamma.columns(nu, nw));
        let kd = tustin(k, t, sampling.prewarp_hz)?;
        let nc = kd.a.nrows();
        let d = sampling.delay_samples;
        let nz = na + nc + d * nu;
        // Selectors of the parts of z.
        let sel = |start: usize, len: usize| {
            let mut e = DMatrix::zeros(len, nz);
            e.view_mut((0, start), (len, len)).fill_with_identity();
            e
        };
        let (ea, ec) = (sel(0, na), sel(na, nc));
        // u_c = Ux z + Uw w; u_cmd = Mx z + Mw w; y = Yx z + Yw w.
        let (ux, uw, mx, mw) = if d == 0 {
            let l = (DMatrix::<f64>::identity(nu, nu) - &kd.d * &d_yu)
                .try_inverse()
                .ok_or(SampledError::Discretization(
                    "algebraic loop of the undelayed controller",
                ))?;
            let ux = &l * (&kd.d * &c_y * &ea + &kd.c * &ec);
            let uw = &l * &kd.d * &p.d_sw;
            (ux.clone(), uw.clone(), ux, uw)
        } else {
            let eq = sel(na + nc + (d - 1) * nu, nu);
            let yx = &c_y * &ea + &d_yu * &eq;
            let ux = &kd.c * &ec + &kd.d * yx;
            let uw = &kd.d * &p.d_sw;
            (ux, uw, eq, DMatrix::zeros(nu, nw))
        };
        let yx = &c_y * &ea + &d_yu * &mx;
        let yw = &p.d_sw + &d_yu * &mw;
        let mut a = DMatrix::zeros(nz, nz);
        let mut b = DMatrix::zeros(nz, nw);
        a.view_mut((0, 0), (na, nz))
            .copy_from(&(&phi * &ea + g_u * &mx));
        b.view_mut((0, 0), (na, nw)).copy_from(&(g_u * &mw + g_w));
        a.view_mut((na, 0), (nc, nz))
            .copy_from(&(&kd.a * &ec + &kd.b * &yx));
        b.view_mut((na, 0), (nc, nw)).copy_from(&(&kd.b * &yw));
        if d > 0 {
            a.view_mut((na + nc, 0), (nu, nz)).copy_from(&ux);
            b.view_mut((na + nc, 0), (nu, nw)).copy_from(&uw);
            for i in 1..d {
                a.view_mut((na + nc + i * nu, na + nc + (i - 1) * nu), (nu, nu))
                    .fill_with_identity();
            }
        }
        let c = outputs * (&c_acc * &ea + &d_au * &mx);
        let dm = outputs * (&p.d_aw + &d_au * &mw);
        let system = finite(&DiscreteSystem { a, b, c, d: dm }, "closed loop")?;
        Ok(DiscreteLoop {
            system,
            sampling: *sampling,
        })
    }

    /// The model's sampled loop: [`Plant::from_matrices`], outputs the sites of
    /// [`crate::analysis::freq::sites`] (3 rows each).
    pub fn of_model(
        config: &Config,
        m: &Matrices,
        k: &Controller,
        sampling: &Sampling,
    ) -> Result<DiscreteLoop, SampledError> {
        DiscreteLoop::new(
            &Plant::from_matrices(m),
            k,
            sampling,
            &site_map(&sites(config)),
        )
    }

    /// The eigenvalues' largest modulus.
    pub fn stability(&self) -> Result<Stability, SampledError> {
        let max_modulus = eigenvalues(&self.system.a)?
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        Ok(Stability {
            max_modulus,
            abscissa: libm::log(max_modulus) * self.sampling.sample_hz,
        })
    }

    /// `C (z I - A)^-1 B + D` at `z = e^(j 2 pi f T)`; `None` at a pole on the unit circle.
    pub fn response(&self, hz: f64) -> Option<DMatrix<Complex<f64>>> {
        let s = &self.system;
        let n = s.a.nrows();
        let z = Complex::from_polar(1.0, core::f64::consts::TAU * hz * self.sampling.period());
        let mut m = s.a.map(|x| Complex::new(-x, 0.0));
        for i in 0..n {
            m[(i, i)] += z;
        }
        let x = m.lu().solve(&s.b.map(|x| Complex::new(x, 0.0)))?;
        let g = s.c.map(|x| Complex::new(x, 0.0)) * x + s.d.map(|x| Complex::new(x, 0.0));
        g.iter()
            .all(|v| v.re.is_finite() && v.im.is_finite())
            .then_some(g)
    }

    /// The largest singular value of the 3x3 transmissibility at each site (outputs in
    /// threes, inputs the three base axes), at `hz`; `None` at a pole.
    pub fn transmissibility(&self, hz: f64) -> Option<Vec<f64>> {
        let g = self.response(hz)?;
        Some(
            (0..g.nrows() / 3)
                .map(|s| max_sv3(&g.fixed_view::<3, 3>(3 * s, 0).into_owned()))
                .collect(),
        )
    }
}

/// The continuous and discrete transmissibilities of one loop, per site.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Frequencies (Hz), all below Nyquist.
    pub grid: Vec<f64>,
    /// The continuous loop's (of [`ClosedLoop`], ideal actuators, no sampling): rows
    /// frequencies, columns sites.
    pub continuous: Vec<Vec<f64>>,
    /// The discrete loop's.
    pub discrete: Vec<Vec<f64>>,
    /// The largest `|dB(discrete) - dB(continuous)|` over sites and the frequencies below
    /// a tenth of the sample rate, and where (Hz); `(0, NaN)` when there are none.
    pub worst_below_tenth: (f64, f64),
}

/// The discrete loop's transmissibility against the continuous one's on `grid` (points at
/// or above Nyquist are dropped; a frequency where either has a pole is an error).
pub fn compare(
    config: &Config,
    m: &Matrices,
    k: &Controller,
    sampling: &Sampling,
    grid: &[f64],
) -> Result<Comparison, SampledError> {
    let dl = DiscreteLoop::of_model(config, m, k, sampling)?;
    let site_list = sites(config);
    let cont = SiteResponse::new(&ClosedLoop::new(m, k), &site_list);
    let grid: Vec<f64> = grid
        .iter()
        .copied()
        .filter(|f| *f > 0.0 && *f < sampling.nyquist_hz())
        .collect();
    let mut continuous = Vec::with_capacity(grid.len());
    let mut discrete = Vec::with_capacity(grid.len());
    let mut worst = (0.0, f64::NAN);
    for &hz in &grid {
        let c = cont
            .at(hz)
            .ok_or(SampledError::Loop(NoiseError::Pole(hz)))?;
        let d = dl
            .transmissibility(hz)
            .ok_or(SampledError::Loop(NoiseError::Pole(hz)))?;
        if hz <= 0.1 * sampling.sample_hz {
            for (x, y) in c.iter().zip(&d) {
                let diff = (db(*y) - db(*x)).abs();
                if diff > worst.0 || diff.is_nan() {
                    worst = (diff, hz);
                }
            }
        }
        continuous.push(c);
        discrete.push(d);
    }
    Ok(Comparison {
        grid,
        continuous,
        discrete,
        worst_below_tenth: worst,
    })
}

/// The outcome of the rate search.
#[derive(Clone, Debug, PartialEq)]
pub struct RateSearch {
    /// The slowest rate found stable over every plant probed (Hz): the bracket's top.
    pub stable_hz: f64,
    /// The fastest rate found unstable (Hz): the bracket's bottom; `None` when the loop is
    /// stable even at the lower end of the search range.
    pub unstable_hz: Option<f64>,
    /// The largest eigenvalue modulus over every plant at `stable_hz`, and where.
    pub stable_worst: (f64, String),
    /// At `unstable_hz`: a destabilised plant, described, and its largest eigenvalue modulus
    /// (the first found: an unstable probe stops there).
    pub destabilised: Option<(f64, String)>,
    /// The slowest rate at which the nominal plant alone is stable (Hz), to the same
    /// tolerance (the search's starting point).
    pub nominal_hz: f64,
    /// Which points of the set were probed (with the nominal plant).
    pub points: Points,
    /// How many plants a probe of the set closes the loop around (the nominal one
    /// included).
    pub plants: usize,
    /// How many rates were probed over the whole set, and over the nominal plant alone.
    pub probes: (usize, usize),
}

/// The bracket's relative width at which the search stops (1 %).
pub const RATE_TOLERANCE: f64 = 0.01;

/// The plants a rate probe checks: the nominal one (first) and every vertex of the set, or
/// the design's [`DESIGN_DRAWS`] Monte Carlo draws (seed [`DESIGN_SEED`]) beyond 2^12
/// vertices.
pub fn probe_plants(
    config: &Config,
    set: &UncertaintySet,
) -> Result<(Vec<(String, Plant)>, Points), SampledError> {
    let (mut points, kind) = match vertices(set) {
        Some(v) => (v, Points::Vertices),
        None => (
            monte_carlo(set, DESIGN_DRAWS, DESIGN_SEED),
            Points::MonteCarlo { seed: DESIGN_SEED },
        ),
    };
    points.insert(0, set.nominal());
    let plants = points
        .par_iter()
        .map(|values| {
            let at = set.describe(values);
            match set.plant(config, values) {
                Ok(m) => Ok((at, Plant::from_matrices(&m))),
                Err(source) => Err(SampledError::Model { at, source }),
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((plants, kind))
}

/// The largest eigenvalue modulus of one plant's sampled loop (outputs are not needed for
/// it: the identity stands for them).
fn modulus(p: &Plant, k: &Controller, sampling: &Sampling) -> Result<f64, SampledError> {
    let outputs = DMatrix::identity(p.c_a.nrows(), p.c_a.nrows());
    Ok(DiscreteLoop::new(p, k, sampling, &outputs)?
        .stability()?
        .max_modulus)
}

/// One probe of a rate over a set of plants.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// Whether every plant's loop is stable.
    pub stable: bool,
    /// The largest eigenvalue modulus over the plants evaluated: all of them when stable;
    /// when not, those evaluated before the first unstable one stopped the probe.
    pub modulus: f64,
    /// Where it occurs, described.
    pub at: String,
}

/// Probes `plants` at `sampling` in parallel, stopping at the first unstable loop
/// (`stop_early`) or evaluating every one.
pub fn probe(
    plants: &[(String, Plant)],
    k: &Controller,
    sampling: &Sampling,
    stop_early: bool,
) -> Result<Probe, SampledError> {
    use core::sync::atomic::{AtomicBool, Ordering};
    let unstable = AtomicBool::new(false);
    let results: Vec<Option<(f64, &str)>> = plants
        .par_iter()
        .map(|(at, p)| -> Result<Option<(f64, &str)>, SampledError> {
            if stop_early && unstable.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let m = modulus(p, k, sampling)?;
            if m >= 1.0 {
                unstable.store(true, Ordering::Relaxed);
            }
            Ok(Some((m, at.as_str())))
        })
        .collect::<Result<_, SampledError>>()?;
    let (modulus, at) =
        results.into_iter().flatten().fold(
            (f64::NEG_INFINITY, ""),
            |a, b| if b.0 > a.0 { b } else { a },
        );
    Ok(Probe {
        stable: modulus < 1.0,
        modulus,
        at: String::from(at),
    })
}

/// Bisection on `log f` of a bracket `(unstable, stable)` down to [`RATE_TOLERANCE`];
/// `stable(f)` answers with `Some(x)` when stable at `f` (`x` kept for the final top).
fn bisect<X>(
    mut lo: f64,
    mut hi: (f64, X),
    stable: &mut dyn FnMut(f64) -> Result<Option<X>, SampledError>,
) -> Result<(f64, (f64, X)), SampledError> {
    while hi.0 / lo > 1.0 + RATE_TOLERANCE {
        let mid = libm::sqrt(lo * hi.0);
        match stable(mid)? {
            Some(x) => hi = (mid, x),
            None => lo = mid,
        }
    }
    Ok((lo, hi))
}

/// The slowest sample rate in `range` (Hz) at which `k`, sampled as `sampling` says (its
/// rate replaced, [`Sampling::at_rate`]), keeps the nominal plant and every vertex of `set`
/// stable (every eigenvalue of each discrete loop strictly inside the unit circle).
///
/// The search assumes stability is monotone in the rate: it bisects on `log f` for the
/// nominal plant alone (which the set's answer cannot undercut), then from there upwards
/// over the whole set (steps of 25 %, then bisection to [`RATE_TOLERANCE`]), each probe of
/// the set stopping at its first unstable plant. The top of the range must be stable over
/// the set.
pub fn slowest_robust_rate(
    config: &Config,
    set: &UncertaintySet,
    k: &Controller,
    sampling: &Sampling,
    range: [f64; 2],
) -> Result<RateSearch, SampledError> {
    let [lo, hi] = range;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(SampledError::Bracket(lo, hi));
    }
    let (plants, points) = probe_plants(config, set)?;
    let (mut set_probes, mut nominal_probes) = (0, 0);
    let nominal = &plants[..1];
    let mut nominal_stable = |hz: f64| -> Result<Option<()>, SampledError> {
        nominal_probes += 1;
        let p = probe(nominal, k, &sampling.at_rate(hz), true)?;
        Ok(p.stable.then_some(()))
    };
    // The nominal plant's bracket (the bottom of the range when it is stable there).
    let (nominal_lo, nominal_hi) = match nominal_stable(lo)? {
        Some(()) => (lo, lo),
        None => {
            if nominal_stable(hi)?.is_none() {
                let p = probe(nominal, k, &sampling.at_rate(hi), false)?;
                return Err(SampledError::UnstableAtTop {
                    hz: hi,
                    modulus: p.modulus,
                    at: p.at,
                });
            }
            let (l, (h, ())) = bisect(lo, (hi, ()), &mut nominal_stable)?;
            (l, h)
        }
    };
    let mut set_stable = |hz: f64| -> Result<Option<Probe>, SampledError> {
        set_probes += 1;
        let p = probe(&plants, k, &sampling.at_rate(hz), true)?;
        Ok(if p.stable { Some(p) } else { None })
    };
    // The set's: upwards from the nominal rate until stable, then bisection.
    let (mut below, mut above) = (nominal_lo, nominal_hi);
    let mut destabilised = None;
    let top = loop {
        match set_stable(above)? {
            Some(p) => break p,
            None => {
                if above >= hi {
                    let p = probe(&plants, k, &sampling.at_rate(hi), false)?;
                    return Err(SampledError::UnstableAtTop {
                        hz: hi,
                        modulus: p.modulus,
                        at: p.at,
                    });
                }
                below = above;
                above = (above * 1.25).min(hi);
            }
        }
    };
    let (below, (above, top)) = if below < above {
        bisect(below, (above, top), &mut set_stable)?
    } else {
        (below, (above, top))
    };
    if below < above {
        let p = probe(&plants, k, &sampling.at_rate(below), true)?;
        destabilised = Some((p.modulus, p.at));
    }
    Ok(RateSearch {
        stable_hz: above,
        unstable_hz: (below < above).then_some(below),
        stable_worst: (top.modulus, top.at),
        destabilised,
        nominal_hz: nominal_hi,
        points,
        plants: plants.len(),
        probes: (set_probes, nominal_probes),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::string::ToString;

    fn sample_controller() -> Controller {
        let d = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        Controller {
            ac: d(2, 2, &[-0.03, 0.0, 1.0, -2.0]),
            bc: d(2, 2, &[1.0, 0.5, 0.0, 1.0]),
            cc: d(1, 2, &[-3.0, 0.7]),
            dc: d(1, 2, &[0.2, 0.0]),
        }
    }

    /// `C (s I - A)^-1 B + D` of a controller.
    fn continuous(k: &Controller, s: Complex<f64>) -> DMatrix<Complex<f64>> {
        let n = k.ac.nrows();
        let m = DMatrix::<Complex<f64>>::identity(n, n) * s - k.ac.map(|x| Complex::new(x, 0.0));
        k.cc.map(|x| Complex::new(x, 0.0))
            * m.lu().solve(&k.bc.map(|x| Complex::new(x, 0.0))).unwrap()
            + k.dc.map(|x| Complex::new(x, 0.0))
    }

    #[test]
    fn tustin_is_the_bilinear_map_and_exact_at_the_prewarp_frequency() {
        let k = sample_controller();
        let t = 0.01;
        for prewarp in [None, Some(7.0)] {
            let kd = tustin(&k, t, prewarp).unwrap();
            let alpha = match prewarp {
                None => 2.0 / t,
                Some(f) => TAU * f / libm::tan(TAU * f * t / 2.0),
            };
            for hz in [0.01, 1.0, 7.0, 30.0] {
                let z = Complex::from_polar(1.0, TAU * hz * t);
                let s = (z - 1.0) / (z + 1.0) * alpha;
                let n = kd.a.nrows();
                let m = DMatrix::<Complex<f64>>::identity(n, n) * z
                    - kd.a.map(|x| Complex::new(x, 0.0));
                let hd = kd.c.map(|x| Complex::new(x, 0.0))
                    * m.lu().solve(&kd.b.map(|x| Complex::new(x, 0.0))).unwrap()
                    + kd.d.map(|x| Complex::new(x, 0.0));
                let hc = continuous(&k, s);
                let err = (&hd - &hc).iter().map(|v| v.norm()).fold(0.0, f64::max);
                assert!(err < 1e-10, "{prewarp:?} {hz} Hz: {err:e}");
                if prewarp == Some(hz) {
                    // At the prewarp frequency, s is j w exactly.
                    let exact = continuous(&k, Complex::new(0.0, TAU * hz));
                    let err = (&hd - &exact).iter().map(|v| v.norm()).fold(0.0, f64::max);
                    assert!(err < 1e-10, "at the prewarp frequency: {err:e}");
                }
            }
        }
    }

    use core::f64::consts::TAU;

    #[test]
    fn a_lead_compensated_double_integrator_goes_unstable_when_sampled_slowly() {
        // m x'' = u (m = 1), sensors [x; x''], u = -K (s + z) / (s + p) x: the continuous
        // loop s^3 + 10 s^2 + 10 s + 10 is stable with 44 degrees of phase margin at
        // 1.25 rad/s. One sample of delay and the hold cost 1.5 T w_c of phase: stable at
        // 1 kHz, unstable at 1 Hz (107 degrees).
        let (plant, k) = lead_loop();
        let out = DMatrix::identity(1, 1);
        let at = |hz: f64| {
            let s = Sampling {
                sample_hz: hz,
                delay_samples: 1,
                actuator_hz: None,
                prewarp_hz: None,
            };
            DiscreteLoop::new(&plant, &k, &s, &out)
                .unwrap()
                .stability()
                .unwrap()
        };
        assert!(at(1000.0).stable(), "{:?}", at(1000.0));
        assert!(!at(1.0).stable(), "{:?}", at(1.0));
        // State count: plant 2, controller 1, one command in flight.
        let s = Sampling {
            sample_hz: 100.0,
            delay_samples: 1,
            actuator_hz: Some(50.0),
            prewarp_hz: None,
        };
        assert_eq!(
            DiscreteLoop::new(&plant, &k, &s, &out)
                .unwrap()
                .system
                .a
                .nrows(),
            5
        );
    }

    /// Whether every root of `sum a_i z^i` lies strictly inside the unit circle, by the
    /// Schur-Cohn recursion (no eigenvalues): `|a_0| < |a_n|`, then the same for
    /// `(a_n p(z) - a_0 z^n p(1/z)) / z`.
    fn schur_cohn_stable(mut a: Vec<f64>) -> bool {
        while a.len() > 1 {
            let n = a.len() - 1;
            if a[0].abs() >= a[n].abs() {
                return false;
            }
            let q: Vec<f64> = (0..n)
                .map(|i| a[n] * a[i + 1] - a[0] * a[n - 1 - i])
                .collect();
            let scale = q.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            a = q.iter().map(|x| x / scale).collect();
        }
        true
    }

    /// Polynomial product (coefficients lowest degree first).
    fn mul(p: &[f64], q: &[f64]) -> Vec<f64> {
        let mut out = alloc::vec![0.0; p.len() + q.len() - 1];
        for (i, x) in p.iter().enumerate() {
            for (j, y) in q.iter().enumerate() {
                out[i + j] += x * y;
            }
        }
        out
    }

    #[test]
    fn the_stable_verdict_agrees_with_the_characteristic_polynomial_by_hand() {
        // The double integrator under the lead u = -K (s + z0) / (s + p) x, ideal
        // actuators: P(z) = T^2 (z + 1) / (2 (z - 1)^2) (ZOH), C(z) = -K (a (z - 1) +
        // z0 (z + 1)) / (a (z - 1) + p (z + 1)) (Tustin, s = a (z - 1) / (z + 1)), d samples
        // of delay: 1 - z^-d C P = 0, i.e.
        // 2 z^d (z - 1)^2 (a (z - 1) + p (z + 1)) + K T^2 (z + 1) (a (z - 1) + z0 (z + 1)).
        let (plant, k) = lead_loop();
        let (kk, z0, p) = (10.0, 1.0, 10.0);
        let out = DMatrix::identity(1, 1);
        let mut seen = [false; 2];
        for delay in [0, 1, 3, MAX_DELAY] {
            for prewarp in [None, Some(0.2)] {
                for hz in crate::analysis::freq::log_grid(0.3, 300.0, 12) {
                    let s = Sampling {
                        sample_hz: hz,
                        delay_samples: delay,
                        actuator_hz: None,
                        prewarp_hz: prewarp,
                    }
                    .at_rate(hz);
                    let t = s.period();
                    let a = match s.prewarp_hz {
                        None => 2.0 / t,
                        Some(f) => TAU * f / libm::tan(TAU * f * t / 2.0),
                    };
                    let mut zd = alloc::vec![0.0; delay + 1];
                    zd[delay] = 1.0;
                    let lhs = mul(&mul(&zd, &[2.0, -4.0, 2.0]), &[p - a, a + p]);
                    let rhs = mul(&[kk * t * t, kk * t * t], &[z0 - a, a + z0]);
                    let mut poly = lhs;
                    for (i, c) in rhs.iter().enumerate() {
                        poly[i] += c;
                    }
                    let by_hand = schur_cohn_stable(poly);
                    let dl = DiscreteLoop::new(&plant, &k, &s, &out).unwrap();
                    assert_eq!(dl.system.a.nrows(), 3 + delay);
                    let st = dl.stability().unwrap();
                    assert!(st.max_modulus.is_finite() && st.abscissa.is_finite());
                    assert_eq!(
                        st.stable(),
                        by_hand,
                        "delay {delay}, prewarp {prewarp:?}, {hz} Hz: {st:?}"
                    );
                    seen[usize::from(by_hand)] = true;
                }
            }
        }
        // Both verdicts occur: the comparison could fail either way.
        assert_eq!(seen, [true, true]);
    }

    /// The lead-compensated double integrator: `m x'' = u` (m = 1), sensors `[x; x'']`,
    /// `u = -K (s + z) / (s + p) x` with `K = 10, z = 1, p = 10`.
    fn lead_loop() -> (Plant, Controller) {
        let d = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        let plant = Plant {
            a: d(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            b_w: d(2, 1, &[0.0, -1.0]),
            b_u: d(2, 1, &[0.0, 1.0]),
            c_s: d(2, 2, &[1.0, 0.0, 0.0, 0.0]),
            d_sw: d(2, 1, &[0.0, 0.0]),
            d_su: d(2, 1, &[0.0, 1.0]),
            c_a: d(1, 2, &[0.0, 0.0]),
            d_aw: d(1, 1, &[0.0]),
            d_au: d(1, 1, &[1.0]),
            sensors: alloc::vec![
                crate::analysis::noise::SensorKind::Position,
                crate::analysis::noise::SensorKind::Accelerometer
            ],
        };
        let (kk, z, p) = (10.0, 1.0, 10.0);
        let k = Controller {
            ac: d(1, 1, &[-p]),
            bc: d(1, 2, &[1.0, 0.0]),
            cc: d(1, 1, &[-kk * (z - p)]),
            dc: d(1, 2, &[-kk, 0.0]),
        };
        (plant, k)
    }

    #[test]
    fn zoh_matches_the_augmented_exponential() {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 0.0, 1.0, 0.0, //
                0.0, 0.0, 0.0, 1.0, //
                -3.0, 1.0, -0.2, 0.05, //
                1.0, -2.0, 0.05, -1e3,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.3, 1.0]);
        for t in [1e-4, 1e-3, 0.2, 3.0] {
            let (ad, bd) = zoh(&a, &b, t).unwrap();
            let mut aug = DMatrix::zeros(6, 6);
            aug.view_mut((0, 0), (4, 4)).copy_from(&(&a * t));
            aug.view_mut((0, 4), (4, 2)).copy_from(&(&b * t));
            let e = aug.exp();
            let rel_a = (e.view((0, 0), (4, 4)) - &ad).amax() / ad.amax();
            let rel_b = (e.view((0, 4), (4, 2)) - &bd).amax() / bd.amax();
            // At t = 3, ||A t|| = 3000 takes 13 squarings, each of which can double the
            // rounding of either method: 1e-11 there, 1e-12 for the short steps.
            let tol = if t > 1.0 { 1e-11 } else { 1e-12 };
            assert!(rel_a < tol && rel_b < tol, "t {t}: {rel_a:e} {rel_b:e}");
        }
        assert!(zoh(&a, &b, 0.0).is_err());
        assert!(zoh(&a, &b, f64::NAN).is_err());
    }

    /// One zero-order hold: the analysis' dynamic sizes and the firmware's fixed ones give
    /// the same bits.
    #[test]
    fn the_dynamic_and_the_fixed_size_hold_are_one_algorithm() {
        let a = nalgebra::SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, //
            -3.0, 1.0, -0.2, 0.05, //
            1.0, -2.0, 0.05, -1e3,
        ]);
        let b = nalgebra::SMatrix::<f64, 4, 2>::from_row_slice(&[
            0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.3, 1.0,
        ]);
        for t in [1e-4, 5e-4, 0.2, 3.0] {
            let (ad, bd) = crate::analysis::discrete::zoh(&a, &b, t).unwrap();
            let (dad, dbd) = zoh(
                &DMatrix::from_column_slice(4, 4, a.as_slice()),
                &DMatrix::from_column_slice(4, 2, b.as_slice()),
                t,
            )
            .unwrap();
            assert_eq!(dad.as_slice(), ad.as_slice(), "t {t}");
            assert_eq!(dbd.as_slice(), bd.as_slice(), "t {t}");
        }
    }

    #[test]
    fn bad_sampling_is_an_error_naming_the_key() {
        let s = Sampling {
            sample_hz: 0.0,
            ..Sampling::default()
        };
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("`sample_hz`")
        );
        let s = Sampling {
            prewarp_hz: Some(1500.0), // Nyquist is 1 kHz at the default 2 kHz
            ..Sampling::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("Nyquist"));
        let s = Sampling {
            actuator_hz: Some(f64::NAN),
            ..Sampling::default()
        };
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("`actuator_hz`")
        );
    }
}
