//! The resumable stepper, [`Integrator`], and the whole-horizon loop over it, [`integrate`].
//!
//! A method only knows how to take one step (`driver.rs`); the stepper owns everything
//! between steps, so that one code serves a whole-horizon run and a controller that calls it
//! sample by sample with new inputs:
//!
//! * the state, the inputs and the time reached, in caller-provided storage ([`Workspace`]);
//! * the step size controller, the Jacobian and the factorization, kept from call to call;
//! * breakpoints ([`System::breakpoints`] and [`Options::breakpoints`]): every method ends a
//!   step exactly on each and restarts there (a new first step for adaptive methods, a split
//!   step for fixed-step ones), and no stage of a step that ends on a breakpoint looks past
//!   it: `f` is evaluated at the breakpoint's left limit there, as a time function has
//!   already switched at the breakpoint itself;
//! * output: adaptive methods may step past a requested time and interpolate back with their
//!   dense output; fixed-step methods always land on it.
//!
//! Time is `f64` whatever the scene's precision `T`: a step's times are computed in `f64` and
//! rounded once when `f` is called, so sample times stay exact products in long runs.
//!
//! The adaptive and implicit methods run in `f64` only; with `T = f32` the stepper offers
//! `rk4`, `verlet` and `exact` (the scene's compile-time step map), and the others are
//! [`Error::NotApplicable`]. Those three are also written without panic paths on valid
//! input: the `f32` firmware loop links with an undefined panic handler (`probe/`).

use core::marker::PhantomData;

use super::driver::{self, Adaptive, Carve, Ctx, FixedStep};
use super::{
    Error, Grid, Method, Options, Stats, esdirk, exact, explicit, implicit, radau, rosenbrock,
    stability, verlet,
};
use crate::{ExactMap, Real, StateKind, System};

/// Caller-provided storage for an [`Integrator`]: `real` holds the state, the inputs and the
/// method's vectors and matrices ([`Method::workspace_len`] entries), `index` the pivots of
/// its LU factorizations ([`Method::index_workspace_len`]). Longer slices are fine.
///
/// Any storage works: a local or `static` [`Storage`] array of a size known at compile time
/// (generated scenes know `N`, `NU` and `JAC_NNZ` as constants), or, with the `alloc` feature,
/// a `WorkspaceBuf`.
///
/// # Example
///
/// ```
/// use bgdsl::integrate::{Method, Workspace};
///
/// let mut real = [0.0; Method::Rk4.workspace_len(2, 3, 0)];
/// let ws = Workspace::new(&mut real, &mut []);
/// assert_eq!(ws.real.len(), 14);
/// ```
#[derive(Debug)]
pub struct Workspace<'w, T = f64> {
    /// The floating-point part.
    pub real: &'w mut [T],
    /// The index part (LU pivots).
    pub index: &'w mut [usize],
}

impl<'w, T> Workspace<'w, T> {
    /// A workspace on the two slices.
    pub fn new(real: &'w mut [T], index: &'w mut [usize]) -> Self {
        Workspace { real, index }
    }
}

/// Storage of a size fixed at compile time: `R` floating-point and `I` index entries, with a
/// `const` constructor, so that it can live on the stack, in a `static` cell or in a struct
/// of the firmware.
///
/// # Example
///
/// ```
/// use bgdsl::integrate::{Method, Storage};
///
/// // A 2-state scene with 3 Jacobian nonzeros and one input, stepped with rodas4.
/// const R: usize = Method::Rodas4.workspace_len(2, 3, 1);
/// const I: usize = Method::Rodas4.index_workspace_len(2);
/// let mut storage: Storage<f64, R, I> = Storage::new();
/// let ws = storage.workspace();
/// assert_eq!((ws.real.len(), ws.index.len()), (R, I));
/// ```
#[derive(Clone, Debug)]
pub struct Storage<T, const R: usize, const I: usize> {
    real: [T; R],
    index: [usize; I],
}

impl<T: Real, const R: usize, const I: usize> Storage<T, R, I> {
    /// Zeroed storage.
    pub const fn new() -> Self {
        Storage {
            real: [T::ZERO; R],
            index: [0; I],
        }
    }

    /// The storage as a [`Workspace`].
    pub fn workspace(&mut self) -> Workspace<'_, T> {
        Workspace {
            real: &mut self.real,
            index: &mut self.index,
        }
    }
}

impl<T: Real, const R: usize, const I: usize> Default for Storage<T, R, I> {
    fn default() -> Self {
        Self::new()
    }
}

/// Heap storage sized for a method and a system (feature `alloc`).
///
/// # Example
///
/// ```
/// # #[cfg(feature = "alloc")] {
/// use bgdsl::integrate::{Method, WorkspaceBuf};
///
/// let mut buf = WorkspaceBuf::<f64>::new(Method::Rodas5, 56, 286, 0);
/// assert_eq!(buf.workspace().real.len(), Method::Rodas5.workspace_len(56, 286, 0));
/// # }
/// ```
#[cfg(feature = "alloc")]
#[derive(Clone, Debug)]
pub struct WorkspaceBuf<T = f64> {
    real: alloc::vec::Vec<T>,
    index: alloc::vec::Vec<usize>,
}

#[cfg(feature = "alloc")]
impl<T: Real> WorkspaceBuf<T> {
    /// Storage for `method` on `n` states, `nnz` Jacobian nonzeros and `nu` inputs.
    pub fn new(method: Method, n: usize, nnz: usize, nu: usize) -> Self {
        WorkspaceBuf {
            real: alloc::vec![T::ZERO; method.workspace_len(n, nnz, nu)],
            index: alloc::vec![0; method.index_workspace_len(n)],
        }
    }

    /// Storage for `method` on `sys`.
    pub fn for_system<S: System<T> + ?Sized>(method: Method, sys: &S) -> Self {
        Self::new(method, sys.n_states(), sys.jacobian_nnz(), sys.n_inputs())
    }

    /// The storage as a [`Workspace`].
    pub fn workspace(&mut self) -> Workspace<'_, T> {
        Workspace {
            real: &mut self.real,
            index: &mut self.index,
        }
    }
}

/// The `T` entries the stepper keeps for itself: the inputs `u`, the state `x` at the time
/// reached, and the last output (the state a change of inputs restarts from).
pub(crate) const fn own_len(n: usize, nu: usize) -> usize {
    nu + 2 * n
}

/// The `T` entries of the three methods that run in any precision.
pub(crate) const fn generic_len(method: Method, n: usize, nnz: usize) -> usize {
    let guard = stability::workspace_len(n, nnz);
    match method {
        Method::Rk4 => max(5 * n, guard),
        Method::Verlet => max(n, guard),
        // gamma (with the inputs folded in) and a product.
        _ => 2 * n,
    }
}

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// The method's engine in any precision (its vectors are carved from the stepper's own
/// storage at every step, so that their lengths are the scene's constants) or in `f64`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Rk4,
    Verlet,
    /// `exact` on the scene's compile-time step map.
    ExactMap,
    /// Any method on the `f64` engines of `driver.rs`.
    Wide,
}

/// The `f64` engines.
enum WideEngine<'w> {
    Dopri5(explicit::Dopri5<'w>),
    Radau5(radau::Radau5<'w>),
    Rodas4(rosenbrock::Rosenbrock<'w, 6>),
    Rodas5(rosenbrock::Rosenbrock<'w, 8>),
    Esdirk(esdirk::Esdirk<'w>),
    Implicit(implicit::Implicit<'w>),
    Exact(exact::Exact<'w>),
}

impl WideEngine<'_> {
    fn adaptive<Y: System + ?Sized>(&mut self) -> Option<&mut dyn Adaptive<Y>> {
        Some(match self {
            WideEngine::Dopri5(e) => e,
            WideEngine::Radau5(e) => e,
            WideEngine::Rodas4(e) => e,
            WideEngine::Rodas5(e) => e,
            WideEngine::Esdirk(e) => e,
            WideEngine::Implicit(_) | WideEngine::Exact(_) => return None,
        })
    }
}

/// A system of any precision seen as `System<f64>`, for the `f64` engines. Only ever built
/// with `T = f64`, where every conversion below is the identity; with another `T` the slices
/// do not convert and `f` reads NaN (unreachable: the stepper refuses the `f64` engines
/// first).
struct Wide<'s, S: ?Sized, T> {
    sys: &'s S,
    _t: PhantomData<T>,
}

impl<'s, S: System<T> + ?Sized, T: Real> Wide<'s, S, T> {
    fn new(sys: &'s S) -> Self {
        Wide {
            sys,
            _t: PhantomData,
        }
    }
}

impl<S: System<T> + ?Sized, T: Real> System<f64> for Wide<'_, S, T> {
    fn n_states(&self) -> usize {
        self.sys.n_states()
    }
    fn n_inputs(&self) -> usize {
        self.sys.n_inputs()
    }
    fn n_outputs(&self) -> usize {
        self.sys.n_outputs()
    }
    fn state_name(&self, i: usize) -> &str {
        self.sys.state_name(i)
    }
    fn state_kind(&self, i: usize) -> StateKind {
        self.sys.state_kind(i)
    }
    fn output_name(&self, i: usize) -> &str {
        self.sys.output_name(i)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        match T::from_f64_slice_mut(x0) {
            Some(x0) => self.sys.initial_state(x0),
            None => x0.fill(f64::NAN),
        }
    }
    fn derivative(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        if let (Some(x), Some(u)) = (T::from_f64_slice(x), T::from_f64_slice(u))
            && let Some(d) = T::from_f64_slice_mut(dx)
        {
            self.sys.derivative(T::from_f64(t), x, u, d);
            return;
        }
        dx.fill(f64::NAN);
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        if let (Some(x), Some(u)) = (T::from_f64_slice(x), T::from_f64_slice(u))
            && let Some(y1) = T::from_f64_slice_mut(y)
        {
            self.sys.outputs(T::from_f64(t), x, u, y1);
            return;
        }
        y.fill(f64::NAN);
    }
    fn energy(&self, t: f64, x: &[f64], u: &[f64]) -> f64 {
        match (T::from_f64_slice(x), T::from_f64_slice(u)) {
            (Some(x), Some(u)) => self.sys.energy(T::from_f64(t), x, u).to_f64(),
            _ => f64::NAN,
        }
    }
    fn jacobian_rows(&self) -> &[usize] {
        self.sys.jacobian_rows()
    }
    fn jacobian_cols(&self) -> &[usize] {
        self.sys.jacobian_cols()
    }
    fn jacobian_nnz(&self) -> usize {
        self.sys.jacobian_nnz()
    }
    fn jacobian(&self, t: f64, x: &[f64], u: &[f64], values: &mut [f64]) {
        if let (Some(x), Some(u)) = (T::from_f64_slice(x), T::from_f64_slice(u))
            && let Some(v) = T::from_f64_slice_mut(values)
        {
            self.sys.jacobian(T::from_f64(t), x, u, v);
            return;
        }
        values.fill(f64::NAN);
    }
    fn is_linear(&self) -> bool {
        self.sys.is_linear()
    }
    fn is_autonomous(&self) -> bool {
        self.sys.is_autonomous()
    }
    fn breakpoints(&self) -> &[f64] {
        self.sys.breakpoints()
    }
    fn time_derivative(&self, t: f64, x: &[f64], u: &[f64], dfdt: &mut [f64]) -> bool {
        match (
            T::from_f64_slice(x),
            T::from_f64_slice(u),
            T::from_f64_slice_mut(dfdt),
        ) {
            (Some(x), Some(u), Some(d)) => self.sys.time_derivative(T::from_f64(t), x, u, d),
            _ => false,
        }
    }
    fn spectral_radius_bound(&self) -> Option<f64> {
        self.sys.spectral_radius_bound()
    }
    fn n_constraints(&self) -> usize {
        self.sys.n_constraints()
    }
    fn constraint_name(&self, k: usize) -> &str {
        self.sys.constraint_name(k)
    }
    fn violated_constraint(&self, t: f64, x: &[f64], u: &[f64]) -> Option<usize> {
        match (T::from_f64_slice(x), T::from_f64_slice(u)) {
            (Some(x), Some(u)) => self.sys.violated_constraint(T::from_f64(t), x, u),
            // Unreachable (see above): a state that cannot be checked is not admissible.
            _ => (self.sys.n_constraints() > 0).then_some(0),
        }
    }
    fn exact_map(&self) -> Option<ExactMap<'_, f64>> {
        let map = self.sys.exact_map()?;
        Some(ExactMap {
            h: map.h.to_f64(),
            phi_cols: T::as_f64_slice(map.phi_cols)?,
            gamma: T::as_f64_slice(map.gamma)?,
            gamma_u_cols: T::as_f64_slice(map.gamma_u_cols)?,
        })
    }
}

/// The `f64` engine and, for adaptive methods, two vectors for the initial step estimate.
struct WideParts<'w> {
    engine: WideEngine<'w>,
    scratch: &'w mut [f64],
}

/// The state of the step size controller of adaptive methods.
#[derive(Clone, Copy, Debug)]
struct Control {
    /// The next step to try.
    h: f64,
    /// The previous accepted error (PI controller).
    err_old: f64,
    last_rejected: bool,
    nonfinite_trials: usize,
    /// `start` and a new first step are due (at the start, a breakpoint, a change of inputs).
    restart: bool,
    /// An accepted step from `t_prev` to `t` whose end point the engine still holds (not yet
    /// committed), so that dense output can serve any time inside it.
    pending: bool,
    t_prev: f64,
    h_step: f64,
    /// The system has admissibility constraints ([`System::n_constraints`] > 0), read once
    /// at construction: without any, no step checks a candidate state.
    constrained: bool,
    /// The constraint that the last rejected candidate since the last accepted step
    /// violated: what the run reports ([`Error::Inadmissible`]) if the step cannot shrink
    /// further.
    inadmissible: Option<usize>,
}

/// A resumable integration of a [`System`]: set the inputs, advance to a time, read the
/// state; repeat. It keeps the step size, the Jacobian and its factorization from call to
/// call, and restarts its step control only where the problem changes: at a breakpoint, when
/// the inputs change ([`Integrator::set_inputs`]), or when asked ([`Integrator::restart`]).
///
/// It starts at `t = 0` from [`System::initial_state`] with zero inputs;
/// [`Integrator::set_state`] sets another start.
///
/// # Example
///
/// A first-order lag `x' = u - x` driven by a proportional controller every 10 ms:
///
/// ```
/// use bgdsl::integrate::{Integrator, Method, Options, Storage};
/// # use bgdsl::{StateKind, System};
/// # struct Lag;
/// # impl System for Lag {
/// #     fn n_states(&self) -> usize { 1 }
/// #     fn n_inputs(&self) -> usize { 1 }
/// #     fn n_outputs(&self) -> usize { 0 }
/// #     fn state_name(&self, _i: usize) -> &str { "x" }
/// #     fn state_kind(&self, _i: usize) -> StateKind { StateKind::Displacement }
/// #     fn output_name(&self, _i: usize) -> &str { "" }
/// #     fn initial_state(&self, x0: &mut [f64]) { x0[0] = 0.0; }
/// #     fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) { dx[0] = u[0] - x[0]; }
/// #     fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
/// #     fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 { 0.0 }
/// #     fn jacobian_rows(&self) -> &[usize] { &[0] }
/// #     fn jacobian_cols(&self) -> &[usize] { &[0] }
/// #     fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], v: &mut [f64]) { v[0] = -1.0; }
/// #     fn is_linear(&self) -> bool { true }
/// #     fn is_autonomous(&self) -> bool { true }
/// # }
/// let mut storage: Storage<f64, { Method::Rodas4.workspace_len(1, 1, 1) }, 8> = Storage::new();
/// let opts = Options { rtol: 1e-8, atol: 1e-10, ..Options::DEFAULT };
/// let mut sim = Integrator::new(&Lag, Method::Rodas4, &opts, storage.workspace()).unwrap();
/// let mut x = [0.0];
/// for k in 1..=500 {
///     let u = 4.0 * (1.0 - x[0]); // hold x at 1 (with the offset of a P controller)
///     sim.set_inputs(&[u]).unwrap();
///     sim.advance_to(k as f64 * 0.01, &mut x).unwrap();
/// }
/// assert!((x[0] - 0.8).abs() < 1e-6, "{}", x[0]); // 4 (1 - x) = x
/// ```
pub struct Integrator<'a, S: System<T> + ?Sized, T: Real = f64> {
    sys: &'a S,
    method: Method,
    opts: Options<'a>,
    /// [`Method::tolerance_scale`] of `method` at `opts`' tolerances, computed once.
    tol_scale: f64,
    kind: Kind,
    /// `u | x | last output | the generic engine's vectors`.
    own: &'a mut [T],
    wide: Option<WideParts<'a>>,
    n: usize,
    nu: usize,
    /// The time the state `x` is at (for adaptive methods with a pending step: the end of
    /// that step, while `x` still holds its start).
    t: f64,
    /// The time of the last output (`advance_to`, `step`, `set_state`).
    t_out: f64,
    stop: Option<f64>,
    stats: Stats,
    /// Steps attempted since the last public call (for [`Options::max_steps`]).
    steps: usize,
    /// The spectral radius of a linear system, for the stability guard of `rk4`, `verlet`.
    rho: Option<f64>,
    /// Fixed steps left before the guard of a nonlinear system estimates the spectral radius
    /// at the state reached again (0: at the next segment).
    guard_in: usize,
    /// The step of `exact`.
    h_exact: f64,
    verlet_cached: bool,
    ctl: Control,
    /// The state has not yet been checked against the system's constraints since
    /// construction or [`Integrator::set_state`] (checked before the next step, with the
    /// inputs then in use).
    start_unchecked: bool,
}

/// The next breakpoint strictly after `t`, of the system's and the caller's.
fn next_breakpoint(sys_bp: &[f64], user_bp: &[f64], t: f64) -> Option<f64> {
    let after = |l: &[f64]| {
        let i = l.partition_point(|&b| b <= t || b.is_nan());
        l.get(i).copied()
    };
    match (after(sys_bp), after(user_bp)) {
        (Some(a), Some(b)) => Some(if a < b { a } else { b }),
        (a, b) => a.or(b),
    }
}

/// `u | x | last output | rest` of the stepper's own storage; `None` only when the storage
/// is shorter than checked at construction (it is not).
#[allow(clippy::type_complexity)]
#[inline]
fn split_own<T>(
    own: &mut [T],
    n: usize,
    nu: usize,
) -> Option<(&mut [T], &mut [T], &mut [T], &mut [T])> {
    let (u, rest) = own.split_at_mut_checked(nu)?;
    let (x, rest) = rest.split_at_mut_checked(n)?;
    let (xo, rest) = rest.split_at_mut_checked(n)?;
    Some((u, x, xo, rest))
}

/// The steps of a fixed-step segment from `t0` to `end` for a requested step `h`: `m`
/// steps, `m - 1` of `h` and a last one of the returned length (`h` itself when `h` divides
/// the segment up to the rounding of the times, so that one factorization serves all).
/// The segment's length carries the rounding of `t0` and `end`, a few ulps of their
/// magnitude, which must not add a sliver of a step.
pub(crate) fn split_segment(t0: f64, end: f64, h: f64) -> (usize, f64) {
    let seg = end - t0;
    let fuzz = 16.0 * f64::EPSILON * t0.abs().max(end.abs()).max(seg);
    let m = libm::ceil((seg - fuzz) / h).max(1.0);
    // Beyond this many steps per segment the caller asked for something unreasonable; the
    // cast saturates.
    let m = m as usize;
    let last = seg - (m - 1) as f64 * h;
    if (last - h).abs() <= fuzz {
        (m, h)
    } else {
        (m, last)
    }
}

/// `o += col * a`: a function of its own, so that the compiler knows `o` and `col` apart (the
/// workspace and the step map, slices it could not tell from one another inside the step) and
/// vectorizes the loop.
#[inline]
fn column_axpy<T: Real>(o: &mut [T], col: &[T], a: T) {
    for (o, p) in o.iter_mut().zip(col) {
        *o += *p * a;
    }
}

/// `dst = src`, without the panic path of `copy_from_slice` (the lengths are equal).
#[inline]
fn copy<T: Copy>(dst: &mut [T], src: &[T]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s;
    }
}

const BROKEN: Error = Error::InvalidArgument {
    reason: "the integrator's storage is inconsistent",
};

/// Rejects options that no method can honour.
fn check_options(method: Method, opts: &Options<'_>, n: usize) -> Result<(), Error> {
    let bad = |reason| Err(Error::InvalidArgument { reason });
    let positive = |v: Option<f64>| v.is_none_or(|v| v > 0.0 && v.is_finite());
    if !positive(opts.h) {
        return bad("the step h must be positive and finite");
    }
    if !opts.h_max.is_none_or(|h| h > 0.0) {
        return bad("h_max must be positive");
    }
    if opts.atol_per_state.is_some_and(|a| a.len() != n) {
        return bad("atol_per_state must have n_states entries");
    }
    if !opts
        .breakpoints
        .windows(2)
        .all(|w| w[0] < w[1] && w[1].is_finite())
        || opts.breakpoints.first().is_some_and(|b| !b.is_finite())
    {
        return bad("breakpoints must be finite and strictly increasing");
    }
    if method.is_adaptive() {
        if !(opts.rtol >= 0.0 && opts.atol >= 0.0 && opts.rtol.is_finite() && opts.atol.is_finite())
        {
            return bad("tolerances must be finite and non-negative");
        }
        if opts.rtol == 0.0 && opts.atol == 0.0 && opts.atol_per_state.is_none() {
            return bad("rtol and atol cannot both be zero");
        }
        if !positive(opts.h0) {
            return bad("h0 must be positive and finite");
        }
    }
    Ok(())
}

/// The engine for `method`: `exact` runs on the scene's compile-time map when its step
/// `map_h` is the one asked for (`f32` has no other), else on the `f64` engine; `rk4` and
/// `verlet` in any precision. Also the step of `exact`, and an error to report after the
/// storage checks.
fn choose_kind<T: Real>(
    method: Method,
    opts: &Options<'_>,
    map_h: Option<f64>,
) -> (Kind, f64, Option<Error>) {
    let mut h_exact = 0.0;
    let mut refusal = None;
    let kind = match method {
        Method::Rk4 => Kind::Rk4,
        Method::Verlet => Kind::Verlet,
        Method::Exact => {
            // A map for this very step saves the matrix exponential; `f32` has no other.
            let tol = if T::EPSILON.to_f64() > 1e-10 {
                64.0 * T::EPSILON.to_f64()
            } else {
                1e-12
            };
            match (opts.h, map_h) {
                (None, Some(mh)) => {
                    h_exact = mh;
                    Kind::ExactMap
                }
                (Some(h), Some(mh)) if (h - mh).abs() <= tol * h => {
                    h_exact = mh;
                    Kind::ExactMap
                }
                (Some(h), _) => {
                    h_exact = h;
                    Kind::Wide
                }
                (None, None) => {
                    refusal = Some(Error::InvalidArgument {
                        reason: "exact needs a step: Options::h, or a scene with a \
                                 compile-time step map (`sample`)",
                    });
                    Kind::Wide
                }
            }
        }
        _ => Kind::Wide,
    };
    (kind, h_exact, refusal)
}

impl<'a, S: System<T> + ?Sized, T: Real> Integrator<'a, S, T> {
    /// An integrator of `sys` with `method` on the storage `work`, at `t = 0` from the
    /// scene's initial state, with zero inputs.
    ///
    /// `opts.h` is the step of fixed-step methods (`None`: each call of
    /// [`advance_to`](Integrator::advance_to) takes one step, split at breakpoints) and of
    /// `exact` (`None`: the step of the scene's compile-time map). `opts.h_max` bounds the
    /// step of every method (`exact` refuses a map step beyond it).
    ///
    /// # Errors
    ///
    /// [`Error::WorkspaceTooSmall`] / [`Error::IndexWorkspaceTooSmall`] for short storage,
    /// [`Error::InvalidArgument`] for options out of range, [`Error::NotApplicable`] when
    /// the method cannot run the system (`verlet` on a damped scene, `exact` on a nonlinear
    /// one, an implicit or adaptive method in `f32`), [`Error::UnstableStep`] for an explicit
    /// fixed step beyond the stability limit of a linear system (a nonlinear one's is checked
    /// along the run: [`Integrator::advance_to`] returns it).
    pub fn new(
        sys: &'a S,
        method: Method,
        opts: &Options<'a>,
        work: Workspace<'a, T>,
    ) -> Result<Self, Error> {
        let (n, nu, nnz) = (sys.n_states(), sys.n_inputs(), sys.jacobian_nnz());
        check_options(method, opts, n)?;
        let map = if method == Method::Exact {
            sys.exact_map()
        } else {
            None
        };
        let map_h = map
            .filter(|m| {
                m.phi_cols.len() == n * n && m.gamma.len() == n && m.gamma_u_cols.len() == n * nu
            })
            .map(|m| m.h.to_f64());
        // Which engine; an inapplicable method is reported after the storage checks.
        let (kind, h_exact, refusal) = choose_kind::<T>(method, opts, map_h);
        if kind == Kind::Wide && T::from_f64_slice(&[]).is_none() {
            if method == Method::Exact {
                return Err(Error::InvalidArgument {
                    reason: "in f32, exact steps by the scene's compile-time map: the step \
                             (the output interval) must equal its `sample`",
                });
            }
            return Err(Error::NotApplicable {
                method,
                reason: "runs in f64 only: integrate the scene through its System<f64> \
                         implementation, or generate it in f64",
            });
        }
        let own_needed = own_len(n, nu)
            + match kind {
                Kind::Wide => 0,
                _ => generic_len(method, n, nnz),
            };
        let (needed, ineeded) = match kind {
            Kind::Wide => (
                own_needed + method.engine_len(n, nnz),
                method.index_workspace_len(n),
            ),
            _ => (own_needed, 0),
        };
        let Workspace { real, index } = work;
        if real.len() < needed {
            return Err(Error::WorkspaceTooSmall {
                needed,
                got: real.len(),
            });
        }
        if index.len() < ineeded {
            return Err(Error::IndexWorkspaceTooSmall {
                needed: ineeded,
                got: index.len(),
            });
        }
        if let Some(e) = refusal {
            return Err(e);
        }
        if method == Method::Exact && !(sys.is_linear() && sys.is_autonomous()) {
            return Err(Error::NotApplicable {
                method,
                reason: if sys.is_linear() {
                    "the system is not autonomous"
                } else {
                    "the system is not linear"
                },
            });
        }
        if method == Method::Exact && opts.h_max.is_some_and(|hm| h_exact > hm) {
            return Err(Error::InvalidArgument {
                reason: "exact steps by its map's step, which exceeds h_max",
            });
        }
        if method == Method::Verlet {
            verlet::check(sys)?;
        }
        let (own, rest) = real.split_at_mut(own_needed);
        let mut it = Integrator {
            sys,
            method,
            opts: *opts,
            tol_scale: method.tolerance_scale(opts.rtol, opts.atol),
            kind,
            own,
            wide: None,
            n,
            nu,
            t: 0.0,
            t_out: 0.0,
            stop: None,
            stats: Stats::default(),
            steps: 0,
            rho: None,
            guard_in: 0,
            h_exact,
            verlet_cached: false,
            ctl: Control {
                h: 0.0,
                err_old: 1e-4,
                last_rejected: false,
                nonfinite_trials: 0,
                restart: true,
                pending: false,
                t_prev: 0.0,
                h_step: 0.0,
                constrained: sys.n_constraints() > 0,
                inadmissible: None,
            },
            start_unchecked: true,
        };
        let (u, x, xo, scratch) = split_own(it.own, n, nu).ok_or(BROKEN)?;
        u.fill(T::ZERO);
        sys.initial_state(x);
        copy(xo, x);
        if method.stability_limit().is_some() && kind != Kind::Wide && sys.is_linear() {
            it.rho = Some(stability::spectral_radius_of(sys, u, scratch));
        }
        if kind == Kind::Wide {
            let rest = T::as_f64_slice_mut(rest).ok_or(BROKEN)?;
            it.wide = Some(it.build_wide(rest, index)?);
        } else if kind == Kind::ExactMap {
            it.fold_inputs();
        }
        Ok(it)
    }

    /// Builds the `f64` engine on `rest` and `index`.
    fn build_wide(
        &mut self,
        rest: &'a mut [f64],
        index: &'a mut [usize],
    ) -> Result<WideParts<'a>, Error> {
        let (n, method) = (self.n, self.method);
        let wsys = Wide::new(self.sys);
        let mut w = Carve::new(rest);
        let mut iw = Carve::new(index);
        let scratch = w.take(if method.is_adaptive() { 2 * n } else { 0 });
        let engine = match method {
            Method::Dopri5 => WideEngine::Dopri5(explicit::Dopri5::new(n, &mut w)),
            Method::Radau5 => WideEngine::Radau5(radau::Radau5::new(&wsys, n, &mut w, &mut iw)),
            Method::Rodas4 => WideEngine::Rodas4(rosenbrock::Rosenbrock::new(
                &rosenbrock::RODAS4,
                &wsys,
                n,
                &mut w,
                &mut iw,
            )),
            Method::Rodas5 => WideEngine::Rodas5(rosenbrock::Rosenbrock::new(
                &rosenbrock::RODAS5,
                &wsys,
                n,
                &mut w,
                &mut iw,
            )),
            Method::Trbdf2 | Method::Esdirk34 => {
                let tab = if method == Method::Trbdf2 {
                    &esdirk::TRBDF2
                } else {
                    &esdirk::ESDIRK34
                };
                WideEngine::Esdirk(esdirk::Esdirk::new(tab, &wsys, n, &mut w, &mut iw))
            }
            Method::Trapezoid | Method::Midpoint => {
                let rule = if method == Method::Trapezoid {
                    implicit::Rule::Trapezoid
                } else {
                    implicit::Rule::Midpoint
                };
                WideEngine::Implicit(implicit::Implicit::new(rule, &wsys, n, &mut w, &mut iw))
            }
            Method::Exact => {
                let (u, _, _, _) = split_own(self.own, n, self.nu).ok_or(BROKEN)?;
                let u = T::as_f64_slice(u).ok_or(BROKEN)?;
                let mut cx = Ctx::new(&wsys, u, &self.opts, self.tol_scale);
                let e = exact::Exact::new(
                    &mut cx,
                    n,
                    self.h_exact,
                    &mut w,
                    iw.take(exact::Exact::index_workspace_len(n)),
                );
                self.stats.jac_evals += cx.stats.jac_evals;
                self.stats.f_evals += cx.stats.f_evals;
                self.stats.lu_decomps += cx.stats.lu_decomps;
                WideEngine::Exact(e?)
            }
            Method::Rk4 | Method::Verlet => return Err(BROKEN),
        };
        Ok(WideParts { engine, scratch })
    }

    /// `gamma + Gamma_u u` of the compile-time map, into the generic engine's first vector.
    fn fold_inputs(&mut self) {
        let (n, nu) = (self.sys.n_states(), self.sys.n_inputs());
        let Some(map) = self.sys.exact_map() else {
            return;
        };
        let Some((u, _, _, rest)) = split_own(self.own, n, nu) else {
            return;
        };
        let Some((gamma, _)) = rest.split_at_mut_checked(n) else {
            return;
        };
        copy(gamma, map.gamma);
        // Column by column: each `gamma_i` still sums `Gamma_u[i][k] u_k` in the order of `k`.
        if n > 0 {
            for (col, uk) in map.gamma_u_cols.chunks_exact(n).zip(u.iter()) {
                for (g, gu) in gamma.iter_mut().zip(col.iter()) {
                    *g += *gu * *uk;
                }
            }
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The work done so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The time the integration has reached: the last output time, or (adaptive methods)
    /// the end of the last step, which may lie past it.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The inputs in use.
    pub fn inputs(&self) -> &[T] {
        self.own.get(..self.nu).unwrap_or(&[])
    }

    /// Sets the time and the state, and restarts the step control there. A state that
    /// violates a constraint of the system is refused with [`Error::Inadmissible`] before
    /// the next step from it (checked then, with the inputs in use then).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidArgument`] when `x` does not have `n_states` entries or `t` is not
    /// finite, [`Error::NonFinite`] when `x` is not finite.
    pub fn set_state(&mut self, t: f64, x: &[T]) -> Result<(), Error> {
        if x.len() != self.sys.n_states() || !t.is_finite() {
            return Err(Error::InvalidArgument {
                reason: "set_state: x must have n_states entries and t be finite",
            });
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { t });
        }
        let (_, xs, xo, _) =
            split_own(self.own, self.sys.n_states(), self.sys.n_inputs()).ok_or(BROKEN)?;
        copy(xs, x);
        copy(xo, x);
        self.t = t;
        self.t_out = t;
        self.ctl.pending = false;
        self.start_unchecked = true;
        self.restart();
        Ok(())
    }

    /// Sets the inputs (held constant until the next call). When they differ from those in
    /// use, the step control restarts at the last output time: an adaptive method that had
    /// stepped past it goes back to the state it returned there.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidArgument`] when `u` does not have `n_inputs` entries.
    pub fn set_inputs(&mut self, u: &[T]) -> Result<(), Error> {
        if u.len() != self.sys.n_inputs() {
            return Err(Error::InvalidArgument {
                reason: "set_inputs: u must have n_inputs entries",
            });
        }
        let (us, xs, xo, _) =
            split_own(self.own, self.sys.n_states(), self.sys.n_inputs()).ok_or(BROKEN)?;
        if us.iter().zip(u).all(|(a, b)| a == b) {
            return Ok(());
        }
        copy(us, u);
        if self.ctl.pending && self.t > self.t_out {
            // The pending step used the old inputs past the last output: start again there.
            copy(xs, xo);
            self.t = self.t_out;
            self.ctl.pending = false;
        }
        self.restart();
        if self.kind == Kind::ExactMap {
            self.fold_inputs();
        }
        if let Some(WideParts {
            engine: WideEngine::Exact(e),
            ..
        }) = &mut self.wide
        {
            let (u, _, _, _) =
                split_own(self.own, self.sys.n_states(), self.sys.n_inputs()).ok_or(BROKEN)?;
            let u = T::as_f64_slice(u).ok_or(BROKEN)?;
            let wsys = Wide::new(self.sys);
            let mut cx = Ctx::new(&wsys, u, &self.opts, self.tol_scale);
            cx.stats = self.stats;
            let r = e.refresh(&mut cx);
            self.stats = cx.stats;
            r?;
        }
        Ok(())
    }

    /// Restarts the step control at the time reached: adaptive methods take a new first step
    /// (the state is kept); `verlet` re-evaluates `f`.
    pub fn restart(&mut self) {
        self.ctl.restart = true;
        self.verlet_cached = false;
    }

    /// Makes the integration end a step exactly at `t` (once, without a restart), so that
    /// an adaptive method does not step past it: the end of a horizon, or the next sample of
    /// a controller whose inputs will change there. `None` clears it.
    pub fn set_stop_time(&mut self, t: Option<f64>) {
        self.stop = t.filter(|t| t.is_finite());
    }

    /// Advances to `t` and writes the state there into `x`. Adaptive methods may step past
    /// `t` (never past a breakpoint or the stop time) and interpolate; fixed-step methods
    /// land on it, splitting their steps at breakpoints.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidArgument`] when `x` has the wrong length or `t` lies before the last
    /// output, and any failure of the method ([`Error::StepSizeTooSmall`],
    /// [`Error::NonFinite`], [`Error::MaxSteps`], ...); [`Error::Inadmissible`] when the
    /// state would leave the system's domain ([`System::violated_constraint`]): a start
    /// that violates a constraint, a fixed step that would, or an adaptive step that could
    /// not shrink enough to avoid it. After an adaptive method's error the integrator stays
    /// at the last step it completed; after a fixed-step method's `NonFinite` or
    /// `Inadmissible` its state is the refused one ([`set_state`](Integrator::set_state)
    /// to go on).
    pub fn advance_to(&mut self, t: f64, x: &mut [T]) -> Result<(), Error> {
        self.steps = 0;
        self.advance(t, x)
    }

    /// [`advance_to`](Integrator::advance_to) without resetting the step budget.
    fn advance(&mut self, t: f64, x: &mut [T]) -> Result<(), Error> {
        if x.len() != self.sys.n_states() || !t.is_finite() {
            return Err(Error::InvalidArgument {
                reason: "advance_to: x must have n_states entries and t be finite",
            });
        }
        let earliest = if self.ctl.pending {
            self.ctl.t_prev
        } else {
            self.t
        };
        if t < earliest.min(self.t_out) || t < self.t_out {
            return Err(Error::InvalidArgument {
                reason: "advance_to: t lies before the last output",
            });
        }
        self.check_start()?;
        if self.method.is_adaptive() {
            while self.t < t {
                self.adaptive_step()?;
            }
        } else {
            self.advance_fixed(t)?;
        }
        self.output(t, x)?;
        if self.ctl.constrained && self.ctl.pending && t < self.t && self.violates(t, x)? {
            // The dense output between two admissible states left the domain (an
            // interpolant overshoots on a long step near the boundary): step to `t` instead,
            // so that the sample is an accepted, checked state.
            self.step_to_sample(t)?;
            self.output(t, x)?;
        }
        self.t_out = t;
        let (_, _, xo, _) =
            split_own(self.own, self.sys.n_states(), self.sys.n_inputs()).ok_or(BROKEN)?;
        copy(xo, x);
        Ok(())
    }

    /// Takes one step (adaptive methods: one accepted step; fixed-step ones: a step of
    /// `Options::h`, shortened at a breakpoint or the stop time), writes the new state into
    /// `x` and returns the new time.
    ///
    /// # Errors
    ///
    /// As [`advance_to`](Integrator::advance_to); [`Error::InvalidArgument`] for a fixed-step
    /// method without `Options::h`.
    pub fn step(&mut self, x: &mut [T]) -> Result<f64, Error> {
        self.steps = 0;
        if self.method.is_adaptive() {
            if x.len() != self.sys.n_states() {
                return Err(Error::InvalidArgument {
                    reason: "step: x must have n_states entries",
                });
            }
            self.check_start()?;
            self.adaptive_step()?;
            let t = self.t;
            self.advance(t, x)?;
        } else {
            let h = match self.kind {
                Kind::ExactMap => self.h_exact,
                _ if self.method == Method::Exact => self.h_exact,
                _ => self.opts.h.ok_or(Error::InvalidArgument {
                    reason: "step: a fixed-step method needs Options::h (or use advance_to)",
                })?,
            };
            let h = h.min(self.opts.h_max.unwrap_or(f64::INFINITY));
            let mut target = self.t + h;
            if let Some(b) = next_breakpoint(self.sys.breakpoints(), self.opts.breakpoints, self.t)
            {
                target = target.min(b);
            }
            if let Some(s) = self.stop.filter(|&s| s > self.t) {
                target = target.min(s);
            }
            self.advance(target, x)?;
        }
        Ok(self.t)
    }

    /// Writes the solution at `t` into `x` from the dense output of the last accepted step
    /// of an adaptive method, without stepping (`t` in that step, `[t_prev, t_reached]`).
    /// Unlike [`advance_to`](Integrator::advance_to), which steps to `t` instead when the
    /// interpolated state violates a constraint of the system, the dense output is returned
    /// unchecked.
    ///
    /// # Errors
    ///
    /// [`Error::NotApplicable`] for fixed-step methods (they have no dense output),
    /// [`Error::InvalidArgument`] for `t` outside the last step or a wrong-length `x`.
    pub fn interpolate(&mut self, t: f64, x: &mut [T]) -> Result<(), Error> {
        if !self.method.is_adaptive() {
            return Err(Error::NotApplicable {
                method: self.method,
                reason: "a fixed-step method has no dense output",
            });
        }
        let inside = t == self.t || (self.ctl.pending && t >= self.ctl.t_prev && t <= self.t);
        if x.len() != self.sys.n_states() || !inside {
            return Err(Error::InvalidArgument {
                reason: "interpolate: t must lie in the last step, x have n_states entries",
            });
        }
        self.output(t, x)
    }

    /// Integrates over `grid` from the state and time reached (which should be `grid.t0`),
    /// calling `on_sample(t, x)` at every grid time, the first (the current state) included;
    /// leaves the final state in `x`. The whole-horizon form: the step budget
    /// (`Options::max_steps`) holds for the run, and every step ends on the grid's end.
    ///
    /// # Errors
    ///
    /// As [`advance_to`](Integrator::advance_to); the samples already delivered stay valid.
    pub fn run<F: FnMut(f64, &[T])>(
        &mut self,
        grid: &Grid,
        x: &mut [T],
        mut on_sample: F,
    ) -> Result<Stats, Error> {
        self.steps = 0;
        self.set_stop_time(Some(grid.time(grid.n)));
        self.advance(grid.t0, x)?;
        on_sample(grid.t0, x);
        for k in 1..=grid.n {
            let t = grid.time(k);
            self.advance(t, x)?;
            on_sample(t, x);
        }
        Ok(self.stats)
    }

    /// Whether `x` at `t` violates a constraint, with the inputs in use.
    fn violates(&mut self, t: f64, x: &[T]) -> Result<bool, Error> {
        let (n, nu) = (self.sys.n_states(), self.sys.n_inputs());
        let (u, _, _, _) = split_own(self.own, n, nu).ok_or(BROKEN)?;
        Ok(self.sys.violated_constraint(T::from_f64(t), x, u).is_some())
    }

    /// Adaptive methods: drops the pending step (its end stays valid, its dense output at
    /// `t` did not) and steps again from its start to end a step exactly at `t`.
    fn step_to_sample(&mut self, t: f64) -> Result<(), Error> {
        // The state still holds the pending step's start.
        self.ctl.pending = false;
        self.t = self.ctl.t_prev;
        self.stats.accepted = self.stats.accepted.saturating_sub(1);
        self.stats.rejected += 1;
        self.restart();
        let stop = self.stop;
        self.stop = Some(t);
        let mut r = Ok(());
        while self.t < t && r.is_ok() {
            r = self.adaptive_step();
        }
        self.stop = stop.filter(|&s| s > self.t);
        r
    }

    /// [`Error::Inadmissible`] at the time reached when the state set by construction or
    /// [`Integrator::set_state`] violates a constraint of the system (with the inputs in use
    /// now); checked once, before the first step from it.
    fn check_start(&mut self) -> Result<(), Error> {
        if !self.start_unchecked {
            return Ok(());
        }
        if self.ctl.constrained {
            let (n, nu) = (self.sys.n_states(), self.sys.n_inputs());
            let (u, x, _, _) = split_own(self.own, n, nu).ok_or(BROKEN)?;
            if let Some(constraint) = self.sys.violated_constraint(T::from_f64(self.t), x, u) {
                return Err(Error::Inadmissible {
                    t: self.t,
                    constraint,
                });
            }
        }
        self.start_unchecked = false;
        Ok(())
    }

    /// The solution at `t` (reached: `t` at or before the time reached) into `x`.
    fn output(&mut self, t: f64, x: &mut [T]) -> Result<(), Error> {
        let (n, nu) = (self.sys.n_states(), self.sys.n_inputs());
        let (_, xs, _, _) = split_own(self.own, n, nu).ok_or(BROKEN)?;
        if !self.ctl.pending {
            copy(x, xs);
            return Ok(());
        }
        // An adaptive method's accepted step from (t_prev, xs) to self.t.
        let wide = self.wide.as_mut().ok_or(BROKEN)?;
        let eng = wide.engine.adaptive::<Wide<'a, S, T>>().ok_or(BROKEN)?;
        let xs64 = T::as_f64_slice(xs).ok_or(BROKEN)?;
        let x64 = T::as_f64_slice_mut(x).ok_or(BROKEN)?;
        if t == self.t {
            copy(x64, eng.x_new());
        } else {
            let theta = (t - self.ctl.t_prev) / self.ctl.h_step;
            copy(x64, eng.dense(theta, self.ctl.h_step, xs64));
        }
        Ok(())
    }

    /// Fixed-step methods: segments from the time reached to `target`, each ending on a
    /// breakpoint or on `target`, of `m` steps (`m - 1` of `h` and one shorter or equal).
    fn advance_fixed(&mut self, target: f64) -> Result<(), Error> {
        while self.t < target {
            let bp = next_breakpoint(self.sys.breakpoints(), self.opts.breakpoints, self.t);
            let (end, at_bp) = match bp {
                Some(b) if b < target => (b, true),
                Some(b) => (target, b == target),
                None => (target, false),
            };
            let seg = end - self.t;
            let t0 = self.t;
            let ceil = bp.unwrap_or(f64::INFINITY);
            if self.method == Method::Exact {
                // An f32 map's step is the output interval rounded to f32.
                let tol = (64.0 * T::EPSILON.to_f64()).max(1e-9);
                let m = libm::round(seg / self.h_exact);
                if !(m >= 1.0 && (m * self.h_exact - seg).abs() <= tol * seg) {
                    return Err(Error::InvalidArgument {
                        reason: "exact steps by its step: the time asked for must lie a \
                                 whole number of steps ahead",
                    });
                }
                for j in 0..m as usize {
                    self.fixed_step(t0 + j as f64 * self.h_exact, self.h_exact, ceil)?;
                }
            } else {
                let h = self
                    .opts
                    .h
                    .unwrap_or(seg)
                    .min(self.opts.h_max.unwrap_or(f64::INFINITY));
                if let Some(rho) = self.guard_rho()
                    && let Some(limit) = self.method.stability_limit()
                    && h.min(seg) * rho > limit * 1.02
                {
                    return Err(Error::UnstableStep {
                        h: h.min(seg),
                        limit: limit / rho,
                        t: self.t,
                    });
                }
                let (m, h_last) = split_segment(t0, end, h);
                self.guard_in = self.guard_in.saturating_sub(m);
                for j in 0..m {
                    let hj = if j + 1 == m { h_last } else { h };
                    self.fixed_step(t0 + j as f64 * h, hj, ceil)?;
                }
            }
            self.t = end;
            if at_bp {
                self.restart();
            }
        }
        Ok(())
    }

    /// The spectral radius the stability guard holds the next fixed steps to: a linear
    /// system's, estimated once; a nonlinear system's, estimated at the state reached when
    /// [`stability::NONLINEAR_EVERY`] steps have passed since the last estimate (`None`
    /// between, and for methods without a stability limit or on the `f64` engines).
    fn guard_rho(&mut self) -> Option<f64> {
        if self.rho.is_some() || self.method.stability_limit().is_none() {
            return self.rho;
        }
        if !matches!(self.kind, Kind::Rk4 | Kind::Verlet) || self.guard_in > 0 {
            return None;
        }
        let sys = self.sys;
        let (u, x, _, scratch) = split_own(self.own, sys.n_states(), sys.n_inputs())?;
        let rho = stability::spectral_radius_at(sys, T::from_f64(self.t), x, u, scratch);
        // The scratch is verlet's cached acceleration too.
        self.verlet_cached = false;
        self.guard_in = stability::NONLINEAR_EVERY;
        Some(rho)
    }

    /// One fixed step from `t` of `h`, with `f` held below `ceil` (a breakpoint).
    fn fixed_step(&mut self, t: f64, h: f64, ceil: f64) -> Result<(), Error> {
        // The sizes from the system, not from fields: for a generated scene they are
        // constants, so every length below is known to the compiler (no bounds checks, no
        // panic path in the scene's slice-to-array conversions).
        let sys = self.sys;
        let (n, nu) = (sys.n_states(), sys.n_inputs());
        let (u, x, _, rest) = split_own(self.own, n, nu).ok_or(BROKEN)?;
        let ceil_t = if ceil.is_finite() {
            T::from_f64(ceil).next_down()
        } else {
            T::INFINITY
        };
        let constrained = self.ctl.constrained;
        // A constraint violated at a stage where `f` came out non-finite.
        let mut stage_violation = None;
        let f = |tau: T, x: &[T], dx: &mut [T]| {
            // The lengths are the scene's (checked at construction); saying so here, where
            // the optimiser may not see the carving, keeps the scene's slice-to-array
            // conversions free of a panic path.
            let (n, nu) = (sys.n_states(), sys.n_inputs());
            if x.len() == n && dx.len() == n && u.len() == nu {
                let tau = if tau > ceil_t { ceil_t } else { tau };
                sys.derivative(tau, x, u, dx);
                if constrained
                    && stage_violation.is_none()
                    && !dx.iter().all(|v| v.is_finite())
                    && x.iter().all(|v| v.is_finite())
                {
                    stage_violation = sys.violated_constraint(tau, x, u);
                }
            } else {
                dx.fill(T::NAN);
            }
        };
        match self.kind {
            Kind::Rk4 => {
                let (k1, r) = rest.split_at_mut_checked(n).ok_or(BROKEN)?;
                let (k2, r) = r.split_at_mut_checked(n).ok_or(BROKEN)?;
                let (k3, r) = r.split_at_mut_checked(n).ok_or(BROKEN)?;
                let (k4, r) = r.split_at_mut_checked(n).ok_or(BROKEN)?;
                let (tmp, _) = r.split_at_mut_checked(n).ok_or(BROKEN)?;
                let mut k = [k1, k2, k3, k4, tmp];
                crate::fixed::rk4_step(f, T::from_f64(t), T::from_f64(h), x, &mut k);
                self.stats.f_evals += 4;
            }
            Kind::Verlet => {
                let (fbuf, _) = rest.split_at_mut_checked(n).ok_or(BROKEN)?;
                self.stats.f_evals += if self.verlet_cached { 2 } else { 3 };
                crate::fixed::verlet_step(
                    f,
                    |i| sys.state_kind(i),
                    T::from_f64(t),
                    T::from_f64(h),
                    x,
                    fbuf,
                    &mut self.verlet_cached,
                );
            }
            Kind::ExactMap => {
                let map = sys.exact_map().ok_or(BROKEN)?;
                let (gamma, r) = rest.split_at_mut_checked(n).ok_or(BROKEN)?;
                let (tmp, _) = r.split_at_mut_checked(n).ok_or(BROKEN)?;
                // Column axpys: each row sums `gamma_i + Phi_i0 x_0 + Phi_i1 x_1 + ...` in
                // the order of a row-by-row dot product.
                copy(tmp, gamma);
                if n > 0 {
                    for (col, xj) in map.phi_cols.chunks_exact(n).zip(x.iter()) {
                        column_axpy(tmp, col, *xj);
                    }
                }
                copy(x, tmp);
            }
            Kind::Wide => {
                let u = T::as_f64_slice(u).ok_or(BROKEN)?;
                let x = T::as_f64_slice_mut(x).ok_or(BROKEN)?;
                let wsys = Wide::new(sys);
                let mut cx = Ctx::new(&wsys, u, &self.opts, self.tol_scale);
                cx.stats = self.stats;
                cx.constrained = constrained;
                cx.t_ceil = if ceil.is_finite() {
                    ceil.next_down()
                } else {
                    f64::INFINITY
                };
                let r = match self.wide.as_mut().map(|w| &mut w.engine) {
                    Some(WideEngine::Implicit(e)) => e.step(&mut cx, t, h, x),
                    Some(WideEngine::Exact(e)) => e.step(&mut cx, t, h, x),
                    _ => Err(BROKEN),
                };
                self.stats = cx.stats;
                stage_violation = stage_violation.or(cx.stage_violation);
                // A step that failed (Newton, a singular matrix) after `f` went non-finite
                // outside the domain failed because the solution leaves it.
                if let (Err(_), Some(constraint)) = (r, stage_violation) {
                    self.stats.rejected += 1;
                    return Err(Error::Inadmissible { t, constraint });
                }
                r?;
            }
        }
        let (u, x, _, _) = split_own(self.own, n, nu).ok_or(BROKEN)?;
        if constrained {
            // The end of the step, held below the breakpoint as the step's stages were; a
            // non-finite end names the constraint violated where `f` went non-finite.
            let t_new = T::from_f64(t + h);
            let t_new = if t_new > ceil_t { ceil_t } else { t_new };
            let violated = if x.iter().all(|v| v.is_finite()) {
                sys.violated_constraint(t_new, x, u)
            } else {
                stage_violation
            };
            if let Some(constraint) = violated {
                // Never accepted; a fixed step cannot be retried smaller.
                self.stats.rejected += 1;
                return Err(Error::Inadmissible { t, constraint });
            }
        }
        self.stats.accepted += 1;
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { t });
        }
        Ok(())
    }

    /// Adaptive methods: one accepted step from the time reached, ending exactly on the next
    /// breakpoint or stop time when it would reach them.
    fn adaptive_step(&mut self) -> Result<(), Error> {
        let (n, nu, sys) = (self.n, self.nu, self.sys);
        let opts = self.opts;
        let (u, xs, _, _) = split_own(self.own, n, nu).ok_or(BROKEN)?;
        let u = T::as_f64_slice(u).ok_or(BROKEN)?;
        let x = T::as_f64_slice_mut(xs).ok_or(BROKEN)?;
        let wide = self.wide.as_mut().ok_or(BROKEN)?;
        let scratch = &mut *wide.scratch;
        let eng = wide.engine.adaptive::<Wide<'a, S, T>>().ok_or(BROKEN)?;
        let wsys = Wide::new(sys);
        let mut cx = Ctx::new(&wsys, u, &opts, self.tol_scale);
        cx.stats = self.stats;
        cx.constrained = self.ctl.constrained;
        let result = adaptive_attempts(
            eng,
            &mut cx,
            x,
            scratch,
            &mut self.ctl,
            (&mut self.t, &mut self.stop, &mut self.steps),
            sys.breakpoints(),
            &opts,
        );
        self.stats = cx.stats;
        result
    }
}

/// The attempts of one accepted adaptive step from `clock.0` (see
/// `Integrator::adaptive_step`); `clock` is the time reached, the stop time and the step
/// budget used.
fn adaptive_attempts<Y: System + ?Sized>(
    eng: &mut dyn Adaptive<Y>,
    cx: &mut Ctx<'_, Y>,
    x: &mut [f64],
    scratch: &mut [f64],
    ctl: &mut Control,
    clock: (&mut f64, &mut Option<f64>, &mut usize),
    sys_bp: &[f64],
    opts: &Options<'_>,
) -> Result<(), Error> {
    let (now, stop_time, steps) = clock;
    if ctl.pending {
        copy(x, eng.x_new());
        eng.commit();
        ctl.pending = false;
    }
    let h_max = opts.h_max.unwrap_or(f64::INFINITY);
    let order = eng.err_order();
    // PI controller exponents: with q = 5 these are DOPRI5's alpha = 0.17, beta = 0.04.
    let beta = 0.2 / order;
    let alpha = 1.0 / order - 0.75 * beta;
    loop {
        let t = *now;
        let bp = next_breakpoint(sys_bp, opts.breakpoints, t);
        if stop_time.is_some_and(|s| s <= t) {
            *stop_time = None;
        }
        let stop = match (bp, *stop_time) {
            (Some(b), Some(s)) => Some(b.min(s)),
            (b, s) => b.or(s),
        };
        cx.t_ceil = bp.map_or(f64::INFINITY, f64::next_down);
        if let Some(s) = stop {
            // A stop closer than the resolution of t is reached already.
            if s - t <= 16.0 * f64::EPSILON * t.abs().max(s.abs()) {
                *now = s;
                if bp == Some(s) {
                    ctl.restart = true;
                }
                continue;
            }
        }
        if ctl.restart {
            eng.start(cx, t, x)?;
            ctl.h = match opts.h0 {
                Some(h0) => h0,
                None => driver::initial_step(cx, eng.f0(), t, x, scratch, order),
            }
            .min(h_max);
            ctl.err_old = 1e-4;
            ctl.last_rejected = false;
            ctl.nonfinite_trials = 0;
            ctl.inadmissible = None;
            ctl.restart = false;
        }
        if *steps >= opts.max_steps {
            return Err(Error::MaxSteps { t, steps: *steps });
        }
        let mut h = ctl.h;
        // Stretch the step to the stop rather than leave a sliver of a step.
        let remaining = stop.map_or(f64::INFINITY, |s| s - t);
        let last = h >= remaining * (1.0 - 1e-3);
        if last {
            h = remaining;
        }
        let scale = t.abs().max((t + h).abs());
        if !(h > 16.0 * f64::EPSILON * scale && h > f64::MIN_POSITIVE) {
            return Err(step_too_small(ctl, t, h));
        }
        *steps += 1;
        cx.stage_violation = None;
        let err = match eng.attempt(cx, t, h, x) {
            Ok(err) => err,
            Err(e) => {
                // A method that gives up (Newton) after `f` went non-finite outside the
                // domain gives up because the solution leaves it.
                if let Some(constraint) = cx.stage_violation {
                    cx.stats.rejected += 1;
                    return Err(Error::Inadmissible { t, constraint });
                }
                return Err(e);
            }
        };
        let t_new = match (last, stop) {
            (true, Some(s)) => s,
            _ => t + h,
        };
        // A candidate outside the model's domain is never accepted, whatever its error:
        // rejected, and retried at most a quarter as long. A non-finite candidate names no
        // constraint of its own (every check fails on NaN); a trial that went non-finite at
        // a stage outside the domain names the one violated there.
        let violated = if ctl.constrained {
            let x_new = eng.x_new();
            if x_new.iter().all(|v| v.is_finite()) {
                cx.sys.violated_constraint(cx.clamp(t_new), x_new, cx.u)
            } else {
                None
            }
        } else {
            None
        };
        if err <= 1.0 && violated.is_none() {
            eng.accept(cx, t, h, x, t_new);
            ctl.pending = true;
            ctl.t_prev = t;
            ctl.h_step = h;
            *now = t_new;
            cx.stats.accepted += 1;
            eng.check_accepted(t_new)?;
            ctl.nonfinite_trials = 0;
            ctl.inadmissible = None;
            next_step_after_accept(ctl, err, h, (alpha, beta), eng.keeps_steady_h(), h_max);
            if last {
                if bp == Some(t_new) {
                    ctl.restart = true;
                }
                if *stop_time == Some(t_new) {
                    *stop_time = None;
                }
            }
            return Ok(());
        }
        cx.stats.rejected += 1;
        next_step_after_reject(ctl, err, h, alpha, violated.or(cx.stage_violation), t)?;
    }
}

/// Why an adaptive step could no longer shrink at `t`: the candidates left the model's
/// domain (the solution leaves it here, and no step avoids that), every trial went
/// non-finite (the solution leaves the domain where `f` is finite: that, not the symptom),
/// or the step fell below the resolution of `t`.
fn step_too_small(ctl: &Control, t: f64, h: f64) -> Error {
    if let Some(constraint) = ctl.inadmissible {
        return Error::Inadmissible { t, constraint };
    }
    if ctl.nonfinite_trials > 0 {
        return Error::NonFinite { t };
    }
    Error::StepSizeTooSmall { t, h }
}

/// The PI controller's next step after an accepted step of size `h` with error `err`
/// (`exponents`: alpha, beta), at most `h_max`; a method that keeps a steady `h` (one
/// factorization for many steps) keeps it for small growth.
fn next_step_after_accept(
    ctl: &mut Control,
    err: f64,
    h: f64,
    (alpha, beta): (f64, f64),
    keeps_steady_h: bool,
    h_max: f64,
) {
    let mut ratio = driver::SAFETY * libm::pow(err, -alpha) * libm::pow(ctl.err_old, beta);
    ratio = ratio.clamp(driver::RATIO_MIN, driver::RATIO_MAX);
    if ctl.last_rejected {
        ratio = ratio.min(1.0);
    }
    if keeps_steady_h && (1.0..=driver::STEADY_RATIO_MAX).contains(&ratio) {
        ratio = 1.0;
    }
    ctl.err_old = err.max(1e-4);
    ctl.last_rejected = false;
    ctl.h = (h * ratio).min(h_max);
}

/// The next trial after a rejected step of size `h` at `t`: shorter by the error's ratio, at
/// most a quarter as long when the candidate violated constraint `violated`, a quarter after
/// a non-finite trial; too many non-finite trials in a row end the run.
fn next_step_after_reject(
    ctl: &mut Control,
    err: f64,
    h: f64,
    alpha: f64,
    violated: Option<usize>,
    t: f64,
) -> Result<(), Error> {
    ctl.last_rejected = true;
    if let Some(k) = violated {
        ctl.inadmissible = Some(k);
        let ratio = if err.is_finite() && err > 1.0 {
            (driver::SAFETY * libm::pow(err, -alpha)).max(driver::RATIO_MIN)
        } else {
            1.0
        };
        ctl.h = h * ratio.min(driver::INADMISSIBLE_SHRINK);
    } else if err.is_finite() {
        ctl.h = h * (driver::SAFETY * libm::pow(err, -alpha)).max(driver::RATIO_MIN);
    } else {
        ctl.nonfinite_trials += 1;
        if ctl.nonfinite_trials > driver::MAX_NONFINITE_TRIALS {
            return Err(match ctl.inadmissible {
                Some(constraint) => Error::Inadmissible { t, constraint },
                None => Error::NonFinite { t },
            });
        }
        ctl.h = h * 0.25;
    }
    Ok(())
}

/// Integrates `sys` with `method` over `grid` from the state in `x`, with the inputs `u`
/// held constant, calling `on_sample(t, x)` at every grid time (the first call is the
/// initial state), and leaves the final state in `x`: a thin loop over [`Integrator`], the
/// same for `f64` and `f32` scenes.
///
/// Fixed-step methods step at `opts.h` (default: the output interval) and shorten the last
/// step before each output time and breakpoint; `exact` steps at the output interval.
/// Adaptive methods choose their steps and interpolate with their dense output. Returns
/// the work done, or an [`Error`] (the samples already delivered stay valid, and `x` holds
/// the last sample).
///
/// # Example
///
/// ```
/// use bgdsl::integrate::{integrate, Grid, Method, Options, Workspace};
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
/// let mut real = [0.0; Method::Rk4.workspace_len(1, 1, 0)];
/// let opts = Options { h: Some(0.01), ..Options::default() };
/// let mut samples = 0;
/// let stats = integrate(&Decay, Method::Rk4, &Grid::new(0.0, 0.5, 4), &opts, &[], &mut x,
///     Workspace::new(&mut real, &mut []), |_, _| samples += 1)
///     .unwrap();
/// assert_eq!(samples, 5);
/// assert_eq!(stats.accepted, 200);
/// assert!((x[0] - (-2.0f64).exp()).abs() < 1e-9);
/// ```
pub fn integrate<T, S, F>(
    sys: &S,
    method: Method,
    grid: &Grid,
    opts: &Options<'_>,
    u: &[T],
    x: &mut [T],
    work: Workspace<'_, T>,
    on_sample: F,
) -> Result<Stats, Error>
where
    T: Real,
    S: System<T> + ?Sized,
    F: FnMut(f64, &[T]),
{
    let bad = |reason| Err(Error::InvalidArgument { reason });
    if !(grid.dt > 0.0 && grid.dt.is_finite() && grid.t0.is_finite()) {
        return bad("the output interval must be positive and finite");
    }
    if !grid.time(grid.n).is_finite() {
        return bad("the end time must be finite");
    }
    if x.len() != sys.n_states() || u.len() != sys.n_inputs() {
        return bad("x must have n_states entries and u n_inputs");
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFinite { t: grid.t0 });
    }
    // The caller's options as given (exact's step is overridden below).
    check_options(method, opts, sys.n_states())?;
    let mut o = *opts;
    // exact steps at the output interval; other fixed-step methods by default.
    if method == Method::Exact || (!method.is_adaptive() && o.h.is_none()) {
        o.h = Some(grid.dt);
    }
    let mut it = Integrator::new(sys, method, &o, work)?;
    it.set_state(grid.t0, x)?;
    it.set_inputs(u)?;
    it.run(grid, x, on_sample)
}

#[cfg(test)]
mod tests {
    use super::split_segment;

    #[test]
    fn segments_split_into_regular_steps_and_one_short_step() {
        assert_eq!(split_segment(0.0, 0.1, 0.1), (1, 0.1));
        assert_eq!(split_segment(0.0, 0.1, 0.5), (1, 0.1));
        // 0.1 / 0.01 is 10 up to rounding: ten equal steps, not eleven.
        assert_eq!(split_segment(0.0, 0.1, 0.01), (10, 0.01));
        let (m, last) = split_segment(0.0, 0.1, 0.03);
        assert_eq!(m, 4);
        assert!((last - 0.01).abs() < 1e-15);
        // Late in a long run the interval between two grid times is 0.05 only up to the
        // rounding of t: still ten steps of 0.005.
        let (t0, t1) = (39_999.0 * 0.05, 40_000.0 * 0.05);
        assert_eq!(split_segment(t0, t1, 0.005), (10, 0.005));
    }
}
