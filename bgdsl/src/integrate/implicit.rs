//! The implicit, A-stable, second-order fixed-step methods `trapezoid` and `midpoint`.
//!
//! Both reduce to the same nonlinear problem, `y = b + (h/2) f(tau, y)`:
//!
//! * trapezoid: `b = x + (h/2) f(t, x)`, `tau = t + h`, and the new state is `y`;
//! * implicit midpoint: `b = x`, `tau = t + h/2`, and the new state is `2 y - x`.
//!
//! It is solved by Newton's method with the iteration matrix `I - (h/2) J`. For a linear
//! system the Jacobian is constant and one Newton step is exact, so the method factors
//! `I - (h/2) J` once per distinct step length (the fixed-step driver uses at most two: the
//! regular step and the shortened step before an output time) and reuses it for the whole
//! run. For a nonlinear system `J` is evaluated and factored at the start of each step and
//! re-evaluated once at the current iterate if the simplified Newton iteration stalls.

use super::driver::{Carve, Ctx, FixedStep};
use super::{Error, linalg};
use crate::System;

/// Which of the two methods.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Rule {
    Trapezoid,
    Midpoint,
}

/// A factored iteration matrix and the step size it belongs to.
struct Factor<'w> {
    lu: &'w mut [f64],
    piv: &'w mut [usize],
    h: f64,
}

/// Newton iterations before the Jacobian is refreshed, and in all.
const NEWTON_REFRESH: usize = 8;
const NEWTON_MAX: usize = 16;
/// The Newton correction must be this small in the weighted norm of the tolerances: well below
/// the user's tolerance, so that the fixed-step method's own error dominates.
const NEWTON_TOL: f64 = 1e-3;

pub(crate) struct Implicit<'w> {
    rule: Rule,
    n: usize,
    linear: bool,
    vals: &'w mut [f64],
    jac: &'w mut [f64],
    /// Two slots: the regular step and the shortened one (linear systems keep both).
    slots: [Factor<'w>; 2],
    jac_current: bool,
    b: &'w mut [f64],
    y: &'w mut [f64],
    fy: &'w mut [f64],
    delta: &'w mut [f64],
}

impl<'w> Implicit<'w> {
    pub const fn workspace_len(n: usize, nnz: usize) -> usize {
        nnz + 3 * n * n + 4 * n
    }

    pub const fn index_workspace_len(n: usize) -> usize {
        2 * n
    }

    pub fn new<S: System + ?Sized>(
        rule: Rule,
        sys: &S,
        n: usize,
        work: &mut Carve<'w, f64>,
        iwork: &mut Carve<'w, usize>,
    ) -> Self {
        Implicit {
            rule,
            n,
            linear: sys.is_linear(),
            vals: work.take(sys.jacobian_nnz()),
            jac: work.take(n * n),
            slots: core::array::from_fn(|_| Factor {
                lu: work.take(n * n),
                piv: iwork.take(n),
                h: f64::NAN,
            }),
            jac_current: false,
            b: work.take(n),
            y: work.take(n),
            fy: work.take(n),
            delta: work.take(n),
        }
    }

    /// Returns the slot holding the factorization of `I - (h/2) J` for this `h`, factoring it
    /// if needed.
    fn factor_for<S: System + ?Sized>(
        &mut self,
        cx: &mut Ctx<'_, S>,
        t: f64,
        h: f64,
    ) -> Result<usize, Error> {
        if let Some(i) = self.slots.iter().position(|s| s.h == h) {
            return Ok(i);
        }
        // The first slot keeps the first step size seen (the regular one); others go to the
        // second slot.
        let i = if self.slots[0].h.is_nan() { 0 } else { 1 };
        let slot = &mut self.slots[i];
        linalg::shifted(self.n, 1.0, 0.5 * h, self.jac, slot.lu);
        cx.stats.lu_decomps += 1;
        if !linalg::lu_factor(self.n, slot.lu, slot.piv) {
            slot.h = f64::NAN;
            return Err(Error::SingularMatrix { t });
        }
        slot.h = h;
        Ok(i)
    }

    fn invalidate_factors(&mut self) {
        for s in &mut self.slots {
            s.h = f64::NAN;
        }
    }

    /// The residual `r = y - b - (h/2) f(tau, y)` goes to `delta`, then the Newton correction.
    fn newton_step<S: System + ?Sized>(
        &mut self,
        cx: &mut Ctx<'_, S>,
        slot: usize,
        tau: f64,
        h: f64,
    ) {
        cx.f(tau, self.y, self.fy);
        for i in 0..self.n {
            self.delta[i] = self.y[i] - self.b[i] - 0.5 * h * self.fy[i];
        }
        let s = &self.slots[slot];
        linalg::lu_solve(self.n, s.lu, s.piv, self.delta);
        for i in 0..self.n {
            self.y[i] -= self.delta[i];
        }
    }
}

impl<S: System + ?Sized> FixedStep<S> for Implicit<'_> {
    fn step(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &mut [f64]) -> Result<(), Error> {
        let n = self.n;
        let tau = match self.rule {
            Rule::Trapezoid => {
                cx.f(t, x, self.fy);
                for i in 0..n {
                    self.b[i] = x[i] + 0.5 * h * self.fy[i];
                }
                t + h
            }
            Rule::Midpoint => {
                self.b.copy_from_slice(x);
                t + 0.5 * h
            }
        };
        if !self.linear || !self.jac_current {
            cx.jacobian(t, x, self.vals, self.jac);
            self.jac_current = true;
            self.invalidate_factors();
        }
        let mut slot = self.factor_for(cx, t, h)?;
        self.y.copy_from_slice(x);
        if self.linear {
            // Newton's method is exact for an affine f.
            self.newton_step(cx, slot, tau, h);
        } else {
            let mut converged = false;
            for iter in 0..NEWTON_MAX {
                if iter == NEWTON_REFRESH {
                    cx.jacobian(tau, self.y, self.vals, self.jac);
                    self.invalidate_factors();
                    slot = self.factor_for(cx, t, h)?;
                }
                self.newton_step(cx, slot, tau, h);
                let norm = cx.err_norm(self.delta, x, self.y);
                if !norm.is_finite() {
                    return Err(Error::NonFinite { t });
                }
                if norm <= NEWTON_TOL {
                    converged = true;
                    break;
                }
            }
            if !converged {
                return Err(Error::NewtonFailed { t });
            }
        }
        match self.rule {
            Rule::Trapezoid => x.copy_from_slice(self.y),
            Rule::Midpoint => {
                for i in 0..n {
                    x[i] = 2.0 * self.y[i] - x[i];
                }
            }
        }
        Ok(())
    }
}
