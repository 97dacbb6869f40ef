//! Shared helpers for the workspace-level tests: seeded random states and comparisons
//! relative to the max-norm (CONVENTIONS §6).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded generator, so every failure reproduces.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A vector of `n` values uniform in `[-scale, scale]`.
pub fn random_vec(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-scale..=scale)).collect()
}

/// `max |a - b| / max |b|` (0 when both are zero).
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "compared vectors differ in length");
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale == 0.0 { diff } else { diff / scale }
}

pub mod controller;
pub mod doc_tables;
pub mod linalg;
pub mod modal;
pub mod scenes;
pub mod textbook;
pub mod time_loads;

use bgdsl::System;

/// Per-column relative errors over many samples (CONVENTIONS §6): for column `j`,
/// `max_k |a_kj - b_kj| / max_k |b_kj|`, so a column that is small at some samples does not
/// fail spuriously and a small column is not hidden by a large one.
#[derive(Clone, Debug)]
pub struct ColumnErr {
    diff: Vec<f64>,
    scale: Vec<f64>,
}

impl ColumnErr {
    /// An accumulator for rows of `n` columns.
    pub fn new(n: usize) -> Self {
        Self {
            diff: vec![0.0; n],
            scale: vec![0.0; n],
        }
    }

    /// Adds one sample: `a` is the value under test, `b` the reference.
    pub fn push(&mut self, a: &[f64], b: &[f64]) {
        assert_eq!(
            a.len(),
            self.diff.len(),
            "sample under test has the wrong length"
        );
        assert_eq!(
            b.len(),
            self.diff.len(),
            "reference sample has the wrong length"
        );
        for j in 0..a.len() {
            self.diff[j] = self.diff[j].max((a[j] - b[j]).abs());
            self.scale[j] = self.scale[j].max(b[j].abs());
        }
    }

    /// The relative error of column `j` (absolute when its reference is identically 0).
    pub fn column(&self, j: usize) -> f64 {
        if self.scale[j] == 0.0 {
            self.diff[j]
        } else {
            self.diff[j] / self.scale[j]
        }
    }

    /// The worst column's relative error (0 for no columns).
    pub fn worst(&self) -> f64 {
        (0..self.diff.len())
            .map(|j| self.column(j))
            .fold(0.0, f64::max)
    }
}

/// A random state with component `i` uniform in `[-scale[i], scale[i]]`.
pub fn random_scaled(rng: &mut ChaCha8Rng, scale: &[f64]) -> Vec<f64> {
    scale
        .iter()
        .map(|&s| {
            if s == 0.0 {
                0.0
            } else {
                rng.random_range(-s..=s)
            }
        })
        .collect()
}

/// A random time in `[0, t_max]`.
pub fn random_time(rng: &mut ChaCha8Rng, t_max: f64) -> f64 {
    rng.random_range(0.0..=t_max)
}

/// The Jacobian of `sys` at `(t, x, u)` as a dense row-major `n x n` matrix, assembled from
/// its sparse pattern (duplicated pattern entries would add, as a sparse assembly does).
pub fn dense_jacobian<S: System + ?Sized>(sys: &S, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
    let n = sys.n_states();
    let mut vals = vec![0.0; sys.jacobian_nnz()];
    sys.jacobian(t, x, u, &mut vals);
    let mut dense = vec![0.0; n * n];
    for ((&r, &c), v) in sys
        .jacobian_rows()
        .iter()
        .zip(sys.jacobian_cols())
        .zip(&vals)
    {
        dense[r * n + c] += v;
    }
    dense
}

/// `f(t, x, u)` of a [`System`] as a new vector.
pub fn derivative_of<S: System + ?Sized>(sys: &S, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
    let mut dx = vec![0.0; sys.n_states()];
    sys.derivative(t, x, u, &mut dx);
    dx
}

/// The worst per-column relative disagreement of two systems over random samples.
#[derive(Clone, Copy, Debug, Default)]
pub struct Agreement {
    pub derivative: f64,
    pub outputs: f64,
    pub energy: f64,
    pub jacobian: f64,
}

impl Agreement {
    /// The largest of the four errors.
    pub fn worst(&self) -> f64 {
        self.derivative
            .max(self.outputs)
            .max(self.energy)
            .max(self.jacobian)
    }
}

/// Evaluates `a` (under test) and `b` (reference) at `samples` seeded random points
/// `(t, x, u)`, with `x[i]` uniform in `±x_scale[i]`, `u[k]` in `±u_scale[k]` and `t` in
/// `[0, t_max]`, and reports per-column relative errors of derivative, outputs, energy and the
/// dense Jacobian. Panics when the two do not even have the same shape.
pub fn compare_systems<A: System + ?Sized, B: System + ?Sized>(
    a: &A,
    b: &B,
    x_scale: &[f64],
    u_scale: &[f64],
    t_max: f64,
    samples: usize,
    seed: u64,
) -> Agreement {
    let (n, nu, ny) = (b.n_states(), b.n_inputs(), b.n_outputs());
    assert_eq!(a.n_states(), n, "state counts differ");
    assert_eq!(a.n_inputs(), nu, "input counts differ");
    assert_eq!(a.n_outputs(), ny, "output counts differ");
    assert_eq!(x_scale.len(), n, "one state scale per state");
    assert_eq!(u_scale.len(), nu, "one input scale per input");
    let mut rng = rng(seed);
    let (mut ed, mut ey, mut ee, mut ej) = (
        ColumnErr::new(n),
        ColumnErr::new(ny),
        ColumnErr::new(1),
        ColumnErr::new(n * n),
    );
    let (mut ya, mut yb) = (vec![0.0; ny], vec![0.0; ny]);
    for _ in 0..samples {
        let t = random_time(&mut rng, t_max);
        let x = random_scaled(&mut rng, x_scale);
        let u = random_scaled(&mut rng, u_scale);
        ed.push(&derivative_of(a, t, &x, &u), &derivative_of(b, t, &x, &u));
        a.outputs(t, &x, &u, &mut ya);
        b.outputs(t, &x, &u, &mut yb);
        ey.push(&ya, &yb);
        ee.push(&[a.energy(t, &x, &u)], &[b.energy(t, &x, &u)]);
        ej.push(&dense_jacobian(a, t, &x, &u), &dense_jacobian(b, t, &x, &u));
    }
    Agreement {
        derivative: ed.worst(),
        outputs: ey.worst(),
        energy: ee.worst(),
        jacobian: ej.worst(),
    }
}

/// Classical fixed-step Runge-Kutta 4 from `t0` for `steps` steps of `h` with constant input
/// `u`, written here (not the crate's integrator) so that simulated responses are checked by
/// code independent of the library. `x` is overwritten with the final state; `each` sees the
/// state after every step, with the step's end time `t0 + k h`.
pub fn rk4<S: System + ?Sized>(
    sys: &S,
    x: &mut [f64],
    u: &[f64],
    t0: f64,
    h: f64,
    steps: usize,
    mut each: impl FnMut(f64, &[f64]),
) {
    let n = x.len();
    let (mut k1, mut k2, mut k3, mut k4, mut y) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        sys.derivative(t, x, u, &mut k1);
        for i in 0..n {
            y[i] = x[i] + 0.5 * h * k1[i];
        }
        sys.derivative(t + 0.5 * h, &y, u, &mut k2);
        for i in 0..n {
            y[i] = x[i] + 0.5 * h * k2[i];
        }
        sys.derivative(t + 0.5 * h, &y, u, &mut k3);
        for i in 0..n {
            y[i] = x[i] + h * k3[i];
        }
        sys.derivative(t + h, &y, u, &mut k4);
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        each(t0 + (k + 1) as f64 * h, x);
    }
}

/// `∂f/∂t` of a [`System`] at `(t, x, u)`, or `None` when it does not provide it.
pub fn time_derivative_of<S: System + ?Sized>(
    sys: &S,
    t: f64,
    x: &[f64],
    u: &[f64],
) -> Option<Vec<f64>> {
    let mut d = vec![f64::NAN; sys.n_states()];
    sys.time_derivative(t, x, u, &mut d).then_some(d)
}

/// `∂f/∂t` by central differences of the derivative, step `h`.
pub fn time_difference_of<S: System + ?Sized>(
    sys: &S,
    t: f64,
    x: &[f64],
    u: &[f64],
    h: f64,
) -> Vec<f64> {
    let (p, m) = (
        derivative_of(sys, t + h, x, u),
        derivative_of(sys, t - h, x, u),
    );
    p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
}

/// The time terms of two systems over seeded random points `(t, x, u)` (as
/// [`compare_systems`] draws them): panics unless both give the same breakpoints, both
/// provide `∂f/∂t` or neither does; returns the worst per-column relative disagreement of
/// `∂f/∂t` (0 when neither provides it).
pub fn compare_time_terms<A: System + ?Sized, B: System + ?Sized>(
    a: &A,
    b: &B,
    x_scale: &[f64],
    u_scale: &[f64],
    t_max: f64,
    samples: usize,
    seed: u64,
) -> f64 {
    assert_eq!(a.breakpoints(), b.breakpoints(), "breakpoints differ");
    let mut rng = rng(seed);
    let mut err = ColumnErr::new(b.n_states());
    for _ in 0..samples {
        let t = random_time(&mut rng, t_max);
        let x = random_scaled(&mut rng, x_scale);
        let u = random_scaled(&mut rng, u_scale);
        match (
            time_derivative_of(a, t, &x, &u),
            time_derivative_of(b, t, &x, &u),
        ) {
            (Some(da), Some(db)) => err.push(&da, &db),
            (None, None) => {}
            (da, db) => panic!("only one provides ∂f/∂t at t = {t}: {da:?} vs {db:?}"),
        }
    }
    err.worst()
}

/// Least-squares slope of `log(err)` against `log(h)`: the observed order of convergence.
pub fn convergence_slope(h: &[f64], err: &[f64]) -> f64 {
    let xs: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let ys: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}
