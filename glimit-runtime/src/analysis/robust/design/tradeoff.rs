//! The trade-off the design cannot beat: the default controller designed again with one
//! declared constraint tightened and loosened in turn (the travel limit, the unmodelled
//! dynamics' 100 % frequency), the best margin to the goal at each, and where the goal
//! becomes reachable.
//!
//! Each value is a full [`design`] under the declared [`Constraints`] with that one changed,
//! so every point has passed the same checks on every plant as the design itself. A design
//! that meets a tighter value is feasible at every looser one, so the front at a value is
//! the best margin of any design that met the constraints at that value or a tighter one
//! (the local search can find a worse optimum under a looser limit; the front does not).
//! Where the front first reaches the goal, the bracket between the last value that misses
//! and the first that meets is bisected ([`BISECTIONS`] more designs, geometric midpoints).

use alloc::vec::Vec;

use super::{Constraint, Constraints, Design, DesignError, design};
use crate::analysis::control::Gains;
use crate::analysis::robust::set::Ranges;
use crate::analysis::robust::unmodelled::MIN_HZ;
use crate::config::Config;

/// The bisections of the bracket where the goal becomes reachable: the bracket shrinks to
/// an eighth of its ratio (for the default sweep, within 5 % of the value).
pub const BISECTIONS: usize = 3;

/// The constraint the trade-off moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// `robustness.travel_limit` (m): larger is looser.
    TravelLimit,
    /// `design.unmodelled_hz` (Hz): larger is looser (the model is trusted further up).
    UnmodelledHz,
}

impl Axis {
    /// The constraints with this axis at `value`; `None` when the axis is not declared (the
    /// unmodelled dynamics switched off).
    pub fn at(self, constraints: &Constraints, value: f64) -> Option<Constraints> {
        let mut c = *constraints;
        match self {
            Axis::TravelLimit => c.travel_limit = value,
            Axis::UnmodelledHz => c.unmodelled.as_mut()?.hz = value,
        }
        Some(c)
    }

    /// The axis' declared value.
    pub fn declared(self, constraints: &Constraints) -> Option<f64> {
        match self {
            Axis::TravelLimit => Some(constraints.travel_limit),
            Axis::UnmodelledHz => constraints.unmodelled.map(|u| u.hz),
        }
    }

    /// Whether the spec key may take `value` (a travel limit above 0, an unmodelled
    /// dynamics' frequency of at least [`MIN_HZ`]): the trade-off designs at no other.
    pub fn allows(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                Axis::TravelLimit => value > 0.0,
                Axis::UnmodelledHz => value >= MIN_HZ,
            }
    }

    /// The spec key.
    pub fn key(self) -> &'static str {
        match self {
            Axis::TravelLimit => "robustness.travel_limit",
            Axis::UnmodelledHz => "design.unmodelled_hz",
        }
    }

    /// The default sweep: ratios to the declared value, tightest first.
    pub fn ratios(self) -> &'static [f64] {
        match self {
            Axis::TravelLimit => &[0.25, 0.5, 0.7, 1.0, 1.4, 2.0, 4.0],
            Axis::UnmodelledHz => &[0.25, 0.5, 1.0, 2.0, 4.0],
        }
    }
}

/// One design of the trade-off.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The axis' value (m or Hz).
    pub value: f64,
    /// The design's smallest margin to the goal over every plant checked (dB).
    pub margin_db: f64,
    /// Whether the design meets every constraint at this value.
    pub feasible: bool,
    /// The constraints at or beyond their limits ([`Design::binding`]).
    pub binding: Vec<Constraint>,
    /// The gains designed.
    pub gains: Gains,
    /// Whether this point was added by the bisection (not one of the sweep's values).
    pub bisection: bool,
}

impl Point {
    fn new(value: f64, d: &Design, bisection: bool) -> Point {
        Point {
            value,
            margin_db: d.margin_db,
            feasible: d.shortfall().is_empty(),
            binding: d.binding().iter().map(|b| b.constraint).collect(),
            gains: d.gains,
            bisection,
        }
    }

    /// Whether the design meets the goal robustly at this value: every constraint met and a
    /// margin of at least 0 dB.
    pub fn meets(&self) -> bool {
        self.feasible && self.margin_db >= 0.0
    }
}

/// Where the goal becomes reachable along the axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reachable {
    /// From `value` on (the first that meets); `below`: the largest value that misses, the
    /// bracket's other end (`None` when the tightest value swept already meets).
    From {
        /// The first value that meets.
        value: f64,
        /// The largest value that misses.
        below: Option<f64>,
    },
    /// Nowhere in the sweep: the best margin of the front (at its loosest value), `None`
    /// when no design met the constraints at all.
    Nowhere {
        /// The front's margin at the loosest value (dB).
        best_db: Option<f64>,
    },
}

/// The trade-off along one axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Front {
    /// The constraint moved.
    pub axis: Axis,
    /// Its declared value.
    pub declared: f64,
    /// Every design, by value (the sweep's and the bisection's).
    pub points: Vec<Point>,
    /// Where the goal becomes reachable.
    pub reachable: Reachable,
}

impl Front {
    /// The front at each point: the best margin of a feasible design at that value or a
    /// tighter one (`None` until one is feasible), beside the points.
    pub fn front(&self) -> Vec<Option<f64>> {
        front_of(&self.points)
    }

    /// [`Reachable`] of `points` (sorted by value), from the front.
    fn reachable(points: &[Point]) -> Reachable {
        let front = front_of(points);
        match front.iter().position(|m| m.is_some_and(|m| m >= 0.0)) {
            Some(i) => Reachable::From {
                value: points[i].value,
                below: i.checked_sub(1).map(|j| points[j].value),
            },
            None => Reachable::Nowhere {
                best_db: front.last().copied().flatten(),
            },
        }
    }
}

/// [`Front::front`] of `points` (sorted by value).
fn front_of(points: &[Point]) -> Vec<Option<f64>> {
    let mut best: Option<f64> = None;
    points
        .iter()
        .map(|p| {
            if p.feasible && best.is_none_or(|b| p.margin_db > b) {
                best = Some(p.margin_db);
            }
            best
        })
        .collect()
}

/// The axes of the default trade-off, in order.
pub const AXES: [Axis; 2] = [Axis::TravelLimit, Axis::UnmodelledHz];

/// The most designs the default trade-off makes given the design at the declared
/// constraints: each axis' ratios but the declared one, and the bisections.
pub fn most_designs() -> usize {
    AXES.iter()
        .map(|a| a.ratios().iter().filter(|r| **r != 1.0).count() + BISECTIONS)
        .sum()
}

/// The trade-off along `axis`: the design at each of `values` the key allows
/// ([`Axis::allows`]; any order, sorted), then [`BISECTIONS`] designs in the bracket where
/// the goal becomes reachable. `None` when the axis is not declared in `constraints`, or when
/// the key allows none of `values`. `declared_design`, the design at `constraints`
/// themselves when the caller has it, stands for the value equal to the declared one (the
/// same design, not made again). `progress` is called before each design with its value.
pub fn tradeoff(
    config: &Config,
    ranges: &Ranges,
    constraints: &Constraints,
    axis: Axis,
    values: &[f64],
    declared_design: Option<&Design>,
    progress: &mut dyn FnMut(Axis, f64),
) -> Result<Option<Front>, DesignError> {
    let Some(declared) = axis.declared(constraints) else {
        return Ok(None);
    };
    let mut values: Vec<f64> = values.iter().copied().filter(|v| axis.allows(*v)).collect();
    values.sort_by(f64::total_cmp);
    values.dedup();
    if values.is_empty() {
        return Ok(None);
    }
    let mut design_at = |value: f64| -> Result<Design, DesignError> {
        progress(axis, value);
        let c = axis.at(constraints, value).expect("the axis is declared");
        design(config, ranges, &c)
    };
    let mut points = Vec::with_capacity(values.len() + BISECTIONS);
    for v in values {
        let point = match declared_design {
            Some(d) if v == declared => Point::new(v, d, false),
            _ => Point::new(v, &design_at(v)?, false),
        };
        points.push(point);
    }
    if let Reachable::From {
        value,
        below: Some(below),
    } = Front::reachable(&points)
    {
        let (mut lo, mut hi) = (below, value);
        for _ in 0..BISECTIONS {
            let mid = libm::sqrt(lo * hi);
            let p = Point::new(mid, &design_at(mid)?, true);
            // The front at `mid` includes every feasible design at a tighter value, and
            // none of those met the goal (they are below the bracket): the design at `mid`
            // decides.
            if p.meets() {
                hi = mid;
            } else {
                lo = mid;
            }
            points.push(p);
        }
        points.sort_by(|a, b| a.value.total_cmp(&b.value));
    }
    let reachable = Front::reachable(&points);
    Ok(Some(Front {
        axis,
        declared,
        points,
        reachable,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(value: f64, margin_db: f64, feasible: bool) -> Point {
        Point {
            value,
            margin_db,
            feasible,
            binding: Vec::new(),
            gains: Gains::default(),
            bisection: false,
        }
    }

    #[test]
    fn the_front_keeps_the_best_feasible_margin_of_tighter_values() {
        let points = [
            point(1.0, -3.0, false),
            point(2.0, -1.0, true),
            point(3.0, -2.0, true), // a worse local optimum at a looser value
            point(4.0, 0.5, false), // infeasible: not on the front
            point(5.0, 0.2, true),
        ];
        let front = Front {
            axis: Axis::TravelLimit,
            declared: 3.0,
            points: points.to_vec(),
            reachable: Front::reachable(&points),
        };
        assert_eq!(
            front.front(),
            [None, Some(-1.0), Some(-1.0), Some(-1.0), Some(0.2)]
        );
        assert_eq!(
            front.reachable,
            Reachable::From {
                value: 5.0,
                below: Some(4.0)
            }
        );
    }

    #[test]
    fn reachable_on_both_sides_and_nowhere() {
        let meets_first = [point(1.0, 0.1, true), point(2.0, 1.0, true)];
        assert_eq!(
            Front::reachable(&meets_first),
            Reachable::From {
                value: 1.0,
                below: None
            }
        );
        let never = [point(1.0, -2.0, true), point(2.0, -0.5, true)];
        assert_eq!(
            Front::reachable(&never),
            Reachable::Nowhere {
                best_db: Some(-0.5)
            }
        );
        // A margin over 0 dB on a design that misses a constraint does not count.
        let infeasible = [point(1.0, 3.0, false)];
        assert_eq!(
            Front::reachable(&infeasible),
            Reachable::Nowhere { best_db: None }
        );
    }

    #[test]
    fn the_axes_move_their_own_constraint() {
        let ranges = Ranges::default();
        let c = Constraints::new(&ranges);
        let t = Axis::TravelLimit.at(&c, 0.02).unwrap();
        assert_eq!(t.travel_limit, 0.02);
        assert_eq!(t.unmodelled, c.unmodelled);
        let u = Axis::UnmodelledHz.at(&c, 40.0).unwrap();
        assert_eq!(u.unmodelled.unwrap().hz, 40.0);
        assert_eq!(u.travel_limit, c.travel_limit);
        let off = Constraints {
            unmodelled: None,
            ..c
        };
        assert!(Axis::UnmodelledHz.at(&off, 40.0).is_none());
        assert!(Axis::UnmodelledHz.declared(&off).is_none());
        // A frequency the key does not allow (the default sweep's quarter of a declared
        // 0.01 Hz) is not designed at; nor a travel limit of 0.
        assert!(!Axis::UnmodelledHz.allows(0.0025) && Axis::UnmodelledHz.allows(MIN_HZ));
        assert!(!Axis::TravelLimit.allows(0.0) && !Axis::TravelLimit.allows(f64::NAN));
        assert!(Axis::TravelLimit.allows(1e-9));
    }
}
