//! The model-based reference: a frequency-weighted H2 controller, as Calhoun & Hampton
//! designed g-LIMIT's (AIAA 2002-5020), against which the fixed-structure design is
//! measured. It answers whether the g-LIMIT loops' structure or the physics (the declared
//! constraints on this platform) limits the margin to the goal.
//!
//! **The generalized plant** ([`generalized_plant`]) is the nominal plant of eq. (76) with
//! what the design is judged against built in:
//!
//! - **the goal's shape** on the base acceleration: `R0'' = beta W_g(s) w_b`,
//!   `W_g(s) = (1 + s / w_0) / ((1 + s / w_1)(1 + s / w_2))` with the goal's corner
//!   `w_0 = 2 pi 0.01 Hz`, its floor `w_1 = 2 pi 10 Hz` and a roll-off `w_2` at
//!   [`Weights::rolloff_hz`]: the inverse of the goal over its band, so the site
//!   accelerations `z_a = a / beta` (every site of the transmissibility) weigh `T / goal`;
//!   `beta` is 1 micro-g, so that the travel output below is the travel budget's ratio;
//! - **the travel**: `z_t = rho_t dP / travel_limit` at the position sensors;
//! - **the control effort**: `z_u = rho_u u / (m beta)` (`m` the platform's mass);
//! - **the unmodelled dynamics**: `z_d = rho_d w(s) u / (m beta)`, the input multiplicative
//!   weight of [`super::super::unmodelled`] on every actuator channel;
//! - **the sample delay and the actuator lag**: each command passes a first-order Pade
//!   approximant of the loop's delay `(d + 1/2) / f_s` (the computation delay and half a
//!   sample of hold) and the actuators' first-order lag before it reaches the plant;
//! - **sensor noise and force noise**: `y = [dP; A] + diag(nu) n` with `nu` the position and
//!   accelerometer noise levels, and a force disturbance `s_f m beta w_f` at each actuator
//!   ahead of its lag (the input disturbance that keeps the design from cancelling the
//!   plant's dynamics at its input, and the filter well posed);
//! - **the set's uncertainty channels** ([`Channels`]: the LFT's `q -> p` of every
//!   parameter), weighted by [`Weights::robustness`] and rolled off below the goal's corner,
//!   so that the design does not cancel the modelled umbilical stiffness exactly.
//!
//! **The design** ([`reference()`]): for each of the [`NOISE_SCALES`], the H2-optimal
//! controller of that plant ([`h2syn`]) at the smallest travel weight in
//! [`TRAVEL_WEIGHTS`] whose travel is within the limit (bisected [`BISECTIONS`] times), each
//! candidate screened for stability and travel on the nominal plant and on each parameter
//! alone at either bound, and for the delay margin on the nominal plant. The best nominal
//! margin within the screen's limits is taken (or the candidate nearest to them).
//! Each candidate is screened as the controller it gives: reduced by balanced truncation
//! ([`Balanced`]) to the smallest order stable on the screened plants within
//! [`REDUCTION_LOSS_DB`] of the full order's nominal margin. The reference is returned for
//! the same robust analysis as any controller
//! ([`crate::analysis::robust::assess_controller`], [`super::constraints_of_controller`]).
//!
//! The H2 criterion is the goal's weighted mean square, not its peak: the reference shows
//! what a model-based design of the whole plant reaches under the same physics, not an
//! upper bound on the margin.

use alloc::vec::Vec;

use nalgebra::DMatrix;

use super::{Constraints, DesignError, nominal_margin};
use crate::analysis::control::{ClosedLoop, Controller};
use crate::analysis::freq::{Site, site_map, sites};
use crate::analysis::robust::delay::simultaneous_delay_margin;
use crate::analysis::robust::lft::Channels;
use crate::analysis::robust::set::{Ranges, UncertaintySet};
use crate::analysis::robust::travel::travel;
use crate::analysis::robust::unmodelled::HIGH_FREQUENCY_LEVEL;
use crate::analysis::synthesis::{Balanced, Generalized, H2Design, H2Error, Lti, h2syn};
use crate::config::Config;
use crate::matrices::Matrices;
use crate::reference::Reference as Evaluator;

/// 1 micro-g (m/s^2): the scale of the base acceleration, as of the travel budget.
pub use crate::analysis::robust::travel::MICRO_G;

/// The weights of the generalized plant (module docs), each dimensionless unless given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// `rho_t`: the travel output's weight.
    pub travel: f64,
    /// `rho_u`: the control effort's weight.
    pub effort: f64,
    /// `rho_d`: the unmodelled-dynamics output's weight.
    pub unmodelled: f64,
    /// The position sensors' noise level (m).
    pub position_noise: f64,
    /// The accelerometers' noise level (m/s^2).
    pub accel_noise: f64,
    /// `s_f`: the force disturbance at each actuator, in units of `m beta`.
    pub force_noise: f64,
    /// `w_2 / 2 pi` (Hz): where the goal's weight rolls off.
    pub rolloff_hz: f64,
    /// `alpha`: the weight of the uncertainty channels (both the inputs `q` and the outputs
    /// `p` of the set's LFT, [`Channels`]); 0 for none.
    pub robustness: f64,
    /// Where the uncertainty channels' inputs roll off (Hz).
    pub robustness_hz: f64,
}

impl Default for Weights {
    /// A travel weight of 3, effort 1e-4, the unmodelled dynamics at 1e-2, noise of
    /// 1 micro-m and 1 micro-g, a force disturbance of 1e-4 `m beta`, the goal's weight
    /// rolling off at 100 Hz (where the default unmodelled dynamics reach 100 %), the
    /// uncertainty channels at 0.1 rolling off at 3 mHz.
    ///
    /// Without the uncertainty channels the H2 optimum cancels the modelled umbilical
    /// stiffness exactly, so that a fraction of a percent of the set's stiffness or
    /// actuator-gain range destabilizes it at 0 Hz (mu in the hundreds on the reference
    /// spec); the channels, weighted below the goal's corner where that happens, buy robust
    /// stability with a little of the margin and of the delay margin.
    fn default() -> Self {
        Weights {
            travel: 3.0,
            effort: 1e-4,
            unmodelled: 1e-2,
            position_noise: 1e-6,
            accel_noise: MICRO_G,
            force_noise: 1e-4,
            rolloff_hz: 100.0,
            robustness: 0.1,
            robustness_hz: 0.003,
        }
    }
}

/// The noise scales the reference tries (the position and accelerometer noise levels of
/// [`Weights::default`] multiplied together): the lower one trusts the sensors more and
/// gains margin, the higher one is the more robust where the lower fails the screen.
pub const NOISE_SCALES: [f64; 2] = [1.0, 3.0];

/// The travel weights' range: the H2 optimum trades isolation at the goal's corner against
/// travel, and the reference takes the smallest travel weight in this range whose design
/// keeps the nominal travel within the limit, by [`BISECTIONS`] bisections of its
/// logarithm per noise scale.
pub const TRAVEL_WEIGHTS: [f64; 2] = [0.5, 16.0];

/// The bisections of the travel weight per noise scale (the work is bounded: at most
/// `NOISE_SCALES.len() * (BISECTIONS + 2)` syntheses).
pub const BISECTIONS: usize = 5;

/// The model-based reference controller and the evidence for it.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceDesign {
    /// The weights of the candidate taken.
    pub weights: Weights,
    /// The generalized plant it was synthesized on.
    pub plant: Generalized,
    /// The full-order H2 synthesis: its controller `y_s -> u`, the Riccati solutions, the
    /// gains and the optimal H2 norm.
    pub synthesis: H2Design,
    /// The reduced controller, as the analysis takes it.
    pub controller: Controller,
    /// The nominal margin to the goal (dB, worst site, 0.01-10 Hz).
    pub nominal_margin_db: f64,
    /// The candidates synthesized (the weight sets of the search that gave an H2
    /// controller).
    pub candidates: usize,
    /// Of [`ReferenceDesign::candidates`], those within the screen's limits (stable and
    /// within the travel limit on the screened plants, the delay margin on the nominal one).
    pub feasible: usize,
}

impl ReferenceDesign {
    /// The reduced order.
    pub fn order(&self) -> usize {
        self.controller.ac.nrows()
    }

    /// Whether the travel weight taken is an end of [`TRAVEL_WEIGHTS`] (the search box, not
    /// the screen, stopped it).
    pub fn weight_at_bound(&self) -> bool {
        TRAVEL_WEIGHTS
            .iter()
            .any(|b| (self.weights.travel / b - 1.0).abs() < 1e-9)
    }
}

/// Why no reference could be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    /// The model cannot be evaluated, or the plant has too few actuators.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// No weight set gave an H2 controller (the last reason).
    #[error("no weight set gives an H2 controller: {0}")]
    Synthesis(H2Error),
}

/// The generalized plant of the module docs for the nominal matrices `m`, the transmissibility
/// sites and the declared constraints.
pub fn generalized_plant(
    m: &Matrices,
    sites: &[Site],
    constraints: &Constraints,
    channels: Option<&Channels>,
    w: &Weights,
) -> Generalized {
    let tau_2pi = core::f64::consts::TAU;
    let nu = m.b2.ncols();
    let ns = m.c_sensor.nrows();
    let mass = m.mass_matrix[(0, 0)];
    let force = mass * MICRO_G;
    let delay = constraints
        .sampling
        .map(|s| (s.delay_samples as f64 + 0.5) / s.sample_hz);
    let lag = constraints
        .sampling
        .and_then(|s| s.actuator_hz)
        .map(|f| tau_2pi * f);
    let unmodelled = constraints.unmodelled;
    // State blocks: plant, goal weight (2 per axis), Pade, lag, unmodelled weight.
    let (np, ng) = (m.a.nrows(), 6);
    let nd = if delay.is_some() { nu } else { 0 };
    let na = if lag.is_some() { nu } else { 0 };
    let nw = if unmodelled.is_some() { nu } else { 0 };
    let (og, od, oa, ow) = (np, np + ng, np + ng + nd, np + ng + nd + na);
    let channels = channels.filter(|_| w.robustness > 0.0);
    let nq = channels.map_or(0, |c| c.lx.ncols());
    let oq = ow + nw;
    let n = oq + nq;
    // Inputs: w_b (3), sensor noise (ns), force noise (nu, through the lag only), the
    // uncertainty channels' q (nq, through a first-order roll-off at w_2).
    let nf = if lag.is_some() { nu } else { 0 };
    let iq = 3 + ns + nf;
    let nwi = iq + nq;
    let map = site_map(sites);
    let nsite = map.nrows();
    let pos = ns / 2;
    let zq = nsite + pos + nu + nw;
    let nz = zq + nq;
    let mut a = DMatrix::zeros(n, n);
    let mut b1 = DMatrix::zeros(n, nwi);
    let mut b2 = DMatrix::zeros(n, nu);
    let mut c1 = DMatrix::zeros(nz, n);
    let mut d12 = DMatrix::zeros(nz, nu);
    let mut c2 = DMatrix::zeros(ns, n);
    let mut d21 = DMatrix::zeros(ns, nwi);
    let mut d22 = DMatrix::zeros(ns, nu);
    // The goal weight, per axis: zeta_1' = -w1 zeta_1 + w1 w_b,
    // zeta_2' = -w2 zeta_2 + w2 ((1 - w1/w0) zeta_1 + (w1/w0) w_b), R0'' = beta zeta_2.
    let (w0, w1, w2) = (tau_2pi * 0.01, tau_2pi * 10.0, tau_2pi * w.rolloff_hz);
    for i in 0..3 {
        let (z1, z2) = (og + 2 * i, og + 2 * i + 1);
        a[(z1, z1)] = -w1;
        b1[(z1, i)] = w1;
        a[(z2, z2)] = -w2;
        a[(z2, z1)] = w2 * (1.0 - w1 / w0);
        b1[(z2, i)] = w2 * w1 / w0;
    }
    // R0'' = beta C_g x: the columns of the base acceleration's inputs, seen from the states.
    let mut r0 = DMatrix::zeros(3, n);
    for i in 0..3 {
        r0[(i, og + 2 * i + 1)] = MICRO_G;
    }
    // The command's path to the applied force u_a = P_u x + Q_u u.
    let mut p_u = DMatrix::zeros(nu, n);
    let mut q_u = DMatrix::identity(nu, nu);
    if let Some(t) = delay {
        // (1 - s t/2) / (1 + s t/2) = -1 + 2 p/(s + p), p = 2/t: x_d' = -p x_d + p u,
        // u_d = -u + 2 x_d.
        let p = 2.0 / t;
        for i in 0..nu {
            a[(od + i, od + i)] = -p;
            b2[(od + i, i)] = p;
            p_u[(i, od + i)] = 2.0;
        }
        q_u = -q_u;
    }
    if let Some(wa) = lag {
        // x_a' = -w_a x_a + w_a (u_d + s_f m beta w_f), u_a = x_a.
        let ud_x = p_u.clone();
        let ud_u = q_u.clone();
        a.view_mut((oa, 0), (nu, n)).copy_from(&(&ud_x * wa));
        b2.view_mut((oa, 0), (nu, nu)).copy_from(&(&ud_u * wa));
        for i in 0..nu {
            a[(oa + i, oa + i)] -= wa;
            b1[(oa + i, 3 + ns + i)] = wa * w.force_noise * force;
        }
        p_u = DMatrix::zeros(nu, n);
        for i in 0..nu {
            p_u[(i, oa + i)] = 1.0;
        }
        q_u = DMatrix::zeros(nu, nu);
    }
    // The plant: x_p' = A x_p + B1[:, R0''] R0'' + B2 u_a.
    let b_r0 = m.b1.columns(0, 3).into_owned();
    let mut plant_rows = DMatrix::zeros(np, n);
    plant_rows.view_mut((0, 0), (np, np)).copy_from(&m.a);
    plant_rows += &b_r0 * &r0 + &m.b2 * &p_u;
    // The uncertainty channels: x_q' = -w_2 x_q + w_2 w_q, q = alpha x_q into the plant
    // (L_x q) and the sensors (L_y q).
    if let Some(ch) = channels {
        let alpha = w.robustness;
        plant_rows
            .view_mut((0, oq), (np, nq))
            .copy_from(&(&ch.lx * alpha));
        let wq = tau_2pi * w.robustness_hz;
        for i in 0..nq {
            a[(oq + i, oq + i)] = -wq;
            b1[(oq + i, iq + i)] = wq;
        }
    }
    a.view_mut((0, 0), (np, n)).copy_from(&plant_rows);
    b2.view_mut((0, 0), (np, nu)).copy_from(&(&m.b2 * &q_u));
    // Sensors: y = C_s x_p + D1s[:, R0''] R0'' + D2s u_a + diag(nu) n.
    let d_r0 = m.d1_sensor.columns(0, 3).into_owned();
    c2.view_mut((0, 0), (ns, np)).copy_from(&m.c_sensor);
    c2 += &d_r0 * &r0 + &m.d2_sensor * &p_u;
    if let Some(ch) = channels {
        c2.view_mut((0, oq), (ns, nq))
            .copy_from(&(&ch.ly * w.robustness));
    }
    d22 += &m.d2_sensor * &q_u;
    for i in 0..ns {
        d21[(i, 3 + i)] = if i < pos {
            w.position_noise
        } else {
            w.accel_noise
        };
    }
    // Site accelerations / beta: the inertial acceleration of the origin (rows 6..12 of the
    // state equation, plus R0'' on the translations), through the site map.
    let mut inertial = plant_rows.rows(6, 6).into_owned();
    for i in 0..3 {
        let row = inertial.row(i) + r0.row(i);
        inertial.set_row(i, &row);
    }
    c1.view_mut((0, 0), (nsite, n))
        .copy_from(&(&map * &inertial / MICRO_G));
    d12.view_mut((0, 0), (nsite, nu))
        .copy_from(&(&map * (m.b2.rows(6, 6) * &q_u) / MICRO_G));
    // Travel at the position sensors, per travel limit.
    let travel_scale = w.travel / constraints.travel_limit;
    c1.view_mut((nsite, 0), (pos, n))
        .copy_from(&(c2.rows(0, pos) * travel_scale));
    d12.view_mut((nsite, 0), (pos, nu))
        .copy_from(&(d22.rows(0, pos) * travel_scale));
    // Effort.
    let oe = nsite + pos;
    for i in 0..nu {
        d12[(oe + i, i)] = w.effort / force;
    }
    // Unmodelled: w(s) = r_inf + (r_0 - r_inf) q/(s + q), q = r_inf / tau.
    if let Some(u) = unmodelled {
        let r_inf = HIGH_FREQUENCY_LEVEL;
        let q = r_inf / u.tau();
        let od_out = oe + nu;
        for i in 0..nu {
            a[(ow + i, ow + i)] = -q;
            b2[(ow + i, i)] = q;
            c1[(od_out + i, ow + i)] = w.unmodelled * (u.level - r_inf) / force;
            d12[(od_out + i, i)] = w.unmodelled * r_inf / force;
        }
    }
    // The uncertainty channels' p = alpha (R_x x_p + R_u u_a).
    if let Some(ch) = channels {
        let alpha = w.robustness;
        let mut rx = DMatrix::zeros(nq, n);
        rx.view_mut((0, 0), (nq, np)).copy_from(&ch.rx);
        c1.view_mut((zq, 0), (nq, n))
            .copy_from(&((rx + &ch.ru * &p_u) * alpha));
        d12.view_mut((zq, 0), (nq, nu))
            .copy_from(&(&ch.ru * &q_u * alpha));
    }
    Generalized {
        a,
        b1,
        b2,
        c1,
        c2,
        d11: DMatrix::zeros(nz, nwi),
        d12,
        d21,
        d22,
    }
}

/// The controller `y_s -> u` of the analysis from a strictly proper state space.
pub fn as_controller(k: &Lti) -> Controller {
    Controller {
        ac: k.a.clone(),
        bc: k.b.clone(),
        cc: k.c.clone(),
        dc: k.d.clone(),
    }
}

/// One synthesized and screened candidate.
struct Candidate {
    weights: Weights,
    plant: Generalized,
    synthesis: H2Design,
    /// The reduced controller, which the screen judged.
    reduced: Lti,
    margin_db: f64,
    /// How far from the screen's limits (0 when within them).
    violation: f64,
}

/// The model-based reference for `config` under `constraints` (module docs).
pub fn reference(
    config: &Config,
    ranges: &Ranges,
    constraints: &Constraints,
) -> Result<ReferenceDesign, ReferenceError> {
    use rayon::prelude::*;
    let nominal =
        Matrices::from_reference(&Evaluator::new(config.clone()).map_err(DesignError::from)?);
    let sites = sites(config);
    let set = UncertaintySet::new(*ranges, config.umbilical_count(), config.module_count());
    let channels = Channels::new(config, &set).map_err(DesignError::from)?;
    let (values, _): (Vec<_>, Vec<_>) = super::screen_values(&set).into_iter().unzip();
    let screen: Vec<Matrices> = super::points(config, &set, values)?
        .into_iter()
        .map(|p| p.matrices)
        .collect();
    let at = Screen {
        nominal: &nominal,
        plants: &screen,
        config,
        constraints,
    };
    // Per noise scale (in parallel), the smallest travel weight within the travel limit.
    let results: Vec<(Vec<Candidate>, Option<H2Error>)> = NOISE_SCALES
        .par_iter()
        .map(|noise| {
            let d = Weights::default();
            let weights = |travel: f64| Weights {
                travel,
                position_noise: d.position_noise * noise,
                accel_noise: d.accel_noise * noise,
                ..d
            };
            let mut tried = Vec::new();
            let mut error = None;
            let mut run = |travel: f64, tried: &mut Vec<Candidate>| -> Option<f64> {
                match candidate(&at, &sites, &channels, weights(travel)) {
                    Ok(c) => {
                        let v = c.violation;
                        tried.push(c);
                        Some(v)
                    }
                    Err(e) => {
                        error = Some(e);
                        None
                    }
                }
            };
            let [lo, hi] = TRAVEL_WEIGHTS.map(libm::log);
            let (mut lo, mut hi) = (lo, hi);
            // Feasible at the lowest weight: nothing to trade. Infeasible at the highest:
            // the nearest candidate is the one taken.
            if run(libm::exp(lo), &mut tried).is_some_and(|v| v == 0.0) {
                return (tried, error);
            }
            if run(libm::exp(hi), &mut tried).is_none_or(|v| v > 0.0) {
                return (tried, error);
            }
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if run(libm::exp(mid), &mut tried).is_some_and(|v| v == 0.0) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            (tried, error)
        })
        .collect();
    let mut last_error = None;
    let mut candidates = Vec::new();
    for (tried, error) in results {
        candidates.extend(tried);
        last_error = error.or(last_error);
    }
    let count = candidates.len();
    let feasible = candidates.iter().filter(|c| c.violation == 0.0).count();
    // The best margin among those within the screen's limits, else the nearest to them.
    let best = candidates
        .into_iter()
        .max_by(|a, b| {
            (a.violation == 0.0)
                .cmp(&(b.violation == 0.0))
                .then(b.violation.total_cmp(&a.violation))
                .then(a.margin_db.total_cmp(&b.margin_db))
        })
        .ok_or(ReferenceError::Synthesis(
            // Every noise scale runs at least one synthesis, so without a candidate there
            // is an error.
            last_error.unwrap_or(H2Error::Dimensions),
        ))?;
    // The screen's margin is the reduced controller's nominal margin: not computed again.
    Ok(ReferenceDesign {
        weights: best.weights,
        nominal_margin_db: best.margin_db,
        controller: as_controller(&best.reduced),
        plant: best.plant,
        synthesis: best.synthesis,
        candidates: count,
        feasible,
    })
}

/// Whether the closed loop of `k` on plant `m` is stable.
fn stable(m: &Matrices, k: &Controller) -> bool {
    crate::analysis::eigen::eigenvalues(&ClosedLoop::new(m, k).a)
        .is_ok_and(|e| crate::analysis::stability::Stability::of(&e).is_stable())
}

/// What a candidate is screened on: the nominal plant, and each parameter of the set alone
/// at either bound (the design's screen).
struct Screen<'a> {
    nominal: &'a Matrices,
    plants: &'a [Matrices],
    config: &'a Config,
    constraints: &'a Constraints,
}

impl Screen<'_> {
    /// The nominal margin (dB) and how far `k` is from the screen's limits (0 within them,
    /// infinite when some screened plant is unstable): the travel on every screened plant
    /// (it grows with the softest umbilicals and the weakest actuators, which they contain),
    /// the delay margin on the nominal plant.
    fn screen(&self, k: &Controller) -> (f64, f64) {
        if !(stable(self.nominal, k) && self.plants.iter().all(|m| stable(m, k))) {
            return (f64::NEG_INFINITY, f64::INFINITY);
        }
        let c = self.constraints;
        let cl = ClosedLoop::new(self.nominal, k);
        let mut violation = 0.0;
        let worst = core::iter::once(self.nominal)
            .chain(self.plants)
            .map(|m| travel(m, k).map_or(f64::INFINITY, |t| t.bias.peak.max(t.base.peak)))
            .fold(0.0, f64::max);
        violation += (worst / c.travel_limit - 1.0).clamp(0.0, 1e3);
        if c.delay_margin > 0.0 {
            let d = simultaneous_delay_margin(&cl, 2.0 * c.delay_margin);
            violation += (1.0 - d / c.delay_margin).max(0.0);
        }
        (nominal_margin(&cl, self.config), violation)
    }
}

/// The H2 controller for `weights`, reduced ([`reduced`]) and screened.
fn candidate(
    at: &Screen<'_>,
    sites: &[Site],
    channels: &Channels,
    weights: Weights,
) -> Result<Candidate, H2Error> {
    let plant = generalized_plant(at.nominal, sites, at.constraints, Some(channels), &weights);
    let design = h2syn(&plant)?;
    let reduced = reduced(at, &design.controller);
    let (margin_db, violation) = at.screen(&as_controller(&reduced));
    Ok(Candidate {
        weights,
        plant,
        synthesis: design,
        reduced,
        margin_db,
        violation,
    })
}

/// The margin (dB) the reduced controller may lose against the full order's, nominally.
pub const REDUCTION_LOSS_DB: f64 = 0.05;

/// The smallest balanced truncation of `k` whose loop is stable on the nominal plant and on
/// every screened plant with a nominal margin within [`REDUCTION_LOSS_DB`] of the full
/// order's; the full order when none is (or when the full order is not stable nominally).
fn reduced(at: &Screen<'_>, k: &Lti) -> Lti {
    let full = as_controller(k);
    if !stable(at.nominal, &full) {
        return k.clone();
    }
    let margin_db = nominal_margin(&ClosedLoop::new(at.nominal, &full), at.config);
    let Ok(balanced) = Balanced::new(k) else {
        return k.clone();
    };
    let most = balanced.stable.order() + balanced.unstable.order();
    for order in balanced.unstable.order().max(1)..=most.min(k.order()) {
        let Ok(r) = balanced.truncate(order) else {
            continue;
        };
        let c = as_controller(&r);
        if stable(at.nominal, &c)
            && nominal_margin(&ClosedLoop::new(at.nominal, &c), at.config)
                >= margin_db - REDUCTION_LOSS_DB
            && at.plants.iter().all(|m| stable(m, &c))
        {
            return r;
        }
    }
    k.clone()
}
