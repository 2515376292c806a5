//! Robustness: the TM's section 4 uncertainty used for what it was derived for.
//!
//! - [`set`]: the uncertainty set a spec declares (`[robustness]`) and the exact plant at
//!   any point of it;
//! - [`lft`]: the closed loop as a linear fractional transformation over that set;
//! - [`mu`]: bounds on the structured singular value of the LFT, frequency by frequency;
//! - [`sweep`]: every vertex of the box, or a seeded Monte Carlo, on the exact plants;
//! - [`margins`]: gain, phase, disk and delay margins with the loop broken at each actuator;
//! - [`travel`]: the travel budget (accelerometer bias, quasi-steady base acceleration);
//! - [`mod@assess`]: everything the report says about one controller, and its verdict;
//! - [`mod@design`]: the default controller, chosen for the best nominal transmissibility
//!   subject to robust stability over the set and the travel budget.

pub mod assess;
pub mod delay;
pub mod design;
pub mod lft;
pub mod margins;
pub mod mu;
pub mod set;
pub mod sweep;
pub mod travel;
pub mod unmodelled;

use alloc::vec::Vec;

pub use assess::{AssessStage, Assessment, Verdict, assess, assess_controller, assess_observed};
pub use design::{Constraints, Design, DesignError, design};
pub use lft::Lft;
pub use set::{Parameter, Ranges, UncertaintySet};
pub use sweep::{Points, Sweep};
pub use travel::TravelBudget;

use crate::analysis::freq::{log_grid, refined_grid, resonances};

/// The structured singular value of an LFT over a frequency grid.
#[derive(Clone, Debug, PartialEq)]
pub struct MuCurve {
    /// Frequencies (Hz), 0 included.
    pub grid: Vec<f64>,
    /// The upper bound at each frequency.
    pub upper: Vec<f64>,
    /// The lower bound at each frequency.
    pub lower: Vec<f64>,
    /// Where the upper bound peaks (Hz).
    pub peak_hz: f64,
    /// The peak upper bound; the robust stability margin is its inverse.
    pub peak_upper: f64,
    /// The lower bound at the peak frequency.
    pub peak_lower: f64,
    /// The destabilising perturbation of the lower bound at the peak:
    /// `det(I - M(j w) delta) = 0`, `sigma_max(delta) = 1 / peak_lower`.
    pub delta: nalgebra::DMatrix<nalgebra::Complex<f64>>,
}

impl MuCurve {
    /// The robust stability margin `1 / max mu` (the factor by which the whole set can grow
    /// before a destabilising point enters it); infinite when mu is zero everywhere.
    pub fn margin(&self) -> f64 {
        1.0 / self.peak_upper
    }

    /// The real direction of the destabilising perturbation, normalised to the box
    /// (`max |delta_j| = 1`): the real part of each block's mean diagonal entry.
    pub fn direction(&self, blocks: &[usize]) -> Vec<f64> {
        let mut out = Vec::with_capacity(blocks.len());
        let mut k = 0;
        for r in blocks {
            // A block of size 0 (a parameter with no effect) has no direction.
            let mean = if *r == 0 {
                0.0
            } else {
                (k..k + r).map(|i| self.delta[(i, i)].re).sum::<f64>() / *r as f64
            };
            out.push(mean);
            k += r;
        }
        let max = out.iter().map(|x| x.abs()).fold(0.0, f64::max);
        if max > 0.0 {
            for x in &mut out {
                *x /= max;
            }
        }
        out
    }
}

/// Why mu could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MuCurveError {
    /// The bound computation failed at a frequency.
    #[error("mu at {hz} Hz: {source}")]
    Mu {
        /// The frequency.
        hz: f64,
        /// Why.
        source: mu::MuError,
    },
    /// The eigenvalues of the closed loop could not be computed.
    #[error(transparent)]
    Eigen(#[from] crate::analysis::eigen::EigenError),
    /// The nominal closed loop has a pole on the imaginary axis: mu is infinite there.
    #[error("the closed loop at the centre of the set has a pole on the imaginary axis at {0} Hz")]
    Pole(f64),
}

/// The frequency grid for mu: 0 Hz, 10 points per decade from 1e-4 to 100 Hz, and each
/// closed-loop resonance and its peak frequency; [`mu_curve`] then refines around the peaks.
pub fn mu_grid(lft: &Lft) -> Result<Vec<f64>, MuCurveError> {
    let eig = crate::analysis::eigen::eigenvalues(&lft.a)?;
    let mut grid = alloc::vec![0.0];
    grid.extend(log_grid(1e-4, 1e2, 10));
    for (f, z) in resonances(&eig) {
        grid.push(f);
        grid.push(f * libm::sqrt((1.0 - 2.0 * z * z).max(0.0)));
    }
    grid.retain(|f| f.is_finite() && *f <= 1e2);
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    Ok(grid)
}

/// The local maxima of the upper bound refined, per peak, by this many golden-section steps
/// (the bracket, a tenth of a decade, shrinks to 1e-4 decade).
const PEAK_REFINEMENT: usize = 14;
/// How many of the highest local maxima are refined.
const PEAKS_REFINED: usize = 2;

/// The upper bound alone at one frequency (the golden-section search needs no lower bound).
fn upper_at(lft: &Lft, hz: f64, warm: &[f64]) -> Result<f64, MuCurveError> {
    let m = lft.m(hz).ok_or(MuCurveError::Pole(hz))?;
    mu::upper_bound(&m, &lft.blocks, Some(warm))
        .map(|(u, _)| u)
        .map_err(|source| MuCurveError::Mu { hz, source })
}

/// mu's bounds at one frequency.
fn mu_at(lft: &Lft, hz: f64, warm: Option<&[f64]>) -> Result<mu::MuBounds, MuCurveError> {
    let m = lft.m(hz).ok_or(MuCurveError::Pole(hz))?;
    mu::bounds(&m, &lft.blocks, warm).map_err(|source| MuCurveError::Mu { hz, source })
}

/// Bounds on a contiguous run of frequencies, each warm-started from the previous one.
fn mu_run(lft: &Lft, grid: &[f64]) -> Result<Vec<mu::MuBounds>, MuCurveError> {
    let mut out: Vec<mu::MuBounds> = Vec::with_capacity(grid.len());
    for &hz in grid {
        let warm = out.last().map(|b| b.scaling.clone());
        out.push(mu_at(lft, hz, warm.as_deref())?);
    }
    Ok(out)
}

/// Golden-section search for the maximum of the upper bound between `lo` and `hi` Hz; the
/// bounds at the maximum found.
fn refine(lft: &Lft, lo: f64, hi: f64, warm: &[f64]) -> Result<(f64, mu::MuBounds), MuCurveError> {
    // On log f, except next to 0 Hz.
    type Map = fn(f64) -> f64;
    let (to, from): (Map, Map) = if lo > 0.0 {
        (libm::log, libm::exp)
    } else {
        (|x| x, |x| x)
    };
    let r = 0.5 * (libm::sqrt(5.0) - 1.0);
    let (mut a, mut b) = (to(lo), to(hi));
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let mut fc = upper_at(lft, from(c), warm)?;
    let mut fd = upper_at(lft, from(d), warm)?;
    for _ in 0..PEAK_REFINEMENT {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = upper_at(lft, from(c), warm)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = upper_at(lft, from(d), warm)?;
        }
    }
    let hz = if fc > fd { from(c) } else { from(d) };
    Ok((hz, mu_at(lft, hz, Some(warm))?))
}

/// Whether mu's upper bound reaches `limit` anywhere on `grid`: upper bounds only, in
/// parallel, stopping as soon as one frequency reaches it (the design's quick rejection).
pub fn mu_reaches(lft: &Lft, grid: &[f64], limit: f64) -> Result<bool, MuCurveError> {
    use core::sync::atomic::{AtomicBool, Ordering};
    use rayon::prelude::*;
    if lft.channels() == 0 {
        return Ok(0.0 >= limit);
    }
    let reached = AtomicBool::new(false);
    let runs = rayon::current_num_threads().clamp(1, grid.len().max(1));
    let size = grid.len().div_ceil(runs).max(1);
    grid.par_chunks(size)
        .try_for_each(|run| -> Result<(), MuCurveError> {
            let mut warm: Option<Vec<f64>> = None;
            for &hz in run {
                if reached.load(Ordering::Relaxed) {
                    return Ok(());
                }
                let m = lft.m(hz).ok_or(MuCurveError::Pole(hz))?;
                let (u, d) = mu::upper_bound(&m, &lft.blocks, warm.as_deref())
                    .map_err(|source| MuCurveError::Mu { hz, source })?;
                if u >= limit {
                    reached.store(true, Ordering::Relaxed);
                    return Ok(());
                }
                warm = Some(d);
            }
            Ok(())
        })?;
    Ok(reached.load(Ordering::Relaxed))
}

/// Upper and lower bounds of mu over `grid` (in parallel over contiguous runs, each
/// frequency warm-started from the previous one), then the highest local maxima of the
/// upper bound refined by golden-section search and added to the curve.
pub fn mu_curve(lft: &Lft, grid: &[f64]) -> Result<MuCurve, MuCurveError> {
    use rayon::prelude::*;
    let n = lft.channels();
    if n == 0 || grid.is_empty() {
        // A set of one point: nothing to perturb, mu = 0.
        return Ok(MuCurve {
            grid: grid.to_vec(),
            upper: alloc::vec![0.0; grid.len()],
            lower: alloc::vec![0.0; grid.len()],
            peak_hz: grid.first().copied().unwrap_or(0.0),
            peak_upper: 0.0,
            peak_lower: 0.0,
            delta: nalgebra::DMatrix::zeros(n, n),
        });
    }
    let runs = rayon::current_num_threads().clamp(1, grid.len());
    let size = grid.len().div_ceil(runs);
    let chunks: Vec<Vec<mu::MuBounds>> = grid
        .par_chunks(size)
        .map(|run| mu_run(lft, run))
        .collect::<Result<_, _>>()?;
    let mut points: Vec<(f64, mu::MuBounds)> = grid
        .iter()
        .copied()
        .zip(chunks.into_iter().flatten())
        .collect();
    // The highest local maxima, refined between their neighbours.
    let mut maxima: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let u = points[i].1.upper;
            (i == 0 || points[i - 1].1.upper <= u)
                && (i + 1 == points.len() || points[i + 1].1.upper <= u)
        })
        .collect();
    maxima.sort_by(|&i, &j| points[j].1.upper.total_cmp(&points[i].1.upper));
    maxima.truncate(PEAKS_REFINED);
    let refined: Vec<(f64, mu::MuBounds)> = maxima
        .par_iter()
        .map(|&i| {
            let lo = points[i.saturating_sub(1)].0;
            let hi = points[(i + 1).min(points.len() - 1)].0;
            refine(lft, lo, hi, &points[i].1.scaling)
        })
        .collect::<Result<_, _>>()?;
    points.extend(refined);
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let best = points
        .iter()
        .max_by(|a, b| a.1.upper.total_cmp(&b.1.upper))
        .cloned()
        .ok_or(MuCurveError::Pole(f64::NAN))?;
    Ok(MuCurve {
        grid: points.iter().map(|p| p.0).collect(),
        upper: points.iter().map(|p| p.1.upper).collect(),
        lower: points.iter().map(|p| p.1.lower).collect(),
        peak_hz: best.0,
        peak_upper: best.1.upper,
        peak_lower: best.1.lower,
        delta: best.1.delta,
    })
}

/// The default frequency grid of transmissibility envelopes: 20 points per decade from
/// 1 mHz to 100 Hz (101 points), plus the resonances of the nominal loops.
pub fn envelope_grid(resonances: &[(f64, f64)]) -> Vec<f64> {
    let base = log_grid(1e-3, 1e2, 20);
    if resonances.is_empty() {
        base
    } else {
        refined_grid(1e-3, 1e2, 20, resonances)
    }
}
