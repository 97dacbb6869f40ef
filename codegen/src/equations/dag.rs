//! The expression DAG that every scene's equations live in.
//!
//! Nodes are hash-consed, so equal subexpressions are one node (common-subexpression
//! elimination comes for free), and every constructor simplifies: constants fold, `x + 0`,
//! `x * 1`, `x * 0` and double negations disappear, and negations are pulled outward so that
//! `a + (-b)` becomes `a - b`. Children always have smaller ids than their parents, so id order
//! is a topological order. Emission and the run-time interpreter both walk this one structure.

use std::collections::HashMap;

pub type Id = u32;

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
    nodes: Vec<Node>,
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
        self.nodes[id as usize]
    }

    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    fn intern(&mut self, n: Node) -> Id {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = self.nodes.len() as Id;
        self.nodes.push(n);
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
        match self.nodes[id as usize] {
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

    /// Rebuilds `id` with the leaves in `map` replaced, simplifying on the way.
    pub fn substitute(&mut self, id: Id, map: &HashMap<Id, Id>) -> Id {
        let mut memo: HashMap<Id, Id> = HashMap::new();
        self.subst_rec(id, map, &mut memo)
    }

    /// Substitutes into several roots sharing one memo table.
    pub fn substitute_all(&mut self, ids: &[Id], map: &HashMap<Id, Id>) -> Vec<Id> {
        let mut memo: HashMap<Id, Id> = HashMap::new();
        ids.iter()
            .map(|&id| self.subst_rec(id, map, &mut memo))
            .collect()
    }

    /// Iterative post-order (children in order, then the node), so a deep DAG (a long sum)
    /// cannot overflow the stack; nodes are created in the same order as a recursive walk.
    fn subst_rec(&mut self, id: Id, map: &HashMap<Id, Id>, memo: &mut HashMap<Id, Id>) -> Id {
        let done = |memo: &HashMap<Id, Id>, n: Id| map.get(&n).or_else(|| memo.get(&n)).copied();
        let mut stack = vec![(id, false)];
        while let Some((n, expanded)) = stack.pop() {
            if done(memo, n).is_some() {
                continue;
            }
            let node = self.node(n);
            if node.is_leaf() {
                memo.insert(n, n);
            } else if !expanded {
                stack.push((n, true));
                let kids: Vec<Id> = node.children().collect();
                stack.extend(kids.into_iter().rev().map(|c| (c, false)));
            } else {
                let mut kids = [0; 2];
                for (k, c) in node.children().enumerate() {
                    kids[k] = done(memo, c).unwrap_or(c);
                }
                let r = self.rebuild(node, kids);
                memo.insert(n, r);
            }
        }
        done(memo, id).unwrap_or(id)
    }

    /// The same operation as `n` on new children, through the simplifying constructors.
    fn rebuild(&mut self, n: Node, k: [Id; 2]) -> Id {
        match n {
            Node::Neg(_) => self.neg(k[0]),
            Node::Add(..) => self.add(k[0], k[1]),
            Node::Sub(..) => self.sub(k[0], k[1]),
            Node::Mul(..) => self.mul(k[0], k[1]),
            Node::Div(..) => self.div(k[0], k[1]),
            Node::Powi(_, e) => self.powi(k[0], e),
            Node::Pow(..) => self.pow(k[0], k[1]),
            Node::Func(f, _) => self.func(f, k[0]),
            Node::Max(..) => self.max(k[0], k[1]),
            Node::Min(..) => self.min(k[0], k[1]),
            leaf => self.intern(leaf),
        }
    }

    /// The partial derivative of `id` with respect to the leaf `wrt`.
    pub fn diff(&mut self, id: Id, wrt: Id) -> Id {
        let mut memo = HashMap::new();
        self.diff_rec(id, wrt, &mut memo)
    }

    /// Partial derivatives of several roots with respect to one leaf, sharing work.
    pub fn diff_all(&mut self, ids: &[Id], wrt: Id) -> Vec<Id> {
        let mut memo = HashMap::new();
        ids.iter()
            .map(|&id| self.diff_rec(id, wrt, &mut memo))
            .collect()
    }

    /// Iterative post-order like [`Dag::subst_rec`]: children first, in order, then the node.
    fn diff_rec(&mut self, id: Id, wrt: Id, memo: &mut HashMap<Id, Id>) -> Id {
        let mut stack = vec![(id, false)];
        while let Some((n, expanded)) = stack.pop() {
            if n != wrt && memo.contains_key(&n) {
                continue;
            }
            let node = self.node(n);
            if n == wrt || node.is_leaf() || expanded {
                let r = self.diff_node(n, wrt, memo);
                if n != wrt {
                    memo.insert(n, r);
                }
            } else {
                stack.push((n, true));
                let kids: Vec<Id> = node.children().collect();
                stack.extend(kids.into_iter().rev().map(|c| (c, false)));
            }
        }
        if id == wrt {
            self.constant(1.0)
        } else {
            memo[&id]
        }
    }

    /// The derivative of `id`, its children's derivatives already in `memo`.
    fn diff_node(&mut self, id: Id, wrt: Id, memo: &HashMap<Id, Id>) -> Id {
        if id == wrt {
            return self.constant(1.0);
        }
        let d = |dag: &mut Dag, c: Id| {
            if c == wrt {
                dag.constant(1.0)
            } else {
                memo[&c]
            }
        };
        let n = self.node(id);
        match n {
            Node::Const(_) | Node::Time | Node::State(_) | Node::Input(_) | Node::Var(_) => {
                self.constant(0.0)
            }
            Node::Neg(a) => {
                let da = d(self, a);
                self.neg(da)
            }
            Node::Add(a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                self.add(da, db)
            }
            Node::Sub(a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                self.sub(da, db)
            }
            Node::Mul(a, b) => {
                let (da, db) = (d(self, a), d(self, b));
                let l = self.mul(da, b);
                let r = self.mul(a, db);
                self.add(l, r)
            }
            Node::Div(a, b) => {
                // (a/b)' = a'/b - a b' / b^2
                let (da, db) = (d(self, a), d(self, b));
                let l = self.div(da, b);
                let ab = self.mul(a, db);
                let bb = self.powi(b, 2);
                let r = self.div(ab, bb);
                self.sub(l, r)
            }
            Node::Powi(a, e) => {
                let da = d(self, a);
                let p = self.powi(a, e - 1);
                let c = self.constant(e as f64);
                let cp = self.mul(c, p);
                self.mul(cp, da)
            }
            Node::Pow(a, b) => {
                // (a^b)' = a^b (b' ln a + b a'/a)
                let (da, db) = (d(self, a), d(self, b));
                let ln_a = self.func(Func::Ln, a);
                let t1 = self.mul(db, ln_a);
                let ba = self.mul(b, da);
                let t2 = self.div(ba, a);
                let s = self.add(t1, t2);
                self.mul(id, s)
            }
            Node::Func(f, a) => {
                let da = d(self, a);
                if self.is_const(da, 0.0) {
                    da
                } else {
                    let d = self.func_derivative(f, a, id);
                    self.mul(d, da)
                }
            }
            Node::Max(a, b) | Node::Min(a, b) => {
                // Which branch is active: H(a - b) for max, H(b - a) for min.
                let (da, db) = (d(self, a), d(self, b));
                let diff = if matches!(n, Node::Max(..)) {
                    self.sub(a, b)
                } else {
                    self.sub(b, a)
                };
                let h = self.func(Func::Step, diff);
                let one = self.constant(1.0);
                let hc = self.sub(one, h);
                let l = self.mul(h, da);
                let r = self.mul(hc, db);
                self.add(l, r)
            }
        }
    }

    /// f'(a) for `id = f(a)`.
    pub(crate) fn func_derivative(&mut self, f: Func, a: Id, id: Id) -> Id {
        let one = self.constant(1.0);
        match f {
            Func::Sqrt => {
                let two = self.constant(2.0);
                let d = self.mul(two, id);
                self.div(one, d)
            }
            Func::Sin => self.func(Func::Cos, a),
            Func::Cos => {
                let s = self.func(Func::Sin, a);
                self.neg(s)
            }
            Func::Tan => {
                let t2 = self.powi(id, 2);
                self.add(one, t2)
            }
            Func::Exp => id,
            Func::Ln => self.div(one, a),
            Func::Tanh => {
                let t2 = self.powi(id, 2);
                self.sub(one, t2)
            }
            Func::Sinh => self.func(Func::Cosh, a),
            Func::Cosh => self.func(Func::Sinh, a),
            Func::Atan => {
                let a2 = self.powi(a, 2);
                let d = self.add(one, a2);
                self.div(one, d)
            }
            Func::Abs => self.func(Func::Sign, a),
            Func::Sign | Func::Step => self.constant(0.0),
        }
    }

    /// All partial derivatives of `root` at once, by reverse accumulation over the DAG:
    /// `adjoint(leaf)` for each requested leaf (0 where it does not occur). One sweep,
    /// linear in the DAG's size, where forward [`Dag::diff`] would need one sweep per leaf.
    pub fn gradient(&mut self, root: Id, leaves: &[Id]) -> Vec<Id> {
        let n = root as usize + 1;
        let mut reach = vec![false; n];
        let mut stack = vec![root];
        while let Some(id) = stack.pop() {
            if !std::mem::replace(&mut reach[id as usize], true) {
                stack.extend(self.node(id).children());
            }
        }
        let mut adj: Vec<Option<Id>> = vec![None; n];
        adj[root as usize] = Some(self.constant(1.0));
        for id in (0..n).rev() {
            let Some(a) = adj[id].filter(|_| reach[id]) else {
                continue;
            };
            let node = self.node(id as Id);
            let mut push = |dag: &mut Dag, c: Id, v: Id| {
                let slot = &mut adj[c as usize];
                *slot = Some(match *slot {
                    Some(old) => dag.add(old, v),
                    None => v,
                });
            };
            match node {
                Node::Const(_) | Node::Time | Node::State(_) | Node::Input(_) | Node::Var(_) => {}
                Node::Neg(x) => {
                    let v = self.neg(a);
                    push(self, x, v);
                }
                Node::Add(x, y) => {
                    push(self, x, a);
                    push(self, y, a);
                }
                Node::Sub(x, y) => {
                    push(self, x, a);
                    let v = self.neg(a);
                    push(self, y, v);
                }
                Node::Mul(x, y) => {
                    let vx = self.mul(a, y);
                    push(self, x, vx);
                    let vy = self.mul(a, x);
                    push(self, y, vy);
                }
                Node::Div(x, y) => {
                    let vx = self.div(a, y);
                    push(self, x, vx);
                    let q = self.div(id as Id, y);
                    let aq = self.mul(a, q);
                    let vy = self.neg(aq);
                    push(self, y, vy);
                }
                Node::Powi(x, k) => {
                    let p = self.powi(x, k - 1);
                    let c = self.constant(k as f64);
                    let cp = self.mul(c, p);
                    let v = self.mul(a, cp);
                    push(self, x, v);
                }
                Node::Func(f, x) => {
                    let d = self.func_derivative(f, x, id as Id);
                    let v = self.mul(a, d);
                    push(self, x, v);
                }
                Node::Pow(x, y) => {
                    // Local partials, the other operand held fixed.
                    let yx = self.div(y, x);
                    let dx = self.mul(id as Id, yx);
                    let ln = self.func(Func::Ln, x);
                    let dy = self.mul(id as Id, ln);
                    let (vx, vy) = (self.mul(a, dx), self.mul(a, dy));
                    push(self, x, vx);
                    push(self, y, vy);
                }
                Node::Max(x, y) | Node::Min(x, y) => {
                    let diff = if matches!(node, Node::Max(..)) {
                        self.sub(x, y)
                    } else {
                        self.sub(y, x)
                    };
                    let h = self.func(Func::Step, diff);
                    let one = self.constant(1.0);
                    let hc = self.sub(one, h);
                    let (vx, vy) = (self.mul(a, h), self.mul(a, hc));
                    push(self, x, vx);
                    push(self, y, vy);
                }
            }
        }
        let zero = self.constant(0.0);
        leaves
            .iter()
            .map(|&l| {
                adj.get(l as usize)
                    .copied()
                    .flatten()
                    .filter(|_| (l as usize) < n && reach[l as usize])
                    .unwrap_or(zero)
            })
            .collect()
    }

    /// The leaves of `id`'s expression that satisfy `pred`, as node ids in increasing order.
    pub fn leaves(&self, id: Id, pred: impl Fn(&Node) -> bool) -> Vec<Id> {
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        let mut stack = vec![id];
        while let Some(n) = stack.pop() {
            if !seen.insert(n) {
                continue;
            }
            let node = self.node(n);
            if node.is_leaf() {
                if pred(&node) {
                    out.push(n);
                }
            } else {
                stack.extend(node.children());
            }
        }
        out.sort_unstable();
        out
    }

    /// Whether any of `roots` reaches a node satisfying `pred` (one traversal for all).
    pub fn depends_on_any(&self, roots: &[Id], pred: impl Fn(&Node) -> bool) -> bool {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = roots.to_vec();
        let mut steps = self.nodes.len() as u64;
        let mut found = false;
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut seen[n as usize], true) {
                continue;
            }
            steps += 1;
            let node = self.node(n);
            if pred(&node) {
                found = true;
                break;
            }
            stack.extend(node.children());
        }
        count_steps(steps);
        found
    }

    /// For each of `roots`, whether it reaches a node satisfying `pred`: [`Dag::depends_on`]
    /// for many roots at once, visiting each node of their union once (issue 15, item 10:
    /// one `depends_on` per root, each clearing a mark per node of the DAG, was quadratic on
    /// long meshes).
    pub fn depends_on_each(&self, roots: &[Id], pred: impl Fn(&Node) -> bool) -> Vec<bool> {
        // Mark the union of the roots' expressions, then settle it in increasing id order:
        // a node is interned after its children, so their ids are smaller and settled first.
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = roots.to_vec();
        let mut top = 0usize;
        let mut steps = self.nodes.len() as u64;
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut seen[n as usize], true) {
                continue;
            }
            steps += 1;
            top = top.max(n as usize + 1);
            stack.extend(self.node(n).children());
        }
        let mut hit = vec![false; top];
        for n in 0..top {
            if seen[n] {
                let node = self.nodes[n];
                hit[n] = pred(&node) || node.children().any(|c| hit[c as usize]);
            }
        }
        count_steps(steps);
        roots.iter().map(|&r| hit[r as usize]).collect()
    }

    /// Whether the expression `id` reaches a node satisfying `pred`. Its marks span the
    /// whole DAG: for many roots use [`Dag::depends_on_each`].
    pub fn depends_on(&self, id: Id, pred: impl Fn(&Node) -> bool) -> bool {
        self.depends_on_any(&[id], pred)
    }

    /// The `Var` leaves an expression refers to, sorted.
    pub fn vars_of(&self, id: Id) -> Vec<u32> {
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        let mut stack = vec![id];
        while let Some(n) = stack.pop() {
            if !seen.insert(n) {
                continue;
            }
            let node = self.node(n);
            if let Node::Var(v) = node {
                out.push(v);
            }
            stack.extend(node.children());
        }
        out.sort_unstable();
        out
    }

    /// Evaluates roots at a point; leaves are looked up in `leaf`. For tests and folding.
    pub fn eval(&self, roots: &[Id], leaf: impl Fn(&Node) -> f64) -> Vec<f64> {
        let max = roots.iter().copied().max().map_or(0, |m| m as usize + 1);
        let mut vals = vec![0.0; max];
        for i in 0..max {
            let n = &self.nodes[i];
            vals[i] = if n.is_leaf() && !matches!(n, Node::Const(_)) {
                leaf(n)
            } else {
                apply(n, |c| vals[c as usize])
            };
        }
        roots.iter().map(|&r| vals[r as usize]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_and_simplifies() {
        let mut d = Dag::new();
        let x = d.state(0);
        let zero = d.constant(0.0);
        let one = d.constant(1.0);
        let two = d.constant(2.0);
        assert_eq!(d.add(x, zero), x);
        assert_eq!(d.mul(one, x), x);
        assert_eq!(d.mul(x, zero), zero);
        let s = d.sub(x, x);
        assert_eq!(d.as_const(s), Some(0.0));
        let a = d.mul(two, x);
        let b = d.mul(x, two);
        assert_eq!(a, b, "commutative products share one node");
        let three = d.constant(3.0);
        let c = d.mul(three, a);
        let six = d.constant(6.0);
        assert_eq!(c, d.mul(six, x), "constant factors fold");
        let nx = d.neg(x);
        assert_eq!(d.neg(nx), x);
        let y = d.state(1);
        let ny = d.neg(y);
        assert_eq!(d.add(x, ny), d.sub(x, y));
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let mut d = Dag::new();
        let x = d.state(0);
        let y = d.state(1);
        // f = tanh(x y) + sqrt(x) / y + x^3 + exp(-y) * sin(x) + max(x, y)^2 + x^y
        let xy = d.mul(x, y);
        let t = d.func(Func::Tanh, xy);
        let sx = d.func(Func::Sqrt, x);
        let q = d.div(sx, y);
        let x3 = d.powi(x, 3);
        let ny = d.neg(y);
        let e = d.func(Func::Exp, ny);
        let s = d.func(Func::Sin, x);
        let es = d.mul(e, s);
        let m = d.max(x, y);
        let m2 = d.powi(m, 2);
        let p = d.pow(x, y);
        let f = d.sum([t, q, x3, es, m2, p]);
        let dfx = d.diff(f, x);
        let dfy = d.diff(f, y);
        let at = |d: &Dag, r: Id, xv: f64, yv: f64| {
            d.eval(&[r], |n| match n {
                Node::State(0) => xv,
                Node::State(1) => yv,
                _ => 0.0,
            })[0]
        };
        let (x0, y0, h) = (0.7, 1.3, 1e-6);
        let fdx = (at(&d, f, x0 + h, y0) - at(&d, f, x0 - h, y0)) / (2.0 * h);
        let fdy = (at(&d, f, x0, y0 + h) - at(&d, f, x0, y0 - h)) / (2.0 * h);
        assert!((at(&d, dfx, x0, y0) - fdx).abs() < 1e-7 * fdx.abs().max(1.0));
        assert!((at(&d, dfy, x0, y0) - fdy).abs() < 1e-7 * fdy.abs().max(1.0));
    }
}

#[cfg(test)]
mod gradient_tests {
    use super::*;

    #[test]
    fn reverse_gradient_equals_forward_derivatives() {
        let mut d = Dag::new();
        let (x, y, z) = (d.state(0), d.state(1), d.state(2));
        let xy = d.mul(x, y);
        let s = d.func(Func::Sin, xy);
        let q = d.div(z, y);
        let z3 = d.powi(z, 3);
        let m = d.max(x, z);
        let shared = d.max(x, xy);
        let p = d.pow(y, x);
        let f = d.sum([s, q, z3, m, xy, shared, p]);
        let g = d.gradient(f, &[x, y, z]);
        let fwd: Vec<Id> = [x, y, z].iter().map(|&l| d.diff(f, l)).collect();
        for (xv, yv, zv) in [(0.3, 1.7, -0.4), (2.0, 0.5, 3.0)] {
            let leaf = |n: &Node| match n {
                Node::State(0) => xv,
                Node::State(1) => yv,
                Node::State(2) => zv,
                _ => 0.0,
            };
            let (a, b) = (d.eval(&g, leaf), d.eval(&fwd, leaf));
            for (u, v) in a.iter().zip(&b) {
                assert!((u - v).abs() <= 1e-12 * v.abs().max(1.0), "{u} vs {v}");
            }
        }
    }
}
