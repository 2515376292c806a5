//! The residual-acceleration and sampled-loop sections of `glimit report` (issue 14), checked
//! against computations the report does not share: each verdict in the direction that could
//! make it false (a noisy accelerometer EXCEEDS, a 5 Hz controller is UNSTABLE by the
//! eigenvalues of a loop built here by hand), each number against the library within its
//! printing precision, and the new spec keys' errors located at file:line:col.

use crate::common;

use std::path::{Path, PathBuf};

use common::cli::{glimit, run, text};
use common::design::{designed, reference};

use glimit::analysis::control::Controller;
use glimit::analysis::freq::{refined_grid, resonances};
use glimit::analysis::noise::{BAND_RANGE, NoiseModel, Requirement, Source, residual};
use glimit::analysis::report::{Options, Parts, Report};
use glimit::analysis::robust::travel::MICRO_G;
use glimit::analysis::robust::{Ranges, UncertaintySet};
use glimit::analysis::sampled::{Sampling, compare, slowest_robust_rate};
use glimit::spec::Spec;
use glimit::{Config, Matrices};
use nalgebra::DMatrix;

/// The designed gains written out in `[control]`, so that no design runs (and the test knows
/// the controller), with `extra` lines in the table.
fn control(extra: &str) -> String {
    let g = designed();
    format!(
        "\n[control]\nposition_hz = {}\nacceleration_hz = {}\nleak_hz = {}\ncancellation = {}\n{extra}",
        g.position_hz, g.acceleration_hz, g.leak_hz, g.cancellation
    )
}

fn spec_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"))
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("glimit-noise-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// `glimit report` of the reference spec with `tail` appended; its stdout.
fn report(name: &str, tail: &str) -> String {
    let path = scratch(&format!("{name}.toml"));
    std::fs::write(&path, spec_text() + tail).unwrap();
    let out = scratch(&format!("out-{name}"));
    run(&[
        "report",
        path.to_str().unwrap(),
        "--draws",
        "50",
        "--out",
        out.to_str().unwrap(),
    ])
}

/// The line of `out` that starts with `prefix`.
fn line<'a>(out: &'a str, prefix: &str) -> &'a str {
    out.lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` line in:\n{out}"))
}

/// The number after `before` in `line`, up to the next space, comma, `)` or `;`.
fn number_after(line: &str, before: &str) -> f64 {
    let rest = &line[line
        .find(before)
        .unwrap_or_else(|| panic!("`{before}` not in `{line}`"))
        + before.len()..];
    let end = rest.find([' ', ',', ')', ';']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("`{}` in `{line}`: {e}", &rest[..end]))
}

/// The sampled closed loop built by hand: the plant with a first-order actuator lag
/// `u_a' = w_a (u_cmd - u_a)` discretized by nalgebra's matrix exponential of the augmented
/// matrix (not the library's `zoh`), the controller by Tustin prewarped at `prewarp_hz`,
/// and one sample of delay: state `[x; u_a; x_c; q]`, `q` the command in flight. Its
/// largest eigenvalue modulus, by nalgebra's Schur decomposition.
fn hand_built_modulus(
    m: &Matrices,
    k: &Controller,
    fs: f64,
    actuator_hz: f64,
    prewarp_hz: f64,
) -> f64 {
    let (n, nu, ns, nc) = (m.a.nrows(), m.b2.ncols(), m.c_sensor.nrows(), k.ac.nrows());
    let t = 1.0 / fs;
    let wa = std::f64::consts::TAU * actuator_hz;
    let na = n + nu;
    // [[A_aug, B_aug], [0, 0]] T, A_aug = [[A, B2], [0, -wa I]], B_aug = [0; wa I].
    let mut aug = DMatrix::<f64>::zeros(na + nu, na + nu);
    aug.view_mut((0, 0), (n, n)).copy_from(&m.a);
    aug.view_mut((0, n), (n, nu)).copy_from(&m.b2);
    aug.view_mut((n, n), (nu, nu)).fill_diagonal(-wa);
    aug.view_mut((n, na), (nu, nu)).fill_diagonal(wa);
    let e = (aug * t).exp();
    let phi = e.view((0, 0), (na, na)).into_owned();
    let gamma = e.view((0, na), (na, nu)).into_owned();
    // Sensors of the augmented plant: y = C_s x + D_2s u_a.
    let mut cy = DMatrix::<f64>::zeros(ns, na);
    cy.view_mut((0, 0), (ns, n)).copy_from(&m.c_sensor);
    cy.view_mut((0, n), (ns, nu)).copy_from(&m.d2_sensor);
    // Tustin, s = alpha (z - 1) / (z + 1).
    let wp = std::f64::consts::TAU * prewarp_hz;
    let alpha = wp / (wp * t / 2.0).tan();
    let id = DMatrix::<f64>::identity(nc, nc);
    let inv = (&id * alpha - &k.ac).try_inverse().unwrap();
    let ad = &inv * (&id * alpha + &k.ac);
    let bd = &inv * &k.bc * 2.0;
    let cd = &k.cc * &inv * alpha;
    let dd = &k.dc + &k.cc * &inv * &k.bc;
    let size = na + nc + nu;
    let mut a = DMatrix::<f64>::zeros(size, size);
    a.view_mut((0, 0), (na, na)).copy_from(&phi);
    a.view_mut((0, na + nc), (na, nu)).copy_from(&gamma);
    a.view_mut((na, 0), (nc, na)).copy_from(&(&bd * &cy));
    a.view_mut((na, na), (nc, nc)).copy_from(&ad);
    a.view_mut((na + nc, 0), (nu, na)).copy_from(&(&dd * &cy));
    a.view_mut((na + nc, na), (nu, nc)).copy_from(&cd);
    a.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

fn default_set(config: &Config) -> UncertaintySet {
    UncertaintySet::new(
        Ranges::default(),
        config.umbilical_count(),
        config.module_count(),
    )
}

/// The report (library, typed) of the reference spec with `tail` appended: every part, the
/// residual and the sampled loop with the rate search among them.
fn typed_report(tail: &str) -> Report {
    let spec = Spec::parse("test.toml", &(spec_text() + tail)).unwrap();
    let reference = glimit::Reference::new(spec.resolve_with(&[]).unwrap()).unwrap();
    Report::run(
        &spec,
        &reference,
        Parts::Report,
        Options { draws: 50, seed: 1 },
        &mut |_| {},
    )
    .unwrap()
}

#[test]
#[ignore = "slow tier (full reports with the rate search): cargo test --workspace -- --ignored"]
fn the_verdicts_and_their_numbers_match_independent_computations() {
    // Two reports at once: the defaults, and a 100x noisier accelerometer on a controller
    // sampled at 5 Hz.
    let loud_tail = control("sample_hz = 5\n") + "\n[noise]\naccelerometer_asd = 1.96133e-3\n";
    let (quiet, loud) = std::thread::scope(|s| {
        let q = s.spawn(|| typed_report(&control("")));
        let l = typed_report(&loud_tail);
        (q.join().unwrap(), l)
    });
    let (config, m, k) = reference();
    let g = designed();

    // Residual acceleration: the library's verdict, recomputed here for both noise models.
    let margin = |noise: &NoiseModel| {
        residual(&config, &m, &k, noise, &Requirement::iss(), BAND_RANGE)
            .unwrap()
            .verdict()
            .unwrap()
    };
    let quiet_v = margin(&NoiseModel::default());
    let loud_noise = NoiseModel {
        accelerometer_asd: 1.96133e-3,
        ..NoiseModel::default()
    };
    let loud_v = margin(&loud_noise);
    let verdict_of = |r: &Report| {
        let part = r.residual.as_ref().unwrap();
        (
            part.noise.clone(),
            part.result.as_ref().unwrap().verdict().unwrap(),
        )
    };
    let (qn, q) = verdict_of(&quiet);
    let (ln, l) = verdict_of(&loud);
    // The noise figures the report used: the assumed defaults, and the override.
    assert_eq!(qn, NoiseModel::default());
    assert_eq!(ln, loud_noise);
    assert_eq!(q, quiet_v);
    assert_eq!(l, loud_v);
    // Both sides of the verdict.
    assert!(q.meets && q.margin_db > 0.0, "{q:?}");
    assert!(!l.meets && l.margin_db < 0.0, "{l:?}");
    // Independently of the library's verdict: the worst band is all accelerometer noise, so
    // 100 times its ASD costs 40 dB of margin (to the other sources' share and rounding).
    assert!(
        ((q.margin_db - l.margin_db) - 40.0).abs() < 0.15,
        "{q:?} {l:?}"
    );
    assert_eq!(l.dominant, Source::Accelerometer);
    assert!(l.dominant_share > 0.99, "{l:?}");
    assert!((l.rms / l.limit - 10f64.powf(-l.margin_db / 20.0)).abs() < 1e-12);

    // The sampled loop: stable at 2 kHz and unstable at 5 Hz, by the hand-built loop.
    let stability = |r: &Report| {
        let s = r.sampled.as_ref().unwrap();
        (s.sampling, s.stability.clone().unwrap())
    };
    let (qs, qst) = stability(&quiet);
    let (ls, lst) = stability(&loud);
    assert_eq!((qs.sample_hz, qs.delay_samples), (2000.0, 1));
    assert_eq!((ls.sample_hz, ls.delay_samples), (5.0, 1));
    assert_eq!(
        (qs.actuator_hz, ls.actuator_hz),
        (Some(1000.0), Some(1000.0))
    );
    assert_eq!(qs.prewarp_hz, Some(g.acceleration_hz));
    let fast = hand_built_modulus(&m, &k, 2000.0, 1000.0, g.acceleration_hz);
    // At 5 Hz the prewarping frequency is capped at a quarter of the rate.
    let slow = hand_built_modulus(&m, &k, 5.0, 1000.0, 1.25);
    println!("by hand: largest |z| {fast:.10} at 2 kHz, {slow:.6} at 5 Hz");
    assert!(fast < 1.0 && slow > 1.0, "{fast} {slow}");
    assert!(qst.stable() && !lst.stable());
    assert!((qst.max_modulus - fast).abs() < 1e-8, "{qst:?} vs {fast}");
    assert!(
        (lst.max_modulus / slow - 1.0).abs() < 1e-6,
        "{lst:?} vs {slow}"
    );
    // No comparison for an unstable loop (so no sampled.csv).
    assert!(loud.sampled.as_ref().unwrap().comparison.is_none());

    // The numbers of the stable loop, against the library.
    let sampling = Sampling::for_gains(&g);
    let eig =
        glimit::analysis::eigen::eigenvalues(&glimit::analysis::control::ClosedLoop::new(&m, &k).a)
            .unwrap();
    let grid = refined_grid(1e-3, 0.999 * sampling.nyquist_hz(), 20, &resonances(&eig));
    let c = compare(&config, &m, &k, &sampling, &grid).unwrap();
    let qc = quiet.sampled.as_ref().unwrap().comparison.clone();
    assert_eq!(qc.unwrap().unwrap().worst_below_tenth, c.worst_below_tenth);
    let set = default_set(&config);
    let r = slowest_robust_rate(&config, &set, &k, &sampling, [1.0, 20_000.0]).unwrap();
    for report in [&quiet, &loud] {
        let found = report.sampled.as_ref().unwrap().rate.clone();
        let found = found.unwrap().unwrap();
        assert_eq!(found.stable_hz, r.stable_hz);
        assert_eq!(found.unstable_hz, r.unstable_hz);
        assert_eq!(found.plants, 2049);
    }
    // The search's answer is a rate at which the hand-built nominal loop is stable, and the
    // 5 Hz of the loud spec is far below it.
    assert!(
        hand_built_modulus(
            &m,
            &k,
            r.stable_hz,
            1000.0,
            g.acceleration_hz.min(r.stable_hz / 4.0)
        ) < 1.0
    );
    assert!(r.unstable_hz.unwrap() > 5.0);

    // The binary renders the failing side from these figures: EXCEEDS with the worst site,
    // axis and contributor, UNSTABLE with the capped prewarping, the override unmarked.
    let out = report("loud", &loud_tail);
    let rl = line(&out, "residual acceleration: ");
    assert!(
        rl.starts_with("residual acceleration: EXCEEDS the ISS requirement"),
        "{rl}"
    );
    assert!(
        (number_after(rl, "margin ") - l.margin_db).abs() <= 0.05 + 1e-9,
        "{rl}"
    );
    let site = &config_sites(&config)[l.site];
    let rms = number_after(rl, &format!("{site} {}: ", ["x", "y", "z"][l.axis]));
    assert!((rms / (l.rms / MICRO_G) - 1.0).abs() < 0.005, "{rl}");
    assert!(
        rl.contains("largest contributor there: accelerometer noise"),
        "{rl}"
    );
    let noise = line(&out, "residual acceleration, noise figures");
    assert!(
        noise.contains("accelerometer noise 200.000 micro-g/sqrt(Hz) with a 1/f corner at 0.1 Hz;"),
        "{noise}"
    );
    let sl = line(&out, "sampled loop: ");
    assert!(sl.starts_with("sampled loop: 5 Hz, 1 sample of delay, actuator lag 1000 Hz, Tustin prewarped at 1.25 Hz: UNSTABLE (largest |z| "), "{sl}");
    assert!((number_after(sl, "largest |z| ") / lst.max_modulus - 1.0).abs() < 1e-6);
    assert!(!sl.contains("within"), "{sl}");
    assert!(!scratch("out-loud").join("sampled.csv").exists());
    let rate = number_after(sl, "slowest robust rate ");
    assert!((rate / r.stable_hz - 1.0).abs() < 0.006, "{rate} vs {r:?}");
    std::fs::remove_dir_all(scratch("out-loud")).ok();
}

/// The names of the sites, as the report prints them.
fn config_sites(config: &Config) -> Vec<String> {
    glimit::analysis::freq::sites(config)
        .into_iter()
        .map(|s| s.name)
        .collect()
}

#[test]
#[ignore = "slow tier (full reports with the rate search): cargo test --workspace -- --ignored"]
fn only_the_sampling_keys_leave_the_design_running() {
    // `glimit freq` with a [control] of sampling keys only: the controller is designed, and
    // the sampled line uses the keys.
    let path = scratch("sampling-only.toml");
    std::fs::write(
        &path,
        spec_text() + "\n[control]\nsample_hz = 500\ndelay_samples = 2\nactuator_hz = 300\n",
    )
    .unwrap();
    let out = scratch("out-sampling-only");
    let stdout = run(&[
        "freq",
        path.to_str().unwrap(),
        "--draws",
        "20",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        stdout.contains("controller (designed by glimit, "),
        "{stdout}"
    );
    // The design checks the loop at 500 Hz with its delay and lag (a constraint on every
    // vertex), and the sampled line is prewarped at the designed acceleration bandwidth. At
    // this rate and delay the design misses that constraint at one vertex of the set (largest
    // modulus 1.00016 after its four rounds, the sampled modulus' fragility next to the slow
    // poles that the synthesis issue records), so the test does not assert that it meets it:
    // it asserts that the summary says what report.json says about it.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let f_a = json["controller"]["acceleration_hz"].as_f64().unwrap();
    assert_eq!(json["controller"]["source"], "designed");
    let sampled = json["controller"]["constraints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["constraint"] == "sampled")
        .expect("the sampled constraint is checked")
        .clone();
    assert_eq!(
        sampled["violated"] == true,
        stdout.contains("design misses: sampled loop UNSTABLE"),
        "{sampled}\n{stdout}"
    );
    let s = line(&stdout, "sampled loop: ");
    assert!(
        s.starts_with(&format!(
            "sampled loop: 500 Hz, 2 samples of delay, actuator lag 300 Hz, Tustin prewarped at {} Hz: STABLE",
            f_a.min(125.0)
        )),
        "{s}"
    );
    // freq leaves the rate search and the residual to the report.
    assert!(!s.contains("slowest robust rate"), "{s}");
    assert!(!stdout.contains("residual acceleration"), "{stdout}");
    assert!(stdout.contains("sampled.csv ("), "{stdout}");
    std::fs::remove_dir_all(out).ok();
}

#[test]
fn bad_noise_and_sampling_keys_are_errors_at_their_place() {
    let base = spec_text();
    // The appended table starts after a blank line: its first key is on this line.
    let first = base.lines().count() + 3;
    let cases: [(&str, &str); 9] = [
        (
            "[noise]\naccelerometer_asd = -1e-6\n",
            "21:noise.accelerometer_asd: must not be negative, got -0.000001",
        ),
        (
            "[noise]\nforce_asd = \"loud\"\n",
            "13:noise.force_asd: expected a number, found a string",
        ),
        (
            "[noise]\nbase_psd = [[1.0, 1e-12], [1.0, 1e-12]]\n",
            "28:noise.base_psd[1][0]: the frequency 1 Hz does not exceed the previous point's 1 Hz: the points' frequencies must increase strictly",
        ),
        (
            "[noise]\nrequirement = [[0.0, 1e-6], [1.0, 1e-6]]\n",
            "17:noise.requirement[0][0]: must be a positive number, got 0",
        ),
        (
            "[noise]\nrequirement = [[0.1, 1e-6]]\n",
            "15:noise.requirement: expected at least 2 points [hz, value], found 1",
        ),
        (
            "[noise]\nbase_psd = [[0.1, 1e-12, 3.0], [1.0, 1e-12]]\n",
            "13:noise.base_psd[0]: expected an array of 2 entries, found 3",
        ),
        (
            "[control]\nsample_hz = 0\n",
            "13:control.sample_hz: must be a positive number, got 0",
        ),
        (
            "[control]\ndelay_samples = 65\n",
            "17:control.delay_samples: the delay must be a whole number of samples from 0 to 64, got 65",
        ),
        (
            "[control]\ndelay_samples = 1.5\n",
            "17:control.delay_samples: expected an integer (samples), found a float",
        ),
    ];
    for (i, (table, want)) in cases.iter().enumerate() {
        let path = scratch(&format!("bad-{i}.toml"));
        std::fs::write(&path, format!("{base}\n{table}")).unwrap();
        let shown = path.display().to_string();
        let out = glimit(&["check", &shown]);
        let (stdout, stderr) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{table}: {stdout}");
        let (col, rest) = want.split_once(':').unwrap();
        assert_eq!(
            stderr,
            format!("error: {shown}:{first}:{col}: {rest}\n"),
            "{table}"
        );
    }
    // actuator_hz negative, and the table of the wrong type.
    let path = scratch("bad-actuator.toml");
    std::fs::write(&path, format!("{base}\n[control]\nactuator_hz = -3\n")).unwrap();
    let (_, stderr) = text(&glimit(&["check", path.to_str().unwrap()]));
    assert!(
        stderr.contains(&format!(
            ":{first}:15: control.actuator_hz: must be a positive number, got -3"
        )),
        "{stderr}"
    );
    // A top-level key must come before the first table.
    std::fs::write(&path, format!("noise = 3\n{base}")).unwrap();
    let (_, stderr) = text(&glimit(&["check", path.to_str().unwrap()]));
    assert_eq!(
        stderr,
        format!(
            "error: {}:1:9: noise: expected a table, found an integer\n",
            path.display()
        )
    );
}

#[test]
#[ignore = "slow tier (full reports with the rate search): cargo test --workspace -- --ignored"]
fn extreme_noise_and_sampling_finish_without_non_finite_numbers() {
    // Sampling far too slow and far too fast, the longest delay with a crawling actuator,
    // and noise figures that overflow or vanish: every section finishes and says something
    // finite (`freq` for the sampling, `report` for the residual with the gains given).
    let cases = [
        ("freq", "slowest", control("sample_hz = 1e-6\n")),
        ("freq", "fastest", control("sample_hz = 1e9\n")),
        (
            "freq",
            "longest-delay",
            control("delay_samples = 64\nactuator_hz = 1e-6\n"),
        ),
        (
            "report",
            "overflowing-noise",
            control("") + "\n[noise]\naccelerometer_asd = 1e200\n",
        ),
        (
            "report",
            "silence",
            control("")
                + "\n[noise]\naccelerometer_asd = 0\naccelerometer_corner_hz = 0\naccelerometer_bias = 0\nposition_asd = 0\nforce_asd = 0\n",
        ),
    ];
    let outputs: Vec<(String, String, String)> = std::thread::scope(|s| {
        let handles: Vec<_> = cases
            .iter()
            .map(|(command, name, tail)| {
                s.spawn(move || {
                    let path = scratch(&format!("{name}.toml"));
                    std::fs::write(&path, spec_text() + tail).unwrap();
                    let out = scratch(&format!("out-{name}"));
                    let stdout = run(&[
                        command,
                        path.to_str().unwrap(),
                        "--draws",
                        "20",
                        "--out",
                        out.to_str().unwrap(),
                    ]);
                    (name.to_string(), command.to_string(), stdout)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (name, command, stdout) in &outputs {
        for l in stdout.lines() {
            let bad = l
                .split(|c: char| !c.is_ascii_alphanumeric())
                .any(|w| matches!(w.to_ascii_lowercase().as_str(), "nan" | "inf" | "infinity"));
            assert!(!bad, "{name}: {l}");
        }
        println!("{name}: {}", line(stdout, "sampled loop: "));
        if command == "report" {
            println!("{name}: {}", line(stdout, "residual acceleration: "));
        }
    }
    let by = |n: &str| &outputs.iter().find(|o| o.0 == n).unwrap().2;
    assert!(
        line(by("overflowing-noise"), "residual acceleration: ")
            .contains("not computed: noise: the residual is not finite")
    );
    assert!(
        line(by("silence"), "residual acceleration: ")
            .contains("MEETS the ISS requirement (worst band")
    );
    assert!(line(by("silence"), "residual acceleration: ").contains("margin unbounded"));
    // A rate so fast that the slow poles sit within rounding of the unit circle says so.
    assert!(
        line(by("fastest"), "sampled loop: ").contains("the verdict is not resolved"),
        "{}",
        by("fastest")
    );
    for (_, name, _) in &cases {
        std::fs::remove_dir_all(scratch(&format!("out-{name}"))).ok();
    }
}

/// "robustly stable at every rate searched, down to 1 Hz": a controller slow enough for a
/// 1 Hz loop (position corner and acceleration loop 0.001 Hz). The nominal plant and every vertex of the set,
/// each re-evaluated and closed at 1 Hz (the nominal one also by hand,
/// `hand_built_modulus`), are stable; and the gains ten times faster, whose slowest robust
/// rate is above 1 Hz, leave a plant unstable there, so the same check can fail.
#[test]
#[ignore = "slow tier (two reports and 2 x 2049 plants re-closed at 1 Hz): cargo test --workspace -- --ignored"]
fn a_slow_enough_controller_is_robust_at_every_rate_searched() {
    use glimit::analysis::control::{Gains, Loops};
    use glimit::analysis::robust::sweep::vertices;
    use glimit::analysis::sampled::DiscreteLoop;
    let slow = Gains {
        position_hz: 0.001,
        acceleration_hz: 0.001,
        leak_hz: 0.0005,
        cancellation: 0.0,
    };
    let out = report(
        "slow",
        &format!(
            "\n[control]\nposition_hz = {}\nacceleration_hz = {}\nleak_hz = {}\ncancellation = {}\n",
            slow.position_hz, slow.acceleration_hz, slow.leak_hz, slow.cancellation
        ),
    );
    let s = line(&out, "sampled loop: ");
    assert!(
        s.contains("; robustly stable at every rate searched, down to 1 Hz (over the nominal plant and 2048 vertices)"),
        "{s}"
    );
    // Slower still, the integrator's pole at 1 Hz is within rounding of the unit circle,
    // and the line says so.
    let out = report(
        "slower",
        "\n[control]\nposition_hz = 0.0001\nacceleration_hz = 0.001\nleak_hz = 0.00005\ncancellation = 0.0\n",
    );
    let s = line(&out, "sampled loop: ");
    assert!(
        s.contains("; robustly stable at every rate searched, down to 1 Hz (over the nominal plant and 2048 vertices; largest |z| there 1 - "),
        "{s}"
    );
    assert!(
        s.ends_with("within 1e-9 of the unit circle: not resolved)"),
        "{s}"
    );
    let (config, m, _) = reference();
    let set = default_set(&config);
    let mut points = vertices(&set).unwrap();
    points.push(set.nominal());
    assert_eq!(points.len(), 2049);
    let worst_at_1_hz = |g: &Gains| {
        let k = Controller::design(&m, g, Loops::BOTH).unwrap();
        let sampling = Sampling::for_gains(g).at_rate(1.0);
        let one = |p: &Vec<f64>| {
            let plant = set.plant(&config, p).unwrap();
            DiscreteLoop::of_model(&config, &plant, &k, &sampling)
                .unwrap()
                .stability()
                .unwrap()
                .max_modulus
        };
        // Two threads (the machine's cores), each over half of the points.
        let (a, b) = points.split_at(points.len() / 2);
        let worst = std::thread::scope(|s| {
            let h = s.spawn(|| a.iter().map(one).fold(0.0, f64::max));
            let other = b.iter().map(one).fold(0.0, f64::max);
            h.join().unwrap().max(other)
        });
        let by_hand =
            hand_built_modulus(&m, &k, 1.0, 1000.0, sampling.prewarp_hz.expect("prewarped"));
        (worst, by_hand)
    };
    let (slow_worst, slow_nominal) = worst_at_1_hz(&slow);
    assert!(slow_worst < 1.0, "slow gains at 1 Hz: {slow_worst}");
    assert!(
        slow_nominal < 1.0,
        "slow gains at 1 Hz, nominal, by hand: {slow_nominal}"
    );
    let faster = Gains {
        position_hz: 0.01,
        acceleration_hz: 0.01,
        leak_hz: 0.005,
        cancellation: 0.0,
    };
    let (faster_worst, _) = worst_at_1_hz(&faster);
    assert!(
        faster_worst > 1.0 + 1e-9,
        "faster gains at 1 Hz: {faster_worst}"
    );
    println!(
        "largest |z| at 1 Hz over 2049 plants: {slow_worst} (slow; nominal by hand {slow_nominal}), {faster_worst} (10x)"
    );
    for name in ["out-slow", "out-slower"] {
        std::fs::remove_dir_all(scratch(name)).ok();
    }
}
