//! The simplified-Newton iteration's settings, shared by the implicit Runge-Kutta steppers
//! (`esdirk34`, `trbdf2`, `radau5`): how many iterations, when it has converged or diverged,
//! how a stage's iteration ended, and when the stepper re-evaluates its Jacobian.
//!
//! The Jacobian is kept across steps while Newton contracts fast; it is refreshed at
//! the current point after slow convergence (contraction above [`THETA_REFRESH`]), after a
//! Newton failure with an old Jacobian, and before the retry of a rejected step. A linear
//! system's Jacobian is the same everywhere, so it never ages.

/// Most Newton iterations per stage.
pub(crate) const NEWTON_MAX: usize = 10;
/// Newton has converged when the predicted remaining error `eta |delta|` is at most
/// `min(KAPPA_MAX, sqrt(rtol))` in the weighted norm of the tolerances (Hairer's `FNEWT` of
/// RADAU5), so that the iteration error stays well below the local error the estimate sees.
pub(crate) const KAPPA_MAX: f64 = 0.03;
/// A first Newton correction this small (in the weighted norm) ends the iteration without a
/// second one; otherwise at least two iterations measure the contraction factor, which is
/// what decides when a kept Jacobian has gone stale.
pub(crate) const FIRST_CORRECTION_OK: f64 = 1e-5;
/// A contraction factor at or above this is divergence.
pub(crate) const THETA_DIVERGE: f64 = 0.99;
/// Consecutive Newton failures (each with a fresh Jacobian and half the step of the last)
/// after which the integration stops with [`Error::NewtonFailed`](super::Error::NewtonFailed).
pub(crate) const MAX_NEWTON_FAILURES: usize = 20;

/// How a stage's Newton iteration ended.
pub(crate) enum Newton {
    Converged,
    Diverged,
    NonFinite,
}

/// Contraction factor above which the next step refreshes the Jacobian.
pub(crate) const THETA_REFRESH: f64 = 0.1;

#[derive(Clone, Copy, Debug)]
pub(crate) struct JacobianAge {
    /// A Jacobian is held at all.
    valid: bool,
    /// It was evaluated at the current accepted point.
    fresh: bool,
    /// Re-evaluate before the next attempt.
    refresh: bool,
    /// The last attempt was not accepted (so this attempt follows a rejection).
    pending: bool,
    linear: bool,
    /// Slowest contraction in the current step.
    pub theta_max: f64,
}

impl JacobianAge {
    pub const fn new(linear: bool) -> Self {
        JacobianAge {
            valid: false,
            fresh: false,
            refresh: false,
            pending: false,
            linear,
            theta_max: 0.0,
        }
    }

    /// At the start of an integration: nothing is held.
    pub fn start(&mut self) {
        self.valid = false;
        self.fresh = false;
        self.pending = false;
    }

    /// At the start of an attempt: after a rejection, a Jacobian from an earlier point may be
    /// what went wrong.
    pub fn begin_attempt(&mut self) {
        if self.pending && !self.fresh && !self.linear {
            self.refresh = true;
        }
        self.pending = true;
    }

    pub fn needs_evaluation(&self) -> bool {
        !self.valid || self.refresh
    }

    /// The Jacobian was just evaluated at the current point.
    pub fn evaluated(&mut self) {
        self.valid = true;
        self.fresh = true;
        self.refresh = false;
    }

    /// Newton diverged: whether to retry the step with a fresh Jacobian (it was old).
    pub fn retry_after_divergence(&mut self) -> bool {
        if self.fresh {
            return false;
        }
        self.refresh = true;
        true
    }

    /// The step was accepted.
    pub fn accepted(&mut self) {
        self.pending = false;
        if self.theta_max > THETA_REFRESH {
            self.refresh = true;
        }
    }

    /// The state moved on: the Jacobian belongs to the previous point now.
    pub fn committed(&mut self) {
        if !self.linear {
            self.fresh = false;
        }
    }
}
