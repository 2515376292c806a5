//! The TM's three verification cases of section 5, each run on the linear closed loop and
//! on the nonlinear truth model with the same controller ([`crate::analysis::simulate`]),
//! and the comparison of the two runs.
//!
//! 1. [`Case::DirectForce`]: a direct disturbance force f_d (a 2 s pulse at the spec's
//!    disturbance point), controllers off.
//! 2. [`Case::BaseSine`]: a sinusoidal base acceleration, acceleration loop on.
//! 3. [`Case::InitialDisplacement`]: an initial platform displacement, both loops on.

use alloc::boxed::Box;
use alloc::vec::Vec;

use crate::analysis::control::{ClosedLoop, ControlError, Controller, Gains, Loops};
use crate::analysis::simulate::{Scenario, SimulateError, Trace, linear, nonlinear};
use crate::matrices::Matrices;
use crate::truth::TruthModel;

/// One of the three verification cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// Case 1: direct disturbance force, controllers off.
    DirectForce,
    /// Case 2: sinusoidal base acceleration, acceleration loop on.
    BaseSine,
    /// Case 3: initial displacement, acceleration and position loops on.
    InitialDisplacement,
}

impl Case {
    /// The three cases, in the TM's order.
    pub const ALL: [Case; 3] = [Case::DirectForce, Case::BaseSine, Case::InitialDisplacement];
    /// The case numbered as in the TM (1, 2, 3).
    pub fn from_number(n: u32) -> Option<Case> {
        match n {
            1 => Some(Case::DirectForce),
            2 => Some(Case::BaseSine),
            3 => Some(Case::InitialDisplacement),
            _ => None,
        }
    }

    /// The TM's number.
    pub fn number(self) -> u32 {
        match self {
            Case::DirectForce => 1,
            Case::BaseSine => 2,
            Case::InitialDisplacement => 3,
        }
    }

    /// The loops closed in this case.
    pub fn loops(self) -> Loops {
        match self {
            Case::DirectForce => Loops::OFF,
            Case::BaseSine => Loops::ACCELERATION,
            Case::InitialDisplacement => Loops::BOTH,
        }
    }

    /// Duration (s) and step (s).
    pub fn timing(self) -> (f64, f64) {
        match self {
            Case::DirectForce => (30.0, 0.01),
            Case::BaseSine => (30.0, 0.01),
            Case::InitialDisplacement => (600.0, 0.05),
        }
    }

    /// The disturbance w = [R0'' (m/s^2); f_d (N)] at time t, held over each step.
    pub fn disturbance(self, t: f64) -> [f64; 6] {
        match self {
            Case::DirectForce if t < 2.0 => [0.0, 0.0, 0.0, 1e-3, -5e-4, 5e-4],
            Case::BaseSine => {
                let s = libm::sin(core::f64::consts::TAU * 0.2 * t);
                [1e-4 * s, 5e-5 * s, 2e-5 * s, 0.0, 0.0, 0.0]
            }
            _ => [0.0; 6],
        }
    }

    /// The initial plant state x_p(0) = [X; X'].
    pub fn initial_state(self) -> [f64; 12] {
        match self {
            Case::InitialDisplacement => [
                1e-3, -5e-4, 5e-4, 1e-3, -1e-3, 5e-4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            ],
            _ => [0.0; 12],
        }
    }
}

impl Case {
    /// The case as a scenario.
    pub fn scenario(self) -> Scenario<'static> {
        let (duration, step) = self.timing();
        Scenario {
            duration,
            step,
            initial_state: self.initial_state(),
            disturbance: Box::new(move |t| self.disturbance(t)),
            actuators: None,
        }
    }
}

/// The largest |x|, NaN if any x is NaN (`amax` and `f64::max` drop NaN).
fn amax_nan<'a>(xs: impl IntoIterator<Item = &'a f64>) -> f64 {
    xs.into_iter().fold(0.0f64, |a, x| max_nan(a, x.abs()))
}

/// max(a, b), NaN if either is.
fn max_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// A case run on both models.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// The case.
    pub case: Case,
    /// The linear closed loop.
    pub linear: Trace,
    /// The nonlinear truth model with the same controller.
    pub truth: Trace,
}

impl Comparison {
    /// The first time either model diverged ([`Trace::diverged_at`]), if one did.
    pub fn diverged_at(&self) -> Option<f64> {
        match (self.linear.diverged_at, self.truth.diverged_at) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Per sensor output: max over time of |linear - truth|, relative to the full scale of
    /// its sensor group (the largest |truth| of all position sensors, or of all
    /// accelerometers), so that an output that stays near zero is not divided by ~0.
    ///
    /// NaN for every output when either model diverged, and wherever a value is NaN: a
    /// non-finite difference is never reported as a small one.
    pub fn worst_relative(&self) -> Vec<f64> {
        let ns = self.linear.sensors.ncols();
        if self.diverged_at().is_some() || self.linear.time.len() != self.truth.time.len() {
            return alloc::vec![f64::NAN; ns];
        }
        let half = ns / 2;
        let scale = |j: usize| {
            let cols = if j < half { 0..half } else { half..ns };
            cols.map(|k| amax_nan(self.truth.sensors.column(k).iter()))
                .fold(0.0f64, max_nan)
        };
        (0..ns)
            .map(|j| {
                let diff = self
                    .linear
                    .sensors
                    .column(j)
                    .iter()
                    .zip(self.truth.sensors.column(j).iter())
                    .fold(0.0f64, |a, (l, t)| max_nan(a, (l - t).abs()));
                let s = scale(j);
                if s > 0.0 { diff / s } else { diff }
            })
            .collect()
    }

    /// The time after which every DOF of the linear response stays within 2% of the largest
    /// initial displacement (translations and rotations each), or `None` if it never does.
    pub fn settling_time(&self) -> Option<f64> {
        if self.linear.diverged_at.is_some() {
            return None;
        }
        let x = &self.linear.displacement;
        let bound = |cols: core::ops::Range<usize>| 0.02 * x.row(0).columns(cols.start, 3).amax();
        let (bt, br) = (bound(0..3), bound(3..6));
        let outside =
            |i: usize| x.row(i).columns(0, 3).amax() > bt || x.row(i).columns(3, 3).amax() > br;
        let last = (0..x.nrows()).rev().find(|&i| outside(i))?;
        if last + 1 >= x.nrows() {
            None
        } else {
            Some(self.linear.time[last + 1])
        }
    }
}

/// Why a case cannot run.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The controller cannot be built.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The closed loop cannot be simulated.
    #[error(transparent)]
    Simulate(#[from] SimulateError),
}

/// Runs a case on both models.
pub fn run(
    matrices: &Matrices,
    truth: &TruthModel,
    gains: &Gains,
    case: Case,
) -> Result<Comparison, RunError> {
    let k = Controller::design(matrices, gains, case.loops())?;
    let cl = ClosedLoop::new(matrices, &k);
    let scenario = case.scenario();
    let mut linear = linear(&cl, &scenario)?;
    let mut truth = nonlinear(truth, &k, &scenario);
    // Both traces over the times both models reached, so that they stay comparable.
    let rows = linear.time.len().min(truth.time.len());
    linear.truncate(rows);
    truth.truncate(rows);
    Ok(Comparison {
        case,
        linear,
        truth,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_is_not_dropped() {
        assert!(max_nan(1.0, f64::NAN).is_nan());
        assert!(amax_nan([1.0, f64::NAN, -3.0].iter()).is_nan());
        assert_eq!(amax_nan([1.0, -3.0].iter()), 3.0);
    }
}
