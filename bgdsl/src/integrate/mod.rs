//! Integrators on slices with caller-provided workspace.
//!
//! One entry point, [`integrate`], drives any [`System`] with any [`Method`] over an output
//! [`Grid`] and hands every sample to a callback. Nothing allocates: the caller provides an
//! `f64` workspace of [`Method::workspace_len`] entries and an index workspace of
//! [`Method::index_workspace_len`] entries, as a fixed-size array (generated simulators know
//! `N` at compile time), a `static`, or a `Vec` (the run-time engine), so one integrator code
//! serves both engines.
//!
//! | method | kind | use |
//! | --- | --- | --- |
//! | `rk4` | explicit, fixed step, order 4 | non-stiff scenes, reference runs |
//! | `dopri5` | explicit, adaptive 5(4), dense output of order 4 | non-stiff scenes |
//! | `rodas4` | Rosenbrock, L-stable, adaptive 4(3) | stiff scenes (damped pad); the default |
//! | `radau5` | Radau IIA collocation, L-stable, adaptive order 5 | stiff scenes, small `n` |
//! | `rodas5` | Rosenbrock, L-stable, adaptive 5(4) | stiff scenes at tight tolerances |
//! | `trbdf2` | ESDIRK (TR-BDF2), L-stable, adaptive 2(3) | stiff scenes at loose tolerances |
//! | `esdirk34` | ESDIRK, L-stable, adaptive 3(2), simplified Newton | stiff nonlinear scenes |
//! | `trapezoid`, `midpoint` | implicit, A-stable, fixed step, order 2 | energy-faithful stiff runs |
//! | `verlet` | symplectic, fixed step, order 2 | undamped mechanical scenes |
//! | `exact` | zero-order-hold step map `e^{A h}` | linear, autonomous scenes |
//!
//! The output grid: samples at `t = t0 + k dt` for `k = 0 ..= n`, with `t` computed as a
//! product (never accumulated) and the first sample the initial state. Fixed-step methods step
//! at [`Options::h`] (default `dt`) and shorten the last step before each output time so that
//! they land on it exactly; adaptive methods choose their steps and interpolate with their
//! dense output. Failures are [`Error`] values, never panics; only programmer errors (slices
//! of the wrong length) panic, with a message.
//!
//! # Example
//!
//! ```
//! use bgdsl::integrate::{integrate, Grid, Method, Options};
//! # use bgdsl::{StateKind, System};
//! # /// A unit harmonic oscillator q' = p, p' = -q.
//! # struct Oscillator;
//! # impl System for Oscillator {
//! #     fn n_states(&self) -> usize { 2 }
//! #     fn n_inputs(&self) -> usize { 0 }
//! #     fn n_outputs(&self) -> usize { 0 }
//! #     fn state_name(&self, i: usize) -> &str { ["q", "p"][i] }
//! #     fn state_kind(&self, i: usize) -> StateKind {
//! #         [StateKind::Displacement, StateKind::Momentum][i]
//! #     }
//! #     fn output_name(&self, _i: usize) -> &str { "" }
//! #     fn initial_state(&self, x0: &mut [f64]) { x0.copy_from_slice(&[1.0, 0.0]); }
//! #     fn derivative(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
//! #         dx[0] = x[1];
//! #         dx[1] = -x[0];
//! #     }
//! #     fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
//! #     fn energy(&self, _t: f64, x: &[f64], _u: &[f64]) -> f64 { 0.5 * (x[0] * x[0] + x[1] * x[1]) }
//! #     fn jacobian_rows(&self) -> &[usize] { &[0, 1] }
//! #     fn jacobian_cols(&self) -> &[usize] { &[1, 0] }
//! #     fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], v: &mut [f64]) {
//! #         v.copy_from_slice(&[1.0, -1.0]);
//! #     }
//! #     fn is_linear(&self) -> bool { true }
//! #     fn is_autonomous(&self) -> bool { true }
//! # }
//! let sys = Oscillator; // q' = p, p' = -q
//! let method = Method::Rodas4;
//! const N: usize = 2;
//! let mut work = [0.0; 256];
//! let mut iwork = [0usize; Method::Rodas4.index_workspace_len(N)];
//! assert!(method.workspace_len(N, 2) <= work.len());
//!
//! let mut x = [1.0, 0.0];
//! let grid = Grid::new(0.0, 0.1, 10); // t = 0, 0.1, ..., 1.0
//! let opts = Options { rtol: 1e-8, atol: 1e-10, ..Options::default() };
//! let mut last = (0.0, 0.0);
//! let stats = integrate(&sys, method, &mut x, &[], &grid, &opts, &mut work, &mut iwork,
//!     |t, x| last = (t, x[0]))
//!     .unwrap();
//! assert_eq!(last.0, 1.0);
//! assert!((x[0] - 1.0f64.cos()).abs() < 1e-7);
//! assert!(stats.accepted > 0 && stats.lu_decomps > 0);
//! ```

mod driver;
mod error;
mod esdirk;
mod exact;
mod explicit;
mod implicit;
mod linalg;
mod newton;
mod radau;
mod rosenbrock;
mod stability;
mod tolerance;
mod verlet;

use core::fmt;
use core::str::FromStr;

pub use error::Error;
pub use exact::{
    discretize, discretize_index_workspace_len, discretize_system, discretize_workspace_len,
};
pub use tolerance::{scaled_atol, scaled_atol_index_workspace_len, scaled_atol_workspace_len};
// For the any-precision steppers of `crate::fixed`.
pub(crate) use stability::check as stability_check;
pub(crate) use verlet::check as verlet_separable;

use crate::System;
use driver::{Carve, Ctx};

/// An integration method. The names are those of the CLI's `--method` (DESIGN §5).
///
/// # Example
///
/// ```
/// use bgdsl::integrate::Method;
///
/// let m: Method = "rodas4".parse().unwrap();
/// assert_eq!(m, Method::Rodas4);
/// assert_eq!(m.name(), "rodas4");
/// assert!(m.is_adaptive());
/// assert!(Method::ALL.iter().all(|m| m.name().parse() == Ok(*m)));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Classical Runge-Kutta, order 4, fixed step.
    Rk4,
    /// Dormand-Prince 5(4), adaptive, with 4th-order dense output.
    Dopri5,
    /// Three-stage Radau IIA of order 5 (after Hairer and Wanner's RADAU5): L-stable,
    /// adaptive, simplified Newton on the real `3n x 3n` system.
    Radau5,
    /// Rosenbrock RODAS4 of Hairer and Wanner: L-stable, stiffly accurate, adaptive 4(3).
    Rodas4,
    /// Rosenbrock RODAS5 of Di Marzo: L-stable, stiffly accurate, adaptive 5(4).
    Rodas5,
    /// TR-BDF2 (Bank et al., Hosea-Shampine): L-stable ESDIRK, adaptive order 2 with a
    /// third-order error estimate.
    Trbdf2,
    /// ESDIRK3(2)4L\[2\]SA of Kennedy and Carpenter: L-stable, stiffly accurate, adaptive
    /// 3(2), simplified Newton.
    Esdirk34,
    /// Implicit trapezoidal rule (Crank-Nicolson), A-stable, order 2, fixed step.
    Trapezoid,
    /// Implicit midpoint rule, A-stable and symplectic, order 2, fixed step.
    Midpoint,
    /// Velocity Verlet, symplectic, order 2, fixed step; undamped mechanical systems only.
    Verlet,
    /// Zero-order-hold step map `x <- e^{A h} x + Gamma`; linear, autonomous systems only.
    Exact,
}

impl Method {
    /// Every method, in the order `bgsim methods` lists them.
    pub const ALL: [Method; 11] = [
        Method::Rk4,
        Method::Dopri5,
        Method::Radau5,
        Method::Rodas4,
        Method::Rodas5,
        Method::Trbdf2,
        Method::Esdirk34,
        Method::Trapezoid,
        Method::Midpoint,
        Method::Verlet,
        Method::Exact,
    ];

    /// The method a caller gets when it does not choose: stiff-safe and adaptive.
    pub const DEFAULT: Method = Method::Rodas4;

    /// The method's name as on the command line (`"rk4"`, `"dopri5"`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Dopri5 => "dopri5",
            Method::Radau5 => "radau5",
            Method::Rodas4 => "rodas4",
            Method::Rodas5 => "rodas5",
            Method::Trbdf2 => "trbdf2",
            Method::Esdirk34 => "esdirk34",
            Method::Trapezoid => "trapezoid",
            Method::Midpoint => "midpoint",
            Method::Verlet => "verlet",
            Method::Exact => "exact",
        }
    }

    /// For explicit methods, the length of the stability interval on the axis that limits it,
    /// `c` in `h * rho(J) < c`: rk4 2.785 (negative real axis; 2.828 on the imaginary axis),
    /// dopri5 3.3, verlet 2 (on the imaginary axis, `h omega < 2`). `None` for implicit
    /// methods and `exact`, which have no step limit.
    pub const fn stability_limit(self) -> Option<f64> {
        match self {
            Method::Rk4 => Some(2.785),
            Method::Dopri5 => Some(3.3),
            Method::Verlet => Some(2.0),
            _ => None,
        }
    }

    /// Whether the method chooses its own steps from `rtol` and `atol`.
    pub const fn is_adaptive(self) -> bool {
        matches!(
            self,
            Method::Dopri5
                | Method::Radau5
                | Method::Rodas4
                | Method::Rodas5
                | Method::Trbdf2
                | Method::Esdirk34
        )
    }

    /// Whether the method uses the Jacobian (and an LU factorization).
    pub const fn uses_jacobian(self) -> bool {
        matches!(
            self,
            Method::Radau5
                | Method::Rodas4
                | Method::Rodas5
                | Method::Trbdf2
                | Method::Esdirk34
                | Method::Trapezoid
                | Method::Midpoint
                | Method::Exact
        )
    }

    /// The number of `f64` workspace entries [`integrate`] needs for `n` states and a
    /// Jacobian with `nnz` structural nonzeros ([`System::jacobian_nnz`]).
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl::integrate::Method;
    ///
    /// // The paper's pad: 56 states; a workspace for any method fits in a static array.
    /// let most = Method::ALL.iter().map(|m| m.workspace_len(56, 56 * 56)).max().unwrap();
    /// assert!(most < 40_000);
    /// ```
    pub const fn workspace_len(self, n: usize, nnz: usize) -> usize {
        // Adaptive methods also need two vectors for the initial step size estimate.
        match self {
            Method::Rk4 => explicit::Rk4::workspace_len(n) + stability::workspace_len(n, nnz),
            Method::Dopri5 => 2 * n + explicit::Dopri5::workspace_len(n),
            Method::Radau5 => 2 * n + radau::Radau5::workspace_len(n, nnz),
            Method::Rodas4 => {
                2 * n + rosenbrock::Rosenbrock::workspace_len(&rosenbrock::RODAS4, n, nnz)
            }
            Method::Rodas5 => {
                2 * n + rosenbrock::Rosenbrock::workspace_len(&rosenbrock::RODAS5, n, nnz)
            }
            Method::Trbdf2 => 2 * n + esdirk::Esdirk::workspace_len(&esdirk::TRBDF2, n, nnz),
            Method::Esdirk34 => 2 * n + esdirk::Esdirk::workspace_len(&esdirk::ESDIRK34, n, nnz),
            Method::Trapezoid | Method::Midpoint => implicit::Implicit::workspace_len(n, nnz),
            Method::Verlet => verlet::Verlet::workspace_len(n) + stability::workspace_len(n, nnz),
            Method::Exact => exact::Exact::workspace_len(n, nnz),
        }
    }

    /// The number of `usize` workspace entries (LU pivots) [`integrate`] needs for `n` states.
    pub const fn index_workspace_len(self, n: usize) -> usize {
        match self {
            Method::Rk4 | Method::Dopri5 | Method::Verlet => 0,
            Method::Radau5 => radau::Radau5::index_workspace_len(n),
            Method::Rodas4 => rosenbrock::Rosenbrock::<6>::index_workspace_len(n),
            Method::Rodas5 => rosenbrock::Rosenbrock::<8>::index_workspace_len(n),
            Method::Trbdf2 | Method::Esdirk34 => esdirk::Esdirk::index_workspace_len(n),
            Method::Trapezoid | Method::Midpoint => implicit::Implicit::index_workspace_len(n),
            Method::Exact => exact::Exact::index_workspace_len(n),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A method name that [`Method::from_str`] does not know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownMethod;

impl fmt::Display for UnknownMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown method; expected one of:")?;
        for m in Method::ALL {
            write!(f, " {}", m.name())?;
        }
        Ok(())
    }
}

impl core::error::Error for UnknownMethod {}

impl FromStr for Method {
    type Err = UnknownMethod;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or(UnknownMethod)
    }
}

/// Tolerances and step controls. Fixed-step methods read only `h`; adaptive ones all but `h`.
///
/// # Example
///
/// ```
/// use bgdsl::integrate::Options;
///
/// let atol = [1e-9, 1e-6];
/// let opts = Options { rtol: 1e-8, atol_per_state: Some(&atol), ..Options::default() };
/// assert_eq!(opts.max_steps, Options::default().max_steps);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options<'a> {
    /// Relative tolerance of adaptive methods (and of the Newton iteration of implicit ones).
    pub rtol: f64,
    /// Absolute tolerance, the same for every state.
    pub atol: f64,
    /// Per-state absolute tolerances (length `n`); overrides `atol` when given.
    pub atol_per_state: Option<&'a [f64]>,
    /// Step of fixed-step methods; `None` steps at the output interval. `exact` always steps
    /// at the output interval.
    pub h: Option<f64>,
    /// Initial step of adaptive methods; `None` estimates one.
    pub h0: Option<f64>,
    /// Largest step of adaptive methods; `None` for no limit but the horizon.
    pub h_max: Option<f64>,
    /// Most steps (accepted and rejected) an adaptive method may attempt.
    pub max_steps: usize,
}

impl Options<'_> {
    /// The defaults: `rtol = 1e-6`, `atol = 1e-9`, estimated initial step, no step limit,
    /// 100 000 steps.
    pub const DEFAULT: Options<'static> = Options {
        rtol: 1e-6,
        atol: 1e-9,
        atol_per_state: None,
        h: None,
        h0: None,
        h_max: None,
        max_steps: 100_000,
    };
}

impl Default for Options<'_> {
    fn default() -> Self {
        Options::DEFAULT
    }
}

/// Work done by one call of [`integrate`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Steps taken (fixed-step methods) or accepted (adaptive ones).
    pub accepted: usize,
    /// Steps rejected by the error control (for `esdirk34` and `trbdf2` also steps whose
    /// Newton iteration failed to converge with a fresh Jacobian).
    pub rejected: usize,
    /// Evaluations of the derivative `f`.
    pub f_evals: usize,
    /// Evaluations of the Jacobian.
    pub jac_evals: usize,
    /// LU factorizations (of an iteration matrix, or the Padé denominator of `exact`).
    pub lu_decomps: usize,
}

/// The output times `t_k = t0 + k dt`, `k = 0 ..= n`.
///
/// # Example
///
/// ```
/// use bgdsl::integrate::Grid;
///
/// let g = Grid::up_to(0.0, 10.0, 0.1);
/// assert_eq!(g.n, 100);
/// assert_eq!(g.time(3), 3.0 * 0.1); // a product, not 0.1 + 0.1 + 0.1
/// assert_eq!(g.time(g.n), 10.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Start time (first sample: the initial state).
    pub t0: f64,
    /// Output interval.
    pub dt: f64,
    /// Number of intervals; there are `n + 1` samples.
    pub n: usize,
}

impl Grid {
    /// The grid `t0, t0 + dt, ..., t0 + n dt`.
    pub const fn new(t0: f64, dt: f64, n: usize) -> Self {
        Grid { t0, dt, n }
    }

    /// The grid from `t0` to about `t_end` with interval `dt`: `n = round((t_end - t0) / dt)`,
    /// as the CLI's rows (DESIGN §5).
    pub fn up_to(t0: f64, t_end: f64, dt: f64) -> Self {
        let n = libm::round((t_end - t0) / dt);
        let n = if n.is_finite() && n > 0.0 {
            n as usize
        } else {
            0
        };
        Grid { t0, dt, n }
    }

    /// Sample time `k`: `t0 + k dt`.
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.dt
    }
}

/// Integrates `sys` with `method` from the state in `x` over `grid`, calling
/// `on_sample(t, x)` at every output time (the first call is the initial state), and leaves
/// the final state in `x`.
///
/// `u` holds the constant inputs ([`System::n_inputs`] entries). `work` needs
/// [`Method::workspace_len`] entries and `iwork` [`Method::index_workspace_len`]; longer is
/// fine. Returns the work done, or an [`Error`] (the samples already delivered stay valid, and
/// `x` holds the last state reached on the grid or by an accepted step).
///
/// # Panics
///
/// When `x`, `u` or `opts.atol_per_state` has the wrong length (a programmer error).
///
/// # Example
///
/// ```
/// use bgdsl::integrate::{integrate, Grid, Method, Options};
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
/// #     fn derivative(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
/// #     fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
/// #     fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 { 0.0 }
/// #     fn jacobian_rows(&self) -> &[usize] { &[0] }
/// #     fn jacobian_cols(&self) -> &[usize] { &[0] }
/// #     fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], v: &mut [f64]) { v[0] = -1.0; }
/// #     fn is_linear(&self) -> bool { true }
/// #     fn is_autonomous(&self) -> bool { true }
/// # }
/// // dx/dt = -x with classical RK4 at h = 0.01, samples every 0.5 s up to 2 s.
/// let mut x = [1.0];
/// let mut work = [0.0; Method::Rk4.workspace_len(1, 1)];
/// let opts = Options { h: Some(0.01), ..Options::default() };
/// let mut samples = 0;
/// let stats = integrate(&Decay, Method::Rk4, &mut x, &[], &Grid::new(0.0, 0.5, 4), &opts,
///     &mut work, &mut [], |_, _| samples += 1)
///     .unwrap();
/// assert_eq!(samples, 5);
/// assert_eq!(stats.accepted, 200);
/// assert!((x[0] - (-2.0f64).exp()).abs() < 1e-9);
/// ```
pub fn integrate<S, F>(
    sys: &S,
    method: Method,
    x: &mut [f64],
    u: &[f64],
    grid: &Grid,
    opts: &Options<'_>,
    work: &mut [f64],
    iwork: &mut [usize],
    mut on_sample: F,
) -> Result<Stats, Error>
where
    S: System + ?Sized,
    F: FnMut(f64, &[f64]),
{
    let n = sys.n_states();
    assert_eq!(x.len(), n, "integrate: x must have n_states entries");
    assert_eq!(
        u.len(),
        sys.n_inputs(),
        "integrate: u must have n_inputs entries"
    );
    if let Some(a) = opts.atol_per_state {
        assert_eq!(
            a.len(),
            n,
            "integrate: atol_per_state must have n_states entries"
        );
    }
    check_arguments(method, grid, opts)?;
    let nnz = sys.jacobian_nnz();
    let needed = method.workspace_len(n, nnz);
    if work.len() < needed {
        return Err(Error::WorkspaceTooSmall {
            needed,
            got: work.len(),
        });
    }
    let ineeded = method.index_workspace_len(n);
    if iwork.len() < ineeded {
        return Err(Error::IndexWorkspaceTooSmall {
            needed: ineeded,
            got: iwork.len(),
        });
    }
    if !linalg::all_finite(x) {
        return Err(Error::NonFinite { t: grid.t0 });
    }

    let mut cx = Ctx::new(sys, u, opts);
    let mut w = Carve::new(work);
    let mut iw = Carve::new(iwork);
    let h = opts.h.unwrap_or(grid.dt);
    let on = &mut on_sample;
    match method {
        Method::Rk4 => {
            stability::check(
                sys,
                method,
                h,
                u,
                w.take(stability::workspace_len(n, sys.jacobian_nnz())),
            )?;
            let mut s = explicit::Rk4::new(n, &mut w);
            driver::run_fixed(&mut cx, &mut s, grid, h, x, on)?;
        }
        Method::Dopri5 => {
            let scratch = w.take(2 * n);
            let mut s = explicit::Dopri5::new(n, &mut w);
            driver::run_adaptive(&mut cx, &mut s, grid, opts, x, scratch, on)?;
        }
        Method::Radau5 => {
            let scratch = w.take(2 * n);
            let mut s = radau::Radau5::new(sys, n, &mut w, &mut iw);
            driver::run_adaptive(&mut cx, &mut s, grid, opts, x, scratch, on)?;
        }
        Method::Rodas4 => {
            let scratch = w.take(2 * n);
            let mut s = rosenbrock::Rosenbrock::new(&rosenbrock::RODAS4, sys, n, &mut w, &mut iw);
            driver::run_adaptive(&mut cx, &mut s, grid, opts, x, scratch, on)?;
        }
        Method::Rodas5 => {
            let scratch = w.take(2 * n);
            let mut s = rosenbrock::Rosenbrock::new(&rosenbrock::RODAS5, sys, n, &mut w, &mut iw);
            driver::run_adaptive(&mut cx, &mut s, grid, opts, x, scratch, on)?;
        }
        Method::Trbdf2 | Method::Esdirk34 => {
            let tab = if method == Method::Trbdf2 {
                &esdirk::TRBDF2
            } else {
                &esdirk::ESDIRK34
            };
            let scratch = w.take(2 * n);
            let mut s = esdirk::Esdirk::new(tab, sys, n, &mut w, &mut iw);
            driver::run_adaptive(&mut cx, &mut s, grid, opts, x, scratch, on)?;
        }
        Method::Trapezoid | Method::Midpoint => {
            let rule = if method == Method::Trapezoid {
                implicit::Rule::Trapezoid
            } else {
                implicit::Rule::Midpoint
            };
            let mut s = implicit::Implicit::new(rule, sys, n, &mut w, &mut iw);
            driver::run_fixed(&mut cx, &mut s, grid, h, x, on)?;
        }
        Method::Verlet => {
            verlet::check(sys)?;
            stability::check(
                sys,
                method,
                h,
                u,
                w.take(stability::workspace_len(n, sys.jacobian_nnz())),
            )?;
            let mut s = verlet::Verlet::new(n, &mut w);
            driver::run_fixed(&mut cx, &mut s, grid, h, x, on)?;
        }
        Method::Exact => {
            exact::check(sys)?;
            let ipart = iw.take(ineeded);
            let mut s = exact::Exact::new(&mut cx, n, grid.dt, &mut w, ipart)?;
            driver::run_fixed(&mut cx, &mut s, grid, grid.dt, x, on)?;
        }
    }
    Ok(cx.stats)
}

/// Rejects grids and options that no method can honour.
fn check_arguments(method: Method, grid: &Grid, opts: &Options<'_>) -> Result<(), Error> {
    let bad = |reason| Err(Error::InvalidArgument { reason });
    if !(grid.dt > 0.0 && grid.dt.is_finite() && grid.t0.is_finite()) {
        return bad("the output interval must be positive and finite");
    }
    if !grid.time(grid.n).is_finite() {
        return bad("the end time must be finite");
    }
    let positive = |v: Option<f64>| v.is_none_or(|v| v > 0.0 && v.is_finite());
    if !positive(opts.h) {
        return bad("the step h must be positive and finite");
    }
    if method.is_adaptive() {
        if !(opts.rtol >= 0.0 && opts.atol >= 0.0 && opts.rtol.is_finite() && opts.atol.is_finite())
        {
            return bad("tolerances must be finite and non-negative");
        }
        if opts.rtol == 0.0 && opts.atol == 0.0 && opts.atol_per_state.is_none() {
            return bad("rtol and atol cannot both be zero");
        }
        if !opts.h_max.is_none_or(|h| h > 0.0) {
            return bad("h_max must be positive");
        }
        if !positive(opts.h0) {
            return bad("h0 must be positive and finite");
        }
    }
    Ok(())
}
