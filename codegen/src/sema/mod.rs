//! Semantic analysis: resolves names, checks every declaration, and produces a
//! [`Checked`] model: the bond graph (elements, bonds, outputs, meshes) with each element's
//! law still the expression it was written as. Evaluating each scene's numbers is the next
//! phase, `lower`. All errors are collected; nothing here panics on bad input.
//!
//! The one number evaluated here is the graph's shape: a mesh's size decides how many scalar
//! elements its vector elements expand to, so meshes are built with the base parameters.

pub(crate) mod bodies;
pub(crate) mod decls;
pub(crate) mod eval;
pub mod expr;
pub(crate) mod fields;
pub mod model;
mod resolve;

use crate::diagnostic::{Diagnostic, Diagnostics, Span};
use crate::syntax::ast::{self, Item};
use decls::{Decls, element_spec};
pub use eval::const_value;
use model::*;
pub use resolve::suggest;
use std::collections::HashMap;

/// A model whose names are resolved and checked, with its diagnostics so far; its scenes'
/// numbers are the `lower` phase's to evaluate.
pub struct Checked<'a> {
    pub(crate) ast: &'a ast::Model,
    pub(crate) diags: Diagnostics,
    pub(crate) decls: Decls<'a>,
    pub(crate) fem: fields::Fem<'a>,
    pub(crate) bodies: bodies::Bodies<'a>,
    pub(crate) elements: IndexVec<ElemId, Element>,
    pub(crate) bonds: IndexVec<BondId, Bond>,
    pub(crate) outputs: Vec<Output>,
    pub(crate) index: HashMap<&'a str, ElemId>,
    /// The parameters' values without any scene's overrides.
    pub(crate) base_params: HashMap<String, f64>,
    pub(crate) inits: Vec<&'a ast::Assign>,
    pub(crate) horizon: Option<&'a ast::Expr>,
    pub(crate) sample: Option<&'a ast::Expr>,
    pub(crate) scenes: Vec<&'a ast::SceneDecl>,
}

/// The top-level items of a model, sorted by what they declare.
#[derive(Default)]
struct Items<'a> {
    bonds: Vec<&'a ast::BondDecl>,
    outputs: Vec<&'a ast::OutputItem>,
    scenes: Vec<&'a ast::SceneDecl>,
    inits: Vec<&'a ast::Assign>,
    horizon: Option<&'a ast::Expr>,
    sample: Option<&'a ast::Expr>,
}

/// Checks a parsed model and resolves its names. Errors found here travel in
/// [`Checked::diags`], so that the `lower` phase reports them together with the
/// scenes' own.
pub fn analyse(m: &ast::Model) -> Checked<'_> {
    let mut diags = Diagnostics::default();
    check_module_name(&m.name, "model", &mut diags);
    for item in &m.items {
        if let Item::Scene(s) = item {
            check_module_name(&s.name, "scene", &mut diags);
        }
    }
    let mut decls = Decls {
        params: Vec::new(),
        elements: IndexVec::new(),
        specs: IndexVec::new(),
    };
    let mut fem = fields::Fem::default();
    let mut bodies = bodies::Bodies::default();
    let items = collect(m, &mut decls, &mut fem, &mut bodies, &mut diags);

    let mut elements: IndexVec<ElemId, Element> = decls
        .elements
        .iter()
        .map(|d| Element {
            name: d.name.name.clone(),
            span: d.name.span,
            kind: d.kind,
            bonds: Vec::new(),
            ports: Vec::new(),
        })
        .collect();
    let index: HashMap<&str, ElemId> = decls
        .elements
        .iter_enumerated()
        .map(|(i, e)| (e.name.name.as_str(), i))
        .collect();
    let param_names: Vec<&str> = decls
        .params
        .iter()
        .map(|(id, _)| id.name.as_str())
        .collect();

    let base_params = eval::eval_params(&decls.params, &HashMap::new(), &mut diags);
    fem.build(&base_params, &mut diags);
    let mut bonds = IndexVec::new();
    fem.expand(&mut elements, &mut bonds, &base_params, &mut diags);
    // A body or body element that failed drops its bonds too: counting ports would only
    // echo that error, so it counts as a bond error below.
    let errors_before_bonds = diags.errors.len();
    bodies.build(&base_params, &mut diags);
    bodies.expand(&fem, &mut elements, &mut bonds, &base_params, &mut diags);
    for b in &items.bonds {
        let names = [&b.from, &b.to].map(|p| p.single().map(|id| id.name.as_str()));
        if names.iter().flatten().any(|n| bodies.is_failed(n)) {
            continue;
        }
        if names.iter().flatten().any(|n| bodies.is_group(n)) {
            bodies.multibond(b, &fem, &mut elements, &mut bonds, &mut diags);
            continue;
        }
        resolve::bond(
            b,
            &fem,
            &index,
            &param_names,
            &mut elements,
            &mut bonds,
            &mut diags,
        );
    }
    // A bond that could not be resolved is missing from the counts; checking them would only
    // echo that error as "has 0 bonds" on both of its elements.
    if diags.errors.len() == errors_before_bonds {
        resolve::check_ports(&elements, &bonds, &mut diags);
    }
    bodies.finish(&fem, &mut diags);

    let mut outputs = Vec::new();
    for o in &items.outputs {
        let ast::OutputItem::Path(p) = o;
        match bodies.output(p).or_else(|| fem.output(p, &elements)) {
            Some(Ok(outs)) => outputs.extend(outs),
            Some(Err(f)) => diags.report(f),
            None => outputs.extend(resolve::resolve_output(o, &elements, &index, &mut diags)),
        }
    }
    Checked {
        ast: m,
        diags,
        decls,
        fem,
        bodies,
        elements,
        bonds,
        outputs,
        index,
        base_params,
        inits: items.inits,
        horizon: items.horizon,
        sample: items.sample,
        scenes: items.scenes,
    }
}

/// Declares every named item (a duplicate name is an error) and sorts the items by kind.
fn collect<'a>(
    m: &'a ast::Model,
    decls: &mut Decls<'a>,
    fem: &mut fields::Fem<'a>,
    bodies: &mut bodies::Bodies<'a>,
    diags: &mut Diagnostics,
) -> Items<'a> {
    let mut names: HashMap<&str, Span> = HashMap::new();
    let mesh_names: Vec<&str> = m
        .items
        .iter()
        .filter_map(|i| {
            if let Item::Mesh(c) = i {
                Some(c.name.name.as_str())
            } else {
                None
            }
        })
        .collect();
    let body_names: Vec<&str> = m
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Body(c) => Some(c.name.name.as_str()),
            _ => None,
        })
        .collect();
    let mut items = Items::default();
    for item in &m.items {
        match item {
            Item::Param(id, e) => {
                if declare(&mut names, id, diags) {
                    decls.params.push((id, e));
                }
            }
            Item::Element(el)
                if bodies::Bodies::is_field_decl(el, &body_names)
                    || bodies::Bodies::is_contact_decl(el) =>
            {
                if declare(&mut names, &el.name, diags) {
                    if bodies::Bodies::is_contact_decl(el) {
                        bodies.add_contact(el);
                    } else {
                        bodies.add_field(el);
                    }
                }
            }
            Item::Element(el) if fields::Fem::is_field_decl(el, &mesh_names) => {
                if declare(&mut names, &el.name, diags) {
                    fem.add_field(el);
                }
            }
            Item::Element(el) => {
                if declare(&mut names, &el.name, diags) {
                    decls.specs.push(element_spec(el, diags));
                    decls.elements.push(el);
                }
            }
            Item::Bond(b) => items.bonds.push(b),
            Item::Output(o) => items.outputs.extend(o.iter()),
            Item::Scene(s) => items.scenes.push(s),
            Item::Init(a) => items.inits.push(a),
            Item::Horizon(e) => items.horizon = Some(e),
            Item::Sample(e) => items.sample = Some(e),
            Item::Material(c) => {
                if declare(&mut names, &c.name, diags) {
                    fem.add_material(c);
                }
            }
            Item::Mesh(c) => {
                if declare(&mut names, &c.name, diags) {
                    fem.add_mesh(c);
                }
            }
            Item::Node(id, p) => {
                if declare(&mut names, id, diags) {
                    fem.add_node(id, p);
                }
            }
            Item::Body(c) => {
                if declare(&mut names, &c.name, diags) {
                    bodies.add_body(c);
                }
            }
            Item::Fix(p) if body_names.contains(&p.head().name.as_str()) => bodies.add_fix(p),
            Item::Fix(p) => fem.add_fix(p),
        }
    }
    items
}

/// Records a declared name; a name declared twice is an error at the second.
fn declare<'a>(
    names: &mut HashMap<&'a str, Span>,
    id: &'a ast::Ident,
    diags: &mut Diagnostics,
) -> bool {
    if let Some(prev) = names.get(id.name.as_str()) {
        diags.push(
            Diagnostic::new(
                id.span,
                format!(
                    "duplicate name `{}`: every parameter and element needs its own name",
                    id.name
                ),
            )
            .with_related(*prev, format!("`{}` is first declared here", id.name)),
        );
        false
    } else {
        names.insert(&id.name, id.span);
        true
    }
}

/// Models and scenes become Rust modules, so their names must not be Rust keywords.
fn check_module_name(id: &ast::Ident, what: &str, diags: &mut Diagnostics) {
    const KEYWORDS: &[&str] = &[
        "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
        "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move",
        "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait",
        "true", "type", "unsafe", "use", "where", "while", "abstract", "become", "box", "do",
        "final", "gen", "macro", "override", "priv", "try", "typeof", "unsized", "virtual",
        "yield",
    ];
    if KEYWORDS.contains(&id.name.as_str()) {
        diags.error(id.span, format!("`{}` is a Rust keyword and cannot name a {what} (it becomes a module of the generated code): rename it, e.g. `{}_{what}`", id.name, id.name));
    }
}
