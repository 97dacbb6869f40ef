//! A load that would invert an element of a Neo-Hookean pad (issue #11: "1e4 x case1 at r4")
//! ends in the named error or in a valid state, never in NaN: eight methods, on the generated
//! scene and on the twin (models/large_deformation/neo_hookean_6x2.bg, its `press` scene with
//! the r4 load an input).
//!
//! The Neo-Hookean energy grows without bound as an element's area ratio J goes to 0, so the
//! exact motion never inverts an element: the adaptive methods follow it into a valid, deeply
//! squeezed state, rejecting every candidate step that would invert one. A fixed step cannot
//! be retried smaller, so a fixed-step method that would take an element to J <= 0 stops
//! with the error naming it.

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use bgdsl_runtime::RuntimeModel;

bgdsl::model!(
    scenes = [press],
    file = "../models/large_deformation/neo_hookean_6x2.bg"
);

/// 1e4 times case1's 0.01 N, downwards at r4.
const FY: f64 = -1e4 * 0.01;

/// Runs `sys` under a downward r4 load `fy` for 1 s (fixed-step methods at h = 1 ms); checks
/// that every sample is finite and admissible; returns the final state or how the run ended.
fn press(sys: &dyn System, method: Method, fy: f64) -> Result<Vec<f64>, Error> {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let u = [0.0, fy];
    let opts = Options {
        h: (!method.is_adaptive()).then_some(1e-3),
        ..Options::default()
    };
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), sys.n_inputs())];
    let mut iwork = vec![0; method.index_workspace_len(n)];
    integrate(
        sys,
        method,
        &Grid::up_to(0.0, 1.0, 0.01),
        &opts,
        &u,
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |t, x| {
            assert!(
                x.iter().all(|v| v.is_finite()),
                "{method:?}: NaN at t = {t}"
            );
            assert_eq!(
                sys.violated_constraint(t, x, &u),
                None,
                "{method:?} at t = {t}"
            );
        },
    )?;
    Ok(x)
}

#[test]
fn a_load_that_would_invert_an_element_ends_in_the_named_error_or_a_valid_state() {
    let model = RuntimeModel::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/large_deformation/neo_hookean_6x2.bg"
    )))
    .unwrap();
    let twin = model.scene("press").unwrap();
    let generated = &neo_hookean_6x2::press::Scene;
    // One J per triangle of the 6 x 2 pad.
    assert_eq!((generated.n_constraints(), twin.n_constraints()), (24, 24));
    for (engine, sys) in [("generated", generated as &dyn System), ("twin", &twin)] {
        for method in [
            Method::Rodas4,
            Method::Rodas5,
            Method::Radau5,
            Method::Trbdf2,
            Method::Esdirk34,
            Method::Dopri5,
        ] {
            let x = press(sys, method, FY).unwrap_or_else(|e| panic!("{engine} {method:?}: {e}"));
            // A valid state, deeply squeezed: the smallest J (on the twin's tape) is far
            // below the 0.85 or so of case1's load, and still positive.
            let j = twin.constraint_values(1.0, &x, &[0.0, FY]);
            let min_j = j.iter().fold(f64::INFINITY, |m, &v| m.min(v));
            println!("{engine} {method:?}: valid at t = 1 s, min J = {min_j:.4}");
            assert!(
                min_j > 0.0 && min_j < 0.5,
                "{engine} {method:?}: min J = {min_j}"
            );
        }
        for method in [Method::Trapezoid, Method::Rk4] {
            match press(sys, method, FY) {
                Err(Error::Inadmissible { t, constraint }) => {
                    let name = sys.constraint_name(constraint);
                    println!("{engine} {method:?}: {name} at t = {t:.4e}");
                    assert!(name.starts_with("pad.e") && name.ends_with(".J"), "{name}");
                    assert!((0.0..1.0).contains(&t), "{engine} {method:?}: t = {t}");
                }
                other => panic!("{engine} {method:?}: expected the named inversion, got {other:?}"),
            }
        }
    }
    // At case1's load every method runs through, fixed steps included.
    for (engine, sys) in [("generated", generated as &dyn System), ("twin", &twin)] {
        for method in [Method::Rodas4, Method::Trapezoid] {
            assert!(press(sys, method, -0.01).is_ok(), "{engine} {method:?}");
        }
    }
}
