//! `verlet`: velocity Verlet (Störmer-Verlet with synchronised momenta), symplectic and of
//! order 2, for undamped mechanical scenes `dq/dt = g(p)`, `dp/dt = F(t, q)`.
//!
//! One step is a half kick, a drift and a half kick:
//!
//! ```text
//! p+ = p_n + (h/2) F(t_n, q_n)
//! q_{n+1} = q_n + h g(p+)
//! p_{n+1} = p+ + (h/2) F(t_{n+1}, q_{n+1})
//! ```
//!
//! The System offers only the full derivative, so `g(p+)` is read from the q-rows of
//! `f(q_n, p+)` and `F(q_{n+1})` from the p-rows of `f(q_{n+1}, p+)`; the latter is kept for
//! the next step's first kick, so a step costs two evaluations. This is only correct when the
//! q-rows do not depend on q and the p-rows do not depend on p, which [`check`] verifies on
//! the Jacobian pattern: damping (p depending on p) or a gyrator-like coupling is refused.

use super::driver::{Carve, Ctx, FixedStep};
use super::{Error, Method};
use crate::{Real, StateKind, System};

/// Checks that the system is separable in the sense above.
pub(crate) fn check<T: Real, S: System<T> + ?Sized>(sys: &S) -> Result<(), Error> {
    let not_applicable = |reason| Error::NotApplicable {
        method: Method::Verlet,
        reason,
    };
    for (&r, &c) in sys.jacobian_rows().iter().zip(sys.jacobian_cols()) {
        match (sys.state_kind(r), sys.state_kind(c)) {
            (StateKind::Displacement, StateKind::Displacement) => {
                return Err(not_applicable(
                    "a displacement derivative depends on a displacement",
                ));
            }
            (StateKind::Momentum, StateKind::Momentum) => {
                return Err(not_applicable(
                    "a momentum derivative depends on a momentum (damping)",
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

pub(crate) struct Verlet<'w> {
    /// `f` at the current point; its p-rows are `F(q_n)` when `cached`.
    f: &'w mut [f64],
    cached: bool,
}

impl<'w> Verlet<'w> {
    pub const fn workspace_len(n: usize) -> usize {
        n
    }

    pub fn new(n: usize, work: &mut Carve<'w, f64>) -> Self {
        Verlet {
            f: work.take(n),
            cached: false,
        }
    }
}

impl<S: System + ?Sized> FixedStep<S> for Verlet<'_> {
    fn step(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &mut [f64]) -> Result<(), Error> {
        let sys = cx.sys;
        crate::fixed::verlet_step(
            |t, x, dx| cx.f(t, x, dx),
            |i| sys.state_kind(i),
            t,
            h,
            x,
            self.f,
            &mut self.cached,
        );
        Ok(())
    }
}
