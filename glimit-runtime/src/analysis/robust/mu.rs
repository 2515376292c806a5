//! The structured singular value `mu` of a complex matrix for a structure of full complex
//! blocks: an upper bound from optimal D-scaling, a lower bound from the power iteration, and
//! the perturbation that attains the lower bound.
//!
//! ## Convention
//!
//! The loop is `p = M q`, `q = Delta p`, with `Delta = blockdiag(Delta_1, ..., Delta_k)` and
//! each `Delta_i` a full complex `s_i x s_i` matrix (`s_1 + ... + s_k = n`, `M` is `n x n`).
//! The loop is singular when `det(I - M Delta) = 0`, and
//!
//! ```text
//! mu(M) = 1 / min { sigma_max(Delta) : det(I - M Delta) = 0 }    (0 if no Delta does it)
//! ```
//!
//! (Packard & Doyle, "The complex structured singular value", *Automatica* 29(1), 1993,
//! pp. 71-109; the bounds below are the ones of that paper for this structure.)
//!
//! ## Upper bound
//!
//! For every `D = blockdiag(d_1 I, ..., d_k I)` with `d_i > 0`, `D Delta D^-1 = Delta`, so
//! `mu(M) = mu(D M D^-1) <= sigma_max(D M D^-1)`. [`upper_bound`] minimises the right-hand
//! side over `D`. In `x = log d` the function is convex (Sezginer & Overton, "The largest
//! singular value of e^X A e^-X is convex on convex sets of commuting matrices", *IEEE Trans.
//! Automatic Control* 35(2), 1990), but not smooth where `sigma_max` is repeated, which is
//! typical at the optimum. It starts from the Perron scaling of the matrix of block norms
//! (whose value is at most the Perron root of that matrix: Safonov, "Stability margins of
//! diagonally perturbed multivariable feedback systems", *IEE Proc. D* 129(6), 1982), then
//! minimises
//! a smoothed maximum of the singular values,
//!
//! ```text
//! f_mu(x) = s_1 + mu log sum_j exp((s_j - s_1) / mu),    s_1 >= s_2 >= ... of D M D^-1,
//! ```
//!
//! with BFGS and a backtracking line search, the width `mu` shrinking by 100 per stage from
//! `1e-2 sigma` (`1e-4 sigma` from a warm start) to `1e-8 sigma`, each stage starting where
//! the last one ended. `f_mu` is smooth where singular values coalesce, and
//! `sigma_max <= f_mu <= sigma_max + mu log n`, so the last stage is within `1e-8 log n`
//! (relative) of the optimum, up to its own stopping tolerance. The gradient of a simple
//! singular value `s` with singular vectors `u`, `v` is `s (|u_i|^2 - |v_i|^2)`, the squared
//! norms over block `i`'s indices, and that of `f_mu` the softmax-weighted sum of those. The
//! bound returned is the least `sigma_max` evaluated.
//!
//! ## Lower bound
//!
//! For full blocks, `mu(M) = max rho(Delta_0 M)` over the block-diagonal `Delta_0` with
//! `sigma_max(Delta_0) <= 1`, and the maximum is attained by blocks of rank one (Packard &
//! Doyle 1993). For `Delta_0 = blockdiag(x_i y_i^H)` with unit `x_i`, `y_i`, the nonzero
//! eigenvalues of `M Delta_0` are those of the `k x k` matrix `G_ij = y_i^H M_ij x_j`; with
//! `lambda` the one of largest modulus, `Delta = Delta_0 / lambda` is block diagonal,
//! `sigma_max(Delta) = 1 / |lambda|` and `M Delta` has the eigenvalue 1, so
//! `det(I - M Delta) = 0` and `|lambda| <= mu(M)`. [`lower_bound`] finds the vectors with the
//! power iteration of Packard & Doyle (after Packard, Fan & Doyle, "A power method for the
//! structured singular value", *IEEE CDC* 1988): alternately
//!
//! ```text
//! beta a = M b,   z_i = (|w_i| / |a_i|) a_i,   beta w = M^H z,   b_i = (|a_i| / |w_i|) w_i,
//! ```
//!
//! whose fixed point has `x_i = b_i / |b_i|`, `y_i = a_i / |a_i|` and `lambda = beta`. The
//! perturbation is checked (`sigma_min(I - M Delta)` against `1e-8 (1 + ||M|| ||Delta||)`);
//! a candidate that fails is dropped for the next best one, down to the rank-one perturbation
//! from the top singular vectors and to the spectral-radius one, `Delta = I / lambda_max(M)`.
//!
//! Every iteration has a cap; the SVDs and Schur decompositions are nalgebra's capped ones,
//! and hitting a cap there is [`MuError::NoConvergence`].

use alloc::vec;
use alloc::vec::Vec;
use core::ops::Range;

use nalgebra::{Complex, DMatrix, DVector, Dyn, SVD, Schur};

/// A complex scalar.
type C64 = Complex<f64>;
/// A complex matrix.
type CMatrix = DMatrix<C64>;
/// A complex vector.
type CVector = DVector<C64>;

/// The cap on the total number of QR sweeps of one SVD: far above what a convergent
/// 40x40 problem needs (a few per singular value).
pub const SVD_MAX_ITERATIONS: usize = 10_000;

/// The cap on the QR sweeps of one Schur decomposition (the eigenvalues of the `k x k`
/// reduced matrix of the lower bound, or of `M` itself for the spectral-radius fallback).
pub const SCHUR_MAX_ITERATIONS: usize = 10_000;

/// The bound on `|log d_i|` (with `log d_k = 0`): scalings beyond `e^25` only approach an
/// infimum at infinity, which they then miss by `e^-25` relative.
pub const MAX_LOG_SCALING: f64 = 25.0;

/// The power-iteration cap of the lower bound, per start.
pub const POWER_MAX_ITERATIONS: usize = 500;

/// The power iteration stops when its gains change by less than this, relative, for three
/// steps.
const POWER_TOLERANCE: f64 = 1e-12;

/// The power iteration evaluates the bound of every this-many-th iterate (and of the last).
const CANDIDATE_INTERVAL: usize = 10;

/// The cap on BFGS iterations per smoothing stage of the upper bound.
pub const DESCENT_MAX_ITERATIONS: usize = 200;

/// The smoothing of the first stage of a cold start, relative to `sigma_max`.
const COLD_SMOOTHING: f64 = 1e-2;
/// The smoothing of the first stage from a warm start, relative to `sigma_max`.
const WARM_SMOOTHING: f64 = 1e-4;
/// The smoothing of the last stage, relative to `sigma_max`: its minimum is within
/// `1e-8 log n` (relative) of the optimum.
const FINAL_SMOOTHING: f64 = 1e-8;
/// A descent stage also counts a decrease below this fraction of its smoothing width as
/// stalled: the next, narrower stage refines it.
const STAGE_TOLERANCE: f64 = 1e-2;
/// The smoothing factor from one stage to the next.
const SMOOTHING_STEP: f64 = 0.01;
/// Singular values more than this many smoothing widths below the top carry no weight.
const SMOOTHING_CUTOFF: f64 = 40.0;
/// A descent stage ends when the projected gradient is this small relative to the value.
const GRADIENT_TOLERANCE: f64 = 1e-10;
/// A decrease this small relative to the value is a stalled iteration.
const STALL_TOLERANCE: f64 = 1e-13;
/// A descent stage ends after this many stalled iterations in a row.
const MAX_STALLS: usize = 3;
/// The longest step in `log d` a line search tries first.
const MAX_STEP: f64 = 4.0;
/// The halvings of one line search.
const LINE_SEARCH_HALVINGS: usize = 60;
/// The sufficient-decrease constant of the Armijo line search.
const ARMIJO: f64 = 1e-4;
/// The Perron-vector iteration cap (on the `k x k` matrix of block norms).
const PERRON_MAX_ITERATIONS: usize = 2_000;
/// The tolerance of the check `sigma_min(I - M Delta) <= tol (1 + ||M|| ||Delta||)`.
pub const SINGULARITY_TOLERANCE: f64 = 1e-8;

/// Both bounds on `mu(M)` and the perturbation that attains the lower one.
#[derive(Clone, Debug, PartialEq)]
pub struct MuBounds {
    /// `inf_D sigma_max(D M D^-1)` over `D = blockdiag(d_i I)`, `d_i > 0`, as attained at
    /// [`scaling`](Self::scaling): `mu(M) <= upper`. Never below [`lower`](Self::lower).
    pub upper: f64,
    /// The `d_i` of the upper bound, one per block, the last normalised to 1; a warm start
    /// for the next [`bounds`] or [`upper_bound`] of a nearby matrix.
    pub scaling: Vec<f64>,
    /// A lower bound from the power iteration: `lower <= mu(M)`, attained by
    /// [`delta`](Self::delta).
    pub lower: f64,
    /// A block-diagonal perturbation with `sigma_max(delta) = 1 / lower` and
    /// `det(I - M delta) = 0` (to `1e-8 (1 + ||M|| ||delta||)` in `sigma_min`); zero when
    /// `lower` is 0 (as for `M = 0`).
    pub delta: CMatrix,
}

/// Why the bounds could not be computed.
#[derive(thiserror::Error, Debug, Clone, Copy, PartialEq)]
pub enum MuError {
    /// The matrix or the warm start has non-finite entries (or the computation produced one).
    #[error("the matrix or the warm start has non-finite entries")]
    NonFinite,
    /// The matrix is not square, or the blocks do not add up to its size.
    #[error("the matrix is {rows}x{cols}, but the {blocks} blocks add up to {block_sum}")]
    Shape {
        /// The rows of the matrix.
        rows: usize,
        /// The columns of the matrix.
        cols: usize,
        /// The number of blocks.
        blocks: usize,
        /// The sum of the block sizes (saturating).
        block_sum: usize,
    },
    /// The warm start does not have one positive entry per block.
    #[error("the warm start has {got} entries for {blocks} blocks, or one that is not positive")]
    WarmStart {
        /// The number of blocks.
        blocks: usize,
        /// The number of warm-start entries.
        got: usize,
    },
    /// An SVD or a Schur decomposition hit its iteration cap; the text says which one.
    #[error("{0} did not converge")]
    NoConvergence(&'static str),
}

/// The upper bound `inf_D sigma_max(D M D^-1)` and the `d_i` (last one 1) that attain it.
///
/// `blocks` are the sizes of the full complex blocks, in order along the diagonal; `warm`
/// is an optional starting scaling (one positive entry per block, such as the
/// [`MuBounds::scaling`] of a nearby matrix); without it the search starts from the better
/// of `D = I` and the Perron scaling of the matrix of block norms, so the bound never
/// exceeds `sigma_max(M)` nor the Perron root of the block norms. The optimisation is
/// convex; see the [module documentation](self) for the method.
///
/// # Errors
///
/// [`MuError::Shape`] if `m` is not square or the blocks do not partition it,
/// [`MuError::NonFinite`] for a non-finite entry, [`MuError::WarmStart`] for a warm start of
/// the wrong length or with an entry that is not positive, and [`MuError::NoConvergence`] if
/// an SVD hits its cap.
pub fn upper_bound(
    m: &CMatrix,
    blocks: &[usize],
    warm: Option<&[f64]>,
) -> Result<(f64, Vec<f64>), MuError> {
    let structure = Structure::new(m, &nonempty(blocks))?;
    let warm = warm.map(|w| warm_log_scaling(w, &structure)).transpose()?;
    optimal_scaling(m, &structure, warm)
}

/// A lower bound on `mu(M)` and the block-diagonal perturbation `delta` that attains it:
/// `sigma_max(delta) = 1 / lower` and `det(I - M delta) = 0` (checked to
/// [`SINGULARITY_TOLERANCE`]` (1 + ||M|| ||delta||)` in `sigma_min(I - M delta)`).
///
/// The power iteration starts from the top two right singular vectors of `M` and of
/// `D M D^-1` with the Perron scaling `D`; [`bounds`] starts it from the optimal scaling
/// instead. `lower = 0` and `delta = 0` when no singular perturbation was found (as for
/// `M = 0`).
///
/// # Errors
///
/// As [`upper_bound`] (without the warm start), and [`MuError::NoConvergence`] if a Schur
/// decomposition hits its cap.
pub fn lower_bound(m: &CMatrix, blocks: &[usize]) -> Result<(f64, CMatrix), MuError> {
    let structure = Structure::new(m, &nonempty(blocks))?;
    if m.is_empty() {
        return Ok((0.0, CMatrix::zeros(0, 0)));
    }
    let perron = perron_log_scaling(m, &structure)?;
    structured_lower_bound(m, &structure, &perron)
}

/// Both bounds: [`upper_bound`] (from `warm`, if given), then [`lower_bound`] with the power
/// iteration started from the optimal scaling as well. The upper bound is raised to the
/// lower one in the rare case that rounding puts it below (they then agree to rounding).
///
/// # Errors
///
/// As [`upper_bound`] and [`lower_bound`].
pub fn bounds(m: &CMatrix, blocks: &[usize], warm: Option<&[f64]>) -> Result<MuBounds, MuError> {
    let structure = Structure::new(m, &nonempty(blocks))?;
    let warm = warm.map(|w| warm_log_scaling(w, &structure)).transpose()?;
    let (upper, scaling) = optimal_scaling(m, &structure, warm)?;
    let (lower, delta) = if m.is_empty() {
        (0.0, CMatrix::zeros(0, 0))
    } else {
        let x: Vec<f64> = scaling.iter().map(|&d| libm::log(d)).collect();
        structured_lower_bound(m, &structure, &x)?
    };
    Ok(MuBounds {
        upper: upper.max(lower),
        scaling,
        lower,
        delta,
    })
}

/// The blocks of nonzero size: a parameter with no effect on the loop (an umbilical of zero
/// stiffness has a stiffness block of rank 0) occupies no row of `M` and is left out of the
/// scaling (one entry per remaining block, as the warm start must be).
fn nonempty(blocks: &[usize]) -> Vec<usize> {
    blocks.iter().copied().filter(|b| *b > 0).collect()
}

/// Where the blocks sit along the diagonal.
#[derive(Clone, Debug)]
struct Structure {
    /// The indices of each block.
    ranges: Vec<Range<usize>>,
    /// The block of each index.
    owner: Vec<usize>,
}

impl Structure {
    /// The structure of `blocks` for `m`, which must be square, finite and of their total size.
    fn new(m: &CMatrix, blocks: &[usize]) -> Result<Self, MuError> {
        let block_sum = blocks.iter().fold(0usize, |s, &b| s.saturating_add(b));
        if !m.is_square() || block_sum != m.nrows() {
            return Err(MuError::Shape {
                rows: m.nrows(),
                cols: m.ncols(),
                blocks: blocks.len(),
                block_sum,
            });
        }
        if !m.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
            return Err(MuError::NonFinite);
        }
        let mut ranges = Vec::with_capacity(blocks.len());
        let mut owner = Vec::with_capacity(block_sum);
        for (i, &size) in blocks.iter().enumerate() {
            ranges.push(owner.len()..owner.len() + size);
            owner.extend(core::iter::repeat_n(i, size));
        }
        Ok(Self { ranges, owner })
    }

    /// The number of blocks.
    fn count(&self) -> usize {
        self.ranges.len()
    }

    /// The Euclidean norm of each block of `v`.
    fn block_norms(&self, v: &CVector) -> Vec<f64> {
        self.ranges
            .iter()
            .map(|r| v.rows_range(r.clone()).norm())
            .collect()
    }
}

/// The log-scaling of a warm start, normalised so that the last entry is 0.
fn warm_log_scaling(warm: &[f64], structure: &Structure) -> Result<Vec<f64>, MuError> {
    if warm.iter().any(|d| !d.is_finite()) {
        return Err(MuError::NonFinite);
    }
    if warm.len() != structure.count() || warm.iter().any(|&d| d <= 0.0) {
        return Err(MuError::WarmStart {
            blocks: structure.count(),
            got: warm.len(),
        });
    }
    Ok(normalised(warm.iter().map(|&d| libm::log(d)).collect()))
}

/// `x` shifted so that its last entry is 0, each entry clamped to [`MAX_LOG_SCALING`].
fn normalised(mut x: Vec<f64>) -> Vec<f64> {
    let last = x.last().copied().unwrap_or(0.0);
    for xi in &mut x {
        *xi = (*xi - last).clamp(-MAX_LOG_SCALING, MAX_LOG_SCALING);
    }
    x
}

/// The SVD of `a` (with the singular vectors if `vectors`), capped at [`SVD_MAX_ITERATIONS`].
fn svd(a: CMatrix, vectors: bool, what: &'static str) -> Result<SVD<C64, Dyn, Dyn>, MuError> {
    let svd = SVD::try_new(a, vectors, vectors, f64::EPSILON, SVD_MAX_ITERATIONS)
        .ok_or(MuError::NoConvergence(what))?;
    if svd.singular_values.iter().all(|s| s.is_finite()) {
        Ok(svd)
    } else {
        Err(MuError::NonFinite)
    }
}

/// The singular values of `a` (descending) and its singular vectors: `(s, U, V^H)`.
fn singular_triplets(
    a: CMatrix,
    what: &'static str,
) -> Result<(DVector<f64>, CMatrix, CMatrix), MuError> {
    let svd = svd(a, true, what)?;
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => Ok((svd.singular_values, u, v_t)),
        _ => Err(MuError::NoConvergence(what)),
    }
}

/// `D M D^-1` for `D = blockdiag(exp(x_i) I)`.
fn scaled(m: &CMatrix, structure: &Structure, x: &[f64]) -> CMatrix {
    let d: Vec<f64> = x.iter().map(|&xi| libm::exp(xi)).collect();
    let o = &structure.owner;
    CMatrix::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)] * (d[o[r]] / d[o[c]]))
}

/// `|z|`, without the overflow of `sqrt(re^2 + im^2)`.
fn modulus(z: C64) -> f64 {
    libm::hypot(z.re, z.im)
}

/// The eigenvalue of largest modulus of a square complex matrix (0 for an empty one).
fn dominant_eigenvalue(a: CMatrix, what: &'static str) -> Result<C64, MuError> {
    if a.nrows() <= 1 {
        return Ok(a.get((0, 0)).copied().unwrap_or_default());
    }
    let schur = Schur::try_new(a, f64::EPSILON, SCHUR_MAX_ITERATIONS)
        .ok_or(MuError::NoConvergence(what))?;
    let eigenvalues = schur.eigenvalues().ok_or(MuError::NoConvergence(what))?;
    if !eigenvalues
        .iter()
        .all(|l| l.re.is_finite() && l.im.is_finite())
    {
        return Err(MuError::NonFinite);
    }
    Ok(eigenvalues
        .iter()
        .copied()
        .max_by(|p, q| p.norm_sqr().total_cmp(&q.norm_sqr()))
        .unwrap_or_default())
}

// ---------------------------------------------------------------------------------------
// The upper bound.
// ---------------------------------------------------------------------------------------

/// The optimal scaling of a checked matrix, from `warm` (a log-scaling) or a cold start.
fn optimal_scaling(
    m: &CMatrix,
    structure: &Structure,
    warm: Option<Vec<f64>>,
) -> Result<(f64, Vec<f64>), MuError> {
    let k = structure.count();
    if m.is_empty() {
        return Ok((0.0, Vec::new()));
    }
    let mut search = Search::new(m, structure);
    let (start, smoothing) = match warm {
        Some(x) => (search.evaluate(x, 0.0)?, WARM_SMOOTHING),
        None if k == 1 => (search.evaluate(vec![0.0], 0.0)?, COLD_SMOOTHING),
        None => {
            let identity = search.evaluate(vec![0.0; k], 0.0)?;
            let perron = search.evaluate(perron_log_scaling(m, structure)?, 0.0)?;
            let start = if perron.sigma < identity.sigma {
                perron
            } else {
                identity
            };
            (start, COLD_SMOOTHING)
        }
    };
    if k > 1 && start.sigma > 0.0 {
        search.smoothed_descent(start, smoothing)?;
    }
    let (sigma, x) = search.best;
    Ok((sigma, x.iter().map(|&xi| libm::exp(xi)).collect()))
}

/// One evaluation of the (smoothed) objective.
#[derive(Clone, Debug)]
struct Point {
    /// The log-scaling, `x_k = 0`.
    x: Vec<f64>,
    /// `sigma_max(D M D^-1)`.
    sigma: f64,
    /// The smoothed maximum `s_1 + mu log sum_j exp((s_j - s_1) / mu)` (`sigma` for `mu = 0`).
    value: f64,
    /// Its gradient with respect to `x` (all `k` entries; the last is not a variable).
    gradient: Vec<f64>,
}

/// The minimisation of `sigma_max(D M D^-1)` over the log-scaling.
struct Search<'a> {
    /// The matrix.
    m: &'a CMatrix,
    /// Its blocks.
    structure: &'a Structure,
    /// The least `sigma_max` evaluated so far and its log-scaling.
    best: (f64, Vec<f64>),
}

impl<'a> Search<'a> {
    /// A search on `m` with nothing evaluated yet.
    fn new(m: &'a CMatrix, structure: &'a Structure) -> Self {
        Self {
            m,
            structure,
            best: (f64::INFINITY, vec![0.0; structure.count()]),
        }
    }

    /// The number of free variables (the last log-scaling is 0).
    fn dimension(&self) -> usize {
        self.structure.count() - 1
    }

    /// The objective smoothed with width `mu` (absolute) and its gradient at `x`.
    fn evaluate(&mut self, x: Vec<f64>, mu: f64) -> Result<Point, MuError> {
        let a = scaled(self.m, self.structure, &x);
        let (s, u, v_t) = singular_triplets(a, "the SVD of D M D^-1")?;
        let top = s[0];
        let weights: Vec<f64> = s
            .iter()
            .enumerate()
            .map_while(|(j, &sj)| match j {
                0 => Some(1.0),
                _ if mu > 0.0 && top - sj < SMOOTHING_CUTOFF * mu => {
                    Some(libm::exp((sj - top) / mu))
                }
                _ => None,
            })
            .collect();
        let total: f64 = weights.iter().sum();
        let mut gradient = vec![0.0; self.structure.count()];
        for (j, w) in weights.iter().enumerate() {
            let c = w / total * s[j];
            for (r, &i) in self.structure.owner.iter().enumerate() {
                gradient[i] += c * (u[(r, j)].norm_sqr() - v_t[(j, r)].norm_sqr());
            }
        }
        let value = if mu > 0.0 {
            top + mu * libm::log(total)
        } else {
            top
        };
        if top < self.best.0 {
            self.best = (top, x.clone());
        }
        Ok(Point {
            x,
            sigma: top,
            value,
            gradient,
        })
    }

    /// Minimise in stages of decreasing smoothing, from `relative * sigma` to
    /// [`FINAL_SMOOTHING`]` * sigma` (`sigma` that of `start`), by [`SMOOTHING_STEP`] a stage,
    /// keeping the BFGS inverse Hessian from one stage to the next.
    fn smoothed_descent(&mut self, start: Point, relative: f64) -> Result<(), MuError> {
        let scale = start.sigma;
        let mut relative = relative.max(FINAL_SMOOTHING);
        let mut here = start;
        let mut inverse_hessian = None;
        loop {
            let mu = relative * scale;
            here = self.evaluate(here.x, mu)?;
            here = self.descend(here, mu, &mut inverse_hessian)?;
            if relative <= FINAL_SMOOTHING * (1.0 + 1e-9) {
                return Ok(());
            }
            relative = (relative * SMOOTHING_STEP).max(FINAL_SMOOTHING);
        }
    }

    /// The gradient in the free variables, zero where a bound is active and the descent
    /// direction points out of the box.
    fn free_gradient(&self, p: &Point) -> DVector<f64> {
        DVector::from_fn(self.dimension(), |i, _| {
            let (x, g) = (p.x[i], p.gradient[i]);
            let blocked = (x >= MAX_LOG_SCALING && g < 0.0) || (x <= -MAX_LOG_SCALING && g > 0.0);
            if blocked { 0.0 } else { g }
        })
    }

    /// BFGS on the objective smoothed with width `mu`, from `here`, with a backtracking
    /// line search in the box `|x_i| <= MAX_LOG_SCALING`.
    fn descend(
        &mut self,
        mut here: Point,
        mu: f64,
        inverse_hessian: &mut Option<DMatrix<f64>>,
    ) -> Result<Point, MuError> {
        let p = self.dimension();
        let scale = 1.0 / here.value.max(f64::MIN_POSITIVE);
        let reset = || DMatrix::<f64>::identity(p, p) * scale;
        let mut fresh = inverse_hessian.is_none();
        let mut h = inverse_hessian.take().unwrap_or_else(reset);
        let mut stalls = 0;
        for _ in 0..DESCENT_MAX_ITERATIONS {
            let g = self.free_gradient(&here);
            if g.amax() <= GRADIENT_TOLERANCE * here.value {
                break;
            }
            let mut direction = -(&h * &g);
            if direction.dot(&g) >= 0.0 {
                h = reset();
                fresh = true;
                direction = -&g * scale;
            }
            let longest = direction.amax();
            if longest > MAX_STEP {
                direction *= MAX_STEP / longest;
            }
            let Some(next) = self.line_search(&here, &direction, &g, mu)? else {
                if fresh {
                    break;
                }
                h = reset();
                fresh = true;
                continue;
            };
            let s = DVector::from_fn(p, |i, _| next.x[i] - here.x[i]);
            let y = DVector::from_fn(p, |i, _| next.gradient[i] - here.gradient[i]);
            let sy = s.dot(&y);
            if sy > 1e-12 * s.norm() * y.norm() {
                if fresh {
                    h = DMatrix::identity(p, p) * (sy / y.dot(&y));
                    fresh = false;
                }
                bfgs_update(&mut h, &s, &y, sy);
            }
            let decrease = here.value - next.value;
            here = next;
            stalls = if decrease <= STALL_TOLERANCE * here.value + STAGE_TOLERANCE * mu {
                stalls + 1
            } else {
                0
            };
            if stalls >= MAX_STALLS {
                break;
            }
        }
        if !fresh {
            *inverse_hessian = Some(h);
        }
        Ok(here)
    }

    /// Backtrack from the full step along `direction` (projected on the box) to the first
    /// point of sufficient decrease; `None` if there is none.
    fn line_search(
        &mut self,
        here: &Point,
        direction: &DVector<f64>,
        g: &DVector<f64>,
        mu: f64,
    ) -> Result<Option<Point>, MuError> {
        let mut t = 1.0;
        for _ in 0..LINE_SEARCH_HALVINGS {
            let mut x = here.x.clone();
            for (i, xi) in x.iter_mut().enumerate().take(self.dimension()) {
                *xi = (*xi + t * direction[i]).clamp(-MAX_LOG_SCALING, MAX_LOG_SCALING);
            }
            let slope: f64 = (0..self.dimension())
                .map(|i| g[i] * (x[i] - here.x[i]))
                .sum();
            if slope >= 0.0 {
                return Ok(None);
            }
            let next = self.evaluate(x, mu)?;
            if next.value <= here.value + ARMIJO * slope {
                return Ok(Some(next));
            }
            t *= 0.5;
        }
        Ok(None)
    }
}

/// The BFGS update of the inverse Hessian `h` for the step `s` and gradient change `y`
/// (`sy = s^T y > 0`): `(I - s y^T / sy) h (I - y s^T / sy) + s s^T / sy`.
fn bfgs_update(h: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>, sy: f64) {
    let hy = &*h * y;
    let yhy = y.dot(&hy);
    let rho = 1.0 / sy;
    h.ger(-rho, s, &hy, 1.0);
    h.ger(-rho, &hy, s, 1.0);
    h.ger(rho * rho * yhy + rho, s, s, 1.0);
}

/// The Perron log-scaling of the matrix `N` of block norms `N_ij = sigma_max(M_ij)`:
/// `d_i = sqrt(y_i / x_i)` with `x`, `y` its right and left Perron vectors, for which
/// `sigma_max(D N D^-1) = rho(N)`, hence `sigma_max(D M D^-1) <= rho(N)`.
fn perron_log_scaling(m: &CMatrix, structure: &Structure) -> Result<Vec<f64>, MuError> {
    let k = structure.count();
    let mut n = DMatrix::<f64>::zeros(k, k);
    for (i, ri) in structure.ranges.iter().enumerate() {
        for (j, rj) in structure.ranges.iter().enumerate() {
            let block = m
                .view((ri.start, rj.start), (ri.len(), rj.len()))
                .into_owned();
            n[(i, j)] = svd(block, false, "the SVD of a block of M")?.singular_values[0];
        }
    }
    let right = perron_vector(&n);
    let left = perron_vector(&n.transpose());
    Ok(normalised(
        left.iter()
            .zip(right.iter())
            .map(|(&l, &r)| 0.5 * (libm::log(l) - libm::log(r)))
            .collect(),
    ))
}

/// The Perron vector of a nonnegative matrix, by the power iteration on
/// `N + ||N||_inf I + 1e-12 max(N) J`: the shift makes a periodic matrix converge and the
/// tiny positive part keeps a reducible one's vector positive. A cap-limited estimate: it
/// only starts the search.
fn perron_vector(n: &DMatrix<f64>) -> DVector<f64> {
    let k = n.nrows();
    let shift = n.row_iter().map(|r| r.sum()).fold(0.0, f64::max);
    let floor = 1e-12 * n.max();
    let a = DMatrix::from_fn(k, k, |i, j| {
        n[(i, j)] + floor + if i == j { shift } else { 0.0 }
    });
    let mut v = DVector::from_element(k, 1.0 / libm::sqrt(k as f64));
    for _ in 0..PERRON_MAX_ITERATIONS {
        let mut next = &a * &v;
        let norm = next.norm();
        if norm <= 0.0 || !norm.is_finite() {
            break;
        }
        next /= norm;
        let change = (&next - &v).amax();
        v = next;
        if change <= 1e-15 {
            break;
        }
    }
    v.map(|vi| vi.max(f64::MIN_POSITIVE))
}

// ---------------------------------------------------------------------------------------
// The lower bound.
// ---------------------------------------------------------------------------------------

/// A rank-one-per-block direction `Delta_0 = blockdiag(x_i y_i^H)`: each block of `x` and of
/// `y` has norm 1, or both are zero.
#[derive(Clone, Debug)]
struct Direction {
    /// The output directions `x_i`.
    x: CVector,
    /// The input directions `y_i`.
    y: CVector,
}

/// A lower-bound candidate: `Delta = Delta_0 / lambda`, `lambda` the dominant eigenvalue of
/// `M Delta_0`.
#[derive(Clone, Debug)]
struct Candidate {
    /// `|lambda|`, the lower bound if the candidate passes the check.
    bound: f64,
    /// The direction `Delta_0`.
    direction: Direction,
    /// `lambda`.
    lambda: C64,
}

impl Direction {
    /// The direction mapping `a`'s blocks onto `b`'s: `x_i = b_i / |b_i|`, `y_i = a_i / |a_i|`,
    /// both zero where either block is.
    fn new(structure: &Structure, b: &CVector, a: &CVector) -> Self {
        let (nb, na) = (structure.block_norms(b), structure.block_norms(a));
        let mut x = CVector::zeros(b.len());
        let mut y = CVector::zeros(a.len());
        for (i, r) in structure.ranges.iter().enumerate() {
            if nb[i] > 0.0 && na[i] > 0.0 {
                for j in r.clone() {
                    x[j] = b[j] / nb[i];
                    y[j] = a[j] / na[i];
                }
            }
        }
        Self { x, y }
    }

    /// The candidate of this direction: the dominant eigenvalue of `M Delta_0`, computed as
    /// that of `G_ij = y_i^H M_ij x_j` (`k x k`).
    fn candidate(self, m: &CMatrix, structure: &Structure) -> Result<Candidate, MuError> {
        let k = structure.count();
        let o = &structure.owner;
        let mut g = CMatrix::zeros(k, k);
        for c in 0..m.ncols() {
            if self.x[c] == C64::default() {
                continue;
            }
            for r in 0..m.nrows() {
                g[(o[r], o[c])] += self.y[r].conj() * m[(r, c)] * self.x[c];
            }
        }
        let lambda = dominant_eigenvalue(g, "the eigenvalues of the reduced lower-bound matrix")?;
        Ok(Candidate {
            bound: modulus(lambda),
            direction: self,
            lambda,
        })
    }
}

impl Candidate {
    /// `Delta = Delta_0 / lambda`, block diagonal with blocks `x_i y_i^H / lambda`.
    fn delta(&self, structure: &Structure) -> CMatrix {
        let (x, y) = (&self.direction.x, &self.direction.y);
        let scale = self.lambda.inv();
        let mut delta = CMatrix::zeros(x.len(), x.len());
        for r in &structure.ranges {
            for i in r.clone() {
                for j in r.clone() {
                    delta[(i, j)] = x[i] * y[j].conj() * scale;
                }
            }
        }
        delta
    }
}

/// The blocks of `direction` rescaled to the block norms of `magnitude`:
/// `out_i = (|magnitude_i| / |direction_i|) direction_i`, zero where `direction_i` is.
fn match_blocks(structure: &Structure, direction: &CVector, magnitude: &CVector) -> CVector {
    let (nd, nm) = (
        structure.block_norms(direction),
        structure.block_norms(magnitude),
    );
    let mut out = CVector::zeros(direction.len());
    for (i, r) in structure.ranges.iter().enumerate() {
        if nd[i] > 0.0 {
            let f = nm[i] / nd[i];
            for j in r.clone() {
                out[j] = direction[j] * f;
            }
        }
    }
    out
}

/// `(v / |v|, |v|)`, or `None` for a zero (or non-finite) vector.
fn unit(v: CVector) -> Option<(CVector, f64)> {
    let norm = v.norm();
    (norm > 0.0 && norm.is_finite()).then(|| (v / C64::from(norm), norm))
}

/// The best candidate of the Packard-Doyle power iteration from the input vector `start`.
///
/// The iteration runs until both of its gains (`|M b|` and `|M^H z|`) settle to
/// [`POWER_TOLERANCE`] for three steps, or to [`POWER_MAX_ITERATIONS`]; the candidate of every
/// [`CANDIDATE_INTERVAL`]-th iterate and of the last one is evaluated and the best kept, so
/// the result is a valid bound even where the iteration cycles.
fn power_iteration(
    m: &CMatrix,
    mh: &CMatrix,
    structure: &Structure,
    start: &CVector,
) -> Result<Option<Candidate>, MuError> {
    let Some((mut b, _)) = unit(start.clone()) else {
        return Ok(None);
    };
    let mut w = b.clone();
    let mut best: Option<Candidate> = None;
    let mut previous = (0.0, 0.0);
    let mut steady = 0;
    for iteration in 0..POWER_MAX_ITERATIONS {
        let Some((a, beta_a)) = unit(m * &b) else {
            break;
        };
        let z = match_blocks(structure, &a, &w);
        let Some((next_w, beta_w)) = unit(mh * &z) else {
            break;
        };
        w = next_w;
        b = match_blocks(structure, &w, &a);
        let change = libm::fabs(beta_a - previous.0).max(libm::fabs(beta_w - previous.1));
        steady = if change <= POWER_TOLERANCE * beta_a {
            steady + 1
        } else {
            0
        };
        previous = (beta_a, beta_w);
        let last = steady >= 3 || iteration + 1 == POWER_MAX_ITERATIONS;
        if last || iteration % CANDIDATE_INTERVAL == 0 {
            let candidate = Direction::new(structure, &b, &a).candidate(m, structure)?;
            if best.as_ref().is_none_or(|c| candidate.bound > c.bound) {
                best = Some(candidate);
            }
        }
        if last {
            break;
        }
    }
    Ok(best)
}

/// `sigma_min(I - M delta) <= SINGULARITY_TOLERANCE (1 + ||M|| ||delta||)`.
fn is_singular_point(
    m: &CMatrix,
    delta: &CMatrix,
    norm_m: f64,
    norm_delta: f64,
) -> Result<bool, MuError> {
    let n = m.nrows();
    let loop_matrix = CMatrix::identity(n, n) - m * delta;
    let s = svd(loop_matrix, false, "the SVD of I - M Delta")?.singular_values;
    let smallest = s.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(smallest <= SINGULARITY_TOLERANCE * (1.0 + norm_m * norm_delta))
}

/// The lower bound of a checked, nonempty matrix, the power iteration started from the top
/// singular vectors of `M` and of `A = D M D^-1` for the log-scaling `x`.
///
/// Everything but the final check runs on `A`: `mu(A) = mu(M)` and
/// `det(I - A Delta) = det(I - M Delta)` for every structured `Delta`, and the eigenvalues of
/// the reduced matrix are far more accurate from the balanced `A` than from a badly scaled
/// `M`.
fn structured_lower_bound(
    m: &CMatrix,
    structure: &Structure,
    x: &[f64],
) -> Result<(f64, CMatrix), MuError> {
    let n = m.nrows();
    let (s, u, v_t) = singular_triplets(m.clone(), "the SVD of M")?;
    let norm_m = s[0];
    if norm_m == 0.0 {
        return Ok((0.0, CMatrix::zeros(n, n)));
    }
    let a = scaled(m, structure, x);
    let (_, u_a, v_a_t) = singular_triplets(a.clone(), "the SVD of D M D^-1")?;
    let ah = a.adjoint();
    let mut candidates = Vec::new();
    // The rank-one directions of the top singular vectors: `A (D v) = sigma D u` for those
    // of `M`, and `D` does not change block directions.
    for (uu, vv_t) in [(&u, &v_t), (&u_a, &v_a_t)] {
        let (top_u, top_v) = (uu.column(0).into_owned(), vv_t.row(0).adjoint());
        candidates.push(Direction::new(structure, &top_v, &top_u).candidate(&a, structure)?);
    }
    let d: Vec<f64> = structure.owner.iter().map(|&i| libm::exp(x[i])).collect();
    for j in 0..n.min(2) {
        let from_m = CVector::from_fn(n, |r, _| v_t[(j, r)].conj() * d[r]);
        let from_a = v_a_t.row(j).adjoint();
        for start in [from_m, from_a] {
            candidates.extend(power_iteration(&a, &ah, structure, &start)?);
        }
    }
    candidates.sort_by(|p, q| q.bound.total_cmp(&p.bound));
    for candidate in candidates.iter().filter(|c| c.bound > 0.0) {
        let delta = candidate.delta(structure);
        if is_singular_point(m, &delta, norm_m, 1.0 / candidate.bound)? {
            return Ok((candidate.bound, delta));
        }
    }
    spectral_radius_fallback(m, a, norm_m)
}

/// The spectral-radius perturbation `Delta = I / lambda_max(M)` (block diagonal for any
/// structure; `lambda_max` from the similar, balanced `a`), if it passes the check;
/// otherwise `(0, 0)`.
fn spectral_radius_fallback(
    m: &CMatrix,
    a: CMatrix,
    norm_m: f64,
) -> Result<(f64, CMatrix), MuError> {
    let n = m.nrows();
    let lambda = dominant_eigenvalue(a, "the eigenvalues of M")?;
    let rho = modulus(lambda);
    if rho > 0.0 {
        let delta = CMatrix::identity(n, n) * lambda.inv();
        if is_singular_point(m, &delta, norm_m, 1.0 / rho)? {
            return Ok((rho, delta));
        }
    }
    Ok((0.0, CMatrix::zeros(n, n)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded linear congruential generator of uniform numbers in [-1, 1).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }

        fn complex(&mut self) -> C64 {
            C64::new(self.next(), self.next())
        }

        fn matrix(&mut self, n: usize) -> CMatrix {
            CMatrix::from_fn(n, n, |_, _| self.complex())
        }
    }

    fn sigma_max(a: &CMatrix) -> f64 {
        svd(a.clone(), false, "test").unwrap().singular_values[0]
    }

    fn sigma_min(a: &CMatrix) -> f64 {
        let s = svd(a.clone(), false, "test").unwrap().singular_values;
        s.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The Perron root of the matrix of block norms sigma_max(M_ij) (Safonov's bound).
    fn perron_bound(m: &CMatrix, blocks: &[usize]) -> f64 {
        let s = Structure::new(m, blocks).unwrap();
        let k = s.count();
        let n = DMatrix::from_fn(k, k, |i, j| {
            let (ri, rj) = (&s.ranges[i], &s.ranges[j]);
            sigma_max(
                &m.view((ri.start, rj.start), (ri.len(), rj.len()))
                    .into_owned(),
            )
        });
        let eig = Schur::new(n).complex_eigenvalues();
        eig.iter()
            .map(|l| libm::hypot(l.re, l.im))
            .fold(0.0, f64::max)
    }

    /// Every property a result must have: the bounds in order, `delta` block diagonal with
    /// `sigma_max = 1 / lower` and `I - M delta` singular.
    fn check_bounds(m: &CMatrix, blocks: &[usize], b: &MuBounds) {
        assert!(b.lower <= b.upper, "lower {} > upper {}", b.lower, b.upper);
        assert_eq!(b.scaling.len(), blocks.len());
        assert_eq!(b.scaling.last().copied(), Some(1.0));
        let s = Structure::new(m, blocks).unwrap();
        let d = CVector::from_fn(m.nrows(), |r, _| C64::from(b.scaling[s.owner[r]]));
        let d_inv = d.map(|z| z.inv());
        let (d, d_inv) = (CMatrix::from_diagonal(&d), CMatrix::from_diagonal(&d_inv));
        // The upper bound is attained by its scaling (or raised to the lower one by rounding).
        let attained = sigma_max(&(&d * m * &d_inv));
        assert!(
            libm::fabs(attained.max(b.lower) - b.upper) <= 1e-12 * b.upper,
            "upper {} is not attained by its scaling ({attained})",
            b.upper
        );
        assert!(
            b.lower <= attained * (1.0 + 1e-12),
            "{} > {attained}",
            b.lower
        );
        assert!(b.lower > 0.0);
        for r in 0..m.nrows() {
            for c in 0..m.ncols() {
                if s.owner[r] != s.owner[c] {
                    assert_eq!(b.delta[(r, c)], C64::default(), "delta not block diagonal");
                }
            }
        }
        let norm_delta = sigma_max(&b.delta);
        assert!(libm::fabs(norm_delta * b.lower - 1.0) <= 1e-10);
        let n = m.nrows();
        let gap = sigma_min(&(CMatrix::identity(n, n) - m * &b.delta));
        assert!(
            gap <= 1e-8 * (1.0 + sigma_max(m) * norm_delta),
            "I - M delta is not singular: sigma_min = {gap}"
        );
    }

    #[test]
    fn one_full_block_is_the_largest_singular_value() {
        let mut rng = Lcg(1);
        for n in [1, 2, 5, 9] {
            let m = rng.matrix(n);
            let b = bounds(&m, &[n], None).unwrap();
            let s = sigma_max(&m);
            assert!(libm::fabs(b.upper - s) <= 1e-9 * s, "{} vs {s}", b.upper);
            assert!(libm::fabs(b.lower - s) <= 1e-9 * s, "{} vs {s}", b.lower);
            check_bounds(&m, &[n], &b);
        }
    }

    #[test]
    fn scalar_blocks_of_a_diagonal_matrix_give_its_largest_entry() {
        let mut rng = Lcg(2);
        let n = 6;
        let diag: Vec<C64> = (0..n).map(|_| rng.complex()).collect();
        let m = CMatrix::from_diagonal(&CVector::from_vec(diag.clone()));
        let blocks = vec![1; n];
        let b = bounds(&m, &blocks, None).unwrap();
        let expected = diag.iter().map(|&z| modulus(z)).fold(0.0, f64::max);
        assert!(libm::fabs(b.upper - expected) <= 1e-6 * expected);
        assert!(libm::fabs(b.lower - expected) <= 1e-6 * expected);
        check_bounds(&m, &blocks, &b);
    }

    #[test]
    fn scalar_blocks_of_a_rank_one_matrix_give_the_sum_of_products() {
        let mut rng = Lcg(3);
        for n in [2, 4, 7] {
            let a = CVector::from_fn(n, |_, _| rng.complex());
            let c = CVector::from_fn(n, |_, _| rng.complex());
            let m = &a * c.adjoint();
            let expected: f64 = (0..n).map(|i| modulus(a[i]) * modulus(c[i])).sum();
            let blocks = vec![1; n];
            let b = bounds(&m, &blocks, None).unwrap();
            assert!(
                libm::fabs(b.upper - expected) <= 1e-6 * expected,
                "{}",
                b.upper
            );
            assert!(
                libm::fabs(b.lower - expected) <= 1e-6 * expected,
                "{}",
                b.lower
            );
            check_bounds(&m, &blocks, &b);
            // Not the trivial bound: the structure matters here.
            assert!(sigma_max(&m) > 1.05 * expected || n == 1);
        }
    }

    #[test]
    fn random_matrices_with_mixed_blocks_are_bracketed() {
        let mut rng = Lcg(4);
        let structures: [&[usize]; 4] = [&[2, 3], &[1, 1, 2, 3], &[3, 3, 2, 1, 1], &[2; 6]];
        for blocks in structures {
            let n = blocks.iter().sum();
            for _ in 0..5 {
                let m = rng.matrix(n);
                let b = bounds(&m, blocks, None).unwrap();
                check_bounds(&m, blocks, &b);
                assert!(b.upper <= sigma_max(&m) * (1.0 + 1e-12));
                assert!(b.upper <= perron_bound(&m, blocks) * (1.0 + 1e-9));
                // For these sizes the gap between the bounds is small (a few percent).
                assert!(b.lower >= 0.85 * b.upper, "{} vs {}", b.lower, b.upper);
                let (alone, delta) = lower_bound(&m, blocks).unwrap();
                assert!(alone <= b.upper * (1.0 + 1e-9));
                assert_eq!(delta.shape(), (n, n));
            }
        }
    }

    #[test]
    fn up_to_three_blocks_close_the_gap() {
        // With at most three full complex blocks the upper bound equals mu (Packard & Doyle
        // 1993), so a lower bound that reaches it certifies that the optimisation did not stop
        // early, also where sigma_max is repeated at the optimum.
        let mut rng = Lcg(5);
        let structures: [&[usize]; 3] = [&[2, 3], &[1, 2, 2], &[3, 1, 2]];
        for blocks in structures {
            for _ in 0..8 {
                let m = rng.matrix(blocks.iter().sum());
                let b = bounds(&m, blocks, None).unwrap();
                let gap = 1.0 - b.lower / b.upper;
                assert!(gap <= 1e-6, "{blocks:?}: {} vs {}", b.lower, b.upper);
            }
        }
    }

    #[test]
    fn badly_scaled_matrices_need_and_get_the_scaling() {
        let mut rng = Lcg(6);
        let blocks = [2, 1, 3, 2];
        let n = 8;
        let spread = [1e-3, 1.0, 1e3, 1e1];
        let s = Structure::new(&CMatrix::zeros(n, n), &blocks).unwrap();
        let base = rng.matrix(n);
        let m = CMatrix::from_fn(n, n, |r, c| {
            base[(r, c)] * (spread[s.owner[r]] / spread[s.owner[c]])
        });
        let b = bounds(&m, &blocks, None).unwrap();
        check_bounds(&m, &blocks, &b);
        let plain = bounds(&base, &blocks, None).unwrap();
        assert!(libm::fabs(b.upper - plain.upper) <= 1e-6 * plain.upper);
        assert!(b.upper < 1e-3 * sigma_max(&m));
    }

    #[test]
    fn an_infimum_at_infinity_is_approached() {
        // Upper triangular with scalar blocks: mu = max |m_ii|, approached as d_1/d_2 -> 0.
        let m = CMatrix::from_row_slice(
            2,
            2,
            &[
                C64::new(0.5, 0.0),
                C64::new(3.0, 1.0),
                C64::default(),
                C64::new(0.0, -0.8),
            ],
        );
        let b = bounds(&m, &[1, 1], None).unwrap();
        assert!(libm::fabs(b.upper - 0.8) <= 1e-6, "{}", b.upper);
        assert!(libm::fabs(b.lower - 0.8) <= 1e-9, "{}", b.lower);
        check_bounds(&m, &[1, 1], &b);
    }

    #[test]
    fn zero_matrix_has_zero_bounds() {
        let m = CMatrix::zeros(4, 4);
        let b = bounds(&m, &[1, 3], None).unwrap();
        assert_eq!((b.upper, b.lower), (0.0, 0.0));
        assert_eq!(b.delta, CMatrix::zeros(4, 4));
        assert_eq!(lower_bound(&m, &[2, 2]).unwrap().0, 0.0);
        let empty = bounds(&CMatrix::zeros(0, 0), &[], None).unwrap();
        assert_eq!((empty.upper, empty.lower), (0.0, 0.0));
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut m = CMatrix::identity(3, 3);
        m[(1, 2)] = C64::new(0.0, f64::NAN);
        assert_eq!(bounds(&m, &[1, 2], None), Err(MuError::NonFinite));
        assert_eq!(upper_bound(&m, &[1, 2], None), Err(MuError::NonFinite));
        assert_eq!(lower_bound(&m, &[1, 2]), Err(MuError::NonFinite));
        let m = CMatrix::identity(3, 3);
        let shape = MuError::Shape {
            rows: 3,
            cols: 3,
            blocks: 2,
            block_sum: 4,
        };
        assert_eq!(bounds(&m, &[2, 2], None), Err(shape));
        // A block of size 0 (a parameter with no effect) is left out, not an error.
        let mut a = CMatrix::identity(3, 3);
        a[(0, 2)] = C64::new(0.3, -0.2);
        a[(1, 0)] = C64::new(-0.5, 0.1);
        assert_eq!(bounds(&a, &[0, 1, 2, 0], None), bounds(&a, &[1, 2], None));
        assert_eq!(
            upper_bound(&a, &[1, 0, 2], None),
            upper_bound(&a, &[1, 2], None)
        );
        assert!(matches!(
            bounds(&m, &[2, 0], None),
            Err(MuError::Shape { .. })
        ));
        assert!(matches!(
            bounds(&CMatrix::zeros(3, 2), &[3], None),
            Err(MuError::Shape { .. })
        ));
        assert_eq!(
            bounds(&m, &[1, 2], Some(&[1.0])),
            Err(MuError::WarmStart { blocks: 2, got: 1 })
        );
        assert_eq!(
            bounds(&m, &[1, 2], Some(&[-1.0, 1.0])),
            Err(MuError::WarmStart { blocks: 2, got: 2 })
        );
        assert_eq!(
            bounds(&m, &[1, 2], Some(&[f64::INFINITY, 1.0])),
            Err(MuError::NonFinite)
        );
    }

    #[test]
    fn a_warm_start_gives_the_same_bound() {
        let mut rng = Lcg(7);
        let blocks = [3, 3, 2, 1, 1, 2];
        let m = rng.matrix(12);
        let cold = bounds(&m, &blocks, None).unwrap();
        let warm = bounds(&m, &blocks, Some(&cold.scaling)).unwrap();
        assert!(libm::fabs(warm.upper - cold.upper) <= 1e-6 * cold.upper);
        // From a poor warm start (all scalings 1e3 apart) it still gets there.
        let poor: Vec<f64> = (0..blocks.len())
            .map(|i| libm::pow(10.0, 3.0 * (i % 2) as f64))
            .collect();
        let (upper, scaling) = upper_bound(&m, &blocks, Some(&poor)).unwrap();
        assert!(libm::fabs(upper - cold.upper) <= 1e-6 * cold.upper);
        assert_eq!(scaling.len(), blocks.len());
        // Nearby matrices: the warm bound matches the cold one.
        let near = &m + rng.matrix(12) * C64::from(1e-3);
        let cold_near = upper_bound(&near, &blocks, None).unwrap().0;
        let warm_near = upper_bound(&near, &blocks, Some(&cold.scaling)).unwrap().0;
        assert!(libm::fabs(warm_near - cold_near) <= 1e-6 * cold_near);
    }
}
