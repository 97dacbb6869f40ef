//! `exact`: the zero-order-hold discretization of a linear, autonomous system.
//!
//! For `dx/dt = A x + c` with constant `A` and `c` (constant inputs folded into `c`), the
//! solution over a step `h` is exactly
//!
//! ```text
//! x(t + h) = Phi x(t) + Gamma,   Phi = e^{A h},   Gamma = (integral_0^h e^{A s} ds) c.
//! ```
//!
//! Both come out of one matrix exponential of the augmented `(n+1) x (n+1)` matrix
//! `[[A h, c h], [0, 0]]`, whose exponential is `[[Phi, Gamma], [0, 1]]` (Van Loan, 1978), so
//! no inverse of `A` is needed and a singular `A` (free rigid-body modes) is fine. The
//! exponential uses scaling and squaring with the degree-13 Padé approximant (Higham, "The
//! scaling and squaring method for the matrix exponential revisited", 2005), accurate to
//! working precision. Stepping is then one matrix-vector product per output interval.

use super::driver::{Carve, Ctx, FixedStep};
use super::{Error, Method, linalg};
use crate::System;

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

/// `f64` workspace that [`discretize`] needs for `n` states.
///
/// # Example
///
/// ```
/// assert_eq!(bgdsl::integrate::discretize_workspace_len(1), 6 * 4 + 2);
/// ```
pub const fn discretize_workspace_len(n: usize) -> usize {
    let m = n + 1;
    6 * m * m + m
}

/// Index workspace that [`discretize`] needs for `n` states.
pub const fn discretize_index_workspace_len(n: usize) -> usize {
    n + 1
}

/// The exact discretization of `dx/dt = A x + c` over a step `h`: writes `phi = e^{A h}` and
/// `gamma = (integral_0^h e^{A s} ds) c`, so that `x(t + h) = phi x(t) + gamma`.
///
/// `a` is `n x n` row-major, `c` has `n` entries; `work` and `iwork` need
/// [`discretize_workspace_len`] and [`discretize_index_workspace_len`] entries. Use it to
/// precompute a step map (a generator can emit `phi` and `gamma` as constants).
///
/// # Example
///
/// ```
/// use bgdsl::integrate::{discretize, discretize_index_workspace_len, discretize_workspace_len};
///
/// // dx/dt = -2 x + 4: x(h) = e^{-2h} x(0) + 2 (1 - e^{-2h}).
/// let (mut phi, mut gamma) = ([0.0], [0.0]);
/// let mut work = [0.0; discretize_workspace_len(1)];
/// let mut iwork = [0; discretize_index_workspace_len(1)];
/// discretize(1, &[-2.0], &[4.0], 0.5, &mut phi, &mut gamma, &mut work, &mut iwork).unwrap();
/// let e = (-1.0f64).exp();
/// assert!((phi[0] - e).abs() < 1e-15);
/// assert!((gamma[0] - 2.0 * (1.0 - e)).abs() < 1e-15);
/// ```
pub fn discretize(
    n: usize,
    a: &[f64],
    c: &[f64],
    h: f64,
    phi: &mut [f64],
    gamma: &mut [f64],
    work: &mut [f64],
    iwork: &mut [usize],
) -> Result<(), Error> {
    assert!(
        a.len() == n * n && c.len() == n,
        "discretize: A must be n x n and c of length n"
    );
    assert!(
        phi.len() == n * n && gamma.len() == n,
        "discretize: phi must be n x n, gamma n"
    );
    let m = n + 1;
    check_len(work.len(), discretize_workspace_len(n), iwork.len(), m)?;
    if !h.is_finite() {
        return Err(Error::InvalidArgument {
            reason: "step size must be finite",
        });
    }
    let mut carve = Carve::new(work);
    let aug = carve.take(m * m);
    aug.fill(0.0);
    for i in 0..n {
        for j in 0..n {
            aug[i * m + j] = a[i * n + j] * h;
        }
        aug[i * m + n] = c[i] * h;
    }
    let e = carve.take(m * m);
    expm(m, aug, e, &mut carve, &mut iwork[..m])?;
    for i in 0..n {
        phi[i * n..(i + 1) * n].copy_from_slice(&e[i * m..i * m + n]);
        gamma[i] = e[i * m + n];
    }
    Ok(())
}

fn check_len(got: usize, needed: usize, igot: usize, ineeded: usize) -> Result<(), Error> {
    if got < needed {
        return Err(Error::WorkspaceTooSmall { needed, got });
    }
    if igot < ineeded {
        return Err(Error::IndexWorkspaceTooSmall {
            needed: ineeded,
            got: igot,
        });
    }
    Ok(())
}

/// `e = exp(a)` for an `m x m` matrix; `a` is destroyed. Needs `4 m^2 + m` more from `carve`.
fn expm(
    m: usize,
    a: &mut [f64],
    e: &mut [f64],
    carve: &mut Carve<'_, f64>,
    piv: &mut [usize],
) -> Result<(), Error> {
    let norm = linalg::norm1(m, a);
    if !norm.is_finite() {
        return Err(Error::NonFinite { t: 0.0 });
    }
    // Scale by 2^-s so that the norm is within the approximant's range; powers of two keep
    // the scaling exact.
    let mut s = 0u32;
    let mut scale = 1.0;
    while norm * scale > THETA13 {
        scale *= 0.5;
        s += 1;
    }
    for v in a.iter_mut() {
        *v *= scale;
    }
    let b = &PADE13;
    let a2 = carve.take(m * m);
    let a4 = carve.take(m * m);
    let a6 = carve.take(m * m);
    let w = carve.take(m * m);
    let col = carve.take(m);
    linalg::matmul(m, a, a, a2);
    linalg::matmul(m, a2, a2, a4);
    linalg::matmul(m, a4, a2, a6);
    // U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I], into `e`.
    combine(m, [b[13], b[11], b[9]], 0.0, a6, a4, a2, w);
    linalg::matmul(m, a6, w, e);
    add_combination(m, [b[7], b[5], b[3]], b[1], a6, a4, a2, e);
    linalg::matmul(m, a, e, w);
    let u = w;
    // V = A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I, into `e` (`a` is free).
    combine(m, [b[12], b[10], b[8]], 0.0, a6, a4, a2, a);
    linalg::matmul(m, a6, a, e);
    add_combination(m, [b[6], b[4], b[2]], b[0], a6, a4, a2, e);
    let v = e;
    // Solve (V - U) R = (V + U): denominator into `a`, numerator into `a6`.
    for i in 0..m * m {
        a[i] = v[i] - u[i];
        a6[i] = v[i] + u[i];
    }
    if !linalg::lu_factor(m, a, piv) {
        return Err(Error::SingularMatrix { t: 0.0 });
    }
    for j in 0..m {
        for i in 0..m {
            col[i] = a6[i * m + j];
        }
        linalg::lu_solve(m, a, piv, col);
        for i in 0..m {
            v[i * m + j] = col[i];
        }
    }
    // Undo the scaling: e^A = (e^{A / 2^s})^{2^s}.
    for _ in 0..s {
        linalg::matmul(m, v, v, a2);
        v.copy_from_slice(a2);
    }
    Ok(())
}

/// `out = c0 X6 + c1 X4 + c2 X2 + d I`.
fn combine(m: usize, c: [f64; 3], d: f64, x6: &[f64], x4: &[f64], x2: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    add_combination(m, c, d, x6, x4, x2, out);
}

/// `out += c0 X6 + c1 X4 + c2 X2 + d I`.
fn add_combination(
    m: usize,
    c: [f64; 3],
    d: f64,
    x6: &[f64],
    x4: &[f64],
    x2: &[f64],
    out: &mut [f64],
) {
    for i in 0..m * m {
        out[i] += c[0] * x6[i] + c[1] * x4[i] + c[2] * x2[i];
    }
    for i in 0..m {
        out[i * m + i] += d;
    }
}

/// Checks that `exact` applies: a linear, autonomous system.
pub(crate) fn check<S: System + ?Sized>(sys: &S) -> Result<(), Error> {
    let reason = if !sys.is_linear() {
        "the system is not linear"
    } else if !sys.is_autonomous() {
        "the system is not autonomous"
    } else {
        return Ok(());
    };
    Err(Error::NotApplicable {
        method: Method::Exact,
        reason,
    })
}

/// `f64` workspace of [`discretize_system`].
pub(crate) const fn system_workspace_len(n: usize, nnz: usize) -> usize {
    nnz + n * n + n + discretize_workspace_len(n)
}

/// The exact discretization of a linear, autonomous [`System`] with constant inputs `u` over a
/// step `h`: `A` is its Jacobian, `c = f(0, 0, u)`. Writes `phi` (`n x n`, row-major) and
/// `gamma` (`n`). `work` needs `Method::Exact.workspace_len(n, nnz)` entries and `iwork`
/// `Method::Exact.index_workspace_len(n)`.
///
/// # Example
///
/// ```
/// use bgdsl::integrate::{discretize_system, Method};
/// # use bgdsl::{StateKind, System};
/// # struct Decay;
/// # impl System for Decay {
/// #     fn n_states(&self) -> usize { 1 }
/// #     fn n_inputs(&self) -> usize { 0 }
/// #     fn n_outputs(&self) -> usize { 0 }
/// #     fn state_name(&self, _i: usize) -> &str { "x" }
/// #     fn state_kind(&self, _i: usize) -> StateKind { StateKind::Displacement }
/// #     fn output_name(&self, _i: usize) -> &str { "" }
/// #     fn initial_state(&self, x0: &mut [f64]) { x0[0] = 1.0; }
/// #     fn derivative(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) { dx[0] = 1.0 - x[0]; }
/// #     fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
/// #     fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 { 0.0 }
/// #     fn jacobian_rows(&self) -> &[usize] { &[0] }
/// #     fn jacobian_cols(&self) -> &[usize] { &[0] }
/// #     fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], v: &mut [f64]) { v[0] = -1.0; }
/// #     fn is_linear(&self) -> bool { true }
/// #     fn is_autonomous(&self) -> bool { true }
/// # }
/// // Decay: dx/dt = 1 - x.
/// let (mut phi, mut gamma) = ([0.0], [0.0]);
/// let mut work = [0.0; 64];
/// let mut iwork = [0; 8];
/// assert!(Method::Exact.workspace_len(1, 1) <= 64);
/// discretize_system(&Decay, &[], 1.0, &mut phi, &mut gamma, &mut work, &mut iwork).unwrap();
/// assert!((phi[0] - (-1.0f64).exp()).abs() < 1e-15);
/// assert!((gamma[0] - (1.0 - (-1.0f64).exp())).abs() < 1e-15);
/// ```
pub fn discretize_system<S: System + ?Sized>(
    sys: &S,
    u: &[f64],
    h: f64,
    phi: &mut [f64],
    gamma: &mut [f64],
    work: &mut [f64],
    iwork: &mut [usize],
) -> Result<(), Error> {
    let mut cx = Ctx::new(sys, u, &super::Options::default());
    discretize_counted(&mut cx, h, phi, gamma, work, iwork)
}

fn discretize_counted<S: System + ?Sized>(
    cx: &mut Ctx<'_, S>,
    h: f64,
    phi: &mut [f64],
    gamma: &mut [f64],
    work: &mut [f64],
    iwork: &mut [usize],
) -> Result<(), Error> {
    let sys = cx.sys;
    check(sys)?;
    let n = sys.n_states();
    let nnz = sys.jacobian_nnz();
    check_len(
        work.len(),
        system_workspace_len(n, nnz),
        iwork.len(),
        discretize_index_workspace_len(n),
    )?;
    let mut carve = Carve::new(work);
    let vals = carve.take(nnz);
    let a = carve.take(n * n);
    let c = carve.take(n);
    // f is affine, so the Jacobian anywhere is A and f at the origin is c.
    gamma.fill(0.0);
    cx.jacobian(0.0, gamma, vals, a);
    cx.f(0.0, gamma, c);
    if !linalg::all_finite(a) || !linalg::all_finite(c) {
        return Err(Error::NonFinite { t: 0.0 });
    }
    cx.stats.lu_decomps += 1;
    let rest = carve.take(discretize_workspace_len(n));
    discretize(n, a, c, h, phi, gamma, rest, iwork)
}

/// The `exact` stepper: `x <- Phi x + Gamma`, with `Phi` and `Gamma` computed once for the
/// output step; `phi` is held column-major (transposed once after it is computed) for the
/// vectorized column form of the step.
pub(crate) struct Exact<'w> {
    phi: &'w mut [f64],
    gamma: &'w mut [f64],
    tmp: &'w mut [f64],
    h: f64,
}

impl<'w> Exact<'w> {
    pub const fn workspace_len(n: usize, nnz: usize) -> usize {
        n * n + 2 * n + system_workspace_len(n, nnz)
    }

    pub const fn index_workspace_len(n: usize) -> usize {
        discretize_index_workspace_len(n)
    }

    /// Computes the step map for step `h`.
    pub fn new<S: System + ?Sized>(
        cx: &mut Ctx<'_, S>,
        n: usize,
        h: f64,
        work: &mut Carve<'w, f64>,
        iwork: &mut [usize],
    ) -> Result<Self, Error> {
        let phi = work.take(n * n);
        let gamma = work.take(n);
        let tmp = work.take(n);
        let rest = work.take(system_workspace_len(n, cx.sys.jacobian_nnz()));
        // A step map the compiler computed for this very step saves the matrix exponential.
        let nu = cx.u.len();
        match cx.sys.exact_map() {
            Some(map)
                if (map.h - h).abs() <= 1e-12 * h
                    && map.phi.len() == n * n
                    && map.gamma.len() == n
                    && map.gamma_u.len() == n * nu =>
            {
                phi.copy_from_slice(map.phi);
                for i in 0..n {
                    let row = &map.gamma_u[i * nu..(i + 1) * nu];
                    gamma[i] = map.gamma[i] + row.iter().zip(cx.u).map(|(g, u)| g * u).sum::<f64>();
                }
            }
            _ => discretize_counted(cx, h, phi, gamma, rest, iwork)?,
        }
        transpose_in_place(n, phi);
        Ok(Exact { phi, gamma, tmp, h })
    }
}

impl<S: System + ?Sized> FixedStep<S> for Exact<'_> {
    fn step(&mut self, _cx: &mut Ctx<'_, S>, _t: f64, h: f64, x: &mut [f64]) -> Result<(), Error> {
        debug_assert!(
            h == self.h,
            "exact steps only at the step it was discretized for"
        );
        step_columns(self.phi, self.gamma, x, self.tmp);
        Ok(())
    }
}

/// Transposes an `n x n` row-major matrix in place: the stepper keeps `Phi` column-major.
fn transpose_in_place(n: usize, a: &mut [f64]) {
    for i in 0..n {
        for j in i + 1..n {
            a.swap(i * n + j, j * n + i);
        }
    }
}

/// `x <- Phi x + gamma` with `phi_cols` holding `Phi` column-major: `x_j Phi[:, j]` accumulated
/// column by column, an axpy whose lanes are independent, so it vectorizes (a row-wise dot
/// product is one dependent chain of additions per row, as floating-point addition is not
/// reassociated). Each row sums its terms in the same order as the row-wise product did, so
/// the result is bitwise the same.
fn step_columns(phi_cols: &[f64], gamma: &[f64], x: &mut [f64], tmp: &mut [f64]) {
    let n = x.len();
    tmp.fill(0.0);
    for (col, xj) in phi_cols.chunks_exact(n).zip(x.iter()) {
        for (t, p) in tmp.iter_mut().zip(col) {
            *t += p * xj;
        }
    }
    for ((xi, t), g) in x.iter_mut().zip(tmp.iter()).zip(gamma) {
        *xi = t + g;
    }
}
