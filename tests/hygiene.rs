//! The generated code reaches everything through `::glimit::__private`: it compiles next to
//! modules that shadow `core` and `nalgebra`, under `#![deny(warnings)]` (and clippy's
//! `-D warnings` in CI), and in f32 as well as f64.
#![deny(warnings)]

#[allow(dead_code)]
mod core {}
#[allow(dead_code)]
mod nalgebra {}
#[allow(dead_code)]
mod glimit_runtime {}

use glimit::IsolatorModel;

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
struct Shadowed;

/// f32 chosen by the attribute, on a numeric spec.
#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml", scalar = f32)]
struct Single;

/// f32 chosen by the fields.
#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/quad.toml")]
struct QuadF32 {
    k_cool: f32,
}

/// Runtime mass and inertia: `check()` validates the body, and every method body carries
/// the derive's TM-block comments, all under `#![deny(warnings)]`.
#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit-symbolic.toml")]
struct Symbolic {
    mass: f64,
    ixx: f64,
    iyy: f64,
    izz: f64,
    ixy: f64,
    ixz: f64,
    iyz: f64,
    cm_x: f64,
    cm_y: f64,
    cm_z: f64,
    k_scale_1: f64,
    k_scale_2: f64,
    c_scale_1: f64,
    c_scale_2: f64,
}

#[test]
fn shadowing_modules_do_not_matter() {
    assert_eq!(Shadowed.state_space().a.nrows(), 12);
    assert_eq!(Shadowed.check(), Ok(()));
}

/// f32 against f64: f32 carries ~7 digits and the longest chains of products and sums in
/// these matrices are a few dozen operations, so 1e-5 relative is the honest bound.
#[test]
fn f32_models_agree_with_f64_to_f32_precision() {
    let (a32, a64) = (Single.state_space().a, Shadowed.state_space().a);
    let scale = a64.amax();
    for (x, y) in a32.iter().zip(a64.iter()) {
        assert!((f64::from(*x) - y).abs() <= 1e-5 * scale, "{x} vs {y}");
    }
    let q = QuadF32 { k_cool: 1.0 };
    assert_eq!(q.check(), Ok(()));
    // f32's `state_space_to()` writes every entry, as f64's does (tests/it/derive.rs).
    let mut ss = q.state_space();
    for m in ss.as_mut_slices() {
        m.fill(f32::NAN);
    }
    q.state_space_to(&mut ss);
    assert_eq!(ss, q.state_space());
    let _: glimit::__private::nalgebra::SMatrix<f32, 8, 6> = q.position_sensor();
}

macro_rules! model_with_field_type {
    ($name:ident, $t:ty) => {
        #[derive(glimit::IsolatorModel)]
        #[isolator(spec = "specs/quad.toml")]
        struct $name {
            k_cool: $t,
        }
    };
}

model_with_field_type!(FromMacro, f64);

/// The symbolic model compiles warning-free and its `check()` runs the body validation.
#[test]
fn symbolic_models_compile_warning_free() {
    let mut m = Symbolic {
        mass: 25.0,
        ixx: 0.55,
        iyy: 0.60,
        izz: 0.95,
        ixy: 0.010,
        ixz: -0.020,
        iyz: 0.015,
        cm_x: 0.010,
        cm_y: -0.005,
        cm_z: 0.080,
        k_scale_1: 1.0,
        k_scale_2: 1.0,
        c_scale_1: 1.0,
        c_scale_2: 1.0,
    };
    assert_eq!(m.check(), Ok(()));
    m.mass = -1.0;
    assert!(m.check().is_err());
}

/// Field types that come through `macro_rules!` (`$t:ty`, an invisible group) are seen.
#[test]
fn field_types_from_macros_are_recognised() {
    assert_eq!(FromMacro { k_cool: 1.0 }.check(), Ok(()));
}
