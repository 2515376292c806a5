//! The expression DAG: hash-consed scalar nodes with constant folding.
//!
//! Guarantees, by construction:
//! - **Hash-consing**: building the same node twice returns the same [`Id`], so common
//!   subexpressions are shared (CSE is free); commutative operands are put in id order first.
//! - **Topological ids**: a node's children always have smaller ids (egg's `RecExpr`
//!   invariant), so emitting in id order is a valid schedule.
//! - **Folding while building**: constant operands fold, and the identities of 0, 1 and
//!   negation are applied before interning (the rules are listed on each builder method and
//!   tested one by one below). Constants are interned by bit pattern with -0.0 normalised.
//!
//! Dead nodes are never emitted: [`Graph::reachable`] gives the nodes an output needs.

use std::collections::HashMap;

/// Whether `-(a - b)` is rewritten `b - a`. Off: a kept negation folds into the products
/// and sums that use it (`(-a) b = -(a b)`, `x + (-y) = x - y`), while `b - a` would be a
/// second subtraction next to `a - b` (the skew matrices of eq. 8 need both signs).
const SWAP_NEGATED_SUB: bool = false;

/// A node id; children have smaller ids than their parents.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

/// A runtime trigonometric function of an azimuth (folded when the azimuth is a number).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Trig {
    /// sin of degrees, with the exact quadrant reduction of `glimit::trig`.
    SinDeg,
    /// cos of degrees.
    CosDeg,
    /// sin of radians.
    SinRad,
    /// cos of radians.
    CosRad,
}

impl Trig {
    /// The function, by the one implementation shared with the runtime.
    pub fn eval(self, x: f64) -> f64 {
        use glimit_runtime::trig::{cos_deg, cos_rad, sin_deg, sin_rad};
        match self {
            Trig::SinDeg => sin_deg(x),
            Trig::CosDeg => cos_deg(x),
            Trig::SinRad => sin_rad(x),
            Trig::CosRad => cos_rad(x),
        }
    }

    /// The runtime function's name under `::glimit::__private`.
    pub fn name(self) -> &'static str {
        match self {
            Trig::SinDeg => "sin_deg",
            Trig::CosDeg => "cos_deg",
            Trig::SinRad => "sin_rad",
            Trig::CosRad => "cos_rad",
        }
    }
}

/// One scalar expression node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, by `f64::to_bits` (never NaN, -0.0 normalised to 0.0).
    Const(u64),
    /// The runtime parameter with this index (a field of the struct).
    Param(u32),
    /// `-a`.
    Neg(Id),
    /// `a + b`.
    Add(Id, Id),
    /// `a - b`.
    Sub(Id, Id),
    /// `a * b`.
    Mul(Id, Id),
    /// `a / b`.
    Div(Id, Id),
    /// A trigonometric function of a runtime azimuth.
    Trig(Trig, Id),
}

impl Node {
    /// The children, in order.
    pub fn children(&self) -> impl Iterator<Item = Id> {
        let (a, b) = match *self {
            Node::Const(_) | Node::Param(_) => (None, None),
            Node::Neg(a) | Node::Trig(_, a) => (Some(a), None),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => {
                (Some(a), Some(b))
            }
        };
        a.into_iter().chain(b)
    }
}

/// Operation counts of a set of nodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Divisions.
    pub divs: usize,
    /// Negations that cost an instruction (a negated product with a literal factor is printed
    /// as a product with the negative literal and not counted).
    pub negs: usize,
    /// Trigonometric calls.
    pub trigs: usize,
}

/// The DAG: nodes in topological order and the memo table that hash-conses them.
#[derive(Clone, Debug)]
pub struct Graph {
    nodes: Vec<Node>,
    memo: HashMap<Node, Id>,
    /// When false, no folding and no sharing: every operation makes a new node. Used only to
    /// count what a plain evaluation of the same algebra costs.
    optimize: bool,
    /// Set when folding a constant gave a non-finite value.
    overflowed: bool,
}

impl Default for Graph {
    fn default() -> Self {
        Graph::new()
    }
}

impl Graph {
    /// An empty, optimizing graph.
    pub fn new() -> Graph {
        Graph {
            nodes: Vec::new(),
            memo: HashMap::new(),
            optimize: true,
            overflowed: false,
        }
    }

    /// A graph that neither folds nor shares (for operation counts of the plain algebra).
    pub fn plain() -> Graph {
        Graph {
            optimize: false,
            ..Graph::new()
        }
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id.0 as usize]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether some constant folded to a non-finite value.
    pub fn overflowed(&self) -> bool {
        self.overflowed
    }

    fn intern(&mut self, node: Node) -> Id {
        if self.optimize
            && let Some(&id) = self.memo.get(&node)
        {
            return id;
        }
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node);
        if self.optimize {
            self.memo.insert(node, id);
        }
        id
    }

    /// The value of a constant node.
    pub fn value(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn is(&self, id: Id, x: f64) -> bool {
        self.optimize && self.value(id) == Some(x)
    }

    /// A constant. -0.0 is normalised to 0.0; a non-finite value marks the graph overflowed
    /// (and is stored as 0 so that building can go on to report the error).
    pub fn constant(&mut self, x: f64) -> Id {
        let x = if x.is_finite() {
            if x == 0.0 { 0.0 } else { x }
        } else {
            self.overflowed = true;
            0.0
        };
        self.intern(Node::Const(x.to_bits()))
    }

    /// The runtime parameter with index `index`.
    pub fn param(&mut self, index: u32) -> Id {
        self.intern(Node::Param(index))
    }

    fn negated(&self, id: Id) -> Option<Id> {
        match self.node(id) {
            Node::Neg(a) if self.optimize => Some(a),
            _ => None,
        }
    }

    /// `-a`. Rules: `-c` folds; `-(-a) = a` (and `-(a - b) = b - a` when
    /// [`SWAP_NEGATED_SUB`] is on).
    pub fn neg(&mut self, a: Id) -> Id {
        if self.optimize {
            if let Some(x) = self.value(a) {
                return self.constant(-x);
            }
            match self.node(a) {
                Node::Neg(x) => return x,
                Node::Sub(x, y) if SWAP_NEGATED_SUB => return self.sub(y, x),
                _ => {}
            }
        }
        self.intern(Node::Neg(a))
    }

    /// `a + b`. Rules: constants fold; `0 + a = a`; `a + (-b) = a - b`; `(-a) + b = b - a`;
    /// operands in id order.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        if self.optimize {
            if let (Some(x), Some(y)) = (self.value(a), self.value(b)) {
                return self.constant(x + y);
            }
            if self.is(a, 0.0) {
                return b;
            }
            if self.is(b, 0.0) {
                return a;
            }
            if let Some(nb) = self.negated(b) {
                return self.sub(a, nb);
            }
            if let Some(na) = self.negated(a) {
                return self.sub(b, na);
            }
            // `a + c` with c < 0 is `a - |c|`, which reads better and costs the same.
            for (c, other) in [(b, a), (a, b)] {
                if let Some(x) = self.value(c).filter(|x| *x < 0.0) {
                    let pos = self.constant(-x);
                    return self.sub(other, pos);
                }
            }
            let (a, b) = if a <= b { (a, b) } else { (b, a) };
            return self.intern(Node::Add(a, b));
        }
        self.intern(Node::Add(a, b))
    }

    /// `a - b`. Rules: constants fold; `a - 0 = a`; `0 - b = -b`; `a - a = 0`;
    /// `a - (-b) = a + b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        if self.optimize {
            if let (Some(x), Some(y)) = (self.value(a), self.value(b)) {
                return self.constant(x - y);
            }
            if self.is(b, 0.0) {
                return a;
            }
            if self.is(a, 0.0) {
                return self.neg(b);
            }
            if a == b {
                return self.constant(0.0);
            }
            if let Some(nb) = self.negated(b) {
                return self.add(a, nb);
            }
            // `a - c` with c < 0 is `a + |c|`.
            if let Some(x) = self.value(b).filter(|x| *x < 0.0) {
                let pos = self.constant(-x);
                return self.add(a, pos);
            }
        }
        self.intern(Node::Sub(a, b))
    }

    /// `a * b`. Rules: constants fold; `0 * a = 0`; `1 * a = a`; `-1 * a = -a`;
    /// `(-a) * (-b) = a * b`; `(-a) * b = -(a * b)`; operands in id order.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if self.optimize {
            if let (Some(x), Some(y)) = (self.value(a), self.value(b)) {
                return self.constant(x * y);
            }
            if self.is(a, 0.0) || self.is(b, 0.0) {
                return self.constant(0.0);
            }
            if self.is(a, 1.0) {
                return b;
            }
            if self.is(b, 1.0) {
                return a;
            }
            if self.is(a, -1.0) {
                return self.neg(b);
            }
            if self.is(b, -1.0) {
                return self.neg(a);
            }
            match (self.negated(a), self.negated(b)) {
                (Some(x), Some(y)) => return self.mul(x, y),
                (Some(x), None) => {
                    let p = self.mul(x, b);
                    return self.neg(p);
                }
                (None, Some(y)) => {
                    let p = self.mul(a, y);
                    return self.neg(p);
                }
                (None, None) => {}
            }
            // A negative constant factor becomes a negation of the positive one, so that
            // `-2 x` and `2 x` share their product.
            for (c, other) in [(a, b), (b, a)] {
                if let Some(x) = self.value(c)
                    && x < 0.0
                {
                    let pos = self.constant(-x);
                    let p = self.mul(pos, other);
                    return self.neg(p);
                }
            }
            let (a, b) = if a <= b { (a, b) } else { (b, a) };
            return self.intern(Node::Mul(a, b));
        }
        self.intern(Node::Mul(a, b))
    }

    /// `a / b`. Rules: constants fold (b != 0); `0 / b = 0`; `a / 1 = a`; `a / -1 = -a`;
    /// `a / (-b) = (-a) / b = -(a / b)`;
    /// `a / c = a * (1/c)` is *not* applied (it would change the last bit).
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        if self.optimize {
            if let (Some(x), Some(y)) = (self.value(a), self.value(b))
                && y != 0.0
            {
                return self.constant(x / y);
            }
            if self.is(a, 0.0) {
                return self.constant(0.0);
            }
            if self.is(b, 1.0) {
                return a;
            }
            if self.is(b, -1.0) {
                return self.neg(a);
            }
            if let Some(nb) = self.negated(b) {
                let q = self.div(a, nb);
                return self.neg(q);
            }
            if let Some(na) = self.negated(a) {
                let q = self.div(na, b);
                return self.neg(q);
            }
        }
        self.intern(Node::Div(a, b))
    }

    /// A trigonometric function; folds on a constant argument.
    pub fn trig(&mut self, f: Trig, a: Id) -> Id {
        if let Some(x) = self.value(a) {
            return self.constant(f.eval(x));
        }
        self.intern(Node::Trig(f, a))
    }

    /// Evaluates a node with the given parameter values.
    #[cfg(test)]
    pub fn eval(&self, id: Id, params: &[f64]) -> f64 {
        let mut values = vec![0.0; id.0 as usize + 1];
        for i in 0..=id.0 as usize {
            let v = |x: Id| values[x.0 as usize];
            values[i] = match self.nodes[i] {
                Node::Const(bits) => f64::from_bits(bits),
                Node::Param(p) => params[p as usize],
                Node::Neg(a) => -v(a),
                Node::Add(a, b) => v(a) + v(b),
                Node::Sub(a, b) => v(a) - v(b),
                Node::Mul(a, b) => v(a) * v(b),
                Node::Div(a, b) => v(a) / v(b),
                Node::Trig(f, a) => f.eval(v(a)),
            };
        }
        values[id.0 as usize]
    }

    /// Marks every node the `roots` depend on; `mask[i]` is true for node `i`.
    pub fn reachable(&self, roots: impl IntoIterator<Item = Id>) -> Vec<bool> {
        let mut mask = vec![false; self.nodes.len()];
        for r in roots {
            mask[r.0 as usize] = true;
        }
        for i in (0..self.nodes.len()).rev() {
            if mask[i] {
                for c in self.nodes[i].children() {
                    mask[c.0 as usize] = true;
                }
            }
        }
        mask
    }

    /// The operations of the nodes in `mask`.
    pub fn count(&self, mask: &[bool]) -> OpCount {
        let mut n = OpCount::default();
        for (node, _) in self.nodes.iter().zip(mask).filter(|(_, m)| **m) {
            match node {
                Node::Add(..) | Node::Sub(..) => n.adds += 1,
                Node::Mul(..) => n.muls += 1,
                Node::Div(..) => n.divs += 1,
                // -(c * x) is printed as (-c) * x: a negative literal, no operation.
                Node::Neg(a) => {
                    let literal =
                        matches!(self.node(*a), Node::Mul(l, _) if self.value(l).is_some());
                    if !literal {
                        n.negs += 1;
                    }
                }
                Node::Trig(..) => n.trigs += 1,
                Node::Const(_) | Node::Param(_) => {}
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Graph, Id, Id) {
        let mut g = Graph::new();
        let x = g.param(0);
        let y = g.param(1);
        (g, x, y)
    }

    #[test]
    fn the_same_node_is_interned_once() {
        let (mut g, x, y) = setup();
        let a = g.mul(x, y);
        let b = g.mul(y, x);
        assert_eq!(a, b, "commutative operands are ordered");
        let n = g.len();
        g.add(a, x);
        g.add(x, b);
        assert_eq!(g.len(), n + 1);
    }

    #[test]
    fn children_are_older_than_parents() {
        let (mut g, x, y) = setup();
        let a = g.add(x, y);
        let b = g.mul(a, x);
        let c = g.div(b, a);
        for id in [a, b, c] {
            assert!(g.node(id).children().all(|ch| ch < id));
        }
    }

    #[test]
    fn rules() {
        let (mut g, x, y) = setup();
        let (zero, one, m1, two) = (
            g.constant(0.0),
            g.constant(1.0),
            g.constant(-1.0),
            g.constant(2.0),
        );
        let three = g.constant(3.0);
        let nx = g.neg(x);
        let ny = g.neg(y);
        let table: Vec<(&str, Id, Id)> = vec![
            ("c + c folds", g.add(one, two), three),
            ("0 + x = x", g.add(zero, x), x),
            ("x + 0 = x", g.add(x, zero), x),
            ("x - 0 = x", g.sub(x, zero), x),
            ("0 - x = -x", g.sub(zero, x), nx),
            ("x - x = 0", g.sub(x, x), zero),
            ("x * 0 = 0", g.mul(x, zero), zero),
            ("x * 1 = x", g.mul(x, one), x),
            ("x * -1 = -x", g.mul(x, m1), nx),
            ("-(-x) = x", g.neg(nx), x),
            ("-c folds", g.neg(two), g.constant(-2.0)),
            ("0 / x = 0", g.div(zero, x), zero),
            ("x / 1 = x", g.div(x, one), x),
            ("x / -1 = -x", g.div(x, m1), nx),
        ];
        for (rule, got, want) in table {
            assert_eq!(got, want, "{rule}");
        }
        let xy = g.mul(x, y);
        let nxy = g.neg(xy);
        assert_eq!(g.mul(nx, ny), xy, "(-x)(-y) = xy");
        assert_eq!(g.mul(nx, y), nxy, "(-x) y = -(xy)");
        let x_minus_y = g.sub(x, y);
        assert_eq!(g.add(x, ny), x_minus_y, "x + (-y) = x - y");
        assert_eq!(g.sub(x, ny), g.add(x, y), "x - (-y) = x + y");
        let kept = g.neg(x_minus_y);
        assert_eq!(
            g.node(kept),
            Node::Neg(x_minus_y),
            "-(x - y) stays a negation"
        );
        let z = g.param(2);
        let z_minus = g.sub(z, x_minus_y);
        assert_eq!(g.add(z, kept), z_minus, "... that folds into a sum");
        let x_plus_two = g.add(x, two);
        let m2 = g.constant(-2.0);
        assert_eq!(g.sub(x, m2), x_plus_two, "x - (-2) = x + 2");
        let x_minus_two = g.sub(x, two);
        assert_eq!(g.add(x, m2), x_minus_two, "x + (-2) = x - 2");
        let two_x = g.mul(two, x);
        let mtwo = g.constant(-2.0);
        let neg_two_x = g.neg(two_x);
        assert_eq!(g.mul(mtwo, x), neg_two_x, "(-2) x = -(2 x)");
    }

    #[test]
    fn negative_zero_is_zero_and_overflow_is_flagged() {
        let mut g = Graph::new();
        assert_eq!(g.constant(-0.0), g.constant(0.0));
        assert!(!g.overflowed());
        let big = g.constant(1e300);
        g.mul(big, big);
        assert!(g.overflowed());
    }

    #[test]
    fn trig_folds_with_the_runtime_implementation() {
        let mut g = Graph::new();
        let ninety = g.constant(90.0);
        let s = g.trig(Trig::SinDeg, ninety);
        assert_eq!(g.value(s), Some(1.0));
        let p = g.param(0);
        let c = g.trig(Trig::CosDeg, p);
        assert_eq!(g.eval(c, &[180.0]), -1.0);
    }

    #[test]
    fn plain_graphs_neither_fold_nor_share() {
        let mut g = Graph::plain();
        let x = g.param(0);
        let zero = g.constant(0.0);
        let a = g.mul(x, zero);
        let b = g.mul(x, zero);
        assert_ne!(a, b);
        let mask = g.reachable([a, b]);
        assert_eq!(g.count(&mask).muls, 2);
    }

    #[test]
    fn reachable_skips_dead_nodes() {
        let (mut g, x, y) = setup();
        let live = g.add(x, y);
        let dead = g.mul(x, y);
        let mask = g.reachable([live]);
        assert!(mask[live.0 as usize] && !mask[dead.0 as usize]);
        assert_eq!(
            g.count(&mask),
            OpCount {
                adds: 1,
                ..OpCount::default()
            }
        );
    }
}
