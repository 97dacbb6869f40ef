//! The zero-order-hold step map of a linear, autonomous scene with a declared output step,
//! computed at compile time: `x(t + h) = Phi x(t) + Gamma_u u + gamma`, from the exponential of
//! the augmented matrix `[[A, B, c], [0, 0, 0]] h` (the blocks of its first `n` rows). The
//! embedded simulator then steps exactly with one matrix-vector product and no exponential.

use super::{DENSE_LIMIT, lit, tables};
use crate::equations::SceneEquations;
use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::quote;

/// The items (constants, `exact_step`) and the `System::exact_map` body, when they apply.
pub fn items(s: &SceneEquations) -> Option<(TokenStream, TokenStream)> {
    let h = s.sample?;
    let (n, nu) = (s.states.len(), s.inputs.len());
    if !(s.linear && s.autonomous) || n == 0 || n > DENSE_LIMIT {
        return None;
    }
    let (dag, c) = tables::constant_part(s);
    let m = n + nu + 1;
    let mut aug = DMatrix::<f64>::zeros(m, m);
    for &(i, j, id) in &s.jacobian {
        aug[(i, j)] = s.dag.as_const(id)? * h;
    }
    for &(i, k, id) in &s.input_jacobian {
        aug[(i, n + k)] = s.dag.as_const(id)? * h;
    }
    for (i, &id) in c.iter().enumerate() {
        aug[(i, n + nu)] = dag.as_const(id)? * h;
    }
    let e = aug.exp();
    if e.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let phi = (0..n).map(|i| {
        let r = (0..n).map(|j| lit(e[(i, j)]));
        quote!([#(#r),*])
    });
    let gamma_u = (0..n).map(|i| {
        let r = (0..nu).map(|k| lit(e[(i, n + k)]));
        quote!([#(#r),*])
    });
    let gamma = (0..n).map(|i| lit(e[(i, n + nu)]));
    let step = lit(h);
    let items = quote! {
        /// The output step the exact step map is for (the scene's `sample`).
        pub const EXACT_STEP: Scalar = #step;
        /// `Phi = e^{A h}` for `h = EXACT_STEP`.
        pub const PHI: [[Scalar; N]; N] = [#(#phi),*];
        /// `Gamma_u = (integral_0^h e^{A s} ds) B`.
        pub const GAMMA_U: [[Scalar; NU]; N] = [#(#gamma_u),*];
        /// `gamma = (integral_0^h e^{A s} ds) c`: the constant loads over one step.
        pub const GAMMA: [Scalar; N] = [#(#gamma),*];

        /// One exact step of `EXACT_STEP` with the inputs held: `x <- Phi x + Gamma_u u + gamma`.
        #[inline]
        pub fn exact_step(x: &mut [Scalar; N], u: &[Scalar; NU]) {
            let x0 = *x;
            for ((xi, (prow, grow)), g) in x.iter_mut().zip(PHI.iter().zip(GAMMA_U.iter())).zip(GAMMA.iter()) {
                let mut acc = *g;
                for (p, xj) in prow.iter().zip(x0.iter()) {
                    acc += *p * *xj;
                }
                for (gu, uk) in grow.iter().zip(u.iter()) {
                    acc += *gu * *uk;
                }
                *xi = acc;
            }
        }
    };
    let map = quote! {
        fn exact_map(&self) -> ::core::option::Option<::bgdsl::ExactMap<'_, Scalar>> {
            ::core::option::Option::Some(::bgdsl::ExactMap { h: EXACT_STEP, phi: PHI.as_flattened(), gamma: &GAMMA, gamma_u: GAMMA_U.as_flattened() })
        }
    };
    Some((items, map))
}
