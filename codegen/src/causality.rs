//! Causality assignment by the sequential causality assignment procedure (SCAP).
//!
//! Order: sources (their causality is fixed), then storage elements in their preferred
//! integral causality, then resistors (in the causality their law needs), then arbitrary
//! choices on whatever is left; after each choice, constraints propagate through 0- and
//! 1-junctions, TF and GY. A constraint that cannot hold is a causal conflict, reported with
//! both elements that caused it. Storage driven into derivative causality is recorded (the
//! equations eliminate it when linear); nonlinear storage there is an error.

use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::sema::model::*;
use crate::syntax::ast::ElementKind;

/// Which end of a bond sets its effort (the causal stroke is at the other end).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    From,
    To,
}

impl End {
    fn flip(self) -> End {
        match self {
            End::From => End::To,
            End::To => End::From,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Causality {
    /// Per bond, the end whose element sets the effort.
    pub effort_by: IndexVec<BondId, End>,
    /// Storage elements in derivative causality.
    pub derivative: Vec<ElemId>,
}

impl Causality {
    /// Whether `elem` sets the effort on bond `b` (else it sets the flow).
    pub fn sets_effort(&self, model: &Model, b: BondId, elem: ElemId) -> bool {
        end_of(&model.bonds[b], elem) == self.effort_by[b]
    }

    /// Whether the storage element `elem` is in integral causality.
    pub fn is_integral(&self, elem: ElemId) -> bool {
        !self.derivative.contains(&elem)
    }
}

fn end_of(bond: &Bond, elem: ElemId) -> End {
    if bond.from == elem {
        End::From
    } else {
        End::To
    }
}

struct Scap<'m> {
    model: &'m Model,
    effort_by: IndexVec<BondId, Option<End>>,
    /// The element whose choice led to each bond's causality.
    origin: IndexVec<BondId, ElemId>,
    /// Elements whose bonds changed since their rule last ran: only these can change
    /// anything when [`Scap::propagate`] next sweeps, so only these are visited.
    dirty: std::collections::BTreeSet<ElemId>,
}

impl Scap<'_> {
    fn set(&mut self, b: BondId, end: End, origin: ElemId) -> Result<bool, Diagnostic> {
        match self.effort_by[b] {
            Some(e) if e == end => Ok(false),
            Some(_) => Err(self.conflict(origin, self.origin[b], b)),
            None => {
                self.effort_by[b] = Some(end);
                self.origin[b] = origin;
                let bond = &self.model.bonds[b];
                self.dirty.extend([bond.from, bond.to]);
                Ok(true)
            }
        }
    }

    /// Sets whether `elem` sets the effort on `b`.
    fn set_at(
        &mut self,
        b: BondId,
        elem: ElemId,
        elem_sets_effort: bool,
        origin: ElemId,
    ) -> Result<bool, Diagnostic> {
        let end = end_of(&self.model.bonds[b], elem);
        self.set(b, if elem_sets_effort { end } else { end.flip() }, origin)
    }

    /// Whether `elem` sets the effort on `b`, once assigned.
    fn js(&self, b: BondId, elem: ElemId) -> Option<bool> {
        self.effort_by[b].map(|e| e == end_of(&self.model.bonds[b], elem))
    }

    fn conflict(&self, a: ElemId, b: ElemId, bond: BondId) -> Diagnostic {
        let m = self.model;
        let (ea, eb) = (&m.elements[a], &m.elements[b]);
        let bd = &m.bonds[bond];
        let (from, to) = (&m.elements[bd.from].name, &m.elements[bd.to].name);
        let what = |k: ElementKind| match k {
            ElementKind::Se => "imposes an effort",
            ElementKind::Sf => "imposes a flow",
            ElementKind::C | ElementKind::I => "needs its causality",
            _ => "fixes the causality",
        };
        Diagnostic::new(ea.span, format!("causal conflict: {} `{}` {} that {} `{}` already determines (on the bond {from} -> {to}); remove one of the two sources or put a storage or resistive element between them", ea.kind.keyword(), ea.name, what(ea.kind), eb.kind.keyword(), eb.name))
            .with_related(eb.span, format!("{} `{}` is the other element of the conflict", eb.kind.keyword(), eb.name))
    }

    fn junction_conflict(&self, j: ElemId, a: BondId, b: BondId, effort: bool) -> Diagnostic {
        let m = self.model;
        let (oa, ob) = (self.origin[a], self.origin[b]);
        let (ea, eb) = (&m.elements[oa], &m.elements[ob]);
        let jn = &m.elements[j];
        let var = if effort { "effort" } else { "flow" };
        Diagnostic::new(ea.span, format!("causal conflict at {}-junction `{}`: {} `{}` and {} `{}` both impose its common {var}; remove one of them or separate them with a storage or resistive element", jn.kind.keyword(), jn.name, ea.kind.keyword(), ea.name, eb.kind.keyword(), eb.name))
            .with_related(eb.span, format!("{} `{}` is the other element of the conflict", eb.kind.keyword(), eb.name))
    }

    fn undetermined(&self, j: ElemId, effort: bool) -> Diagnostic {
        let m = self.model;
        let jn = &m.elements[j];
        let var = if effort { "effort" } else { "flow" };
        let names: Vec<String> = jn
            .bonds
            .iter()
            .map(|&b| format!("`{}`", m.elements[self.origin[b]].name))
            .collect();
        let mut d = Diagnostic::new(
            jn.span,
            format!(
                "causal conflict at {}-junction `{}`: nothing determines its common {var}; every neighbour ({}) imposes the other variable",
                jn.kind.keyword(),
                jn.name,
                names.join(", ")
            ),
        );
        if let Some(&b) = jn.bonds.first() {
            let o = &m.elements[self.origin[b]];
            d = d.with_related(
                o.span,
                format!(
                    "{} `{}` is one of the elements in conflict",
                    o.kind.keyword(),
                    o.name
                ),
            );
        }
        d
    }

    /// Applies every junction, TF and GY rule until nothing changes: sweeps over the elements
    /// in order, as many times as something changed, but visits only the dirty elements (a
    /// rule whose bonds did not change since it last ran changes nothing), so the result and
    /// the first error are those of full sweeps at a cost linear in the changes, not
    /// quadratic in the model's size.
    fn propagate(&mut self) -> Result<(), Diagnostic> {
        let mut pos = ElemId::new(0);
        loop {
            let next = self.dirty.range(pos..).next().copied();
            let Some(j) = next.or_else(|| self.dirty.first().copied()) else {
                return Ok(());
            };
            self.dirty.remove(&j);
            self.rule(j)?;
            pos = ElemId::new(j.index() + 1);
        }
    }

    fn rule(&mut self, j: ElemId) -> Result<bool, Diagnostic> {
        #[cfg(test)]
        tests::RULES.with(|n| n.set(n.get() + 1));
        let el = &self.model.elements[j];
        let bonds = el.bonds.clone();
        match el.kind {
            ElementKind::Zero | ElementKind::One => {
                // The one "strong" bond: at a 0-junction it brings the effort in (the junction
                // does not set it); at a 1-junction it brings the flow in (the junction sets
                // its effort).
                let strong_js = el.kind == ElementKind::One;
                let strong: Vec<BondId> = bonds
                    .iter()
                    .copied()
                    .filter(|&b| self.js(b, j) == Some(strong_js))
                    .collect();
                let open: Vec<BondId> = bonds
                    .iter()
                    .copied()
                    .filter(|&b| self.js(b, j).is_none())
                    .collect();
                let effort = el.kind == ElementKind::Zero;
                if strong.len() > 1 {
                    return Err(self.junction_conflict(j, strong[0], strong[1], effort));
                }
                let mut changed = false;
                if let [s] = strong[..] {
                    for b in open {
                        changed |= self.set_at(b, j, !strong_js, self.origin[s])?;
                    }
                } else if let [b] = open[..] {
                    let origin = bonds
                        .iter()
                        .find(|&&x| x != b)
                        .map_or(j, |&x| self.origin[x]);
                    changed |= self.set_at(b, j, strong_js, origin)?;
                } else if open.is_empty() {
                    return Err(self.undetermined(j, effort));
                }
                Ok(changed)
            }
            ElementKind::Tf | ElementKind::Gy if bonds.len() == 2 => {
                let (a, b) = (bonds[0], bonds[1]);
                // TF passes effort through (sets it on exactly one port); GY sets it on both
                // or on neither.
                let same = el.kind == ElementKind::Gy;
                match (self.js(a, j), self.js(b, j)) {
                    (Some(x), None) => self.set_at(b, j, if same { x } else { !x }, self.origin[a]),
                    (None, Some(y)) => self.set_at(a, j, if same { y } else { !y }, self.origin[b]),
                    (Some(x), Some(y)) if (x == y) != same => {
                        Err(self.conflict(self.origin[a], self.origin[b], b))
                    }
                    _ => Ok(false),
                }
            }
            _ => Ok(false),
        }
    }
}

/// Assigns causality to every bond of a checked model.
pub fn assign(model: &Model) -> Result<Causality, Diagnostics> {
    let nb = model.bonds.len();
    let mut s = Scap {
        model,
        effort_by: IndexVec::from_elem(None, nb),
        origin: IndexVec::from_elem(ElemId::new(0), nb),
        dirty: model.elements.indices().collect(),
    };
    let run = |s: &mut Scap| -> Result<(), Diagnostic> {
        let els = &model.elements;
        // 1. Sources.
        for (i, el) in els.iter_enumerated() {
            let Some(&b) = el.bonds.first() else { continue };
            match el.kind {
                ElementKind::Se => s.set_at(b, i, true, i)?,
                ElementKind::Sf => s.set_at(b, i, false, i)?,
                _ => continue,
            };
            s.propagate()?;
        }
        // 2. Storage in integral causality where still free (every port of a field).
        for (i, el) in els.iter_enumerated() {
            for &b in &el.bonds {
                if s.effort_by[b].is_some() {
                    continue;
                }
                match el.kind {
                    ElementKind::C => s.set_at(b, i, true, i)?,
                    ElementKind::I => s.set_at(b, i, false, i)?,
                    _ => break,
                };
                s.propagate()?;
            }
        }
        // 3. Resistors, in the causality their law needs (resistance causality when free).
        for (i, el) in els.iter_enumerated() {
            if el.kind != ElementKind::R {
                continue;
            }
            for &b in &el.bonds {
                if s.effort_by[b].is_some() {
                    continue;
                }
                let wants_effort = !matches!(model.scenes[0].laws[i], Law::R(Resistor::Flow(_)));
                s.set_at(b, i, wants_effort, i)?;
                s.propagate()?;
            }
        }
        // 4. Arbitrary choices for what is left (bonds between junctions and two-ports).
        // Bonds are only ever set, so the first open bond moves forward.
        let mut first_open = 0;
        while let Some(k) = s.effort_by.as_slice()[first_open..]
            .iter()
            .position(Option::is_none)
        {
            let b = BondId::new(first_open + k);
            first_open = b.index();
            let from = model.bonds[b].from;
            s.set(b, End::From, from)?;
            s.propagate()?;
        }
        Ok(())
    };
    run(&mut s).map_err(Diagnostics::from)?;
    let effort_by = s.effort_by.iter().map(|e| e.unwrap_or(End::From)).collect();
    let mut c = Causality {
        effort_by,
        derivative: Vec::new(),
    };
    let mut diags = Diagnostics::default();
    for (i, el) in model.elements.iter_enumerated() {
        if el.is_field() {
            // A field's ports are coupled: each must be in its preferred causality.
            let want = el.kind == ElementKind::C || el.kind == ElementKind::R;
            if let Some(p) = el
                .bonds
                .iter()
                .position(|&b| c.sets_effort(model, b, i) != want)
            {
                let what = if el.kind == ElementKind::C {
                    "derivative causality"
                } else {
                    "conductance causality"
                };
                diags.error(el.span, format!("port {} of field {} `{}` is in {what}: a coupled field needs every port in {} causality; remove the source or constraint that fixes the {} there", el.port_name(p), el.kind.keyword(), el.name, if el.kind == ElementKind::C { "integral" } else { "resistance" }, if el.kind == ElementKind::C { "effort" } else { "flow" }));
            }
            continue;
        }
        let Some(&b) = el.bonds.first() else { continue };
        let sets_effort = c.sets_effort(model, b, i);
        match el.kind {
            ElementKind::C | ElementKind::I => {
                let integral = sets_effort == (el.kind == ElementKind::C);
                if integral {
                    continue;
                }
                c.derivative.push(i);
                if model
                    .scenes
                    .iter()
                    .any(|sc| matches!(sc.laws[i], Law::Storage(Storage::Energy(_))))
                {
                    let driver = &model.elements[s.origin[b]];
                    diags.push(
                        Diagnostic::new(el.span, format!("{} `{}` is in derivative causality ({} `{}` fixes its {}), and its law is nonlinear, so it cannot be eliminated: give it a linear law, or put a resistor between it and `{}`", el.kind.keyword(), el.name, driver.kind.keyword(), driver.name, if el.kind == ElementKind::C { "effort" } else { "flow" }, driver.name))
                            .with_related(driver.span, format!("{} `{}` determines the storage's variable", driver.kind.keyword(), driver.name)),
                    );
                }
            }
            ElementKind::R => {
                for sc in &model.scenes {
                    let problem = match (&sc.laws[i], sets_effort) {
                        (Law::R(Resistor::Effort(_)), false) => Some(
                            "its law `e: ...` needs the flow as input, but the graph gives it the effort (conductance causality); write the law as `f: ...` in terms of `e`",
                        ),
                        (Law::R(Resistor::Flow(_)), true) => Some(
                            "its law `f: ...` needs the effort as input, but the graph gives it the flow (resistance causality); write the law as `e: ...` in terms of `f`",
                        ),
                        (Law::R(Resistor::Linear(r)), false) if *r == 0.0 => Some(
                            "its resistance is 0 in conductance causality (f = e / 0); give it a positive resistance or remove it",
                        ),
                        _ => None,
                    };
                    if let Some(p) = problem {
                        diags.error(
                            el.span,
                            format!("R `{}` in scene `{}`: {p}", el.name, sc.name),
                        );
                        break;
                    }
                }
            }
            _ => {}
        }
    }
    diags.finish(c)
}

/// A readable account of the causal graph, one bond a line: `|` marks the causal stroke,
/// at the end that receives the effort.
pub fn dump(model: &Model, c: &Causality) -> String {
    let mut out = format!("model {}\n", model.name);
    let label = |e: ElemId, b: BondId| {
        let el = &model.elements[e];
        let port = el.bonds.iter().position(|&x| x == b).unwrap_or(0);
        format!(
            "{} {}",
            el.kind.keyword(),
            if el.is_field() {
                el.port_name(port)
            } else {
                el.name.clone()
            }
        )
    };
    for (i, b) in model.bonds.iter_enumerated() {
        let (arrow, setter) = match c.effort_by[i] {
            End::From => ("->|", b.from),
            End::To => ("|->", b.to),
        };
        out.push_str(&format!(
            "bond {:>2}: {} {arrow} {}   (effort set by {})\n",
            i.index() + 1,
            label(b.from, i),
            label(b.to, i),
            model.elements[setter].name
        ));
    }
    for (i, el) in model.elements.iter_enumerated() {
        let note = match el.kind {
            ElementKind::C if el.is_field() => {
                let held: Vec<String> = el
                    .bonds
                    .iter()
                    .enumerate()
                    .filter(|&(_, &b)| held_by_zero_flow(model, c, b, i))
                    .map(|(p, _)| el.ports[p].clone())
                    .collect();
                let mut n = format!(
                    "C-field over {} ports, integral causality on every port (states)",
                    el.bonds.len()
                );
                if !held.is_empty() {
                    n.push_str(&format!("; {} ports held by zero-flow sources (Sf = 0), their states eliminated: {}", held.len(), held.join(" ")));
                }
                n
            }
            ElementKind::R if el.is_field() => format!(
                "R-field over {} ports, resistance causality on every port",
                el.bonds.len()
            ),
            ElementKind::C | ElementKind::I if !c.is_integral(i) => {
                "derivative causality (eliminated)".to_string()
            }
            ElementKind::C | ElementKind::I
                if el
                    .bonds
                    .first()
                    .is_some_and(|&b| held_by_zero_flow(model, c, b, i)) =>
            {
                "integral causality, held by a zero-flow source (Sf = 0): state eliminated"
                    .to_string()
            }
            ElementKind::C | ElementKind::I => "integral causality (state)".to_string(),
            ElementKind::R => match el.bonds.first() {
                Some(&b) if c.sets_effort(model, b, i) => {
                    "resistance causality (e = R f)".to_string()
                }
                _ => "conductance causality (f = e / R)".to_string(),
            },
            _ => continue,
        };
        out.push_str(&format!("{} {}: {note}\n", el.kind.keyword(), el.name));
    }
    out
}

/// Whether the flow into `elem` on bond `b` comes from a flow source through a 1-junction
/// (a support): the storage behind it never moves.
fn held_by_zero_flow(model: &Model, c: &Causality, b: BondId, elem: ElemId) -> bool {
    let j = model.bonds[b].other(elem);
    let jn = &model.elements[j];
    if jn.kind != ElementKind::One {
        return model.elements[j].kind == ElementKind::Sf;
    }
    // The junction's strong bond brings its flow in.
    jn.bonds.iter().any(|&x| {
        c.sets_effort(model, x, j)
            && x != b
            && model.elements[model.bonds[x].other(j)].kind == ElementKind::Sf
    })
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;

    thread_local! {
        /// Junction and two-port rules applied on this thread.
        pub static RULES: Cell<usize> = const { Cell::new(0) };
    }

    #[test]
    fn propagation_is_linear_in_a_long_mesh() {
        // A 400 x 1 grid: 802 nodes, about 6,400 elements. Full sweeps after every assignment
        // applied about 10^7 rules (1.8 s); visiting only what changed applies a few per
        // element.
        let text = "model pad {
            material m = elastic { E: 1000.0, nu: 0.3, plane: stress, thickness: 0.005 };
            mesh pad = grid { x: 0.0..0.4, y: 0.0..0.001, cells: 400 x 1, split: diagonal, material: m };
            fix pad.bottom;
            1 v = pad.dofs; C K = pad.stiffness; I M = pad.point_mass(0.01); R D = pad.dashpot(1.0);
            Se load = pad.dofs;
            bond load -> v; bond v -> K; bond v -> M; bond v -> D;
        }";
        let model = crate::lower::lower(crate::sema::analyse(
            &crate::syntax::parse_text(text).unwrap(),
        ))
        .unwrap();
        RULES.with(|n| n.set(0));
        let c = super::assign(&model).unwrap();
        let rules = RULES.with(Cell::get);
        let n = model.elements.len();
        assert!(
            rules <= 4 * (n + model.bonds.len()),
            "{rules} rules for {n} elements"
        );
        // Same causality as before: every mass of a free DOF integral, every fixed one not.
        assert_eq!(c.derivative.len(), 2 * 401);
    }
}
