//! Admissible states: the integrators never accept a state that violates one of the system's
//! constraints (`System::violated_constraint`), with every method, on hand-written systems
//! with closed-form solutions:
//!
//! * an overdamped oscillator `q'' + 101 q' + 100 q = 0` from `q = 1` with a floor `q > 0`:
//!   the solution `(100 e^-t - e^-100t) / 99` stays inside, but once it is below the
//!   absolute tolerance an explicit method's steps grow to the stability limit of the fast
//!   mode, whose error (of the other sign) then pushes `q` below 0; with the constraint no
//!   accepted state does, and the run matches the closed form;
//! * a falling mass `q' = p`, `p' = -1` from `q = 1` with a floor `q > 0`: the solution
//!   `q = 1 - t^2/2` leaves the domain at `t = sqrt 2`, and every method stops there with
//!   `Error::Inadmissible` naming the floor (adaptive methods within 1e-12 of `sqrt 2`,
//!   fixed-step ones at the start of the step that crosses it);
//! * `x' = -exp(ln x)` (`-x` inside, NaN outside): never a NaN sample;
//! * a constraint that never binds changes nothing, bit for bit.

use crate::common;

use bgdsl::integrate::{Error, Grid, Integrator, Method, Options, Stats, Workspace, integrate};
use bgdsl::{StateKind, System};
use common::{Constraints, TestSystem};

/// Accepted states `(t, x)`.
type Steps = Vec<(f64, Vec<f64>)>;

use StateKind::{Displacement as Q, Momentum as P};

/// Two constraints on `x[0]`: a ceiling `10 - x > 0` (#0, never reached here) and a floor
/// `x > 0` (#1). NaN violates the first it meets.
fn ceiling_and_floor(_t: f64, x: &[f64]) -> Option<usize> {
    if violated(10.0 - x[0]) {
        Some(0)
    } else if violated(x[0]) {
        Some(1)
    } else {
        None
    }
}

/// `g > 0` fails (NaN fails it too).
fn violated(g: f64) -> bool {
    g.is_nan() || g <= 0.0
}

const NAMES: [&str; 2] = ["ceiling.gap", "floor.gap"];
const FLOOR: usize = 1;

/// `x' = -x`, `x(0) = 1`: `x = e^-t`, inside `x > 0` for ever. With `constrained` false the
/// same system without constraints.
fn decay(constrained: bool) -> TestSystem {
    TestSystem {
        kinds: vec![Q],
        rows: vec![0],
        cols: vec![0],
        f: Box::new(|_, x, dx| dx[0] = -x[0]),
        jac: Box::new(|_, _, v| v[0] = -1.0),
        linear: true,
        x0: vec![1.0],
        autonomous: true,
        constraints: Constraints::new(if constrained { &NAMES } else { &[] }, ceiling_and_floor),
    }
}

/// `q' = p`, `p' = -100 q - 101 p` from `q = 1`, `p = 0`: eigenvalues -1 and -100,
/// `q = (100 e^-t - e^-100t) / 99 > 0`. With `constrained` false the same system without
/// constraints.
fn overdamped(constrained: bool) -> TestSystem {
    TestSystem {
        kinds: vec![Q, P],
        rows: vec![0, 1, 1],
        cols: vec![1, 0, 1],
        f: Box::new(|_, x, dx| {
            dx[0] = x[1];
            dx[1] = -100.0 * x[0] - 101.0 * x[1];
        }),
        jac: Box::new(|_, _, v| v.copy_from_slice(&[1.0, -100.0, -101.0])),
        linear: true,
        x0: vec![1.0, 0.0],
        autonomous: true,
        constraints: Constraints::new(if constrained { &NAMES } else { &[] }, ceiling_and_floor),
    }
}

fn overdamped_exact(t: f64) -> [f64; 2] {
    [
        (100.0 * (-t).exp() - (-100.0 * t).exp()) / 99.0,
        (-100.0 * (-t).exp() + 100.0 * (-100.0 * t).exp()) / 99.0,
    ]
}

/// `x' = -exp(ln x)`: `-x` for `x > 0` (so `x = e^-t`), NaN for `x < 0`, as a law with no
/// meaning outside its domain (a logarithmic strain, an inverted element).
fn log_decay() -> TestSystem {
    TestSystem {
        kinds: vec![Q],
        rows: vec![0],
        cols: vec![0],
        f: Box::new(|_, x, dx| dx[0] = -x[0].ln().exp()),
        // d/dx of -exp(ln x) = -exp(ln x) / x: -1 inside, NaN outside.
        jac: Box::new(|_, x, v| v[0] = -x[0].ln().exp() / x[0]),
        linear: false,
        x0: vec![1.0],
        autonomous: true,
        constraints: Constraints::new(&NAMES, ceiling_and_floor),
    }
}

/// `x' = -1 + 0 ln x`: `x = 1 - t`, NaN once `x <= 0`; leaves `x > 0` at `t = 1`.
fn log_ramp() -> TestSystem {
    TestSystem {
        kinds: vec![Q],
        rows: vec![0],
        cols: vec![0],
        f: Box::new(|_, x, dx| dx[0] = -1.0 + 0.0 * x[0].ln()),
        jac: Box::new(|_, x, v| v[0] = 0.0 * x[0].ln()),
        linear: false,
        x0: vec![1.0],
        autonomous: true,
        constraints: Constraints::new(&NAMES, ceiling_and_floor),
    }
}

/// A mass falling onto a floor: `q' = p`, `p' = -1` from `q = 1`, `p = 0`, so
/// `q = 1 - t^2/2`, which reaches the floor `q > 0` at `t = sqrt 2`. Linear, autonomous and
/// separable, so every method applies (`verlet` and `exact` included).
fn falling_mass() -> TestSystem {
    TestSystem {
        kinds: vec![Q, P],
        rows: vec![0],
        cols: vec![1],
        f: Box::new(|_, x, dx| {
            dx[0] = x[1];
            dx[1] = -1.0;
        }),
        jac: Box::new(|_, _, v| v[0] = 1.0),
        linear: true,
        x0: vec![1.0, 0.0],
        autonomous: true,
        constraints: Constraints::new(&NAMES, ceiling_and_floor),
    }
}

const ADAPTIVE: [Method; 6] = [
    Method::Dopri5,
    Method::Radau5,
    Method::Rodas4,
    Method::Rodas5,
    Method::Trbdf2,
    Method::Esdirk34,
];

/// Fixed-step methods that apply to a linear system without damping.
const FIXED: [Method; 5] = [
    Method::Rk4,
    Method::Trapezoid,
    Method::Midpoint,
    Method::Verlet,
    Method::Exact,
];

fn workspace(sys: &TestSystem, method: Method) -> (Vec<f64>, Vec<usize>) {
    let n = sys.n_states();
    (
        vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)],
        vec![0; method.index_workspace_len(n)],
    )
}

/// Every accepted step of an adaptive method from the initial state to `t_end`, through
/// `Integrator::step`: the states `(t, x)` and the stats, or the error.
fn accepted_steps(
    sys: &TestSystem,
    method: Method,
    opts: &Options<'_>,
    t_end: f64,
) -> (Steps, Stats, Result<(), Error>) {
    let (mut work, mut iwork) = workspace(sys, method);
    let mut it = Integrator::new(sys, method, opts, Workspace::new(&mut work, &mut iwork))
        .unwrap_or_else(|e| panic!("{method}: {e}"));
    it.set_stop_time(Some(t_end));
    let mut x = sys.x0.clone();
    let mut steps = vec![(0.0, x.clone())];
    let mut result = Ok(());
    while it.time() < t_end {
        match it.step(&mut x) {
            Ok(t) => steps.push((t, x.clone())),
            Err(e) => {
                result = Err(e);
                break;
            }
        }
    }
    (steps, it.stats(), result)
}

/// Loose tolerances: once `e^-t` is below `atol`, an explicit method's step grows until its
/// stability, not its accuracy, limits it.
const LOOSE: Options<'static> = Options {
    rtol: 1e-3,
    atol: 1e-3,
    ..Options::DEFAULT
};

#[test]
fn an_overdamped_approach_stays_admissible_with_every_adaptive_method() {
    let t_end = 60.0;
    for method in ADAPTIVE {
        let sys = overdamped(true);
        let (steps, stats, result) = accepted_steps(&sys, method, &LOOSE, t_end);
        result.unwrap_or_else(|e| panic!("{method}: {e}"));
        assert_eq!(steps.last().map(|s| s.0), Some(t_end), "{method}");
        for (t, x) in &steps {
            assert!(x[0] > 0.0, "{method}: accepted q = {} at t = {t}", x[0]);
            // The error control holds each step's error near atol; its sum over the run
            // stays a few atol.
            let exact = overdamped_exact(*t);
            let err = (x[0] - exact[0]).abs().max((x[1] - exact[1]).abs());
            assert!(err < 5.0 * LOOSE.atol, "{method}: error {err:e} at t = {t}");
        }
        // The same run on the unconstrained system: where it accepts a state below the
        // floor, the constraint was needed, and it cost rejected steps.
        let free = overdamped(false);
        let (free_steps, free_stats, free_result) = accepted_steps(&free, method, &LOOSE, t_end);
        free_result.unwrap_or_else(|e| panic!("{method} (unconstrained): {e}"));
        let overshoots = free_steps.iter().filter(|(_, x)| x[0] <= 0.0).count();
        eprintln!(
            "{method}: {} accepted, {} rejected with the floor; without it {} accepted, {} \
             rejected, {overshoots} accepted states at or below 0",
            stats.accepted, stats.rejected, free_stats.accepted, free_stats.rejected
        );
        if method == Method::Dopri5 {
            assert!(
                overshoots > 0,
                "dopri5 without the floor should overshoot it (else this test shows nothing)"
            );
        }
        if overshoots > 0 {
            assert!(stats.rejected > free_stats.rejected, "{method}");
        }
    }
}

#[test]
fn overdamped_samples_through_integrate_follow_the_closed_form() {
    for method in ADAPTIVE {
        let sys = overdamped(true);
        let grid = Grid::new(0.0, 0.5, 120);
        let (samples, _) =
            common::run(&sys, method, grid, &LOOSE).unwrap_or_else(|e| panic!("{method}: {e}"));
        for (t, x) in &samples {
            let exact = overdamped_exact(*t);
            assert!(
                (x[0] - exact[0]).abs() < 5.0 * LOOSE.atol
                    && (x[1] - exact[1]).abs() < 5.0 * LOOSE.atol,
                "{method}: x = {x:?} at t = {t}"
            );
        }
    }
}

#[test]
fn a_solution_that_leaves_the_domain_stops_adaptive_methods_at_the_crossing() {
    let crossing = 2f64.sqrt();
    for method in ADAPTIVE {
        let sys = falling_mass();
        let opts = Options {
            rtol: 1e-8,
            atol: 1e-10,
            ..Options::DEFAULT
        };
        let (steps, stats, result) = accepted_steps(&sys, method, &opts, 2.0);
        match result {
            Err(Error::Inadmissible { t, constraint }) => {
                assert_eq!(constraint, FLOOR, "{method}");
                assert_eq!(sys.constraint_name(constraint), "floor.gap");
                assert!(
                    t <= crossing && crossing - t < 1e-12,
                    "{method}: stopped at t = {t}, the floor is reached at {crossing}"
                );
                assert_eq!(
                    steps.last().map(|s| s.0),
                    Some(t),
                    "{method}: t is the last step"
                );
                eprintln!(
                    "{method}: stopped {:.1e} before the crossing after {} accepted and {} \
                     rejected steps",
                    crossing - t,
                    stats.accepted,
                    stats.rejected
                );
            }
            other => panic!("{method}: {other:?}"),
        }
        assert!(stats.rejected > 0, "{method}");
        for (t, x) in &steps {
            assert!(x[0] > 0.0, "{method}: accepted q = {} at t = {t}", x[0]);
            let exact = 1.0 - t * t / 2.0;
            assert!(
                (x[0] - exact).abs() < 1e-8,
                "{method}: q = {} at t = {t}",
                x[0]
            );
        }
        // The same through `integrate`: the samples before the crossing, then the error.
        let grid = Grid::new(0.0, 0.1, 20);
        let (mut work, mut iwork) = workspace(&sys, method);
        let mut x = sys.x0.clone();
        let mut samples = Vec::new();
        let r = integrate(
            &sys,
            method,
            &grid,
            &opts,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |t, x| samples.push((t, x[0])),
        );
        assert!(
            matches!(r, Err(Error::Inadmissible { constraint: FLOOR, t }) if crossing - t < 1e-9),
            "{method}: {r:?}"
        );
        assert_eq!(samples.len(), 15, "{method}: the samples t = 0 ..= 1.4");
        assert!(samples.iter().all(|&(_, q)| q > 0.0), "{method}");
    }
}

#[test]
fn fixed_step_methods_return_the_error_at_the_step_that_crosses() {
    let crossing = 2f64.sqrt();
    for method in FIXED {
        let sys = falling_mass();
        let h = 0.1;
        let grid = Grid::new(0.0, h, 20);
        let (mut work, mut iwork) = workspace(&sys, method);
        let mut x = sys.x0.clone();
        let mut samples = Vec::new();
        let r = integrate(
            &sys,
            method,
            &grid,
            &Options::DEFAULT,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |t, x| samples.push((t, x[0])),
        );
        match r {
            Err(Error::Inadmissible { t, constraint }) => {
                assert_eq!(constraint, FLOOR, "{method}");
                assert!(
                    t < crossing && t + h > crossing && (t - 1.4).abs() < 1e-12,
                    "{method}: t = {t}"
                );
            }
            other => panic!("{method}: {other:?}"),
        }
        assert_eq!(samples.len(), 15, "{method}");
        for &(t, q) in &samples {
            // Every method here is exact on a quadratic, up to rounding.
            assert!(
                (q - (1.0 - t * t / 2.0)).abs() < 1e-12,
                "{method}: q = {q} at t = {t}"
            );
        }
    }
}

#[test]
fn trapezoid_and_midpoint_steps_beyond_two_overshoot_the_floor_and_are_refused() {
    // On x' = -x the step factor of both is (1 - h/2) / (1 + h/2): negative for h > 2.
    for method in [Method::Trapezoid, Method::Midpoint] {
        let sys = decay(true);
        let opts = Options {
            h: Some(3.0),
            ..Options::DEFAULT
        };
        let (mut work, mut iwork) = workspace(&sys, method);
        let mut x = [1.0];
        let r = integrate(
            &sys,
            method,
            &Grid::new(0.0, 3.0, 2),
            &opts,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |_, _| {},
        );
        assert_eq!(
            r,
            Err(Error::Inadmissible {
                t: 0.0,
                constraint: FLOOR
            }),
            "{method}"
        );
        // At h = 1 the factor is 1/3: inside, and the run goes through.
        let (mut work, mut iwork) = workspace(&sys, method);
        let mut x = [1.0];
        let opts = Options {
            h: Some(1.0),
            ..Options::DEFAULT
        };
        integrate(
            &sys,
            method,
            &Grid::new(0.0, 3.0, 2),
            &opts,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |_, _| {},
        )
        .unwrap_or_else(|e| panic!("{method}: {e}"));
        let expected = (1.0f64 / 3.0).powi(6);
        assert!(
            (x[0] - expected).abs() < 1e-15 * expected,
            "{method}: {}",
            x[0]
        );
    }
}

#[test]
fn a_nan_derivative_outside_the_domain_never_reaches_a_sample() {
    for method in ADAPTIVE {
        // Inside for ever: the run succeeds with finite samples that follow e^-t.
        let sys = log_decay();
        let (samples, _) = common::run(&sys, method, Grid::new(0.0, 0.5, 120), &LOOSE)
            .unwrap_or_else(|e| panic!("{method}: {e}"));
        for (t, x) in &samples {
            assert!(
                x[0] > 0.0 && (x[0] - (-t).exp()).abs() < 5.0 * LOOSE.atol,
                "{method}: x = {} at t = {t}",
                x[0]
            );
        }
        // Leaving at t = 1: the floor is named (not NonFinite), and the samples before it
        // are finite.
        let sys = log_ramp();
        let grid = Grid::new(0.0, 0.1, 20);
        let (mut work, mut iwork) = workspace(&sys, method);
        let mut x = [1.0];
        let mut samples = Vec::new();
        let r = integrate(
            &sys,
            method,
            &grid,
            &Options::DEFAULT,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |t, x| samples.push((t, x[0])),
        );
        assert!(
            matches!(r, Err(Error::Inadmissible { constraint: FLOOR, t }) if (1.0 - t) < 1e-9 && t <= 1.0),
            "{method}: {r:?}"
        );
        // t = 0, 0.1, ..., 0.9 (1.0 itself is on the floor: x = 0 is not inside).
        assert_eq!(samples.len(), 10, "{method}");
        for &(t, v) in &samples {
            assert!(v.is_finite() && v > 0.0, "{method}: x = {v} at t = {t}");
            assert!((v - (1.0 - t)).abs() < 1e-9, "{method}: x = {v} at t = {t}");
        }
    }
}

#[test]
fn a_violated_initial_state_is_the_error_at_the_start() {
    for method in ADAPTIVE.into_iter().chain(FIXED) {
        let sys = falling_mass();
        let (mut work, mut iwork) = workspace(&sys, method);
        let mut x = [-0.5, 0.0];
        let r = integrate(
            &sys,
            method,
            &Grid::new(2.5, 0.1, 10),
            &Options::DEFAULT,
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |_, _| panic!("{method}: no sample of an inadmissible start"),
        );
        assert_eq!(
            r,
            Err(Error::Inadmissible {
                t: 2.5,
                constraint: FLOOR
            }),
            "{method}"
        );
        // Through the stepper: set_state takes it, the next step refuses it.
        let (mut work, mut iwork) = workspace(&sys, method);
        let opts = Options {
            h: Some(0.1),
            ..Options::DEFAULT
        };
        let mut it =
            Integrator::new(&sys, method, &opts, Workspace::new(&mut work, &mut iwork)).unwrap();
        it.set_state(1.0, &[11.0, 0.0]).unwrap();
        let mut x = [0.0; 2];
        assert_eq!(
            it.advance_to(1.5, &mut x),
            Err(Error::Inadmissible {
                t: 1.0,
                constraint: 0
            }),
            "{method}"
        );
        assert_eq!(
            it.step(&mut x),
            Err(Error::Inadmissible {
                t: 1.0,
                constraint: 0
            }),
            "{method}"
        );
        // A new admissible state clears it.
        it.set_state(1.0, &[1.0, 0.0]).unwrap();
        it.advance_to(1.2, &mut x)
            .unwrap_or_else(|e| panic!("{method}: {e}"));
        assert!((x[0] - (1.0 - 0.02)).abs() < 1e-6, "{method}: {x:?}");
    }
}

#[test]
fn a_constraint_that_never_binds_changes_nothing_bit_for_bit() {
    // The damped oscillator of the other tests, with and without a floor far below it.
    let opts = Options {
        rtol: 1e-6,
        atol: 1e-9,
        ..Options::DEFAULT
    };
    for method in ADAPTIVE.into_iter().chain([
        Method::Rk4,
        Method::Trapezoid,
        Method::Midpoint,
        Method::Exact,
    ]) {
        let base = common::oscillator(1.0, 4.0, 0.5, 1.0);
        let free = TestSystem {
            kinds: base.kinds.clone(),
            rows: base.rows.clone(),
            cols: base.cols.clone(),
            f: base.f,
            jac: base.jac,
            linear: true,
            x0: base.x0.clone(),
            autonomous: true,
            constraints: Constraints::none(),
        };
        let base = common::oscillator(1.0, 4.0, 0.5, 1.0);
        let fenced = TestSystem {
            kinds: base.kinds.clone(),
            rows: base.rows.clone(),
            cols: base.cols.clone(),
            f: base.f,
            jac: base.jac,
            linear: true,
            x0: base.x0.clone(),
            autonomous: true,
            constraints: Constraints::new(&["far.gap"], |_, x| violated(x[0] + 100.0).then_some(0)),
        };
        let grid = Grid::new(0.0, 0.05, 200);
        let a = common::run(&free, method, grid, &opts).unwrap_or_else(|e| panic!("{e}"));
        let b = common::run(&fenced, method, grid, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.1, b.1, "{method}: the same work");
        for (sa, sb) in a.0.iter().zip(&b.0) {
            assert_eq!(sa.0.to_bits(), sb.0.to_bits(), "{method}");
            for (xa, xb) in sa.1.iter().zip(&sb.1) {
                assert_eq!(xa.to_bits(), xb.to_bits(), "{method} at t = {}", sa.0);
            }
        }
    }
}

#[test]
fn the_error_says_what_happened() {
    let e = Error::Inadmissible {
        t: 1.25,
        constraint: 3,
    };
    assert_eq!(
        e.to_string(),
        "state leaves the model's domain after t = 1.25: constraint #3 is violated"
    );
}
