//! One scene's numbers: initial conditions, scene overrides and the element laws.

use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::ir::dag::Dag;
use crate::sema::decls::{Decls, Spec, allowed_fields, unknown_field_message};
use crate::sema::eval::const_value;
use crate::sema::expr::{Scope, lower};
use crate::sema::model::*;
use crate::sema::suggest;
use crate::syntax::ast::{self, ElementKind, Segment, Value};
use std::collections::HashMap;

pub(super) fn set_init(
    a: &ast::Assign,
    elements: &IndexVec<ElemId, Element>,
    index: &HashMap<&str, ElemId>,
    params: &HashMap<String, f64>,
    init: &mut IndexVec<ElemId, Option<f64>>,
    diags: &mut Diagnostics,
) {
    let Some((el, var)) = a.target.pair() else {
        diags.error(
            a.target.span,
            "an initial condition is written `init C.q = value;` or `init I.p = value;`",
        );
        return;
    };
    let Some(&e) = index.get(el.name.as_str()) else {
        diags.error(
            el.span,
            format!("unknown element `{}` in initial condition", el.name),
        );
        return;
    };
    let ok = matches!(
        (elements[e].kind, var.name.as_str()),
        (ElementKind::C, "q") | (ElementKind::I, "p")
    );
    if !ok {
        diags.error(
            var.span,
            format!(
                "`{}.{}` is not a state: initial conditions set `q` of a C or `p` of an I",
                el.name, var.name
            ),
        );
        return;
    }
    match &a.value {
        Value::Input(s) => diags.error(*s, "an initial condition must be a constant, not an input"),
        Value::Expr(x) => match const_value(x, params, "an initial condition") {
            Ok(v) => init[e] = Some(v),
            Err(d) => diags.push(d),
        },
    }
}

pub(super) fn apply_override<'a>(
    a: &'a ast::Assign,
    decls: &Decls,
    index: &HashMap<&str, ElemId>,
    overrides: &mut HashMap<String, &'a ast::Expr>,
    specs: &mut IndexVec<ElemId, Option<Spec>>,
    diags: &mut Diagnostics,
) {
    let head = a.target.head();
    if a.target.segments.len() == 1 && decls.params.iter().any(|(id, _)| id.name == head.name) {
        match &a.value {
            Value::Expr(e) => {
                overrides.insert(head.name.clone(), e);
            }
            Value::Input(s) => diags.error(
                *s,
                format!(
                    "parameter `{}` cannot be an input: only sources (Se, Sf) take `input`",
                    head.name
                ),
            ),
        }
        return;
    }
    let Some(&e) = index.get(head.name.as_str()) else {
        let mut m = format!(
            "unknown scene override `{}`: no parameter or element of that name",
            a.target.text()
        );
        let all = decls
            .params
            .iter()
            .map(|(id, _)| id.name.as_str())
            .chain(index.keys().copied());
        if let Some(s) = suggest(&head.name, all) {
            m.push_str(&format!("; did you mean `{s}`?"));
        }
        diags.error(head.span, m);
        return;
    };
    let el = decls.elements[e];
    if matches!(el.kind, ElementKind::Zero | ElementKind::One) {
        diags.error(
            head.span,
            format!("junction `{}` has no value to override", head.name),
        );
        return;
    }
    if matches!(a.value, Value::Input(_)) && !matches!(el.kind, ElementKind::Se | ElementKind::Sf) {
        diags.error(
            a.value.span(),
            format!(
                "{} `{}` cannot be an input: only sources (Se, Sf) take `input`",
                el.kind.keyword(),
                head.name
            ),
        );
        return;
    }
    match a.target.segments.as_slice() {
        [_] => {
            // The element's one law entry keeps its meaning (`D = 0` sets `D`'s resistance).
            let key = specs[e].as_ref().and_then(|s| s.key.clone());
            specs[e] = Some(Spec {
                key,
                value: a.value.clone(),
            });
        }
        [_, Segment::Name(field)] => {
            if !allowed_fields(el.kind).contains(&field.name.as_str()) {
                diags.error(
                    field.span,
                    unknown_field_message(el.kind, &head.name, &field.name),
                );
                return;
            }
            specs[e] = Some(Spec {
                key: Some(field.clone()),
                value: a.value.clone(),
            });
        }
        _ => diags.error(
            a.target.span,
            format!(
                "cannot override `{}`: write `NAME = value;` or `NAME.field = value;`",
                a.target.text()
            ),
        ),
    }
}

pub(super) fn build_laws(
    elements: &IndexVec<ElemId, Element>,
    specs: &IndexVec<ElemId, Option<Spec>>,
    params: &HashMap<String, f64>,
    diags: &mut Diagnostics,
) -> IndexVec<ElemId, Law> {
    elements
        .iter_enumerated()
        .map(|(i, el)| {
            specs
                .get(i)
                .and_then(|spec| build_law(el, spec.as_ref(), params, diags))
                .unwrap_or(Law::Junction)
        })
        .collect()
}

fn build_law(
    el: &Element,
    spec: Option<&Spec>,
    params: &HashMap<String, f64>,
    diags: &mut Diagnostics,
) -> Option<Law> {
    if matches!(el.kind, ElementKind::Zero | ElementKind::One) {
        return Some(Law::Junction);
    }
    let spec = spec?;
    let key = spec.key.as_ref().map(|k| k.name.as_str());
    let name = &el.name;
    let mut check = |r: Result<Law, Diagnostic>| match r {
        Ok(l) => Some(l),
        Err(d) => {
            diags.push(d);
            None
        }
    };
    let expr = match &spec.value {
        Value::Input(s) => {
            return match el.kind {
                ElementKind::Se => Some(Law::Effort(Source::Input)),
                ElementKind::Sf => Some(Law::Flow(Source::Input)),
                _ => {
                    diags.error(
                        *s,
                        format!(
                            "{} `{name}` cannot be an input: only sources (Se, Sf) take `input`",
                            el.kind.keyword()
                        ),
                    );
                    None
                }
            };
        }
        Value::Expr(e) => e,
    };
    let positive = |what: &str, allow_zero: bool| -> Result<f64, Diagnostic> {
        let ctx = format!("the {what} of {} `{name}`", el.kind.keyword());
        let v = const_value(expr, params, &ctx)?;
        if v > 0.0 || (allow_zero && v == 0.0) {
            Ok(v)
        } else {
            let bound = if allow_zero { ">= 0" } else { "> 0" };
            Err(Diagnostic::new(
                expr.span,
                format!(
                    "physically invalid {what} {v} for {} `{name}`: it must be {bound}",
                    el.kind.keyword()
                ),
            ))
        }
    };
    let validate = |local: &str, what: &str| -> Result<(), Diagnostic> {
        let mut dag = Dag::new();
        let v = dag.var(0);
        let ctx = format!("the {what} of {} `{name}`", el.kind.keyword());
        lower(
            &mut dag,
            expr,
            &Scope {
                params,
                locals: &[(local, v)],
                time: false,
                context: &ctx,
            },
        )
        .map(|_| ())
    };
    match (el.kind, key) {
        (ElementKind::C, None | Some("compliance") | Some("capacitance")) => check(
            positive(key.unwrap_or("compliance"), false)
                .map(|c| Law::Storage(Storage::Linear { modulus: 1.0 / c })),
        ),
        (ElementKind::C, Some("stiffness")) => check(
            positive("stiffness", false).map(|k| Law::Storage(Storage::Linear { modulus: k })),
        ),
        (ElementKind::I, None | Some("inertia") | Some("mass") | Some("inductance")) => check(
            positive(key.unwrap_or("mass"), false)
                .map(|m| Law::Storage(Storage::Linear { modulus: 1.0 / m })),
        ),
        (ElementKind::C, Some("H")) => check(
            validate("q", "stored energy H(q)")
                .map(|_| Law::Storage(Storage::Energy(expr.clone()))),
        ),
        (ElementKind::I, Some("H")) => check(
            validate("p", "stored energy H(p)")
                .map(|_| Law::Storage(Storage::Energy(expr.clone()))),
        ),
        (ElementKind::R, None | Some("resistance") | Some("r")) => {
            check(positive("resistance", true).map(|r| Law::R(Resistor::Linear(r))))
        }
        (ElementKind::R, Some("conductance")) => {
            check(positive("conductance", false).map(|g| Law::R(Resistor::Linear(1.0 / g))))
        }
        (ElementKind::R, Some("e")) => {
            check(validate("f", "effort law e(f)").map(|_| Law::R(Resistor::Effort(expr.clone()))))
        }
        (ElementKind::R, Some("f")) => {
            check(validate("e", "flow law f(e)").map(|_| Law::R(Resistor::Flow(expr.clone()))))
        }
        (ElementKind::Tf | ElementKind::Gy, _) => {
            let ctx = format!("the ratio of {} `{name}`", el.kind.keyword());
            check(const_value(expr, params, &ctx).and_then(|n| {
                if n == 0.0 {
                    Err(Diagnostic::new(expr.span, format!("physically invalid ratio 0 for {} `{name}`: a ratio of zero disconnects its ports; remove the element instead", el.kind.keyword())))
                } else if el.kind == ElementKind::Tf {
                    Ok(Law::Tf(n))
                } else {
                    Ok(Law::Gy(n))
                }
            }))
        }
        (ElementKind::Se | ElementKind::Sf, _) => {
            let ctx = format!("the value of {} `{name}`", el.kind.keyword());
            let mut dag = Dag::new();
            check(
                lower(
                    &mut dag,
                    expr,
                    &Scope {
                        params,
                        locals: &[],
                        time: true,
                        context: &ctx,
                    },
                )
                .map(|_| {
                    let s = Source::Expr(expr.clone());
                    if el.kind == ElementKind::Se {
                        Law::Effort(s)
                    } else {
                        Law::Flow(s)
                    }
                }),
            )
        }
        _ => None,
    }
}
