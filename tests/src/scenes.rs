//! Helpers for tests that compare a generated scene with its twin on a model's text: loading
//! the twin, finding an output, the dense Jacobian, random states about a base state, and the
//! engine comparison with a finite-difference check of the Jacobian.

use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use bgdsl::{StateKind, System};
use bgdsl_runtime::RuntimeModel;
use bgdsl_studies::statics::{StaticOptions, equilibrium};
use nalgebra::DMatrix;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::rel_err;

/// The twin of `scene` of the model `text`; panics with the load error.
pub fn twin(text: &str, scene: &str) -> bgdsl_runtime::Scene {
    RuntimeModel::from_text(text)
        .unwrap_or_else(|e| panic!("model loads: {e}"))
        .scene(scene)
        .unwrap_or_else(|| panic!("no scene {scene}"))
}

/// The index of the output `name`; panics when the scene lacks it.
pub fn output_index(s: &dyn System<f64>, name: &str) -> usize {
    (0..s.n_outputs())
        .find(|&i| s.output_name(i) == name)
        .unwrap_or_else(|| panic!("output {name}"))
}

/// `max |v_i|`.
pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The scene's Jacobian at `(t, x)`, no inputs, as a dense matrix.
pub fn dense_jacobian(s: &dyn System<f64>, t: f64, x: &[f64]) -> DMatrix<f64> {
    let n = s.n_states();
    let mut v = vec![0.0; s.jacobian_nnz()];
    s.jacobian(t, x, &[], &mut v);
    let mut j = DMatrix::zeros(n, n);
    for (k, (&r, &c)) in s.jacobian_rows().iter().zip(s.jacobian_cols()).enumerate() {
        j[(r, c)] += v[k];
    }
    j
}

/// A state about `base`: displacements moved by up to `du`, momenta by up to `dp`.
pub fn near(s: &dyn System<f64>, base: &[f64], du: f64, dp: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    base.iter()
        .enumerate()
        .map(|(i, &v)| {
            let r: f64 = rng.random_range(-1.0..1.0);
            match s.state_kind(i) {
                StateKind::Displacement => v + du * r,
                StateKind::Momentum => v + dp * r,
            }
        })
        .collect()
}

/// Generated and twin at one state, no inputs: the same Jacobian pattern; derivative,
/// Jacobian and energy to 1e-12 relative; every output to `1e-12 |y| + output_floor max |y|`.
/// Returns the twin's Jacobian against central differences of its derivative, relative to its
/// largest entry (the caller bounds it).
pub fn agree(
    generated: &dyn System<f64>,
    twin: &dyn System<f64>,
    t: f64,
    x: &[f64],
    output_floor: f64,
) -> f64 {
    let n = twin.n_states();
    assert_eq!(generated.n_states(), n);
    assert_eq!(generated.jacobian_rows(), twin.jacobian_rows());
    assert_eq!(generated.jacobian_cols(), twin.jacobian_cols());
    let (mut fg, mut ft) = (vec![0.0; n], vec![0.0; n]);
    generated.derivative(t, x, &[], &mut fg);
    twin.derivative(t, x, &[], &mut ft);
    let d = rel_err(&fg, &ft);
    assert!(d <= 1e-12, "derivative {d:e}");
    let nnz = twin.jacobian_nnz();
    let (mut jg, mut jt) = (vec![0.0; nnz], vec![0.0; nnz]);
    generated.jacobian(t, x, &[], &mut jg);
    twin.jacobian(t, x, &[], &mut jt);
    let d = rel_err(&jg, &jt);
    assert!(d <= 1e-12, "Jacobian {d:e}");
    let (eg, et) = (generated.energy(t, x, &[]), twin.energy(t, x, &[]));
    assert!(
        (eg - et).abs() <= 1e-12 * et.abs(),
        "energy {eg:e} vs {et:e}"
    );
    let no = twin.n_outputs();
    let (mut yg, mut yt) = (vec![0.0; no], vec![0.0; no]);
    generated.outputs(t, x, &[], &mut yg);
    twin.outputs(t, x, &[], &mut yt);
    let scale = max_abs(&yt);
    for i in 0..no {
        assert!(
            (yg[i] - yt[i]).abs() <= 1e-12 * yt[i].abs().max(1e-300) + output_floor * scale,
            "output {}: {:e} vs {:e}",
            twin.output_name(i),
            yg[i],
            yt[i]
        );
    }
    let j = dense_jacobian(twin, t, x);
    let mut fd = DMatrix::zeros(n, n);
    for c in 0..n {
        let h = 1e-7 * x[c].abs().max(1e-6);
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[c] += h;
        xm[c] -= h;
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        twin.derivative(t, &xp, &[], &mut fp);
        twin.derivative(t, &xm, &[], &mut fm);
        for r in 0..n {
            fd[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    (&j - &fd).amax() / j.amax()
}

/// Static equilibrium `f(x) = 0` by the workspace's one static solver
/// (`bgdsl_studies::statics`: Newton on the scene's sparse Jacobian, with a line search that
/// keeps every constraint satisfied and the residual finite, so every barrier gap stays
/// positive), from the scene's initial state at its own inputs; asserts the output `min_gap`
/// (a contact's smallest gap) is positive there.
pub fn rest(s: &dyn System<f64>, min_gap: usize) -> Vec<f64> {
    let x = rest_state(s);
    let mut y = vec![0.0; s.n_outputs()];
    s.outputs(0.0, &x, &[], &mut y);
    assert!(
        y[min_gap] > 0.0,
        "every gap positive at rest: {}",
        y[min_gap]
    );
    x
}

/// The static equilibrium of [`rest`], without a check of the gaps.
pub fn rest_state(s: &dyn System<f64>) -> Vec<f64> {
    let mut x = vec![0.0; s.n_states()];
    s.initial_state(&mut x);
    let opts = StaticOptions {
        tol: 1e-13,
        max_iterations: 200,
        ..StaticOptions::default()
    };
    equilibrium(s, &[], &mut x, 1.0, &opts).unwrap_or_else(|e| panic!("static rest: {e}"));
    x
}

/// Integrates `s` with no inputs from its initial state over `grid` by `method`, calling
/// `each(t, x)` at every sample; the final state, or the integrator's error.
pub fn run_from_start(
    s: &dyn System<f64>,
    method: Method,
    grid: &Grid,
    opts: &Options,
    each: impl FnMut(f64, &[f64]),
) -> Result<Vec<f64>, Error> {
    let n = s.n_states();
    let mut x = vec![0.0; n];
    s.initial_state(&mut x);
    let (mut real, mut index) = (
        vec![0.0; method.workspace_len(n, s.jacobian_nnz(), 0)],
        vec![0; method.index_workspace_len(n)],
    );
    let ws = Workspace::new(&mut real, &mut index);
    integrate(s, method, grid, opts, &[], &mut x, ws, each)?;
    Ok(x)
}
