//! The interface between a simulator (generated or run-time) and the integrators.
//!
//! Everything is on slices so that the same integrator code runs on the fixed-size arrays of a
//! generated scene and on the run-time-sized vectors of the run-time twin. Slice lengths are a
//! contract: `x` and `dx` have [`System::n_states`] entries, `u` has [`System::n_inputs`],
//! `y` has [`System::n_outputs`], Jacobian values have [`System::jacobian_nnz`]. Passing
//! other lengths is a programmer error and panics with a message.
//!
//! The trait is generic over the scene's floating-point type `T` ([`Real`], `f64` by
//! default): the integrators of [`crate::integrate`] drive `System<f64>` with every method
//! and any `System<T>` with `rk4`, `verlet` and `exact`. A scene generated in `f32`
//! implements both, `System<f64>` by rounding its arguments to `f32` and widening its results.

use crate::Real;

/// What a state variable is physically; integrators such as velocity Verlet need to know
/// which states are generalized displacements and which are momenta.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StateKind {
    /// The integrated flow of a C element or C-field port (a displacement or charge).
    Displacement,
    /// The integrated effort of an I element or I-field port (a momentum or flux linkage).
    Momentum,
}

/// A first-order model `dx/dt = f(t, x, u)` with outputs, stored energy and a sparse Jacobian.
///
/// # Example
///
/// ```
/// use bgdsl::{StateKind, System};
///
/// /// dx/dt = -x, written by hand.
/// struct Decay;
/// impl System for Decay {
///     fn n_states(&self) -> usize { 1 }
///     fn n_inputs(&self) -> usize { 0 }
///     fn n_outputs(&self) -> usize { 1 }
///     fn state_name(&self, _i: usize) -> &str { "x" }
///     fn state_kind(&self, _i: usize) -> StateKind { StateKind::Displacement }
///     fn output_name(&self, _i: usize) -> &str { "x" }
///     fn initial_state(&self, x0: &mut [f64]) { x0[0] = 1.0; }
///     fn derivative(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
///     fn outputs(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) { y[0] = x[0]; }
///     fn energy(&self, _t: f64, x: &[f64], _u: &[f64]) -> f64 { 0.5 * x[0] * x[0] }
///     fn jacobian_rows(&self) -> &[usize] { &[0] }
///     fn jacobian_cols(&self) -> &[usize] { &[0] }
///     fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], values: &mut [f64]) { values[0] = -1.0; }
/// }
/// let mut dx = [0.0];
/// Decay.derivative(0.0, &[2.0], &[], &mut dx);
/// assert_eq!(dx, [-2.0]);
/// ```
pub trait System<T: Real = f64> {
    /// Number of states `N`.
    fn n_states(&self) -> usize;
    /// Number of inputs `NU`.
    fn n_inputs(&self) -> usize;
    /// Number of outputs.
    fn n_outputs(&self) -> usize;
    /// Name of state `i`, e.g. `"spring.q"`.
    fn state_name(&self, i: usize) -> &str;
    /// Whether state `i` is a displacement (C) or a momentum (I).
    fn state_kind(&self, i: usize) -> StateKind;
    /// Name of output `i`, as declared (`"r4.ux"`, `"energy"`).
    fn output_name(&self, i: usize) -> &str;
    /// Writes the scene's initial state.
    fn initial_state(&self, x0: &mut [T]);
    /// Writes `dx = f(t, x, u)`.
    fn derivative(&self, t: T, x: &[T], u: &[T], dx: &mut [T]);
    /// Writes the declared outputs.
    fn outputs(&self, t: T, x: &[T], u: &[T], y: &mut [T]);
    /// Stored energy (kinetic and potential) in joules.
    fn energy(&self, t: T, x: &[T], u: &[T]) -> T;
    /// Row indices of the structurally nonzero Jacobian entries `df_i/dx_j`, row-major.
    fn jacobian_rows(&self) -> &[usize];
    /// Column indices matching [`System::jacobian_rows`].
    fn jacobian_cols(&self) -> &[usize];
    /// Number of structurally nonzero Jacobian entries.
    fn jacobian_nnz(&self) -> usize {
        self.jacobian_rows().len()
    }
    /// Writes the Jacobian values in the order of the pattern.
    fn jacobian(&self, t: T, x: &[T], u: &[T], values: &mut [T]);
    /// True when `f` is affine in `x` and `u` with constant coefficients (`dx = A x + B u + c(t)`).
    fn is_linear(&self) -> bool {
        false
    }
    /// True when `f` does not depend on `t` explicitly (no ramp or sine loads; steps at
    /// `t = 0` count as constant).
    fn is_autonomous(&self) -> bool {
        false
    }
    /// The sorted, distinct times at which `f` jumps or has a kink in `t` (the switching
    /// times of `step`, `pulse`, `ramp` and any other piecewise time function), so that an
    /// integrator can end a step exactly on each and restart there. Empty for a scene whose
    /// time dependence is smooth (or absent). Generated scenes return their `BREAKPOINTS`.
    fn breakpoints(&self) -> &[f64] {
        &[]
    }
    /// Writes `dfdt = ∂f/∂t (t, x, u)`, the explicit time derivative (for a piecewise time
    /// function, that of the piece that holds on `[t, next breakpoint)`: the right-hand
    /// derivative), and returns `true`. The default writes nothing and returns `false`: the
    /// system does not provide it, and an integrator that needs it (Rosenbrock methods on a
    /// non-autonomous system) approximates it by a one-sided difference inside the step.
    fn time_derivative(&self, _t: T, _x: &[T], _u: &[T], _dfdt: &mut [T]) -> bool {
        false
    }
    /// A bound on the spectral radius of the Jacobian, when the compiler could derive one
    /// (in `f64` whatever `T` is: it serves step-size checks).
    fn spectral_radius_bound(&self) -> Option<f64> {
        None
    }
    /// Number of admissibility constraints `g_k(t, x, u) > 0`: conditions outside of which the
    /// model has no meaning (a hyperelastic element's area ratio `J`, a contact gap). A state
    /// that violates one is not a state of the model; the integrators never accept it. Zero
    /// (the default) for a scene whose every state is admissible.
    fn n_constraints(&self) -> usize {
        0
    }
    /// Name of constraint `k` (`"pad.e17.J"`), for error messages.
    fn constraint_name(&self, _k: usize) -> &str {
        ""
    }
    /// The first constraint that `(t, x, u)` violates (`g_k <= 0`, or `g_k` not finite), or
    /// `None` when the state is admissible. The default: every state is.
    fn violated_constraint(&self, _t: T, _x: &[T], _u: &[T]) -> Option<usize> {
        None
    }
    /// For a linear, autonomous scene with a declared output step: its zero-order-hold step
    /// map computed at compile time, so the `exact` method needs no matrix exponential.
    fn exact_map(&self) -> Option<ExactMap<'_, T>> {
        None
    }
}

/// The step map `x(t + h) = Phi x(t) + Gamma_u u + gamma` of a linear, autonomous scene with
/// inputs held over the step (zero-order hold). The matrices are column-major, the layout of
/// the vectorized column form of the step (`x <- gamma + sum_j x_j Phi[:, j]`), which sums each
/// row in the same order as a row-by-row dot product.
#[derive(Clone, Copy, Debug)]
pub struct ExactMap<'a, T = f64> {
    /// The step `h` the map is for.
    pub h: T,
    /// `Phi = e^{A h}`, column-major (`phi_cols[j * n + i] = Phi[i][j]`), `n * n`.
    pub phi_cols: &'a [T],
    /// `gamma = (integral_0^h e^{A s} ds) c`, `n`.
    pub gamma: &'a [T],
    /// `Gamma_u = (integral_0^h e^{A s} ds) B`, column-major (`gamma_u_cols[k * n + i]`),
    /// `n * nu`.
    pub gamma_u_cols: &'a [T],
}
