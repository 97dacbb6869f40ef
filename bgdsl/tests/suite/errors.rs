//! Failures are error values, never panics: non-finite derivatives, step-size underflow,
//! step limits, singular iteration matrices, methods that do not apply, short workspaces,
//! bad arguments. And the method names round-trip.

use crate::common;

use bgdsl::StateKind;
use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use common::{Constraints, TestSystem, oscillator, run, van_der_pol};

/// `q' = p`, `p' = 1` (q = t^2 / 2), except that the derivative is NaN once `q > threshold`.
/// Separable, so `verlet` applies; declared linear and autonomous so that `exact` applies too
/// (with `threshold < 0` its constant term is already NaN).
fn nan_beyond(threshold: f64) -> TestSystem {
    use StateKind::{Displacement as Q, Momentum as P};
    TestSystem {
        kinds: vec![Q, P],
        rows: vec![0],
        cols: vec![1],
        f: Box::new(move |_, x, dx| {
            if x[0] > threshold {
                dx.fill(f64::NAN);
            } else {
                dx[0] = x[1];
                dx[1] = 1.0;
            }
        }),
        jac: Box::new(|_, _, v| v[0] = 1.0),
        linear: true,
        autonomous: true,
        x0: vec![0.0, 0.0],
        constraints: Constraints::none(),
    }
}

#[test]
fn every_method_reports_a_nan_derivative() {
    for threshold in [0.5, -1.0] {
        let sys = nan_beyond(threshold);
        for method in Method::ALL {
            if method == Method::Exact && threshold > 0.0 {
                // exact evaluates f once, at the origin, where this one is still finite.
                continue;
            }
            let r = run(&sys, method, Grid::new(0.0, 0.1, 20), &Options::default());
            println!(
                "{method}, NaN beyond q = {threshold}: {r:?}",
                r = r.as_ref().err()
            );
            assert!(
                matches!(r, Err(Error::NonFinite { .. })),
                "{method}: expected NonFinite, got {:?}",
                r.map(|(_, s)| s)
            );
        }
    }
}

/// `x' = x^2`, `x(0) = 1`: blows up at t = 1.
fn blow_up() -> TestSystem {
    TestSystem {
        kinds: vec![StateKind::Displacement],
        rows: vec![0],
        cols: vec![0],
        f: Box::new(|_, x, dx| dx[0] = x[0] * x[0]),
        jac: Box::new(|_, x, v| v[0] = 2.0 * x[0]),
        linear: false,
        autonomous: true,
        x0: vec![1.0],
        constraints: Constraints::none(),
    }
}

#[test]
fn adaptive_methods_report_step_size_underflow() {
    // The numerical solution blows up where its own error lets it: near t = 1 at the default
    // rtol = 1e-6 (the second-order trbdf2 blows up 4e-5 early), within 1e-6 of it at
    // rtol = 1e-10.
    let sys = blow_up();
    // trbdf2 works to 4e-15 at rtol 1e-10 (`Method::tolerance_scale`) and needs just over
    // a million steps to reach the singularity.
    let tight = Options {
        rtol: 1e-10,
        atol: 1e-10,
        max_steps: 3_000_000,
        ..Options::default()
    };
    for (opts, distance) in [(Options::default(), 1e-3), (tight, 1e-6)] {
        for method in Method::ALL.into_iter().filter(|m| m.is_adaptive()) {
            let r = run(&sys, method, Grid::new(0.0, 0.5, 4), &opts);
            check_underflow(method, opts.rtol, distance, r.map(|r| r.1));
        }
    }
}

fn check_underflow(
    method: Method,
    rtol: f64,
    distance: f64,
    r: Result<bgdsl::integrate::Stats, Error>,
) {
    match r {
        Err(Error::StepSizeTooSmall { t, h }) => {
            println!("{method} rtol {rtol:e}: step size {h:e} too small at t = {t}");
            assert!(
                (t - 1.0).abs() < distance,
                "{method}: stopped at {t}, not within {distance} of 1"
            );
        }
        other => panic!("{method}: expected StepSizeTooSmall, got {other:?}"),
    }
}

#[test]
fn adaptive_methods_report_max_steps() {
    let sys = oscillator(1.0, 4.0, 0.5, 1.0);
    let opts = Options {
        h_max: Some(1e-4),
        max_steps: 100,
        ..Options::default()
    };
    for method in Method::ALL.into_iter().filter(|m| m.is_adaptive()) {
        let r = run(&sys, method, Grid::new(0.0, 0.1, 10), &opts);
        assert!(
            matches!(r, Err(Error::MaxSteps { steps: 100, .. })),
            "{method}: {:?}",
            r.map(|r| r.1)
        );
    }
}

#[test]
fn singular_iteration_matrix_is_reported() {
    // x' = 20 x with h = 0.1: I - (h/2) J = 0.
    let sys = TestSystem {
        kinds: vec![StateKind::Displacement],
        rows: vec![0],
        cols: vec![0],
        f: Box::new(|_, x, dx| dx[0] = 20.0 * x[0]),
        jac: Box::new(|_, _, v| v[0] = 20.0),
        linear: true,
        autonomous: true,
        x0: vec![1.0],
        constraints: Constraints::none(),
    };
    for method in [Method::Trapezoid, Method::Midpoint] {
        let r = run(&sys, method, Grid::new(0.0, 0.1, 3), &Options::default());
        assert!(
            matches!(r, Err(Error::SingularMatrix { t: 0.0 })),
            "{method}: {:?}",
            r.err()
        );
    }
}

#[test]
fn verlet_refuses_a_damped_system() {
    let sys = oscillator(1.0, 4.0, 0.5, 0.0);
    let r = run(
        &sys,
        Method::Verlet,
        Grid::new(0.0, 0.1, 3),
        &Options::default(),
    );
    match r {
        Err(
            e @ Error::NotApplicable {
                method: Method::Verlet,
                ..
            },
        ) => println!("{e}"),
        other => panic!("expected NotApplicable, got {:?}", other.map(|r| r.1)),
    }
}

#[test]
fn exact_refuses_nonlinear_and_non_autonomous_systems() {
    let nonlinear = van_der_pol(1e-6);
    let mut forced = oscillator(1.0, 4.0, 0.5, 0.0);
    forced.autonomous = false;
    for sys in [nonlinear, forced] {
        let r = run(
            &sys,
            Method::Exact,
            Grid::new(0.0, 0.1, 3),
            &Options::default(),
        );
        match r {
            Err(
                e @ Error::NotApplicable {
                    method: Method::Exact,
                    ..
                },
            ) => println!("{e}"),
            other => panic!("expected NotApplicable, got {:?}", other.map(|r| r.1)),
        }
    }
}

#[test]
fn short_workspaces_are_reported() {
    let sys = oscillator(1.0, 4.0, 0.5, 1.0);
    let nnz = 3;
    for method in Method::ALL {
        let needed = method.workspace_len(2, nnz, 0);
        let ineeded = method.index_workspace_len(2);
        let mut x = [1.0, 0.0];
        let mut work = vec![0.0; needed - 1];
        let mut iwork = vec![0; ineeded];
        let grid = Grid::new(0.0, 0.1, 3);
        let opts = Options::default();
        let r = integrate(
            &sys,
            method,
            &grid,
            &opts,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |_, _| {},
        );
        assert_eq!(
            r,
            Err(Error::WorkspaceTooSmall {
                needed,
                got: needed - 1
            }),
            "{method}"
        );
        if ineeded > 0 {
            let mut work = vec![0.0; needed];
            let mut iwork = vec![0; ineeded - 1];
            let r = integrate(
                &sys,
                method,
                &grid,
                &opts,
                &[],
                &mut x,
                Workspace::new(&mut work, &mut iwork),
                |_, _| {},
            );
            assert_eq!(
                r,
                Err(Error::IndexWorkspaceTooSmall {
                    needed: ineeded,
                    got: ineeded - 1
                }),
                "{method}"
            );
        }
    }
}

#[test]
fn bad_arguments_are_reported() {
    let sys = oscillator(1.0, 4.0, 0.5, 1.0);
    let cases = [
        (Grid::new(0.0, 0.0, 3), Options::default()),
        (Grid::new(0.0, f64::NAN, 3), Options::default()),
        (
            Grid::new(0.0, 0.1, 3),
            Options {
                h: Some(-0.1),
                ..Options::default()
            },
        ),
        (
            Grid::new(0.0, 0.1, 3),
            Options {
                rtol: f64::NAN,
                ..Options::default()
            },
        ),
    ];
    for (grid, opts) in cases {
        for method in Method::ALL {
            let r = run(&sys, method, grid, &opts);
            if method.is_adaptive() || opts.rtol.is_finite() {
                assert!(
                    matches!(r, Err(Error::InvalidArgument { .. })),
                    "{method}: {grid:?}"
                );
            }
        }
    }
}

#[test]
fn every_method_parses_from_and_prints_its_name() {
    let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
    assert_eq!(
        names,
        [
            "rk4",
            "dopri5",
            "radau5",
            "rodas4",
            "rodas5",
            "trbdf2",
            "esdirk34",
            "trapezoid",
            "midpoint",
            "verlet",
            "exact"
        ]
    );
    for m in Method::ALL {
        assert_eq!(m.name().parse::<Method>(), Ok(m));
        assert_eq!(m.to_string(), m.name());
    }
    assert!("rodas".parse::<Method>().is_err());
    assert!("RK4".parse::<Method>().is_err());
}

#[test]
fn an_empty_grid_delivers_the_initial_state_only() {
    // Undamped, so that every method applies.
    let sys = oscillator(1.0, 4.0, 0.0, 1.0);
    for method in Method::ALL {
        let (samples, stats) = run(&sys, method, Grid::new(2.0, 0.1, 0), &Options::default())
            .unwrap_or_else(|e| panic!("{method}: {e}"));
        assert_eq!(samples, vec![(2.0, vec![1.0, 0.0])]);
        assert_eq!(stats.accepted, 0);
    }
}
