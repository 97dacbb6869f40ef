//! Stiff benchmarks of the Hairer-Wanner test set with published reference values.
//!
//! Measured at rtol = 1e-6 (printed with `--nocapture`; "error" is the largest componentwise
//! relative error at the final time):
//!
//! Van der Pol, scaled form, eps = 1e-6 (mu = 1000), y(0) = (2, 0), t in [0, 2], atol 1e-6:
//!
//! | method | accepted | rejected | f-evals | Jacobians | LUs | error |
//! | --- | ---: | ---: | ---: | ---: | ---: | ---: |
//! | rodas4 | 1077 | 14 | 6534 | 1077 | 1091 | 2.0e-7 |
//! | rodas5 | 457 | 75 | 4183 | 457 | 532 | 6.2e-8 |
//! | radau5 | 835 | 62 | 14265 | 79 | 1414 | 2.2e-8 |
//! | esdirk34 | 1538 | 46 | 20870 | 83 | 1167 | 9.7e-6 |
//! | trbdf2 | 2955 | 4 | 20635 | 83 | 2116 | 1.4e-4 |
//!
//! dopri5 runs out of its 100 000 steps at t = 0.116.
//!
//! Robertson to t = 40, atol 1e-10:
//!
//! | method | accepted | rejected | f-evals | Jacobians | LUs | error |
//! | --- | ---: | ---: | ---: | ---: | ---: | ---: |
//! | rodas4 | 86 | 2 | 528 | 86 | 88 | 1.0e-7 |
//! | rodas5 | 49 | 2 | 408 | 49 | 51 | 4.4e-8 |
//! | radau5 | 82 | 3 | 1308 | 8 | 90 | 1.6e-9 |
//! | esdirk34 | 125 | 2 | 1518 | 7 | 56 | 1.7e-6 |
//! | trbdf2 | 234 | 3 | 1653 | 7 | 65 | 1.9e-5 |
//!
//! The Rosenbrock methods evaluate the Jacobian at every step (their order needs it); the
//! ESDIRK methods and radau5 keep it while Newton contracts fast and pay in Newton
//! iterations instead (radau5 counts two LUs per factorization: the `3n x 3n` Newton matrix
//! and the `n x n` matrix of its error estimate).
//! Each reference is also checked against rodas4 and rodas5 at rtol = 1e-12, so a wrong
//! transcription of a reference value would fail here rather than hide a wrong method.

use crate::common;

use bgdsl::integrate::{Error, Grid, Method, Options, Stats};
use common::{robertson, run, van_der_pol};

/// IVP test set (Mazzia et al.), problem VDPOL: eps = 1e-6, y(0) = (2, 0), y(2).
const VDP_REF: [f64; 2] = [1.706_167_732_170_483, -0.892_809_701_024_797_5];
/// Robertson at t = 40 (Hairer-Wanner).
const ROBER_REF: [f64; 3] = [
    0.715_827_068_719_394, // 0.7158270687193941 rounded to f64
    9.185_534_764_557_338e-6,
    0.284_163_745_745_841_3,
];

/// Max-norm relative distance (CONVENTIONS §6: relative to the reference's max-norm would let y2 of
/// Robertson, 1e-5, go unchecked, so each component is compared on its own scale).
fn componentwise(x: &[f64], reference: &[f64]) -> f64 {
    x.iter()
        .zip(reference)
        .map(|(a, b)| ((a - b) / b).abs())
        .fold(0.0, f64::max)
}

fn final_state(
    sys: &common::TestSystem,
    method: Method,
    t_end: f64,
    opts: &Options<'_>,
) -> Result<(Vec<f64>, Stats), Error> {
    let (samples, stats) = run(sys, method, Grid::new(0.0, t_end / 10.0, 10), opts)?;
    Ok((samples[10].1.clone(), stats))
}

fn tol(rtol: f64, atol: f64) -> Options<'static> {
    Options {
        rtol,
        atol,
        max_steps: 1_000_000,
        ..Options::default()
    }
}

#[test]
fn rodas4_van_der_pol_mu_1000() {
    let sys = van_der_pol(1e-6);
    let (tight, s_tight) = final_state(&sys, Method::Rodas4, 2.0, &tol(1e-12, 1e-12)).unwrap();
    let d = componentwise(&tight, &VDP_REF);
    println!("van der pol rodas4 rtol 1e-12: {tight:?}, rel. distance {d:.2e}, {s_tight:?}");
    assert!(d < 1e-8, "reference value and tight rodas4 disagree: {d}");

    let (x, stats) = final_state(&sys, Method::Rodas4, 2.0, &tol(1e-6, 1e-6)).unwrap();
    let err = componentwise(&x, &VDP_REF);
    println!("van der pol rodas4 rtol 1e-6: error {err:.2e}, {stats:?}");
    assert!(err < 1e-3, "rodas4 at rtol 1e-6: error {err}");
    assert!(stats.accepted < 2000, "{stats:?}");
}

#[test]
fn rodas4_robertson_to_40() {
    let sys = robertson();
    let (tight, s_tight) = final_state(&sys, Method::Rodas4, 40.0, &tol(1e-12, 1e-16)).unwrap();
    let d = componentwise(&tight, &ROBER_REF);
    println!("robertson rodas4 rtol 1e-12: {tight:?}, rel. distance {d:.2e}, {s_tight:?}");
    assert!(d < 1e-8, "reference value and tight rodas4 disagree: {d}");

    let (x, stats) = final_state(&sys, Method::Rodas4, 40.0, &tol(1e-6, 1e-10)).unwrap();
    let err = componentwise(&x, &ROBER_REF);
    println!("robertson rodas4 rtol 1e-6: error {err:.2e}, {stats:?}");
    assert!(err < 1e-4, "rodas4 at rtol 1e-6: error {err}");
    // Mass is conserved by every linear method: y1 + y2 + y3 = 1.
    assert!((x.iter().sum::<f64>() - 1.0).abs() < 1e-12);
}

#[test]
fn dopri5_on_van_der_pol_finishes_or_fails_cleanly() {
    let sys = van_der_pol(1e-6);
    let opts = Options {
        rtol: 1e-6,
        atol: 1e-6,
        ..Options::default()
    };
    match final_state(&sys, Method::Dopri5, 2.0, &opts) {
        Ok((x, stats)) => {
            println!("dopri5 on van der pol finished: {stats:?}");
            assert!(componentwise(&x, &VDP_REF) < 1e-3);
            assert!(
                stats.accepted > 10_000,
                "explicit method on a stiff problem: {stats:?}"
            );
        }
        Err(e) => {
            println!("dopri5 on van der pol: {e}");
            assert!(
                matches!(e, Error::MaxSteps { .. } | Error::StepSizeTooSmall { .. }),
                "{e}"
            );
        }
    }
}

#[test]
fn rodas4_robertson_with_per_state_atol() {
    // y2 stays below 4e-5: it gets its own, smaller absolute tolerance.
    let atol = [1e-8, 1e-12, 1e-8];
    let opts = Options {
        rtol: 1e-6,
        atol_per_state: Some(&atol),
        ..Options::default()
    };
    let (x, stats) = final_state(&robertson(), Method::Rodas4, 40.0, &opts).unwrap();
    let err = componentwise(&x, &ROBER_REF);
    println!("robertson rodas4 rtol 1e-6, per-state atol: error {err:.2e}, {stats:?}");
    assert!(err < 1e-4, "error {err}");
}

/// The newer stiff methods against the same references at rtol = 1e-6; the figures are in
/// the module documentation.
#[test]
fn stiff_methods_van_der_pol_mu_1000() {
    let sys = van_der_pol(1e-6);
    for (method, bound, max_steps) in [
        (Method::Rodas5, 1e-3, 2000),
        (Method::Radau5, 1e-3, 5000),
        (Method::Esdirk34, 1e-3, 5000),
        (Method::Trbdf2, 1e-2, 20_000),
    ] {
        let (x, stats) = final_state(&sys, method, 2.0, &tol(1e-6, 1e-6)).unwrap();
        let err = componentwise(&x, &VDP_REF);
        println!("van der pol {method} rtol 1e-6: error {err:.2e}, {stats:?}");
        assert!(err < bound, "{method} at rtol 1e-6: error {err}");
        assert!(stats.accepted < max_steps, "{method}: {stats:?}");
        assert!(stats.jac_evals > 0 && stats.lu_decomps > 0, "{stats:?}");
    }
}

#[test]
fn stiff_methods_robertson_to_40() {
    let sys = robertson();
    for (method, bound) in [
        (Method::Rodas5, 1e-4),
        (Method::Radau5, 1e-4),
        (Method::Esdirk34, 1e-4),
        (Method::Trbdf2, 1e-3),
    ] {
        let (x, stats) = final_state(&sys, method, 40.0, &tol(1e-6, 1e-10)).unwrap();
        let err = componentwise(&x, &ROBER_REF);
        println!("robertson {method} rtol 1e-6: error {err:.2e}, {stats:?}");
        assert!(err < bound, "{method} at rtol 1e-6: error {err}");
        assert!((x.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn rodas5_agrees_with_the_references_at_tight_tolerance() {
    let (v, sv) = final_state(&van_der_pol(1e-6), Method::Rodas5, 2.0, &tol(1e-12, 1e-12)).unwrap();
    let dv = componentwise(&v, &VDP_REF);
    let (r, sr) = final_state(&robertson(), Method::Rodas5, 40.0, &tol(1e-12, 1e-16)).unwrap();
    let dr = componentwise(&r, &ROBER_REF);
    println!("rodas5 rtol 1e-12: van der pol {dv:.2e} {sv:?}, robertson {dr:.2e} {sr:?}");
    assert!(dv < 1e-8 && dr < 1e-8, "{dv} {dr}");
}
