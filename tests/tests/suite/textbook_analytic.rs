//! Simulated responses of the linear textbook scenes against their exact solutions.
//!
//! The generated simulators are integrated with the classical RK4 of `bgdsl_tests::rk4`
//! (written in the tests, not the library's integrator) at a small fixed step; the reference is
//! the exact solution of the HAND-DERIVED `dx = A x + g(t)` of `bgdsl_tests::textbook`: for a
//! piecewise-constant forcing `x(t) = x* + exp(A t) (x0 - x*)` per piece, for a sine forcing
//! the periodic particular solution plus the homogeneous part. `exp(A t)` is in closed form
//! for the 2-state models and by balanced scaling and squaring for the 3- and 4-state ones
//! (`bgdsl_tests::linalg`). Errors are per state, relative to the state's largest value over
//! the samples (CONVENTIONS §6); RK4's global error at these steps is about 1e-10 or below.

use bgdsl::System;
use bgdsl_tests::linalg::{constant_forcing_response, expm, expm2, sine_forcing_response};
use bgdsl_tests::{ColumnErr, textbook};
use nalgebra::{DMatrix, DVector};

bgdsl_tests::textbook_models!();

const TOL: f64 = 1e-8;

/// A scene seen on the time window `[lo, hi]` with its forcing's left limit at `hi`, so that
/// RK4 on one piece of a piecewise-constant forcing sees that piece only (a switch at `hi`
/// belongs to the next piece: `step` is 1 at its switching time).
struct Window<'a> {
    sys: &'a dyn System,
    lo: f64,
    hi: f64,
}

impl System for Window<'_> {
    fn n_states(&self) -> usize {
        self.sys.n_states()
    }
    fn n_inputs(&self) -> usize {
        self.sys.n_inputs()
    }
    fn n_outputs(&self) -> usize {
        self.sys.n_outputs()
    }
    fn state_name(&self, i: usize) -> &str {
        self.sys.state_name(i)
    }
    fn state_kind(&self, i: usize) -> bgdsl::StateKind {
        self.sys.state_kind(i)
    }
    fn output_name(&self, i: usize) -> &str {
        self.sys.output_name(i)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.sys.initial_state(x0)
    }
    fn derivative(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.sys
            .derivative(t.clamp(self.lo, self.hi.next_down()), x, u, dx)
    }
    fn outputs(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.sys.outputs(t, x, u, y)
    }
    fn energy(&self, t: f64, x: &[f64], u: &[f64]) -> f64 {
        self.sys.energy(t, x, u)
    }
    fn jacobian_rows(&self) -> &[usize] {
        self.sys.jacobian_rows()
    }
    fn jacobian_cols(&self) -> &[usize] {
        self.sys.jacobian_cols()
    }
    fn jacobian(&self, t: f64, x: &[f64], u: &[f64], values: &mut [f64]) {
        self.sys.jacobian(t, x, u, values)
    }
    fn n_constraints(&self) -> usize {
        self.sys.n_constraints()
    }
    fn constraint_name(&self, k: usize) -> &str {
        self.sys.constraint_name(k)
    }
    fn violated_constraint(&self, t: f64, x: &[f64], u: &[f64]) -> Option<usize> {
        self.sys.violated_constraint(t, x, u)
    }
}

/// One simulated response: the scene, a constant input, the initial state written by hand
/// from the model file's `init` lines, the step, the end time and the forcing's switching
/// times.
struct Run {
    model: &'static str,
    scene: &'static str,
    u: &'static [f64],
    x0: &'static [f64],
    h: f64,
    t_end: f64,
    switches: &'static [f64],
}

fn generated(model: &str, scene: &str) -> Box<dyn System> {
    generated_scenes()
        .into_iter()
        .find(|(m, s, _)| *m == model && *s == scene)
        .map(|(_, _, sys)| sys)
        .unwrap_or_else(|| panic!("no generated scene {model}/{scene}"))
}

/// Simulates `run` piece by piece and returns the worst per-state relative error against
/// `exact(t, x_piece_start, t_piece_start, g)`, where `g` is the hand-derived forcing on the
/// piece.
fn simulate_and_compare(
    run: &Run,
    exact: impl Fn(&DMatrix<f64>, &DVector<f64>, &DVector<f64>, f64, f64) -> DVector<f64>,
) -> f64 {
    let case = textbook::case(run.model, run.scene);
    let lin = case.linear.as_ref().expect("a linear case");
    let sys = generated(run.model, run.scene);
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    assert_eq!(x, run.x0, "{}/{}: initial state", run.model, run.scene);
    let u = DVector::from_column_slice(run.u);
    let mut err = ColumnErr::new(n);
    let mut bounds = vec![0.0];
    bounds.extend_from_slice(run.switches);
    bounds.push(run.t_end);
    let mut x_ref0 = DVector::from_column_slice(run.x0);
    for w in bounds.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        // The hand-derived forcing on this piece: B u + c(t) at the piece's middle.
        let c = case.rhs(0.5 * (lo + hi), &vec![0.0; n], &vec![0.0; run.u.len()]);
        let g = &lin.b * &u + DVector::from_column_slice(&c);
        let steps = ((hi - lo) / run.h).round() as usize;
        let stride = (steps / 50).max(1);
        let window = Window {
            sys: sys.as_ref(),
            lo,
            hi,
        };
        let mut k = 0;
        bgdsl_tests::rk4(
            &window,
            &mut x,
            run.u,
            lo,
            (hi - lo) / steps as f64,
            steps,
            |t, xs| {
                k += 1;
                if k % stride == 0 {
                    let want = exact(&lin.a, &g, &x_ref0, lo, t);
                    err.push(xs, want.as_slice());
                }
            },
        );
        x_ref0 = exact(&lin.a, &g, &x_ref0, lo, hi);
    }
    err.worst()
}

fn constant_pieces(
    a: &DMatrix<f64>,
    g: &DVector<f64>,
    x0: &DVector<f64>,
    t0: f64,
    t: f64,
) -> DVector<f64> {
    constant_forcing_response(a, g, x0, t - t0)
}

const RUNS: &[Run] = &[
    Run {
        model: "mass_spring_damper",
        scene: "nominal",
        u: &[],
        x0: &[0.0, 0.05],
        h: 1e-3,
        t_end: 10.0,
        switches: &[],
    },
    Run {
        model: "mass_spring_damper",
        scene: "undamped",
        u: &[],
        x0: &[0.0, 0.05],
        h: 1e-3,
        t_end: 10.0,
        switches: &[],
    },
    Run {
        model: "mass_spring_damper",
        scene: "driven",
        u: &[-0.7],
        x0: &[0.0, 0.05],
        h: 1e-3,
        t_end: 10.0,
        switches: &[],
    },
    Run {
        model: "mass_spring_damper",
        scene: "heavy",
        u: &[],
        x0: &[0.5, 0.05],
        h: 1e-3,
        t_end: 10.0,
        switches: &[],
    },
    Run {
        model: "series_rlc",
        scene: "nominal",
        u: &[],
        x0: &[0.0, 0.0],
        h: 1e-5,
        t_end: 0.2,
        switches: &[],
    },
    Run {
        model: "series_rlc",
        scene: "lossless",
        u: &[],
        x0: &[0.0, 1.0e-3],
        h: 1e-5,
        t_end: 0.2,
        switches: &[],
    },
    Run {
        model: "series_rlc",
        scene: "driven",
        u: &[3.0],
        x0: &[0.0, 0.0],
        h: 1e-5,
        t_end: 0.2,
        switches: &[],
    },
    Run {
        model: "dc_motor",
        scene: "nominal",
        u: &[],
        x0: &[0.0, 0.0],
        h: 1e-4,
        t_end: 0.5,
        switches: &[],
    },
    Run {
        model: "dc_motor",
        scene: "no_load",
        u: &[],
        x0: &[0.0, 0.0],
        h: 1e-4,
        t_end: 0.5,
        switches: &[],
    },
    Run {
        model: "dc_motor",
        scene: "coast",
        u: &[],
        x0: &[0.0, 0.02],
        h: 1e-4,
        t_end: 0.5,
        switches: &[],
    },
    Run {
        model: "dc_motor",
        scene: "switched",
        u: &[],
        x0: &[0.0, 0.0],
        h: 1e-4,
        t_end: 0.5,
        switches: &[0.1],
    },
    Run {
        model: "dc_motor",
        scene: "driven",
        u: &[6.0, -0.01],
        x0: &[0.0, 0.0],
        h: 1e-4,
        t_end: 0.5,
        switches: &[],
    },
    Run {
        model: "quarter_car",
        scene: "nominal",
        u: &[],
        x0: &[250.0, 0.0, 250.0 * 9.81 / 16000.0, 285.0 * 9.81 / 160000.0],
        h: 1e-4,
        t_end: 2.0,
        switches: &[],
    },
    Run {
        model: "quarter_car",
        scene: "bump",
        u: &[],
        x0: &[0.0, 0.0, 250.0 * 9.81 / 16000.0, 285.0 * 9.81 / 160000.0],
        h: 1e-4,
        t_end: 2.0,
        switches: &[0.1, 0.2],
    },
    Run {
        model: "quarter_car",
        scene: "passive_free",
        u: &[],
        x0: &[0.0, 0.0, 0.01, 0.0],
        h: 1e-4,
        t_end: 2.0,
        switches: &[],
    },
    Run {
        model: "quarter_car",
        scene: "driven",
        u: &[0.1],
        x0: &[0.0, 0.0, 250.0 * 9.81 / 16000.0, 285.0 * 9.81 / 160000.0],
        h: 1e-4,
        t_end: 2.0,
        switches: &[],
    },
    Run {
        model: "hydraulic_piston",
        scene: "nominal",
        u: &[],
        x0: &[0.0, 0.0, 0.0],
        h: 1e-5,
        t_end: 0.1,
        switches: &[],
    },
    Run {
        model: "hydraulic_piston",
        scene: "frictionless",
        u: &[],
        x0: &[0.0, 0.0, 0.0],
        h: 1e-5,
        t_end: 0.1,
        switches: &[],
    },
    Run {
        model: "hydraulic_piston",
        scene: "large_piston",
        u: &[],
        x0: &[0.0, 0.0, 0.0],
        h: 1e-5,
        t_end: 0.1,
        switches: &[],
    },
    Run {
        model: "hydraulic_piston",
        scene: "driven",
        u: &[2.5e6],
        x0: &[0.0, 0.0, 0.0],
        h: 1e-5,
        t_end: 0.1,
        switches: &[],
    },
    Run {
        model: "parallel_capacitors",
        scene: "nominal",
        u: &[],
        x0: &[0.0],
        h: 1e-3,
        t_end: 2.0,
        switches: &[],
    },
    Run {
        model: "parallel_capacitors",
        scene: "discharge",
        u: &[],
        x0: &[1.0e-3],
        h: 1e-3,
        t_end: 2.0,
        switches: &[],
    },
    Run {
        model: "parallel_capacitors",
        scene: "unequal",
        u: &[],
        x0: &[0.0],
        h: 1e-3,
        t_end: 2.0,
        switches: &[],
    },
    Run {
        model: "parallel_capacitors",
        scene: "driven",
        u: &[-4.0],
        x0: &[0.0],
        h: 1e-3,
        t_end: 2.0,
        switches: &[],
    },
];

#[test]
fn linear_responses_match_exact_solutions() {
    let mut worst: f64 = 0.0;
    for run in RUNS {
        let e = simulate_and_compare(run, constant_pieces);
        eprintln!("{}/{}: {e:.2e}", run.model, run.scene);
        assert!(
            e <= TOL,
            "{}/{}: response off by {e:e}",
            run.model,
            run.scene
        );
        worst = worst.max(e);
    }
    eprintln!("worst: {worst:.2e}");
}

/// Every linear scene has a run above, except the sine-driven one (its own test).
#[test]
fn every_linear_scene_has_an_exact_response_check() {
    for (model, scene, _) in generated_scenes() {
        if textbook::case(model, scene).linear.is_none() || (model, scene) == ("series_rlc", "sine")
        {
            continue;
        }
        assert!(
            RUNS.iter().any(|r| r.model == model && r.scene == scene),
            "{model}/{scene} has no exact-response run"
        );
    }
}

#[test]
fn sine_driven_rlc_matches_particular_plus_homogeneous_solution() {
    let run = Run {
        model: "series_rlc",
        scene: "sine",
        u: &[],
        x0: &[0.0, 0.0],
        h: 1e-5,
        t_end: 0.3,
        switches: &[],
    };
    // V(t) = V0 sin(80 t) with V0 = 5 V enters the flux equation only.
    let e = simulate_and_compare(&run, |a, _g, x0, t0, t| {
        assert_eq!(t0, 0.0);
        let g = DVector::from_column_slice(&[5.0, 0.0]);
        sine_forcing_response(a, &g, 80.0, x0, t)
    });
    eprintln!("series_rlc/sine: {e:.2e}");
    assert!(e <= TOL, "series_rlc/sine: response off by {e:e}");
}

/// The exact solutions above rest on `expm`; check it against the closed form on the 2-state
/// matrices and by the semigroup property `exp(A s) exp(A t) = exp(A (s + t))` with
/// `d/dt exp(A t) = A exp(A t)` (central differences) on the larger ones.
#[test]
fn matrix_exponential_is_exact() {
    for case in textbook::all() {
        let Some(lin) = case.linear.as_ref() else {
            continue;
        };
        let a = &lin.a;
        let n = a.nrows();
        for &t in &[1e-3, 0.05, 0.37] {
            let e = expm(&(a * t));
            if n == 2 {
                let c = expm2(a, t);
                let err = (&e - &c).amax() / c.amax();
                assert!(err <= 1e-12, "{}: expm vs closed form {err:e}", case.model);
            }
            let two = expm(&(a * (2.0 * t)));
            let err = (&e * &e - &two).amax() / two.amax();
            assert!(err <= 1e-12, "{}: semigroup {err:e}", case.model);
            // Fourth-order central differences at 1/1000 of the fastest time scale: truncation
            // about 1e-13, rounding about 1e-12 times the spread of the entries of A (up to 1e8 for
            // the hydraulic piston, whose result is then good to about 3e-9).
            let rate = a
                .complex_eigenvalues()
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
            let h = 1e-3 / rate;
            let at = |s: f64| expm(&(a * (t + s * h)));
            let fd = (at(-2.0) - at(-1.0) * 8.0 + at(1.0) * 8.0 - at(2.0)) / (12.0 * h);
            let err = (&fd - a * &e).amax() / (a * &e).amax();
            assert!(err <= 1e-7, "{}: derivative {err:e}", case.model);
        }
    }
}
