//! Stage 5: one method's outputs lowered for printing, as a new graph. Two rewrites, both
//! exact in IEEE arithmetic and both decided here rather than in the printer:
//!
//! - **FMA contraction.** A product used once, by a sum, becomes a fused node with the
//!   sum's operands in their order: `a + x y` is [`Node::AddMul`], `a - x y`
//!   [`Node::SubMul`], `x y + b` [`Node::MulAdd`], `x y - b` [`Node::MulSub`] (the right
//!   operand preferred: sums accumulate to the left). Printed `fma(x, y, z)`
//!   (`glimit_runtime::fused`): one instruction with one rounding where the target has FMA,
//!   otherwise the same arithmetic as the sum it replaces.
//! - **Sign placement.** `-(x y)` with the product used once becomes `x (-c)` when a factor
//!   is a literal `c` (which takes the sign for free), else `(-x) y`, the sign going down the
//!   left factors: what `-x * y` means in Rust.
//!
//! "Used once" counts the uses within the method (its live nodes and its output entries),
//! so the result depends on the method, and the pass runs once per method.

use crate::graph::{Graph, Id, Node, OpCount};
use crate::sym::Mat;

/// A lowered method: its own graph (only what the outputs need, in topological order) and
/// the outputs over it.
pub struct Program {
    /// The nodes.
    pub g: Graph,
    /// The outputs, entry by entry, in the order given.
    pub outputs: Vec<Mat>,
}

impl Program {
    /// What the program runs: the operations of the nodes its computed (non-constant) entries
    /// reach, and how many of them are fused multiply-adds.
    pub fn cost(&self) -> (OpCount, usize) {
        let computed = self
            .outputs
            .iter()
            .flat_map(|m| m.e.iter().copied())
            .filter(|id| self.g.value(*id).is_none());
        let mask = self.g.reachable(computed);
        (self.g.count(&mask), self.g.fused(&mask))
    }
}

/// How often each node is used by the live nodes and the computed (non-constant) entries of
/// `outputs`, and which nodes are live.
pub fn uses(g: &Graph, outputs: &[&Mat]) -> (Vec<usize>, Vec<bool>) {
    let computed = |id: &&Id| g.value(**id).is_none();
    let mask = g.reachable(
        outputs
            .iter()
            .flat_map(|m| m.e.iter().filter(computed).copied()),
    );
    let mut uses = vec![0usize; g.len()];
    for (i, live) in mask.iter().enumerate() {
        if *live {
            for c in g.node(Id(i as u32)).children() {
                uses[c.0 as usize] += 1;
            }
        }
    }
    for m in outputs {
        for id in m.e.iter().filter(computed) {
            uses[id.0 as usize] += 1;
        }
    }
    (uses, mask)
}

struct Lowering<'g> {
    from: &'g Graph,
    uses: Vec<usize>,
    to: Graph,
    map: Vec<Option<Id>>,
}

impl Lowering<'_> {
    fn at(&self, id: Id) -> Id {
        self.map[id.0 as usize].expect("children are lowered before their parents")
    }

    /// `id` as a product used once here: its factors.
    fn product(&self, id: Id) -> Option<(Id, Id)> {
        match self.from.node(id) {
            Node::Mul(x, y) if self.uses[id.0 as usize] == 1 => Some((x, y)),
            _ => None,
        }
    }

    /// `-id` with the sign on its leftmost factor: a literal is negated, a negation dropped.
    fn negated(&mut self, id: Id) -> Id {
        let once = self.uses[id.0 as usize] == 1;
        match self.from.node(id) {
            Node::Const(bits) => self.to.push(Node::Const((-f64::from_bits(bits)).to_bits())),
            Node::Neg(a) => self.at(a),
            Node::Mul(x, y) if once && self.from.value(y).is_some() => {
                let (x, y) = (self.at(x), self.negated(y));
                self.to.push(Node::Mul(x, y))
            }
            Node::Mul(x, y) if once => {
                let x = self.negated(x);
                let y = self.at(y);
                self.to.push(Node::Mul(x, y))
            }
            Node::Div(x, y) if once => {
                let x = self.negated(x);
                let y = self.at(y);
                self.to.push(Node::Div(x, y))
            }
            _ => {
                let a = self.at(id);
                self.to.push(Node::Neg(a))
            }
        }
    }

    /// `a + b` (or `a - b`) as a fused node, if one operand is a product used once.
    fn fused(&mut self, a: Id, b: Id, sub: bool) -> Option<Id> {
        let node = match (self.product(b), self.product(a)) {
            (Some((x, y)), _) if sub => Node::SubMul(self.at(a), self.at(x), self.at(y)),
            (Some((x, y)), _) => Node::AddMul(self.at(a), self.at(x), self.at(y)),
            (None, Some((x, y))) if sub => Node::MulSub(self.at(x), self.at(y), self.at(b)),
            (None, Some((x, y))) => Node::MulAdd(self.at(x), self.at(y), self.at(b)),
            (None, None) => return None,
        };
        Some(self.to.push(node))
    }

    fn lower(&mut self, id: Id, fuse: bool) -> Id {
        let at = |l: &Self, x: Id| l.at(x);
        match self.from.node(id) {
            Node::Neg(a) if self.product(a).is_some() => self.negated(a),
            Node::Add(a, b) if fuse => match self.fused(a, b, false) {
                Some(f) => f,
                None => self.to.push(Node::Add(at(self, a), at(self, b))),
            },
            Node::Sub(a, b) if fuse => match self.fused(a, b, true) {
                Some(f) => f,
                None => self.to.push(Node::Sub(at(self, a), at(self, b))),
            },
            node => {
                let node = match node {
                    Node::Neg(a) => Node::Neg(at(self, a)),
                    Node::Add(a, b) => Node::Add(at(self, a), at(self, b)),
                    Node::Sub(a, b) => Node::Sub(at(self, a), at(self, b)),
                    Node::Mul(a, b) => Node::Mul(at(self, a), at(self, b)),
                    Node::Div(a, b) => Node::Div(at(self, a), at(self, b)),
                    Node::Trig(f, a) => Node::Trig(f, at(self, a)),
                    // Only this pass makes fused nodes; the algebra graph has none.
                    fused @ (Node::AddMul(..)
                    | Node::SubMul(..)
                    | Node::MulAdd(..)
                    | Node::MulSub(..)) => fused,
                    leaf @ (Node::Const(_) | Node::Param(_)) => leaf,
                };
                self.to.push(node)
            }
        }
    }
}

/// Lowers `outputs` (entries of `g`): sign placement always, FMA contraction when `fuse`.
pub fn lower(g: &Graph, outputs: &[&Mat], fuse: bool) -> Program {
    let (uses, live) = uses(g, outputs);
    let mut needed = live;
    for m in outputs {
        for id in &m.e {
            needed[id.0 as usize] = true;
        }
    }
    let mut l = Lowering {
        from: g,
        uses,
        to: Graph::program(g),
        map: vec![None; g.len()],
    };
    for (i, _) in needed.iter().enumerate().filter(|(_, n)| **n) {
        let new = l.lower(Id(i as u32), fuse);
        l.map[i] = Some(new);
    }
    let outputs = outputs
        .iter()
        .map(|m| Mat {
            rows: m.rows,
            cols: m.cols,
            e: m.e.iter().map(|id| l.at(*id)).collect(),
        })
        .collect();
    Program { g: l.to, outputs }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(e: Vec<Id>) -> Mat {
        Mat {
            rows: 1,
            cols: e.len(),
            e,
        }
    }

    #[test]
    fn products_used_once_by_a_sum_are_fused() {
        let mut g = Graph::new();
        let (x, y, z) = (g.param("x"), g.param("y"), g.param("z"));
        let xy = g.mul(x, y);
        let e0 = g.add(z, xy); // z + x y
        let yz = g.mul(y, z);
        let e1 = g.sub(yz, x); // y z - x
        let xx = g.mul(x, x);
        let e2 = g.sub(z, xx); // z - x x
        let xz = g.mul(x, z);
        let shared = g.add(xz, y);
        let e3 = g.mul(shared, xz); // x z is used twice: not fused
        let m = row(vec![e0, e1, e2, e3]);
        let p = lower(&g, &[&m], true);
        let h = &p.g;
        let [x, y, z] = [0, 1, 2].map(|i| {
            let i = h
                .params()
                .iter()
                .position(|n| n == ["x", "y", "z"][i])
                .unwrap();
            (0..h.len() as u32)
                .map(Id)
                .find(|id| h.node(*id) == Node::Param(i as u32))
                .unwrap()
        });
        let e = &p.outputs[0].e;
        assert_eq!(h.node(e[0]), Node::AddMul(z, x, y));
        assert_eq!(h.node(e[1]), Node::MulSub(y, z, x));
        assert_eq!(h.node(e[2]), Node::SubMul(z, x, x));
        assert!(matches!(h.node(e[3]), Node::Mul(..)), "{:?}", h.node(e[3]));
        let mask = h.reachable(e.iter().copied());
        assert_eq!(h.fused(&mask), 3);
        // Values whose products are exact, so that one rounding and two agree.
        for params in [[0.5, -3.0, 7.0], [0.25, 2.0, -1.5]] {
            for (old, new) in m.e.iter().zip(e) {
                assert_eq!(g.eval(*old, &params), h.eval(*new, &params));
            }
        }
        // Without contraction the sums stay sums.
        let plain = lower(&g, &[&m], false);
        let mask = plain.g.reachable(plain.outputs[0].e.iter().copied());
        assert_eq!(plain.g.fused(&mask), 0);
    }

    #[test]
    fn a_negated_product_takes_the_sign_on_its_left_factor() {
        let mut g = Graph::new();
        let (x, y) = (g.param("x"), g.param("y"));
        let two = g.constant(2.0);
        let two_x = g.mul(two, x);
        let e0 = g.neg(two_x); // -(x 2): the literal takes the sign
        let xy = g.mul(x, y);
        let e1 = g.neg(xy); // -(x y) = (-x) y
        let m = row(vec![e0, e1]);
        let p = lower(&g, &[&m], true);
        let h = &p.g;
        let e = &p.outputs[0].e;
        let Node::Mul(_, r) = h.node(e[0]) else {
            panic!("{:?}", h.node(e[0]))
        };
        assert_eq!(h.value(r), Some(-2.0));
        let Node::Mul(l, _) = h.node(e[1]) else {
            panic!("{:?}", h.node(e[1]))
        };
        assert!(matches!(h.node(l), Node::Neg(_)));
        let count = h.count(&h.reachable(e.iter().copied()));
        assert_eq!((count.muls, count.negs), (2, 1), "{count:?}");
        assert_eq!(h.eval(e[0], &[3.0, 5.0]), -6.0);
        assert_eq!(h.eval(e[1], &[3.0, 5.0]), -15.0);
    }
}
