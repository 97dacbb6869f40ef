//! The generated state equations against the textbook ones, derived by hand in
//! `bgdsl_tests::textbook` (not by the compiler): derivative and energy at seeded random
//! states, times and inputs, and for linear scenes the `A`, `B` constants and the Jacobian.

use bgdsl_tests::{ColumnErr, textbook};

bgdsl_tests::textbook_models!();

const SAMPLES: usize = 200;

#[test]
fn every_textbook_scene_is_generated() {
    let listed: Vec<(&str, &str)> = generated_scenes()
        .iter()
        .map(|(m, s, _)| (*m, *s))
        .collect();
    let expected: Vec<(&str, &str)> = textbook::SCENES
        .iter()
        .flat_map(|(m, ss)| ss.iter().map(move |s| (*m, *s)))
        .collect();
    assert_eq!(listed, expected);
    assert_eq!(
        mass_spring_damper::SCENES,
        ["nominal", "undamped", "driven", "heavy"]
    );
    assert_eq!(duffing::SCENES.len(), 5);
}

#[test]
fn derivative_and_energy_match_hand_derived_equations() {
    for (seed, (model, scene, sys)) in generated_scenes().into_iter().enumerate() {
        let case = textbook::case(model, scene);
        assert_eq!(
            sys.n_states(),
            case.x_scale.len(),
            "{model}/{scene}: state count"
        );
        assert_eq!(
            sys.n_inputs(),
            case.u_scale.len(),
            "{model}/{scene}: input count"
        );
        let mut rng = bgdsl_tests::rng(100 + seed as u64);
        let (mut ed, mut ee) = (ColumnErr::new(sys.n_states()), ColumnErr::new(1));
        for _ in 0..SAMPLES {
            let t = bgdsl_tests::random_time(&mut rng, case.t_max);
            let x = bgdsl_tests::random_scaled(&mut rng, &case.x_scale);
            let u = bgdsl_tests::random_scaled(&mut rng, &case.u_scale);
            ed.push(
                &bgdsl_tests::derivative_of(sys.as_ref(), t, &x, &u),
                &case.rhs(t, &x, &u),
            );
            ee.push(&[sys.energy(t, &x, &u)], &[(case.energy)(&x)]);
        }
        eprintln!(
            "{model}/{scene}: derivative {:.2e}, energy {:.2e}",
            ed.worst(),
            ee.worst()
        );
        assert!(
            ed.worst() <= 1e-12,
            "{model}/{scene}: derivative off by {:e}",
            ed.worst()
        );
        assert!(
            ee.worst() <= 1e-12,
            "{model}/{scene}: energy off by {:e}",
            ee.worst()
        );
    }
}

/// Scenes whose derivative depends on `t` (the only non-autonomous ones by construction).
const TIME_DEPENDENT: &[(&str, &str)] = &[
    ("series_rlc", "sine"),
    ("dc_motor", "switched"),
    ("quarter_car", "bump"),
    ("duffing", "nominal"),
    ("duffing", "softening"),
];

#[test]
fn linearity_and_autonomy_flags_are_right() {
    for (model, scene, sys) in generated_scenes() {
        let case = textbook::case(model, scene);
        assert_eq!(
            sys.is_linear(),
            case.linear.is_some(),
            "{model}/{scene}: LINEAR"
        );
        let timed = TIME_DEPENDENT.contains(&(model, scene));
        assert_eq!(sys.is_autonomous(), !timed, "{model}/{scene}: AUTONOMOUS");
    }
    for (model, scene, linear) in generated_nonlinear_flags() {
        assert!(!linear, "{model}/{scene} is nonlinear");
    }
}

#[test]
fn linear_scenes_have_hand_derived_a_and_b() {
    for (model, scene, linear, a, b) in generated_linear() {
        let case = textbook::case(model, scene);
        let lin = case.linear.as_ref().expect("a linear case");
        assert!(linear, "{model}/{scene}");
        let n = lin.a.nrows();
        let mut err = ColumnErr::new(n * n + n * lin.b.ncols());
        let got: Vec<f64> = a
            .iter()
            .flatten()
            .chain(b.iter().flatten())
            .copied()
            .collect();
        let want: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| lin.a[(i, j)])
            .chain(
                (0..n)
                    .flat_map(|i| (0..lin.b.ncols()).map(move |j| (i, j)))
                    .map(|(i, j)| lin.b[(i, j)]),
            )
            .collect();
        err.push(&got, &want);
        assert!(
            err.worst() <= 1e-14,
            "{model}/{scene}: A, B off by {:e}",
            err.worst()
        );
    }
}

#[test]
fn linear_jacobians_are_hand_derived_a_with_exact_pattern() {
    for (model, scene, sys) in generated_scenes() {
        let case = textbook::case(model, scene);
        let Some(lin) = case.linear.as_ref() else {
            continue;
        };
        let n = sys.n_states();
        // The structural pattern holds exactly the nonzeros of A: no entry is missed and no
        // structural zero is computed.
        let mut pattern: Vec<(usize, usize)> = sys
            .jacobian_rows()
            .iter()
            .copied()
            .zip(sys.jacobian_cols().iter().copied())
            .collect();
        pattern.sort();
        let nonzero: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .filter(|&(i, j)| lin.a[(i, j)] != 0.0)
            .collect();
        assert_eq!(pattern, nonzero, "{model}/{scene}: Jacobian pattern");
        let mut rng = bgdsl_tests::rng(7);
        let mut err = ColumnErr::new(n * n);
        for _ in 0..100 {
            let t = bgdsl_tests::random_time(&mut rng, case.t_max);
            let x = bgdsl_tests::random_scaled(&mut rng, &case.x_scale);
            let u = bgdsl_tests::random_scaled(&mut rng, &case.u_scale);
            let want: Vec<f64> = lin.a.transpose().iter().copied().collect();
            err.push(&bgdsl_tests::dense_jacobian(sys.as_ref(), t, &x, &u), &want);
        }
        assert!(
            err.worst() <= 1e-14,
            "{model}/{scene}: Jacobian off by {:e}",
            err.worst()
        );
    }
}

/// The hand-derived linear cases are consistent with their own `A` and `B`: a check of the
/// references, so that a typo in one of them cannot make both pass.
#[test]
fn hand_derived_rhs_is_affine_with_hand_derived_a_and_b() {
    let mut rng = bgdsl_tests::rng(3);
    for case in textbook::all() {
        let Some(lin) = case.linear.as_ref() else {
            continue;
        };
        let n = lin.a.nrows();
        let mut err = ColumnErr::new(n);
        for _ in 0..100 {
            let t = bgdsl_tests::random_time(&mut rng, case.t_max);
            let x = bgdsl_tests::random_scaled(&mut rng, &case.x_scale);
            let u = bgdsl_tests::random_scaled(&mut rng, &case.u_scale);
            let zero_x = vec![0.0; n];
            let zero_u = vec![0.0; u.len()];
            let c = case.rhs(t, &zero_x, &zero_u);
            let xv = nalgebra::DVector::from_column_slice(&x);
            let uv = nalgebra::DVector::from_column_slice(&u);
            let affine = &lin.a * xv + &lin.b * uv + nalgebra::DVector::from_column_slice(&c);
            err.push(affine.as_slice(), &case.rhs(t, &x, &u));
        }
        assert!(
            err.worst() <= 1e-13,
            "{}/{}: {:e}",
            case.model,
            case.scene,
            err.worst()
        );
    }
}
