//! Everything the robustness report says about one controller on one configuration, and the
//! verdict it prints.

use alloc::vec::Vec;

use nalgebra::DMatrix;

use super::lft::Lft;
use super::set::UncertaintySet;
use super::sweep::{Points, Sweep, monte_carlo, sweep, vertices};
use super::travel::{TravelBudget, TravelError, travel};
use super::{MuCurve, envelope_grid, mu_curve, mu_grid};
use crate::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use crate::analysis::eigen::{eigenvalues, spectral_abscissa};
use crate::analysis::freq::{Site, SiteResponse, db, goal, resonances, sites};
use crate::analysis::stability::Stability;
use crate::config::Config;
use crate::matrices::Matrices;
use crate::reference::Reference;

/// The band over which the g-LIMIT goal is judged (Hz).
pub const GOAL_BAND: [f64; 2] = [0.01, 10.0];

/// The robustness of one controller over one uncertainty set.
#[derive(Clone, Debug, PartialEq)]
pub struct Assessment {
    /// The set.
    pub set: UncertaintySet,
    /// The gains of the controller, when it is of the g-LIMIT family
    /// ([`Controller::design`]); `None` for another controller (the model-based reference).
    pub gains: Option<Gains>,
    /// The controller (both loops), designed on the nominal plant.
    pub controller: Controller,
    /// The same controller with its outputs cut (the open loop's transmissibility and peak).
    pub open_controller: Controller,
    /// The nominal closed loop's stability ([`crate::analysis::stability`]'s rule), with its
    /// largest real part.
    pub nominal_stability: Stability,
    /// The open loop's (A_p's) stability, with its largest real part: marginal with
    /// rigid-body modes.
    pub open_stability: Stability,
    /// The LFT's block sizes, in the set's parameter order.
    pub blocks: Vec<usize>,
    /// mu over the set; `None` when the nominal loop is unstable (mu is then meaningless).
    pub mu: Option<MuCurve>,
    /// Every vertex, when there are at most 2^12.
    pub vertices: Option<Sweep>,
    /// The Monte Carlo on the exact plants, with the transmissibility envelope.
    pub monte_carlo: Sweep,
    /// The travel budget on the nominal plant.
    pub travel: Result<TravelBudget, TravelError>,
    /// The points of the platform the transmissibility is evaluated at.
    pub sites: Vec<Site>,
    /// The frequencies of the transmissibility curves (Hz).
    pub grid: Vec<f64>,
    /// The nominal closed loop's transmissibility at each site (rows: frequencies).
    pub nominal: Vec<Vec<f64>>,
    /// The open loop's transmissibility, worst site.
    pub open: Vec<f64>,
    /// An exact plant found unstable with this controller, if any: the worst vertex or draw,
    /// or the point along mu's destabilising direction.
    pub destabilising: Option<(Vec<f64>, f64)>,
    /// The classical margins of the nominal loop, per actuator channel.
    pub margins: Vec<super::margins::ChannelMargins>,
}

/// The verdict on the goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// The envelope of the Monte Carlo and of every vertex stays under the goal over the
    /// band, and the loop is robustly stable.
    MeetsRobustly {
        /// The smallest margin of the envelope (dB).
        margin_db: f64,
    },
    /// The nominal loop meets the goal, the envelope (or robust stability) does not.
    MeetsNominally {
        /// Where the envelope misses most (Hz); NaN when robust stability fails.
        hz: f64,
        /// By how much (dB); infinite when robust stability fails.
        by_db: f64,
    },
    /// The nominal loop misses the goal.
    Misses {
        /// Where it misses most (Hz).
        hz: f64,
        /// By how much (dB).
        by_db: f64,
    },
    /// The designed controller misses one of the design's declared constraints (the first
    /// of [`super::Design::shortfall`]): the goal, as asked, is not met.
    MissesConstraint {
        /// Which.
        constraint: super::design::Constraint,
        /// The value reached (the unit of [`super::design::Bound::value`]).
        value: f64,
        /// Its limit.
        limit: f64,
    },
}

/// The worst (largest) `t - goal` in dB over the goal band, and where.
pub fn worst_excess(grid: &[f64], t: &[f64]) -> (f64, f64) {
    let mut worst = (f64::NAN, f64::NEG_INFINITY);
    for (f, t) in grid.iter().zip(t) {
        if *f < GOAL_BAND[0] - 1e-12 || *f > GOAL_BAND[1] + 1e-12 {
            continue;
        }
        // A NaN or infinite value is a miss without bound.
        let excess = if t.is_finite() {
            db(*t) - db(goal(*f))
        } else {
            f64::INFINITY
        };
        if excess > worst.1 || worst.0.is_nan() {
            worst = (*f, excess);
        }
    }
    worst
}

impl Assessment {
    /// Whether the closed loop is robustly stable: nominally stable, mu's upper bound below
    /// 1 everywhere, and every exact plant of the sweeps stable.
    pub fn robustly_stable(&self) -> bool {
        self.nominal_stability.is_stable()
            && self.mu.as_ref().is_some_and(|m| m.peak_upper < 1.0)
            && self.vertices.as_ref().is_none_or(Sweep::all_stable)
            && self.monte_carlo.all_stable()
    }

    /// The envelope over every stable exact plant evaluated: the Monte Carlo draws and the
    /// vertices (max of both, per frequency); empty when none was evaluated.
    pub fn envelope(&self) -> Vec<f64> {
        let mut e = self.monte_carlo.envelope.clone();
        if let Some(v) = &self.vertices {
            if e.is_empty() {
                e = v.envelope.clone();
            } else {
                for (x, y) in e.iter_mut().zip(&v.envelope) {
                    *x = x.max(*y);
                }
            }
        }
        e
    }

    /// The worst site's nominal transmissibility per frequency.
    pub fn nominal_worst(&self) -> Vec<f64> {
        self.nominal
            .iter()
            .map(|row| row.iter().copied().fold(0.0, f64::max))
            .collect()
    }

    /// The verdict on the g-LIMIT goal.
    pub fn verdict(&self) -> Verdict {
        let (hz, excess) = worst_excess(&self.grid, &self.nominal_worst());
        let unstable = !self.nominal_stability.is_stable();
        if unstable || excess > 0.0 {
            return Verdict::Misses {
                hz,
                by_db: if unstable { f64::INFINITY } else { excess },
            };
        }
        if !self.robustly_stable() {
            return Verdict::MeetsNominally {
                hz: f64::NAN,
                by_db: f64::INFINITY,
            };
        }
        let envelope = self.envelope();
        if envelope.is_empty() {
            // No stable draw or vertex was evaluated: nothing shows the goal met robustly.
            return Verdict::MeetsNominally {
                hz: f64::NAN,
                by_db: f64::INFINITY,
            };
        }
        let (hz, excess) = worst_excess(&self.grid, &envelope);
        if excess > 0.0 {
            Verdict::MeetsNominally { hz, by_db: excess }
        } else {
            Verdict::MeetsRobustly { margin_db: -excess }
        }
    }
}

/// Why an assessment failed.
pub type AssessError = super::design::DesignError;

/// The steps of [`assess`], in order, for a progress display or a stage timer
/// ([`assess_observed`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssessStage {
    /// The controller on the nominal plant, the closed and open loops' eigenvalues, the LFT.
    Nominal,
    /// mu over its grid.
    Mu,
    /// The vertex sweep on the exact plants.
    Vertices,
    /// The Monte Carlo on the exact plants.
    MonteCarlo,
    /// The nominal and open-loop transmissibility, the travel budget and the margins.
    Margins,
}

impl AssessStage {
    /// Every stage, in the order [`assess`] runs them.
    pub const ALL: [AssessStage; 5] = [
        AssessStage::Nominal,
        AssessStage::Mu,
        AssessStage::Vertices,
        AssessStage::MonteCarlo,
        AssessStage::Margins,
    ];
}

/// Assesses `gains` on `config` over `set`: the nominal loop, mu, the vertices (when at most
/// 2^12), `draws` Monte Carlo draws from `seed`, the travel budget, and the transmissibility.
pub fn assess(
    config: &Config,
    set: &UncertaintySet,
    gains: &Gains,
    draws: usize,
    seed: u64,
) -> Result<Assessment, AssessError> {
    assess_observed(config, set, gains, draws, seed, None, &mut |_| {})
}

/// [`assess`], calling `progress` as each of its stages starts, with mu over the set already
/// computed for these gains on this set when `mu` is given (the design's full check's:
/// [`super::Design::mu`]), instead of computing it again.
#[allow(clippy::too_many_arguments)] // assess's inputs, the curve known, the observer
pub fn assess_observed(
    config: &Config,
    set: &UncertaintySet,
    gains: &Gains,
    draws: usize,
    seed: u64,
    mu: Option<MuCurve>,
    progress: &mut dyn FnMut(AssessStage),
) -> Result<Assessment, AssessError> {
    progress(AssessStage::Nominal);
    let nominal = Matrices::from_reference(&Reference::new(config.clone())?);
    let controller = Controller::design(&nominal, gains, Loops::BOTH)?;
    let open_controller = Controller::design(&nominal, gains, Loops::OFF)?;
    let mut a = assess_loop(
        config,
        set,
        &nominal,
        controller,
        open_controller,
        draws,
        seed,
        mu,
        progress,
    )?;
    a.gains = Some(*gains);
    Ok(a)
}

/// [`assess`] for any controller `y_s -> u` designed on the nominal plant (`Dc` zero on the
/// accelerometers), such as the model-based reference: the same stages, the same verdict.
pub fn assess_controller(
    config: &Config,
    set: &UncertaintySet,
    controller: &Controller,
    draws: usize,
    seed: u64,
) -> Result<Assessment, AssessError> {
    let nominal = Matrices::from_reference(&Reference::new(config.clone())?);
    let nk = controller.ac.nrows();
    // The loop opened: the controller's outputs cut, its (stable) states left unobserved.
    let open_controller = Controller {
        ac: -DMatrix::<f64>::identity(nk, nk),
        bc: DMatrix::zeros(nk, controller.bc.ncols()),
        cc: DMatrix::zeros(controller.cc.nrows(), nk),
        dc: DMatrix::zeros(controller.dc.nrows(), controller.dc.ncols()),
    };
    assess_loop(
        config,
        set,
        &nominal,
        controller.clone(),
        open_controller,
        draws,
        seed,
        None,
        &mut |_| {},
    )
}

#[allow(clippy::too_many_arguments)] // the stages' inputs, each used once
fn assess_loop(
    config: &Config,
    set: &UncertaintySet,
    nominal: &Matrices,
    controller: Controller,
    open_controller: Controller,
    draws: usize,
    seed: u64,
    known_mu: Option<MuCurve>,
    progress: &mut dyn FnMut(AssessStage),
) -> Result<Assessment, AssessError> {
    let open_loop = ClosedLoop::new(nominal, &open_controller);
    let cl = ClosedLoop::new(nominal, &controller);
    let eig = eigenvalues(&cl.a).map_err(super::MuCurveError::from)?;
    let open_eig = eigenvalues(&nominal.a).map_err(super::MuCurveError::from)?;
    let nominal_stability = Stability::of(&eig);
    let lft = Lft::new(config, set, &controller)?;
    progress(AssessStage::Mu);
    let mu = match known_mu {
        _ if !nominal_stability.is_stable() => None,
        Some(curve) => Some(curve),
        None => Some(mu_curve(&lft, &mu_grid(&lft)?)?),
    };
    let mut modes = resonances(&eig);
    modes.extend(resonances(&open_eig));
    let grid = envelope_grid(&modes);
    let sites = sites(config);
    progress(AssessStage::Vertices);
    let vertices = match vertices(set) {
        Some(v) => Some(sweep(
            config,
            set,
            &controller,
            &v,
            Points::Vertices,
            &grid,
            &sites,
        )?),
        None => None,
    };
    progress(AssessStage::MonteCarlo);
    let draws = monte_carlo(set, draws, seed);
    let monte_carlo = sweep(
        config,
        set,
        &controller,
        &draws,
        Points::MonteCarlo { seed },
        &grid,
        &sites,
    )?;
    progress(AssessStage::Margins);
    let response = SiteResponse::new(&cl, &sites);
    let nominal_t: Vec<Vec<f64>> = grid
        .iter()
        .map(|f| {
            response
                .at(*f)
                .unwrap_or_else(|| alloc::vec![f64::INFINITY; sites.len()])
        })
        .collect();
    let open = SiteResponse::new(&open_loop, &sites).worst(&grid);
    // An exact unstable plant: the worst sampled point, else along mu's direction.
    let sampled = [vertices.as_ref(), Some(&monte_carlo)]
        .into_iter()
        .flatten()
        .filter(|s| !s.all_stable())
        .map(|s| (s.worst.clone(), s.worst_abscissa))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let destabilising = match (sampled, &mu) {
        (Some(p), _) => Some(p),
        (None, Some(mu)) if mu.peak_upper >= 1.0 => {
            along_direction(config, set, &controller, &mu.direction(&lft.blocks))
        }
        _ => None,
    };
    let travel = travel(nominal, &controller);
    let margins = super::margins::margins(nominal, &controller);
    Ok(Assessment {
        margins,
        set: set.clone(),
        gains: None,
        controller,
        open_controller,
        nominal_stability,
        open_stability: Stability::of(&open_eig),
        blocks: lft.blocks.clone(),
        mu,
        vertices,
        monte_carlo,
        travel,
        sites,
        grid,
        nominal: nominal_t,
        open,
        destabilising,
    })
}

/// The first exact plant along the normalised real direction `direction` (scaled from the
/// centre towards the box boundary in 20 steps) whose closed loop is unstable, with its
/// largest real part.
pub fn along_direction(
    config: &Config,
    set: &UncertaintySet,
    controller: &Controller,
    direction: &[f64],
) -> Option<(Vec<f64>, f64)> {
    for step in 1..=20 {
        let t = step as f64 / 20.0;
        let delta: Vec<f64> = direction.iter().map(|d| d * t).collect();
        let values = set.at(&delta);
        let plant = set.plant(config, &values).ok()?;
        let eig = eigenvalues(&ClosedLoop::new(&plant, controller).a).ok()?;
        if !Stability::of(&eig).is_stable() {
            return Some((values, spectral_abscissa(&eig)));
        }
    }
    None
}
