//! The sampled-data loop of the report's controller ([`crate::analysis::sampled`]): its
//! stability at the spec's rate, its distance from the continuous loop, and the slowest
//! rate that keeps every plant of the set stable, with the policy that decides when that
//! search is pointless.

use crate::analysis::control::{ClosedLoop, Controller};
use crate::analysis::eigen::eigenvalues;
use crate::analysis::freq::{refined_grid, resonances};
use crate::analysis::robust::{Assessment, UncertaintySet};
use crate::analysis::sampled::{
    Comparison, DiscreteLoop, RateSearch, SampledError, Sampling, Stability, compare,
    slowest_robust_rate,
};
use crate::config::Config;
use crate::matrices::Matrices;

/// The lowest rate the slowest-robust-rate search probes (Hz).
pub const RATE_FLOOR_HZ: f64 = 1.0;

/// The top of the rate search (Hz), unless the configured rate is higher: ten times the
/// default 2 kHz.
pub const RATE_TOP_HZ: f64 = 20_000.0;

/// Points per decade of the sampled comparison's grid (before the points added around each
/// lightly damped mode).
const SAMPLED_POINTS_PER_DECADE: usize = 20;

/// The lowest frequency of the sampled comparison (Hz), as the other frequency plots.
pub const SAMPLED_LO_HZ: f64 = 1e-3;

/// How close to 1 a largest eigenvalue modulus is beyond the resolution of a 40-odd-state
/// eigenvalue problem (a slow pole at a very fast rate: `e^(lambda T)` within rounding of 1).
pub const UNRESOLVED: f64 = 1e-9;

/// What the rate search is to do.
#[derive(Clone, Copy, Debug)]
pub enum Search<'a> {
    /// No search (`glimit freq`).
    No,
    /// Search over this set.
    Over(&'a UncertaintySet),
    /// Asked for, but pointless.
    Skip(RateSkip),
}

/// Why the rate search was not run although asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RateSkip {
    /// The continuous nominal closed loop is unstable.
    NominalUnstable,
    /// Some vertices are unstable in continuous time, which sampling faster only
    /// approaches.
    UnstableVertices {
        /// How many are unstable.
        unstable: usize,
        /// Of how many.
        count: usize,
    },
}

impl<'a> Search<'a> {
    /// The rate search of `glimit report` for an assessment: over its set, unless the
    /// continuous loop is already unstable at the nominal plant or at a vertex (sampling
    /// fast only tends to the continuous loop, so no rate would keep every vertex stable,
    /// and the search would climb to its top probing the whole set at every step).
    pub fn for_assessment(a: &'a Assessment) -> Search<'a> {
        if !a.nominal_stability.is_stable() {
            return Search::Skip(RateSkip::NominalUnstable);
        }
        match &a.vertices {
            Some(v) if v.stable < v.count => Search::Skip(RateSkip::UnstableVertices {
                unstable: v.count - v.stable,
                count: v.count,
            }),
            _ => Search::Over(&a.set),
        }
    }
}

/// The sampled-data loop of one controller.
#[derive(Clone, Debug)]
pub struct SampledLoop {
    /// The sampling (the spec's `[control]` keys over the defaults).
    pub sampling: Sampling,
    /// The nominal discrete loop's stability.
    pub stability: Result<Stability, SampledError>,
    /// The comparison with the continuous loop (when the discrete loop is stable).
    pub comparison: Option<Result<Comparison, SampledError>>,
    /// The slowest rate stable over the set, when searched.
    pub rate: Option<Result<RateSearch, SampledError>>,
    /// Why the search was not run, when it was asked for and is pointless.
    pub skipped: Option<RateSkip>,
    /// The search's range (Hz).
    pub range: [f64; 2],
}

impl SampledLoop {
    /// The sampled loop of `k` around `m` at `sampling`, compared with the continuous one
    /// (no rate search yet: [`SampledLoop::search`]).
    pub fn new(config: &Config, m: &Matrices, k: &Controller, sampling: Sampling) -> SampledLoop {
        let stability =
            DiscreteLoop::of_model(config, m, k, &sampling).and_then(|dl| dl.stability());
        let comparison = match &stability {
            Ok(st) if st.stable() => {
                let grid = eigenvalues(&ClosedLoop::new(m, k).a)
                    .map(|eig| {
                        refined_grid(
                            SAMPLED_LO_HZ,
                            0.999 * sampling.nyquist_hz(),
                            SAMPLED_POINTS_PER_DECADE,
                            &resonances(&eig),
                        )
                    })
                    .map_err(SampledError::from);
                Some(grid.and_then(|grid| compare(config, m, k, &sampling, &grid)))
            }
            _ => None,
        };
        SampledLoop {
            sampling,
            stability,
            comparison,
            rate: None,
            skipped: None,
            range: [RATE_FLOOR_HZ, sampling.sample_hz.max(RATE_TOP_HZ)],
        }
    }

    /// Runs the rate search `search` asks for (none for [`Search::No`]) over
    /// [`SampledLoop::range`], replacing any earlier answer: with [`Search::Over`], the
    /// slowest rate at which every plant of the set stays stable, Tustin prewarped at
    /// `prewarp_hz` (the acceleration bandwidth) capped at a quarter of each rate.
    pub fn search(&mut self, config: &Config, k: &Controller, prewarp_hz: f64, search: Search<'_>) {
        // The search probes other rates: Tustin prewarped at the acceleration bandwidth
        // itself, capped at a quarter of each rate (not at the configured rate's cap).
        let unprewarped = Sampling {
            prewarp_hz: Some(prewarp_hz),
            ..self.sampling
        };
        (self.rate, self.skipped) = match search {
            Search::No => (None, None),
            Search::Skip(why) => (None, Some(why)),
            Search::Over(set) => (
                Some(slowest_robust_rate(
                    config,
                    set,
                    k,
                    &unprewarped,
                    self.range,
                )),
                None,
            ),
        };
    }

    /// Whether the nominal discrete loop's verdict is resolved: its largest eigenvalue
    /// modulus is farther than [`UNRESOLVED`] from the unit circle (`None` without one).
    pub fn stability_resolved(&self) -> Option<bool> {
        self.stability
            .as_ref()
            .ok()
            .map(|st| (st.max_modulus - 1.0).abs() >= UNRESOLVED)
    }

    /// Whether the rate search's answer is resolved: the largest modulus at the rate it
    /// found is farther than [`UNRESOLVED`] from the unit circle (`None` without one).
    pub fn rate_resolved(&self) -> Option<bool> {
        match &self.rate {
            Some(Ok(r)) => Some((r.stable_worst.0 - 1.0).abs() >= UNRESOLVED),
            _ => None,
        }
    }
}
