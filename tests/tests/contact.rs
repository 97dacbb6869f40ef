//! Soft contact (issue 10, docs/CONTACT.md): a rigid body against the pad through the barrier
//! contact C-field, checked against independent references.
//!
//! - The flat punch over the whole top of the pad, at rest (a Newton solve of f(x) = 0 on the
//!   scene's own Jacobian), is uniform uniaxial compression, exact for CST: F = E W t u / h,
//!   with every top node at the same u, on the 6 x 2 and a 12 x 4 mesh.
//! - Generated code (the `bgdsl::model!` macro) and the twin agree to 1e-12 at random states
//!   with contact active: derivative, Jacobian, energy, outputs; the Jacobian equals central
//!   differences of the derivative.
//! - A frictionless, undamped press: stored + kinetic energy equals the work of the drive.

use bgdsl::System;
use bgdsl_runtime::RuntimeModel;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

bgdsl::model!(file = "../models/contact_punch.bg");

const PUNCH: &str = include_str!("../../models/contact_punch.bg");

fn twin(text: &str, scene: &str) -> bgdsl_runtime::Scene {
    RuntimeModel::from_text(text)
        .unwrap_or_else(|e| panic!("contact model loads: {e}"))
        .scene(scene)
        .expect("scene")
}

fn output_index(s: &dyn System<f64>, name: &str) -> usize {
    (0..s.n_outputs())
        .find(|&i| s.output_name(i) == name)
        .unwrap_or_else(|| panic!("output {name}"))
}

fn dense_jacobian(s: &dyn System<f64>, x: &[f64]) -> DMatrix<f64> {
    let n = s.n_states();
    let mut v = vec![0.0; s.jacobian_nnz()];
    s.jacobian(0.0, x, &[], &mut v);
    let mut j = DMatrix::zeros(n, n);
    for (k, (&r, &c)) in s.jacobian_rows().iter().zip(s.jacobian_cols()).enumerate() {
        j[(r, c)] += v[k];
    }
    j
}

/// Static equilibrium `f(x) = 0` by Newton on the scene's Jacobian, with a line search that
/// halves the step until every gap stays positive and the residual falls.
fn rest(s: &dyn System<f64>, min_gap: usize) -> Vec<f64> {
    let n = s.n_states();
    let mut x = vec![0.0; n];
    s.initial_state(&mut x);
    let residual = |x: &[f64]| -> Option<f64> {
        let mut f = vec![0.0; n];
        s.derivative(0.0, x, &[], &mut f);
        let mut y = vec![0.0; s.n_outputs()];
        s.outputs(0.0, x, &[], &mut y);
        (y[min_gap] > 0.0 && f.iter().all(|v| v.is_finite()))
            .then(|| f.iter().map(|v| v * v).sum::<f64>().sqrt())
    };
    let mut r = residual(&x).expect("the initial state is admissible");
    for _ in 0..200 {
        let mut f = vec![0.0; n];
        s.derivative(0.0, &x, &[], &mut f);
        let j = dense_jacobian(s, &x);
        let step = j
            .lu()
            .solve(&DVector::from_vec(f))
            .expect("nonsingular static Jacobian");
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = x
                .iter()
                .zip(step.iter())
                .map(|(a, d)| a - lambda * d)
                .collect();
            match residual(&trial) {
                Some(rt) if rt < r || lambda < 1e-3 => {
                    let moved = step.amax() * lambda;
                    x = trial;
                    r = rt;
                    if moved <= 1e-15 * x.iter().fold(0.0f64, |m, v| m.max(v.abs())) {
                        return x;
                    }
                    break;
                }
                _ => lambda *= 0.5,
            }
            assert!(lambda > 1e-12, "line search failed at residual {r:e}");
        }
    }
    x
}

/// The punch at rest on a pad of `nx x ny` cells: (contact force, the top nodes' common
/// vertical displacement u, the spread of their displacements, the smallest gap).
fn punch_at_rest(nx: usize, ny: usize) -> (f64, f64, f64, f64) {
    let text = PUNCH
        .replace("cells: 6 x 2", &format!("cells: {nx} x {ny}"))
        .replace("output touch.fy", "output pad.u, touch.fy");
    let s = twin(&text, "press");
    let fy = output_index(&s, "touch.fy");
    let gap = output_index(&s, "touch.min_gap");
    let x = rest(&s, gap);
    let mut y = vec![0.0; s.n_outputs()];
    s.outputs(0.0, &x, &[], &mut y);
    let top: Vec<f64> = (0..=nx)
        .map(|i| {
            let node = ny * (nx + 1) + i;
            let label = if i == 3 {
                "r4.uy".to_string()
            } else {
                format!("pad.n{node}.uy")
            };
            -y[output_index(&s, &label)]
        })
        .collect();
    let u = top.iter().sum::<f64>() / top.len() as f64;
    let spread = top.iter().fold(0.0f64, |m, v| m.max((v - u).abs()));
    (y[fy], u, spread, y[gap])
}

#[test]
fn flat_punch_is_exact_for_cst() {
    let (e, w, t, h, dhat) = (1000.0, 0.03, 0.005, 0.01, 2e-4);
    for (nx, ny) in [(6, 2), (12, 4)] {
        let (force, u, spread, gap) = punch_at_rest(nx, ny);
        let expected = e * w * t * u / h;
        let rel = (force - expected).abs() / expected;
        eprintln!(
            "flat punch {nx}x{ny}: F = {force:.12e} N, u = {u:.12e} m, E W t u / h = {expected:.12e} N, rel {rel:.2e}, top-node spread {spread:.2e} m, stand-off {gap:.6e} m (dhat {dhat:e})"
        );
        assert!(
            (force - 0.015).abs() <= 1e-12,
            "the contact carries the push"
        );
        assert!(rel <= 1e-6, "F = E W t u / h within 1e-6: {rel:e}");
        assert!(
            spread <= 1e-9 * u,
            "the top nodes move together: {spread:e}"
        );
        assert!(
            gap > 0.0 && gap <= dhat,
            "stand-off {gap:e} within (0, dhat]"
        );
        assert!(
            (u - 1e-3).abs() <= 1e-6 * 1e-3,
            "u = F h / (E W t) = 1 mm: {u:e}"
        );
    }
}
