//! What the analysis takes from a spec: the controller's [`Gains`] from the `[control]`
//! table (and the choice between them and the robust design, [`Spec::controller`]), the
//! robustness [`Ranges`] from `[robustness]`, the sampled loop's `Sampling` from
//! `[control]`'s sampling keys, and the `NoiseModel` and `Requirement` from `[noise]`. The
//! conversions live with the reader, so that the analysis does not depend on the spec format
//! (`analysis::control`, `analysis::robust`, `analysis::noise` and `analysis::sampled` know
//! nothing of specs).

use super::Spec;
use crate::analysis::control::Gains;
#[cfg(feature = "std")]
use crate::analysis::control::{ControlError, Controller, Loops};
#[cfg(feature = "std")]
use crate::analysis::noise::{NoiseError, NoiseModel, Psd, Requirement};
#[cfg(feature = "std")]
use crate::matrices::Matrices;
#[cfg(feature = "std")]
use std::vec::Vec;

#[cfg(feature = "std")]
use crate::Config;
#[cfg(feature = "std")]
use crate::analysis::robust::unmodelled::Unmodelled;
#[cfg(feature = "std")]
use crate::analysis::robust::{Constraints, Design, DesignError, Ranges, design};
#[cfg(feature = "std")]
use crate::analysis::sampled::{DEFAULT_ACTUATOR_HZ, MAX_DELAY, Sampling};

// The reader's bound is the analysis' bound.
#[cfg(feature = "std")]
const _: () = assert!(super::MAX_DELAY_SAMPLES == MAX_DELAY);

impl Spec {
    /// The gains of the `[control]` table, with `base` for every key it omits (all of them
    /// when the spec has no `[control]`).
    pub fn gains(&self, base: Gains) -> Gains {
        let c = self.control.unwrap_or_default();
        Gains {
            position_hz: c.position_hz.unwrap_or(base.position_hz),
            acceleration_hz: c.acceleration_hz.unwrap_or(base.acceleration_hz),
            leak_hz: c.leak_hz.unwrap_or(base.leak_hz),
            cancellation: c.cancellation.unwrap_or(base.cancellation),
        }
    }
}

#[cfg(feature = "std")]
impl Spec {
    /// The ranges of the `[robustness]` table, with [`Ranges::default`] for what it omits.
    pub fn ranges(&self) -> Ranges {
        let d = Ranges::default();
        let r = self.robustness.unwrap_or_default();
        Ranges {
            stiffness: r.stiffness.unwrap_or(d.stiffness),
            damping: r.damping.unwrap_or(d.damping),
            actuator_gain: r.actuator_gain.unwrap_or(d.actuator_gain),
            mass: r.mass.unwrap_or(d.mass),
            cm_offset: r.cm_offset.unwrap_or(d.cm_offset),
            travel_limit: r.travel_limit.unwrap_or(d.travel_limit),
        }
    }
}

#[cfg(feature = "std")]
impl Spec {
    /// The noise model of the `[noise]` table, [`NoiseModel::default`] for what it omits.
    /// The reader has checked every value, so this fails only if the analysis' checks
    /// disagree with the reader's.
    pub fn noise_model(&self) -> Result<NoiseModel, NoiseError> {
        let d = NoiseModel::default();
        let Some(n) = &self.noise else {
            return Ok(d);
        };
        let model = NoiseModel {
            accelerometer_asd: n.accelerometer_asd.unwrap_or(d.accelerometer_asd),
            accelerometer_corner_hz: n
                .accelerometer_corner_hz
                .unwrap_or(d.accelerometer_corner_hz),
            accelerometer_bias: n.accelerometer_bias.unwrap_or(d.accelerometer_bias),
            position_asd: n.position_asd.unwrap_or(d.position_asd),
            force_asd: n.force_asd.unwrap_or(d.force_asd),
            base: n.base_psd.clone().map(Psd::new).transpose()?,
        };
        model.validate()?;
        Ok(model)
    }

    /// The requirement of `noise.requirement`, [`Requirement::iss`] when absent.
    pub fn requirement(&self) -> Result<Requirement, NoiseError> {
        match self.noise.as_ref().and_then(|n| n.requirement.clone()) {
            Some(points) => Requirement::new(points),
            None => Ok(Requirement::iss()),
        }
    }

    /// Whether `noise.requirement` replaces the ISS curve.
    pub fn custom_requirement(&self) -> bool {
        self.noise.as_ref().is_some_and(|n| n.requirement.is_some())
    }

    /// The sampling of the controller with `gains`: `[control]`'s `sample_hz`,
    /// `delay_samples` and `actuator_hz` over the defaults of [`Sampling::for_gains`],
    /// Tustin prewarped at the acceleration bandwidth, capped at a quarter of the rate
    /// ([`Sampling::at_rate`]).
    pub fn sampling(&self, gains: &Gains) -> Sampling {
        let c = self.control.unwrap_or_default();
        let base = Sampling::for_gains(gains);
        let s = Sampling {
            delay_samples: c.delay_samples.unwrap_or(base.delay_samples),
            actuator_hz: Some(c.actuator_hz.unwrap_or(DEFAULT_ACTUATOR_HZ)),
            ..base
        };
        s.at_rate(c.sample_hz.unwrap_or(base.sample_hz))
    }
}

#[cfg(feature = "std")]
impl Spec {
    /// The design's constraints: `[design]` over [`Constraints::new`]'s defaults, the travel
    /// limit of `ranges`, and the sampled loop of `[control]` (its rate, delay and actuator
    /// lag; the prewarping is the design's, per candidate).
    pub fn constraints(&self, ranges: &Ranges) -> Constraints {
        let d = self.design.unwrap_or_default();
        let defaults = Constraints::new(ranges);
        let w = Unmodelled::default();
        Constraints {
            delay_margin: d
                .delay_margin_ms
                .map_or(defaults.delay_margin, |ms| 1e-3 * ms),
            sampling: Some(self.sampling(&Gains::default())),
            unmodelled: Some(Unmodelled {
                level: d.unmodelled_level.unwrap_or(w.level),
                hz: d.unmodelled_hz.unwrap_or(w.hz),
            }),
            ..defaults
        }
    }
}

/// Where the gains of a spec's controller come from ([`Spec::controller`]).
#[cfg(feature = "std")]
#[derive(Clone, Debug, PartialEq)]
pub enum GainSource {
    /// Designed over the declared uncertainty set ([`design()`]).
    Designed,
    /// Every gain from `[control]`.
    Spec,
    /// Designed, with the named `[control]` keys overriding the design.
    Overridden(Vec<&'static str>),
}

/// The controller gains a spec's analysis uses, and where they come from.
#[cfg(feature = "std")]
#[derive(Clone, Debug, PartialEq)]
pub struct ChosenGains {
    /// The gains.
    pub gains: Gains,
    /// Where they come from.
    pub source: GainSource,
    /// The design they come from (`None` when `[control]` gives every gain).
    pub design: Option<Design>,
}

#[cfg(feature = "std")]
impl ChosenGains {
    /// The controller of these gains (both loops) built around the nominal model
    /// `matrices` (the spec's, or the same spec at another attitude for an export).
    pub fn controller(&self, matrices: &Matrices) -> Result<Controller, ControlError> {
        Controller::design(matrices, &self.gains, Loops::BOTH)
    }
}

#[cfg(feature = "std")]
impl Spec {
    /// The `[control]` gain keys this spec gives, in the table's order.
    pub fn given_gains(&self) -> Vec<&'static str> {
        let c = self.control.unwrap_or_default();
        [
            ("position_hz", c.position_hz.is_some()),
            ("acceleration_hz", c.acceleration_hz.is_some()),
            ("leak_hz", c.leak_hz.is_some()),
            ("cancellation", c.cancellation.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, given)| given.then_some(k))
        .collect()
    }

    /// The controller of this spec (what `glimit report` and the firmware example use):
    /// `[control]` when it gives every gain, otherwise the robust [`design()`] of `config`
    /// over `ranges`, with any gains `[control]` gives overriding the design's. The sampling
    /// keys of `[control]` do not count: a spec that gives only them is designed.
    pub fn controller(&self, config: &Config, ranges: &Ranges) -> Result<ChosenGains, DesignError> {
        let keys = self.given_gains();
        if keys.len() == 4 {
            return Ok(ChosenGains {
                gains: self.gains(Gains::default()),
                source: GainSource::Spec,
                design: None,
            });
        }
        let d = design(config, ranges, &self.constraints(ranges))?;
        Ok(ChosenGains {
            gains: self.gains(d.gains),
            source: if keys.is_empty() {
                GainSource::Designed
            } else {
                GainSource::Overridden(keys)
            },
            design: Some(d),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = include_str!("../../../specs/glimit.toml");

    #[test]
    fn the_control_table_overrides_only_what_it_gives() {
        let base = Gains {
            position_hz: 0.5,
            acceleration_hz: 2.0,
            leak_hz: 3.0,
            cancellation: 0.25,
        };
        let without = Spec::parse("glimit.toml", SPEC).unwrap();
        assert_eq!(without.control, None);
        assert_eq!(without.gains(base), base);
        let text = std::format!("{SPEC}\n[control]\nposition_hz = 0.02\ncancellation = 0.0\n");
        let with = Spec::parse("glimit.toml", &text).unwrap();
        let gains = with.gains(base);
        assert_eq!(gains.position_hz, 0.02);
        assert_eq!(gains.cancellation, 0.0);
        assert_eq!((gains.acceleration_hz, gains.leak_hz), (2.0, 3.0));
        assert_eq!(with.gains(base), gains);
    }

    /// The choice of [`Spec::controller`], on each side of each boundary: no gain given (the
    /// design), one gain (the design, overridden there), all four (the table, no design),
    /// and only sampling keys (which are not gains: the design). The set is the nominal
    /// plant alone, so that each design is quick.
    #[cfg(feature = "std")]
    #[test]
    fn the_controller_is_the_table_only_when_it_gives_every_gain() {
        let spec = |extra: &str| {
            let text = std::format!(
                "{SPEC}\n[robustness]\nstiffness = [1, 1]\ndamping = [1, 1]\nactuator_gain = [1, 1]\nmass = [1, 1]\ncm_offset = 0\n{extra}"
            );
            Spec::parse("glimit.toml", &text).unwrap()
        };
        let base = spec("");
        let config = base.resolve_with(&[]).unwrap();
        let ranges = base.ranges();
        let designed = design(&config, &ranges, &base.constraints(&ranges))
            .unwrap()
            .gains;
        let none = base.controller(&config, &ranges).unwrap();
        assert_eq!((none.gains, none.source), (designed, GainSource::Designed));
        let sampling = spec("\n[control]\nsample_hz = 500\n");
        assert_eq!(sampling.given_gains(), Vec::<&str>::new());
        let c = sampling.controller(&config, &ranges).unwrap();
        assert_eq!((c.gains, c.source), (designed, GainSource::Designed));
        let one = spec("\n[control]\nleak_hz = 0.002\n");
        let c = one.controller(&config, &ranges).unwrap();
        assert_eq!(c.source, GainSource::Overridden(std::vec!["leak_hz"]));
        assert_eq!(
            c.gains,
            Gains {
                leak_hz: 0.002,
                ..designed
            }
        );
        let all = spec(
            "\n[control]\nposition_hz = 0.02\nacceleration_hz = 3\nleak_hz = 0.001\ncancellation = 0.5\n",
        );
        assert_eq!(all.given_gains().len(), 4);
        let c = all.controller(&config, &ranges).unwrap();
        let table = Gains {
            position_hz: 0.02,
            acceleration_hz: 3.0,
            leak_hz: 0.001,
            cancellation: 0.5,
        };
        assert_eq!((c.gains, c.source), (table, GainSource::Spec));
    }

    #[cfg(feature = "std")]
    #[test]
    fn the_robustness_table_overrides_only_what_it_gives() {
        let without = Spec::parse("glimit.toml", SPEC).unwrap();
        assert_eq!(without.robustness, None);
        assert_eq!(without.ranges(), Ranges::default());
        let text = std::format!("{SPEC}\n[robustness]\nstiffness = [0.5, 1.5]\ncm_offset = 0.0\n");
        let with = Spec::parse("glimit.toml", &text).unwrap();
        let ranges = with.ranges();
        assert_eq!(ranges.stiffness, [0.5, 1.5]);
        assert_eq!(ranges.cm_offset, 0.0);
        let d = Ranges::default();
        assert_eq!((ranges.damping, ranges.mass), (d.damping, d.mass));
        assert_eq!(ranges.travel_limit, d.travel_limit);
        assert_eq!(with.ranges(), ranges);
    }

    #[cfg(feature = "std")]
    #[test]
    fn the_noise_and_sampling_keys_override_only_what_they_give() {
        let without = Spec::parse("glimit.toml", SPEC).unwrap();
        assert_eq!(without.noise, None);
        assert_eq!(without.noise_model().unwrap(), NoiseModel::default());
        assert_eq!(without.requirement().unwrap(), Requirement::iss());
        let g = Gains::default();
        let s = without.sampling(&g);
        assert_eq!(s, Sampling::for_gains(&g));
        let text = std::format!(
            "{SPEC}\n[noise]\nforce_asd = 2e-5\nbase_psd = [[0.01, 1e-12], [10, 1e-10]]\nrequirement = [[0.01, 1e-6], [100, 1e-4]]\n\n[control]\nsample_hz = 5\ndelay_samples = 0\n"
        );
        let with = Spec::parse("glimit.toml", &text).unwrap();
        let n = with.noise_model().unwrap();
        assert_eq!(n.force_asd, 2e-5);
        assert_eq!(n.accelerometer_asd, NoiseModel::default().accelerometer_asd);
        assert_eq!(n.base.unwrap().points(), &[(0.01, 1e-12), (10.0, 1e-10)]);
        assert_eq!(
            with.requirement().unwrap().points(),
            &[(0.01, 1e-6), (100.0, 1e-4)]
        );
        let s = with.sampling(&g);
        assert_eq!((s.sample_hz, s.delay_samples), (5.0, 0));
        assert_eq!(s.actuator_hz, Some(DEFAULT_ACTUATOR_HZ));
        // Prewarped at f_a = 1 Hz, within a quarter of 5 Hz.
        assert_eq!(s.prewarp_hz, Some(1.0));
        assert!(s.validate().is_ok());
        // The sampling keys are no gains.
        assert_eq!(with.gains(g), g);
    }
}
