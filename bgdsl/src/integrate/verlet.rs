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
//! the next step's first kick, so a step costs two evaluations (the step itself is
//! `crate::fixed::verlet_step`, in any precision). This is only correct when the
//! q-rows do not depend on q and the p-rows do not depend on p, which [`check`] verifies on
//! the Jacobian pattern: damping (p depending on p) or a gyrator-like coupling is refused.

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
