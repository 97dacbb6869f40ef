//! Derivation of one scene's state equations from the causal bond graph.
//!
//! Every bond has an effort and a flow unknown; the element at the effort-setting end of a
//! bond defines its effort, the other end its flow. Definitions are resolved in dependency
//! order; a cycle is an algebraic loop, solved exactly when linear. Storage in derivative
//! causality contributes the time derivative of its input, which makes the state derivatives
//! implicit; that linear system is solved the same way. States whose derivative is
//! identically zero (storage behind a zero-flow support) are replaced by their constant
//! value. The result is explicit: `dx = f(t, x, u)` with outputs, energy, powers and the
//! sparse Jacobian, all nodes of one DAG.

use super::solve::{SolveError, solve_system};
mod contact;
mod finish;
mod friction;
mod hyper;

use crate::causality::Causality;
use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::ir::dag::{Dag, Id, Node};
use crate::sema::expr::{Scope, lower};
use crate::sema::model::*;
use crate::syntax::ast::{ElementKind, Expr};
use std::collections::HashMap;

/// Displacement (C) or momentum (I).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateKind {
    Displacement,
    Momentum,
}

#[derive(Clone, Debug)]
pub struct StateInfo {
    pub name: String,
    pub kind: StateKind,
    pub element: ElemId,
    pub initial: f64,
}

#[derive(Clone, Debug)]
pub struct InputInfo {
    pub name: String,
    pub element: ElemId,
}

/// One structural nonzero of a sparse Jacobian: `∂f_row/∂x_col` (or `∂f_row/∂u_col`) as an
/// expression of the scene's DAG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JacobianEntry {
    pub row: usize,
    pub col: usize,
    pub value: Id,
}

/// A declared output: its name as written (`r4.uy`, `energy`) and its expression.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NamedOutput {
    pub name: String,
    pub value: Id,
}

/// One scene's explicit equations.
#[derive(Clone, Debug)]
pub struct SceneEquations {
    pub model: String,
    pub scene: String,
    pub dag: Dag,
    pub states: Vec<StateInfo>,
    pub inputs: Vec<InputInfo>,
    /// `dx_i/dt`, one root per state.
    pub derivative: Vec<Id>,
    /// Declared outputs, in order.
    pub outputs: Vec<NamedOutput>,
    /// Admissibility constraints, each required > 0: a Neo-Hookean triangle's `J`
    /// (`pad.e17.J`, docs/FEM.md), then a contact's gaps (`touch.r4.gap`).
    pub constraints: Vec<NamedOutput>,
    /// Stored energy.
    pub energy: Id,
    /// Power delivered by all sources.
    pub source_power: Id,
    /// Power dissipated by all resistors.
    pub dissipation: Id,
    /// Structural nonzeros of `df_i/dx_j`, sorted by row then column.
    pub jacobian: Vec<JacobianEntry>,
    /// Structural nonzeros of `df_i/du_k`.
    pub input_jacobian: Vec<JacobianEntry>,
    /// `f` is affine in `x` and `u` with constant coefficients.
    pub linear: bool,
    /// `f` does not depend on `t`.
    pub autonomous: bool,
    /// The sorted, distinct times in `(0, ∞)` at which a time function of `f` switches
    /// (see [`super::time`]); empty for an autonomous scene.
    pub breakpoints: Vec<f64>,
    /// `∂f_i/∂t`, one root per state, right-hand at breakpoints; empty for an autonomous
    /// scene.
    pub time_derivative: Vec<Id>,
    pub horizon: Option<f64>,
    pub sample: Option<f64>,
}

impl SceneEquations {
    /// For linear scenes, a bound on the spectral radius of the Jacobian: the largest
    /// Gershgorin row sum `max_i sum_j |A_ij|`. Explicit methods are stable for steps below
    /// their stability interval divided by this.
    pub fn spectral_radius_bound(&self) -> Option<f64> {
        if !self.linear {
            return None;
        }
        let mut rows = vec![0.0f64; self.states.len()];
        for e in &self.jacobian {
            rows[e.row] += self.dag.as_const(e.value).unwrap_or(0.0).abs();
        }
        Some(rows.into_iter().fold(0.0, f64::max))
    }
}

/// The solver unknown of bond `b`'s effort; the derivative unknowns follow the bonds' at
/// `2 nb + d`.
fn effort_var(b: BondId) -> usize {
    2 * b.index()
}

/// The solver unknown of bond `b`'s flow.
fn flow_var(b: BondId) -> usize {
    2 * b.index() + 1
}

/// The bond whose effort or flow is the solver unknown `v`.
fn bond_of_var(v: usize) -> BondId {
    BondId::new(v / 2)
}

/// A storage element in derivative causality and its input (the effort of a C, the flow into
/// an I), whose time derivative its port variable is.
#[derive(Clone, Copy, Debug)]
struct DdtTarget {
    elem: ElemId,
    input: Id,
}

struct Builder<'m> {
    model: &'m Model,
    causality: &'m Causality,
    scene: &'m Scene,
    dag: Dag,
    nb: usize,
    defs: Vec<Option<Id>>,
    states: Vec<StateInfo>,
    inputs: Vec<InputInfo>,
    dx: Vec<Id>,
    /// Per storage element, its energy variable (`q` or `p`) as an expression.
    state_expr: HashMap<ElemId, Id>,
    energy_terms: Vec<Id>,
    /// Storage in derivative causality: the expression to differentiate in time.
    ddt_targets: Vec<DdtTarget>,
    /// Per field port, its displacement.
    port_state: HashMap<Port, Id>,
    /// Neo-Hookean fields' admissibility constraints (`MESH.eK.J`), as expressions of the
    /// bond unknowns.
    hyper_constraints: Vec<NamedOutput>,
    /// Contact fields' outputs and constraints.
    contact_roots: contact::ContactRoots,
}

impl Builder<'_> {
    fn e(&mut self, b: BondId) -> Id {
        self.dag.var(effort_var(b))
    }

    fn f(&mut self, b: BondId) -> Id {
        self.dag.var(flow_var(b))
    }

    fn define(&mut self, var: usize, value: Id) -> Result<(), Diagnostic> {
        if self.defs[var].replace(value).is_some() {
            let b = &self.model.bonds[bond_of_var(var)];
            return Err(Diagnostic::new(
                b.span,
                "internal error: a bond variable was defined twice; please report this model",
            ));
        }
        Ok(())
    }

    fn lower_local(
        &mut self,
        expr: &Expr,
        local: &str,
        value: Id,
        what: &str,
    ) -> Result<Id, Diagnostic> {
        let locals = [(local, value)];
        let scope = Scope {
            params: &self.scene.params,
            locals: &locals,
            time: false,
            context: what,
        };
        lower(&mut self.dag, expr, &scope)
    }

    fn source(&mut self, elem: ElemId, s: &Source) -> Result<Id, Diagnostic> {
        Ok(match s {
            Source::Input => {
                let k = self.inputs.len();
                self.inputs.push(InputInfo {
                    name: self.model.elements[elem].name.clone(),
                    element: elem,
                });
                self.dag.input(k)
            }
            Source::Expr(e) => {
                let scope = Scope {
                    params: &self.scene.params,
                    locals: &[],
                    time: true,
                    context: "a source",
                };
                lower(&mut self.dag, e, &scope)?
            }
        })
    }

    fn element(&mut self, i: ElemId) -> Result<(), Diagnostic> {
        let model = self.model;
        let el = &model.elements[i];
        let law = &self.scene.laws[i];
        let c = self.causality;
        match el.kind {
            ElementKind::Se | ElementKind::Sf => {
                let b = el.bonds[0];
                let src = match law {
                    Law::Effort(s) | Law::Flow(s) => s.clone(),
                    _ => return Ok(()),
                };
                let v = self.source(i, &src)?;
                if el.kind == ElementKind::Se {
                    self.define(effort_var(b), v)
                } else {
                    self.define(flow_var(b), v)
                }
            }
            ElementKind::C if el.is_field() => self.c_field(i),
            ElementKind::R if el.is_field() => self.r_field(i),
            ElementKind::C | ElementKind::I => self.storage(i),
            ElementKind::R => {
                let b = el.bonds[0];
                let s = model.bonds[b].sign_at(i);
                let sgn = self.dag.constant(s);
                let (e, f) = (self.e(b), self.f(b));
                let f_in = self.dag.mul(sgn, f);
                if c.sets_effort(model, b, i) {
                    let v = match law {
                        Law::R(Resistor::Linear(r)) => {
                            let r = self.dag.constant(*r);
                            self.dag.mul(r, f_in)
                        }
                        Law::R(Resistor::Effort(x)) => {
                            self.lower_local(x, "f", f_in, "a resistor law")?
                        }
                        _ => return Ok(()),
                    };
                    self.define(effort_var(b), v)
                } else {
                    let g = match law {
                        Law::R(Resistor::Linear(r)) => {
                            let r = self.dag.constant(*r);
                            self.dag.div(e, r)
                        }
                        Law::R(Resistor::Flow(x)) => {
                            self.lower_local(x, "e", e, "a resistor law")?
                        }
                        _ => return Ok(()),
                    };
                    let v = self.dag.mul(sgn, g);
                    self.define(flow_var(b), v)
                }
            }
            ElementKind::Zero | ElementKind::One => {
                let zero = el.kind == ElementKind::Zero;
                // The strong bond: at a 0 it does not get its effort from the junction, at a
                // 1 it does.
                let strong = el
                    .bonds
                    .iter()
                    .copied()
                    .find(|&b| c.sets_effort(model, b, i) != zero);
                let Some(k) = strong else { return Ok(()) };
                let sk = model.bonds[k].sign_at(i);
                let mut terms = Vec::new();
                for &b in &el.bonds {
                    if b == k {
                        continue;
                    }
                    let sb = self.dag.constant(-sk * model.bonds[b].sign_at(i));
                    if zero {
                        let ek = self.e(k);
                        self.define(effort_var(b), ek)?;
                        let fb = self.f(b);
                        terms.push(self.dag.mul(sb, fb));
                    } else {
                        let fk = self.f(k);
                        self.define(flow_var(b), fk)?;
                        let eb = self.e(b);
                        terms.push(self.dag.mul(sb, eb));
                    }
                }
                let sum = self.dag.sum(terms);
                if zero {
                    self.define(flow_var(k), sum)
                } else {
                    self.define(effort_var(k), sum)
                }
            }
            ElementKind::Tf | ElementKind::Gy => {
                let (b1, b2) = match el.bonds[..] {
                    [a, b] if model.bonds[a].to == i => (a, b),
                    [a, b] => (b, a),
                    _ => return Ok(()),
                };
                let n = match law {
                    Law::Tf(n) | Law::Gy(n) => *n,
                    _ => return Ok(()),
                };
                let nn = self.dag.constant(n);
                let (e1, f1, e2, f2) = (self.e(b1), self.f(b1), self.e(b2), self.f(b2));
                let sets1 = c.sets_effort(model, b1, i);
                if el.kind == ElementKind::Tf {
                    // e1 = n e2, f2 = n f1
                    if sets1 {
                        let v = self.dag.mul(nn, e2);
                        self.define(effort_var(b1), v)?;
                        let w = self.dag.mul(nn, f1);
                        self.define(flow_var(b2), w)
                    } else {
                        let v = self.dag.div(e1, nn);
                        self.define(effort_var(b2), v)?;
                        let w = self.dag.div(f2, nn);
                        self.define(flow_var(b1), w)
                    }
                } else if sets1 {
                    // e1 = r f2, e2 = r f1
                    let v = self.dag.mul(nn, f2);
                    self.define(effort_var(b1), v)?;
                    let w = self.dag.mul(nn, f1);
                    self.define(effort_var(b2), w)
                } else {
                    let v = self.dag.div(e1, nn);
                    self.define(flow_var(b2), v)?;
                    let w = self.dag.div(e2, nn);
                    self.define(flow_var(b1), w)
                }
            }
        }
    }

    /// A multiport C with energy `1/2 q^T K q`: one state per port, `e_p = sum_j K_pj q_j`.
    fn c_field(&mut self, i: ElemId) -> Result<(), Diagnostic> {
        let model = self.model;
        let el = &model.elements[i];
        let scene = self.scene;
        let k = match &scene.laws[i] {
            Law::CField(k) => k,
            Law::HyperField(h) => return self.hyper_field(i, h),
            _ => return Ok(()),
        };
        let q = self.field_states(i);
        let mut rows: Vec<Vec<Id>> = vec![Vec::new(); el.bonds.len()];
        for t in k {
            let kv = self.dag.constant(t.value);
            rows[t.row].push(self.dag.mul(kv, q[t.col]));
        }
        let mut energy = Vec::new();
        for (p, terms) in rows.into_iter().enumerate() {
            let e = self.dag.sum(terms);
            self.define(effort_var(el.bonds[p]), e)?;
            energy.push(self.dag.mul(q[p], e));
        }
        let total = self.dag.sum(energy);
        let half = self.dag.constant(0.5);
        let h = self.dag.mul(half, total);
        self.energy_terms.push(h);
        Ok(())
    }

    /// A multiport linear R: `e_p = sum_j R_pj f_j` on the flows into its ports.
    fn r_field(&mut self, i: ElemId) -> Result<(), Diagnostic> {
        let model = self.model;
        let el = &model.elements[i];
        let Law::RField(r) = &self.scene.laws[i] else {
            return Ok(());
        };
        let mut f_in = Vec::with_capacity(el.bonds.len());
        for &b in &el.bonds {
            let s = self.dag.constant(model.bonds[b].sign_at(i));
            let f = self.f(b);
            f_in.push(self.dag.mul(s, f));
        }
        let mut rows: Vec<Vec<Id>> = vec![Vec::new(); el.bonds.len()];
        for t in r {
            let rv = self.dag.constant(t.value);
            rows[t.row].push(self.dag.mul(rv, f_in[t.col]));
        }
        for (p, terms) in rows.into_iter().enumerate() {
            let e = self.dag.sum(terms);
            self.define(effort_var(el.bonds[p]), e)?;
        }
        Ok(())
    }

    fn storage(&mut self, i: ElemId) -> Result<(), Diagnostic> {
        let model = self.model;
        let el = &model.elements[i];
        let b = el.bonds[0];
        let is_c = el.kind == ElementKind::C;
        let s = model.bonds[b].sign_at(i);
        let sgn = self.dag.constant(s);
        let (e, f) = (self.e(b), self.f(b));
        let Law::Storage(law) = &self.scene.laws[i] else {
            return Ok(());
        };
        if self.causality.is_integral(i) {
            let k = self.states.len();
            let x = self.dag.state(k);
            let initial = self.scene.init[i].unwrap_or(0.0);
            let suffix = if is_c { "q" } else { "p" };
            self.states.push(StateInfo {
                name: format!("{}.{suffix}", el.name),
                kind: if is_c {
                    StateKind::Displacement
                } else {
                    StateKind::Momentum
                },
                element: i,
                initial,
            });
            self.state_expr.insert(i, x);
            // The port variable is dH/dx; for a linear law, modulus * x.
            let (port, energy) = match law {
                Storage::Linear { modulus } => {
                    let m = self.dag.constant(*modulus);
                    let half = self.dag.constant(0.5 * modulus);
                    let x2 = self.dag.powi(x, 2);
                    (self.dag.mul(m, x), self.dag.mul(half, x2))
                }
                Storage::Energy(h) => {
                    let what = format!("the stored energy of {} `{}`", el.kind.keyword(), el.name);
                    let hx = self.lower_local(h, suffix, x, &what)?;
                    (self.dag.diff(hx, x), hx)
                }
            };
            self.energy_terms.push(energy);
            if is_c {
                self.define(effort_var(b), port)?;
                let dq = self.dag.mul(sgn, f);
                self.dx.push(dq);
            } else {
                let fv = self.dag.mul(sgn, port);
                self.define(flow_var(b), fv)?;
                self.dx.push(e);
            }
        } else {
            // Derivative causality: the energy variable follows its input (q = e / k for a C,
            // p = f_in / k for an I), so the port variable is that input's time derivative,
            // left as an unknown until every state derivative is known.
            let Storage::Linear { modulus } = law else {
                return Ok(());
            };
            let inv = self.dag.constant(1.0 / modulus);
            let d = self.ddt_targets.len();
            let ddt = self.dag.var(2 * self.nb + d);
            let input = if is_c { e } else { self.dag.mul(sgn, f) };
            self.ddt_targets.push(DdtTarget { elem: i, input });
            let x = self.dag.mul(inv, input);
            self.state_expr.insert(i, x);
            let half = self.dag.constant(0.5 / modulus);
            let in2 = self.dag.powi(input, 2);
            let energy = self.dag.mul(half, in2);
            self.energy_terms.push(energy);
            let rate = self.dag.mul(inv, ddt);
            if is_c {
                let v = self.dag.mul(sgn, rate);
                self.define(flow_var(b), v)?;
            } else {
                self.define(effort_var(b), rate)?;
            }
        }
        Ok(())
    }

    /// The elements a set of bond unknowns touches, for loop messages.
    fn loop_message(&self, vars: &[usize]) -> Diagnostic {
        let m = self.model;
        let mut els: Vec<ElemId> = Vec::new();
        for &v in vars {
            let b = &m.bonds[bond_of_var(v)];
            for e in [b.from, b.to] {
                if !matches!(m.elements[e].kind, ElementKind::Zero | ElementKind::One)
                    && !els.contains(&e)
                {
                    els.push(e);
                }
            }
        }
        let first = els
            .iter()
            .copied()
            .find(|&e| m.elements[e].kind == ElementKind::R)
            .or(els.first().copied())
            .unwrap_or(ElemId::new(0));
        let names: Vec<String> = els
            .iter()
            .map(|&e| format!("{} `{}`", m.elements[e].kind.keyword(), m.elements[e].name))
            .collect();
        Diagnostic::new(
            m.elements[first].span,
            format!(
                "nonlinear algebraic loop through {}: it cannot be solved at compile time; make the resistors in the loop linear, or add a storage element (C or I) that breaks the loop",
                names.join(", ")
            ),
        )
    }

    /// Resolves every bond unknown into an expression of states, inputs, time and the
    /// derivative unknowns.
    fn resolve(&mut self) -> Result<HashMap<Id, Id>, Diagnostic> {
        let n = 2 * self.nb;
        let mut defs = Vec::with_capacity(n);
        for v in 0..n {
            match self.defs[v] {
                Some(d) => defs.push(d),
                None => {
                    let b = &self.model.bonds[bond_of_var(v)];
                    return Err(Diagnostic::new(
                        b.span,
                        "internal error: a bond variable has no definition; please report this model",
                    ));
                }
            }
        }
        let unknowns: Vec<Id> = (0..n).map(|v| self.dag.var(v)).collect();
        match solve_system(&mut self.dag, &unknowns, &defs) {
            Ok(sol) => Ok(unknowns.into_iter().zip(sol).collect()),
            Err((SolveError::Nonlinear(_), comp)) => Err(self.loop_message(&comp)),
            Err((SolveError::Singular, comp)) => {
                let mut d = self.loop_message(&comp);
                let names = d
                    .message
                    .split(": ")
                    .next()
                    .unwrap_or("")
                    .replace("nonlinear algebraic loop through ", "");
                d.message = format!(
                    "singular algebraic loop through {names}: it has no unique solution; check the resistor values and bond directions"
                );
                Err(d)
            }
        }
    }
}

/// Builds the explicit equations of one scene.
pub fn build(
    model: &Model,
    causality: &Causality,
    scene: &Scene,
) -> Result<SceneEquations, Diagnostics> {
    build_inner(model, causality, scene).map_err(Diagnostics::from)
}

fn build_inner(
    model: &Model,
    causality: &Causality,
    scene: &Scene,
) -> Result<SceneEquations, Diagnostic> {
    let nb = model.bonds.len();
    let mut b = Builder {
        model,
        causality,
        scene,
        dag: Dag::new(),
        nb,
        defs: vec![None; 2 * nb],
        states: Vec::new(),
        inputs: Vec::new(),
        dx: Vec::new(),
        state_expr: HashMap::new(),
        energy_terms: Vec::new(),
        ddt_targets: Vec::new(),
        port_state: HashMap::new(),
        hyper_constraints: Vec::new(),
        contact_roots: Default::default(),
    };
    for i in model.elements.indices() {
        b.element(i)?;
    }
    b.contacts()?;
    b.frictions()?;
    let resolved = b.resolve()?;

    // Powers, outputs and energy in terms of the bond unknowns, resolved with them.
    let (source_power, dissipation) = b.power_terms();
    let energy = {
        let t = std::mem::take(&mut b.energy_terms);
        b.dag.sum(t)
    };
    let out_roots = b.output_roots(energy, source_power, dissipation);

    let mut roots: Vec<Id> = b.dx.clone();
    let nx = roots.len();
    roots.extend(b.ddt_targets.iter().map(|t| t.input));
    let nd = b.ddt_targets.len();
    roots.extend([energy, source_power, dissipation]);
    roots.extend(out_roots.iter().copied());
    let mut constraint_names: Vec<NamedOutput> = std::mem::take(&mut b.hyper_constraints);
    constraint_names.append(&mut b.contact_roots.constraints);
    roots.extend(constraint_names.iter().map(|c| c.value));
    let mut roots = b.dag.substitute_all(&roots, &resolved);

    if nd > 0 {
        roots = b.derivative_causality(roots, nx)?;
    }

    // States held constant (zero derivative) become constants.
    let (states, roots) =
        finish::drop_constant_states(&mut b.dag, std::mem::take(&mut b.states), roots);
    let nx = states.len();
    let derivative = roots[..nx].to_vec();
    let rest = &roots[nx + nd..];
    let (energy, source_power, dissipation) = (rest[0], rest[1], rest[2]);
    let ny = model.outputs.len();
    let outputs: Vec<NamedOutput> = model
        .outputs
        .iter()
        .zip(rest[3..3 + ny].iter().copied())
        .map(|(o, value)| NamedOutput {
            name: o.name.clone(),
            value,
        })
        .collect();
    let constraints: Vec<NamedOutput> = constraint_names
        .into_iter()
        .zip(rest[3 + model.outputs.len()..].iter().copied())
        .map(|(c, value)| NamedOutput {
            name: c.name,
            value,
        })
        .collect();
    if b.dag.depends_on_any(&roots, |n| matches!(n, Node::Var(_))) {
        return Err(Diagnostic::new(
            model.span,
            "internal error: an unknown survived equation solving; please report this model",
        ));
    }

    let mut dag = b.dag;
    let (jacobian, input_jacobian) = finish::jacobians(&mut dag, &derivative);
    let linear = jacobian
        .iter()
        .chain(&input_jacobian)
        .all(|e| dag.as_const(e.value).is_some());
    let autonomous = !dag.depends_on_any(&derivative, |n| matches!(n, Node::Time));
    let (breakpoints, time_derivative) = if autonomous {
        (Vec::new(), Vec::new())
    } else {
        (
            super::time::breakpoints(&dag, &derivative),
            super::time::time_derivative(&mut dag, &derivative),
        )
    };
    Ok(SceneEquations {
        model: model.name.clone(),
        scene: scene.name.clone(),
        dag,
        states,
        inputs: b.inputs,
        derivative,
        outputs,
        constraints,
        energy,
        source_power,
        dissipation,
        jacobian,
        input_jacobian,
        linear,
        autonomous,
        breakpoints,
        time_derivative,
        horizon: scene.horizon,
        sample: scene.sample,
    })
}
