//! Every method on the model files with time functions, generated code and the run-time twin,
//! against closed-form solutions (the acceptance rows of "driving a simulator"):
//!
//! * `models/rc_loads.bg`: an RC circuit under `step` on the output grid and off it (t0 =
//!   0.537), `pulse(1, 0.5, 0.8)`, `ramp`, a late pulse (50..51 in a horizon of 100 sampled
//!   every 1 s) and a sine;
//! * `models/two_mass_loads.bg`: a 2-DOF mass-spring-damper under `step` + `pulse` on the
//!   first mass and `sin` on the second (and each alone).
//!
//! Adaptive methods must be within 10 rtol at rtol 1e-6 and 1e-9 (the worst state of the
//! CONVENTIONS §6 metric: per state, max |error| over the samples over max |reference|);
//! fixed-step methods keep their order (slope within 0.2) on the step scenes; `exact`, which
//! needs an autonomous linear scene, refuses the time functions with an error that says so.
//! The hand-written systems of `bgdsl/tests/suite/discontinuities.rs` test the same laws on the
//! library alone. The adaptive rows are docs/INTEGRATORS.md's table `discontinuities`
//! (checked here; `BGDSL_UPDATE_DOCS=1` writes the measured rows in).

use std::path::Path;

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use bgdsl_runtime::RuntimeModel;
use bgdsl_tests::time_loads::{
    RC_PATH, RC_SCENES, TWO_MASS, TWO_MASS_HORIZON, TWO_MASS_PATH, TWO_MASS_SAMPLE,
    TWO_MASS_SCENES, rc_scene,
};
use bgdsl_tests::{ColumnErr, convergence_slope as slope, doc_tables};

use crate::models::rc_loads;
use crate::models::two_mass_loads;

/// The adaptive methods, in `Method::ALL`'s order.
fn adaptive() -> Vec<Method> {
    Method::ALL
        .into_iter()
        .filter(|m| m.is_adaptive())
        .collect()
}

/// The bound for adaptive methods, in units of rtol.
const BOUND: f64 = 10.0;

/// trbdf2 at rtol 1e-9 takes a few hundred thousand steps on these horizons (it must, to be
/// that accurate: `Method::tolerance_scale`).
const MAX_STEPS: usize = 5_000_000;

/// A scene of one of the two models, on both engines.
struct Case {
    model: &'static str,
    scene: &'static str,
    grid: Grid,
    /// The exact state at `t`.
    exact: Box<dyn Fn(f64) -> Vec<f64>>,
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for s in RC_SCENES {
        let rc = rc_scene(s.name);
        out.push(Case {
            model: "rc_loads",
            scene: s.name,
            grid: Grid::up_to(0.0, s.horizon, s.sample),
            exact: Box::new(move |t| vec![rc.exact(t)]),
        });
    }
    for (scene, _, _) in TWO_MASS_SCENES {
        out.push(Case {
            model: "two_mass_loads",
            scene,
            grid: Grid::up_to(0.0, TWO_MASS_HORIZON, TWO_MASS_SAMPLE),
            exact: Box::new(move |t| TWO_MASS.exact(scene, t)),
        });
    }
    out
}

fn generated(model: &str, scene: &str) -> &'static dyn System {
    match model {
        "rc_loads" => rc_loads::scene(scene),
        "two_mass_loads" => two_mass_loads::scene(scene),
        _ => None,
    }
    .unwrap_or_else(|| panic!("no generated scene {model}/{scene}"))
}

/// Calls `f` with the scene's generated code and its twin, each named.
fn on_both_engines(model: &str, scene: &str, mut f: impl FnMut(&str, &dyn System)) {
    f("generated", generated(model, scene));
    f("twin", &twin(model, scene));
}

fn twin(model: &str, scene: &str) -> bgdsl_runtime::Scene {
    let path = if model == "rc_loads" {
        RC_PATH
    } else {
        TWO_MASS_PATH
    };
    let rt = RuntimeModel::load(Path::new(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
    rt.scene(scene)
        .unwrap_or_else(|| panic!("{path} has no scene {scene}"))
}

/// Runs `method` from rest over `grid`; the samples' worst-state error against `exact`.
fn error_of(
    sys: &dyn System,
    method: Method,
    grid: &Grid,
    opts: &Options<'_>,
    exact: &dyn Fn(f64) -> Vec<f64>,
) -> Result<f64, Error> {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), sys.n_inputs())];
    let mut iwork = vec![0; method.index_workspace_len(n)];
    let mut err = ColumnErr::new(n);
    integrate(
        sys,
        method,
        grid,
        opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |t, x| err.push(x, &exact(t)),
    )?;
    Ok(err.worst())
}

/// Absolute tolerances `1e-2 rtol` of the scale each state reaches.
fn atol_for(case: &Case, n: usize, rtol: f64) -> Vec<f64> {
    let mut scale = vec![0.0f64; n];
    for k in 0..=case.grid.n {
        let t = case.grid.t0 + k as f64 * case.grid.dt;
        for (s, v) in scale.iter_mut().zip((case.exact)(t)) {
            *s = s.max(v.abs());
        }
    }
    scale.iter().map(|s| 1e-2 * rtol * s.max(1e-6)).collect()
}

#[test]
fn adaptive_methods_meet_10_rtol_on_the_model_files() {
    let mut worst: f64 = 0.0;
    // Per method, the worst error over both engines (in rtol): RC at 1e-6, RC at 1e-9, 2-DOF
    // at 1e-6, 2-DOF at 1e-9.
    let methods = adaptive();
    let mut table = vec![[0.0f64; 4]; methods.len()];
    for case in cases() {
        on_both_engines(case.model, case.scene, |engine, sys| {
            for rtol in [1e-6, 1e-9] {
                let atol = atol_for(&case, sys.n_states(), rtol);
                let opts = Options {
                    rtol,
                    atol_per_state: Some(&atol),
                    max_steps: MAX_STEPS,
                    ..Options::default()
                };
                for &method in &methods {
                    let err =
                        error_of(sys, method, &case.grid, &opts, &case.exact).unwrap_or_else(|e| {
                            panic!("{}/{} {engine} {method}: {e}", case.model, case.scene)
                        });
                    println!(
                        "{:>14}/{:<13} {engine:>9} {method:>8} rtol {rtol:.0e}: error {err:.3e} \
                         = {:.2} rtol",
                        case.model,
                        case.scene,
                        err / rtol
                    );
                    assert!(
                        err <= BOUND * rtol,
                        "{}/{} on the {engine}, {method} at rtol {rtol:e}: {err:e}",
                        case.model,
                        case.scene
                    );
                    worst = worst.max(err / rtol);
                    let col =
                        usize::from(case.model == "two_mass_loads") * 2 + usize::from(rtol < 1e-7);
                    let row = methods.iter().position(|&m| m == method).unwrap();
                    table[row][col] = table[row][col].max(err / rtol);
                }
            }
        });
    }
    println!("worst: {worst:.2} rtol");
    let mut rows = vec![
        "| method | RC scenes, rtol 1e-6 | RC scenes, rtol 1e-9 | 2-DOF, rtol 1e-6 | 2-DOF, rtol \
         1e-9 |"
            .to_string(),
        "| --- | --- | --- | --- | --- |".to_string(),
    ];
    for (method, cols) in methods.iter().zip(&table) {
        let cells: Vec<String> = cols.iter().map(|r| format!("{r:.2} rtol")).collect();
        rows.push(format!("| `{method}` | {} |", cells.join(" | ")));
    }
    if let Err(e) = doc_tables::check("docs/INTEGRATORS.md", "discontinuities", &rows) {
        panic!("{e}");
    }
}

#[test]
fn fixed_step_methods_keep_their_order_on_the_step_scenes() {
    // Steps 0.1 / m on an output grid of 0.1: the step at 0.537 splits [0.5, 0.6].
    let grid = Grid::up_to(0.0, 3.0, 0.1);
    for scene in ["step", "step_off_grid"] {
        let rc = rc_scene(scene);
        let exact = move |t: f64| vec![rc.exact(t)];
        on_both_engines("rc_loads", scene, |engine, sys| {
            for (method, order, ms) in [
                (Method::Rk4, 4.0, &[1usize, 2, 4, 8][..]),
                (Method::Trapezoid, 2.0, &[1, 2, 4, 8, 16][..]),
                (Method::Midpoint, 2.0, &[1, 2, 4, 8, 16][..]),
            ] {
                let mut hs = Vec::new();
                let mut errs = Vec::new();
                for &m in ms {
                    let h = 0.1 / m as f64;
                    let opts = Options {
                        h: Some(h),
                        ..Options::default()
                    };
                    let err = error_of(sys, method, &grid, &opts, &exact)
                        .unwrap_or_else(|e| panic!("{scene} {engine} {method} h {h}: {e}"));
                    hs.push(h);
                    errs.push(err);
                }
                let p = slope(&hs, &errs);
                println!("rc_loads/{scene} {engine} {method}: errors {errs:.3?}, slope {p:.3}");
                assert!(
                    (p - order).abs() <= 0.2,
                    "{scene} on the {engine}, {method}: slope {p} (order {order})"
                );
            }
        });
    }
}

#[test]
fn exact_refuses_time_functions_and_verlet_refuses_damping() {
    for case in cases() {
        on_both_engines(case.model, case.scene, |engine, sys| {
            let opts = Options {
                h: Some(case.grid.dt / 4.0),
                ..Options::default()
            };
            for method in [Method::Exact, Method::Verlet] {
                match error_of(sys, method, &case.grid, &opts, &case.exact) {
                    Err(Error::NotApplicable { method: m, reason }) => {
                        assert_eq!(m, method);
                        println!("{}/{} {engine} {method}: {reason}", case.model, case.scene);
                        assert!(!reason.is_empty());
                    }
                    other => panic!(
                        "{}/{} {engine} {method}: expected NotApplicable, got {other:?}",
                        case.model, case.scene
                    ),
                }
            }
        });
    }
}
