//! Meshes, named nodes, node sets and supports, built with the model's base parameters.

use super::*;
use crate::sema::suggest;

impl<'a> Fem<'a> {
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
                    self.nodes
                        .insert(id.name.clone(), NamedNode { mesh: m, node: n });
                }
                Err(f) => {
                    diags.report(f);
                    self.failed.push(id.name.clone());
                }
            }
        }
        for p in self.fix_decls.clone() {
            if let Err(f) = self.fix(p, params) {
                diags.report(f);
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
            grid_mesh(c, params, diags)?
        } else {
            explicit_mesh(c, params, diags)?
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

    pub(super) fn mesh_index(&self, name: &str) -> Option<usize> {
        self.meshes.iter().position(|m| m.name == name)
    }

    /// A node set of a mesh: `pad.top`, `pad.top[3]`, `pad.node(3, 2)`, `pad.at(x, y)`, a
    /// named node, or `pad.dofs` (all nodes). A set of a mesh or node whose declaration
    /// failed is [`Failure::Reported`].
    pub(crate) fn node_set(
        &self,
        e: &Expr,
        params: &HashMap<String, f64>,
    ) -> Result<(usize, Vec<usize>, Span), Failure> {
        if let ExprKind::Path(p) | ExprKind::Call(p, _) = &e.kind
            && self.is_failed(&p.head().name)
        {
            return Err(Failure::Reported);
        }
        self.resolve_node_set(e, params).map_err(Failure::from)
    }

    fn resolve_node_set(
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
        if path.segments.len() == 1
            && args.is_none()
            && let Some(&NamedNode { mesh: m, node: n }) = self.nodes.get(&head.name)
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

    pub(crate) fn node_ref(
        &self,
        e: &Expr,
        params: &HashMap<String, f64>,
    ) -> Result<(usize, usize), Failure> {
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
            )
            .into()),
        }
    }

    fn fix(&mut self, p: &ast::Path, params: &HashMap<String, f64>) -> Result<(), Failure> {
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
}

/// A number of mesh `c`, evaluated with the base parameters.
fn mesh_number(
    c: &ast::Construct,
    params: &HashMap<String, f64>,
    e: &Expr,
    diags: &mut Diagnostics,
) -> Option<f64> {
    match const_value(e, params, &format!("mesh `{}`", c.name.name)) {
        Ok(v) => Some(v),
        Err(d) => {
            diags.push(d);
            None
        }
    }
}

/// A `grid { x: a..b, y: c..d, cells: N x M, split: .. }` mesh.
fn grid_mesh(
    c: &ast::Construct,
    params: &HashMap<String, f64>,
    diags: &mut Diagnostics,
) -> Option<Mesh> {
    let get = |name: &str| c.fields.iter().find(|f| f.name.name == name);
    let num = |e: &Expr, diags: &mut Diagnostics| mesh_number(c, params, e, diags);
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
        Ok(m) => Some(m),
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
            None
        }
    }
}

/// A `triangles { nodes: [[x, y], ..], triangles: [[a, b, c], ..] }` mesh.
fn explicit_mesh(
    c: &ast::Construct,
    params: &HashMap<String, f64>,
    diags: &mut Diagnostics,
) -> Option<Mesh> {
    let get = |name: &str| c.fields.iter().find(|f| f.name.name == name);
    let num = |e: &Expr, diags: &mut Diagnostics| mesh_number(c, params, e, diags);
    let list =
        |name: &str, width: usize, diags: &mut Diagnostics| -> Option<(Span, Vec<Vec<f64>>)> {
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
    let ((nspan, nodes), (tspan, tris)) = (list("nodes", 2, diags)?, list("triangles", 3, diags)?);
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
        Ok(m) => Some(m),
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
            None
        }
    }
}
