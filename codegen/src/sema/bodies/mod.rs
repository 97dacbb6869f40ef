//! Rigid bodies and contact fields (docs/CONTACT.md, docs/LANGUAGE.md §1.11).
//!
//! A planar body `body roller = circle { radius: R, at: [x, y] };` (or `flat { width: W,
//! at: [x, y] }`) has three DOFs, `roller.x`, `roller.y` and `roller.theta`, its
//! displacement from `at`. Vector elements over `roller.dofs` become one scalar element per
//! DOF, as over a mesh's DOFs; `fix roller.theta;` puts a zero-flow source on that DOF. A
//! contact field `C touch = contact(roller, pad.top) { dhat: .., kappa: .. };` is one
//! multiport C whose ports are the candidate nodes' DOFs and the body's x and y, joined by
//! multibonds like any field. A friction field `R slip = friction(touch) { mu: .., eps_v:
//! .. };` is a multiport R over the same candidates and the body's x, y and theta. A source
//! may be over one DOF: `Sf spin = roller.theta;`. The shapes, positions and contact constants are evaluated
//! with the base parameters, like meshes: they decide the graph's shape.

mod build;
mod expand;
mod polygon;

use super::model::*;
use crate::diagnostic::Span;
use crate::syntax::ast::{self, ElementKind, Expr, ExprKind, Value};

/// The names of a body's DOFs, in order.
pub(crate) const AXES: [&str; 3] = ["x", "y", "theta"];

/// A body, evaluated.
#[derive(Clone, Debug)]
pub(crate) struct BodyDecl {
    pub(crate) name: String,
    pub(crate) span: Span,
    pub(crate) profile: Profile,
    pub(crate) at: [f64; 2],
    /// Per DOF, whether a `fix` holds it.
    pub(crate) fixed: [bool; 3],
}

impl BodyDecl {
    pub(crate) fn dof_label(&self, d: usize) -> String {
        format!("{}.{}", self.name, AXES[d])
    }
}

/// What a vector element over a body is.
#[derive(Clone, Debug)]
pub(crate) enum BodyField {
    Junction,
    /// `roller.inertia(m, J)`: mass m on x and y, moment of inertia J on theta.
    Inertia(Expr, Expr),
    /// Effort (Se) or flow (Sf) sources, zero unless a scene sets them.
    Source,
}

#[derive(Clone, Debug)]
pub(crate) struct BodyGroup {
    pub(crate) name: String,
    pub(crate) kind: ElementKind,
    pub(crate) field: BodyField,
    pub(crate) body: usize,
    /// One scalar element per DOF (x, y, theta); a source over one DOF (`Sf spin =
    /// roller.theta;`) has only that one.
    pub(crate) elems: [Option<ElemId>; 3],
}

/// What one port of a contact field is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum ContactPort {
    /// Candidate `k`'s displacement along an axis (0 = x, 1 = y).
    Node(usize, usize),
    /// The body's displacement along an axis.
    Body(usize),
}

#[derive(Clone, Debug)]
pub(crate) struct ContactDecl {
    pub(crate) name: String,
    pub(crate) span: Span,
    pub(crate) elem: ElemId,
    pub(crate) body: usize,
    pub(crate) mesh: usize,
    /// The candidate nodes (mesh node indices) and their labels, positions and areas.
    pub(crate) nodes: Vec<usize>,
    pub(crate) law: Contact,
    /// Per port of the element, in bond order.
    pub(crate) ports: Vec<ContactPort>,
}

/// A friction field `R slip = friction(touch) { mu: .., eps_v: .. };` over a contact's
/// candidates and body.
#[derive(Clone, Debug)]
pub(crate) struct FrictionDecl {
    pub(crate) name: String,
    pub(crate) span: Span,
    pub(crate) elem: ElemId,
    /// Its contact field (index in `contacts`).
    pub(crate) contact: usize,
    pub(crate) law: Friction,
    /// Per port of the element, in bond order (`Body(2)` is theta).
    pub(crate) ports: Vec<ContactPort>,
}

/// The bodies, their vector elements and the contact fields of one model.
#[derive(Default)]
pub struct Bodies<'a> {
    pub(crate) body_decls: Vec<&'a ast::Construct>,
    pub(crate) field_decls: Vec<&'a ast::ElementDecl>,
    pub(crate) contact_decls: Vec<&'a ast::ElementDecl>,
    pub(crate) friction_decls: Vec<&'a ast::ElementDecl>,
    pub(crate) fix_decls: Vec<&'a ast::Path>,
    pub(crate) bodies: Vec<BodyDecl>,
    pub(crate) groups: Vec<BodyGroup>,
    pub(crate) contacts: Vec<ContactDecl>,
    pub(crate) frictions: Vec<FrictionDecl>,
    /// The zero-flow source of every fixed body DOF.
    pub(crate) supports: Vec<ElemId>,
    /// Names whose declaration failed (already reported).
    pub(crate) failed: Vec<String>,
}

impl<'a> Bodies<'a> {
    pub fn add_body(&mut self, c: &'a ast::Construct) {
        self.body_decls.push(c);
    }

    pub fn add_field(&mut self, el: &'a ast::ElementDecl) {
        self.field_decls.push(el);
    }

    /// A contact field or a friction field over one.
    pub fn add_contact(&mut self, el: &'a ast::ElementDecl) {
        if call_name(el) == Some("friction") {
            self.friction_decls.push(el);
        } else {
            self.contact_decls.push(el);
        }
    }

    pub fn add_fix(&mut self, p: &'a ast::Path) {
        self.fix_decls.push(p);
    }

    /// Whether an element declaration is a vector element over a body (`= roller.dofs`).
    pub fn is_field_decl(el: &ast::ElementDecl, body_names: &[&str]) -> bool {
        match &el.value {
            Some(Value::Expr(Expr {
                kind: ExprKind::Path(p) | ExprKind::Call(p, _),
                ..
            })) => p.segments.len() >= 2 && body_names.contains(&p.head().name.as_str()),
            _ => false,
        }
    }

    /// Whether an element declaration is a contact field (`= contact(body, nodes)`) or a
    /// friction field (`= friction(contact)`).
    pub fn is_contact_decl(el: &ast::ElementDecl) -> bool {
        matches!(call_name(el), Some("contact" | "friction"))
    }

    /// Whether `name` was declared but failed its checks.
    pub fn is_failed(&self, name: &str) -> bool {
        self.failed.iter().any(|f| f == name)
    }

    /// Whether `name` is a vector element over a body or a contact field.
    pub fn is_group(&self, name: &str) -> bool {
        self.groups.iter().any(|g| g.name == name)
            || self.contacts.iter().any(|c| c.name == name)
            || self.frictions.iter().any(|f| f.name == name)
    }

    pub(crate) fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
}

/// The name of the function an element declaration calls (`contact`, `friction`).
fn call_name(el: &ast::ElementDecl) -> Option<&str> {
    match &el.value {
        Some(Value::Expr(Expr {
            kind: ExprKind::Call(p, _),
            ..
        })) => p.single().map(|id| id.name.as_str()),
        _ => None,
    }
}
