//! Time functions in generated code and the run-time twin: each scene's `BREAKPOINTS` against
//! the hand-listed switching times, the emitted `∂f/∂t` against the hand-derived one and
//! against central differences of the derivative, and generated code against the twin, for
//! `models/rc_loads.bg` and `models/two_mass_loads.bg` (straight-line, table form and `f32`).

use std::path::Path;

use bgdsl::System;
use bgdsl_runtime::RuntimeModel;
use bgdsl_tests::time_loads::{
    RC_PATH, RC_SCENES, TWO_MASS, TWO_MASS_HORIZON, TWO_MASS_PATH, TWO_MASS_SCENES, rc_scene,
};
use bgdsl_tests::{ColumnErr, time_derivative_of, time_difference_of};

bgdsl::model!(file = "../models/rc_loads.bg");
bgdsl::model!(file = "../models/two_mass_loads.bg");

/// The same models with every scene in table form (loops over constant arrays).
mod tables {
    bgdsl::model!(table_threshold = 0, file = "../models/rc_loads.bg");
    bgdsl::model!(table_threshold = 0, file = "../models/two_mass_loads.bg");
}

/// The same models in single precision.
mod single {
    bgdsl::model!(precision = f32, file = "../models/rc_loads.bg");
    bgdsl::model!(precision = f32, file = "../models/two_mass_loads.bg");
}

fn twin(path: &str, scene: &str) -> bgdsl_runtime::Scene {
    let rt = RuntimeModel::load(Path::new(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
    rt.scene(scene)
        .unwrap_or_else(|| panic!("{path} has no scene {scene}"))
}

fn generated(model: &str, scene: &str) -> &'static dyn System {
    match model {
        "rc_loads" => rc_loads::scene(scene),
        "two_mass_loads" => two_mass_loads::scene(scene),
        _ => None,
    }
    .unwrap_or_else(|| panic!("no generated scene {model}/{scene}"))
}

fn generated_tables(model: &str, scene: &str) -> &'static dyn System {
    match model {
        "rc_loads" => tables::rc_loads::scene(scene),
        "two_mass_loads" => tables::two_mass_loads::scene(scene),
        _ => None,
    }
    .unwrap_or_else(|| panic!("no table-form scene {model}/{scene}"))
}

/// One scene of the two models, with its hand-listed breakpoints and the scale of random
/// states.
struct Case {
    model: &'static str,
    path: &'static str,
    scene: &'static str,
    breakpoints: Vec<f64>,
    x_scale: Vec<f64>,
}

/// Every scene of both models.
fn scenes() -> Vec<Case> {
    let mut out = Vec::new();
    for s in RC_SCENES {
        out.push(Case {
            model: "rc_loads",
            path: RC_PATH,
            scene: s.name,
            breakpoints: s.breakpoints(),
            x_scale: vec![2.0],
        });
    }
    for (scene, _, _) in TWO_MASS_SCENES {
        out.push(Case {
            model: "two_mass_loads",
            path: TWO_MASS_PATH,
            scene,
            breakpoints: TWO_MASS.breakpoints(scene),
            x_scale: vec![1.0, 0.1, 1.0, 0.1],
        });
    }
    out
}

#[test]
fn breakpoints_are_the_hand_listed_switching_times() {
    // The constants themselves, written out.
    assert_eq!(rc_loads::step::BREAKPOINTS, [0.5]);
    assert_eq!(rc_loads::step_off_grid::BREAKPOINTS, [0.537]);
    assert_eq!(rc_loads::pulse::BREAKPOINTS, [0.5, 0.8]);
    assert_eq!(rc_loads::ramp::BREAKPOINTS, [0.5]);
    assert_eq!(rc_loads::late_pulse::BREAKPOINTS, [50.0, 51.0]);
    assert_eq!(rc_loads::sine::BREAKPOINTS, [0.0; 0]);
    assert_eq!(two_mass_loads::mixed::BREAKPOINTS, [0.5, 1.0, 1.3]);
    assert_eq!(two_mass_loads::piecewise::BREAKPOINTS, [0.5, 1.0, 1.3]);
    assert_eq!(two_mass_loads::smooth::BREAKPOINTS, [0.0; 0]);
    // `f32` scenes keep their times in `f64`.
    assert_eq!(single::rc_loads::step_off_grid::BREAKPOINTS, [0.537]);
    for Case {
        model,
        path,
        scene,
        breakpoints: want,
        ..
    } in scenes()
    {
        let g = generated(model, scene);
        assert_eq!(g.breakpoints(), want, "{model}/{scene}: generated");
        assert_eq!(
            generated_tables(model, scene).breakpoints(),
            want,
            "{model}/{scene}: table form"
        );
        assert_eq!(
            twin(path, scene).breakpoints(),
            want,
            "{model}/{scene}: twin"
        );
    }
}

#[test]
fn rc_time_derivative_is_the_hand_derived_one() {
    for s in RC_SCENES {
        let sys = generated("rc_loads", s.name);
        let tw = twin(RC_PATH, s.name);
        // The output grid, every breakpoint and its neighbours (right-hand values there).
        let mut times: Vec<f64> = (0..=300).map(|k| k as f64 * s.horizon / 300.0).collect();
        for b in s.breakpoints() {
            times.extend([b.next_down(), b, b.next_up()]);
        }
        for &t in &times {
            for q in [-0.7, 0.0, 1.3] {
                let want = s.dfdt(t);
                for (what, d) in [
                    ("generated", time_derivative_of(sys, t, &[q], &[])),
                    ("twin", time_derivative_of(&tw, t, &[q], &[])),
                ] {
                    let d = d.unwrap_or_else(|| panic!("{}: {what} gives no ∂f/∂t", s.name));
                    assert!(
                        (d[0] - want).abs() <= 1e-14 * want.abs().max(1.0),
                        "{} at t = {t}: {what} {} vs {want}",
                        s.name,
                        d[0]
                    );
                }
                // The emitted derivative is the hand-derived one too.
                let dx = bgdsl_tests::derivative_of(sys, t, &[q], &[]);
                assert!((dx[0] - s.rhs(t, q)).abs() <= 1e-15, "{}: dq/dt", s.name);
            }
        }
    }
    // The module function, as a user calls it: 2 cos(4 t) for `0.5 sin(4 t)`.
    let mut d = [0.0];
    rc_loads::sine::time_derivative(0.3, &[0.2], &[], &mut d);
    assert!((d[0] - 2.0 * (1.2f64).cos()).abs() < 1e-15);
    rc_loads::ramp::time_derivative(0.5, &[0.2], &[], &mut d);
    assert_eq!(d, [1.0], "right-hand at the ramp's start");
}

#[test]
fn two_mass_time_derivative_is_the_hand_derived_one() {
    let mut rng = bgdsl_tests::rng(7);
    for (scene, _, _) in TWO_MASS_SCENES {
        let sys = generated("two_mass_loads", scene);
        let tw = twin(TWO_MASS_PATH, scene);
        let (mut eg, mut et, mut ef) = (ColumnErr::new(4), ColumnErr::new(4), ColumnErr::new(4));
        for _ in 0..200 {
            let t = bgdsl_tests::random_time(&mut rng, TWO_MASS_HORIZON);
            let x = bgdsl_tests::random_scaled(&mut rng, &[1.0, 0.1, 1.0, 0.1]);
            let want = TWO_MASS.dfdt(scene, t);
            eg.push(&time_derivative_of(sys, t, &x, &[]).unwrap(), &want);
            et.push(&time_derivative_of(&tw, t, &x, &[]).unwrap(), &want);
            ef.push(
                &bgdsl_tests::derivative_of(sys, t, &x, &[]),
                &TWO_MASS.rhs(scene, t, &x),
            );
        }
        eprintln!(
            "{scene}: ∂f/∂t generated {:.1e}, twin {:.1e}; f {:.1e}",
            eg.worst(),
            et.worst(),
            ef.worst()
        );
        assert!(eg.worst() <= 1e-14, "{scene}: generated {}", eg.worst());
        assert!(et.worst() <= 1e-14, "{scene}: twin {}", et.worst());
        assert!(ef.worst() <= 1e-14, "{scene}: derivative {}", ef.worst());
    }
}

/// `∂f/∂t` against central differences of `f` in `t` (states held), step `1e-5`, at random
/// points at least `1e-3` from every breakpoint: the truncation error is about
/// `h^2 |f'''| / 6 <= 1e-10 * 5^3`, far inside the 1e-6 tolerance.
#[test]
fn time_derivative_matches_central_differences() {
    let mut rng = bgdsl_tests::rng(11);
    let mut check = |name: &str, sys: &dyn System, x_scale: &[f64], t_max: f64| {
        let n = sys.n_states();
        let mut err = ColumnErr::new(n);
        let mut samples = 0;
        while samples < 200 {
            let t = bgdsl_tests::random_time(&mut rng, t_max);
            if sys.breakpoints().iter().any(|b| (t - b).abs() < 1e-3) {
                continue;
            }
            samples += 1;
            let x = bgdsl_tests::random_scaled(&mut rng, x_scale);
            let h = 1e-5 * t.max(1.0);
            let fd = time_difference_of(sys, t, &x, &[], h);
            let d = time_derivative_of(sys, t, &x, &[]).expect("non-autonomous");
            err.push(&d, &fd);
        }
        eprintln!("{name}: {:.1e}", err.worst());
        assert!(err.worst() <= 1e-6, "{name}: {}", err.worst());
    };
    for Case {
        model,
        path,
        scene,
        x_scale,
        ..
    } in scenes()
    {
        let tw = twin(path, scene);
        let t_max = tw.horizon().unwrap_or(10.0);
        check(
            &format!("{model}/{scene}"),
            generated(model, scene),
            &x_scale,
            t_max,
        );
        check(&format!("{model}/{scene} (twin)"), &tw, &x_scale, t_max);
    }
    // The textbook scenes with time functions (their generated code is held to the twin in
    // textbook_agreement.rs).
    for (model, scene) in [
        ("series_rlc", "sine"),
        ("dc_motor", "switched"),
        ("quarter_car", "bump"),
        ("duffing", "nominal"),
    ] {
        let case = bgdsl_tests::textbook::case(model, scene);
        let tw = twin(&case.path(), scene);
        check(
            &format!("{model}/{scene} (twin)"),
            &tw,
            &case.x_scale,
            case.t_max,
        );
    }
}

#[test]
fn generated_code_agrees_with_the_twin_on_time_terms() {
    for (seed, c) in scenes().into_iter().enumerate() {
        let (model, path, scene, x_scale) = (c.model, c.path, c.scene, c.x_scale);
        let tw = twin(path, scene);
        let t_max = tw.horizon().unwrap_or(10.0);
        for (form, g) in [
            ("straight-line", generated(model, scene)),
            ("table form", generated_tables(model, scene)),
        ] {
            let r = bgdsl_tests::compare_time_terms(
                g,
                &tw,
                &x_scale,
                &[],
                t_max,
                200,
                500 + seed as u64,
            );
            eprintln!("{model}/{scene} {form}: {r:.1e}");
            assert!(r <= 1e-12, "{model}/{scene} {form}: {r}");
            // And the derivative itself, which the tables compute differently.
            let a = bgdsl_tests::compare_systems(g, &tw, &x_scale, &[], t_max, 50, seed as u64);
            assert!(a.worst() <= 1e-12, "{model}/{scene} {form}: {a:?}");
        }
    }
}

/// The `f32` scenes compute `∂f/∂t` in single precision, for `bgdsl::fixed` (`System<f32>`)
/// and, widened, for the `f64` integrators; both agree with the twin to `f32` rounding: the
/// phase `5 t` of the sine, up to 25 at the horizon, is rounded by up to `25 * 2^-24`, so
/// its cosine by about 1.5e-6 relative to the amplitude.
#[test]
fn single_precision_time_derivative() {
    let s = rc_scene("sine");
    let mut d = [0.0f32];
    single::rc_loads::sine::time_derivative(0.3, &[0.2], &[], &mut d);
    assert!((f64::from(d[0]) - s.dfdt(0.3)).abs() < 1e-6, "{d:?}");
    let native: &dyn System<f32> = &single::rc_loads::ramp::Scene;
    let mut d = [0.0f32];
    assert!(native.time_derivative(0.5, &[0.0], &[], &mut d));
    assert_eq!(d, [1.0]);
    for (scene, _, _) in TWO_MASS_SCENES {
        let wide = single::two_mass_loads::scene(scene).unwrap();
        let tw = twin(TWO_MASS_PATH, scene);
        let r = bgdsl_tests::compare_time_terms(
            wide,
            &tw,
            &[1.0, 0.1, 1.0, 0.1],
            &[],
            TWO_MASS_HORIZON,
            100,
            3,
        );
        eprintln!("{scene} f32: {r:.1e}");
        assert!(r <= 1e-5, "{scene}: {r}");
    }
}

/// Autonomous scenes have no time terms: `time_derivative` is the trait's default and the
/// breakpoints are empty, in generated code and the twin.
#[test]
fn autonomous_scenes_have_no_time_terms() {
    let fingertip = bgdsl_generated::fingertip::scene("case1").unwrap();
    assert!(fingertip.is_autonomous());
    assert!(fingertip.breakpoints().is_empty());
    let x = vec![0.0; fingertip.n_states()];
    assert_eq!(time_derivative_of(fingertip, 0.0, &x, &[]), None);
    let tw = twin("../models/mass_spring_damper.bg", "nominal");
    assert!(tw.is_autonomous() && tw.breakpoints().is_empty());
    assert_eq!(time_derivative_of(&tw, 0.0, &[0.0, 0.0], &[]), None);
    // A step at t = 0 is a constant: no breakpoint, no time derivative.
    let rt = RuntimeModel::from_text(
        "model rc0 { Se v = step(1.0, 0.0); 1 i; R r = 1.0; C c = 1.0;
         bond v -> i; bond i -> r; bond i -> c; }",
    )
    .unwrap();
    let s = rt.scene("nominal").unwrap();
    assert!(s.is_autonomous() && s.breakpoints().is_empty());
}

bgdsl::model!(file = "models/every_function.bg");

/// Every elementary and time function of `t` works in a source
/// (`tests/models/every_function.bg`): the generated derivative and
/// `∂f/∂t` agree with the twin, `∂f/∂t` with central differences, and the breakpoints are
/// the switching times of `abs`, `sign`, `min`, `max`, `step`, `ramp` and `pulse`.
#[test]
fn every_function_of_t_works_in_a_source() {
    let g = &every_function::nominal::Scene;
    let tw = twin("models/every_function.bg", "nominal");
    let want = [0.7, 1.1, 1.2, 1.5, 2.0, 2.5, 3.0, 3.5];
    assert_eq!(every_function::nominal::BREAKPOINTS, want);
    assert_eq!(tw.breakpoints(), want);
    let a = bgdsl_tests::compare_systems(g, &tw, &[2.0], &[], 5.0, 200, 21);
    assert!(a.worst() <= 1e-12, "{a:?}");
    let r = bgdsl_tests::compare_time_terms(g, &tw, &[2.0], &[], 5.0, 200, 22);
    assert!(r <= 1e-12, "∂f/∂t: {r}");
    let mut err = ColumnErr::new(1);
    for k in 0..500 {
        let t = 0.01 + k as f64 * 0.00998;
        if want.iter().any(|b| (t - b).abs() < 1e-3) {
            continue;
        }
        let fd = time_difference_of(g, t, &[0.4], &[], 1e-5);
        err.push(&time_derivative_of(g, t, &[0.4], &[]).unwrap(), &fd);
    }
    assert!(err.worst() <= 1e-6, "{}", err.worst());
}
