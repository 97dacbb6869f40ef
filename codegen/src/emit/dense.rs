//! Dense form for small linear scenes: `dx = c(t) + A x + B u` with `A` stored column-major
//! (`A_COLS`, `N x N`) and the product written as one axpy per column, a fixed-length loop with
//! independent lanes that the optimizer vectorizes. Each row is summed in column order from `c`
//! like the table form's and the CSR product's (the zeros add exact zeros), so the result is the
//! same to the bit. Only up to [`super::DENSE_LIMIT`] states: the table holds `N^2` values.

use super::{lit, tables};
use crate::equations::SceneEquations;
use proc_macro2::TokenStream;
use quote::quote;

pub struct Dense {
    pub items: TokenStream,
    pub derivative: TokenStream,
}

impl Dense {
    pub fn new(s: &SceneEquations, dx_targets: &[TokenStream]) -> Dense {
        let n = s.states.len();
        let (dag, c_item, c_body) = tables::constant_term(s, dx_targets);
        let mut cols = vec![vec![0.0; n]; n];
        for (i, row) in tables::matrix_rows(&dag, s).into_iter().enumerate() {
            for (j, v) in row {
                cols[j][i] = v;
            }
        }
        let cols = cols.iter().map(|c| {
            let c = c.iter().map(|&v| lit(v));
            quote!([#(#c),*])
        });
        let b_terms = tables::input_terms(&dag, s);
        let items = quote! {
            /// The state matrix `A`, column-major (`A_COLS[j][i]` is `A[i][j]`), zeros included:
            /// the dense form's derivative is one axpy per column.
            pub const A_COLS: [[Scalar; N]; N] = [#(#cols),*];
            #c_item
        };
        let derivative = quote! {
            #c_body
            for (col, &xj) in A_COLS.iter().zip(x.iter()) {
                for (d, &a) in dx.iter_mut().zip(col.iter()) {
                    *d += a * xj;
                }
            }
            #b_terms
        };
        Dense { items, derivative }
    }
}
