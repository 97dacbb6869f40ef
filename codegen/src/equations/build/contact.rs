//! Contact fields (docs/CONTACT.md): a multiport C whose energy is the IPC barrier
//! `H = sum_i kappa A_i b(d_i)`, `b(d) = -(d - dhat)^2 ln(d / dhat)` for `d < dhat` and 0
//! beyond, written branch-free as `s = min(d, dhat)`, `b = -(s - dhat)^2 ln(s / dhat)` (C2 at
//! `dhat`). The port efforts are the energy's gradient, taken on the DAG; the Jacobian, as
//! for every law, is the DAG's derivative of the equations, here the barrier's Hessian.
//!
//! A port's displacement is a state. Where the port's 1-junction already carries a
//! displacement state with zero initial value (the stiffness field's port at the same DOF),
//! the contact shares it: the two are equal by construction (one flow, one integral), and a
//! second copy would only add a state whose difference to the first is constant, which
//! makes the static Jacobian singular.

use super::*;
use crate::ir::dag::Func;

/// What the contact pass leaves for the outputs and the admissibility constraints.
#[derive(Default)]
pub(super) struct ContactRoots {
    pub(super) outputs: HashMap<(ElemId, ContactOutput), Id>,
    /// `touch.NODE.gap`, each required > 0.
    pub(super) constraints: Vec<NamedOutput>,
}

impl Builder<'_> {
    /// Every contact field of the scene; run after every other element, so that the ports'
    /// junctions already hold the displacement states the contact shares.
    pub(super) fn contacts(&mut self) -> Result<(), Diagnostic> {
        for i in self.model.elements.indices() {
            if let Law::Contact(c) = &self.scene.laws[i] {
                self.contact(i, c)?;
            }
        }
        Ok(())
    }

    /// A displacement state on port `p`'s 1-junction, with the sign that makes it this
    /// port's displacement (`u_p = sign * q`).
    fn shared_state(&mut self, i: ElemId, p: usize) -> Option<(Id, f64)> {
        let model = self.model;
        let b = model.elements[i].bonds[p];
        let j = model.bonds[b].other(i);
        if model.elements[j].kind != ElementKind::One {
            return None;
        }
        for &b2 in &model.elements[j].bonds {
            let k = model.bonds[b2].other(j);
            if b2 == b || k == i || model.elements[k].kind != ElementKind::C {
                continue;
            }
            let q = if model.elements[k].is_field() {
                let pk = model.elements[k].bonds.iter().position(|&x| x == b2);
                pk.and_then(|index| self.port_state.get(&Port { elem: k, index }).copied())
            } else if self.scene.init[k].unwrap_or(0.0) == 0.0 {
                self.state_expr.get(&k).copied()
            } else {
                None
            };
            if let Some(q) = q.filter(|&q| matches!(self.dag.node(q), Node::State(_))) {
                return Some((q, model.bonds[b].sign_at(i) * model.bonds[b2].sign_at(k)));
            }
        }
        None
    }

    /// The displacement of every port: (state leaf, sign), a shared state or a new one.
    fn contact_ports(&mut self, i: ElemId) -> Vec<(Id, f64)> {
        let model = self.model;
        let el = &model.elements[i];
        let mut out: Vec<(Id, f64)> = Vec::with_capacity(el.bonds.len());
        for (p, &b) in el.bonds.iter().enumerate() {
            let shared = self
                .shared_state(i, p)
                .filter(|(q, _)| !out.iter().any(|(o, _)| o == q));
            let (q, sign) = shared.unwrap_or_else(|| {
                let idx = self.states.len();
                let q = self.dag.state(idx);
                self.states.push(StateInfo {
                    name: el.port_name(p),
                    kind: StateKind::Displacement,
                    element: i,
                    initial: 0.0,
                });
                let s = self.dag.constant(model.bonds[b].sign_at(i));
                let f = self.f(b);
                let dq = self.dag.mul(s, f);
                self.dx.push(dq);
                (q, 1.0)
            });
            let u = if sign < 0.0 { self.dag.neg(q) } else { q };
            self.port_state.insert(Port { elem: i, index: p }, u);
            out.push((q, sign));
        }
        out
    }

    /// The body's current position `at + u_body`, from contact `i`'s displacement states.
    pub(super) fn body_position(&mut self, i: ElemId, c: &Contact) -> (Id, Id) {
        let [ux, uy] = c
            .body_ports
            .map(|p| self.port_state[&Port { elem: i, index: p }]);
        let (ax, ay) = (self.dag.constant(c.at[0]), self.dag.constant(c.at[1]));
        (self.dag.add(ax, ux), self.dag.add(ay, uy))
    }

    /// A candidate's displacement from contact `i`'s states.
    fn node_displacement(&self, i: ElemId, node: &ContactNode) -> [Id; 2] {
        node.ports
            .map(|p| self.port_state[&Port { elem: i, index: p }])
    }

    /// A candidate's current position (undeformed + displacement).
    pub(super) fn node_position(&mut self, i: ElemId, node: &ContactNode) -> (Id, Id) {
        let [ux, uy] = self.node_displacement(i, node);
        let x0 = self.dag.constant(node.position[0]);
        let y0 = self.dag.constant(node.position[1]);
        (self.dag.add(x0, ux), self.dag.add(y0, uy))
    }

    /// `(p - c)` and its length.
    pub(super) fn offset(&mut self, p: (Id, Id), c: (Id, Id)) -> (Id, Id, Id) {
        let dx = self.dag.sub(p.0, c.0);
        let dy = self.dag.sub(p.1, c.1);
        let dx2 = self.dag.powi(dx, 2);
        let dy2 = self.dag.powi(dy, 2);
        let r2 = self.dag.add(dx2, dy2);
        (dx, dy, self.dag.func(Func::Sqrt, r2))
    }

    /// The gap of a candidate at `p` to the body at `c` (docs/CONTACT.md).
    fn gap(&mut self, c: &Contact, p: (Id, Id), body: (Id, Id)) -> Id {
        match &c.profile {
            Profile::Circle { radius } => {
                let (_, _, r) = self.offset(p, body);
                let rc = self.dag.constant(*radius);
                self.dag.sub(r, rc)
            }
            Profile::Flat { .. } => self.dag.sub(body.1, p.1),
            Profile::Polyline { points } => {
                let rx = self.dag.sub(p.0, body.0);
                let ry = self.dag.sub(p.1, body.1);
                self.polygon_distance(points, rx, ry)
            }
        }
    }

    /// A candidate's energy `kappa A b(d)` and pressure `-kappa b'(d)`, branch-free with
    /// `s = min(d, dhat)`: the barrier `b = -(s - dhat)^2 ln(s / dhat)`, or the penalty
    /// `b = 1/2 (dhat - s)^2`.
    fn law_terms(&mut self, c: &Contact, area: f64, d: Id) -> (Id, Id) {
        let dhat = self.dag.constant(c.dhat);
        let s = self.dag.min(d, dhat);
        let kappa = self.dag.constant(c.kappa);
        match c.law {
            ContactLaw::Penalty => {
                let t = self.dag.sub(dhat, s);
                let t2 = self.dag.powi(t, 2);
                let w = self.dag.constant(0.5 * c.kappa * area);
                (self.dag.mul(w, t2), self.dag.mul(kappa, t))
            }
            ContactLaw::Barrier => {
                let t = self.dag.sub(s, dhat);
                let t2 = self.dag.powi(t, 2);
                let inv_dhat = self.dag.constant(1.0 / c.dhat);
                let ratio = self.dag.mul(s, inv_dhat);
                let ln = self.dag.func(Func::Ln, ratio);
                let t2ln = self.dag.mul(t2, ln);
                let w = self.dag.constant(-c.kappa * area);
                // b'(s) = -2 t ln(s / dhat) - t^2 / s.
                let two = self.dag.constant(2.0);
                let two_t = self.dag.mul(two, t);
                let a = self.dag.mul(two_t, ln);
                let bq = self.dag.div(t2, s);
                let slope = self.dag.add(a, bq);
                (self.dag.mul(w, t2ln), self.dag.mul(kappa, slope))
            }
        }
    }

    fn contact(&mut self, i: ElemId, c: &Contact) -> Result<(), Diagnostic> {
        let ports = self.contact_ports(i);
        let body = self.body_position(i, c);
        let mut energy = Vec::with_capacity(c.nodes.len());
        let mut gaps = Vec::with_capacity(c.nodes.len());
        let mut loaded = Vec::with_capacity(c.nodes.len());
        let name = self.model.elements[i].name.clone();
        for (k, node) in c.nodes.iter().enumerate() {
            let p = self.node_position(i, node);
            let d = self.gap(c, p, body);
            gaps.push(d);
            let roots = &mut self.contact_roots;
            roots.outputs.insert((i, ContactOutput::Gap(k)), d);
            if let (true, Some(margin)) = (node.pruned, c.reach) {
                // Out of the body's reach while |u| < margin: margin^2 - |u|^2 > 0.
                let [ux, uy] = self.node_displacement(i, node);
                let ux2 = self.dag.powi(ux, 2);
                let uy2 = self.dag.powi(uy, 2);
                let u2 = self.dag.add(ux2, uy2);
                let m2 = self.dag.constant(margin * margin);
                let value = self.dag.sub(m2, u2);
                let zero = self.dag.constant(0.0);
                let roots = &mut self.contact_roots;
                roots.outputs.insert((i, ContactOutput::Pressure(k)), zero);
                roots.constraints.push(NamedOutput {
                    name: format!("{name}.{}.reach", node.label),
                    value,
                });
                continue;
            }
            let (e, pressure) = self.law_terms(c, node.area, d);
            energy.push(e);
            loaded.push((p.0, pressure));
            let roots = &mut self.contact_roots;
            roots
                .outputs
                .insert((i, ContactOutput::Pressure(k)), pressure);
            if c.law == ContactLaw::Barrier {
                roots.constraints.push(NamedOutput {
                    name: format!("{name}.{}.gap", node.label),
                    value: d,
                });
            }
        }
        let h = self.dag.sum(energy);
        let leaves: Vec<Id> = ports.iter().map(|&(q, _)| q).collect();
        let grad = self.dag.gradient(h, &leaves);
        let bonds = self.model.elements[i].bonds.clone();
        let mut efforts = Vec::with_capacity(bonds.len());
        for (p, &b) in bonds.iter().enumerate() {
            let e = if ports[p].1 < 0.0 {
                self.dag.neg(grad[p])
            } else {
                grad[p]
            };
            efforts.push(e);
            self.define(effort_var(b), e)?;
        }
        for axis in 0..2 {
            let f = self.dag.neg(efforts[c.body_ports[axis]]);
            self.contact_roots
                .outputs
                .insert((i, ContactOutput::Force(axis)), f);
        }
        let dhat = self.dag.constant(c.dhat);
        let min_gap = gaps
            .into_iter()
            .reduce(|a, b| self.dag.min(a, b))
            .unwrap_or(dhat);
        let (width, moment) = self.widths(&loaded);
        let roots = &mut self.contact_roots.outputs;
        roots.insert((i, ContactOutput::MinGap), min_gap);
        roots.insert((i, ContactOutput::Width), width);
        roots.insert((i, ContactOutput::MomentWidth), moment);
        roots.insert((i, ContactOutput::Energy), h);
        self.energy_terms.push(h);
        Ok(())
    }

    /// The contact width over the candidates `(x, p)` (current x, pressure): the extent
    /// `max x - min x` of those with `p > 0`, and the pressure-moment width
    /// `2 sqrt(sum p (x - x_c)^2 / sum p)` about `x_c = sum p x / sum p`. Branch-free: the
    /// indicator `h = 1 - H(-p)` (1 where `p > 0`, else 0) selects `h x + (1 - h) L`
    /// exactly, with `L = -+1e300` for the max and the min; `max(extent, 0)` is 0 when fewer
    /// than two touch; `sum p` is floored at the smallest normal number, so no contact gives
    /// 0 (every `p` is 0), not NaN.
    fn widths(&mut self, loaded: &[(Id, Id)]) -> (Id, Id) {
        let one = self.dag.constant(1.0);
        let zero = self.dag.constant(0.0);
        let (mut hi, mut lo) = (Vec::new(), Vec::new());
        let (mut sum_p, mut sum_px) = (Vec::new(), Vec::new());
        for &(x, p) in loaded {
            let minus_p = self.dag.neg(p);
            let off = self.dag.func(Func::Step, minus_p);
            let on = self.dag.sub(one, off);
            let hx = self.dag.mul(on, x);
            for (big, out) in [(-1e300, &mut hi), (1e300, &mut lo)] {
                let b = self.dag.constant(big);
                let rest = self.dag.mul(off, b);
                out.push(self.dag.add(hx, rest));
            }
            sum_p.push(p);
            sum_px.push(self.dag.mul(p, x));
        }
        let extent = match (
            hi.into_iter().reduce(|a, b| self.dag.max(a, b)),
            lo.into_iter().reduce(|a, b| self.dag.min(a, b)),
        ) {
            (Some(max), Some(min)) => {
                let e = self.dag.sub(max, min);
                self.dag.max(e, zero)
            }
            _ => zero,
        };
        let total = self.dag.sum(sum_p);
        let tiny = self.dag.constant(f64::MIN_POSITIVE);
        let den = self.dag.max(total, tiny);
        let first = self.dag.sum(sum_px);
        let xc = self.dag.div(first, den);
        let mut second = Vec::with_capacity(loaded.len());
        for &(x, p) in loaded {
            let r = self.dag.sub(x, xc);
            let r2 = self.dag.powi(r, 2);
            second.push(self.dag.mul(p, r2));
        }
        let m2 = self.dag.sum(second);
        let var = self.dag.div(m2, den);
        let root = self.dag.func(Func::Sqrt, var);
        let two = self.dag.constant(2.0);
        (extent, self.dag.mul(two, root))
    }
}

impl Builder<'_> {
    /// The distance from `(rx, ry)` (about the body's position) to a closed polygon: the
    /// smallest over its edges of the distance to the segment, `|w - u e|` with `u` the
    /// projection parameter clamped to [0, 1]. Branch-free (`min`, `max`). It is C1 but on
    /// the points equidistant to two non-adjacent edges (only ever inside a concave notch's
    /// reach): at a convex vertex the two edges' distances are both the distance to the
    /// vertex, so the profile is rounded there by construction.
    fn polygon_distance(&mut self, points: &[[f64; 2]], rx: Id, ry: Id) -> Id {
        let n = points.len();
        let zero = self.dag.constant(0.0);
        let one = self.dag.constant(1.0);
        let mut dists = Vec::with_capacity(n);
        for k in 0..n {
            let (a, b) = (points[k], points[(k + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let l2 = e[0] * e[0] + e[1] * e[1];
            let ax = self.dag.constant(a[0]);
            let ay = self.dag.constant(a[1]);
            let wx = self.dag.sub(rx, ax);
            let wy = self.dag.sub(ry, ay);
            let ex = self.dag.constant(e[0] / l2);
            let ey = self.dag.constant(e[1] / l2);
            let px = self.dag.mul(ex, wx);
            let py = self.dag.mul(ey, wy);
            let proj = self.dag.add(px, py);
            let lo = self.dag.max(proj, zero);
            let u = self.dag.min(lo, one);
            let (cx, cy) = (self.dag.constant(e[0]), self.dag.constant(e[1]));
            let uex = self.dag.mul(u, cx);
            let uey = self.dag.mul(u, cy);
            let qx = self.dag.sub(wx, uex);
            let qy = self.dag.sub(wy, uey);
            let qx2 = self.dag.powi(qx, 2);
            let qy2 = self.dag.powi(qy, 2);
            let q2 = self.dag.add(qx2, qy2);
            dists.push(self.dag.func(Func::Sqrt, q2));
        }
        dists
            .into_iter()
            .reduce(|a, b| self.dag.min(a, b))
            .unwrap_or(zero)
    }
}
