//! Lowering: evaluates each scene of a [`Checked`] model to numbers. A scene's parameter
//! overrides, initial conditions, horizon and output step are evaluated here, and every
//! element gets its numeric law, the FEM elements theirs from the assembled meshes
//! ([`crate::fem`]). The result is the analysed [`Model`] that causality and the equations
//! work on.

mod bodies;
mod fields;
mod laws;

use crate::diagnostic::{Diagnostic, Diagnostics, Span};
use crate::sema::Checked;
use crate::sema::eval::{eval_params, positive_const};
use crate::sema::model::*;
use crate::syntax::ast;
use bodies::BodyOverrides;
use fields::FieldOverrides;
use laws::{apply_override, build_laws, set_init};
use std::collections::HashMap;

/// The numbers every scene starts from: the model's own horizon, output step and initial
/// conditions, with the base parameters.
struct Base {
    horizon: Option<f64>,
    sample: Option<f64>,
    init: IndexVec<ElemId, Option<f64>>,
}

/// Evaluates every scene of a checked model (one `nominal` scene when it declares none) and
/// returns the analysed model, or every error found by analysis and lowering together.
pub fn lower(c: Checked) -> Result<Model, Diagnostics> {
    let mut c = c;
    let mut diags = std::mem::take(&mut c.diags);
    let base = Base {
        horizon: c
            .horizon
            .and_then(|e| positive_const(e, &c.base_params, "the horizon", &mut diags)),
        sample: c
            .sample
            .and_then(|e| positive_const(e, &c.base_params, "the output step", &mut diags)),
        init: {
            let mut init = IndexVec::from_elem(None, c.elements.len());
            for a in &c.inits {
                set_init(
                    a,
                    &c.elements,
                    &c.index,
                    &c.base_params,
                    &mut init,
                    &mut diags,
                );
            }
            init
        },
    };
    let mut scenes = Vec::new();
    if c.scenes.is_empty() {
        let mut laws = build_laws(&c.elements, &c.decls.specs, &c.base_params, &mut diags);
        c.fem.scene_laws(
            &c.elements,
            &c.base_params,
            &FieldOverrides::default(),
            &mut laws,
            &mut diags,
        );
        c.bodies.scene_laws(
            &c.base_params,
            &BodyOverrides::default(),
            &mut laws,
            &mut diags,
        );
        scenes.push(Scene {
            name: "nominal".into(),
            span: c.ast.name.span,
            params: c.base_params.clone(),
            laws,
            init: base.init.clone(),
            horizon: base.horizon,
            sample: base.sample,
        });
    }
    let mut scene_names: HashMap<&str, Span> = HashMap::new();
    for s in &c.scenes {
        if let Some(prev) = scene_names.insert(&s.name.name, s.name.span) {
            diags.push(
                Diagnostic::new(s.name.span, format!("duplicate scene `{}`", s.name.name))
                    .with_related(prev, "first declared here"),
            );
            continue;
        }
        let mut scene_diags = Diagnostics::default();
        scenes.push(scene(&c, &base, s, &mut scene_diags));
        diags.extend(scene_diags);
    }
    dedup(&mut diags);
    diags.finish(Model {
        name: c.ast.name.name.clone(),
        span: c.ast.name.span,
        elements: c.elements,
        bonds: c.bonds,
        outputs: c.outputs,
        scenes,
        meshes: c.fem.mesh_infos(),
    })
}

/// One declared scene: its overrides applied, its numbers evaluated.
fn scene(c: &Checked, base: &Base, s: &ast::SceneDecl, diags: &mut Diagnostics) -> Scene {
    let mut overrides: HashMap<String, &ast::Expr> = HashMap::new();
    let mut specs = c.decls.specs.clone();
    let (mut horizon, mut sample) = (base.horizon, base.sample);
    let mut scene_inits = Vec::new();
    let mut field_ov = FieldOverrides::default();
    let mut body_ov = BodyOverrides::default();
    for item in &s.items {
        match item {
            ast::SceneItem::Set(a) => {
                if !c
                    .bodies
                    .apply_override(a, &c.base_params, &mut body_ov, diags)
                    && !c
                        .fem
                        .apply_override(a, &c.base_params, &mut field_ov, diags)
                {
                    apply_override(a, &c.decls, &c.index, &mut overrides, &mut specs, diags);
                }
            }
            ast::SceneItem::Init(a) => scene_inits.push(a),
            ast::SceneItem::Horizon(_) | ast::SceneItem::Sample(_) => {}
        }
    }
    let params = eval_params(&c.decls.params, &overrides, diags);
    check_structural(c, s, &params, &overrides, diags);
    // The scene's horizon and output step see its own parameter values.
    for item in &s.items {
        match item {
            ast::SceneItem::Horizon(e) => {
                horizon = positive_const(e, &params, "the horizon", diags)
            }
            ast::SceneItem::Sample(e) => {
                sample = positive_const(e, &params, "the output step", diags)
            }
            _ => {}
        }
    }
    let mut init = base.init.clone();
    for a in c.inits.iter().copied().chain(scene_inits) {
        set_init(a, &c.elements, &c.index, &params, &mut init, diags);
    }
    let mut laws = build_laws(&c.elements, &specs, &params, diags);
    c.fem
        .scene_laws(&c.elements, &params, &field_ov, &mut laws, diags);
    c.bodies.scene_laws(&params, &body_ov, &mut laws, diags);
    Scene {
        name: s.name.name.clone(),
        span: s.name.span,
        params,
        laws,
        init,
        horizon,
        sample,
    }
}

/// A scene that changes a parameter the graph's structure or a mesh's geometry depends on
/// (directly or through another parameter) is an error: meshes, named nodes and supports are
/// built once, at the declared values, so the override would otherwise be silently ignored.
fn check_structural(
    c: &Checked,
    s: &ast::SceneDecl,
    params: &HashMap<String, f64>,
    overrides: &HashMap<String, &ast::Expr>,
    diags: &mut Diagnostics,
) {
    let mut reported = std::collections::HashSet::new();
    for (name, what) in c.fem.structural_names() {
        let (Some(v), Some(base)) = (params.get(&name), c.base_params.get(&name)) else {
            continue;
        };
        if v.to_bits() == base.to_bits() || !reported.insert(name.clone()) {
            continue;
        }
        let (span, how) = match overrides.get(&name) {
            Some(e) => (e.span, "sets".to_string()),
            None => (
                s.name.span,
                "changes (through the parameters it overrides)".to_string(),
            ),
        };
        diags.error(
            span,
            format!(
                "scene `{}` {how} `{name}` = {v} (declared {base}), which fixes {what}: meshes, named nodes and supports are built once, from the parameters' declared values; change `{name}` in its `param` declaration, or declare this geometry in a model of its own",
                s.name.name
            ),
        );
    }
}

/// The same error found once per scene is reported once.
fn dedup(diags: &mut Diagnostics) {
    let mut seen = std::collections::HashSet::new();
    diags
        .errors
        .retain(|d| seen.insert((format!("{:?}", d.span), d.message.clone())));
}
