//! `exact` from undamped to very stiff dissipation (issue 15, item 1): the fingertip with
//! dashpots R = 0 ... 1e9 N s/m per DOF (tests/models/fingertip_stiff.bg), at the paper's
//! output step and at steps up to 1e9 s, through the generated simulator (the compile-time
//! step map where the step is the scene's own, else the run-time exponential) and the
//! run-time twin. References, independent of the integrators and of the compiler: the modal
//! solution of tests/src/modal.rs at every sample, and the static deflection `Kf^-1 F` from
//! the FEM library's own factorization.

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use bgdsl_codegen::fem::{Mesh, Split};
use bgdsl_runtime::RuntimeModel;
use bgdsl_tests::modal::Fingertip;
use std::path::Path;

bgdsl::model!(file = "models/fingertip_stiff.bg");

/// The scenes with their dashpot constant (N s/m).
const SCENES: [(&str, f64); 12] = [
    ("r0_grid", 0.0),
    ("r1e3_grid", 1e3),
    ("r1e6_grid", 1e6),
    ("r1e9_grid", 1e9),
    ("r0_h1e9", 0.0),
    ("r1_h1e9", 1.0),
    ("r10_h1e9", 10.0),
    ("r1e3_h1e9", 1e3),
    ("r1e6_h1e9", 1e6),
    ("r1e9_h1e9", 1e9),
    ("r1e9_h1e3", 1e9),
    ("r1e9_h1e6", 1e9),
];

/// The modal decomposition of the pad with the case1 load and dashpots `r`.
fn pad(r: f64) -> Fingertip {
    let mesh = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).unwrap();
    Fingertip::new(&[(mesh.top_index(3).unwrap(), [0.0, -0.01])], r)
}

/// The free displacements (the first 28 states) at every sample of `exact` on `grid`.
fn run(sys: &dyn System, grid: &Grid) -> Result<Vec<Vec<f64>>, Error> {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let method = Method::Exact;
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; method.index_workspace_len(n)];
    let mut q = Vec::new();
    integrate(
        sys,
        method,
        grid,
        &Options::default(),
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |_, x| q.push(x[..28].to_vec()),
    )?;
    Ok(q)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// CONVENTIONS §6: the largest max-norm error over the samples over the largest max-norm of the
/// reference.
fn rel_err(run: &[Vec<f64>], reference: &[Vec<f64>]) -> f64 {
    let scale = reference.iter().map(|r| max_abs(r)).fold(0.0, f64::max);
    let err = run
        .iter()
        .zip(reference)
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    err / scale
}

/// Checks one scene through one engine: against the modal solution at every sample (within
/// `modal_tol`) and, when damped over a long enough horizon, the static limit to 1e-9.
fn check(
    engine: &str,
    sys: &dyn System,
    name: &str,
    r: f64,
    grid: &Grid,
    failures: &mut Vec<String>,
) {
    let pad = pad(r);
    // The state holds the free displacements in the FEM library's free order: r4's are
    // where the modal module says.
    for (k, &dof) in pad.r4_dofs().iter().enumerate() {
        let mut x = vec![0.0; sys.n_states()];
        x[dof] = 1.0;
        let mut y = vec![0.0; sys.n_outputs()];
        sys.outputs(0.0, &x, &[], &mut y);
        assert_eq!((sys.output_name(k), y[k]), (["r4.ux", "r4.uy"][k], 1.0));
    }
    let q = match run(sys, grid) {
        Ok(q) => q,
        Err(e) => {
            failures.push(format!("{engine} {name}: {e}"));
            return;
        }
    };
    let times: Vec<f64> = (0..q.len()).map(|k| k as f64 * grid.dt).collect();
    let reference: Vec<Vec<f64>> = times.iter().map(|&t| pad.displacement(t)).collect();
    let err = rel_err(&q, &reference);
    // The undamped pad's phase is conditioned by w_max t: a relative change of eps in the
    // fastest frequency (61.6 rad/s) moves the solution by eps w_max t, in the modal
    // reference as in any exponential. Damped scenes are conditioned by their data only.
    let t_end = grid.dt * grid.n as f64;
    let w_max = pad.eigenvalues().last().unwrap().sqrt() / 0.1;
    let modal_tol = if r == 0.0 {
        1e-12f64.max(4.0 * f64::EPSILON * w_max * t_end)
    } else {
        1e-12
    };
    println!(
        "{engine:9} {name:10} R {r:7.0e} h {:7.1e}: vs modal {err:.2e} (tol {modal_tol:.1e})",
        grid.dt
    );
    if err > modal_tol || err.is_nan() {
        failures.push(format!(
            "{engine} {name}: {err:e} off the modal solution (tol {modal_tol:e})"
        ));
    }
    if r > 0.0 && grid.dt >= 1e9 {
        let exact = pad.static_displacement();
        let last = q.last().unwrap();
        let e = last
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / max_abs(&exact);
        println!("{engine:9} {name:10} static limit at t = {t_end:.0e}: {e:.2e}");
        if e > 1e-9 || e.is_nan() {
            failures.push(format!("{engine} {name}: static limit off by {e:e}"));
        }
    }
}

#[test]
fn exact_is_accurate_from_undamped_to_stiff_dissipation() {
    let twin = RuntimeModel::load(Path::new("models/fingertip_stiff.bg")).unwrap();
    let mut failures = Vec::new();
    for (name, r) in SCENES {
        let gen_sys = fingertip_stiff::scene(name).unwrap();
        let twin_sys = twin.scene(name).unwrap();
        let h = twin_sys.sample().unwrap();
        let steps = (twin_sys.horizon().unwrap() / h).round() as usize;
        let grid = Grid::new(0.0, h, steps);
        check("generated", gen_sys, name, r, &grid, &mut failures);
        check("twin", &twin_sys, name, r, &grid, &mut failures);
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The compile-time map is the one in use at the scene's own step, and at R = 1e9 it keeps
/// the stiffness term: `A Gamma = (Phi - I) c` holds row by row, which the textbook squaring
/// on `Phi` breaks.
#[test]
fn compile_time_map_is_emitted_for_stiff_scenes() {
    for (name, _) in SCENES {
        let sys = fingertip_stiff::scene(name).unwrap();
        let map = sys
            .exact_map()
            .unwrap_or_else(|| panic!("{name}: no compile-time map"));
        assert!(map.phi_cols.iter().chain(map.gamma).all(|v| v.is_finite()));
    }
}
