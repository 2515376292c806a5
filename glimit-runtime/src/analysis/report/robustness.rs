//! The robustness section of the report: how one controller fares over the declared
//! uncertainty set, judged once here (the CLI, `report.json` and the tests read the same
//! fields).

use alloc::string::String;
use alloc::vec::Vec;

use crate::analysis::control::ClosedLoop;
use crate::analysis::freq::{Site, SiteResponse, db, goal, refine_peak};
use crate::analysis::robust::assess::worst_excess;
use crate::analysis::robust::design::Bound;
use crate::analysis::robust::travel::TravelError;
use crate::analysis::robust::{Assessment, Verdict};
use crate::matrices::Matrices;

/// The frequencies of the transmissibility table (Hz): one per decade of the goal's band.
pub const DECADES_HZ: [f64; 4] = [0.01, 0.1, 1.0, 10.0];

/// A value judged against the goal at one frequency.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Judgement {
    /// Finite and at or under the goal.
    Meets,
    /// Above the goal, or unbounded (a pole on the imaginary axis).
    Misses,
    /// No value (no curve: nothing was evaluated).
    NotAvailable,
}

impl Judgement {
    /// The judgement of a transmissibility `value` (linear) against the goal `goal_db`.
    pub fn of(value: Option<f64>, goal_db: f64) -> Judgement {
        match value {
            Some(v) if v.is_finite() && db(v) <= goal_db => Judgement::Meets,
            Some(_) => Judgement::Misses,
            None => Judgement::NotAvailable,
        }
    }

    /// `meets`, `misses` or `n/a`.
    pub fn name(self) -> &'static str {
        match self {
            Judgement::Meets => "meets",
            Judgement::Misses => "misses",
            Judgement::NotAvailable => "n/a",
        }
    }
}

/// One row of the transmissibility table: the worst site's largest singular value at the
/// grid point nearest `hz`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecadeRow {
    /// The frequency (Hz).
    pub hz: f64,
    /// The goal there (dB).
    pub goal_db: f64,
    /// The nominal closed loop (linear gain).
    pub nominal: Option<f64>,
    /// Its judgement.
    pub nominal_judgement: Judgement,
    /// The envelope over the stable draws and vertices (linear gain).
    pub envelope: Option<f64>,
    /// Its judgement.
    pub envelope_judgement: Judgement,
    /// The open loop (linear gain).
    pub open: Option<f64>,
}

/// A refined peak of a transmissibility curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Peak {
    /// The largest value (linear gain) and where (Hz).
    At {
        /// Where (Hz).
        hz: f64,
        /// The value (linear gain).
        value: f64,
    },
    /// The curve is zero everywhere (no umbilical couples the base), or has no finite value.
    NoTransmission,
}

/// The travel budget, judged against the set's travel limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TravelVerdict {
    /// The limit (m).
    pub limit: f64,
    /// The 1 micro-g accelerometer bias's peak travel (m).
    pub bias: f64,
    /// Its worst axis (0, 1, 2: x, y, z).
    pub bias_axis: usize,
    /// When it peaks (s).
    pub bias_at: f64,
    /// Whether it is within the limit.
    pub bias_within: bool,
    /// The 1 micro-g quasi-steady base step's peak travel (m).
    pub base: f64,
    /// Whether it is within the limit.
    pub base_within: bool,
}

/// Robust stability over the set.
#[derive(Clone, Debug, PartialEq)]
pub enum RobustStability {
    /// Nominally stable, mu below 1 everywhere, and every exact plant of the sweeps stable.
    Robust,
    /// Not robust: an exact plant of the set found unstable (its parameter values, as
    /// [`crate::analysis::robust::UncertaintySet::describe`] reads them, and its largest
    /// real part, 1/s), or none found although mu reaches 1.
    NotRobust {
        /// The destabilising point and its largest real part, if one was found.
        at: Option<(Vec<f64>, f64)>,
    },
}

/// The worst nominal margin to the goal over its band.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalMargin {
    /// Where the margin is smallest (Hz).
    pub hz: f64,
    /// The margin (dB): positive under the goal, negative where it misses.
    pub margin_db: f64,
    /// The site where the nominal loop is worst there (`centre of mass`, `accelerometer 3`).
    pub site: String,
    /// The base-acceleration direction that site's largest singular value comes from: the
    /// moduli of its right singular vector along x, y, z (a unit vector).
    pub direction: [f64; 3],
}

impl GoalMargin {
    /// The axis holding most of [`GoalMargin::direction`] (0 x, 1 y, 2 z) and its share of
    /// the direction's squared norm.
    pub fn main_axis(&self) -> (usize, f64) {
        let d = self.direction;
        let i = (0..3).max_by(|&i, &j| d[i].total_cmp(&d[j])).unwrap_or(0);
        (i, d[i] * d[i])
    }
}

/// The robustness section.
#[derive(Clone, Debug, PartialEq)]
pub struct Robustness {
    /// The assessment the section was judged from (its curves feed the files; the
    /// stability of the nominal and open loops is its `nominal_stability` and
    /// `open_stability`).
    pub assessment: Assessment,
    /// Robust stability over the set.
    pub robust: RobustStability,
    /// The travel budget, or why it has none.
    pub travel: Result<TravelVerdict, TravelError>,
    /// The transmissibility table, one row per decade.
    pub decades: Vec<DecadeRow>,
    /// The open loop's refined peak.
    pub open_peak: Peak,
    /// The nominal closed loop's refined peak.
    pub closed_peak: Peak,
    /// The nominal margin to the goal (`None` when the nominal curve is not finite at some
    /// frequency of the grid: a pole on the imaginary axis there).
    pub nominal_margin: Option<GoalMargin>,
    /// The verdict on the goal.
    pub verdict: Verdict,
}

/// The value of a curve at the grid point nearest `f`.
fn at(grid: &[f64], values: &[f64], f: f64) -> Option<f64> {
    grid.iter()
        .zip(values)
        .min_by(|a, b| (a.0 / f).ln().abs().total_cmp(&(b.0 / f).ln().abs()))
        .map(|(_, v)| *v)
}

/// The refined peak of `values` (sampled on `grid`) of the worst site of `cl`.
/// A curve with no finite value, or zero everywhere, has no peak.
fn peak(cl: &ClosedLoop, sites: &[Site], grid: &[f64], values: &[f64]) -> Peak {
    let response = SiteResponse::new(cl, sites);
    match refine_peak(grid, values, &|f| {
        response.at(f).map(|v| v.into_iter().fold(0.0, f64::max))
    }) {
        Some((hz, value)) if value > 0.0 => Peak::At { hz, value },
        _ => Peak::NoTransmission,
    }
}

/// The verdict on the goal of a controller whose assessment says `goal` and that meets the
/// design's `constraints` as they say: a controller that misses one (the first) misses the
/// goal, however its transmissibility meets it, since the constraint is part of what was
/// asked; a goal the transmissibility misses stays the verdict.
pub fn verdict(goal: Verdict, constraints: &[Bound]) -> Verdict {
    match (goal, constraints.iter().find(|b| b.violated())) {
        (Verdict::MeetsRobustly { .. } | Verdict::MeetsNominally { .. }, Some(b)) => {
            Verdict::MissesConstraint {
                constraint: b.constraint,
                value: b.value,
                limit: b.limit,
            }
        }
        _ => goal,
    }
}

impl Robustness {
    /// Judges `assessment`, whose nominal model is `nominal`, for a controller that meets
    /// the design's `constraints` as they say: a goal met with a constraint missed is
    /// [`Verdict::MissesConstraint`].
    pub fn new(assessment: Assessment, nominal: &Matrices, constraints: &[Bound]) -> Robustness {
        let a = &assessment;
        let robust = if a.robustly_stable() {
            RobustStability::Robust
        } else {
            RobustStability::NotRobust {
                at: a.destabilising.clone(),
            }
        };
        let limit = a.set.ranges.travel_limit;
        let travel = a.travel.map(|t| TravelVerdict {
            limit,
            bias: t.bias.peak,
            bias_axis: t.bias.axis,
            bias_at: t.bias.at,
            bias_within: t.bias.peak <= limit,
            base: t.base.peak,
            base_within: t.base.peak <= limit,
        });
        let worst = a.nominal_worst();
        let envelope = a.envelope();
        let decades = DECADES_HZ
            .iter()
            .map(|&hz| {
                let goal_db = db(goal(hz));
                let nominal = at(&a.grid, &worst, hz);
                let envelope = at(&a.grid, &envelope, hz);
                DecadeRow {
                    hz,
                    goal_db,
                    nominal,
                    nominal_judgement: Judgement::of(nominal, goal_db),
                    envelope,
                    envelope_judgement: Judgement::of(envelope, goal_db),
                    open: at(&a.grid, &a.open, hz),
                }
            })
            .collect();
        let open_peak = peak(
            &ClosedLoop::new(nominal, &a.open_controller),
            &a.sites,
            &a.grid,
            &a.open,
        );
        let closed_peak = peak(
            &ClosedLoop::new(nominal, &a.controller),
            &a.sites,
            &a.grid,
            &worst,
        );
        let (hz, excess) = worst_excess(&a.grid, &worst);
        let nominal_margin = excess
            .is_finite()
            .then(|| {
                let response =
                    SiteResponse::new(&ClosedLoop::new(nominal, &a.controller), &a.sites);
                let (site, _, direction) = response.worst_site_at(hz)?;
                Some(GoalMargin {
                    hz,
                    margin_db: -excess,
                    site: a.sites[site].name.clone(),
                    direction,
                })
            })
            .flatten();
        Robustness {
            robust,
            travel,
            decades,
            open_peak,
            closed_peak,
            nominal_margin,
            verdict: verdict(a.verdict(), constraints),
            assessment,
        }
    }
}
