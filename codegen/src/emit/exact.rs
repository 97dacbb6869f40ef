//! The zero-order-hold step map of a linear, autonomous scene with a declared output step,
//! computed at compile time: `x(t + h) = Phi x(t) + Gamma_u u + gamma`, from the exponential of
//! the augmented matrix `[[A, B, c], [0, 0, 0]] h` (the blocks of its first `n` rows). The
//! embedded simulator then steps exactly with one matrix-vector product and no exponential.
//!
//! The exponential is the run-time `exact`'s (bgdsl/src/integrate/exact.rs, which says why):
//! scaling and squaring with the [13/13] Padé approximant, squared as `X = e^{M} - I` so that
//! stiff dissipation keeps its slow rates, and checked a posteriori against `A G = X C` (`G`
//! the `Gamma` columns, `C = [B, c]`) and the static fixed point. A map that fails the check
//! is not emitted; the run-time `exact` then recomputes it and refuses with the reason.

use super::modal::{ModalChoice, modal_items, modal_of};
use super::{DENSE_LIMIT, Shared, lit, tables};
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
        ModalChoice::Chosen(m) => format!("{columns}; {}", m.stats()),
        ModalChoice::Rejected(why) => format!("{columns}; no modal form: {why}"),
    })
}

/// The items (constants, `exact_step`, the modal form) and the `GeneratedScene::exact_map`
/// body, when they apply. The step map is emitted once, column-major (`PHI_COLS`,
/// `GAMMA_U_COLS`): the layout `exact_step` streams and `bgdsl`'s `exact` steps with.
pub fn items(s: &SceneEquations, shared: &mut Shared) -> Option<(TokenStream, TokenStream)> {
    let (aug, e) = step_map(s)?;
    let (n, nu) = (s.states.len(), s.inputs.len());
    let h = s.sample?;
    let gamma = (0..n).map(|i| lit(e[(i, n + nu)]));
    let step = lit(h);
    let step_fn = column_step(s, shared, &e, n, nu);
    let modal_fn = match modal_of(&aug, &e, n, nu) {
        ModalChoice::Chosen(m) => modal_items(s, shared, &m, &e.view((0, n), (n, nu)).into_owned()),
        ModalChoice::Rejected(_) => TokenStream::new(),
    };
    let items = quote! {
        /// The output step the exact step map is for (the scene's `sample`).
        pub const EXACT_STEP: Scalar = #step;
        /// `gamma = (integral_0^h e^{A s} ds) c`: the constant loads over one step.
        pub const GAMMA: [Scalar; N] = [#(#gamma),*];

        #step_fn
        #modal_fn
    };
    let map = quote! {
        fn exact_map() -> ::core::option::Option<::bgdsl::ExactMap<'static, Scalar>> {
            ::core::option::Option::Some(::bgdsl::ExactMap {
                h: EXACT_STEP,
                phi_cols: PHI_COLS.as_flattened(),
                gamma: &GAMMA,
                gamma_u_cols: GAMMA_U_COLS.as_flattened(),
            })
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
    for e in &s.jacobian {
        let (i, j, id) = (e.row, e.col, e.value);
        aug[(i, j)] = s.dag.as_const(id)? * h;
    }
    for e in &s.input_jacobian {
        let (i, k, id) = (e.row, e.col, e.value);
        aug[(i, n + k)] = s.dag.as_const(id)? * h;
    }
    for (i, &id) in c.iter().enumerate() {
        aug[(i, n + nu)] = dag.as_const(id)? * h;
    }
    let mut e = expm1(&aug)?;
    if residual(n, &aug, &e) > RESIDUAL_BOUND {
        return None;
    }
    // `expm1` gives `X = e^{aug} - I` (squared without losing slow rates); the step map's
    // blocks are those of `I + X`.
    for i in 0..m {
        e[(i, i)] += 1.0;
    }
    Some((aug, e))
}

/// `exact_step` in the column (axpy) form: `PHI_COLS` holds `Phi` column-major, and the step
/// accumulates `x_j Phi[:, j]` column by column into a copy of `gamma`. Every row still sums
/// `gamma_i + Phi_i0 x_0 + Phi_i1 x_1 + ...` in the same order as a row-by-row dot product, so
/// the result is bitwise the row form's; but the inner loop is a fixed-length axpy with
/// independent lanes, which LLVM vectorizes, where the row form is one dependent chain of
/// `n` additions per row (latency-bound, since floating-point addition is not reassociated).
fn column_step(
    s: &SceneEquations,
    shared: &mut Shared,
    e: &DMatrix<f64>,
    n: usize,
    nu: usize,
) -> TokenStream {
    let cols = (0..n).map(|j| {
        let c = (0..n).map(|i| lit(e[(i, j)]));
        quote!([#(#c),*])
    });
    let ucols = (0..nu).map(|k| {
        let c = (0..n).map(|i| lit(e[(i, n + k)]));
        quote!([#(#c),*])
    });
    let phi = shared.constant(
        s,
        "PHI_COLS",
        quote!([[Scalar; N]; N]),
        quote!([#(#cols),*]),
        &[
            "`Phi = e^{A h}` for `h = EXACT_STEP`, column-major: `PHI_COLS[j][i] = Phi[i][j]`",
            "(the layout `exact_step` streams).",
        ],
    );
    let gamma_u = shared.constant(
        s,
        "GAMMA_U_COLS",
        quote!([[Scalar; N]; NU]),
        quote!([#(#ucols),*]),
        &[
            "`Gamma_u = (integral_0^h e^{A s} ds) B`, column-major:",
            "`GAMMA_U_COLS[k][i] = Gamma_u[i][k]`.",
        ],
    );
    quote! {
        #phi
        #gamma_u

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

/// As `bgdsl::integrate::RESIDUAL_BOUND` (the compiler cannot depend on bgdsl).
const RESIDUAL_BOUND: f64 = 1e-10;

/// Coefficients of the [13/13] Padé approximant of `e^x` (Higham 2005, `b_0 ... b_13`).
const PADE13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];
/// Largest 1-norm for which the [13/13] approximant is accurate to double precision.
const THETA13: f64 = 5.371_920_351_148_152;

/// `e^a - I` by scaling and squaring, squared on `X = e^{a / 2^k} - I`; `None` when it is not
/// finite or the Padé denominator is singular.
fn expm1(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let m = a.nrows();
    let norm = (0..m)
        .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0_f64, f64::max);
    if !norm.is_finite() {
        return None;
    }
    let mut s = 0u32;
    let mut scale = 1.0;
    while norm * scale > THETA13 {
        scale *= 0.5;
        s += 1;
    }
    let a = a * scale;
    let b = &PADE13;
    let id = DMatrix::<f64>::identity(m, m);
    let a2 = &a * &a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_in = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9])
        + &a6 * b[7]
        + &a4 * b[5]
        + &a2 * b[3]
        + &id * b[1];
    let u = &a * u_in;
    let v = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8])
        + &a6 * b[6]
        + &a4 * b[4]
        + &a2 * b[2]
        + &id * b[0];
    let mut x = (&v - &u).lu().solve(&(&u * 2.0))?;
    for _ in 0..s {
        x = &x * 2.0 + &x * &x;
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The worst relative residual, row by row, of `A G = X C` (`A`, `C = [B, c]` the first `n`
/// rows of `aug`, `X` and `G` those of `x`) and, when `A` is invertible, of `X x* + gamma = 0`
/// for `x* = -A^{-1} c`: in the rows of the balanced `A`, each relative to the magnitudes of
/// its row's terms or to `ROW_FLOOR` times the largest row's, as the run-time check does.
fn residual(n: usize, aug: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    let m = aug.nrows();
    let d = balance(n, aug);
    let mut worst = 0.0_f64;
    let mut note = |r: &[f64], s: &[f64]| {
        let floor = ROW_FLOOR * s.iter().fold(0.0_f64, |m, &v| m.max(v));
        for (&r, &s) in r.iter().zip(s) {
            let scale = s.max(floor);
            let e = if scale > 0.0 {
                r.abs() / scale
            } else {
                r.abs()
            };
            if e > worst || e.is_nan() {
                worst = e;
            }
        }
    };
    for col in n..m {
        let (mut r, mut s) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            for j in 0..n {
                let (p, q) = (aug[(i, j)] * x[(j, col)], x[(i, j)] * aug[(j, col)]);
                r[i] += p - q;
                s[i] += p.abs() + q.abs();
            }
            r[i] /= d[i];
            s[i] /= d[i];
        }
        note(&r, &s);
    }
    let a = aug.view((0, 0), (n, n)).into_owned();
    let c = -aug.view((0, m - 1), (n, 1)).into_owned();
    if let Some(xs) = a.lu().solve(&c).filter(|v| v.iter().all(|v| v.is_finite())) {
        let (mut r, mut s) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let g = x[(i, m - 1)];
            (r[i], s[i]) = (g, g.abs());
            for j in 0..n {
                let p = x[(i, j)] * xs[j];
                r[i] += p;
                s[i] += p.abs();
            }
            r[i] /= d[i];
            s[i] /= d[i];
        }
        note(&r, &s);
    }
    worst
}

/// As the run-time check's.
const ROW_FLOOR: f64 = 1e-3;

/// Powers of two `d` that balance the leading `n x n` block of `a` (Parlett and Reinsch, as
/// the run-time `balance`).
fn balance(n: usize, a: &DMatrix<f64>) -> Vec<f64> {
    let mut d = vec![1.0; n];
    for _ in 0..64 {
        let mut changed = false;
        for i in 0..n {
            let (mut col, mut row) = (0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                col += a[(j, i)].abs() * d[i] / d[j];
                row += a[(i, j)].abs() * d[j] / d[i];
            }
            if col <= 0.0 || row <= 0.0 || !(col + row).is_finite() {
                continue;
            }
            let (mut f, s, mut c, mut r) = (1.0, col + row, col, row);
            while c < r / 2.0 {
                (c, r, f) = (c * 2.0, r / 2.0, f * 2.0);
            }
            while c >= r * 2.0 {
                (c, r, f) = (c / 2.0, r * 2.0, f / 2.0);
            }
            if c + r < 0.95 * s {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    d
}
