//! The simulation core that `bgsim simulate` shares with the studies: the accepted range of
//! `rtol`, the checked output grid of a run, and the one call into the library's integrators
//! with heap workspaces. `bgsim simulate` adds what only a command line needs (its `--input`
//! signals, the strain monitor, Ctrl-C, the progress bar) in cli/src/simulate.rs.

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Stats, Workspace, integrate};

use crate::Failure;
use crate::output::fmt_f64;

/// The default of `--max-rows`.
pub const MAX_ROWS: u64 = 10_000_000;

/// The accepted relative tolerances: `RTOL_MIN <= rtol < RTOL_MAX`.
pub const RTOL_MIN: f64 = 1e-14;
pub const RTOL_MAX: f64 = 1.0;

/// Checks a relative tolerance (the range docs/CLI.md documents).
pub fn check_rtol(rtol: f64) -> Result<(), String> {
    if (RTOL_MIN..RTOL_MAX).contains(&rtol) {
        return Ok(());
    }
    let why = if rtol == 0.0 {
        "0 would ask for an exact result, which no method can give"
    } else if rtol < 0.0 {
        "a tolerance cannot be negative"
    } else if rtol < RTOL_MIN {
        "below it, rounding errors of f64 dominate and steps shrink without end"
    } else {
        "from 1 up, the error control accepts errors as large as the solution"
    };
    Err(format!(
        "{} is outside the accepted range {RTOL_MIN:e} <= rtol < {RTOL_MAX}: {why}",
        fmt_f64(rtol)
    ))
}

/// The output grid of a run, checked: at least two rows, at most `max_rows`, the last one at
/// `T` (to rounding) or before it, never past it.
pub fn output_grid(
    t_end: f64,
    dt_out: f64,
    max_rows: u64,
    file: &str,
) -> Result<(Grid, Option<String>), Failure> {
    let (t_s, h_s) = (fmt_f64(t_end), fmt_f64(dt_out));
    if !(t_end > 0.0 && t_end.is_finite()) {
        return Err(Failure(format!(
            "{file}: error: the end time {t_s} must be positive and finite (set --t-end)"
        )));
    }
    if !(dt_out > 0.0 && dt_out.is_finite()) {
        return Err(Failure(format!(
            "{file}: error: the output interval {h_s} (from t-end {t_s}) must be positive \
             and finite (set --dt-out)"
        )));
    }
    let ratio = t_end / dt_out;
    if !ratio.is_finite() || ratio.round() + 1.0 > max_rows as f64 {
        let rows = ratio.round() + 1.0;
        let rows = if !rows.is_finite() {
            "more than 1e308".to_string()
        } else if rows < 1e15 {
            format!("{}", rows as u64)
        } else {
            format!("{rows:e}")
        };
        return Err(Failure(format!(
            "{file}: error: t-end {t_s} with an output interval of {h_s} gives {rows} rows, \
             above the limit of {max_rows}: use a larger --dt-out, a shorter --t-end, or raise \
             the limit with --max-rows"
        )));
    }
    let n = ratio.round();
    if n < 1.0 {
        return Err(Failure(format!(
            "{file}: error: the output interval {h_s} is longer than the run ({t_s} s), so \
             the CSV would hold only the row at t = 0: use an output interval of at most \
             {t_s} (--dt-out) or a longer run (--t-end)"
        )));
    }
    let last = n * dt_out;
    // Within rounding of T counts as T (k H is a product, so T / 100 * 100 may be T + 1 ulp).
    let tol = 1e-9 * t_end;
    if last > t_end + tol {
        let fewer = n - 1.0;
        let more = ratio.ceil();
        return Err(Failure(format!(
            "{file}: error: the output interval {h_s} does not divide t-end {t_s}: the \
             rows at k H, k = 0..=round(T / H) = {n}, would end at t = {}, past the end: use \
             --dt-out {} ({more} intervals) or --t-end {}",
            fmt_f64(last),
            fmt_f64(t_end / more),
            fmt_f64(fewer * dt_out)
        )));
    }
    let note = (last < t_end - tol).then(|| {
        format!(
            "{file}: warning: the output interval {h_s} does not divide t-end {t_s}: the \
             last row is at t = {}, before the end (use --dt-out {} to end at {t_s})",
            fmt_f64(last),
            fmt_f64(t_end / ratio.ceil())
        )
    });
    Ok((Grid::new(0.0, dt_out, n as usize), note))
}

/// The one call into the library's integrators (`on_sample` at every output time), with a
/// heap workspace of the sizes the method needs. Kept alone so that a change of the library's
/// entry point is a change here only.
pub fn integrate_grid(
    sys: &dyn System,
    method: Method,
    x: &mut [f64],
    grid: &Grid,
    opts: &Options<'_>,
    on_sample: impl FnMut(f64, &[f64]),
) -> Result<Stats, Error> {
    let (mut work, mut iwork) = workspace(sys, method);
    let u = vec![0.0; sys.n_inputs()];
    integrate(
        sys,
        method,
        grid,
        opts,
        &u,
        x,
        Workspace::new(&mut work, &mut iwork),
        on_sample,
    )
}

/// Heap workspaces of the sizes the method needs.
pub fn workspace(sys: &dyn System, method: Method) -> (Vec<f64>, Vec<usize>) {
    let n = sys.n_states();
    (
        vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), sys.n_inputs())],
        vec![0; method.index_workspace_len(n)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rtol_range() {
        assert!(check_rtol(1e-14).is_ok() && check_rtol(0.999).is_ok());
        for bad in [0.0, -1e-6, 1e-15, 1.0, 1e10, f64::NAN, f64::INFINITY] {
            assert!(check_rtol(bad).is_err(), "{bad}");
        }
    }
}
