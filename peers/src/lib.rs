//! Benchmarks of the generated fingertip simulator against peers (issue "benchmarks against
//! run-time assembly and peers", item 3).
//!
//! Every contender simulates the paper's `case1` (CONVENTIONS §1: 56 states, F = (0, -0.01) N at
//! r4, R = 10) over 10 s with 101 output samples at `t = k 0.1 s`, and is scored against the
//! exact modal reference of [`bgdsl_tests::modal`] with the error of CONVENTIONS §6 (per output
//! column r4.ux, r4.uy, the largest |error| over the samples divided by the largest |reference|;
//! the worst column). A contender counts only at a worst error of at most [`TARGET`].
//!
//! What is timed is the whole simulation a user runs: building the problem and the solver (the
//! Jacobian and its factorizations included), the integration and the output samples. What is
//! not timed is what happens once per model: code generation for bgdsl, and for the peers the
//! run-time assembly of `A` and `c` from the model text ([`Problem::assemble`]), which they
//! receive as plain matrices.
//!
//! * bgdsl, module [`generated`]: the generated `bgdsl_generated::fingertip::case1::Scene` with the library's
//!   integrators, adaptive stiff methods at several tolerances and `exact`.
//! * diffsol, module [`diffsol_peer`]: the `diffsol` crate's BDF, TR-BDF2 and ESDIRK34 on
//!   `dx = A x + c`, dense (nalgebra and faer) and sparse (faer), the Jacobian given as the
//!   product `A v`.
//! * CasADi's generated C of the right-hand side and Jacobian, per call (module [`per_call`],
//!   `peers/casadi/`), beside the generated code and the twin.
//! * SciPy's `solve_ivp` (Radau, BDF, LSODA) runs in Python (`peers/scipy/bench.py`) on the
//!   export that [`Problem::export_json`] writes.

pub mod diffsol_peer;
pub mod generated;
pub mod per_call;

use ::bgdsl::System;
use bgdsl_runtime::{LinearScene, RuntimeModel};
use nalgebra::DMatrix;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The accuracy every contender must meet: worst CONVENTIONS §6 error at most 1e-6.
pub const TARGET: f64 = 1e-6;

/// The scene under test.
pub const SCENE: &str = "case1";

/// The paper's output grid: t = k 0.1 s, k = 0..=100.
pub const DT: f64 = 0.1;
pub const STEPS: usize = 100;

/// The output times, `k * DT` computed as products as the integrators do.
pub fn times() -> Vec<f64> {
    (0..=STEPS).map(|k| k as f64 * DT).collect()
}

/// `dx = A x + c` and the output map `[r4.ux, r4.uy] = C x + d`, as assembled at run time from
/// the model text by the run-time twin, with the exact reference at the output times.
#[derive(Clone, Debug)]
pub struct Problem {
    pub n: usize,
    /// `A`, dense.
    pub a: DMatrix<f64>,
    /// `A` in compressed sparse rows: row offsets, column indices, values.
    pub csr: (Vec<usize>, Vec<usize>, Vec<f64>),
    pub c: Vec<f64>,
    pub x0: Vec<f64>,
    /// `C`, 2 x n, rows r4.ux and r4.uy.
    pub out: DMatrix<f64>,
    pub out_offset: [f64; 2],
    pub t: Vec<f64>,
    /// The exact r4 displacement at `t`.
    pub reference: Vec<[f64; 2]>,
    /// Per-state scales for absolute tolerances: `bgdsl::integrate::scaled_atol` at rtol 1 (so
    /// `atol_i = rtol * scale_i` is the library's default rule).
    pub atol_scale: Vec<f64>,
}

impl Problem {
    /// Loads `models/fingertip.bg` at run time and assembles scene [`SCENE`].
    pub fn assemble() -> Problem {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/fingertip.bg");
        let model = RuntimeModel::load(std::path::Path::new(path))
            .unwrap_or_else(|e| panic!("cannot load the fingertip model: {e}"));
        let scene = model
            .scene(SCENE)
            .expect("the fingertip model has scene case1");
        let lin = LinearScene::dense(scene).expect("case1 is linear and autonomous");
        let a = lin.a_dense();
        let n = a.nrows();
        let mut x0 = vec![0.0; n];
        lin.initial_state(&mut x0);
        let c = lin.c().as_slice().to_vec();
        let names: Vec<&str> = (0..lin.n_outputs()).map(|i| lin.output_name(i)).collect();
        let col = |name: &str| {
            names
                .iter()
                .position(|&s| s == name)
                .unwrap_or_else(|| panic!("case1 has no output {name}"))
        };
        let (jx, jy) = (col("r4.ux"), col("r4.uy"));
        // The displacement outputs are linear in the state: probe them with unit vectors.
        let mut y = vec![0.0; lin.n_outputs()];
        let zero = vec![0.0; n];
        lin.outputs(0.0, &zero, &[], &mut y);
        let out_offset = [y[jx], y[jy]];
        let mut out = DMatrix::zeros(2, n);
        let mut e = vec![0.0; n];
        for i in 0..n {
            e[i] = 1.0;
            lin.outputs(0.0, &e, &[], &mut y);
            out[(0, i)] = y[jx] - out_offset[0];
            out[(1, i)] = y[jy] - out_offset[1];
            e[i] = 0.0;
        }
        let mut csr = (vec![0], Vec::new(), Vec::new());
        for r in 0..n {
            for k in 0..n {
                if a[(r, k)] != 0.0 {
                    csr.1.push(k);
                    csr.2.push(a[(r, k)]);
                }
            }
            csr.0.push(csr.1.len());
        }
        let t = times();
        let reference = bgdsl_tests::modal::reference(SCENE, &t);
        let atol_scale = crate::generated::default_atol(1.0);
        Problem {
            n,
            a,
            csr,
            c,
            x0,
            out,
            out_offset,
            t,
            reference,
            atol_scale,
        }
    }

    /// r4 from a state.
    pub fn r4(&self, x: &[f64]) -> [f64; 2] {
        let mut y = self.out_offset;
        for i in 0..self.n {
            y[0] += self.out[(0, i)] * x[i];
            y[1] += self.out[(1, i)] * x[i];
        }
        y
    }

    /// The export for the Python peers: JSON with `n`, `a` (row-major), `c`, `x0`, `out`
    /// (row-major, 2 x n), `out_offset`, `t`, `reference` (101 x 2), `atol_scale`.
    pub fn export_json(&self) -> String {
        let a: Vec<f64> = (0..self.n)
            .flat_map(|r| (0..self.n).map(move |k| (r, k)))
            .map(|(r, k)| self.a[(r, k)])
            .collect();
        let out: Vec<f64> = (0..2)
            .flat_map(|r| (0..self.n).map(move |k| (r, k)))
            .map(|(r, k)| self.out[(r, k)])
            .collect();
        serde_json::json!({
            "scene": SCENE,
            "target": TARGET,
            "n": self.n,
            "a": a,
            "c": self.c,
            "x0": self.x0,
            "out": out,
            "out_offset": self.out_offset,
            "t": self.t,
            "reference": self.reference,
            "atol_scale": self.atol_scale,
            "x_probe": crate::per_call::probe_state(self.n),
        })
        .to_string()
    }
}

/// CONVENTIONS §6 error of r4 samples against the reference: the worst column's largest |error|
/// over the samples relative to the column's largest |reference|.
pub fn error(got: &[[f64; 2]], reference: &[[f64; 2]]) -> f64 {
    if got.len() != reference.len() {
        return f64::INFINITY;
    }
    let mut e = bgdsl_tests::ColumnErr::new(2);
    for (a, b) in got.iter().zip(reference) {
        e.push(a, b);
    }
    let w = e.worst();
    if w.is_finite() { w } else { f64::INFINITY }
}

/// How a timing was taken: warm-up, then the median of `runs` runs.
#[derive(Clone, Copy, Debug)]
pub struct Timing {
    pub median: Duration,
    pub runs: usize,
}

/// Times `f`: a few warm-up calls, then as many runs as fit in `budget` (at least `min_runs`,
/// at most 10 000); the median. Inputs and outputs pass through `black_box`.
pub fn time<R>(budget: Duration, min_runs: usize, mut f: impl FnMut() -> R) -> Timing {
    let warm = Instant::now();
    let mut w = 0;
    while w < 3 || (warm.elapsed() < budget / 10 && w < 100) {
        black_box(f());
        w += 1;
    }
    let mut samples = Vec::new();
    let start = Instant::now();
    while samples.len() < min_runs || (start.elapsed() < budget && samples.len() < 10_000) {
        let t0 = Instant::now();
        black_box(f());
        samples.push(t0.elapsed());
    }
    samples.sort();
    Timing {
        median: samples[samples.len() / 2],
        runs: samples.len(),
    }
}

/// One tuned contender: what it is, the tolerances it needed, its error and its time.
#[derive(Clone, Debug)]
pub struct Entry {
    pub contender: String,
    pub method: String,
    pub tolerances: String,
    pub error: f64,
    pub median: Duration,
    pub runs: usize,
    /// The solver's work in one run: steps, rejections, factorizations (as the solver counts).
    pub work: String,
}

/// What one run returns: r4 at every sample and the solver's work counters.
pub type RunResult = Option<(Vec<[f64; 2]>, String)>;

/// A candidate setting of one method: a label for its tolerances and a run that returns the r4
/// samples (or `None` when the solver failed).
pub struct Candidate<'a> {
    pub tolerances: String,
    pub run: Box<dyn Fn() -> RunResult + 'a>,
}

/// Times every candidate of `cands` once a round, for `rounds` rounds within `budget`: per
/// round, each candidate's median over its share. Contenders timed seconds apart can see
/// different load on a shared machine; within a round they see nearly the same.
pub fn interleaved_rounds(
    cands: &[Candidate<'_>],
    budget: Duration,
    rounds: usize,
) -> Vec<Vec<Duration>> {
    let share = budget / (rounds * cands.len().max(1)) as u32;
    (0..rounds)
        .map(|_| {
            cands
                .iter()
                .map(|c| time(share, 3, || (c.run)()).median)
                .collect()
        })
        .collect()
}

/// Tunes one method: every candidate runs once and is scored; those meeting [`TARGET`] are
/// timed briefly and the fastest is timed again with `budget`. `None` when no candidate meets
/// the target (the most accurate one is then reported in `best_miss`).
pub fn tune(
    contender: &str,
    method: &str,
    candidates: Vec<Candidate<'_>>,
    reference: &[[f64; 2]],
    budget: Duration,
    best_miss: &mut Option<Entry>,
) -> Option<Entry> {
    let mut passing = Vec::new();
    for cand in &candidates {
        let (err, work) = (cand.run)().map_or((f64::INFINITY, String::new()), |(r, w)| {
            (error(&r, reference), w)
        });
        if err <= TARGET {
            let t = time(budget / 8, 5, || (cand.run)());
            passing.push((t.median, err, work, cand));
        } else if best_miss.as_ref().is_none_or(|m| err < m.error) {
            *best_miss = Some(Entry {
                contender: contender.into(),
                method: method.into(),
                tolerances: cand.tolerances.clone(),
                error: err,
                median: Duration::ZERO,
                runs: 0,
                work,
            });
        }
    }
    let (_, err, work, best) = passing.into_iter().min_by_key(|p| p.0)?;
    let t = time(budget, 20, || (best.run)());
    Some(Entry {
        contender: contender.into(),
        method: method.into(),
        tolerances: best.tolerances.clone(),
        error: err,
        median: t.median,
        runs: t.runs,
        work,
    })
}

/// A duration in the unit that reads best.
pub fn fmt_duration(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s < 1e-3 {
        format!("{:.1} us", s * 1e6)
    } else if s < 1.0 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}
