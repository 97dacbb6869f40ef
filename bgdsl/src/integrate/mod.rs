//! Integrators on slices with caller-provided workspace.
//!
//! The stepper, [`Integrator`], drives any [`System`] with any [`Method`]: set the inputs,
//! advance to a time, read the state, as a controller or a co-simulation master does sample
//! by sample; [`integrate`] is the whole-horizon loop over it, handing every sample of a
//! [`Grid`] to a callback. Nothing allocates: the caller provides a [`Workspace`] of
//! [`Method::workspace_len`] floating-point and [`Method::index_workspace_len`] index
//! entries, as a fixed-size [`Storage`] (generated simulators know `N` at compile time), a
//! `static`, or (feature `alloc`) a `WorkspaceBuf`, so one integrator code serves both
//! engines. The same code runs `f32` scenes (`rk4`, `verlet`, `exact`).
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
//! Breakpoints ([`System::breakpoints`], [`Options::breakpoints`]) are where a time function
//! jumps or kinks: every method ends a step exactly on each and restarts there, so a step or
//! pulse input costs neither accuracy nor order. Rosenbrock methods take `∂f/∂t` from
//! [`System::time_derivative`] when the system provides it.
//!
//! Admissible states: a state that violates one of the system's constraints
//! ([`System::violated_constraint`], such as an inverted element's `J <= 0`) is never
//! accepted. Adaptive methods reject the step and retry it at most a quarter as long, and end
//! with [`Error::Inadmissible`] only when the step can shrink no further; fixed-step methods
//! and a violated start return it at once. A system without constraints pays nothing.
//!
//! The output grid: samples at `t = t0 + k dt` for `k = 0 ..= n`, with `t` computed as a
//! product (never accumulated) and the first sample the initial state. Fixed-step methods step
//! at [`Options::h`] (default `dt`) and shorten the last step before each output time and
//! breakpoint so that they land on it exactly; adaptive methods choose their steps and
//! interpolate with their dense output. Failures are [`Error`] values, never panics.
//!
//! # Example
//!
//! ```
//! use bgdsl::integrate::{integrate, Grid, Method, Options, Storage};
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
//! const N: usize = 2;
//! let mut storage: Storage<f64, { Method::Rodas4.workspace_len(N, 2, 0) },
//!     { Method::Rodas4.index_workspace_len(N) }> = Storage::new();
//!
//! let mut x = [1.0, 0.0];
//! let grid = Grid::new(0.0, 0.1, 10); // t = 0, 0.1, ..., 1.0
//! let opts = Options { rtol: 1e-8, atol: 1e-10, ..Options::default() };
//! let mut last = (0.0, 0.0);
//! let stats = integrate(&Oscillator, Method::Rodas4, &grid, &opts, &[], &mut x,
//!     storage.workspace(), |t, x| last = (t, x[0]))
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
mod stepper;
mod tolerance;
mod verlet;

use core::fmt;
use core::str::FromStr;

#[cfg(doc)]
use crate::System;
pub use error::{ConstraintKind, Error, Named};
pub use exact::{
    discretize, discretize_index_workspace_len, discretize_system, discretize_workspace_len,
};
#[cfg(feature = "alloc")]
pub use stepper::WorkspaceBuf;
pub use stepper::{Integrator, Storage, Workspace, integrate};
pub use tolerance::{scaled_atol, scaled_atol_index_workspace_len, scaled_atol_workspace_len};

/// An integration method. The names are those of the CLI's `--method` (CONVENTIONS §5).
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

    /// The factor by which an adaptive method tightens the tolerances it is given before it
    /// controls its local errors, so that its **global** error follows the rtol asked for
    /// (tolerance proportionality: within 10 rtol on the smooth, piecewise and oscillating
    /// scenes of `bgdsl/tests/suite/discontinuities.rs`, at every rtol). RADAU5 does the same
    /// (Hairer's code works to `0.1 rtol^(2/3)`, here its estimate already follows rtol).
    ///
    /// * `trbdf2` is of order 2 and controls the local error of the solution it carries, so
    ///   its global error goes like `tol^(2/3)` (over a fixed stretch of time it takes `~
    ///   tol^(-1/3)` steps, each off by `~ tol`). It works to `tol = 4 rtol^(3/2)` (factor
    ///   `4 sqrt(rtol)`, at most 1), whose `tol^(2/3)` is `2.5 rtol`; the constant 4 puts
    ///   the lightly damped 2-DOF oscillator over four periods, its worst scene, at about 3.5
    ///   rtol (it was 153 rtol at rtol 1e-6 and 1332 rtol at 1e-9 without the map), and the
    ///   RC scenes at about 0.1 rtol. The price is steps: `~ rtol^(-1/2)` of them instead of
    ///   `rtol^(-1/3)` (the oscillator at rtol 1e-9: about 250 000, against 12 799 that were
    ///   1332 rtol off), which is what a second-order method needs to be that accurate; for
    ///   rtol below 1e-6 a higher-order method is far cheaper.
    /// * `esdirk34` carries its third-order solution with a second-order estimate, so its
    ///   error already follows rtol; its phase error over four periods of the oscillator was
    ///   15 to 19 rtol, so it works to `rtol / 4`.
    /// * The others: 1.
    ///
    /// `rtol` and `atol` scale together (their ratio, which decides where the relative
    /// control takes over, is the caller's). With `rtol = 0` the absolute tolerance sets the
    /// scale. The tightened rtol is kept at or above `1e-15`, below which no step in `f64`
    /// can resolve it. Errors reported in units of the tolerance
    /// ([`Error::GlobalErrorTooLarge`]) are in the caller's.
    pub fn tolerance_scale(self, rtol: f64, atol: f64) -> f64 {
        let r = if rtol > 0.0 { rtol } else { atol };
        let s = match self {
            Method::Trbdf2 => (4.0 * libm::sqrt(r)).min(1.0),
            Method::Esdirk34 => 0.25,
            _ => return 1.0,
        };
        if r > 0.0 && r.is_finite() {
            s.max((1e-15 / r).min(1.0))
        } else {
            1.0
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

    /// The number of floating-point workspace entries ([`Workspace::real`]) an
    /// [`Integrator`] (and [`integrate`]) needs for `n` states, a Jacobian with `nnz`
    /// structural nonzeros ([`System::jacobian_nnz`]) and `nu` inputs: the stepper's state,
    /// inputs and last output, and the method's vectors and matrices. `exact` on a scene's
    /// compile-time step map needs only [`Method::exact_map_workspace_len`].
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl::integrate::Method;
    ///
    /// // The paper's pad: 56 states; a workspace for any method fits in a static array.
    /// let most = Method::ALL.iter().map(|m| m.workspace_len(56, 56 * 56, 0)).max().unwrap();
    /// assert!(most < 40_000);
    /// ```
    pub const fn workspace_len(self, n: usize, nnz: usize, nu: usize) -> usize {
        let engine = match self {
            Method::Rk4 | Method::Verlet => stepper::generic_len(self, n, nnz),
            _ => self.engine_len(n, nnz),
        };
        stepper::own_len(n, nu) + engine
    }

    /// The workspace of `exact` on a scene's compile-time step map ([`System::exact_map`]):
    /// no matrix, no index workspace.
    pub const fn exact_map_workspace_len(n: usize, nu: usize) -> usize {
        stepper::own_len(n, nu) + stepper::generic_len(Method::Exact, n, 0)
    }

    /// The `f64` entries of the method's own engine (`driver.rs`); adaptive methods also
    /// need two vectors for the initial step size estimate.
    pub(crate) const fn engine_len(self, n: usize, nnz: usize) -> usize {
        match self {
            Method::Rk4 | Method::Verlet => stepper::generic_len(self, n, nnz),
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
            Method::Exact => exact::Exact::workspace_len(n, nnz),
        }
    }

    /// The number of `usize` workspace entries ([`Workspace::index`], LU pivots) an
    /// [`Integrator`] needs for `n` states.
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

/// Tolerances, step controls and breakpoints: one struct for every method, in `f64` and
/// `f32`. Fixed-step methods read `h`, `h_max` and `breakpoints`; adaptive ones all but `h`.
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
    /// Largest step of every method: adaptive ones never try a longer step, fixed-step ones
    /// take `min(h, h_max)`, and `exact` refuses a map step beyond it. `None`: no limit.
    pub h_max: Option<f64>,
    /// Most steps (accepted and rejected) an adaptive method may attempt in one call of
    /// [`Integrator::advance_to`] or [`Integrator::step`], or in one whole [`integrate`] run.
    pub max_steps: usize,
    /// Breakpoints besides the system's own ([`System::breakpoints`]): sorted, distinct times
    /// at which the caller knows the problem changes (an input-driven scene's switching
    /// times, the rows of an input table). Every method ends a step exactly on each and
    /// restarts there.
    pub breakpoints: &'a [f64],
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
        breakpoints: &[],
    };
}

impl Default for Options<'_> {
    fn default() -> Self {
        Options::DEFAULT
    }
}

/// Work done by an [`Integrator`] so far, or by one call of [`integrate`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Steps taken (fixed-step methods) or accepted (adaptive ones).
    pub accepted: usize,
    /// Steps rejected by the error control (for `esdirk34` and `trbdf2` also steps whose
    /// Newton iteration failed to converge with a fresh Jacobian), and steps refused because
    /// their new state (or a sample interpolated in them) violated an admissibility
    /// constraint ([`System::violated_constraint`]).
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
    /// as the CLI's rows (CONVENTIONS §5).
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
