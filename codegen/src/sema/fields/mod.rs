//! The FEM front end: materials, meshes, named nodes, supports and vector (multibond)
//! elements, expanded into the one scalar bond graph that SCAP and the equations work on.
//!
//! A mesh DOF `d = 2 node + axis` is one component of every vector element over that mesh. A
//! vector junction becomes one scalar junction per DOF, a point-mass I-field or dashpot
//! R-field one scalar element per DOF, the stiffness C-field one multiport element with a
//! port per DOF (its energy `1/2 q^T K q` couples them), and a support one zero-flow source
//! per fixed DOF bonded to that DOF's 1-junction. Nothing here knows about any particular
//! model: the fingertip is one model file among others.

mod expand;
mod mesh;

use super::eval::const_value;
use super::model::*;
use crate::diagnostic::{Diagnostic, Diagnostics, Failure, Span};
use crate::fem::{FemError, Fix, Material, Mesh, Plane, Split, Supports};
use crate::syntax::ast::{self, ElementKind, Expr, ExprKind, Segment, Value};
use std::collections::HashMap;

/// What a vector element is.
#[derive(Clone, Debug)]
pub(crate) enum FieldKind {
    Junction,
    Stiffness,
    PointMass(Expr),
    DensityMass,
    Dashpot(Expr),
    Rayleigh(Expr, Expr),
    /// Effort (Se) or flow (Sf) sources on the DOFs, zero unless a scene sets them.
    Source,
}

#[derive(Clone, Debug)]
pub(crate) struct Group {
    pub(crate) name: String,
    pub(crate) span: Span,
    pub(crate) kind: ElementKind,
    pub(crate) field: FieldKind,
    pub(crate) mesh: usize,
    pub(crate) dofs: Vec<usize>,
    /// The scalar element per DOF, or the one multiport element.
    pub(crate) elems: Vec<ElemId>,
}

#[derive(Clone, Debug)]
pub(crate) struct MeshDecl {
    pub(crate) name: String,
    pub(crate) span: Span,
    pub(crate) mesh: Mesh,
    pub(crate) material: Option<usize>,
    pub(crate) supports: Supports,
    /// Node name per node, for labels.
    pub(crate) labels: Vec<Option<String>>,
}

/// A `node NAME = pad.top[3];` declaration, resolved: node `node` of mesh `mesh`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NamedNode {
    pub(crate) mesh: usize,
    pub(crate) node: usize,
}

/// The zero-flow source that holds one fixed DOF of a mesh.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SupportElem {
    pub(crate) elem: ElemId,
}

/// Materials, meshes, nodes, supports and vector elements of one model.
#[derive(Default)]
pub struct Fem<'a> {
    pub(crate) materials: Vec<&'a ast::Construct>,
    pub(crate) mesh_decls: Vec<&'a ast::Construct>,
    pub(crate) node_decls: Vec<(&'a ast::Ident, &'a Expr)>,
    pub(crate) fix_decls: Vec<&'a ast::Path>,
    pub(crate) field_decls: Vec<&'a ast::ElementDecl>,
    pub(crate) meshes: Vec<MeshDecl>,
    pub(crate) nodes: HashMap<String, NamedNode>,
    pub(crate) groups: Vec<Group>,
    /// The zero-flow source element of every fixed DOF.
    pub(crate) support_elems: Vec<SupportElem>,
    /// Names whose declaration failed (already reported): later uses stay silent, so the user
    /// sees the real error rather than a cascade.
    pub(crate) failed: Vec<String>,
}

pub(crate) fn dof_label(labels: &[Option<String>], d: usize) -> String {
    let node = d / 2;
    let axis = if d.is_multiple_of(2) { "x" } else { "y" };
    match labels.get(node).and_then(|l| l.as_ref()) {
        Some(name) => format!("{name}.{axis}"),
        None => format!("n{node}.{axis}"),
    }
}

pub(crate) fn fem_error(span: Span, what: &str, e: FemError) -> Diagnostic {
    Diagnostic::new(span, format!("{what}: {e}"))
}

impl<'a> Fem<'a> {
    /// The names used by the declarations that fix the bond graph's structure and geometry
    /// (meshes, named nodes, supports), each with what it fixes: these are evaluated once, at
    /// the parameters' declared values, so a scene must not change them.
    pub fn structural_names(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for c in &self.mesh_decls {
            let mut names = Vec::new();
            for f in &c.fields {
                f.value.names(&mut names);
            }
            out.extend(
                names
                    .into_iter()
                    .map(|n| (n, format!("the geometry of mesh `{}`", c.name.name))),
            );
        }
        for (id, e) in &self.node_decls {
            let mut names = Vec::new();
            e.names(&mut names);
            out.extend(
                names
                    .into_iter()
                    .map(|n| (n, format!("which node `{}` is", id.name))),
            );
        }
        for p in &self.fix_decls {
            let mut names = Vec::new();
            p.names_in_indices(&mut names);
            out.extend(
                names
                    .into_iter()
                    .map(|n| (n, format!("the support `fix {}`", p.text()))),
            );
        }
        out
    }

    pub fn add_material(&mut self, c: &'a ast::Construct) {
        self.materials.push(c);
    }
    pub fn add_mesh(&mut self, c: &'a ast::Construct) {
        self.mesh_decls.push(c);
    }
    pub fn add_node(&mut self, id: &'a ast::Ident, p: &'a Expr) {
        self.node_decls.push((id, p));
    }
    pub fn add_fix(&mut self, p: &'a ast::Path) {
        self.fix_decls.push(p);
    }

    /// Whether an element declaration is a vector element over a mesh (`= pad.something`).
    pub fn is_field_decl(el: &ast::ElementDecl, mesh_names: &[&str]) -> bool {
        let head = match &el.value {
            Some(Value::Expr(Expr {
                kind: ExprKind::Path(p),
                ..
            }))
            | Some(Value::Expr(Expr {
                kind: ExprKind::Call(p, _),
                ..
            })) => p,
            _ => return false,
        };
        head.segments.len() >= 2 && mesh_names.contains(&head.head().name.as_str())
    }

    pub fn add_field(&mut self, el: &'a ast::ElementDecl) {
        self.field_decls.push(el);
    }

    /// The meshes' geometry and node names, for the analysed model.
    pub fn mesh_infos(&self) -> Vec<MeshInfo> {
        self.meshes
            .iter()
            .map(|m| MeshInfo {
                name: m.name.clone(),
                mesh: m.mesh.clone(),
                labels: m.labels.clone(),
            })
            .collect()
    }

    /// Whether `name` was declared but failed its checks.
    pub fn is_failed(&self, name: &str) -> bool {
        self.failed.iter().any(|f| f == name)
    }

    pub fn is_group(&self, name: &str) -> bool {
        self.groups.iter().any(|g| g.name == name)
    }

    pub(crate) fn material(
        &self,
        c: &ast::Construct,
        params: &HashMap<String, f64>,
        diags: &mut Diagnostics,
    ) -> Option<Material> {
        let neo_hookean = match c.constructor.name.as_str() {
            "elastic" => false,
            "neo_hookean" => true,
            other => {
                diags.error(c.constructor.span, format!("unknown material kind `{other}`: expected `elastic {{ E: .., nu: .., plane: stress, thickness: .. }}` (linear) or `neo_hookean {{ .. }}` (the same fields, large deformation)"));
                return None;
            }
        };
        let mut vals: HashMap<&str, (f64, Span)> = HashMap::new();
        let mut plane = Plane::Stress;
        let mut ok = true;
        for f in &c.fields {
            let ctx = format!("`{}` of material `{}`", f.name.name, c.name.name);
            match f.name.name.as_str() {
                "plane" => match &f.value.kind {
                    ExprKind::Path(p) if p.single().is_some_and(|i| i.name == "stress") => {
                        plane = Plane::Stress
                    }
                    ExprKind::Path(p) if p.single().is_some_and(|i| i.name == "strain") => {
                        plane = Plane::Strain
                    }
                    _ => {
                        diags.error(
                            f.value.span,
                            format!(
                                "`plane` of material `{}` must be `stress` or `strain`",
                                c.name.name
                            ),
                        );
                        ok = false;
                    }
                },
                "E" | "nu" | "thickness" | "density" => match const_value(&f.value, params, &ctx) {
                    Ok(v) => {
                        vals.insert(&f.name.name, (v, f.value.span));
                    }
                    Err(d) => {
                        diags.push(d);
                        ok = false;
                    }
                },
                other => {
                    diags.error(f.name.span, format!("unknown field `{other}` of material `{}`: expected E, nu, plane, thickness, density", c.name.name));
                    ok = false;
                }
            }
        }
        for req in ["E", "nu", "thickness"] {
            if !vals.contains_key(req) {
                diags.error(
                    c.name.span,
                    format!("material `{}` needs `{req}`", c.name.name),
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
        let (e, nu, t) = (vals["E"], vals["nu"], vals["thickness"]);
        let density = vals.get("density").map(|d| d.0);
        let made = if neo_hookean {
            Material::neo_hookean(e.0, nu.0, t.0, plane, density)
        } else {
            Material::new(e.0, nu.0, t.0, plane, density)
        };
        match made {
            Ok(m) => Some(m),
            Err(err) => {
                let span = match err {
                    FemError::NonPositiveModulus { .. } => e.1,
                    FemError::PoissonOutOfRange { .. }
                    | FemError::IncompressiblePlaneStrain { .. }
                    | FemError::InfiniteLameLambda { .. } => nu.1,
                    FemError::NonPositiveThickness { .. } => t.1,
                    _ => vals.get("density").map_or(c.name.span, |d| d.1),
                };
                diags.push(fem_error(
                    span,
                    &format!("invalid material `{}`", c.name.name),
                    err,
                ));
                None
            }
        }
    }
}

pub(crate) fn is_multiport(groups: &[Group], e: ElemId) -> bool {
    groups.iter().any(|g| {
        matches!(g.field, FieldKind::Stiffness | FieldKind::Rayleigh(..))
            && g.elems.first() == Some(&e)
    })
}

pub(crate) fn e_span(args: Option<&Vec<Expr>>, path: &ast::Path) -> Span {
    args.and_then(|a| a.first()).map_or(path.span, |a| a.span)
}

/// The position of each DOF in a group's list (the first, for a repeated one): `O(1)` lookups
/// where a scan per DOF would make long meshes quadratic.
pub(crate) fn dof_positions(dofs: &[usize]) -> HashMap<usize, usize> {
    let mut m = HashMap::with_capacity(dofs.len());
    for (i, &d) in dofs.iter().enumerate() {
        m.entry(d).or_insert(i);
    }
    m
}
