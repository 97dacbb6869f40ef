//! Reference solutions for the work-precision sweep (CONVENTIONS §6), computed independently of
//! the methods under test where the scene allows it.
//!
//! A linear autonomous scene `x' = A x + c` is solved exactly through the augmented matrix
//! `M = [[A, c], [0, 0]]`: `[x(t); 1] = e^{M t} [x0; 1]`, with `e^{M t}` from nalgebra's
//! scaling-and-squaring Padé exponential (Higham 2005), evaluated afresh at every output time
//! (never as powers of one step map, so no error accumulates; [`LinearExact`], which the
//! stability study shares). An eigen-decomposition would not do: `A` of a damped mechanical scene is not normal. `A` and `c` come from the run-time
//! twin's dense assembly ([`bgdsl_runtime::LinearScene`]), not from generated code and not from
//! the library's `exact` method, against which the result is then checked, as it is against
//! the static deflection `-A^{-1} c` that a damped scene settles to.
//!
//! Any other scene gets a second-opinion reference: `radau5` at `rtol = 1e-13`, checked
//! against `rodas5` at the same tolerance; their disagreement is reported as the floor below
//! which the sweep's errors mean nothing.

use crate::common::{GroupError, LinearExact, default_atol, outputs_of};
use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options, Workspace, integrate};

use crate::run::workspace;

/// The reference outputs at every sample, and how they were obtained and checked.
pub struct Reference {
    /// `outputs[k]` holds the declared outputs at `t_k`.
    pub outputs: Vec<Vec<f64>>,
    /// One line for the report: the method and its checks.
    pub note: String,
}

/// Tolerance of the second-opinion reference for nonlinear or time-dependent scenes.
pub const TIGHT_RTOL: f64 = 1e-13;

/// CONVENTIONS §6's error of `y` against `r`: per output column, the largest `|y - r|` over the
/// samples divided by the largest `|r|` of that column; returns the worst column over all
/// samples and at the final sample (same denominators). Columns whose reference is zero
/// throughout are left out (nothing to be relative to).
pub fn error(y: &[Vec<f64>], r: &[Vec<f64>]) -> (f64, f64) {
    assert_eq!(y.len(), r.len(), "error: trajectories of different lengths");
    let cols = r.first().map_or(0, Vec::len);
    let (mut worst, mut worst_final) = (0.0f64, 0.0f64);
    for j in 0..cols {
        let e = GroupError::new(r, y, &[j]);
        if e.scale == 0.0 {
            continue;
        }
        // A NaN anywhere makes the run worthless; keep it visible.
        if e.max.is_nan() || e.last.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        worst = worst.max(e.max / e.scale);
        worst_final = worst_final.max(e.last / e.scale);
    }
    (worst, worst_final)
}

/// Integrates `sys` with `method` at `rtol` (per-state atol by the library's rule), returning
/// the states at every sample.
fn tight_run(sys: &dyn System, method: Method, grid: &Grid, rtol: f64) -> Result<Vec<f64>, String> {
    let n = sys.n_states();
    let u = vec![0.0; sys.n_inputs()];
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let atol = default_atol(sys, &x, &u, grid, rtol);
    let opts = Options {
        rtol,
        atol_per_state: Some(&atol),
        max_steps: 10_000_000,
        ..Options::DEFAULT
    };
    let (mut work, mut iwork) = workspace(sys, method);
    let mut states = Vec::with_capacity(n * (grid.n + 1));
    integrate(
        sys,
        method,
        grid,
        &opts,
        &u,
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |_, xs| states.extend_from_slice(xs),
    )
    .map_err(|e| format!("{method} at rtol {rtol:e}: {e}"))?;
    Ok(states)
}

/// The exact solution of a linear autonomous scene; `twin` is its run-time assembly, `sys`
/// the system whose outputs are reported (the twin's scene).
pub fn exact(twin: &bgdsl_runtime::LinearScene, grid: &Grid) -> Result<Reference, String> {
    let sys: &dyn System = twin.scene();
    let n = sys.n_states();
    let a = twin.a_dense();
    let c = twin.c();
    let mut x0 = vec![0.0; n];
    sys.initial_state(&mut x0);
    let exact = LinearExact::new(&a, c, &x0);
    let at = |t: f64| exact.at(t);
    let states = exact.on_grid(grid);
    let outputs = outputs_of(sys, grid, states.iter().map(Vec::as_slice));

    // Check 1: the library's `exact` method (its own Padé step map, stepped k times).
    let lib = tight_run_exact(sys, grid)?;
    let lib_out = outputs_of(sys, grid, lib.chunks_exact(n));
    let (dev_exact, _) = error(&lib_out, &outputs);
    // Check 2: a damped scene settles to x = -A^{-1} c; compare e^{M t} at a late time.
    let static_note = match a.clone().lu().solve(c) {
        Some(xs) => {
            let xs = -xs;
            let late = at(1.0e4);
            let later = at(2.0e4);
            let scale = xs.amax().max(f64::MIN_POSITIVE);
            if (&late - &later).amax() <= 1e-9 * scale {
                format!(
                    "static deflection -A⁻¹c matched at t = 10⁴ s to {:.0e} (relative)",
                    (&late - &xs).amax() / scale
                )
            } else {
                "no static check (the scene does not settle: undamped)".to_string()
            }
        }
        None => "no static check (A is singular)".to_string(),
    };
    if dev_exact.is_nan() || dev_exact > 1e-9 {
        return Err(format!(
            "the matrix-exponential reference and the `exact` method disagree by {dev_exact:.1e}"
        ));
    }
    Ok(Reference {
        outputs,
        note: format!(
            "reference: e^{{Mt}} of the run-time twin's dense [[A, c], [0, 0]] at each sample; \
             `exact` agrees to {dev_exact:.0e}; {static_note}"
        ),
    })
}

fn tight_run_exact(sys: &dyn System, grid: &Grid) -> Result<Vec<f64>, String> {
    let n = sys.n_states();
    let u = vec![0.0; sys.n_inputs()];
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let (mut work, mut iwork) = workspace(sys, Method::Exact);
    let mut states = Vec::with_capacity(n * (grid.n + 1));
    integrate(
        sys,
        Method::Exact,
        grid,
        &Options::DEFAULT,
        &u,
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |_, xs| states.extend_from_slice(xs),
    )
    .map_err(|e| format!("exact: {e}"))?;
    Ok(states)
}

/// `radau5` at [`TIGHT_RTOL`], checked against `rodas5` at the same tolerance.
pub fn tight(sys: &dyn System, grid: &Grid) -> Result<Reference, String> {
    let n = sys.n_states();
    let main = outputs_of(
        sys,
        grid,
        tight_run(sys, Method::Radau5, grid, TIGHT_RTOL)?.chunks_exact(n),
    );
    let second = outputs_of(
        sys,
        grid,
        tight_run(sys, Method::Rodas5, grid, TIGHT_RTOL)?.chunks_exact(n),
    );
    let (dev, _) = error(&second, &main);
    if dev.is_nan() || dev > 1e-8 {
        return Err(format!(
            "the references radau5 and rodas5 at rtol 1e-13 disagree by {dev:.1e}"
        ));
    }
    Ok(Reference {
        outputs: main,
        note: format!(
            "reference: radau5 at rtol 1e-13 (per-state atol by the library's rule); rodas5 at \
             the same tolerance agrees to {dev:.0e}, the floor of this scene's errors"
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_is_relative_per_column_and_skips_zero_columns() {
        let r = vec![vec![1.0, 0.0, 100.0], vec![2.0, 0.0, -200.0]];
        let y = vec![vec![1.0, 5.0, 100.0], vec![2.2, 7.0, -200.0]];
        let (e, f) = error(&y, &r);
        assert!((e - 0.1).abs() < 1e-12 && (f - 0.1).abs() < 1e-12);
    }
}
