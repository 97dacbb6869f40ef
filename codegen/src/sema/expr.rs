//! Lowering of expressions into the DAG, with name and function checks.
//!
//! Parameters are folded to constants (they are known per scene at compile time), `t` is time,
//! and an element's constitutive expression may name its own port or state variable.

use crate::diagnostic::Diagnostic;
use crate::ir::dag::{Dag, Func, Id};
use crate::syntax::ast::{BinOp, Expr, ExprKind};
use std::collections::HashMap;

/// What names an expression may use.
pub struct Scope<'a> {
    pub params: &'a HashMap<String, f64>,
    /// Local variables (`q`, `p`, `e`, `f`) bound to DAG nodes.
    pub locals: &'a [(&'a str, Id)],
    /// Whether `t` and the time functions are allowed.
    pub time: bool,
    /// What the expression is, for messages ("the mass of `m`").
    pub context: &'a str,
}

/// The functions of the language: name, arity(ies) and meaning.
pub const FUNCTIONS: &[(&str, &str)] = &[
    ("sqrt", "sqrt(x)"),
    ("sin", "sin(x)"),
    ("cos", "cos(x)"),
    ("tan", "tan(x)"),
    ("exp", "exp(x)"),
    ("ln", "ln(x), the natural logarithm"),
    ("log", "log(x), the natural logarithm"),
    ("tanh", "tanh(x)"),
    ("sinh", "sinh(x)"),
    ("cosh", "cosh(x)"),
    ("atan", "atan(x)"),
    ("abs", "abs(x)"),
    ("sign", "sign(x)"),
    ("min", "min(a, b)"),
    ("max", "max(a, b)"),
    ("pow", "pow(a, b)"),
    ("step", "step(t0) or step(a, t0): a * H(t - t0)"),
    ("ramp", "ramp(t0) or ramp(k, t0): k * max(0, t - t0)"),
    (
        "pulse",
        "pulse(t0, t1) or pulse(a, t0, t1): a between t0 and t1",
    ),
];

fn unary_func(name: &str) -> Option<Func> {
    Some(match name {
        "sqrt" => Func::Sqrt,
        "sin" => Func::Sin,
        "cos" => Func::Cos,
        "tan" => Func::Tan,
        "exp" => Func::Exp,
        "ln" | "log" => Func::Ln,
        "tanh" => Func::Tanh,
        "sinh" => Func::Sinh,
        "cosh" => Func::Cosh,
        "atan" => Func::Atan,
        "abs" => Func::Abs,
        "sign" => Func::Sign,
        _ => return None,
    })
}

pub fn lower(dag: &mut Dag, e: &Expr, scope: &Scope) -> Result<Id, Diagnostic> {
    Ok(match &e.kind {
        ExprKind::Number(v) => dag.constant(*v),
        ExprKind::Path(p) => {
            let Some(id) = p.single() else {
                return Err(Diagnostic::new(
                    p.span,
                    format!(
                        "`{}` cannot be used in {}: only parameters{} are allowed",
                        p.text(),
                        scope.context,
                        local_hint(scope)
                    ),
                ));
            };
            let name = id.name.as_str();
            if let Some((_, node)) = scope.locals.iter().find(|(n, _)| *n == name) {
                *node
            } else if let Some(v) = scope.params.get(name) {
                dag.constant(*v)
            } else if name == "t" {
                if !scope.time {
                    return Err(Diagnostic::new(
                        id.span,
                        format!("time `t` cannot be used in {}", scope.context),
                    ));
                }
                dag.time()
            } else if name == "pi" {
                dag.constant(std::f64::consts::PI)
            } else {
                return Err(Diagnostic::new(
                    id.span,
                    format!(
                        "unknown name `{name}` in {}: declare it with `param {name} = ...;`{}",
                        scope.context,
                        local_hint(scope)
                    ),
                ));
            }
        }
        ExprKind::Neg(a) => {
            let a = lower(dag, a, scope)?;
            dag.neg(a)
        }
        ExprKind::Binary(op, a, b) => {
            let (a, b) = (lower(dag, a, scope)?, lower(dag, b, scope)?);
            match op {
                BinOp::Add => dag.add(a, b),
                BinOp::Sub => dag.sub(a, b),
                BinOp::Mul => dag.mul(a, b),
                BinOp::Div => dag.div(a, b),
                BinOp::Pow => dag.pow(a, b),
            }
        }
        ExprKind::Call(path, args) => return lower_call(dag, e, path, args, scope),
        ExprKind::Vector(_) | ExprKind::Range(..) | ExprKind::Cells(..) => {
            return Err(Diagnostic::new(
                e.span,
                format!("expected a scalar expression in {}", scope.context),
            ));
        }
    })
}

fn local_hint(scope: &Scope) -> String {
    let mut names: Vec<&str> = scope.locals.iter().map(|(n, _)| *n).collect();
    if scope.time {
        names.push("t");
    }
    if names.is_empty() {
        String::new()
    } else {
        format!(
            " (here also {})",
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

fn lower_call(
    dag: &mut Dag,
    e: &Expr,
    path: &crate::syntax::ast::Path,
    args: &[Expr],
    scope: &Scope,
) -> Result<Id, Diagnostic> {
    let Some(fid) = path.single() else {
        return Err(Diagnostic::new(
            path.span,
            format!("`{}(...)` is not a function of expressions", path.text()),
        ));
    };
    let name = fid.name.as_str();
    let Some((_, signature)) = FUNCTIONS.iter().find(|(n, _)| *n == name) else {
        let known: Vec<&str> = FUNCTIONS.iter().map(|(n, _)| *n).collect();
        return Err(Diagnostic::new(
            fid.span,
            format!(
                "unknown function `{name}`: known functions are {}",
                known.join(", ")
            ),
        ));
    };
    let arity_error = || {
        Diagnostic::new(
            e.span,
            format!("wrong number of arguments to `{name}`: expected {signature}"),
        )
    };
    let mut vals = Vec::with_capacity(args.len());
    for a in args {
        vals.push(lower(dag, a, scope)?);
    }
    if let Some(f) = unary_func(name) {
        let [x] = vals[..] else {
            return Err(arity_error());
        };
        return Ok(dag.func(f, x));
    }
    let time_fn = matches!(name, "step" | "ramp" | "pulse");
    if time_fn && !scope.time {
        return Err(Diagnostic::new(
            fid.span,
            format!(
                "the time function `{name}` cannot be used in {}",
                scope.context
            ),
        ));
    }
    Ok(match (name, &vals[..]) {
        ("min", &[a, b]) => dag.min(a, b),
        ("max", &[a, b]) => dag.max(a, b),
        ("pow", &[a, b]) => dag.pow(a, b),
        ("step", &[t0]) => step(dag, t0),
        ("step", &[a, t0]) => {
            let h = step(dag, t0);
            dag.mul(a, h)
        }
        ("ramp", &[t0]) => ramp(dag, t0),
        ("ramp", &[k, t0]) => {
            let r = ramp(dag, t0);
            dag.mul(k, r)
        }
        ("pulse", &[t0, t1]) => pulse(dag, t0, t1),
        ("pulse", &[a, t0, t1]) => {
            let p = pulse(dag, t0, t1);
            dag.mul(a, p)
        }
        _ => return Err(arity_error()),
    })
}

/// `H(t - t0)`. Scenes start at `t = 0`, so a step at `t0 <= 0` is a constant: the derivative
/// stays autonomous and the `exact` method applies.
fn step(dag: &mut Dag, t0: Id) -> Id {
    if dag.as_const(t0).is_some_and(|v| v <= 0.0) {
        return dag.constant(1.0);
    }
    let t = dag.time();
    let d = dag.sub(t, t0);
    dag.func(Func::Step, d)
}

fn ramp(dag: &mut Dag, t0: Id) -> Id {
    let t = dag.time();
    let d = dag.sub(t, t0);
    let zero = dag.constant(0.0);
    dag.max(d, zero)
}

fn pulse(dag: &mut Dag, t0: Id, t1: Id) -> Id {
    let a = step(dag, t0);
    let b = step(dag, t1);
    dag.sub(a, b)
}
