//! The TM's section 5 cases in the report: each run on the linear closed loop and on the
//! nonlinear truth model, and what the comparison concludes.

use crate::analysis::cases::{Case, Comparison};

/// One case, run on both models.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseOutcome {
    /// The two runs (their traces are what `caseN.csv` and the plots show).
    pub comparison: Comparison,
    /// What the comparison concludes.
    pub verdict: CaseVerdict,
    /// Case 3 only: whether and when the linear response settles.
    pub settling: Option<Settling>,
}

/// Which of the two models of a case.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// The linear closed loop of eq. (76).
    Linear,
    /// The nonlinear rigid-body truth model.
    Nonlinear,
}

impl Model {
    /// `linear` or `nonlinear`.
    pub fn name(self) -> &'static str {
        match self {
            Model::Linear => "linear",
            Model::Nonlinear => "nonlinear",
        }
    }
}

/// The comparison of a case's two runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CaseVerdict {
    /// Both ran to the end: the worst difference over every sensor output, relative to its
    /// sensor group's full scale ([`Comparison::worst_relative`]).
    Compared {
        /// The worst relative difference.
        worst_relative: f64,
    },
    /// A run diverged (a state beyond any physical bound, or non-finite).
    Diverged {
        /// When (s): the earlier of the two runs' divergence times.
        at: f64,
        /// Which model diverged first (the linear one when both did at once).
        model: Model,
    },
    /// Both ran, but no finite difference came out (a NaN output, or no output at all).
    NoFiniteDifference,
}

/// Whether the linear response of case 3 settles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Settling {
    /// Within 2 % of the initial displacement from this time on (s).
    Settles {
        /// The settling time (s).
        seconds: f64,
    },
    /// Still outside 2 % at the end of the run.
    DoesNotSettle,
}

impl CaseOutcome {
    /// The verdict on `comparison`: divergence first, then the worst relative difference
    /// (NaN in any output makes the whole difference NaN: never a small one).
    pub fn new(comparison: Comparison) -> CaseOutcome {
        let worst = comparison.worst_relative().into_iter().reduce(|a, b| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        });
        let verdict = match (comparison.diverged_at(), worst) {
            (Some(at), _) => CaseVerdict::Diverged {
                at,
                model: if comparison.linear.diverged_at == Some(at) {
                    Model::Linear
                } else {
                    Model::Nonlinear
                },
            },
            (None, Some(w)) if w.is_finite() => CaseVerdict::Compared { worst_relative: w },
            _ => CaseVerdict::NoFiniteDifference,
        };
        let settling = (comparison.case == Case::InitialDisplacement).then(|| {
            match comparison.settling_time() {
                Some(seconds) => Settling::Settles { seconds },
                None => Settling::DoesNotSettle,
            }
        });
        CaseOutcome {
            comparison,
            verdict,
            settling,
        }
    }

    /// The case.
    pub fn case(&self) -> Case {
        self.comparison.case
    }
}
