//! Constant evaluation: parameters, and constant expressions of numbers and parameters.

use super::expr::{Scope, lower};
use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::ir::dag::Dag;
use crate::syntax::ast;
use std::collections::HashMap;

pub(crate) fn eval_params(
    params: &[(&ast::Ident, &ast::Expr)],
    overrides: &HashMap<String, &ast::Expr>,
    diags: &mut Diagnostics,
) -> HashMap<String, f64> {
    let mut env = HashMap::new();
    for (id, e) in params {
        let e = overrides.get(&id.name).copied().unwrap_or(*e);
        let ctx = format!(
            "parameter `{}` (parameters are constants of earlier parameters)",
            id.name
        );
        match const_value(e, &env, &ctx) {
            Ok(v) => {
                env.insert(id.name.clone(), v);
            }
            Err(d) => {
                diags.push(d);
                env.insert(id.name.clone(), f64::NAN);
            }
        }
    }
    env
}

/// Evaluates a constant expression (numbers and parameters).
pub fn const_value(
    e: &ast::Expr,
    params: &HashMap<String, f64>,
    context: &str,
) -> Result<f64, Diagnostic> {
    let mut dag = Dag::new();
    let scope = Scope {
        params,
        locals: &[],
        time: false,
        context,
    };
    let id = lower(&mut dag, e, &scope)?;
    match dag.as_const(id) {
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(Diagnostic::new(
            e.span,
            format!("{context} evaluates to {v}: it must be a finite number"),
        )),
        None => Err(Diagnostic::new(
            e.span,
            format!("{context} must be a constant"),
        )),
    }
}

pub(crate) fn positive_const(
    e: &ast::Expr,
    params: &HashMap<String, f64>,
    what: &str,
    diags: &mut Diagnostics,
) -> Option<f64> {
    match const_value(e, params, what) {
        Ok(v) if v > 0.0 => Some(v),
        Ok(v) => {
            diags.error(e.span, format!("{what} is {v}: it must be positive"));
            None
        }
        Err(d) => {
            diags.push(d);
            None
        }
    }
}
