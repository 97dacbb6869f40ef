//! Contact and large deformation together (issues #10 and #11): a rigid cylinder pressed deep
//! into a Neo-Hookean pad (models/contact_cylinder_neo.bg). At rest (the static solve) and
//! along a damped press (rodas4), every contact gap and every element's J stays > 0, and the
//! cylinder carries the push; the Neo-Hookean pad is stiffer than the linear one in deep contact.

use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options, Workspace, integrate};
use bgdsl_studies::statics::{StaticOptions, equilibrium, load_path};
use bgdsl_tests::scenes::{output_index, twin};

const NEO: &str = include_str!("../../../models/contact_cylinder_neo.bg");
const LINEAR: &str = include_str!("../../../models/contact_cylinder.bg");

/// The deep push, 5 times case1's 0.01 N (downwards: the input of scene `deep`).
const DEEP: [f64; 1] = [-0.05];

/// The rest state under the inputs `u`, reached by load steps from 0 to `u`.
fn rest(s: &dyn System, u: &[f64]) -> Vec<f64> {
    let x = if u.is_empty() {
        let mut x = vec![0.0; s.n_states()];
        s.initial_state(&mut x);
        equilibrium(s, u, &mut x, 1.0, &StaticOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        x
    } else {
        let factors: Vec<f64> = (1..=10).map(|k| k as f64 / 10.0).collect();
        let (points, err) = load_path(s, u, &factors, &StaticOptions::default());
        assert!(err.is_none(), "{err:?}");
        points.last().unwrap().x.clone()
    };
    assert_eq!(s.violated_constraint(0.0, &x, u), None);
    x
}

fn outputs(s: &dyn System, x: &[f64], u: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; s.n_outputs()];
    s.outputs(0.0, x, u, &mut y);
    y
}

#[test]
fn a_cylinder_pressed_deep_into_a_neo_hookean_pad() {
    let linear = twin(LINEAR, "paper");
    let lin_uy = outputs(&linear, &rest(&linear, &[]), &[])[output_index(&linear, "r4.uy")];
    for (scene, push, u) in [("paper", 0.01, &[][..]), ("deep", 0.05, &DEEP[..])] {
        let s = twin(NEO, scene);
        let x = rest(&s, u);
        let y = outputs(&s, &x, u);
        let (fy, gap, uy) = (
            y[output_index(&s, "touch.fy")],
            y[output_index(&s, "touch.min_gap")],
            y[output_index(&s, "r4.uy")],
        );
        println!("{scene}: touch.fy = {fy:.6e} N, min gap = {gap:.3e} m, r4.uy = {uy:.4e} m");
        // At rest the contact carries the push, with every gap open.
        assert!((fy - push).abs() <= 1e-9 * push, "{scene}: {fy}");
        assert!(gap > 0.0, "{scene}: {gap}");
        if scene == "paper" {
            // Stiffer than the linear pad under the same contact load (FEM.md: the curves part
            // by 10 % near this load).
            assert!(uy < 0.0 && uy > lin_uy, "{uy} vs linear {lin_uy}");
        } else {
            // 5 times the load: deeper, inside the 10 mm pad.
            assert!(uy < 2.0 * lin_uy && uy > -0.01, "{uy}");
        }
    }
    // The damped press of `deep` from rest: every accepted sample admissible.
    let s = twin(NEO, "deep");
    let n = s.n_states();
    let mut x = vec![0.0; n];
    s.initial_state(&mut x);
    let m = Method::Rodas4;
    let mut work = vec![0.0; m.workspace_len(n, s.jacobian_nnz(), 1)];
    let mut iwork = vec![0; m.index_workspace_len(n)];
    let gap = output_index(&s, "touch.min_gap");
    let mut min_gap = f64::INFINITY;
    integrate(
        &s,
        m,
        &Grid::up_to(0.0, 2.0, 0.01),
        &Options::default(),
        &DEEP,
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |t, x| {
            assert_eq!(s.violated_constraint(t, x, &DEEP), None, "t = {t}");
            min_gap = min_gap.min(outputs(&s, x, &DEEP)[gap]);
        },
    )
    .unwrap();
    println!("deep press, rodas4: smallest sampled gap {min_gap:.3e} m");
    assert!(min_gap > 0.0);
}
