//! The default controller: the g-LIMIT architecture (an inner acceleration loop, an outer
//! centring loop, an optional cancellation of the modelled umbilical stiffness) with its four
//! gains chosen by a constrained optimisation:
//!
//! **maximise** the smallest margin to the g-LIMIT goal over 0.01-10 Hz of the envelope over
//! the declared set (worst site, every plant checked), **subject to** the declared
//! [`Constraints`], each checked on every plant it depends on:
//!
//! - robust stability: every vertex of the box (or [`DESIGN_DRAWS`] Monte Carlo draws beyond
//!   2^12 vertices) stable, and mu's upper bound below [`MU_LIMIT`];
//! - travel: the 1 micro-g accelerometer bias and the 1 micro-g base step each within the
//!   travel limit at the position sensors, on the nominal plant and on each parameter alone
//!   at either bound (the step responses are the dearest check; the travel grows with the
//!   softest umbilicals and the weakest actuators, which these points contain);
//! - the delay margin with every actuator delayed at once ([`super::delay`]), on every plant;
//! - the sampled loop (the declared rate, computation delay and actuator lag) stable on every
//!   plant;
//! - the unmodelled dynamics' small-gain bound below 1 ([`super::unmodelled`]) on every plant.
//!
//! The method: the gains in log scale (the cancellation linear) on a box wide enough that a
//! bound is not the reason ([`BOUNDS`]; an active bound is reported), Nelder-Mead from
//! [`STARTS`] starting points on a screen of plants (the nominal one and each parameter alone
//! at either bound), infeasible points ranked below every feasible one by how far they are
//! from feasible. The best candidate is then checked on the whole set; a plant that fails it,
//! or that sets a smaller margin than the screen saw, joins the screen and the search goes on
//! from there (at most [`MAX_ROUNDS`] rounds). Cheap screens first, the full check last: the
//! candidate taken has passed every check on every plant, or the design says which
//! constraint it misses and by how much.
//!
//! Beside it: [`tradeoff`] (the design again with one constraint moved), [`mod@reference`] (a
//! model-based controller of no fixed structure, a weighted H2 synthesis of the whole plant)
//! and [`compare`] (both through the same analysis: whether the structure or the physics
//! limits the margin).

mod checks;
pub mod compare;
pub mod reference;
pub mod simplex;
pub mod tradeoff;

use alloc::vec::Vec;

use rayon::prelude::*;

use self::checks::{Check, Context, NO_BACKOFF, Point, SEARCH_BACKOFF, Which, check};
use super::lft::{Lft, LftError};
use super::set::{Ranges, UncertaintySet};
use super::sweep::{SweepError, monte_carlo, vertices};
use super::travel::{TravelBudget, travel};
use super::unmodelled::Unmodelled;
use super::{MuCurve, MuCurveError, envelope_grid, mu_curve, mu_grid};
use crate::analysis::control::{ClosedLoop, ControlError, Controller, Gains, Loops};
use crate::analysis::eigen::eigenvalues;
use crate::analysis::freq::{SiteResponse, log_grid, resonances, sites};
use crate::analysis::noise::Plant;
use crate::analysis::robust::delay::simultaneous_delay_margin;
use crate::analysis::sampled::Sampling;
use crate::config::Config;
use crate::error::ModelError;
use crate::matrices::Matrices;
use crate::reference::Reference;

/// The mu upper bound a design must stay below: 1 with 5 % to spare for what the LFT covers
/// only to first order (the centre of mass, and products of the mass with the others).
pub const MU_LIMIT: f64 = 0.95;

/// Monte Carlo draws a candidate must survive when the box has too many vertices.
pub const DESIGN_DRAWS: usize = 512;

/// The seed of the design's Monte Carlo.
pub const DESIGN_SEED: u64 = 0x6c_696d_6974; // "limit"

/// The default of `design.delay_margin_ms`: 5 ms with every actuator delayed at once.
pub const DEFAULT_DELAY_MARGIN: f64 = 5e-3;

/// How far beyond its limit the delay margin is searched (a multiple of the limit): a
/// [`Bound`] of the delay margin at this multiple means "at least this".
pub const DELAY_SEARCH: f64 = 4.0;

/// The search box of each gain: name, lower and upper bound, and whether the search moves
/// in its logarithm. Each is wider than any g-LIMIT-like design needs: a corner of 0.1 mHz
/// to 0.1 Hz (the goal's corner is 10 mHz), an acceleration loop of 0.1 to 300 Hz (the
/// default unmodelled dynamics reach 100 % at 100 Hz), a leak of 1 micro-Hz to 1 Hz, and
/// from none to all of the modelled stiffness cancelled (more would be positive feedback
/// on a stiffness the model does not know better).
pub const BOUNDS: [(&str, f64, f64, bool); 4] = [
    ("position_hz", 1e-4, 0.1, true),
    ("acceleration_hz", 0.1, 300.0, true),
    ("leak_hz", 1e-6, 1.0, true),
    ("cancellation", 0.0, 1.0, false),
];

/// The starting points of the search: a slow, a medium and a fast acceleration loop
/// (2, 8 and 30 Hz), each with a 5 mHz corner, a 2 mHz leak and half the stiffness
/// cancelled: the middle of the range each gain has in practice.
pub const STARTS: [Gains; 3] = [
    Gains {
        position_hz: 0.005,
        acceleration_hz: 2.0,
        leak_hz: 0.002,
        cancellation: 0.5,
    },
    Gains {
        position_hz: 0.005,
        acceleration_hz: 8.0,
        leak_hz: 0.002,
        cancellation: 0.5,
    },
    Gains {
        position_hz: 0.005,
        acceleration_hz: 30.0,
        leak_hz: 0.002,
        cancellation: 0.5,
    },
];

/// The evaluations each local search may make (the cap is reported when reached).
pub const MAX_EVALUATIONS: usize = 150;

/// The rounds of "check on the whole set, add what fails to the screen, search again".
pub const MAX_ROUNDS: usize = 4;

/// The margin (dB) by which the whole set may fall short of the screen's before the plant
/// that sets it joins the screen.
const SCREEN_SLACK_DB: f64 = 0.05;

/// The search's frequency grid: 8 per decade over the goal band (the full check uses the
/// report's 20 and the resonances).
const SEARCH_PER_DECADE: usize = 8;

/// What a design must satisfy besides robust stability (the spec's `[design]` table and
/// `[robustness] travel_limit`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraints {
    /// The travel limit at the position sensors (m): the bias and base-step travel each.
    pub travel_limit: f64,
    /// The delay every actuator must take at once (s); 0 for none.
    pub delay_margin: f64,
    /// The sampled loop that must be stable (the prewarping is set per candidate, at its
    /// acceleration bandwidth); `None`: not checked.
    pub sampling: Option<Sampling>,
    /// The unmodelled dynamics the loop must be stable against; `None`: not checked.
    pub unmodelled: Option<Unmodelled>,
}

impl Constraints {
    /// The defaults: the set's travel limit, [`DEFAULT_DELAY_MARGIN`], the default
    /// [`Sampling`] (2 kHz, one sample of delay, 1 kHz actuators) and the default
    /// [`Unmodelled`] weight.
    pub fn new(ranges: &Ranges) -> Constraints {
        Constraints {
            travel_limit: ranges.travel_limit,
            delay_margin: DEFAULT_DELAY_MARGIN,
            sampling: Some(Sampling::default()),
            unmodelled: Some(Unmodelled::default()),
        }
    }
}

/// One of the design's constraints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Constraint {
    /// Every plant of the set stable.
    Stability,
    /// mu's upper bound below [`MU_LIMIT`].
    Mu,
    /// The travel within the limit.
    Travel,
    /// The delay margin with every actuator delayed at once.
    DelayMargin,
    /// The sampled loop stable.
    Sampled,
    /// The unmodelled dynamics' small-gain bound below 1.
    Unmodelled,
}

impl Constraint {
    /// The key of `report.json` (`stability`, `mu`, `travel`, `delay_margin`, `sampled`,
    /// `unmodelled`).
    pub fn key(&self) -> &'static str {
        match self {
            Constraint::Stability => "stability",
            Constraint::Mu => "mu",
            Constraint::Travel => "travel",
            Constraint::DelayMargin => "delay_margin",
            Constraint::Sampled => "sampled",
            Constraint::Unmodelled => "unmodelled",
        }
    }

    /// A short name for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Constraint::Stability => "robust stability",
            Constraint::Mu => "mu",
            Constraint::Travel => "travel",
            Constraint::DelayMargin => "delay margin",
            Constraint::Sampled => "sampled loop",
            Constraint::Unmodelled => "unmodelled dynamics",
        }
    }
}

/// A constraint with the value the design reached and its limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// Which.
    pub constraint: Constraint,
    /// The value reached (worst over the plants checked): unstable plants (count), mu, the
    /// travel (m), the delay margin (s), the sampled modulus, the small-gain bound.
    pub value: f64,
    /// The limit.
    pub limit: f64,
}

impl Bound {
    /// Whether the value is within 12 % (the delay) or 7 % (the others) of the limit: the
    /// search holds the delay 10 % and the travel and small-gain bound 5 % inside theirs, so
    /// a constraint that stops the search lands there. The constraint holds the design back.
    /// Robust stability, mu and the sampled loop are pass or fail: binding only when
    /// violated (a sampled loop's largest modulus is next to 1 whenever the loop has slow
    /// poles, as every isolator's leak and centring loop give it).
    pub fn binding(&self) -> bool {
        match self.constraint {
            Constraint::Stability | Constraint::Mu | Constraint::Sampled => self.violated(),
            Constraint::DelayMargin => self.value <= 1.12 * self.limit,
            _ => self.value >= 0.93 * self.limit,
        }
    }

    /// Whether the value is the end of its search rather than a value found: a delay margin
    /// of [`DELAY_SEARCH`] times its limit is at least that.
    pub fn at_search_end(&self) -> bool {
        self.constraint == Constraint::DelayMargin
            && self.value >= DELAY_SEARCH * self.limit * (1.0 - 1e-9)
    }

    /// By how much the value breaks the limit, relative to it (0.02: 2 % beyond it); 0
    /// when it does not.
    pub fn excess(&self) -> f64 {
        if self.violated() && self.limit != 0.0 {
            (self.value / self.limit - 1.0).abs()
        } else {
            0.0
        }
    }

    /// Whether the value breaks the limit.
    pub fn violated(&self) -> bool {
        match self.constraint {
            Constraint::Stability => self.value > 0.0,
            Constraint::DelayMargin => self.value < self.limit,
            Constraint::Travel => self.value > self.limit,
            _ => self.value >= self.limit,
        }
    }
}

/// A designed controller, the evidence for it, and what holds it back.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// The gains.
    pub gains: Gains,
    /// The controller (both loops).
    pub controller: Controller,
    /// The smallest margin to the goal over the goal band of every plant checked (dB,
    /// worst site; the vertices or the design's draws, on the report's frequency grid).
    pub margin_db: f64,
    /// The nominal margin to the goal (dB, worst site, 0.01-10 Hz).
    pub nominal_margin_db: f64,
    /// The travel budget on the nominal plant.
    pub travel: TravelBudget,
    /// Each constraint, the value reached and its limit.
    pub constraints: Vec<Bound>,
    /// The gains whose search bound is active (within 1 % of the box in search units).
    pub active_bounds: Vec<&'static str>,
    /// The plants of the full check (the vertices or the design's draws).
    pub checked: usize,
    /// Evaluations of the objective, over every start and round.
    pub evaluations: usize,
    /// Whether a local search stopped at its evaluation cap.
    pub capped: bool,
    /// The rounds of full checks made.
    pub rounds: usize,
    /// mu over the set for the designed controller, when the full check got to its last
    /// stage (the assessment of the design reuses it: [`super::assess_observed`]).
    pub mu: Option<MuCurve>,
}

impl Design {
    /// The constraints the design misses (empty when it meets them all).
    pub fn shortfall(&self) -> Vec<Bound> {
        self.constraints
            .iter()
            .copied()
            .filter(Bound::violated)
            .collect()
    }

    /// The constraints at their limits, or beyond ([`Bound::binding`]): what holds the
    /// margin back.
    pub fn binding(&self) -> Vec<Bound> {
        self.constraints
            .iter()
            .copied()
            .filter(|b| b.binding() || b.violated())
            .collect()
    }
}

/// Why the search failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// The model cannot be evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The controller cannot be built (too few modules, rank-deficient maps).
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The LFT cannot be built.
    #[error(transparent)]
    Lft(#[from] LftError),
    /// mu could not be computed.
    #[error(transparent)]
    Mu(#[from] MuCurveError),
    /// A sweep failed.
    #[error(transparent)]
    Sweep(#[from] SweepError),
}

/// The nominal margin (dB) of a closed loop to the goal: min over 0.01-10 Hz of
/// `goal - T` at the worst site.
pub fn nominal_margin(cl: &ClosedLoop, config: &Config) -> f64 {
    let grid = log_grid(1e-2, 1e1, 12);
    checks::margin(&grid, &SiteResponse::new(cl, &sites(config)).worst(&grid))
}

/// The gains at box coordinates `u` in `[0, 1]^4`.
pub fn gains_at(u: &[f64]) -> Gains {
    let v: Vec<f64> = BOUNDS
        .iter()
        .zip(u)
        .map(|((_, lo, hi, log), u)| {
            if *log {
                libm::exp(libm::log(*lo) + u * (libm::log(*hi) - libm::log(*lo)))
            } else {
                lo + u * (hi - lo)
            }
        })
        .collect();
    Gains {
        position_hz: v[0],
        acceleration_hz: v[1],
        leak_hz: v[2],
        cancellation: v[3],
    }
}

/// `x` to three significant digits.
fn significant(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = libm::pow(10.0, 2.0 - libm::floor(libm::log10(x.abs())));
    libm::round(x * scale) / scale
}

/// The gains to three significant digits (the cancellation to three decimals): what a
/// person writes into `[control]`, checked as such by the full check.
pub fn rounded(g: &Gains) -> Gains {
    Gains {
        position_hz: significant(g.position_hz),
        acceleration_hz: significant(g.acceleration_hz),
        leak_hz: significant(g.leak_hz),
        cancellation: libm::round(g.cancellation * 1e3) / 1e3,
    }
}

/// The box coordinates of `gains` (clamped to the box).
pub fn coordinates(gains: &Gains) -> Vec<f64> {
    let v = [
        gains.position_hz,
        gains.acceleration_hz,
        gains.leak_hz,
        gains.cancellation,
    ];
    BOUNDS
        .iter()
        .zip(v)
        .map(|((_, lo, hi, log), v)| {
            let u = if *log {
                (libm::log(v) - libm::log(*lo)) / (libm::log(*hi) - libm::log(*lo))
            } else {
                (v - lo) / (hi - lo)
            };
            u.clamp(0.0, 1.0)
        })
        .collect()
}

/// The points of the set, built in parallel.
fn points(
    config: &Config,
    set: &UncertaintySet,
    values: Vec<Vec<f64>>,
) -> Result<Vec<Point>, DesignError> {
    values
        .into_par_iter()
        .map(|values| {
            let matrices = set
                .plant(config, &values)
                .map_err(|source| SweepError::Model {
                    at: set.describe(&values),
                    source,
                })?;
            let plant = Plant::from_matrices(&matrices);
            Ok(Point {
                values,
                matrices,
                plant,
            })
        })
        .collect()
}

/// The screen's starting plants, each with what the search checks on it: the nominal one
/// (everything), each parameter alone at either bound (stability and the margin), and four
/// vertices of the box where the physics puts the extremes: the loop gain's (every
/// actuator strong and the mass light, and the reverse: the delay, sampled and
/// unmodelled-dynamics checks) and the umbilicals' (all stiff and damped: the
/// transmissibility at the goal's low end; all soft: the travel).
fn screen_values(set: &UncertaintySet) -> Vec<(Vec<f64>, Which)> {
    use super::set::Parameter;
    let along = |sign: &dyn Fn(&Parameter) -> f64| -> Vec<f64> {
        let delta: Vec<f64> = set.parameters.iter().map(sign).collect();
        let at = set.at(&delta);
        // Parameters left at 0 stay nominal (the box's centre is not the nominal point).
        set.nominal()
            .into_iter()
            .zip(at)
            .zip(&delta)
            .map(|((n, a), d)| if *d == 0.0 { n } else { a })
            .collect()
    };
    let all = Which {
        constraints: true,
        travel: true,
        stable_known: false,
    };
    let mut out = alloc::vec![(set.nominal(), all)];
    for j in 0..set.len() {
        for d in [-1.0, 1.0] {
            let v = along(&|p| if *p == set.parameters[j] { d } else { 0.0 });
            out.push((v, Which::default()));
        }
    }
    for sign in [1.0, -1.0] {
        let loop_gain = along(&|p| match p {
            Parameter::ActuatorGain(_) => sign,
            Parameter::Mass => -sign,
            _ => 0.0,
        });
        out.push((
            loop_gain,
            Which {
                constraints: true,
                travel: false,
                stable_known: false,
            },
        ));
        let umbilicals = along(&|p| match p {
            Parameter::Stiffness(_) | Parameter::Damping(_) => sign,
            _ => 0.0,
        });
        out.push((
            umbilicals,
            Which {
                constraints: false,
                travel: sign < 0.0,
                stable_known: false,
            },
        ));
    }
    // A set of one point (or with no actuator or umbilical parameter) repeats the nominal
    // plant: once is enough.
    let mut unique: Vec<(Vec<f64>, Which)> = Vec::with_capacity(out.len());
    for (v, w) in out {
        match unique.iter_mut().find(|(u, _)| *u == v) {
            Some((_, old)) => {
                old.constraints |= w.constraints;
                old.travel |= w.travel;
            }
            None => unique.push((v, w)),
        }
    }
    unique
}

/// The design problem on one configuration.
struct Problem<'a> {
    nominal: &'a Matrices,
    constraints: &'a Constraints,
    sites: Vec<crate::analysis::freq::Site>,
    /// The search's frequency grid.
    grid: Vec<f64>,
}

impl Problem<'_> {
    /// The objective at `gains` over `screen` (each plant with what is checked on it): the
    /// smallest margin when every check passes, else `-1000` less the violation.
    fn value(&self, gains: &Gains, screen: &[(Point, Which)]) -> f64 {
        let Ok(k) = Controller::design(self.nominal, gains, Loops::BOTH) else {
            return f64::NEG_INFINITY;
        };
        let checks: Vec<Check> = screen
            .par_iter()
            .map(|(p, which)| {
                let at = Context {
                    constraints: self.constraints,
                    sites: &self.sites,
                    grid: &self.grid,
                    backoff: &SEARCH_BACKOFF,
                };
                check(p, &k, Some(gains.acceleration_hz), &at, *which)
            })
            .collect();
        let violation: f64 = checks.iter().map(|c| c.violation(&SEARCH_BACKOFF)).sum();
        if violation > 0.0 {
            return -1000.0 - violation;
        }
        checks
            .iter()
            .map(|c| c.margin_db)
            .fold(f64::INFINITY, f64::min)
    }
}

/// The screen's plants (with what the search checks on each) and the full check's: every
/// vertex, or [`DESIGN_DRAWS`] seeded draws beyond 2^12.
#[allow(clippy::type_complexity)]
fn plants(
    config: &Config,
    set: &UncertaintySet,
) -> Result<(Vec<(Point, Which)>, Vec<Point>), DesignError> {
    let (values, which): (Vec<_>, Vec<_>) = screen_values(set).into_iter().unzip();
    let screen = points(config, set, values)?
        .into_iter()
        .zip(which)
        .collect();
    let all = match vertices(set) {
        Some(v) => points(config, set, v)?,
        None => points(config, set, monte_carlo(set, DESIGN_DRAWS, DESIGN_SEED))?,
    };
    Ok((screen, all))
}

/// The design's constraints checked for any controller (`[control]`'s, or a design with
/// gains overridden): the travel, the delay margin, the sampled loop and the unmodelled
/// dynamics, each as [`design`]'s full check finds it on the set's plants. Robust stability
/// and mu are the assessment's (not repeated here); when some plant of the set is unstable,
/// the other checks are not made and the list is empty.
pub fn constraints_of(
    config: &Config,
    ranges: &Ranges,
    constraints: &Constraints,
    gains: &Gains,
) -> Result<Vec<Bound>, DesignError> {
    let nominal = Matrices::from_reference(&Reference::new(config.clone())?);
    let k = Controller::design(&nominal, gains, Loops::BOTH)?;
    constraints_of_controller(config, ranges, constraints, &k, Some(gains.acceleration_hz))
}

/// [`constraints_of`] for any controller designed on the nominal plant (the model-based
/// reference), its sampled form prewarped at `prewarp_hz` (`None`: the declared sampling's).
pub fn constraints_of_controller(
    config: &Config,
    ranges: &Ranges,
    constraints: &Constraints,
    k: &Controller,
    prewarp_hz: Option<f64>,
) -> Result<Vec<Bound>, DesignError> {
    let nominal = Matrices::from_reference(&Reference::new(config.clone())?);
    let set = UncertaintySet::new(*ranges, config.umbilical_count(), config.module_count());
    let problem = Problem {
        nominal: &nominal,
        constraints,
        sites: sites(config),
        grid: Vec::new(),
    };
    let (screen, all) = plants(config, &set)?;
    let full = full_check(&problem, config, &set, &all, &screen, k, prewarp_hz, false)?;
    Ok(full
        .bounds
        .into_iter()
        .filter(|b| !matches!(b.constraint, Constraint::Stability | Constraint::Mu))
        .collect())
}

/// Designs the default controller for `config` over the set of `ranges` under
/// `constraints` (module docs).
pub fn design(
    config: &Config,
    ranges: &Ranges,
    constraints: &Constraints,
) -> Result<Design, DesignError> {
    let nominal = Matrices::from_reference(&Reference::new(config.clone())?);
    // The controller family must exist on this configuration at all.
    Controller::design(&nominal, &STARTS[0], Loops::BOTH)?;
    let set = UncertaintySet::new(*ranges, config.umbilical_count(), config.module_count());
    let problem = Problem {
        nominal: &nominal,
        constraints,
        sites: sites(config),
        grid: log_grid(1e-2, 1e1, SEARCH_PER_DECADE),
    };
    let (mut screen, all) = plants(config, &set)?;
    let checked = all.len();
    let settings = simplex::Settings {
        step: 0.08,
        max_evaluations: MAX_EVALUATIONS,
        value_tolerance: 0.02,
        size_tolerance: 5e-3,
    };
    let (mut evaluations, mut capped) = (0, false);
    let mut best: Option<simplex::Maximum> = None;
    for start in &STARTS {
        let m = simplex::maximise(
            &mut |u| problem.value(&gains_at(u), &screen),
            &coordinates(start),
            &settings,
        );
        evaluations += m.evaluations;
        capped |= m.capped;
        if best.as_ref().is_none_or(|b| m.value > b.value) {
            best = Some(m);
        }
    }
    let mut best = best.expect("at least one start");
    let mut rounds = 0;
    // Every candidate that passed the full check's first two stages, in order; mu, the
    // dearest stage, is computed afterwards, and only for the ones that can be taken.
    let mut candidates: Vec<(Gains, FullCheck)> = Vec::new();
    let last = loop {
        rounds += 1;
        let gains = rounded(&gains_at(&best.x));
        let k = Controller::design(&nominal, &gains, Loops::BOTH)?;
        let prewarp = Some(gains.acceleration_hz);
        let full = full_check(&problem, config, &set, &all, &screen, &k, prewarp, false)?;
        let candidate = full.bounds.iter().all(|b| !b.violated());
        if candidate {
            candidates.push((gains, full.clone()));
        }
        if (full.add.is_empty() && full.travel.is_empty()) || rounds >= MAX_ROUNDS {
            break (gains, full, candidate);
        }
        for i in &full.travel {
            screen[*i].1.travel = true;
        }
        let added: Vec<Which> = full.add.iter().map(|(_, w)| *w).collect();
        let values = full.add.iter().map(|(v, _)| v.clone()).collect();
        screen.extend(points(config, &set, values)?.into_iter().zip(added));
        let m = simplex::maximise(
            &mut |u| problem.value(&gains_at(u), &screen),
            &best.x,
            &simplex::Settings {
                step: 0.04,
                ..settings
            },
        );
        evaluations += m.evaluations;
        capped |= m.capped;
        best = m;
    };
    // The candidate taken: the largest margin among those mu passes too (the first of
    // equal margins), tried in that order; else the last round's, with mu's stage when
    // its first two passed.
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|a, b| {
        candidates[*b]
            .1
            .margin_db
            .total_cmp(&candidates[*a].1.margin_db)
    });
    let mut taken = None;
    for i in order {
        let (gains, full) = &mut candidates[i];
        let k = Controller::design(&nominal, gains, Loops::BOTH)?;
        let (bound, curve) = mu_bound(config, &set, &k)?;
        full.bounds.push(bound);
        full.mu = curve;
        if full.bounds.iter().all(|b| !b.violated()) {
            taken = Some((*gains, full.clone()));
            break;
        }
    }
    let (gains, full) = match taken {
        Some(t) => t,
        None => {
            let (gains, mut full, candidate) = last;
            if candidate {
                // Its mu was computed above (and failed).
                full = candidates.last().expect("pushed").1.clone();
            } else if full.mu_due {
                let k = Controller::design(&nominal, &gains, Loops::BOTH)?;
                let (bound, curve) = mu_bound(config, &set, &k)?;
                full.bounds.push(bound);
                full.mu = curve;
            }
            (gains, full)
        }
    };
    let controller = Controller::design(&nominal, &gains, Loops::BOTH)?;
    let unbounded = super::travel::Travel {
        peak: f64::INFINITY,
        axis: 0,
        at: f64::NAN,
    };
    let travel = travel(&nominal, &controller).unwrap_or(TravelBudget {
        bias: unbounded,
        base: unbounded,
    });
    let u = coordinates(&gains);
    let active_bounds = BOUNDS
        .iter()
        .zip(&u)
        .filter(|(_, u)| **u <= 0.01 || **u >= 0.99)
        .map(|((name, ..), _)| *name)
        .collect();
    let cl = ClosedLoop::new(&nominal, &controller);
    Ok(Design {
        nominal_margin_db: nominal_margin(&cl, config),
        margin_db: full.margin_db,
        gains,
        controller,
        travel,
        constraints: full.bounds,
        active_bounds,
        checked,
        evaluations,
        capped,
        rounds,
        mu: full.mu,
    })
}

/// The full check of one candidate.
#[derive(Clone)]
struct FullCheck {
    /// The smallest margin over the plants (dB, the report's grid).
    margin_db: f64,
    /// Each constraint checked, with its value.
    bounds: Vec<Bound>,
    /// Plants to join the screen, with what to check on them there: those that fail a
    /// check, and the one of the smallest margin when it is below the screen's.
    add: Vec<(Vec<f64>, Which)>,
    /// Screen plants whose travel the search must check from now on.
    travel: Vec<usize>,
    /// Whether every plant passed the first two stages, so that mu's stage is due.
    mu_due: bool,
    /// mu over the set, when its stage was made.
    mu: Option<MuCurve>,
}

/// At most this many failing plants join the screen per round.
const ADD_PER_ROUND: usize = 4;

/// The candidate `gains` on every plant of `all` (and the travel on the screen's plants),
/// in order of cost: stability and the margin everywhere, then the other constraints
/// everywhere, then mu (`with_mu`); a stage that fails ends the check.
#[allow(clippy::too_many_arguments)] // the problem, the plants and the candidate, each used
fn full_check(
    problem: &Problem<'_>,
    config: &Config,
    set: &UncertaintySet,
    all: &[Point],
    screen: &[(Point, Which)],
    k: &Controller,
    prewarp_hz: Option<f64>,
    with_mu: bool,
) -> Result<FullCheck, DesignError> {
    let c = problem.constraints;
    // The report's grid: 20 per decade and the nominal loops' resonances, in the goal band.
    let cl = ClosedLoop::new(problem.nominal, k);
    let mut modes = eigenvalues(&cl.a)
        .map(|e| resonances(&e))
        .unwrap_or_default();
    modes.extend(
        eigenvalues(&problem.nominal.a)
            .map(|e| resonances(&e))
            .unwrap_or_default(),
    );
    let [lo, hi] = super::assess::GOAL_BAND;
    let grid: Vec<f64> = envelope_grid(&modes)
        .into_iter()
        .filter(|f| (lo - 1e-12..=hi + 1e-12).contains(f))
        .collect();
    // Each stage in parallel over the plants; `stop` ends a stage at its first failure
    // (the plants not checked then count as passing: the candidate fails anyway).
    let run = |plants: &mut dyn Iterator<Item = (&Point, Which)>,
               grid: &[f64],
               stop: bool|
     -> Vec<Check> {
        use core::sync::atomic::{AtomicBool, Ordering};
        let failed = AtomicBool::new(false);
        let plants: Vec<(&Point, Which)> = plants.collect();
        plants
            .par_iter()
            .map(|(p, w)| {
                if stop && failed.load(Ordering::Relaxed) {
                    return Check::unchecked();
                }
                let at = Context {
                    constraints: c,
                    sites: &problem.sites,
                    grid,
                    backoff: &NO_BACKOFF,
                };
                let check = check(p, k, prewarp_hz, &at, *w);
                if check.violation(&NO_BACKOFF) > 0.0 {
                    failed.store(true, Ordering::Relaxed);
                }
                check
            })
            .collect()
    };
    let mut out = FullCheck {
        margin_db: f64::NEG_INFINITY,
        bounds: Vec::new(),
        add: Vec::new(),
        travel: Vec::new(),
        mu_due: false,
        mu: None,
    };
    // Stage 1: stability and the margin.
    let cheap = run(&mut all.iter().map(|p| (p, Which::default())), &grid, false);
    let unstable: Vec<usize> = (0..cheap.len()).filter(|i| !cheap[*i].stable).collect();
    out.bounds.push(Bound {
        constraint: Constraint::Stability,
        value: unstable.len() as f64,
        limit: 0.0,
    });
    let constrained = Which {
        constraints: true,
        travel: false,
        stable_known: false,
    };
    if !unstable.is_empty() {
        out.add = unstable
            .iter()
            .take(ADD_PER_ROUND)
            .map(|i| (all[*i].values.clone(), constrained))
            .collect();
        return Ok(out);
    }
    out.margin_db = cheap
        .iter()
        .map(|c| c.margin_db)
        .fold(f64::INFINITY, f64::min);
    let screen_margin = run(
        &mut screen.iter().map(|(p, _)| (p, Which::default())),
        &grid,
        false,
    )
    .iter()
    .map(|c| c.margin_db)
    .fold(f64::INFINITY, f64::min);
    if let Some((i, worst)) = cheap
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.margin_db.total_cmp(&b.1.margin_db))
        && worst.margin_db < screen_margin - SCREEN_SLACK_DB
    {
        out.add.push((all[i].values.clone(), Which::default()));
    }
    // Stage 2: the delay, the sampled loop and the unmodelled dynamics everywhere, the
    // travel on the screen's plants.
    // Every plant of `all` is stable (stage 1): no second eigenvalue problem per plant.
    let known = Which {
        stable_known: true,
        ..constrained
    };
    let full = run(&mut all.iter().map(|p| (p, known)), &[], true);
    let travel_only = Which {
        constraints: false,
        travel: true,
        stable_known: false,
    };
    let travels = run(
        &mut screen.iter().map(|(p, _)| (p, travel_only)),
        &[],
        false,
    );
    let mut failing: Vec<(f64, usize)> = full
        .iter()
        .enumerate()
        .filter(|(_, c)| c.violation(&NO_BACKOFF) > 0.0)
        .map(|(i, c)| (c.violation(&NO_BACKOFF), i))
        .collect();
    failing.sort_by(|a, b| b.0.total_cmp(&a.0));
    out.add.extend(
        failing
            .iter()
            .take(ADD_PER_ROUND)
            .map(|(_, i)| (all[*i].values.clone(), constrained)),
    );
    out.travel = travels
        .iter()
        .enumerate()
        .filter(|(i, t)| t.travel_ratio > 1.0 && !screen[*i].1.travel)
        .map(|(i, _)| i)
        .collect();
    let worst = |f: fn(&Check) -> f64| full.iter().map(f).fold(0.0, f64::max);
    out.bounds.push(Bound {
        constraint: Constraint::Travel,
        value: travels.iter().map(|t| t.travel_ratio).fold(0.0, f64::max) * c.travel_limit,
        limit: c.travel_limit,
    });
    if c.delay_margin > 0.0 {
        // The value: the smallest delay margin of the screen's plants whose constraints the
        // search checks (the nominal one and the loop gain's extremes among them, up to 4
        // times the limit); below the limit when some plant of the set fails there.
        let margins: Vec<f64> = screen
            .par_iter()
            .filter(|(_, w)| w.constraints)
            .map(|(p, _)| {
                let cl = ClosedLoop::new(&p.matrices, k);
                simultaneous_delay_margin(&cl, DELAY_SEARCH * c.delay_margin)
            })
            .collect();
        let smallest = margins.into_iter().fold(f64::INFINITY, f64::min);
        let all_ok = full.iter().all(|x| x.delay_ok);
        out.bounds.push(Bound {
            constraint: Constraint::DelayMargin,
            value: if all_ok {
                smallest
            } else {
                smallest.min(0.999 * c.delay_margin)
            },
            limit: c.delay_margin,
        });
    }
    if c.sampling.is_some() {
        out.bounds.push(Bound {
            constraint: Constraint::Sampled,
            value: worst(|x| x.sampled_modulus),
            limit: 1.0,
        });
    }
    if c.unmodelled.is_some() {
        out.bounds.push(Bound {
            constraint: Constraint::Unmodelled,
            value: worst(|x| x.small_gain),
            limit: 1.0,
        });
    }
    out.mu_due = failing.is_empty() && out.travel.is_empty();
    if out.mu_due && with_mu {
        let (bound, curve) = mu_bound(config, set, k)?;
        out.bounds.push(bound);
        out.mu = curve;
    }
    Ok(out)
}

/// The full check's last stage, mu over the set (the dearest check, made once everything
/// else passes): the bound at [`MU_LIMIT`] when the upper bound reaches that at a frequency
/// of mu's grid (or the loop has a pole on it), else 0; with the whole curve
/// ([`super::mu_curve`], the refined peaks included), which the assessment of the design
/// then reuses instead of computing it again.
fn mu_bound(
    config: &Config,
    set: &UncertaintySet,
    k: &Controller,
) -> Result<(Bound, Option<MuCurve>), DesignError> {
    let lft = Lft::new(config, set, k)?;
    let grid = mu_grid(&lft)?;
    let (reaches, curve) = match mu_curve(&lft, &grid) {
        Ok(curve) => {
            let on_grid = |f: &f64| grid.binary_search_by(|g| g.total_cmp(f)).is_ok();
            let reaches = curve
                .grid
                .iter()
                .zip(&curve.upper)
                .any(|(f, u)| *u >= MU_LIMIT && on_grid(f));
            (reaches, Some(curve))
        }
        Err(MuCurveError::Pole(_)) => (true, None),
        Err(e) => return Err(e.into()),
    };
    let bound = Bound {
        constraint: Constraint::Mu,
        value: if reaches { MU_LIMIT } else { 0.0 },
        limit: MU_LIMIT,
    };
    Ok((bound, curve))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mu stage's verdict on both sides: the designed loop of the reference spec passes on
    /// the declared set (its peak is 0.53) and fails on one three times as wide.
    #[cfg(feature = "spec")]
    #[test]
    fn the_mu_stage_passes_the_designed_loop_and_fails_it_on_a_set_three_times_as_wide() {
        let text = include_str!("../../../../../specs/glimit.toml");
        let config = crate::spec::Spec::parse("glimit.toml", text)
            .unwrap()
            .resolve_with(&[])
            .unwrap();
        let nominal = Matrices::from_reference(&Reference::new(config.clone()).unwrap());
        let gains = Gains {
            position_hz: 0.0054,
            acceleration_hz: 34.0,
            leak_hz: 0.00349,
            cancellation: 0.709,
        };
        let k = Controller::design(&nominal, &gains, Loops::BOTH).unwrap();
        let at = |scale: f64| {
            let ranges = Ranges::default().scaled(scale);
            let set = UncertaintySet::new(ranges, config.umbilical_count(), config.module_count());
            mu_bound(&config, &set, &k).unwrap()
        };
        let (declared, curve) = at(1.0);
        let curve = curve.expect("no pole on the axis");
        assert!(
            !declared.violated() && curve.peak_upper < MU_LIMIT,
            "{declared:?}"
        );
        let (wide, curve) = at(3.0);
        let curve = curve.expect("no pole on the axis");
        assert!(wide.violated() && curve.peak_upper >= MU_LIMIT, "{wide:?}");
    }

    #[test]
    fn a_bound_says_when_it_is_the_search_end_and_by_how_much_it_breaks_its_limit() {
        let delay = |value| Bound {
            constraint: Constraint::DelayMargin,
            value,
            limit: 5e-3,
        };
        assert!(delay(DELAY_SEARCH * 5e-3).at_search_end());
        assert!(!delay(0.99 * DELAY_SEARCH * 5e-3).at_search_end());
        // Only the delay margin is searched to an end.
        let travel = |value| Bound {
            constraint: Constraint::Travel,
            value,
            limit: 1e-2,
        };
        assert!(!travel(DELAY_SEARCH * 1e-2).at_search_end());
        // 1.004e-2 against 1e-2 rounds to its limit in mm, and breaks it by 0.4 %.
        assert!((travel(1.004e-2).excess() - 4e-3).abs() < 1e-12);
        assert_eq!(travel(0.9e-2).excess(), 0.0);
        assert!((delay(4e-3).excess() - 0.2).abs() < 1e-12);
        assert_eq!(delay(6e-3).excess(), 0.0);
    }
}
