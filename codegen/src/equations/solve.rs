//! Linear systems among unknowns of the equations: algebraic loops through resistors and the
//! implicit state derivatives that storage in derivative causality introduces.
//!
//! Each unknown `v_k` is defined by an expression `g_k` of the unknowns. When every
//! coefficient `dg_k/dv_j` folds to a constant, the system `(I - C) v = r` is solved at
//! compile time (Gauss-Jordan with partial pivoting) and each unknown becomes an explicit
//! expression; otherwise the loop is nonlinear and reported.

use crate::ir::dag::{Dag, Id};
use std::collections::HashMap;

#[derive(Debug)]
pub enum SolveError {
    /// The definition of unknown `k` is not affine in the unknowns with constant coefficients.
    Nonlinear(usize),
    /// `I - C` is singular: the loop has no unique solution.
    Singular,
}

/// Solves `v = g(v)` for the unknown leaves `unknowns` (affine `g`).
pub fn solve_affine(dag: &mut Dag, unknowns: &[Id], defs: &[Id]) -> Result<Vec<Id>, SolveError> {
    let n = unknowns.len();
    let mut a = vec![vec![0.0; n]; n];
    for (k, &g) in defs.iter().enumerate() {
        for (j, &u) in unknowns.iter().enumerate() {
            let c = dag.diff(g, u);
            let Some(c) = dag.as_const(c) else {
                return Err(SolveError::Nonlinear(k));
            };
            a[k][j] = f64::from(u8::from(k == j)) - c;
        }
    }
    let zero = dag.constant(0.0);
    let to_zero: HashMap<Id, Id> = unknowns.iter().map(|&u| (u, zero)).collect();
    let rest = dag.substitute_all(defs, &to_zero);
    let inv = invert(a).ok_or(SolveError::Singular)?;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let mut terms = Vec::new();
        for j in 0..n {
            if inv[k][j] != 0.0 && dag.as_const(rest[j]) != Some(0.0) {
                let c = dag.constant(inv[k][j]);
                terms.push(dag.mul(c, rest[j]));
            }
        }
        out.push(dag.sum(terms));
    }
    Ok(out)
}

/// Solves `v = g(v)` for the unknown leaves by strongly connected components: each component
/// in dependency order, a single unknown that does not refer to itself by substitution, a
/// cycle by [`solve_affine`]. On failure, the indices (into `unknowns`) of the failing cycle.
pub fn solve_system(
    dag: &mut Dag,
    unknowns: &[Id],
    defs: &[Id],
) -> Result<Vec<Id>, (SolveError, Vec<usize>)> {
    let index: HashMap<Id, usize> = unknowns.iter().enumerate().map(|(k, &u)| (u, k)).collect();
    let deps: Vec<Vec<usize>> = defs
        .iter()
        .map(|&d| {
            dag.leaves(d, |n| matches!(n, crate::ir::dag::Node::Var(_)))
                .into_iter()
                .filter_map(|l| index.get(&l).copied())
                .collect()
        })
        .collect();
    let mut resolved: HashMap<Id, Id> = HashMap::new();
    for comp in components(&deps) {
        let subst = dag.substitute_all(
            &comp.iter().map(|&k| defs[k]).collect::<Vec<_>>(),
            &resolved,
        );
        if comp.len() == 1 && !deps[comp[0]].contains(&comp[0]) {
            resolved.insert(unknowns[comp[0]], subst[0]);
            continue;
        }
        let us: Vec<Id> = comp.iter().map(|&k| unknowns[k]).collect();
        let sol = solve_affine(dag, &us, &subst).map_err(|e| (e, comp.clone()))?;
        for (u, v) in us.into_iter().zip(sol) {
            resolved.insert(u, v);
        }
    }
    Ok(unknowns.iter().map(|u| resolved[u]).collect())
}

/// Inverse by Gauss-Jordan elimination with partial pivoting; `None` when singular.
fn invert(mut a: Vec<Vec<f64>>) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let scale = a
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-13 * scale {
            return None;
        }
        a.swap(col, piv);
        inv.swap(col, piv);
        let p = a[col][col];
        for j in 0..n {
            a[col][j] /= p;
            inv[col][j] /= p;
        }
        for i in 0..n {
            if i != col && a[i][col] != 0.0 {
                let f = a[i][col];
                for j in 0..n {
                    a[i][j] -= f * a[col][j];
                    inv[i][j] -= f * inv[col][j];
                }
            }
        }
    }
    // Exact zeros stay zeros, so structural zeros are not computed.
    for row in &mut inv {
        for v in row.iter_mut() {
            if v.abs() < 1e-15 {
                *v = 0.0;
            }
        }
    }
    Some(inv)
}

/// Strongly connected components of a dependency graph (`deps[v]` lists what `v` needs), in
/// an order where every component comes after the components it depends on (Tarjan).
pub fn components(deps: &[Vec<usize>]) -> Vec<Vec<usize>> {
    struct T<'a> {
        deps: &'a [Vec<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    impl T<'_> {
        fn visit(&mut self, v: usize) {
            // Iterative DFS: deep graphs (large meshes) must not overflow the stack.
            let mut work: Vec<(usize, usize)> = vec![(v, 0)];
            self.index[v] = Some(self.next);
            self.low[v] = self.next;
            self.next += 1;
            self.stack.push(v);
            self.on[v] = true;
            while let Some(&mut (u, ref mut i)) = work.last_mut() {
                if *i < self.deps[u].len() {
                    let w = self.deps[u][*i];
                    *i += 1;
                    match self.index[w] {
                        None => {
                            self.index[w] = Some(self.next);
                            self.low[w] = self.next;
                            self.next += 1;
                            self.stack.push(w);
                            self.on[w] = true;
                            work.push((w, 0));
                        }
                        Some(iw) if self.on[w] => self.low[u] = self.low[u].min(iw),
                        Some(_) => {}
                    }
                } else {
                    work.pop();
                    if let Some(&(p, _)) = work.last() {
                        self.low[p] = self.low[p].min(self.low[u]);
                    }
                    if Some(self.low[u]) == self.index[u] {
                        let mut comp = Vec::new();
                        while let Some(w) = self.stack.pop() {
                            self.on[w] = false;
                            comp.push(w);
                            if w == u {
                                break;
                            }
                        }
                        comp.sort_unstable();
                        self.out.push(comp);
                    }
                }
            }
        }
    }
    let n = deps.len();
    let mut t = T {
        deps,
        index: vec![None; n],
        low: vec![0; n],
        on: vec![false; n],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if t.index[v].is_none() {
            t.visit(v);
        }
    }
    t.out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_in_dependency_order() {
        // 0 -> 1 <-> 2 -> 3
        let deps = vec![vec![1], vec![2], vec![1, 3], vec![]];
        let c = components(&deps);
        assert_eq!(c, vec![vec![3], vec![1, 2], vec![0]]);
    }

    #[test]
    fn solves_a_two_unknown_loop() {
        let mut d = Dag::new();
        let (u, v, x) = (d.var(0), d.var(1), d.state(0));
        // u = x - v/2 ; v = u  =>  u = v = 2x/3
        let half = d.constant(0.5);
        let hv = d.mul(half, v);
        let g0 = d.sub(x, hv);
        let sol = solve_affine(&mut d, &[u, v], &[g0, u]).unwrap();
        let val = d.eval(&sol, |_| 3.0);
        assert!((val[0] - 2.0).abs() < 1e-15 && (val[1] - 2.0).abs() < 1e-15);
    }
}
