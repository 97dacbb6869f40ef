//! Per-scene FEM numerics: scene overrides of vector elements and the laws of every element
//! the FEM front end made (stiffness from the assembled mesh, masses, dashpots, sources).

use crate::diagnostic::{Diagnostic, Diagnostics, Span};
use crate::fem::{Body, Constitutive, FreeSystem};
use crate::sema::eval::const_value;
use crate::sema::fields::{Fem, FieldKind, Group, MeshDecl, dof_label, fem_error};
use crate::sema::model::*;
use crate::syntax::ast::{self, ElementKind, Expr, ExprKind, Segment, Value};
use std::collections::HashMap;

/// Per-scene values set on vector elements.
#[derive(Default)]
pub struct FieldOverrides<'a> {
    values: HashMap<usize, &'a Expr>,
    components: HashMap<(usize, usize), (Value, Span)>,
}

impl<'a> Fem<'a> {
    /// Scene override of a vector element: `M = 0.02`, `load.r4 = [0, -0.01]`,
    /// `load.r4 = input`, `load.r4.y = -0.01`. Returns false when `a` is not about a field.
    pub fn apply_override(
        &self,
        a: &'a ast::Assign,
        params: &HashMap<String, f64>,
        ov: &mut FieldOverrides<'a>,
        diags: &mut Diagnostics,
    ) -> bool {
        let head = a.target.head();
        if self.is_failed(&head.name) {
            return true;
        }
        let Some(g) = self.groups.iter().position(|g| g.name == head.name) else {
            return false;
        };
        let group = &self.groups[g];
        if a.target.segments.len() == 1 {
            match (&group.field, &a.value) {
                (FieldKind::PointMass(_) | FieldKind::Dashpot(_), Value::Expr(e)) => {
                    ov.values.insert(g, e);
                }
                _ => diags.error(a.target.span, format!("`{}` has no single value to override: set its components, e.g. `{}.r4 = [0.0, -0.01];`", group.name, group.name)),
            }
            return true;
        }
        if !matches!(group.field, FieldKind::Source) {
            diags.error(
                a.target.span,
                format!(
                    "only sources over a mesh take per-node values; `{}` is not one",
                    group.name
                ),
            );
            return true;
        }
        // The node part: `load.r4` or `load.r4.y`.
        let mut node_path = a.target.clone();
        node_path.segments.remove(0);
        let axis = match node_path.segments.last() {
            Some(Segment::Name(id))
                if node_path.segments.len() >= 2 && (id.name == "x" || id.name == "y") =>
            {
                let ax = usize::from(id.name == "y");
                node_path.segments.pop();
                Some(ax)
            }
            _ => None,
        };
        node_path.span = a.target.span;
        let node_expr = Expr {
            kind: ExprKind::Path(node_path.clone()),
            span: node_path.span,
        };
        let (m, node) = match self.node_ref(&node_expr, params) {
            Ok(x) => x,
            Err(f) => {
                diags.report(f);
                return true;
            }
        };
        if m != group.mesh {
            diags.error(a.target.span, "that node is on another mesh");
            return true;
        }
        let comps: Vec<(usize, Value)> = match (&a.value, axis) {
            (Value::Input(s), None) => vec![(0, Value::Input(*s)), (1, Value::Input(*s))],
            (v, Some(ax)) => vec![(ax, v.clone())],
            (
                Value::Expr(Expr {
                    kind: ExprKind::Vector(v),
                    ..
                }),
                None,
            ) if v.len() == 2 => v
                .iter()
                .cloned()
                .enumerate()
                .map(|(i, e)| (i, Value::Expr(e)))
                .collect(),
            (Value::Expr(e), None) => {
                diags.error(
                    e.span,
                    format!(
                        "a node load is a vector `[fx, fy]` (or set one direction: `{}.y = ...`)",
                        a.target.text()
                    ),
                );
                return true;
            }
        };
        for (ax, v) in comps {
            let d = 2 * node + ax;
            if !group.dofs.contains(&d) {
                diags.error(
                    a.target.span,
                    format!(
                        "`{}` does not act on {}",
                        group.name,
                        dof_label(&self.meshes[m].labels, d)
                    ),
                );
                continue;
            }
            let nonzero = match &v {
                Value::Input(_) => true,
                Value::Expr(e) => const_value(e, params, "a load").map_or(true, |x| x != 0.0),
            };
            if nonzero && self.meshes[m].supports.is_fixed(d) && group.kind == ElementKind::Se {
                diags.error(a.target.span, format!("{} is both fixed (by `fix`) and loaded: a load on a support goes straight into the support; load a free DOF or remove the support", dof_label(&self.meshes[m].labels, d)));
                continue;
            }
            ov.components.insert((g, d), (v, a.target.span));
        }
        true
    }

    /// Writes the laws of every element this front end made, for one scene.
    pub fn scene_laws(
        &self,
        elements: &IndexVec<ElemId, Element>,
        params: &HashMap<String, f64>,
        ov: &FieldOverrides,
        laws: &mut IndexVec<ElemId, Law>,
        diags: &mut Diagnostics,
    ) {
        let zero = Expr {
            kind: ExprKind::Number(0.0),
            span: Span::Synthetic,
        };
        for s in &self.support_elems {
            laws[s.elem] = Law::Flow(Source::Expr(zero.clone()));
        }
        for (g, group) in self.groups.iter().enumerate() {
            let mesh = &self.meshes[group.mesh];
            let positive = |e: &Expr, what: &str, allow_zero: bool, diags: &mut Diagnostics| {
                group_positive(
                    ov.values.get(&g).copied().unwrap_or(e),
                    group,
                    what,
                    allow_zero,
                    params,
                    diags,
                )
            };
            match &group.field {
                FieldKind::Junction => {}
                FieldKind::Source => {
                    for (i, &d) in group.dofs.iter().enumerate() {
                        let s = match ov.components.get(&(g, d)) {
                            Some((Value::Input(_), _)) => Source::Input,
                            Some((Value::Expr(e), _)) => Source::Expr(e.clone()),
                            None => Source::Expr(zero.clone()),
                        };
                        laws[group.elems[i]] = if group.kind == ElementKind::Se {
                            Law::Effort(s)
                        } else {
                            Law::Flow(s)
                        };
                    }
                }
                FieldKind::PointMass(m) => {
                    if let Some(m) = positive(m, "point mass", false, diags) {
                        for &e in &group.elems {
                            laws[e] = Law::Storage(Storage::Linear { modulus: 1.0 / m });
                        }
                    }
                }
                FieldKind::DensityMass => match self.body(mesh, params) {
                    Some(Ok(b)) => match b.nodal_masses_from_density() {
                        Ok(masses) => {
                            for (i, &d) in group.dofs.iter().enumerate() {
                                laws[group.elems[i]] = Law::Storage(Storage::Linear {
                                    modulus: 1.0 / masses[d / 2],
                                });
                            }
                        }
                        Err(err) => {
                            diags.push(fem_error(group.span, &format!("`{}`", group.name), err))
                        }
                    },
                    Some(Err(d)) => diags.push(d),
                    None => diags.error(
                        group.span,
                        format!(
                            "`{}` needs the mesh `{}` to have a material with a density",
                            group.name, mesh.name
                        ),
                    ),
                },
                FieldKind::Dashpot(r) => {
                    if let Some(r) = positive(r, "damping", true, diags) {
                        for &e in &group.elems {
                            laws[e] = Law::R(Resistor::Linear(r));
                        }
                    }
                }
                FieldKind::Stiffness | FieldKind::Rayleigh(..) => {
                    if let Some(law) =
                        self.multiport_law(group, elements, params, laws, &positive, diags)
                    {
                        laws[group.elems[0]] = law;
                    }
                }
            }
        }
    }

    /// The elastic body of a group's mesh: `None` without a material, the material's first
    /// error when it is invalid.
    fn body(
        &self,
        mesh: &MeshDecl,
        params: &HashMap<String, f64>,
    ) -> Option<Result<Body, Diagnostic>> {
        let mi = mesh.material?;
        let mut d = Diagnostics::default();
        let mat = self.material(self.materials[mi], params, &mut d);
        Some(match mat {
            Some(m) => Ok(Body::new(mesh.mesh.clone(), m)),
            None => Err(d
                .errors
                .into_iter()
                .next()
                .unwrap_or_else(|| Diagnostic::new(mesh.span, "invalid material"))),
        })
    }

    /// The one multiport law of a stiffness C-field or Rayleigh R-field: the assembled
    /// stiffness on the element's ports (plus alpha M for Rayleigh damping).
    fn multiport_law(
        &self,
        group: &Group,
        elements: &IndexVec<ElemId, Element>,
        params: &HashMap<String, f64>,
        laws: &IndexVec<ElemId, Law>,
        positive: &dyn Fn(&Expr, &str, bool, &mut Diagnostics) -> Option<f64>,
        diags: &mut Diagnostics,
    ) -> Option<Law> {
        let mesh = &self.meshes[group.mesh];
        let b = match self.body(mesh, params) {
            Some(Ok(b)) => b,
            Some(Err(d)) => {
                diags.push(d);
                return None;
            }
            None => {
                diags.error(
                    group.span,
                    format!(
                        "`{}` needs a material: add `material: NAME` to mesh `{}`",
                        group.name, mesh.name
                    ),
                );
                return None;
            }
        };
        if let Err(err) = FreeSystem::new(&b, &mesh.supports) {
            diags.push(fem_error(mesh.span, &format!("mesh `{}`", mesh.name), err));
            return None;
        }
        let el = &elements[group.elems[0]];
        let port_of: HashMap<String, usize> = el
            .ports
            .iter()
            .enumerate()
            .map(|(i, l)| (l.clone(), i))
            .collect();
        // One label per DOF, not one per stiffness entry.
        let port_vec: Vec<Option<usize>> = (0..mesh.mesh.dof_count())
            .map(|d| port_of.get(&dof_label(&mesh.labels, d)).copied())
            .collect();
        let port = |d: usize| port_vec.get(d).copied().flatten();
        if let Some(&missing) = group.dofs.iter().find(|&&d| port(d).is_none()) {
            diags.error(group.span, format!("`{}` has no bond at DOF {}: bond it to a junction over all the mesh's DOFs, e.g. `bond v -> {};`", group.name, dof_label(&mesh.labels, missing), group.name));
            return None;
        }
        let k = b.assemble_triplets();
        let law = match &group.field {
            FieldKind::Stiffness if b.material().law() == Constitutive::NeoHookean => {
                Law::HyperField(hyper_field(&b, &mesh.name, port))
            }
            FieldKind::Stiffness => Law::CField(port_triplets(&k, port, 1.0, &[])),
            FieldKind::Rayleigh(alpha, beta) => {
                let (Some(alpha), Some(beta)) = (
                    positive(alpha, "Rayleigh alpha", true, diags),
                    positive(beta, "Rayleigh beta", true, diags),
                ) else {
                    return None;
                };
                // alpha M + beta K with M the lumped masses of an I-field over this mesh.
                let masses: Vec<(usize, f64)> = self
                    .groups
                    .iter()
                    .filter(|h| h.mesh == group.mesh && h.kind == ElementKind::I)
                    .flat_map(|h| {
                        h.dofs
                            .iter()
                            .zip(&h.elems)
                            .filter_map(|(&d, &e)| match &laws[e] {
                                Law::Storage(Storage::Linear { modulus }) => {
                                    Some((d, alpha / modulus))
                                }
                                _ => None,
                            })
                    })
                    .collect();
                Law::RField(port_triplets(&k, port, beta, &masses))
            }
            _ => unreachable!("only the multiport fields reach here"),
        };
        Some(law)
    }
}

/// A group's value that must be positive (or, with `allow_zero`, non-negative).
fn group_positive(
    e: &Expr,
    group: &Group,
    what: &str,
    allow_zero: bool,
    params: &HashMap<String, f64>,
    diags: &mut Diagnostics,
) -> Option<f64> {
    match const_value(e, params, &format!("the {what} of `{}`", group.name)) {
        Ok(v) if v > 0.0 || (allow_zero && v == 0.0) => Some(v),
        Ok(v) => {
            diags.error(
                e.span,
                format!(
                    "physically invalid {what} {v} for `{}`: it must be {}",
                    group.name,
                    if allow_zero { ">= 0" } else { "> 0" }
                ),
            );
            None
        }
        Err(d) => {
            diags.push(d);
            None
        }
    }
}

/// The stiffness triplets `k` on the element's ports, scaled, with `extra` added to the
/// diagonal at mesh DOFs; exact zeros dropped.
fn port_triplets(
    k: &[(usize, usize, f64)],
    port: impl Fn(usize) -> Option<usize>,
    scale: f64,
    extra: &[(usize, f64)],
) -> Vec<Triplet> {
    let mut t: Vec<Triplet> = k
        .iter()
        .filter_map(|&(r, c, v)| {
            Some(Triplet {
                row: port(r)?,
                col: port(c)?,
                value: scale * v,
            })
        })
        .collect();
    let mut diag: HashMap<usize, usize> = t
        .iter()
        .enumerate()
        .filter(|(_, x)| x.row == x.col)
        .map(|(i, x)| (x.row, i))
        .collect();
    for &(d, v) in extra {
        if let Some(p) = port(d) {
            match diag.get(&p) {
                Some(&i) => t[i].value += v,
                None => {
                    diag.insert(p, t.len());
                    t.push(Triplet {
                        row: p,
                        col: p,
                        value: v,
                    });
                }
            }
        }
    }
    t.retain(|x| x.value != 0.0);
    t
}

/// The Neo-Hookean law of a mesh's stiffness: per triangle its ports, reference edges and
/// their inverse, and `t A0` (the mesh is valid, so every reference area is positive).
fn hyper_field(b: &Body, mesh: &str, port: impl Fn(usize) -> Option<usize>) -> HyperField {
    let m = b.material();
    let (mu, lambda) = m.lame();
    let elements = (0..b.mesh().triangles().len())
        .map(|t| {
            let dofs = b.element_dofs(t);
            let [p0, p1, p2] = b.mesh().corners(t);
            let edges = [
                [p1[0] - p0[0], p2[0] - p0[0]],
                [p1[1] - p0[1], p2[1] - p0[1]],
            ];
            let det = edges[0][0] * edges[1][1] - edges[0][1] * edges[1][0];
            let inverse = [
                [edges[1][1] / det, -edges[0][1] / det],
                [-edges[1][0] / det, edges[0][0] / det],
            ];
            HyperElement {
                name: format!("{mesh}.e{t}"),
                ports: dofs.map(&port),
                edges,
                inverse,
                volume: m.thickness() * 0.5 * det,
            }
        })
        .collect();
    HyperField {
        mu,
        lambda,
        plane: m.plane(),
        elements,
    }
}
