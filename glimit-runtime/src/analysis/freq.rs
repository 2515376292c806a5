//! Frequency response of the closed loop: transmissibility from base acceleration to the
//! platform's inertial acceleration, and the response to the direct force f_d, on a
//! logarithmic grid.
//!
//! ```
//! # #[cfg(feature = "spec")] {
//! use glimit_runtime::analysis::control::{ClosedLoop, Controller, Gains, Loops};
//! use glimit_runtime::analysis::freq::{goal, log_grid, transmissibility};
//! use glimit_runtime::{Matrices, Reference};
//!
//! # let spec = glimit_runtime::spec::Spec::from_path("../specs/glimit.toml".as_ref()).unwrap();
//! # let config = spec.resolve_with(&[]).unwrap();
//! let m = Matrices::from_reference(&Reference::new(config).unwrap());
//! let k = Controller::design(&m, &Gains::default(), Loops::BOTH).unwrap();
//! let cl = ClosedLoop::new(&m, &k);
//! let points = transmissibility(&cl, &log_grid(1e-4, 10.0, 10));
//! // Far below the isolation corner (8 mHz) the platform follows the base (|T| near 1);
//! // two decades above it, it is isolated, and meets the g-LIMIT goal there.
//! assert!((points[0].max_sv - 1.0).abs() < 1e-3);
//! let at_1hz = points.iter().find(|p| (p.hz - 1.0).abs() < 1e-9).unwrap();
//! assert!(at_1hz.max_sv < 0.01 && at_1hz.max_sv < goal(1.0));
//! # }
//! ```

use alloc::vec::Vec;

use nalgebra::{Complex, ComplexField, DMatrix, Vector3};

use crate::analysis::control::ClosedLoop;
use crate::analysis::eigen::RealSchur;

mod triangular;

pub use triangular::{REFINE_BELOW, Triangular};

/// The frequency response at one frequency.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// f (Hz).
    pub hz: f64,
    /// |T_ii|, base acceleration axis i to platform acceleration axis i (x, y, z).
    pub axes: [f64; 3],
    /// The largest singular value of the 3x3 transmissibility T (base to platform
    /// translational acceleration).
    pub max_sv: f64,
    /// The largest singular value of f_d (N) to platform translational acceleration
    /// (m/s^2 per N).
    pub direct_max_sv: f64,
}

/// `n_per_decade` logarithmically spaced frequencies from `lo` to `hi` Hz (both included).
pub fn log_grid(lo: f64, hi: f64, n_per_decade: usize) -> Vec<f64> {
    let decades = libm::log10(hi / lo);
    let n = (decades * n_per_decade as f64).round() as usize;
    (0..=n)
        .map(|k| lo * libm::pow(10.0, decades * k as f64 / n as f64))
        .collect()
}

/// `C (jw I - A)^-1 B + D` of any state space by a dense solve, or `None` at a pole; `D`
/// alone at `hz = inf`. (The sweeps' many frequencies of one system use [`Hessenberg`].)
pub fn dense_response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    hz: f64,
) -> Option<DMatrix<Complex<f64>>> {
    let complex = |m: &DMatrix<f64>| m.map(|x| Complex::new(x, 0.0));
    if hz == f64::INFINITY {
        return Some(complex(d));
    }
    let n = a.nrows();
    let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
    let m = DMatrix::<Complex<f64>>::identity(n, n) * jw - complex(a);
    let x = m.lu().solve(&complex(b))?;
    Some(complex(c) * x + complex(d))
}

/// `C (j w I - A)^-1 B + D` for the inertial-acceleration outputs (6 x 6).
pub fn response(cl: &ClosedLoop, hz: f64) -> Option<DMatrix<Complex<f64>>> {
    let n = cl.a.nrows();
    let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
    let mut m = cl.a.map(|x| Complex::new(-x, 0.0));
    for i in 0..n {
        m[(i, i)] += jw;
    }
    let b = cl.b.map(|x| Complex::new(x, 0.0));
    let x = m.lu().solve(&b)?;
    let c = cl.c_accel.map(|x| Complex::new(x, 0.0));
    Some(c * x + cl.d_accel.map(|x| Complex::new(x, 0.0)))
}

fn max_sv(m: DMatrix<Complex<f64>>) -> f64 {
    m.singular_values().iter().fold(0.0, |a, s| a.max(*s))
}

/// The transmissibility on a grid of frequencies. Frequencies where `j w I - A` is singular
/// (a pole on the imaginary axis) are skipped.
pub fn transmissibility(cl: &ClosedLoop, grid: &[f64]) -> Vec<Point> {
    grid.iter()
        .filter_map(|&hz| {
            let g = response(cl, hz)?;
            let t = g.view((0, 0), (3, 3)).into_owned();
            let d = g.view((0, 3), (3, 3)).into_owned();
            Some(Point {
                hz,
                axes: [
                    t[(0, 0)].modulus(),
                    t[(1, 1)].modulus(),
                    t[(2, 2)].modulus(),
                ],
                max_sv: max_sv(t),
                direct_max_sv: max_sv(d),
            })
        })
        .collect()
}

/// g-LIMIT's design goal (Calhoun & Hampton, AIAA 2002-5020): base acceleration passed
/// through below 0.01 Hz, then attenuated at 20 dB/decade to three orders of magnitude
/// (-60 dB) at 10 Hz. Returns the allowed |T| at `hz`.
pub fn goal(hz: f64) -> f64 {
    if hz <= 0.01 {
        1.0
    } else if hz >= 10.0 {
        1e-3
    } else {
        0.01 / hz
    }
}

/// The goal as a line to draw: `(Hz, dB)` at `per_decade` points a decade over
/// `[lo_hz, hi_hz]` ([`log_grid`]).
pub fn goal_line(lo_hz: f64, hi_hz: f64, per_decade: usize) -> Vec<(f64, f64)> {
    log_grid(lo_hz, hi_hz, per_decade)
        .into_iter()
        .map(|f| (f, db(goal(f))))
        .collect()
}

/// In dB.
pub fn db(x: f64) -> f64 {
    20.0 * libm::log10(x)
}

/// A state-space system `(A, B, C, D)` reduced once to upper Hessenberg form
/// (`A = Q H Q^T`), so that each frequency costs one O(n^2) Hessenberg solve instead of a
/// dense LU: the Monte Carlo evaluates thousands of responses per plant.
#[derive(Clone, Debug, PartialEq)]
pub struct Hessenberg {
    /// The number of states.
    n: usize,
    /// `H`, row-major (`h[i * n + j]`).
    h: Vec<f64>,
    /// `Q^T B`, row-major (`n x k`).
    b: Vec<f64>,
    /// `C Q`, row-major (`p x n`).
    c: Vec<f64>,
    d: DMatrix<f64>,
    /// The largest |h_ij| off the diagonal: with the diagonal's |j w - h_ii|, the largest
    /// modulus of `j w I - H`, the scale of the singularity test.
    off_diagonal: f64,
}

/// `m` in row-major order.
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

/// The largest |m_ij| off the diagonal of `m`: with the diagonal's |j w - m_ii|, the largest
/// modulus of `j w I - m`, the scale of the solves' singularity test.
fn largest_off_diagonal(m: &DMatrix<f64>) -> f64 {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).filter(move |j| *j != i).map(move |j| (i, j)))
        .map(|ij| m[ij].abs())
        .fold(0.0, f64::max)
}

impl Hessenberg {
    /// Reduces `(A, B, C, D)`, balanced first ([`crate::analysis::eigen::balancing`]:
    /// `D^-1 A D`, `D^-1 B`, `C D` with `D` powers of two, the same system exactly), so that
    /// a realization whose states differ in scale by many decades (a synthesized
    /// controller's) loses no accuracy in the reduction nor trips the singularity test.
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, d: &DMatrix<f64>) -> Self {
        let s = crate::analysis::eigen::balancing(a);
        let a = DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * s[j] / s[i]);
        let b = DMatrix::from_fn(b.nrows(), b.ncols(), |i, j| b[(i, j)] / s[i]);
        let c = DMatrix::from_fn(c.nrows(), c.ncols(), |i, j| c[(i, j)] * s[j]);
        let (q, h) = a.hessenberg().unpack();
        let off_diagonal = largest_off_diagonal(&h);
        Hessenberg {
            n: h.nrows(),
            b: row_major(&(q.transpose() * &b)),
            c: row_major(&(c * &q)),
            h: row_major(&h),
            d: d.clone(),
            off_diagonal,
        }
    }

    /// `C (j w I - A)^-1 B + D` at `hz`, or `None` where `j w` is (numerically) an eigenvalue
    /// or the result is not finite.
    ///
    /// Gaussian elimination of the upper Hessenberg `j w I - H` (one sub-diagonal entry per
    /// column, partial pivoting between rows r and r + 1), back substitution, then `C X + D`.
    /// A pivot at most 1e-14 of the largest modulus of `j w I - H` is singular. Moduli are
    /// compared squared (no `hypot` in the loop: it was a fifth of the Monte Carlo's time).
    pub fn at(&self, hz: f64) -> Option<DMatrix<Complex<f64>>> {
        let n = self.n;
        let k = self.d.ncols();
        let p = self.d.nrows();
        let zero = Complex::new(0.0, 0.0);
        let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
        // Row-major working copies: m = j w I - H (upper Hessenberg), x = B.
        let mut m: Vec<Complex<f64>> = self.h.iter().map(|h| zero - h).collect();
        for i in 0..n {
            m[i * n + i] = jw - self.h[i * n + i];
        }
        let mut x: Vec<Complex<f64>> = self.b.iter().map(|b| Complex::new(*b, 0.0)).collect();
        // max |m_ij|^2: the off-diagonal entries are real (|-h_ij|, kept from the reduction),
        // so only the diagonal's moduli are taken here.
        let scale_sq = (0..n)
            .map(|i| m[i * n + i].norm_sqr())
            .fold(self.off_diagonal * self.off_diagonal, f64::max);
        let tiny_sq = 1e-28 * scale_sq; // (1e-14 scale)^2
        let singular = |z: Complex<f64>| {
            let q = z.norm_sqr();
            q.is_nan() || q <= tiny_sq
        };
        for r in 0..n.saturating_sub(1) {
            let (top, bottom) = m.split_at_mut((r + 1) * n);
            let (row, next) = (&mut top[r * n..], &mut bottom[..n]);
            let (xtop, xbottom) = x.split_at_mut((r + 1) * k);
            let (xrow, xnext) = (&mut xtop[r * k..], &mut xbottom[..k]);
            if next[r].norm_sqr() > row[r].norm_sqr() {
                row[r..].swap_with_slice(&mut next[r..]);
                xrow.swap_with_slice(xnext);
            }
            let pivot = row[r];
            if singular(pivot) {
                return None;
            }
            let f = next[r] / pivot;
            if f.re != 0.0 || f.im != 0.0 {
                for (t, v) in next[r..].iter_mut().zip(&row[r..]) {
                    *t -= f * v;
                }
                for (t, v) in xnext.iter_mut().zip(xrow.iter()) {
                    *t -= f * v;
                }
            }
        }
        let mut acc = alloc::vec![zero; k];
        for i in (0..n).rev() {
            let pivot = m[i * n + i];
            if singular(pivot) {
                return None;
            }
            let inv = Complex::new(1.0, 0.0) / pivot;
            acc.copy_from_slice(&x[i * k..(i + 1) * k]);
            for l in i + 1..n {
                let mil = m[i * n + l];
                for (a, xl) in acc.iter_mut().zip(&x[l * k..(l + 1) * k]) {
                    *a -= mil * xl;
                }
            }
            for (xi, a) in x[i * k..(i + 1) * k].iter_mut().zip(&acc) {
                *xi = a * inv;
            }
        }
        let g = DMatrix::from_fn(p, k, |i, j| {
            let mut acc = Complex::new(self.d[(i, j)], 0.0);
            for (l, c) in self.c[i * n..(i + 1) * n].iter().enumerate() {
                acc += x[l * k + j] * c;
            }
            acc
        });
        g.iter()
            .all(|z| z.re.is_finite() && z.im.is_finite())
            .then_some(g)
    }
}

/// The largest singular value of a complex 3x3 block, as the square root of the largest
/// eigenvalue of the Hermitian `G^H G`, by the closed-form (trigonometric) solution of its
/// characteristic cubic: no iteration, so the Monte Carlo's 10^6 of them stay cheap.
pub fn max_sv3(g: &nalgebra::Matrix3<Complex<f64>>) -> f64 {
    let h = g.adjoint() * g;
    let (h00, h11, h22) = (h[(0, 0)].re, h[(1, 1)].re, h[(2, 2)].re);
    let p1 = h[(0, 1)].norm_sqr() + h[(0, 2)].norm_sqr() + h[(1, 2)].norm_sqr();
    let q = (h00 + h11 + h22) / 3.0;
    let p2 = (h00 - q).powi(2) + (h11 - q).powi(2) + (h22 - q).powi(2) + 2.0 * p1;
    if p2.is_nan() || p2 <= 1e-30 * q * q {
        // A multiple of the identity (or zero).
        return libm::sqrt(q.max(0.0));
    }
    let p = libm::sqrt(p2 / 6.0);
    let b =
        (h - nalgebra::Matrix3::from_diagonal_element(Complex::new(q, 0.0))) / Complex::new(p, 0.0);
    let r = (0.5 * b.determinant().re).clamp(-1.0, 1.0);
    let phi = libm::acos(r) / 3.0;
    libm::sqrt((q + 2.0 * p * libm::cos(phi)).max(0.0))
}

/// A point of the platform whose acceleration the transmissibility is evaluated at.
#[derive(Clone, Debug, PartialEq)]
pub struct Site {
    /// `centre of mass`, `accelerometer 2`, ...
    pub name: alloc::string::String,
    /// Its position (m), platform coordinates.
    pub r: nalgebra::Vector3<f64>,
}

/// The centre of mass and every accelerometer point of a configuration.
pub fn sites(config: &crate::config::Config) -> Vec<Site> {
    let mut out = alloc::vec![Site {
        name: "centre of mass".into(),
        r: config.body.cm,
    }];
    for (m, module) in config.modules.iter().enumerate() {
        out.push(Site {
            name: alloc::format!("accelerometer {}", m + 1),
            r: module.accelerometer,
        });
    }
    out
}

/// Base acceleration to the inertial acceleration of the platform at sites, for one closed
/// loop: `T_r = [I, -r~] G`, `G` the closed loop's 6x3 response from `R0''` to the
/// platform's translational and angular acceleration (small rotations: `a_r = a_o + alpha x r`).
#[derive(Clone, Debug, PartialEq)]
pub struct SiteResponse {
    system: Solver,
}

/// How many [`SiteResponse`]s of this process were solved in Hessenberg form because no exact
/// Schur form was at hand ([`hessenberg_fallbacks`]).
static HESSENBERG_FALLBACKS: core::sync::atomic::AtomicUsize =
    core::sync::atomic::AtomicUsize::new(0);

/// How many site responses since the process started fell back from the Schur form to the
/// Hessenberg solve (a Schur form that converged only at a looser threshold, or one not
/// quasi-triangular): their lowest frequencies have the Hessenberg path's accuracy, not the
/// refined one's (docs/analysis.md, "Transmissibility"). `--timings` prints it.
pub fn hessenberg_fallbacks() -> usize {
    HESSENBERG_FALLBACKS.load(core::sync::atomic::Ordering::Relaxed)
}

/// A system's response, from its real Schur form where that is exact, else from its
/// Hessenberg form.
#[derive(Clone, Debug, PartialEq)]
enum Solver {
    Schur(Triangular),
    Hessenberg(Hessenberg),
}

impl Solver {
    fn at(&self, hz: f64) -> Option<DMatrix<Complex<f64>>> {
        match self {
            Solver::Schur(t) => t.at(hz),
            Solver::Hessenberg(h) => h.at(hz),
        }
    }
}

/// The output map of the sites, `a_r = [I, -r~] [a_o; alpha]` per site (3 rows each, 3k x 6):
/// the inertial acceleration at `r` of a rigid platform whose origin accelerates by `a_o` and
/// which turns with angular acceleration `alpha` (small rotations: `a_r = a_o + alpha x r`).
/// The one site map of the crate: the transmissibility, the residual acceleration and the
/// sampled loop all use it.
pub fn site_map(sites: &[Site]) -> DMatrix<f64> {
    let mut map = DMatrix::zeros(3 * sites.len(), 6);
    for (s, site) in sites.iter().enumerate() {
        let mut p = map.view_mut((3 * s, 0), (3, 6));
        p.view_mut((0, 0), (3, 3)).fill_with_identity();
        p.view_mut((0, 3), (3, 3))
            .copy_from(&(-crate::skew::skew(&site.r)));
    }
    map
}

/// The closed loop's response at the centre of mass at one frequency: base acceleration
/// R0'' (inertial axes, m/s^2) to the platform's inertial acceleration there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CmResponse {
    /// T_ii: translational acceleration along i per base acceleration along i (the diagonal
    /// of the 3x3 transmissibility `[I, -r_c~] G`, G the closed loop's response of the
    /// origin's translational and angular acceleration).
    pub translation: [Complex<f64>; 3],
    /// `[i][j]`: angular acceleration about i (rad/s^2) per base acceleration along j (m/s^2).
    pub rotation: [[Complex<f64>; 3]; 3],
}

/// The response of `cl` at the centre of mass `cm` (its [`site_map`]) on `grid`; `None` at a
/// pole.
pub fn at_centre_of_mass(
    cl: &ClosedLoop,
    cm: &Vector3<f64>,
    grid: &[f64],
) -> Vec<Option<CmResponse>> {
    let map = site_map(&[Site {
        name: "centre of mass".into(),
        r: *cm,
    }])
    .map(|x| Complex::new(x, 0.0));
    grid.iter()
        .map(|&hz| {
            let g = response(cl, hz)?;
            let t = &map * g.columns(0, 3);
            let angular = g.fixed_view::<3, 3>(3, 0);
            Some(CmResponse {
                translation: [t[(0, 0)], t[(1, 1)], t[(2, 2)]],
                rotation: core::array::from_fn(|i| core::array::from_fn(|j| angular[(i, j)])),
            })
        })
        .collect()
}

impl SiteResponse {
    /// For the closed loop `cl` and the sites `sites`.
    pub fn new(cl: &ClosedLoop, sites: &[Site]) -> SiteResponse {
        SiteResponse::with_schur(cl, sites, RealSchur::new(&cl.a).ok().as_ref())
    }

    /// [`SiteResponse::new`] with a real Schur form of `cl.a` already at hand (the one its
    /// eigenvalues came from): each frequency a back substitution in it ([`Triangular`]);
    /// without one, or when it is not exact, a solve in Hessenberg form ([`Hessenberg`]).
    pub fn with_schur(cl: &ClosedLoop, sites: &[Site], schur: Option<&RealSchur>) -> SiteResponse {
        let map = site_map(sites);
        let b = cl.b.columns(0, 3).into_owned();
        let c = &map * &cl.c_accel;
        let d = &map * cl.d_accel.columns(0, 3);
        let system = match schur.and_then(|s| Triangular::new(&cl.a, s, &b, &c, &d)) {
            Some(t) => Solver::Schur(t),
            None => {
                HESSENBERG_FALLBACKS.fetch_add(1, core::sync::atomic::Ordering::Relaxed);
                Solver::Hessenberg(Hessenberg::new(&cl.a, &b, &c, &d))
            }
        };
        SiteResponse { system }
    }

    /// Whether the response is solved in Schur form (false: the Hessenberg fallback).
    pub fn is_schur(&self) -> bool {
        matches!(self.system, Solver::Schur(_))
    }

    /// The largest singular value of the 3x3 transmissibility at each site, at `hz`; `None`
    /// at a pole on the imaginary axis.
    pub fn at(&self, hz: f64) -> Option<Vec<f64>> {
        let g = self.system.at(hz)?;
        Some(
            (0..g.nrows() / 3)
                .map(|s| max_sv3(&g.fixed_view::<3, 3>(3 * s, 0).into_owned()))
                .collect(),
        )
    }

    /// The worst site at `hz` (its index in the sites), its largest singular value, and the
    /// base-acceleration direction that reaches it: the moduli of the right singular
    /// vector's components along x, y, z (a unit vector); `None` at a pole.
    pub fn worst_site_at(&self, hz: f64) -> Option<(usize, f64, [f64; 3])> {
        let g = self.system.at(hz)?;
        let (site, sigma) = (0..g.nrows() / 3)
            .map(|s| (s, max_sv3(&g.fixed_view::<3, 3>(3 * s, 0).into_owned())))
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        let t = g.fixed_view::<3, 3>(3 * site, 0).into_owned();
        let svd = t.svd(false, true);
        let v_t = svd.v_t?;
        let k =
            (0..3).max_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]))?;
        Some((site, sigma, core::array::from_fn(|i| v_t[(k, i)].modulus())))
    }

    /// The worst site's largest singular value at each frequency of `grid`; `inf` at a pole
    /// on the imaginary axis (an undamped resonance).
    pub fn worst(&self, grid: &[f64]) -> Vec<f64> {
        grid.iter()
            .map(|&f| {
                self.at(f)
                    .map_or(f64::INFINITY, |v| v.into_iter().fold(0.0, f64::max))
            })
            .collect()
    }
}

/// The natural frequency (Hz) and damping ratio of every lightly damped complex pair among
/// `eigenvalues` (one per pair, `zeta < 0.7`).
pub fn resonances(eigenvalues: &[Complex<f64>]) -> Vec<(f64, f64)> {
    eigenvalues
        .iter()
        .filter(|l| l.im > 0.0 && l.modulus() > 0.0)
        .map(|l| (l.modulus() / core::f64::consts::TAU, -l.re / l.modulus()))
        .filter(|(_, z)| *z < 0.7)
        .collect()
}

/// The offsets (in units of `zeta f_n`) placed around each resonance by [`refined_grid`]:
/// a quarter of the half-power bandwidth apart near the peak, so that a single mode's peak
/// is sampled within 0.07 dB.
const AROUND_MODE: [f64; 13] = [
    -4.0, -2.0, -1.0, -0.5, -0.25, -0.125, 0.0, 0.125, 0.25, 0.5, 1.0, 2.0, 4.0,
];

/// A logarithmic grid from `lo` to `hi` Hz with `n_per_decade` points, plus points around
/// each resonance `(f_n, zeta)` that lies in the range.
pub fn refined_grid(lo: f64, hi: f64, n_per_decade: usize, resonances: &[(f64, f64)]) -> Vec<f64> {
    let mut grid = log_grid(lo, hi, n_per_decade);
    for &(fn_hz, zeta) in resonances {
        let zeta = zeta.max(1e-6);
        // The peak of a lightly damped mode sits at f_n sqrt(1 - 2 zeta^2).
        let peak = fn_hz * libm::sqrt((1.0 - 2.0 * zeta * zeta).max(0.0));
        for centre in [fn_hz, peak] {
            for k in AROUND_MODE {
                let f = centre * (1.0 + k * zeta);
                if f >= lo && f <= hi && f.is_finite() {
                    grid.push(f);
                }
            }
        }
    }
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    grid
}

/// The peak of a curve sampled on `grid`, refined between the neighbours of its largest
/// sample by golden-section search on `log f` (60 iterations: to rounding), `value(f)` the
/// curve. Returns `(f, value)`; `None` for an empty grid or a non-finite maximum.
pub fn refine_peak(
    grid: &[f64],
    samples: &[f64],
    value: &dyn Fn(f64) -> Option<f64>,
) -> Option<(f64, f64)> {
    let (i, &best) = samples
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    let lo = libm::log(grid[i.saturating_sub(1)].max(f64::MIN_POSITIVE));
    let hi = libm::log(grid[(i + 1).min(grid.len() - 1)].max(f64::MIN_POSITIVE));
    let f = |x: f64| {
        value(libm::exp(x))
            .filter(|v| v.is_finite())
            .unwrap_or(f64::NEG_INFINITY)
    };
    let r = 0.5 * (libm::sqrt(5.0) - 1.0);
    let (mut a, mut b) = (lo, hi);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..60 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    let (x, v) = if fc > fd { (c, fc) } else { (d, fd) };
    if v > best {
        Some((libm::exp(x), v))
    } else {
        Some((grid[i], best))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    /// A deterministic complex 3x3 from a seed (an LCG: no rand needed here).
    fn sample(seed: u64) -> Matrix3<Complex<f64>> {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        Matrix3::from_fn(|_, _| Complex::new(next(), next()))
    }

    #[test]
    fn closed_form_max_singular_value_matches_the_svd() {
        for seed in 0..2000 {
            let mut g = sample(seed);
            if seed % 7 == 0 {
                // Rank one, and a repeated largest singular value.
                g = g.column(0) * g.row(1);
            }
            if seed % 11 == 0 {
                g = Matrix3::identity() * Complex::new(0.3, -0.4);
            }
            let svd = DMatrix::from_iterator(3, 3, g.iter().copied())
                .singular_values()
                .max();
            let ours = max_sv3(&g);
            assert!(
                (ours - svd).abs() <= 1e-12 * svd.max(1e-300),
                "{seed}: {ours} vs {svd}"
            );
        }
        assert_eq!(max_sv3(&Matrix3::zeros()), 0.0);
    }

    /// A lightly damped 4-state system with 2 inputs: `(A, B)`.
    fn lightly_damped() -> (DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 0.0, 1.0, 0.0, //
                0.0, 0.0, 0.0, 1.0, //
                -3.0, 1.0, -0.02, 0.01, //
                1.0, -2.0, 0.01, -0.03,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.5, -0.2, 1.0]);
        (a, b)
    }

    #[test]
    fn hessenberg_response_matches_the_dense_solve() {
        // The lightly damped system with 3 outputs.
        let (a, b) = lightly_damped();
        let c = DMatrix::from_row_slice(
            3,
            4,
            &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.3, 0.0, 1.0, 0.0],
        );
        let d = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 0.0, 0.1, 0.0, 0.0]);
        let h = Hessenberg::new(&a, &b, &c, &d);
        for hz in [0.0, 1e-3, 0.1, 0.2251, 0.29, 1.0, 30.0] {
            let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
            let m = DMatrix::<Complex<f64>>::identity(4, 4) * jw - a.map(|x| Complex::new(x, 0.0));
            let dense = c.map(|x| Complex::new(x, 0.0))
                * m.lu().solve(&b.map(|x| Complex::new(x, 0.0))).unwrap()
                + d.map(|x| Complex::new(x, 0.0));
            let ours = h.at(hz).unwrap();
            let err = (ours - &dense)
                .iter()
                .map(|z| z.modulus())
                .fold(0.0, f64::max);
            let size = dense.iter().map(|z| z.modulus()).fold(0.0, f64::max);
            assert!(err <= 1e-12 * size, "{hz} Hz: {err:e} of {size:e}");
        }
    }

    #[test]
    fn a_realization_scaled_over_sixteen_decades_responds_as_its_unscaled_self() {
        // The same system in coordinates x = T x~, T = diag(1e-8, 1e-3, 1e3, 1e8): the
        // transfer function is unchanged; without the balancing the singularity test at
        // 1 mHz tripped on the large off-diagonal entries (or the reduction lost digits).
        let (a, b) = lightly_damped();
        let c = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.3, 0.0]);
        let d = DMatrix::zeros(2, 2);
        let t = [1e-8, 1e-3, 1e3, 1e8];
        let a2 = DMatrix::from_fn(4, 4, |i, j| a[(i, j)] * t[j] / t[i]);
        let b2 = DMatrix::from_fn(4, 2, |i, j| b[(i, j)] / t[i]);
        let c2 = DMatrix::from_fn(2, 4, |i, j| c[(i, j)] * t[j]);
        let plain = Hessenberg::new(&a, &b, &c, &d);
        let scaled = Hessenberg::new(&a2, &b2, &c2, &d);
        for hz in [1e-3, 0.1, 0.2251, 30.0] {
            let (p, q) = (
                plain.at(hz).unwrap(),
                scaled.at(hz).expect("no false singularity"),
            );
            let size = p.iter().map(|z| z.modulus()).fold(0.0, f64::max);
            let err = (q - &p).iter().map(|z| z.modulus()).fold(0.0, f64::max);
            assert!(err <= 1e-12 * size, "{hz} Hz: {err:e} of {size:e}");
        }
    }

    #[test]
    fn refined_grid_resolves_a_lightly_damped_peak() {
        // |H| = 1 / |1 - r^2 + 2 j zeta r| peaks at r = sqrt(1 - 2 zeta^2), |H| = 1/(2 zeta sqrt(1-zeta^2)).
        for (fn_hz, zeta) in [(0.1423, 0.004), (1.7, 0.02), (0.031, 0.15)] {
            let grid = refined_grid(1e-3, 1e2, 20, &[(fn_hz, zeta)]);
            let h = |f: f64| {
                let r = f / fn_hz;
                1.0 / Complex::new(1.0 - r * r, 2.0 * zeta * r).modulus()
            };
            let sampled = grid.iter().map(|f| h(*f)).fold(0.0, f64::max);
            let exact = 1.0 / (2.0 * zeta * libm::sqrt(1.0 - zeta * zeta));
            assert!(
                db(exact) - db(sampled) < 0.1,
                "{fn_hz} Hz, zeta {zeta}: {} dB low",
                db(exact) - db(sampled)
            );
            let plain = log_grid(1e-3, 1e2, 20)
                .iter()
                .map(|f| h(*f))
                .fold(0.0, f64::max);
            // The plain grid alone would miss it (the test could fail).
            assert!(db(exact) - db(plain) > 0.1 || zeta > 0.1);
            let samples: Vec<f64> = grid.iter().map(|f| h(*f)).collect();
            let (f, v) = refine_peak(&grid, &samples, &|f| Some(h(f))).unwrap();
            assert!((db(exact) - db(v)).abs() < 1e-6, "{f} {v} vs {exact}");
        }
    }
}
