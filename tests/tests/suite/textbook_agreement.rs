//! The generated simulators against the run-time twin, for every textbook model and scene:
//! the same shape and names, and the same derivative, outputs, energy and Jacobian at seeded
//! random states, times and inputs. Also the nonlinear model's Jacobian against central
//! differences of its derivative.

use std::path::Path;

use bgdsl::System;
use bgdsl_runtime::RuntimeModel;
use bgdsl_tests::textbook;

bgdsl_tests::textbook_models!();

fn twin(model: &str, scene: &str) -> bgdsl_runtime::Scene {
    let rt = RuntimeModel::load(Path::new(&format!("../models/{model}.bg")))
        .unwrap_or_else(|e| panic!("{model}: {e:?}"));
    rt.scene(scene)
        .unwrap_or_else(|| panic!("{model} has no scene {scene}"))
}

#[test]
fn twin_has_the_same_scenes_as_generated_code() {
    for (model, scenes) in textbook::SCENES {
        let rt = RuntimeModel::load(Path::new(&format!("../models/{model}.bg"))).unwrap();
        assert_eq!(rt.name(), *model);
        assert_eq!(rt.scene_names(), *scenes, "{model}");
        let text = std::fs::read_to_string(format!("../models/{model}.bg")).unwrap();
        assert_eq!(rt.content_hash(), bgdsl_codegen::content_hash(&text));
    }
}

#[test]
fn twin_and_generated_code_have_the_same_shape() {
    for (model, scene, generated) in generated_scenes() {
        let twin = twin(model, scene);
        let g: &dyn System = generated.as_ref();
        assert_eq!(g.n_states(), twin.n_states(), "{model}/{scene}");
        assert_eq!(g.n_inputs(), twin.n_inputs(), "{model}/{scene}");
        assert_eq!(g.n_outputs(), twin.n_outputs(), "{model}/{scene}");
        for i in 0..g.n_states() {
            assert_eq!(g.state_name(i), twin.state_name(i), "{model}/{scene}");
            assert_eq!(g.state_kind(i), twin.state_kind(i), "{model}/{scene}");
        }
        for k in 0..g.n_outputs() {
            assert_eq!(g.output_name(k), twin.output_name(k), "{model}/{scene}");
        }
        let (mut a, mut b) = (vec![0.0; g.n_states()], vec![1.0; g.n_states()]);
        g.initial_state(&mut a);
        twin.initial_state(&mut b);
        assert_eq!(a, b, "{model}/{scene}: initial state");
        assert_eq!(g.is_linear(), twin.is_linear(), "{model}/{scene}");
        assert_eq!(g.is_autonomous(), twin.is_autonomous(), "{model}/{scene}");
    }
}

#[test]
fn twin_and_generated_code_agree_at_random_states() {
    let mut worst = bgdsl_tests::Agreement::default();
    for (seed, (model, scene, generated)) in generated_scenes().into_iter().enumerate() {
        let case = textbook::case(model, scene);
        let twin = twin(model, scene);
        let r = bgdsl_tests::compare_systems(
            generated.as_ref(),
            &twin,
            &case.x_scale,
            &case.u_scale,
            case.t_max,
            200,
            1000 + seed as u64,
        );
        eprintln!("{model}/{scene}: {r:?}");
        assert!(r.worst() <= 1e-12, "{model}/{scene}: {r:?}");
        worst.derivative = worst.derivative.max(r.derivative);
        worst.outputs = worst.outputs.max(r.outputs);
        worst.energy = worst.energy.max(r.energy);
        worst.jacobian = worst.jacobian.max(r.jacobian);
    }
    eprintln!("worst: {worst:?}");
}

/// The analytic Jacobian of the nonlinear model (generated and twin) against fourth-order
/// central differences of the generated derivative, step `1e-4` of each state's scale:
/// truncation about `1e-16 * |f^(5)|`, rounding about `1e-16 |f| / 1e-4`; the tolerance 1e-8
/// (per row of the Jacobian, relative to the row's largest entry over the samples, so that a
/// structural zero, whose difference quotient is pure rounding, is judged against its row)
/// leaves room for the tanh friction's steep middle.
#[test]
fn nonlinear_jacobian_matches_finite_differences() {
    for (model, scene, generated) in generated_scenes() {
        let case = textbook::case(model, scene);
        if case.linear.is_some() {
            continue;
        }
        let twin = twin(model, scene);
        let n = generated.n_states();
        let mut rng = bgdsl_tests::rng(42);
        let (mut eg, mut et) = (RowErr::new(n), RowErr::new(n));
        for _ in 0..200 {
            let t = bgdsl_tests::random_time(&mut rng, case.t_max);
            let x = bgdsl_tests::random_scaled(&mut rng, &case.x_scale);
            let u = bgdsl_tests::random_scaled(&mut rng, &case.u_scale);
            let mut fd = vec![0.0; n * n];
            for j in 0..n {
                let h = 1e-4 * case.x_scale[j];
                let at = |s: f64| {
                    let mut y = x.clone();
                    y[j] += s * h;
                    bgdsl_tests::derivative_of(generated.as_ref(), t, &y, &u)
                };
                let (m2, m1, p1, p2) = (at(-2.0), at(-1.0), at(1.0), at(2.0));
                for i in 0..n {
                    fd[i * n + j] = (m2[i] - 8.0 * m1[i] + 8.0 * p1[i] - p2[i]) / (12.0 * h);
                }
            }
            eg.push(
                &by_rows(
                    &bgdsl_tests::dense_jacobian(generated.as_ref(), t, &x, &u),
                    n,
                ),
                &by_rows(&fd, n),
            );
            et.push(
                &by_rows(&bgdsl_tests::dense_jacobian(&twin, t, &x, &u), n),
                &by_rows(&fd, n),
            );
        }
        eprintln!(
            "{model}/{scene}: generated {:.2e}, twin {:.2e}",
            eg.worst(),
            et.worst()
        );
        assert!(
            eg.worst() <= 1e-8,
            "{model}/{scene}: generated Jacobian {:e}",
            eg.worst()
        );
        assert!(
            et.worst() <= 1e-8,
            "{model}/{scene}: twin Jacobian {:e}",
            et.worst()
        );
    }
}

fn by_rows(dense: &[f64], n: usize) -> Vec<Vec<f64>> {
    dense.chunks(n).map(|r| r.to_vec()).collect()
}

/// Like `ColumnErr`, with one column per Jacobian row: `max |a_ij - b_ij| / max |b_ij|`, both
/// over all samples and all `j`.
struct RowErr {
    diff: Vec<f64>,
    scale: Vec<f64>,
}

impl RowErr {
    fn new(n: usize) -> Self {
        Self {
            diff: vec![0.0; n],
            scale: vec![0.0; n],
        }
    }
    fn push(&mut self, a: &[Vec<f64>], b: &[Vec<f64>]) {
        for (i, (ra, rb)) in a.iter().zip(b).enumerate() {
            for (x, y) in ra.iter().zip(rb) {
                self.diff[i] = self.diff[i].max((x - y).abs());
                self.scale[i] = self.scale[i].max(y.abs());
            }
        }
    }
    fn worst(&self) -> f64 {
        self.diff
            .iter()
            .zip(&self.scale)
            .map(|(d, s)| d / s)
            .fold(0.0, f64::max)
    }
}

/// The time terms: the same breakpoints, and the same `∂f/∂t` (or none, for autonomous
/// scenes) at seeded random states, times and inputs.
#[test]
fn twin_and_generated_code_agree_on_time_terms() {
    let mut non_autonomous = 0;
    for (seed, (model, scene, generated)) in generated_scenes().into_iter().enumerate() {
        let case = textbook::case(model, scene);
        let twin = twin(model, scene);
        non_autonomous += usize::from(!twin.is_autonomous());
        let r = bgdsl_tests::compare_time_terms(
            generated.as_ref(),
            &twin,
            &case.x_scale,
            &case.u_scale,
            case.t_max,
            200,
            2000 + seed as u64,
        );
        eprintln!(
            "{model}/{scene}: ∂f/∂t {r:.1e}, breakpoints {:?}",
            twin.breakpoints()
        );
        assert!(r <= 1e-12, "{model}/{scene}: ∂f/∂t {r:e}");
        assert_eq!(
            twin.breakpoints().is_empty(),
            !matches!(scene, "switched" | "bump")
        );
    }
    // series_rlc/sine, dc_motor/switched, quarter_car/bump, duffing/nominal and softening.
    assert_eq!(non_autonomous, 5);
}
