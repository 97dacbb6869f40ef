use super::*;

/// The one scene of a model text.
fn scene(text: &str) -> crate::equations::SceneEquations {
    let c = crate::compile_text(text).unwrap_or_else(|d| panic!("{d:?}"));
    c.scenes.into_iter().next().expect("one scene")
}

/// An RC circuit (`dq/dt = V(t) - q`) driven by `source`.
fn rc(source: &str) -> String {
    format!(
        "model rc {{ Se v = {source}; 1 i; R res = 1.0; C cap = 1.0;
         bond v -> i; bond i -> res; bond i -> cap; }}"
    )
}

#[test]
fn breakpoints_of_every_time_function() {
    let s = scene(&rc(
        "step(1.0, 0.5) + pulse(2.0, 1.0, 1.3) + ramp(0.5, 2.0) \
         + abs(t - 2.5) + min(t, 3) + max(0.5 * t, 2) + sign(t - 5) \
         + step(-1.0) + ramp(3.0, -1.0) + 0.1 * sin(7 * t)",
    ));
    // The step at -1 is a constant, the ramp from -1 has its kink before the start, and
    // the sine is smooth; everything else switches where a hand solves its argument.
    assert_eq!(
        s.breakpoints,
        [0.5, 1.0, 1.3, 2.0, 2.5, 3.0, 4.0, 5.0],
        "{:?}",
        s.breakpoints
    );
}

#[test]
fn a_repeated_switching_time_is_listed_once_and_smooth_scenes_have_none() {
    let s = scene(&rc("step(0.5) + pulse(0.5, 0.75) - ramp(0.75)"));
    assert_eq!(s.breakpoints, [0.5, 0.75]);
    let s = scene(&rc("sin(3 * t) + exp(-t) * cos(t) + t^2"));
    assert!(!s.autonomous);
    assert!(s.breakpoints.is_empty());
    let s = scene(&rc("step(1.0, -2.0)"));
    assert!(s.autonomous && s.breakpoints.is_empty());
}

#[test]
fn an_inexact_crossing_is_the_first_time_of_the_new_piece() {
    // H(t - 0.1 - 0.2): the argument's zero is not a float; the breakpoint is the first
    // time at which the evaluated argument is >= 0.
    let s = scene(&rc("step(0.1 + 0.2 * 1.0 + t / 3)"));
    let [b] = s.breakpoints[..] else {
        panic!("{:?}", s.breakpoints)
    };
    // H(t - (0.3 + t/3)) = H(2t/3 - 0.3): t = 0.45.
    assert!((b - 0.45).abs() < 1e-15, "{b}");
    // As the DAG computes it: the sum folded, the division a product by 1/3.
    let arg = |t: f64| t - ((0.1 + 0.2) + (1.0 / 3.0) * t);
    assert!(arg(b) >= 0.0 && arg(b.next_down()) < 0.0);
}

#[test]
fn switches_that_depend_on_a_state_are_not_breakpoints() {
    // A nonlinear conductance `f = 0.1 e + max(e, 0)` in series with the capacitor sees
    // `e = V(t) - q`: its switch moves with the state. The pulse still gives its times.
    let s = scene(
        "model clip { Se v = pulse(1.0, 2.0); 1 i; R d { f: 0.1 * e + max(e, 0.0) };
         C cap = 1.0; bond v -> i; bond i -> d; bond i -> cap; }",
    );
    assert!(!s.linear);
    assert_eq!(s.breakpoints, [1.0, 2.0]);
}

#[test]
fn piecewise_affine_arguments_switch_between_their_kinks() {
    // A ramp held at 1 V from t = 1.5, and a step of a sum of pulses (never crossing 0
    // between their own jumps, so nothing new), and |ramp - 0.25| (0 at t = 0.75).
    let s = scene(&rc("min(ramp(1.0, 0.5), 1.0)"));
    assert_eq!(s.breakpoints, [0.5, 1.5]);
    let s = scene(&rc("step(t - pulse(1.0, 2.0) - pulse(3.0, 4.0) + 0.5)"));
    assert_eq!(s.breakpoints, [1.0, 2.0, 3.0, 4.0]);
    let s = scene(&rc("abs(ramp(0.5) - 0.25)"));
    assert_eq!(s.breakpoints, [0.5, 0.75]);
}

/// `f` and `∂f/∂t` at `(t, x)` of a DAG with one state.
fn at(d: &Dag, roots: &[Id], t: f64, x: f64) -> Vec<f64> {
    d.eval(roots, |n| match n {
        Node::Time => t,
        Node::State(0) => x,
        _ => f64::NAN,
    })
}

#[test]
fn time_derivative_matches_central_differences() {
    let mut d = Dag::new();
    let t = d.time();
    let x = d.state(0);
    let c = |d: &mut Dag, v: f64| d.constant(v);
    let mut terms = Vec::new();
    // sin(3 t) x
    let k3 = c(&mut d, 3.0);
    let w = d.mul(k3, t);
    let s = d.func(Func::Sin, w);
    terms.push(d.mul(s, x));
    // exp(-t) x^2
    let nt = d.neg(t);
    let e = d.func(Func::Exp, nt);
    let x2 = d.powi(x, 2);
    terms.push(d.mul(e, x2));
    // x / (1 + t) + t^2.5 + tanh(t x) + atan(t) + sqrt(1 + t) + ln(2 + t) + cosh(t) / t^3
    let one = c(&mut d, 1.0);
    let opt = d.add(one, t);
    terms.push(d.div(x, opt));
    let p = c(&mut d, 2.5);
    terms.push(d.pow(t, p));
    let tx = d.mul(t, x);
    terms.push(d.func(Func::Tanh, tx));
    terms.push(d.func(Func::Atan, t));
    terms.push(d.func(Func::Sqrt, opt));
    let two = c(&mut d, 2.0);
    let tpt = d.add(two, t);
    terms.push(d.func(Func::Ln, tpt));
    let ch = d.func(Func::Cosh, t);
    let t3 = d.powi(t, -3);
    terms.push(d.mul(ch, t3));
    // abs(t - 1.2) x + max(2 t - 1, x) + min(t, x) + x^t + tan(0.3 t) + sinh(cos(t))
    let k = c(&mut d, 1.2);
    let tm = d.sub(t, k);
    let a = d.func(Func::Abs, tm);
    terms.push(d.mul(a, x));
    let tt = d.mul(two, t);
    let tt1 = d.sub(tt, one);
    terms.push(d.max(tt1, x));
    terms.push(d.min(t, x));
    terms.push(d.pow(x, t));
    let k = c(&mut d, 0.3);
    let kt = d.mul(k, t);
    terms.push(d.func(Func::Tan, kt));
    let co = d.func(Func::Cos, t);
    terms.push(d.func(Func::Sinh, co));
    let f = d.sum(terms);
    let [df] = time_derivative(&mut d, &[f])[..] else {
        panic!("one root")
    };
    let h = 1e-6;
    for (tv, xv) in [(0.4, 1.3), (0.7, 0.2), (2.1, 1.7), (3.3, 0.9), (1.5, 2.5)] {
        let fd = (at(&d, &[f], tv + h, xv)[0] - at(&d, &[f], tv - h, xv)[0]) / (2.0 * h);
        let v = at(&d, &[df], tv, xv)[0];
        assert!(
            (v - fd).abs() <= 1e-7 * fd.abs().max(1.0),
            "t = {tv}, x = {xv}: {v} vs {fd}"
        );
    }
}

#[test]
fn time_derivative_is_right_handed_at_switches() {
    let mut d = Dag::new();
    let t = d.time();
    let x = d.state(0);
    let one = d.constant(1.0);
    let two = d.constant(2.0);
    let zero = d.constant(0.0);
    let half = d.constant(0.5);
    let tm1 = d.sub(t, one);
    let one_mt = d.sub(one, t);
    let ht = d.mul(half, t);
    let ht_h = d.sub(ht, half);
    let xt = d.mul(x, t);
    let t2 = d.powi(t, 2);
    let cases: Vec<(&str, Id, f64, f64, f64)> = vec![
        // (what, expression, t, x, right-hand derivative)
        ("ramp", d.max(tm1, zero), 1.0, 0.0, 1.0),
        ("falling ramp", d.max(one_mt, zero), 1.0, 0.0, 0.0),
        ("saturation", d.min(t, two), 2.0, 0.0, 0.0),
        ("min, before", d.min(t, two), 1.5, 0.0, 1.0),
        ("abs", d.func(Func::Abs, tm1), 1.0, 0.0, 1.0),
        ("abs, falling", d.func(Func::Abs, one_mt), 1.0, 0.0, 1.0),
        ("abs, before", d.func(Func::Abs, one_mt), 0.5, 0.0, -1.0),
        ("tie of slopes 1 and 1/2", d.max(tm1, ht_h), 1.0, 0.0, 1.0),
        (
            "min tie of slopes 1 and 1/2",
            d.min(tm1, ht_h),
            1.0,
            0.0,
            0.5,
        ),
        // max(x t, t^2) at t = x: t^2 takes over, slope 2 t.
        ("state-dependent tie", d.max(xt, t2), 1.5, 1.5, 3.0),
        ("step", d.func(Func::Step, tm1), 1.0, 0.0, 0.0),
        ("sign", d.func(Func::Sign, tm1), 1.0, 0.0, 0.0),
    ];
    for (what, f, tv, xv, want) in cases {
        let [df] = time_derivative(&mut d, &[f])[..] else {
            panic!("one root")
        };
        let got = at(&d, &[df], tv, xv)[0];
        assert_eq!(got, want, "{what}");
        // The right-hand difference quotient agrees.
        let h = 1e-7;
        let fd = (at(&d, &[f], tv + h, xv)[0] - at(&d, &[f], tv, xv)[0]) / h;
        if !matches!(what, "step" | "sign") {
            assert!((fd - want).abs() < 1e-6, "{what}: difference quotient {fd}");
        }
    }
}

/// `H(1e-3 t - 0.7e-3)`: the line's zero, computed as a quotient, need not be where the
/// evaluated argument switches; the bracket and bisection find the first float at which
/// it is on, next to 0.7.
#[test]
fn crossing_brackets_and_bisects() {
    let mut d = Dag::new();
    let t = d.time();
    let k = d.constant(1e-3);
    let kt = d.mul(k, t);
    let c = d.constant(0.7e-3);
    let arg = d.sub(kt, c);
    let h = d.func(Func::Step, arg);
    let b = breakpoints(&d, &[h]);
    let [r] = b[..] else { panic!("{b:?}") };
    let g = |t: f64| 1e-3 * t - 0.7e-3;
    assert!(g(r) >= 0.0 && g(r.next_down()) < 0.0, "{r}");
    assert!((r - 0.7).abs() < 1e-15, "{r}");
}
