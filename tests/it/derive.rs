//! Generated models against the reference evaluator: every contract matrix, every spec in
//! `specs/`, and 200 random draws of the 14 runtime parameters of `glimit-symbolic.toml`.

use crate::common;

use glimit::spec::Spec;
use glimit::{IsolatorModel, Matrices, ModelError, Reference};
use proptest::prelude::*;

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
pub struct GLimit;

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/stable.toml")]
pub struct Stable {}

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/quad.toml")]
pub struct Quad {
    pub k_cool: f64,
    /// Not named by the spec: marked, so that the derive ignores it (an unmarked field the
    /// spec does not name is a compile error, as a misspelt parameter would be).
    #[isolator(skip)]
    pub label: &'static str,
}

use common::symbolic::GLimitSymbolic;

/// 1e-12 relative, the bar: the generated code folds and reorders sums, so it
/// differs from the reference evaluator by a few ulps of the largest entry.
const BOUND: f64 = 1e-12;

fn spec(name: &str) -> Spec {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name);
    Spec::from_path(&path).unwrap()
}

fn reference(name: &str, lookup: &dyn Fn(&str) -> Option<f64>) -> Matrices {
    let config = spec(name)
        .resolve(lookup, "test value")
        .unwrap_or_else(|e| panic!("{e}"));
    Matrices::from_reference(&Reference::new(config).unwrap())
}

/// The worst relative difference of every matrix and factor.
fn compare(generated: &Matrices, reference: &Matrices) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = generated
        .named()
        .into_iter()
        .zip(reference.named())
        .map(|((k, g), (_, r))| (k.to_string(), common::relative(g, r)))
        .collect();
    let (gu, ru) = (&generated.uncertainty, &reference.uncertainty);
    assert_eq!(gu.stiffness.is_some(), ru.stiffness.is_some());
    for ((k, g), (_, r)) in generated
        .named_factors()
        .into_iter()
        .zip(reference.named_factors())
    {
        out.push((
            format!("uncertainty.{k}.left"),
            common::relative(&g.left, &r.left),
        ));
        out.push((
            format!("uncertainty.{k}.right"),
            common::relative(&g.right, &r.right),
        ));
    }
    out
}

fn assert_close(label: &str, generated: &Matrices, reference: &Matrices) {
    let diffs = compare(generated, reference);
    assert_eq!(diffs.len(), 17 + 2 * generated.named_factors().len());
    for (key, rel) in diffs {
        println!("{label}: {key:<28} {rel:.3e}");
        assert!(rel <= BOUND, "{label}: {key}: {rel:e}");
    }
}

#[test]
fn every_spec_matches_the_reference() {
    let none = |_: &str| None;
    assert_close(
        "glimit.toml",
        &Matrices::from_model(&GLimit),
        &reference("glimit.toml", &none),
    );
    assert_close(
        "stable.toml",
        &Matrices::from_model(&Stable {}),
        &reference("stable.toml", &none),
    );
    let quad = Quad {
        k_cool: 1.3,
        label: "test",
    };
    let k = |n: &str| (n == "k_cool").then_some(1.3);
    assert_close(
        "quad.toml",
        &Matrices::from_model(&quad),
        &reference("quad.toml", &k),
    );
    let s = GLimitSymbolic::REFERENCE;
    assert_close(
        "glimit-symbolic.toml",
        &Matrices::from_model(&s),
        &reference("glimit-symbolic.toml", &|n| s.value(n)),
    );
    assert_eq!(quad.label, "test");
}

#[test]
fn the_symbolic_spec_at_its_defaults_is_the_numeric_one() {
    let a = Matrices::from_model(&GLimit);
    let b = Matrices::from_model(&GLimitSymbolic::REFERENCE);
    for (key, rel) in compare(&b, &a) {
        assert!(rel <= BOUND, "{key}: {rel:e}");
    }
}

#[test]
fn numeric_specs_give_constants() {
    const A: glimit::__private::nalgebra::SMatrix<f64, 12, 12> = GLimit::STATE_SPACE.a;
    const MINV_K: glimit::__private::nalgebra::Matrix6<f64> = GLimit::MINV_K;
    assert_eq!(A, GLimit.state_space().a);
    assert_eq!(MINV_K, GLimit.minv_k());
    assert_eq!(Stable::UNCERTAINTY, Stable {}.uncertainty());
}

#[test]
fn the_checked_entry_point_reports_bad_runtime_values() {
    let mut m = GLimitSymbolic::REFERENCE;
    assert_eq!(m.check(), Ok(()));
    assert!(m.try_state_space().is_ok());
    m.mass = -1.0;
    assert_eq!(m.check(), Err(ModelError::NonPositiveMass(-1.0)));
    m.mass = f64::NAN;
    assert_eq!(
        m.check(),
        Err(ModelError::NonFinite {
            what: "the field `mass`"
        })
    );
    m = GLimitSymbolic::REFERENCE;
    m.ixx = -0.5;
    assert_eq!(
        m.try_state_space(),
        Err(ModelError::InertiaNotPositiveDefinite)
    );
    m = GLimitSymbolic::REFERENCE;
    m.k_scale_1 = 1e308;
    m.cm_x = 1e308;
    assert_eq!(m.check(), Err(ModelError::Overflow));
    assert_eq!(
        Quad {
            k_cool: f64::INFINITY,
            label: ""
        }
        .check(),
        Err(ModelError::NonFinite {
            what: "the field `k_cool`"
        })
    );
}

#[test]
fn exporters_and_analysis_run_on_generated_models() {
    let json = glimit::export::json(&GLimit);
    let reference = glimit::export::json_matrices(&reference("glimit.toml", &|_| None));
    let a: serde_json::Value = serde_json::from_str(&json).unwrap();
    let b: serde_json::Value = serde_json::from_str(&reference).unwrap();
    assert_eq!(
        a.as_object().unwrap().keys().collect::<Vec<_>>(),
        b.as_object().unwrap().keys().collect::<Vec<_>>()
    );
    let modes = glimit::analysis::modes::modes(&GLimit.state_space().a).unwrap();
    assert_eq!(modes.len(), 6);
    assert!(glimit::export::matlab(&GLimit, "g-LIMIT").contains("sys = ss("));
}

fn draw() -> impl Strategy<Value = GLimitSymbolic> {
    (
        5.0..60.0f64,
        prop::array::uniform3(0.2..2.0f64),
        prop::array::uniform3(-0.05..0.05f64),
        prop::array::uniform3(-0.15..0.15f64),
        prop::array::uniform4(0.2..5.0f64),
    )
        .prop_map(|(mass, d, p, cm, s)| GLimitSymbolic {
            mass,
            ixx: d[0],
            iyy: d[1],
            izz: d[2],
            ixy: p[0],
            ixz: p[1],
            iyz: p[2],
            cm_x: cm[0],
            cm_y: cm[1],
            cm_z: cm[2],
            k_scale_1: s[0],
            k_scale_2: s[1],
            c_scale_1: s[2],
            c_scale_2: s[3],
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    /// `state_space_to()` over a plant of NaN (so that an entry it skipped would show) is
    /// `state_space()`, to the bit.
    #[test]
    fn state_space_to_is_state_space(m in draw()) {
        let mut ss = m.state_space();
        prop_assert_eq!(bits(&ss), bits(&m.state_space()));
        fill_nan(&mut ss);
        m.state_space_to(&mut ss);
        prop_assert_eq!(bits(&ss), bits(&m.state_space()));
    }

    #[test]
    fn random_parameters_match_the_reference(m in draw()) {
        prop_assert_eq!(m.check(), Ok(()));
        let reference = reference("glimit-symbolic.toml", &|n| m.value(n));
        for (key, rel) in compare(&Matrices::from_model(&m), &reference) {
            prop_assert!(rel <= BOUND, "{}: {:e}", key, rel);
        }
    }
}

/// Cargo rebuilds when a spec changes: the derive emits `include_bytes!` of the spec, so
/// rustc lists it in this test binary's dep-info, which cargo consults for freshness.
#[test]
fn specs_are_tracked_for_rebuilds() {
    let exe = std::env::current_exe().unwrap();
    let dep_info = exe.with_extension("d");
    let text = std::fs::read_to_string(&dep_info)
        .unwrap_or_else(|e| panic!("no dep-info at {}: {e}", dep_info.display()));
    for spec in [
        "glimit.toml",
        "stable.toml",
        "quad.toml",
        "glimit-symbolic.toml",
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("specs")
            .join(spec);
        assert!(
            text.contains(&*path.to_string_lossy()),
            "{} is not tracked",
            path.display()
        );
    }
}

/// Every entry of a plant, as bits (so that 0.0 and -0.0 differ, and NaN equals itself).
fn bits<const NU: usize, const NY: usize>(ss: &glimit::StateSpace<f64, NU, NY>) -> Vec<u64> {
    ss.as_slices()
        .concat()
        .iter()
        .map(|x| x.to_bits())
        .collect()
}

fn fill_nan<const NU: usize, const NY: usize>(ss: &mut glimit::StateSpace<f64, NU, NY>) {
    for m in ss.as_mut_slices() {
        m.fill(f64::NAN);
    }
}

/// `state_space_to()` on every spec's model: over a plant of NaN it writes `state_space()`.
#[test]
fn state_space_to_writes_the_whole_plant_on_every_spec() {
    let quad = Quad {
        k_cool: 0.7,
        label: "",
    };
    let mut q = quad.state_space();
    fill_nan(&mut q);
    quad.state_space_to(&mut q);
    assert_eq!(bits(&q), bits(&quad.state_space()));
    let mut g = GLimit.state_space();
    fill_nan(&mut g);
    GLimit.state_space_to(&mut g);
    assert_eq!(bits(&g), bits(&GLimit::STATE_SPACE));
    let mut s = Stable {}.state_space();
    fill_nan(&mut s);
    Stable {}.state_space_to(&mut s);
    assert_eq!(bits(&s), bits(&Stable {}.state_space()));
    // It is `const`, as the other methods are.
    const AT_COMPILE_TIME: glimit::StateSpace<f64, 6, 12> = {
        let mut ss = GLimitSymbolic::REFERENCE.state_space();
        ss.a.data.0[0][0] = f64::NAN;
        GLimitSymbolic::REFERENCE.state_space_to(&mut ss);
        ss
    };
    assert_eq!(
        bits(&AT_COMPILE_TIME),
        bits(&GLimitSymbolic::REFERENCE.state_space())
    );
}

/// The in-place update gives the same plant as a fresh evaluation, after parameters change.
#[test]
fn update_state_space_matches_state_space() {
    let mut m = GLimitSymbolic::REFERENCE;
    let mut ss = m.state_space();
    m.mass = 31.0;
    m.ixy = -0.03;
    m.cm_z = 0.11;
    m.k_scale_2 = 1.7;
    m.c_scale_1 = 0.6;
    assert_ne!(ss, m.state_space());
    m.update_state_space(&mut ss);
    assert_eq!(ss, m.state_space());
    let mut g = GLimit.state_space();
    GLimit.update_state_space(&mut g);
    assert_eq!(g, GLimit::STATE_SPACE);
}

/// `fma` is fused exactly when the build targets hardware FMA (the facade links `std`), and
/// compile-time evaluation agrees with run-time evaluation to the bit either way (`const`
/// evaluation of `f64::mul_add` rounds once, as the instruction does).
#[test]
fn compile_time_and_run_time_evaluation_agree_fused_or_not() {
    assert_eq!(glimit::fused::FUSED, cfg!(target_feature = "fma"));
    const AT_COMPILE_TIME: glimit::StateSpace<f64, 6, 12> = GLimitSymbolic::REFERENCE.state_space();
    let m = std::hint::black_box(GLimitSymbolic::REFERENCE);
    assert_eq!(m.state_space(), AT_COMPILE_TIME);
    // 0.1 * 10 - 1 is 2^-54 with one rounding and 0 with two.
    let x = std::hint::black_box(0.1);
    assert_eq!(
        glimit::fused::fma(x, 10.0, -1.0) != 0.0,
        glimit::fused::FUSED
    );
}

/// Azimuths can be runtime parameters (degrees or radians): the generated code then calls
/// the same `libm`-based trigonometry as the runtime, and the methods are not `const`.
#[derive(glimit::IsolatorModel)]
#[isolator(spec = "tests/specs/runtime-azimuth.toml")]
pub struct RuntimeAzimuth {
    pub az_2: f64,
    pub az_3_rad: f64,
}

#[test]
fn runtime_azimuths_match_the_reference() {
    for (deg, rad) in [(210.0, 330.0f64.to_radians()), (200.0, 5.5), (-150.0, 0.3)] {
        let m = RuntimeAzimuth {
            az_2: deg,
            az_3_rad: rad,
        };
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/specs/runtime-azimuth.toml");
        let config = Spec::from_path(&path)
            .unwrap()
            .resolve(
                &|n| match n {
                    "az_2" => Some(deg),
                    "az_3_rad" => Some(rad),
                    _ => None,
                },
                "test",
            )
            .unwrap();
        let r = Matrices::from_reference(&Reference::new(config).unwrap());
        for (key, rel) in compare(&Matrices::from_model(&m), &r) {
            assert!(rel <= BOUND, "{key}: {rel:e}");
        }
    }
    // At the reference azimuths it is the numeric spec, bit for bit in the trigonometry.
    let m = RuntimeAzimuth {
        az_2: 210.0,
        az_3_rad: 330.0f64.to_radians(),
    };
    assert_eq!(m.position_sensor().row(2), GLimit.position_sensor().row(2));
}

/// A plant through generic code that names the model's sizes and types by the constants and
/// aliases the derive emits (issue 12), with no arithmetic on N and U.
fn plant_of<M>(model: &M) -> QuadPlant
where
    M: IsolatorModel<{ Quad::NU }, { Quad::NY }, { Quad::NS }, { Quad::NG }, Scalar = f64>,
{
    model.state_space()
}

#[test]
fn the_sizes_and_aliases_name_the_model() {
    let s = spec("quad.toml");
    let (n, u) = (s.modules.len(), s.umbilicals.len());
    assert_eq!((Quad::N_MODULES, Quad::N_UMBILICALS), (n, u));
    assert_eq!(
        (Quad::NU, Quad::NY, Quad::NS, Quad::NG),
        (2 * n, 2 * n + 6, 4 * n, 3 * u)
    );
    let quad = Quad {
        k_cool: 0.7,
        label: "",
    };
    let plant: QuadPlant = plant_of(&quad);
    assert_eq!(plant, quad.state_space());
    assert_eq!((plant.b2.ncols(), plant.c.nrows()), (Quad::NU, Quad::NY));
    let sensors: QuadSensors = quad.sensor_output();
    assert_eq!(sensors.c.nrows(), Quad::NS);
    let factors: QuadUncertainty = quad.uncertainty();
    assert_eq!(factors.cg.left.ncols(), Quad::NG);
    // Another model's constants are its own.
    let g = spec("glimit.toml");
    assert_eq!(
        (GLimit::N_MODULES, GLimit::NG),
        (g.modules.len(), 3 * g.umbilicals.len())
    );
    let _: GLimitPlant = GLimit::STATE_SPACE;
}
