//! What the design asks of one controller on one plant: stability, the margin to the goal,
//! and each declared constraint that depends on the plant.

use alloc::vec::Vec;

use super::Constraints;
use crate::analysis::control::{ClosedLoop, Controller};
use crate::analysis::eigen::RealSchur;
use crate::analysis::freq::{Site, SiteResponse, db, goal};
use crate::analysis::noise::Plant;
use crate::analysis::robust::delay::stable_with_delay;
use crate::analysis::robust::travel::travel;
use crate::analysis::robust::unmodelled::small_gain;
use crate::analysis::sampled::{DiscreteLoop, Sampling};
use crate::analysis::stability::Stability;
use crate::matrices::Matrices;

/// A plant of the set, ready for the checks.
pub(super) struct Point {
    /// The parameter values.
    pub values: Vec<f64>,
    /// The model's matrices there.
    pub matrices: Matrices,
    /// The same as the sampled loop wants it.
    pub plant: Plant,
}

/// What one controller does on one plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Check {
    /// The closed loop's stability.
    pub stable: bool,
    /// The margin to the goal over the grid (dB, worst site); `-inf` when not stable.
    pub margin_db: f64,
    /// Whether the loop stays stable with every actuator delayed by the required margin.
    pub delay_ok: bool,
    /// The sampled loop's largest eigenvalue modulus (0 when not checked).
    pub sampled_modulus: f64,
    /// The unmodelled dynamics' small-gain bound (0 when not checked).
    pub small_gain: f64,
    /// The larger of the two travels over the limit (`peak / limit`; 0 when not checked).
    pub travel_ratio: f64,
}

/// How much closer to its limit than the full check the search holds a constraint (the
/// back-off): the delay 10 % longer, the small-gain bound and the travel 5 % below their
/// limits. The search sees a few plants, the full check every vertex; a candidate at the
/// very edge of the screen's constraints would fail at the vertex next to it.
pub(super) const SEARCH_BACKOFF: Backoff = Backoff {
    delay: 1.1,
    small_gain: 0.95,
    travel: 0.95,
};

/// No back-off: the full check's limits.
pub(super) const NO_BACKOFF: Backoff = Backoff {
    delay: 1.0,
    small_gain: 1.0,
    travel: 1.0,
};

/// Factors on the constraints' limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Backoff {
    /// On the delay a loop must take.
    pub delay: f64,
    /// On the small-gain bound's limit 1.
    pub small_gain: f64,
    /// On the travel limit.
    pub travel: f64,
}

impl Check {
    /// How far from meeting every constraint (0 when it meets them all), with the limits
    /// scaled by `backoff` (the delay was checked at its own).
    pub fn violation(&self, backoff: &Backoff) -> f64 {
        if !self.stable {
            return 10.0;
        }
        let mut v = 0.0;
        if !self.delay_ok {
            v += 1.0;
        }
        if self.sampled_modulus >= 1.0 {
            v += 1.0 + 100.0 * (self.sampled_modulus - 1.0);
        }
        // In logarithms: however far a candidate is from a limit, a step towards it counts
        // (a 14 mm travel against a 0.1 mm limit is still better at 7 mm).
        if self.small_gain >= backoff.small_gain {
            v += 1.0 + libm::log(self.small_gain / backoff.small_gain).min(100.0);
        }
        if self.travel_ratio > backoff.travel {
            v += libm::log(self.travel_ratio / backoff.travel).min(100.0);
        }
        v
    }
}

impl Check {
    /// A plant a stage did not check (it stopped at an earlier failure): passing.
    pub fn unchecked() -> Check {
        Check {
            stable: true,
            margin_db: f64::INFINITY,
            delay_ok: true,
            sampled_modulus: 0.0,
            small_gain: 0.0,
            travel_ratio: 0.0,
        }
    }
}

/// The margin to the goal (dB) of `t` (worst site per frequency of `grid`).
pub(super) fn margin(grid: &[f64], t: &[f64]) -> f64 {
    grid.iter()
        .zip(t)
        .map(|(f, t)| {
            if t.is_finite() {
                db(goal(*f)) - db(*t)
            } else {
                f64::NEG_INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The sampling a candidate is checked at: the declared one, prewarped at `prewarp_hz` (a
/// g-LIMIT candidate's acceleration bandwidth, as [`crate::spec::Spec::sampling`] does for
/// the report; the declared prewarping for another controller: `None`).
pub(super) fn sampling_for(base: &Sampling, prewarp_hz: Option<f64>) -> Sampling {
    Sampling {
        prewarp_hz: prewarp_hz.or(base.prewarp_hz),
        ..*base
    }
    .at_rate(base.sample_hz)
}

/// Which of the checks to make besides stability and the margin (on an empty grid, no
/// margin: `+inf`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Which {
    /// The delay, sampled-loop and unmodelled-dynamics checks.
    pub constraints: bool,
    /// The travel (two step responses: the dearest check).
    pub travel: bool,
    /// The closed loop is known stable (the full check's first stage showed it for every
    /// plant): its eigenvalues are not computed again.
    pub stable_known: bool,
}

/// What every check of one stage shares.
pub(super) struct Context<'a> {
    /// The constraints.
    pub constraints: &'a Constraints,
    /// The sites of the transmissibility.
    pub sites: &'a [Site],
    /// The margin's frequencies (empty: no margin).
    pub grid: &'a [f64],
    /// The limits' back-off.
    pub backoff: &'a Backoff,
}

/// Checks `k` (its sampled form prewarped at `prewarp_hz`, [`sampling_for`]) on `p`.
pub(super) fn check(
    p: &Point,
    k: &Controller,
    prewarp_hz: Option<f64>,
    at: &Context<'_>,
    which: Which,
) -> Check {
    let Context {
        constraints,
        sites,
        grid,
        backoff,
    } = *at;
    let cl = ClosedLoop::new(&p.matrices, k);
    // One Schur form for the eigenvalues and the margin's response.
    let schur = (!which.stable_known)
        .then(|| RealSchur::new(&cl.a).ok())
        .flatten();
    let stable = which.stable_known
        || schur
            .as_ref()
            .is_some_and(|s| Stability::of(&s.eigenvalues).is_stable());
    let mut out = Check {
        stable,
        margin_db: f64::NEG_INFINITY,
        delay_ok: false,
        sampled_modulus: 0.0,
        small_gain: 0.0,
        travel_ratio: 0.0,
    };
    if !stable {
        return out;
    }
    if !grid.is_empty() {
        out.margin_db = margin(
            grid,
            &SiteResponse::with_schur(&cl, sites, schur.as_ref()).worst(grid),
        );
    } else {
        out.margin_db = f64::INFINITY;
    }
    if which.travel {
        out.travel_ratio = travel(&p.matrices, k).map_or(f64::INFINITY, |t| {
            t.bias.peak.max(t.base.peak) / constraints.travel_limit
        });
    }
    if !which.constraints {
        out.delay_ok = true;
        return out;
    }
    let delay = constraints.delay_margin * backoff.delay;
    out.delay_ok = delay <= 0.0 || stable_with_delay(&cl, delay);
    if let Some(s) = &constraints.sampling {
        let outputs = nalgebra::DMatrix::identity(p.plant.c_a.nrows(), p.plant.c_a.nrows());
        out.sampled_modulus =
            DiscreteLoop::new(&p.plant, k, &sampling_for(s, prewarp_hz), &outputs)
                .and_then(|l| l.stability())
                .map_or(f64::INFINITY, |s| s.max_modulus);
    }
    if let Some(w) = &constraints.unmodelled {
        out.small_gain = small_gain(&cl, w).0;
    }
    out
}
