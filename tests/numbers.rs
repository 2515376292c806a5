//! Snapshots of the numbers the generated code produces: every contract matrix and factor
//! of every spec in `specs/`, in a fixed format (`{:.10e}`: 11 significant digits, so the last bits of folded
//! sums cannot move a snapshot). Review a change with `cargo insta review`.

use std::fmt::Write as _;

mod common;

use common::symbolic::GLimitSymbolic;
use glimit::Matrices;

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

#[test]
fn glimit() {
    insta::assert_snapshot!(format(&Matrices::from_model(&GLimit)));
}

#[test]
fn stable() {
    insta::assert_snapshot!(format(&Matrices::from_model(&Stable)));
}

#[test]
fn quad() {
    insta::assert_snapshot!(format(&Matrices::from_model(&Quad { k_cool: 1.0 })));
}

#[test]
fn glimit_symbolic_at_its_defaults() {
    let m = GLimitSymbolic::REFERENCE;
    insta::assert_snapshot!(format(&Matrices::from_model(&m)));
}
