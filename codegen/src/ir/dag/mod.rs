//! The expression DAG that every scene's equations live in.
//!
//! Nodes are hash-consed, so equal subexpressions are one node (common-subexpression
//! elimination comes for free), and every constructor simplifies: constants fold, `x + 0`,
//! `x * 1`, `x * 0` and double negations disappear, and negations are pulled outward so that
//! `a + (-b)` becomes `a - b`. Children always have smaller ids than their parents, so id order
//! is a topological order. Emission and the run-time interpreter both walk this one structure.

use crate::ir::index::IndexVec;
use std::collections::HashMap;

crate::newtype_index!(
    /// A node of a [`Dag`]; children have smaller ids than their parents.
    Id
);

/// Elementary functions available in expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    Sqrt,
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Tanh,
    Sinh,
    Cosh,
    Atan,
    Abs,
    /// -1, 0 or 1.
    Sign,
    /// Heaviside: 1 for x >= 0, else 0.
    Step,
}

impl Func {
    pub const ALL: [Func; 13] = [
        Func::Sqrt,
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Exp,
        Func::Ln,
        Func::Tanh,
        Func::Sinh,
        Func::Cosh,
        Func::Atan,
        Func::Abs,
        Func::Sign,
        Func::Step,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Func::Sqrt => "sqrt",
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Tanh => "tanh",
            Func::Sinh => "sinh",
            Func::Cosh => "cosh",
            Func::Atan => "atan",
            Func::Abs => "abs",
            Func::Sign => "sign",
            Func::Step => "heaviside",
        }
    }

    /// The function's value, as the generated code and the run-time twin compute it.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sqrt => x.sqrt(),
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Tanh => x.tanh(),
            Func::Sinh => x.sinh(),
            Func::Cosh => x.cosh(),
            Func::Atan => x.atan(),
            Func::Abs => x.abs(),
            Func::Sign => sign(x),
            Func::Step => heaviside(x),
        }
    }
}

/// Sign with `sign(0) = 0` (and NaN kept).
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

/// Heaviside step with `H(0) = 1`: a step load at `t0` is on from `t0` itself.
pub fn heaviside(x: f64) -> f64 {
    if x >= 0.0 { 1.0 } else { 0.0 }
}

/// A leaf or an operation. Constants are stored as bits so nodes hash.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    Const(u64),
    Time,
    State(u32),
    Input(u32),
    /// An unknown of the equation solver (bond efforts and flows, time derivatives); none
    /// survives into a finished scene.
    Var(u32),
    Neg(Id),
    Add(Id, Id),
    Sub(Id, Id),
    Mul(Id, Id),
    Div(Id, Id),
    Powi(Id, i32),
    Pow(Id, Id),
    Func(Func, Id),
    Max(Id, Id),
    Min(Id, Id),
}

impl Node {
    /// The children of a node, in order.
    pub fn children(&self) -> impl Iterator<Item = Id> {
        let (a, b) = match *self {
            Node::Const(_) | Node::Time | Node::State(_) | Node::Input(_) | Node::Var(_) => {
                (None, None)
            }
            Node::Neg(a) | Node::Powi(a, _) | Node::Func(_, a) => (Some(a), None),
            Node::Add(a, b)
            | Node::Sub(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Pow(a, b)
            | Node::Max(a, b)
            | Node::Min(a, b) => (Some(a), Some(b)),
        };
        a.into_iter().chain(b)
    }

    pub fn is_leaf(&self) -> bool {
        matches!(
            self,
            Node::Const(_) | Node::Time | Node::State(_) | Node::Input(_) | Node::Var(_)
        )
    }
}

/// Evaluates one operation on already computed child values. The one definition of each
/// operation's arithmetic, shared by constant folding and the run-time interpreter.
pub fn apply(node: &Node, val: impl Fn(Id) -> f64) -> f64 {
    match *node {
        Node::Const(bits) => f64::from_bits(bits),
        Node::Time | Node::State(_) | Node::Input(_) | Node::Var(_) => f64::NAN,
        Node::Neg(a) => -val(a),
        Node::Add(a, b) => val(a) + val(b),
        Node::Sub(a, b) => val(a) - val(b),
        Node::Mul(a, b) => val(a) * val(b),
        Node::Div(a, b) => val(a) / val(b),
        Node::Powi(a, n) => powi(val(a), n),
        Node::Pow(a, b) => val(a).powf(val(b)),
        Node::Func(f, a) => f.apply(val(a)),
        Node::Max(a, b) => val(a).max(val(b)),
        Node::Min(a, b) => val(a).min(val(b)),
    }
}

/// Integer power by repeated multiplication, the same sequence the emitter writes out.
pub fn powi(x: f64, n: i32) -> f64 {
    let mut acc = 1.0;
    for _ in 0..n.unsigned_abs() {
        acc *= x;
    }
    if n < 0 { 1.0 / acc } else { acc }
}

thread_local! {
    static STEPS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// Adds `n` to this thread's count of dependency-query work.
fn count_steps(n: u64) {
    STEPS.with(|c| c.set(c.get() + n));
}

/// The work done so far on this thread by [`Dag::depends_on`], [`Dag::depends_on_any`] and
/// [`Dag::depends_on_each`]: per query, one step per mark it clears (a node of the DAG) and one
/// per node it visits. For tests that a compile does work linear in its size (issue 15,
/// item 10) without timing it.
#[doc(hidden)]
pub fn dependency_steps() -> u64 {
    STEPS.with(|c| c.get())
}

#[derive(Clone, Debug, Default)]
pub struct Dag {
    nodes: IndexVec<Id, Node>,
    index: HashMap<Node, Id>,
}

impl Dag {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn node(&self, id: Id) -> Node {
        self.nodes[id]
    }

    pub fn nodes(&self) -> &IndexVec<Id, Node> {
        &self.nodes
    }

    fn intern(&mut self, n: Node) -> Id {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = self.nodes.push(n);
        self.index.insert(n, id);
        id
    }

    pub fn constant(&mut self, v: f64) -> Id {
        // One zero: -0.0 and 0.0 are the same constant.
        let v = if v == 0.0 { 0.0 } else { v };
        self.intern(Node::Const(v.to_bits()))
    }

    pub fn time(&mut self) -> Id {
        self.intern(Node::Time)
    }

    pub fn state(&mut self, i: usize) -> Id {
        self.intern(Node::State(i as u32))
    }

    pub fn input(&mut self, i: usize) -> Id {
        self.intern(Node::Input(i as u32))
    }

    pub fn var(&mut self, i: usize) -> Id {
        self.intern(Node::Var(i as u32))
    }

    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.nodes[id] {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    fn is_const(&self, id: Id, v: f64) -> bool {
        self.as_const(id) == Some(v)
    }

    fn fold(&mut self, n: Node) -> Id {
        let v = apply(&n, |c| self.as_const(c).unwrap_or(f64::NAN));
        self.constant(v)
    }

    fn all_const(&self, n: &Node) -> bool {
        n.children().all(|c| self.as_const(c).is_some())
    }

    pub fn neg(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Const(_) => self.fold(Node::Neg(a)),
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.sub(y, x),
            _ => self.intern(Node::Neg(a)),
        }
    }

    pub fn add(&mut self, a: Id, b: Id) -> Id {
        // Operands keep their order, so a sum built left to right is emitted as the plain
        // chain `a + b + c` (floating-point addition is not associative).
        let n = Node::Add(a, b);
        if self.all_const(&n) {
            return self.fold(n);
        }
        if self.is_const(a, 0.0) {
            return b;
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if let Node::Neg(y) = self.node(b) {
            return self.sub(a, y);
        }
        if let Node::Neg(x) = self.node(a) {
            return self.sub(b, x);
        }
        if let Some((k, x)) = self.like_terms(a, b) {
            let k = self.constant(k.0 + k.1);
            return self.mul(k, x);
        }
        self.intern(n)
    }

    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let n = Node::Sub(a, b);
        if self.all_const(&n) {
            return self.fold(n);
        }
        if a == b {
            return self.constant(0.0);
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if self.is_const(a, 0.0) {
            return self.neg(b);
        }
        if let Node::Neg(y) = self.node(b) {
            return self.add(a, y);
        }
        if let Node::Neg(x) = self.node(a) {
            // -x - b = -(x + b)
            let s = self.add(x, b);
            return self.neg(s);
        }
        if let Some((k, x)) = self.like_terms(a, b) {
            let k = self.constant(k.0 - k.1);
            return self.mul(k, x);
        }
        self.intern(n)
    }

    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        // Constants go left, so `c * x` and `x * c` are one node.
        let (a, b) = match (self.as_const(a), self.as_const(b)) {
            (None, Some(_)) => (b, a),
            (Some(_), Some(_)) | (None, None) => (a.min(b), a.max(b)),
            _ => (a, b),
        };
        let n = Node::Mul(a, b);
        if self.all_const(&n) {
            return self.fold(n);
        }
        if let Some(c) = self.as_const(a) {
            if c == 0.0 {
                return a;
            }
            if c == 1.0 {
                return b;
            }
            if c == -1.0 {
                return self.neg(b);
            }
            // Negative factors become negations, which sums absorb (`a + -2 x` is `a - 2 x`).
            if c < 0.0 {
                let k = self.constant(-c);
                let m = self.mul(k, b);
                return self.neg(m);
            }
            match self.node(b) {
                // c1 * (c2 * x) = (c1 c2) * x
                Node::Mul(c2, x) if self.as_const(c2).is_some() => {
                    let k = self.mul(a, c2);
                    return self.mul(k, x);
                }
                Node::Neg(x) => {
                    let k = self.neg(a);
                    return self.mul(k, x);
                }
                _ => {}
            }
        }
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), Node::Neg(y)) => return self.mul(x, y),
            (Node::Neg(x), _) => {
                let m = self.mul(x, b);
                return self.neg(m);
            }
            (_, Node::Neg(y)) => {
                let m = self.mul(a, y);
                return self.neg(m);
            }
            _ => {}
        }
        self.intern(n)
    }

    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let n = Node::Div(a, b);
        if self.all_const(&n) {
            return self.fold(n);
        }
        if self.is_const(a, 0.0) {
            return a;
        }
        if self.is_const(b, 1.0) {
            return a;
        }
        if self.is_const(b, -1.0) {
            return self.neg(a);
        }
        if let Node::Neg(x) = self.node(a) {
            let d = self.div(x, b);
            return self.neg(d);
        }
        // Dividing by a constant is multiplying by its reciprocal: cheaper, and the factor
        // folds with others.
        if let Some(c) = self.as_const(b) {
            let r = self.constant(1.0 / c);
            return self.mul(r, a);
        }
        self.intern(n)
    }

    /// `(c1, c2, x)` when `a = c1 x` and `b = c2 x` (a bare `x` has factor 1), so sums of
    /// like terms fold: `v - 0.75 v = 0.25 v`.
    fn like_terms(&self, a: Id, b: Id) -> Option<((f64, f64), Id)> {
        let split = |id: Id| match self.node(id) {
            Node::Mul(c, x) if self.as_const(c).is_some() => (self.as_const(c).unwrap_or(1.0), x),
            _ => (1.0, id),
        };
        let ((ca, xa), (cb, xb)) = (split(a), split(b));
        (xa == xb && self.as_const(xa).is_none()).then_some(((ca, cb), xa))
    }

    pub fn powi(&mut self, a: Id, n: i32) -> Id {
        match n {
            0 => self.constant(1.0),
            1 => a,
            _ => self.folded(Node::Powi(a, n)),
        }
    }

    pub fn pow(&mut self, a: Id, b: Id) -> Id {
        if let Some(e) = self.as_const(b)
            && e.fract() == 0.0
            && e.abs() <= 16.0
        {
            return self.powi(a, e as i32);
        }
        self.folded(Node::Pow(a, b))
    }

    /// A node that folds when all its children are constants.
    fn folded(&mut self, n: Node) -> Id {
        if self.all_const(&n) {
            self.fold(n)
        } else {
            self.intern(n)
        }
    }

    pub fn func(&mut self, f: Func, a: Id) -> Id {
        self.folded(Node::Func(f, a))
    }

    pub fn max(&mut self, a: Id, b: Id) -> Id {
        if a == b {
            a
        } else {
            self.folded(Node::Max(a.min(b), a.max(b)))
        }
    }

    pub fn min(&mut self, a: Id, b: Id) -> Id {
        if a == b {
            a
        } else {
            self.folded(Node::Min(a.min(b), a.max(b)))
        }
    }

    /// Sum of terms, skipping zeros (an empty sum is 0).
    pub fn sum(&mut self, terms: impl IntoIterator<Item = Id>) -> Id {
        let mut acc: Option<Id> = None;
        for t in terms {
            acc = Some(match acc {
                None => t,
                Some(a) => self.add(a, t),
            });
        }
        acc.unwrap_or_else(|| self.constant(0.0))
    }
}

mod diff;
mod query;

#[cfg(test)]
mod tests;
