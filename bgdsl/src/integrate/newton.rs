//! When a simplified-Newton stepper (`esdirk34`, `trbdf2`, `radau5`) re-evaluates its
//! Jacobian. The Jacobian is kept across steps while Newton contracts fast; it is refreshed at
//! the current point after slow convergence (contraction above [`THETA_REFRESH`]), after a
//! Newton failure with an old Jacobian, and before the retry of a rejected step. A linear
//! system's Jacobian is the same everywhere, so it never ages.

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
