//! Scenes generated in `f32` (`--precision f32`, `precision = f32` in the macro) against the
//! `f64` scenes and the exact modal reference of [`bgdsl_tests::modal`]: the derivative, the
//! any-precision fixed-step methods of `bgdsl::integrate` (rk4, verlet, exact), and the `f64`
//! integrators driving the `f32` arithmetic through `System<f64>`.
//!
//! The error measure is CONVENTIONS §6's on r4 (per column, max |error| over the 101 samples over
//! max |reference|, worst column). `f32` has a unit roundoff of 6e-8; the bounds below are a
//! few hundred roundoffs, what 100 to 10 000 steps of rounding accumulate.

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};
use bgdsl_generated::fingertip as f64_scenes;
use bgdsl_generated::single::fingertip as f32_scenes;
use bgdsl_tests::modal;
use bgdsl_tests::{ColumnErr, random_vec, rng};

const SCENES: [&str; 5] = ["case1", "case3_undamped", "case3_damped", "case4", "case5"];

fn f32_scene(name: &str) -> &'static dyn System<f32> {
    match name {
        "case1" => &f32_scenes::case1::Scene,
        "case3_undamped" => &f32_scenes::case3_undamped::Scene,
        "case3_damped" => &f32_scenes::case3_damped::Scene,
        "case4" => &f32_scenes::case4::Scene,
        "case5" => &f32_scenes::case5::Scene,
        _ => panic!("unknown scene {name}"),
    }
}

/// The paper's grid: 101 samples, t = k 0.1 s.
fn paper_times() -> Vec<f64> {
    (0..=100).map(|k| k as f64 * 0.1).collect()
}

/// CONVENTIONS §6 error of r4 samples against the modal reference.
fn r4_error(scene: &str, r4: &[[f64; 2]]) -> f64 {
    let reference = modal::reference(scene, &paper_times());
    let mut e = ColumnErr::new(2);
    for (a, b) in r4.iter().zip(&reference) {
        e.push(a, b);
    }
    e.worst()
}

/// Runs an `f32` scene in `f32` over the paper's grid; r4 from its outputs.
fn run_fixed(scene: &str, method: Method, h: Option<f32>) -> Result<Vec<[f64; 2]>, Error> {
    let sys = f32_scene(scene);
    let n = sys.n_states();
    let mut x = vec![0.0f32; n];
    sys.initial_state(&mut x);
    let mut work = vec![0.0f32; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut y = vec![0.0f32; sys.n_outputs()];
    let mut r4 = Vec::new();
    let opts = Options {
        h: h.map(f64::from),
        ..Options::default()
    };
    integrate(
        sys,
        method,
        &Grid::new(0.0, 0.1, 100),
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut []),
        |t, x| {
            sys.outputs(t as f32, x, &[], &mut y);
            r4.push([y[0] as f64, y[1] as f64]);
        },
    )?;
    Ok(r4)
}

#[test]
fn f32_derivative_matches_f64_to_single_precision() {
    let mut g = rng(32);
    for scene in SCENES {
        let s64 = f64_scenes::scene(scene).unwrap();
        let s32 = f32_scene(scene);
        let n = s64.n_states();
        assert_eq!(s32.n_states(), n);
        let mut worst = 0.0f64;
        for _ in 0..50 {
            let x = random_vec(&mut g, n, 1e-3);
            let mut d64 = vec![0.0; n];
            s64.derivative(0.0, &x, &[], &mut d64);
            // The f32 scene's own interface, on the rounded state.
            let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            let mut d32 = vec![0.0f32; n];
            s32.derivative(0.0, &x32, &[], &mut d32);
            // Its f64 interface rounds the same way.
            let mut d32w = vec![0.0; n];
            System::<f64>::derivative(s32_as_f64(scene), 0.0, &x, &[], &mut d32w);
            let scale = d64.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert_eq!(
                    d32w[i], d32[i] as f64,
                    "{scene}: widened derivative differs"
                );
                worst = worst.max((d32[i] as f64 - d64[i]).abs() / scale);
            }
        }
        println!("{scene}: f32 derivative vs f64, worst |error| / max |dx| = {worst:.2e}");
        assert!(
            worst < 2e-6,
            "{scene}: f32 derivative off by {worst:e} of max |dx|"
        );
        assert!(
            worst > 0.0,
            "{scene}: f32 arithmetic should round somewhere"
        );
    }
}

fn s32_as_f64(scene: &str) -> &'static dyn System<f64> {
    match scene {
        "case1" => &f32_scenes::case1::Scene,
        "case3_undamped" => &f32_scenes::case3_undamped::Scene,
        "case3_damped" => &f32_scenes::case3_damped::Scene,
        "case4" => &f32_scenes::case4::Scene,
        "case5" => &f32_scenes::case5::Scene,
        _ => panic!("unknown scene {scene}"),
    }
}

#[test]
fn f32_exact_step_map_tracks_the_modal_reference() {
    // Phi and gamma are e^{A h} of the f64 analysis rounded to f32: 100 steps in f32.
    for scene in SCENES {
        let r4 = run_fixed(scene, Method::Exact, None).unwrap();
        let e = r4_error(scene, &r4);
        println!("{scene}: f32 exact, error {e:.2e}");
        assert!(e < 2e-5, "{scene}: f32 exact off by {e:e}");
    }
}

#[test]
fn f32_rk4_and_verlet_converge_to_single_precision() {
    // case3_undamped: rho = 61.6 rad/s, rk4 stable below 2.785 / rho = 0.045 s.
    let coarse = r4_error(
        "case3_undamped",
        &run_fixed("case3_undamped", Method::Rk4, Some(0.01)).unwrap(),
    );
    let fine = r4_error(
        "case3_undamped",
        &run_fixed("case3_undamped", Method::Rk4, Some(0.0025)).unwrap(),
    );
    println!("case3_undamped f32 rk4: h 0.01 error {coarse:.2e}, h 0.0025 error {fine:.2e}");
    assert!(
        coarse < 3e-2 && fine < 1e-4,
        "rk4 in f32: {coarse:e}, {fine:e}"
    );
    assert!(
        fine < coarse / 50.0,
        "rk4 in f32 must converge at order 4 until rounding: {coarse:e} -> {fine:e}"
    );
    // Damped case1: stable only below 2.66e-3 s; at 1e-3 s the error is rounding, not truncation.
    let damped = r4_error(
        "case1",
        &run_fixed("case1", Method::Rk4, Some(1e-3)).unwrap(),
    );
    println!("case1 f32 rk4 h 1e-3: error {damped:.2e}");
    assert!(damped < 1e-4, "case1 f32 rk4 off by {damped:e}");
    // Verlet is order 2: error ~ (h omega)^2 / 24 of the fastest participating mode.
    let v1 = r4_error(
        "case3_undamped",
        &run_fixed("case3_undamped", Method::Verlet, Some(0.002)).unwrap(),
    );
    let v2 = r4_error(
        "case3_undamped",
        &run_fixed("case3_undamped", Method::Verlet, Some(0.001)).unwrap(),
    );
    println!("case3_undamped f32 verlet: h 0.002 error {v1:.2e}, h 0.001 error {v2:.2e}");
    assert!(
        v2 < v1 / 3.0 && v2 < 1e-2,
        "verlet in f32: {v1:e} -> {v2:e}"
    );
}

#[test]
fn f32_fixed_steppers_keep_their_guards() {
    // rk4 beyond its stability limit on the damped pad: refused, not garbage.
    match run_fixed("case1", Method::Rk4, Some(0.01)) {
        Err(Error::UnstableStep { h, limit, .. }) => {
            assert!(
                (h - 0.01).abs() < 1e-9 && limit > 2.5e-3 && limit < 2.8e-3,
                "{h} {limit}"
            )
        }
        other => panic!("expected UnstableStep, got {other:?}"),
    }
    // Damping: verlet does not apply.
    assert!(matches!(
        run_fixed("case1", Method::Verlet, Some(1e-3)),
        Err(Error::NotApplicable {
            method: Method::Verlet,
            ..
        })
    ));
    // Adaptive and implicit methods run in f64 only, and say so.
    for m in [Method::Rodas5, Method::Trapezoid, Method::Dopri5] {
        match run_fixed("case1", m, None) {
            Err(Error::NotApplicable { method, reason }) => {
                assert_eq!(method, m);
                assert!(reason.contains("f64"), "{reason}");
            }
            other => panic!("{m}: expected NotApplicable, got {other:?}"),
        }
    }
    // exact steps only by the scene's sample.
    let sys = f32_scene("case1");
    let mut x = vec![0.0f32; sys.n_states()];
    let mut work = vec![0.0f32; Method::Exact.workspace_len(x.len(), 0, 0)];
    let r = integrate(
        sys,
        Method::Exact,
        &Grid::new(0.0, 0.05, 10),
        &Options::default(),
        &[],
        &mut x,
        Workspace::new(&mut work, &mut []),
        |_, _| {},
    );
    assert!(matches!(r, Err(Error::InvalidArgument { .. })), "{r:?}");
}

#[test]
fn f64_integrators_drive_the_f32_scene() {
    // Every adaptive method at the default tolerance, on the f32 arithmetic: the derivative's
    // rounding (about 1e-7 relative) is far below rtol 1e-6's local error, so each stays within
    // the error it reaches in f64 (integrators_paper.rs: <= 1e-4 on case3_damped).
    let sys = s32_as_f64("case3_damped");
    let n = System::<f64>::n_states(sys);
    for m in [
        Method::Dopri5,
        Method::Rodas4,
        Method::Rodas5,
        Method::Radau5,
        Method::Esdirk34,
    ] {
        let mut x = vec![0.0; n];
        sys.initial_state(&mut x);
        let mut work = vec![0.0; m.workspace_len(n, sys.jacobian_nnz(), 0)];
        let mut iwork = vec![0usize; m.index_workspace_len(n)];
        let mut y = vec![0.0; sys.n_outputs()];
        let mut r4 = Vec::new();
        integrate(
            sys,
            m,
            &Grid::new(0.0, 0.1, 100),
            &Options::default(),
            &[],
            &mut x,
            Workspace::new(&mut work, &mut iwork),
            |t, x| {
                sys.outputs(t, x, &[], &mut y);
                r4.push([y[0], y[1]]);
            },
        )
        .unwrap_or_else(|e| panic!("{m} on the f32 scene: {e}"));
        let e = r4_error("case3_damped", &r4);
        println!("case3_damped, {m} on the f32 derivative: error {e:.2e}");
        assert!(e < 1e-4, "{m} on the f32 scene: error {e:e}");
    }
}

mod from_the_macro {
    // The macro's `precision` option: an inline model in f32.
    bgdsl::model! {
        precision = f32,
        model osc {
            param m = 2.0;  param k = 50.0;
            1 v;  I mass = m;  C spring { stiffness: k };
            bond v -> mass;  bond v -> spring;
            output spring.q;
            scene free { init spring.q = 0.1; }
        }
    }

    #[test]
    fn the_macro_emits_f32_scenes() {
        let x0: [f32; 2] = osc::free::X0;
        let mut dx = [0.0f32; 2];
        osc::free::derivative(0.0, &x0, &[], &mut dx);
        // States mass.p, spring.q: dp/dt = -k q, dq/dt = p / m.
        assert_eq!(dx, [-5.0f32, 0.0]);
        // Verlet in f32 over one period 2 pi sqrt(m / k): back to the start.
        let period = core::f64::consts::TAU * (2.0f64 / 50.0).sqrt();
        let mut x = x0;
        let mut work = [0.0f32; super::Method::Verlet.workspace_len(2, 2, 0)];
        let steps = 1000;
        let opts = super::Options {
            h: Some(period / steps as f64),
            ..super::Options::default()
        };
        super::integrate(
            &osc::free::Scene,
            super::Method::Verlet,
            &super::Grid::new(0.0, period, 1),
            &opts,
            &[],
            &mut x,
            super::Workspace::new(&mut work, &mut []),
            |_, _| {},
        )
        .unwrap();
        assert!((x[1] - 0.1).abs() < 1e-5 && x[0].abs() < 1e-4, "{x:?}");
    }
}

mod table_form {
    // The table form (loops over constant arrays, as large meshes get) in f32 too.
    bgdsl::model!(
        precision = f32,
        table_threshold = 0,
        file = "../models/fingertip.bg"
    );

    #[test]
    fn f32_table_form_matches_the_f32_straight_line_scene() {
        use bgdsl::System;
        let mut g = bgdsl_tests::rng(7);
        for scene in super::SCENES {
            let tables: &dyn System<f32> = fingertip::scene_f32(scene).unwrap();
            let lines = super::f32_scene(scene);
            let n = lines.n_states();
            for _ in 0..20 {
                let x: Vec<f32> = bgdsl_tests::random_vec(&mut g, n, 1e-3)
                    .iter()
                    .map(|&v| v as f32)
                    .collect();
                let (mut a, mut b) = (vec![0.0f32; n], vec![0.0f32; n]);
                tables.derivative(0.0, &x, &[], &mut a);
                lines.derivative(0.0, &x, &[], &mut b);
                let scale = b.iter().fold(0.0f32, |m, v| m.max(v.abs()));
                for i in 0..n {
                    // Both in f32, summed in different orders: a few roundoffs of max |dx|.
                    assert!(
                        (a[i] - b[i]).abs() <= 1e-5 * scale,
                        "{scene} dx[{i}]: tables {} vs straight-line {}",
                        a[i],
                        b[i]
                    );
                }
                let (ea, eb) = (tables.energy(0.0, &x, &[]), lines.energy(0.0, &x, &[]));
                assert!(
                    (ea - eb).abs() <= 1e-5 * eb.abs(),
                    "{scene} energy {ea} vs {eb}"
                );
            }
        }
    }
}
