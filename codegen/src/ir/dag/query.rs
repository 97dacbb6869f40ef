//! Queries over a built DAG: leaves, dependencies and evaluation.

use super::{Dag, Id, Node, apply, count_steps};
use crate::ir::index::IndexVec;

impl Dag {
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
        let mut seen: IndexVec<Id, bool> = IndexVec::from_elem(false, self.nodes.len());
        let mut stack = roots.to_vec();
        let mut steps = self.nodes.len() as u64;
        let mut found = false;
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut seen[n], true) {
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
        let mut seen: IndexVec<Id, bool> = IndexVec::from_elem(false, self.nodes.len());
        let mut stack = roots.to_vec();
        let mut top = 0usize;
        let mut steps = self.nodes.len() as u64;
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut seen[n], true) {
                continue;
            }
            steps += 1;
            top = top.max(n.index() + 1);
            stack.extend(self.node(n).children());
        }
        let mut hit: IndexVec<Id, bool> = IndexVec::from_elem(false, top);
        for n in hit.indices() {
            if seen[n] {
                let node = self.nodes[n];
                hit[n] = pred(&node) || node.children().any(|c| hit[c]);
            }
        }
        count_steps(steps);
        roots.iter().map(|&r| hit[r]).collect()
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
        let max = roots.iter().copied().max().map_or(0, |m| m.index() + 1);
        let mut vals: IndexVec<Id, f64> = IndexVec::from_elem(0.0, max);
        for i in vals.indices() {
            let n = &self.nodes[i];
            vals[i] = if n.is_leaf() && !matches!(n, Node::Const(_)) {
                leaf(n)
            } else {
                apply(n, |c| vals[c])
            };
        }
        roots.iter().map(|&r| vals[r]).collect()
    }
}
