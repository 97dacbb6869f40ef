//! Element declarations: the one law-defining entry of each element and the fields each kind
//! of element accepts.

use super::model::{ElemId, IndexVec};
use crate::diagnostic::Diagnostics;
use crate::syntax::ast::{self, ElementKind, Value};

/// The one law-defining entry of an element: `= value` or `{ key: value }`.
#[derive(Clone, Debug)]
pub(crate) struct Spec {
    pub(crate) key: Option<ast::Ident>,
    pub(crate) value: Value,
}

/// The scalar declarations of a model: its parameters and its elements with their laws.
pub(crate) struct Decls<'a> {
    pub(crate) params: Vec<(&'a ast::Ident, &'a ast::Expr)>,
    pub(crate) elements: IndexVec<ElemId, &'a ast::ElementDecl>,
    pub(crate) specs: IndexVec<ElemId, Option<Spec>>,
}

pub(crate) fn element_spec(el: &ast::ElementDecl, diags: &mut Diagnostics) -> Option<Spec> {
    let allowed = allowed_fields(el.kind);
    let mut specs: Vec<Spec> = Vec::new();
    if let Some(v) = &el.value {
        specs.push(Spec {
            key: None,
            value: v.clone(),
        });
    }
    for f in &el.fields {
        if !allowed.contains(&f.name.name.as_str()) {
            diags.error(
                f.name.span,
                unknown_field_message(el.kind, &el.name.name, &f.name.name),
            );
            continue;
        }
        specs.push(Spec {
            key: Some(f.name.clone()),
            value: Value::Expr(f.value.clone()),
        });
    }
    let is_junction = matches!(el.kind, ElementKind::Zero | ElementKind::One);
    if is_junction {
        if let Some(s) = specs.first() {
            diags.error(
                s.value.span(),
                format!(
                    "a {}-junction takes no value: write `{} {};`",
                    el.kind.keyword(),
                    el.kind.keyword(),
                    el.name.name
                ),
            );
        }
        return None;
    }
    match specs.len() {
        0 => {
            diags.error(
                el.name.span,
                format!(
                    "{} `{}` needs a value: {}",
                    el.kind.keyword(),
                    el.name.name,
                    value_hint(el.kind, &el.name.name)
                ),
            );
            None
        }
        1 => specs.pop(),
        _ => {
            diags.error(
                specs[1].value.span(),
                format!(
                    "{} `{}` is given more than one law: keep exactly one of `= value`, {}",
                    el.kind.keyword(),
                    el.name.name,
                    allowed
                        .iter()
                        .map(|f| format!("`{f}:`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            );
            None
        }
    }
}

pub(crate) fn allowed_fields(kind: ElementKind) -> &'static [&'static str] {
    match kind {
        ElementKind::C => &["compliance", "capacitance", "stiffness", "H"],
        ElementKind::I => &["inertia", "mass", "inductance", "H"],
        ElementKind::R => &["resistance", "r", "conductance", "e", "f"],
        ElementKind::Tf | ElementKind::Gy => &["ratio"],
        ElementKind::Se => &["effort"],
        ElementKind::Sf => &["flow"],
        ElementKind::Zero | ElementKind::One => &[],
    }
}

pub(crate) fn unknown_field_message(kind: ElementKind, name: &str, field: &str) -> String {
    let allowed = allowed_fields(kind);
    if allowed.is_empty() {
        format!("unknown field `{field}`: a junction has no fields")
    } else {
        format!(
            "unknown field `{field}` of {} `{name}`: expected one of {}",
            kind.keyword(),
            allowed
                .iter()
                .map(|f| format!("`{f}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

fn value_hint(kind: ElementKind, name: &str) -> String {
    match kind {
        ElementKind::C => format!(
            "`C {name} = compliance;`, `C {name} {{ stiffness: k }};` or `C {name} {{ H: 0.5 * k * q^2 }};`"
        ),
        ElementKind::I => format!("`I {name} = mass;` or `I {name} {{ H: p^2 / (2 * m) }};`"),
        ElementKind::R => format!(
            "`R {name} = resistance;`, `R {name} {{ e: b * tanh(f) }};` or `R {name} {{ f: e / r }};`"
        ),
        ElementKind::Tf => format!("`TF {name} = ratio;`"),
        ElementKind::Gy => format!("`GY {name} = ratio;`"),
        ElementKind::Se => {
            format!("`Se {name} = effort;`, a time function such as `step(1.0, 0.5)`, or `input`")
        }
        ElementKind::Sf => format!("`Sf {name} = flow;`, a time function, or `input`"),
        ElementKind::Zero | ElementKind::One => String::new(),
    }
}
