//! The design's constraints against independent computations, each tried on both sides: the
//! delay margin against an exact discrete delay, the unmodelled-dynamics bound against an
//! explicit realisation of those dynamics, and a travel limit no controller meets.

use std::path::Path;

use glimit::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use glimit::analysis::eigen::eigenvalues;
use glimit::analysis::noise::Plant;
use glimit::analysis::report::{Options, Parts, Report};
use glimit::analysis::robust::Verdict;
use glimit::analysis::robust::delay::{simultaneous_delay_margin, stable_with_delay};
use glimit::analysis::robust::design::Constraint;
use glimit::analysis::robust::unmodelled::{HIGH_FREQUENCY_LEVEL, Unmodelled, small_gain};
use glimit::analysis::sampled::{DiscreteLoop, Sampling};
use glimit::analysis::stability::Stability;
use glimit::spec::{GainSource, Spec};
use glimit::{Matrices, Reference};
use nalgebra::DMatrix;

use crate::common;

/// What `glimit design specs/glimit.toml` chooses (a 34 Hz acceleration loop): a fast loop
/// whose delay and unmodelled-dynamics margins are what bind.
fn fast() -> Gains {
    Gains {
        position_hz: 0.0054,
        acceleration_hz: 34.0,
        leak_hz: 0.00349,
        cancellation: 0.709,
    }
}

fn reference_matrices() -> Matrices {
    let config =
        common::config_of(&Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"));
    Matrices::from_reference(&Reference::new(config).unwrap())
}

/// The simultaneous delay margin (a Pade approximant per channel) against the sampled loop
/// with a whole number of samples of delay at 8 kHz and ideal actuators: stable 5 % below
/// the margin, unstable 5 % above (the hold adds half a sample, 0.9 % of the margin).
#[test]
fn the_delay_margin_agrees_with_an_exact_discrete_delay() {
    let m = reference_matrices();
    let k = Controller::design(&m, &fast(), Loops::BOTH).unwrap();
    let cl = ClosedLoop::new(&m, &k);
    let tau = simultaneous_delay_margin(&cl, 0.05);
    assert!(tau > 5e-3 && tau < 0.05, "{tau}");
    assert!(stable_with_delay(&cl, 0.99 * tau));
    assert!(!stable_with_delay(&cl, 1.01 * tau));
    let fs = 8000.0;
    let sampled = |samples: usize| {
        let s = Sampling {
            sample_hz: fs,
            delay_samples: samples,
            actuator_hz: None,
            prewarp_hz: Some(fast().acceleration_hz),
        };
        let p = Plant::from_matrices(&m);
        let outputs = DMatrix::identity(p.c_a.nrows(), p.c_a.nrows());
        DiscreteLoop::new(&p, &k, &s, &outputs)
            .unwrap()
            .stability()
            .unwrap()
            .stable()
    };
    let below = (0.95 * tau * fs).floor() as usize;
    let above = (1.05 * tau * fs).ceil() as usize;
    assert!(sampled(below), "{below} samples of {tau} s");
    assert!(!sampled(above), "{above} samples of {tau} s");
}

/// The closed loop with each applied force `(1 + delta w(s)) u`, `delta` real and the same
/// on every channel: an explicit member of the unmodelled dynamics the weight allows.
fn with_unmodelled(cl: &ClosedLoop, w: &Unmodelled, delta: f64) -> DMatrix<f64> {
    // w(s) = r_inf + (r_0 - r_inf) p / (s + p), p = r_inf / tau, tau from |w(j 2 pi f_100)| = 1.
    let (r0, r_inf) = (w.level, HIGH_FREQUENCY_LEVEL);
    let tau =
        ((1.0 - r0 * r0) / (1.0 - 1.0 / (r_inf * r_inf))).sqrt() / (std::f64::consts::TAU * w.hz);
    let p = r_inf / tau;
    let (n, nu) = (cl.a.nrows(), cl.b_u.ncols());
    let bk = &cl.b_u * &cl.k_x;
    let a0 = &cl.a - &bk;
    let mut a = DMatrix::zeros(n + nu, n + nu);
    // x' = A0 x + B_u u_in, u_in = (1 + delta r_inf) u + delta (r_0 - r_inf) p xi,
    // xi' = -p xi + u, u = k_x x.
    a.view_mut((0, 0), (n, n))
        .copy_from(&(a0 + &bk * (1.0 + delta * r_inf)));
    a.view_mut((0, n), (n, nu))
        .copy_from(&(&cl.b_u * (delta * (r0 - r_inf) * p)));
    a.view_mut((n, 0), (nu, n)).copy_from(&cl.k_x);
    a.view_mut((n, n), (nu, nu)).fill_diagonal(-p);
    a
}

#[test]
fn the_unmodelled_bound_is_below_one_exactly_where_no_realisation_destabilises() {
    let m = reference_matrices();
    let w = Unmodelled::default();
    // The weight itself, against its formula: 100 % at f_100.
    assert!((w.weight(w.hz) - 1.0).abs() < 1e-12);
    let stable = |a: &DMatrix<f64>| Stability::of(&eigenvalues(a).unwrap()).is_stable();
    // The 34 Hz loop: the bound below 1, and the realisations at either sign stable.
    let k = Controller::design(&m, &fast(), Loops::BOTH).unwrap();
    let cl = ClosedLoop::new(&m, &k);
    let (bound, _) = small_gain(&cl, &w);
    assert!(bound < 1.0, "{bound}");
    for delta in [-1.0, 1.0] {
        assert!(stable(&with_unmodelled(&cl, &w, delta)), "delta {delta}");
    }
    // A 300 Hz loop: stable on the rigid-body model, the bound above 1, and the force
    // halved far above 100 Hz (delta = -1: 1 - 2) destabilises it.
    let k = Controller::design(
        &m,
        &Gains {
            acceleration_hz: 300.0,
            ..fast()
        },
        Loops::BOTH,
    )
    .unwrap();
    let cl = ClosedLoop::new(&m, &k);
    assert!(stable(&cl.a));
    let (bound, hz) = small_gain(&cl, &w);
    assert!(bound > 1.0, "{bound} at {hz} Hz");
    assert!(!stable(&with_unmodelled(&cl, &w, -1.0)));
}

/// The reference spec's model with the set shrunk to its nominal point (every range a
/// single value), so that each design is quick, and `extra` appended.
fn one_point(extra: &str) -> Report {
    let (spec, reference) = one_point_spec(extra);
    Report::run(
        &spec,
        &reference,
        Parts::Robust,
        Options { draws: 20, seed: 1 },
        &mut |_| {},
    )
    .unwrap()
}

#[test]
fn a_travel_limit_no_controller_meets_gives_the_best_candidate_and_misses_the_goal() {
    // Within the limit: the design meets every constraint, and the verdict is the goal's.
    let ok = one_point("travel_limit = 0.010\n");
    assert_eq!(ok.controller.source, Some(GainSource::Designed));
    let d = ok.controller.design.as_ref().unwrap();
    assert!(d.shortfall().is_empty(), "{:?}", d.shortfall());
    let r = ok.robustness.as_ref().unwrap();
    let t = r.travel.as_ref().unwrap();
    assert!(t.bias <= 0.010 && t.base <= 0.010, "{t:?}");
    assert!(
        matches!(r.verdict, Verdict::MeetsRobustly { .. }),
        "{:?}",
        r.verdict
    );
    // 1 micrometre: no controller of the family holds a 1 micro-g bias there (it would need a
    // centring loop of about 0.5 Hz, above the search box's 0.1 Hz). The design still returns
    // its best candidate, says what it misses and by how much, and the verdict misses the
    // goal.
    let tight = one_point("travel_limit = 0.000001\n");
    let d = tight.controller.design.as_ref().unwrap();
    let missed = d.shortfall();
    let travel = missed
        .iter()
        .find(|b| b.constraint == Constraint::Travel)
        .unwrap_or_else(|| panic!("{missed:?}"));
    assert!(travel.value > 1e-6 && travel.limit == 1e-6, "{travel:?}");
    assert!(
        d.active_bounds.contains(&"position_hz"),
        "{:?}",
        d.active_bounds
    );
    let r = tight.robustness.as_ref().unwrap();
    // The assessment's own travel, computed apart from the design, exceeds the limit too.
    assert!(r.travel.as_ref().unwrap().bias > 1e-6);
    // The verdict misses the goal: for the constraint when the curves meet it, else (as here:
    // the candidate that comes closest to the travel limit has given up isolation) for the
    // goal itself.
    match r.verdict {
        Verdict::MissesConstraint {
            constraint, limit, ..
        } => assert_eq!((constraint, limit), (missed[0].constraint, missed[0].limit)),
        Verdict::Misses { by_db, .. } => assert!(by_db > 0.0),
        v => panic!("{v:?}"),
    }
}

#[test]
fn given_gains_are_judged_against_the_constraints_on_both_sides() {
    // [control]'s gains are not designed, but checked against the same constraints: the
    // 34 Hz loop meets them (the verdict is the goal's); a 100 Hz loop's delay margin, which
    // the Pade check finds below 5 ms here (independently of the report), misses the goal.
    let table = |f_a: f64| {
        let g = fast();
        format!(
            "[control]\nposition_hz = {}\nacceleration_hz = {f_a}\nleak_hz = {}\ncancellation = {}\n",
            g.position_hz, g.leak_hz, g.cancellation
        )
    };
    let ok = one_point(&table(34.0));
    assert_eq!(ok.controller.source, Some(GainSource::Spec));
    assert!(!ok.controller.constraints.is_empty());
    assert!(ok.controller.constraints.iter().all(|b| !b.violated()));
    assert!(matches!(
        ok.robustness.as_ref().unwrap().verdict,
        Verdict::MeetsRobustly { .. }
    ));
    let m = reference_matrices();
    let fast_100 = Gains {
        acceleration_hz: 100.0,
        ..fast()
    };
    let k = Controller::design(&m, &fast_100, Loops::BOTH).unwrap();
    assert!(simultaneous_delay_margin(&ClosedLoop::new(&m, &k), 0.05) < 5e-3);
    let tight = one_point(&table(100.0));
    let delay = tight
        .controller
        .constraints
        .iter()
        .find(|b| b.constraint == Constraint::DelayMargin)
        .unwrap();
    assert!(delay.violated() && delay.value < 5e-3, "{delay:?}");
    assert!(
        matches!(
            tight.robustness.as_ref().unwrap().verdict,
            Verdict::MissesConstraint {
                constraint: Constraint::DelayMargin,
                ..
            }
        ),
        "{:?}",
        tight.robustness.as_ref().unwrap().verdict
    );
}

#[test]
fn the_design_table_sets_the_constraints_and_rejects_values_out_of_range() {
    let base =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"))
            .unwrap();
    let spec = Spec::parse(
        "d.toml",
        &(base.clone()
            + "\n[design]\ndelay_margin_ms = 12\nunmodelled_level = 0.2\nunmodelled_hz = 40\n"),
    )
    .unwrap();
    let c = spec.constraints(&spec.ranges());
    assert_eq!(c.delay_margin, 0.012);
    assert_eq!(
        c.unmodelled,
        Some(Unmodelled {
            level: 0.2,
            hz: 40.0
        })
    );
    assert_eq!(c.travel_limit, spec.ranges().travel_limit);
    // Without the table, the defaults.
    let d = Spec::parse("d.toml", &base).unwrap();
    let c = d.constraints(&d.ranges());
    assert_eq!(c.delay_margin, 5e-3);
    assert_eq!(c.unmodelled, Some(Unmodelled::default()));
    for (key, value) in [
        ("delay_margin_ms", "-1"),
        ("unmodelled_level", "1.0"),
        ("unmodelled_level", "-0.1"),
        ("unmodelled_hz", "0.005"),
    ] {
        let text = format!("{base}\n[design]\n{key} = {value}\n");
        let e = Spec::parse("d.toml", &text).unwrap_err().to_string();
        let line = text.lines().count();
        assert!(
            e.contains(&format!("d.toml:{line}:")) && e.contains(&format!("design.{key}")),
            "{e}"
        );
    }
}

/// The text of the reference spec with the set shrunk to its nominal point and `extra`
/// appended.
fn one_point_text(extra: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"))
        .unwrap()
        + "\n[robustness]\nstiffness = [1, 1]\ndamping = [1, 1]\nactuator_gain = [1, 1]\nmass = [1, 1]\ncm_offset = 0\n"
        + extra
}

/// [`one_point_text`] as a spec, and its model.
fn one_point_spec(extra: &str) -> (Spec, Reference) {
    let text = one_point_text(extra);
    let spec = Spec::parse("one-point.toml", &text).unwrap();
    let reference = Reference::new(spec.resolve_with(&[]).unwrap()).unwrap();
    (spec, reference)
}

#[test]
fn the_tradeoff_brackets_where_the_goal_becomes_reachable_and_each_side_is_what_it_says() {
    use glimit::analysis::robust::design::tradeoff::{Axis, BISECTIONS, Reachable, tradeoff};
    // 1 micrometre of travel no controller of the family meets; 10 mm it does (the test
    // above). The front brackets the change and bisects it.
    let (spec, reference) = one_point_spec("");
    let ranges = spec.ranges();
    let constraints = spec.constraints(&ranges);
    let mut seen = Vec::new();
    let front = tradeoff(
        reference.config(),
        &ranges,
        &constraints,
        Axis::TravelLimit,
        &[0.010, 1e-6],
        None,
        &mut |axis, v| seen.push((axis, v)),
    )
    .unwrap()
    .unwrap();
    assert_eq!(seen.len(), 2 + BISECTIONS);
    assert_eq!(front.points.len(), 2 + BISECTIONS);
    assert_eq!(
        front.points.iter().filter(|p| p.bisection).count(),
        BISECTIONS
    );
    assert!(front.points.windows(2).all(|w| w[0].value < w[1].value));
    let Reachable::From {
        value,
        below: Some(below),
    } = front.reachable
    else {
        panic!("{:?}", front.reachable)
    };
    assert!(
        1e-6 <= below && below < value && value <= 0.010,
        "{below} {value}"
    );
    // The bracket has shrunk by the bisections: from 1e4 in ratio to its eighth root.
    assert!(value / below < 1e4f64.powf(0.5f64.powi(BISECTIONS as i32)) * 1.0001);
    let at = |v: f64| front.points.iter().find(|p| p.value == v).unwrap();
    assert!(at(value).meets() && !at(below).meets());
    // At the declared value (the spec's 10 mm) the point is the design itself; given that
    // design, the trade-off takes it instead of designing again.
    assert_eq!(constraints.travel_limit, 0.010);
    let declared = Report::design(&spec, &reference).unwrap();
    assert_eq!(at(0.010).gains, declared.gains);
    let reused = tradeoff(
        reference.config(),
        &ranges,
        &constraints,
        Axis::TravelLimit,
        &[0.010],
        Some(&declared),
        &mut |_, v| panic!("designed again at {v}"),
    )
    .unwrap()
    .unwrap();
    assert_eq!(reused.points[0].gains, declared.gains);
    assert_eq!(reused.points[0].margin_db, declared.margin_db);
    // Each side, judged apart from the design: the robust analysis of the gains designed at
    // each end, with the travel limit at that end.
    let judged = |v: f64| {
        let g = at(v).gains;
        let extra = format!(
            "travel_limit = {v:e}\n\n[control]\nposition_hz = {:e}\nacceleration_hz = {:e}\nleak_hz = {:e}\ncancellation = {:e}\n",
            g.position_hz, g.acceleration_hz, g.leak_hz, g.cancellation
        );
        one_point(&extra).robustness.unwrap().verdict
    };
    assert!(matches!(judged(value), Verdict::MeetsRobustly { .. }));
    assert!(!matches!(judged(below), Verdict::MeetsRobustly { .. }));
    // The trade-off designs only at frequencies the spec key allows: the same bound.
    use glimit::analysis::robust::unmodelled::MIN_HZ;
    let at_hz = |hz: f64| one_point_text(&format!("\n[design]\nunmodelled_hz = {hz:e}\n"));
    assert!(Spec::parse("min.toml", &at_hz(MIN_HZ)).is_ok());
    assert!(Spec::parse("below.toml", &at_hz(0.99 * MIN_HZ)).is_err());
    assert!(Axis::UnmodelledHz.allows(MIN_HZ) && !Axis::UnmodelledHz.allows(0.99 * MIN_HZ));
    let illegal = tradeoff(
        reference.config(),
        &ranges,
        &constraints,
        Axis::UnmodelledHz,
        &[0.5 * MIN_HZ],
        None,
        &mut |_, v| panic!("designed at {v} Hz"),
    )
    .unwrap();
    assert!(illegal.is_none());
    // The unmodelled dynamics switched off: that axis does not exist.
    let off = glimit::analysis::robust::Constraints {
        unmodelled: None,
        ..constraints
    };
    let none = tradeoff(
        reference.config(),
        &ranges,
        &off,
        Axis::UnmodelledHz,
        &[10.0],
        None,
        &mut |_, _| panic!("no design without the axis"),
    )
    .unwrap();
    assert!(none.is_none());
}

#[test]
fn the_assessment_reuses_the_designs_mu_and_it_is_the_one_it_would_compute() {
    // The design's full check ends with mu over the set for the controller it takes; the
    // report's assessment takes that curve instead of computing it again. It must be the
    // same curve, number for number, as the assessment's own for those gains.
    use glimit::analysis::robust::{
        Constraints, Ranges, UncertaintySet, assess, assess_observed, design,
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml");
    let config = common::config_of(&path);
    let ranges = Ranges::default().scaled(0.1);
    let d = design(&config, &ranges, &Constraints::new(&ranges)).unwrap();
    let known = d.mu.clone().expect("the full check reached mu");
    let set = UncertaintySet::new(ranges, config.umbilical_count(), config.module_count());
    let fresh = assess(&config, &set, &d.gains, 20, 1).unwrap();
    assert_eq!(fresh.mu.as_ref(), Some(&known));
    // Given, it is taken as it is (a curve altered on purpose shows up in the assessment).
    let mut altered = known.clone();
    altered.peak_upper *= 2.0;
    let reused = assess_observed(
        &config,
        &set,
        &d.gains,
        20,
        1,
        Some(altered.clone()),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(reused.mu, Some(altered));
    assert_eq!(reused.monte_carlo, fresh.monte_carlo);
}
