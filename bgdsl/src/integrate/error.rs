//! Why an integration stopped early.
//!
//! Every failure a valid input can provoke is a value of [`Error`]; the integrators never panic
//! on it. Each variant carries the data a caller needs to report it or to retry (the time
//! reached, the step size, what was needed).

use core::fmt;

use super::Method;
use crate::{Real, System};

/// An integration that could not be completed.
///
/// # Example
///
/// ```
/// use bgdsl::integrate::{Error, Method};
///
/// let e = Error::NotApplicable { method: Method::Verlet, reason: "damped" };
/// assert_eq!(e.to_string(), "method `verlet` does not apply: damped");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// The state or its derivative became NaN or infinite at (or just after) time `t`.
    NonFinite {
        /// Last time at which the state was finite.
        t: f64,
    },
    /// An adaptive method needed a step below the resolution of `t` (a singularity, a
    /// blow-up, or a problem too stiff for an explicit method).
    StepSizeTooSmall {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// The iteration matrix `I - h gamma J` (or the Padé denominator of `exact`) was singular.
    SingularMatrix {
        /// Time at which the factorization failed.
        t: f64,
    },
    /// The Newton iteration of an implicit method did not converge: at the step size of a
    /// fixed-step method, or (`esdirk34`, `trbdf2`) in 20 consecutive tries with a fresh
    /// Jacobian and halved steps.
    NewtonFailed {
        /// Start of the step that failed.
        t: f64,
    },
    /// A fixed-step explicit method was asked for a step beyond its stability interval: the
    /// result would grow without bound (or, where a law saturates, stay finite and wrong), not
    /// approximate the solution. On a linear system this is known before the first step; on a
    /// nonlinear one it is found from the Jacobian at the state reached (every 64 steps).
    UnstableStep {
        /// The step asked for.
        h: f64,
        /// The largest stable step, `stability_limit / rho(J)`.
        limit: f64,
        /// The time of the state whose Jacobian gave `rho(J)` (the start on a linear system).
        t: f64,
    },
    /// An adaptive method used up [`Options::max_steps`](super::Options::max_steps).
    MaxSteps {
        /// Time reached.
        t: f64,
        /// Steps attempted (accepted and rejected).
        steps: usize,
    },
    /// The estimated global error of a method whose step control holds only the local error
    /// (`trbdf2`: the error of each step, propagated with the step's linearization and
    /// summed) exceeded a fixed multiple of the tolerance: the local errors accumulate over
    /// many steps, as on a long undamped oscillation, and the result would be off by far more
    /// than the tolerance asks.
    GlobalErrorTooLarge {
        /// The method.
        method: Method,
        /// Time reached.
        t: f64,
        /// The estimate's weighted RMS norm, in units of the tolerance (a step is accepted
        /// when its local error is at most 1).
        estimate: f64,
    },
    /// The method cannot integrate this system (e.g. `verlet` on a damped scene, `exact` on a
    /// nonlinear one).
    NotApplicable {
        /// The method asked for.
        method: Method,
        /// What the system lacks.
        reason: &'static str,
    },
    /// The `f64` workspace is shorter than [`Method::workspace_len`].
    WorkspaceTooSmall {
        /// Entries needed.
        needed: usize,
        /// Entries given.
        got: usize,
    },
    /// The index workspace is shorter than [`Method::index_workspace_len`].
    IndexWorkspaceTooSmall {
        /// Entries needed.
        needed: usize,
        /// Entries given.
        got: usize,
    },
    /// An option or the output grid is out of range (a non-positive step, a NaN tolerance).
    InvalidArgument {
        /// Which argument and why.
        reason: &'static str,
    },
    /// The state left the model's domain: a step (or the initial state) violated admissibility
    /// constraint `constraint` ([`System::violated_constraint`](crate::System::violated_constraint):
    /// an element inverted, `J <= 0`; a contact gap closed, `gap <= 0`). Such a state is never
    /// accepted: an adaptive method rejects the step and retries it 4 times smaller, and ends
    /// the run with this error only when the step can no longer shrink (the solution itself
    /// leaves the domain); a fixed-step method returns it at once. Name the constraint with
    /// [`System::constraint_name`](crate::System::constraint_name).
    Inadmissible {
        /// The last accepted time (the start time when the initial state violates it).
        t: f64,
        /// The index of the violated constraint.
        constraint: usize,
    },
    /// `exact`'s step map for the step `h` failed its a-posteriori check: `Phi` and `Gamma`
    /// must satisfy `A Gamma = (Phi - I) c` and, when `A` is invertible, keep the static
    /// solution `-A^-1 c` fixed; the worst residual, relative to the magnitude of the terms of
    /// its row, exceeded `bound`. The map cannot be trusted to that accuracy (see
    /// docs/INTEGRATORS.md, "How `exact` bounds its error").
    InaccurateStepMap {
        /// The step the map was computed for.
        h: f64,
        /// The worst relative residual.
        residual: f64,
        /// The largest residual accepted.
        bound: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite { t } => write!(f, "state became non-finite after t = {t}"),
            Error::StepSizeTooSmall { t, h } => {
                write!(f, "step size {h} too small at t = {t}")
            }
            Error::SingularMatrix { t } => write!(f, "singular iteration matrix at t = {t}"),
            Error::NewtonFailed { t } => {
                write!(
                    f,
                    "Newton iteration did not converge in the step from t = {t}"
                )
            }
            Error::UnstableStep { h, limit, t } => write!(
                f,
                "the step {h} is beyond the stability limit of this explicit method for this system \
                 at t = {t} (stable below about {limit:.4e}); take a smaller step or a stiff method"
            ),
            Error::MaxSteps { t, steps } => {
                write!(f, "maximum number of steps ({steps}) reached at t = {t}")
            }
            Error::GlobalErrorTooLarge {
                method,
                t,
                estimate,
            } => write!(
                f,
                "the estimated global error of `{}` reached {estimate:.3e} times the tolerance \
                 at t = {t}: its local errors accumulate over many steps (an undamped \
                 oscillation?); a tighter rtol shrinks the error but not below this ratio: \
                 use a higher-order method such as rodas5 or radau5",
                method.name()
            ),
            Error::NotApplicable { method, reason } => {
                write!(f, "method `{}` does not apply: {reason}", method.name())
            }
            Error::WorkspaceTooSmall { needed, got } => {
                write!(
                    f,
                    "workspace too small: {needed} f64 entries needed, {got} given"
                )
            }
            Error::IndexWorkspaceTooSmall { needed, got } => {
                write!(
                    f,
                    "index workspace too small: {needed} entries needed, {got} given"
                )
            }
            Error::InvalidArgument { reason } => write!(f, "invalid argument: {reason}"),
            Error::Inadmissible { t, constraint } => write!(
                f,
                "state leaves the model's domain after t = {t}: constraint #{constraint} is \
                 violated"
            ),
            Error::InaccurateStepMap { h, residual, bound } => write!(
                f,
                "exact: the step map e^(A h) for h = {h} is not accurate: its relative residual \
                 {residual:e} exceeds {bound:e} (use an adaptive method, or a smaller output step)"
            ),
        }
    }
}

impl core::error::Error for Error {}

impl Error {
    /// The error with the system's own names, for a message: an [`Error::Inadmissible`]
    /// names its constraint by [`System::constraint_name`] and says what a violation means
    /// for the usual kinds (`*.J`: an element's area ratio, so the element would invert;
    /// `*.gap`: a contact gap, so it would close); any other error displays as itself.
    ///
    /// # Example
    ///
    /// ```
    /// use bgdsl::integrate::Error;
    /// # use bgdsl::{StateKind, System};
    /// # struct Pad;
    /// # impl System for Pad {
    /// #     fn n_states(&self) -> usize { 1 }
    /// #     fn n_inputs(&self) -> usize { 0 }
    /// #     fn n_outputs(&self) -> usize { 0 }
    /// #     fn state_name(&self, _i: usize) -> &str { "x" }
    /// #     fn state_kind(&self, _i: usize) -> StateKind { StateKind::Displacement }
    /// #     fn output_name(&self, _i: usize) -> &str { "" }
    /// #     fn initial_state(&self, x0: &mut [f64]) { x0[0] = 0.0; }
    /// #     fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], dx: &mut [f64]) { dx[0] = 0.0; }
    /// #     fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
    /// #     fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 { 0.0 }
    /// #     fn jacobian_rows(&self) -> &[usize] { &[] }
    /// #     fn jacobian_cols(&self) -> &[usize] { &[] }
    /// #     fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], _v: &mut [f64]) {}
    /// #     fn n_constraints(&self) -> usize { 2 }
    /// #     fn constraint_name(&self, k: usize) -> &str { ["pad.e17.J", "tip.gap"][k] }
    /// # }
    /// let e = Error::Inadmissible { t: 0.5, constraint: 0 };
    /// assert_eq!(
    ///     e.named(&Pad).to_string(),
    ///     "element pad.e17 would invert (J <= 0) after t = 0.5 (constraint pad.e17.J)"
    /// );
    /// let e = Error::Inadmissible { t: 0.5, constraint: 1 };
    /// assert_eq!(
    ///     e.named(&Pad).to_string(),
    ///     "contact tip would close (gap <= 0) after t = 0.5 (constraint tip.gap)"
    /// );
    /// ```
    pub fn named<'a, T: Real, S: System<T> + ?Sized>(self, sys: &'a S) -> Named<'a> {
        let constraint = match self {
            Error::Inadmissible { constraint, .. } if constraint < sys.n_constraints() => {
                Some(sys.constraint_name(constraint))
            }
            _ => None,
        };
        Named {
            error: self,
            constraint,
        }
    }

    /// For an [`Error::Inadmissible`], what its constraint named `name` guards, from the
    /// name's last part.
    pub fn constraint_kind(name: &str) -> ConstraintKind {
        match name.rsplit_once('.') {
            Some((head, "J")) if !head.is_empty() => ConstraintKind::AreaRatio,
            Some((head, "gap")) if !head.is_empty() => ConstraintKind::Gap,
            _ => ConstraintKind::Other,
        }
    }
}

/// What an admissibility constraint guards, read from its name ([`Error::constraint_kind`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintKind {
    /// `ELEMENT.J`: an element's area (or volume) ratio, `J > 0`: the element would invert.
    AreaRatio,
    /// `CONTACT.gap`: a contact gap, `gap > 0`: the bodies would interpenetrate.
    Gap,
    /// Any other name.
    Other,
}

/// An [`Error`] with the system's names ([`Error::named`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Named<'a> {
    /// The error.
    pub error: Error,
    /// The name of the violated constraint of an [`Error::Inadmissible`].
    pub constraint: Option<&'a str>,
}

impl fmt::Display for Named<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.error, self.constraint) {
            (Error::Inadmissible { t, .. }, Some(name)) => {
                let head = name.rsplit_once('.').map_or(name, |(h, _)| h);
                match Error::constraint_kind(name) {
                    ConstraintKind::AreaRatio => write!(
                        f,
                        "element {head} would invert (J <= 0) after t = {t} (constraint {name})"
                    ),
                    ConstraintKind::Gap => write!(
                        f,
                        "contact {head} would close (gap <= 0) after t = {t} (constraint {name})"
                    ),
                    ConstraintKind::Other => write!(
                        f,
                        "state leaves the model's domain after t = {t}: constraint {name} is \
                         violated"
                    ),
                }
            }
            (e, _) => e.fmt(f),
        }
    }
}
