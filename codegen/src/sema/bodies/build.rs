//! Bodies, their supports and contact fields, evaluated with the model's base parameters.

use super::*;
use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::sema::eval::const_value;
use crate::sema::fields::Fem;
use crate::syntax::ast::Segment;
use std::collections::HashMap;

impl<'a> Bodies<'a> {
    /// Builds the bodies and applies their `fix` declarations.
    pub fn build(&mut self, params: &HashMap<String, f64>, diags: &mut Diagnostics) {
        for c in self.body_decls.clone() {
            match body(c, params, diags) {
                Some(b) => self.bodies.push(b),
                None => self.failed.push(c.name.name.clone()),
            }
        }
        for p in self.fix_decls.clone() {
            let head = p.head();
            let Some(b) = self.body_index(&head.name) else {
                continue; // a failed body, already reported
            };
            match p.segments.get(1..) {
                Some([]) => self.bodies[b].fixed = [true; 3],
                Some([Segment::Name(axis)]) => match AXES.iter().position(|a| *a == axis.name) {
                    Some(d) => self.bodies[b].fixed[d] = true,
                    None => diags.error(
                        axis.span,
                        format!(
                            "body `{}` has no DOF `{}`: fix `{}.x`, `{}.y`, `{}.theta` or the whole `{}`",
                            head.name, axis.name, head.name, head.name, head.name, head.name
                        ),
                    ),
                },
                _ => diags.error(
                    p.span,
                    format!("fix a body DOF: `fix {}.theta;`", head.name),
                ),
            }
        }
    }

    /// A contact field `C touch = contact(BODY, NODES) { dhat: .., kappa: .. };`: its
    /// candidate nodes, tributary areas and constants, checked; `None` after an error.
    pub(crate) fn contact(
        &self,
        el: &ast::ElementDecl,
        fem: &Fem,
        params: &HashMap<String, f64>,
        elem: ElemId,
        diags: &mut Diagnostics,
    ) -> Option<ContactDecl> {
        let (path, args, call_span) = call_parts(el)?;
        let usage =
            "a contact field is `C NAME = contact(BODY, MESH.NODES) { dhat: D, kappa: K };`";
        if el.kind != ElementKind::C {
            diags.error(el.kind_span, format!("`contact(..)` is a C-field: {usage}"));
            return None;
        }
        let [body_arg, nodes_arg] = args else {
            diags.error(call_span, format!("`contact` takes two arguments: {usage}"));
            return None;
        };
        let body_name = match &body_arg.kind {
            ExprKind::Path(p) if p.single().is_some() => &p.head().name,
            _ => {
                diags.error(body_arg.span, format!("expected a body's name: {usage}"));
                return None;
            }
        };
        if self.is_failed(body_name) {
            return None;
        }
        let Some(b) = self.body_index(body_name) else {
            diags.error(body_arg.span, format!("unknown body `{body_name}`: declare it with `body {body_name} = circle {{ radius: R, at: [x, y] }};`"));
            return None;
        };
        let (mesh, set, _) = match fem.node_set(nodes_arg, params) {
            Ok(x) => x,
            Err(f) => {
                diags.report(f);
                return None;
            }
        };
        let (dhat, kappa, contact_law, reach) = constants(el, params, path.span, diags)?;
        let m = &fem.meshes[mesh];
        let boundary = boundary_edges(m.mesh.triangles());
        let inner: Vec<String> = set
            .iter()
            .filter(|&&n| !boundary.iter().any(|e| e.contains(&n)))
            .map(|&n| node_label(fem, mesh, n))
            .collect();
        if !inner.is_empty() {
            diags.error(nodes_arg.span, format!("contact set of `{}` names {} node{} inside mesh `{}` ({}): contact acts on boundary nodes, e.g. `{}.top`", el.name.name, inner.len(), if inner.len() == 1 { "" } else { "s" }, m.name, inner.join(", "), m.name));
            return None;
        }
        let body = &self.bodies[b];
        let pos = |n: usize| m.mesh.nodes()[n];
        let nodes: Vec<usize> = match body.profile {
            Profile::Flat { width } => set
                .iter()
                .copied()
                .filter(|&n| (pos(n)[0] - body.at[0]).abs() <= 0.5 * width * (1.0 + 1e-12))
                .collect(),
            Profile::Circle { .. } | Profile::Polyline { .. } => set.clone(),
        };
        if nodes.is_empty() {
            diags.error(
                nodes_arg.span,
                format!(
                    "no node of this set lies under the flat face of `{}` (x in [{}, {}])",
                    body.name,
                    body.at[0] - 0.5 * body_width(body),
                    body.at[0] + 0.5 * body_width(body)
                ),
            );
            return None;
        }
        let thickness = fem
            .meshes
            .get(mesh)
            .and_then(|md| md.material)
            .and_then(|mi| fem.material(fem.materials[mi], params, &mut Diagnostics::default()))
            .map(|mat| mat.thickness());
        let Some(thickness) = thickness else {
            diags.error(
                nodes_arg.span,
                format!(
                    "contact needs the thickness of mesh `{}`: give it a material",
                    m.name
                ),
            );
            return None;
        };
        let mut law = Contact {
            profile: body.profile.clone(),
            at: body.at,
            dhat,
            kappa,
            law: contact_law,
            reach,
            nodes: match candidates(fem, mesh, &nodes, &boundary, thickness) {
                Ok(c) => c,
                Err(lonely) => {
                    diags.error(nodes_arg.span, format!("candidate node{} {} of `{}` share{} no boundary edge with another candidate, so {} no tributary area: name a run of adjacent boundary nodes", if lonely.len() == 1 { "" } else { "s" }, lonely.join(", "), el.name.name, if lonely.len() == 1 { "s" } else { "" }, if lonely.len() == 1 { "it has" } else { "they have" }));
                    return None;
                }
            },
            body_ports: [usize::MAX; 2],
        };
        let inside: Vec<String> = law
            .nodes
            .iter()
            .filter(|c| law.gap(c.position, law.at) <= 0.0)
            .map(|c| c.label.clone())
            .collect();
        if !inside.is_empty() {
            diags.error(body_arg.span, format!("body `{}` starts inside mesh `{}`: the gap is <= 0 at node{} {}; move its `at` clear of the mesh", body.name, m.name, if inside.len() == 1 { "" } else { "s" }, inside.join(", ")));
            return None;
        }
        if let Some(margin) = reach {
            for node in &mut law.nodes {
                node.pruned = out_of_reach(body, node.position, dhat + margin);
            }
        }
        Some(ContactDecl {
            name: el.name.name.clone(),
            span: el.name.span,
            elem,
            body: b,
            mesh,
            nodes,
            law,
            ports: Vec::new(),
        })
    }
}

impl Bodies<'_> {
    /// A friction field `R slip = friction(CONTACT) { mu: .., eps_v: .. };` over a contact
    /// declared before it; `None` after an error.
    pub(crate) fn friction(
        &self,
        el: &ast::ElementDecl,
        params: &HashMap<String, f64>,
        elem: ElemId,
        diags: &mut Diagnostics,
    ) -> Option<FrictionDecl> {
        let (path, args, call_span) = call_parts(el)?;
        let usage = "a friction field is `R NAME = friction(CONTACT) { mu: 0.5, eps_v: 1e-4 };`";
        if el.kind != ElementKind::R {
            diags.error(
                el.kind_span,
                format!("`friction(..)` is an R-field: {usage}"),
            );
            return None;
        }
        let [arg] = args else {
            diags.error(
                call_span,
                format!("`friction` takes one argument, a contact field: {usage}"),
            );
            return None;
        };
        let name = match &arg.kind {
            ExprKind::Path(p) if p.single().is_some() => &p.head().name,
            _ => {
                diags.error(
                    arg.span,
                    format!("expected a contact field's name: {usage}"),
                );
                return None;
            }
        };
        if self.is_failed(name) {
            return None;
        }
        let Some(contact) = self.contacts.iter().position(|c| &c.name == name) else {
            diags.error(arg.span, format!("`{name}` is not a contact field: declare `C {name} = contact(BODY, MESH.NODES) {{ dhat: .., kappa: .. }};` and name it here"));
            return None;
        };
        if matches!(self.contacts[contact].law.profile, Profile::Polyline { .. }) {
            diags.error(arg.span, format!("friction over contact `{name}` with a polyline body is not supported yet: its contact tangent would follow the nearest edge; use a circle or a flat body"));
            return None;
        }
        let spec = [
            FieldSpec {
                name: "mu",
                required: true,
                hint: "the friction coefficient, > 0 (leave the friction field out for none)",
            },
            FieldSpec {
                name: "eps_v",
                required: true,
                hint: "the slip velocity of the regularization, > 0 such as 1e-4 (m/s)",
            },
        ];
        let example = "{ mu: 0.5, eps_v: 1e-4 }";
        let vals = positive_fields(
            el,
            "friction",
            &spec,
            &[],
            example,
            params,
            path.span,
            diags,
        )?;
        let ct = &self.contacts[contact];
        Some(FrictionDecl {
            name: el.name.name.clone(),
            span: el.name.span,
            elem,
            contact,
            law: Friction {
                contact: ct.elem,
                mu: vals[0]?,
                eps_v: vals[1]?,
                node_ports: vec![[usize::MAX; 2]; ct.law.nodes.len()],
                body_ports: [usize::MAX; 3],
            },
            ports: Vec::new(),
        })
    }
}

/// The candidates with their tributary areas (half their boundary edges to other candidates,
/// times the thickness); the labels of those with none as the error.
fn candidates(
    fem: &Fem,
    mesh: usize,
    nodes: &[usize],
    boundary: &[[usize; 2]],
    thickness: f64,
) -> Result<Vec<ContactNode>, Vec<String>> {
    let pos = |n: usize| fem.meshes[mesh].mesh.nodes()[n];
    let mut out = Vec::new();
    let mut lonely = Vec::new();
    for &n in nodes {
        let length: f64 = boundary
            .iter()
            .filter(|e| e.contains(&n))
            .filter_map(|e| {
                let o = if e[0] == n { e[1] } else { e[0] };
                nodes.contains(&o).then(|| {
                    let (p, q) = (pos(n), pos(o));
                    0.5 * (p[0] - q[0]).hypot(p[1] - q[1])
                })
            })
            .sum();
        if length == 0.0 {
            lonely.push(node_label(fem, mesh, n));
        }
        out.push(ContactNode {
            label: node_label(fem, mesh, n),
            position: pos(n),
            area: length * thickness,
            ports: [usize::MAX; 2],
            pruned: false,
        });
    }
    if lonely.is_empty() {
        Ok(out)
    } else {
        Err(lonely)
    }
}

/// Whether a node at its undeformed position `p` stays farther than `clearance` from the
/// body's profile wherever the body goes, as long as the node moves less than
/// `clearance - dhat` (the margin). The body's centre can reach a point (x and y fixed by
/// `fix`), a vertical line (x fixed), a horizontal line (y fixed) or the plane (nothing is
/// pruned); every point of a circle or polygon lies within its bounding radius `rho` of the
/// centre, so the gap is at least `dist(p, reachable centres) - |u| - rho`. A flat face's gap
/// `c_y - p_y` only sees y: a node is out of its reach when y is fixed and the face is more
/// than `clearance` above it. Its rotation is not seen by any gap.
fn out_of_reach(body: &BodyDecl, p: [f64; 2], clearance: f64) -> bool {
    let [fx, fy, _] = body.fixed;
    let rho = match &body.profile {
        Profile::Flat { .. } => return fy && body.at[1] - p[1] > clearance,
        Profile::Circle { radius } => *radius,
        Profile::Polyline { points } => points.iter().fold(0.0f64, |m, q| m.max(q[0].hypot(q[1]))),
    };
    let dx = if fx { p[0] - body.at[0] } else { 0.0 };
    let dy = if fy { p[1] - body.at[1] } else { 0.0 };
    (fx || fy) && dx.hypot(dy) > rho + clearance
}

fn body_width(b: &BodyDecl) -> f64 {
    match &b.profile {
        Profile::Flat { width } => *width,
        Profile::Circle { radius } => 2.0 * radius,
        Profile::Polyline { points } => {
            let xs = points.iter().map(|p| p[0]);
            xs.clone().fold(f64::NEG_INFINITY, f64::max) - xs.fold(f64::INFINITY, f64::min)
        }
    }
}

fn node_label(fem: &Fem, mesh: usize, n: usize) -> String {
    let m = &fem.meshes[mesh];
    m.labels[n]
        .clone()
        .unwrap_or_else(|| format!("{}.n{n}", m.name))
}

/// The edges of a triangle mesh that belong to one triangle only.
fn boundary_edges(triangles: &[[usize; 3]]) -> Vec<[usize; 2]> {
    let mut count: HashMap<[usize; 2], usize> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry([a.min(b), a.max(b)]).or_default() += 1;
        }
    }
    let mut edges: Vec<[usize; 2]> = count
        .into_iter()
        .filter(|&(_, c)| c == 1)
        .map(|(e, _)| e)
        .collect();
    edges.sort_unstable();
    edges
}

/// The function, arguments and span of a call declaration `= contact(..)`, `= friction(..)`.
fn call_parts(el: &ast::ElementDecl) -> Option<(&ast::Path, &[Expr], Span)> {
    let (path, args, span) = el.value_path()?;
    matches!(
        &el.value,
        Some(Value::Expr(Expr {
            kind: ExprKind::Call(..),
            ..
        }))
    )
    .then_some((path, args, span))
}

/// One numeric field of a contact or friction declaration: its name, whether it must be
/// given, and what it is (the end of the error for a value that is not > 0).
struct FieldSpec {
    name: &'static str,
    required: bool,
    hint: &'static str,
}

/// The numeric fields of a contact or friction declaration `el` (a `kind` such as
/// `contact`), each > 0 and finite, in `spec`'s order; `other` names the fields the caller
/// reads itself. `None` after an error (reported).
fn positive_fields(
    el: &ast::ElementDecl,
    kind: &str,
    spec: &[FieldSpec],
    other: &[&str],
    example: &str,
    params: &HashMap<String, f64>,
    span: Span,
    diags: &mut Diagnostics,
) -> Option<Vec<Option<f64>>> {
    let mut vals: Vec<Option<f64>> = vec![None; spec.len()];
    let mut ok = true;
    for f in &el.fields {
        if other.contains(&f.name.name.as_str()) {
            continue;
        }
        let Some(k) = spec.iter().position(|s| s.name == f.name.name) else {
            let names: Vec<&str> = spec
                .iter()
                .map(|s| s.name)
                .chain(other.iter().copied())
                .collect();
            diags.error(
                f.name.span,
                format!(
                    "unknown field `{}` of {kind} `{}`: expected {}",
                    f.name.name,
                    el.name.name,
                    names.join(", ")
                ),
            );
            ok = false;
            continue;
        };
        let what = format!("`{}` of {kind} `{}`", f.name.name, el.name.name);
        match const_value(&f.value, params, &what) {
            Ok(v) if v > 0.0 && v.is_finite() => vals[k] = Some(v),
            Ok(v) => {
                diags.error(
                    f.value.span,
                    format!("{what} is {v}: it must be {}", spec[k].hint),
                );
                ok = false;
            }
            Err(d) => {
                diags.push(d);
                ok = false;
            }
        }
    }
    for (k, field) in spec.iter().enumerate() {
        if field.required && vals[k].is_none() && ok {
            diags.error(
                span,
                format!(
                    "{kind} `{}` needs `{}`: `{example}`",
                    el.name.name, field.name
                ),
            );
            ok = false;
        }
    }
    ok.then_some(vals)
}

/// The constants of a contact field: `dhat` and `kappa` (required, > 0), `law` (`barrier`,
/// the default, or `penalty`) and the pruning margin `reach` (> 0, optional).
fn constants(
    el: &ast::ElementDecl,
    params: &HashMap<String, f64>,
    span: Span,
    diags: &mut Diagnostics,
) -> Option<(f64, f64, ContactLaw, Option<f64>)> {
    let spec = [
        FieldSpec {
            name: "dhat",
            required: true,
            hint: "the barrier's reach, a distance > 0 such as 1e-4",
        },
        FieldSpec {
            name: "kappa",
            required: true,
            hint: "the barrier's stiffness, > 0",
        },
        FieldSpec {
            name: "reach",
            required: false,
            hint: "the pruning margin, the largest displacement a candidate out of the body's reach may take, a distance > 0 such as 1e-3 (m)",
        },
    ];
    let mut law = Some(ContactLaw::Barrier);
    for f in el.fields.iter().filter(|f| f.name.name == "law") {
        law = match &f.value.kind {
            ExprKind::Path(p) if p.single().is_some_and(|i| i.name == "barrier") => {
                Some(ContactLaw::Barrier)
            }
            ExprKind::Path(p) if p.single().is_some_and(|i| i.name == "penalty") => {
                Some(ContactLaw::Penalty)
            }
            _ => {
                diags.error(f.value.span, format!("unknown `law` of contact `{}`: expected `barrier` (the IPC barrier, the default) or `penalty` (`law: penalty`, which allows penetration)", el.name.name));
                None
            }
        };
    }
    let example = "{ dhat: 1e-4, kappa: 1e4 }";
    let vals = positive_fields(el, "contact", &spec, &["law"], example, params, span, diags)?;
    Some((vals[0]?, vals[1]?, law?, vals[2]))
}

/// One `body` declaration: `circle { radius, at }` or `flat { width, at }`.
fn body(
    c: &ast::Construct,
    params: &HashMap<String, f64>,
    diags: &mut Diagnostics,
) -> Option<BodyDecl> {
    let size = match c.constructor.name.as_str() {
        "circle" => "radius",
        "flat" => "width",
        "polyline" => "points",
        other => {
            diags.error(c.constructor.span, format!("unknown body kind `{other}`: expected `circle {{ radius: R, at: [x, y] }}`, `flat {{ width: W, at: [x, y] }}` or `polyline {{ points: [[x, y], ...], at: [x, y] }}`"));
            return None;
        }
    };
    let mut ok = true;
    let (mut extent, mut at, mut points) = (None, None, None);
    for f in &c.fields {
        let what = format!("`{}` of body `{}`", f.name.name, c.name.name);
        if f.name.name == "points" && size == "points" {
            match super::polygon::polygon(&f.value, params, &what) {
                Ok(p) => {
                    points = Some(p);
                    extent = Some(0.0);
                }
                Err(d) => {
                    diags.push(d);
                    ok = false;
                }
            }
        } else if f.name.name == size {
            match const_value(&f.value, params, &what) {
                Ok(v) if v > 0.0 => extent = Some(v),
                Ok(v) => {
                    diags.error(f.value.span, format!("{what} is {v}: it must be > 0"));
                    ok = false;
                }
                Err(d) => {
                    diags.push(d);
                    ok = false;
                }
            }
        } else if f.name.name == "at" {
            match &f.value.kind {
                ExprKind::Vector(v) if v.len() == 2 => {
                    let x = const_value(&v[0], params, &what);
                    let y = const_value(&v[1], params, &what);
                    match (x, y) {
                        (Ok(x), Ok(y)) => at = Some([x, y]),
                        (Err(d), _) | (_, Err(d)) => {
                            diags.push(d);
                            ok = false;
                        }
                    }
                }
                _ => {
                    diags.error(f.value.span, format!("{what} is a position `[x, y]`"));
                    ok = false;
                }
            }
        } else {
            diags.error(
                f.name.span,
                format!(
                    "unknown field `{}` of body `{}`: expected {size}, at",
                    f.name.name, c.name.name
                ),
            );
            ok = false;
        }
    }
    for (have, name) in [(extent.is_some(), size), (at.is_some(), "at")] {
        if !have && ok {
            diags.push(Diagnostic::new(
                c.name.span,
                format!("body `{}` needs `{name}`", c.name.name),
            ));
            ok = false;
        }
    }
    if !ok {
        return None;
    }
    let (extent, at) = (extent?, at?);
    let profile = match (size, points) {
        ("radius", _) => Profile::Circle { radius: extent },
        (_, Some(points)) => Profile::Polyline { points },
        _ => Profile::Flat { width: extent },
    };
    Some(BodyDecl {
        name: c.name.name.clone(),
        span: c.name.span,
        profile,
        at,
        fixed: [false; 3],
    })
}
