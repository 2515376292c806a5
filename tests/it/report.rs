//! The typed report (`glimit::analysis::report`): each verdict decided in the library,
//! checked against an independent computation and tried on both sides.

use std::path::Path;
use std::sync::OnceLock;

use glimit::analysis::cases::{Case, Comparison};
use glimit::analysis::control::ClosedLoop;
use glimit::analysis::modes::Mode;
use glimit::analysis::report::{
    CaseOutcome, CaseVerdict, Judgement, Model, Options, Parts, RateSkip, Report,
    ResidualAcceleration, Robustness, Search, Settling, Stage, UNRESOLVED, Warning, warnings,
};
use glimit::analysis::robust::{AssessStage, Verdict};
use glimit::analysis::simulate::Trace;
use glimit::analysis::stability::Stability;
use glimit::spec::Spec;
use glimit::{Matrices, Reference};
use nalgebra::DMatrix;

use crate::common;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn load(text: &str) -> (Spec, Reference) {
    let spec = Spec::parse("test.toml", text).unwrap();
    let config = spec.resolve_with(&[]).unwrap();
    (spec, Reference::new(config).unwrap())
}

fn reference_text() -> String {
    std::fs::read_to_string(root().join("specs/glimit.toml")).unwrap()
}

/// The extreme eigenvalues of the symmetric part of the stiffness matrix K_X (eq. 60),
/// independent of the eigenvalue solver of A_p: a negative one is a direction in which the
/// springs push the platform away from equilibrium (x^T K_X x < 0).
fn smallest_stiffness(m: &Matrices) -> (f64, f64) {
    let k = &m.stiffness_matrix;
    let sym = (k + k.transpose()) * 0.5;
    let eig = sym.symmetric_eigenvalues();
    (eig.min(), eig.amax())
}

#[test]
fn the_open_loop_is_marginal_exactly_where_the_stiffness_has_a_free_direction() {
    for path in common::spec_paths() {
        let (_, reference) = load(&std::fs::read_to_string(&path).unwrap());
        let m = Matrices::from_reference(&reference);
        let eig = glimit::analysis::eigen::eigenvalues(&m.a).unwrap();
        let s = Stability::of(&eig);
        // A free direction: K_X singular (its smallest singular value at rounding).
        let sv = m.stiffness_matrix.singular_values();
        let (min, max) = (sv.min(), sv.max());
        let free = min <= 1e-9 * max;
        assert!(!s.is_unstable(), "{}: {s:?}", path.display());
        assert_eq!(
            matches!(s, Stability::Marginal { .. }),
            free,
            "{}: {s:?}, K_X singular values from {min:e} to {max:e}",
            path.display()
        );
        // The modes list agrees: rigid modes exactly when the verdict is marginal.
        let rigid = m.modes().unwrap().iter().any(Mode::is_rigid);
        assert_eq!(rigid, free, "{}", path.display());
    }
}

#[test]
fn a_negative_stiffness_is_unstable_by_the_same_rule() {
    let text = reference_text().replace(
        "damping = [0.30, 0.25, 0.35]",
        "damping = [0.30, 0.25, 0.35]\nstiffness_scale = -5.0",
    );
    let (spec, reference) = load(&text);
    let m = Matrices::from_reference(&reference);
    assert!(smallest_stiffness(&m).0 < 0.0);
    let eig = glimit::analysis::eigen::eigenvalues(&m.a).unwrap();
    assert!(Stability::of(&eig).is_unstable());
    let w = warnings(&spec, &reference);
    assert!(
        w.iter()
            .any(|w| matches!(w, Warning::UnstableOpenLoop { abscissa } if *abscissa > 0.0)),
        "{w:?}"
    );
    assert!(
        w.iter().any(|w| matches!(
            w,
            Warning::NegativeUmbilical {
                what: "stiffness",
                ..
            }
        )),
        "{w:?}"
    );
    // The reference spec itself has neither warning.
    let (spec, reference) = load(&reference_text());
    assert_eq!(warnings(&spec, &reference), vec![]);
}

#[test]
fn payloads_with_rigid_modes_are_never_called_unstable() {
    // Payloads move the centre of mass off the umbilicals' line; the free rotation about that
    // line stays a double zero, which the solver splits by rounding (either sign).
    for (offset, mass) in [(0.05, 5.0), (-0.12, 40.0), (0.3, 0.5)] {
        let text = reference_text()
            + &format!(
                "\n[[payload]]\nname = \"p\"\nmass = {mass}\ncm = [{offset}, 0.02, 0.1]\ninertia = {{ xx = 0.1, yy = 0.2, zz = 0.15, xy = 0.0, xz = 0.0, yz = 0.0 }}\n"
            );
        let (spec, reference) = load(&text);
        let m = Matrices::from_reference(&reference);
        let eig = glimit::analysis::eigen::eigenvalues(&m.a).unwrap();
        let s = Stability::of(&eig);
        assert!(matches!(s, Stability::Marginal { .. }), "{s:?}");
        assert!(
            !warnings(&spec, &reference)
                .iter()
                .any(|w| matches!(w, Warning::UnstableOpenLoop { .. }))
        );
    }
}

fn trace(values: &[f64], diverged_at: Option<f64>) -> Trace {
    let n = values.len();
    Trace {
        time: (0..n).map(|i| i as f64).collect(),
        sensors: DMatrix::from_fn(n, 2, |i, _| values[i]),
        displacement: DMatrix::from_fn(n, 6, |i, _| values[i]),
        diverged_at,
    }
}

fn comparison(case: Case, linear: Trace, truth: Trace) -> Comparison {
    Comparison {
        case,
        linear,
        truth,
    }
}

#[test]
fn case_verdicts_on_each_side() {
    // Agreeing runs: the worst relative difference, by hand (0.1 against a full scale of 2).
    let c = CaseOutcome::new(comparison(
        Case::BaseSine,
        trace(&[0.0, 1.0, 2.0], None),
        trace(&[0.0, 1.1, 2.0], None),
    ));
    match c.verdict {
        CaseVerdict::Compared { worst_relative } => {
            assert!((worst_relative - 0.05).abs() < 1e-12, "{worst_relative}")
        }
        v => panic!("{v:?}"),
    }
    assert_eq!(c.settling, None, "only case 3 settles");
    // The nonlinear run diverging first, then the linear one.
    let c = CaseOutcome::new(comparison(
        Case::BaseSine,
        trace(&[0.0, 1.0, 2.0], None),
        trace(&[0.0, 1.0, f64::NAN], Some(2.0)),
    ));
    assert_eq!(
        c.verdict,
        CaseVerdict::Diverged {
            at: 2.0,
            model: Model::Nonlinear
        }
    );
    let c = CaseOutcome::new(comparison(
        Case::BaseSine,
        trace(&[0.0, 1.0, 2.0], Some(1.0)),
        trace(&[0.0, 1.0, 2.0], Some(2.0)),
    ));
    assert_eq!(
        c.verdict,
        CaseVerdict::Diverged {
            at: 1.0,
            model: Model::Linear
        }
    );
    // A NaN output with no divergence: never a small difference.
    let c = CaseOutcome::new(comparison(
        Case::BaseSine,
        trace(&[0.0, f64::NAN, 2.0], None),
        trace(&[0.0, 1.0, 2.0], None),
    ));
    assert_eq!(c.verdict, CaseVerdict::NoFiniteDifference);
}

#[test]
fn case_three_settles_or_says_it_does_not() {
    // Decays below 2 % of the initial displacement from t = 3 on.
    let c = CaseOutcome::new(comparison(
        Case::InitialDisplacement,
        trace(&[1.0, 0.5, 0.1, 0.01, 0.0], None),
        trace(&[1.0, 0.5, 0.1, 0.01, 0.0], None),
    ));
    assert_eq!(c.settling, Some(Settling::Settles { seconds: 3.0 }));
    let c = CaseOutcome::new(comparison(
        Case::InitialDisplacement,
        trace(&[1.0, 0.5, 0.1, 0.01, 0.5], None),
        trace(&[1.0, 0.5, 0.1, 0.01, 0.5], None),
    ));
    assert_eq!(c.settling, Some(Settling::DoesNotSettle));
}

#[test]
fn judgements_against_the_goal_on_each_side() {
    // -20 dB is 0.1.
    assert_eq!(Judgement::of(Some(0.099), -20.0), Judgement::Meets);
    assert_eq!(Judgement::of(Some(0.101), -20.0), Judgement::Misses);
    assert_eq!(Judgement::of(Some(f64::INFINITY), -20.0), Judgement::Misses);
    assert_eq!(Judgement::of(Some(f64::NAN), -20.0), Judgement::Misses);
    assert_eq!(Judgement::of(None, -20.0), Judgement::NotAvailable);
}

/// The reference spec with the designed gains given (no design search): a report of the
/// freq parts, few draws; computed once for every test of this module.
fn freq_report() -> &'static Report {
    static REPORT: OnceLock<Report> = OnceLock::new();
    REPORT.get_or_init(|| {
        let (spec, reference) = load(&designed_text());
        let mut stages = Vec::new();
        let r = Report::run(
            &spec,
            &reference,
            Parts::Freq,
            Options { draws: 50, seed: 1 },
            &mut |s| stages.push(s),
        )
        .unwrap();
        assert_eq!(stages, Parts::Freq.stages());
        let robustness = AssessStage::ALL.map(Stage::Robustness);
        assert_eq!(stages[0], Stage::Design);
        assert_eq!(stages[1..6], robustness);
        assert_eq!(stages[6..], [Stage::Sampled]);
        r
    })
}

/// The reference spec with the designed gains in `[control]`.
fn designed_text() -> String {
    let g = common::design::designed();
    reference_text()
        + &format!(
            "\n[control]\nposition_hz = {}\nacceleration_hz = {}\nleak_hz = {}\ncancellation = {}\n",
            g.position_hz, g.acceleration_hz, g.leak_hz, g.cancellation
        )
}

#[test]
fn the_report_decides_from_its_own_assessment_and_says_so_in_json() {
    let r = freq_report();
    let rob = r.robustness.as_ref().unwrap();
    let a = &rob.assessment;
    // The nominal verdict against an independent computation: nalgebra's own Schur form
    // of the closed loop (no balancing, no stability rule) has every eigenvalue decaying.
    assert!(a.nominal_stability.is_stable());
    let cl = ClosedLoop::new(&r.matrices, &a.controller);
    let eig = nalgebra::Schur::new(cl.a.clone()).complex_eigenvalues();
    assert!(eig.iter().all(|l| l.re < 0.0), "{eig:?}");
    // The travel verdicts are the figures against the limit.
    let t = rob.travel.unwrap();
    assert_eq!(t.bias_within, t.bias <= t.limit);
    assert_eq!(t.base_within, t.base <= t.limit);
    // Every table row is judged from its own value against its goal.
    for d in &rob.decades {
        let n = d.nominal.unwrap();
        assert_eq!(
            d.nominal_judgement == Judgement::Meets,
            20.0 * n.log10() <= d.goal_db,
            "{d:?}"
        );
    }
    let json = r.to_json();
    assert_eq!(json["robustness"]["nominal"]["verdict"], "stable");
    assert_eq!(json["controller"]["source"], "spec");
    assert_eq!(json["modes"], serde_json::Value::Null, "freq has no modes");
    assert!(
        json["sampled"]["rate_search"].is_null(),
        "freq searches no rate"
    );
    let verdict = &json["robustness"]["verdict"]["kind"];
    match rob.verdict {
        Verdict::MeetsRobustly { .. } => assert_eq!(verdict, "meets_robustly"),
        Verdict::MeetsNominally { .. } => assert_eq!(verdict, "meets_nominally"),
        Verdict::Misses { .. } => assert_eq!(verdict, "misses"),
        Verdict::MissesConstraint { .. } => assert_eq!(verdict, "misses_constraint"),
    }
}

#[test]
fn a_travel_limit_below_the_travel_exceeds_it() {
    // The same assessment judged against a limit a tenth of its bias travel: the other side
    // of the verdict (the limit changes no number of the assessment, only the judgement).
    let r = freq_report();
    let mut a = r.robustness.as_ref().unwrap().assessment.clone();
    let bias = r.robustness.as_ref().unwrap().travel.unwrap().bias;
    a.set.ranges.travel_limit = bias / 10.0;
    let judged = Robustness::new(a, &r.matrices, &r.controller.constraints);
    let t = judged.travel.unwrap();
    assert!(!t.bias_within && t.bias > t.limit, "{t:?}");
}

#[test]
fn the_rate_search_runs_over_the_set_unless_the_continuous_loop_already_fails() {
    let a = &freq_report().robustness.as_ref().unwrap().assessment;
    let v = a.vertices.as_ref().unwrap();
    assert_eq!(
        v.stable, v.count,
        "the designed gains keep every vertex stable"
    );
    assert!(matches!(Search::for_assessment(a), Search::Over(_)));
    // Three vertices unstable in continuous time: no rate can help, and the skip says so.
    let mut some = a.clone();
    some.vertices.as_mut().unwrap().stable = v.count - 3;
    assert!(matches!(
        Search::for_assessment(&some),
        Search::Skip(RateSkip::UnstableVertices { unstable: 3, count }) if count == v.count
    ));
    // An unstable nominal loop is skipped before the vertices are looked at.
    let mut unstable = a.clone();
    unstable.nominal_stability = Stability::Unstable { abscissa: 0.1 };
    assert!(matches!(
        Search::for_assessment(&unstable),
        Search::Skip(RateSkip::NominalUnstable)
    ));
}

#[test]
fn a_sampled_verdict_within_rounding_of_the_unit_circle_is_not_resolved() {
    let s = freq_report().sampled.as_ref().unwrap();
    let st = *s.stability.as_ref().unwrap();
    assert!(st.stable() && (1.0 - st.max_modulus) > UNRESOLVED, "{st:?}");
    assert_eq!(s.stability_resolved(), Some(true));
    let mut near = s.clone();
    near.stability = Ok(glimit::analysis::sampled::Stability {
        max_modulus: 1.0 - 1e-12,
        ..st
    });
    assert_eq!(near.stability_resolved(), Some(false));
    assert_eq!(s.rate_resolved(), None, "freq searches no rate");
}

#[test]
fn the_residual_bias_travel_is_judged_against_the_limit_on_each_side() {
    let (spec, reference) = load(&designed_text());
    let r = freq_report();
    let a = &r.robustness.as_ref().unwrap().assessment;
    let residual =
        ResidualAcceleration::new(&spec, reference.config(), &r.matrices, &a.controller, 0.01);
    let travel = residual.result.as_ref().unwrap().bias_travel;
    assert!(travel > 0.0 && travel.is_finite(), "{travel}");
    let judged = |limit: f64| ResidualAcceleration {
        travel_limit: limit,
        ..residual.clone()
    };
    assert_eq!(judged(travel * 1.01).bias_within(), Some(true));
    assert_eq!(judged(travel * 0.99).bias_within(), Some(false));
}

#[test]
fn case_one_needs_no_controller_and_runs_only_its_case() {
    let (spec, reference) = load(&reference_text());
    let r = Report::run(
        &spec,
        &reference,
        Parts::Case(Case::DirectForce),
        Options::default(),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(r.controller.source, None);
    assert_eq!(r.cases.len(), 1);
    assert!(r.robustness.is_none() && r.sampled.is_none() && r.residual.is_none());
    assert!(
        matches!(r.cases[0].verdict, CaseVerdict::Compared { worst_relative } if worst_relative < 0.05)
    );
}

#[test]
fn the_worst_point_names_the_site_and_the_base_direction_it_comes_from() {
    // Independently: the dense closed-loop response at the margin's frequency, mapped to
    // every site by a_r = a_o + alpha x r, its largest singular value per site, and the right
    // singular vector of the worst.
    use nalgebra::Complex;
    let report = freq_report();
    let r = report.robustness.as_ref().unwrap();
    let m = r.nominal_margin.as_ref().unwrap();
    let a = &r.assessment;
    let cl = ClosedLoop::new(&report.matrices, &a.controller);
    let g = glimit::analysis::freq::response(&cl, m.hz).unwrap();
    let at_site = |p: &nalgebra::Vector3<f64>| {
        let skew = glimit::skew::skew(p).map(|x| Complex::new(x, 0.0));
        let lin = g.view((0, 0), (3, 3)).into_owned();
        let ang = g.view((3, 0), (3, 3)).into_owned();
        lin - skew * ang
    };
    let (worst, t) = a
        .sites
        .iter()
        .map(|s| (s, at_site(&s.r)))
        .max_by(|x, y| {
            let sx = x.1.singular_values().max();
            let sy = y.1.singular_values().max();
            sx.total_cmp(&sy)
        })
        .unwrap();
    assert_eq!(m.site, worst.name);
    let svd = t.svd(false, true);
    let k = svd.singular_values.imax();
    let v = svd.v_t.unwrap().row(k).map(|z| z.norm());
    for i in 0..3 {
        assert!((m.direction[i] - v[i]).abs() < 1e-6, "{m:?} vs {v}");
    }
    let norm: f64 = m.direction.iter().map(|x| x * x).sum();
    assert!((norm - 1.0).abs() < 1e-9, "{m:?}");
}
