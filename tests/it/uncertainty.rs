//! The section 4 uncertainty factors (eqs. 91-94, errata E8-E11) against finite differences
//! of the exact model: A_p and B_2p re-evaluated with perturbed K_u, C_u and r_c.
//!
//! The contract: to first order, A_p(K0 + dK, C0 + dC, r_c0 (1 + d)) = A_0 + L_K dK R_K +
//! L_C dC R_C + L_cg (d I_3U) R_cg, and B_2p(r_c0 (1 + d)) = B_2p0 + L_B (d I_6) R_B.

use crate::common;

use glimit::truth::{TruthModel, jacobian};
use glimit::{Config, Matrices, Reference};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use proptest::prelude::*;

/// A_p is linear in K_u and C_u, so their central differences are exact up to round-off;
/// r_c enters through M_X^-1 and the moment arms, differentiated with Richardson (O(h^4)).
const BOUND: f64 = 1e-8;

fn matrices(config: &Config) -> Matrices {
    Matrices::from_reference(&Reference::new(config.clone()).unwrap())
}

/// d/dp of a matrix-valued function at p = 0, by [`jacobian`] of its column-major entries.
fn derivative(f: impl Fn(f64) -> DMatrix<f64>, h: f64) -> DMatrix<f64> {
    let shape = f(0.0).shape();
    let j = jacobian(
        |x| DVector::from_column_slice(f(x[0]).as_slice()),
        &DVector::zeros(1),
        h,
    );
    DMatrix::from_column_slice(shape.0, shape.1, j.as_slice())
}

fn unit(i: usize, j: usize) -> Matrix3<f64> {
    let mut e = Matrix3::zeros();
    e[(i, j)] = 1.0;
    e
}

fn with_cg_scale(config: &Config, d: f64) -> Config {
    let mut c = config.clone();
    c.body.cm *= 1.0 + d;
    c
}

/// Worst relative error of each factor pair against finite differences.
fn check(config: &Config) -> Vec<(&'static str, f64)> {
    let m0 = matrices(config);
    let mut out = Vec::new();
    if let Some(i) = config.uncertain_umbilical {
        let (k, c) = (
            m0.uncertainty.stiffness.as_ref().unwrap(),
            m0.uncertainty.damping.as_ref().unwrap(),
        );
        let (mut worst_k, mut worst_c) = (0.0f64, 0.0f64);
        for (r, s) in (0..3).flat_map(|r| (0..3).map(move |s| (r, s))) {
            let e = unit(r, s);
            // dA_p / dp with `p e` added to the uncertain umbilical's K_u or C_u.
            let da = |damping: bool| {
                derivative(
                    |p| {
                        let mut c = config.clone();
                        let u = &mut c.umbilicals[i];
                        *(if damping {
                            &mut u.damping
                        } else {
                            &mut u.stiffness
                        }) += e * p;
                        matrices(&c).a
                    },
                    1e-3,
                )
            };
            let (dk, dc) = (da(false), da(true));
            let ek = DMatrix::from_column_slice(3, 3, e.as_slice());
            worst_k = worst_k.max(common::relative(&(&k.left * &ek * &k.right), &dk));
            worst_c = worst_c.max(common::relative(&(&c.left * &ek * &c.right), &dc));
        }
        out.push(("stiffness", worst_k));
        out.push(("damping", worst_c));
    }
    let cg = &m0.uncertainty.cg;
    let da = derivative(|d| matrices(&with_cg_scale(config, d)).a, 1e-3);
    out.push(("cg", common::relative(&(&cg.left * &cg.right), &da)));
    let cgi = &m0.uncertainty.cg_input;
    let db2 = derivative(|d| matrices(&with_cg_scale(config, d)).b2, 1e-3);
    out.push((
        "cg_input",
        common::relative(&(&cgi.left * &cgi.right), &db2),
    ));
    out
}

#[test]
fn factors_match_finite_differences_on_every_spec() {
    let mut failures = Vec::new();
    for path in common::spec_paths() {
        println!("{}:", path.file_name().unwrap().to_string_lossy());
        for (key, rel) in check(&common::config_of(&path)) {
            println!("  uncertainty.{key:<10} worst relative difference {rel:.3e}");
            if rel.is_nan() || rel >= BOUND {
                failures.push(format!("{}: {key}: {rel:e}", path.display()));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The cg factor against the truth model itself: dA/d delta of the nonlinear model's
/// Jacobian. Nested differences (inner h = 1e-3, outer 1e-2) leave ~1e-9 relative error.
#[test]
fn cg_factor_matches_the_truth_model() {
    for path in common::spec_paths() {
        let config = common::config_of(&path);
        let m0 = matrices(&config);
        let truth_a = |d: f64| {
            TruthModel::new(with_cg_scale(&config, d))
                .unwrap()
                .linearize(Vector3::zeros())
                .a
        };
        let da = derivative(truth_a, 1e-2);
        let cg = &m0.uncertainty.cg;
        let rel = common::relative(&(&cg.left * &cg.right), &da);
        println!("{}: uncertainty.cg vs truth {rel:.3e}", path.display());
        assert!(rel < 1e-6, "{}: {rel:e}", path.display());
    }
}

/// Errata E10: with two or more umbilicals the TM's printed eq. (93), built from umbilical 1
/// alone, is not the derivative; the stacked factor is.
#[test]
fn printed_eq_93_is_off_with_two_umbilicals() {
    let config = common::config_of(
        &common::spec_paths()
            .into_iter()
            .find(|p| p.ends_with("glimit.toml"))
            .unwrap(),
    );
    assert_eq!(config.umbilical_count(), 2);
    let cg = matrices(&config).uncertainty.cg;
    let first_only = cg.left.columns(0, 3) * cg.right.rows(0, 3);
    let da = derivative(|d| matrices(&with_cg_scale(&config, d)).a, 1e-3);
    let rel = common::relative(&first_only, &da);
    println!("eq. 93 as printed: {rel:.3}");
    assert!(
        rel > 0.1,
        "the one-umbilical form should miss the second umbilical: {rel}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn factors_match_finite_differences_on_random_configs(config in common::config()) {
        for (key, rel) in check(&config) {
            prop_assert!(rel < BOUND, "{key}: {rel:e}");
        }
    }
}
