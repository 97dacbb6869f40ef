//! Substitution and differentiation: forward derivatives and reverse-mode gradients.

use super::{Dag, Func, Id, Node};
use crate::ir::index::IndexVec;
use std::collections::HashMap;

impl Dag {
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
                let mut kids = [Id::new(0); 2];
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
        let n = root.index() + 1;
        let mut reach: IndexVec<Id, bool> = IndexVec::from_elem(false, n);
        let mut stack = vec![root];
        while let Some(id) = stack.pop() {
            if !std::mem::replace(&mut reach[id], true) {
                stack.extend(self.node(id).children());
            }
        }
        let mut adj: IndexVec<Id, Option<Id>> = IndexVec::from_elem(None, n);
        adj[root] = Some(self.constant(1.0));
        for id in reach.indices().rev() {
            let Some(a) = adj[id].filter(|_| reach[id]) else {
                continue;
            };
            let node = self.node(id);
            let mut push = |dag: &mut Dag, c: Id, v: Id| {
                let slot = &mut adj[c];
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
                    let q = self.div(id, y);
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
                    let d = self.func_derivative(f, x, id);
                    let v = self.mul(a, d);
                    push(self, x, v);
                }
                Node::Pow(x, y) => {
                    // Local partials, the other operand held fixed.
                    let yx = self.div(y, x);
                    let dx = self.mul(id, yx);
                    let ln = self.func(Func::Ln, x);
                    let dy = self.mul(id, ln);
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
                adj.get(l)
                    .copied()
                    .flatten()
                    .filter(|_| reach[l])
                    .unwrap_or(zero)
            })
            .collect()
    }
}
