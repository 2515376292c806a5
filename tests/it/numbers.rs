//! Snapshots of the numbers the generated code produces: every contract matrix and factor
//! of every spec in `specs/` (listed from the directory: a spec without a generated model
//! here fails), in a fixed format (`{:.10e}`: 11 significant digits, so the last bits of
//! folded sums cannot move a snapshot). Review a change with `cargo insta review`.

use std::fmt::Write as _;

use crate::common;

use common::symbolic::GLimitSymbolic;
use glimit::spec::Spec;
use glimit::{Matrices, Reference};

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit.toml")]
struct GLimit;

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/stable.toml")]
struct Stable;

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/quad.toml")]
struct Quad {
    k_cool: f64,
}

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/compact.toml")]
struct Compact;

fn format(m: &Matrices) -> String {
    let mut out = String::new();
    let mut write = |name: &str, x: &glimit::__private::nalgebra::DMatrix<f64>| {
        let _ = writeln!(out, "{name} ({}x{})", x.nrows(), x.ncols());
        for row in x.row_iter() {
            let cells: Vec<String> = row
                .iter()
                .map(|v| format!("{:>20}", format!("{v:.10e}")))
                .collect();
            let _ = writeln!(out, "{}", cells.join(""));
        }
    };
    for (name, x) in m.named() {
        write(name, x);
    }
    for (name, pair) in m.named_factors() {
        write(&format!("uncertainty.{name}.left"), &pair.left);
        write(&format!("uncertainty.{name}.right"), &pair.right);
    }
    out
}

/// The generated model of a spec under `specs/`, at the spec's `[parameters]` defaults, and
/// the snapshot it is under; `None` for a spec with no model here.
fn generated(file: &str, spec: &Spec) -> Option<(&'static str, Matrices)> {
    let default = |name: &str| {
        spec.parameters
            .iter()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("{file} declares no parameter `{name}`"))
            .value
    };
    Some(match file {
        "glimit.toml" => ("glimit", Matrices::from_model(&GLimit)),
        "stable.toml" => ("stable", Matrices::from_model(&Stable)),
        "compact.toml" => ("compact", Matrices::from_model(&Compact)),
        "quad.toml" => (
            "quad",
            Matrices::from_model(&Quad {
                k_cool: default("k_cool"),
            }),
        ),
        "glimit-symbolic.toml" => (
            "glimit_symbolic_at_its_defaults",
            Matrices::from_model(&GLimitSymbolic::REFERENCE),
        ),
        _ => return None,
    })
}

/// Every spec under `specs/`: its file name, the spec, and the reference evaluator's
/// matrices at its defaults.
fn specs() -> Vec<(String, Spec, Matrices)> {
    common::spec_paths()
        .into_iter()
        .map(|path| {
            let file = path.file_name().unwrap().to_string_lossy().into_owned();
            let spec = Spec::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
            let reference = Reference::new(common::config_of(&path)).unwrap();
            (file, spec, Matrices::from_reference(&reference))
        })
        .collect()
}

#[test]
fn every_spec() {
    let all = specs();
    assert!(!all.is_empty(), "no spec under specs/");
    for (file, spec, reference) in &all {
        let (snapshot, m) = generated(file, spec)
            .unwrap_or_else(|| panic!("specs/{file} has no generated model in tests/numbers.rs"));
        // The model compiled in is the spec read now, at the defaults: the reference
        // evaluator agrees with it (to rounding; the snapshot's 11 digits hide the rest).
        for ((key, g), (_, r)) in m.named().into_iter().zip(reference.named()) {
            let rel = common::relative(g, r);
            assert!(
                rel <= 1e-12,
                "{file}: {key} differs from the reference by {rel:e}"
            );
        }
        insta::assert_snapshot!(snapshot, format(&m));
    }
}

#[test]
fn every_spec_has_every_contract_matrix_of_the_contracts_size() {
    for (file, spec, reference) in specs() {
        let (n, u) = (spec.modules.len(), spec.umbilicals.len());
        let (_, m) = generated(&file, &spec).unwrap();
        for matrices in [&m, &reference] {
            let keys: Vec<&str> = matrices.named().into_iter().map(|(k, _)| k).collect();
            let contract: Vec<&str> = glimit::contract::MATRICES.iter().map(|e| e.key).collect();
            assert_eq!(keys, contract, "{file}");
            for (e, x) in matrices.entries() {
                let shape = (e.rows.of(n, u), e.cols.of(n, u));
                assert_eq!(x.shape(), shape, "{file}: {}", e.key);
            }
            for (f, pair) in matrices.factor_entries() {
                let inner = f.inner.of(n, u);
                assert_eq!(pair.left.shape(), (12, inner), "{file}: {}", f.key);
                assert_eq!(
                    pair.right.shape(),
                    (inner, f.right_cols.of(n, u)),
                    "{file}: {}",
                    f.key
                );
            }
            let optional = if spec.uncertain_umbilical.is_some() {
                0
            } else {
                2
            };
            assert_eq!(
                matrices.named_factors().len(),
                glimit::contract::FACTORS.len() - optional,
                "{file}"
            );
        }
    }
}
