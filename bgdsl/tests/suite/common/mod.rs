//! Hand-written test systems with independent reference solutions, and helpers to run the
//! integrators on them with exactly the documented workspace.
#![allow(dead_code)]

use bgdsl::integrate::{Error, Grid, Method, Options, Stats, Workspace, integrate};
use bgdsl::{StateKind, System};

type Rhs = Box<dyn Fn(f64, &[f64], &mut [f64])>;
type Check = Box<dyn Fn(f64, &[f64]) -> Option<usize>>;

/// A system's named constraints (`System::violated_constraint`): `names[k]` for constraint
/// `k`, and `violated(t, x)` the first one that `x` violates.
pub struct Constraints {
    pub names: Vec<&'static str>,
    pub violated: Check,
}

impl Constraints {
    /// No constraints.
    pub fn none() -> Self {
        Constraints::new(&[], |_, _| None)
    }

    pub fn new(
        names: &[&'static str],
        violated: impl Fn(f64, &[f64]) -> Option<usize> + 'static,
    ) -> Self {
        Constraints {
            names: names.to_vec(),
            violated: Box::new(violated),
        }
    }
}

/// A system given by closures: `f(t, x, dx)` and the Jacobian values in the order of
/// `(rows, cols)`.
pub struct TestSystem {
    pub kinds: Vec<StateKind>,
    pub rows: Vec<usize>,
    pub cols: Vec<usize>,
    pub f: Rhs,
    pub jac: Rhs,
    pub linear: bool,
    pub autonomous: bool,
    pub x0: Vec<f64>,
    pub constraints: Constraints,
}

impl System for TestSystem {
    fn n_states(&self) -> usize {
        self.kinds.len()
    }
    fn n_inputs(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        0
    }
    fn state_name(&self, _i: usize) -> &str {
        "x"
    }
    fn state_kind(&self, i: usize) -> StateKind {
        self.kinds[i]
    }
    fn output_name(&self, _i: usize) -> &str {
        ""
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn derivative(&self, t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        (self.f)(t, x, dx)
    }
    fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
    fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 {
        0.0
    }
    fn jacobian_rows(&self) -> &[usize] {
        &self.rows
    }
    fn jacobian_cols(&self) -> &[usize] {
        &self.cols
    }
    fn jacobian(&self, t: f64, x: &[f64], _u: &[f64], values: &mut [f64]) {
        (self.jac)(t, x, values)
    }
    fn is_linear(&self) -> bool {
        self.linear
    }
    fn is_autonomous(&self) -> bool {
        self.autonomous
    }
    fn n_constraints(&self) -> usize {
        self.constraints.names.len()
    }
    fn constraint_name(&self, k: usize) -> &str {
        self.constraints.names[k]
    }
    fn violated_constraint(&self, t: f64, x: &[f64], _u: &[f64]) -> Option<usize> {
        (self.constraints.violated)(t, x)
    }
}

use StateKind::{Displacement as Q, Momentum as P};

/// Mass-spring-damper `q' = p/m`, `p' = f - k q - (c/m) p`, starting at `q = 1`, `p = 0`.
pub fn oscillator(m: f64, k: f64, c: f64, f: f64) -> TestSystem {
    let (rows, cols) = if c == 0.0 {
        (vec![0, 1], vec![1, 0])
    } else {
        (vec![0, 1, 1], vec![1, 0, 1])
    };
    TestSystem {
        kinds: vec![Q, P],
        rows,
        cols,
        f: Box::new(move |_, x, dx| {
            dx[0] = x[1] / m;
            dx[1] = f - k * x[0] - c / m * x[1];
        }),
        jac: Box::new(move |_, _, v| {
            v[0] = 1.0 / m;
            v[1] = -k;
            if c != 0.0 {
                v[2] = -c / m;
            }
        }),
        linear: true,
        autonomous: true,
        x0: vec![1.0, 0.0],
        constraints: Constraints::none(),
    }
}

/// Closed-form solution of [`oscillator`] from `q(0) = 1`, `p(0) = 0`: underdamped (complex
/// roots) or overdamped (distinct real roots) `y'' + 2 a y' + w0^2 y = 0` for
/// `y = q - f/k`.
pub fn oscillator_exact(m: f64, k: f64, c: f64, f: f64, t: f64) -> [f64; 2] {
    let y0 = 1.0 - f / k;
    let v0 = 0.0;
    let a = c / (2.0 * m);
    let w0sq = k / m;
    let disc = a * a - w0sq;
    let (y, v) = if disc < 0.0 {
        let wd = (-disc).sqrt();
        let e = (-a * t).exp();
        let (s, co) = (wd * t).sin_cos();
        let y = e * (y0 * co + (v0 + a * y0) / wd * s);
        let v = e * (v0 * co - (w0sq * y0 + a * v0) / wd * s);
        (y, v)
    } else {
        let r = disc.sqrt();
        let (l1, l2) = (-a + r, -a - r);
        // y = A e^{l1 t} + B e^{l2 t}, A + B = y0, l1 A + l2 B = v0.
        let bb = (v0 - l1 * y0) / (l2 - l1);
        let aa = y0 - bb;
        let (e1, e2) = ((l1 * t).exp(), (l2 * t).exp());
        (aa * e1 + bb * e2, aa * l1 * e1 + bb * l2 * e2)
    };
    [y + f / k, m * v]
}

/// Van der Pol in the scaled form of the Hairer-Wanner test set (`VDPOL`, epsilon = 1e-6,
/// i.e. mu = 1000 with time scaled by 1/mu): `y1' = y2`,
/// `y2' = ((1 - y1^2) y2 - y1) / eps`, `y(0) = (2, 0)`.
pub fn van_der_pol(eps: f64) -> TestSystem {
    TestSystem {
        kinds: vec![Q, P],
        rows: vec![0, 1, 1],
        cols: vec![1, 0, 1],
        f: Box::new(move |_, y, dy| {
            dy[0] = y[1];
            dy[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / eps;
        }),
        jac: Box::new(move |_, y, v| {
            v[0] = 1.0;
            v[1] = (-2.0 * y[0] * y[1] - 1.0) / eps;
            v[2] = (1.0 - y[0] * y[0]) / eps;
        }),
        linear: false,
        autonomous: true,
        x0: vec![2.0, 0.0],
        constraints: Constraints::none(),
    }
}

/// Robertson's chemical kinetics (k1 = 0.04, k2 = 3e7, k3 = 1e4), `y(0) = (1, 0, 0)`.
pub fn robertson() -> TestSystem {
    TestSystem {
        kinds: vec![Q; 3],
        rows: vec![0, 0, 0, 1, 1, 1, 2],
        cols: vec![0, 1, 2, 0, 1, 2, 1],
        f: Box::new(|_, y, dy| {
            let r1 = 0.04 * y[0];
            let r2 = 3e7 * y[1] * y[1];
            let r3 = 1e4 * y[1] * y[2];
            dy[0] = -r1 + r3;
            dy[1] = r1 - r2 - r3;
            dy[2] = r2;
        }),
        jac: Box::new(|_, y, v| {
            v.copy_from_slice(&[
                -0.04,
                1e4 * y[2],
                1e4 * y[1],
                0.04,
                -6e7 * y[1] - 1e4 * y[2],
                -1e4 * y[1],
                6e7 * y[1],
            ]);
        }),
        linear: false,
        autonomous: true,
        x0: vec![1.0, 0.0, 0.0],
        constraints: Constraints::none(),
    }
}

/// Samples delivered by a run: `(t, x)`.
pub type Samples = Vec<(f64, Vec<f64>)>;

/// Runs `method` on `sys` from its initial state with workspaces of exactly the documented
/// lengths.
pub fn run<S: System>(
    sys: &S,
    method: Method,
    grid: Grid,
    opts: &Options<'_>,
) -> Result<(Samples, Stats), Error> {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; method.index_workspace_len(n)];
    let mut samples = Vec::new();
    let stats = integrate(
        sys,
        method,
        &grid,
        opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |t, x| samples.push((t, x.to_vec())),
    )?;
    assert_eq!(samples.len(), grid.n + 1, "one sample per output time");
    assert_eq!(
        samples.last().map(|s| &s.1[..]),
        Some(&x[..]),
        "final state is the last sample"
    );
    Ok((samples, stats))
}

/// CONVENTIONS §6: per state, the max over the samples of |error| divided by the max over the
/// samples of |reference|; the worst state.
pub fn relative_error(samples: &Samples, reference: impl Fn(f64) -> Vec<f64>) -> f64 {
    let n = samples[0].1.len();
    let refs: Vec<Vec<f64>> = samples.iter().map(|(t, _)| reference(*t)).collect();
    (0..n)
        .map(|i| {
            let err = samples
                .iter()
                .zip(&refs)
                .map(|((_, x), r)| (x[i] - r[i]).abs())
                .fold(0.0, f64::max);
            let scale = refs.iter().map(|r| r[i].abs()).fold(0.0, f64::max);
            err / scale
        })
        .fold(0.0, f64::max)
}

/// Least-squares slope of `log(err)` against `log(h)`.
pub fn slope(hs: &[f64], errs: &[f64]) -> f64 {
    let xs: Vec<f64> = hs.iter().map(|h| h.ln()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let k = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / k;
    let my = ys.iter().sum::<f64>() / k;
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}
