//! Orders of convergence of the fixed-step methods and tolerance proportionality of the
//! adaptive ones, against closed-form solutions of a mass-spring-damper.

use crate::common;

use bgdsl::integrate::{Grid, Method, Options};
use common::{oscillator, oscillator_exact, relative_error, run, slope};

/// Error of a fixed-step run at step `h` on the oscillator `(m, k, c, f)` over [0, 2].
fn fixed_step_error(method: Method, (m, k, c, f): (f64, f64, f64, f64), h: f64) -> f64 {
    let sys = oscillator(m, k, c, f);
    let opts = Options {
        h: Some(h),
        ..Options::default()
    };
    let (samples, _) = run(&sys, method, Grid::new(0.0, 0.1, 20), &opts).unwrap();
    relative_error(&samples, |t| oscillator_exact(m, k, c, f, t).to_vec())
}

/// Fits the order over h = 0.1 / 2^j and checks it against `order` within 0.3.
fn check_order(method: Method, params: (f64, f64, f64, f64), order: f64) -> f64 {
    let hs: Vec<f64> = (0..5).map(|j| 0.1 / f64::powi(2.0, j)).collect();
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| fixed_step_error(method, params, h))
        .collect();
    for e in &errs {
        assert!(
            *e > 1e-12,
            "{method}: error {e} too close to rounding for a slope"
        );
    }
    let p = slope(&hs, &errs);
    println!("{method}: errors {errs:?}, slope {p:.3}");
    assert!(
        (p - order).abs() <= 0.3,
        "{method}: slope {p} instead of {order}"
    );
    p
}

const DAMPED: (f64, f64, f64, f64) = (1.0, 4.0, 0.5, 1.0);
const UNDAMPED: (f64, f64, f64, f64) = (1.0, 4.0, 0.0, 1.0);

#[test]
fn rk4_converges_at_order_4() {
    check_order(Method::Rk4, DAMPED, 4.0);
}

#[test]
fn trapezoid_converges_at_order_2() {
    check_order(Method::Trapezoid, DAMPED, 2.0);
}

#[test]
fn midpoint_converges_at_order_2() {
    check_order(Method::Midpoint, DAMPED, 2.0);
}

#[test]
fn verlet_converges_at_order_2() {
    check_order(Method::Verlet, UNDAMPED, 2.0);
}

#[test]
fn fixed_steps_land_on_every_output_time() {
    // h = 0.03 does not divide dt = 0.1: each interval takes 0.03, 0.03, 0.03, 0.01.
    let (m, k, c, f) = DAMPED;
    let sys = oscillator(m, k, c, f);
    let opts = Options {
        h: Some(0.03),
        ..Options::default()
    };
    let grid = Grid::new(0.0, 0.1, 20);
    let (samples, stats) = run(&sys, Method::Rk4, grid, &opts).unwrap();
    assert_eq!(stats.accepted, 4 * 20);
    for (k, (t, _)) in samples.iter().enumerate() {
        assert_eq!(*t, k as f64 * 0.1, "sample times are k dt, not accumulated");
    }
    let err = relative_error(&samples, |t| oscillator_exact(m, k, c, f, t).to_vec());
    assert!(err < 1e-6, "rk4 at h = 0.03: error {err}");
}

/// A stiff-ish overdamped oscillator: eigenvalues -1 and -1000.
const STIFF: (f64, f64, f64, f64) = (1.0, 1000.0, 1001.0, 0.0);

fn adaptive_errors(method: Method, params: (f64, f64, f64, f64)) -> Vec<f64> {
    let (m, k, c, f) = params;
    let sys = oscillator(m, k, c, f);
    let mut errs = Vec::new();
    for j in 3..=9 {
        let rtol = f64::powi(10.0, -j);
        let opts = Options {
            rtol,
            atol: rtol * 1e-3,
            // trbdf2 at rtol 1e-9 takes more than the default 100 000 steps (its tolerance
            // map, `Method::tolerance_scale`, makes it as accurate as asked).
            max_steps: 2_000_000,
            ..Options::default()
        };
        let (samples, stats) = run(&sys, method, Grid::new(0.0, 0.05, 100), &opts).unwrap();
        let err = relative_error(&samples, |t| oscillator_exact(m, k, c, f, t).to_vec());
        println!("{method} rtol {rtol:e}: error {err:.3e}, {stats:?}");
        errs.push(err);
    }
    errs
}

fn assert_decreasing(method: Method, errs: &[f64]) {
    for w in errs.windows(2) {
        assert!(
            w[1] < w[0],
            "{method}: error did not fall with rtol: {errs:?}"
        );
    }
}

#[test]
fn dopri5_error_falls_with_rtol() {
    for params in [STIFF, DAMPED] {
        let errs = adaptive_errors(Method::Dopri5, params);
        assert_decreasing(Method::Dopri5, &errs);
        assert!(errs[errs.len() - 1] < 1e-7);
    }
}

#[test]
fn rodas4_error_falls_with_rtol() {
    for params in [STIFF, DAMPED] {
        let errs = adaptive_errors(Method::Rodas4, params);
        assert_decreasing(Method::Rodas4, &errs);
        assert!(errs[errs.len() - 1] < 1e-7);
    }
}

/// `x' = -x + sin t`, `x(0) = 1`: non-autonomous, with the closed form
/// `x = (sin t - cos t) / 2 + (3/2) e^{-t}`.
fn forced_decay() -> common::TestSystem {
    common::TestSystem {
        kinds: vec![bgdsl::StateKind::Displacement],
        rows: vec![0],
        cols: vec![0],
        f: Box::new(|t, x, dx| dx[0] = -x[0] + t.sin()),
        jac: Box::new(|_, _, v| v[0] = -1.0),
        linear: true,
        autonomous: false,
        x0: vec![1.0],
        constraints: common::Constraints::none(),
    }
}

#[test]
fn methods_follow_a_time_dependent_load() {
    let sys = forced_decay();
    let exact = |t: f64| vec![0.5 * (t.sin() - t.cos()) + 1.5 * (-t).exp()];
    let opts = Options {
        rtol: 1e-8,
        atol: 1e-10,
        h: Some(0.01),
        ..Options::default()
    };
    for (method, tol) in [
        (Method::Rk4, 1e-9),
        (Method::Dopri5, 1e-7),
        (Method::Rodas4, 1e-7),
        (Method::Rodas5, 1e-7),
        (Method::Radau5, 1e-6),
        (Method::Esdirk34, 1e-6),
        (Method::Trbdf2, 1e-5),
        (Method::Trapezoid, 1e-4),
        (Method::Midpoint, 1e-4),
    ] {
        let (samples, stats) = run(&sys, method, Grid::new(0.0, 0.1, 50), &opts).unwrap();
        let err = relative_error(&samples, exact);
        println!("{method} on x' = -x + sin t: error {err:.2e}, {stats:?}");
        assert!(err < tol, "{method}: error {err}");
    }
}

/// Van der Pol with eps = 1 (mildly nonlinear): the Newton path of the implicit methods.
#[test]
fn implicit_methods_converge_at_order_2_on_a_nonlinear_problem() {
    let sys = common::van_der_pol(1.0);
    let tight = Options {
        rtol: 1e-12,
        atol: 1e-12,
        ..Options::default()
    };
    let grid = Grid::new(0.0, 0.1, 10);
    let (reference, _) = run(&sys, Method::Rodas4, grid, &tight).unwrap();
    for method in [Method::Trapezoid, Method::Midpoint] {
        let hs: Vec<f64> = (0..4).map(|j| 0.02 / f64::powi(2.0, j)).collect();
        let errs: Vec<f64> = hs
            .iter()
            .map(|&h| {
                let opts = Options {
                    h: Some(h),
                    rtol: 1e-10,
                    atol: 1e-12,
                    ..Options::default()
                };
                let (samples, _) = run(&sys, method, grid, &opts).unwrap();
                let k = |t: f64| reference[(t / 0.1).round() as usize].1.clone();
                relative_error(&samples, k)
            })
            .collect();
        let p = slope(&hs, &errs);
        println!("{method} on van der pol (eps = 1): errors {errs:?}, slope {p:.3}");
        assert!((p - 2.0).abs() <= 0.3, "{method}: slope {p}");
    }
}

/// Error at t = 2 of an adaptive method held at the fixed step `h` (`h0 = h_max = h` and
/// tolerances so loose that no step is rejected) on the damped oscillator. Only the final
/// state is compared, so the third-order Hermite dense output does not enter.
fn held_step_error(method: Method, h: f64) -> f64 {
    let (m, k, c, f) = DAMPED;
    let sys = oscillator(m, k, c, f);
    let opts = Options {
        rtol: 1.0,
        atol: 1.0,
        h0: Some(h),
        h_max: Some(h),
        ..Options::default()
    };
    let (samples, stats) = run(&sys, method, Grid::new(0.0, 2.0, 1), &opts).unwrap();
    assert_eq!(stats.rejected, 0, "{method} at h = {h}: {stats:?}");
    let exact = oscillator_exact(m, k, c, f, 2.0);
    let x = &samples[1].1;
    (x[0] - exact[0]).abs().max((x[1] - exact[1]).abs()) / exact[0].abs().max(exact[1].abs())
}

/// Fits the order of an adaptive method at held steps `h0 / 2^j` and checks it within 0.3.
fn check_held_order(method: Method, h0: f64, order: f64) -> f64 {
    let hs: Vec<f64> = (0..5).map(|j| h0 / f64::powi(2.0, j)).collect();
    let errs: Vec<f64> = hs.iter().map(|&h| held_step_error(method, h)).collect();
    for e in &errs {
        assert!(
            *e > 1e-13,
            "{method}: error {e} too close to rounding for a slope"
        );
    }
    let p = slope(&hs, &errs);
    println!("{method} at held steps {hs:?}: errors {errs:?}, slope {p:.3}");
    assert!(
        (p - order).abs() <= 0.3,
        "{method}: slope {p} instead of {order}"
    );
    p
}

#[test]
fn rodas4_converges_at_order_4_at_held_steps() {
    check_held_order(Method::Rodas4, 0.2, 4.0);
}

#[test]
fn rodas5_converges_at_order_5_at_held_steps() {
    check_held_order(Method::Rodas5, 0.4, 5.0);
}

#[test]
fn esdirk34_converges_at_order_3_at_held_steps() {
    check_held_order(Method::Esdirk34, 0.1, 3.0);
}

#[test]
fn trbdf2_converges_at_order_2_at_held_steps() {
    check_held_order(Method::Trbdf2, 0.1, 2.0);
}

#[test]
fn rodas5_error_falls_with_rtol() {
    for params in [STIFF, DAMPED] {
        let errs = adaptive_errors(Method::Rodas5, params);
        assert_decreasing(Method::Rodas5, &errs);
        assert!(errs[errs.len() - 1] < 1e-7);
    }
}

#[test]
fn esdirk34_error_falls_with_rtol() {
    for params in [STIFF, DAMPED] {
        let errs = adaptive_errors(Method::Esdirk34, params);
        assert_decreasing(Method::Esdirk34, &errs);
        assert!(errs[errs.len() - 1] < 1e-7);
    }
}

#[test]
fn trbdf2_error_falls_with_rtol() {
    for params in [STIFF, DAMPED] {
        let errs = adaptive_errors(Method::Trbdf2, params);
        assert_decreasing(Method::Trbdf2, &errs);
        // Second order: the global error stays a few hundred times rtol.
        assert!(errs[errs.len() - 1] < 1e-6);
    }
}

#[test]
fn esdirk_methods_reuse_one_factorization_across_stages_and_steps() {
    // Linear: one Jacobian for the run, and an LU only when the step size changes (the
    // controller keeps h when it would grow by less than 20 %).
    let (m, k, c, f) = STIFF;
    let sys = oscillator(m, k, c, f);
    for method in [Method::Esdirk34, Method::Trbdf2] {
        let (_, stats) = run(&sys, method, Grid::new(0.0, 0.05, 100), &Options::default()).unwrap();
        println!("{method} on the stiff oscillator: {stats:?}");
        assert_eq!(stats.jac_evals, 1, "{method}: {stats:?}");
        assert!(
            3 * stats.lu_decomps < stats.accepted + stats.rejected,
            "{method}: {stats:?}"
        );
    }
}

#[test]
fn radau5_converges_at_order_5_at_held_steps() {
    check_held_order(Method::Radau5, 0.4, 5.0);
}

#[test]
fn radau5_error_falls_with_rtol() {
    for params in [STIFF, DAMPED] {
        let errs = adaptive_errors(Method::Radau5, params);
        assert_decreasing(Method::Radau5, &errs);
        // Cubic Hermite dense output between its long steps limits the accuracy at samples.
        assert!(errs[errs.len() - 1] < 1e-6);
    }
}
