//! diffsol 0.19 on the run-time assembled `dx = A x + c`.
//!
//! The right-hand side and the Jacobian-vector product `A v` are closures over `A` in
//! compressed sparse rows (the fastest product at n = 56, and one that touches only the
//! nonzeros, so diffsol's NaN probe finds the true sparsity for its sparse matrices). diffsol
//! assembles its Jacobian from these products, factorizes it with the chosen linear solver and
//! integrates; `solve_dense` interpolates the 101 samples. A run builds the problem and the
//! solver and integrates: all of it timed.

use crate::{Candidate, Entry, Problem, RunResult, tune};
use diffsol::{
    DenseMatrix, FaerLU, FaerMat, FaerSparseLU, FaerSparseMat, NalgebraLU, NalgebraMat, OdeBuilder,
    OdeSolverMethod,
};
use std::time::Duration;

/// The diffsol solvers compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    Bdf,
    TrBdf2,
    Esdirk34,
}

impl Solver {
    pub const ALL: [Solver; 3] = [Solver::Bdf, Solver::TrBdf2, Solver::Esdirk34];

    pub fn name(self) -> &'static str {
        match self {
            Solver::Bdf => "bdf",
            Solver::TrBdf2 => "tr_bdf2",
            Solver::Esdirk34 => "esdirk34",
        }
    }
}

/// The matrix and linear-solver back ends compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    NalgebraDense,
    FaerDense,
    FaerSparse,
}

impl Backend {
    pub const ALL: [Backend; 3] = [
        Backend::NalgebraDense,
        Backend::FaerDense,
        Backend::FaerSparse,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Backend::NalgebraDense => "nalgebra dense LU",
            Backend::FaerDense => "faer dense LU",
            Backend::FaerSparse => "faer sparse LU",
        }
    }
}

/// `y = A x (+ c)` over the CSR arrays.
fn csr_mul(csr: &(Vec<usize>, Vec<usize>, Vec<f64>), x: &[f64], y: &mut [f64]) {
    let (rows, cols, vals) = csr;
    for r in 0..y.len() {
        let mut s = 0.0;
        for k in rows[r]..rows[r + 1] {
            s += vals[k] * x[cols[k]];
        }
        y[r] = s;
    }
}

/// One whole simulation with matrix type `$m` and linear solver `$ls`; r4 at every sample, or
/// `None` when diffsol fails.
macro_rules! simulate_with {
    ($m:ty, $ls:ty, $p:expr, $solver:expr, $rtol:expr, $atol:expr) => {{
        let p: &Problem = $p;
        let n = p.n;
        let csr = &p.csr;
        let c = &p.c;
        let x0 = &p.x0;
        let problem = OdeBuilder::<$m>::new()
            .rtol($rtol)
            .atol($atol.iter().copied())
            .rhs_implicit(
                |x: &[f64], _p: &[f64], _t: f64, y: &mut [f64]| {
                    csr_mul(csr, x, y);
                    for (yi, ci) in y.iter_mut().zip(c) {
                        *yi += ci;
                    }
                },
                |_x: &[f64], _p: &[f64], _t: f64, v: &[f64], y: &mut [f64]| csr_mul(csr, v, y),
            )
            .init(
                |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(x0),
                n,
            )
            .build()
            .ok()?;
        fn run<'a, E, S>(
            mut s: S,
            t: &[f64],
        ) -> Option<(<E::V as diffsol::DefaultDenseMatrix>::M, String)>
        where
            E: diffsol::OdeEquations<T = f64> + 'a,
            E::V: diffsol::DefaultDenseMatrix,
            S: OdeSolverMethod<'a, E>,
        {
            let ys = s.solve_dense(t).ok()?.0;
            let st = s.get_statistics();
            let work = format!(
                "{} steps, {} rejected, {} LU",
                st.number_of_steps,
                st.number_of_error_test_failures,
                st.number_of_linear_solver_setups
            );
            Some((ys, work))
        }
        let (ys, work) = match $solver {
            Solver::Bdf => run(problem.bdf::<$ls>().ok()?, &p.t)?,
            Solver::TrBdf2 => run(problem.tr_bdf2::<$ls>().ok()?, &p.t)?,
            Solver::Esdirk34 => run(problem.esdirk34::<$ls>().ok()?, &p.t)?,
        };
        let mut x = vec![0.0; n];
        let r4: Vec<[f64; 2]> = (0..p.t.len())
            .map(|k| {
                for (i, xi) in x.iter_mut().enumerate() {
                    *xi = ys.get_index(i, k);
                }
                p.r4(&x)
            })
            .collect();
        Some((r4, work))
    }};
}

/// One whole simulation.
pub fn simulate(
    p: &Problem,
    backend: Backend,
    solver: Solver,
    rtol: f64,
    atol: &[f64],
) -> RunResult {
    match backend {
        Backend::NalgebraDense => {
            simulate_with!(NalgebraMat<f64>, NalgebraLU<f64>, p, solver, rtol, atol)
        }
        Backend::FaerDense => simulate_with!(FaerMat<f64>, FaerLU<f64>, p, solver, rtol, atol),
        Backend::FaerSparse => {
            simulate_with!(FaerSparseMat<f64>, FaerSparseLU<f64>, p, solver, rtol, atol)
        }
    }
}

/// The relative tolerances tried.
pub const RTOLS: [f64; 9] = [1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9];

/// The settings tried for one solver on one back end: every relative tolerance of [`RTOLS`]
/// with three rules for the absolute ones.
pub fn candidates(p: &Problem, backend: Backend, solver: Solver) -> Vec<Candidate<'_>> {
    let mut cands = Vec::new();
    for rtol in RTOLS {
        let per_state: Vec<f64> = p.atol_scale.iter().map(|s| s * rtol).collect();
        let modes = [
            ("per-state".to_string(), per_state),
            (format!("{:.0e}", rtol * 1e-3), vec![rtol * 1e-3]),
            (format!("{:.0e}", rtol * 1e-4), vec![rtol * 1e-4]),
        ];
        for (label, atol) in modes {
            cands.push(Candidate {
                tolerances: format!("rtol {rtol:.0e}, atol {label}"),
                run: Box::new(move || simulate(p, backend, solver, rtol, &atol)),
            });
        }
    }
    cands
}

/// The back end and solver of a tuned diffsol entry, from its names.
pub fn of_entry(e: &Entry) -> Option<(Backend, Solver)> {
    let backend = Backend::ALL
        .into_iter()
        .find(|b| e.contender == format!("diffsol ({})", b.name()))?;
    let solver = Solver::ALL.into_iter().find(|s| e.method == s.name())?;
    Some((backend, solver))
}

/// Every solver on every back end, tuned (the fastest tolerances meeting the target each).
pub fn entries(p: &Problem, budget: Duration, misses: &mut Vec<Entry>) -> Vec<Entry> {
    let mut out = Vec::new();
    for backend in Backend::ALL {
        for solver in Solver::ALL {
            let cands = candidates(p, backend, solver);
            let contender = format!("diffsol ({})", backend.name());
            let mut miss = None;
            match tune(
                &contender,
                solver.name(),
                cands,
                &p.reference,
                budget,
                &mut miss,
            ) {
                Some(e) => out.push(e),
                None => misses.extend(miss),
            }
        }
    }
    out
}
