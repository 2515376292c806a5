//! Fuzzing the analysis path with proptest (issue "Hardening", item 7): valid configurations
//! of random geometry (3 to 6 modules at random azimuths and points, 0 to 4 umbilicals of
//! random SPD or zero stiffness and damping, a random body) and `[control]` gains over eight
//! decades, through the modes, the controller design, the closed loop, its eigenvalues, the
//! transmissibility, the worst-site response, the resonances, the classical margins and the
//! travel budget.
//!
//! Every stage either fails with a typed error or returns finite numbers (or the documented
//! infinities and NaNs), never panics, and the whole case finishes (a hang guard, [`TIME_BOUND`]):
//! each case runs on a worker thread, so a hang fails the case instead of the test run.
//!
//! The run is bounded ([`DEFAULT_CASES`] cases by default, so `cargo test` stays under a
//! minute); set `PROPTEST_CASES=2000` for a long run.

use crate::common;

use std::sync::mpsc;
use std::time::{Duration, Instant};

use glimit::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use glimit::analysis::freq::{
    SiteResponse, log_grid, refined_grid, resonances, sites, transmissibility,
};
use glimit::analysis::modes::Mode;
use glimit::analysis::robust::margins::{ChannelMargins, margins};
use glimit::analysis::robust::travel::{Travel, TravelError, travel};
use glimit::{Config, Matrices, Module, Reference};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;

/// A hang guard for one case (every stage together), not a performance bound: a case takes
/// well under a second, and only a case that never finishes should reach this on a loaded
/// machine.
const TIME_BOUND: Duration = Duration::from_secs(120);

/// Cases per run unless `PROPTEST_CASES` says otherwise.
const DEFAULT_CASES: u32 = 128;

/// The frequency grid of the transmissibility: 1e-4 to 1e3 Hz, 7 points per decade.
const GRID: (f64, f64, usize) = (1e-4, 1e3, 7);

/// The case count: `PROPTEST_CASES` if set (as for the other proptest targets), else
/// [`DEFAULT_CASES`].
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

/// `10^x`, `x` uniform in `lo..hi`: log-uniform over the decades.
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..hi).prop_map(|x| 10f64.powf(x))
}

fn vec3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

/// An azimuth: uniform, or a multiple of 30 degrees (aligned modules, where the sensor and
/// actuator maps may lose rank exactly).
fn azimuth() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.0..std::f64::consts::TAU,
        1 => (0..12u32).prop_map(|k| f64::from(k) * std::f64::consts::PI / 6.0),
    ]
}

/// One module: its actuator, accelerometer and position sensor at random points of a cube
/// of half-width 0.4 m (scaled per configuration, see [`case`]).
fn module() -> impl Strategy<Value = Module> {
    (azimuth(), vec3(0.4), vec3(0.4), vec3(0.4)).prop_map(|(az, f, a, p)| Module {
        sin: az.sin(),
        cos: az.cos(),
        actuator: f,
        accelerometer: a,
        position_sensor: p,
    })
}

/// The `[control]` gains: every bandwidth log-uniform over 1e-5..1e3 Hz, the cancellation
/// uniform over 0..2.
fn gains() -> impl Strategy<Value = Gains> {
    (
        log_uniform(-5.0, 3.0),
        log_uniform(-5.0, 3.0),
        log_uniform(-5.0, 3.0),
        0.0..2.0f64,
    )
        .prop_map(
            |(position_hz, acceleration_hz, leak_hz, cancellation)| Gains {
                position_hz,
                acceleration_hz,
                leak_hz,
                cancellation,
            },
        )
}

/// How a configuration's modules are made degenerate (to reach the design's rank checks).
#[derive(Clone, Copy, Debug)]
enum Degenerate {
    /// Not at all.
    No,
    /// Every module at the first one's azimuth.
    SameAzimuth,
    /// Every module's points at the first one's.
    SamePoints,
}

/// The factor on every module point: mostly log-uniform over 0.03..3, sometimes extreme.
fn geometry_scale() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => log_uniform(-1.5, 0.5),
        1 => prop::sample::select(vec![1e-12, 1e-8, 1e-4, 1e2, 1e4]),
    ]
}

/// A configuration and gains. The body, the disturbance point, the umbilicals (0 to 4, SPD
/// stiffness and damping) and the uncertain umbilical come from the shared generator
/// [`common::config`]; its modules are replaced by 3 to 6 new ones (enough actuators to
/// reach the controller design) with their points scaled by [`geometry_scale`] and
/// occasionally made [`Degenerate`], and each umbilical's stiffness and damping are
/// independently zeroed with probability 1/4.
fn case() -> impl Strategy<Value = (Config, Gains)> {
    (
        common::config(),
        prop::collection::vec(module(), 3..=6),
        geometry_scale(),
        prop_oneof![
            8 => Just(Degenerate::No),
            1 => Just(Degenerate::SameAzimuth),
            1 => Just(Degenerate::SamePoints),
        ],
        prop::collection::vec((prop::bool::weighted(0.25), prop::bool::weighted(0.25)), 4),
        gains(),
    )
        .prop_map(|(mut config, modules, scale, degenerate, zeroed, gains)| {
            let first = modules[0];
            config.modules = modules
                .into_iter()
                .map(|m| {
                    let m = match degenerate {
                        Degenerate::No => m,
                        Degenerate::SameAzimuth => Module {
                            sin: first.sin,
                            cos: first.cos,
                            ..m
                        },
                        Degenerate::SamePoints => Module {
                            sin: m.sin,
                            cos: m.cos,
                            ..first
                        },
                    };
                    Module {
                        actuator: m.actuator * scale,
                        accelerometer: m.accelerometer * scale,
                        position_sensor: m.position_sensor * scale,
                        ..m
                    }
                })
                .collect();
            for (u, (k0, c0)) in config.umbilicals.iter_mut().zip(zeroed) {
                if k0 {
                    u.stiffness = Matrix3::zeros();
                }
                if c0 {
                    u.damping = Matrix3::zeros();
                }
            }
            (config, gains)
        })
}

/// How far one case got (each stage after the first needs the one before it to succeed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Reached {
    reference: bool,
    modes: bool,
    design: bool,
    eigenvalues: bool,
    stable: bool,
    margins: bool,
    travel: bool,
}

fn check_modes(modes: &[Mode]) {
    let count: usize = modes.iter().map(Mode::eigenvalue_count).sum();
    assert_eq!(
        count, 12,
        "the modes stand for {count} eigenvalues: {modes:?}"
    );
    for mode in modes {
        match *mode {
            Mode::Oscillatory {
                frequency_hz,
                damping_ratio,
                eigenvalue,
            } => assert!(
                frequency_hz.is_finite()
                    && frequency_hz > 0.0
                    && damping_ratio.is_finite()
                    && damping_ratio.abs() <= 1.0 + 1e-12
                    && eigenvalue.re.is_finite()
                    && eigenvalue.im.is_finite()
                    && eigenvalue.im > 0.0,
                "{mode:?}"
            ),
            Mode::Real { eigenvalue } => {
                assert!(eigenvalue.is_finite() && eigenvalue != 0.0, "{mode:?}")
            }
            Mode::Rigid { multiplicity } => {
                assert!(multiplicity == 1 || multiplicity == 2, "{mode:?}")
            }
        }
    }
}

/// A margin and its frequency: the frequency is NaN exactly when there is no crossover, and
/// then the margin is the documented `none` value; otherwise both are finite, the frequency
/// positive.
fn check_margins(channels: &[ChannelMargins], n: usize) {
    assert!(
        channels.is_empty() || channels.len() == 2 * n,
        "{} channels for {n} modules",
        channels.len()
    );
    for (i, m) in channels.iter().enumerate() {
        assert_eq!(m.channel, i);
        for c in &m.phase_crossovers {
            assert!(c.hz.is_finite() && c.hz > 0.0, "phase crossover: {m:?}");
            assert!(
                c.gain_margin > 0.0 && c.gain_margin.is_finite(),
                "gain margin: {m:?}"
            );
        }
        for c in &m.gain_crossovers {
            assert!(c.hz.is_finite() && c.hz > 0.0, "gain crossover: {m:?}");
            assert!(
                c.phase_margin_deg > -180.0 && c.phase_margin_deg <= 180.0,
                "phase: {m:?}"
            );
            assert!(
                (0.0..1.0 / c.hz).contains(&c.delay_margin_s),
                "delay (at most one period): {m:?}"
            );
        }
        assert!(
            m.gain_up().is_none_or(|c| c.gain_margin > 1.0),
            "gain up: {m:?}"
        );
        assert!(
            m.gain_down().is_none_or(|c| c.gain_margin < 1.0),
            "gain down: {m:?}"
        );
        assert!(m.disk.alpha >= 0.0 && !m.disk.alpha.is_nan(), "disk: {m:?}");
        let (low, high) = m.disk_gains();
        assert!(
            !low.is_nan() && !high.is_nan() && !m.disk_phase_deg().is_nan(),
            "disk gains: {m:?}"
        );
    }
}

fn check_travel(what: &str, t: &Travel) {
    assert!(
        t.peak.is_finite() && t.peak >= 0.0 && t.at.is_finite() && t.at >= 0.0 && t.axis < 3,
        "{what} travel: {t:?}"
    );
}

/// Runs every stage of the analysis on one case, asserting its properties.
fn exercise(config: &Config, gains: &Gains) -> Reached {
    let mut reached = Reached::default();
    let Ok(reference) = Reference::new(config.clone()) else {
        return reached;
    };
    reached.reference = true;
    let m = Matrices::from_reference(&reference);

    if let Ok(modes) = m.modes() {
        reached.modes = true;
        check_modes(&modes);
    }

    let Ok(k) = Controller::design(&m, gains, Loops::BOTH) else {
        return reached;
    };
    reached.design = true;
    let cl = ClosedLoop::new(&m, &k);
    assert_eq!(cl.a.shape(), (24, 24));

    let eig = cl.eigenvalues();
    if let Ok(eig) = &eig {
        reached.eigenvalues = true;
        assert_eq!(eig.len(), 24);
        assert!(
            eig.iter().all(|l| l.re.is_finite() && l.im.is_finite()),
            "non-finite eigenvalue: {eig:?}"
        );
        // The library's one rule (a simple zero or an axis pole within rounding is not
        // stable); a stable verdict still has every eigenvalue decaying.
        reached.stable = glimit::analysis::stability::Stability::of(eig).is_stable();
        assert!(!reached.stable || eig.iter().all(|l| l.re < 0.0), "{eig:?}");
    }

    let grid = log_grid(GRID.0, GRID.1, GRID.2);
    assert_eq!(grid.len(), 50);
    let points = transmissibility(&cl, &grid);
    assert!(points.len() <= grid.len());
    for p in &points {
        assert!(grid.contains(&p.hz), "{} Hz is not on the grid", p.hz);
        let values = [p.axes[0], p.axes[1], p.axes[2], p.max_sv, p.direct_max_sv];
        assert!(
            values.iter().all(|v| v.is_finite() && *v >= 0.0),
            "transmissibility at {} Hz: {p:?}",
            p.hz
        );
    }

    let site = SiteResponse::new(&cl, &sites(config));
    let check_worst = |grid: &[f64]| {
        let worst = site.worst(grid);
        assert_eq!(worst.len(), grid.len());
        for (f, v) in grid.iter().zip(&worst) {
            assert!(
                *v >= 0.0 && (v.is_finite() || *v == f64::INFINITY),
                "worst site at {f} Hz: {v}"
            );
            // +inf exactly where the response is undefined (a pole on the axis).
            assert_eq!(v.is_infinite(), site.at(*f).is_none(), "{f} Hz: {v}");
        }
    };
    check_worst(&grid);

    if let Ok(eig) = &eig {
        let res = resonances(eig);
        for &(f, zeta) in &res {
            assert!(
                f.is_finite() && f > 0.0 && zeta.is_finite() && zeta < 0.7,
                "resonance {f} Hz, zeta {zeta}"
            );
        }
        let refined = refined_grid(GRID.0, GRID.1, GRID.2, &res);
        assert!(refined.len() >= grid.len());
        assert!(
            refined
                .iter()
                .all(|f| f.is_finite() && (GRID.0..=GRID.1).contains(f)),
            "refined grid out of range"
        );
        assert!(
            refined.windows(2).all(|w| w[0] < w[1]),
            "refined grid unsorted"
        );
        check_worst(&refined);
    }

    let channels = margins(&m, &k);
    reached.margins = !channels.is_empty();
    check_margins(&channels, m.module_count());

    match travel(&m, &k) {
        Ok(budget) => {
            reached.travel = true;
            check_travel("bias", &budget.bias);
            check_travel("base", &budget.base);
            // The travel needs a stable closed loop: an unstable one is an error.
            assert!(
                eig.is_err() || reached.stable,
                "travel of an unstable closed loop: {budget:?}"
            );
        }
        Err(TravelError::NotStable(s)) => assert!(
            !s.is_stable() && !s.abscissa().is_nan() && !reached.stable,
            "not stable ({s:?}), stable eigenvalues {}",
            reached.stable
        ),
        Err(_) => {}
    }
    reached
}

/// [`exercise`] on a worker thread, failing if it takes longer than [`TIME_BOUND`] (a hang
/// included) and re-raising its panic otherwise.
fn bounded(config: Config, gains: Gains) -> (Reached, Duration) {
    let (tx, rx) = mpsc::channel();
    let start = Instant::now();
    let worker = {
        let (config, gains) = (config.clone(), gains);
        std::thread::spawn(move || {
            let reached = exercise(&config, &gains);
            tx.send(reached).ok();
        })
    };
    match rx.recv_timeout(TIME_BOUND) {
        Ok(reached) => {
            let elapsed = start.elapsed();
            worker.join().expect("the worker has finished");
            (reached, elapsed)
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => unreachable!("the worker sends before it returns"),
        },
        // The worker is left running (it cannot be stopped); the case fails.
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("the analysis took over {TIME_BOUND:?}: {config:?} {gains:?}")
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(cases())
    })]

    #[test]
    fn analysis_of_random_configs_is_finite_typed_and_bounded((config, gains) in case()) {
        bounded(config, gains);
    }
}

/// The generator reaches every stage: some cases get through the design, the eigenvalues,
/// the margins and the travel, some closed loops are stable and some are not (a fixed seed,
/// so the counts are reproducible).
#[test]
fn cases_reach_every_stage() {
    let mut runner = TestRunner::deterministic();
    let strategy = case();
    let mut counts = [0usize; 7];
    let mut slowest = Duration::ZERO;
    let total = 48;
    for _ in 0..total {
        let (config, gains) = strategy.new_tree(&mut runner).unwrap().current();
        let (r, elapsed) = bounded(config, gains);
        slowest = slowest.max(elapsed);
        let stages = [
            r.reference,
            r.modes,
            r.design,
            r.eigenvalues,
            r.stable,
            r.margins,
            r.travel,
        ];
        for (c, s) in counts.iter_mut().zip(stages) {
            *c += usize::from(s);
        }
    }
    eprintln!(
        "of {total}: reference {}, modes {}, design {}, eigenvalues {}, stable {}, \
         margins {}, travel {}; slowest case {slowest:?}",
        counts[0], counts[1], counts[2], counts[3], counts[4], counts[5], counts[6]
    );
    let [
        reference,
        modes,
        design,
        eigenvalues,
        stable,
        margins,
        travel,
    ] = counts;
    assert!(reference > total / 2 && modes > total / 2, "{counts:?}");
    assert!(design > total / 4 && eigenvalues > total / 4, "{counts:?}");
    assert!(stable > 0 && stable < eigenvalues, "{counts:?}");
    assert!(margins > 0 && travel > 0, "{counts:?}");
}
