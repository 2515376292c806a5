//! The TM's section 5 cases on the reference spec: the linear closed loop against the
//! nonlinear truth model with the same controller, closed-loop stability, settling of case
//! 3, and the transmissibility against the g-LIMIT goal.

use crate::common;

use glimit::analysis::cases::{Case, run};
use glimit::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use glimit::analysis::freq::{db, goal, log_grid, transmissibility};
use glimit::truth::TruthModel;
use glimit::{Matrices, Reference};

fn setup(spec: &str) -> (Matrices, TruthModel) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(spec);
    let config = common::config_of(&path);
    (
        Matrices::from_reference(&Reference::new(config.clone()).unwrap()),
        TruthModel::new(config).unwrap(),
    )
}

/// Small motions (1e-3 m, 1e-3 rad): the linearization's neglected terms are O(theta) ~ 1e-3
/// relative, and RK4 at the case's step adds far less; 1e-2 is the bound with a margin.
const AGREEMENT: f64 = 1e-2;

#[test]
fn linear_and_nonlinear_agree_on_the_three_cases() {
    for spec in ["glimit.toml", "stable.toml", "quad.toml"] {
        let (m, truth) = setup(spec);
        for case in [Case::DirectForce, Case::BaseSine, Case::InitialDisplacement] {
            let c = run(&m, &truth, &Gains::default(), case).unwrap();
            let worst = c.worst_relative();
            let max = worst.iter().fold(0.0f64, |a, b| a.max(*b));
            println!(
                "{spec} case {}: worst relative difference per output {:.2e}",
                case.number(),
                max
            );
            assert!(max < AGREEMENT, "{spec} case {}: {worst:?}", case.number());
        }
    }
}

#[test]
fn case_3_settles_back_to_the_origin() {
    let (m, truth) = setup("glimit.toml");
    let c = run(&m, &truth, &Gains::default(), Case::InitialDisplacement).unwrap();
    let settle = c.settling_time().expect("settles");
    println!("case 3 settling time (2%): {settle:.1} s");
    assert!(settle < 500.0);
    let last = c
        .truth
        .displacement
        .row(c.truth.displacement.nrows() - 1)
        .amax();
    assert!(
        last < 0.02 * 1e-3,
        "truth model still displaced by {last:e}"
    );
}

#[test]
fn closed_loops_are_stable() {
    let (m, _) = setup("glimit.toml");
    // Both loops: every mode decays.
    let cl = ClosedLoop::new(
        &m,
        &Controller::design(&m, &Gains::default(), Loops::BOTH).unwrap(),
    );
    let worst = cl
        .eigenvalues()
        .unwrap()
        .iter()
        .fold(f64::NEG_INFINITY, |a, l| a.max(l.re));
    println!("both loops: largest real part {worst:e}");
    assert!(worst < 0.0, "unstable: {worst}");
    // The acceleration loop alone damps every mode but leaves the reference spec's rigid
    // rotation (errata: a double zero eigenvalue) without stiffness, and its leaky integrator
    // does not restore a velocity either: the double zero stays, which the eigen-solver
    // returns as about +-1e-5 (the errata's +-1e-8, square-rooted by the solver's perturbation
    // of a defective pair). Anything with a time constant beyond 1e4 s counts as that zero.
    let cl = ClosedLoop::new(
        &m,
        &Controller::design(&m, &Gains::default(), Loops::ACCELERATION).unwrap(),
    );
    let unstable: Vec<_> = cl
        .eigenvalues()
        .unwrap()
        .into_iter()
        .filter(|l| l.re > 1e-4)
        .collect();
    assert!(unstable.is_empty(), "{unstable:?}");
}

#[test]
fn transmissibility_passes_static_and_attenuates_with_control() {
    let (m, _) = setup("glimit.toml");
    let grid = log_grid(1e-3, 1e2, 10);
    let open = ClosedLoop::new(
        &m,
        &Controller::design(&m, &Gains::default(), Loops::OFF).unwrap(),
    );
    let closed = ClosedLoop::new(
        &m,
        &Controller::design(&m, &Gains::default(), Loops::BOTH).unwrap(),
    );
    let t_open = transmissibility(&open, &grid);
    let t_closed = transmissibility(&closed, &grid);
    // Quasi-static base acceleration passes through (the umbilicals and the position loop
    // drag the platform along).
    // (within 10%: the PI position loop peaks by ~5% just below its corner).
    assert!((t_closed[0].axes[0] - 1.0).abs() < 0.1, "{:?}", t_closed[0]);
    for (o, c) in t_open.iter().zip(&t_closed) {
        if [0.01, 0.1, 1.0, 10.0]
            .iter()
            .any(|f| (o.hz / f - 1.0).abs() < 1e-9)
        {
            println!(
                "{:>6} Hz: open {:7.1} dB, closed {:7.1} dB, goal {:6.1} dB",
                o.hz,
                db(o.max_sv),
                db(c.max_sv),
                db(goal(c.hz))
            );
        }
    }
    // Above the umbilical modes, control attenuates more than the open loop.
    let at = |t: &[glimit::analysis::freq::Point], f: f64| {
        t.iter()
            .find(|p| (p.hz / f - 1.0).abs() < 1e-9)
            .unwrap()
            .max_sv
    };
    assert!(at(&t_closed, 1.0) < at(&t_open, 1.0));
}

/// Any scenario, not only the TM's three: an initial rate, a base-acceleration step and an
/// actuator force pulse, open loop, on the four-module spec.
#[test]
fn custom_scenarios_agree_too() {
    use glimit::analysis::simulate::{Scenario, linear, nonlinear};
    let (m, truth) = setup("quad.toml");
    let k = Controller::design(&m, &Gains::default(), Loops::OFF).unwrap();
    let cl = ClosedLoop::new(&m, &k);
    let step = |t: f64| {
        if t > 1.0 {
            [2e-5, 0.0, -1e-5, 0.0, 0.0, 0.0]
        } else {
            [0.0; 6]
        }
    };
    let scenario = Scenario {
        duration: 20.0,
        step: 0.01,
        initial_state: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 0.0, 2e-4],
        disturbance: Box::new(step),
        actuators: Some(Box::new(|t: f64| {
            if (2.0..3.0).contains(&t) {
                vec![1e-3, 0.0, 0.0, -1e-3]
            } else {
                vec![]
            }
        })),
    };
    let lin = linear(&cl, &scenario).unwrap();
    let tru = nonlinear(&truth, &k, &scenario);
    let scale = tru.sensors.amax();
    let diff = (&lin.sensors - &tru.sensors).amax();
    println!("custom scenario: {:.2e}", diff / scale);
    assert!(diff < AGREEMENT * scale);
    assert!(lin.sensors.amax() > 0.0);
}
