//! The default controller: the g-LIMIT architecture (an inner acceleration loop, an outer
//! centring loop, an optional cancellation of the modelled umbilical stiffness) with gains
//! chosen by the tool for the best nominal transmissibility *subject to* robust stability over
//! the declared set and the travel budget.
//!
//! The search is a grid over three design variables (cancellation fraction, position corner,
//! acceleration bandwidth); the fourth, the leak, is then the smallest of [`LEAK_HZ`] that
//! keeps the accelerometer-bias travel within half the limit (a larger leak forgets the bias
//! sooner, but takes the inertial damping away below its corner, so the smallest that meets
//! the budget isolates best). Candidates are ranked by their nominal margin to the g-LIMIT
//! goal (worst site, 0.01-10 Hz), counted up to [`ENOUGH_MARGIN_DB`]: beyond that the design
//! prefers the lower acceleration bandwidth, then the smaller cancellation (what demands less
//! of the actuators and of the model). In that order each candidate must have mu's upper
//! bound below [`MU_LIMIT`] over the whole set and keep every vertex (or, beyond 2^12
//! vertices, [`DESIGN_DRAWS`] Monte Carlo draws) stable; the first that passes is the
//! design.

use alloc::boxed::Box;
use alloc::string::String;
use alloc::vec::Vec;

use super::lft::{Lft, LftError};
use super::set::{Ranges, UncertaintySet};
use super::sweep::{Points, SweepError, monte_carlo, sweep, vertices};
use super::travel::{TravelBudget, bias_travel, travel};
use super::{MuCurve, MuCurveError, mu_curve, mu_grid, mu_reaches};
use crate::analysis::control::{ClosedLoop, ControlError, Controller, Gains, Loops};
use crate::analysis::freq::{SiteResponse, db, goal, log_grid, sites};
use crate::config::Config;
use crate::error::ModelError;
use crate::matrices::Matrices;
use crate::reference::Reference;

/// Nominal margin to the goal (dB) beyond which a candidate is "good enough" and the
/// search prefers gentler gains.
pub const ENOUGH_MARGIN_DB: f64 = 6.0;

/// The mu upper bound a design must stay below: 1 with 5 % to spare for what the LFT covers
/// only to first order (the centre of mass, and products of the mass with the others).
pub const MU_LIMIT: f64 = 0.95;

/// Monte Carlo draws a candidate must survive when the box has too many vertices.
pub const DESIGN_DRAWS: usize = 512;

/// Vertices drawn at random for the quick rejection before the full sweep.
const QUICK_DRAWS: usize = 64;

/// The seed of the design's Monte Carlo.
pub const DESIGN_SEED: u64 = 0x6c_696d_6974; // "limit"

/// The grid of the design search: cancellation fractions.
pub const CANCELLATION: [f64; 4] = [0.0, 0.25, 0.5, 0.75];
/// Position corners (Hz).
pub const POSITION_HZ: [f64; 6] = [0.002, 0.003, 0.004, 0.005, 0.006, 0.008];
/// Acceleration-loop bandwidths (Hz). Capped at 8 Hz on purpose: the nominal margin keeps
/// improving with bandwidth (a 16 Hz loop with 90 % cancellation reaches -0.4 dB on the
/// reference spec against -1.4 dB at 8 Hz), but the delay margin falls as 1/bandwidth
/// (31 ms at 8 Hz) and the loop must run sampled on a processor.
pub const ACCELERATION_HZ: [f64; 6] = [0.5, 1.0, 2.0, 3.0, 5.0, 8.0];
/// Leak corners (Hz), in increasing order: 1e-4 to 5e-2 at about 3 per decade.
pub const LEAK_HZ: [f64; 9] = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2];

/// A controller and the evidence that it is robust.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// The gains.
    pub gains: Gains,
    /// The controller (both loops).
    pub controller: Controller,
    /// The nominal margin to the goal (dB, worst site, 0.01-10 Hz).
    pub nominal_margin_db: f64,
    /// The travel budget on the nominal plant.
    pub travel: TravelBudget,
    /// mu over the set.
    pub mu: MuCurve,
    /// The vertex sweep (or the design's Monte Carlo) on the exact plants.
    pub sweep: super::Sweep,
    /// How many candidates were ranked.
    pub candidates: usize,
}

/// Why no design was found, or the search failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// No candidate is robustly stable (or within the travel budget) over the declared set.
    #[error(
        "no controller of the search grid is robustly stable over the declared set with the travel budget: {culprits}; the largest set that can be met is {largest:.0} % of the declared one (every range scaled about nominal)",
        culprits = if .culprits.is_empty() { String::from("no single parameter range is the cause, their combination is") } else { alloc::format!("{} alone make{} it impossible", .culprits.join(", "), if .culprits.len() == 1 { "s" } else { "" }) },
        largest = 100.0 * .largest
    )]
    Infeasible {
        /// The parameter ranges that, alone at their declared size, defeat every candidate.
        culprits: Vec<String>,
        /// The largest scale factor of the whole set that some candidate meets.
        largest: f64,
    },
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
    let t = SiteResponse::new(cl, &sites(config)).worst(&grid);
    grid.iter()
        .zip(t)
        .map(|(f, t)| db(goal(*f)) - db(t))
        .fold(f64::INFINITY, |a, b| {
            if b.is_nan() {
                f64::NEG_INFINITY
            } else {
                a.min(b)
            }
        })
}

/// What shows a candidate robust.
struct Evidence {
    mu: MuCurve,
    sweep: super::Sweep,
    travel: TravelBudget,
}

/// What a candidate shows: robust (with its evidence) or not.
enum Verdict {
    Robust(Box<Evidence>),
    Not,
}

fn assess(
    config: &Config,
    nominal: &Matrices,
    set: &UncertaintySet,
    gains: &Gains,
    travel_limit: f64,
) -> Result<Verdict, DesignError> {
    let k = Controller::design(nominal, gains, Loops::BOTH)?;
    // Unstable or not computable: not a candidate.
    let Ok(budget) = travel(nominal, &k) else {
        return Ok(Verdict::Not);
    };
    if budget.bias.peak > 0.5 * travel_limit {
        return Ok(Verdict::Not);
    }
    // A quick rejection first: each parameter alone at either bound, and a few vertices.
    let mut probes: Vec<Vec<f64>> = Vec::new();
    for j in 0..set.len() {
        for d in [-1.0, 1.0] {
            let mut delta = alloc::vec![0.0; set.len()];
            delta[j] = d;
            probes.push(set.at(&delta));
        }
    }
    probes.extend(
        monte_carlo(set, QUICK_DRAWS, DESIGN_SEED)
            .into_iter()
            .map(|p| {
                // Pushed out to the nearest vertex.
                let delta: Vec<f64> = p
                    .iter()
                    .zip(&set.bounds)
                    .map(|(v, [lo, hi])| if 2.0 * v >= lo + hi { 1.0 } else { -1.0 })
                    .collect();
                set.at(&delta)
            }),
    );
    // A closed loop whose eigenvalues cannot be computed is not shown stable: not a candidate.
    let stable = |points: &[Vec<f64>], kind| match sweep(config, set, &k, points, kind, &[], &[]) {
        Ok(s) => Ok(s.all_stable().then_some(s)),
        Err(SweepError::Eigen { .. }) => Ok(None),
        Err(e) => Err(e),
    };
    if stable(&probes, Points::Vertices)?.is_none() {
        return Ok(Verdict::Not);
    }
    let (points, kind) = match vertices(set) {
        Some(v) => (v, Points::Vertices),
        None => (
            monte_carlo(set, DESIGN_DRAWS, DESIGN_SEED),
            Points::MonteCarlo { seed: DESIGN_SEED },
        ),
    };
    let Some(s) = stable(&points, kind)? else {
        return Ok(Verdict::Not);
    };
    let lft = Lft::new(config, set, &k)?;
    let grid = mu_grid(&lft)?;
    match mu_reaches(&lft, &grid, MU_LIMIT) {
        Ok(false) => {}
        Ok(true) | Err(MuCurveError::Pole(_)) => return Ok(Verdict::Not),
        Err(e) => return Err(e.into()),
    }
    let mu = match mu_curve(&lft, &grid) {
        Ok(m) if m.peak_upper < MU_LIMIT => m,
        Ok(_) | Err(MuCurveError::Pole(_)) => return Ok(Verdict::Not),
        Err(e) => return Err(e.into()),
    };
    Ok(Verdict::Robust(Box::new(Evidence {
        mu,
        sweep: s,
        travel: budget,
    })))
}

/// The smallest leak of [`LEAK_HZ`] whose bias travel is within `budget`, by bisection
/// (the travel falls as the leak grows), or `None` when even the largest leak exceeds it.
fn smallest_leak(
    nominal: &Matrices,
    gains: Gains,
    budget: f64,
) -> Result<Option<Gains>, DesignError> {
    let within = |leak_hz: f64| -> Result<bool, DesignError> {
        let g = Gains { leak_hz, ..gains };
        let k = Controller::design(nominal, &g, Loops::BOTH)?;
        Ok(bias_travel(nominal, &k).is_ok_and(|t| t.peak <= budget))
    };
    if !within(LEAK_HZ[LEAK_HZ.len() - 1])? {
        return Ok(None);
    }
    let (mut lo, mut hi) = (0usize, LEAK_HZ.len() - 1); // hi meets the budget
    if within(LEAK_HZ[0])? {
        hi = 0;
    }
    while hi > lo + 1 {
        let mid = (lo + hi) / 2;
        if within(LEAK_HZ[mid])? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some(Gains {
        leak_hz: LEAK_HZ[hi],
        ..gains
    }))
}

/// Every candidate of the grid that meets the travel budget, with its nominal margin, best
/// first.
fn ranked(
    config: &Config,
    nominal: &Matrices,
    travel_limit: f64,
) -> Result<Vec<(Gains, f64)>, DesignError> {
    let mut out = Vec::new();
    for &cancellation in &CANCELLATION {
        for &position_hz in &POSITION_HZ {
            for &acceleration_hz in &ACCELERATION_HZ {
                let gains = Gains {
                    position_hz,
                    acceleration_hz,
                    leak_hz: LEAK_HZ[0],
                    cancellation,
                };
                let Some(gains) = smallest_leak(nominal, gains, 0.5 * travel_limit)? else {
                    continue;
                };
                let k = Controller::design(nominal, &gains, Loops::BOTH)?;
                let cl = ClosedLoop::new(nominal, &k);
                let margin = nominal_margin(&cl, config);
                if margin.is_finite() {
                    out.push((gains, margin));
                }
            }
        }
    }
    out.sort_by(|(a, ma), (b, mb)| {
        let (ca, cb) = (ma.min(ENOUGH_MARGIN_DB), mb.min(ENOUGH_MARGIN_DB));
        cb.total_cmp(&ca)
            .then(a.acceleration_hz.total_cmp(&b.acceleration_hz))
            .then(a.cancellation.total_cmp(&b.cancellation))
            .then(mb.total_cmp(ma))
    });
    Ok(out)
}

/// The first robust candidate of `ranked` over `set`, with its evidence.
fn first_robust(
    config: &Config,
    nominal: &Matrices,
    set: &UncertaintySet,
    ranked: &[(Gains, f64)],
    travel_limit: f64,
    limit: usize,
) -> Result<Option<(Gains, f64, Box<Evidence>)>, DesignError> {
    for (gains, margin) in ranked.iter().take(limit) {
        if let Verdict::Robust(e) = assess(config, nominal, set, gains, travel_limit)? {
            return Ok(Some((*gains, *margin, e)));
        }
    }
    Ok(None)
}

/// Designs the default controller for `config` over the set of `ranges`.
pub fn design(config: &Config, ranges: &Ranges) -> Result<Design, DesignError> {
    let nominal = Matrices::from_reference(&Reference::new(config.clone())?);
    let set = UncertaintySet::new(*ranges, config.umbilical_count(), config.module_count());
    let ranked = ranked(config, &nominal, ranges.travel_limit)?;
    if let Some((gains, margin, e)) = first_robust(
        config,
        &nominal,
        &set,
        &ranked,
        ranges.travel_limit,
        usize::MAX,
    )? {
        let Evidence { mu, sweep, travel } = *e;
        return Ok(Design {
            controller: Controller::design(&nominal, &gains, Loops::BOTH)?,
            gains,
            nominal_margin_db: margin,
            travel,
            mu,
            sweep,
            candidates: ranked.len(),
        });
    }
    // Infeasible: which ranges alone defeat the search, and how much of the set can be met.
    const PROBE: usize = 4; // the best-ranked candidates tried per probe
    let mut culprits = Vec::new();
    let zero = ranges.scaled(0.0);
    let alone: [(&str, Ranges); 5] = [
        (
            "the umbilical stiffness range",
            Ranges {
                stiffness: ranges.stiffness,
                ..zero
            },
        ),
        (
            "the umbilical damping range",
            Ranges {
                damping: ranges.damping,
                ..zero
            },
        ),
        (
            "the actuator gain range",
            Ranges {
                actuator_gain: ranges.actuator_gain,
                ..zero
            },
        ),
        (
            "the mass range",
            Ranges {
                mass: ranges.mass,
                ..zero
            },
        ),
        (
            "the centre-of-mass offset",
            Ranges {
                cm_offset: ranges.cm_offset,
                ..zero
            },
        ),
    ];
    for (name, r) in alone {
        let s = UncertaintySet::new(r, config.umbilical_count(), config.module_count());
        if first_robust(config, &nominal, &s, &ranked, ranges.travel_limit, PROBE)?.is_none() {
            culprits.push(String::from(name));
        }
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..5 {
        let mid = 0.5 * (lo + hi);
        let s = UncertaintySet::new(
            ranges.scaled(mid),
            config.umbilical_count(),
            config.module_count(),
        );
        if first_robust(config, &nominal, &s, &ranked, ranges.travel_limit, PROBE)?.is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Err(DesignError::Infeasible {
        culprits,
        largest: lo,
    })
}
