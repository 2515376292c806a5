//! The fixed-structure design against the model-based reference ([`super::reference`]),
//! both through the same robust analysis: whether the g-LIMIT loops' structure or the
//! physics limits the margin to the goal.

use alloc::vec::Vec;

use super::reference::{ReferenceDesign, ReferenceError, reference};
use super::{Bound, Constraint, Constraints, Design, constraints_of_controller};
use crate::analysis::robust::assess::{
    Assessment, Verdict, assess, assess_controller, worst_excess,
};
use crate::analysis::robust::set::{Ranges, UncertaintySet};
use crate::config::Config;

/// The margin (dB) by which the reference must beat the fixed structure before the
/// structure is called the limit: the design's own search tolerance is 0.02 dB in the
/// margin, its full check rounds the gains, and the two margins come from the same
/// analysis of the same plants, so a tenth of a dB is a real difference.
pub const STRUCTURE_TOLERANCE_DB: f64 = 0.1;

/// One controller through the robust analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The controller's order (states).
    pub order: usize,
    /// Everything the analysis says about it.
    pub assessment: Assessment,
    /// The verdict on the goal.
    pub verdict: Verdict,
    /// The smallest margin (dB) of the envelope over the vertices and the Monte Carlo to
    /// the goal over 0.01-10 Hz; `-inf` when some plant's transmissibility is unbounded.
    pub margin_db: f64,
    /// The nominal loop's smallest margin (dB) to the goal over 0.01-10 Hz.
    pub nominal_margin_db: f64,
    /// The design's constraints as this controller meets them (travel, delay margin,
    /// sampled loop, unmodelled dynamics), checked on the set's plants; empty when some
    /// plant of the set is unstable.
    pub constraints: Vec<Bound>,
}

impl Row {
    /// The row of a controller of `order` states from its assessment and the design's
    /// constraints as it meets them (robust stability and mu, the assessment's, are dropped
    /// from them).
    pub fn new(order: usize, assessment: Assessment, constraints: Vec<Bound>) -> Row {
        let constraints = constraints
            .into_iter()
            .filter(|b| !matches!(b.constraint, Constraint::Stability | Constraint::Mu))
            .collect();
        let (_, excess) = worst_excess(&assessment.grid, &assessment.envelope());
        let (_, nominal) = worst_excess(&assessment.grid, &assessment.nominal_worst());
        Row {
            order,
            verdict: assessment.verdict(),
            margin_db: -excess,
            nominal_margin_db: -nominal,
            assessment,
            constraints,
        }
    }

    /// Robustly stable (vertices, Monte Carlo, mu) and within every constraint.
    pub fn admissible(&self) -> bool {
        self.assessment.robustly_stable()
            && !self.constraints.is_empty()
            && self.constraints.iter().all(|b| !b.violated())
    }

    /// The value reached for one constraint, if it was checked.
    pub fn bound(&self, constraint: Constraint) -> Option<&Bound> {
        self.constraints.iter().find(|b| b.constraint == constraint)
    }
}

/// What limits the margin, as the comparison finds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Limit {
    /// The reference, admissible, beats the fixed structure by `by_db` (more than
    /// [`STRUCTURE_TOLERANCE_DB`]), or the fixed structure is not admissible and the
    /// reference is: a richer controller would do better under the same constraints.
    Structure {
        /// The reference's margin less the fixed structure's (dB); infinite when the fixed
        /// structure is not admissible.
        by_db: f64,
    },
    /// Both are admissible and the reference does no better (the fixed structure's margin
    /// less the reference's, `by_db`, is above `-STRUCTURE_TOLERANCE_DB`): no sign that the
    /// structure is what limits the margin. Not a proof that no controller does better: the
    /// reference minimises the goal's weighted mean square, not its peak.
    ReferenceNoBetter {
        /// The fixed structure's margin less the reference's (dB).
        by_db: f64,
    },
    /// The reference is not admissible: it says nothing about the structure.
    Inconclusive {
        /// The first constraint the reference misses; `None` when it is not robustly
        /// stable (and its constraints were not all checked).
        violated: Option<Constraint>,
    },
}

/// The two controllers, side by side.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// The fixed-structure design (the g-LIMIT loops).
    pub fixed: Row,
    /// The model-based reference.
    pub reference: Row,
    /// How the reference was made.
    pub design: ReferenceDesign,
}

impl Comparison {
    /// What limits the margin ([`Limit`]).
    pub fn limit(&self) -> Limit {
        limit(&self.fixed, &self.reference)
    }
}

/// [`Comparison::limit`] of two rows.
pub fn limit(fixed: &Row, reference: &Row) -> Limit {
    if !reference.admissible() {
        let violated = reference
            .assessment
            .robustly_stable()
            .then(|| {
                reference
                    .constraints
                    .iter()
                    .find(|b| b.violated())
                    .map(|b| b.constraint)
            })
            .flatten();
        return Limit::Inconclusive { violated };
    }
    if !fixed.admissible() {
        return Limit::Structure {
            by_db: f64::INFINITY,
        };
    }
    let by = reference.margin_db - fixed.margin_db;
    if by > STRUCTURE_TOLERANCE_DB {
        Limit::Structure { by_db: by }
    } else {
        Limit::ReferenceNoBetter { by_db: -by }
    }
}

/// The row of the fixed-structure `design` for `config` over the set of `ranges`, assessed
/// with `draws` Monte Carlo draws from `seed`.
pub fn design_row(
    config: &Config,
    ranges: &Ranges,
    design: &Design,
    draws: usize,
    seed: u64,
) -> Result<Row, ReferenceError> {
    let set = UncertaintySet::new(*ranges, config.umbilical_count(), config.module_count());
    let assessment = assess(config, &set, &design.gains, draws, seed)?;
    Ok(Row::new(
        design.controller.ac.nrows(),
        assessment,
        design.constraints.clone(),
    ))
}

/// The model-based reference for `config` over the set of `ranges` under `constraints`,
/// assessed with `draws` Monte Carlo draws from `seed`, beside `fixed` (the fixed-structure
/// controller's row: [`design_row`], or a report's own assessment of its controller).
pub fn compare(
    config: &Config,
    ranges: &Ranges,
    constraints: &Constraints,
    fixed: Row,
    draws: usize,
    seed: u64,
) -> Result<Comparison, ReferenceError> {
    let set = UncertaintySet::new(*ranges, config.umbilical_count(), config.module_count());
    let model = reference(config, ranges, constraints)?;
    let model_assessment = assess_controller(config, &set, &model.controller, draws, seed)?;
    let model_constraints =
        constraints_of_controller(config, ranges, constraints, &model.controller, None)?;
    Ok(Comparison {
        fixed,
        reference: Row::new(model.order(), model_assessment, model_constraints),
        design: model,
    })
}
