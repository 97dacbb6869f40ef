//! What every method's step shares: the evaluation context [`Ctx`] (system, inputs,
//! tolerances, counters, the breakpoint ceiling), the workspace carver, the two step
//! interfaces ([`FixedStep`], [`Adaptive`]) and the step size controller's constants.
//!
//! A method only knows how to take one step; the loop over steps, breakpoints and output
//! times lives in the stepper (`stepper.rs`), so those conventions live in one place.

use super::{Error, Options, Stats};
use crate::System;

/// What every step needs besides its own workspace: the system, its inputs, the tolerances and
/// the counters. Evaluations go through here so that [`Stats`] counts them all.
pub(crate) struct Ctx<'a, S: System + ?Sized> {
    pub sys: &'a S,
    pub u: &'a [f64],
    /// The relative tolerance the method works to: the caller's times `tol_scale`.
    pub rtol: f64,
    /// The absolute tolerance the method works to: the caller's times `tol_scale`.
    pub atol: f64,
    /// The caller's per-state absolute tolerances (scaled by `tol_scale` in [`Ctx::atol_of`]).
    pub atol_per_state: Option<&'a [f64]>,
    /// The factor by which the method tightens the caller's tolerances
    /// ([`Method::tolerance_scale`](super::Method::tolerance_scale)); error norms are in units
    /// of the tightened tolerances, and an error norm times `tol_scale` is in the caller's.
    pub tol_scale: f64,
    pub stats: Stats,
    /// The latest time `f` may be evaluated at: the left limit of the next breakpoint, so
    /// that the stages of a step that ends on a breakpoint see the piece before it (a time
    /// function has already switched at the breakpoint itself). Infinite without one.
    pub t_ceil: f64,
    /// The system has admissibility constraints ([`System::n_constraints`] > 0); set by the
    /// stepper, which reads it once. Without any, `f` checks nothing.
    pub constrained: bool,
    /// The constraint violated at the first point of the current trial step where `f` came
    /// out non-finite (a stage or Newton iterate outside the model's domain, where the
    /// model's laws have no value): why the trial failed, for the stepper to report.
    pub stage_violation: Option<usize>,
}

impl<'a, S: System + ?Sized> Ctx<'a, S> {
    /// The context for a method that works to the tolerances of `opts` times `tol_scale` (its
    /// [`Method::tolerance_scale`](super::Method::tolerance_scale)).
    pub fn new(sys: &'a S, u: &'a [f64], opts: &Options<'a>, tol_scale: f64) -> Self {
        Ctx {
            sys,
            u,
            rtol: tol_scale * opts.rtol,
            atol: tol_scale * opts.atol,
            atol_per_state: opts.atol_per_state,
            tol_scale,
            stats: Stats::default(),
            t_ceil: f64::INFINITY,
            constrained: false,
            stage_violation: None,
        }
    }

    /// `t`, held below the next breakpoint ([`Ctx::t_ceil`]).
    #[inline]
    pub fn clamp(&self, t: f64) -> f64 {
        if t > self.t_ceil { self.t_ceil } else { t }
    }

    /// `dx = f(t, x, u)`. For a constrained system, a non-finite `dx` at a point that
    /// violates a constraint records it ([`Ctx::stage_violation`]).
    pub fn f(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.stats.f_evals += 1;
        let t = self.clamp(t);
        self.sys.derivative(t, x, self.u, dx);
        if self.constrained
            && self.stage_violation.is_none()
            && !super::linalg::all_finite(dx)
            && super::linalg::all_finite(x)
        {
            self.stage_violation = self.sys.violated_constraint(t, x, self.u);
        }
    }

    /// `dfdt = ∂f/∂t (t, x, u)` when the system provides it ([`System::time_derivative`]).
    pub fn time_derivative(&mut self, t: f64, x: &[f64], dfdt: &mut [f64]) -> bool {
        self.sys.time_derivative(self.clamp(t), x, self.u, dfdt)
    }

    /// The error of a step with its derivative at the new point: for a step that will be
    /// accepted (`err <= 1`), `f(t_new, y)` goes into `f_new`, where it serves the Hermite
    /// dense output and the next step's first stage; a non-finite value there rejects the
    /// step (an infinite error) instead of reaching the samples.
    pub fn error_with_f_new(&mut self, err: f64, t_new: f64, y: &[f64], f_new: &mut [f64]) -> f64 {
        if err <= 1.0 {
            self.f(t_new, y, f_new);
            if !f_new.iter().all(|v| v.is_finite()) {
                return f64::INFINITY;
            }
        }
        err
    }

    /// Evaluates the sparse Jacobian into `vals` and scatters it into the dense `jac`.
    pub fn jacobian(&mut self, t: f64, x: &[f64], vals: &mut [f64], jac: &mut [f64]) {
        self.stats.jac_evals += 1;
        self.sys.jacobian(self.clamp(t), x, self.u, vals);
        let n = x.len();
        super::linalg::scatter(
            n,
            self.sys.jacobian_rows(),
            self.sys.jacobian_cols(),
            vals,
            jac,
        );
    }

    /// Evaluates the sparse Jacobian into `vals` only, for a [`super::linalg::Factorization`]
    /// that assembles its matrix from them.
    pub fn jacobian_values(&mut self, t: f64, x: &[f64], vals: &mut [f64]) {
        self.stats.jac_evals += 1;
        self.sys.jacobian(self.clamp(t), x, self.u, vals);
    }

    /// Absolute tolerance of state `i` (tightened by `tol_scale`).
    pub fn atol_of(&self, i: usize) -> f64 {
        match self.atol_per_state {
            Some(a) => self.tol_scale * a[i],
            None => self.atol,
        }
    }

    /// The weighted RMS norm of an error estimate `e` for a step from `x0` to `x1`:
    /// `sqrt(mean((e_i / (atol_i + rtol max(|x0_i|, |x1_i|)))^2))`; a step is accepted when it
    /// is at most 1. NaN propagates, so a non-finite trial step is rejected.
    pub fn err_norm(&self, e: &[f64], x0: &[f64], x1: &[f64]) -> f64 {
        let n = e.len();
        if n == 0 {
            return 0.0;
        }
        let mut s = 0.0;
        for i in 0..n {
            let sc = self.atol_of(i) + self.rtol * x0[i].abs().max(x1[i].abs());
            let r = e[i] / sc;
            s += r * r;
        }
        libm::sqrt(s / n as f64)
    }
}

/// Hands out consecutive pieces of a workspace. The total is checked against
/// `Method::workspace_len` before any carving, so `take` cannot run past the end.
pub(crate) struct Carve<'a, T> {
    rest: &'a mut [T],
}

impl<'a, T> Carve<'a, T> {
    pub fn new(buf: &'a mut [T]) -> Self {
        Carve { rest: buf }
    }

    pub fn take(&mut self, len: usize) -> &'a mut [T] {
        let rest = core::mem::take(&mut self.rest);
        let (head, tail) = rest.split_at_mut(len);
        self.rest = tail;
        head
    }
}

/// A method that advances by a step of a given size.
pub(crate) trait FixedStep<S: System + ?Sized> {
    /// Advances `x` from `t` to `t + h` in place.
    fn step(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &mut [f64]) -> Result<(), Error>;
}

/// An embedded-error method whose step size the driver controls.
pub(crate) trait Adaptive<S: System + ?Sized> {
    /// Order `q` of the local error estimate (`err ~ h^q`), for the step size controller.
    fn err_order(&self) -> f64;

    /// Prepares the integration from `(t, x)`, in particular `f(t, x)`.
    fn start(&mut self, cx: &mut Ctx<'_, S>, t: f64, x: &[f64]) -> Result<(), Error>;

    /// `f(t, x)` at the current accepted point.
    fn f0(&self) -> &[f64];

    /// Tries a step of size `h` from `(t, x)`; returns the weighted error norm (accept when
    /// `<= 1`; NaN or infinity when the trial went non-finite).
    fn attempt(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &[f64]) -> Result<f64, Error>;

    /// The solution at `t + h` of the last attempt.
    fn x_new(&self) -> &[f64];

    /// Called once an attempt is accepted, before dense output: `t_new` is the new time.
    fn accept(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &[f64], t_new: f64);

    /// The solution at `t + theta h`, `0 <= theta <= 1`, of the accepted step from `(t, x)`.
    fn dense(&mut self, theta: f64, h: f64, x: &[f64]) -> &[f64];

    /// Called after the state has moved to the new point.
    fn commit(&mut self);

    /// Whether the method prefers to keep its step size when the controller proposes a small
    /// increase (because it can then reuse a factorization).
    fn keeps_steady_h(&self) -> bool {
        false
    }

    /// Called after an accepted step has moved the state to `t`: a method that tracks an
    /// estimate of its global error stops the run here when it is too large.
    fn check_accepted(&self, _t: f64) -> Result<(), Error> {
        Ok(())
    }
}

/// The step size controller's constants (Hairer, Norsett and Wanner, "Solving ODEs I",
/// section II.4, as in DOPRI5): safety factor and bounds of the step ratio.
pub(crate) const SAFETY: f64 = 0.9;
pub(crate) const RATIO_MIN: f64 = 0.2;
pub(crate) const RATIO_MAX: f64 = 10.0;

/// A method that [`Adaptive::keeps_steady_h`] keeps its step when the controller proposes a
/// growth of at most this factor: one more step now and then instead of a new factorization
/// at every step. On a decaying transient the controller proposes about 1.3 step after step
/// (rodas5 on the pad at rtol 3e-5, atol 3e-9: 22 steps and 22 LUs with a bound of 1.2; 26
/// steps and 15 LUs, at a lower error, with 1.6).
pub(crate) const STEADY_RATIO_MAX: f64 = 1.6;

/// The factor (at most) by which an adaptive method shrinks a step whose candidate state
/// violates an admissibility constraint ([`System::violated_constraint`]) before it retries.
pub(crate) const INADMISSIBLE_SHRINK: f64 = 0.25;

/// Consecutive non-finite trial steps after which the driver gives up with
/// [`Error::NonFinite`] rather than shrinking the step further.
pub(crate) const MAX_NONFINITE_TRIALS: usize = 40;

/// Initial step size, after Hairer's `HINIT`: a step for which an explicit Euler step would be
/// about 1 % accurate, refined with an estimate of the second derivative. Costs one `f`.
pub(crate) fn initial_step<S: System + ?Sized>(
    cx: &mut Ctx<'_, S>,
    f0: &[f64],
    t: f64,
    x: &[f64],
    scratch: &mut [f64],
    order: f64,
) -> f64 {
    let n = x.len();
    let (x1, f1) = scratch.split_at_mut(n);
    let dnf = cx.err_norm(f0, x, x);
    let dny = cx.err_norm(x, x, x);
    let mut h = if dnf <= 1e-5 || dny <= 1e-5 {
        1e-6
    } else {
        0.01 * dny / dnf
    };
    if !h.is_finite() {
        h = 1e-6;
    }
    for i in 0..n {
        x1[i] = x[i] + h * f0[i];
    }
    cx.f(t + h, x1, f1);
    for i in 0..n {
        f1[i] -= f0[i];
    }
    let der2 = cx.err_norm(f1, x, x) / h;
    let der12 = der2.max(dnf);
    let h1 = if der12 <= 1e-15 || !der12.is_finite() {
        (h * 1e-3).max(1e-6)
    } else {
        libm::pow(0.01 / der12, 1.0 / order)
    };
    (100.0 * h).min(h1)
}

/// Cubic Hermite interpolation between `(x0, f0)` and `(x1, f1)` over a step of size `h`:
/// third-order dense output for methods without a continuous extension of their own.
pub(crate) fn hermite(
    theta: f64,
    h: f64,
    x0: &[f64],
    f0: &[f64],
    x1: &[f64],
    f1: &[f64],
    out: &mut [f64],
) {
    let s = theta;
    for i in 0..out.len() {
        let d = x1[i] - x0[i];
        out[i] = (1.0 - s) * x0[i]
            + s * x1[i]
            + s * (s - 1.0) * ((1.0 - 2.0 * s) * d + (s - 1.0) * h * f0[i] + s * h * f1[i]);
    }
}
