//! Checks on a scene that its structure cannot make: numbers beyond the range of `f64`, and
//! stored energies without a minimum where the scene starts.
//!
//! Overflow. A parameter can be legal and still make the scene's own numbers overflow: with
//! a mass of 1e-300 the dissipation `c v^2 = c p^2 / m^2` has the coefficient 2e602, so a run
//! writes `inf` from finite states. A scene is refused when a value at its initial state is
//! not finite (the derivative, the outputs, the energy and the powers; values that depend on
//! an input are skipped, since inputs are unknown here), or, for a linear scene, when one of
//! its constant coefficients is not: the Jacobian's entries, and the outputs, energy and
//! powers at each unit state `x = e_i` (the quadratic forms' coefficients). The error names
//! the element with the most extreme value, which is nearly always the one to rescale.
//!
//! Energies. A storage law `H` whose energy has no minimum at the initial state (a negative
//! second derivative, or a vanishing one followed by an odd-order term, as in `q^3` at 0) runs
//! away, and integrators fail far from the model with "step size too small". That is decided
//! from the first four derivatives of `H` at the initial state, and reported as a warning.

use super::SceneEquations;
use crate::causality::Causality;
use crate::diagnostic::{Diagnostic, Span};
use crate::ir::dag::{Dag, Id, Node};
use crate::ir::index::IndexVec;
use crate::sema::expr::{Scope, lower};
use crate::sema::model::{ElemId, Law, Model, Resistor, Scene, Storage};
use crate::syntax::ast::ElementKind;

/// Unit-state probes of a linear scene cost `states * nodes` evaluations; above this the
/// scene is checked at its initial state and through its constant Jacobian only.
const PROBE_BUDGET: usize = 20_000_000;

/// The first quantity of `eq` that is not finite, as an error at the element with the most
/// extreme value (or at the scene), with a key that is the same for every scene blaming that
/// element (one error per culprit is enough).
pub fn overflow(model: &Model, scene: &Scene, eq: &SceneEquations) -> Option<(String, Diagnostic)> {
    let (found, at) = non_finite(eq)?;
    let what = match found {
        Quantity::Derivative(i) => format!("the rate of `{}`", eq.states[i].name),
        Quantity::Output(k) => format!("the output `{}`", eq.outputs[k].name),
        Quantity::Energy => "the stored energy".into(),
        Quantity::Power => "the source power".into(),
        Quantity::Dissipation => "the dissipation".into(),
        Quantity::Jacobian(i, j) => format!(
            "the coefficient d(rate of `{}`)/d(`{}`)",
            eq.states[i].name, eq.states[j].name
        ),
    };
    let at = match at {
        Probe::Initial(v) => format!("is {v} at the initial state"),
        Probe::Coefficient(v) => format!("has the coefficient {v}"),
        Probe::Unit(v, i) => format!(
            "is {v} for `{}` = 1 (one of its coefficients is beyond f64)",
            eq.states[i].name
        ),
    };
    let culprit = extreme_value(model, scene);
    Some(match culprit {
        Some((elem, text, v)) if v.abs().log10().abs() >= 30.0 => {
            let el = &model.elements[elem];
            let blame = format!("{} `{}` has {text} {v:e}", el.kind.keyword(), el.name);
            let msg = format!(
                "{blame}, too large or small for f64 arithmetic (magnitudes up to about 1.8e308) \
                 with the model's other values: in scene `{}`, {what} {at}; rescale the model's units",
                scene.name
            );
            (blame, Diagnostic::new(el.span, msg))
        }
        _ => {
            let msg = format!(
                "in scene `{}`, {what} {at}: check the values and laws at the initial state",
                scene.name
            );
            (msg.clone(), Diagnostic::new(scene.span, msg))
        }
    })
}

#[derive(Clone, Copy)]
enum Quantity {
    Derivative(usize),
    Output(usize),
    Energy,
    Power,
    Dissipation,
    Jacobian(usize, usize),
}

#[derive(Clone, Copy)]
enum Probe {
    Initial(f64),
    Coefficient(f64),
    /// The value at the unit state `x = e_i`.
    Unit(f64, usize),
}

fn non_finite(eq: &SceneEquations) -> Option<(Quantity, Probe)> {
    let mut roots: Vec<(Quantity, Id)> = eq
        .derivative
        .iter()
        .enumerate()
        .map(|(i, &r)| (Quantity::Derivative(i), r))
        .collect();
    roots.extend(
        eq.outputs
            .iter()
            .enumerate()
            .map(|(k, o)| (Quantity::Output(k), o.value)),
    );
    roots.extend([
        (Quantity::Energy, eq.energy),
        (Quantity::Power, eq.source_power),
        (Quantity::Dissipation, eq.dissipation),
    ]);
    let dag = &eq.dag;
    // Which nodes depend on an input, in one pass (ids are a topological order).
    let mut on_input: IndexVec<Id, bool> = IndexVec::from_elem(false, dag.len());
    for (id, node) in dag.nodes().iter_enumerated() {
        on_input[id] = matches!(node, Node::Input(_)) || node.children().any(|c| on_input[c]);
    }
    roots.retain(|&(_, r)| !on_input[r]);
    let ids: Vec<Id> = roots.iter().map(|r| r.1).collect();
    let x0: Vec<f64> = eq.states.iter().map(|s| s.initial).collect();
    let at = |x: &[f64]| {
        dag.eval(&ids, |n| match *n {
            Node::State(i) => x.get(i as usize).copied().unwrap_or(0.0),
            _ => 0.0,
        })
    };
    let bad = |vals: Vec<f64>| {
        vals.into_iter()
            .zip(&roots)
            .find(|(v, _)| !v.is_finite())
            .map(|(v, r)| (r.0, v))
    };
    if let Some((q, v)) = bad(at(&x0)) {
        return Some((q, Probe::Initial(v)));
    }
    if !eq.linear {
        return None;
    }
    for e in &eq.jacobian {
        let (i, j, id) = (e.row, e.col, e.value);
        if let Some(v) = dag.as_const(id).filter(|v| !v.is_finite()) {
            return Some((Quantity::Jacobian(i, j), Probe::Coefficient(v)));
        }
    }
    let n = eq.states.len();
    if n.saturating_mul(dag.len()) > PROBE_BUDGET {
        return None;
    }
    let mut x = vec![0.0; n];
    for i in 0..n {
        x[i] = 1.0;
        if let Some((q, v)) = bad(at(&x)) {
            return Some((q, Probe::Unit(v, i)));
        }
        x[i] = 0.0;
    }
    None
}

/// The element value (or initial state) farthest from 1 in orders of magnitude: the element,
/// what the value is, and the value.
fn extreme_value(model: &Model, scene: &Scene) -> Option<(ElemId, &'static str, f64)> {
    let mut best: Option<(ElemId, &'static str, f64)> = None;
    let mut consider = |elem: ElemId, what: &'static str, v: f64| {
        if v == 0.0 || !v.is_finite() {
            return;
        }
        let far = |v: f64| v.abs().log10().abs();
        if best.is_none_or(|b| far(v) > far(b.2)) {
            best = Some((elem, what, v));
        }
    };
    for (i, law) in scene.laws.iter_enumerated() {
        let kind = model.elements[i].kind;
        match law {
            Law::Storage(Storage::Linear { modulus }) => {
                if kind == ElementKind::I {
                    consider(i, "the inertia", 1.0 / modulus);
                } else {
                    consider(i, "the compliance", 1.0 / modulus);
                }
            }
            Law::R(Resistor::Linear(r)) => consider(i, "the resistance", *r),
            Law::Tf(n) | Law::Gy(n) => consider(i, "the modulus", *n),
            Law::CField(t) | Law::RField(t) => {
                for e in t {
                    consider(i, "the matrix entry", e.value);
                }
            }
            _ => {}
        }
        if let Some(v) = scene.init.get(i).copied().flatten() {
            consider(i, "the initial state", v);
        }
    }
    best
}

/// Warnings for storage laws `H` whose energy has no minimum at the scene's initial state.
pub fn energy_warnings(model: &Model, causality: &Causality, scene: &Scene) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    for (i, law) in scene.laws.iter_enumerated() {
        let Law::Storage(Storage::Energy(h)) = law else {
            continue;
        };
        if !causality.is_integral(i) {
            continue;
        }
        let el = &model.elements[i];
        let var = if el.kind == ElementKind::C { "q" } else { "p" };
        let x0 = scene.init.get(i).copied().flatten().unwrap_or(0.0);
        let mut dag = Dag::new();
        let x = dag.state(0);
        let locals = [(var, x)];
        let scope = Scope {
            params: &scene.params,
            locals: &locals,
            time: false,
            context: "a stored energy",
        };
        let Ok(hx) = lower(&mut dag, h, &scope) else {
            // Build reports the law's own error.
            continue;
        };
        let mut d = [hx; 5];
        for k in 1..5 {
            d[k] = dag.diff(d[k - 1], x);
        }
        let vals = dag.eval(&d, |n| match n {
            Node::State(_) => x0,
            _ => 0.0,
        });
        if let Some(why) = no_minimum(&vals, var, x0) {
            out.push(energy_warning(
                h.span,
                el.kind.keyword(),
                &el.name,
                var,
                x0,
                &why,
            ));
        }
    }
    out
}

/// Why `H` (its value and first four derivatives at `x0`) has no minimum there, if it
/// decidably has none.
fn no_minimum(d: &[f64], var: &str, x0: f64) -> Option<String> {
    if d.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let at = |k: usize| format!("H{}({var} = {x0})", "'".repeat(k));
    let (d2, d3, d4) = (d[2], d[3], d[4]);
    if d2 < 0.0 {
        return Some(format!("{} = {d2} < 0: a maximum of the energy", at(2)));
    }
    if d2 == 0.0 && d3 != 0.0 {
        return Some(format!(
            "{} = 0 and {} = {d3}: an inflection, the energy decreases on one side",
            at(2),
            at(3)
        ));
    }
    if d2 == 0.0 && d3 == 0.0 && d4 < 0.0 {
        return Some(format!(
            "{} = {} = 0 and {} = {d4} < 0: a maximum of the energy",
            at(2),
            at(3),
            at(4)
        ));
    }
    None
}

fn energy_warning(span: Span, kind: &str, name: &str, var: &str, x0: f64, why: &str) -> Diagnostic {
    Diagnostic::warning(
        span,
        format!(
            "the stored energy of {kind} `{name}` has no minimum at its initial state \
             {var} = {x0} ({why}), so the state runs away and a simulation will likely fail \
             (\"step size too small\"); a storage energy is normally convex, e.g. \
             `H: {var}^2/2`"
        ),
    )
}
