//! The report as a typed result: everything `glimit report` (and `simulate`, `freq`,
//! `robust`) concludes about one spec, each verdict an enum carrying its evidence.
//!
//! [`Report::run`] computes and decides; the command-line tool only renders a [`Report`]
//! as text, CSV and plots, and [`Report::to_json`] is `report.json`. The sections:
//!
//! - the controller and where its gains come from ([`Chosen`]);
//! - the warnings ([`Warning`]);
//! - the open-loop modes of A_p;
//! - the TM's section 5 cases ([`CaseOutcome`], [`CaseVerdict`], [`Settling`]);
//! - robustness and transmissibility ([`Robustness`]);
//! - the residual acceleration ([`ResidualAcceleration`]);
//! - the sampled-data loop and the slowest robust rate ([`SampledLoop`]).

mod cases;
mod curves;
mod json;
mod layout;
mod residual;
mod robustness;
mod sampled;
mod warnings;

use alloc::string::String;
use alloc::vec::Vec;

pub use cases::{CaseOutcome, CaseVerdict, Model, Settling};
pub use curves::{DIRECT_HZ, FrequencyCurves};
pub use layout::{LayoutError, layout_errors};
pub use residual::ResidualAcceleration;
pub use robustness::{
    DECADES_HZ, DecadeRow, GoalMargin, Judgement, Peak, RobustStability, Robustness, TravelVerdict,
};
pub use sampled::{
    RATE_FLOOR_HZ, RATE_TOP_HZ, RateSkip, SAMPLED_LO_HZ, SampledLoop, Search, UNRESOLVED,
};
pub use warnings::{CONDITION_WARNING, Warning, model_warnings, spec_warnings, warnings};

use crate::analysis::cases::{Case, RunError, run};
use crate::analysis::control::Gains;
use crate::analysis::modes::{Mode, ModesError};
use crate::analysis::robust::design::tradeoff::{AXES, Axis, Front, tradeoff};
use crate::analysis::robust::design::{Bound, constraints_of};
use crate::analysis::robust::{AssessStage, Design, DesignError, UncertaintySet, assess_observed};
use crate::error::ModelError;
use crate::matrices::Matrices;
use crate::reference::Reference;
use crate::spec::{GainSource, Spec};
use crate::truth::TruthModel;

/// Which parts of the analysis a command runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parts {
    /// `glimit report`: the modes, the three cases, robustness, the residual acceleration,
    /// the sampled loop and the slowest robust rate.
    Report,
    /// `glimit simulate --case N`: one case (case 1 runs with the loops open: no design).
    Case(Case),
    /// `glimit freq`: robustness and transmissibility, and the sampled loop (no search).
    Freq,
    /// `glimit robust`: robustness alone.
    Robust,
}

/// The Monte Carlo over the declared set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// Draws on the exact perturbed plants (at least 1).
    pub draws: usize,
    /// The seed (draw `i` is ChaCha8 stream `i` of it).
    pub seed: u64,
}

impl Default for Options {
    /// The command-line defaults: 10 000 draws, seed 1.
    fn default() -> Self {
        Options {
            draws: 10_000,
            seed: 1,
        }
    }
}

/// The stages of [`Report::run`], in order, for a progress display.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The controller (the design over the set, or `[control]`).
    Design,
    /// The open-loop modes.
    Modes,
    /// One of the TM's cases on both models.
    Case(Case),
    /// One step of robustness: mu, the vertices, the Monte Carlo, the travel and the
    /// transmissibility.
    Robustness(AssessStage),
    /// The residual acceleration.
    Residual,
    /// The sampled loop at the spec's rate.
    Sampled,
    /// The slowest rate that keeps every plant of the set stable (`report` only).
    RateSearch,
}

impl Parts {
    /// The stages this run goes through, in order.
    pub fn stages(self) -> Vec<Stage> {
        match self {
            Parts::Report => {
                let mut s = alloc::vec![Stage::Design, Stage::Modes];
                s.extend(Case::ALL.iter().map(|c| Stage::Case(*c)));
                s.extend(AssessStage::ALL.map(Stage::Robustness));
                s.extend([Stage::Residual, Stage::Sampled, Stage::RateSearch]);
                s
            }
            Parts::Case(c) => alloc::vec![Stage::Design, Stage::Case(c)],
            Parts::Freq | Parts::Robust => {
                let mut s = alloc::vec![Stage::Design];
                s.extend(AssessStage::ALL.map(Stage::Robustness));
                if self == Parts::Freq {
                    s.push(Stage::Sampled);
                }
                s
            }
        }
    }
}

/// The controller the analysis uses, and where its gains come from.
#[derive(Clone, Debug, PartialEq)]
pub struct Chosen {
    /// Its gains.
    pub gains: Gains,
    /// Where they come from; `None` for no controller (only open-loop work,
    /// `simulate --case 1`).
    pub source: Option<GainSource>,
    /// The design the gains come from, with what it met and what held it back (`None` when
    /// `[control]` gives every gain).
    pub design: Option<Design>,
    /// The design's constraints as the controller actually used meets them (the design's
    /// own for a designed controller; checked apart for `[control]`'s gains, robust
    /// stability and mu left to the assessment); empty for `simulate`, which judges none.
    pub constraints: Vec<Bound>,
}

/// Why a report cannot be computed at all (a part that fails on its own, such as the
/// residual or the sampled loop, is a typed part of the [`Report`] instead).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReportError {
    /// The controller design failed.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// The truth model cannot be built.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The modes cannot be computed.
    #[error(transparent)]
    Modes(#[from] ModesError),
    /// A case cannot run.
    #[error(transparent)]
    Case(#[from] RunError),
    /// The model-based reference cannot be made.
    #[error(transparent)]
    Reference(#[from] crate::analysis::robust::design::reference::ReferenceError),
}

/// Everything the analysis of one spec concludes.
#[derive(Clone, Debug)]
pub struct Report {
    /// The spec's name.
    pub name: String,
    /// What was run.
    pub parts: Parts,
    /// The options it ran with.
    pub options: Options,
    /// The nominal model.
    pub matrices: Matrices,
    /// The controller.
    pub controller: Chosen,
    /// What is legal but suspect.
    pub warnings: Vec<Warning>,
    /// The open-loop modes of A_p (`report` only).
    pub modes: Option<Vec<Mode>>,
    /// The TM's cases that ran.
    pub cases: Vec<CaseOutcome>,
    /// Robustness and transmissibility (`report`, `freq`, `robust`).
    pub robustness: Option<Robustness>,
    /// The residual acceleration (`report`).
    pub residual: Option<ResidualAcceleration>,
    /// The sampled loop (`report`, `freq`).
    pub sampled: Option<SampledLoop>,
}

impl Report {
    /// The default controller's design for `spec` (whose resolved model is `reference`)
    /// under its declared constraints, whatever `[control]` gives (`glimit design`).
    pub fn design(spec: &Spec, reference: &Reference) -> Result<Design, ReportError> {
        let ranges = spec.ranges();
        Ok(crate::analysis::robust::design(
            reference.config(),
            &ranges,
            &spec.constraints(&ranges),
        )?)
    }

    /// The model-based reference for `spec` beside `fixed`, the fixed-structure controller's
    /// row ([`crate::analysis::robust::design::compare`]), assessed with `options`' draws
    /// (`glimit design --reference`, `glimit report --reference`).
    pub fn comparison(
        spec: &Spec,
        reference: &Reference,
        fixed: crate::analysis::robust::design::compare::Row,
        options: Options,
    ) -> Result<crate::analysis::robust::design::compare::Comparison, ReportError> {
        let ranges = spec.ranges();
        Ok(crate::analysis::robust::design::compare::compare(
            reference.config(),
            &ranges,
            &spec.constraints(&ranges),
            fixed,
            options.draws,
            options.seed,
        )?)
    }

    /// The row of the fixed-structure `design` of `spec` for [`Report::comparison`],
    /// assessed with `options`' draws.
    pub fn design_row(
        spec: &Spec,
        reference: &Reference,
        design: &Design,
        options: Options,
    ) -> Result<crate::analysis::robust::design::compare::Row, ReportError> {
        Ok(crate::analysis::robust::design::compare::design_row(
            reference.config(),
            &spec.ranges(),
            design,
            options.draws,
            options.seed,
        )?)
    }

    /// The row of this report's own controller for [`Report::comparison`] (its assessment
    /// and constraints, as the report judged them); `None` without the robustness part.
    pub fn row(&self) -> Option<crate::analysis::robust::design::compare::Row> {
        let r = self.robustness.as_ref()?;
        Some(crate::analysis::robust::design::compare::Row::new(
            r.assessment.controller.ac.nrows(),
            r.assessment.clone(),
            self.controller.constraints.clone(),
        ))
    }

    /// The trade-off of the default design for `spec` along each declared axis
    /// ([`AXES`]: the unmodelled dynamics' only when they are on), at the axis' default
    /// ratios to its declared value (`glimit design --tradeoff`). `design` is
    /// [`Report::design`] of `spec`, which stands for the declared values. `progress` is
    /// called before each design, at most
    /// [`most_designs`](crate::analysis::robust::design::tradeoff::most_designs) times.
    pub fn tradeoff(
        spec: &Spec,
        reference: &Reference,
        design: &Design,
        progress: &mut dyn FnMut(Axis, f64),
    ) -> Result<Vec<Front>, ReportError> {
        let ranges = spec.ranges();
        let constraints = spec.constraints(&ranges);
        let mut fronts = Vec::new();
        for axis in AXES {
            let Some(declared) = axis.declared(&constraints) else {
                continue;
            };
            let values: Vec<f64> = axis.ratios().iter().map(|r| r * declared).collect();
            let front = tradeoff(
                reference.config(),
                &ranges,
                &constraints,
                axis,
                &values,
                Some(design),
                progress,
            )?;
            fronts.extend(front);
        }
        Ok(fronts)
    }

    /// Runs `parts` of the analysis of `spec`, whose resolved model is `reference`, calling
    /// `progress` as each stage starts.
    pub fn run(
        spec: &Spec,
        reference: &Reference,
        parts: Parts,
        options: Options,
        progress: &mut dyn FnMut(Stage),
    ) -> Result<Report, ReportError> {
        let config = reference.config();
        let ranges = spec.ranges();
        progress(Stage::Design);
        let controller = if parts == Parts::Case(Case::DirectForce) {
            Chosen {
                gains: Gains::default(),
                source: None,
                design: None,
                constraints: Vec::new(),
            }
        } else {
            let c = spec.controller(config, &ranges)?;
            let constraints = match (&c.source, &c.design) {
                (GainSource::Designed, Some(d)) => d.constraints.clone(),
                _ if matches!(parts, Parts::Case(_)) => Vec::new(),
                _ => constraints_of(config, &ranges, &spec.constraints(&ranges), &c.gains)?,
            };
            Chosen {
                gains: c.gains,
                source: Some(c.source),
                design: c.design,
                constraints,
            }
        };
        let matrices = Matrices::from_reference(reference);
        let mut report = Report {
            name: spec.name.clone(),
            parts,
            options,
            warnings: warnings(spec, reference),
            modes: None,
            cases: Vec::new(),
            robustness: None,
            residual: None,
            sampled: None,
            matrices,
            controller,
        };
        let cases: &[Case] = match parts {
            Parts::Report => &Case::ALL,
            Parts::Case(ref c) => core::slice::from_ref(c),
            Parts::Freq | Parts::Robust => &[],
        };
        if parts == Parts::Report {
            progress(Stage::Modes);
            report.modes = Some(report.matrices.modes()?);
        }
        if !cases.is_empty() {
            let truth = TruthModel::new(config.clone())?;
            for &case in cases {
                progress(Stage::Case(case));
                let cmp = run(&report.matrices, &truth, &report.controller.gains, case)?;
                report.cases.push(CaseOutcome::new(cmp));
            }
        }
        if matches!(parts, Parts::Case(_)) {
            return Ok(report);
        }
        let set = UncertaintySet::new(ranges, config.umbilical_count(), config.module_count());
        // The design's mu, when it made one for these gains (it did on this set).
        let known_mu = report
            .controller
            .design
            .as_ref()
            .filter(|d| d.gains == report.controller.gains)
            .and_then(|d| d.mu.clone());
        let a = assess_observed(
            config,
            &set,
            &report.controller.gains,
            options.draws,
            options.seed,
            known_mu,
            &mut |s| progress(Stage::Robustness(s)),
        )?;
        let robustness = Robustness::new(a, &report.matrices, &report.controller.constraints);
        if parts == Parts::Report {
            progress(Stage::Residual);
            report.residual = Some(ResidualAcceleration::new(
                spec,
                config,
                &report.matrices,
                &robustness.assessment.controller,
                ranges.travel_limit,
            ));
        }
        if parts != Parts::Robust {
            progress(Stage::Sampled);
            let a = &robustness.assessment;
            let mut sampled = SampledLoop::new(
                config,
                &report.matrices,
                &a.controller,
                spec.sampling(&report.controller.gains),
            );
            if parts == Parts::Report {
                progress(Stage::RateSearch);
                sampled.search(
                    config,
                    &a.controller,
                    report.controller.gains.acceleration_hz,
                    Search::for_assessment(a),
                );
            }
            report.sampled = Some(sampled);
        }
        report.robustness = Some(robustness);
        Ok(report)
    }
}
