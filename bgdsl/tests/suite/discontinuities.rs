//! Inputs that jump or kink in time: every method against closed-form solutions.
//!
//! Hand-written systems, each with its breakpoints ([`System::breakpoints`]) and its exact
//! `∂f/∂t` ([`System::time_derivative`]), as the compiler emits them for `step`, `pulse`,
//! `ramp` and `sin`:
//!
//! * an RC circuit `q' = u(t) - q` (R = C = 1) under a step on the output grid (t0 = 0.5)
//!   and off it (t0 = 0.537), `pulse(1, 0.5, 0.8)`, a ramp from 0.5, and a late pulse
//!   (50..51 in a horizon of 100 sampled every 1 s, which a method that does not know the
//!   breakpoints steps over);
//! * a 2-DOF mass-spring-damper under `step` + `sin` on the first mass and a `pulse` on the
//!   second, against the exact solution of the linear system, piece by piece (matrix
//!   exponential by a Taylor series with scaling and squaring, written here, independent of
//!   the library's Padé approximant).
//!
//! Errors are the CONVENTIONS §6 metric: per state, max |error| over the samples over max |reference|;
//! the worst state.

use crate::common;

use bgdsl::integrate::{Grid, Method, Options};
use bgdsl::{StateKind, System};
use common::{relative_error, run, slope};

/// A piecewise time function of amplitude 1.
#[derive(Clone, Copy, Debug)]
enum Input {
    /// `1` from `t0` on.
    Step(f64),
    /// `1` on `[a, b)`.
    Pulse(f64, f64),
    /// `t - t0` from `t0` on.
    Ramp(f64),
}

impl Input {
    fn value(self, t: f64) -> f64 {
        match self {
            Input::Step(t0) => f64::from(t >= t0),
            Input::Pulse(a, b) => f64::from(t >= a && t < b),
            Input::Ramp(t0) => (t - t0).max(0.0),
        }
    }

    /// The right-hand derivative.
    fn rate(self, t: f64) -> f64 {
        match self {
            Input::Ramp(t0) => f64::from(t >= t0),
            _ => 0.0,
        }
    }

    fn breakpoints(&self) -> Vec<f64> {
        match *self {
            Input::Step(t0) | Input::Ramp(t0) => vec![t0],
            Input::Pulse(a, b) => vec![a, b],
        }
    }

    /// The RC circuit's charge from `q(0) = 0`.
    fn rc_charge(self, t: f64) -> f64 {
        match self {
            Input::Step(t0) if t >= t0 => -(-(t - t0)).exp_m1(),
            Input::Pulse(a, b) if t >= b => -(-(b - a)).exp_m1() * (-(t - b)).exp(),
            Input::Pulse(a, _) if t >= a => -(-(t - a)).exp_m1(),
            Input::Ramp(t0) if t >= t0 => (t - t0) + (-(t - t0)).exp_m1(),
            _ => 0.0,
        }
    }
}

/// `q' = u(t) - q`.
struct Rc {
    input: Input,
    breakpoints: Vec<f64>,
    /// Whether `time_derivative` is provided (else Rosenbrock methods difference `f`).
    exact_dfdt: bool,
}

impl Rc {
    fn new(input: Input) -> Self {
        Rc {
            input,
            breakpoints: input.breakpoints(),
            exact_dfdt: true,
        }
    }
}

impl System for Rc {
    fn n_states(&self) -> usize {
        1
    }
    fn n_inputs(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        0
    }
    fn state_name(&self, _i: usize) -> &str {
        "cap.q"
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
    fn derivative(&self, t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        dx[0] = self.input.value(t) - x[0];
    }
    fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
    fn energy(&self, _t: f64, x: &[f64], _u: &[f64]) -> f64 {
        0.5 * x[0] * x[0]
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
    fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }
    fn time_derivative(&self, t: f64, _x: &[f64], _u: &[f64], dfdt: &mut [f64]) -> bool {
        dfdt[0] = self.input.rate(t);
        self.exact_dfdt
    }
}

/// The bound every adaptive method is held to, in units of rtol: 10, the issue's. `trbdf2`
/// and `esdirk34` meet it through their tolerance map ([`Method::tolerance_scale`]): without
/// it `trbdf2`'s global error went like `rtol^(2/3)` (45 rtol on the RC steps and 1332 rtol on
/// the oscillator at rtol 1e-9) and `esdirk34`'s phase error on the oscillator was 15 to 19
/// rtol.
const BOUND: f64 = 10.0;

/// The step limit of these runs: `trbdf2` at rtol 1e-9 takes about 250 000 steps on the
/// oscillator, as a second-order method must to be that accurate.
const MAX_STEPS: usize = 2_000_000;

const ADAPTIVE: [Method; 6] = [
    Method::Dopri5,
    Method::Rodas4,
    Method::Rodas5,
    Method::Radau5,
    Method::Esdirk34,
    Method::Trbdf2,
];

/// The RC scenes: name, input, grid.
fn rc_scenes() -> Vec<(&'static str, Input, Grid)> {
    let short = Grid::up_to(0.0, 3.0, 0.01);
    vec![
        ("step on the grid", Input::Step(0.5), short),
        ("step off the grid", Input::Step(0.537), short),
        ("pulse(1, 0.5, 0.8)", Input::Pulse(0.5, 0.8), short),
        ("ramp from 0.5", Input::Ramp(0.5), short),
        (
            "late pulse 50..51",
            Input::Pulse(50.0, 51.0),
            Grid::up_to(0.0, 100.0, 1.0),
        ),
    ]
}

fn tolerances(rtol: f64) -> Options<'static> {
    Options {
        rtol,
        atol: 1e-2 * rtol,
        max_steps: MAX_STEPS,
        ..Options::default()
    }
}

#[test]
fn adaptive_methods_meet_the_tolerance_across_steps_pulses_and_ramps() {
    let mut worst: f64 = 0.0;
    for (name, input, grid) in rc_scenes() {
        let sys = Rc::new(input);
        for rtol in [1e-6, 1e-9] {
            for method in ADAPTIVE {
                let (samples, stats) = run(&sys, method, grid, &tolerances(rtol)).unwrap();
                let err = relative_error(&samples, |t| vec![input.rc_charge(t)]);
                println!(
                    "RC {name:>20}, {method:>8}, rtol {rtol:.0e}: error {err:.3e} = {:.2} rtol \
                     ({} steps, {} rejected)",
                    err / rtol,
                    stats.accepted,
                    stats.rejected
                );
                assert!(
                    err <= BOUND * rtol,
                    "{method} on the RC {name} at rtol {rtol:e}: {err:e}"
                );
                worst = worst.max(err / rtol);
            }
        }
    }
    println!("worst RC error: {worst:.2} rtol");
}

#[test]
fn the_late_pulse_is_not_stepped_over() {
    let input = Input::Pulse(50.0, 51.0);
    let grid = Grid::up_to(0.0, 100.0, 1.0);
    for method in ADAPTIVE {
        let (samples, _) = run(&Rc::new(input), method, grid, &tolerances(1e-6)).unwrap();
        let peak = samples.iter().map(|s| s.1[0]).fold(0.0, f64::max);
        let exact = -(-1.0f64).exp_m1();
        assert!(
            (peak - exact).abs() < 1e-5,
            "{method}: peak {peak} vs {exact}"
        );
    }
}

/// rodas5 at rtol 1e-9 on the RC step: the 5.7e-5 came from steps straddling the
/// jump, whose embedded estimate does not see it (rodas5's last three stages all sit at the
/// step's end, on the far side of the jump, as does the estimate that compares them); its
/// time-derivative coefficients `gamma_i` are those of the tableau (checked in
/// `rosenbrock.rs`'s unit tests). Ending a step on the breakpoint removes the error, with the
/// exact `∂f/∂t` and with the difference that stays before the breakpoint.
#[test]
fn rodas5_on_the_rc_step_at_rtol_1e_9() {
    let grid = Grid::up_to(0.0, 3.0, 0.01);
    let input = Input::Step(0.5);
    for exact_dfdt in [true, false] {
        let sys = Rc {
            exact_dfdt,
            ..Rc::new(input)
        };
        let (samples, _) = run(&sys, Method::Rodas5, grid, &tolerances(1e-9)).unwrap();
        let err = relative_error(&samples, |t| vec![input.rc_charge(t)]);
        let at = samples.iter().find(|s| s.0 == 51.0 * 0.01).unwrap();
        println!(
            "rodas5, RC step, rtol 1e-9, exact df/dt {exact_dfdt}: error {err:.3e}; q(0.51) = \
             {:.10} (exact {:.10})",
            at.1[0],
            input.rc_charge(at.0)
        );
        assert!(err <= 1e-8, "{err:e}");
    }
    // Without the breakpoint, the same run is off by orders of magnitude more than its
    // tolerance: what the breakpoints are for.
    let blind = Rc {
        breakpoints: vec![],
        ..Rc::new(input)
    };
    let (samples, _) = run(&blind, Method::Rodas5, grid, &tolerances(1e-9)).unwrap();
    let err = relative_error(&samples, |t| vec![input.rc_charge(t)]);
    println!("rodas5, RC step, rtol 1e-9, breakpoint withheld: error {err:.3e}");
    // The caller can give the breakpoint at run time instead (an input-driven scene).
    let given = Options {
        breakpoints: &[0.5],
        ..tolerances(1e-9)
    };
    let (samples, _) = run(&blind, Method::Rodas5, grid, &given).unwrap();
    let err = relative_error(&samples, |t| vec![input.rc_charge(t)]);
    println!("rodas5, RC step, rtol 1e-9, breakpoint from Options: error {err:.3e}");
    assert!(err <= 1e-8, "{err:e}");
}

/// Fixed steps `0.1 / m`, so that the output grid (0.1) is hit; the step at 0.537 splits the
/// interval [0.5, 0.6] into two segments.
fn fixed_orders<S: System>(
    sys: &S,
    method: Method,
    ms: &[usize],
    reference: impl Fn(f64) -> Vec<f64>,
) -> (f64, Vec<f64>) {
    let grid = Grid::up_to(0.0, 3.0, 0.1);
    let mut hs = Vec::new();
    let mut errs = Vec::new();
    for &m in ms {
        let h = 0.1 / m as f64;
        let opts = Options {
            h: Some(h),
            ..Options::default()
        };
        let (samples, _) = run(sys, method, grid, &opts).unwrap();
        hs.push(h);
        errs.push(relative_error(&samples, &reference));
    }
    (slope(&hs, &errs), errs)
}

#[test]
fn fixed_step_methods_keep_their_order_at_a_step() {
    for t0 in [0.5, 0.537] {
        let input = Input::Step(t0);
        let sys = Rc::new(input);
        for (method, order, ms) in [
            (Method::Rk4, 4.0, &[1usize, 2, 4, 8][..]),
            (Method::Trapezoid, 2.0, &[1, 2, 4, 8, 16][..]),
            (Method::Midpoint, 2.0, &[1, 2, 4, 8, 16][..]),
        ] {
            let (p, errs) = fixed_orders(&sys, method, ms, |t| vec![input.rc_charge(t)]);
            let errs = Errs(errs);
            println!("RC step at {t0}, {method}: errors {errs}, slope {p:.3}");
            assert!((p - order).abs() <= 0.2, "{method} at {t0}: slope {p}");
        }
        // verlet needs an undamped mechanical scene: q' = p, p' = u(t) - q.
        let osc = Oscillator::new(input);
        for (method, order, ms) in [
            (Method::Verlet, 2.0, &[1usize, 2, 4, 8, 16][..]),
            (Method::Rk4, 4.0, &[1, 2, 4, 8][..]),
        ] {
            let (p, errs) = fixed_orders(&osc, method, ms, |t| osc.exact(t));
            let errs = Errs(errs);
            println!("oscillator step at {t0}, {method}: errors {errs}, slope {p:.3}");
            assert!((p - order).abs() <= 0.2, "{method} at {t0}: slope {p}");
        }
    }
}

/// Errors printed as `1.234e-5, ...`.
struct Errs(Vec<f64>);

impl std::fmt::Display for Errs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            write!(f, "{}{e:.3e}", if i > 0 { ", " } else { "" })?;
        }
        Ok(())
    }
}

/// An undamped unit oscillator `q' = p`, `p' = s(t) - q` under a step `s` at `t0`.
struct Oscillator {
    t0: f64,
    breakpoints: Vec<f64>,
}

impl Oscillator {
    fn new(input: Input) -> Self {
        let Input::Step(t0) = input else {
            unreachable!("a step")
        };
        Oscillator {
            t0,
            breakpoints: vec![t0],
        }
    }

    /// From rest: `q = 1 - cos(t - t0)` after the step.
    fn exact(&self, t: f64) -> Vec<f64> {
        if t < self.t0 {
            return vec![0.0, 0.0];
        }
        let s = t - self.t0;
        vec![2.0 * (0.5 * s).sin().powi(2), s.sin()]
    }
}

impl System for Oscillator {
    fn n_states(&self) -> usize {
        2
    }
    fn n_inputs(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        0
    }
    fn state_name(&self, i: usize) -> &str {
        ["q", "p"][i]
    }
    fn state_kind(&self, i: usize) -> StateKind {
        [StateKind::Displacement, StateKind::Momentum][i]
    }
    fn output_name(&self, _i: usize) -> &str {
        ""
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.fill(0.0);
    }
    fn derivative(&self, t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = f64::from(t >= self.t0) - x[0];
    }
    fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
    fn energy(&self, _t: f64, x: &[f64], _u: &[f64]) -> f64 {
        0.5 * (x[0] * x[0] + x[1] * x[1])
    }
    fn jacobian_rows(&self) -> &[usize] {
        &[0, 1]
    }
    fn jacobian_cols(&self) -> &[usize] {
        &[1, 0]
    }
    fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[1.0, -1.0]);
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }
    fn time_derivative(&self, _t: f64, _x: &[f64], _u: &[f64], dfdt: &mut [f64]) -> bool {
        dfdt.fill(0.0);
        true
    }
}

// ---------------------------------------------------------------------------------------
// The 2-DOF mass-spring-damper: states (q1, q2, p1, p2), q' = M^-1 p,
// p' = F(t) - K q - C M^-1 p, with F1 = step(1, 0.3) + 0.5 sin(5 t), F2 = pulse(2, 1.0, 1.7).

const M1: f64 = 1.0;
const M2: f64 = 2.0;
const K1: f64 = 40.0;
const K2: f64 = 20.0;
const C1: f64 = 0.5;
const C2: f64 = 0.3;
const W: f64 = 5.0;
const STEP_AT: f64 = 0.3;
const PULSE: (f64, f64) = (1.0, 1.7);

/// `A` of `x' = A x + b(t)`, row-major.
fn msd_a() -> [[f64; 4]; 4] {
    [
        [0.0, 0.0, 1.0 / M1, 0.0],
        [0.0, 0.0, 0.0, 1.0 / M2],
        [-(K1 + K2), K2, -C1 / M1, 0.0],
        [K2, -K2, 0.0, -C2 / M2],
    ]
}

/// The piecewise-constant part of the forcing on `[t, next breakpoint)`.
fn msd_constant(t: f64) -> [f64; 4] {
    let f1 = f64::from(t >= STEP_AT);
    let f2 = 2.0 * f64::from(t >= PULSE.0 && t < PULSE.1);
    [0.0, 0.0, f1, f2]
}

/// The sine part's direction: `b_w sin(W t)` with `b_w = (0, 0, 0.5, 0)`.
const MSD_BW: [f64; 4] = [0.0, 0.0, 0.5, 0.0];

struct Msd {
    breakpoints: Vec<f64>,
}

impl System for Msd {
    fn n_states(&self) -> usize {
        4
    }
    fn n_inputs(&self) -> usize {
        0
    }
    fn n_outputs(&self) -> usize {
        0
    }
    fn state_name(&self, i: usize) -> &str {
        ["m1.q", "m2.q", "m1.p", "m2.p"][i]
    }
    fn state_kind(&self, i: usize) -> StateKind {
        if i < 2 {
            StateKind::Displacement
        } else {
            StateKind::Momentum
        }
    }
    fn output_name(&self, _i: usize) -> &str {
        ""
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.fill(0.0);
    }
    fn derivative(&self, t: f64, x: &[f64], _u: &[f64], dx: &mut [f64]) {
        let (q1, q2, p1, p2) = (x[0], x[1], x[2], x[3]);
        let b = msd_constant(t);
        dx[0] = p1 / M1;
        dx[1] = p2 / M2;
        dx[2] = b[2] + 0.5 * (W * t).sin() - (K1 + K2) * q1 + K2 * q2 - C1 / M1 * p1;
        dx[3] = b[3] + K2 * q1 - K2 * q2 - C2 / M2 * p2;
    }
    fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
    fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 {
        0.0
    }
    fn jacobian_rows(&self) -> &[usize] {
        &[0, 1, 2, 2, 2, 3, 3, 3]
    }
    fn jacobian_cols(&self) -> &[usize] {
        &[2, 3, 0, 1, 2, 0, 1, 3]
    }
    fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[
            1.0 / M1,
            1.0 / M2,
            -(K1 + K2),
            K2,
            -C1 / M1,
            K2,
            -K2,
            -C2 / M2,
        ]);
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }
    fn time_derivative(&self, t: f64, _x: &[f64], _u: &[f64], dfdt: &mut [f64]) -> bool {
        dfdt.fill(0.0);
        dfdt[2] = 0.5 * W * (W * t).cos();
        true
    }
}

type Mat = [[f64; 4]; 4];

fn matmul(a: &Mat, b: &Mat) -> Mat {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn matvec(a: &Mat, x: &[f64; 4]) -> [f64; 4] {
    core::array::from_fn(|i| (0..4).map(|k| a[i][k] * x[k]).sum())
}

/// `e^{A t}` by a 30-term Taylor series of `e^{A t / 2^s}` squared `s` times.
fn expm(a: &Mat, t: f64) -> Mat {
    let norm = a
        .iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
        * t.abs();
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scale = t / 2f64.powi(s);
    let x: Mat = core::array::from_fn(|i| core::array::from_fn(|j| a[i][j] * scale));
    let mut e: Mat = core::array::from_fn(|i| core::array::from_fn(|j| f64::from(i == j)));
    let mut term = e;
    for k in 1..30 {
        term = matmul(&term, &x);
        for row in &mut term {
            for v in row.iter_mut() {
                *v /= k as f64;
            }
        }
        for i in 0..4 {
            for j in 0..4 {
                e[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        e = matmul(&e, &e);
    }
    e
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting.
fn solve(mut a: Mat, mut b: [f64; 4]) -> [f64; 4] {
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..4 {
            let f = a[r][c] / a[c][c];
            for k in c..4 {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

/// The exact solution from rest at time `t`: piece by piece between the breakpoints, each
/// piece `x(tb) = e^{A d} (x(ta) - xp(ta)) + xp(tb) + A^{-1} (e^{A d} - I) b_c`, where
/// `xp = s sin(W t) + c cos(W t)` is the particular solution of the sine
/// (`(A^2 + W^2 I) c = -W b_w`, `s = A c / W`) and `b_c` the constant forcing of the piece.
fn msd_exact(t: f64) -> Vec<f64> {
    let a = msd_a();
    let a2 = matmul(&a, &a);
    let mut m = a2;
    for (i, row) in m.iter_mut().enumerate() {
        row[i] += W * W;
    }
    let c = solve(m, MSD_BW.map(|v| -W * v));
    let s = matvec(&a, &c).map(|v| v / W);
    let xp = |t: f64| -> [f64; 4] {
        core::array::from_fn(|i| s[i] * (W * t).sin() + c[i] * (W * t).cos())
    };
    let mut x = [0.0; 4];
    let mut ta = 0.0;
    let mut cuts = vec![STEP_AT, PULSE.0, PULSE.1];
    cuts.retain(|&b| b < t);
    cuts.push(t);
    for tb in cuts {
        let d = tb - ta;
        let e = expm(&a, d);
        let p0 = xp(ta);
        let y: [f64; 4] = core::array::from_fn(|i| x[i] - p0[i]);
        let hom = matvec(&e, &y);
        let bc = msd_constant(ta);
        let eb = matvec(&e, &bc);
        let forced = solve(a, core::array::from_fn(|i| eb[i] - bc[i]));
        let p1 = xp(tb);
        x = core::array::from_fn(|i| hom[i] + p1[i] + forced[i]);
        ta = tb;
    }
    x.to_vec()
}

#[test]
fn the_two_mass_reference_satisfies_its_equation() {
    // The reference's own check: its difference quotient matches f at points inside pieces.
    let sys = Msd {
        breakpoints: vec![STEP_AT, PULSE.0, PULSE.1],
    };
    for t in [0.1, 0.6, 1.3, 2.2] {
        let d = 1e-5;
        let (x0, x1) = (msd_exact(t - d), msd_exact(t + d));
        let rate: Vec<f64> = x0
            .iter()
            .zip(&x1)
            .map(|(a, b)| (b - a) / (2.0 * d))
            .collect();
        let mut f = [0.0; 4];
        sys.derivative(t, &msd_exact(t), &[], &mut f);
        for (r, f) in rate.iter().zip(&f) {
            assert!(
                (r - f).abs() < 1e-6 * (1.0 + f.abs()),
                "t {t}: {rate:?} vs {f:?}"
            );
        }
    }
}

#[test]
fn two_masses_under_step_pulse_and_sine() {
    let sys = Msd {
        breakpoints: vec![STEP_AT, PULSE.0, PULSE.1],
    };
    let grid = Grid::up_to(0.0, 3.0, 0.01);
    for rtol in [1e-6, 1e-9] {
        // The states' scales differ (q ~ 0.05, p ~ 0.3): a per-state atol at rtol of each.
        let atol = [
            1e-2 * rtol * 0.05,
            1e-2 * rtol * 0.05,
            1e-2 * rtol * 0.3,
            1e-2 * rtol * 0.3,
        ];
        let opts = Options {
            rtol,
            atol_per_state: Some(&atol),
            max_steps: MAX_STEPS,
            ..Options::default()
        };
        for method in ADAPTIVE {
            let (samples, stats) = run(&sys, method, grid, &opts).unwrap();
            let err = relative_error(&samples, msd_exact);
            println!(
                "2-DOF, {method:>8}, rtol {rtol:.0e}: error {err:.3e} = {:.2} rtol ({} steps)",
                err / rtol,
                stats.accepted
            );
            assert!(err <= BOUND * rtol, "{method} at rtol {rtol:e}: {err:e}");
        }
    }
}
