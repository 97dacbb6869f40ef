//! Fixed-step integration in the scene's own precision, `f32` or `f64`, for small targets.
//!
//! A scene generated in `f32` (`bgsim generate --precision f32`, or `precision = f32` in the
//! `model!` macro) implements `System<f32>`; the steppers here run it with `f32` states,
//! `f32` arithmetic and caller-provided `f32` workspace, as a microcontroller without a
//! double-precision FPU would. Three methods run in any precision:
//!
//! * `rk4`, the classical Runge-Kutta method;
//! * `verlet`, velocity Verlet, for undamped mechanical scenes;
//! * `exact`, the compile-time step map `x <- Phi x + Gamma_u u + gamma` of a linear,
//!   autonomous scene with a declared `sample` step (no matrix exponential at run time).
//!
//! The adaptive and implicit methods of [`crate::integrate`] run in `f64` only; an `f32` scene
//! reaches them through its `System<f64>` implementation (`f32` derivative, `f64` state),
//! and asking for them here is an [`Error::NotApplicable`]. The same guards as in `f64`
//! apply: `rk4` and `verlet` refuse a step beyond their stability interval
//! ([`Error::UnstableStep`]) and a non-finite state stops the run ([`Error::NonFinite`]).
//!
//! # Example
//!
//! ```
//! use bgdsl::fixed;
//! use bgdsl::integrate::Method;
//! # use bgdsl::{StateKind, System};
//! # struct Decay;
//! # impl System<f32> for Decay {
//! #     fn n_states(&self) -> usize { 1 }
//! #     fn n_inputs(&self) -> usize { 0 }
//! #     fn n_outputs(&self) -> usize { 0 }
//! #     fn state_name(&self, _i: usize) -> &str { "x" }
//! #     fn state_kind(&self, _i: usize) -> StateKind { StateKind::Displacement }
//! #     fn output_name(&self, _i: usize) -> &str { "" }
//! #     fn initial_state(&self, x0: &mut [f32]) { x0[0] = 1.0; }
//! #     fn derivative(&self, _t: f32, x: &[f32], _u: &[f32], dx: &mut [f32]) { dx[0] = -x[0]; }
//! #     fn outputs(&self, _t: f32, _x: &[f32], _u: &[f32], _y: &mut [f32]) {}
//! #     fn energy(&self, _t: f32, _x: &[f32], _u: &[f32]) -> f32 { 0.0 }
//! #     fn jacobian_rows(&self) -> &[usize] { &[0] }
//! #     fn jacobian_cols(&self) -> &[usize] { &[0] }
//! #     fn jacobian(&self, _t: f32, _x: &[f32], _u: &[f32], v: &mut [f32]) { v[0] = -1.0; }
//! #     fn is_linear(&self) -> bool { true }
//! # }
//! // dx/dt = -x in f32 with rk4 at h = 0.01, samples every 0.5 s up to 2 s.
//! let mut x = [1.0f32];
//! let mut work = [0.0f32; fixed::workspace_len(Method::Rk4, 1, 1)];
//! let mut last = 0.0;
//! let steps = fixed::simulate(&Decay, Method::Rk4, &mut x, &[], 0.0, 0.5, 4, Some(0.01),
//!     &mut work, |t, _| last = t)
//!     .unwrap();
//! assert_eq!((steps, last), (200, 2.0));
//! assert!((x[0] - (-2.0f32).exp()).abs() < 1e-6);
//! ```

use crate::integrate::{Error, Method};
use crate::{Real, StateKind, System};

/// The `T` workspace [`simulate`] needs for `method` on a system of `n` states whose Jacobian
/// has `nnz` nonzeros (0 for the methods that do not run here).
pub const fn workspace_len(method: Method, n: usize, nnz: usize) -> usize {
    match method {
        Method::Rk4 => max(5 * n, nnz + 2 * n),
        Method::Verlet => max(n, nnz + 2 * n),
        Method::Exact => 2 * n,
        _ => 0,
    }
}

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// Integrates `sys` with `method` from the state in `x` over the grid `t0 + k dt`,
/// `k = 0 ..= intervals`, calling `on_sample(t, x)` at every output time (the first call is
/// the initial state), and leaves the final state in `x`. `h` is the step (default `dt`;
/// each interval takes `ceil(dt / h)` steps, the last one shortened to land on the output
/// time); `exact` always steps by its map's `h`, which must equal `dt`. Returns the number of
/// steps taken.
///
/// # Panics
///
/// When `x` or `u` has the wrong length (a programmer error).
pub fn simulate<T, S, F>(
    sys: &S,
    method: Method,
    x: &mut [T],
    u: &[T],
    t0: T,
    dt: T,
    intervals: usize,
    h: Option<T>,
    work: &mut [T],
    mut on_sample: F,
) -> Result<usize, Error>
where
    T: Real,
    S: System<T> + ?Sized,
    F: FnMut(T, &[T]),
{
    let n = sys.n_states();
    assert_eq!(x.len(), n, "simulate: x must have n_states entries");
    assert_eq!(
        u.len(),
        sys.n_inputs(),
        "simulate: u must have n_inputs entries"
    );
    let needed = workspace_len(method, n, sys.jacobian_nnz());
    if needed == 0 && n > 0 {
        return Err(Error::NotApplicable {
            method,
            reason: "runs in f64 only: integrate the scene through its System<f64> \
                     implementation, or generate it in f64",
        });
    }
    if work.len() < needed {
        return Err(Error::WorkspaceTooSmall {
            needed,
            got: work.len(),
        });
    }
    if !(dt > T::ZERO && dt.is_finite() && t0.is_finite()) {
        return Err(Error::InvalidArgument {
            reason: "the output interval must be positive and finite",
        });
    }
    let h = h.unwrap_or(dt);
    if !(h > T::ZERO && h.is_finite()) {
        return Err(Error::InvalidArgument {
            reason: "the step h must be positive and finite",
        });
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFinite { t: t0.to_f64() });
    }
    let grid = Grid { t0, dt, intervals };
    match method {
        Method::Rk4 | Method::Verlet => {
            if method == Method::Verlet {
                crate::integrate::verlet_separable(sys)?;
            }
            crate::integrate::stability_check(
                sys,
                method,
                h.to_f64(),
                u,
                &mut work[..sys.jacobian_nnz() + 2 * n],
            )?;
            if method == Method::Rk4 {
                let (k1, rest) = work.split_at_mut(n);
                let (k2, rest) = rest.split_at_mut(n);
                let (k3, rest) = rest.split_at_mut(n);
                let (k4, rest) = rest.split_at_mut(n);
                let tmp = &mut rest[..n];
                let mut k = [k1, k2, k3, k4, tmp];
                grid.run(
                    x,
                    h,
                    |t, h, x| rk4_step(|t, x, dx| sys.derivative(t, x, u, dx), t, h, x, &mut k),
                    &mut on_sample,
                )
            } else {
                let f = &mut work[..n];
                let mut cached = false;
                grid.run(
                    x,
                    h,
                    |t, h, x| {
                        verlet_step(
                            |t, x, dx| sys.derivative(t, x, u, dx),
                            |i| sys.state_kind(i),
                            t,
                            h,
                            x,
                            f,
                            &mut cached,
                        )
                    },
                    &mut on_sample,
                )
            }
        }
        _ => {
            let map = sys.exact_map().ok_or(Error::NotApplicable {
                method,
                reason: "needs the compile-time step map of a linear, autonomous scene with a \
                         declared `sample` step",
            })?;
            let nu = u.len();
            if map.phi.len() != n * n || map.gamma.len() != n || map.gamma_u.len() != n * nu {
                return Err(Error::InvalidArgument {
                    reason: "the scene's step map has the wrong size",
                });
            }
            if (map.h - dt).abs() > T::from_f64(64.0) * T::EPSILON * dt {
                return Err(Error::InvalidArgument {
                    reason: "exact steps by the scene's `sample`: the output interval must equal it",
                });
            }
            let (gamma, rest) = work.split_at_mut(n);
            let tmp = &mut rest[..n];
            for (i, g) in gamma.iter_mut().enumerate() {
                *g = map.gamma[i];
                for (gu, uk) in map.gamma_u[i * nu..(i + 1) * nu].iter().zip(u) {
                    *g += *gu * *uk;
                }
            }
            grid.run(
                x,
                dt,
                |_, _, x| {
                    for (i, out) in tmp.iter_mut().enumerate() {
                        let mut acc = gamma[i];
                        for (p, xj) in map.phi[i * n..(i + 1) * n].iter().zip(x.iter()) {
                            acc += *p * *xj;
                        }
                        *out = acc;
                    }
                    x.copy_from_slice(tmp);
                },
                &mut on_sample,
            )
        }
    }
}

/// The output grid `t0 + k dt`, `k = 0 ..= intervals`.
struct Grid<T> {
    t0: T,
    dt: T,
    intervals: usize,
}

impl<T: Real> Grid<T> {
    fn time(&self, k: usize) -> T {
        self.t0 + T::from_usize(k) * self.dt
    }

    /// Calls `on_sample` at every output time and `step(t, h, x)` between them, `ceil(dt / h)`
    /// steps an interval ([`split_interval`]); stops at a non-finite state. Returns the steps
    /// taken. Generic over `step`, so each method's step is inlined into the loop.
    fn run(
        &self,
        x: &mut [T],
        h: T,
        mut step: impl FnMut(T, T, &mut [T]),
        on_sample: &mut impl FnMut(T, &[T]),
    ) -> Result<usize, Error> {
        on_sample(self.time(0), x);
        let (m, h_last) = split_interval(self.dt, h);
        for k in 0..self.intervals {
            let tk = self.time(k);
            for j in 0..m {
                let t = tk + T::from_usize(j) * h;
                step(t, if j + 1 == m { h_last } else { h }, x);
                if !x.iter().all(|v| v.is_finite()) {
                    return Err(Error::NonFinite { t: t.to_f64() });
                }
            }
            on_sample(self.time(k + 1), x);
        }
        Ok(self.intervals * m)
    }
}

/// `m` steps per output interval `dt`: `m - 1` of size `h` and a last one of `h_last`
/// (`h` itself when `h` divides `dt` up to rounding).
fn split_interval<T: Real>(dt: T, h: T) -> (usize, T) {
    if h >= dt {
        return (1, dt);
    }
    let ratio = (dt / h).to_f64();
    let mut m = libm::ceil(ratio * (1.0 - 8.0 * f64::EPSILON)) as usize;
    if m == 0 {
        m = 1;
    }
    let last = dt - T::from_usize(m - 1) * h;
    if (last - h).abs() <= T::from_f64(8.0) * T::EPSILON * dt {
        (m, h)
    } else {
        (m, last)
    }
}

/// One classical Runge-Kutta step of `f` from `(t, x)`; `k` holds `k1 .. k4` and a scratch
/// state. Shared with the `f64` stepper of [`crate::integrate`], so both round alike.
#[inline]
pub(crate) fn rk4_step<T: Real>(
    mut f: impl FnMut(T, &[T], &mut [T]),
    t: T,
    h: T,
    x: &mut [T],
    k: &mut [&mut [T]; 5],
) {
    let [k1, k2, k3, k4, tmp] = k;
    let half = T::from_f64(0.5) * h;
    let axpy = |out: &mut [T], x: &[T], c: T, k: &[T]| {
        for ((o, x), k) in out.iter_mut().zip(x).zip(k) {
            *o = *x + c * *k;
        }
    };
    f(t, x, k1);
    axpy(tmp, x, half, k1);
    f(t + half, tmp, k2);
    axpy(tmp, x, half, k2);
    f(t + half, tmp, k3);
    axpy(tmp, x, h, k3);
    f(t + h, tmp, k4);
    let (two, sixth) = (T::from_f64(2.0), h / T::from_f64(6.0));
    for i in 0..x.len() {
        x[i] += sixth * (k1[i] + two * (k2[i] + k3[i]) + k4[i]);
    }
}

/// One velocity-Verlet step (half kick, drift, half kick) of `f` from `(t, x)`; `fbuf` holds
/// `f` at the current point when `cached`. Shared with the `f64` stepper.
#[inline]
pub(crate) fn verlet_step<T: Real>(
    mut f: impl FnMut(T, &[T], &mut [T]),
    kind: impl Fn(usize) -> StateKind,
    t: T,
    h: T,
    x: &mut [T],
    fbuf: &mut [T],
    cached: &mut bool,
) {
    let half = T::from_f64(0.5) * h;
    let kick = |x: &mut [T], f: &[T]| {
        for i in 0..x.len() {
            if kind(i) == StateKind::Momentum {
                x[i] += half * f[i];
            }
        }
    };
    if !*cached {
        f(t, x, fbuf);
    }
    kick(x, fbuf);
    f(t + half, x, fbuf);
    for i in 0..x.len() {
        if kind(i) == StateKind::Displacement {
            x[i] += h * fbuf[i];
        }
    }
    f(t + h, x, fbuf);
    kick(x, fbuf);
    *cached = true;
}
