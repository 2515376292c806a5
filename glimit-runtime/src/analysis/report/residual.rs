//! The residual acceleration of the report's controller ([`crate::analysis::noise`]) with
//! the spec's noise figures, and the policy that decides whether it is judged at all.

use crate::analysis::control::Controller;
use crate::analysis::noise::{BAND_RANGE, NoiseError, NoiseModel, Requirement, Residual, residual};
use crate::config::Config;
use crate::matrices::Matrices;
use crate::spec::Spec;

/// The residual acceleration of one controller, or why there is none.
#[derive(Clone, Debug)]
pub struct ResidualAcceleration {
    /// The noise model (the spec's `[noise]` over the assumed defaults).
    pub noise: NoiseModel,
    /// The requirement.
    pub requirement: Requirement,
    /// Whether the requirement is the spec's own (`noise.requirement`) rather than the ISS
    /// curve.
    pub custom: bool,
    /// The travel limit the bias travel is compared with (m).
    pub travel_limit: f64,
    /// The residual.
    pub result: Result<Residual, NoiseError>,
}

impl ResidualAcceleration {
    /// The residual acceleration of the loop `k` around `m`, with the spec's noise figures.
    ///
    /// Finite figures can still overflow (a0^2 beyond f64), and a band's integral does not
    /// show it (a NaN integrand counts zero): no verdict unless every PSD sample is finite.
    pub fn new(
        spec: &Spec,
        config: &Config,
        m: &Matrices,
        k: &Controller,
        travel_limit: f64,
    ) -> ResidualAcceleration {
        let custom = spec.custom_requirement();
        let (noise, requirement) = match (spec.noise_model(), spec.requirement()) {
            (Ok(n), Ok(r)) => (n, r),
            (Err(e), _) | (_, Err(e)) => {
                return ResidualAcceleration {
                    noise: NoiseModel::default(),
                    requirement: Requirement::iss(),
                    custom,
                    travel_limit,
                    result: Err(e),
                };
            }
        };
        let result = residual(config, m, k, &noise, &requirement, BAND_RANGE).and_then(|r| {
            let finite = r.sites.iter().all(|s| {
                s.psd
                    .iter()
                    .chain(s.band_rms.iter())
                    .flatten()
                    .flatten()
                    .all(|x| x.is_finite())
            }) && r.bias_travel.is_finite();
            if finite {
                Ok(r)
            } else {
                Err(NoiseError::Shape(alloc::string::String::from(
                    "the residual is not finite: the noise figures overflow f64 arithmetic",
                )))
            }
        });
        ResidualAcceleration {
            noise,
            requirement,
            custom,
            travel_limit,
            result,
        }
    }

    /// Whether the residual accelerometer bias's travel is within the travel limit (`None`
    /// without a residual).
    pub fn bias_within(&self) -> Option<bool> {
        self.result
            .as_ref()
            .ok()
            .map(|r| r.bias_travel <= self.travel_limit)
    }
}
