//! The default absolute tolerances: one per state, from the scale the state actually reaches.
//!
//! A scene that starts at rest (the paper's) has no scale in `x0`, and displacements and
//! momenta differ by orders of magnitude, so one scalar `atol` is either too loose for one
//! kind of state or needlessly tight for the other. The scale `m_i` of state `i` is the
//! largest `|x_i|` at `t = 0` and at the output times of a coarse pilot run (rodas4 at
//! rtol 1e-3); `M_kind` is the largest scale among states of the same [`StateKind`], so a
//! state that stays near zero is not held to an accuracy far below its siblings'. Then
//! `atol_i = max(rtol, 1e-12) * max(m_i, 1e-3 M_kind, 1e-12)`. When the pilot fails, `m_i =
//! |x0_i|`.

use super::{Grid, Method, Options, Workspace, integrate};
use crate::{StateKind, System};

/// `f64` workspace that [`scaled_atol`] needs for `n` states, `nnz` Jacobian nonzeros and
/// `nu` inputs.
pub const fn scaled_atol_workspace_len(n: usize, nnz: usize, nu: usize) -> usize {
    Method::Rodas4.workspace_len(n, nnz, nu) + n
}

/// Index workspace that [`scaled_atol`] needs for `n` states.
pub const fn scaled_atol_index_workspace_len(n: usize) -> usize {
    Method::Rodas4.index_workspace_len(n)
}

/// Writes the default per-state absolute tolerances for `rtol` into `atol` (see the module
/// documentation for the rule).
///
/// # Panics
/// When `x0` or `atol` does not have `n_states` entries, or a workspace is too short.
pub fn scaled_atol<S: System + ?Sized>(
    sys: &S,
    x0: &[f64],
    u: &[f64],
    grid: &Grid,
    rtol: f64,
    work: &mut [f64],
    iwork: &mut [usize],
    atol: &mut [f64],
) {
    let n = sys.n_states();
    assert!(
        x0.len() == n && atol.len() == n,
        "bgdsl: scaled_atol needs {n} initial values and {n} tolerances"
    );
    let (work, x) = work.split_at_mut(work.len() - n);
    x.copy_from_slice(x0);
    let x0_scale = x0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let pilot = Options {
        rtol: 1e-3,
        atol: 1e-3 * x0_scale.max(1e-6),
        ..Options::DEFAULT
    };
    // `atol` holds the scales while the pilot runs.
    for (m, v) in atol.iter_mut().zip(x0) {
        *m = v.abs();
    }
    let mut seen_finite = true;
    let ok = integrate(
        sys,
        Method::Rodas4,
        grid,
        &pilot,
        u,
        x,
        Workspace::new(work, iwork),
        |_, xs| {
            for (m, v) in atol.iter_mut().zip(xs) {
                *m = m.max(v.abs());
                seen_finite &= v.is_finite();
            }
        },
    )
    .is_ok();
    if !(ok && seen_finite) {
        for (m, v) in atol.iter_mut().zip(x0) {
            *m = v.abs();
        }
    }
    let kind_max = |kind: StateKind, atol: &[f64]| {
        (0..n)
            .filter(|&j| sys.state_kind(j) == kind)
            .fold(0.0f64, |a, j| a.max(atol[j]))
    };
    let (md, mp) = (
        kind_max(StateKind::Displacement, atol),
        kind_max(StateKind::Momentum, atol),
    );
    for (i, a) in atol.iter_mut().enumerate() {
        let k = match sys.state_kind(i) {
            StateKind::Displacement => md,
            StateKind::Momentum => mp,
        };
        *a = rtol.max(1e-12) * a.max(1e-3 * k).max(1e-12);
    }
}
