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
//! scaling and squaring method for the matrix exponential revisited", 2005), whose backward
//! error is below the unit roundoff at the scaled norm. Stepping is then one matrix-vector
//! product per output interval.
//!
//! Stiff dissipation is where the textbook form loses everything: with `R = 1e9` on the pad
//! the fast rates are `1e11 1/s` and the slow ones `4e-10 1/s`, so at the scaled matrix
//! `A h / 2^s` (norm about 5) the slow modes move the exponential by `1e-20`, below the
//! rounding of `1`: `e^{A h / 2^s}` rounds them away and `2^s` squarings can only return a
//! map whose slow modes never decay (or, rounded the other way, grow). So the squarings run
//! on `X = e^{A h / 2^k} - I` instead (`(I + X)^2 = I + (2 X + X^2)`), an `expm1` for
//! matrices, which keeps the small decay rates to relative precision, and the Padé step gives
//! `X` directly as `(V - U)^{-1} 2 U`. `Phi = I + X` is formed at the end.
//!
//! The result is then checked a posteriori, row by row, against two identities of the exact
//! map, with the residual relative to the magnitude of the row's terms:
//!
//! * `A Gamma = (Phi - I) c`: `Gamma` is consistent with `Phi` (the stiffness term is there);
//! * `(Phi - I) x* + Gamma = 0` with the static solution `x* = -A^{-1} c`, when `A` is
//!   invertible: the map keeps the equilibrium fixed, so a damped run reaches it.
//!
//! A residual above [`RESIDUAL_BOUND`] is [`Error::InaccurateStepMap`]: `exact` refuses
//! rather than step with a map it cannot vouch for.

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
/// The largest relative residual of the a-posteriori checks that `exact` accepts. The
/// fingertip with the case1 load (tests/models/fingertip_stiff.bg) gives 3e-16 to 4e-13 for
/// R = 1 ... 1e9 N s/m and h = 0.1 ... 1e9 s, 1e-13 undamped at h = 0.1 and 7e-12 undamped at
/// h = 1e9 (the residual grows with `w h`, as the phase's conditioning does); the textbook
/// squaring on `Phi`, which loses the stiffness term at `R = 1e9`, gives order 1.
pub const RESIDUAL_BOUND: f64 = 1e-10;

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
    let x = carve.take(m * m);
    let scratch = [
        carve.take(m * m),
        carve.take(m * m),
        carve.take(m * m),
        carve.take(m * m),
    ];
    let col = carve.take(m);
    let [s0, s1, s2, _] = expm1(m, aug, x, scratch, col, &mut iwork[..m])?;
    for i in 0..n {
        phi[i * n..(i + 1) * n].copy_from_slice(&x[i * m..i * m + n]);
        phi[i * n + i] += 1.0;
        gamma[i] = x[i * m + n];
    }
    let residual = residual(
        n,
        a,
        c,
        x,
        m,
        gamma,
        &mut aug[..n * n],
        &mut s0[..n],
        &mut s1[..n],
        &mut s2[..n],
        iwork,
    );
    if residual > RESIDUAL_BOUND || residual.is_nan() {
        return Err(Error::InaccurateStepMap {
            h,
            residual,
            bound: RESIDUAL_BOUND,
        });
    }
    Ok(())
}

/// The worst relative residual of the identities the exact map satisfies, with `X = Phi - I`
/// the first `n` columns of `x` (leading dimension `m`) and `gamma`: `A gamma = X c` and, when
/// `A` is invertible, `X x* + gamma = 0` for `x* = -A^{-1} c`. `lu` (`n^2`), `d`, `xs`, `sc`
/// (`n` each) are scratch.
///
/// The states have different units (metres, newton seconds), so the rows are first made
/// commensurate by balancing `A` (a diagonal similarity `D^{-1} A D` with equal off-diagonal
/// row and column sums, as LAPACK's `gebal`; [`balance`]). Row `i`'s residual is then
/// relative to the sum of the magnitudes of its terms, or to [`ROW_FLOOR`] times the largest
/// such sum, whichever is larger: a row whose terms are all far below the largest (the
/// momenta of a pad at rest in its equilibrium, exactly zero) holds rounding noise of the
/// larger rows and can only be judged against them.
#[allow(clippy::too_many_arguments)]
fn residual(
    n: usize,
    a: &[f64],
    c: &[f64],
    x: &[f64],
    m: usize,
    gamma: &[f64],
    lu: &mut [f64],
    d: &mut [f64],
    xs: &mut [f64],
    sc: &mut [f64],
    piv: &mut [usize],
) -> f64 {
    balance(n, a, d);
    // A gamma - X c, row by row: the residual into `xs`, the scale into `sc`.
    for i in 0..n {
        let (mut r, mut s) = (0.0, 0.0);
        for j in 0..n {
            let (p, q) = (a[i * n + j] * gamma[j], x[i * m + j] * c[j]);
            r += p - q;
            s += p.abs() + q.abs();
        }
        xs[i] = r / d[i];
        sc[i] = s / d[i];
    }
    let mut worst = worst_row(&xs[..n], &sc[..n]);
    lu.copy_from_slice(&a[..n * n]);
    if !linalg::lu_factor(n, lu, &mut piv[..n]) {
        return worst;
    }
    for (x, &c) in xs[..n].iter_mut().zip(c) {
        *x = -c;
    }
    linalg::lu_solve(n, lu, &piv[..n], &mut xs[..n]);
    if !linalg::all_finite(&xs[..n]) {
        return worst;
    }
    // X x* + gamma, row by row: the residual into `lu`'s first row.
    let res = &mut lu[..n];
    for i in 0..n {
        let (mut r, mut s) = (gamma[i], gamma[i].abs());
        for j in 0..n {
            let p = x[i * m + j] * xs[j];
            r += p;
            s += p.abs();
        }
        res[i] = r / d[i];
        sc[i] = s / d[i];
    }
    let e = worst_row(res, &sc[..n]);
    if e > worst || e.is_nan() {
        worst = e;
    }
    worst
}

/// Rows whose terms sum to less than this fraction of the largest row's are judged against
/// that fraction of it (see [`residual`]).
const ROW_FLOOR: f64 = 1e-3;

/// `max_i |r_i| / max(s_i, ROW_FLOOR max_k s_k)`; NaN wins, and all-zero rows count 0.
fn worst_row(r: &[f64], s: &[f64]) -> f64 {
    let floor = ROW_FLOOR * s.iter().fold(0.0_f64, |m, &v| m.max(v));
    let mut worst = 0.0_f64;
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
    worst
}

/// Powers of two `d` such that `D^{-1} A D` has about equal off-diagonal row and column sums
/// (Parlett and Reinsch's balancing, as LAPACK's `gebal` without the permutation).
pub(crate) fn balance(n: usize, a: &[f64], d: &mut [f64]) {
    let d = &mut d[..n];
    d.fill(1.0);
    for _ in 0..64 {
        let mut changed = false;
        for i in 0..n {
            let (mut col, mut row) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    col += libm::fabs(a[j * n + i]) * d[i] / d[j];
                    row += libm::fabs(a[i * n + j]) * d[j] / d[i];
                }
            }
            if col <= 0.0 || row <= 0.0 || !(col + row).is_finite() {
                continue;
            }
            let (mut f, s) = (1.0, col + row);
            let (mut c, mut r) = (col, row);
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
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

/// `x = exp(a) - I` for an `m x m` matrix; `a` is destroyed. Returns the scratch matrices
/// for reuse.
fn expm1<'s>(
    m: usize,
    a: &mut [f64],
    x: &mut [f64],
    scratch: [&'s mut [f64]; 4],
    col: &mut [f64],
    piv: &mut [usize],
) -> Result<[&'s mut [f64]; 4], Error> {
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
    let [a2, a4, a6, w] = scratch;
    linalg::matmul(m, a, a, a2);
    linalg::matmul(m, a2, a2, a4);
    linalg::matmul(m, a4, a2, a6);
    // U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I], into `w`.
    combine(m, [b[13], b[11], b[9]], 0.0, a6, a4, a2, w);
    linalg::matmul(m, a6, w, x);
    add_combination(m, [b[7], b[5], b[3]], b[1], a6, a4, a2, x);
    linalg::matmul(m, a, x, w);
    let u = w;
    // V = A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I, into `x` (`a` is free).
    combine(m, [b[12], b[10], b[8]], 0.0, a6, a4, a2, a);
    linalg::matmul(m, a6, a, x);
    add_combination(m, [b[6], b[4], b[2]], b[0], a6, a4, a2, x);
    let v = x;
    // r(A) - I = (V - U)^{-1} (V + U) - I = (V - U)^{-1} 2 U: the denominator into `a`, the
    // numerator into `a6`. No `I + small` is ever formed.
    for i in 0..m * m {
        a[i] = v[i] - u[i];
        a6[i] = 2.0 * u[i];
    }
    if !linalg::lu_factor(m, a, piv) {
        return Err(Error::SingularMatrix { t: 0.0 });
    }
    let x = v;
    for j in 0..m {
        for i in 0..m {
            col[i] = a6[i * m + j];
        }
        linalg::lu_solve(m, a, piv, col);
        for i in 0..m {
            x[i * m + j] = col[i];
        }
    }
    // Undo the scaling: e^A = (e^{A / 2^s})^{2^s}, squared as I + X -> I + (2 X + X^2).
    for _ in 0..s {
        linalg::matmul(m, x, x, a2);
        for (xi, qi) in x.iter_mut().zip(a2.iter()) {
            *xi = 2.0 * *xi + qi;
        }
    }
    if !linalg::all_finite(x) {
        return Err(Error::NonFinite { t: 0.0 });
    }
    Ok([a2, a4, a6, u])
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
/// `gamma` (`n`). `work` needs `Method::Exact.workspace_len(n, nnz, 0)` entries and `iwork`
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
/// assert!(Method::Exact.workspace_len(1, 1, 0) <= 64);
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
    let mut cx = Ctx::new(sys, u, &super::Options::default(), 1.0);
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
/// step (and again by [`Exact::refresh`] when the inputs change); `phi` is held
/// column-major (transposed once after it is computed) for the vectorized column form of the
/// step.
pub(crate) struct Exact<'w> {
    phi: &'w mut [f64],
    gamma: &'w mut [f64],
    tmp: &'w mut [f64],
    rest: &'w mut [f64],
    iwork: &'w mut [usize],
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
        iwork: &'w mut [usize],
    ) -> Result<Self, Error> {
        let mut e = Exact {
            phi: work.take(n * n),
            gamma: work.take(n),
            tmp: work.take(n),
            rest: work.take(system_workspace_len(n, cx.sys.jacobian_nnz())),
            iwork,
            h,
        };
        e.refresh(cx)?;
        Ok(e)
    }

    /// Recomputes the step map for the inputs in `cx`.
    pub fn refresh<S: System + ?Sized>(&mut self, cx: &mut Ctx<'_, S>) -> Result<(), Error> {
        let (n, h) = (self.gamma.len(), self.h);
        let (phi, gamma) = (&mut *self.phi, &mut *self.gamma);
        // A step map the compiler computed for this very step saves the matrix exponential.
        let nu = cx.u.len();
        match cx.sys.exact_map() {
            Some(map)
                if (map.h - h).abs() <= 1e-12 * h
                    && map.phi_cols.len() == n * n
                    && map.gamma.len() == n
                    && map.gamma_u_cols.len() == n * nu =>
            {
                // The compile-time map is column-major already.
                phi.copy_from_slice(map.phi_cols);
                for i in 0..n {
                    let row = (0..nu).map(|k| map.gamma_u_cols[k * n + i]);
                    gamma[i] = map.gamma[i] + row.zip(cx.u).map(|(g, u)| g * u).sum::<f64>();
                }
            }
            _ => {
                discretize_counted(cx, h, phi, gamma, self.rest, self.iwork)?;
                transpose_in_place(n, phi);
            }
        }
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec;

    /// One mode of the pad with very stiff damping, as states `(q, p)`: `dq/dt = p / m`,
    /// `dp/dt = f - k q - r p / m`, with `m = 0.01`, `k = 0.43` (the pad's softest mode) and
    /// `r = 1e9`: rates `1e11` and `4.3e-10 1/s`.
    const M: f64 = 0.01;
    const K: f64 = 0.43;
    const R: f64 = 1e9;
    const F: f64 = -0.01;
    const A: [f64; 4] = [0.0, 1.0 / M, -K, -R / M];
    const C: [f64; 2] = [0.0, F];

    fn map(h: f64) -> Result<([f64; 4], [f64; 2]), Error> {
        let (mut phi, mut gamma) = ([0.0; 4], [0.0; 2]);
        let mut work = vec![0.0; discretize_workspace_len(2)];
        let mut iwork = vec![0; discretize_index_workspace_len(2)];
        discretize(2, &A, &C, h, &mut phi, &mut gamma, &mut work, &mut iwork)?;
        Ok((phi, gamma))
    }

    /// The exact map of the mode, from its two real roots in cancellation-free form.
    fn exact(h: f64) -> ([f64; 4], [f64; 2]) {
        // m s^2 + r s + k = 0: the fast root from the sum, the slow one from the product.
        let s2 = -(R / M) * (1.0 + libm::sqrt(1.0 - 4.0 * M * K / (R * R))) / 2.0;
        let s1 = (K / M) / s2;
        let (e1, e2) = (libm::exp(s1 * h), libm::exp(s2 * h));
        // Phi = (e1 (A - s2 I) - e2 (A - s1 I)) / (s1 - s2) (Sylvester), q-row and p-row.
        let d = s1 - s2;
        let phi = [
            (e1 * (-s2) - e2 * (-s1)) / d,
            (e1 - e2) * A[1] / d,
            (e1 - e2) * A[2] / d,
            (e1 * (A[3] - s2) - e2 * (A[3] - s1)) / d,
        ];
        // Gamma = (I - Phi) x* with the static deflection x* = (f / k, 0), and
        // 1 - phi_qq = (s2 expm1(s1 h) - s1 expm1(s2 h)) / (s1 - s2) without cancellation.
        let xs = F / K;
        let one_minus = (s2 * libm::expm1(s1 * h) - s1 * libm::expm1(s2 * h)) / d;
        (phi, [xs * one_minus, -phi[2] * xs])
    }

    #[test]
    fn stiff_mode_keeps_its_slow_rate() {
        for h in [0.1, 1e3, 1e9, 1e10] {
            let (phi, gamma) = map(h).unwrap();
            let (ephi, egamma) = exact(h);
            // Phi's q-row and Gamma's q entry carry the slow creep, relative to themselves.
            for (got, want) in [(phi[0], ephi[0]), (phi[1], ephi[1]), (gamma[0], egamma[0])] {
                assert!(
                    (got - want).abs() <= 1e-13 * want.abs(),
                    "h {h}: {got} vs {want}"
                );
            }
        }
    }

    /// `X = e^{B} - I` of the augmented `B = [[A h, c h], [0, 0]]` (3 x 3), scaled by
    /// `2^-s` first when `s` is given (then not squared back).
    fn aug_expm1(h: f64, s: Option<i32>) -> [f64; 9] {
        let m = 3;
        let mut aug = [0.0; 9];
        for i in 0..2 {
            for j in 0..2 {
                aug[i * m + j] = A[i * 2 + j] * h;
            }
            aug[i * m + 2] = C[i] * h;
        }
        if let Some(s) = s {
            for v in aug.iter_mut() {
                *v *= libm::pow(2.0, -s as f64);
            }
        }
        let mut x = [0.0; 9];
        let mut work = vec![0.0; 4 * 9];
        let (w0, rest) = work.split_at_mut(9);
        let (w1, rest) = rest.split_at_mut(9);
        let (w2, w3) = rest.split_at_mut(9);
        let (mut col, mut piv) = ([0.0; 3], [0; 3]);
        expm1(m, &mut aug, &mut x, [w0, w1, w2, w3], &mut col, &mut piv).unwrap();
        x
    }

    fn resid(x: &[f64; 9], gamma: &[f64]) -> f64 {
        let (mut lu, mut d, mut xs, mut sc) = ([0.0; 4], [0.0; 2], [0.0; 2], [0.0; 2]);
        let mut piv = [0; 2];
        residual(
            2, &A, &C, x, 3, gamma, &mut lu, &mut d, &mut xs, &mut sc, &mut piv,
        )
    }

    #[test]
    fn the_check_refuses_a_map_that_lost_the_stiffness_term() {
        // A step of 1e8 s: the spring has taken 4 % of the creep (k h / r = 0.043).
        let h = 1e8;
        let x = aug_expm1(h, None);
        let gamma = [x[2], x[5]];
        let good = resid(&x, &gamma);
        assert!(good <= 1e-14, "the exact map's residual {good:e}");
        // The creep without the spring, `Gamma_q = f h / r`: refused.
        let bad = resid(&x, &[F * h / R, gamma[1]]);
        assert!(
            bad > RESIDUAL_BOUND,
            "a map without the stiffness term passes: {bad:e}"
        );
        // The textbook squaring on `Phi = I + X` itself (its slow rate rounds to 1): refused.
        let m = 3;
        let norm = (A[3].abs() + A[1].abs()) * h;
        let s = libm::ceil(libm::log2(norm / THETA13)) as i32;
        let mut e = aug_expm1(h, Some(s));
        for i in 0..m {
            e[i * m + i] += 1.0;
        }
        let mut tmp = [0.0; 9];
        for _ in 0..s {
            linalg::matmul(m, &e, &e, &mut tmp);
            e = tmp;
        }
        for i in 0..m {
            e[i * m + i] -= 1.0;
        }
        let bad = resid(&e, &[e[2], e[5]]);
        assert!(bad > RESIDUAL_BOUND, "textbook squaring passes: {bad:e}");
    }
}
