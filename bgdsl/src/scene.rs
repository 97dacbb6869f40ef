//! The bridge from a generated scene to [`System`]: each scene module of the generator (the
//! [`model!`](crate#example) macro or `bgsim generate`) holds a unit struct `Scene` that
//! implements the small trait [`GeneratedScene`] (its functions on slices); one blanket impl
//! here turns every such scene into a [`System`], so the generated text carries no copy of the
//! `System` methods.

use crate::{ExactMap, Real, StateKind, System};

/// What a generated scene declares that does not depend on its floating-point type: names,
/// kinds, the Jacobian's pattern and the flags the integrators read. A scene module's `INFO`.
#[derive(Clone, Copy, Debug)]
pub struct SceneInfo {
    /// `STATE_NAMES`: the state names, `N` of them.
    pub state_names: &'static [&'static str],
    /// `STATE_KINDS`: whether each state is a displacement or a momentum.
    pub state_kinds: &'static [StateKind],
    /// `INPUT_NAMES`: the input names, `NU` of them.
    pub input_names: &'static [&'static str],
    /// `OUTPUT_NAMES`: the declared outputs' names.
    pub output_names: &'static [&'static str],
    /// `JAC_ROWS`: rows of the Jacobian's nonzeros, row-major.
    pub jac_rows: &'static [usize],
    /// `JAC_COLS`: their columns.
    pub jac_cols: &'static [usize],
    /// `LINEAR`: `dx` is affine in `x` and `u` with constant coefficients.
    pub linear: bool,
    /// `AUTONOMOUS`: `dx` does not depend on `t`.
    pub autonomous: bool,
    /// `SPECTRAL_RADIUS_BOUND`, when the compiler derived one.
    pub spectral_radius_bound: Option<f64>,
    /// `BREAKPOINTS`: the times at which a time function of the scene jumps or kinks.
    pub breakpoints: &'static [f64],
}

/// A generated scene in precision `T`: what its module provides, on slices. Every type that
/// implements it is a [`System<T>`] through the blanket impl below; a scene generated in `f32`
/// implements it for `f32` (its own arithmetic) and for `f64` (rounding to `f32` inside).
///
/// Slice lengths are [`System`]'s contract; a scene's functions panic with a message on a
/// wrong length (a programmer error).
///
/// # Example
///
/// ```
/// use bgdsl::{GeneratedScene, SceneInfo, StateKind, System};
///
/// /// dx/dt = -x, as a generator would write it.
/// struct Decay;
/// impl GeneratedScene for Decay {
///     const INFO: SceneInfo = SceneInfo {
///         state_names: &["x"],
///         state_kinds: &[StateKind::Displacement],
///         input_names: &[],
///         output_names: &["x"],
///         jac_rows: &[0],
///         jac_cols: &[0],
///         linear: true,
///         autonomous: true,
///         spectral_radius_bound: Some(1.0),
///         breakpoints: &[],
///     };
///     fn initial_state(x0: &mut [f64]) { x0[0] = 1.0 }
///     fn derivative(_t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) { dx[0] = -x[0] }
///     fn outputs(_t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) { y[0] = x[0] }
///     fn energy(_t: f64, x: &[f64], _u: &[f64]) -> f64 { 0.5 * x[0] * x[0] }
///     fn jacobian(_t: f64, _x: &[f64], _u: &[f64], jac: &mut [f64]) { jac[0] = -1.0 }
/// }
/// let mut dx = [0.0];
/// Decay.derivative(0.0, &[2.0], &[], &mut dx);
/// assert_eq!((dx, Decay.n_states(), Decay.is_linear()), ([-2.0], 1, true));
/// ```
pub trait GeneratedScene<T: Real = f64> {
    /// The scene's names, pattern and flags.
    const INFO: SceneInfo;
    /// Writes the initial state `X0`.
    fn initial_state(x0: &mut [T]);
    /// Writes `dx = f(t, x, u)`.
    fn derivative(t: T, x: &[T], u: &[T], dx: &mut [T]);
    /// Writes the declared outputs.
    fn outputs(t: T, x: &[T], u: &[T], y: &mut [T]);
    /// The stored energy.
    fn energy(t: T, x: &[T], u: &[T]) -> T;
    /// Writes the Jacobian's nonzeros in the order of `INFO.jac_rows`/`INFO.jac_cols`.
    fn jacobian(t: T, x: &[T], u: &[T], jac: &mut [T]);
    /// Writes `∂f/∂t` and returns `true`; a scene without time terms keeps the default
    /// (`false`, nothing written), as [`System::time_derivative`].
    fn time_derivative(_t: T, _x: &[T], _u: &[T], _dfdt: &mut [T]) -> bool {
        false
    }
    /// The names of the scene's admissibility constraints, as [`System::constraint_name`];
    /// a scene without any (every linear one) keeps the default, none.
    const CONSTRAINT_NAMES: &'static [&'static str] = &[];
    /// The first violated constraint, as [`System::violated_constraint`].
    fn violated_constraint(_t: T, _x: &[T], _u: &[T]) -> Option<usize> {
        None
    }
    /// The compile-time step map, as [`System::exact_map`].
    fn exact_map() -> Option<ExactMap<'static, T>> {
        None
    }
}

impl<T: Real, S: GeneratedScene<T>> System<T> for S {
    fn n_states(&self) -> usize {
        S::INFO.state_names.len()
    }
    fn n_inputs(&self) -> usize {
        S::INFO.input_names.len()
    }
    fn n_outputs(&self) -> usize {
        S::INFO.output_names.len()
    }
    fn state_name(&self, i: usize) -> &str {
        S::INFO.state_names[i]
    }
    fn state_kind(&self, i: usize) -> StateKind {
        S::INFO.state_kinds[i]
    }
    fn output_name(&self, i: usize) -> &str {
        S::INFO.output_names[i]
    }
    fn initial_state(&self, x0: &mut [T]) {
        S::initial_state(x0)
    }
    fn derivative(&self, t: T, x: &[T], u: &[T], dx: &mut [T]) {
        S::derivative(t, x, u, dx)
    }
    fn outputs(&self, t: T, x: &[T], u: &[T], y: &mut [T]) {
        S::outputs(t, x, u, y)
    }
    fn energy(&self, t: T, x: &[T], u: &[T]) -> T {
        S::energy(t, x, u)
    }
    fn jacobian_rows(&self) -> &[usize] {
        S::INFO.jac_rows
    }
    fn jacobian_cols(&self) -> &[usize] {
        S::INFO.jac_cols
    }
    fn jacobian(&self, t: T, x: &[T], u: &[T], values: &mut [T]) {
        S::jacobian(t, x, u, values)
    }
    fn is_linear(&self) -> bool {
        S::INFO.linear
    }
    fn is_autonomous(&self) -> bool {
        S::INFO.autonomous
    }
    fn breakpoints(&self) -> &[f64] {
        S::INFO.breakpoints
    }
    fn time_derivative(&self, t: T, x: &[T], u: &[T], dfdt: &mut [T]) -> bool {
        S::time_derivative(t, x, u, dfdt)
    }
    fn spectral_radius_bound(&self) -> Option<f64> {
        S::INFO.spectral_radius_bound
    }
    fn n_constraints(&self) -> usize {
        S::CONSTRAINT_NAMES.len()
    }
    fn constraint_name(&self, k: usize) -> &str {
        S::CONSTRAINT_NAMES[k]
    }
    fn violated_constraint(&self, t: T, x: &[T], u: &[T]) -> Option<usize> {
        S::violated_constraint(t, x, u)
    }
    fn exact_map(&self) -> Option<ExactMap<'_, T>> {
        S::exact_map()
    }
}

/// A dense `N x N` matrix from a sparse pattern and its values, e.g. a linear scene's state
/// matrix `A` from `JAC_ROWS`, `JAC_COLS` and `A_VALUES` (the generator emits `A` only in that
/// sparse form).
///
/// # Panics
/// When the slices differ in length or an index is not below `N` (a programmer error).
///
/// # Example
///
/// ```
/// let a: [[f64; 2]; 2] = bgdsl::dense(&[0, 1, 1], &[1, 0, 1], &[1.0, -4.0, -0.5]);
/// assert_eq!(a, [[0.0, 1.0], [-4.0, -0.5]]);
/// ```
pub fn dense<T: Real, const N: usize>(rows: &[usize], cols: &[usize], values: &[T]) -> [[T; N]; N] {
    assert!(
        rows.len() == values.len() && cols.len() == values.len(),
        "bgdsl::dense: pattern and values of different lengths"
    );
    let mut a = [[T::from_f64(0.0); N]; N];
    for ((&i, &j), &v) in rows.iter().zip(cols).zip(values) {
        a[i][j] = v;
    }
    a
}

/// Helpers that only generated code calls: slices to the fixed-size arrays of a scene's
/// functions, and the rounding and widening of an `f32` scene run by the `f64` integrators.
/// Not part of the API.
#[doc(hidden)]
pub mod __private {
    /// Views a slice as a fixed-size array: the bridge from [`System`](crate::System)'s slices
    /// to a generated scene's arrays.
    ///
    /// # Panics
    /// When the length is not `N` (a programmer error: the caller passed a wrong-sized buffer).
    #[inline]
    #[track_caller]
    pub fn array<T, const N: usize>(s: &[T]) -> &[T; N] {
        match s.try_into() {
            Ok(a) => a,
            Err(_) => panic!(
                "bgdsl: slice of length {} where the scene needs {}",
                s.len(),
                N
            ),
        }
    }

    /// Views a mutable slice as a fixed-size array; see [`array`].
    #[inline]
    #[track_caller]
    pub fn array_mut<T, const N: usize>(s: &mut [T]) -> &mut [T; N] {
        let len = s.len();
        match s.try_into() {
            Ok(a) => a,
            Err(_) => panic!("bgdsl: slice of length {} where the scene needs {}", len, N),
        }
    }

    /// A state or input of an `f32` scene from the `f64` integrators: each entry rounded to
    /// the nearest `f32`.
    ///
    /// # Panics
    /// When the length is not `N` (a programmer error, as for [`array`]).
    #[inline]
    #[track_caller]
    pub fn narrow<const N: usize>(s: &[f64]) -> [f32; N] {
        let a: &[f64; N] = array(s);
        let mut out = [0.0f32; N];
        for (o, v) in out.iter_mut().zip(a) {
            *o = *v as f32;
        }
        out
    }

    /// The results of an `f32` scene for the `f64` integrators: `dst[i] = src[i]` (exact).
    ///
    /// # Panics
    /// When the lengths differ (a programmer error).
    #[inline]
    #[track_caller]
    pub fn widen(src: &[f32], dst: &mut [f64]) {
        assert_eq!(
            src.len(),
            dst.len(),
            "bgdsl: widening slices of different lengths"
        );
        for (d, s) in dst.iter_mut().zip(src) {
            *d = *s as f64;
        }
    }

    /// Calls a scene function `f(t, x, u, out)` on fixed-size arrays with slices.
    #[inline]
    #[track_caller]
    pub fn apply<T, F, const N: usize, const NU: usize, const K: usize>(
        f: F,
        t: T,
        x: &[T],
        u: &[T],
        out: &mut [T],
    ) where
        F: FnOnce(T, &[T; N], &[T; NU], &mut [T; K]),
    {
        f(t, array(x), array(u), array_mut(out))
    }

    /// Calls a scene function `f(t, x, u) -> T` (the energy) on fixed-size arrays with slices.
    #[inline]
    #[track_caller]
    pub fn apply_scalar<T, F, const N: usize, const NU: usize>(f: F, t: T, x: &[T], u: &[T]) -> T
    where
        F: FnOnce(T, &[T; N], &[T; NU]) -> T,
    {
        f(t, array(x), array(u))
    }

    /// Calls an `f32` scene function `f(t, x, u, out)` for the `f64` integrators: the
    /// arguments rounded to `f32`, the results widened.
    #[inline]
    #[track_caller]
    pub fn narrowed<F, const N: usize, const NU: usize, const K: usize>(
        f: F,
        t: f64,
        x: &[f64],
        u: &[f64],
        out: &mut [f64],
    ) where
        F: FnOnce(f32, &[f32; N], &[f32; NU], &mut [f32; K]),
    {
        let mut o = [0.0f32; K];
        f(t as f32, &narrow(x), &narrow(u), &mut o);
        widen(&o, out)
    }

    /// Calls an `f32` scene function `f(t, x, u) -> f32` (the energy) for the `f64`
    /// integrators.
    #[inline]
    #[track_caller]
    pub fn narrowed_scalar<F, const N: usize, const NU: usize>(
        f: F,
        t: f64,
        x: &[f64],
        u: &[f64],
    ) -> f64
    where
        F: FnOnce(f32, &[f32; N], &[f32; NU]) -> f32,
    {
        f(t as f32, &narrow(x), &narrow(u)) as f64
    }
}
