//! The model-based reference (issue 21, item 4): its generalized plant against the model it
//! is built from and the closed forms of its weights, the reference against what it claims
//! (a stabilizing reduced H2 design within the screen's limits, robustly stable over the
//! set), and the comparison's finding on each side.

use std::path::Path;

use glimit::analysis::control::ClosedLoop;
use glimit::analysis::eigen::eigenvalues;
use glimit::analysis::freq::{Site, goal, log_grid, site_map, sites};
use glimit::analysis::robust::UncertaintySet;
use glimit::analysis::robust::delay::simultaneous_delay_margin;
use glimit::analysis::robust::design::compare::{
    Limit, STRUCTURE_TOLERANCE_DB, compare, design_row, limit,
};
use glimit::analysis::robust::design::reference::{
    MICRO_G, REDUCTION_LOSS_DB, Weights, as_controller, generalized_plant, reference,
};
use glimit::analysis::robust::design::{Bound, Constraint, Constraints};
use glimit::analysis::robust::sweep::vertices;
use glimit::analysis::robust::travel::travel;
use glimit::analysis::sampled::Sampling;
use glimit::analysis::stability::Stability;
use glimit::analysis::synthesis::Lti;
use glimit::spec::Spec;
use glimit::{Matrices, Reference};
use nalgebra::{Complex, DMatrix};

fn reference_spec() -> (Spec, glimit::Config) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml");
    let spec = Spec::from_path(&path).unwrap();
    let config = spec.resolve_with(&[]).unwrap();
    (spec, config)
}

fn c(x: f64) -> Complex<f64> {
    Complex::new(x, 0.0)
}

/// `C (s I - A)^-1 B + D` of the plant's matrices at `hz`, densely.
fn response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    cm: &DMatrix<f64>,
    hz: f64,
) -> DMatrix<Complex<f64>> {
    Lti {
        a: a.clone(),
        b: b.clone(),
        c: cm.clone(),
        d: DMatrix::zeros(cm.nrows(), b.ncols()),
    }
    .response(hz)
    .unwrap()
}

#[test]
fn the_generalized_plant_is_the_model_with_its_weights() {
    let (spec, config) = reference_spec();
    let m = Matrices::from_reference(&Reference::new(config.clone()).unwrap());
    let ranges = spec.ranges();
    let constraints = spec.constraints(&ranges);
    let w = Weights::default();
    let sites = sites(&config);
    let p = generalized_plant(&m, &sites, &constraints, None, &w);
    let (nu, ns, nsite) = (m.b2.ncols(), m.c_sensor.nrows(), 3 * sites.len());
    let pos = ns / 2;
    // 12 plant states, 6 of the goal's weight, the Pade, the lag and the unmodelled weight
    // per actuator; no feedthrough from w to z (the H2 norm is finite).
    assert_eq!(p.a.nrows(), 12 + 6 + 3 * nu);
    assert!(p.d11.iter().all(|x| *x == 0.0));
    let s = Constraints {
        sampling: Some(Sampling::default()),
        ..constraints
    }
    .sampling
    .unwrap();
    let tau = (s.delay_samples as f64 + 0.5) / s.sample_hz;
    let wa = core::f64::consts::TAU * s.actuator_hz.unwrap();
    let mass = m.mass_matrix[(0, 0)];
    for hz in [0.003, 0.3, 7.0, 150.0] {
        let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
        // The command's path: the Pade and the lag in closed form.
        let actuator = (c(1.0) - jw * tau / 2.0) / (c(1.0) + jw * tau / 2.0) * wa / (jw + wa);
        // u -> travel output: the position sensors' response per travel limit, times rho_t.
        let g = Lti {
            a: p.a.clone(),
            b: p.b2.clone(),
            c: p.c1.clone(),
            d: p.d12.clone(),
        }
        .response(hz)
        .unwrap();
        let plant = response(&m.a, &m.b2, &m.c_sensor, hz);
        let scale = w.travel / constraints.travel_limit;
        for i in 0..pos {
            for j in 0..nu {
                let expected = plant[(i, j)] * actuator * scale;
                let got = g[(nsite + i, j)];
                assert!(
                    (got - expected).norm() <= 1e-9 * (expected.norm() + 1e-12 * scale),
                    "{hz} Hz, travel ({i}, {j}): {got} vs {expected}"
                );
            }
        }
        // u -> the unmodelled output: rho_d w(s) / (m beta) on its own channel only.
        let unmodelled = constraints.unmodelled.unwrap_or_default();
        let off = nsite + pos + nu;
        for j in 0..nu {
            let got = g[(off + j, j)].norm();
            let expected = w.unmodelled * unmodelled.weight(hz) / (mass * MICRO_G);
            assert!(
                (got - expected).abs() <= 1e-9 * expected,
                "{hz} Hz: {got} vs {expected}"
            );
            assert_eq!(g[(off + j, (j + 1) % nu)], c(0.0));
        }
        // w_b -> the site accelerations per beta: the open plant's transmissibility times
        // the goal's weight (1 + s/w0) / ((1 + s/w1)(1 + s/w2)).
        let gw = Lti {
            a: p.a.clone(),
            b: p.b1.columns(0, 3).into_owned(),
            c: p.c1.rows(0, nsite).into_owned(),
            d: DMatrix::zeros(nsite, 3),
        }
        .response(hz)
        .unwrap();
        let (w0, w1, w2) = (
            core::f64::consts::TAU * 0.01,
            core::f64::consts::TAU * 10.0,
            core::f64::consts::TAU * w.rolloff_hz,
        );
        let weight = (c(1.0) + jw / w0) / ((c(1.0) + jw / w1) * (c(1.0) + jw / w2));
        let open = transmissibility(&m, &sites, hz);
        for i in 0..nsite {
            for j in 0..3 {
                let expected = open[(i, j)] * weight;
                assert!(
                    (gw[(i, j)] - expected).norm() <= 1e-8 * (1.0 + expected.norm()),
                    "{hz} Hz, site row {i}, axis {j}: {} vs {expected}",
                    gw[(i, j)]
                );
            }
        }
    }
    // Without sampling and unmodelled dynamics, the plant and the goal's weight only.
    let bare = Constraints {
        sampling: None,
        unmodelled: None,
        ..constraints
    };
    let q = generalized_plant(&m, &sites, &bare, None, &w);
    assert_eq!(q.a.nrows(), 18);
    assert!(q.d11.iter().all(|x| *x == 0.0));
}

/// The open plant's site accelerations per base acceleration (translations of the origin and
/// angular accelerations through the site map; inertial = relative + base).
fn transmissibility(m: &Matrices, sites: &[Site], hz: f64) -> DMatrix<Complex<f64>> {
    let map = site_map(sites).map(c);
    let jw = Complex::new(0.0, core::f64::consts::TAU * hz);
    let x = response(
        &m.a,
        &m.b1.columns(0, 3).into_owned(),
        &DMatrix::identity(12, 12),
        hz,
    );
    // X'' = s^2 X for the relative coordinates; the inertial acceleration adds R0''.
    let mut inertial = x.rows(0, 6).into_owned() * (jw * jw);
    for i in 0..3 {
        inertial[(i, i)] += c(1.0);
    }
    map * inertial
}

#[test]
fn the_reference_is_a_stabilizing_reduced_h2_design_within_its_screen() {
    let (spec, config) = reference_spec();
    let ranges = spec.ranges();
    let constraints = spec.constraints(&ranges);
    let m = Matrices::from_reference(&Reference::new(config.clone()).unwrap());
    let r = reference(&config, &ranges, &constraints).unwrap();
    // The full order's norm from the Riccati solutions is its closed loop's own.
    let full = &r.synthesis.controller;
    let direct = r.plant.close(full).h2_norm();
    assert!(
        (direct - r.synthesis.norm).abs() <= 1e-8 * direct,
        "{direct} vs {}",
        r.synthesis.norm
    );
    assert!(
        r.order() < full.order(),
        "{} of {}",
        r.order(),
        full.order()
    );
    assert_eq!(r.controller.ac.nrows(), r.order());
    // Within the screen's limits inside the travel weights' range, not at its end.
    assert!(r.feasible > 0 && !r.weight_at_bound(), "{r:?}");
    // Nominally stable, within the travel limit and the delay margin.
    let cl = ClosedLoop::new(&m, &r.controller);
    assert!(Stability::of(&eigenvalues(&cl.a).unwrap()).is_stable());
    let t = travel(&m, &r.controller).unwrap();
    assert!(t.bias.peak.max(t.base.peak) <= constraints.travel_limit);
    assert!(
        simultaneous_delay_margin(&cl, 2.0 * constraints.delay_margin) >= constraints.delay_margin
    );
    // The reduced order loses at most REDUCTION_LOSS_DB of the full order's nominal margin,
    // by dense frequency responses (not the analysis' Hessenberg path).
    let margin = |k: &glimit::analysis::control::Controller| {
        let cl = ClosedLoop::new(&m, k);
        let map = site_map(&sites(&config));
        let sys = Lti {
            a: cl.a.clone(),
            b: cl.b.columns(0, 3).into_owned(),
            c: &map * &cl.c_accel,
            d: &map * cl.d_accel.columns(0, 3),
        };
        log_grid(1e-2, 1e1, 12)
            .iter()
            .map(|f| {
                let g = sys.response(*f).unwrap();
                let worst = (0..g.nrows() / 3)
                    .map(|s| {
                        g.view((3 * s, 0), (3, 3))
                            .into_owned()
                            .svd(false, false)
                            .singular_values
                            .max()
                    })
                    .fold(0.0, f64::max);
                -20.0 * (worst / goal(*f)).log10()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let reduced = margin(&r.controller);
    assert!(
        (reduced - r.nominal_margin_db).abs() < 1e-6,
        "{reduced} vs {}",
        r.nominal_margin_db
    );
    assert!(reduced >= margin(&as_controller(full)) - REDUCTION_LOSS_DB - 1e-9);
    // Every vertex of the set stable with it, re-closed here (the uncertainty channels are
    // what buys this: without them mu is in the hundreds, the module docs say).
    let set = UncertaintySet::new(ranges, config.umbilical_count(), config.module_count());
    for v in vertices(&set).unwrap() {
        let plant = set.plant(&config, &v).unwrap();
        let e = eigenvalues(&ClosedLoop::new(&plant, &r.controller).a).unwrap();
        assert!(Stability::of(&e).is_stable(), "vertex {v:?}");
    }
}

#[test]
fn a_travel_limit_no_weight_meets_ends_the_search_at_its_bound_and_says_so() {
    // 0.1 mm: no travel weight in the range keeps the reference within it.
    let (spec, config) = reference_spec();
    let mut ranges = spec.ranges();
    ranges.travel_limit = 1e-4;
    let constraints = Constraints {
        travel_limit: 1e-4,
        ..spec.constraints(&ranges)
    };
    let r = reference(&config, &ranges, &constraints).unwrap();
    assert_eq!(r.feasible, 0);
    assert!(r.weight_at_bound(), "{:?}", r.weights);
    // It still gives a controller, stable on the nominal plant, for the analysis to judge.
    let m = Matrices::from_reference(&Reference::new(config).unwrap());
    let cl = ClosedLoop::new(&m, &r.controller);
    assert!(Stability::of(&eigenvalues(&cl.a).unwrap()).is_stable());
}

#[test]
fn the_comparison_names_what_limits_the_margin_on_each_side() {
    // The one-point set (no uncertainty): every analysis is cheap, the finding as real.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"),
    )
    .unwrap()
        + "\n[robustness]\nstiffness = [1, 1]\ndamping = [1, 1]\nactuator_gain = [1, 1]\nmass = [1, 1]\ncm_offset = 0\n";
    let spec = Spec::parse("one-point.toml", &text).unwrap();
    let config = spec.resolve_with(&[]).unwrap();
    let ranges = spec.ranges();
    let constraints = spec.constraints(&ranges);
    let design = glimit::analysis::robust::design(&config, &ranges, &constraints).unwrap();
    let fixed = design_row(&config, &ranges, &design, 20, 1).unwrap();
    let c = compare(&config, &ranges, &constraints, fixed, 20, 1).unwrap();
    assert_eq!(c.fixed.order, 12);
    assert_eq!(c.reference.order, c.design.order());
    // Each row's margins are its assessment's.
    for row in [&c.fixed, &c.reference] {
        let env = row.assessment.envelope();
        let worst = row
            .assessment
            .grid
            .iter()
            .zip(&env)
            .filter(|(f, _)| (0.01 - 1e-12..=10.0 + 1e-12).contains(*f))
            .map(|(f, t)| 20.0 * (t / goal(*f)).log10())
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (row.margin_db + worst).abs() < 1e-9,
            "{} vs {worst}",
            row.margin_db
        );
    }
    // The finding, and each of its other sides with the rows changed.
    let found = c.limit();
    let by = c.reference.margin_db - c.fixed.margin_db;
    assert!(c.fixed.admissible() && c.reference.admissible(), "{c:#?}");
    {
        match found {
            Limit::Structure { by_db } => {
                assert!(by > STRUCTURE_TOLERANCE_DB && (by_db - by).abs() < 1e-12)
            }
            Limit::ReferenceNoBetter { by_db } => {
                assert!(by <= STRUCTURE_TOLERANCE_DB && (by_db + by).abs() < 1e-12)
            }
            Limit::Inconclusive { .. } => panic!("both admissible: {found:?}"),
        }
    }
    let mut better = c.reference.clone();
    better.margin_db = c.fixed.margin_db + 1.0;
    let mut worse = c.reference.clone();
    worse.margin_db = c.fixed.margin_db - 1.0;
    let mut violated = c.reference.clone();
    violated.constraints.push(Bound {
        constraint: Constraint::Travel,
        value: 2.0 * ranges.travel_limit,
        limit: ranges.travel_limit,
    });
    let mut fixed_violated = c.fixed.clone();
    fixed_violated.constraints.push(Bound {
        constraint: Constraint::DelayMargin,
        value: 1e-3,
        limit: constraints.delay_margin,
    });
    assert!(
        matches!(limit(&c.fixed, &better), Limit::Structure { by_db } if (by_db - 1.0).abs() < 1e-9)
    );
    assert!(
        matches!(limit(&c.fixed, &worse), Limit::ReferenceNoBetter { by_db } if (by_db - 1.0).abs() < 1e-9)
    );
    // Within the tolerance of each other: equal, so the structure is not the limit.
    let mut equal = c.reference.clone();
    equal.margin_db = c.fixed.margin_db + 0.5 * STRUCTURE_TOLERANCE_DB;
    assert!(matches!(
        limit(&c.fixed, &equal),
        Limit::ReferenceNoBetter { .. }
    ));
    assert_eq!(
        limit(&fixed_violated, &worse),
        Limit::Structure {
            by_db: f64::INFINITY
        }
    );
    assert_eq!(
        limit(&c.fixed, &violated),
        Limit::Inconclusive {
            violated: Some(Constraint::Travel)
        }
    );
    // A reference that is not robustly stable: inconclusive without a constraint named.
    let mut unstable = c.reference.clone();
    unstable.assessment.monte_carlo.stable = 0;
    assert!(!unstable.assessment.robustly_stable());
    assert_eq!(
        limit(&c.fixed, &unstable),
        Limit::Inconclusive { violated: None }
    );
}

#[test]
fn design_reference_prints_both_and_writes_the_plant_only_where_it_can() {
    let dir = std::env::temp_dir().join(format!("glimit-reference-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"),
    )
    .unwrap()
        + "\n[robustness]\nstiffness = [1, 1]\ndamping = [1, 1]\nactuator_gain = [1, 1]\nmass = [1, 1]\ncm_offset = 0\n";
    let spec = dir.join("one-point.toml");
    std::fs::write(&spec, text).unwrap();
    let spec = spec.to_string_lossy().into_owned();
    // An unwritable plant file fails before any design, with the path's error.
    let missing = dir.join("no-such-dir").join("plant.json");
    let out = crate::common::cli::glimit(&[
        "design",
        &spec,
        "--reference",
        "--plant",
        &missing.to_string_lossy(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("cannot write the output"), "{stderr}");
    // `--plant` without `--reference` is refused by the argument parser, and `--reference`
    // by the commands other than `report` and `design`, before any work.
    let out = crate::common::cli::glimit(&["design", &spec, "--plant", "x.json"]);
    assert_eq!(out.status.code(), Some(2));
    let out = crate::common::cli::glimit(&["freq", &spec, "--reference"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--reference is for `glimit report`"),
        "{stderr}"
    );
    // Written: the table with both columns, the finding, the plant's JSON.
    let plant = dir.join("plant.json");
    let stdout = crate::common::cli::run(&[
        "design",
        &spec,
        "--reference",
        "--draws",
        "10",
        "--plant",
        &plant.to_string_lossy(),
    ]);
    assert!(
        stdout.contains("fixed structure           model-based reference"),
        "{stdout}"
    );
    assert!(stdout.contains("\nfinding: "), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plant).unwrap()).unwrap();
    let n = json["a"].as_array().unwrap().len();
    assert_eq!(json["closed_loop_poles"].as_array().unwrap().len(), 2 * n);
    assert_eq!(json["scaled"]["a"].as_array().unwrap().len(), n);
    let (riccati, closed) = (
        json["h2_norm_riccati"].as_f64().unwrap(),
        json["h2_norm_closed_loop"].as_f64().unwrap(),
    );
    // 1e-6, the cross-check's tolerance: the closed loop's Lyapunov equation is of twice the
    // plant's order and ill-conditioned (on this plant scipy's Bartels-Stewart solution differs
    // from the Riccati norm by 3e-7, glimit's by 2e-8), while the Riccati norm agrees with
    // SLICOT's SB10HD to 3e-10 (.ci/h2syn_check.py).
    assert!(
        (riccati - closed).abs() <= 1e-6 * closed,
        "{riccati} vs {closed}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
