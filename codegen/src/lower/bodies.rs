//! Per-scene laws of bodies and contact fields: sources set by a scene (`drive.y = ..`),
//! inertia, supports and the contact law.

use crate::diagnostic::{Diagnostics, Span};
use crate::sema::bodies::{AXES, Bodies, BodyField};
use crate::sema::eval::const_value;
use crate::sema::model::*;
use crate::syntax::ast::{self, ElementKind, Expr, ExprKind, Segment, Value};
use std::collections::HashMap;

/// Per-scene values set on body sources: (group, DOF) -> value.
#[derive(Default)]
pub struct BodyOverrides {
    components: HashMap<(usize, usize), Value>,
}

impl Bodies<'_> {
    /// A scene's `drive.y = -0.001 * pulse(0, 1);` or `push.theta = input;`. Returns false
    /// when `a` is not about a body element.
    pub fn apply_override(
        &self,
        a: &ast::Assign,
        params: &HashMap<String, f64>,
        ov: &mut BodyOverrides,
        diags: &mut Diagnostics,
    ) -> bool {
        let head = a.target.head();
        if self.is_failed(&head.name) {
            return true;
        }
        if let Some(f) = self.frictions.iter().find(|f| f.name == head.name) {
            diags.error(a.target.span, format!("friction `{}` takes no scene values: its mu and eps_v are fixed where it is declared", f.name));
            return true;
        }
        if self.contacts.iter().any(|c| c.name == head.name) {
            diags.error(a.target.span, format!("contact `{}` takes no scene values: its dhat and kappa are fixed where it is declared", head.name));
            return true;
        }
        let Some(g) = self.groups.iter().position(|g| g.name == head.name) else {
            return false;
        };
        let group = &self.groups[g];
        let body = &self.bodies[group.body];
        let axis = match &a.target.segments[1..] {
            [Segment::Name(id)] => AXES.iter().position(|x| *x == id.name),
            _ => None,
        };
        let (Some(d), BodyField::Source) =
            (axis.filter(|&d| group.elems[d].is_some()), &group.field)
        else {
            let have: Vec<String> = (0..3)
                .filter(|&d| group.elems[d].is_some())
                .map(|d| format!("`{}.{}`", group.name, AXES[d]))
                .collect();
            diags.error(a.target.span, format!("set one DOF of a body source: {} (a body's inertia is fixed where it is declared)", have.join(" or ")));
            return true;
        };
        if let Value::Expr(e) = &a.value {
            let nonzero = const_value(e, params, "a load").map_or(true, |x| x != 0.0);
            if nonzero && body.fixed[d] && group.kind == ElementKind::Se {
                diags.error(a.target.span, format!("{} is both fixed (by `fix`) and loaded: a load on a support goes straight into the support; load a free DOF or remove the `fix`", body.dof_label(d)));
                return true;
            }
        }
        ov.components.insert((g, d), a.value.clone());
        true
    }

    /// Writes the laws of every element this front end made, for one scene.
    pub fn scene_laws(
        &self,
        params: &HashMap<String, f64>,
        ov: &BodyOverrides,
        laws: &mut IndexVec<ElemId, Law>,
        diags: &mut Diagnostics,
    ) {
        let zero = Expr {
            kind: ExprKind::Number(0.0),
            span: Span::Synthetic,
        };
        for &s in &self.supports {
            laws[s] = Law::Flow(Source::Expr(zero.clone()));
        }
        for (g, group) in self.groups.iter().enumerate() {
            match &group.field {
                BodyField::Junction => {}
                BodyField::Source => {
                    for d in 0..3 {
                        let Some(elem) = group.elems[d] else { continue };
                        let s = match ov.components.get(&(g, d)) {
                            Some(Value::Input(_)) => Source::Input,
                            Some(Value::Expr(e)) => Source::Expr(e.clone()),
                            None => Source::Expr(zero.clone()),
                        };
                        laws[elem] = if group.kind == ElementKind::Se {
                            Law::Effort(s)
                        } else {
                            Law::Flow(s)
                        };
                    }
                }
                BodyField::Inertia(m, j) => {
                    let positive = |e: &Expr, what: &str, diags: &mut Diagnostics| {
                        let ctx = format!("the {what} of `{}`", group.name);
                        match const_value(e, params, &ctx) {
                            Ok(v) if v > 0.0 => Some(v),
                            Ok(v) => {
                                diags.error(
                                    e.span,
                                    format!(
                                        "physically invalid {what} {v} for `{}`: it must be > 0",
                                        group.name
                                    ),
                                );
                                None
                            }
                            Err(d) => {
                                diags.push(d);
                                None
                            }
                        }
                    };
                    if let (Some(m), Some(j)) = (
                        positive(m, "mass", diags),
                        positive(j, "moment of inertia", diags),
                    ) {
                        for (d, v) in [m, m, j].into_iter().enumerate() {
                            if let Some(elem) = group.elems[d] {
                                laws[elem] = Law::Storage(Storage::Linear { modulus: 1.0 / v });
                            }
                        }
                    }
                }
            }
        }
        for ct in &self.contacts {
            if !self.is_failed(&ct.name) {
                laws[ct.elem] = Law::Contact(ct.law.clone());
            }
        }
        for fr in &self.frictions {
            if !self.is_failed(&fr.name) {
                laws[fr.elem] = Law::Friction(fr.law.clone());
            }
        }
    }
}
