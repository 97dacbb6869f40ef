//! The resumable stepper's contract on a first-order lag `x' = u - x` (closed form below):
//! inputs that change between calls (an adaptive method that stepped past the last output
//! goes back to it), dense output, single steps landing on a breakpoint, and bad arguments
//! as error values.

use bgdsl::integrate::{Error, Integrator, Method, Options, Workspace};
use bgdsl::{StateKind, System};

/// `x' = u - x`, with a breakpoint list the caller chooses.
struct Lag {
    breakpoints: Vec<f64>,
}

impl System for Lag {
    fn n_states(&self) -> usize {
        1
    }
    fn n_inputs(&self) -> usize {
        1
    }
    fn n_outputs(&self) -> usize {
        0
    }
    fn state_name(&self, _i: usize) -> &str {
        "x"
    }
    fn state_kind(&self, _i: usize) -> StateKind {
        StateKind::Displacement
    }
    fn output_name(&self, _i: usize) -> &str {
        ""
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0[0] = 0.0;
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx[0] = u[0] - x[0];
    }
    fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
    fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 {
        0.0
    }
    fn jacobian_rows(&self) -> &[usize] {
        &[0]
    }
    fn jacobian_cols(&self) -> &[usize] {
        &[0]
    }
    fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], v: &mut [f64]) {
        v[0] = -1.0;
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn is_autonomous(&self) -> bool {
        true
    }
    fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }
}

fn storage(method: Method) -> (Vec<f64>, Vec<usize>) {
    (
        vec![0.0; method.workspace_len(1, 1, 1)],
        vec![0; method.index_workspace_len(1)],
    )
}

/// u = 1 on [0, 1), then 0: x = 1 - e^{-t}, then x(1) e^{-(t - 1)}.
fn exact(t: f64) -> f64 {
    if t < 1.0 {
        -(-t).exp_m1()
    } else {
        -(-1.0f64).exp_m1() * (-(t - 1.0)).exp()
    }
}

#[test]
fn changed_inputs_restart_at_the_last_output() {
    let sys = Lag {
        breakpoints: vec![],
    };
    for method in [Method::Rodas5, Method::Dopri5, Method::Radau5, Method::Rk4] {
        let (mut real, mut index) = storage(method);
        let opts = Options {
            rtol: 1e-9,
            atol: 1e-12,
            h: Some(1e-3),
            ..Options::default()
        };
        let ws = Workspace::new(&mut real, &mut index);
        let mut sim = Integrator::new(&sys, method, &opts, ws).unwrap();
        let mut x = [0.0];
        let mut worst: f64 = 0.0;
        for k in 1..=40 {
            let t = k as f64 * 0.05;
            // The input switches after the output at t = 1, without any breakpoint.
            sim.set_inputs(&[if t <= 1.0 { 1.0 } else { 0.0 }]).unwrap();
            sim.advance_to(t, &mut x).unwrap();
            worst = worst.max((x[0] - exact(t)).abs());
        }
        println!("{method}: worst error {worst:.3e}, {:?}", sim.stats());
        assert!(worst < 1e-8, "{method}: {worst:e}");
    }
}

#[test]
fn dense_output_and_single_steps() {
    let sys = Lag {
        breakpoints: vec![0.3],
    };
    let (mut real, mut index) = storage(Method::Rodas4);
    let opts = Options {
        rtol: 1e-10,
        atol: 1e-12,
        ..Options::default()
    };
    let ws = Workspace::new(&mut real, &mut index);
    let mut sim = Integrator::new(&sys, Method::Rodas4, &opts, ws).unwrap();
    sim.set_inputs(&[1.0]).unwrap();
    let mut x = [0.0];
    let mut t_old = 0.0;
    let mut landed = false;
    while t_old < 0.5 {
        let t = sim.step(&mut x).unwrap();
        assert!(t > t_old);
        landed |= t == 0.3;
        assert!((x[0] - exact(t)).abs() < 1e-9, "{t}: {}", x[0]);
        // Halfway through the step just taken, from the dense output.
        let mid = 0.5 * (t_old + t);
        let mut xm = [0.0];
        sim.interpolate(mid, &mut xm).unwrap();
        assert!((xm[0] - exact(mid)).abs() < 1e-8, "{mid}: {}", xm[0]);
        t_old = t;
    }
    assert!(landed, "a step ends on the breakpoint at 0.3");
    // Outside the last step, and backwards, are errors; so is a wrong-length input.
    let mut xm = [0.0];
    assert!(matches!(
        sim.interpolate(0.0, &mut xm),
        Err(Error::InvalidArgument { .. })
    ));
    assert!(matches!(
        sim.advance_to(0.1, &mut xm),
        Err(Error::InvalidArgument { .. })
    ));
    assert!(matches!(
        sim.set_inputs(&[1.0, 2.0]),
        Err(Error::InvalidArgument { .. })
    ));
}

#[test]
fn fixed_step_methods_have_no_dense_output_and_honour_h_max() {
    let sys = Lag {
        breakpoints: vec![],
    };
    let (mut real, mut index) = storage(Method::Rk4);
    let opts = Options {
        h: Some(0.1),
        h_max: Some(0.01),
        ..Options::default()
    };
    let ws = Workspace::new(&mut real, &mut index);
    let mut sim = Integrator::new(&sys, Method::Rk4, &opts, ws).unwrap();
    sim.set_inputs(&[1.0]).unwrap();
    let mut x = [0.0];
    sim.advance_to(1.0, &mut x).unwrap();
    assert_eq!(sim.stats().accepted, 100, "h_max caps the step at 0.01");
    assert!((x[0] - exact(1.0 - 1e-12)).abs() < 1e-9);
    assert!(matches!(
        sim.interpolate(0.5, &mut x),
        Err(Error::NotApplicable { .. })
    ));
}

#[test]
fn short_storage_is_an_error() {
    let sys = Lag {
        breakpoints: vec![],
    };
    let mut real = vec![0.0; Method::Rodas4.workspace_len(1, 1, 1) - 1];
    let mut index = vec![0; Method::Rodas4.index_workspace_len(1)];
    let r = Integrator::new(
        &sys,
        Method::Rodas4,
        &Options::default(),
        Workspace::new(&mut real, &mut index),
    );
    assert!(matches!(r, Err(Error::WorkspaceTooSmall { .. })));
}
