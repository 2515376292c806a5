//! The robustness analysis, checked against computations it does not share: the LFT against
//! the exact perturbed plants and the TM's section 4 factors, mu's destabilising perturbation
//! against the eigenvalues it must produce, the default design over every spec against the
//! exact plants, the travel against a time simulation of the linear and nonlinear models, and
//! the old failure modes in both directions.

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glimit::Config;
use glimit::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use glimit::analysis::eigen::{eigenvalues, spectral_abscissa};
use glimit::analysis::freq::{db, goal, response, sites};
use glimit::analysis::robust::assess::along_direction;
use glimit::analysis::robust::sweep::{Points, monte_carlo, sweep, vertices};
use glimit::analysis::robust::travel::{MICRO_G, travel};
use glimit::analysis::robust::{
    Constraints, Design, Lft, Parameter, Ranges, UncertaintySet, Verdict, assess, design, mu_curve,
    mu_grid,
};
use glimit::analysis::simulate::{Scenario, linear, nonlinear};
use glimit::{Matrices, Reference, TruthModel};
use nalgebra::{Complex, DMatrix};

fn spec_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name)
}

fn nominal(config: &Config) -> Matrices {
    Matrices::from_reference(&Reference::new(config.clone()).unwrap())
}

fn set_of(config: &Config) -> UncertaintySet {
    UncertaintySet::new(
        Ranges::default(),
        config.umbilical_count(),
        config.module_count(),
    )
}

/// The default design of every spec under `specs/`, computed once for the whole binary.
fn designs() -> &'static [(PathBuf, Config, Design)] {
    static DESIGNS: OnceLock<Vec<(PathBuf, Config, Design)>> = OnceLock::new();
    DESIGNS.get_or_init(|| {
        common::spec_paths()
            .into_iter()
            .map(|p| {
                let spec = glimit::spec::Spec::from_path(&p).unwrap();
                let config = spec.resolve_with(&[]).unwrap();
                let ranges = spec.ranges();
                let d = design(&config, &ranges, &spec.constraints(&ranges))
                    .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                (p, config, d)
            })
            .collect()
    })
}

/// The default design of the reference spec alone (the fast tier's tests need no other
/// spec's design: [`designs`] runs all of them).
fn reference_design() -> &'static (PathBuf, Config, Design) {
    static DESIGN: OnceLock<(PathBuf, Config, Design)> = OnceLock::new();
    DESIGN.get_or_init(|| {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml");
        let spec = glimit::spec::Spec::from_path(&p).unwrap();
        let config = spec.resolve_with(&[]).unwrap();
        let ranges = spec.ranges();
        let d = design(&config, &ranges, &spec.constraints(&ranges)).unwrap();
        (p, config, d)
    })
}

/// The TM-style hand-tuned gains: full stiffness cancellation, tuned to the nominal model.
fn hand_tuned() -> Gains {
    Gains::default()
}

fn abscissa(m: &Matrices, k: &Controller) -> f64 {
    spectral_abscissa(&eigenvalues(&ClosedLoop::new(m, k).a).unwrap())
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.amax()
}

#[test]
fn the_lft_closed_with_real_parameters_is_the_exact_closed_loop() {
    let config = common::config_of(&spec_path("glimit.toml"));
    let set = set_of(&config);
    let k = Controller::design(&nominal(&config), &hand_tuned(), Loops::BOTH).unwrap();
    let lft = Lft::new(&config, &set, &k).unwrap();
    // At the centre of the box the LFT's A is ClosedLoop's.
    let a0 = ClosedLoop::new(&set.plant(&config, &set.centre()).unwrap(), &k).a;
    assert!(max_abs(&(&lft.a - &a0)) <= 1e-12 * max_abs(&a0));
    // Stiffness, damping and actuator gains enter affinely, jointly: exact at any point of
    // the box. The mass (in 1/scale) is exact alone; with the others it multiplies them, a
    // second-order product the independent blocks cover but do not reproduce.
    let affine = |p: &Parameter| {
        matches!(
            p,
            Parameter::Stiffness(_) | Parameter::Damping(_) | Parameter::ActuatorGain(_)
        )
    };
    for seed in 0..20u64 {
        let delta: Vec<f64> = set
            .parameters
            .iter()
            .enumerate()
            .map(|(j, p)| {
                if affine(p) {
                    (((seed * 7919 + j as u64 * 104_729) % 2001) as f64 / 1000.0) - 1.0
                } else {
                    0.0
                }
            })
            .collect();
        let exact = ClosedLoop::new(&set.plant(&config, &set.at(&delta)).unwrap(), &k).a;
        let closed = lft.closed(&lft.real_delta(&delta)).unwrap();
        let err = (closed.map(|z| z.re) - &exact).amax() + closed.map(|z| z.im).amax();
        assert!(err <= 1e-9 * max_abs(&exact), "seed {seed}: {err:e}");
    }
    let j = set
        .parameters
        .iter()
        .position(|p| *p == Parameter::Mass)
        .unwrap();
    for t in [-1.0, -0.4, 0.7, 1.0] {
        let mut delta = vec![0.0; set.len()];
        delta[j] = t;
        let exact = ClosedLoop::new(&set.plant(&config, &set.at(&delta)).unwrap(), &k).a;
        let err = (lft.closed(&lft.real_delta(&delta)).unwrap().map(|z| z.re) - &exact).amax();
        assert!(err <= 1e-9 * max_abs(&exact), "mass at {t}: {err:e}");
    }
    // The centre of mass enters M_X^-1 nonlinearly: the LFT is first order there (the secant
    // across the range), its error a few per cent of the perturbation it models over the
    // whole range, and not zero (so the affine check above means something).
    for (j, p) in set.parameters.iter().enumerate() {
        if !matches!(p, Parameter::CmOffset(_)) {
            continue;
        }
        for t in [-1.0, -0.3, 0.3, 1.0] {
            let mut delta = vec![0.0; set.len()];
            delta[j] = t;
            let exact = ClosedLoop::new(&set.plant(&config, &set.at(&delta)).unwrap(), &k).a;
            let err = (lft.closed(&lft.real_delta(&delta)).unwrap().map(|z| z.re) - &exact).amax();
            let moved = (&exact - &a0).amax();
            assert!(
                err > 0.0 && err <= 0.1 * moved,
                "{} at {t}: {err:e} of {moved:e}",
                p.name()
            );
        }
    }
}

#[test]
fn the_stiffness_and_damping_perturbations_are_the_tm_section_4_factors() {
    // Eqs. (91)-(92): Delta A = L_K Delta K_u R_K for the uncertain umbilical; here Delta K_u
    // is the half-width of the scale range times K_u.
    let config = common::config_of(&spec_path("glimit.toml"));
    let u = config.uncertain_umbilical.unwrap();
    let set = set_of(&config);
    let m = nominal(&config);
    for (kind, pair, coefficient) in [
        (
            Parameter::Stiffness(u),
            m.uncertainty.stiffness.as_ref().unwrap(),
            config.umbilicals[u].stiffness,
        ),
        (
            Parameter::Damping(u),
            m.uncertainty.damping.as_ref().unwrap(),
            config.umbilicals[u].damping,
        ),
    ] {
        let j = set.parameters.iter().position(|p| *p == kind).unwrap();
        let [lo, hi] = set.bounds[j];
        let at = |v: f64| {
            let mut values = set.nominal();
            values[j] = v;
            set.plant(&config, &values).unwrap().a
        };
        let secant = (at(hi) - at(lo)) * 0.5;
        let delta = DMatrix::from_iterator(3, 3, coefficient.iter().copied()) * (0.5 * (hi - lo));
        let factor = &pair.left * delta * &pair.right;
        assert!(
            (&secant - &factor).amax() <= 1e-12 * factor.amax(),
            "{}: {:e}",
            kind.name(),
            (&secant - &factor).amax()
        );
    }
}

/// `sigma_min(j w I - A)` relative to `|A|`, and the distance of the nearest eigenvalue of
/// the complex matrix `A` to `j w`.
fn on_axis(a: &DMatrix<Complex<f64>>, hz: f64) -> (f64, f64) {
    let n = a.nrows();
    let jw = Complex::new(0.0, std::f64::consts::TAU * hz);
    let s = DMatrix::<Complex<f64>>::identity(n, n) * jw - a;
    let smin = s.singular_values().min();
    let size = a.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let eig = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 10_000)
        .unwrap()
        .eigenvalues()
        .unwrap();
    let nearest = eig
        .iter()
        .map(|l| (l - jw).norm())
        .fold(f64::INFINITY, f64::min);
    (smin / size, nearest)
}

#[test]
#[ignore = "slow tier (assessments over every vertex of the set): cargo test --workspace -- --ignored"]
fn mu_lower_bound_builds_a_perturbation_that_puts_a_pole_on_the_imaginary_axis() {
    let (_, config, d) = reference_design();
    let set = set_of(config);
    // The designed controller (robust) and the hand-tuned one (not): the check holds for both.
    for k in [
        d.controller.clone(),
        Controller::design(&nominal(config), &hand_tuned(), Loops::BOTH).unwrap(),
    ] {
        let lft = Lft::new(config, &set, &k).unwrap();
        let mu = mu_curve(&lft, &mu_grid(&lft).unwrap()).unwrap();
        assert!(mu.peak_lower > 0.0);
        // Delta has the block structure and size 1 / mu_lower.
        let smax = mu.delta.singular_values().max();
        assert!(
            (smax * mu.peak_lower - 1.0).abs() < 1e-9,
            "{smax} vs {}",
            mu.peak_lower
        );
        let mut k0 = 0;
        for r in &lft.blocks {
            for i in 0..mu.delta.nrows() {
                for j in k0..k0 + r {
                    if !(k0..k0 + r).contains(&i) {
                        assert_eq!(mu.delta[(i, j)], Complex::new(0.0, 0.0));
                    }
                }
            }
            k0 += r;
        }
        let closed = lft.closed(&mu.delta).unwrap();
        let (smin, nearest) = on_axis(&closed, mu.peak_hz);
        let w = std::f64::consts::TAU * mu.peak_hz;
        assert!(smin < 1e-9, "sigma_min {smin:e}");
        assert!(
            nearest < 1e-6 * (1.0 + w),
            "nearest eigenvalue {nearest:e} from j{w}"
        );
        // The same perturbation at half its size leaves the axis clear at that frequency.
        let (smin_half, _) = on_axis(
            &lft.closed(&(&mu.delta * Complex::new(0.5, 0.0))).unwrap(),
            mu.peak_hz,
        );
        assert!(smin_half > 1e3 * smin.max(1e-16), "{smin_half:e}");
        // Upper >= lower everywhere.
        for ((f, u), l) in mu.grid.iter().zip(&mu.upper).zip(&mu.lower) {
            assert!(u + 1e-9 >= *l, "{f} Hz: {u} < {l}");
        }
    }
}

#[test]
fn where_mu_says_not_robust_the_exact_plant_in_its_direction_is_unstable() {
    let config = common::config_of(&spec_path("glimit.toml"));
    let set = set_of(&config);
    let k = Controller::design(&nominal(&config), &hand_tuned(), Loops::BOTH).unwrap();
    let lft = Lft::new(&config, &set, &k).unwrap();
    let mu = mu_curve(&lft, &mu_grid(&lft).unwrap()).unwrap();
    assert!(
        mu.peak_upper > 1.0,
        "the hand-tuned loop is not robust: {}",
        mu.peak_upper
    );
    let direction = mu.direction(&lft.blocks);
    let (values, re) = along_direction(&config, &set, &k, &direction)
        .expect("an unstable exact plant along mu's direction");
    assert!(re > 0.0);
    // The direction is softer umbilicals (what over-cancellation cannot survive).
    for (p, v) in set.parameters.iter().zip(&values) {
        if let Parameter::Stiffness(_) = p {
            assert!(*v < 1.0, "{}: {v}", p.name());
        }
    }
    // And the designed controller survives that very plant.
    let (_, _, d) = reference_design();
    let plant = set.plant(&config, &values).unwrap();
    assert!(abscissa(&plant, &d.controller) < 0.0);
}

#[test]
#[ignore = "slow tier (the design search over the set on every spec): cargo test --workspace -- --ignored"]
fn the_default_design_is_robust_on_every_spec() {
    for (path, config, d) in designs() {
        let name = path.file_name().unwrap().to_string_lossy();
        let set = set_of(config);
        // mu's curve, computed here (the design checks only that its upper bound stays below
        // its limit, stopping early).
        let lft = Lft::new(config, &set, &d.controller).unwrap();
        let mu = mu_curve(&lft, &mu_grid(&lft).unwrap()).unwrap();
        assert!(mu.peak_upper < 1.0, "{name}: mu {}", mu.peak_upper);
        assert!(d.shortfall().is_empty(), "{name}: {:?}", d.shortfall());
        match vertices(&set) {
            Some(v) => {
                let s = sweep(config, &set, &d.controller, &v, Points::Vertices, &[], &[]).unwrap();
                assert_eq!(s.stable, s.count, "{name}: vertices");
                assert_eq!(s.count, 1 << set.len(), "{name}");
            }
            None => assert!(set.len() > 12, "{name}"),
        }
        let draws = monte_carlo(&set, 10_000, 7);
        let s = sweep(
            config,
            &set,
            &d.controller,
            &draws,
            Points::MonteCarlo { seed: 7 },
            &[],
            &[],
        )
        .unwrap();
        assert_eq!((s.count, s.stable), (10_000, 10_000), "{name}: Monte Carlo");
        assert!(s.worst_abscissa < 0.0);
        // The travel: a 1 micro-g bias and a 1 micro-g base step each within the 10 mm limit.
        assert!(
            d.travel.bias.peak <= 10e-3 && d.travel.base.peak <= 10e-3,
            "{name}: {:?}",
            d.travel
        );
        println!(
            "{name}: {:?}, mu {:.3} at {:.4} Hz, bias travel {:.2} mm, nominal margin {:.1} dB",
            d.gains,
            mu.peak_upper,
            mu.peak_hz,
            d.travel.bias.peak * 1e3,
            d.nominal_margin_db
        );
    }
}

#[test]
#[ignore = "slow tier (the design search and two assessments over every vertex): cargo test --workspace -- --ignored"]
fn the_old_failure_modes_are_stable_with_the_default_controller_and_not_with_the_hand_tuned_one() {
    let (_, config, d) = reference_design();
    let hand = Controller::design(&nominal(config), &hand_tuned(), Loops::BOTH).unwrap();
    let softer = |scale: f64| {
        let mut c = config.clone();
        for u in &mut c.umbilicals {
            u.stiffness *= scale;
        }
        nominal(&c)
    };
    let stronger = |gain: f64| {
        let mut m = nominal(config);
        m.b2 *= gain;
        m.d2 *= gain;
        m.d2_sensor *= gain;
        m
    };
    for (what, plant) in [
        ("umbilicals 12.5 % softer", softer(0.875)),
        ("umbilicals 20 % softer", softer(0.8)),
        // The hand-tuned loop's gain margin is 1.2 dB: it goes unstable between +14 % and +15 %.
        ("actuator gain +15 %", stronger(1.15)),
    ] {
        assert!(abscissa(&plant, &d.controller) < 0.0, "default, {what}");
        assert!(
            abscissa(&plant, &hand) > 0.0,
            "hand-tuned, {what}: expected unstable"
        );
    }
    // The hand-tuned loop is stable on the nominal plant: the failure is robustness.
    assert!(abscissa(&nominal(config), &hand) < 0.0);
}

#[test]
fn the_travel_matches_a_simulation_of_the_linear_and_the_nonlinear_model() {
    // A 1 micro-g quasi-steady base acceleration step along the worst axis, simulated by the
    // section 5 machinery (linear ZOH and nonlinear RK4), against the travel module.
    let (_, config, d) = reference_design();
    let m = nominal(config);
    let budget = travel(&m, &d.controller).unwrap();
    let axis = budget.base.axis;
    let duration = (3.0 * budget.base.at).max(200.0);
    let scenario = Scenario {
        duration,
        step: 0.05,
        initial_state: [0.0; 12],
        disturbance: Box::new(move |_| {
            let mut w = [0.0; 6];
            w[axis] = MICRO_G;
            w
        }),
        actuators: None,
    };
    let n = config.module_count();
    let peak = |sensors: &DMatrix<f64>| sensors.columns(0, 2 * n).amax();
    let lin = linear(&ClosedLoop::new(&m, &d.controller), &scenario).unwrap();
    let truth = TruthModel::new(config.clone()).unwrap();
    let non = nonlinear(&truth, &d.controller, &scenario);
    let (pl, pn) = (peak(&lin.sensors), peak(&non.sensors));
    // The linear simulation samples at 0.05 s, the travel module at 0.2 s: the same peak to
    // well within 1 %; the nonlinear model differs by its second-order terms only.
    assert!(
        (pl - budget.base.peak).abs() <= 1e-3 * pl,
        "{pl} vs {}",
        budget.base.peak
    );
    assert!((pn - pl).abs() <= 1e-2 * pl, "{pn} vs {pl}");
}

#[test]
#[ignore = "slow tier (assessments over every vertex of the set): cargo test --workspace -- --ignored"]
fn the_verdict_follows_independently_computed_transmissibility() {
    let (_, config, d) = reference_design();
    let set = set_of(config);
    let a = assess(config, &set, &d.gains, 200, 3).unwrap();
    // The nominal worst-site transmissibility by the dense solve (freq::response), not the
    // Hessenberg path the assessment uses.
    let cl = ClosedLoop::new(&nominal(config), &d.controller);
    let sites = sites(config);
    for (f, row) in a.grid.iter().zip(&a.nominal).step_by(7) {
        let g = response(&cl, *f).unwrap();
        for (s, site) in sites.iter().enumerate() {
            let mut map = DMatrix::<Complex<f64>>::zeros(3, 6);
            for i in 0..3 {
                map[(i, i)] = Complex::new(1.0, 0.0);
            }
            let r = glimit::skew::skew(&site.r);
            for i in 0..3 {
                for j in 0..3 {
                    map[(i, 3 + j)] = Complex::new(-r[(i, j)], 0.0);
                }
            }
            let t = map * g.columns(0, 3);
            let sv = t.singular_values().max();
            // 1e-9 in the goal band; below it, where the designed loop's poles span 1e-4 to
            // 300 rad/s, both solves of `j w I - A` at 1 mHz lose about 1e-9 to its
            // conditioning (the two differ there by 1.6e-9), so 1e-8.
            let tolerance = if *f >= 0.01 { 1e-9 } else { 1e-8 };
            assert!(
                (sv - row[s]).abs() <= tolerance * sv,
                "{f} Hz, {}: {sv} vs {}",
                site.name,
                row[s]
            );
        }
    }
    // The verdict agrees with the curves.
    let worst = a.nominal_worst();
    let nominal_meets = a
        .grid
        .iter()
        .zip(&worst)
        .filter(|(f, _)| (0.01..=10.0).contains(*f))
        .all(|(f, t)| db(*t) <= db(goal(*f)));
    match a.verdict() {
        Verdict::Misses { .. } => assert!(!nominal_meets),
        Verdict::MeetsNominally { .. } | Verdict::MeetsRobustly { .. } => assert!(nominal_meets),
        // The assessment alone never judges a design's constraints.
        Verdict::MissesConstraint { .. } => unreachable!("an assessment's own verdict"),
    }
    // In the direction that could make it false: a loop that barely controls misses.
    let weak = Gains {
        position_hz: 1e-4,
        acceleration_hz: 1e-3,
        leak_hz: 1e-5,
        cancellation: 0.0,
    };
    let w = assess(config, &set, &weak, 50, 3).unwrap();
    assert!(
        matches!(w.verdict(), Verdict::Misses { .. }),
        "{:?}",
        w.verdict()
    );
    // A sweep of the nominal point alone has the nominal curve as its envelope (the sweep's
    // plants are the re-evaluated models, independent of the nominal path above).
    let centre = vec![set.nominal()];
    let s = sweep(
        config,
        &set,
        &d.controller,
        &centre,
        Points::MonteCarlo { seed: 0 },
        &a.grid,
        &sites,
    )
    .unwrap();
    for (e, n) in s.envelope.iter().zip(&worst) {
        assert!((e - n).abs() <= 1e-9 * n, "{e} vs {n}");
    }
}

#[test]
fn eigenvalues_converge_on_closed_loops_with_rigid_modes() {
    // stable.toml's single point-spring umbilical leaves three rotations rigid; nalgebra's
    // Schur at machine precision used to stall on some of these closed loops.
    let config = common::config_of(&spec_path("stable.toml"));
    let m = nominal(&config);
    for kappa in [0.0, 0.75] {
        for fa in [0.5, 1.0, 8.0] {
            for fp in [0.002, 0.008] {
                for leak in [1e-4, 5e-3, 5e-2] {
                    let g = Gains {
                        position_hz: fp,
                        acceleration_hz: fa,
                        leak_hz: leak,
                        cancellation: kappa,
                    };
                    let a =
                        ClosedLoop::new(&m, &Controller::design(&m, &g, Loops::BOTH).unwrap()).a;
                    let eig = eigenvalues(&a).unwrap_or_else(|e| panic!("{g:?}: {e}"));
                    assert_eq!(eig.len(), 24);
                    let ac = a.map(|x| Complex::new(x, 0.0));
                    for l in eig {
                        let s = &ac - DMatrix::<Complex<f64>>::identity(24, 24) * l;
                        let smin = s.singular_values().min();
                        assert!(smin <= 1e-6 * a.amax(), "{g:?}: {l} leaves {smin:e}");
                    }
                }
            }
        }
    }
}

/// The closed loop's state matrix with channel `i`'s actuator gain scaled by `g` and its
/// command delayed through a (2,2) Pade approximant of `e^(-s tau)` (`tau = 0`: no delay).
fn closed_with_channel(m: &Matrices, k: &Controller, i: usize, g: f64, tau: f64) -> DMatrix<f64> {
    let (n, nu, ny, nc) = (12, m.b2.ncols(), m.c_sensor.nrows(), k.ac.nrows());
    let nw = if tau > 0.0 { 2 } else { 0 };
    let na = n + nw;
    let (bi, di) = (m.b2.column(i) * g, m.d2_sensor.column(i) * g);
    let mut aa = DMatrix::zeros(na, na);
    let mut ba = DMatrix::zeros(na, nu);
    let mut ca = DMatrix::zeros(ny, na);
    let mut da = m.d2_sensor.clone();
    aa.view_mut((0, 0), (n, n)).copy_from(&m.a);
    ba.view_mut((0, 0), (n, nu)).copy_from(&m.b2);
    ca.view_mut((0, 0), (ny, n)).copy_from(&m.c_sensor);
    if tau > 0.0 {
        // D(s) = 1 + Cw (sI - Aw)^-1 Bw: Aw = [[0, 1], [-12/tau^2, -6/tau]], Cw = [0, -12/tau].
        let (aw, cw) = (
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -12.0 / (tau * tau), -6.0 / tau]),
            DMatrix::from_row_slice(1, 2, &[0.0, -12.0 / tau]),
        );
        aa.view_mut((n, n), (2, 2)).copy_from(&aw);
        aa.view_mut((0, n), (n, 2)).copy_from(&(&bi * &cw));
        ca.view_mut((0, n), (ny, 2)).copy_from(&(&di * &cw));
        ba[(n + 1, i)] = 1.0;
    }
    ba.view_mut((0, i), (n, 1)).copy_from(&bi);
    da.column_mut(i).copy_from(&di);
    let mut a = DMatrix::zeros(na + nc, na + nc);
    let dc_ca = &k.dc * &ca;
    a.view_mut((0, 0), (na, na))
        .copy_from(&(&aa + &ba * &dc_ca));
    a.view_mut((0, na), (na, nc)).copy_from(&(&ba * &k.cc));
    a.view_mut((na, 0), (nc, na))
        .copy_from(&(&k.bc * (&ca + &da * &dc_ca)));
    a.view_mut((na, na), (nc, nc))
        .copy_from(&(&k.ac + &k.bc * &da * &k.cc));
    a
}

#[test]
#[ignore = "slow tier (assessments over every vertex of the set): cargo test --workspace -- --ignored"]
fn classical_margins_match_the_closed_loop_at_their_limits() {
    use glimit::analysis::robust::margins::margins;
    let (_, config, d) = reference_design();
    let m = nominal(config);
    let stable = |a: DMatrix<f64>| spectral_abscissa(&eigenvalues(&a).unwrap()) < 0.0;
    // The designed loop: delay margins, checked with the delay inserted (Pade 2,2).
    for mg in margins(&m, &d.controller) {
        assert!(mg.phase().unwrap().phase_margin_deg > 30.0, "{mg:?}");
        // alpha <= 2 when the loop gain vanishes at high frequency (|S - T| -> 1 there).
        assert!(mg.disk.alpha > 0.5 && mg.disk.alpha <= 2.0, "{mg:?}");
        let i = mg.channel;
        let delay = mg.delay().unwrap().delay_margin_s;
        assert!(
            stable(closed_with_channel(&m, &d.controller, i, 1.0, 0.95 * delay)),
            "{mg:?}"
        );
        assert!(
            !stable(closed_with_channel(&m, &d.controller, i, 1.0, 1.05 * delay)),
            "{mg:?}"
        );
    }
    // The hand-tuned loop has phase crossovers: its gain margins, checked by scaling the
    // channel's force constant just inside and just outside.
    let hand = Controller::design(&m, &hand_tuned(), Loops::BOTH).unwrap();
    let mut checked = 0;
    for mg in margins(&m, &hand) {
        if let Some(up) = mg.gain_up() {
            let g = up.gain_margin;
            assert!(
                stable(closed_with_channel(&m, &hand, mg.channel, 0.98 * g, 0.0)),
                "{mg:?}"
            );
            assert!(
                !stable(closed_with_channel(&m, &hand, mg.channel, 1.02 * g, 0.0)),
                "{mg:?}"
            );
            checked += 1;
        }
    }
    assert!(
        checked > 0,
        "no channel of the hand-tuned loop has an upper gain margin"
    );
}

#[test]
fn a_leading_crossover_of_a_stable_loop_has_a_negative_phase_margin_and_a_delay_margin_elsewhere() {
    // The hand-tuned gains (f_a = 1 Hz, a 0.1 mHz leak): every channel's |l| crosses 1 below
    // 0.03 Hz where its phase leads, and that crossover's margin is the smallest in
    // magnitude, so the phase margin is negative although the closed loop is stable. The
    // delay margin is decided at another crossover, the acceleration loop's near 1 Hz, and
    // holds there: 0.95 of it stable, 1.05 unstable (the delay inserted as a Pade 2,2).
    use glimit::analysis::robust::margins::margins;
    let config = common::config_of(&spec_path("glimit.toml"));
    let m = nominal(&config);
    let hand = Controller::design(&m, &hand_tuned(), Loops::BOTH).unwrap();
    let stable = |a: DMatrix<f64>| spectral_abscissa(&eigenvalues(&a).unwrap()) < 0.0;
    assert!(stable(closed_with_channel(&m, &hand, 0, 1.0, 0.0)));
    let mut leading = 0;
    for mg in margins(&m, &hand) {
        let (pm, delay) = (mg.phase().unwrap(), mg.delay().unwrap());
        if pm.phase_margin_deg >= 0.0 {
            continue;
        }
        leading += 1;
        assert!(pm.hz < 0.03 && delay.hz > 0.5, "{mg:?}");
        let tau = delay.delay_margin_s;
        assert!(
            stable(closed_with_channel(&m, &hand, mg.channel, 1.0, 0.95 * tau)),
            "{mg:?}"
        );
        assert!(
            !stable(closed_with_channel(&m, &hand, mg.channel, 1.0, 1.05 * tau)),
            "{mg:?}"
        );
    }
    assert!(
        leading >= 4,
        "{leading} channels with a negative phase margin"
    );
}

#[test]
#[ignore = "slow tier (assessments over every vertex of the set): cargo test --workspace -- --ignored"]
fn a_small_set_meets_the_goal_robustly() {
    // The verdict in its positive direction: a tenth of the default set (the default travel
    // limit); the verdict is then checked against the curves it comes from and against one
    // more exact draw evaluated here. (With half a metre of travel as well, the design drives
    // the centring corner to the bottom of its box, 0.1 mHz, where mu over the set exceeds 1
    // although every vertex is stable: the design reports that shortfall, and this test
    // wants the side where everything holds.)
    let config = common::config_of(&spec_path("glimit.toml"));
    let ranges = Ranges::default().scaled(0.1);
    let d = design(&config, &ranges, &Constraints::new(&ranges)).unwrap();
    let set = UncertaintySet::new(ranges, config.umbilical_count(), config.module_count());
    let a = assess(&config, &set, &d.gains, 300, 11).unwrap();
    let Verdict::MeetsRobustly { margin_db } = a.verdict() else {
        panic!("{:?} with {:?}", a.verdict(), d.gains);
    };
    let envelope = a.envelope();
    for (f, e) in a.grid.iter().zip(&envelope) {
        if (0.01..=10.0).contains(f) {
            assert!(db(*e) <= db(goal(*f)) - margin_db + 1e-9, "{f} Hz");
        }
    }
    let extra = monte_carlo(&set, 1, 12345);
    let plant = set.plant(&config, &extra[0]).unwrap();
    let cl = ClosedLoop::new(&plant, &d.controller);
    let t = glimit::analysis::freq::SiteResponse::new(&cl, &sites(&config)).worst(&a.grid);
    let worst_excess = a
        .grid
        .iter()
        .zip(&t)
        .filter(|(f, _)| (0.01..=10.0).contains(*f))
        .map(|(f, t)| db(*t) - db(goal(*f)))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        worst_excess < 0.0,
        "a draw outside the envelope misses by {worst_excess} dB"
    );
}

/// The reference spec, its nominal plant and the controller glimit designs for it (its gains
/// as `glimit design specs/glimit.toml` prints them: their loop's QR iteration converges at
/// machine precision, where that of `Gains::default()` stalls and falls back by itself).
fn designed_loop() -> (Config, Matrices, Controller) {
    let config = common::config_of(&spec_path("glimit.toml"));
    let nominal = Matrices::from_reference(&Reference::new(config.clone()).unwrap());
    let gains = Gains {
        position_hz: 0.0054,
        acceleration_hz: 34.0,
        leak_hz: 0.00349,
        cancellation: 0.709,
    };
    let k = Controller::design(&nominal, &gains, Loops::BOTH).unwrap();
    (config, nominal, k)
}

#[test]
fn the_schur_response_keeps_its_digits_at_the_lowest_frequencies() {
    // The transmissibility of closed loops of the set from 1 mHz to 0.1 Hz, against a dense
    // LU solve of the unbalanced `j w I - A` (numpy's method, within 1e-12 of a 40-digit
    // solve on these loops: BENCHMARKS.md). The Schur form alone is off by up to 1e-8 at
    // 1 mHz (its backward error eps |A| against the slow poles); the refinement below
    // `REFINE_BELOW` of the fastest pole brings it to the reference's own level.
    use glimit::analysis::freq::{SiteResponse, log_grid, max_sv3, site_map};
    let (config, _, k) = designed_loop();
    let ranges = Ranges::default();
    let set = UncertaintySet::new(ranges, config.umbilical_count(), config.module_count());
    let site_list = sites(&config);
    let map = site_map(&site_list).map(|x| Complex::new(x, 0.0));
    let grid = log_grid(1e-3, 1e-1, 10);
    let z = |m: &DMatrix<f64>| m.map(|x| Complex::new(x, 0.0));
    let mut worst: f64 = 0.0;
    for p in monte_carlo(&set, 40, 3) {
        let cl = ClosedLoop::new(&set.plant(&config, &p).unwrap(), &k);
        let ours = SiteResponse::new(&cl, &site_list);
        assert!(ours.is_schur());
        let n = cl.a.nrows();
        for f in &grid {
            let jw = Complex::new(0.0, std::f64::consts::TAU * f);
            let m = DMatrix::<Complex<f64>>::identity(n, n) * jw - z(&cl.a);
            // With one step of iterative refinement of its own (without it, nalgebra's LU
            // is off by up to 6e-11 here).
            let (lu, b) = (m.clone().lu(), z(&cl.b.columns(0, 3).into_owned()));
            let x = lu.solve(&b).unwrap();
            let x = &x + lu.solve(&(&b - &m * &x)).unwrap();
            let g = &map * (z(&cl.c_accel) * x + z(&cl.d_accel.columns(0, 3).into_owned()));
            let at = ours.at(*f).unwrap();
            for (s, v) in at.iter().enumerate() {
                let dense = max_sv3(&g.fixed_view::<3, 3>(3 * s, 0).into_owned());
                worst = worst.max((v - dense).abs() / dense);
            }
        }
    }
    // Observed: 6.3e-11, the same with or without the reference's own refinement step;
    // without glimit's refinement 4.4e-9, twenty times the tolerance.
    assert!(worst < 2e-10, "{worst:e}");
}

#[test]
fn a_schur_form_that_is_not_exact_falls_back_to_the_hessenberg_solve_and_is_counted() {
    use glimit::analysis::eigen::RealSchur;
    use glimit::analysis::freq::{SiteResponse, hessenberg_fallbacks};
    let (config, nominal, k) = designed_loop();
    let cl = ClosedLoop::new(&nominal, &k);
    let site_list = sites(&config);
    let mut schur = RealSchur::new(&cl.a).unwrap();
    let exact = SiteResponse::with_schur(&cl, &site_list, Some(&schur));
    assert!(exact.is_schur());
    // The counter is the process's (other tests add to it in parallel): it only grows.
    let before = hessenberg_fallbacks();
    schur.threshold = 1e-10;
    let fallback = SiteResponse::with_schur(&cl, &site_list, Some(&schur));
    assert!(!fallback.is_schur());
    assert!(hessenberg_fallbacks() > before);
    // The same response either way, to the Hessenberg path's accuracy.
    for f in [0.01, 0.1, 1.0, 10.0] {
        let (a, b) = (exact.at(f).unwrap(), fallback.at(f).unwrap());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-9 * x, "{f} Hz: {x} {y}");
        }
    }
}
