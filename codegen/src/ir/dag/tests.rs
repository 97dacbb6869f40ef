use super::*;

#[test]
fn folds_and_simplifies() {
    let mut d = Dag::new();
    let x = d.state(0);
    let zero = d.constant(0.0);
    let one = d.constant(1.0);
    let two = d.constant(2.0);
    assert_eq!(d.add(x, zero), x);
    assert_eq!(d.mul(one, x), x);
    assert_eq!(d.mul(x, zero), zero);
    let s = d.sub(x, x);
    assert_eq!(d.as_const(s), Some(0.0));
    let a = d.mul(two, x);
    let b = d.mul(x, two);
    assert_eq!(a, b, "commutative products share one node");
    let three = d.constant(3.0);
    let c = d.mul(three, a);
    let six = d.constant(6.0);
    assert_eq!(c, d.mul(six, x), "constant factors fold");
    let nx = d.neg(x);
    assert_eq!(d.neg(nx), x);
    let y = d.state(1);
    let ny = d.neg(y);
    assert_eq!(d.add(x, ny), d.sub(x, y));
}

#[test]
fn derivatives_match_finite_differences() {
    let mut d = Dag::new();
    let x = d.state(0);
    let y = d.state(1);
    // f = tanh(x y) + sqrt(x) / y + x^3 + exp(-y) * sin(x) + max(x, y)^2 + x^y
    let xy = d.mul(x, y);
    let t = d.func(Func::Tanh, xy);
    let sx = d.func(Func::Sqrt, x);
    let q = d.div(sx, y);
    let x3 = d.powi(x, 3);
    let ny = d.neg(y);
    let e = d.func(Func::Exp, ny);
    let s = d.func(Func::Sin, x);
    let es = d.mul(e, s);
    let m = d.max(x, y);
    let m2 = d.powi(m, 2);
    let p = d.pow(x, y);
    let f = d.sum([t, q, x3, es, m2, p]);
    let dfx = d.diff(f, x);
    let dfy = d.diff(f, y);
    let at = |d: &Dag, r: Id, xv: f64, yv: f64| {
        d.eval(&[r], |n| match n {
            Node::State(0) => xv,
            Node::State(1) => yv,
            _ => 0.0,
        })[0]
    };
    let (x0, y0, h) = (0.7, 1.3, 1e-6);
    let fdx = (at(&d, f, x0 + h, y0) - at(&d, f, x0 - h, y0)) / (2.0 * h);
    let fdy = (at(&d, f, x0, y0 + h) - at(&d, f, x0, y0 - h)) / (2.0 * h);
    assert!((at(&d, dfx, x0, y0) - fdx).abs() < 1e-7 * fdx.abs().max(1.0));
    assert!((at(&d, dfy, x0, y0) - fdy).abs() < 1e-7 * fdy.abs().max(1.0));
}

#[test]
fn reverse_gradient_equals_forward_derivatives() {
    let mut d = Dag::new();
    let (x, y, z) = (d.state(0), d.state(1), d.state(2));
    let xy = d.mul(x, y);
    let s = d.func(Func::Sin, xy);
    let q = d.div(z, y);
    let z3 = d.powi(z, 3);
    let m = d.max(x, z);
    let shared = d.max(x, xy);
    let p = d.pow(y, x);
    let f = d.sum([s, q, z3, m, xy, shared, p]);
    let g = d.gradient(f, &[x, y, z]);
    let fwd: Vec<Id> = [x, y, z].iter().map(|&l| d.diff(f, l)).collect();
    for (xv, yv, zv) in [(0.3, 1.7, -0.4), (2.0, 0.5, 3.0)] {
        let leaf = |n: &Node| match n {
            Node::State(0) => xv,
            Node::State(1) => yv,
            Node::State(2) => zv,
            _ => 0.0,
        };
        let (a, b) = (d.eval(&g, leaf), d.eval(&fwd, leaf));
        for (u, v) in a.iter().zip(&b) {
            assert!((u - v).abs() <= 1e-12 * v.abs().max(1.0), "{u} vs {v}");
        }
    }
}
