//! Expansion of vector elements and supports into the scalar bond graph, multibonds, and
//! outputs about meshes.

use super::*;

impl<'a> Fem<'a> {
    /// Expands every vector element and support into scalar or multiport elements.
    pub fn expand(
        &mut self,
        elements: &mut IndexVec<ElemId, Element>,
        bonds: &mut IndexVec<BondId, Bond>,
        params: &HashMap<String, f64>,
        diags: &mut Diagnostics,
    ) {
        for el in self.field_decls.clone() {
            self.expand_field(el, elements, params, diags);
        }
        self.expand_supports(elements, bonds, diags);
    }

    /// One vector element: a multiport element, or one scalar element per DOF of its nodes.
    fn expand_field(
        &mut self,
        el: &ast::ElementDecl,
        elements: &mut IndexVec<ElemId, Element>,
        params: &HashMap<String, f64>,
        diags: &mut Diagnostics,
    ) {
        let (Some(Value::Expr(e)), Some((path, args, _))) = (&el.value, el.value_path()) else {
            return;
        };
        let Some(m) = self.mesh_index(&path.head().name) else {
            self.failed.push(el.name.name.clone());
            return;
        };
        let member = match path.segments.get(1) {
            Some(Segment::Name(id)) => id,
            _ => return,
        };
        let arg = |k: usize| args.get(k).cloned();
        let (field, node_expr) = match (el.kind, member.name.as_str(), args.len()) {
            (ElementKind::Zero | ElementKind::One, _, 0) => (FieldKind::Junction, Some(e.clone())),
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
                    ElementKind::Se | ElementKind::Sf | ElementKind::Zero | ElementKind::One => {
                        "a node set such as `pad.top` or `pad.dofs`"
                    }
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
                return;
            }
        };
        let nodes: Vec<usize> = match node_expr {
            Some(ne) => match self.node_set(&ne, params) {
                Ok((mm, n, _)) if mm == m => n,
                Ok(_) => return,
                Err(f) => {
                    diags.report(f);
                    return;
                }
            },
            None => (0..self.meshes[m].mesh.node_count()).collect(),
        };
        let dofs: Vec<usize> = nodes.iter().flat_map(|&n| [2 * n, 2 * n + 1]).collect();
        let labels = &self.meshes[m].labels;
        let multiport = matches!(field, FieldKind::Stiffness | FieldKind::Rayleigh(..));
        let mut elems = Vec::new();
        if multiport {
            elems.push(elements.push(Element {
                name: el.name.name.clone(),
                span: el.name.span,
                kind: el.kind,
                bonds: Vec::new(),
                ports: Vec::new(),
            }));
        } else {
            for &d in &dofs {
                elems.push(elements.push(Element {
                    name: format!("{}[{}]", el.name.name, dof_label(labels, d)),
                    span: el.name.span,
                    kind: el.kind,
                    bonds: Vec::new(),
                    ports: Vec::new(),
                }));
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

    /// Supports: a zero-flow source on each fixed DOF, bonded to that DOF's 1-junction.
    fn expand_supports(
        &mut self,
        elements: &mut IndexVec<ElemId, Element>,
        bonds: &mut IndexVec<BondId, Bond>,
        diags: &mut Diagnostics,
    ) {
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
                let name = format!(
                    "{}.support[{}]",
                    self.meshes[m].name,
                    dof_label(&self.meshes[m].labels, d)
                );
                let id = elements.push(Element {
                    name,
                    span: self.meshes[m].span,
                    kind: ElementKind::Sf,
                    bonds: Vec::new(),
                    ports: Vec::new(),
                });
                let b = bonds.push(Bond {
                    from: id,
                    to: junction,
                    span: self.meshes[m].span,
                });
                elements[id].bonds.push(b);
                elements[junction].bonds.push(b);
                self.support_elems.push(SupportElem { elem: id });
            }
        }
    }

    /// `bond A -> B` between two vector elements: one bond per common DOF.
    pub fn multibond(
        &self,
        decl: &ast::BondDecl,
        elements: &mut IndexVec<ElemId, Element>,
        bonds: &mut IndexVec<BondId, Bond>,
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
            let id = bonds.push(Bond {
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

    /// Outputs about meshes: `r4.ux`, `r4.uy`, `r4.vx`, `r4.vy` for named nodes, and `pad.u`
    /// (every node's ux and uy). `None` when the path is not about a mesh; an output of a
    /// mesh or node whose declaration failed is [`Failure::Reported`].
    pub fn output(
        &self,
        p: &ast::Path,
        elements: &IndexVec<ElemId, Element>,
    ) -> Option<Result<Vec<Output>, Failure>> {
        if self.is_failed(&p.head().name) {
            return Some(Err(Failure::Reported));
        }
        self.mesh_output(p, elements)
            .map(|r| r.map_err(Failure::from))
    }

    fn mesh_output(
        &self,
        p: &ast::Path,
        elements: &IndexVec<ElemId, Element>,
    ) -> Option<Result<Vec<Output>, Diagnostic>> {
        let head = p.head();
        fn var_of(id: &ast::Ident) -> &str {
            id.name.as_str()
        }
        if let Some(&NamedNode { mesh: m, node: n }) = self.nodes.get(&head.name) {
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
        elements: &IndexVec<ElemId, Element>,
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
            OutputKind::PortFlow(Port {
                elem: el,
                index: port,
            })
        } else {
            OutputKind::PortState(Port {
                elem: el,
                index: port,
            })
        };
        Ok(Output {
            name: format!("{label}.{var}"),
            kind,
            span,
        })
    }
}
