//! Residual acceleration: what the payload actually feels once the loop is closed around
//! noisy sensors and actuators, and how it compares with the ISS vibratory requirement.
//!
//! The sources, each a stationary random process independent of the others and from channel
//! to channel:
//!
//! - **accelerometer noise** on every accelerometer channel `A` (eq. 69), amplitude spectral
//!   density `ASD(f) = a0 sqrt(1 + f_c / f)` (a white floor `a0` and a 1/f part below the
//!   corner `f_c`), plus a constant **bias** (a travel item, not a spectrum: see
//!   [`Residual::bias_travel`]);
//! - **position-sensor noise** on every gap reading `dP` (eq. 74), white;
//! - **actuator force noise** on every actuator force `u` (eq. 76), white;
//! - optionally **base acceleration** `R0''` along each base axis, a power spectral density
//!   given as points (a crew or equipment disturbance spectrum).
//!
//! Sensor noise enters at the controller's input (`y_s + n`: the controller reads it, the
//! plant's outputs do not contain it), force noise at the plant's input `u`, base motion at
//! `w`. The closed loop of [`NoiseLoop`] carries all of them to the platform's inertial
//! acceleration at the centre of mass and at each accelerometer point
//! (`a_r = a_o + alpha x r`, the sites of [`crate::analysis::freq::sites`]); the output PSD of
//! axis `i` is `S_i(f) = sum_j |G_ij(j 2 pi f)|^2 S_j(f)`, summed per source. Band RMS values
//! are over the base-10 one-third-octave bands (centres `10^(n/10)` Hz, edges
//! `centre 10^(+-1/20)`), per axis, and are judged against [`Requirement::iss`].
//!
//! The default figures ([`NoiseModel::default`]) are **assumptions**, not data: the TM
//! states that its simulations include no accelerometer bias or noise (section 5), so it
//! gives none. Each default says where its order of magnitude comes from.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use nalgebra::{Complex, DMatrix};

use crate::analysis::control::Controller;
use crate::analysis::eigen::{EigenError, eigenvalues};
use crate::analysis::freq::{Hessenberg, Site, refined_grid, resonances, site_map, sites};
use crate::analysis::robust::travel::{MICRO_G, TravelError, bias_travel};
use crate::config::Config;
use crate::matrices::Matrices;

/// Why a noise analysis cannot be done: every message names the offending input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NoiseError {
    /// A scalar of the noise model is negative or not finite.
    #[error("noise: `{key}` must be finite and non-negative, got {value}")]
    Value {
        /// The field (the spec key it would come from).
        key: &'static str,
        /// The value given.
        value: f64,
    },
    /// A table of points (a PSD or the requirement) is malformed.
    #[error("noise: `{key}` point {index}: {why}")]
    Points {
        /// The table.
        key: &'static str,
        /// The 1-based index of the offending point (0: the table as a whole).
        index: usize,
        /// What is wrong.
        why: String,
    },
    /// The band range is empty or not positive.
    #[error("noise: the band range {lo} - {hi} Hz holds no one-third-octave band centre")]
    Bands {
        /// Lower frequency (Hz).
        lo: f64,
        /// Upper frequency (Hz).
        hi: f64,
    },
    /// The band range holds more bands than [`MAX_BANDS`] (its PSD grid would not end, or
    /// its edges would overflow).
    #[error(
        "noise: the band range {lo} - {hi} Hz holds {count} one-third-octave bands, more than {MAX_BANDS}"
    )]
    TooManyBands {
        /// Lower frequency (Hz).
        lo: f64,
        /// Upper frequency (Hz).
        hi: f64,
        /// How many band centres it holds.
        count: usize,
    },
    /// The controller's feedthrough and the sensors' feedthrough from the actuators form an
    /// algebraic loop `(I - Dc D_2s)` that cannot be solved.
    #[error(
        "the controller's feedthrough Dc and the sensors' feedthrough D_2s form a singular algebraic loop"
    )]
    AlgebraicLoop,
    /// The matrices do not fit together.
    #[error("noise: {0}")]
    Shape(String),
    /// The closed loop is not stable ([`crate::analysis::stability`]'s rule): its response
    /// to stationary noise is unbounded.
    #[error(
        "the closed loop is {} (largest real part {:.3e} 1/s): the residual acceleration is unbounded",
        .0.words(),
        .0.abscissa()
    )]
    NotStable(crate::analysis::stability::Stability),
    /// The closed loop has a pole on the imaginary axis at this frequency.
    #[error("the closed loop has a pole on the imaginary axis at {0} Hz")]
    Pole(f64),
    /// The closed loop's eigenvalues could not be computed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
    /// The bias travel could not be computed.
    #[error(transparent)]
    Travel(#[from] TravelError),
}

/// Log-log interpolation of `points` (strictly increasing positive frequencies) at `hz`;
/// linear in `f` across a zero value; `None` outside the points' range.
fn interpolate(points: &[(f64, f64)], hz: f64) -> Option<f64> {
    let (first, last) = (points.first()?, points.last()?);
    if !(hz >= first.0 * (1.0 - 1e-12) && hz <= last.0 * (1.0 + 1e-12)) {
        return None;
    }
    let i = points
        .partition_point(|p| p.0 <= hz)
        .clamp(1, points.len() - 1);
    let ((f0, s0), (f1, s1)) = (points[i - 1], points[i]);
    let hz = hz.clamp(f0, f1);
    if f1 == f0 {
        return Some(s0);
    }
    if s0 > 0.0 && s1 > 0.0 {
        let t = libm::log(hz / f0) / libm::log(f1 / f0);
        Some(libm::exp(libm::log(s0) + t * libm::log(s1 / s0)))
    } else {
        Some(s0 + (s1 - s0) * (hz - f0) / (f1 - f0))
    }
}

/// Checks a table of `(Hz, value)` points: at least two, frequencies positive, finite and
/// strictly increasing, values finite and non-negative (positive with `positive`).
fn check_points(
    key: &'static str,
    points: &[(f64, f64)],
    positive: bool,
) -> Result<(), NoiseError> {
    if points.len() < 2 {
        return Err(NoiseError::Points {
            key,
            index: 0,
            why: format!("needs at least two points, has {}", points.len()),
        });
    }
    for (i, &(f, v)) in points.iter().enumerate() {
        let why = if !(f.is_finite() && f > 0.0) {
            Some(format!("frequency {f} Hz is not positive and finite"))
        } else if i > 0 && f <= points[i - 1].0 {
            Some(format!(
                "frequency {f} Hz does not exceed the previous point's {} Hz",
                points[i - 1].0
            ))
        } else if !(v.is_finite() && v >= 0.0) {
            Some(format!("value {v} is not finite and non-negative"))
        } else if positive && v == 0.0 {
            Some(String::from(
                "a limit of 0 can only be exceeded (margin -inf dB)",
            ))
        } else {
            None
        };
        if let Some(why) = why {
            return Err(NoiseError::Points {
                key,
                index: i + 1,
                why,
            });
        }
    }
    Ok(())
}

/// A power spectral density given as points `(Hz, (m/s^2)^2/Hz)`, interpolated log-log
/// between them (linearly across a zero) and zero outside their range: an environment is
/// what is declared, nothing is extrapolated.
#[derive(Clone, Debug, PartialEq)]
pub struct Psd {
    points: Vec<(f64, f64)>,
}

impl Psd {
    /// A PSD from points: at least two, frequencies strictly increasing.
    pub fn new(points: Vec<(f64, f64)>) -> Result<Psd, NoiseError> {
        check_points("base_psd", &points, false)?;
        Ok(Psd { points })
    }

    /// The points.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// The PSD at `hz` ((m/s^2)^2/Hz); zero outside the points' range.
    pub fn at(&self, hz: f64) -> f64 {
        interpolate(&self.points, hz).unwrap_or(0.0)
    }
}

/// The ISS vibratory requirement, or another band-RMS limit: one-third-octave band RMS
/// acceleration (m/s^2) against the band's centre frequency (Hz), log-log interpolated and
/// undefined (no requirement) outside the points' range.
#[derive(Clone, Debug, PartialEq)]
pub struct Requirement {
    points: Vec<(f64, f64)>,
}

impl Requirement {
    /// The ISS vibratory requirement as commonly published (the microgravity allocation for
    /// payloads): one-third-octave band RMS of at most 1.6 micro-g from 0.01 to 0.1 Hz and
    /// `f x 16` micro-g from 0.1 to 100 Hz.
    pub fn iss() -> Requirement {
        Requirement {
            points: alloc::vec![
                (0.01, 1.6 * MICRO_G),
                (0.1, 1.6 * MICRO_G),
                (100.0, 1600.0 * MICRO_G),
            ],
        }
    }

    /// A requirement from points `(centre Hz, band RMS m/s^2)`, the limits positive.
    pub fn new(points: Vec<(f64, f64)>) -> Result<Requirement, NoiseError> {
        check_points("requirement", &points, true)?;
        Ok(Requirement { points })
    }

    /// The points.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// The allowed band RMS (m/s^2) of the band centred at `hz`; `None` where the
    /// requirement says nothing.
    pub fn at(&self, hz: f64) -> Option<f64> {
        interpolate(&self.points, hz)
    }
}

/// The default accelerometer white floor `a0`: 2 micro-g/sqrt(Hz), **assumed**. Order of
/// magnitude of a QA-3000-class quartz-flexure accelerometer (the class flown in ISS
/// microgravity instruments), whose intrinsic noise is quoted of the order of 7 micro-g RMS
/// from 0 to 10 Hz; with [`DEFAULT_ACCELEROMETER_CORNER_HZ`], 0.01-10 Hz integrates to
/// 6.5 micro-g RMS.
pub const DEFAULT_ACCELEROMETER_ASD: f64 = 2.0 * MICRO_G;
/// The default 1/f corner of the accelerometer noise: 0.1 Hz, **assumed** (no figure in the
/// TM; a typical flicker corner of servo accelerometers and their electronics).
pub const DEFAULT_ACCELEROMETER_CORNER_HZ: f64 = 0.1;
/// The default residual accelerometer bias: 1 micro-g, **assumed**, the figure of the
/// design's travel budget ([`crate::analysis::robust::travel`]); a raw QA-3000-class bias is
/// tens of micro-g and must be calibrated out to this level.
pub const DEFAULT_ACCELEROMETER_BIAS: f64 = MICRO_G;
/// The default position-sensor noise: 0.1 micrometre/sqrt(Hz), **assumed**, conservative
/// for eddy-current or optical gap sensors over a few millimetres of range.
pub const DEFAULT_POSITION_ASD: f64 = 1e-7;
/// The default actuator force noise: 1e-5 N/sqrt(Hz), **assumed**: a voice-coil (Lorentz)
/// actuator of about 10 N/A on a current amplifier with about 1 microampere/sqrt(Hz) of
/// current noise (the order of a 16-bit DAC's quantisation on a 1 A range at 1 kHz).
pub const DEFAULT_FORCE_ASD: f64 = 1e-5;

/// The noise model: sensor and actuator noise, and the optional base environment.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseModel {
    /// `a0` ((m/s^2)/sqrt(Hz)): the accelerometers' white floor, every channel.
    pub accelerometer_asd: f64,
    /// `f_c` (Hz): the accelerometers' 1/f corner, `ASD(f) = a0 sqrt(1 + f_c / f)`; 0 for
    /// white noise.
    pub accelerometer_corner_hz: f64,
    /// The accelerometers' constant bias (m/s^2), every channel: a travel item.
    pub accelerometer_bias: f64,
    /// The position sensors' white noise (m/sqrt(Hz)), every channel.
    pub position_asd: f64,
    /// The actuators' white force noise (N/sqrt(Hz)), every actuator.
    pub force_asd: f64,
    /// The base acceleration PSD along each base axis ((m/s^2)^2/Hz), axes independent;
    /// `None`: no base environment, the noise floor alone.
    pub base: Option<Psd>,
}

impl Default for NoiseModel {
    /// The assumed figures of the `DEFAULT_*` constants, and no base environment.
    fn default() -> Self {
        NoiseModel {
            accelerometer_asd: DEFAULT_ACCELEROMETER_ASD,
            accelerometer_corner_hz: DEFAULT_ACCELEROMETER_CORNER_HZ,
            accelerometer_bias: DEFAULT_ACCELEROMETER_BIAS,
            position_asd: DEFAULT_POSITION_ASD,
            force_asd: DEFAULT_FORCE_ASD,
            base: None,
        }
    }
}

impl NoiseModel {
    /// Checks every scalar (finite, non-negative).
    pub fn validate(&self) -> Result<(), NoiseError> {
        for (key, value) in [
            ("accelerometer_asd", self.accelerometer_asd),
            ("accelerometer_corner_hz", self.accelerometer_corner_hz),
            ("accelerometer_bias", self.accelerometer_bias),
            ("position_asd", self.position_asd),
            ("force_asd", self.force_asd),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(NoiseError::Value { key, value });
            }
        }
        Ok(())
    }

    /// The accelerometer noise PSD ((m/s^2)^2/Hz) at `hz > 0`: `a0^2 (1 + f_c / f)`.
    pub fn accelerometer_psd(&self, hz: f64) -> f64 {
        let a0 = self.accelerometer_asd;
        a0 * a0 * (1.0 + self.accelerometer_corner_hz / hz)
    }

    /// The input PSD of one source's channel at `hz`.
    fn psd(&self, input: Input, hz: f64) -> f64 {
        match input {
            Input::Base(_) => self.base.as_ref().map_or(0.0, |p| p.at(hz)),
            Input::Sensor(_, SensorKind::Position) => self.position_asd * self.position_asd,
            Input::Sensor(_, SensorKind::Accelerometer) => self.accelerometer_psd(hz),
            Input::Force(_) => self.force_asd * self.force_asd,
        }
    }

    /// The model in words, each figure marked `assumed` where it is the default.
    pub fn describe(&self) -> Vec<String> {
        let d = NoiseModel::default();
        let tag = |same: bool| if same { " (assumed default)" } else { "" };
        let mut out = alloc::vec![
            format!(
                "accelerometer noise {:.3} micro-g/sqrt(Hz) with a 1/f corner at {} Hz{}",
                self.accelerometer_asd / MICRO_G,
                self.accelerometer_corner_hz,
                tag(self.accelerometer_asd == d.accelerometer_asd
                    && self.accelerometer_corner_hz == d.accelerometer_corner_hz)
            ),
            format!(
                "accelerometer bias {:.3} micro-g{}",
                self.accelerometer_bias / MICRO_G,
                tag(self.accelerometer_bias == d.accelerometer_bias)
            ),
            format!(
                "position-sensor noise {:.3e} m/sqrt(Hz){}",
                self.position_asd,
                tag(self.position_asd == d.position_asd)
            ),
            format!(
                "actuator force noise {:.3e} N/sqrt(Hz){}",
                self.force_asd,
                tag(self.force_asd == d.force_asd)
            ),
        ];
        out.push(match &self.base {
            None => String::from("no base acceleration environment"),
            Some(p) => format!(
                "base acceleration PSD of {} points, {} - {} Hz",
                p.points.len(),
                p.points[0].0,
                p.points[p.points.len() - 1].0
            ),
        });
        out
    }
}

/// The kind of a sensor channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorKind {
    /// A position-sensor (gap) reading, m.
    Position,
    /// An accelerometer reading, m/s^2.
    Accelerometer,
}

/// The noise sources, in the order of [`Source::ALL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Accelerometer noise.
    Accelerometer,
    /// Position-sensor noise.
    Position,
    /// Actuator force noise.
    Force,
    /// Base acceleration.
    Base,
}

impl Source {
    /// Every source.
    pub const ALL: [Source; 4] = [
        Source::Accelerometer,
        Source::Position,
        Source::Force,
        Source::Base,
    ];

    /// Its index in [`Source::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Source::Accelerometer => "accelerometer noise",
            Source::Position => "position-sensor noise",
            Source::Force => "actuator force noise",
            Source::Base => "base acceleration",
        }
    }
}

/// One input channel of a [`NoiseLoop`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// Base acceleration along base axis `i`.
    Base(usize),
    /// Noise on sensor channel `i` (a row of `y_s`).
    Sensor(usize, SensorKind),
    /// Force noise on actuator `i`.
    Force(usize),
}

impl Input {
    /// The source it belongs to.
    pub fn source(self) -> Source {
        match self {
            Input::Base(_) => Source::Base,
            Input::Sensor(_, SensorKind::Position) => Source::Position,
            Input::Sensor(_, SensorKind::Accelerometer) => Source::Accelerometer,
            Input::Force(_) => Source::Force,
        }
    }
}

/// A plant in the form the loops of this module and of [`crate::analysis::sampled`] are
/// closed around: `x' = A x + B_w w + B_u u`, sensors `y_s = C_s x + D_sw w + D_su u`, and
/// the platform's inertial accelerations `a = C_a x + D_aw w + D_au u`, `w` the base
/// acceleration.
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // the matrices of the form above
pub struct Plant {
    pub a: DMatrix<f64>,
    pub b_w: DMatrix<f64>,
    pub b_u: DMatrix<f64>,
    pub c_s: DMatrix<f64>,
    pub d_sw: DMatrix<f64>,
    pub d_su: DMatrix<f64>,
    pub c_a: DMatrix<f64>,
    pub d_aw: DMatrix<f64>,
    pub d_au: DMatrix<f64>,
    /// The kind of each sensor row.
    pub sensors: Vec<SensorKind>,
}

impl Plant {
    /// The model's plant (eq. 76 with the sensors of eqs. 69 and 74): `w = R0''` (the first
    /// three columns of B_1p; the direct force f_d is not a noise source), the sensors
    /// `y_s = [dP; A]` (2N position sensors, then 2N accelerometers), and the inertial
    /// acceleration `[X'' + [R0''; 0]]` (the translational acceleration of the platform
    /// origin, then the angular acceleration), `X''` the lower half of the state equation.
    pub fn from_matrices(m: &Matrices) -> Plant {
        let two_n = m.b2.ncols();
        let mut d_aw = m.b1.view((6, 0), (6, 3)).into_owned();
        for i in 0..3 {
            d_aw[(i, i)] += 1.0;
        }
        let mut sensors = alloc::vec![SensorKind::Position; two_n];
        sensors.extend(core::iter::repeat_n(SensorKind::Accelerometer, two_n));
        Plant {
            a: m.a.clone(),
            b_w: m.b1.columns(0, 3).into_owned(),
            b_u: m.b2.clone(),
            c_s: m.c_sensor.clone(),
            d_sw: m.d1_sensor.columns(0, 3).into_owned(),
            d_su: m.d2_sensor.clone(),
            c_a: m.a.rows(6, 6).into_owned(),
            d_aw,
            d_au: m.b2.rows(6, 6).into_owned(),
            sensors,
        }
    }

    /// Checks that the matrices fit together and with the sensor kinds.
    pub fn check(&self) -> Result<(), NoiseError> {
        let (n, nw, nu, ns, na) = (
            self.a.nrows(),
            self.b_w.ncols(),
            self.b_u.ncols(),
            self.c_s.nrows(),
            self.c_a.nrows(),
        );
        let shapes = [
            ("A", self.a.shape(), (n, n)),
            ("B_w", self.b_w.shape(), (n, nw)),
            ("B_u", self.b_u.shape(), (n, nu)),
            ("C_s", self.c_s.shape(), (ns, n)),
            ("D_sw", self.d_sw.shape(), (ns, nw)),
            ("D_su", self.d_su.shape(), (ns, nu)),
            ("C_a", self.c_a.shape(), (na, n)),
            ("D_aw", self.d_aw.shape(), (na, nw)),
            ("D_au", self.d_au.shape(), (na, nu)),
        ];
        for (name, got, want) in shapes {
            if got != want {
                return Err(NoiseError::Shape(format!(
                    "the plant's {name} is {}x{}, expected {}x{}",
                    got.0, got.1, want.0, want.1
                )));
            }
        }
        if self.sensors.len() != ns {
            return Err(NoiseError::Shape(format!(
                "{} sensor kinds for {ns} sensor rows",
                self.sensors.len()
            )));
        }
        Ok(())
    }
}

/// The control law `u = K_x [x; x_c] + K_e e` of a plant and a controller whose input is
/// `y_s + n`, with `e = [w; n; n_u]` and `u` including the force noise `n_u`: the solution
/// of the algebraic loop `u = Cc x_c + Dc (C_s x + D_sw w + D_su u + n) + n_u`.
pub(crate) fn control_law(
    p: &Plant,
    k: &Controller,
) -> Result<(DMatrix<f64>, DMatrix<f64>), NoiseError> {
    p.check()?;
    let (n, nw, nu, ns, nc) = (
        p.a.nrows(),
        p.b_w.ncols(),
        p.b_u.ncols(),
        p.c_s.nrows(),
        k.ac.nrows(),
    );
    let ok = k.ac.shape() == (nc, nc)
        && k.bc.shape() == (nc, ns)
        && k.cc.shape() == (nu, nc)
        && k.dc.shape() == (nu, ns);
    if !ok {
        return Err(NoiseError::Shape(format!(
            "the controller (Ac {:?}, Bc {:?}, Cc {:?}, Dc {:?}) does not fit {ns} sensors and {nu} actuators",
            k.ac.shape(),
            k.bc.shape(),
            k.cc.shape(),
            k.dc.shape()
        )));
    }
    let loop_matrix = DMatrix::<f64>::identity(nu, nu) - &k.dc * &p.d_su;
    let l = loop_matrix
        .try_inverse()
        .filter(|l| l.iter().all(|x| x.is_finite()))
        .ok_or(NoiseError::AlgebraicLoop)?;
    let mut kx = DMatrix::zeros(nu, n + nc);
    kx.view_mut((0, 0), (nu, n)).copy_from(&(&k.dc * &p.c_s));
    kx.view_mut((0, n), (nu, nc)).copy_from(&k.cc);
    let mut ke = DMatrix::zeros(nu, nw + ns + nu);
    ke.view_mut((0, 0), (nu, nw)).copy_from(&(&k.dc * &p.d_sw));
    ke.view_mut((0, nw), (nu, ns)).copy_from(&k.dc);
    ke.view_mut((0, nw + ns), (nu, nu)).fill_with_identity();
    Ok((&l * kx, &l * ke))
}

/// The closed loop of a plant and a controller with every noise source as an input:
/// state `[x; x_c]`, input `e = [w; n; n_u]` (base acceleration, sensor noise at the
/// controller input, force noise at the actuators), output `T a` (the inertial
/// accelerations mapped to the points of interest by `T`).
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseLoop {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix (columns: [`NoiseLoop::inputs`]).
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feedthrough.
    pub d: DMatrix<f64>,
    /// What each input column is.
    pub inputs: Vec<Input>,
    system: Hessenberg,
}

impl NoiseLoop {
    /// Closes `k` around `p`; `outputs` (q x p's acceleration rows) maps the plant's inertial
    /// accelerations to the outputs.
    ///
    /// With `u = K_x [x; x_c] + K_e e` (the solution of the algebraic loop, `control_law`):
    /// `x' = A x + B_w w + B_u u`, `x_c' = Ac x_c + Bc (C_s x + D_sw w + D_su u + n)`,
    /// `a = C_a x + D_aw w + D_au u`.
    pub fn new(p: &Plant, k: &Controller, outputs: &DMatrix<f64>) -> Result<NoiseLoop, NoiseError> {
        let (kx, ke) = control_law(p, k)?;
        let (n, nw, nu, ns, nc) = (
            p.a.nrows(),
            p.b_w.ncols(),
            p.b_u.ncols(),
            p.c_s.nrows(),
            k.ac.nrows(),
        );
        if outputs.ncols() != p.c_a.nrows() {
            return Err(NoiseError::Shape(format!(
                "the output map has {} columns for {} plant accelerations",
                outputs.ncols(),
                p.c_a.nrows()
            )));
        }
        let ne = nw + ns + nu;
        // The plant's inputs as functions of [x; x_c] and e.
        let mut ex = DMatrix::zeros(n, n + nc); // x itself
        ex.view_mut((0, 0), (n, n)).fill_with_identity();
        let mut wx = DMatrix::zeros(nw, ne); // w from e
        wx.view_mut((0, 0), (nw, nw)).fill_with_identity();
        let mut nx = DMatrix::zeros(ns, ne); // n from e
        nx.view_mut((0, nw), (ns, ns)).fill_with_identity();
        // Sensors without noise: y = C_s x + D_sw w + D_su u.
        let y_x = &p.c_s * &ex + &p.d_su * &kx;
        let y_e = &p.d_sw * &wx + &p.d_su * &ke;
        let mut a = DMatrix::zeros(n + nc, n + nc);
        a.view_mut((0, 0), (n, n + nc))
            .copy_from(&(&p.a * &ex + &p.b_u * &kx));
        let mut lower = &k.bc * &y_x;
        {
            let mut ac = lower.view_mut((0, n), (nc, nc));
            ac += &k.ac;
        }
        a.view_mut((n, 0), (nc, n + nc)).copy_from(&lower);
        let mut b = DMatrix::zeros(n + nc, ne);
        b.view_mut((0, 0), (n, ne))
            .copy_from(&(&p.b_w * &wx + &p.b_u * &ke));
        b.view_mut((n, 0), (nc, ne))
            .copy_from(&(&k.bc * (y_e + nx)));
        let c = outputs * (&p.c_a * &ex + &p.d_au * &kx);
        let d = outputs * (&p.d_aw * &wx + &p.d_au * &ke);
        let mut inputs: Vec<Input> = (0..nw).map(Input::Base).collect();
        inputs.extend(
            p.sensors
                .iter()
                .enumerate()
                .map(|(i, s)| Input::Sensor(i, *s)),
        );
        inputs.extend((0..nu).map(Input::Force));
        if !(a.iter().chain(b.iter()).chain(c.iter()).chain(d.iter())).all(|x| x.is_finite()) {
            return Err(NoiseError::Shape(String::from(
                "the closed loop has non-finite entries",
            )));
        }
        let system = Hessenberg::new(&a, &b, &c, &d);
        Ok(NoiseLoop {
            a,
            b,
            c,
            d,
            inputs,
            system,
        })
    }

    /// The response `G(j 2 pi f)` from every input to every output; `None` at a pole.
    pub fn response(&self, hz: f64) -> Option<DMatrix<Complex<f64>>> {
        self.system.at(hz)
    }

    /// The output PSD at `hz` per source: row `i` output, column [`Source::index`];
    /// `S_i = sum_j |G_ij|^2 S_j(f)` over the source's input channels `j` (independent).
    pub fn psd(&self, hz: f64, noise: &NoiseModel) -> Result<DMatrix<f64>, NoiseError> {
        let g = self.response(hz).ok_or(NoiseError::Pole(hz))?;
        let input_psd: Vec<f64> = self.inputs.iter().map(|i| noise.psd(*i, hz)).collect();
        let mut out = DMatrix::zeros(g.nrows(), Source::ALL.len());
        for (j, input) in self.inputs.iter().enumerate() {
            let s = input_psd[j];
            if s == 0.0 {
                continue;
            }
            let col = input.source().index();
            for i in 0..g.nrows() {
                out[(i, col)] += g[(i, j)].norm_sqr() * s;
            }
        }
        Ok(out)
    }
}

/// A one-third-octave band (base 10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// The centre frequency `10^(n/10)` (Hz).
    pub centre_hz: f64,
    /// The lower edge `centre 10^(-1/20)` (Hz).
    pub lo_hz: f64,
    /// The upper edge `centre 10^(1/20)` (Hz).
    pub hi_hz: f64,
}

/// The one-third-octave bands whose centres lie in `[lo, hi]` Hz (base-10 series, the
/// centres `10^(n/10)`: 0.01, 0.0126, 0.0158, ..., 100).
pub fn third_octave_bands(lo: f64, hi: f64) -> Vec<Band> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo) {
        return Vec::new();
    }
    let first = libm::ceil(10.0 * libm::log10(lo) - 1e-9) as i64;
    let last = libm::floor(10.0 * libm::log10(hi) + 1e-9) as i64;
    let edge = libm::pow(10.0, 0.05);
    (first..=last)
        .map(|n| {
            let centre = libm::pow(10.0, n as f64 / 10.0);
            Band {
                centre_hz: centre,
                lo_hz: centre / edge,
                hi_hz: centre * edge,
            }
        })
        .collect()
}

/// `integral_lo^hi S(f) df` of a PSD sampled on an increasing grid, each interval
/// interpolated as a power law between its samples (exact for `S ~ f^alpha`, so for white
/// and 1/f noise; linear across a zero); the part of `[lo, hi]` outside the grid counts
/// zero.
pub fn integrate(grid: &[f64], psd: &[f64], lo: f64, hi: f64) -> f64 {
    let mut total = 0.0;
    for (f, s) in grid.windows(2).zip(psd.windows(2)) {
        let (f0, f1, s0, s1) = (f[0], f[1], s[0], s[1]);
        let (a, b) = (f0.max(lo), f1.min(hi));
        if b <= a || f1 <= f0 {
            continue;
        }
        if s0 > 0.0 && s1 > 0.0 {
            let alpha = libm::log(s1 / s0) / libm::log(f1 / f0);
            let sa = s0 * libm::pow(a / f0, alpha);
            // integral_a^b sa (f / a)^alpha df
            let r = b / a;
            let e = alpha + 1.0;
            total += if e.abs() < 1e-9 {
                sa * a * libm::log(r)
            } else {
                sa * a * (libm::pow(r, e) - 1.0) / e
            };
        } else {
            let at = |x: f64| s0 + (s1 - s0) * (x - f0) / (f1 - f0);
            total += 0.5 * (at(a) + at(b)) * (b - a);
        }
    }
    total
}

/// The band RMS (square root of the PSD's integral over the band) of a sampled PSD.
pub fn band_rms(grid: &[f64], psd: &[f64], band: &Band) -> f64 {
    libm::sqrt(integrate(grid, psd, band.lo_hz, band.hi_hz).max(0.0))
}

/// Points per one-third-octave band of the PSD grid (160 per decade), before the points
/// added around each lightly damped closed-loop mode.
pub const POINTS_PER_BAND: usize = 16;

/// The default band range (Hz): the requirement's 0.01-100 Hz.
pub const BAND_RANGE: [f64; 2] = [0.01, 100.0];

/// The most one-third-octave bands a residual is computed over: 12 decades (the default
/// [`BAND_RANGE`] has 41).
pub const MAX_BANDS: usize = 121;

/// The residual acceleration at one site.
#[derive(Clone, Debug, PartialEq)]
pub struct SiteResidual {
    /// The site.
    pub site: Site,
    /// PSD ((m/s^2)^2/Hz) on [`Residual::grid`]: `[source][axis][frequency]`, axes the
    /// platform's x, y, z.
    pub psd: [[Vec<f64>; 3]; 4],
    /// Band RMS (m/s^2) per [`Residual::bands`]: `[source][axis][band]`.
    pub band_rms: [[Vec<f64>; 3]; 4],
}

impl SiteResidual {
    /// The total PSD of an axis (the sources are independent: their PSDs add).
    pub fn total_psd(&self, axis: usize) -> Vec<f64> {
        (0..self.psd[0][axis].len())
            .map(|i| self.psd.iter().map(|s| s[axis][i]).sum())
            .collect()
    }

    /// The total band RMS of an axis: the root of the sum of the sources' mean squares.
    pub fn total_band_rms(&self, axis: usize) -> Vec<f64> {
        (0..self.band_rms[0][axis].len())
            .map(|b| libm::sqrt(self.band_rms.iter().map(|s| s[axis][b] * s[axis][b]).sum()))
            .collect()
    }
}

/// The verdict against the requirement: the worst band of any site and axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// Whether every band of every site and axis is within the requirement.
    pub meets: bool,
    /// The smallest margin `20 log10(limit / rms)` (dB; negative: exceeded; `+inf` when every
    /// band with a requirement has zero RMS, as with every noise figure 0).
    pub margin_db: f64,
    /// The worst band.
    pub band: Band,
    /// The index of the worst site in [`Residual::sites`].
    pub site: usize,
    /// The worst axis (0 x, 1 y, 2 z).
    pub axis: usize,
    /// The total band RMS there (m/s^2).
    pub rms: f64,
    /// The requirement there (m/s^2).
    pub limit: f64,
    /// The source with the largest mean square there.
    pub dominant: Source,
    /// Its share of the band's mean square (0-1).
    pub dominant_share: f64,
}

/// The residual acceleration of one closed loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Residual {
    /// The frequencies of the PSDs (Hz).
    pub grid: Vec<f64>,
    /// The one-third-octave bands.
    pub bands: Vec<Band>,
    /// The requirement per band (m/s^2), `None` where it says nothing.
    pub limits: Vec<Option<f64>>,
    /// The centre of mass and each accelerometer point.
    pub sites: Vec<SiteResidual>,
    /// The peak travel at the position sensors (m) that the accelerometer bias causes, worst
    /// axis ([`bias_travel`], linear in the bias).
    pub bias_travel: f64,
}

impl Residual {
    /// The worst band against the requirement; `None` when no band has a requirement.
    pub fn verdict(&self) -> Option<Verdict> {
        let mut worst: Option<Verdict> = None;
        for (s, site) in self.sites.iter().enumerate() {
            for axis in 0..3 {
                let total = site.total_band_rms(axis);
                for (b, band) in self.bands.iter().enumerate() {
                    let Some(limit) = self.limits[b] else {
                        continue;
                    };
                    let rms = total[b];
                    let margin_db = if rms > 0.0 {
                        20.0 * libm::log10(limit / rms)
                    } else {
                        f64::INFINITY
                    };
                    if worst.is_none_or(|w| margin_db < w.margin_db) {
                        let (dominant, ms) = Source::ALL
                            .iter()
                            .map(|src| {
                                let r = site.band_rms[src.index()][axis][b];
                                (*src, r * r)
                            })
                            .fold(
                                (Source::Accelerometer, -1.0),
                                |a, x| {
                                    if x.1 > a.1 { x } else { a }
                                },
                            );
                        worst = Some(Verdict {
                            meets: false,
                            margin_db,
                            band: *band,
                            site: s,
                            axis,
                            rms,
                            limit,
                            dominant,
                            dominant_share: if rms > 0.0 { ms / (rms * rms) } else { 0.0 },
                        });
                    }
                }
            }
        }
        worst.map(|w| Verdict {
            meets: w.margin_db >= 0.0,
            ..w
        })
    }
}

/// The residual acceleration of the loop `k` closed around the model `m` of `config`, at
/// the centre of mass and each accelerometer point, over the one-third-octave bands with
/// centres in `band_range` (Hz; [`BAND_RANGE`] by default), against `requirement`.
pub fn residual(
    config: &Config,
    m: &Matrices,
    k: &Controller,
    noise: &NoiseModel,
    requirement: &Requirement,
    band_range: [f64; 2],
) -> Result<Residual, NoiseError> {
    noise.validate()?;
    let bands = third_octave_bands(band_range[0], band_range[1]);
    let [lo, hi] = band_range;
    let (Some(first), Some(last)) = (bands.first(), bands.last()) else {
        return Err(NoiseError::Bands { lo, hi });
    };
    if bands.len() > MAX_BANDS || !last.hi_hz.is_finite() {
        return Err(NoiseError::TooManyBands {
            lo,
            hi,
            count: bands.len(),
        });
    }
    let site_list = sites(config);
    let nl = NoiseLoop::new(&Plant::from_matrices(m), k, &site_map(&site_list))?;
    let eig = eigenvalues(&nl.a)?;
    let stability = crate::analysis::stability::Stability::of(&eig);
    if !stability.is_stable() {
        return Err(NoiseError::NotStable(stability));
    }
    let grid = refined_grid(
        first.lo_hz,
        last.hi_hz,
        10 * POINTS_PER_BAND,
        &resonances(&eig),
    );
    let mut out: Vec<SiteResidual> = site_list
        .into_iter()
        .map(|site| SiteResidual {
            site,
            psd: core::array::from_fn(|_| core::array::from_fn(|_| Vec::with_capacity(grid.len()))),
            band_rms: core::array::from_fn(|_| core::array::from_fn(|_| Vec::new())),
        })
        .collect();
    for &hz in &grid {
        let p = nl.psd(hz, noise)?;
        for (s, site) in out.iter_mut().enumerate() {
            for (src, per_axis) in site.psd.iter_mut().enumerate() {
                for (axis, curve) in per_axis.iter_mut().enumerate() {
                    curve.push(p[(3 * s + axis, src)]);
                }
            }
        }
    }
    for site in &mut out {
        for (src, per_axis) in site.band_rms.iter_mut().enumerate() {
            for (axis, rms) in per_axis.iter_mut().enumerate() {
                *rms = bands
                    .iter()
                    .map(|b| band_rms(&grid, &site.psd[src][axis], b))
                    .collect();
            }
        }
    }
    let travel = bias_travel(m, k)?;
    Ok(Residual {
        limits: bands.iter().map(|b| requirement.at(b.centre_hz)).collect(),
        grid,
        bands,
        sites: out,
        bias_travel: travel.peak * noise.accelerometer_bias / MICRO_G,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::string::ToString;

    /// A single-DOF isolator with a closed form: mass `m` on an umbilical spring `k`,
    /// relative position `x`, inertial acceleration `a = x'' + w`, an accelerometer reading
    /// `a` and a gap sensor reading `x`, and a sky-hook loop on the accelerometer:
    /// `v' = (a + n) - w_l v`, `u = -m c v`.
    fn one_dof(m: f64, k: f64, c: f64, wl: f64) -> (Plant, Controller) {
        let d = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        let plant = Plant {
            a: d(2, 2, &[0.0, 1.0, -k / m, 0.0]),
            b_w: d(2, 1, &[0.0, -1.0]),
            b_u: d(2, 1, &[0.0, 1.0 / m]),
            c_s: d(2, 2, &[1.0, 0.0, -k / m, 0.0]),
            d_sw: d(2, 1, &[0.0, 0.0]),
            d_su: d(2, 1, &[0.0, 1.0 / m]),
            c_a: d(1, 2, &[-k / m, 0.0]),
            d_aw: d(1, 1, &[0.0]),
            d_au: d(1, 1, &[1.0 / m]),
            sensors: alloc::vec![SensorKind::Position, SensorKind::Accelerometer],
        };
        let ctrl = Controller {
            ac: d(1, 1, &[-wl]),
            bc: d(1, 2, &[0.0, 1.0]),
            cc: d(1, 1, &[-m * c]),
            dc: d(1, 2, &[0.0, 0.0]),
        };
        (plant, ctrl)
    }

    #[test]
    fn one_dof_psd_matches_the_hand_computation() {
        let (m, k, c, wl) = (25.0, 20.0, core::f64::consts::TAU * 2.0, 0.03);
        let (plant, ctrl) = one_dof(m, k, c, wl);
        let nl = NoiseLoop::new(&plant, &ctrl, &DMatrix::identity(1, 1)).unwrap();
        let base = Psd::new(alloc::vec![(0.01, 1e-10), (100.0, 1e-10)]).unwrap();
        let noise = NoiseModel {
            base: Some(base),
            ..NoiseModel::default()
        };
        for hz in [0.013, 0.2, 1.7, 9.0] {
            let s = Complex::new(0.0, core::f64::consts::TAU * hz);
            // By hand: m x'' = -k x + u + n_u, u = -m c (a + n) / (s + w_l), so every path
            // shares the denominator D = (m s^2 + k)(s + w_l) + m c s^2.
            let den = (s * s * m + k) * (s + wl) + s * s * (m * c);
            let accel = -(s * s) * (m * c) / den; // a / n
            let force = s * s * (s + wl) / den; // a / n_u
            // The base reaches the platform through the umbilical spring alone.
            let transmissibility = (s + wl) * k / den; // a / w
            let psd = nl.psd(hz, &noise).unwrap();
            let want = [
                accel.norm_sqr() * noise.accelerometer_psd(hz),
                0.0, // the loop does not read the gap sensor
                force.norm_sqr() * noise.force_asd * noise.force_asd,
                transmissibility.norm_sqr() * 1e-10,
            ];
            for src in Source::ALL {
                let (got, w) = (psd[(0, src.index())], want[src.index()]);
                assert!(
                    (got - w).abs() <= 1e-10 * w.max(1e-300),
                    "{hz} Hz, {}: {got:e} vs {w:e}",
                    src.name()
                );
            }
        }
        // Far above the loop, the accelerometer noise is not followed (|a/n| -> c / w)
        // and far below it is (|a/n| -> 1): the test could fail.
        let lo = nl.psd(0.02, &noise).unwrap()[(0, 0)] / noise.accelerometer_psd(0.02);
        assert!((lo - 1.0).abs() < 0.05, "{lo}");
    }

    #[test]
    fn band_rms_of_power_laws_matches_the_closed_forms() {
        let band = third_octave_bands(1.0, 1.0)[0];
        assert!((band.centre_hz - 1.0).abs() < 1e-15);
        let grid = crate::analysis::freq::log_grid(0.5, 2.0, 37);
        // Flat: S0 (hi - lo).
        let s0 = 3.0e-12;
        let flat: Vec<f64> = grid.iter().map(|_| s0).collect();
        let exact = libm::sqrt(s0 * (band.hi_hz - band.lo_hz));
        let got = band_rms(&grid, &flat, &band);
        assert!((got - exact).abs() <= 1e-13 * exact, "{got} vs {exact}");
        // The band is 0.2308 of its centre wide.
        assert!((band.hi_hz - band.lo_hz - 0.230_767_5).abs() < 1e-7);
        // 1/f: S0 ln(hi / lo) = S0 ln(10) / 10.
        let pink: Vec<f64> = grid.iter().map(|f| s0 / f).collect();
        let exact = libm::sqrt(s0 * libm::log(10.0) / 10.0);
        let got = band_rms(&grid, &pink, &band);
        assert!((got - exact).abs() <= 1e-12 * exact, "{got} vs {exact}");
        // A PSD with a zero: linear between the samples, not NaN.
        let mut holed = flat.clone();
        holed[3] = 0.0;
        assert!(band_rms(&grid, &holed, &band).is_finite());
    }

    #[test]
    fn the_bands_are_the_base_ten_series() {
        let bands = third_octave_bands(0.01, 100.0);
        assert_eq!(bands.len(), 41);
        assert!((bands[0].centre_hz - 0.01).abs() < 1e-15);
        assert!((bands[40].centre_hz - 100.0).abs() < 1e-12);
        for w in bands.windows(2) {
            assert!((w[0].hi_hz / w[1].lo_hz - 1.0).abs() < 1e-12);
        }
        assert!(third_octave_bands(0.011, 0.012).is_empty());
    }

    #[test]
    fn the_iss_requirement_is_the_published_curve() {
        let r = Requirement::iss();
        assert!((r.at(0.05).unwrap() / MICRO_G - 1.6).abs() < 1e-12);
        for f in [0.1, 0.3, 1.0, 12.5, 100.0] {
            let v = r.at(f).unwrap() / MICRO_G;
            assert!((v - 16.0 * f).abs() < 1e-9 * v, "{f}: {v}");
        }
        assert_eq!(r.at(0.005), None);
        assert_eq!(r.at(200.0), None);
    }

    #[test]
    fn bad_tables_name_the_point() {
        let e = Psd::new(alloc::vec![(1.0, 1e-9), (0.5, 1e-9)]).unwrap_err();
        assert!(e.to_string().contains("`base_psd` point 2"), "{e}");
        let e = Requirement::new(alloc::vec![(1.0, f64::NAN), (2.0, 1.0)]).unwrap_err();
        assert!(e.to_string().contains("`requirement` point 1"), "{e}");
        assert!(Psd::new(alloc::vec![(1.0, 1.0)]).is_err());
        let bad = NoiseModel {
            force_asd: -1.0,
            ..NoiseModel::default()
        };
        let e = bad.validate().unwrap_err();
        assert!(e.to_string().contains("`force_asd`"), "{e}");
        let p = Psd::new(alloc::vec![(1.0, 1e-8), (10.0, 1e-10)]).unwrap();
        // Log-log: the geometric midpoint lies halfway in log.
        assert!((p.at(libm::sqrt(10.0)) - 1e-9).abs() < 1e-21);
        assert_eq!(p.at(20.0), 0.0);
    }
}
