//! Table form for large linear scenes: `dx = c(t) + A x + B u` with the rows of `A` in
//! stencil runs (`stencil.rs`: one loop per run of rows with the same pattern, the values as
//! immediates) and the rows left over straight-line or, when they are many, as a loop over
//! compact sparse tables; and the stored energy, a quadratic form for linear storage, as a
//! loop over its Hessian. Compile time then grows with the number of distinct row patterns
//! and with the data, not with the nonzeros' code. Every index in a loop goes through `get`,
//! so the derivative has no panic path (the optimizer removes the checks it can prove).

use super::{body, lit, stencil};
use crate::equations::SceneEquations;
use crate::equations::dag::{Id, Node};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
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

/// Runs of fewer rows than this are emitted with the left-over rows.
const MIN_RUN: usize = 2;

/// Left-over rows with at most this many nonzeros in all are emitted straight-line, more
/// through compact tables (so compile time stays bounded on irregular meshes).
const REST_LINES_MAX: usize = 2048;

/// The rows of `A`: `(column, value)` in column order, as in `A_VALUES`.
pub(super) fn matrix_rows(
    dag: &crate::equations::dag::Dag,
    s: &SceneEquations,
) -> Vec<Vec<(usize, f64)>> {
    let mut rows = vec![Vec::new(); s.states.len()];
    for e in &s.jacobian {
        let (i, j, id) = (e.row, e.col, e.value);
        rows[i].push((j, dag.as_const(id).unwrap_or(0.0)));
    }
    rows
}

/// `base + r * stride`, without the product when `stride` is 1 and the sum when `base` is 0.
fn affine(base: usize, stride: usize) -> TokenStream {
    let b = Literal::usize_unsuffixed(base);
    let step = if stride == 1 {
        quote!(r)
    } else {
        let s = Literal::usize_unsuffixed(stride);
        quote!(r * #s)
    };
    if base == 0 { step } else { quote!(#b + #step) }
}

/// Runs with the same stride and length whose rows sit side by side (the `x` and `y` rows of
/// the same nodes) as one loop: `dx[i] = dx[i] + v0 * x[i + o0] + ...` for each, summed in
/// column order like the rows' CSR product, so the result is the same to the bit, and the
/// `x` the runs share loaded once. Values shared by every row of a run are immediates; the
/// others come from the loop's table `RUNj`, one array per term over the steps (so the
/// optimizer can take two steps at once with plain vector loads).
fn run_loop(j: usize, runs: &[&stencil::Run]) -> (TokenStream, TokenStream) {
    let (stride, len) = (runs[0].stride, runs[0].len);
    let name = format_ident!("RUN{}", j);
    let mut varying: Vec<(usize, usize)> = Vec::new();
    let mut updates = Vec::new();
    for (m, run) in runs.iter().enumerate() {
        let row = affine(run.first, stride);
        let mut terms = Vec::new();
        for (k, &c) in run.cols.iter().enumerate() {
            let at = affine(c, stride);
            let v = match run.shared(k) {
                Some(v) => lit(v),
                None => {
                    let s = Literal::usize_unsuffixed(varying.len());
                    varying.push((m, k));
                    quote!(at(&#name[#s], r))
                }
            };
            terms.push(quote!(+ #v * at(x, #at)));
        }
        updates.push(quote! {
            if let ::core::option::Option::Some(d) = dx.get_mut(#row) {
                *d = *d #(#terms)*;
            }
        });
    }
    let len_l = Literal::usize_unsuffixed(len);
    let body = quote!(for r in 0..#len_l { #(#updates)* });
    if varying.is_empty() {
        return (quote!(), body);
    }
    let width = Literal::usize_unsuffixed(varying.len());
    let table = varying.iter().map(|&(m, k)| {
        let vs = runs[m].values.iter().map(|row| lit(row[k]));
        quote!([#(#vs),*])
    });
    let firsts: Vec<String> = runs.iter().map(|r| r.first.to_string()).collect();
    let doc = format!(
        " Values of the stencil runs of rows {{{}}} + {stride} r, r < {len}, that differ between \
         their rows: one array over `r` per term.",
        firsts.join(", ")
    );
    (
        quote! {
            #[doc = #doc]
            const #name: [[Scalar; #len_l]; #width] = [#(#table),*];
        },
        body,
    )
}

/// The rows in no run: straight-line while they are few, else a loop over compact tables.
fn rest_rows(rows: &[Vec<(usize, f64)>], rest: &[usize]) -> (TokenStream, TokenStream) {
    let nnz: usize = rest.iter().map(|&i| rows[i].len()).sum();
    if rest.is_empty() {
        return (quote!(), quote!());
    }
    if nnz <= REST_LINES_MAX {
        let lines = rest.iter().map(|&i| {
            let il = Literal::usize_unsuffixed(i);
            let terms = rows[i].iter().map(|&(c, v)| {
                let (v, c) = (lit(v), Literal::usize_unsuffixed(c));
                quote!(+ #v * x[#c])
            });
            quote!(dx[#il] = dx[#il] #(#terms)*;)
        });
        return (quote!(), quote!(#(#lines)*));
    }
    let u32_lit =
        |v: usize| Literal::u32_unsuffixed(u32::try_from(v).expect("fewer than 2^32 states"));
    let nr = Literal::usize_unsuffixed(rest.len());
    let nz = Literal::usize_unsuffixed(nnz);
    let row_idx = rest.iter().map(|&i| u32_lit(i));
    let mut end = 0;
    let ends = rest.iter().map(|&i| {
        end += rows[i].len();
        u32_lit(end)
    });
    let ends: Vec<Literal> = ends.collect();
    let cols = rest
        .iter()
        .flat_map(|&i| rows[i].iter().map(|&(c, _)| u32_lit(c)));
    let values = rest
        .iter()
        .flat_map(|&i| rows[i].iter().map(|&(_, v)| lit(v)));
    let items = quote! {
        /// The rows of `A` in no stencil run, in compressed sparse rows: their indices, the
        /// end of each one's entries, the entries' columns and values.
        pub const REST_ROWS: [u32; #nr] = [#(#row_idx),*];
        pub const REST_ROW_END: [u32; #nr] = [#(#ends),*];
        pub const REST_COLS: [u32; #nz] = [#(#cols),*];
        pub const REST_VALUES: [Scalar; #nz] = [#(#values),*];
    };
    let body = quote! {
        let mut k = 0usize;
        for (&row, &end) in REST_ROWS.iter().zip(REST_ROW_END.iter()) {
            let end = end as usize;
            if let (
                ::core::option::Option::Some(values),
                ::core::option::Option::Some(cols),
                ::core::option::Option::Some(d),
            ) = (REST_VALUES.get(k..end), REST_COLS.get(k..end), dx.get_mut(row as usize))
            {
                let mut acc = *d;
                for (&a, &c) in values.iter().zip(cols) {
                    acc += a * at(x, c as usize);
                }
                *d = acc;
            }
            k = end;
        }
    };
    (items, body)
}

/// The constant part `c(t)` of a linear scene's derivative written into `dx`: `*dx = C0;` with
/// the item `C0` when it is constant, else `dx` zeroed and its nonzero entries computed. Also
/// the DAG it was taken from (for the values of `A` and `B`).
pub(super) fn constant_term(
    s: &SceneEquations,
    dx_targets: &[TokenStream],
) -> (crate::equations::dag::Dag, TokenStream, TokenStream) {
    let n = s.states.len();
    let (dag, c) = constant_part(s);
    let constant: Option<Vec<f64>> = c.iter().map(|&id| dag.as_const(id)).collect();
    let (item, body_tokens) = match constant {
        Some(values) => {
            let values = values.into_iter().map(lit);
            (
                quote! {
                    /// The constant part of the derivative (the loads).
                    pub const C0: [Scalar; N] = [#(#values),*];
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
    (dag, item, body_tokens)
}

/// `dx[i] += B_ik u[k]` for each nonzero of the input matrix `B`.
pub(super) fn input_terms(dag: &crate::equations::dag::Dag, s: &SceneEquations) -> TokenStream {
    let terms = s.input_jacobian.iter().map(|e| {
        let (i, k, id) = (e.row, e.col, e.value);
        let (i, k) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(k));
        let v = lit(dag.as_const(id).unwrap_or(0.0));
        quote!(dx[#i] += #v * u[#k];)
    });
    quote!(#(#terms)*)
}

impl Tables {
    pub fn new(s: &SceneEquations, dx_targets: &[TokenStream]) -> Tables {
        let (mut dag, c_item, c_body) = constant_term(s, dx_targets);
        let rows = matrix_rows(&dag, s);
        let plan = stencil::plan(&rows, MIN_RUN);
        let (run_items, runs): (Vec<TokenStream>, Vec<TokenStream>) = stencil::side_by_side(&plan)
            .iter()
            .enumerate()
            .map(|(j, g)| {
                let group: Vec<&stencil::Run> = g.iter().map(|&r| &plan.runs[r]).collect();
                run_loop(j, &group)
            })
            .unzip();
        let (rest_items, rest_body) = rest_rows(&rows, &plan.rest);
        let b_terms = input_terms(&dag, s);
        let derivative = quote! {
            #c_body
            #(#runs)*
            #rest_body
            #b_terms
        };
        let mut items = quote! {
            /// `a[i]`, or 0 past the end (never, by construction): an index without a panic
            /// path.
            #[inline(always)]
            fn at<const L: usize>(a: &[Scalar; L], i: usize) -> Scalar {
                match a.get(i) {
                    ::core::option::Option::Some(&v) => v,
                    ::core::option::Option::None => 0.0,
                }
            }
            #c_item
            #(#run_items)*
            #rest_items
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
                pub const H_VALUES: [Scalar; #nh] = [#(#values),*];
                pub const H_ROW_END: [usize; N] = [#(#ends),*];
                pub const G0: [Scalar; N] = [#(#linear),*];
                pub const E0: Scalar = #constant;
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn mesh_scene(mesh: &str) -> SceneEquations {
        let path = format!(
            "{}/../models/scaling/fingertip_{mesh}.bg",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).expect("scaling model");
        let compiled = crate::compile_text(&text).expect("scaling model compiles");
        compiled.scenes.into_iter().next().expect("one scene")
    }

    /// What the emitted loops compute: `c + A x`, run by run, then the left-over rows, each
    /// row summed in column order from `c`.
    fn plan_product(
        plan: &stencil::Plan,
        rows: &[Vec<(usize, f64)>],
        c: &[f64],
        x: &[f64],
    ) -> Vec<f64> {
        let mut dx = c.to_vec();
        for run in &plan.runs {
            for r in 0..run.len {
                let i = run.first + r * run.stride;
                let mut d = dx[i];
                for (&col, &v) in run.cols.iter().zip(&run.values[r]) {
                    d += v * x[col + r * run.stride];
                }
                dx[i] = d;
            }
        }
        for &i in &plan.rest {
            for &(col, v) in &rows[i] {
                dx[i] += v * x[col];
            }
        }
        dx
    }

    fn csr_product(rows: &[Vec<(usize, f64)>], c: &[f64], x: &[f64]) -> Vec<f64> {
        rows.iter()
            .zip(c)
            .map(|(row, &ci)| row.iter().fold(ci, |acc, &(col, v)| acc + v * x[col]))
            .collect()
    }

    #[test]
    fn stencil_runs_cover_the_regular_mesh() {
        for mesh in ["12x4", "24x8"] {
            let s = mesh_scene(mesh);
            let (dag, _) = constant_part(&s);
            let rows = matrix_rows(&dag, &s);
            let plan = stencil::plan(&rows, MIN_RUN);
            let nonempty = rows.iter().filter(|r| !r.is_empty()).count();
            let in_runs: usize = plan.runs.iter().map(|r| r.len).sum();
            let (nnz_runs, nnz_rest) = plan.nonzeros(&rows);
            let mut lengths: Vec<usize> = plan.runs.iter().map(|r| r.len).collect();
            lengths.sort_unstable();
            println!(
                "{mesh}: {} rows, {in_runs} in {} runs, {} left over; nonzeros {nnz_runs} in \
                 runs, {nnz_rest} left over; run lengths {lengths:?}",
                nonempty,
                plan.runs.len(),
                plan.rest.len()
            );
            assert_eq!(in_runs + plan.rest.len(), nonempty);
            assert_eq!(nnz_runs + nnz_rest, s.jacobian.len());
            // Every row is covered exactly once.
            let mut seen = vec![false; rows.len()];
            for i in plan
                .runs
                .iter()
                .flat_map(|r| r.rows())
                .chain(plan.rest.iter().copied())
            {
                assert!(!std::mem::replace(&mut seen[i], true), "row {i} twice");
            }
            // Interior nodes of each mesh row and the masses' rows: most of the matrix.
            assert!(
                nnz_runs as f64 >= 0.85 * s.jacobian.len() as f64,
                "{mesh}: only {nnz_runs} of {} nonzeros in runs",
                s.jacobian.len()
            );
        }
    }

    #[test]
    fn stencil_runs_compute_the_csr_product() {
        let s = mesh_scene("12x4");
        let (dag, _) = constant_part(&s);
        let rows = matrix_rows(&dag, &s);
        let plan = stencil::plan(&rows, MIN_RUN);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = rows.len();
        let x: Vec<f64> = (0..n).map(|_| rng.random_range(-1e-3..1e-3)).collect();
        let c: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let a = plan_product(&plan, &rows, &c, &x);
        let b = csr_product(&rows, &c, &x);
        assert!(a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}
