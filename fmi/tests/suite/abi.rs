//! The entry points on a hand-written scene with a closed-form solution: a first-order lag
//! `x' = u - x`, `y = x`, from `x(0) = 0`. Under a held input `u`, `x(t) = u (1 - e^{-t})`.

use std::ffi::CString;
use std::ptr;

use bgdsl::integrate::Method;
use bgdsl::{StateKind, System};
use bgdsl_fmi::abi::{self, Component, Status};
use bgdsl_fmi::{CoSimulation, Fmu, Layout, Variable};

struct Lag;

impl System for Lag {
    fn n_states(&self) -> usize {
        1
    }
    fn n_inputs(&self) -> usize {
        1
    }
    fn n_outputs(&self) -> usize {
        1
    }
    fn state_name(&self, _i: usize) -> &str {
        "x"
    }
    fn state_kind(&self, _i: usize) -> StateKind {
        StateKind::Displacement
    }
    fn output_name(&self, _i: usize) -> &str {
        "y"
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0[0] = 0.0;
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx[0] = u[0] - x[0];
    }
    fn outputs(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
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
    fn is_autonomous(&self) -> bool {
        true
    }
}

/// `x' = -u` from 1, with the area ratio `x > 0` of an element `pad.e3`: under `u = 1` it
/// inverts at `t = 1`.
struct Shrinking;

impl System for Shrinking {
    fn n_states(&self) -> usize {
        1
    }
    fn n_inputs(&self) -> usize {
        1
    }
    fn n_outputs(&self) -> usize {
        1
    }
    fn state_name(&self, _i: usize) -> &str {
        "x"
    }
    fn state_kind(&self, _i: usize) -> StateKind {
        StateKind::Displacement
    }
    fn output_name(&self, _i: usize) -> &str {
        "y"
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0[0] = 1.0;
    }
    fn derivative(&self, _t: f64, _x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx[0] = -u[0];
    }
    fn outputs(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
    fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 {
        0.0
    }
    fn jacobian_rows(&self) -> &[usize] {
        &[]
    }
    fn jacobian_cols(&self) -> &[usize] {
        &[]
    }
    fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], _v: &mut [f64]) {}
    fn n_constraints(&self) -> usize {
        1
    }
    fn constraint_name(&self, _k: usize) -> &str {
        "pad.e3.J"
    }
    fn violated_constraint(&self, _t: f64, x: &[f64], _u: &[f64]) -> Option<usize> {
        (x[0].is_nan() || x[0] <= 0.0).then_some(0)
    }
}

static GUID: &str = "{00000000-0000-0000-0000-000000000001}";

static EXACT: Fmu = Fmu {
    guid: GUID,
    system: &Lag,
    input_names: &["u"],
    constants: &[("k", 2.0)],
    co_simulation: Some(CoSimulation {
        method: Method::Exact,
        step: Some(0.1),
        rtol: 1e-8,
        atol: 1e-12,
    }),
    model_exchange: true,
};

static ADAPTIVE: Fmu = Fmu {
    guid: GUID,
    system: &Lag,
    input_names: &["u"],
    constants: &[],
    co_simulation: Some(CoSimulation {
        method: Method::Rodas5,
        step: None,
        rtol: 1e-10,
        atol: 1e-14,
    }),
    model_exchange: false,
};

static SHRINKING: Fmu = Fmu {
    guid: GUID,
    system: &Shrinking,
    input_names: &["u"],
    constants: &[],
    co_simulation: Some(CoSimulation {
        method: Method::Rodas4,
        step: None,
        rtol: 1e-8,
        atol: 1e-12,
    }),
    model_exchange: false,
};

const L: Layout = Layout {
    n: 1,
    nu: 1,
    ny: 1,
    nc: 1,
};

fn vr(v: Variable) -> u32 {
    L.reference(v)
}

fn instantiate(fmu: &'static Fmu, kind: i32, guid: &str) -> Component {
    let name = CString::new("lag").unwrap();
    let guid = CString::new(guid).unwrap();
    abi::instantiate(
        fmu,
        name.as_ptr(),
        kind,
        guid.as_ptr(),
        ptr::null(),
        ptr::null(),
        0,
        0,
    )
}

fn init(c: Component) {
    assert_eq!(abi::setup_experiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
    assert_eq!(abi::enter_initialization_mode(c), Status::Ok);
    assert_eq!(abi::exit_initialization_mode(c), Status::Ok);
}

fn set(c: Component, v: Variable, value: f64) -> Status {
    let r = [vr(v)];
    abi::set_real(c, r.as_ptr(), 1, [value].as_ptr())
}

fn get(c: Component, v: Variable) -> f64 {
    let r = [vr(v)];
    let mut out = [f64::NAN];
    assert_eq!(
        abi::get_real(c, r.as_ptr(), 1, out.as_mut_ptr()),
        Status::Ok
    );
    out[0]
}

#[test]
fn co_simulation_with_exact_steps_matches_the_closed_form() {
    let c = instantiate(&EXACT, 1, GUID);
    assert!(!c.is_null());
    init(c);
    assert_eq!(set(c, Variable::Input(0), 2.0), Status::Ok);
    for k in 0..20 {
        // Two exact steps per communication step.
        assert_eq!(abi::do_step(c, k as f64 * 0.2, 0.2, 1), Status::Ok);
    }
    let y = get(c, Variable::Output(0));
    let exact = 2.0 * (1.0 - (-4.0f64).exp());
    assert!((y - exact).abs() < 1e-12 * exact, "{y} vs {exact}");
    // A communication step that is not a whole number of exact steps is refused.
    assert_eq!(abi::do_step(c, 4.0, 0.05, 1), Status::Error);
    abi::free_instance(c);
}

#[test]
fn co_simulation_with_an_adaptive_method_follows_input_changes() {
    let c = instantiate(&ADAPTIVE, 1, GUID);
    assert!(!c.is_null());
    init(c);
    // u = 1 on [0, 1), then u = -1 on [1, 2]: x(1) = 1 - e^-1, x(2) = -1 + (x(1) + 1) e^-1.
    assert_eq!(set(c, Variable::Input(0), 1.0), Status::Ok);
    for k in 0..4 {
        assert_eq!(abi::do_step(c, k as f64 * 0.25, 0.25, 1), Status::Ok);
    }
    assert_eq!(set(c, Variable::Input(0), -1.0), Status::Ok);
    for k in 4..8 {
        assert_eq!(abi::do_step(c, k as f64 * 0.25, 0.25, 1), Status::Ok);
    }
    let x1 = 1.0 - (-1.0f64).exp();
    let x2 = -1.0 + (x1 + 1.0) * (-1.0f64).exp();
    let x = get(c, Variable::State(0));
    assert!((x - x2).abs() < 1e-8, "{x} vs {x2}");
    abi::free_instance(c);
}

#[test]
fn a_non_finite_input_is_an_error_and_changes_nothing() {
    let c = instantiate(&EXACT, 1, GUID);
    init(c);
    assert_eq!(set(c, Variable::Input(0), 0.5), Status::Ok);
    assert_eq!(set(c, Variable::Input(0), f64::NAN), Status::Error);
    assert_eq!(set(c, Variable::Input(0), f64::INFINITY), Status::Error);
    assert_eq!(get(c, Variable::Input(0)), 0.5);
    // Outputs and derivatives are calculated, never set; unknown references are errors.
    assert_eq!(set(c, Variable::Output(0), 1.0), Status::Error);
    let bad = [99u32];
    let mut out = [0.0];
    assert_eq!(
        abi::get_real(c, bad.as_ptr(), 1, out.as_mut_ptr()),
        Status::Error
    );
    abi::free_instance(c);
}

#[test]
fn model_exchange_derivatives_and_directional_derivatives() {
    let c = instantiate(&EXACT, 0, GUID);
    assert!(!c.is_null());
    init(c);
    assert_eq!(set(c, Variable::Input(0), 3.0), Status::Ok);
    assert_eq!(abi::set_time(c, 0.5), Status::Ok);
    assert_eq!(
        abi::set_continuous_states(c, [1.25].as_ptr(), 1),
        Status::Ok
    );
    let mut dx = [0.0];
    assert_eq!(abi::get_derivatives(c, dx.as_mut_ptr(), 1), Status::Ok);
    assert_eq!(dx[0], 3.0 - 1.25);
    assert_eq!(get(c, Variable::Derivative(0)), 3.0 - 1.25);
    // d(der x, y) / d(x, u) along (dx, du) = (2, 5): der x' = -2 + 5 = 3, y' = 2.
    let unknown = [vr(Variable::Derivative(0)), vr(Variable::Output(0))];
    let known = [vr(Variable::State(0)), vr(Variable::Input(0))];
    let mut dv = [0.0; 2];
    assert_eq!(
        abi::get_directional_derivative(
            c,
            unknown.as_ptr(),
            2,
            known.as_ptr(),
            2,
            [2.0, 5.0].as_ptr(),
            dv.as_mut_ptr()
        ),
        Status::Ok
    );
    assert!(
        (dv[0] - 3.0).abs() < 1e-9 && (dv[1] - 2.0).abs() < 1e-9,
        "{dv:?}"
    );
    // A non-finite state from the importer's solver is refused.
    assert_eq!(
        abi::set_continuous_states(c, [f64::NAN].as_ptr(), 1),
        Status::Error
    );
    // Co-simulation calls on a model-exchange instance are errors, not crashes.
    assert_eq!(abi::do_step(c, 0.5, 0.1, 1), Status::Error);
    abi::free_instance(c);
}

#[test]
fn instantiation_checks_guid_and_type_and_null_components_are_errors() {
    assert!(instantiate(&EXACT, 1, "{wrong}").is_null());
    assert!(instantiate(&ADAPTIVE, 0, GUID).is_null()); // exported without model exchange
    assert!(instantiate(&EXACT, 7, GUID).is_null());
    assert_eq!(abi::do_step(ptr::null_mut(), 0.0, 0.1, 1), Status::Error);
    abi::free_instance(ptr::null_mut());
}

#[test]
fn constants_are_readable_and_never_settable() {
    let c = instantiate(&EXACT, 1, GUID);
    init(c);
    assert_eq!(get(c, Variable::Constant(0)), 2.0);
    assert_eq!(set(c, Variable::Constant(0), 3.0), Status::Error);
    assert_eq!(get(c, Variable::Constant(0)), 2.0);
    abi::free_instance(c);
}

#[test]
fn a_step_that_leaves_the_domain_is_an_error_and_the_state_stays_inside() {
    let c = instantiate(&SHRINKING, 1, GUID);
    assert!(!c.is_null());
    init(c);
    assert_eq!(set(c, Variable::Input(0), 1.0), Status::Ok);
    // x = 1 - t: inside up to t = 0.75, and the step to 1.25 crosses x = 0 at t = 1.
    for k in 0..3 {
        assert_eq!(abi::do_step(c, k as f64 * 0.25, 0.25, 1), Status::Ok);
    }
    let x = get(c, Variable::State(0));
    assert!((x - 0.25).abs() < 1e-12, "{x}");
    assert_eq!(abi::do_step(c, 0.75, 0.5, 1), Status::Error);
    // The instance kept its last state, inside; only get, reset and free remain.
    assert_eq!(get(c, Variable::State(0)), x);
    assert_eq!(abi::do_step(c, 0.75, 0.5, 1), Status::Error);
    abi::free_instance(c);
}
