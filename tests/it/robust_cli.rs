//! `glimit robust` as a user runs it: the summary's verdicts in both directions, the
//! controller JSON, the infeasible set, and the bad `[robustness]` inputs.

use crate::common;

use std::path::PathBuf;

use common::cli::{glimit, run};
use glimit::analysis::control::ClosedLoop;
use glimit::analysis::eigen::{eigenvalues, spectral_abscissa};
use glimit::analysis::freq::{goal, response};
use glimit::analysis::report::{Judgement, Options, Parts, Report, RobustStability};
use glimit::analysis::robust::Verdict;
use glimit::analysis::robust::assess::GOAL_BAND;
use glimit::spec::{GainSource, Spec};
use glimit::{Config, Reference};
use nalgebra::{Complex, DMatrix};

/// The reference spec with `extra` appended, written to a temporary file.
fn spec_with(name: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"),
    )
    .unwrap();
    let path =
        std::env::temp_dir().join(format!("glimit-robust-{}-{name}.toml", std::process::id()));
    std::fs::write(&path, text + extra).unwrap();
    path
}

/// The robustness part of the report of `text` (the library's typed result), with the
/// configuration it resolves to.
fn robust_report(text: &str, draws: usize) -> (Report, Config) {
    let spec = Spec::parse("test.toml", text).unwrap();
    let config = spec.resolve_with(&[]).unwrap();
    let reference = Reference::new(config.clone()).unwrap();
    let report = Report::run(
        &spec,
        &reference,
        Parts::Robust,
        Options { draws, seed: 1 },
        &mut |_| {},
    )
    .unwrap();
    (report, config)
}

/// Whether the nominal closed loop's worst site meets the goal at every frequency of the
/// goal band on the assessment's grid, by the dense solve (`freq::response`) and a site map
/// built here from the skew matrix (not the Hessenberg path and the site map the
/// assessment's curves use).
fn nominal_meets_independently(report: &Report) -> bool {
    let a = &report.robustness.as_ref().unwrap().assessment;
    let cl = ClosedLoop::new(&report.matrices, &a.controller);
    a.grid
        .iter()
        .filter(|f| (GOAL_BAND[0]..=GOAL_BAND[1]).contains(*f))
        .all(|&f| {
            let g = response(&cl, f).unwrap();
            a.sites.iter().all(|site| {
                let r = glimit::skew::skew(&site.r);
                let map = DMatrix::from_fn(3, 6, |i, j| match j {
                    0..=2 => Complex::new(if i == j { 1.0 } else { 0.0 }, 0.0),
                    _ => Complex::new(-r[(i, j - 3)], 0.0),
                });
                let t = (map * g.columns(0, 3)).singular_values().max();
                20.0 * t.log10() <= 20.0 * goal(f).log10()
            })
        })
}

/// The summary's verdict line for `verdict`, as the binary must render it.
fn verdict_words(verdict: &Verdict) -> &'static str {
    match verdict {
        Verdict::MeetsRobustly { .. } => "verdict: meets the goal robustly",
        Verdict::MeetsNominally { .. } => "verdict: meets the goal nominally, not robustly",
        Verdict::Misses { .. } => "verdict: misses the goal (the nominal closed loop",
        Verdict::MissesConstraint { .. } => "verdict: misses the goal (the controller misses the",
    }
}

#[test]
#[ignore = "slow tier (the design search over the set, in the library and through the binary): cargo test --workspace -- --ignored"]
fn the_reference_spec_is_robust_with_the_default_design() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/glimit.toml"),
    )
    .unwrap();
    let (report, _) = robust_report(&text, 1000);
    assert_eq!(report.controller.source, Some(GainSource::Designed));
    let r = report.robustness.as_ref().unwrap();
    let a = &r.assessment;
    assert_eq!(a.set.len(), 11);
    let v = a.vertices.as_ref().unwrap();
    assert_eq!((v.count, v.stable), (2048, 2048));
    assert_eq!((a.monte_carlo.count, a.monte_carlo.stable), (1000, 1000));
    assert_eq!(r.robust, RobustStability::Robust);
    let mu = a.mu.as_ref().unwrap();
    assert!(
        mu.peak_upper > 0.0 && mu.peak_upper < 1.0,
        "{}",
        mu.peak_upper
    );
    // The travel verdicts follow their numbers (both fields, against the limit).
    let t = r.travel.as_ref().unwrap();
    assert_eq!(t.bias_within, t.bias <= t.limit);
    assert_eq!(t.base_within, t.base <= t.limit);
    // Each decade's judgements agree with their values, recomputed here in dB (not through
    // Judgement::of): no "meets" beside a number that misses.
    assert_eq!(r.decades.len(), 4);
    for row in &r.decades {
        for (value, judgement) in [
            (row.nominal, row.nominal_judgement),
            (row.envelope, row.envelope_judgement),
        ] {
            let v = value.unwrap();
            let meets = v.is_finite() && 20.0 * v.log10() <= 20.0 * goal(row.hz).log10();
            assert_eq!(judgement == Judgement::Meets, meets, "{row:?}");
        }
    }
    // The verdict on the goal: robust stability holds, so it turns on the curves; the
    // nominal side by the independent dense solve.
    // The design meets the goal robustly with at least 1 dB to spare (what the synthesis
    // issue asked of it), under every declared constraint.
    let meets = nominal_meets_independently(&report);
    assert!(meets);
    let Verdict::MeetsRobustly { margin_db } = r.verdict else {
        panic!("{:?}", r.verdict);
    };
    assert!(margin_db >= 1.0, "{margin_db} dB");
    let d = report.controller.design.as_ref().unwrap();
    assert!(d.shortfall().is_empty(), "{:?}", d.shortfall());
    assert!(t.bias_within && t.base_within);
    // The binary renders that verdict and that mu (not another one).
    let out = run(&["robust", "specs/glimit.toml", "--draws", "1000"]);
    assert!(out.contains(verdict_words(&r.verdict)), "{out}");
    assert!(
        out.contains(&format!("peak upper bound {:.4}", mu.peak_upper)),
        "{out}"
    );
}

#[test]
fn full_stiffness_cancellation_is_reported_not_robust_with_its_direction() {
    let control = "\n[control]\nposition_hz = 0.008\nacceleration_hz = 1.0\nleak_hz = 0.0001\ncancellation = 1.0\n";
    let path = spec_with("cancel", control);
    let (report, config) = robust_report(&std::fs::read_to_string(&path).unwrap(), 500);
    assert_eq!(report.controller.source, Some(GainSource::Spec));
    let r = report.robustness.as_ref().unwrap();
    let a = &r.assessment;
    // Not robust, at a point of the set whose exact plant, rebuilt here, is unstable.
    let RobustStability::NotRobust {
        at: Some((point, abscissa)),
    } = &r.robust
    else {
        panic!("{:?}", r.robust);
    };
    assert!(*abscissa > 0.0);
    assert!(a.set.describe(point).contains("umbilical 1 stiffness x0.7"));
    let plant = a.set.plant(&config, point).unwrap();
    let eig = eigenvalues(&ClosedLoop::new(&plant, &a.controller).a).unwrap();
    assert!(spectral_abscissa(&eig) > 0.0);
    // So the verdict is never "robustly": it is "nominally" exactly when the nominal loop
    // meets the goal by the independent dense solve, else "misses".
    let meets = nominal_meets_independently(&report);
    match r.verdict {
        Verdict::MeetsNominally { by_db, .. } => assert!(meets && by_db.is_infinite()),
        Verdict::Misses { .. } => assert!(!meets),
        Verdict::MeetsRobustly { .. } => panic!("robustly, on an unstable set"),
        Verdict::MissesConstraint { .. } => panic!("a [control] controller has no design"),
    }
    // The binary renders that verdict and the destabilising point.
    let out = run(&["robust", path.to_str().unwrap(), "--draws", "500"]);
    assert!(out.contains("controller (from [control]):"), "{out}");
    let line = out
        .lines()
        .find(|l| l.starts_with("robust stability:"))
        .unwrap();
    assert!(
        line.contains("NOT ROBUST: the closed loop is unstable at")
            && line.contains("umbilical 1 stiffness x0.7"),
        "{line}"
    );
    assert!(out.contains(verdict_words(&r.verdict)), "{out}");
    std::fs::remove_file(path).ok();
}

#[test]
#[ignore = "slow tier (the design search over the set through the binary): cargo test --workspace -- --ignored"]
fn the_controller_json_rebuilds_the_loop() {
    let out = run(&["robust", "specs/quad.toml", "--draws", "300", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let shape = |key: &str| {
        let rows = v[key].as_array().unwrap();
        (rows.len(), rows[0].as_array().unwrap().len())
    };
    // quad.toml: N = 4 modules, so 16 sensor inputs and 8 actuator outputs.
    assert_eq!(shape("ac"), (12, 12));
    assert_eq!(shape("bc"), (12, 16));
    assert_eq!(shape("cc"), (8, 12));
    assert_eq!(shape("dc"), (8, 16));
    assert_eq!(v["inputs"].as_array().unwrap().len(), 16);
    assert_eq!(v["outputs"][7], "F_4z");
    assert!(
        v["convention"]
            .as_str()
            .unwrap()
            .contains("u = Cc x_c + Dc y_s")
    );
    // quad.toml: 3 umbilicals, 4 modules: 2^(6 + 4 + 3 + 1) vertices are too many, the Monte
    // Carlo stands in.
    assert!(v["vertices"].is_null());
    assert_eq!(v["monte_carlo"]["count"], 300);
    assert!(v["mu"]["peak_upper"].as_f64().unwrap() < 1.0);
    assert_eq!(v["robustly_stable"], true);
    assert_eq!(v["uncertainty_set"].as_array().unwrap().len(), 14);
    // The constraints the designed controller meets, each as the library's design finds it.
    let spec = Spec::from_path(std::path::Path::new("specs/quad.toml")).unwrap();
    let reference = Reference::new(spec.resolve_with(&[]).unwrap()).unwrap();
    let design = Report::design(&spec, &reference).unwrap();
    let written = v["constraints"].as_array().unwrap();
    assert_eq!(written.len(), design.constraints.len());
    for (w, b) in written.iter().zip(&design.constraints) {
        assert_eq!(w["constraint"], b.constraint.key());
        assert_eq!(w["value"].as_f64(), Some(b.value).filter(|x| x.is_finite()));
        assert_eq!(w["limit"].as_f64(), Some(b.limit));
        assert_eq!(w["violated"], false, "{w}");
        assert_eq!(w["binding"], b.binding());
    }
    for key in [
        "stability",
        "travel",
        "delay_margin",
        "sampled",
        "unmodelled",
        "mu",
    ] {
        assert!(written.iter().any(|w| w["constraint"] == key), "{key}");
    }
}

#[test]
#[ignore = "slow tier (the design search over the set through the binary): cargo test --workspace -- --ignored"]
fn a_set_no_controller_can_meet_gives_the_best_candidate_and_a_verdict_that_misses() {
    // An actuator that may deliver nothing at all: no controller survives a dead module. The
    // design returns its best candidate and says what it misses; the analysis runs (exit 0)
    // and its verdict misses the goal.
    let path = spec_with("dead", "\n[robustness]\nactuator_gain = [0.0, 1.0]\n");
    let out = glimit(&["robust", path.to_str().unwrap(), "--draws", "10"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    let line = |start: &str| text.lines().find(|l| l.starts_with(start)).unwrap_or("");
    assert!(
        line("design misses: ").starts_with("design misses: stability ("),
        "{text}"
    );
    assert!(
        line("design: ").contains("no candidate keeps every plant of the set stable"),
        "{text}"
    );
    assert!(
        line("robust stability: ").starts_with("robust stability: NOT ROBUST"),
        "{text}"
    );
    assert!(
        line("verdict: ").starts_with("verdict: misses the goal"),
        "{text}"
    );
    std::fs::remove_file(path).ok();
}

#[test]
fn bad_robustness_tables_are_located_errors() {
    for (extra, key, message) in [
        (
            "stiffness = [1.3, 0.7]",
            "robustness.stiffness",
            "the range [1.3, 0.7] is inverted",
        ),
        (
            "damping = []",
            "robustness.damping",
            "expected an array of 2 entries, found 0",
        ),
        (
            "actuator_gain = [-0.1, 1.1]",
            "robustness.actuator_gain[0]",
            "must not be negative",
        ),
        (
            "mass = [0.0, 1.1]",
            "robustness.mass[0]",
            "must be a positive number",
        ),
        (
            "travel_limit = 0",
            "robustness.travel_limit",
            "must be a positive number",
        ),
        (
            "cm_offset = -0.01",
            "robustness.cm_offset",
            "must not be negative",
        ),
        (
            "stifness = [0.7, 1.3]",
            "robustness.stifness",
            "unknown key",
        ),
    ] {
        let path = spec_with("bad", &format!("\n[robustness]\n{extra}\n"));
        let out = glimit(&["robust", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{extra}");
        let err = String::from_utf8_lossy(&out.stderr);
        let line = err.lines().next().unwrap_or("");
        // file:line:col: key: message, the line being the table's entry (after the 45 of the
        // reference spec and the blank and header lines).
        assert!(
            line.contains(&format!(":{key}: ")) || line.contains(&format!(": {key}: ")),
            "{extra}: {line}"
        );
        assert!(line.contains(message), "{extra}: {line}");
        assert!(line.contains(".toml:"), "{extra}: {line}");
        std::fs::remove_file(path).ok();
    }
}

#[test]
fn the_travel_verdict_says_exceeds_when_it_does() {
    // The hand-tuned gains: a 1 micro-g bias takes 13.8 mm, past the 10 mm default limit.
    let path = spec_with(
        "travel",
        "\n[control]\nposition_hz = 0.008\nacceleration_hz = 1.0\nleak_hz = 0.0001\ncancellation = 1.0\n",
    );
    let out = run(&["robust", path.to_str().unwrap(), "--draws", "50"]);
    let line = out.lines().find(|l| l.starts_with("travel (")).unwrap();
    assert!(
        line.contains("accelerometer bias 13.8") && line.contains("mm (EXCEEDS the limit"),
        "{line}"
    );
    std::fs::remove_file(path).ok();
}

#[test]
fn the_rate_search_is_skipped_when_vertices_are_unstable_in_continuous_time() {
    // The hand-tuned gains: some vertices of the default set are unstable with no sampling
    // at all, so no sample rate keeps every vertex stable and the report says why it did not
    // search. The counts it prints are the vertex sweep's, and there is at least one.
    use glimit::analysis::control::Gains;
    use glimit::analysis::robust::{Ranges, UncertaintySet, assess};
    let extra = "\n[control]\nposition_hz = 0.008\nacceleration_hz = 1.0\nleak_hz = 0.0001\ncancellation = 1.0\n";
    let path = spec_with("rate-skip", extra);
    let dir = std::env::temp_dir().join(format!("glimit-rate-skip-{}", std::process::id()));
    let out = run(&[
        "report",
        path.to_str().unwrap(),
        "--draws",
        "20",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let line = out
        .lines()
        .find(|l| l.starts_with("sampled loop:"))
        .unwrap_or_else(|| panic!("{out}"));
    let config = common::config_of(&path);
    let set = UncertaintySet::new(
        Ranges::default(),
        config.umbilical_count(),
        config.module_count(),
    );
    let gains = Gains {
        position_hz: 0.008,
        acceleration_hz: 1.0,
        leak_hz: 0.0001,
        cancellation: 1.0,
    };
    let a = assess(&config, &set, &gains, 20, 1).unwrap();
    let v = a.vertices.expect("the default set's vertices are swept");
    assert!(v.stable < v.count, "{} of {} stable", v.stable, v.count);
    assert!(
        line.contains(&format!(
            "slowest robust rate not searched: {} of the {} vertices are unstable in continuous time",
            v.count - v.stable,
            v.count
        )),
        "{line}"
    );
    // No rate is claimed.
    let claimed = line
        .match_indices("slowest robust rate ")
        .any(|(i, m)| line[i + m.len()..].starts_with(|c: char| c.is_ascii_digit()));
    assert!(
        !claimed && !line.contains("robustly stable at every rate"),
        "{line}"
    );
    std::fs::remove_file(path).ok();
    std::fs::remove_dir_all(dir).ok();
}
