//! Nelder-Mead's simplex search for a maximum on the unit box, with an evaluation cap.
//!
//! The standard coefficients (reflection 1, expansion 2, contraction 1/2, shrink 1/2). The
//! simplex lives in unbounded coordinates `y`, and `f` is evaluated at the box point
//! `x = fold(y)`, the coordinate folded into `[0, 1]` by mirroring at each face (a triangle
//! wave): continuous, and a simplex that crosses a face keeps its volume, where projecting onto
//! the box would flatten it onto the face and stall there. The search stops when the
//! simplex's values agree to `value_tolerance` and its vertices to `size_tolerance` (in box
//! units), or when the evaluations reach the cap, which the result says.

use alloc::vec::Vec;

/// How a search ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Maximum {
    /// The best point (box units).
    pub x: Vec<f64>,
    /// Its value.
    pub value: f64,
    /// The evaluations made.
    pub evaluations: usize,
    /// Whether the cap stopped the search before it converged.
    pub capped: bool,
}

/// The settings of a search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The initial simplex's edge (box units).
    pub step: f64,
    /// The most evaluations.
    pub max_evaluations: usize,
    /// Converged when the values agree to this.
    pub value_tolerance: f64,
    /// ... and the vertices to this (box units).
    pub size_tolerance: f64,
}

/// `y` folded into `[0, 1]`: mirrored at 0 and 1, period 2.
fn fold(y: f64) -> f64 {
    let r = y.rem_euclid(2.0);
    if r <= 1.0 { r } else { 2.0 - r }
}

fn folded(y: &[f64]) -> Vec<f64> {
    y.iter().map(|v| fold(*v)).collect()
}

/// Maximises `f` from `start` (projected onto the box).
pub fn maximise(f: &mut dyn FnMut(&[f64]) -> f64, start: &[f64], settings: &Settings) -> Maximum {
    let n = start.len();
    let mut evaluations = 0;
    let mut eval = |y: &[f64], evaluations: &mut usize| {
        *evaluations += 1;
        let v = f(&folded(y));
        if v.is_nan() { f64::NEG_INFINITY } else { v }
    };
    let x0 = folded(start);
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let v0 = eval(&x0, &mut evaluations);
    simplex.push((x0.clone(), v0));
    for i in 0..n {
        let mut x = x0.clone();
        // Step inwards at the box's upper face.
        x[i] += if x[i] + settings.step <= 1.0 {
            settings.step
        } else {
            -settings.step
        };
        let v = eval(&x, &mut evaluations);
        simplex.push((x, v));
    }
    let order = |s: &mut Vec<(Vec<f64>, f64)>| s.sort_by(|a, b| b.1.total_cmp(&a.1));
    order(&mut simplex);
    let point = |c: &[f64], towards: &[f64], t: f64| -> Vec<f64> {
        c.iter()
            .zip(towards)
            .map(|(c, w)| c + t * (w - c))
            .collect()
    };
    loop {
        let best = simplex[0].1;
        let worst = simplex[n].1;
        let size = simplex[1..]
            .iter()
            .flat_map(|(x, _)| x.iter().zip(&simplex[0].0).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max);
        let converged =
            (best - worst).abs() <= settings.value_tolerance && size <= settings.size_tolerance;
        if converged || evaluations >= settings.max_evaluations {
            return Maximum {
                x: folded(&simplex[0].0),
                value: simplex[0].1,
                evaluations,
                capped: !converged,
            };
        }
        // The centroid of all but the worst.
        let mut c = alloc::vec![0.0; n];
        for (x, _) in &simplex[..n] {
            for (ci, xi) in c.iter_mut().zip(x) {
                *ci += xi / n as f64;
            }
        }
        let reflected = point(&c, &simplex[n].0, -1.0);
        let vr = eval(&reflected, &mut evaluations);
        if vr > simplex[0].1 {
            let expanded = point(&c, &simplex[n].0, -2.0);
            let ve = eval(&expanded, &mut evaluations);
            simplex[n] = if ve > vr {
                (expanded, ve)
            } else {
                (reflected, vr)
            };
        } else if vr > simplex[n - 1].1 {
            simplex[n] = (reflected, vr);
        } else {
            // Contract: outside when the reflection beat the worst, else inside.
            let (target, t) = if vr > worst {
                (&reflected, 0.5)
            } else {
                (&simplex[n].0, 0.5)
            };
            let contracted = point(&c, target, t);
            let vc = eval(&contracted, &mut evaluations);
            if vc > worst.max(vr) {
                simplex[n] = (contracted, vc);
            } else {
                // Shrink towards the best.
                let best_x = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    let x = point(&best_x, &s.0, 0.5);
                    let v = eval(&x, &mut evaluations);
                    *s = (x, v);
                }
            }
        }
        order(&mut simplex);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SETTINGS: Settings = Settings {
        step: 0.1,
        max_evaluations: 2000,
        value_tolerance: 1e-12,
        size_tolerance: 1e-7,
    };

    /// An interior maximum of a curved valley (Rosenbrock's, negated and moved into the box).
    #[test]
    fn it_finds_an_interior_maximum() {
        let mut f = |x: &[f64]| {
            let (a, b) = (4.0 * x[0] - 2.0, 4.0 * x[1] - 2.0);
            -((1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2))
        };
        let m = maximise(&mut f, &[0.2, 0.8], &SETTINGS);
        assert!(!m.capped, "{m:?}");
        assert!(
            (m.x[0] - 0.75).abs() < 1e-3 && (m.x[1] - 0.75).abs() < 1e-3,
            "{m:?}"
        );
    }

    /// A maximum on the box's face: the search stays on the box and reaches it.
    #[test]
    fn it_stays_in_the_box_and_reaches_a_face() {
        let mut f = |x: &[f64]| {
            assert!(x.iter().all(|v| (0.0..=1.0).contains(v)));
            2.0 * x[0] - (x[1] - 0.3).powi(2)
        };
        let m = maximise(&mut f, &[0.5, 0.5], &SETTINGS);
        assert!(
            (m.x[0] - 1.0).abs() < 1e-6 && (m.x[1] - 0.3).abs() < 1e-3,
            "{m:?}"
        );
    }

    /// The cap stops the search and is reported.
    #[test]
    fn the_cap_is_reported() {
        let mut f = |x: &[f64]| -(x[0] - 0.9).powi(2) - (x[1] - 0.1).powi(2);
        let m = maximise(
            &mut f,
            &[0.1, 0.9],
            &Settings {
                max_evaluations: 10,
                ..SETTINGS
            },
        );
        assert!(m.capped);
        assert!(m.evaluations >= 10 && m.evaluations < 10 + 3);
    }
}
