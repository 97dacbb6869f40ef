//! Friction fields (docs/CONTACT.md): regularized Coulomb friction on the slip velocity of
//! each candidate of a contact field, an R-field whose efforts depend on its flows and on the
//! contact's displacement states (the normal force and the contact tangent). Per candidate:
//!
//! - the tangent `t`: for a circle `(-n_y, n_x)` with `n = (p - c) / |p - c|`, for a flat
//!   face `(1, 0)`; the lever arm `a` of the body's rotation at the contact point: `R` for a
//!   circle (the surface point `c + R n` moves with `v_b + omega R t`), 0 for a flat face;
//! - the slip `s = (v_node - v_body) . t - a omega`;
//! - the force `g = mu N s / sqrt(s^2 + eps_v^2)`, `N` the node's barrier normal force; the
//!   node feels `-g t`, the body `+g t` and the torque `+g a`.
//!
//! The power into the field is `sum g s >= 0`, part of the scene's dissipation like every
//! resistor's; the Jacobian comes from the DAG.

use super::*;
use crate::ir::dag::Func;

impl Builder<'_> {
    /// Every friction field; run after the contacts, whose states and normal forces it uses.
    pub(super) fn frictions(&mut self) -> Result<(), Diagnostic> {
        for i in self.model.elements.indices() {
            if let Law::Friction(f) = &self.scene.laws[i] {
                self.friction(i, f)?;
            }
        }
        Ok(())
    }

    fn friction(&mut self, i: ElemId, fr: &Friction) -> Result<(), Diagnostic> {
        let model = self.model;
        let el = &model.elements[i];
        let Law::Contact(c) = &self.scene.laws[fr.contact] else {
            return Err(Diagnostic::new(
                el.span,
                "internal error: a friction field without its contact law; please report this model",
            ));
        };
        let mut v = Vec::with_capacity(el.bonds.len());
        for &b in &el.bonds {
            let s = self.dag.constant(model.bonds[b].sign_at(i));
            let f = self.f(b);
            v.push(self.dag.mul(s, f));
        }
        let body = self.body_position(fr.contact, c);
        let [vbx, vby, omega] = fr.body_ports.map(|p| v[p]);
        let mu = self.dag.constant(fr.mu);
        let eps2 = self.dag.constant(fr.eps_v * fr.eps_v);
        let mut efforts: Vec<Vec<Id>> = vec![Vec::new(); el.bonds.len()];
        let mut power = Vec::with_capacity(c.nodes.len());
        for (k, node) in c.nodes.iter().enumerate() {
            let [px_port, py_port] = fr.node_ports[k];
            let (vnx, vny) = (v[px_port], v[py_port]);
            let (tx, ty, arm) = match &c.profile {
                Profile::Circle { radius } => {
                    let p = self.node_position(fr.contact, node);
                    let (dx, dy, r) = self.offset(p, body);
                    // t = (-n_y, n_x)
                    let ndy = self.dag.div(dy, r);
                    let tx = self.dag.neg(ndy);
                    let ty = self.dag.div(dx, r);
                    (tx, Some(ty), Some(self.dag.constant(*radius)))
                }
                // A flat face; a polyline body is refused at declaration (sema/bodies/build.rs).
                Profile::Flat { .. } | Profile::Polyline { .. } => {
                    (self.dag.constant(1.0), None, None)
                }
            };
            // s = (v_node - v_body) . t - a omega
            let rx = self.dag.sub(vnx, vbx);
            let mut terms = vec![self.dag.mul(rx, tx)];
            if let Some(ty) = ty {
                let ry = self.dag.sub(vny, vby);
                terms.push(self.dag.mul(ry, ty));
            }
            if let Some(a) = arm {
                let aw = self.dag.mul(a, omega);
                terms.push(self.dag.neg(aw));
            }
            let s = self.dag.sum(terms);
            let pressure = self.contact_roots.outputs[&(fr.contact, ContactOutput::Pressure(k))];
            let area = self.dag.constant(node.area);
            let normal = self.dag.mul(pressure, area);
            let s2 = self.dag.powi(s, 2);
            let q = self.dag.add(s2, eps2);
            let root = self.dag.func(Func::Sqrt, q);
            let phi = self.dag.div(s, root);
            let mun = self.dag.mul(mu, normal);
            let g = self.dag.mul(mun, phi);
            // The node resists with g t (it feels -g t), the body with -g t and -g a.
            let gtx = self.dag.mul(g, tx);
            efforts[px_port].push(gtx);
            efforts[fr.body_ports[0]].push(self.dag.neg(gtx));
            if let Some(ty) = ty {
                let gty = self.dag.mul(g, ty);
                efforts[py_port].push(gty);
                efforts[fr.body_ports[1]].push(self.dag.neg(gty));
            }
            if let Some(a) = arm {
                let ga = self.dag.mul(g, a);
                efforts[fr.body_ports[2]].push(self.dag.neg(ga));
            }
            power.push(self.dag.mul(g, s));
            let ft = self.dag.neg(g);
            let roots = &mut self.contact_roots.outputs;
            roots.insert((i, ContactOutput::Slip(k)), s);
            roots.insert((i, ContactOutput::Traction(k)), ft);
            roots.insert((i, ContactOutput::Normal(k)), normal);
        }
        let bonds = el.bonds.clone();
        let mut total = Vec::with_capacity(bonds.len());
        for (p, terms) in efforts.into_iter().enumerate() {
            let e = self.dag.sum(terms);
            total.push(e);
            self.define(effort_var(bonds[p]), e)?;
        }
        for axis in 0..3 {
            let f = self.dag.neg(total[fr.body_ports[axis]]);
            self.contact_roots
                .outputs
                .insert((i, ContactOutput::FrictionForce(axis)), f);
        }
        let p = self.dag.sum(power);
        self.contact_roots
            .outputs
            .insert((i, ContactOutput::FrictionPower), p);
        Ok(())
    }
}
