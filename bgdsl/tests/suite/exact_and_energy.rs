//! `exact` against closed forms, and `verlet`'s bounded energy error on an undamped chain.

use crate::common;

use bgdsl::integrate::{Grid, Method, Options, discretize_system};
use bgdsl::{StateKind, System};
use common::{Constraints, TestSystem, oscillator, oscillator_exact, relative_error, run};

#[test]
fn exact_matches_closed_form_to_1e_12() {
    // Underdamped with a constant load, overdamped and stiff, and undamped.
    for (m, k, c, f) in [
        (1.0, 4.0, 0.5, 1.0),
        (1.0, 1000.0, 1001.0, 0.0),
        (0.01, 10.0, 0.0, -0.01),
    ] {
        let sys = oscillator(m, k, c, f);
        let (samples, stats) = run(
            &sys,
            Method::Exact,
            Grid::new(0.0, 0.05, 200),
            &Options::default(),
        )
        .unwrap();
        let err = relative_error(&samples, |t| oscillator_exact(m, k, c, f, t).to_vec());
        println!(
            "exact (m, k, c, f) = {:?}: error {err:.2e}, {stats:?}",
            (m, k, c, f)
        );
        assert!(err < 1e-12, "exact: error {err}");
        assert_eq!((stats.jac_evals, stats.f_evals), (1, 1));
    }
}

#[test]
fn discretize_system_gives_the_step_map() {
    let (m, k, c, f) = (1.0, 4.0, 0.5, 1.0);
    let sys = oscillator(m, k, c, f);
    let h = 0.3;
    let (mut phi, mut gamma) = ([0.0; 4], [0.0; 2]);
    let mut work = vec![0.0; Method::Exact.workspace_len(2, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; Method::Exact.index_workspace_len(2)];
    discretize_system(&sys, &[], h, &mut phi, &mut gamma, &mut work, &mut iwork).unwrap();
    // From x0 = (1, 0) one step must land on the closed form.
    let x1 = [phi[0] + gamma[0], phi[2] + gamma[1]];
    let reference = oscillator_exact(m, k, c, f, h);
    for (a, b) in x1.iter().zip(reference) {
        assert!((a - b).abs() < 1e-14, "{x1:?} vs {reference:?}");
    }
}

/// Two masses on springs, ground - k1 - m1 - k2 - m2, a constant force on m2:
/// states (q1, q2, p1, p2).
const M: [f64; 2] = [1.0, 2.0];
const K1: f64 = 10.0;
const K2: f64 = 5.0;
const F2: f64 = 1.0;

fn chain() -> TestSystem {
    use StateKind::{Displacement as Q, Momentum as P};
    TestSystem {
        kinds: vec![Q, Q, P, P],
        rows: vec![0, 1, 2, 2, 3, 3],
        cols: vec![2, 3, 0, 1, 0, 1],
        f: Box::new(|_, x, dx| {
            dx[0] = x[2] / M[0];
            dx[1] = x[3] / M[1];
            dx[2] = -(K1 + K2) * x[0] + K2 * x[1];
            dx[3] = K2 * x[0] - K2 * x[1] + F2;
        }),
        jac: Box::new(|_, _, v| {
            v.copy_from_slice(&[1.0 / M[0], 1.0 / M[1], -(K1 + K2), K2, K2, -K2]);
        }),
        linear: true,
        autonomous: true,
        x0: vec![0.0, 0.0, 0.0, 0.0],
        constraints: Constraints::none(),
    }
}

/// H = 1/2 p^T M^-1 p + 1/2 q^T K q - F^T q.
fn hamiltonian(x: &[f64]) -> f64 {
    let (q1, q2, p1, p2) = (x[0], x[1], x[2], x[3]);
    let kinetic = 0.5 * (p1 * p1 / M[0] + p2 * p2 / M[1]);
    let potential = 0.5 * (K1 * q1 * q1 + K2 * (q2 - q1) * (q2 - q1));
    kinetic + potential - F2 * q2
}

#[test]
fn verlet_energy_is_bounded_and_does_not_drift() {
    let sys = chain();
    let opts = Options {
        h: Some(0.005),
        ..Options::default()
    };
    // Periods are about 1.3 s and 3.7 s: 2000 s is over 500 of the slow ones.
    let (samples, stats) = run(&sys, Method::Verlet, Grid::new(0.0, 0.05, 40_000), &opts).unwrap();
    assert_eq!(stats.accepted, 400_000);
    let h0 = hamiltonian(&samples[0].1);
    let dev: Vec<f64> = samples
        .iter()
        .map(|(_, x)| (hamiltonian(x) - h0).abs())
        .collect();
    // The energy scale: the static potential F^2 / (2 k_eff) with k_eff = K1 K2 / (K1 + K2).
    let scale = F2 * F2 * (K1 + K2) / (2.0 * K1 * K2);
    let window = dev.len() / 10;
    let first = dev[..window].iter().copied().fold(0.0, f64::max);
    let last = dev[dev.len() - window..]
        .iter()
        .copied()
        .fold(0.0, f64::max);
    println!("verlet energy deviation: first window {first:.3e}, last {last:.3e}, scale {scale}");
    assert!(first < 1e-3 * scale, "energy error {first} not small");
    assert!(last <= 1.5 * first, "energy drifts: {first} -> {last}");
}
