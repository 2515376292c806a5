//! The reference evaluator (the TM's equations) against the nonlinear truth model
//! linearized numerically: every matrix of eq. (76), the sensor maps of eqs. (69) and (74),
//! for every spec under `specs/` and for random configurations.

use crate::common;

use glimit::truth::TruthModel;
use glimit::{Config, Matrices, Reference};
use nalgebra::Vector3;
use proptest::prelude::*;

/// The bound for every matrix, relative to its largest entry. The linearization is central
/// differences with one Richardson step (h = 1e-3: truncation O(h^4) ~ 1e-12, round-off
/// ~ 1e-16 / h ~ 1e-13), so agreement is typically 1e-10 or better; 1e-6 is the bar.
const BOUND: f64 = 1e-6;

/// Worst relative difference per matrix between the reference and the truth linearization.
fn compare(config: &Config) -> Vec<(&'static str, f64)> {
    let reference = Matrices::from_reference(&Reference::new(config.clone()).unwrap());
    let truth = TruthModel::new(config.clone())
        .unwrap()
        .linearize(Vector3::zeros());
    let named = reference.named();
    truth
        .named()
        .into_iter()
        .map(|(key, t)| {
            let (_, r) = named.iter().find(|(k, _)| *k == key).expect("same names");
            (key, common::relative(t, r))
        })
        .collect()
}

#[test]
fn truth_linearization_matches_the_reference_on_every_spec() {
    let mut failures = Vec::new();
    for path in common::spec_paths() {
        let config = common::config_of(&path);
        println!("{}:", path.file_name().unwrap().to_string_lossy());
        for (key, rel) in compare(&config) {
            println!("  {key:<16} worst relative difference {rel:.3e}");
            if rel.is_nan() || rel >= BOUND {
                failures.push(format!("{}: {key}: {rel:e}", path.display()));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "truth and reference disagree: {failures:#?}"
    );
}

#[test]
fn every_matrix_is_compared() {
    let config = common::config_of(&common::spec_paths()[0]);
    let keys: Vec<&str> = compare(&config).into_iter().map(|(k, _)| k).collect();
    for key in [
        "position_sensor",
        "accel_sensor",
        "accel_base",
        "a",
        "b1",
        "b2",
        "c",
        "d1",
        "d2",
        "c_sensor",
        "d1_sensor",
        "d2_sensor",
    ] {
        assert!(keys.contains(&key), "{key} is not compared");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn truth_linearization_matches_the_reference_on_random_configs(config in common::config()) {
        for (key, rel) in compare(&config) {
            prop_assert!(rel < BOUND, "{key}: worst relative difference {rel:e}");
        }
    }
}
