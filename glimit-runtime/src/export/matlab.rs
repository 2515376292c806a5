//! The MATLAB/Octave script: every contract matrix under its export name, the plant `sys`
//! and the sensor plant `sys_sensor` with named states, inputs and outputs and their groups,
//! and, with a controller, `K` and the closed loop `sys_cl`.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
use core::fmt::Write;

use nalgebra::DMatrix;

use super::script::{self, Syntax};
use super::{ExportError, Meta, NamedSystem, Systems, finite_exports};
use crate::matrices::Matrices;
use crate::model::IsolatorModel;

/// A MATLAB/Octave script that defines every contract matrix and builds the plant
/// `sys = ss(A, [B1 B2], C, [D1 D2])` (outputs y_p = [dP; X'']) and the sensor plant
/// `sys_sensor` (outputs y_s = [dP; A]), with named states, inputs and outputs.
pub fn matlab<M, const NU: usize, const NY: usize, const NS: usize, const NG: usize>(
    model: &M,
    title: &str,
) -> String
where
    M: IsolatorModel<NU, NY, NS, NG>,
{
    matlab_matrices(&Matrices::from_model(model), title)
}

/// [`matlab`] of an already evaluated matrix set. A non-finite entry is written as MATLAB's
/// `NaN` or `inf` ([`matlab_systems`] refuses it instead).
pub fn matlab_matrices(m: &Matrices, title: &str) -> String {
    text(m, &Systems::new(m, None), title, None)
}

/// The script of [`matlab`] with the controller `K` and the closed loop `sys_cl` when
/// `systems` has them, and the provenance of `meta` in its header; or which entry is not
/// finite.
pub fn matlab_systems(
    m: &Matrices,
    systems: &Systems,
    title: &str,
    meta: Option<&Meta>,
) -> Result<String, ExportError> {
    finite_exports(m, systems)?;
    Ok(text(m, systems, title, meta))
}

// Writing into a String cannot fail: the `let _ = writeln!` below discard an `Ok(())`.
fn text(m: &Matrices, systems: &Systems, title: &str, meta: Option<&Meta>) -> String {
    let mut out = String::new();
    script::header::<Matlab>(&mut out, m, title, meta);
    let _ = writeln!(
        out,
        "% Needs the Control System Toolbox (MATLAB) or the control package (Octave)."
    );
    let _ = writeln!(
        out,
        "if exist('OCTAVE_VERSION', 'builtin'), pkg load control; end"
    );
    script::body::<Matlab>(&mut out, m, systems);
    out
}

/// MATLAB/Octave: `%` comments, `[...]` matrices, `ss` with names and groups.
struct Matlab;

fn cell(names: &[(String, &str)]) -> String {
    let quoted: Vec<String> = names.iter().map(|(n, _)| format!("'{n}'")).collect();
    format!("{{{}}}", quoted.join(", "))
}

impl Syntax for Matlab {
    const COMMENT: &'static str = "%";
    const TIMES: &'static str = "*";

    fn matrix(out: &mut String, name: &str, m: &DMatrix<f64>) {
        if m.is_empty() {
            let _ = writeln!(out, "{name} = zeros({}, {});", m.nrows(), m.ncols());
            return;
        }
        let _ = writeln!(out, "{name} = [");
        for row in script::rows(m, " ") {
            let _ = writeln!(out, "  {row}");
        }
        let _ = writeln!(out, "];");
    }

    fn system(out: &mut String, s: &NamedSystem) {
        let [a, b, c, d] = script::parts(s, "[", " ", "]");
        let _ = writeln!(
            out,
            "{} = ss({a}, {b}, {c}, {d}, 'StateName', {}, 'InputName', {}, 'OutputName', {});",
            s.name,
            cell(&s.states),
            cell(&s.inputs),
            cell(&s.outputs)
        );
        for (what, groups) in [
            ("InputGroup", &s.input_groups),
            ("OutputGroup", &s.output_groups),
        ] {
            for g in groups {
                let _ = writeln!(
                    out,
                    "{}.{what}.{} = {}:{};",
                    s.name,
                    g.name,
                    g.range.start + 1,
                    g.range.end
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_come_from_the_contract() {
        let mut text = String::new();
        let m = DMatrix::from_row_slice(2, 2, &[1.0, -0.0, 0.1, 2.5e-300]);
        Matlab::matrix(&mut text, "T", &m);
        assert_eq!(text, "T = [\n  1e0 -0e0\n  1e-1 2.5e-300\n];\n");
        let mut empty = String::new();
        Matlab::matrix(&mut empty, "E", &DMatrix::zeros(12, 0));
        assert_eq!(empty, "E = zeros(12, 0);\n");
    }
}
