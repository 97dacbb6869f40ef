//! The report's single-precision rows: the fingertip generated in `f32`
//! (`bgdsl_generated::single`, `bgsim generate --precision f32`) against the same reference as
//! the `f64` rows, each method at the parameter its `f64` table row shows.
//!
//! Two ways an `f32` scene runs: `rk4`, `verlet` and `exact` step the `f32` state in `f32`
//! arithmetic (`bgdsl::integrate` in `f32`, what a target without a double-precision FPU runs); every other
//! method is an `f64` integrator driving the scene's `f32` derivative through its
//! `System<f64>` (the arguments rounded to `f32`). A method "stays usable" in `f32` when its
//! error is at most [`USABLE`].

use std::fmt::Write as _;

use bgdsl::System;
use bgdsl::integrate::{Grid, Method};

use crate::common::outputs_of;

use super::{Param, Row, chosen_row, reference};

/// The error an `f32` run must stay within to count as usable: a hundred times the `f64`
/// rows' target, about a thousand `f32` roundoffs.
pub const USABLE: f64 = 1e-4;

/// One method on the `f32` scene.
pub struct SingleRow {
    pub method: Method,
    /// How it ran: in `f32` (fixed) or as an `f64` integrator on the `f32` derivative.
    pub native: bool,
    pub param: Param,
    /// CONVENTIONS §6 error against the reference, or why the run stopped.
    pub error: Result<f64, String>,
    /// The `f64` generated engine's error at the same parameter.
    pub error_f64: f64,
}

/// Runs every method of the `f64` table on scene `scene` of the `f32` fingertip.
pub fn measure(scene: &str, rows: &[Row], reference: &[Vec<f64>], grid: &Grid) -> Vec<SingleRow> {
    use bgdsl_generated::single::fingertip;
    let (Some(native), Some(widened)) = (fingertip::scene_f32(scene), fingertip::scene(scene))
    else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for method in Method::ALL {
        let Some(row) = chosen_row(rows, method) else {
            continue;
        };
        let fixed_step = matches!(method, Method::Rk4 | Method::Verlet | Method::Exact);
        let outputs = if fixed_step {
            run_f32(native, method, row.param, grid)
        } else {
            super::run_once(widened, method, row.param, grid)
                .map(|(_, states)| {
                    outputs_of(widened, grid, states.chunks_exact(widened.n_states()))
                })
                .map_err(|e| e.to_string())
        };
        out.push(SingleRow {
            method,
            native: fixed_step,
            param: row.param,
            error: outputs.map(|y| reference::error(&y, reference).0),
            error_f64: row.error,
        });
    }
    out
}

/// An `f32` run in `f32` arithmetic; the outputs at every sample, widened.
fn run_f32(
    sys: &dyn System<f32>,
    method: Method,
    param: Param,
    grid: &Grid,
) -> Result<Vec<Vec<f64>>, String> {
    let n = sys.n_states();
    let mut x = vec![0.0f32; n];
    sys.initial_state(&mut x);
    let mut work = vec![0.0f32; method.workspace_len(n, sys.jacobian_nnz(), sys.n_inputs())];
    let h = match param {
        Param::Step(h) if method != Method::Exact => Some(h as f32),
        _ => None,
    };
    let u = vec![0.0f32; sys.n_inputs()];
    let mut y = vec![0.0f32; sys.n_outputs()];
    let mut outputs = Vec::with_capacity(grid.n + 1);
    let opts = bgdsl::integrate::Options {
        h: h.map(f64::from),
        ..bgdsl::integrate::Options::default()
    };
    bgdsl::integrate::integrate(
        sys,
        method,
        grid,
        &opts,
        &u,
        &mut x,
        bgdsl::integrate::Workspace::new(&mut work, &mut []),
        |t, x| {
            sys.outputs(t as f32, x, &u, &mut y);
            outputs.push(y.iter().map(|&v| f64::from(v)).collect());
        },
    )
    .map_err(|e| e.to_string())?;
    Ok(outputs)
}

/// The scene's single-precision table.
pub fn table(rows: &[SingleRow]) -> String {
    let mut s = String::from(
        "Single precision: the scene generated in `f32` (`bgsim generate --precision f32`), each \
         method at the parameter of its row above. `rk4`, `verlet` and `exact` step an `f32` \
         state in `f32` (`bgdsl::fixed`); the other methods are the `f64` integrators on the \
         `f32` derivative.\n\n\
         | method | f32 run | parameter | f32 error | f64 error | f32 / f64 | usable in f32 (error ≤ 1e-4) |\n\
         | --- | --- | --- | ---: | ---: | ---: | --- |\n",
    );
    for r in rows {
        let run = if r.native {
            "f32 state, bgdsl::fixed"
        } else {
            "f64 state, f32 derivative"
        };
        let param = r.param.text();
        match &r.error {
            Ok(e) => {
                let _ = writeln!(
                    s,
                    "| {} | {run} | {param} | {e:.1e} | {:.1e} | {:.1e} | {} |",
                    r.method,
                    r.error_f64,
                    e / r.error_f64.max(f64::MIN_POSITIVE),
                    if *e <= USABLE { "yes" } else { "no" }
                );
            }
            Err(why) => {
                let _ = writeln!(
                    s,
                    "| {} | {run} | {param} | — | {:.1e} | — | no: {why} |",
                    r.method, r.error_f64
                );
            }
        }
    }
    s.push('\n');
    s
}
