//! Residual acceleration on the reference spec, checked against computations it does not
//! share: the noise loop's state matrix and base path against `control.rs` and `freq.rs`,
//! its sensor- and force-noise paths against the loop closed in the frequency domain
//! (`u = (I - K P)^-1 K n`), and the accelerometer noise inside the acceleration loop's
//! bandwidth against what the loop must do there (cancel the acceleration it reads).

use crate::common;

use common::design::{designed, reference};

use std::time::Instant;

use glimit::analysis::control::{ClosedLoop, Controller, Gains, Loops};
use glimit::analysis::freq::{SiteResponse, max_sv3, site_map, sites};
use glimit::analysis::noise::{
    BAND_RANGE, NoiseError, NoiseLoop, NoiseModel, Plant, Psd, Requirement, Source, residual,
};
use glimit::analysis::robust::travel::MICRO_G;

use nalgebra::{Complex, DMatrix};

fn complex(m: &DMatrix<f64>) -> DMatrix<Complex<f64>> {
    m.map(|x| Complex::new(x, 0.0))
}

/// `C (s I - A)^-1 B + D`.
fn tf(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    s: Complex<f64>,
) -> DMatrix<Complex<f64>> {
    let n = a.nrows();
    let m = DMatrix::<Complex<f64>>::identity(n, n) * s - complex(a);
    complex(c) * m.lu().solve(&complex(b)).unwrap() + complex(d)
}

#[test]
fn the_noise_loop_is_the_closed_loop_of_control_and_freq() {
    let (config, m, k) = reference();
    let site_list = sites(&config);
    let nl = NoiseLoop::new(&Plant::from_matrices(&m), &k, &site_map(&site_list)).unwrap();
    let cl = ClosedLoop::new(&m, &k);
    let rel = (&nl.a - &cl.a).amax() / cl.a.amax();
    assert!(rel < 1e-14, "state matrices differ by {rel:e}");
    let base = SiteResponse::new(&cl, &site_list);
    for hz in [0.003, 0.05, 0.9, 12.0] {
        let g = nl.response(hz).unwrap();
        let want = base.at(hz).unwrap();
        for (s, w) in want.iter().enumerate() {
            let got = max_sv3(&g.fixed_view::<3, 3>(3 * s, 0).into_owned());
            assert!(
                (got - w).abs() <= 1e-9 * w,
                "{hz} Hz site {s}: {got} vs {w}"
            );
        }
    }
}

#[test]
fn sensor_and_force_noise_paths_match_the_loop_closed_in_the_frequency_domain() {
    let (config, m, k) = reference();
    let map = site_map(&sites(&config));
    let nl = NoiseLoop::new(&Plant::from_matrices(&m), &k, &map).unwrap();
    let (nu, ns) = (m.b2.ncols(), m.c_sensor.nrows());
    let accel_rows = m.a.rows(6, 6).into_owned();
    let b2_rows = m.b2.rows(6, 6).into_owned();
    for hz in [0.004, 0.2, 3.0, 40.0] {
        let s = Complex::new(0.0, std::f64::consts::TAU * hz);
        // Plant: u -> y_s and u -> inertial acceleration; controller: y -> u.
        let p_yu = tf(&m.a, &m.b2, &m.c_sensor, &m.d2_sensor, s);
        let p_au = tf(&m.a, &m.b2, &accel_rows, &b2_rows, s);
        let kk = tf(&k.ac, &k.bc, &k.cc, &k.dc, s);
        // u = K (P_yu u + n) + n_u  =>  u = (I - K P_yu)^-1 (K n + n_u).
        let loop_inv = (DMatrix::<Complex<f64>>::identity(nu, nu) - &kk * &p_yu)
            .try_inverse()
            .unwrap();
        let to_sites = complex(&map) * &p_au * &loop_inv;
        let sensor = &to_sites * &kk; // per sensor noise channel
        let force = to_sites; // per force noise channel
        let g = nl.response(hz).unwrap();
        let got_sensor = g.columns(3, ns).into_owned();
        let got_force = g.columns(3 + ns, nu).into_owned();
        for (got, want, what) in [
            (got_sensor, sensor, "sensor noise"),
            (got_force, force, "force noise"),
        ] {
            let err = (&got - &want).iter().map(|z| z.norm()).fold(0.0, f64::max);
            let size = want.iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(err <= 1e-8 * size, "{hz} Hz, {what}: {err:e} of {size:e}");
        }
    }
}

#[test]
fn inside_the_acceleration_loop_the_platform_follows_the_accelerometer_noise() {
    // Where the acceleration loop's gain c / w is large (here 8 Hz / 0.3 Hz = 27) the loop
    // drives the acceleration it reads, a + pinv(T_X^A) n, to zero: the platform's
    // acceleration at the centre of mass is -[I, -r_c~] pinv(T_X^A) n, whose PSD per axis
    // is a0^2 (1 + f_c / f) times the squared row norms of that map.
    let (config, m, k) = reference();
    let site_list = sites(&config);
    let map = site_map(&site_list);
    let nl = NoiseLoop::new(&Plant::from_matrices(&m), &k, &map).unwrap();
    let noise = NoiseModel::default();
    let pa = m.accel_sensor.clone().pseudo_inverse(1e-12).unwrap();
    let at_cm = map.rows(0, 3) * &pa;
    for hz in [0.3, 0.5] {
        let psd = nl.psd(hz, &noise).unwrap();
        for axis in 0..3 {
            let want = at_cm.row(axis).norm_squared() * noise.accelerometer_psd(hz);
            let got = psd[(axis, Source::Accelerometer.index())];
            // First order in 1 / |L|: within 15 % of the ideal cancellation.
            assert!(
                (got / want - 1.0).abs() < 0.15,
                "{hz} Hz axis {axis}: {got:e} vs {want:e}"
            );
        }
    }
}

#[test]
fn residual_acceleration_of_the_reference_design() {
    let (config, m, k) = reference();
    let noise = NoiseModel::default();
    let start = Instant::now();
    let r = residual(&config, &m, &k, &noise, &Requirement::iss(), BAND_RANGE).unwrap();
    let elapsed = start.elapsed();
    let v = r.verdict().unwrap();
    for line in noise.describe() {
        println!("noise: {line}");
    }
    println!(
        "residual acceleration: {} the ISS requirement; worst band {:.4} Hz at {} axis {}: {:.4} micro-g RMS against {:.4} micro-g, margin {:.2} dB, dominated by {} ({:.0} % of the mean square); bias travel {:.3} mm; {} bands, {} frequencies, {:.3} s",
        if v.meets { "meets" } else { "exceeds" },
        v.band.centre_hz,
        r.sites[v.site].site.name,
        ["x", "y", "z"][v.axis],
        v.rms / MICRO_G,
        v.limit / MICRO_G,
        v.margin_db,
        v.dominant.name(),
        100.0 * v.dominant_share,
        r.bias_travel * 1e3,
        r.bands.len(),
        r.grid.len(),
        elapsed.as_secs_f64()
    );
    for src in Source::ALL {
        let worst = r
            .sites
            .iter()
            .flat_map(|s| (0..3).flat_map(move |a| s.band_rms[src.index()][a].clone()))
            .fold(0.0, f64::max);
        println!(
            "  largest band RMS from {}: {:.4e} micro-g",
            src.name(),
            worst / MICRO_G
        );
    }
    assert_eq!(r.bands.len(), 41);
    assert!(v.margin_db.is_finite());
    // The verdict is the minimum over every band, site and axis.
    for s in &r.sites {
        for axis in 0..3 {
            for (rms, limit) in s.total_band_rms(axis).iter().zip(&r.limits) {
                let margin = 20.0 * (limit.unwrap() / rms).log10();
                assert!(margin >= v.margin_db - 1e-12);
            }
        }
    }
    // Without a base environment, the base contributes nothing; with one it does, and the
    // total grows.
    assert!(r.sites.iter().all(|s| {
        s.band_rms[Source::Base.index()][0]
            .iter()
            .all(|x| *x == 0.0)
    }));
    let loud = NoiseModel {
        base: Some(
            Psd::new(vec![
                (0.01, (100.0 * MICRO_G).powi(2)),
                (100.0, (100.0 * MICRO_G).powi(2)),
            ])
            .unwrap(),
        ),
        ..noise
    };
    let r2 = residual(&config, &m, &k, &loud, &Requirement::iss(), BAND_RANGE).unwrap();
    let v2 = r2.verdict().unwrap();
    println!(
        "with a flat 100 micro-g/sqrt(Hz) base environment: margin {:.2} dB at {:.4} Hz, dominated by {}",
        v2.margin_db,
        v2.band.centre_hz,
        v2.dominant.name()
    );
    assert!(v2.margin_db < v.margin_db);
}

#[test]
fn an_unstable_loop_and_bad_noise_are_errors() {
    let (config, m, _) = reference();
    let bad = Gains {
        acceleration_hz: -2.0,
        ..designed()
    };
    let k = Controller::design(&m, &bad, Loops::BOTH).unwrap();
    let e = residual(
        &config,
        &m,
        &k,
        &NoiseModel::default(),
        &Requirement::iss(),
        BAND_RANGE,
    )
    .unwrap_err();
    assert!(
        matches!(e, NoiseError::NotStable(s) if s.is_unstable()),
        "{e}"
    );
    let (_, _, k) = reference();
    let noise = NoiseModel {
        accelerometer_asd: f64::NAN,
        ..NoiseModel::default()
    };
    let e = residual(&config, &m, &k, &noise, &Requirement::iss(), BAND_RANGE).unwrap_err();
    assert!(e.to_string().contains("`accelerometer_asd`"), "{e}");
    let e = residual(
        &config,
        &m,
        &k,
        &NoiseModel::default(),
        &Requirement::iss(),
        [1.01, 1.2],
    )
    .unwrap_err();
    assert!(matches!(e, NoiseError::Bands { .. }), "{e}");
}

/// The ISS curve by hand: 1.6 micro-g to 0.1 Hz, then 16 f micro-g.
fn iss_by_hand(hz: f64) -> f64 {
    MICRO_G * if hz <= 0.1 { 1.6 } else { 16.0 * hz }
}

#[test]
fn the_verdict_flips_where_an_independent_band_rms_crosses_the_requirement() {
    // Base acceleration alone, flat S0: the band mean square at site r, axis i, is
    // S0 integral |([I, -r~] G(j w))_i,0..3|^2 df, G the closed loop of `control.rs` from
    // R0'' (`freq::response`), integrated here on 400 points per band in log f (no noise
    // loop, no site map, no power-law integration).
    let (config, m, k) = reference();
    let cl = ClosedLoop::new(&m, &k);
    let s0 = 1e-12;
    let maps: Vec<DMatrix<f64>> = sites(&config)
        .iter()
        .map(|s| {
            let mut p = DMatrix::zeros(3, 6);
            p.view_mut((0, 0), (3, 3)).fill_with_identity();
            p.view_mut((0, 3), (3, 3))
                .copy_from(&(-glimit::skew::skew(&s.r)));
            p
        })
        .collect();
    let mut worst = f64::INFINITY;
    for n in -20..=20 {
        let centre = 10f64.powf(n as f64 / 10.0);
        let (lo, hi) = (centre * 10f64.powf(-0.05), centre * 10f64.powf(0.05));
        let steps = 400;
        let mut ms = vec![[0.0; 3]; maps.len()];
        for j in 0..=steps {
            let f = lo * (hi / lo).powf(j as f64 / steps as f64);
            let w = if j == 0 || j == steps { 0.5 } else { 1.0 };
            let g = glimit::analysis::freq::response(&cl, f).unwrap();
            for (s, map) in maps.iter().enumerate() {
                let t = complex(map) * g.columns(0, 3);
                for (axis, acc) in ms[s].iter_mut().enumerate() {
                    let row: f64 = t.row(axis).iter().map(|z| z.norm_sqr()).sum();
                    // d f = f d ln f.
                    *acc += w * row * s0 * f * (hi / lo).ln() / steps as f64;
                }
            }
        }
        for site in &ms {
            for acc in site {
                worst = worst.min(20.0 * (iss_by_hand(centre) / acc.sqrt()).log10());
            }
        }
    }
    let base_only = |scale: f64| NoiseModel {
        accelerometer_asd: 0.0,
        accelerometer_corner_hz: 0.0,
        accelerometer_bias: 0.0,
        position_asd: 0.0,
        force_asd: 0.0,
        base: Some(Psd::new(vec![(0.005, s0 * scale), (200.0, s0 * scale)]).unwrap()),
    };
    let v = residual(
        &config,
        &m,
        &k,
        &base_only(1.0),
        &Requirement::iss(),
        BAND_RANGE,
    )
    .unwrap()
    .verdict()
    .unwrap();
    assert!(
        (v.margin_db - worst).abs() < 0.01,
        "{} dB vs independently {worst} dB",
        v.margin_db
    );
    assert_eq!(v.dominant, Source::Base);
    // 0.5 dB more mean square than the margin allows misses; 0.5 dB less meets.
    for (extra_db, meets) in [(0.5, false), (-0.5, true)] {
        let scale = 10f64.powf((worst + extra_db) / 10.0);
        let v = residual(
            &config,
            &m,
            &k,
            &base_only(scale),
            &Requirement::iss(),
            BAND_RANGE,
        )
        .unwrap()
        .verdict()
        .unwrap();
        assert_eq!(v.meets, meets, "{extra_db} dB over the margin: {v:?}");
        assert!((v.margin_db + extra_db).abs() < 0.01, "{v:?}");
    }
}

#[test]
fn silence_meets_with_an_infinite_margin_and_absurd_band_ranges_are_errors() {
    let (config, m, k) = reference();
    let silent = NoiseModel {
        accelerometer_asd: 0.0,
        accelerometer_corner_hz: 0.0,
        accelerometer_bias: 0.0,
        position_asd: 0.0,
        force_asd: 0.0,
        base: None,
    };
    let r = residual(&config, &m, &k, &silent, &Requirement::iss(), BAND_RANGE).unwrap();
    let v = r.verdict().unwrap();
    assert!(v.meets && v.margin_db == f64::INFINITY, "{v:?}");
    assert_eq!((v.rms, v.dominant_share, r.bias_travel), (0.0, 0.0, 0.0));
    // 600 decades would be 6000 bands and an edge at infinity: an error, before any band
    // is integrated (the error is returned by the band count, not after the work).
    for range in [[1e-300, 1e300], [1.0, f64::MAX]] {
        let e = residual(&config, &m, &k, &silent, &Requirement::iss(), range).unwrap_err();
        assert!(matches!(e, NoiseError::TooManyBands { .. }), "{e}");
    }
    // Bands where the requirement says nothing: no verdict rather than a made-up one.
    let r = residual(
        &config,
        &m,
        &k,
        &NoiseModel::default(),
        &Requirement::iss(),
        [200.0, 1000.0],
    )
    .unwrap();
    assert!(r.limits.iter().all(Option::is_none));
    assert_eq!(r.verdict(), None);
    // A zero limit and a base PSD point at 0 Hz are errors naming the point.
    let e = Requirement::new(vec![(0.01, 0.0), (1.0, 1e-6)]).unwrap_err();
    assert!(e.to_string().contains("`requirement` point 1"), "{e}");
    let e = Psd::new(vec![(0.0, 1e-9), (1.0, 1e-9)]).unwrap_err();
    assert!(e.to_string().contains("`base_psd` point 1"), "{e}");
}
