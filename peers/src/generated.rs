//! The generated engine: `bgdsl_generated::fingertip::case1::Scene` with the library's
//! integrators. A run allocates its workspaces, (optionally) derives the default per-state
//! absolute tolerances with `scaled_atol`, integrates and records r4 at every sample: all of it
//! is what a user's simulation does, so all of it is timed. r4 is recorded as the diffsol peer
//! records it, through the twin's two output rows ([`Problem::r4`]), so that both do the same
//! work per sample and the comparison is of the integrators (the scene's `outputs` would
//! compute all 45 outputs).

use crate::{Candidate, Entry, Problem, RunResult, STEPS, tune};
use bgdsl::System;
use bgdsl::integrate::{
    Grid, Method, Options, Workspace, integrate, scaled_atol, scaled_atol_index_workspace_len,
    scaled_atol_workspace_len,
};
use bgdsl_generated::fingertip::case1::Scene;
use std::time::Duration;

/// How the absolute tolerances are chosen.
#[derive(Clone, Copy, Debug)]
pub enum Atol {
    /// The library's default: `scaled_atol` (a coarse pilot run) inside the timed run.
    Scaled,
    /// `atol_i = rtol * scale_i`, the same rule computed once beforehand (what the peers get).
    PerState,
    /// One `atol` for every state.
    Scalar(f64),
}

const GRID: Grid = Grid::new(0.0, crate::DT, STEPS);

/// The default per-state absolute tolerances of the generated model at `rtol`.
pub fn default_atol(rtol: f64) -> Vec<f64> {
    let sys = Scene;
    let mut x0 = vec![0.0; sys.n_states()];
    sys.initial_state(&mut x0);
    bgdsl_studies::common::default_atol(&sys, &x0, &[], &GRID, rtol)
}

/// One whole simulation; `None` when the integrator fails.
pub fn simulate(
    p: &Problem,
    method: Method,
    rtol: f64,
    atol: Atol,
    per_state: &[f64],
) -> RunResult {
    let sys = Scene;
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let mut atol_v = vec![0.0; n];
    let mut opts = Options {
        rtol,
        ..Options::DEFAULT
    };
    match atol {
        Atol::Scaled => {
            let mut work = vec![0.0; scaled_atol_workspace_len(n, sys.jacobian_nnz(), 0)];
            let mut iwork = vec![0; scaled_atol_index_workspace_len(n)];
            scaled_atol(
                &sys,
                &x,
                &[],
                &GRID,
                rtol,
                &mut work,
                &mut iwork,
                &mut atol_v,
            );
            opts.atol_per_state = Some(&atol_v);
        }
        Atol::PerState => opts.atol_per_state = Some(per_state),
        Atol::Scalar(a) => opts.atol = a,
    }
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; method.index_workspace_len(n)];
    let mut r4 = Vec::with_capacity(STEPS + 1);
    let s = integrate(
        &sys,
        method,
        &GRID,
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |_t, xk| r4.push(p.r4(xk)),
    )
    .ok()?;
    let work = format!(
        "{} steps, {} rejected, {} LU",
        s.accepted, s.rejected, s.lu_decomps
    );
    Some((r4, work))
}

/// The adaptive stiff methods tried.
pub const METHODS: [Method; 5] = [
    Method::Rodas4,
    Method::Rodas5,
    Method::Radau5,
    Method::Esdirk34,
    Method::Trbdf2,
];

/// The relative tolerances tried.
pub const RTOLS: [f64; 11] = [
    1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9,
];

/// The settings tried for one adaptive method: every relative tolerance of [`RTOLS`] with four
/// rules for the absolute ones.
pub fn candidates(p: &Problem, method: Method) -> Vec<Candidate<'_>> {
    let mut cands = Vec::new();
    for rtol in RTOLS {
        let per_state: Vec<f64> = p.atol_scale.iter().map(|s| s * rtol).collect();
        let modes = [
            (Atol::Scaled, "default scaled_atol".to_string()),
            (Atol::PerState, "per-state".to_string()),
            (Atol::Scalar(rtol * 1e-3), format!("{:.0e}", rtol * 1e-3)),
            (Atol::Scalar(rtol * 1e-4), format!("{:.0e}", rtol * 1e-4)),
        ];
        for (mode, label) in modes {
            let ps = per_state.clone();
            cands.push(Candidate {
                tolerances: format!("rtol {rtol:.0e}, atol {label}"),
                run: Box::new(move || simulate(p, method, rtol, mode, &ps)),
            });
        }
    }
    cands
}

/// Every adaptive stiff method tuned (the fastest setting meeting the target each), then
/// `exact`. Methods that never meet the target come back in `misses`.
pub fn entries(p: &Problem, budget: Duration, misses: &mut Vec<Entry>) -> Vec<Entry> {
    assert_eq!(
        Scene.n_states(),
        p.n,
        "the generated model and the twin agree on n"
    );
    assert_eq!(
        (Scene.output_name(0), Scene.output_name(1)),
        ("r4.ux", "r4.uy")
    );
    let mut out = Vec::new();
    for method in METHODS {
        let cands = candidates(p, method);
        let mut miss = None;
        match tune(
            "bgdsl (generated)",
            method.name(),
            cands,
            &p.reference,
            budget,
            &mut miss,
        ) {
            Some(e) => out.push(e),
            None => misses.extend(miss),
        }
    }
    let exact = vec![Candidate {
        tolerances: "-".into(),
        run: Box::new(|| simulate(p, Method::Exact, 1e-6, Atol::Scalar(1e-9), &[])),
    }];
    let mut miss = None;
    match tune(
        "bgdsl (generated)",
        "exact",
        exact,
        &p.reference,
        budget,
        &mut miss,
    ) {
        Some(e) => out.push(e),
        None => misses.extend(miss),
    }
    // The embedded API the scene emits for the same map, no integrator around it: the column
    // form `exact_step` with every output at every sample, and the modal form with r4 alone
    // (its two states through two rows of V).
    let embedded: [(&str, Candidate<'_>); 3] = [
        (
            "exact_step loop",
            Candidate {
                tolerances: "- (all outputs)".into(),
                run: Box::new(exact_step_run),
            },
        ),
        (
            "exact_step loop",
            Candidate {
                tolerances: "- (r4 only)".into(),
                run: Box::new(exact_step_r4_run),
            },
        ),
        (
            "exact modal",
            Candidate {
                tolerances: "- (r4 only)".into(),
                run: Box::new(modal_r4_run),
            },
        ),
    ];
    for (method, cand) in embedded {
        let mut miss = None;
        match tune(
            "bgdsl (generated)",
            method,
            vec![cand],
            &p.reference,
            budget,
            &mut miss,
        ) {
            Some(e) => out.push(e),
            None => misses.extend(miss),
        }
    }
    out
}

/// The whole case1 run through the emitted `exact_step` (column form): 100 steps, every output
/// at each of the 101 samples, r4 kept.
fn exact_step_run() -> RunResult {
    use bgdsl_generated::fingertip::case1 as s;
    let mut x = [0.0; s::N];
    s::Scene.initial_state(&mut x);
    let mut y = [0.0; s::NY];
    let mut r4 = Vec::with_capacity(STEPS + 1);
    for k in 0..=STEPS {
        if k > 0 {
            s::exact_step(&mut x, &[]);
        }
        s::outputs(k as f64 * crate::DT, &x, &[], &mut y);
        r4.push([y[0], y[1]]);
    }
    Some((r4, format!("{STEPS} steps, 0 rejected, 0 LU")))
}

/// The whole case1 run through the emitted `exact_step` with r4 alone: its two states read at
/// each of the 101 samples.
fn exact_step_r4_run() -> RunResult {
    use bgdsl_generated::fingertip::case1 as s;
    let pos = |name: &str| s::STATE_NAMES.iter().position(|&n| n == name);
    let (ix, iy) = (pos("K[r4.x]")?, pos("K[r4.y]")?);
    let mut x = [0.0; s::N];
    s::Scene.initial_state(&mut x);
    let mut r4 = Vec::with_capacity(STEPS + 1);
    for k in 0..=STEPS {
        if k > 0 {
            s::exact_step(&mut x, &[]);
        }
        r4.push([x[ix], x[iy]]);
    }
    Some((r4, format!("{STEPS} steps, 0 rejected, 0 LU")))
}

/// The whole case1 run in the emitted modal form: `modal_step` 100 times, r4's two states
/// through two rows of V at each of the 101 samples.
fn modal_r4_run() -> RunResult {
    use bgdsl_generated::fingertip::case1 as s;
    let pos = |name: &str| s::STATE_NAMES.iter().position(|&n| n == name);
    let (ix, iy) = (pos("K[r4.x]")?, pos("K[r4.y]")?);
    let mut x = [0.0; s::N];
    s::Scene.initial_state(&mut x);
    let mut z = [0.0; s::N];
    s::to_modal(&x, &mut z);
    let mut r4 = Vec::with_capacity(STEPS + 1);
    for k in 0..=STEPS {
        if k > 0 {
            s::modal_step(&mut z, &[]);
        }
        r4.push([s::modal_state(ix, &z)?, s::modal_state(iy, &z)?]);
    }
    Some((r4, format!("{STEPS} steps, 0 rejected, 0 LU")))
}

/// The set-up share of `exact`: the time of `discretize_system` alone (the Padé `e^{A h}` of
/// the 56 x 56 matrix and `Gamma`), median as [`crate::time`] takes it.
pub fn exact_setup_time(budget: Duration) -> Duration {
    use bgdsl::integrate::discretize_system;
    let sys = Scene;
    let n = sys.n_states();
    let mut phi = vec![0.0; n * n];
    let mut gamma = vec![0.0; n];
    let mut work = vec![0.0; Method::Exact.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; Method::Exact.index_workspace_len(n)];
    crate::time(budget, 20, || {
        discretize_system(
            &sys,
            &[],
            crate::DT,
            &mut phi,
            &mut gamma,
            &mut work,
            &mut iwork,
        )
        .expect("case1 discretizes");
        phi[0]
    })
    .median
}
