//! The sampled-data loop on the reference spec: stable at the default rate and within
//! 0.5 dB of the continuous transmissibility below a tenth of it, unstable when far too
//! slow, and the slowest robust rate checked at both ends of its bracket by eigenvalues of
//! loops built independently of the search.

use crate::common;

use common::design::{designed, reference};

use std::time::Instant;

use glimit::analysis::control::Controller;
use glimit::analysis::freq::{log_grid, refined_grid, resonances};
use glimit::analysis::robust::sweep::vertices;
use glimit::analysis::robust::{Ranges, UncertaintySet};
use glimit::analysis::sampled::{
    DEFAULT_SAMPLE_HZ, DiscreteLoop, Sampling, compare, slowest_robust_rate,
};
use glimit::{Config, Matrices};

fn max_modulus(config: &Config, m: &Matrices, k: &Controller, s: &Sampling) -> f64 {
    DiscreteLoop::of_model(config, m, k, s)
        .unwrap()
        .stability()
        .unwrap()
        .max_modulus
}

#[test]
fn at_the_default_rate_the_discrete_loop_is_stable_and_matches_the_continuous_one() {
    let (config, m, k) = reference();
    let sampling = Sampling::for_gains(&designed());
    assert_eq!(sampling.sample_hz, DEFAULT_SAMPLE_HZ);
    let start = Instant::now();
    let dl = DiscreteLoop::of_model(&config, &m, &k, &sampling).unwrap();
    let st = dl.stability().unwrap();
    let t_loop = start.elapsed();
    let eig =
        glimit::analysis::eigen::eigenvalues(&glimit::analysis::control::ClosedLoop::new(&m, &k).a)
            .unwrap();
    let grid = refined_grid(
        1e-3,
        0.5 * sampling.sample_hz * 0.999,
        20,
        &resonances(&eig),
    );
    let start = Instant::now();
    let c = compare(&config, &m, &k, &sampling, &grid).unwrap();
    let t_compare = start.elapsed();
    println!(
        "{} Hz, {} sample delay, {:?} Hz actuators, Tustin prewarped at {:?} Hz: {} states, largest eigenvalue modulus {:.8} (equivalent abscissa {:.4e} 1/s); worst |dB difference| below {} Hz: {:.4} dB at {:.3} Hz; loop {:.3} s, {} frequencies {:.3} s",
        sampling.sample_hz,
        sampling.delay_samples,
        sampling.actuator_hz,
        sampling.prewarp_hz,
        dl.system.a.nrows(),
        st.max_modulus,
        st.abscissa,
        0.1 * sampling.sample_hz,
        c.worst_below_tenth.0,
        c.worst_below_tenth.1,
        t_loop.as_secs_f64(),
        c.grid.len(),
        t_compare.as_secs_f64()
    );
    assert!(st.stable(), "{st:?}");
    assert_eq!(dl.system.a.nrows(), 12 + 6 + 12 + 6);
    assert!(c.worst_below_tenth.0 < 0.5, "{:?}", c.worst_below_tenth);
    // Up to Nyquist the two part: near it the discrete response is not the continuous one
    // (the comparison could fail, and the grid does reach there).
    let last = c.grid.len() - 1;
    assert!(c.grid[last] > 0.4 * sampling.sample_hz);
    // The ideal sampled loop (no delay, ideal actuators) is closer still at 100 Hz.
    let ideal = Sampling {
        delay_samples: 0,
        actuator_hz: None,
        ..sampling
    };
    let ci = compare(
        &config,
        &m,
        &k,
        &ideal,
        &log_grid(1e-3, 0.1 * sampling.sample_hz, 20),
    )
    .unwrap();
    println!(
        "ideal sampling (no delay, ideal actuators): {:.4} dB at {:.3} Hz",
        ci.worst_below_tenth.0, ci.worst_below_tenth.1
    );
    assert!(ci.worst_below_tenth.0 <= c.worst_below_tenth.0);
}

#[test]
fn a_far_too_slow_rate_is_unstable() {
    let (config, m, k) = reference();
    let sampling = Sampling::for_gains(&designed());
    for hz in [5.0, 10.0] {
        let modulus = max_modulus(&config, &m, &k, &sampling.at_rate(hz));
        println!("{hz} Hz: largest eigenvalue modulus {modulus:.4}");
        assert!(modulus > 1.0, "{hz} Hz: {modulus}");
    }
}

#[test]
fn the_slowest_robust_rate_is_stable_at_its_bracket_top_and_unstable_at_its_bottom() {
    let (config, m, k) = reference();
    let set = UncertaintySet::new(
        Ranges::default(),
        config.umbilical_count(),
        config.module_count(),
    );
    let sampling = Sampling::for_gains(&designed());
    let start = Instant::now();
    let r = slowest_robust_rate(&config, &set, &k, &sampling, [1.0, sampling.sample_hz]).unwrap();
    let elapsed = start.elapsed();
    let lo = r.unstable_hz.expect("unstable at 1 Hz");
    println!(
        "slowest robust sample rate: {:.2} Hz (stable, largest modulus {:.6} at {}); {:.2} Hz unstable (modulus {:.6} at {}); nominal plant alone {:.2} Hz; {} plants ({:?}), {:?} probes (set, nominal), {:.2} s",
        r.stable_hz,
        r.stable_worst.0,
        r.stable_worst.1,
        lo,
        r.destabilised.as_ref().unwrap().0,
        r.destabilised.as_ref().unwrap().1,
        r.nominal_hz,
        r.plants,
        r.points,
        r.probes,
        elapsed.as_secs_f64()
    );
    assert!(r.stable_hz / lo <= 1.0 + glimit::analysis::sampled::RATE_TOLERANCE + 1e-12);
    // Independently: every vertex and the nominal plant, each model re-evaluated and closed
    // with the site outputs, by eigenvalues.
    let mut points = vertices(&set).unwrap();
    assert_eq!(r.plants, points.len() + 1);
    points.push(set.nominal());
    let worst = |hz: f64| {
        let one = |p: &Vec<f64>| {
            let plant = set.plant(&config, p).unwrap();
            max_modulus(&config, &plant, &k, &sampling.at_rate(hz))
        };
        // Two threads (the machine's cores), each over half of the points.
        let (a, b) = points.split_at(points.len() / 2);
        std::thread::scope(|s| {
            let h = s.spawn(|| a.iter().map(one).fold(0.0, f64::max));
            let other = b.iter().map(one).fold(0.0, f64::max);
            h.join().unwrap().max(other)
        })
    };
    let top = worst(r.stable_hz);
    let bottom = worst(lo);
    assert!(top < 1.0, "{} Hz: {top}", r.stable_hz);
    assert!(bottom >= 1.0, "{lo} Hz: {bottom}");
    // And the nominal plant alone is stable at the top (the search includes it).
    assert!(max_modulus(&config, &m, &k, &sampling.at_rate(r.stable_hz)) < 1.0);
}
