//! Expansion of body vector elements, contact fields and body supports into the scalar bond
//! graph; multibonds to bodies and contacts; outputs about them.

use super::*;
use crate::diagnostic::{Diagnostic, Diagnostics, Failure};
use crate::sema::fields::{Fem, FieldKind, dof_label};
use crate::syntax::ast::Segment;
use std::collections::HashMap;

/// One scalar bond of a multibond: the element at `from`, the one at `to`, and the contact
/// or friction port it makes (field, port kind, port label).
type Pair = (ElemId, ElemId, Option<(Field, ContactPort, String)>);

/// A contact field or a friction field (index in `contacts`, `frictions`).
#[derive(Clone, Copy)]
enum Field {
    Contact(usize),
    Friction(usize),
}

/// One side of a multibond this module joins.
#[derive(Clone, Copy)]
enum Side {
    Mesh(usize),
    Body(usize),
    Contact(usize),
    Friction(usize),
}

fn new_element(
    elements: &mut IndexVec<ElemId, Element>,
    name: String,
    span: Span,
    kind: ElementKind,
) -> ElemId {
    elements.push(Element {
        name,
        span,
        kind,
        bonds: Vec::new(),
        ports: Vec::new(),
    })
}

fn join(
    elements: &mut IndexVec<ElemId, Element>,
    bonds: &mut IndexVec<BondId, Bond>,
    from: ElemId,
    to: ElemId,
    span: Span,
) {
    let id = bonds.push(Bond { from, to, span });
    elements[from].bonds.push(id);
    elements[to].bonds.push(id);
}

impl<'a> Bodies<'a> {
    /// Expands every body vector element, contact field and body support.
    pub fn expand(
        &mut self,
        fem: &Fem,
        elements: &mut IndexVec<ElemId, Element>,
        bonds: &mut IndexVec<BondId, Bond>,
        params: &HashMap<String, f64>,
        diags: &mut Diagnostics,
    ) {
        for el in self.field_decls.clone() {
            self.expand_field(el, elements, diags);
        }
        for el in self.contact_decls.clone() {
            let elem = ElemId::new(elements.len());
            match self.contact(el, fem, params, elem, diags) {
                Some(c) => {
                    new_element(elements, el.name.name.clone(), el.name.span, ElementKind::C);
                    self.contacts.push(c);
                }
                None => self.failed.push(el.name.name.clone()),
            }
        }
        for el in self.friction_decls.clone() {
            let elem = ElemId::new(elements.len());
            match self.friction(el, params, elem, diags) {
                Some(f) => {
                    new_element(elements, el.name.name.clone(), el.name.span, ElementKind::R);
                    self.frictions.push(f);
                }
                None => self.failed.push(el.name.name.clone()),
            }
        }
        for b in 0..self.bodies.len() {
            let body = self.bodies[b].clone();
            if !body.fixed.iter().any(|&f| f) {
                continue;
            }
            let Some(j) = self.groups.iter().find(|g| {
                g.body == b && g.kind == ElementKind::One && matches!(g.field, BodyField::Junction)
            }) else {
                diags.error(body.span, format!("`fix` on body `{}` needs a 1-junction over its DOFs, e.g. `1 w = {}.dofs;`", body.name, body.name));
                continue;
            };
            let junctions = j.elems.map(|e| e.unwrap_or(ElemId::new(0)));
            for d in (0..3).filter(|&d| body.fixed[d]) {
                let s = new_element(
                    elements,
                    format!("{}.support[{}]", body.name, body.dof_label(d)),
                    body.span,
                    ElementKind::Sf,
                );
                join(elements, bonds, s, junctions[d], body.span);
                self.supports.push(s);
            }
        }
    }

    fn expand_field(
        &mut self,
        el: &ast::ElementDecl,
        elements: &mut IndexVec<ElemId, Element>,
        diags: &mut Diagnostics,
    ) {
        let Some((path, args, _)) = el.value_path() else {
            return;
        };
        let Some(b) = self.body_index(&path.head().name) else {
            self.failed.push(el.name.name.clone());
            return;
        };
        let Some(Segment::Name(member)) = path.segments.get(1) else {
            return;
        };
        let mut dofs = [true; 3];
        let field = match (el.kind, member.name.as_str(), args) {
            (ElementKind::Zero | ElementKind::One, "dofs", []) => BodyField::Junction,
            (ElementKind::Se | ElementKind::Sf, "dofs", []) => BodyField::Source,
            (ElementKind::Se | ElementKind::Sf, axis, []) if AXES.contains(&axis) => {
                dofs = AXES.map(|a| a == axis);
                BodyField::Source
            }
            (ElementKind::I, "inertia", [m, j]) => BodyField::Inertia(m.clone(), j.clone()),
            (kind, other, _) => {
                let expected = match kind {
                    ElementKind::I => "`BODY.inertia(m, J)`",
                    ElementKind::Se | ElementKind::Sf => {
                        "`BODY.dofs`, or one DOF: `BODY.x`, `BODY.y`, `BODY.theta`"
                    }
                    ElementKind::Zero | ElementKind::One => "`BODY.dofs`",
                    _ => "nothing: a body has junctions, sources and inertia over its DOFs",
                };
                diags.error(
                    member.span,
                    format!(
                        "`{}.{other}` is not a body field for {} `{}`: expected {expected}",
                        path.head().name,
                        kind.keyword(),
                        el.name.name
                    ),
                );
                self.failed.push(el.name.name.clone());
                return;
            }
        };
        let body = &self.bodies[b];
        let elems = [0, 1, 2].map(|d| {
            dofs[d].then(|| {
                new_element(
                    elements,
                    format!("{}[{}]", el.name.name, body.dof_label(d)),
                    el.name.span,
                    el.kind,
                )
            })
        });
        self.groups.push(BodyGroup {
            name: el.name.name.clone(),
            kind: el.kind,
            field,
            body: b,
            elems,
        });
    }

    fn side(&self, fem: &Fem, p: &ast::Path) -> Option<Side> {
        let name = &p.single()?.name;
        if let Some(g) = self.groups.iter().position(|g| &g.name == name) {
            return Some(Side::Body(g));
        }
        if let Some(c) = self.contacts.iter().position(|c| &c.name == name) {
            return Some(Side::Contact(c));
        }
        if let Some(f) = self.frictions.iter().position(|f| &f.name == name) {
            return Some(Side::Friction(f));
        }
        fem.groups
            .iter()
            .position(|g| &g.name == name)
            .map(Side::Mesh)
    }

    /// `bond A -> B` where one side is a body vector element or a contact field: one bond
    /// per common DOF.
    pub fn multibond(
        &mut self,
        decl: &ast::BondDecl,
        fem: &Fem,
        elements: &mut IndexVec<ElemId, Element>,
        bonds: &mut IndexVec<BondId, Bond>,
        diags: &mut Diagnostics,
    ) {
        let (Some(a), Some(b)) = (self.side(fem, &decl.from), self.side(fem, &decl.to)) else {
            diags.error(decl.span, "a multibond to a body or contact joins two vector elements (over a mesh, a body, or a contact field)");
            return;
        };
        let pairs: Vec<Pair> = match (a, b) {
            (Side::Body(x), Side::Body(y)) => self.body_pairs(x, y),
            (Side::Body(x), Side::Contact(c)) => self.body_contact(x, c, false),
            (Side::Contact(c), Side::Body(x)) => self.body_contact(x, c, true),
            (Side::Mesh(g), Side::Contact(c)) => self.mesh_contact(fem, g, c, false),
            (Side::Contact(c), Side::Mesh(g)) => self.mesh_contact(fem, g, c, true),
            (Side::Body(x), Side::Friction(f)) => self.body_friction(x, f, false),
            (Side::Friction(f), Side::Body(x)) => self.body_friction(x, f, true),
            (Side::Mesh(g), Side::Friction(f)) => self.mesh_friction(fem, g, f, false),
            (Side::Friction(f), Side::Mesh(g)) => self.mesh_friction(fem, g, f, true),
            _ => {
                diags.error(decl.span, "these two vector elements are over different things (a mesh, a body, a contact field): bond a body's elements to each other or to a contact over that body, and a mesh junction to a contact over its nodes");
                return;
            }
        };
        if pairs.is_empty() {
            diags.error(decl.span, "these two vector elements have no DOF in common");
            return;
        }
        for (from, to, port) in pairs {
            join(elements, bonds, from, to, decl.span);
            match port {
                Some((Field::Contact(c), p, label)) => {
                    elements[self.contacts[c].elem].ports.push(label);
                    self.contacts[c].ports.push(p);
                }
                Some((Field::Friction(f), p, label)) => {
                    elements[self.frictions[f].elem].ports.push(label);
                    self.frictions[f].ports.push(p);
                }
                None => {}
            }
        }
    }

    fn body_pairs(&self, x: usize, y: usize) -> Vec<Pair> {
        let (gx, gy) = (&self.groups[x], &self.groups[y]);
        if gx.body != gy.body {
            return Vec::new();
        }
        (0..3)
            .filter_map(|d| Some((gx.elems[d]?, gy.elems[d]?, None)))
            .collect()
    }

    fn body_contact(&self, x: usize, c: usize, contact_first: bool) -> Vec<Pair> {
        let (g, ct) = (&self.groups[x], &self.contacts[c]);
        if g.body != ct.body {
            return Vec::new();
        }
        let body = &self.bodies[g.body];
        (0..2)
            .filter_map(|d| {
                let port = Some((Field::Contact(c), ContactPort::Body(d), body.dof_label(d)));
                let e = g.elems[d]?;
                Some(if contact_first {
                    (ct.elem, e, port)
                } else {
                    (e, ct.elem, port)
                })
            })
            .collect()
    }

    /// A body junction and a friction field: the body's x, y and theta.
    fn body_friction(&self, x: usize, f: usize, friction_first: bool) -> Vec<Pair> {
        let (g, fr) = (&self.groups[x], &self.frictions[f]);
        let ct = &self.contacts[fr.contact];
        if g.body != ct.body {
            return Vec::new();
        }
        let body = &self.bodies[g.body];
        (0..3)
            .filter_map(|d| {
                let port = Some((Field::Friction(f), ContactPort::Body(d), body.dof_label(d)));
                let e = g.elems[d]?;
                Some(if friction_first {
                    (fr.elem, e, port)
                } else {
                    (e, fr.elem, port)
                })
            })
            .collect()
    }

    fn mesh_friction(&self, fem: &Fem, g: usize, f: usize, friction_first: bool) -> Vec<Pair> {
        let fr = &self.frictions[f];
        self.mesh_pairs(
            fem,
            g,
            fr.contact,
            Field::Friction(f),
            fr.elem,
            friction_first,
        )
    }

    fn mesh_contact(&self, fem: &Fem, g: usize, c: usize, contact_first: bool) -> Vec<Pair> {
        let elem = self.contacts[c].elem;
        self.mesh_pairs(fem, g, c, Field::Contact(c), elem, contact_first)
    }

    /// A mesh junction and a field over contact `c`'s candidates: their x and y.
    fn mesh_pairs(
        &self,
        fem: &Fem,
        g: usize,
        c: usize,
        field: Field,
        elem: ElemId,
        contact_first: bool,
    ) -> Vec<Pair> {
        let (mg, ct) = (&fem.groups[g], &self.contacts[c]);
        if mg.mesh != ct.mesh || !matches!(mg.field, FieldKind::Junction) {
            return Vec::new();
        }
        let labels = &fem.meshes[mg.mesh].labels;
        let pos: HashMap<usize, usize> = mg.dofs.iter().enumerate().map(|(i, &d)| (d, i)).collect();
        let mut out = Vec::new();
        for (k, &n) in ct.nodes.iter().enumerate() {
            for axis in 0..2 {
                let d = 2 * n + axis;
                let Some(&i) = pos.get(&d) else { continue };
                let port = Some((field, ContactPort::Node(k, axis), dof_label(labels, d)));
                let j = mg.elems[i];
                out.push(if contact_first {
                    (elem, j, port)
                } else {
                    (j, elem, port)
                });
            }
        }
        out
    }

    /// Outputs about bodies and contacts: `touch.fx`, `touch.fy`, `touch.min_gap`,
    /// `touch.pressure` (one per candidate: `touch.r4.p`), `touch.gap` (`touch.r4.gap`),
    /// `roller.vx`, `roller.vy`, `roller.omega` (its velocities, through a 1-junction over
    /// its DOFs). `None` when the path is about neither.
    pub fn output(&self, p: &ast::Path) -> Option<Result<Vec<Output>, Failure>> {
        let head = p.head();
        if self.is_failed(&head.name) {
            return Some(Err(Failure::Reported));
        }
        let var = match p.pair() {
            Some((_, v)) => v,
            None if self.body_index(&head.name).is_some() || self.is_group(&head.name) => {
                return Some(Err(Diagnostic::new(p.span, format!("output a variable of `{}`: a contact's fx, fy, min_gap, width, moment_width, energy, pressure or gap; a body's vx, vy or omega", head.name)).into()));
            }
            None => return None,
        };
        if let Some(c) = self.contacts.iter().position(|c| c.name == head.name) {
            let ct = &self.contacts[c];
            let one = |name: &str, q: ContactOutput| Output {
                name: format!("{}.{name}", ct.name),
                kind: OutputKind::Contact(ct.elem, q),
                span: p.span,
            };
            let per_node = |suffix: &str, q: fn(usize) -> ContactOutput| {
                (0..ct.law.nodes.len())
                    .map(|k| Output {
                        name: format!("{}.{}.{suffix}", ct.name, ct.law.nodes[k].label),
                        kind: OutputKind::Contact(ct.elem, q(k)),
                        span: p.span,
                    })
                    .collect()
            };
            return Some(Ok(match var.name.as_str() {
                "fx" => vec![one("fx", ContactOutput::Force(0))],
                "fy" => vec![one("fy", ContactOutput::Force(1))],
                "min_gap" => vec![one("min_gap", ContactOutput::MinGap)],
                "width" => vec![one("width", ContactOutput::Width)],
                "moment_width" => vec![one("moment_width", ContactOutput::MomentWidth)],
                "energy" => vec![one("energy", ContactOutput::Energy)],
                "pressure" => per_node("p", ContactOutput::Pressure),
                "gap" => per_node("gap", ContactOutput::Gap),
                other => {
                    return Some(Err(Diagnostic::new(var.span, format!("unknown output `{other}` of contact `{}`: expected fx, fy, min_gap, width, moment_width, energy, pressure or gap", ct.name)).into()));
                }
            }));
        }
        if let Some(fr) = self.frictions.iter().find(|f| f.name == head.name) {
            let one = |name: &str, q: ContactOutput| Output {
                name: format!("{}.{name}", fr.name),
                kind: OutputKind::Contact(fr.elem, q),
                span: p.span,
            };
            let labels = &self.contacts[fr.contact].law.nodes;
            let per_node = |suffix: &str, q: fn(usize) -> ContactOutput| {
                (0..labels.len())
                    .map(|k| Output {
                        name: format!("{}.{}.{suffix}", fr.name, labels[k].label),
                        kind: OutputKind::Contact(fr.elem, q(k)),
                        span: p.span,
                    })
                    .collect()
            };
            return Some(Ok(match var.name.as_str() {
                "fx" => vec![one("fx", ContactOutput::FrictionForce(0))],
                "fy" => vec![one("fy", ContactOutput::FrictionForce(1))],
                "torque" => vec![one("torque", ContactOutput::FrictionForce(2))],
                "power" => vec![one("power", ContactOutput::FrictionPower)],
                "slip" => per_node("s", ContactOutput::Slip),
                "traction" => per_node("ft", ContactOutput::Traction),
                "normal" => per_node("n", ContactOutput::Normal),
                other => {
                    return Some(Err(Diagnostic::new(var.span, format!("unknown output `{other}` of friction `{}`: expected fx, fy, torque, power, slip, traction or normal", fr.name)).into()));
                }
            }));
        }
        let b = self.body_index(&head.name)?;
        let d = match var.name.as_str() {
            "vx" => 0,
            "vy" => 1,
            "omega" => 2,
            other => {
                return Some(Err(Diagnostic::new(var.span, format!("unknown output `{other}` of body `{}`: expected vx, vy or omega (its displacement is its contact's port: output the contact's forces and gaps)", head.name)).into()));
            }
        };
        let Some(g) = self.groups.iter().find(|g| {
            g.body == b && g.kind == ElementKind::One && matches!(g.field, BodyField::Junction)
        }) else {
            return Some(Err(Diagnostic::new(
                p.span,
                format!(
                    "body velocities need a 1-junction over its DOFs, e.g. `1 w = {}.dofs;`",
                    head.name
                ),
            )
            .into()));
        };
        Some(Ok(vec![Output {
            name: format!("{}.{}", head.name, var.name),
            kind: OutputKind::Flow(g.elems[d]?),
            span: p.span,
        }]))
    }
}

impl Bodies<'_> {
    /// After the bonds: every contact's ports placed in its law; a candidate DOF or body
    /// DOF without a bond is an error naming the bond to add.
    pub fn finish(&mut self, fem: &Fem, diags: &mut Diagnostics) {
        for ct in &mut self.contacts {
            let mut seen = std::collections::HashSet::new();
            if let Some(&twice) = ct.ports.iter().find(|p| !seen.insert(**p)) {
                let dof = match twice {
                    ContactPort::Node(k, axis) => {
                        format!("{}.{}", ct.law.nodes[k].label, AXES[axis])
                    }
                    ContactPort::Body(axis) => self.bodies[ct.body].dof_label(axis),
                };
                diags.error(
                    ct.span,
                    format!(
                        "contact `{}` is bonded twice at {dof}: bond each junction to it once",
                        ct.name
                    ),
                );
                self.failed.push(ct.name.clone());
                continue;
            }
            for (p, port) in ct.ports.iter().enumerate() {
                match *port {
                    ContactPort::Node(k, axis) => ct.law.nodes[k].ports[axis] = p,
                    ContactPort::Body(axis) => ct.law.body_ports[axis] = p,
                }
            }
            let mesh = &fem.meshes[ct.mesh];
            if let Some((k, _)) = ct
                .law
                .nodes
                .iter()
                .enumerate()
                .find(|(_, n)| n.ports.contains(&usize::MAX))
            {
                diags.error(ct.span, format!("contact `{}` has no bond at node {}: bond it to a 1-junction over the mesh's DOFs, e.g. `bond v -> {};` with `1 v = {}.dofs;`", ct.name, ct.law.nodes[k].label, ct.name, mesh.name));
                self.failed.push(ct.name.clone());
            } else if ct.law.body_ports.contains(&usize::MAX) {
                let body = &self.bodies[ct.body].name;
                diags.error(ct.span, format!("contact `{}` has no bond to body `{body}`: bond it to a 1-junction over the body's DOFs, e.g. `bond w -> {};` with `1 w = {body}.dofs;`", ct.name, ct.name));
                self.failed.push(ct.name.clone());
            }
        }
        for fr in &mut self.frictions {
            let ct = &self.contacts[fr.contact];
            if self.failed.contains(&ct.name) {
                self.failed.push(fr.name.clone());
                continue;
            }
            let mut seen = std::collections::HashSet::new();
            if let Some(&twice) = fr.ports.iter().find(|p| !seen.insert(**p)) {
                let dof = match twice {
                    ContactPort::Node(k, axis) => {
                        format!("{}.{}", ct.law.nodes[k].label, AXES[axis])
                    }
                    ContactPort::Body(axis) => self.bodies[ct.body].dof_label(axis),
                };
                diags.error(
                    fr.span,
                    format!(
                        "friction `{}` is bonded twice at {dof}: bond each junction to it once",
                        fr.name
                    ),
                );
                self.failed.push(fr.name.clone());
                continue;
            }
            for (p, port) in fr.ports.iter().enumerate() {
                match *port {
                    ContactPort::Node(k, axis) => fr.law.node_ports[k][axis] = p,
                    ContactPort::Body(axis) => fr.law.body_ports[axis] = p,
                }
            }
            let mesh = &fem.meshes[ct.mesh].name;
            if let Some(k) = fr
                .law
                .node_ports
                .iter()
                .position(|n| n.contains(&usize::MAX))
            {
                diags.error(fr.span, format!("friction `{}` has no bond at node {}: bond it to the same 1-junction over the mesh's DOFs as its contact, e.g. `bond v -> {};` with `1 v = {mesh}.dofs;`", fr.name, ct.law.nodes[k].label, fr.name));
                self.failed.push(fr.name.clone());
            } else if fr.law.body_ports.contains(&usize::MAX) {
                let body = &self.bodies[ct.body].name;
                diags.error(fr.span, format!("friction `{}` has no bond to body `{body}`: bond it to a 1-junction over the body's DOFs (x, y and theta), e.g. `bond w -> {};` with `1 w = {body}.dofs;`", fr.name, fr.name));
                self.failed.push(fr.name.clone());
            }
        }
    }
}
