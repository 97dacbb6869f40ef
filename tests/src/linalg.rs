//! Exact solutions of linear state equations for the analytic tests: the matrix exponential of
//! a hand-derived `A`, in closed form for 2 x 2 matrices and by balanced scaling and squaring
//! of a Taylor series for larger ones, and the response `x(t)` to a constant forcing.
//!
//! Nothing here uses the compiler or the integrators: these are the independent references.

use nalgebra::{DMatrix, DVector};

/// `exp(A t)` for a 2 x 2 `A` in closed form (Cayley-Hamilton): with `a = tr A / 2` and
/// `d = a^2 - det A`,
/// `exp(A t) = e^{a t} [c(t) I + s(t) (A - a I)]`, where `c = cos(b t)`, `s = sin(b t)/b`,
/// `b = sqrt(-d)` for complex eigenvalues, `c = cosh(b t)`, `s = sinh(b t)/b`, `b = sqrt(d)`
/// for real distinct ones and `c = 1`, `s = t` for a double eigenvalue.
pub fn expm2(a: &DMatrix<f64>, t: f64) -> DMatrix<f64> {
    assert_eq!(a.shape(), (2, 2), "expm2 takes a 2 x 2 matrix");
    let half_tr = 0.5 * (a[(0, 0)] + a[(1, 1)]);
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    let d = half_tr * half_tr - det;
    let (c, s) = if d < 0.0 {
        let b = (-d).sqrt();
        ((b * t).cos(), (b * t).sin() / b)
    } else if d > 0.0 {
        let b = d.sqrt();
        ((b * t).cosh(), (b * t).sinh() / b)
    } else {
        (1.0, t)
    };
    let shifted = a - DMatrix::identity(2, 2) * half_tr;
    (DMatrix::identity(2, 2) * c + shifted * s) * (half_tr * t).exp()
}

/// `exp(M)` of a square matrix: the matrix is first balanced by a diagonal similarity of
/// powers of two (Osborne's iteration, exact in floating point), which matters for physical
/// state matrices whose entries span many decades; then `exp(B / 2^s)` is summed as a Taylor
/// series with `|B / 2^s|_1 <= 1/4` (30 terms: truncation far below rounding) and squared `s`
/// times.
pub fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    assert_eq!(m.ncols(), n, "expm takes a square matrix");
    let mut b = m.clone();
    let mut d = vec![1.0f64; n];
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| b[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| b[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut cc, mut rr, mut f) = (c, r, 1.0);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if cc + rr < 0.95 * (c + r) {
                changed = true;
                d[i] *= f;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let norm = (0..n)
        .map(|j| (0..n).map(|i| b[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = if norm > 0.25 {
        (norm / 0.25).log2().ceil() as i32
    } else {
        0
    };
    let scaled = &b / 2f64.powi(s);
    let mut term = DMatrix::identity(n, n);
    let mut sum = DMatrix::identity(n, n);
    for k in 1..=30 {
        term = &term * &scaled / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    // exp(M) = D exp(B) D^{-1}, B = D^{-1} M D.
    DMatrix::from_fn(n, n, |i, j| sum[(i, j)] * d[i] / d[j])
}

/// `exp(A t)`, in closed form for 2 x 2 matrices.
pub fn expm_t(a: &DMatrix<f64>, t: f64) -> DMatrix<f64> {
    if a.nrows() == 2 {
        expm2(a, t)
    } else {
        expm(&(a * t))
    }
}

/// The exact solution of `dx/dt = A x + g` with constant `g` and invertible `A`:
/// `x(t) = x* + exp(A t) (x0 - x*)` with the equilibrium `x* = -A^{-1} g`.
pub fn constant_forcing_response(
    a: &DMatrix<f64>,
    g: &DVector<f64>,
    x0: &DVector<f64>,
    t: f64,
) -> DVector<f64> {
    let x_eq = -a
        .clone()
        .lu()
        .solve(g)
        .expect("the hand-derived A is invertible");
    &x_eq + expm_t(a, t) * (x0 - &x_eq)
}

/// The exact solution of `dx/dt = A x + g sin(w t)`: the periodic particular solution
/// `x_p(t) = a cos(w t) + b sin(w t)` with `(A^2 + w^2 I) a = -w g`, `b = A a / w`, plus the
/// homogeneous part `exp(A t) (x0 - x_p(0))`.
pub fn sine_forcing_response(
    a: &DMatrix<f64>,
    g: &DVector<f64>,
    w: f64,
    x0: &DVector<f64>,
    t: f64,
) -> DVector<f64> {
    let n = a.nrows();
    let m = a * a + DMatrix::identity(n, n) * (w * w);
    let ca = m.lu().solve(&(-g * w)).expect("w is not an eigenfrequency");
    let sb = a * &ca / w;
    let xp = &ca * (w * t).cos() + &sb * (w * t).sin();
    xp + expm_t(a, t) * (x0 - &ca)
}
