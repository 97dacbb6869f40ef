//! Expressions of the DAG as Rust tokens: shared nodes bound once with `let`, everything
//! else inline; and the operation counts of what is emitted.

use crate::equations::dag::{Dag, Func, Id, Node};
use crate::ir::index::IndexVec;
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use super::OpCount;

/// A constant of the scene's `Scalar` type: an unsuffixed literal, typed by its context
/// (a `[Scalar; N]` constant, an operand of scene arithmetic), so the same tokens serve `f64`
/// and `f32` (where the decimal is rounded once, to the nearest `f32`).
pub(super) fn lit(v: f64) -> TokenStream {
    if v.is_nan() {
        return quote!(Scalar::NAN);
    }
    if v.is_infinite() {
        return if v > 0.0 {
            quote!(Scalar::INFINITY)
        } else {
            quote!(Scalar::NEG_INFINITY)
        };
    }
    let l = Literal::f64_unsuffixed(v.abs());
    if v.is_sign_negative() && v != 0.0 {
        quote!(-#l)
    } else {
        quote!(#l)
    }
}

/// How many times each node is used by the expressions reachable from `roots`, counting a
/// root once and `x^n` as `n` uses of `x` (it is written as a product).
fn use_counts(dag: &Dag, roots: &[Id]) -> IndexVec<Id, usize> {
    let mut uses = IndexVec::from_elem(0usize, dag.len());
    let mut reached: IndexVec<Id, bool> = IndexVec::from_elem(false, dag.len());
    let mut stack: Vec<Id> = roots.to_vec();
    for &r in roots {
        uses[r] += 1;
    }
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut reached[id], true) {
            continue;
        }
        let node = dag.node(id);
        let k = if let Node::Powi(_, n) = node {
            n.unsigned_abs() as usize
        } else {
            1
        };
        for c in node.children() {
            uses[c] += k;
            stack.push(c);
        }
    }
    uses
}

/// The deepest inline expression the emitter writes (see [`body`]).
const MAX_INLINE_DEPTH: usize = 256;

/// Above this many temporaries, [`body`] declares them in one `let (v1, v2, ...);` and assigns
/// them after, instead of one `let` each: LLVM nests a lexical scope per `let` in the debug
/// info and recurses through them, which overflowed rustc's stack at a few thousand (a large
/// Neo-Hookean Jacobian; docs/FEM.md). The arithmetic and its order are the same.
const LATE_INIT_LETS: usize = 1024;

/// Statements computing `roots` into `targets` (`dx[0]`, `let e`, ...).
pub(super) fn body(dag: &Dag, roots: &[Id], targets: &[TokenStream]) -> TokenStream {
    let uses = use_counts(dag, roots);
    let mut bound = IndexVec::from_elem(false, dag.len());
    let mut lets = Vec::new();
    let max = roots.iter().copied().max().map_or(0, |m| m.index() + 1);
    // How deeply each node's inline expression nests; deeper than MAX_INLINE_DEPTH, it is
    // bound to a `let` instead, so neither `expr` nor the Rust compiler recurses without
    // bound on a long chain (a junction with thousands of bonds).
    let mut depth: IndexVec<Id, usize> = IndexVec::from_elem(0, max);
    for id in depth.indices() {
        let node = dag.node(id);
        depth[id] = 1 + node
            .children()
            .map(|c| if bound[c] { 1 } else { depth[c] })
            .max()
            .unwrap_or(0);
        let deep = depth[id] > MAX_INLINE_DEPTH && uses[id] > 0;
        if (uses[id] > 1 || deep) && !node.is_leaf() {
            depth[id] = 1;
            let v = var(id);
            let e = expr(dag, id, &bound, 0);
            lets.push((v, e));
            bound[id] = true;
        }
    }
    let lets = if lets.len() > LATE_INIT_LETS {
        let names = lets.iter().map(|(v, _)| v);
        let sets = lets.iter().map(|(v, e)| quote!(#v = #e;));
        quote! {
            let (#(#names),*);
            #(#sets)*
        }
    } else {
        let each = lets.iter().map(|(v, e)| quote!(let #v = #e;));
        quote!(#(#each)*)
    };
    let assigns = roots.iter().zip(targets).map(|(&r, t)| {
        let e = expr(dag, r, &bound, 0);
        quote!(#t = #e;)
    });
    quote! {
        let _ = (t, &x, &u);
        #lets
        #(#assigns)*
    }
}

fn var(id: Id) -> Ident {
    Ident::new(&format!("v{id}"), Span::call_site())
}

fn prec(dag: &Dag, id: Id, bound: &IndexVec<Id, bool>) -> u8 {
    if bound[id] {
        return 9;
    }
    match dag.node(id) {
        Node::Add(..) | Node::Sub(..) => 1,
        Node::Mul(..) | Node::Div(..) | Node::Powi(..) => 2,
        Node::Neg(_) => 3,
        Node::Const(b) if f64::from_bits(b) < 0.0 => 3,
        _ => 9,
    }
}

/// An expression for `id` at a context of precedence `ctx` (parenthesized when weaker).
fn expr(dag: &Dag, id: Id, bound: &IndexVec<Id, bool>, ctx: u8) -> TokenStream {
    if bound[id] {
        let v = var(id);
        return quote!(#v);
    }
    let p = prec(dag, id, bound);
    let inner = match dag.node(id) {
        Node::Const(b) => lit(f64::from_bits(b)),
        Node::Time => quote!(t),
        Node::State(i) => {
            let i = Literal::u32_unsuffixed(i);
            quote!(x[#i])
        }
        Node::Input(i) => {
            let i = Literal::u32_unsuffixed(i);
            quote!(u[#i])
        }
        Node::Var(_) => quote!(Scalar::NAN),
        Node::Neg(a) => {
            let a = expr(dag, a, bound, 4);
            quote!(-#a)
        }
        Node::Add(a, b) => bin(dag, a, b, bound, 1, quote!(+)),
        Node::Sub(a, b) => bin(dag, a, b, bound, 1, quote!(-)),
        Node::Mul(a, b) => bin(dag, a, b, bound, 2, quote!(*)),
        Node::Div(a, b) => bin(dag, a, b, bound, 2, quote!(/)),
        Node::Powi(a, n) => {
            let prod = powi_product(dag, a, n.unsigned_abs() as usize, bound);
            if n < 0 { quote!(1.0 / (#prod)) } else { prod }
        }
        Node::Pow(a, b) => {
            let (a, b) = (expr(dag, a, bound, 0), expr(dag, b, bound, 0));
            quote!(::bgdsl::math::pow(#a, #b))
        }
        Node::Func(f, a) => {
            let a = expr(dag, a, bound, 0);
            let name = format_ident!("{}", func_name(f));
            quote!(::bgdsl::math::#name(#a))
        }
        Node::Max(a, b) | Node::Min(a, b) => {
            let name = if matches!(dag.node(id), Node::Max(..)) {
                format_ident!("max")
            } else {
                format_ident!("min")
            };
            let (a, b) = (expr(dag, a, bound, 0), expr(dag, b, bound, 0));
            quote!(::bgdsl::math::#name(#a, #b))
        }
    };
    if p < ctx { quote!((#inner)) } else { inner }
}

fn powi_product(dag: &Dag, a: Id, k: usize, bound: &IndexVec<Id, bool>) -> TokenStream {
    let x = expr(dag, a, bound, 3);
    let mut t = x.clone();
    for _ in 1..k {
        t = quote!(#t * #x);
    }
    t
}

fn bin(dag: &Dag, a: Id, b: Id, bound: &IndexVec<Id, bool>, p: u8, op: TokenStream) -> TokenStream {
    // Left-associative: the right operand of the same precedence keeps its parentheses, so
    // floating-point evaluation order is exactly the DAG's.
    let l = expr(dag, a, bound, p);
    let r = expr(dag, b, bound, p + 1);
    quote!(#l #op #r)
}

fn func_name(f: Func) -> &'static str {
    match f {
        Func::Step => "heaviside",
        other => other.name(),
    }
}

/// Operation counts of a scene's derivative as emitted.
pub fn count_ops(dag: &Dag, roots: &[Id]) -> OpCount {
    let uses = use_counts(dag, roots);
    let mut c = OpCount::default();
    for (id, &u) in uses.iter_enumerated() {
        if u == 0 {
            continue;
        }
        let node = dag.node(id);
        // A node computed once (bound or inline-once); inline nodes used several times are
        // bound, so each reachable node costs its operation once.
        match node {
            Node::Add(..) => c.add += 1,
            Node::Sub(..) => c.sub += 1,
            Node::Mul(..) => c.mul += 1,
            Node::Div(..) => c.div += 1,
            Node::Neg(_) => c.neg += 1,
            Node::Powi(_, n) => {
                c.mul += (n.unsigned_abs() as usize).saturating_sub(1);
                if n < 0 {
                    c.div += 1;
                }
            }
            Node::Pow(..) | Node::Func(..) | Node::Max(..) | Node::Min(..) => c.calls += 1,
            _ => {}
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain with about `n` temporaries (nodes used twice).
    fn chain(n: usize) -> (Dag, Id) {
        let mut d = Dag::new();
        let mut v = d.state(0);
        let x = d.state(1);
        for _ in 0..n.div_ceil(2) {
            let w = d.add(v, x);
            let s = d.mul(v, w);
            v = d.sub(s, w);
        }
        (d, v)
    }

    #[test]
    fn many_temporaries_are_declared_in_one_let() {
        let (d, root) = chain(10);
        let few = body(&d, &[root], &[quote!(out)]).to_string();
        assert!(few.contains("let v") && !few.contains("let ("), "{few}");
        let (d, root) = chain(LATE_INIT_LETS + 10);
        let many = body(&d, &[root], &[quote!(out)]).to_string();
        assert_eq!(many.matches("let (").count(), 1);
        assert!(!many.contains("let v"));
        // Every temporary is assigned once, in the same order as the lets would be.
        let assigned = many.matches(" = ").count();
        assert!(assigned > LATE_INIT_LETS, "{assigned}");
    }
}
