//! The scene's equations after the bond unknowns are resolved: powers and outputs,
//! derivative causality, states held constant, and the sparse Jacobians.

use super::*;

impl Builder<'_> {
    /// The total power into the model from its sources, and the power its resistors
    /// dissipate, in terms of the bond unknowns.
    pub(super) fn power_terms(&mut self) -> (Id, Id) {
        let model = self.model;
        let mut source_terms = Vec::new();
        let mut diss_terms = Vec::new();
        for (i, el) in model.elements.iter_enumerated() {
            if !matches!(el.kind, ElementKind::Se | ElementKind::Sf | ElementKind::R) {
                continue;
            }
            for &bond in &el.bonds {
                let s = model.bonds[bond].sign_at(i);
                let (e, f) = (self.e(bond), self.f(bond));
                let ef = self.dag.mul(e, f);
                let sc = self.dag.constant(s);
                let p_in = self.dag.mul(sc, ef);
                match el.kind {
                    ElementKind::R => diss_terms.push(p_in),
                    _ => source_terms.push(self.dag.neg(p_in)),
                }
            }
        }
        (self.dag.sum(source_terms), self.dag.sum(diss_terms))
    }

    /// One root per model output, in terms of the bond unknowns.
    pub(super) fn output_roots(
        &mut self,
        energy: Id,
        source_power: Id,
        dissipation: Id,
    ) -> Vec<Id> {
        let model = self.model;
        let mut out_roots = Vec::new();
        for o in &model.outputs {
            let id = match o.kind {
                OutputKind::Energy => energy,
                OutputKind::Power => source_power,
                OutputKind::Dissipation => dissipation,
                OutputKind::Effort(el) | OutputKind::Flow(el) | OutputKind::ElementPower(el) => {
                    let e = &model.elements[el];
                    let bond = e.bonds[0];
                    let s = model.bonds[bond].sign_at(el);
                    let is_source = matches!(e.kind, ElementKind::Se | ElementKind::Sf);
                    // Flows and powers are reported into the element, out of a source; a
                    // junction's own variable is the same on all its bonds.
                    let dir = if is_source {
                        -s
                    } else if matches!(e.kind, ElementKind::Zero | ElementKind::One) {
                        1.0
                    } else {
                        s
                    };
                    let d = self.dag.constant(dir);
                    let (ev, fv) = (self.e(bond), self.f(bond));
                    let dir_f = self.dag.mul(d, fv);
                    match o.kind {
                        OutputKind::Effort(_) => ev,
                        OutputKind::Flow(_) => dir_f,
                        _ => self.dag.mul(ev, dir_f),
                    }
                }
                OutputKind::State(el) => self.state_expr[&el],
                OutputKind::Contact(el, q) => self.contact_roots.outputs[&(el, q)],
                OutputKind::PortState(port) => self.port_state[&port],
                OutputKind::PortFlow(port) => {
                    let bond = model.elements[port.elem].bonds[port.index];
                    let s = self.dag.constant(model.bonds[bond].sign_at(port.elem));
                    let f = self.f(bond);
                    self.dag.mul(s, f)
                }
            };
            out_roots.push(id);
        }
        out_roots
    }

    /// Derivative causality: replaces each d/dt(target) in `roots` by its chain rule in the
    /// unknown state derivatives, then solves dx = f(x, dx) for dx.
    pub(super) fn derivative_causality(
        &mut self,
        mut roots: Vec<Id>,
        nx: usize,
    ) -> Result<Vec<Id>, Diagnostic> {
        let model = self.model;
        let (nb, nd) = (self.nb, self.ddt_targets.len());
        let dx_leaf: Vec<Id> = (0..nx).map(|i| self.dag.var(2 * nb + nd + i)).collect();
        let mut ddt_map = HashMap::new();
        // One traversal for all targets, not one each: the fixed DOFs of a long mesh are
        // hundreds of thousands of them (issue 15, item 10).
        let targets = &roots[nx..nx + nd];
        let on_input = self
            .dag
            .depends_on_each(targets, |n| matches!(n, Node::Input(_)));
        let on_var = self
            .dag
            .depends_on_each(targets, |n| matches!(n, Node::Var(_)));
        for d in 0..nd {
            let target = roots[nx + d];
            let el = &model.elements[self.ddt_targets[d].elem];
            if on_input[d] {
                return Err(Diagnostic::new(
                    el.span,
                    format!(
                        "{} `{}` is in derivative causality and follows an input, whose time derivative is unknown: drive it through a resistor, or make the input a time function",
                        el.kind.keyword(),
                        el.name
                    ),
                ));
            }
            if on_var[d] {
                return Err(Diagnostic::new(
                    el.span,
                    format!(
                        "{} `{}` is in derivative causality and depends on another dependent storage element: merge the storage elements by hand",
                        el.kind.keyword(),
                        el.name
                    ),
                ));
            }
            let t = self.dag.time();
            let mut terms = vec![self.dag.diff(target, t)];
            for xi in self.dag.leaves(target, |n| matches!(n, Node::State(_))) {
                let Node::State(i) = self.dag.node(xi) else {
                    continue;
                };
                let g = self.dag.diff(target, xi);
                terms.push(self.dag.mul(g, dx_leaf[i as usize]));
            }
            let rate = self.dag.sum(terms);
            let leaf = self.dag.var(2 * nb + d);
            ddt_map.insert(leaf, rate);
        }
        roots = self.dag.substitute_all(&roots, &ddt_map);
        let defs: Vec<Id> = roots[..nx].to_vec();
        let sol = solve_system(&mut self.dag, &dx_leaf, &defs).map_err(|_| {
            let el = &model.elements[self.ddt_targets[0].elem];
            Diagnostic::new(el.span, format!("{} `{}` is in derivative causality, and the state equations it makes cannot be solved (a nonlinear or singular dependency): give the dependent storage a resistive path", el.kind.keyword(), el.name))
        })?;
        let map: HashMap<Id, Id> = dx_leaf.iter().copied().zip(sol).collect();
        roots = self.dag.substitute_all(&roots, &map);
        Ok(roots)
    }
}

/// Sparse Jacobian entries, as [`SceneEquations::jacobian`] holds them.
type Entries = Vec<JacobianEntry>;

/// States held constant (zero derivative) become constants, until none is left.
pub(super) fn drop_constant_states(
    dag: &mut Dag,
    mut states: Vec<StateInfo>,
    mut roots: Vec<Id>,
) -> (Vec<StateInfo>, Vec<Id>) {
    loop {
        let dead: Vec<usize> = (0..states.len())
            .filter(|&i| dag.as_const(roots[i]) == Some(0.0))
            .collect();
        if dead.is_empty() {
            break;
        }
        let mut is_dead = vec![false; states.len()];
        for &i in &dead {
            is_dead[i] = true;
        }
        let mut map = HashMap::new();
        let mut keep = Vec::new();
        for i in 0..states.len() {
            let leaf = dag.state(i);
            if is_dead[i] {
                map.insert(leaf, dag.constant(states[i].initial));
            } else {
                let j = keep.len();
                keep.push(i);
                map.insert(leaf, dag.state(j));
            }
        }
        // Substitution is simultaneous (the map applies to the original leaves only), so
        // renumbering states downwards cannot capture a renamed leaf.
        let r2 = dag.substitute_all(&roots, &map);
        let new_states: Vec<StateInfo> = keep.iter().map(|&i| states[i].clone()).collect();
        let mut new_roots: Vec<Id> = keep.iter().map(|&i| r2[i]).collect();
        new_roots.extend_from_slice(&r2[states.len()..]);
        roots = new_roots;
        states = new_states;
    }
    (states, roots)
}

/// Sparse Jacobians of `derivative` in the states and in the inputs, row by row (only the
/// leaves a rate refers to can have nonzero partials), sorted by row and column.
pub(super) fn jacobians(dag: &mut Dag, derivative: &[Id]) -> (Entries, Entries) {
    let mut jacobian = Vec::new();
    let mut input_jacobian = Vec::new();
    for (i, &d) in derivative.iter().enumerate() {
        for leaf in dag.leaves(d, |n| matches!(n, Node::State(_) | Node::Input(_))) {
            let p = dag.diff(d, leaf);
            if dag.as_const(p) == Some(0.0) {
                continue;
            }
            match dag.node(leaf) {
                Node::State(j) => jacobian.push(JacobianEntry {
                    row: i,
                    col: j as usize,
                    value: p,
                }),
                Node::Input(k) => input_jacobian.push(JacobianEntry {
                    row: i,
                    col: k as usize,
                    value: p,
                }),
                _ => {}
            }
        }
    }
    jacobian.sort_by_key(|e| (e.row, e.col));
    input_jacobian.sort_by_key(|e| (e.row, e.col));
    (jacobian, input_jacobian)
}
