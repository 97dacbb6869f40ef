//! The zero-order-hold step map of a linear, autonomous scene with a declared output step,
//! computed at compile time: `x(t + h) = Phi x(t) + Gamma_u u + gamma`, from the exponential of
//! the augmented matrix `[[A, B, c], [0, 0, 0]] h` (the blocks of its first `n` rows). The
//! embedded simulator then steps exactly with one matrix-vector product and no exponential.

use super::{DENSE_LIMIT, lit, tables};
use crate::equations::SceneEquations;
use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::quote;

/// The form `exact_step` takes for a scene, when the scene gets one (a linear, autonomous
/// scene with `sample`, at most [`DENSE_LIMIT`] states): a sentence for `generate --stats`.
pub fn form(s: &SceneEquations) -> Option<String> {
    let (n, nu) = (s.states.len(), s.inputs.len());
    let (aug, e) = step_map(s)?;
    let columns = format!(
        "exact_step in columns ({} multiply-adds per step, vectorized axpys over PHI_COLS)",
        n * (n + nu)
    );
    Some(match modal_of(&aug, &e, n, nu) {
        ModalChoice::Chosen(m) => format!(
            "{columns}; modal form too (modal_step: {n} multiply-adds per step, a state {n} more; \
             real eigenvalues, cond(V) = {:.1e} <= {MODAL_COND_LIMIT:.0e})",
            m.cond
        ),
        ModalChoice::Rejected(why) => format!("{columns}; no modal form: {why}"),
    })
}

/// The modal decomposition of the step map in `e` (the exponential of the augmented `aug`).
fn modal_of(aug: &DMatrix<f64>, e: &DMatrix<f64>, n: usize, nu: usize) -> ModalChoice {
    let ah = aug.view((0, 0), (n, n)).into_owned();
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gamma: Vec<f64> = (0..n).map(|i| e[(i, n + nu)]).collect();
    modal(&ah, &phi, &gamma)
}

/// The items (constants, `exact_step`) and the `System::exact_map` body, when they apply.
pub fn items(s: &SceneEquations) -> Option<(TokenStream, TokenStream)> {
    let (aug, e) = step_map(s)?;
    let (n, nu) = (s.states.len(), s.inputs.len());
    let h = s.sample?;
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
    let step_fn = column_step(&e, n, nu);
    let modal_fn = match modal_of(&aug, &e, n, nu) {
        ModalChoice::Chosen(m) => modal_items(&m, &e.view((0, n), (n, nu)).into_owned()),
        ModalChoice::Rejected(_) => TokenStream::new(),
    };
    let items = quote! {
        /// The output step the exact step map is for (the scene's `sample`).
        pub const EXACT_STEP: Scalar = #step;
        /// `Phi = e^{A h}` for `h = EXACT_STEP`.
        pub const PHI: [[Scalar; N]; N] = [#(#phi),*];
        /// `Gamma_u = (integral_0^h e^{A s} ds) B`.
        pub const GAMMA_U: [[Scalar; NU]; N] = [#(#gamma_u),*];
        /// `gamma = (integral_0^h e^{A s} ds) c`: the constant loads over one step.
        pub const GAMMA: [Scalar; N] = [#(#gamma),*];

        #step_fn
        #modal_fn
    };
    let map = quote! {
        fn exact_map(&self) -> ::core::option::Option<::bgdsl::ExactMap<'_, Scalar>> {
            ::core::option::Option::Some(::bgdsl::ExactMap { h: EXACT_STEP, phi: PHI.as_flattened(), gamma: &GAMMA, gamma_u: GAMMA_U.as_flattened() })
        }
    };
    Some((items, map))
}

/// The augmented matrix `[[A, B, c], [0, 0, 0]] h` of a scene that gets an exact step, and its
/// exponential (the step map's blocks in its first `n` rows).
fn step_map(s: &SceneEquations) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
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
    Some((aug, e))
}

/// `exact_step` in the column (axpy) form: `PHI_COLS` holds `Phi` column-major, and the step
/// accumulates `x_j Phi[:, j]` column by column into a copy of `gamma`. Every row still sums
/// `gamma_i + Phi_i0 x_0 + Phi_i1 x_1 + ...` in the same order as a row-by-row dot product, so
/// the result is bitwise the row form's; but the inner loop is a fixed-length axpy with
/// independent lanes, which LLVM vectorizes, where the row form is one dependent chain of
/// `n` additions per row (latency-bound, since floating-point addition is not reassociated).
/// `PHI` (row-major) stays for `System::exact_map`.
fn column_step(e: &DMatrix<f64>, n: usize, nu: usize) -> TokenStream {
    let cols = (0..n).map(|j| {
        let c = (0..n).map(|i| lit(e[(i, j)]));
        quote!([#(#c),*])
    });
    let ucols = (0..nu).map(|k| {
        let c = (0..n).map(|i| lit(e[(i, n + k)]));
        quote!([#(#c),*])
    });
    quote! {
        /// `Phi` column-major: `PHI_COLS[j][i] = PHI[i][j]` (the layout `exact_step` streams).
        pub const PHI_COLS: [[Scalar; N]; N] = [#(#cols),*];
        /// `Gamma_u` column-major: `GAMMA_U_COLS[k][i] = GAMMA_U[i][k]`.
        pub const GAMMA_U_COLS: [[Scalar; N]; NU] = [#(#ucols),*];

        /// One exact step of `EXACT_STEP` with the inputs held: `x <- Phi x + Gamma_u u + gamma`,
        /// as column axpys (vectorized; the same sums in the same order as a row-wise product).
        #[inline]
        pub fn exact_step(x: &mut [Scalar; N], u: &[Scalar; NU]) {
            let mut acc = GAMMA;
            for (col, xj) in PHI_COLS.iter().zip(x.iter()) {
                for (a, p) in acc.iter_mut().zip(col.iter()) {
                    *a += *p * *xj;
                }
            }
            for (col, uk) in GAMMA_U_COLS.iter().zip(u.iter()) {
                for (a, g) in acc.iter_mut().zip(col.iter()) {
                    *a += *g * *uk;
                }
            }
            *x = acc;
        }
    }
}

/// The modal form of a step map, when `A h` has real, simple eigenvalues and a well-conditioned
/// eigenvector basis: `Phi = V diag(d) V^{-1}`, `d = e^{lambda h}`, so in modal coordinates
/// `z = V^{-1} x` a step is `z <- d ⊙ z + g` with `g = V^{-1} gamma` (n multiply-adds), and any
/// state is one row of `V` times `z`.
struct Modal {
    d: Vec<f64>,
    g: Vec<f64>,
    v: DMatrix<f64>,
    w: DMatrix<f64>,
    /// `||V||_1 ||V^{-1}||_1`, the bound on how much the change of basis amplifies rounding.
    cond: f64,
}

/// Largest condition number of `V` for which the modal form is emitted: rounding in `z` and in
/// the reconstruction grows at most like `cond * eps` relative to the state's scale, and the
/// emitted forms are held to the twin at 1e-12.
const MODAL_COND_LIMIT: f64 = 1e3;

/// Why the modal form was or was not chosen, for `generate --stats`.
enum ModalChoice {
    Chosen(Modal),
    Rejected(String),
}

fn modal(ah: &DMatrix<f64>, phi: &DMatrix<f64>, gamma: &[f64]) -> ModalChoice {
    let n = ah.nrows();
    let Some(schur) = nalgebra::Schur::try_new(ah.clone(), f64::EPSILON, 10_000) else {
        return ModalChoice::Rejected("the Schur decomposition did not converge".into());
    };
    let (q, t) = schur.unpack();
    let scale = t.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..n.saturating_sub(1) {
        if t[(k + 1, k)].abs() > 1e-14 * scale {
            return ModalChoice::Rejected("complex eigenvalues (2 x 2 blocks not emitted)".into());
        }
    }
    // Eigenvectors of the triangular T by back substitution, then V = Q Y.
    let mut y = DMatrix::<f64>::zeros(n, n);
    for k in 0..n {
        y[(k, k)] = 1.0;
        for j in (0..k).rev() {
            let s: f64 = (j + 1..=k).map(|l| t[(j, l)] * y[(l, k)]).sum();
            let den = t[(j, j)] - t[(k, k)];
            if den.abs() <= 1e-10 * scale {
                return ModalChoice::Rejected("repeated eigenvalues".into());
            }
            y[(j, k)] = -s / den;
        }
    }
    let mut v = &q * y;
    for mut col in v.column_iter_mut() {
        let m = col.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        col /= m;
    }
    let Some(w) = v.clone().try_inverse() else {
        return ModalChoice::Rejected("singular eigenvector basis".into());
    };
    let cond = norm1(&v) * norm1(&w);
    if cond.is_nan() || cond > MODAL_COND_LIMIT {
        return ModalChoice::Rejected(format!(
            "eigenvector basis condition number {cond:.1e} > {MODAL_COND_LIMIT:.0e}"
        ));
    }
    let d: Vec<f64> = (0..n).map(|k| t[(k, k)].exp()).collect();
    // A-posteriori check: V diag(d) W reproduces Phi.
    let mut vd = v.clone();
    for (k, mut col) in vd.column_iter_mut().enumerate() {
        col *= d[k];
    }
    let err = norm1(&(&vd * &w - phi)) / norm1(phi);
    if err.is_nan() || err > 1e-13 * cond.max(1.0) {
        return ModalChoice::Rejected(format!("V diag(d) V^-1 misses Phi by {err:.1e}"));
    }
    let g = (&w * nalgebra::DVector::from_column_slice(gamma))
        .as_slice()
        .to_vec();
    ModalChoice::Chosen(Modal { d, g, v, w, cond })
}

fn norm1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The modal items, when [`modal`] chose the form: constants and four functions beside
/// `exact_step` (which stays the state-space form `System::exact_map` and the integrators use).
fn modal_items(m: &Modal, gamma_u: &DMatrix<f64>) -> TokenStream {
    let n = m.d.len();
    let d = m.d.iter().map(|&v| lit(v));
    let g = m.g.iter().map(|&v| lit(v));
    let wgu = &m.w * gamma_u;
    let gu_cols = (0..wgu.ncols()).map(|k| {
        let c = (0..n).map(|i| lit(wgu[(i, k)]));
        quote!([#(#c),*])
    });
    let v_rows = (0..n).map(|i| {
        let r = (0..n).map(|k| lit(m.v[(i, k)]));
        quote!([#(#r),*])
    });
    let w_cols = (0..n).map(|j| {
        let c = (0..n).map(|k| lit(m.w[(k, j)]));
        quote!([#(#c),*])
    });
    let doc = format!(
        " The modal form of the step map: `Phi = V diag(MODAL_D) V^-1` with real eigenvalues; \
         `||V||_1 ||V^-1||_1 = {:.3e}`.",
        m.cond
    );
    quote! {
        #[doc = #doc]
        pub const MODAL_D: [Scalar; N] = [#(#d),*];
        /// `V^-1 gamma`: the constant loads over one step in modal coordinates.
        pub const MODAL_G: [Scalar; N] = [#(#g),*];
        /// `V^-1 Gamma_u`, column-major.
        pub const MODAL_GU_COLS: [[Scalar; N]; NU] = [#(#gu_cols),*];
        /// The rows of `V`: state `i` is `MODAL_V[i] · z`.
        pub const MODAL_V: [[Scalar; N]; N] = [#(#v_rows),*];
        /// `V^-1`, column-major: `z = V^-1 x`.
        pub const MODAL_W_COLS: [[Scalar; N]; N] = [#(#w_cols),*];

        /// Modal coordinates of a state: `z = V^-1 x`.
        #[inline]
        pub fn to_modal(x: &[Scalar; N], z: &mut [Scalar; N]) {
            *z = [0.0; N];
            for (col, xj) in MODAL_W_COLS.iter().zip(x.iter()) {
                for (a, w) in z.iter_mut().zip(col.iter()) {
                    *a += *w * *xj;
                }
            }
        }

        /// One exact step of `EXACT_STEP` in modal coordinates: `z <- MODAL_D ⊙ z + MODAL_G`
        /// (+ `V^-1 Gamma_u u`), `N` multiply-adds.
        #[inline]
        pub fn modal_step(z: &mut [Scalar; N], u: &[Scalar; NU]) {
            for ((zi, d), g) in z.iter_mut().zip(MODAL_D.iter()).zip(MODAL_G.iter()) {
                *zi = *d * *zi + *g;
            }
            for (col, uk) in MODAL_GU_COLS.iter().zip(u.iter()) {
                for (a, g) in z.iter_mut().zip(col.iter()) {
                    *a += *g * *uk;
                }
            }
        }

        /// State `i` from modal coordinates, one row of `V` (`None` past the last state): an
        /// output that needs a few states pays for those rows only.
        #[inline]
        pub fn modal_state(i: usize, z: &[Scalar; N]) -> ::core::option::Option<Scalar> {
            let row = MODAL_V.get(i)?;
            let mut acc = 0.0;
            for (v, zk) in row.iter().zip(z.iter()) {
                acc += *v * *zk;
            }
            ::core::option::Option::Some(acc)
        }

        /// Every state from modal coordinates: `x = V z`.
        #[inline]
        pub fn from_modal(z: &[Scalar; N], x: &mut [Scalar; N]) {
            for (xi, row) in x.iter_mut().zip(MODAL_V.iter()) {
                let mut acc = 0.0;
                for (v, zk) in row.iter().zip(z.iter()) {
                    acc += *v * *zk;
                }
                *xi = acc;
            }
        }
    }
}
