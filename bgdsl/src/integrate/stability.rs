//! A guard for fixed-step explicit methods: on a linear system, a step beyond the method's
//! stability interval makes the solution grow without bound while it may stay finite for a
//! long time, which would be wrong output without an error. Before integrating, the spectral
//! radius of the constant Jacobian is estimated by power iteration and a step with
//! `h rho > limit` is refused.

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

/// The spectral radius of the constant Jacobian of a linear system with inputs `u`, by
/// power iteration; `work` needs [`workspace_len`] entries (a shorter one gives infinity,
/// which refuses every step: it is checked before). Any precision: the stepper's guard for
/// `rk4` and `verlet` in `f64` and `f32`.
pub(crate) fn spectral_radius_of<T: Real, S: System<T> + ?Sized>(
    sys: &S,
    u: &[T],
    work: &mut [T],
) -> f64 {
    let (n, nnz) = (sys.n_states(), sys.jacobian_nnz());
    let Some((vals, rest)) = work.split_at_mut_checked(nnz) else {
        return f64::INFINITY;
    };
    let Some((v, rest)) = rest.split_at_mut_checked(n) else {
        return f64::INFINITY;
    };
    let Some((w, _)) = rest.split_at_mut_checked(n) else {
        return f64::INFINITY;
    };
    // The Jacobian of a linear system is the same everywhere: evaluate it at the origin.
    w.fill(T::ZERO);
    sys.jacobian(T::ZERO, w, u, vals);
    spectral_radius(sys.jacobian_rows(), sys.jacobian_cols(), vals, v, w)
}
