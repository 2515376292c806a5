//! Sweeps of the exact perturbed plants: every vertex of the box, or a seeded Monte Carlo
//! inside it. Each point is a re-evaluated model (not the first-order LFT), closed with the
//! same controller; the sweep reports how many closed loops are stable, the worst largest
//! real part, and the envelope (max over the stable draws) of the worst site's
//! transmissibility.

use alloc::vec::Vec;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::set::UncertaintySet;
use crate::analysis::control::{ClosedLoop, Controller};
use crate::analysis::eigen::{EigenError, RealSchur, spectral_abscissa};
use crate::analysis::freq::{Site, SiteResponse};
use crate::analysis::stability::Stability;
use crate::config::Config;
use crate::error::ModelError;

/// Vertices are enumerated when there are at most this many (2^12); beyond, the Monte
/// Carlo stands in for them.
pub const MAX_VERTICES: usize = 4096;

/// Which points a sweep visited.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Points {
    /// Every vertex of the box (2^k).
    Vertices,
    /// Uniform draws in the box from a seed.
    MonteCarlo {
        /// The seed: draw `i` comes from ChaCha8 stream `i` of this seed, so a sweep is the
        /// same on any number of threads.
        seed: u64,
    },
}

/// The outcome of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// How the points were chosen.
    pub points: Points,
    /// How many closed loops were evaluated.
    pub count: usize,
    /// How many of them are stable ([`crate::analysis::stability`]'s rule).
    pub stable: usize,
    /// The largest real part over every draw (1/s).
    pub worst_abscissa: f64,
    /// The parameter values of that draw.
    pub worst: Vec<f64>,
    /// The frequencies of [`Sweep::envelope`] (Hz); empty when none were asked for.
    pub grid: Vec<f64>,
    /// Max over the stable draws of the worst site's largest singular value of the
    /// transmissibility, per frequency.
    pub envelope: Vec<f64>,
}

impl Sweep {
    /// Whether every closed loop of the sweep is stable.
    pub fn all_stable(&self) -> bool {
        self.stable == self.count
    }
}

/// Why a sweep failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A point of the box has no model.
    #[error("the plant at {at} cannot be built: {source}")]
    Model {
        /// The point, described.
        at: alloc::string::String,
        /// Why.
        source: ModelError,
    },
    /// A closed loop's eigenvalues could not be computed.
    #[error("the closed loop at {at}: {source}")]
    Eigen {
        /// The point, described.
        at: alloc::string::String,
        /// Why.
        source: EigenError,
    },
}

/// Every vertex of the box, or `None` when there are more than [`MAX_VERTICES`].
pub fn vertices(set: &UncertaintySet) -> Option<Vec<Vec<f64>>> {
    let k = set.len();
    if k >= usize::BITS as usize || (1usize << k) > MAX_VERTICES {
        return None;
    }
    Some(
        (0..1usize << k)
            .map(|bits| {
                let delta: Vec<f64> = (0..k)
                    .map(|j| if bits >> j & 1 == 1 { 1.0 } else { -1.0 })
                    .collect();
                set.at(&delta)
            })
            .collect(),
    )
}

/// `draws` points drawn uniformly in the box; draw `i` from ChaCha8 stream `i` of `seed`.
pub fn monte_carlo(set: &UncertaintySet, draws: usize, seed: u64) -> Vec<Vec<f64>> {
    (0..draws)
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i as u64);
            let delta: Vec<f64> = (0..set.len())
                .map(|_| rng.random_range(-1.0..=1.0))
                .collect();
            set.at(&delta)
        })
        .collect()
}

/// One point's outcome: the largest real part, whether it is stable, and, when stable and
/// asked for, the worst site's transmissibility on the grid.
fn evaluate(
    config: &Config,
    set: &UncertaintySet,
    controller: &Controller,
    values: &[f64],
    grid: &[f64],
    sites: &[Site],
) -> Result<(f64, bool, Vec<f64>), SweepError> {
    let plant = set
        .plant(config, values)
        .map_err(|source| SweepError::Model {
            at: set.describe(values),
            source,
        })?;
    let cl = ClosedLoop::new(&plant, controller);
    // One Schur form for the eigenvalues and the response.
    let schur = RealSchur::new(&cl.a).map_err(|source| SweepError::Eigen {
        at: set.describe(values),
        source,
    })?;
    let eig = &schur.eigenvalues;
    let abscissa = spectral_abscissa(eig);
    let stable = Stability::of(eig).is_stable();
    let t = if stable && !grid.is_empty() {
        SiteResponse::with_schur(&cl, sites, Some(&schur)).worst(grid)
    } else {
        Vec::new()
    };
    Ok((abscissa, stable, t))
}

/// Closes `controller` around the exact plant at each of `points` (in parallel) and
/// summarises; the transmissibility envelope is evaluated on `grid` at `sites`.
pub fn sweep(
    config: &Config,
    set: &UncertaintySet,
    controller: &Controller,
    points: &[Vec<f64>],
    kind: Points,
    grid: &[f64],
    sites: &[Site],
) -> Result<Sweep, SweepError> {
    let results: Vec<(f64, bool, Vec<f64>)> = points
        .par_iter()
        .map(|p| evaluate(config, set, controller, p, grid, sites))
        .collect::<Result<_, _>>()?;
    let mut envelope = alloc::vec![0.0f64; if grid.is_empty() { 0 } else { grid.len() }];
    let mut stable = 0;
    let mut worst = (f64::NEG_INFINITY, 0usize);
    for (i, (abscissa, is_stable, t)) in results.iter().enumerate() {
        // NaN compares false: a NaN abscissa cannot happen (eigenvalues() rejects it).
        if *abscissa > worst.0 {
            worst = (*abscissa, i);
        }
        if *is_stable {
            stable += 1;
            for (e, v) in envelope.iter_mut().zip(t) {
                *e = e.max(*v);
            }
        }
    }
    Ok(Sweep {
        points: kind,
        count: points.len(),
        stable,
        worst_abscissa: worst.0,
        worst: points.get(worst.1).cloned().unwrap_or_default(),
        grid: grid.to_vec(),
        envelope: if stable > 0 { envelope } else { Vec::new() },
    })
}
