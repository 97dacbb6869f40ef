//! Table form for large linear scenes: `dx = c(t) + A x + B u` as a loop over the constant
//! CSR arrays of `A`, and the stored energy, a quadratic form for linear storage, as a loop
//! over its Hessian. Compile time then grows with the data, not with the code. The loops
//! index through `get`, so they have no panic path; the tables are correct by construction.

use super::{body, lit};
use crate::equations::SceneEquations;
use crate::equations::dag::{Id, Node};
use proc_macro2::{Literal, TokenStream};
use quote::quote;
use std::collections::HashMap;

pub struct Tables {
    pub items: TokenStream,
    pub derivative: TokenStream,
    /// `None` when the energy is not a quadratic form (then it stays straight-line).
    pub energy: Option<TokenStream>,
}

/// The part of `dx` that depends on neither state nor input (loads, time functions), in a
/// copy of the scene's DAG.
pub fn constant_part(s: &SceneEquations) -> (crate::equations::dag::Dag, Vec<Id>) {
    let mut dag = s.dag.clone();
    let zero = dag.constant(0.0);
    let mut at_zero = HashMap::new();
    for i in 0..s.states.len() {
        at_zero.insert(dag.state(i), zero);
    }
    for k in 0..s.inputs.len() {
        at_zero.insert(dag.input(k), zero);
    }
    let c = dag.substitute_all(&s.derivative, &at_zero);
    (dag, c)
}

/// End (exclusive) of each row's entries in a row-major sorted pattern.
fn row_ends(n: usize, rows: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut ends = vec![0usize; n];
    for r in rows {
        ends[r] += 1;
    }
    let mut acc = 0;
    for e in &mut ends {
        acc += *e;
        *e = acc;
    }
    ends
}

impl Tables {
    pub fn new(s: &SceneEquations, dx_targets: &[TokenStream]) -> Tables {
        let n = s.states.len();
        let (mut dag, c) = constant_part(s);
        let constant: Option<Vec<f64>> = c.iter().map(|&id| dag.as_const(id)).collect();
        let (c_item, c_body) = match constant {
            Some(values) => {
                let values = values.into_iter().map(lit);
                (
                    quote! {
                        /// The constant part of the derivative (the loads).
                        pub const C0: [f64; N] = [#(#values),*];
                    },
                    quote!(*dx = C0;),
                )
            }
            None => {
                let nonzero: Vec<usize> = (0..n)
                    .filter(|&i| dag.as_const(c[i]) != Some(0.0))
                    .collect();
                let roots: Vec<Id> = nonzero.iter().map(|&i| c[i]).collect();
                let targets: Vec<TokenStream> =
                    nonzero.iter().map(|&i| dx_targets[i].clone()).collect();
                let b = body(&dag, &roots, &targets);
                (quote!(), quote! { *dx = [0.0; N]; #b })
            }
        };
        let ends = row_ends(n, s.jacobian.iter().map(|j| j.0))
            .into_iter()
            .map(Literal::usize_unsuffixed);
        let b_terms = s.input_jacobian.iter().map(|&(i, k, id)| {
            let (i, k) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(k));
            let v = lit(dag.as_const(id).unwrap_or(0.0));
            quote!(dx[#i] += #v * u[#k];)
        });
        let derivative = quote! {
            #c_body
            let mut k = 0usize;
            for (d, &end) in dx.iter_mut().zip(A_ROW_END.iter()) {
                let mut acc = *d;
                while k < end {
                    if let (Some(&col), Some(&a)) = (JAC_COLS.get(k), A_VALUES.get(k))
                        && let Some(&xc) = x.get(col)
                    {
                        acc += a * xc;
                    }
                    k += 1;
                }
                *d = acc;
            }
            #(#b_terms)*
        };
        let mut items = quote! {
            /// End of each row's entries in `A_VALUES` (compressed sparse rows).
            pub const A_ROW_END: [usize; N] = [#(#ends),*];
            #c_item
        };
        let energy = quadratic_energy(&mut dag, s).map(|q| {
            let QuadraticForm {
                cols,
                values,
                ends,
                linear,
                constant,
            } = q;
            let nh = Literal::usize_unsuffixed(values.len());
            let cols = cols.into_iter().map(Literal::usize_unsuffixed);
            let values = values.into_iter().map(lit);
            let ends = ends.into_iter().map(Literal::usize_unsuffixed);
            let linear = linear.into_iter().map(lit);
            let constant = lit(constant);
            items.extend(quote! {
                /// The stored energy's Hessian in compressed sparse rows (columns, values,
                /// row ends), its gradient at zero and its value at zero:
                /// `E = E0 + sum_i x_i (G0_i + 1/2 sum_j H_ij x_j)`.
                pub const H_COLS: [usize; #nh] = [#(#cols),*];
                pub const H_VALUES: [f64; #nh] = [#(#values),*];
                pub const H_ROW_END: [usize; N] = [#(#ends),*];
                pub const G0: [f64; N] = [#(#linear),*];
                pub const E0: f64 = #constant;
            });
            quote! {
                let _ = (t, &u);
                let mut e = E0;
                let mut k = 0usize;
                for ((&xi, &end), &g) in x.iter().zip(H_ROW_END.iter()).zip(G0.iter()) {
                    let mut row = 0.0;
                    while k < end {
                        if let (Some(&col), Some(&h)) = (H_COLS.get(k), H_VALUES.get(k))
                            && let Some(&xc) = x.get(col)
                        {
                            row += h * xc;
                        }
                        k += 1;
                    }
                    e += xi * (g + 0.5 * row);
                }
            }
        });
        Tables {
            items,
            derivative,
            energy,
        }
    }
}

struct QuadraticForm {
    cols: Vec<usize>,
    values: Vec<f64>,
    ends: Vec<usize>,
    linear: Vec<f64>,
    constant: f64,
}

/// The energy as `E0 + G0 x + 1/2 x^T H x` when it is exactly that (constant coefficients).
fn quadratic_energy(
    dag: &mut crate::equations::dag::Dag,
    s: &SceneEquations,
) -> Option<QuadraticForm> {
    let n = s.states.len();
    let leaves: Vec<Id> = (0..n).map(|i| dag.state(i)).collect();
    if dag.depends_on(s.energy, |node| matches!(node, Node::Time | Node::Input(_))) {
        return None;
    }
    let grad = dag.gradient(s.energy, &leaves);
    let zero = dag.constant(0.0);
    let at_zero: HashMap<Id, Id> = leaves.iter().map(|&l| (l, zero)).collect();
    let constant = {
        let e0 = dag.substitute(s.energy, &at_zero);
        dag.as_const(e0)?
    };
    let (mut cols, mut values, mut ends, mut linear) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &g in &grad {
        let g0 = dag.substitute(g, &at_zero);
        linear.push(dag.as_const(g0)?);
        let mut row: Vec<usize> = states_of(dag, g);
        row.sort_unstable();
        for j in row {
            let h = dag.diff(g, leaves[j]);
            let v = dag.as_const(h)?;
            if v != 0.0 {
                cols.push(j);
                values.push(v);
            }
        }
        ends.push(cols.len());
    }
    Some(QuadraticForm {
        cols,
        values,
        ends,
        linear,
        constant,
    })
}

fn states_of(dag: &crate::equations::dag::Dag, id: Id) -> Vec<usize> {
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    let mut stack = vec![id];
    while let Some(x) = stack.pop() {
        if !seen.insert(x) {
            continue;
        }
        let node = dag.node(x);
        if let Node::State(i) = node {
            out.push(i as usize);
        }
        stack.extend(node.children());
    }
    out
}
