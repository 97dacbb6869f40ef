//! trbdf2's global error check on an undamped oscillator with a closed-form solution.
//!
//! TR-BDF2 controls the local error of the second-order solution it carries; on an undamped
//! oscillation the phase error of every step is kept, so over many periods the global error
//! grows like the number of periods. trbdf2 works to a tightened tolerance
//! (`Method::tolerance_scale`), so that its global error follows rtol: a few periods are
//! within 10 rtol, 98 periods about 270 rtol. The integrator propagates its local error
//! estimates and stops with `Error::GlobalErrorTooLarge` before the output is 1e3 tolerances
//! off (hundreds of periods); on a short run, or a damped one, it succeeds within a small
//! multiple of the tolerance. Every figure is checked against the closed-form solution.

use crate::common;

use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use common::{oscillator, oscillator_exact, relative_error, run};

/// The pad's fastest undamped mode (docs/STABILITY.md, scene `r_0`): 61.6 rad/s.
const OMEGA: f64 = 61.6;

/// `m = 1`, `k = OMEGA^2`: `q = cos(OMEGA t)`, `p = -OMEGA sin(OMEGA t)`.
fn undamped() -> common::TestSystem {
    oscillator(1.0, OMEGA * OMEGA, 0.0, 0.0)
}

/// Per-state absolute tolerances `rtol * scale` (the scales the states reach: 1 and OMEGA),
/// as `scaled_atol` would give.
fn opts(rtol: f64, atol: &[f64]) -> Options<'_> {
    Options {
        rtol,
        atol_per_state: Some(atol),
        max_steps: 5_000_000,
        ..Options::default()
    }
}

/// The global error trbdf2 allows itself before it stops, relative: 1e3 tolerances at every
/// rtol (its global error follows rtol).
fn allowed(rtol: f64) -> f64 {
    1e3 * rtol
}

/// Largest relative deviation from the closed form over the samples delivered, each state
/// relative to its amplitude (1 and OMEGA).
fn deviation(samples: &[(f64, Vec<f64>)], m: f64, k: f64, c: f64) -> f64 {
    let amp = [1.0, (k * m).sqrt()];
    samples
        .iter()
        .map(|(t, x)| {
            let r = oscillator_exact(m, k, c, 0.0, *t);
            ((x[0] - r[0]).abs() / amp[0]).max((x[1] - r[1]).abs() / amp[1])
        })
        .fold(0.0, f64::max)
}

#[test]
fn trbdf2_stops_on_a_long_undamped_oscillation_before_it_is_far_off() {
    let sys = undamped();
    let k = OMEGA * OMEGA;
    for rtol in [1e-4, 1e-6] {
        let atol = [rtol, rtol * OMEGA];
        let grid = Grid::new(0.0, 0.01, 6000); // 60 s, 588 periods
        let mut x = vec![1.0, 0.0];
        let method = Method::Trbdf2;
        let mut work = vec![0.0; method.workspace_len(2, 2, 0)];
        let mut iwork = vec![0; method.index_workspace_len(2)];
        let mut samples = Vec::new();
        let result = integrate(
            &sys,
            method,
            &grid,
            &opts(rtol, &atol),
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |t, x| samples.push((t, x.to_vec())),
        );
        let dev = deviation(&samples, 1.0, k, 0.0);
        let last_t = samples.last().map_or(0.0, |s| s.0);
        println!(
            "trbdf2, undamped, rtol {rtol:e}: {result:?}; {} samples to t = {last_t}, \
             deviation {dev:.3e} = {:.0} rtol",
            samples.len(),
            dev / rtol
        );
        match result {
            Err(Error::GlobalErrorTooLarge {
                method: Method::Trbdf2,
                t,
                estimate,
            }) => {
                let limit = 1e3;
                assert!(
                    estimate > limit && estimate < 1.1 * limit,
                    "{estimate} vs {limit}"
                );
                assert!(t > 0.0 && t < 60.0, "{t}");
                // The samples delivered are within three times the allowed error (the
                // estimate is an RMS over q and p, the deviation their max; at rtol 1e-4 the
                // steps are long enough for the estimate to be 2.3 times low).
                assert!(dev < 3.0 * allowed(rtol), "deviation {dev} at rtol {rtol}");
                // And the check is not premature: the state at the stop is already more
                // than half the allowed error off.
                let r = oscillator_exact(1.0, k, 0.0, 0.0, t);
                let off = ((x[0] - r[0]).abs()).max((x[1] - r[1]).abs() / OMEGA);
                assert!(off > 0.5 * allowed(rtol), "off {off} at t = {t}");
                let msg = result.unwrap_err().to_string();
                assert!(
                    msg.contains("trbdf2") && msg.contains("global error"),
                    "{msg}"
                );
            }
            other => panic!("expected GlobalErrorTooLarge at rtol {rtol}, got {other:?}"),
        }
    }
}

#[test]
fn trbdf2_meets_the_tolerance_on_a_few_periods() {
    let sys = undamped();
    let k = OMEGA * OMEGA;
    // Two periods: too few steps to accumulate.
    let t_end = 2.0 * core::f64::consts::TAU / OMEGA;
    for rtol in [1e-4, 1e-6, 1e-8] {
        let atol = [rtol, rtol * OMEGA];
        let (samples, stats) = run(
            &sys,
            Method::Trbdf2,
            Grid::new(0.0, t_end / 20.0, 20),
            &opts(rtol, &atol),
        )
        .unwrap();
        let dev = deviation(&samples, 1.0, k, 0.0);
        println!(
            "trbdf2, undamped, 2 periods, rtol {rtol:e}: deviation {dev:.3e} = {:.2} rtol, \
             {stats:?}",
            dev / rtol
        );
        assert!(dev < 10.0 * rtol, "deviation {dev} at rtol {rtol}");
    }
}

#[test]
fn trbdf2_runs_long_damped_oscillations_without_a_false_alarm() {
    // Damped at 5 1/s: early errors decay. And overdamped and stiff (eigenvalues -1.9 and
    // -1998), as the paper's pad.
    for (c, t_end) in [(10.0, 10.0), (2000.0, 10.0)] {
        let m = 1.0;
        let k = OMEGA * OMEGA;
        let sys = oscillator(m, k, c, 0.0);
        let rtol = 1e-6;
        let atol = [rtol, rtol * OMEGA];
        let (samples, stats) = run(
            &sys,
            Method::Trbdf2,
            Grid::new(0.0, t_end / 1000.0, 1000),
            &opts(rtol, &atol),
        )
        .unwrap();
        let err = relative_error(&samples, |t| oscillator_exact(m, k, c, 0.0, t).to_vec());
        println!("trbdf2, c = {c}: error {err:.3e}, {stats:?}");
        assert!(err < allowed(rtol), "c = {c}: {err}");
    }
}

#[test]
fn a_higher_order_method_meets_the_tolerance_where_trbdf2_stops() {
    let sys = undamped();
    let k = OMEGA * OMEGA;
    let rtol = 1e-6;
    let atol = [rtol, rtol * OMEGA];
    for method in [Method::Rodas5, Method::Radau5] {
        let (samples, stats) =
            run(&sys, method, Grid::new(0.0, 0.01, 1000), &opts(rtol, &atol)).unwrap();
        let dev = deviation(&samples, 1.0, k, 0.0);
        println!("{method}, undamped, 10 s: deviation {dev:.3e}, {stats:?}");
        assert!(dev < 0.1 * allowed(rtol), "{method}: {dev}");
    }
}
