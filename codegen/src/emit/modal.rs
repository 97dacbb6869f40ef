//! The modal form of a compile-time step map (codegen/src/emit/exact.rs): `Phi = V M V^-1`
//! from the Schur form of `A h`, `M` diagonal for real eigenvalues and with 2 x 2 rotation
//! blocks for complex pairs, emitted beside `exact_step` when the basis is well conditioned
//! (`to_modal`, `modal_step`, `modal_state`, `from_modal`).

use super::{Shared, lit};
use crate::equations::SceneEquations;
use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::quote;

/// The modal decomposition of the step map in `e` (the exponential of the augmented `aug`).
pub(super) fn modal_of(aug: &DMatrix<f64>, e: &DMatrix<f64>, n: usize, nu: usize) -> ModalChoice {
    let ah = aug.view((0, 0), (n, n)).into_owned();
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gamma: Vec<f64> = (0..n).map(|i| e[(i, n + nu)]).collect();
    modal(&ah, &phi, &gamma)
}

/// The modal form of a step map, when `A h` has simple eigenvalues and a well-conditioned
/// eigenvector basis: `Phi = V M V^{-1}`, so in modal coordinates `z = V^{-1} x` a step is
/// `z <- M z + g` with `g = V^{-1} gamma`, and any state is one row of `V` times `z`.
///
/// `M` is diagonal for real eigenvalues, `d = e^{lambda h}`. A complex pair `a ± i b` of `A h`
/// with eigenvector `v_r + i v_i` takes the real columns `v_r, v_i` of `V` and the 2 x 2 block
/// `e^a [[cos b, sin b], [-sin b, cos b]]` of `M` (an undamped mode is a rotation). The pairs
/// come first, at `2k, 2k + 1`: `d` holds `M`'s diagonal and `e` the off-diagonal entry of
/// each row of a pair (`M[2k][2k+1]`, then `M[2k+1][2k]`).
pub(super) struct Modal {
    d: Vec<f64>,
    e: Vec<f64>,
    pairs: usize,
    g: Vec<f64>,
    v: DMatrix<f64>,
    w: DMatrix<f64>,
    /// `||V||_1 ||V^{-1}||_1`, the bound on how much the change of basis amplifies rounding.
    cond: f64,
}

impl Modal {
    /// The form in words, for `generate --stats`.
    pub(super) fn stats(&self) -> String {
        let n = self.d.len();
        format!(
            "modal form too (modal_step: {} multiply-adds per step, a state {n} more; {}, \
             cond(V) = {:.1e} <= {MODAL_COND_LIMIT:.0e})",
            n + 2 * self.pairs,
            self.spectrum(),
            self.cond
        )
    }

    /// The eigenvalues in words, for `generate --stats` and the constants' docs.
    fn spectrum(&self) -> String {
        match self.pairs {
            0 => "real eigenvalues".into(),
            p if 2 * p == self.d.len() => format!("{p} complex pairs as 2 x 2 blocks"),
            p => format!(
                "{p} complex pairs as 2 x 2 blocks and {} real eigenvalues",
                self.d.len() - 2 * p
            ),
        }
    }
}

/// Largest condition number of `V` for which the modal form is emitted: rounding in `z` and in
/// the reconstruction grows at most like `cond * eps` relative to the state's scale, and the
/// emitted forms are held to the twin at 1e-12.
const MODAL_COND_LIMIT: f64 = 1e3;

/// Why the modal form was or was not chosen, for `generate --stats`.
pub(super) enum ModalChoice {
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
    let paired = (0..n.saturating_sub(1)).any(|k| t[(k + 1, k)].abs() > 1e-14 * scale);
    let basis = if paired {
        blocks(ah, &t, scale)
    } else {
        real_basis(&q, &t, scale)
    };
    let (mut v, d, e) = match basis {
        Ok(b) => b,
        Err(why) => return ModalChoice::Rejected(why),
    };
    let pairs = e.len() / 2;
    // Each column (each pair's two together, which keeps its block a rotation) scaled to a
    // largest entry of 1.
    let mut k = 0;
    while k < n {
        let w = if k < 2 * pairs { 2 } else { 1 };
        let m = v.columns(k, w).iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for j in k..k + w {
            let mut col = v.column_mut(j);
            col /= m;
        }
        k += w;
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
    // A-posteriori check: V M W reproduces Phi.
    let mut vm = v.clone();
    for (k, mut col) in vm.column_iter_mut().enumerate() {
        col *= d[k];
    }
    for k in 0..2 * pairs {
        // Column `k` of `V M` gains `e` times the partner's column of `V`.
        let (partner, ek) = (k ^ 1, e[k ^ 1]);
        let add = v.column(partner) * ek;
        vm.column_mut(k).axpy(1.0, &add, 1.0);
    }
    let err = norm1(&(&vm * &w - phi)) / norm1(phi);
    if err.is_nan() || err > 1e-13 * cond.max(1.0) {
        return ModalChoice::Rejected(format!("V M V^-1 misses Phi by {err:.1e}"));
    }
    let g = (&w * nalgebra::DVector::from_column_slice(gamma))
        .as_slice()
        .to_vec();
    ModalChoice::Chosen(Modal {
        d,
        e,
        pairs,
        g,
        v,
        w,
        cond,
    })
}

/// The eigenvector basis `V = Q Y` and `d = e^{lambda}` of a triangular Schur form `T` (real,
/// simple eigenvalues), `Y` by back substitution; no pairs.
type Basis = (DMatrix<f64>, Vec<f64>, Vec<f64>);

fn real_basis(q: &DMatrix<f64>, t: &DMatrix<f64>, scale: f64) -> Result<Basis, String> {
    let n = t.nrows();
    let mut y = DMatrix::<f64>::zeros(n, n);
    for k in 0..n {
        y[(k, k)] = 1.0;
        for j in (0..k).rev() {
            let s: f64 = (j + 1..=k).map(|l| t[(j, l)] * y[(l, k)]).sum();
            let den = t[(j, j)] - t[(k, k)];
            if den.abs() <= 1e-10 * scale {
                return Err("repeated eigenvalues".into());
            }
            y[(j, k)] = -s / den;
        }
    }
    let d = (0..n).map(|k| t[(k, k)].exp()).collect();
    Ok((q * y, d, Vec::new()))
}

/// The real basis of a quasi-triangular Schur form `T` with 2 x 2 blocks: each eigenvalue from
/// its block of `T`, its eigenvector by inverse iteration on `A h` (complex arithmetic, two
/// solves from a shift just off the eigenvalue), checked by its residual. The pairs' columns
/// `v_r, v_i` first, then the real eigenvalues'; `d` and `e` as [`Modal`] holds them.
fn blocks(ah: &DMatrix<f64>, t: &DMatrix<f64>, scale: f64) -> Result<Basis, String> {
    use nalgebra::Complex;
    let n = t.nrows();
    let (mut pairs, mut reals) = (Vec::new(), Vec::new());
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)].abs() > 1e-14 * scale {
            let (p, q, r, s) = (t[(k, k)], t[(k, k + 1)], t[(k + 1, k)], t[(k + 1, k + 1)]);
            let disc = 0.25 * (p - s) * (p - s) + q * r;
            if disc >= 0.0 {
                return Err("a 2 x 2 block of the Schur form with real eigenvalues".into());
            }
            pairs.push(Complex::new(0.5 * (p + s), (-disc).sqrt()));
            k += 2;
        } else {
            reals.push(Complex::new(t[(k, k)], 0.0));
            k += 1;
        }
    }
    let a = ah.map(|x| Complex::new(x, 0.0));
    // A start with no symmetry the mesh could share, real for a real eigenvalue (whose
    // eigenvector then stays real).
    let start = |imag: f64| {
        nalgebra::DVector::from_fn(n, |i, _| {
            Complex::new(1.0 + (0.618_034 * i as f64).fract(), imag * (i % 3) as f64)
        })
    };
    let eigvec = |lambda: Complex<f64>| -> Result<nalgebra::DVector<Complex<f64>>, String> {
        let shift = lambda + Complex::new(1e-10 * scale, 0.0);
        let mut m = a.clone();
        for i in 0..n {
            m[(i, i)] -= shift;
        }
        let lu = m.lu();
        let mut x = start(if lambda.im == 0.0 { 0.0 } else { 0.3 });
        for _ in 0..3 {
            x = lu
                .solve(&x)
                .ok_or("a singular shifted matrix in inverse iteration")?;
            let m = x.iter().fold(0.0f64, |m, z| m.max(z.norm()));
            x /= Complex::new(m, 0.0);
        }
        let res = (&a * &x - &x * lambda)
            .iter()
            .fold(0.0f64, |m, z| m.max(z.norm()));
        if res.is_nan() || res > 1e-9 * scale {
            return Err(format!("an eigenvector with residual {res:.1e}"));
        }
        Ok(x)
    };
    let mut v = DMatrix::<f64>::zeros(n, n);
    let (mut d, mut e) = (vec![0.0; n], vec![0.0; 2 * pairs.len()]);
    for (k, &lambda) in pairs.iter().enumerate() {
        let x = eigvec(lambda)?;
        for i in 0..n {
            v[(i, 2 * k)] = x[i].re;
            v[(i, 2 * k + 1)] = x[i].im;
        }
        let (ea, (sin, cos)) = (lambda.re.exp(), lambda.im.sin_cos());
        d[2 * k] = ea * cos;
        d[2 * k + 1] = ea * cos;
        e[2 * k] = ea * sin;
        e[2 * k + 1] = -ea * sin;
    }
    let np = 2 * pairs.len();
    for (k, &lambda) in reals.iter().enumerate() {
        let x = eigvec(lambda)?;
        for i in 0..n {
            v[(i, np + k)] = x[i].re;
        }
        d[np + k] = lambda.re.exp();
    }
    Ok((v, d, e))
}

fn norm1(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The modal items, when [`modal`] chose the form: constants and four functions beside
/// `exact_step` (which stays the state-space form `System::exact_map` and the integrators use).
pub(super) fn modal_items(
    s: &SceneEquations,
    shared: &mut Shared,
    m: &Modal,
    gamma_u: &DMatrix<f64>,
) -> TokenStream {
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
    let cond = format!("{}; `||V||_1 ||V^-1||_1 = {:.3e}`.", m.spectrum(), m.cond);
    let mut constant = |name: &str, ty: TokenStream, value: TokenStream, doc: &[&str]| {
        shared.constant(s, name, ty, value, doc)
    };
    let doc = [
        if m.pairs == 0 {
            "The modal form of the step map: `Phi = V diag(MODAL_D) V^-1` with"
        } else {
            "The modal form of the step map: `Phi = V M V^-1`, `MODAL_D` the diagonal of `M`, with"
        },
        &cond,
    ];
    let d = constant("MODAL_D", quote!([Scalar; N]), quote!([#(#d),*]), &doc);
    let v = constant(
        "MODAL_V",
        quote!([[Scalar; N]; N]),
        quote!([#(#v_rows),*]),
        &["The rows of `V`: state `i` is `MODAL_V[i] · z`."],
    );
    let w = constant(
        "MODAL_W_COLS",
        quote!([[Scalar; N]; N]),
        quote!([#(#w_cols),*]),
        &["`V^-1`, column-major: `z = V^-1 x`."],
    );
    let step = modal_step(m);
    quote! {
        #d
        /// `V^-1 gamma`: the constant loads over one step in modal coordinates.
        pub const MODAL_G: [Scalar; N] = [#(#g),*];
        /// `V^-1 Gamma_u`, column-major.
        pub const MODAL_GU_COLS: [[Scalar; N]; NU] = [#(#gu_cols),*];
        #v
        #w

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

        #step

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

/// `modal_step`, and for complex pairs the constants of their 2 x 2 blocks.
fn modal_step(m: &Modal) -> TokenStream {
    let inputs = quote! {
        for (col, uk) in MODAL_GU_COLS.iter().zip(u.iter()) {
            for (a, g) in z.iter_mut().zip(col.iter()) {
                *a += *g * *uk;
            }
        }
    };
    if m.pairs == 0 {
        return quote! {
            /// One exact step of `EXACT_STEP` in modal coordinates: `z <- MODAL_D ⊙ z + MODAL_G`
            /// (+ `V^-1 Gamma_u u`), `N` multiply-adds.
            #[inline]
            pub fn modal_step(z: &mut [Scalar; N], u: &[Scalar; NU]) {
                for ((zi, d), g) in z.iter_mut().zip(MODAL_D.iter()).zip(MODAL_G.iter()) {
                    *zi = *d * *zi + *g;
                }
                #inputs
            }
        };
    }
    let pairs = m.pairs;
    let e = m.e.iter().map(|&v| lit(v));
    quote! {
        /// The complex pairs of `A h`, as 2 x 2 blocks of `M` at `2k, 2k + 1` (the real modes
        /// follow).
        pub const MODAL_PAIRS: usize = #pairs;
        /// The off-diagonal entries of the pairs' blocks, row by row: `M[2k][2k+1]`, then
        /// `M[2k+1][2k]` (`e^a sin b` and `-e^a sin b` for the pair `a ± i b`).
        pub const MODAL_E: [Scalar; 2 * MODAL_PAIRS] = [#(#e),*];

        /// One exact step of `EXACT_STEP` in modal coordinates: `z <- M z + MODAL_G`
        /// (+ `V^-1 Gamma_u u`), each pair's block a damped rotation, `N + 2 MODAL_PAIRS`
        /// multiply-adds.
        #[inline]
        pub fn modal_step(z: &mut [Scalar; N], u: &[Scalar; NU]) {
            let (zp, zr) = z.split_at_mut(2 * MODAL_PAIRS);
            let (dp, dr) = MODAL_D.split_at(2 * MODAL_PAIRS);
            let (gp, gr) = MODAL_G.split_at(2 * MODAL_PAIRS);
            let blocks = zp.chunks_exact_mut(2).zip(dp.chunks_exact(2));
            for ((zk, d), (e, g)) in blocks.zip(MODAL_E.chunks_exact(2).zip(gp.chunks_exact(2))) {
                let (a, b) = (zk[0], zk[1]);
                zk[0] = d[0] * a + e[0] * b + g[0];
                zk[1] = e[1] * a + d[1] * b + g[1];
            }
            for ((zi, d), g) in zr.iter_mut().zip(dr.iter()).zip(gr.iter()) {
                *zi = *d * *zi + *g;
            }
            #inputs
        }
    }
}
