//! Power balance of every textbook model and scene: `dE/dt = source power - dissipation`.
//!
//! `dE/dt` is `grad E . dx`, with `grad E` from central differences of the generated energy and
//! `dx` the generated derivative; the powers are the twin's `Scene::powers`, and both are also
//! checked against the hand-derived source power and dissipation of `bgdsl_tests::textbook`
//! and against the generated `power` and `dissipation` outputs.

use std::path::Path;

use bgdsl::System;
use bgdsl_runtime::RuntimeModel;
use bgdsl_tests::{ColumnErr, textbook};

bgdsl_tests::textbook_models!();

fn twin(model: &str, scene: &str) -> bgdsl_runtime::Scene {
    RuntimeModel::load(Path::new(&format!("../models/{model}.bg")))
        .unwrap()
        .scene(scene)
        .unwrap()
}

fn output_index(sys: &dyn System, name: &str) -> usize {
    (0..sys.n_outputs())
        .find(|&k| sys.output_name(k) == name)
        .unwrap_or_else(|| panic!("no output {name}"))
}

#[test]
fn powers_match_hand_derived_ones() {
    for (model, scene, generated) in generated_scenes() {
        let case = textbook::case(model, scene);
        let twin = twin(model, scene);
        let (kp, kd) = (
            output_index(generated.as_ref(), "power"),
            output_index(generated.as_ref(), "dissipation"),
        );
        let mut rng = bgdsl_tests::rng(5);
        let (mut et, mut eg) = (ColumnErr::new(2), ColumnErr::new(2));
        let mut y = vec![0.0; generated.n_outputs()];
        for _ in 0..200 {
            let t = bgdsl_tests::random_time(&mut rng, case.t_max);
            let x = bgdsl_tests::random_scaled(&mut rng, &case.x_scale);
            let u = bgdsl_tests::random_scaled(&mut rng, &case.u_scale);
            let (ps, pd) = (case.powers)(t, &x, &u);
            let (ts, td) = twin.powers(t, &x, &u);
            et.push(&[ts, td], &[ps, pd]);
            generated.outputs(t, &x, &u, &mut y);
            eg.push(&[y[kp], y[kd]], &[ps, pd]);
        }
        assert!(
            et.worst() <= 1e-12,
            "{model}/{scene}: twin powers {:e}",
            et.worst()
        );
        assert!(
            eg.worst() <= 1e-12,
            "{model}/{scene}: power outputs {:e}",
            eg.worst()
        );
    }
}

/// The gradient of the energy is the five-point central difference
/// `(E(x-2h) - 8 E(x-h) + 8 E(x+h) - E(x+2h)) / 12h`, which is exact for polynomials of degree
/// up to 4: every textbook energy is quadratic, except the Duffing spring's quartic one. So the
/// only error is rounding, about `eps E / h` against a gradient of size `E / scale`; with
/// `h = scale / 4` the balance holds to about 1e-14 of the sum of the absolute terms. Asserted
/// at 1e-12: a missing or wrong power term is of order 1.
#[test]
fn stored_energy_changes_by_source_power_minus_dissipation() {
    let mut worst_quadratic: f64 = 0.0;
    let mut worst_quartic: f64 = 0.0;
    for (seed, (model, scene, generated)) in generated_scenes().into_iter().enumerate() {
        let case = textbook::case(model, scene);
        let twin = twin(model, scene);
        let n = generated.n_states();
        let mut rng = bgdsl_tests::rng(50 + seed as u64);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let t = bgdsl_tests::random_time(&mut rng, case.t_max);
            let x = bgdsl_tests::random_scaled(&mut rng, &case.x_scale);
            let u = bgdsl_tests::random_scaled(&mut rng, &case.u_scale);
            let dx = bgdsl_tests::derivative_of(generated.as_ref(), t, &x, &u);
            let mut terms = Vec::with_capacity(n);
            for i in 0..n {
                let h = 0.25 * case.x_scale[i];
                let e = |s: f64| {
                    let mut y = x.clone();
                    y[i] += s * h;
                    generated.energy(t, &y, &u)
                };
                let grad = (e(-2.0) - 8.0 * e(-1.0) + 8.0 * e(1.0) - e(2.0)) / (12.0 * h);
                terms.push(grad * dx[i]);
            }
            let (source, dissipation) = twin.powers(t, &x, &u);
            let de_dt: f64 = terms.iter().sum();
            let scale: f64 =
                terms.iter().map(|v| v.abs()).sum::<f64>() + source.abs() + dissipation.abs();
            let e = (de_dt - (source - dissipation)).abs() / scale;
            worst = worst.max(e);
        }
        eprintln!("{model}/{scene}: {worst:.2e}");
        assert!(
            worst <= 1e-12,
            "{model}/{scene}: power balance off by {worst:e}"
        );
        if case.quadratic_energy {
            worst_quadratic = worst_quadratic.max(worst);
        } else {
            worst_quartic = worst_quartic.max(worst);
        }
    }
    eprintln!("worst: quadratic {worst_quadratic:.2e}, quartic {worst_quartic:.2e}");
}

/// Conservative scenes: no dissipation at all, and no source power when unforced.
#[test]
fn conservative_scenes_dissipate_nothing() {
    for (model, scene) in [
        ("mass_spring_damper", "undamped"),
        ("series_rlc", "lossless"),
        ("quarter_car", "passive_free"),
        ("duffing", "conservative"),
    ] {
        let case = textbook::case(model, scene);
        let twin = twin(model, scene);
        let mut rng = bgdsl_tests::rng(9);
        for _ in 0..100 {
            let t = bgdsl_tests::random_time(&mut rng, case.t_max);
            let x = bgdsl_tests::random_scaled(&mut rng, &case.x_scale);
            assert_eq!(twin.powers(t, &x, &[]), (0.0, 0.0), "{model}/{scene}");
        }
    }
}
