//! The frequency curves the report's files show beside the robustness section's figures:
//! the centre-of-mass response of the nominal and the open loop (the Bode plots and
//! `transmissibility.csv`'s diagonal) and the direct-force response (`direct.*`).

use alloc::vec::Vec;

use crate::analysis::control::ClosedLoop;
use crate::analysis::freq::{
    CmResponse, Point, at_centre_of_mass, goal, log_grid, transmissibility,
};
use crate::analysis::robust::Assessment;
use crate::matrices::Matrices;

/// The frequency range of the direct-force curves (Hz), 25 points per decade.
pub const DIRECT_HZ: (f64, f64) = (1e-3, 1e2);

/// The centre-of-mass and direct-force curves of an assessment's loops.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyCurves {
    /// The nominal closed loop at the centre of mass on the assessment's grid (`None`: a pole).
    pub nominal_cm: Vec<Option<CmResponse>>,
    /// The open loop at the centre of mass on the same grid.
    pub open_cm: Vec<Option<CmResponse>>,
    /// `(Hz, sigma_max)` of f_d to the platform origin's acceleration, open loop, on
    /// [`DIRECT_HZ`] (frequencies at a pole left out).
    pub direct_open: Vec<(f64, f64)>,
    /// The same, nominal closed loop.
    pub direct_closed: Vec<(f64, f64)>,
    /// The goal's allowed |T| ([`goal`]) on the assessment's grid.
    pub goal: Vec<f64>,
}

impl FrequencyCurves {
    /// The curves of `a`'s nominal controller and open-loop controller around `matrices`.
    pub fn new(matrices: &Matrices, a: &Assessment) -> FrequencyCurves {
        // The centre of mass is the assessment's first site.
        let cm = a
            .sites
            .first()
            .map_or_else(nalgebra::Vector3::zeros, |s| s.r);
        let closed = ClosedLoop::new(matrices, &a.controller);
        let open = ClosedLoop::new(matrices, &a.open_controller);
        let grid = log_grid(DIRECT_HZ.0, DIRECT_HZ.1, 25);
        let direct = |cl: &ClosedLoop| -> Vec<(f64, f64)> {
            transmissibility(cl, &grid)
                .into_iter()
                .map(|p: Point| (p.hz, p.direct_max_sv))
                .collect()
        };
        FrequencyCurves {
            nominal_cm: at_centre_of_mass(&closed, &cm, &a.grid),
            open_cm: at_centre_of_mass(&open, &cm, &a.grid),
            direct_open: direct(&open),
            direct_closed: direct(&closed),
            goal: a.grid.iter().map(|f| goal(*f)).collect(),
        }
    }
}
