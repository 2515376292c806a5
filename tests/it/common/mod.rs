//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test binary uses its own subset

// The binary exists only with the `cli` feature.
#[cfg(feature = "cli")]
pub mod cli;
pub mod design;
pub mod symbolic;

use std::path::{Path, PathBuf};

use glimit::spec::Spec;
use glimit::{Config, Module, RigidBody, Umbilical};
use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3};
use proptest::prelude::*;

/// Every spec under `specs/`, sorted.
pub fn spec_paths() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("specs/ exists")
        .map(|e| e.expect("readable dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
}

/// The numeric configuration of a spec with its `[parameters]` defaults.
pub fn config_of(path: &Path) -> Config {
    let spec = Spec::from_path(path).unwrap_or_else(|e| panic!("{e}"));
    spec.resolve_with(&[]).unwrap_or_else(|e| panic!("{e}"))
}

/// max |a - b| / max |b|, or max |a - b| when b is zero (or empty).
pub fn relative(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    if a.is_empty() {
        return 0.0;
    }
    let diff = (a - b).amax();
    let scale = b.amax();
    if scale > 0.0 { diff / scale } else { diff }
}

fn vec3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

/// A random symmetric positive definite inertia: R diag(d) R^T.
fn inertia() -> impl Strategy<Value = Matrix3<f64>> {
    (prop::array::uniform3(0.05..2.0f64), vec3(3.0)).prop_map(|(d, axis)| {
        let r = Rotation3::new(axis).into_inner();
        r * Matrix3::from_diagonal(&Vector3::from(d)) * r.transpose()
    })
}

/// A random symmetric positive definite 3x3 coefficient.
fn coefficient(scale: f64) -> impl Strategy<Value = Matrix3<f64>> {
    (prop::array::uniform3(0.1 * scale..scale), vec3(3.0)).prop_map(|(d, axis)| {
        let r = Rotation3::new(axis).into_inner();
        r * Matrix3::from_diagonal(&Vector3::from(d)) * r.transpose()
    })
}

fn module() -> impl Strategy<Value = Module> {
    (0.0..std::f64::consts::TAU, vec3(0.4), vec3(0.4), vec3(0.4)).prop_map(|(az, f, a, p)| Module {
        sin: az.sin(),
        cos: az.cos(),
        actuator: f,
        accelerometer: a,
        position_sensor: p,
    })
}

fn umbilical() -> impl Strategy<Value = Umbilical> {
    (vec3(0.4), coefficient(40.0), coefficient(1.0)).prop_map(|(attach, stiffness, damping)| {
        Umbilical {
            attach,
            stiffness,
            damping,
        }
    })
}

/// Random valid configurations: 1..=5 modules, 0..=4 umbilicals.
pub fn config() -> impl Strategy<Value = Config> {
    (
        1.0..80.0f64,
        vec3(0.2),
        inertia(),
        vec3(0.4),
        prop::collection::vec(module(), 1..=5),
        prop::collection::vec(umbilical(), 0..=4),
    )
        .prop_flat_map(|(mass, cm, inertia, disturbance, modules, umbilicals)| {
            let u = umbilicals.len();
            let uncertain = if u == 0 {
                Just(None).boxed()
            } else {
                prop::option::of(0..u).boxed()
            };
            uncertain.prop_map(move |uncertain_umbilical| Config {
                name: "random".into(),
                body: RigidBody { mass, cm, inertia },
                disturbance,
                modules: modules.clone(),
                umbilicals: umbilicals.clone(),
                uncertain_umbilical,
            })
        })
}
