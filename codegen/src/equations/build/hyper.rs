//! The Neo-Hookean C-field ([`Law::HyperField`], docs/FEM.md): per triangle the deformation
//! gradient `F = [x1 - x0, x2 - x0] [X1 - X0, X2 - X0]^-1` (`x = X + q`) and the energy
//! `t A0 W(F)` as DAG nodes, the port efforts the sum of the elements' local gradients (each
//! element's energy differentiated in its own six displacements only), and one admissibility
//! constraint `J = det F > 0` per element. The tangent stiffness is the scene's symbolic
//! Jacobian of these efforts, like every other Jacobian.

use super::*;
use crate::fem::Plane;
use crate::ir::dag::Func;

/// Newton steps on the plane-stress thickness stretch (nu < 0.5), after the linearized start.
/// The iteration is in `y = ln lambda3` on `g(y) = mu (e^{2y} - 1) + lambda (ln J + y)`,
/// which is increasing and convex, so Newton converges from any start; from the linearized
/// root the error is squared each step (below 1e-15 for `|ln J| < 0.5` after four). The
/// efforts are `dW/dq` with `lambda3` held (exact at the root, where `dW/dlambda3 = S33 = 0`),
/// so only the tangent differentiates through the steps, once.
pub(crate) const THICKNESS_NEWTON_STEPS: usize = 4;

/// The placeholder unknown for the thickness stretch while an element's energy is
/// differentiated: far above the solver's unknowns (bond variables, rates), and substituted
/// before the element is done, so it never reaches the equations.
const FROZEN_STRETCH: usize = u32::MAX as usize - 1;

impl Builder<'_> {
    /// One displacement state per port of field `i`, its rate the flow into the port.
    pub(super) fn field_states(&mut self, i: ElemId) -> Vec<Id> {
        let model = self.model;
        let el = &model.elements[i];
        let mut q = Vec::with_capacity(el.bonds.len());
        for (p, &b) in el.bonds.iter().enumerate() {
            let idx = self.states.len();
            q.push(self.dag.state(idx));
            self.states.push(StateInfo {
                name: el.port_name(p),
                kind: StateKind::Displacement,
                element: i,
                initial: 0.0,
            });
            self.port_state.insert(Port { elem: i, index: p }, q[p]);
            let s = self.dag.constant(model.bonds[b].sign_at(i));
            let f = self.f(b);
            let dq = self.dag.mul(s, f);
            self.dx.push(dq);
        }
        q
    }

    /// A Neo-Hookean C-field: `e_p = d/dq_p sum_e t A0 W(F_e)`.
    pub(super) fn hyper_field(&mut self, i: ElemId, h: &HyperField) -> Result<(), Diagnostic> {
        let bonds = self.model.elements[i].bonds.clone();
        let q = self.field_states(i);
        let mut efforts: Vec<Vec<Id>> = vec![Vec::new(); bonds.len()];
        let mut energy = Vec::with_capacity(h.elements.len());
        let zero = self.dag.constant(0.0);
        for e in &h.elements {
            let local = e.ports.map(|p| p.map_or(zero, |p| q[p]));
            let (w, j, frozen) = self.element_energy(h, e, &local);
            // The thickness stretch is held while differentiating (`dW/dy = S33 = 0` at the
            // root), then substituted: the efforts need no derivative through the Newton steps.
            let thaw: HashMap<Id, Id> = frozen.into_iter().collect();
            for (k, p) in e.ports.iter().enumerate() {
                if let Some(p) = *p {
                    let g = self.dag.diff(w, local[k]);
                    efforts[p].push(self.dag.substitute(g, &thaw));
                }
            }
            let w = self.dag.substitute(w, &thaw);
            energy.push(w);
            self.hyper_constraints.push(NamedOutput {
                name: format!("{}.J", e.name),
                value: j,
            });
        }
        for (p, terms) in efforts.into_iter().enumerate() {
            let e = self.dag.sum(terms);
            self.define(effort_var(bonds[p]), e)?;
        }
        let total = self.dag.sum(energy);
        self.energy_terms.push(total);
        Ok(())
    }

    /// `(t A0 W(F), det F, frozen)` of one element, `q` its six displacements
    /// `[u0, v0, .., v2]`. For compressible plane stress, `W` is written in a placeholder leaf
    /// for `y = ln lambda3` and `frozen` is `(leaf, y(F))`.
    fn element_energy(
        &mut self,
        h: &HyperField,
        e: &HyperElement,
        q: &[Id; 6],
    ) -> (Id, Id, Option<(Id, Id)>) {
        let d = &mut self.dag;
        let z = d.constant(0.0);
        // Current edges: dx[r][c] = edges[r][c] + q(node c + 1, axis r) - q(node 0, axis r).
        let mut dx = [[z; 2]; 2];
        for (r, row) in dx.iter_mut().enumerate() {
            for (c, slot) in row.iter_mut().enumerate() {
                let x0 = d.constant(e.edges[r][c]);
                let rel = d.sub(q[2 * (c + 1) + r], q[r]);
                *slot = d.add(x0, rel);
            }
        }
        let mut f = [[z; 2]; 2];
        for (r, row) in f.iter_mut().enumerate() {
            for (c, slot) in row.iter_mut().enumerate() {
                let terms: Vec<Id> = (0..2)
                    .map(|k| {
                        let m = d.constant(e.inverse[k][c]);
                        d.mul(dx[r][k], m)
                    })
                    .collect();
                *slot = d.sum(terms);
            }
        }
        let (a, b) = (d.mul(f[0][0], f[1][1]), d.mul(f[0][1], f[1][0]));
        let j = d.sub(a, b);
        let squares: Vec<Id> = f.iter().flatten().map(|&x| d.powi(x, 2)).collect();
        let tr_c = d.sum(squares);
        let half_mu = d.constant(0.5 * h.mu);
        let two = d.constant(2.0);
        let mut frozen = None;
        let w = match (h.plane, h.lambda) {
            // Incompressible plane stress: lambda3 = 1 / J, W = mu/2 (tr C + J^-2 - 3), zero
            // at rest.
            (_, None) => {
                let jm2 = d.powi(j, -2);
                let three = d.constant(3.0);
                let s = d.add(tr_c, jm2);
                let s = d.sub(s, three);
                d.mul(half_mu, s)
            }
            // Plane strain: F33 = 1, W = mu/2 (tr C - 2) - mu ln J + lambda/2 (ln J)^2.
            (Plane::Strain, Some(lambda)) => {
                let ln_j = d.func(Func::Ln, j);
                let s = d.sub(tr_c, two);
                let dev = d.mul(half_mu, s);
                let vol = volumetric(d, h.mu, lambda, ln_j);
                d.add(dev, vol)
            }
            // Plane stress, compressible: F33 = lambda3 from S33 = 0, then the 3-D energy
            // with J3 = J lambda3 and I1 = tr C + lambda3^2.
            (Plane::Stress, Some(lambda)) => {
                let ln_j = d.func(Func::Ln, j);
                let y = d.var(FROZEN_STRETCH);
                frozen = Some((y, thickness_log_stretch(d, h.mu, lambda, ln_j)));
                let y2 = d.mul(two, y);
                let l3sq = d.func(Func::Exp, y2);
                let three = d.constant(3.0);
                let i1 = d.add(tr_c, l3sq);
                let s = d.sub(i1, three);
                let dev = d.mul(half_mu, s);
                let ln_j3 = d.add(ln_j, y);
                let vol = volumetric(d, h.mu, lambda, ln_j3);
                d.add(dev, vol)
            }
        };
        let v = d.constant(e.volume);
        (d.mul(v, w), j, frozen)
    }
}

/// `- mu ln J + lambda/2 (ln J)^2`.
fn volumetric(d: &mut Dag, mu: f64, lambda: f64, ln_j: Id) -> Id {
    let m = d.constant(mu);
    let a = d.mul(m, ln_j);
    let hl = d.constant(0.5 * lambda);
    let sq = d.powi(ln_j, 2);
    let b = d.mul(hl, sq);
    d.sub(b, a)
}

/// `y = ln lambda3` with `S33 = 0`: `mu (e^{2y} - 1) + lambda (ln J + y) = 0`, from the
/// linearized root `-lambda ln J / (2 mu + lambda)` by [`THICKNESS_NEWTON_STEPS`] Newton steps,
/// straight-line.
fn thickness_log_stretch(d: &mut Dag, mu: f64, lambda: f64, ln_j: Id) -> Id {
    let c0 = d.constant(-lambda / (2.0 * mu + lambda));
    let mut y = d.mul(c0, ln_j);
    let (m, l, two, one) = (
        d.constant(mu),
        d.constant(lambda),
        d.constant(2.0),
        d.constant(1.0),
    );
    let two_mu = d.constant(2.0 * mu);
    for _ in 0..THICKNESS_NEWTON_STEPS {
        let y2 = d.mul(two, y);
        let e2 = d.func(Func::Exp, y2);
        let em1 = d.sub(e2, one);
        let dev = d.mul(m, em1);
        let s = d.add(ln_j, y);
        let vol = d.mul(l, s);
        let g = d.add(dev, vol);
        let te = d.mul(two_mu, e2);
        let dg = d.add(te, l);
        let step = d.div(g, dg);
        y = d.sub(y, step);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The straight-line Newton solves `S33 = 0` to round-off over the range the doc claims,
    /// for Poisson ratios from 0 to near incompressibility.
    #[test]
    fn the_thickness_stretch_makes_s33_vanish() {
        for nu in [0.0, 0.3, 0.45, 0.49] {
            let (e, mu) = (1000.0, 1000.0 / (2.0 * (1.0 + nu)));
            let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
            let mut d = Dag::new();
            let ln_j = d.state(0);
            let y = thickness_log_stretch(&mut d, mu, lambda, ln_j);
            for l in [-0.5, -0.2, -1e-3, 0.0, 1e-3, 0.2, 0.5] {
                let y = d.eval(&[y], |_| l)[0];
                let g = mu * ((2.0 * y).exp() - 1.0) + lambda * (l + y);
                assert!(
                    g.abs() <= 1e-12 * (mu + lambda),
                    "nu {nu}, ln J {l}: S33 residual {g}"
                );
                // Incompressibility in the limit: lambda3 -> 1 / J as nu -> 0.5.
                if nu == 0.49 {
                    assert!(
                        (y + l).abs() <= 0.1 * l.abs() + 1e-15,
                        "nu {nu}, ln J {l}: {y}"
                    );
                }
            }
        }
    }
}
