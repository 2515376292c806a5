//! Snapshots of the numbers the generated code produces: every contract matrix and factor
//! of every spec in `specs/`, in a fixed format (`{:.10e}`: 11 significant digits, so the last bits of folded
//! sums cannot move a snapshot). Review a change with `cargo insta review`.

use std::fmt::Write as _;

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

#[derive(glimit::IsolatorModel)]
#[isolator(spec = "specs/glimit-symbolic.toml")]
struct GLimitSymbolic {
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
    let m = GLimitSymbolic {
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
    insta::assert_snapshot!(format(&Matrices::from_model(&m)));
}
