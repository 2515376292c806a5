//! What the analysis takes from a spec: the controller's [`Gains`] from the `[control]`
//! table and the robustness [`Ranges`] from `[robustness]`. The conversions live with the
//! reader, so that the analysis does not depend on the spec format (`analysis::control`
//! and `analysis::robust` know nothing of specs).

use super::Spec;
use crate::analysis::control::Gains;
#[cfg(feature = "std")]
use crate::analysis::robust::Ranges;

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

impl Gains {
    /// The gains of a spec's `[control]` table, with `base` for what it omits: the same as
    /// [`Spec::gains`].
    pub fn from_spec(spec: &Spec, base: Gains) -> Gains {
        spec.gains(base)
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
impl Ranges {
    /// The ranges of a spec's `[robustness]` table, with [`Ranges::default`] for what it
    /// omits: the same as [`Spec::ranges`].
    pub fn from_spec(spec: &Spec) -> Ranges {
        spec.ranges()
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
        assert_eq!(Gains::from_spec(&with, base), gains);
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
        assert_eq!(Ranges::from_spec(&with), ranges);
    }
}
