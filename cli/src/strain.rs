//! The small-strain check of `bgsim simulate`: the meshes' materials are linear elastic, a law
//! that holds only for small strains, so a run whose elements strain by more than [`LIMIT`]
//! (5 %) gets a note, and one beyond [`GROSS`] (100 %: displacements as large as the element)
//! a warning, each naming the element and the time. The paper's own cases strain the pad by
//! up to 45 % (case1, 0.01 N), which docs/CONVENTIONS.md §1 ("small-strain theory is stretched") already says:
//! they get the note, a 1e6 N load the warning.
//!
//! The strain of a constant-strain triangle is `B u_e` (engineering shear), from its corners'
//! displacements; a displacement is the C-field state of its DOF (`K[r4.x]`), zero on a fixed
//! DOF (it has no state). The measure is the largest principal strain in magnitude,
//! `|(exx + eyy) / 2| + sqrt(((exx - eyy) / 2)^2 + (gxy / 2)^2)`.

use std::collections::HashMap;

use bgdsl_codegen::Compiled;
use bgdsl_codegen::equations::SceneEquations;
use bgdsl_codegen::fem::Cst;
use bgdsl_codegen::syntax::ast::ElementKind;

/// The strain above which the small-strain (linear) law is no longer accurate: 5 %.
pub const LIMIT: f64 = 0.05;

/// The strain beyond which the linear law's displacements mean nothing: 100 %.
pub const GROSS: f64 = 1.0;

struct Element {
    mesh: String,
    index: usize,
    labels: [String; 3],
    b: [[f64; 6]; 3],
    /// Per element DOF, the state index of its displacement (None: fixed).
    dofs: [Option<usize>; 6],
}

/// The largest strain seen so far.
#[derive(Clone, Debug, PartialEq)]
pub struct Peak {
    pub strain: f64,
    pub t: f64,
    pub element: String,
}

/// The check for one scene's meshes.
pub struct Monitor {
    elements: Vec<Element>,
    pub peak: Option<Peak>,
    /// The first time the strain passed [`LIMIT`], and where.
    pub first_over: Option<Peak>,
}

impl Monitor {
    /// The monitor of a scene, or None when it has no mesh whose displacements are states.
    pub fn new(compiled: &Compiled, scene: &SceneEquations) -> Option<Monitor> {
        let model = &compiled.model;
        let state_of: HashMap<&str, usize> = scene
            .states
            .iter()
            .enumerate()
            .filter(|(_, s)| s.kind == bgdsl_codegen::equations::StateKind::Displacement)
            .map(|(i, s)| (s.name.as_str(), i))
            .collect();
        let c_fields: Vec<&str> = model
            .elements
            .iter()
            .filter(|e| e.kind == ElementKind::C && e.is_field())
            .map(|e| e.name.as_str())
            .collect();
        let mut elements = Vec::new();
        for m in &model.meshes {
            let labels: Vec<String> = (0..m.mesh.node_count()).map(|k| m.node_label(k)).collect();
            // The C-field over this mesh: the one with a state for some node of it.
            let Some(field) = c_fields.iter().find(|f| {
                labels.iter().any(|l| {
                    state_of.contains_key(format!("{f}[{l}.x]").as_str())
                        || state_of.contains_key(format!("{f}[{l}.y]").as_str())
                })
            }) else {
                continue;
            };
            let dof = |node: usize, axis: &str| {
                state_of
                    .get(format!("{field}[{}.{axis}]", labels[node]).as_str())
                    .copied()
            };
            for (index, tri) in m.mesh.triangles().iter().enumerate() {
                let Some(cst) = Cst::new(m.mesh.corners(index)) else {
                    continue;
                };
                let mut dofs = [None; 6];
                for (c, &node) in tri.iter().enumerate() {
                    dofs[2 * c] = dof(node, "x");
                    dofs[2 * c + 1] = dof(node, "y");
                }
                elements.push(Element {
                    mesh: m.name.clone(),
                    index,
                    labels: tri.map(|n| labels[n].clone()),
                    b: cst.b_matrix(),
                    dofs,
                });
            }
        }
        (!elements.is_empty()).then_some(Monitor {
            elements,
            peak: None,
            first_over: None,
        })
    }

    /// Records the strains of the state `x` at time `t`.
    pub fn observe(&mut self, t: f64, x: &[f64]) {
        for e in &self.elements {
            let u: [f64; 6] = e.dofs.map(|d| d.map_or(0.0, |i| x[i]));
            let eps: [f64; 3] = e.b.map(|row| row.iter().zip(&u).map(|(b, u)| b * u).sum());
            let mean = 0.5 * (eps[0] + eps[1]);
            let radius = (0.25 * (eps[0] - eps[1]).powi(2) + 0.25 * eps[2] * eps[2]).sqrt();
            let s = mean.abs() + radius;
            if !s.is_finite() {
                continue;
            }
            let here = || Peak {
                strain: s,
                t,
                element: format!(
                    "element {} of mesh `{}` (nodes {}, {}, {})",
                    e.index, e.mesh, e.labels[0], e.labels[1], e.labels[2]
                ),
            };
            if s > LIMIT && self.first_over.is_none() {
                self.first_over = Some(here());
            }
            if self.peak.as_ref().is_none_or(|p| s > p.strain) {
                self.peak = Some(here());
            }
        }
    }

    /// The note (above [`LIMIT`]) or warning (above [`GROSS`]), when the strain passed
    /// [`LIMIT`].
    pub fn message(&self, file: &str) -> Option<String> {
        let first = self.first_over.as_ref()?;
        let peak = self.peak.as_ref()?;
        let (kind, advice) = if peak.strain > GROSS {
            (
                "warning",
                "these displacements mean nothing: reduce the load or use a finite-strain material",
            )
        } else {
            (
                "note",
                "expect errors of that order against a finite-strain model",
            )
        };
        Some(format!(
            "{file}: {kind}: strain {} in {} at t = {}, above the {} % up to which the linear \
             (small-strain) material law holds; it peaks at {} in {} at t = {}: {advice}",
            percent(first.strain),
            first.element,
            bgdsl_studies::output::fmt_f64(first.t),
            100.0 * LIMIT,
            percent(peak.strain),
            peak.element,
            bgdsl_studies::output::fmt_f64(peak.t)
        ))
    }
}

fn percent(s: f64) -> String {
    if s < 10.0 {
        format!("{:.1} %", 100.0 * s)
    } else {
        format!("{:.3e} %", 100.0 * s)
    }
}
