//! The Python script: every contract matrix as a NumPy array under its export name, and
//! python-control (>= 0.10) `StateSpace` objects with named signals: `sys`, `sys_sensor`
//! and, with a controller, `K` and `sys_cl`.

use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use core::fmt::Write;

use nalgebra::DMatrix;

use super::script::{self, Syntax};
use super::{ExportError, Group, Meta, NamedSystem, Systems, finite_exports};
use crate::analysis::control::Gains;
use crate::matrices::Matrices;

/// A Python script that defines every contract matrix as a NumPy array (export names of
/// [`crate::contract`]) and builds the python-control systems of `systems` with named
/// states, inputs and outputs (`sys_groups` and friends give the groups, `units` every
/// signal's unit); or which entry is not finite (Python has no NaN literal).
pub fn python(
    m: &Matrices,
    systems: &Systems,
    title: &str,
    meta: Option<&Meta>,
) -> Result<String, ExportError> {
    finite_exports(m, systems)?;
    let mut out = String::new();
    // Writing into a String cannot fail: the `let _ = writeln!` below discard an `Ok(())`.
    script::header::<Python>(&mut out, m, title, meta);
    let _ = writeln!(
        out,
        "# Needs numpy and python-control >= 0.10: `import model; model.sys_sensor`.\n"
    );
    let _ = writeln!(
        out,
        "import json\n\nimport control as ct\nimport numpy as np\n"
    );
    if let Some(meta) = meta {
        let text = meta.value(m).to_string();
        let _ = writeln!(out, "META = json.loads({})", literal(&text));
    }
    script::body::<Python>(&mut out, m, systems);
    let mut units: Vec<&(String, &str)> = Vec::new();
    for s in systems.all() {
        for sig in s.states.iter().chain(&s.inputs).chain(&s.outputs) {
            if !units.iter().any(|(n, _)| *n == sig.0) {
                units.push(sig);
            }
        }
    }
    let entries: Vec<String> = units
        .iter()
        .map(|(n, u)| format!("    {}: {},", literal(n), literal(u)))
        .collect();
    let _ = writeln!(
        out,
        "\n# The unit of every signal, by name.\nunits = {{\n{}\n}}",
        entries.join("\n")
    );
    Ok(out)
}

/// A Python string literal (JSON's string syntax is a subset of Python's).
fn literal(s: &str) -> String {
    serde_json::Value::from(s).to_string()
}

fn names(v: &[(String, &str)]) -> String {
    let quoted: Vec<String> = v.iter().map(|(n, _)| literal(n)).collect();
    format!("[{}]", quoted.join(", "))
}

/// Python: `#` comments, NumPy arrays, `ct.ss` with names, groups as dicts of ranges.
struct Python;

impl Syntax for Python {
    const COMMENT: &'static str = "#";
    const TIMES: &'static str = "@";

    fn matrix(out: &mut String, name: &str, m: &DMatrix<f64>) {
        if m.is_empty() {
            let _ = writeln!(out, "{name} = np.zeros(({}, {}))", m.nrows(), m.ncols());
            return;
        }
        let _ = writeln!(out, "{name} = np.array([");
        for row in script::rows(m, ", ") {
            let _ = writeln!(out, "    [{row}],");
        }
        let _ = writeln!(out, "])");
    }

    fn system(out: &mut String, s: &NamedSystem) {
        let [a, b, c, d] = script::parts(s, "np.hstack([", ", ", "])");
        let _ = writeln!(
            out,
            "{name} = ct.ss(\n    {a}, {b}, {c}, {d},\n    states={},\n    inputs={},\n    outputs={},\n    name={},\n)",
            names(&s.states),
            names(&s.inputs),
            names(&s.outputs),
            literal(s.name),
            name = s.name,
        );
        let groups = |gs: &[Group]| -> String {
            gs.iter()
                .map(|g| {
                    format!(
                        "{}: range({}, {})",
                        literal(g.name),
                        g.range.start,
                        g.range.end
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            out,
            "{}_groups = {{\"inputs\": {{{}}}, \"outputs\": {{{}}}}}",
            s.name,
            groups(&s.input_groups),
            groups(&s.output_groups)
        );
    }

    fn gains(out: &mut String, g: &Gains) {
        let _ = writeln!(
            out,
            "GAINS = {{\"position_hz\": {:e}, \"acceleration_hz\": {:e}, \"leak_hz\": {:e}, \"cancellation\": {:e}}}",
            g.position_hz, g.acceleration_hz, g.leak_hz, g.cancellation
        );
    }
}
