//! Straight-line Rust for a set of symbolic matrices: the schedule and the printer.
//!
//! Per generated method: the nodes its outputs reach (dead nodes dropped), one `let` per
//! node used more than once, emitted just before the first output entry that needs it
//! (entries go in storage order, a column at a time), single-use nodes inlined into their
//! parent, and one assignment per structurally non-zero entry that depends on runtime
//! parameters written into nalgebra's column-major storage
//! (`m.data.0[j][i]` is row i, column j) of a matrix that starts as a `const` template of the
//! constant entries (or, for the plant, as zeros and its non-zero constants: see
//! `expand`). A product added to something exactly once is printed as `fma(x, y, z)`
//! (`glimit_runtime::fused`: one instruction where the target has FMA, otherwise the same
//! arithmetic as `x * y + z`).
//! Temporaries are numbered `t0, t1, ...` in emission order, so output is deterministic.

use std::fmt::Write as _;

use crate::graph::{Graph, Id, Node};
use crate::sym::Mat;

/// The scalar type of the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScalarType {
    /// `f64`.
    F64,
    /// `f32`.
    F32,
}

impl ScalarType {
    /// The type's name.
    pub fn name(self) -> &'static str {
        match self {
            ScalarType::F64 => "f64",
            ScalarType::F32 => "f32",
        }
    }
}

/// How parameters and literals are printed.
pub struct Printer<'a> {
    /// The graph.
    pub g: &'a Graph,
    /// The field name of each parameter index.
    pub fields: &'a [String],
    /// The scalar type.
    pub scalar: ScalarType,
    /// Whether a product added to something once is printed as `fma(x, y, z)`.
    pub fuse: bool,
}

const ADD: u8 = 1;
const MUL: u8 = 2;
const UNARY: u8 = 3;
const ATOM: u8 = 4;

/// A method body under construction.
struct Body<'p, 'a> {
    p: &'p Printer<'a>,
    names: Vec<Option<String>>,
    next: usize,
    out: String,
}

impl Printer<'_> {
    fn literal(&self, x: f64) -> (String, u8) {
        let text = match self.scalar {
            ScalarType::F64 => format!("{x:?}"),
            ScalarType::F32 => format!("{:?}", x as f32),
        };
        let prec = if text.starts_with('-') { UNARY } else { ATOM };
        (text, prec)
    }

    /// The body of a method computing `outputs`: each output a local matrix `{name}`,
    /// started from a `const` template of its constant entries, then the entries that depend
    /// on runtime parameters written into nalgebra's column-major storage
    /// (`{name}.data.0[j][i]` is row i, column j). Returns the code as text.
    pub fn body(&self, outputs: &[(&str, &Mat)]) -> String {
        self.schedule(outputs, false)
    }

    /// The body of an in-place update: only the entries that are not constants are
    /// written, into the caller's matrices `name` (for example `ss.a`), and only what they
    /// need is computed.
    pub fn update(&self, outputs: &[(&str, &Mat)]) -> String {
        self.schedule(outputs, true)
    }

    /// One `const` item per output, named as the output in upper case: the matrix with its
    /// constant entries (zeros elsewhere), so that only what depends on runtime parameters
    /// is computed at run time.
    pub fn templates(&self, outputs: &[(&str, &Mat)]) -> String {
        let t = self.scalar.name();
        let mut out = String::new();
        for (name, m) in outputs {
            let ty = format!(
                "::glimit::__private::nalgebra::SMatrix<{t}, {}, {}>",
                m.rows, m.cols
            );
            let zeros = self.zeros(m);
            let upper = name.to_uppercase();
            let constants = self.constants(&[("m", m)]);
            if constants.is_empty() {
                let _ = writeln!(out, "const {upper}: {ty} = {zeros};");
            } else {
                let _ = writeln!(
                    out,
                    "const {upper}: {ty} = {{\nlet mut m = {zeros};\n{constants}m\n}};"
                );
            }
        }
        out
    }

    /// A matrix of zeros of `m`'s size, as an expression.
    pub fn zeros(&self, m: &Mat) -> String {
        format!(
            "::glimit::__private::from_columns([[{}; {}]; {}])",
            self.literal(0.0).0,
            m.rows,
            m.cols
        )
    }

    /// The non-zero constant entries of the outputs, assigned into the matrices `name`
    /// (which start as zeros), in storage order.
    pub fn constants(&self, outputs: &[(&str, &Mat)]) -> String {
        let mut out = String::new();
        for (name, m) in outputs {
            for j in 0..m.cols {
                for i in 0..m.rows {
                    if let Some(x) = self.g.value(m.at(i, j)).filter(|x| *x != 0.0) {
                        let _ = writeln!(out, "{name}.data.0[{j}][{i}] = {};", self.literal(x).0);
                    }
                }
            }
        }
        out
    }

    fn schedule(&self, outputs: &[(&str, &Mat)], update: bool) -> String {
        let g = self.g;
        // Only entries that depend on runtime parameters are computed here; the constant
        // ones come from a `const` template (`body`), from zeros and `constants` (the fresh
        // plant, see `expand`), or are already in place (`update_state_space`).
        let computed = |id: &Id| g.value(*id).is_none();
        let roots = outputs
            .iter()
            .flat_map(|(_, m)| m.e.iter().copied().filter(computed));
        let mask = g.reachable(roots);
        // Uses: references from live parents and from computed output entries.
        let mut uses = vec![0usize; g.len()];
        for (i, live) in mask.iter().enumerate() {
            if *live {
                for c in g.node(Id(i as u32)).children() {
                    uses[c.0 as usize] += 1;
                }
            }
        }
        for (_, m) in outputs {
            for id in m.e.iter().filter(|id| computed(id)) {
                uses[id.0 as usize] += 1;
            }
        }
        let mut body = Body {
            p: self,
            names: vec![None; g.len()],
            next: 0,
            out: String::new(),
        };
        let entries = |m: &Mat, keep: &dyn Fn(&Id) -> bool| -> Vec<(usize, usize, Id)> {
            (0..m.rows)
                .flat_map(|i| (0..m.cols).map(move |j| (i, j)))
                .map(|(i, j)| (i, j, m.at(i, j)))
                .filter(|(_, _, id)| keep(id))
                .collect()
        };
        if !update {
            // Each output starts as a compile-time constant of its constant entries (one copy).
            body.out.push_str(&self.templates(outputs));
            for (name, m) in outputs {
                let mutable = if entries(m, &computed).is_empty() {
                    ""
                } else {
                    "mut "
                };
                let _ = writeln!(body.out, "let {mutable}{name} = {};", name.to_uppercase());
            }
        }
        // Output entries are written in storage order, a column at a time, each value's
        // `let`s emitted just before it is first needed (short live ranges, few spills),
        // and a value that appears in several outputs (C's lower rows are A's, D's are B's)
        // stored to all of them together, each output's column in order. Stores to
        // consecutive addresses are what the store buffer commits fastest.
        let mut locations: Vec<Vec<(usize, usize, usize)>> = vec![Vec::new(); g.len()];
        for (k, (_, m)) in outputs.iter().enumerate() {
            for (i, j, id) in entries(m, &computed) {
                locations[id.0 as usize].push((k, j, i));
            }
        }
        let mut stored: Vec<Vec<bool>> = outputs
            .iter()
            .map(|(_, m)| vec![false; m.rows * m.cols])
            .collect();
        let mut done = vec![false; g.len()];
        for (k, (_, m)) in outputs.iter().enumerate() {
            for j in 0..m.cols {
                let column: Vec<Id> = (0..m.rows)
                    .filter(|i| !stored[k][j * m.rows + i])
                    .map(|i| m.at(i, j))
                    .filter(computed)
                    .collect();
                for id in &column {
                    body.define(*id, &uses, &mut done);
                }
                let mut targets: Vec<(usize, usize, usize, Id)> = column
                    .iter()
                    .flat_map(|id| {
                        locations[id.0 as usize]
                            .iter()
                            .map(move |&(o, c, r)| (o, c, r, *id))
                    })
                    .collect();
                targets.sort_unstable();
                targets.dedup();
                for (o, c, r, id) in targets {
                    let (name, target) = outputs[o];
                    if std::mem::replace(&mut stored[o][c * target.rows + r], true) {
                        continue;
                    }
                    // nalgebra's column-major storage: `.data.0[j][i]` is row i, column j.
                    let (expr, _) = body.expr(id);
                    let _ = writeln!(body.out, "{name}.data.0[{c}][{r}] = {expr};");
                }
            }
        }
        body.out
    }
}

impl Body<'_, '_> {
    /// Emits the `let`s that `id` needs, children first, and its own if it is used more
    /// than once (a single-use node is inlined where it is used). `done` marks the nodes
    /// visited; temporaries are numbered in emission order. The recursion is as deep as the
    /// expression.
    fn define(&mut self, id: Id, uses: &[usize], done: &mut [bool]) {
        let k = id.0 as usize;
        if std::mem::replace(&mut done[k], true) {
            return;
        }
        let node = self.p.g.node(id);
        for c in node.children() {
            self.define(c, uses, done);
        }
        if !matches!(node, Node::Const(_) | Node::Param(_)) && uses[k] >= 2 {
            let (expr, _) = self.expr(id);
            let name = format!("t{}", self.next);
            self.next += 1;
            let _ = writeln!(self.out, "let {name} = {expr};");
            self.names[k] = Some(name);
        }
    }

    /// The expression of a node and its precedence.
    fn expr(&self, id: Id) -> (String, u8) {
        if let Some(name) = &self.names[id.0 as usize] {
            return (name.clone(), ATOM);
        }
        let p = self.p;
        match p.g.node(id) {
            Node::Const(bits) => p.literal(f64::from_bits(bits)),
            Node::Param(i) => (format!("self.{}", p.fields[i as usize]), ATOM),
            Node::Neg(a) => {
                let (e, prec) = self.expr(a);
                // -(x * y) prints as -x * y, which Rust reads as (-x) * y: the same number
                // (IEEE negation is exact), and a literal factor takes the sign for free.
                let product =
                    matches!(p.g.node(a), Node::Mul(..)) && self.names[a.0 as usize].is_none();
                let text = if prec < UNARY && !product {
                    format!("-({e})")
                } else {
                    format!("-{e}")
                };
                (text, UNARY)
            }
            Node::Add(a, b) => self.sum(a, b, false),
            Node::Sub(a, b) => self.sum(a, b, true),
            Node::Mul(a, b) => (self.binary(a, "*", b, MUL), MUL),
            Node::Div(a, b) => (self.binary(a, "/", b, MUL), MUL),
            Node::Trig(f, a) => {
                let (e, _) = self.expr(a);
                let call = match p.scalar {
                    ScalarType::F64 => format!("::glimit::__private::{}({e})", f.name()),
                    ScalarType::F32 => {
                        format!("(::glimit::__private::{}(({e}) as f64) as f32)", f.name())
                    }
                };
                (call, ATOM)
            }
        }
    }

    /// `a + b` or (`sub`) `a - b`, fused where it can be (see [`Self::fused`]).
    fn sum(&self, a: Id, b: Id, sub: bool) -> (String, u8) {
        match self.fused(a, b, sub) {
            Some(call) => (call, ATOM),
            None => (self.binary(a, if sub { "-" } else { "+" }, b, ADD), ADD),
        }
    }

    /// `a + b` or `a - b` as `fma(x, y, z)` when one operand is a product `x * y` that is
    /// used only here (the right one preferred: sums accumulate to the left): `a + x y` is
    /// `fma(x, y, a)`, `a - x y` is `fma(-x, y, a)`, `x y - b` is `fma(x, y, -b)`. Unfused,
    /// each is the same IEEE arithmetic as the expression it replaces (negation is exact and
    /// addition commutes), so only a target with hardware FMA sees a difference (see
    /// `glimit_runtime::fused`).
    fn fused(&self, a: Id, b: Id, sub: bool) -> Option<String> {
        if !self.p.fuse {
            return None;
        }
        let product = |id: Id| match self.p.g.node(id) {
            Node::Mul(x, y) if self.names[id.0 as usize].is_none() => Some((x, y)),
            _ => None,
        };
        let (x, y, z) = match (product(b), product(a)) {
            (Some((x, y)), _) if sub => (self.negated(x), self.expr(y).0, self.expr(a).0),
            (Some((x, y)), _) => (self.expr(x).0, self.expr(y).0, self.expr(a).0),
            (None, Some((x, y))) if sub => (self.expr(x).0, self.expr(y).0, self.negated(b)),
            (None, Some((x, y))) => (self.expr(x).0, self.expr(y).0, self.expr(b).0),
            (None, None) => return None,
        };
        let f = match self.p.scalar {
            ScalarType::F64 => "fma",
            ScalarType::F32 => "fmaf",
        };
        Some(format!("{f}({x}, {y}, {z})"))
    }

    /// The text of `-id`: a literal takes the sign, a negation drops it.
    fn negated(&self, id: Id) -> String {
        if self.names[id.0 as usize].is_none() {
            match self.p.g.node(id) {
                Node::Const(bits) => return self.p.literal(-f64::from_bits(bits)).0,
                Node::Neg(a) => return self.expr(a).0,
                _ => {}
            }
        }
        let (e, prec) = self.expr(id);
        if prec >= UNARY && !e.starts_with('-') {
            format!("-{e}")
        } else {
            format!("-({e})")
        }
    }

    /// `a op b`, parenthesised so that the evaluation order is exactly the graph's: the left
    /// operand may share the operator's precedence (left associativity), the right may not.
    fn binary(&self, a: Id, op: &str, b: Id, prec: u8) -> String {
        let (ea, pa) = self.expr(a);
        let (eb, pb) = self.expr(b);
        let ea = if pa < prec { format!("({ea})") } else { ea };
        let eb = if pb <= prec && pb != UNARY {
            format!("({eb})")
        } else {
            eb
        };
        format!("{ea} {op} {eb}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn printer<'a>(g: &'a Graph, fields: &'a [String]) -> Printer<'a> {
        Printer {
            g,
            fields,
            scalar: ScalarType::F64,
            fuse: false,
        }
    }

    #[test]
    fn shared_nodes_get_a_let_and_order_is_preserved() {
        let mut g = Graph::new();
        let (x, y, z) = (g.param(0), g.param(1), g.param(2));
        let xy = g.mul(x, y);
        let s = g.add(xy, z);
        let t = g.sub(xy, s);
        let fields = vec!["x".to_string(), "y".to_string(), "z".to_string()];
        let m = Mat {
            rows: 1,
            cols: 3,
            e: vec![s, t, g.constant(0.0)],
        };
        let code = printer(&g, &fields).body(&[("m", &m)]);
        assert_eq!(
            code,
            "const M: ::glimit::__private::nalgebra::SMatrix<f64, 1, 3> = \
             ::glimit::__private::from_columns([[0.0; 1]; 3]);\nlet mut m = M;\n\
             let t0 = self.x * self.y;\nlet t1 = self.z + t0;\n\
             m.data.0[0][0] = t1;\nm.data.0[1][0] = t0 - t1;\n"
        );
    }

    #[test]
    fn entries_go_in_storage_order_and_shared_values_together() {
        let mut g = Graph::new();
        let (x, y, z) = (g.param(0), g.param(1), g.param(2));
        let xy = g.add(x, y);
        let yz = g.mul(y, z);
        let late = g.sub(x, z); // created first among the outputs below, needed last
        let a0 = g.mul(xy, z);
        let a1 = g.add(yz, x);
        let fields = vec!["x".to_string(), "y".to_string(), "z".to_string()];
        // m = [[a0, late], [a1, 0]]; n's first column repeats m's.
        let m = Mat {
            rows: 2,
            cols: 2,
            e: vec![a0, late, a1, g.constant(0.0)],
        };
        let n = Mat {
            rows: 2,
            cols: 1,
            e: vec![a0, a1],
        };
        let code = printer(&g, &fields).update(&[("m", &m), ("n", &n)]);
        assert_eq!(
            code,
            "let t0 = self.z * (self.x + self.y);\n\
             let t1 = self.x + self.y * self.z;\n\
             m.data.0[0][0] = t0;\nm.data.0[0][1] = t1;\n\
             n.data.0[0][0] = t0;\nn.data.0[0][1] = t1;\n\
             m.data.0[1][0] = self.x - self.z;\n"
        );
    }

    #[test]
    fn products_added_once_become_fma() {
        let mut g = Graph::new();
        let (x, y, z) = (g.param(0), g.param(1), g.param(2));
        let xy = g.mul(x, y);
        let e0 = g.add(z, xy);
        let k = g.constant(-2.0);
        let kx = g.mul(k, x);
        let e1 = g.sub(z, kx); // folded to z + 2 x
        let xx = g.mul(x, x);
        let e4 = g.sub(z, xx);
        let yz = g.mul(y, z);
        let e2 = g.sub(yz, x);
        let xz = g.mul(x, z);
        let shared = g.add(xz, y);
        let e3 = g.mul(shared, xz); // xz is used twice: it gets a `let`, not an fma
        let fields = vec!["x".to_string(), "y".to_string(), "z".to_string()];
        let m = Mat {
            rows: 1,
            cols: 5,
            e: vec![e0, e1, e2, e3, e4],
        };
        let mut p = printer(&g, &fields);
        p.fuse = true;
        let code = p.body(&[("m", &m)]);
        for line in [
            "m.data.0[0][0] = fma(self.x, self.y, self.z);",
            "m.data.0[1][0] = fma(self.x, 2.0, self.z);",
            "m.data.0[2][0] = fma(self.y, self.z, -self.x);",
            "let t0 = self.x * self.z;",
            "m.data.0[3][0] = t0 * (self.y + t0);",
            "m.data.0[4][0] = fma(-self.x, self.x, self.z);",
        ] {
            assert!(code.contains(line), "{line} in\n{code}");
        }
        // Unfused, the same nodes print as the plain expressions.
        let code = printer(&g, &fields).body(&[("m", &m)]);
        assert!(!code.contains("fma"), "{code}");
        assert!(
            code.contains("m.data.0[4][0] = self.z - self.x * self.x;"),
            "{code}"
        );
    }

    #[test]
    fn right_operands_keep_their_parentheses() {
        let mut g = Graph::new();
        let (x, y, z) = (g.param(0), g.param(1), g.param(2));
        let yz = g.sub(y, z);
        let e = g.sub(x, yz);
        let xy = g.add(x, y);
        let f = g.mul(xy, z);
        let neg = g.neg(z);
        let h = g.div(x, neg);
        let fields = vec!["x".to_string(), "y".to_string(), "z".to_string()];
        let m = Mat {
            rows: 1,
            cols: 3,
            e: vec![e, f, h],
        };
        let code = printer(&g, &fields).body(&[("m", &m)]);
        assert!(
            code.contains("m.data.0[0][0] = self.x - (self.y - self.z);"),
            "{code}"
        );
        assert!(
            code.contains("m.data.0[1][0] = self.z * (self.x + self.y);"),
            "{code}"
        );
        assert!(
            code.contains("m.data.0[2][0] = -(self.x / self.z);"),
            "{code}"
        );
        let xz = g.mul(x, z);
        let n = g.neg(xz);
        let m = Mat {
            rows: 1,
            cols: 1,
            e: vec![n],
        };
        let code = printer(&g, &fields).body(&[("m", &m)]);
        assert!(
            code.contains("m.data.0[0][0] = -self.x * self.z;"),
            "{code}"
        );
    }
}
