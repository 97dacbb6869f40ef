//! The FEM front end: materials, meshes, named nodes, supports and vector (multibond)
//! elements, expanded into the one scalar bond graph that SCAP and the equations work on.
//!
//! A mesh DOF `d = 2 node + axis` is one component of every vector element over that mesh. A
//! vector junction becomes one scalar junction per DOF, a point-mass I-field or dashpot
//! R-field one scalar element per DOF, the stiffness C-field one multiport element with a
//! port per DOF (its energy `1/2 q^T K q` couples them), and a support one zero-flow source
//! per fixed DOF bonded to that DOF's 1-junction. Nothing here knows about any particular
//! model: the fingertip is one model file among others.

use super::model::*;
use super::{const_value, suggest};
use crate::diagnostic::{Diagnostic, Diagnostics, Span};
use crate::fem::{Body, FemError, Fix, FreeSystem, Material, Mesh, Plane, Split, Supports};
use crate::syntax::ast::{self, ElementKind, Expr, ExprKind, Segment, Value};
use std::collections::HashMap;

/// What a vector element is.
#[derive(Clone, Debug)]
enum FieldKind {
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
struct Group {
    name: String,
    span: Span,
    kind: ElementKind,
    field: FieldKind,
    mesh: usize,
    dofs: Vec<usize>,
    /// The scalar element per DOF, or the one multiport element.
    elems: Vec<ElemId>,
}

#[derive(Clone, Debug)]
struct MeshDecl {
    name: String,
    span: Span,
    mesh: Mesh,
    material: Option<usize>,
    supports: Supports,
    /// Node name per node, for labels.
    labels: Vec<Option<String>>,
}

/// Materials, meshes, nodes, supports and vector elements of one model.
#[derive(Default)]
pub struct Fem<'a> {
    materials: Vec<&'a ast::Construct>,
    mesh_decls: Vec<&'a ast::Construct>,
    node_decls: Vec<(&'a ast::Ident, &'a Expr)>,
    fix_decls: Vec<&'a ast::Path>,
    field_decls: Vec<&'a ast::ElementDecl>,
    meshes: Vec<MeshDecl>,
    nodes: HashMap<String, (usize, usize, Span)>,
    groups: Vec<Group>,
    /// Per support source element: its mesh DOF.
    support_elems: Vec<(ElemId, usize, usize)>,
    /// Names whose declaration failed (already reported): later uses stay silent, so the user
    /// sees the real error rather than a cascade.
    failed: Vec<String>,
}

/// A diagnostic that stands for an error already reported; dropped before rendering.
pub fn poison(span: Span) -> Diagnostic {
    Diagnostic::new(span, String::new())
}

/// Per-scene values set on vector elements.
#[derive(Default)]
pub struct FieldOverrides<'a> {
    values: HashMap<usize, &'a Expr>,
    components: HashMap<(usize, usize), (Value, Span)>,
}

fn dof_label(labels: &[Option<String>], d: usize) -> String {
    let node = d / 2;
    let axis = if d.is_multiple_of(2) { "x" } else { "y" };
    match labels.get(node).and_then(|l| l.as_ref()) {
        Some(name) => format!("{name}.{axis}"),
        None => format!("n{node}.{axis}"),
    }
}

fn fem_error(span: Span, what: &str, e: FemError) -> Diagnostic {
    Diagnostic::new(span, format!("{what}: {e}"))
}

impl<'a> Fem<'a> {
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

    fn material(
        &self,
        c: &ast::Construct,
        params: &HashMap<String, f64>,
        diags: &mut Diagnostics,
    ) -> Option<Material> {
        if c.constructor.name != "elastic" {
            diags.error(c.constructor.span, format!("unknown material kind `{}`: expected `elastic {{ E: .., nu: .., plane: stress, thickness: .. }}`", c.constructor.name));
            return None;
        }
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
        match Material::new(e.0, nu.0, t.0, plane, density) {
            Ok(m) => Some(m),
            Err(err) => {
                let span = match err {
                    FemError::NonPositiveModulus { .. } => e.1,
                    FemError::PoissonOutOfRange { .. }
                    | FemError::IncompressiblePlaneStrain { .. } => nu.1,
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

    /// Builds meshes, nodes and supports (with the model's base parameters).
    pub fn build(&mut self, params: &HashMap<String, f64>, diags: &mut Diagnostics) {
        for c in self.mesh_decls.clone() {
            match self.mesh(c, params, diags) {
                Some(m) => self.meshes.push(m),
                None => self.failed.push(c.name.name.clone()),
            }
        }
        for (id, p) in self.node_decls.clone() {
            match self.node_ref(p, params) {
                Ok((m, n)) => {
                    if self.meshes[m].labels[n].is_none() {
                        self.meshes[m].labels[n] = Some(id.name.clone());
                    }
                    self.nodes.insert(id.name.clone(), (m, n, id.span));
                }
                Err(d) => {
                    diags.push(d);
                    self.failed.push(id.name.clone());
                }
            }
        }
        for p in self.fix_decls.clone() {
            if let Err(d) = self.fix(p, params) {
                diags.push(d);
            }
        }
    }

    fn mesh(
        &self,
        c: &ast::Construct,
        params: &HashMap<String, f64>,
        diags: &mut Diagnostics,
    ) -> Option<MeshDecl> {
        let get = |name: &str| c.fields.iter().find(|f| f.name.name == name);
        let num = |e: &Expr, diags: &mut Diagnostics| match const_value(
            e,
            params,
            &format!("mesh `{}`", c.name.name),
        ) {
            Ok(v) => Some(v),
            Err(d) => {
                diags.push(d);
                None
            }
        };
        let allowed: &[&str] = match c.constructor.name.as_str() {
            "grid" => &["x", "y", "cells", "split", "material"],
            "triangles" => &["nodes", "triangles", "material"],
            other => {
                diags.error(c.constructor.span, format!("unknown mesh kind `{other}`: expected `grid {{ x: a..b, y: c..d, cells: N x M, split: diagonal }}` or `triangles {{ nodes: [[x, y], ..], triangles: [[a, b, c], ..] }}`"));
                return None;
            }
        };
        for f in &c.fields {
            if !allowed.contains(&f.name.name.as_str()) {
                diags.error(
                    f.name.span,
                    format!(
                        "unknown field `{}` of mesh `{}`: expected {}",
                        f.name.name,
                        c.name.name,
                        allowed.join(", ")
                    ),
                );
            }
        }
        let material = match get("material") {
            Some(f) => match &f.value.kind {
                ExprKind::Path(p) if p.single().is_some() => {
                    let name = &p.head().name;
                    match self.materials.iter().position(|m| &m.name.name == name) {
                        Some(i) => Some(i),
                        None => {
                            diags.error(p.span, format!("unknown material `{name}`: declare it with `material {name} = elastic {{ .. }};`"));
                            None
                        }
                    }
                }
                _ => {
                    diags.error(f.value.span, "`material` must name a material");
                    None
                }
            },
            None => None,
        };
        let mesh = if c.constructor.name == "grid" {
            let range = |name: &str, diags: &mut Diagnostics| -> Option<(f64, f64)> {
                let Some(f) = get(name) else {
                    diags.error(
                        c.name.span,
                        format!("grid mesh `{}` needs `{name}: a..b`", c.name.name),
                    );
                    return None;
                };
                match &f.value.kind {
                    ExprKind::Range(a, b) => Some((num(a, diags)?, num(b, diags)?)),
                    _ => {
                        diags.error(f.value.span, format!("`{name}` must be a range `a..b`"));
                        None
                    }
                }
            };
            let (x, y) = (range("x", diags), range("y", diags));
            let cells = match get("cells") {
                Some(f) => match &f.value.kind {
                    ExprKind::Cells(a, b) => {
                        let (a, b) = (num(a, diags), num(b, diags));
                        match (a, b) {
                            (Some(a), Some(b))
                                if a.fract() == 0.0
                                    && b.fract() == 0.0
                                    && a >= 0.0
                                    && b >= 0.0
                                    && a < 1e6
                                    && b < 1e6 =>
                            {
                                Some((f.value.span, (a as usize, b as usize)))
                            }
                            (Some(_), Some(_)) => {
                                diags.error(
                                    f.value.span,
                                    "`cells` must be whole numbers: `cells: 6 x 2`",
                                );
                                None
                            }
                            _ => None,
                        }
                    }
                    _ => {
                        diags.error(
                            f.value.span,
                            "`cells` must be written `NX x NY`, e.g. `cells: 6 x 2`",
                        );
                        None
                    }
                },
                None => {
                    diags.error(
                        c.name.span,
                        format!("grid mesh `{}` needs `cells: NX x NY`", c.name.name),
                    );
                    None
                }
            };
            let split = match get("split") {
                None => Some(Split::Diagonal),
                Some(f) => match &f.value.kind {
                    ExprKind::Path(p) => match p.head().name.as_str() {
                        "diagonal" => Some(Split::Diagonal),
                        "anti_diagonal" | "antidiagonal" => Some(Split::AntiDiagonal),
                        "alternating" => Some(Split::Alternating),
                        other => {
                            diags.error(p.span, format!("unknown split `{other}`: expected diagonal, anti_diagonal or alternating"));
                            None
                        }
                    },
                    _ => {
                        diags.error(
                            f.value.span,
                            "`split` must be diagonal, anti_diagonal or alternating",
                        );
                        None
                    }
                },
            };
            let (x, y, (cspan, cells), split) = (x?, y?, cells?, split?);
            match Mesh::grid(x, y, cells, split) {
                Ok(m) => m,
                Err(e) => {
                    let span = if matches!(
                        e,
                        FemError::ZeroCells { .. } | FemError::TooManyCells { .. }
                    ) {
                        cspan
                    } else {
                        c.name.span
                    };
                    diags.push(fem_error(
                        span,
                        &format!("invalid mesh `{}`", c.name.name),
                        e,
                    ));
                    return None;
                }
            }
        } else {
            let list = |name: &str,
                        width: usize,
                        diags: &mut Diagnostics|
             -> Option<(Span, Vec<Vec<f64>>)> {
                let Some(f) = get(name) else {
                    diags.error(
                        c.name.span,
                        format!("mesh `{}` needs `{name}: [[..], ..]`", c.name.name),
                    );
                    return None;
                };
                let ExprKind::Vector(rows) = &f.value.kind else {
                    diags.error(f.value.span, format!("`{name}` must be a list of lists"));
                    return None;
                };
                let mut out = Vec::new();
                for r in rows {
                    match &r.kind {
                        ExprKind::Vector(v) if v.len() == width => out.push(
                            v.iter()
                                .map(|e| num(e, diags))
                                .collect::<Option<Vec<f64>>>()?,
                        ),
                        _ => {
                            diags.error(
                                r.span,
                                format!("each entry of `{name}` has {width} numbers"),
                            );
                            return None;
                        }
                    }
                }
                Some((f.value.span, out))
            };
            let ((nspan, nodes), (tspan, tris)) =
                (list("nodes", 2, diags)?, list("triangles", 3, diags)?);
            let nodes: Vec<[f64; 2]> = nodes.iter().map(|v| [v[0], v[1]]).collect();
            let mut triangles = Vec::new();
            for t in &tris {
                if t.iter().any(|v| v.fract() != 0.0 || *v < 0.0 || *v > 1e9) {
                    diags.error(
                        tspan,
                        "triangle corners are node indices (whole numbers from 0)",
                    );
                    return None;
                }
                triangles.push([t[0] as usize, t[1] as usize, t[2] as usize]);
            }
            match Mesh::explicit(nodes, triangles) {
                Ok(m) => m,
                Err(e) => {
                    let span = if matches!(
                        e,
                        FemError::NonFiniteNode { .. } | FemError::UnusedNode { .. }
                    ) {
                        nspan
                    } else {
                        tspan
                    };
                    diags.push(fem_error(
                        span,
                        &format!("invalid mesh `{}`", c.name.name),
                        e,
                    ));
                    return None;
                }
            }
        };
        let supports = Supports::new(&mesh);
        let labels = vec![None; mesh.node_count()];
        Some(MeshDecl {
            name: c.name.name.clone(),
            span: c.name.span,
            mesh,
            material,
            supports,
            labels,
        })
    }

    fn mesh_index(&self, name: &str) -> Option<usize> {
        self.meshes.iter().position(|m| m.name == name)
    }

    /// A node set of a mesh: `pad.top`, `pad.top[3]`, `pad.node(3, 2)`, `pad.at(x, y)`, a
    /// named node, or `pad.dofs` (all nodes).
    fn node_set(
        &self,
        e: &Expr,
        params: &HashMap<String, f64>,
    ) -> Result<(usize, Vec<usize>, Span), Diagnostic> {
        let (path, args) = match &e.kind {
            ExprKind::Path(p) => (p, None),
            ExprKind::Call(p, a) => (p, Some(a)),
            _ => {
                return Err(Diagnostic::new(
                    e.span,
                    "expected a node set such as `pad.top`, `pad.top[3]` or `pad.node(3, 2)`",
                ));
            }
        };
        let head = path.head();
        if self.is_failed(&head.name) {
            return Err(poison(head.span));
        }
        if path.segments.len() == 1
            && args.is_none()
            && let Some(&(m, n, _)) = self.nodes.get(&head.name)
        {
            return Ok((m, vec![n], path.span));
        }
        let Some(m) = self.mesh_index(&head.name) else {
            let all = self
                .meshes
                .iter()
                .map(|m| m.name.as_str())
                .chain(self.nodes.keys().map(String::as_str));
            let mut msg = format!("unknown mesh or node `{}`", head.name);
            if let Some(s) = suggest(&head.name, all) {
                msg.push_str(&format!(": did you mean `{s}`?"));
            }
            return Err(Diagnostic::new(head.span, msg));
        };
        let mesh = &self.meshes[m].mesh;
        let Some(Segment::Name(set)) = path.segments.get(1) else {
            return Err(Diagnostic::new(
                path.span,
                format!(
                    "expected a node set of mesh `{}`: bottom, top, left, right, dofs, node(i, j), at(x, y)",
                    head.name
                ),
            ));
        };
        let index_arg = |k: usize| -> Result<f64, Diagnostic> {
            let a = args.and_then(|a| a.get(k)).ok_or_else(|| {
                Diagnostic::new(path.span, format!("`{}` needs its arguments", set.name))
            })?;
            const_value(a, params, "a node coordinate")
        };
        let nodes = match (set.name.as_str(), args) {
            ("bottom", None) => mesh.bottom(),
            ("top", None) => mesh.top(),
            ("left", None) => mesh.left(),
            ("right", None) => mesh.right(),
            ("dofs" | "nodes" | "all", None) => (0..mesh.node_count()).collect(),
            ("node", Some(a)) if a.len() == 2 => {
                let (i, j) = (index_arg(0)?, index_arg(1)?);
                if i < 0.0 || j < 0.0 || i.fract() != 0.0 || j.fract() != 0.0 {
                    return Err(Diagnostic::new(
                        path.span,
                        "grid indices are whole numbers from 0",
                    ));
                }
                vec![
                    mesh.try_grid_node(i as usize, j as usize)
                        .map_err(|e| fem_error(e_span(args, path), "no such node", e))?,
                ]
            }
            ("at", Some(a)) if a.len() == 2 => {
                let (x, y) = (index_arg(0)?, index_arg(1)?);
                let size = mesh
                    .nodes()
                    .iter()
                    .fold(0.0f64, |s, p| s.max(p[0].abs()).max(p[1].abs()))
                    .max(1e-300);
                match mesh.node_at(x, y, 1e-9 * size) {
                    Some(n) => vec![n],
                    None => {
                        return Err(Diagnostic::new(
                            e.span,
                            format!(
                                "no node of mesh `{}` at ({x}, {y}): a node outside the mesh",
                                head.name
                            ),
                        ));
                    }
                }
            }
            (other, _) => {
                return Err(Diagnostic::new(
                    set.span,
                    format!(
                        "unknown node set `{other}` of mesh `{}`: expected bottom, top, left, right, dofs, node(i, j) or at(x, y)",
                        head.name
                    ),
                ));
            }
        };
        // An index picks one node of the set, left to right / bottom to top.
        if let Some(Segment::Index(ix, ispan)) = path.segments.get(2) {
            let k = const_value(ix, params, "a node index")?;
            if k < 0.0 || k.fract() != 0.0 || (k as usize) >= nodes.len() {
                return Err(Diagnostic::new(
                    *ispan,
                    format!(
                        "index {k} is outside `{}.{}`, which has {} nodes (0-based): a node outside the mesh",
                        head.name,
                        set.name,
                        nodes.len()
                    ),
                ));
            }
            return Ok((m, vec![nodes[k as usize]], path.span));
        }
        Ok((m, nodes, path.span))
    }

    fn node_ref(
        &self,
        e: &Expr,
        params: &HashMap<String, f64>,
    ) -> Result<(usize, usize), Diagnostic> {
        let (m, nodes, span) = self.node_set(e, params)?;
        let text = match &e.kind {
            ExprKind::Path(p) | ExprKind::Call(p, _) => p.text(),
            _ => String::new(),
        };
        match nodes[..] {
            [n] => Ok((m, n)),
            _ => Err(Diagnostic::new(
                span,
                format!(
                    "`{text}` is a set of {} nodes: a named node needs one, e.g. `{text}[3]`",
                    nodes.len()
                ),
            )),
        }
    }

    fn fix(&mut self, p: &ast::Path, params: &HashMap<String, f64>) -> Result<(), Diagnostic> {
        // A trailing `.x` / `.y` fixes one direction.
        let (base, which) = match p.segments.last() {
            Some(Segment::Name(id))
                if p.segments.len() >= 2 && (id.name == "x" || id.name == "y") =>
            {
                let mut b = p.clone();
                b.segments.pop();
                (b, if id.name == "x" { Fix::X } else { Fix::Y })
            }
            _ => (p.clone(), Fix::Both),
        };
        let e = Expr {
            kind: ExprKind::Path(base),
            span: p.span,
        };
        let (m, nodes, span) = self.node_set(&e, params)?;
        self.meshes[m]
            .supports
            .fix(&nodes, which)
            .map_err(|e| fem_error(span, "cannot fix", e))?;
        Ok(())
    }

    /// Expands every vector element and support into scalar or multiport elements.
    pub fn expand(
        &mut self,
        elements: &mut Vec<Element>,
        bonds: &mut Vec<Bond>,
        params: &HashMap<String, f64>,
        diags: &mut Diagnostics,
    ) {
        for el in self.field_decls.clone() {
            let Some(Value::Expr(e)) = &el.value else {
                continue;
            };
            let (path, args) = match &e.kind {
                ExprKind::Path(p) => (p, &[][..]),
                ExprKind::Call(p, a) => (p, &a[..]),
                _ => continue,
            };
            let Some(m) = self.mesh_index(&path.head().name) else {
                self.failed.push(el.name.name.clone());
                continue;
            };
            let member = match path.segments.get(1) {
                Some(Segment::Name(id)) => id,
                _ => continue,
            };
            let arg = |k: usize| args.get(k).cloned();
            let (field, node_expr) = match (el.kind, member.name.as_str(), args.len()) {
                (ElementKind::Zero | ElementKind::One, _, 0) => {
                    (FieldKind::Junction, Some(e.clone()))
                }
                (ElementKind::C, "stiffness", 0) => (FieldKind::Stiffness, None),
                (ElementKind::I, "point_mass", 1) => (
                    FieldKind::PointMass(arg(0).unwrap_or_else(|| e.clone())),
                    None,
                ),
                (ElementKind::I, "lumped_mass", 0) => (FieldKind::DensityMass, None),
                (ElementKind::R, "dashpot", 1) => (
                    FieldKind::Dashpot(arg(0).unwrap_or_else(|| e.clone())),
                    None,
                ),
                (ElementKind::R, "rayleigh", 2) => (
                    FieldKind::Rayleigh(
                        arg(0).unwrap_or_else(|| e.clone()),
                        arg(1).unwrap_or_else(|| e.clone()),
                    ),
                    None,
                ),
                (ElementKind::Se | ElementKind::Sf, _, 0) => (FieldKind::Source, Some(e.clone())),
                (kind, other, _) => {
                    let expected = match kind {
                        ElementKind::C => "`pad.stiffness`",
                        ElementKind::I => "`pad.point_mass(m)` or `pad.lumped_mass`",
                        ElementKind::R => "`pad.dashpot(r)` or `pad.rayleigh(alpha, beta)`",
                        ElementKind::Se
                        | ElementKind::Sf
                        | ElementKind::Zero
                        | ElementKind::One => "a node set such as `pad.top` or `pad.dofs`",
                        _ => "nothing: TF and GY have no field form",
                    };
                    diags.error(
                        member.span,
                        format!(
                            "`{}.{other}` is not a field for {} `{}`: expected {expected}",
                            path.head().name,
                            kind.keyword(),
                            el.name.name
                        ),
                    );
                    continue;
                }
            };
            let nodes: Vec<usize> = match node_expr {
                Some(ne) => match self.node_set(&ne, params) {
                    Ok((mm, n, _)) if mm == m => n,
                    Ok(_) => continue,
                    Err(d) => {
                        diags.push(d);
                        continue;
                    }
                },
                None => (0..self.meshes[m].mesh.node_count()).collect(),
            };
            let dofs: Vec<usize> = nodes.iter().flat_map(|&n| [2 * n, 2 * n + 1]).collect();
            let labels = &self.meshes[m].labels;
            let multiport = matches!(field, FieldKind::Stiffness | FieldKind::Rayleigh(..));
            let mut elems = Vec::new();
            if multiport {
                elems.push(elements.len());
                elements.push(Element {
                    name: el.name.name.clone(),
                    span: el.name.span,
                    kind: el.kind,
                    bonds: Vec::new(),
                    ports: Vec::new(),
                });
            } else {
                for &d in &dofs {
                    elems.push(elements.len());
                    elements.push(Element {
                        name: format!("{}[{}]", el.name.name, dof_label(labels, d)),
                        span: el.name.span,
                        kind: el.kind,
                        bonds: Vec::new(),
                        ports: Vec::new(),
                    });
                }
            }
            self.groups.push(Group {
                name: el.name.name.clone(),
                span: el.name.span,
                kind: el.kind,
                field,
                mesh: m,
                dofs,
                elems,
            });
        }
        // Supports: a zero-flow source on each fixed DOF, bonded to that DOF's 1-junction.
        for m in 0..self.meshes.len() {
            let fixed: Vec<usize> = (0..self.meshes[m].mesh.dof_count())
                .filter(|&d| self.meshes[m].supports.is_fixed(d))
                .collect();
            if fixed.is_empty() {
                continue;
            }
            let Some(j) = self.groups.iter().position(|g| {
                g.mesh == m && g.kind == ElementKind::One && matches!(g.field, FieldKind::Junction)
            }) else {
                let span = self
                    .fix_decls
                    .first()
                    .map_or(self.meshes[m].span, |p| p.span);
                diags.error(span, format!("`fix` on mesh `{}` needs a 1-junction over its DOFs to attach the supports to, e.g. `1 v = {}.dofs;`", self.meshes[m].name, self.meshes[m].name));
                continue;
            };
            let pos_of = dof_positions(&self.groups[j].dofs);
            for d in fixed {
                let Some(&pos) = pos_of.get(&d) else {
                    continue;
                };
                let junction = self.groups[j].elems[pos];
                let id = elements.len();
                let name = format!(
                    "{}.support[{}]",
                    self.meshes[m].name,
                    dof_label(&self.meshes[m].labels, d)
                );
                elements.push(Element {
                    name,
                    span: self.meshes[m].span,
                    kind: ElementKind::Sf,
                    bonds: Vec::new(),
                    ports: Vec::new(),
                });
                let b = bonds.len();
                bonds.push(Bond {
                    from: id,
                    to: junction,
                    span: self.meshes[m].span,
                });
                elements[id].bonds.push(b);
                elements[junction].bonds.push(b);
                self.support_elems.push((id, m, d));
            }
        }
    }

    /// `bond A -> B` between two vector elements: one bond per common DOF.
    pub fn multibond(
        &self,
        decl: &ast::BondDecl,
        elements: &mut [Element],
        bonds: &mut Vec<Bond>,
        diags: &mut Diagnostics,
    ) {
        let find = |p: &ast::Path| {
            self.groups
                .iter()
                .position(|g| p.single().is_some_and(|id| id.name == g.name))
        };
        let (Some(a), Some(b)) = (find(&decl.from), find(&decl.to)) else {
            diags.error(decl.span, "a multibond joins two vector elements over the same mesh (both sides must be declared over a mesh)");
            return;
        };
        let (ga, gb) = (&self.groups[a], &self.groups[b]);
        if ga.mesh != gb.mesh {
            diags.error(
                decl.span,
                format!("`{}` and `{}` are over different meshes", ga.name, gb.name),
            );
            return;
        }
        let labels = &self.meshes[ga.mesh].labels;
        let mut any = false;
        let pos_b = dof_positions(&gb.dofs);
        for (ia, &d) in ga.dofs.iter().enumerate() {
            let Some(&ib) = pos_b.get(&d) else {
                continue;
            };
            any = true;
            let ea = if ga.elems.len() == 1 && ga.dofs.len() > 1 {
                ga.elems[0]
            } else {
                ga.elems[ia]
            };
            let eb = if gb.elems.len() == 1 && gb.dofs.len() > 1 {
                gb.elems[0]
            } else {
                gb.elems[ib]
            };
            let id = bonds.len();
            bonds.push(Bond {
                from: ea,
                to: eb,
                span: decl.span,
            });
            for e in [ea, eb] {
                elements[e].bonds.push(id);
                if is_multiport(&self.groups, e) {
                    elements[e].ports.push(dof_label(labels, d));
                }
            }
        }
        if !any {
            diags.error(
                decl.span,
                format!("`{}` and `{}` have no DOF in common", ga.name, gb.name),
            );
        }
    }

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
            Err(d) => {
                diags.push(d);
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
        elements: &[Element],
        params: &HashMap<String, f64>,
        ov: &FieldOverrides,
        laws: &mut [Law],
        diags: &mut Diagnostics,
    ) {
        let zero = Expr {
            kind: ExprKind::Number(0.0),
            span: Span::Text { lo: 0, hi: 0 },
        };
        for &(e, _, _) in &self.support_elems {
            laws[e] = Law::Flow(Source::Expr(zero.clone()));
        }
        for (g, group) in self.groups.iter().enumerate() {
            let mesh = &self.meshes[group.mesh];
            let positive =
                |e: &Expr, what: &str, allow_zero: bool, diags: &mut Diagnostics| -> Option<f64> {
                    let e = ov.values.get(&g).copied().unwrap_or(e);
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
                };
            let body = || -> Option<Result<Body, Diagnostic>> {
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
                FieldKind::DensityMass => match body() {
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
                    let b = match body() {
                        Some(Ok(b)) => b,
                        Some(Err(d)) => {
                            diags.push(d);
                            continue;
                        }
                        None => {
                            diags.error(
                                group.span,
                                format!(
                                    "`{}` needs a material: add `material: NAME` to mesh `{}`",
                                    group.name, mesh.name
                                ),
                            );
                            continue;
                        }
                    };
                    if let Err(err) = FreeSystem::new(&b, &mesh.supports) {
                        diags.push(fem_error(mesh.span, &format!("mesh `{}`", mesh.name), err));
                        continue;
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
                        continue;
                    }
                    let k = b.assemble_triplets();
                    let triplets =
                        |scale: f64, extra: &[(usize, f64)]| -> Vec<(usize, usize, f64)> {
                            let mut t: Vec<(usize, usize, f64)> = k
                                .iter()
                                .filter_map(|&(r, c, v)| Some((port(r)?, port(c)?, scale * v)))
                                .collect();
                            let mut diag: HashMap<usize, usize> = t
                                .iter()
                                .enumerate()
                                .filter(|(_, x)| x.0 == x.1)
                                .map(|(i, x)| (x.0, i))
                                .collect();
                            for &(d, v) in extra {
                                if let Some(p) = port(d) {
                                    match diag.get(&p) {
                                        Some(&i) => t[i].2 += v,
                                        None => {
                                            diag.insert(p, t.len());
                                            t.push((p, p, v));
                                        }
                                    }
                                }
                            }
                            t.retain(|x| x.2 != 0.0);
                            t
                        };
                    let law = match &group.field {
                        FieldKind::Stiffness => Law::CField(triplets(1.0, &[])),
                        FieldKind::Rayleigh(alpha, beta) => {
                            let (Some(alpha), Some(beta)) = (
                                positive(alpha, "Rayleigh alpha", true, diags),
                                positive(beta, "Rayleigh beta", true, diags),
                            ) else {
                                continue;
                            };
                            // alpha M + beta K with M the lumped masses of an I-field over this mesh.
                            let masses: Vec<(usize, f64)> = self
                                .groups
                                .iter()
                                .filter(|h| h.mesh == group.mesh && h.kind == ElementKind::I)
                                .flat_map(|h| {
                                    h.dofs.iter().zip(&h.elems).filter_map(|(&d, &e)| {
                                        match &laws[e] {
                                            Law::Storage(Storage::Linear { modulus }) => {
                                                Some((d, alpha / modulus))
                                            }
                                            _ => None,
                                        }
                                    })
                                })
                                .collect();
                            Law::RField(triplets(beta, &masses))
                        }
                        _ => unreachable!("only the multiport fields reach here"),
                    };
                    laws[group.elems[0]] = law;
                }
            }
        }
    }

    /// Outputs about meshes: `r4.ux`, `r4.uy`, `r4.vx`, `r4.vy` for named nodes, and `pad.u`
    /// (every node's ux and uy). `None` when the path is not about a mesh.
    pub fn output(
        &self,
        p: &ast::Path,
        elements: &[Element],
    ) -> Option<Result<Vec<Output>, Diagnostic>> {
        let head = p.head();
        if self.is_failed(&head.name) {
            return Some(Err(poison(head.span)));
        }
        fn var_of(id: &ast::Ident) -> &str {
            id.name.as_str()
        }
        if let Some(&(m, n, _)) = self.nodes.get(&head.name) {
            let Some((_, var)) = p.pair() else {
                return Some(Err(Diagnostic::new(
                    p.span,
                    format!(
                        "output a node's `{}.ux`, `{}.uy`, `{}.vx` or `{}.vy`",
                        head.name, head.name, head.name, head.name
                    ),
                )));
            };
            return Some(
                self.node_output(m, n, var_of(var), &head.name, var.span, elements)
                    .map(|o| vec![o]),
            );
        }
        let m = self.mesh_index(&head.name)?;
        match p.pair() {
            Some((_, var)) if var.name == "u" => {
                let mut out = Vec::new();
                for n in 0..self.meshes[m].mesh.node_count() {
                    let label = self.meshes[m].labels[n]
                        .clone()
                        .unwrap_or_else(|| format!("{}.n{n}", head.name));
                    for v in ["ux", "uy"] {
                        match self.node_output(m, n, v, &label, var.span, elements) {
                            Ok(o) => out.push(o),
                            Err(d) => return Some(Err(d)),
                        }
                    }
                }
                Some(Ok(out))
            }
            _ => Some(Err(Diagnostic::new(
                p.span,
                format!(
                    "mesh `{}` outputs `{}.u` (every node's displacement); single nodes by name, e.g. `node r4 = {}.top[3];` then `r4.uy`",
                    head.name, head.name, head.name
                ),
            ))),
        }
    }

    fn node_output(
        &self,
        m: usize,
        n: usize,
        var: &str,
        label: &str,
        span: Span,
        elements: &[Element],
    ) -> Result<Output, Diagnostic> {
        let (axis, flow) = match var {
            "ux" => (0, false),
            "uy" => (1, false),
            "vx" => (0, true),
            "vy" => (1, true),
            other => {
                return Err(Diagnostic::new(
                    span,
                    format!("unknown node output `{other}`: expected ux, uy, vx or vy"),
                ));
            }
        };
        let Some(g) = self
            .groups
            .iter()
            .find(|g| g.mesh == m && matches!(g.field, FieldKind::Stiffness))
        else {
            return Err(Diagnostic::new(
                span,
                format!(
                    "node displacements need a stiffness field over mesh `{}` (`C K = {}.stiffness;`)",
                    self.meshes[m].name, self.meshes[m].name
                ),
            ));
        };
        let el = g.elems[0];
        let dl = dof_label(&self.meshes[m].labels, 2 * n + axis);
        let Some(port) = elements[el].ports.iter().position(|l| *l == dl) else {
            return Err(Diagnostic::new(
                span,
                format!("`{}` has no port at {dl}", g.name),
            ));
        };
        let kind = if flow {
            OutputKind::PortFlow(el, port)
        } else {
            OutputKind::PortState(el, port)
        };
        Ok(Output {
            name: format!("{label}.{var}"),
            kind,
            span,
        })
    }
}

fn is_multiport(groups: &[Group], e: ElemId) -> bool {
    groups.iter().any(|g| {
        matches!(g.field, FieldKind::Stiffness | FieldKind::Rayleigh(..))
            && g.elems.first() == Some(&e)
    })
}

fn e_span(args: Option<&Vec<Expr>>, path: &ast::Path) -> Span {
    args.and_then(|a| a.first()).map_or(path.span, |a| a.span)
}

/// The position of each DOF in a group's list (the first, for a repeated one): `O(1)` lookups
/// where a scan per DOF would make long meshes quadratic.
fn dof_positions(dofs: &[usize]) -> HashMap<usize, usize> {
    let mut m = HashMap::with_capacity(dofs.len());
    for (i, &d) in dofs.iter().enumerate() {
        m.entry(d).or_insert(i);
    }
    m
}
