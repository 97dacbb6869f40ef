//! A guard for fixed-step explicit methods: on a linear system, a step beyond the method's
//! stability interval makes the solution grow without bound while it may stay finite for a
//! long time, which would be wrong output without an error. Before integrating, the spectral
//! radius of the constant Jacobian is estimated by power iteration and a step with
//! `h rho > limit` is refused.

use super::{Error, Method};
use crate::{Real, System};

/// `f64` workspace the guard needs.
pub(crate) const fn workspace_len(n: usize, nnz: usize) -> usize {
    nnz + 2 * n
}

/// The spectral radius of `J` (given by its sparse pattern and values), by power iteration:
/// the geometric mean of the growth factors over the second half of the iterations, which
/// converges for complex pairs too (the factors oscillate about `|lambda|`). `v` and `w` are
/// scratch vectors of the system's size.
fn spectral_radius<T: Real>(
    rows: &[usize],
    cols: &[usize],
    vals: &[T],
    v: &mut [T],
    w: &mut [T],
) -> f64 {
    const ITERS: usize = 200;
    // A fixed, irregular start vector, so no eigenvector is missed by symmetry.
    for (i, x) in v.iter_mut().enumerate() {
        let y = (i as f64) * 0.618_033_988_749_895;
        *x = T::from_f64(1.0 + (y - libm::floor(y)));
    }
    let norm = |x: &[T]| {
        let mut s = T::ZERO;
        for a in x {
            s += *a * *a;
        }
        s.sqrt()
    };
    let nv = norm(v);
    v.iter_mut().for_each(|x| *x /= nv);
    let mut log_sum = 0.0;
    let mut counted = 0usize;
    for k in 0..ITERS {
        super::linalg::sparse_matvec(rows, cols, vals, v, w);
        let g = norm(w);
        if !(g > T::ZERO && g.is_finite()) {
            return if g == T::ZERO { 0.0 } else { f64::INFINITY };
        }
        if k >= ITERS / 2 {
            log_sum += libm::log(g.to_f64());
            counted += 1;
        }
        for (a, b) in v.iter_mut().zip(w.iter()) {
            *a = *b / g;
        }
    }
    libm::exp(log_sum / counted as f64)
}

/// Refuses `h` for `method` when the system is linear and `h rho(J)` exceeds the method's
/// stability interval (with a 2 % margin for the estimate). Any precision: the `f64`
/// integrators and the steppers of `crate::fixed` share it.
pub(crate) fn check<T: Real, S: System<T> + ?Sized>(
    sys: &S,
    method: Method,
    h: f64,
    u: &[T],
    work: &mut [T],
) -> Result<(), Error> {
    let Some(limit) = method.stability_limit() else {
        return Ok(());
    };
    if !sys.is_linear() {
        return Ok(());
    }
    let (n, nnz) = (sys.n_states(), sys.jacobian_nnz());
    let (vals, rest) = work.split_at_mut(nnz);
    let (v, rest) = rest.split_at_mut(n);
    let w = &mut rest[..n];
    // The Jacobian of a linear system is the same everywhere: evaluate it at the origin.
    w.fill(T::ZERO);
    sys.jacobian(T::ZERO, w, u, vals);
    let rho = spectral_radius(sys.jacobian_rows(), sys.jacobian_cols(), vals, v, w);
    if h * rho > limit * 1.02 {
        return Err(Error::UnstableStep {
            h,
            limit: limit / rho,
        });
    }
    Ok(())
}
