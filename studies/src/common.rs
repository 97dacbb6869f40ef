//! What every study writer shares, kept once: the workspace root, today's date for a document's
//! header, the library's default absolute tolerances as a vector, a trajectory's outputs, the
//! error of CONVENTIONS §6 and the exact solution of a linear scene.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use bgdsl::System;
use bgdsl::integrate::{
    Grid, scaled_atol, scaled_atol_index_workspace_len, scaled_atol_workspace_len,
};
use nalgebra::{DMatrix, DVector};

/// The workspace root, the folder holding `models/` and `docs/` (every crate that uses this one
/// is built from a folder inside it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Today's date (UTC) as `YYYY-MM-DD`, for the documents' headers.
pub fn today() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Howard Hinnant's `civil_from_days`: days since 1970-01-01 to (year, month, day).
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

/// The library's default per-state absolute tolerances for `rtol`
/// ([`bgdsl::integrate::scaled_atol`]), with the workspaces it needs allocated here.
pub fn default_atol<S: System + ?Sized>(
    sys: &S,
    x0: &[f64],
    u: &[f64],
    grid: &Grid,
    rtol: f64,
) -> Vec<f64> {
    let n = sys.n_states();
    let mut work = vec![0.0; scaled_atol_workspace_len(n, sys.jacobian_nnz(), sys.n_inputs())];
    let mut iwork = vec![0; scaled_atol_index_workspace_len(n)];
    let mut atol = vec![0.0; n];
    scaled_atol(sys, x0, u, grid, rtol, &mut work, &mut iwork, &mut atol);
    atol
}

/// The outputs of `sys` (inputs at zero) at every sample of a trajectory: `states` yields one
/// state per sample, `t_0` first.
pub fn outputs_of<'a, S: System + ?Sized>(
    sys: &S,
    grid: &Grid,
    states: impl IntoIterator<Item = &'a [f64]>,
) -> Vec<Vec<f64>> {
    let u = vec![0.0; sys.n_inputs()];
    states
        .into_iter()
        .enumerate()
        .map(|(k, x)| {
            let mut y = vec![0.0; sys.n_outputs()];
            sys.outputs(grid.time(k), x, &u, &mut y);
            y
        })
        .collect()
}

/// CONVENTIONS §6's error of a run against a reference on a group of output columns (one
/// column, or the entries of a vector output, compared in the max-norm of its reference).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupError {
    /// The largest `|reference|` over the group's columns and all reference samples.
    pub scale: f64,
    /// The largest `|run - reference|` over the group's columns and the samples compared (those
    /// both trajectories have); NaN when any difference is NaN.
    pub max: f64,
    /// The same at the last sample compared.
    pub last: f64,
}

impl GroupError {
    /// `run` against `reference` (`[k][j]`: output column `j` at sample `k`) on `columns`.
    pub fn new(reference: &[Vec<f64>], run: &[Vec<f64>], columns: &[usize]) -> Self {
        let compared = run.len().min(reference.len());
        // Unlike `f64::max`, a NaN wins: a NaN anywhere makes the run worthless.
        let worst = |a: f64, b: f64| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        };
        let over = |rows: std::ops::Range<usize>, f: &dyn Fn(usize, usize) -> f64| {
            rows.fold(0.0f64, |m, k| {
                columns.iter().fold(m, |m, &j| worst(m, f(k, j)))
            })
        };
        let diff = |k: usize, j: usize| (run[k][j] - reference[k][j]).abs();
        GroupError {
            scale: reference.iter().fold(0.0f64, |m, row| {
                columns.iter().fold(m, |m, &j| m.max(row[j].abs()))
            }),
            max: over(0..compared, &diff),
            last: over(compared.saturating_sub(1)..compared, &diff),
        }
    }
}

/// The exact solution of a linear autonomous scene `x' = A x + c` from `x0`, through the
/// augmented matrix `M = [[A, c], [0, 0]]`: `[x(t); 1] = e^{M t} [x0; 1]`, with `e^{M t}` from
/// nalgebra's scaling-and-squaring Padé exponential (Higham 2005), evaluated afresh at every
/// time asked (never as powers of one step map, so no error accumulates over the samples).
pub struct LinearExact {
    m: DMatrix<f64>,
    z0: DVector<f64>,
}

impl LinearExact {
    pub fn new(a: &DMatrix<f64>, c: &DVector<f64>, x0: &[f64]) -> Self {
        let n = a.nrows();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(a);
        m.view_mut((0, n), (n, 1)).copy_from(c);
        let mut z0 = DVector::zeros(n + 1);
        z0.rows_mut(0, n).copy_from_slice(x0);
        z0[n] = 1.0;
        LinearExact { m, z0 }
    }

    fn n(&self) -> usize {
        self.z0.len() - 1
    }

    /// The state at `t`.
    pub fn at(&self, t: f64) -> DVector<f64> {
        let z = (&self.m * t).exp() * &self.z0;
        z.rows(0, self.n()).into_owned()
    }

    /// The state at `t` from two exponentials of half the time, `e^{M t/2} e^{M t/2}`: what
    /// [`LinearExact::at`] is checked against.
    pub fn at_in_halves(&self, t: f64) -> DVector<f64> {
        let e = (&self.m * (t / 2.0)).exp();
        let z = &e * (&e * &self.z0);
        z.rows(0, self.n()).into_owned()
    }

    /// The state at every sample of `grid`, `t_0` first.
    pub fn on_grid(&self, grid: &Grid) -> Vec<Vec<f64>> {
        (0..=grid.n)
            .map(|k| self.at(grid.time(k)).as_slice().to_vec())
            .collect()
    }
}

/// The median of a sample (sorts it): the middle value, or the mean of the two middle ones;
/// NaN for an empty sample.
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[m],
        _ => 0.5 * (v[m - 1] + v[m]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(20_148), (2025, 3, 1));
    }

    #[test]
    fn exact_solution_of_a_decay_to_a_constant() {
        // x' = -x + 1 from 0: x = 1 - e^-t.
        let a = DMatrix::from_element(1, 1, -1.0);
        let c = DVector::from_element(1, 1.0);
        let exact = LinearExact::new(&a, &c, &[0.0]);
        for (k, x) in exact.on_grid(&Grid::new(0.0, 0.5, 4)).iter().enumerate() {
            let t = 0.5 * k as f64;
            assert!((x[0] - (1.0 - (-t).exp())).abs() < 1e-14);
        }
        assert!((exact.at_in_halves(2.0)[0] - (1.0 - (-2.0f64).exp())).abs() < 1e-14);
    }

    #[test]
    fn group_error_is_relative_to_the_groups_largest_reference() {
        let r = vec![vec![1.0, 0.0, 100.0], vec![2.0, 0.0, -200.0]];
        let y = vec![vec![1.0, 5.0, 100.0], vec![2.2, 7.0, -200.0]];
        let e = GroupError::new(&r, &y, &[0]);
        assert_eq!((e.scale, e.last), (2.0, e.max));
        assert!((e.max - 0.2).abs() < 1e-12);
        let nan = vec![vec![f64::NAN, 0.0, 100.0], vec![2.0, 0.0, -200.0]];
        assert!(GroupError::new(&r, &nan, &[0]).max.is_nan());
    }
}
