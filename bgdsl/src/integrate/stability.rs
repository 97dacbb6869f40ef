//! A guard for fixed-step explicit methods: on a linear system, a step beyond the method's
//! stability interval makes the solution grow without bound while it may stay finite for a
//! long time, which would be wrong output without an error. Before integrating, the spectral
//! radius of the constant Jacobian is estimated by power iteration and a step with
//! `h rho > limit` is refused. On a nonlinear system the same estimate is made at the state
//! reached, at the start and again every [`NONLINEAR_EVERY`] steps: a saturating law (the
//! regularized Coulomb friction of a sliding contact) keeps an unstable run finite, so without
//! this it would end wrong with no error.

/// How many fixed steps a nonlinear system's guard lasts before it is estimated again.
pub(crate) const NONLINEAR_EVERY: usize = 64;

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

/// `work` carved into the Jacobian's values and the two vectors of the power iteration, or
/// `None` when it is too short.
fn carve<T>(work: &mut [T], n: usize, nnz: usize) -> Option<(&mut [T], &mut [T], &mut [T])> {
    let (vals, rest) = work.split_at_mut_checked(nnz)?;
    let (v, rest) = rest.split_at_mut_checked(n)?;
    let (w, _) = rest.split_at_mut_checked(n)?;
    Some((vals, v, w))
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
    let Some((vals, v, w)) = carve(work, sys.n_states(), sys.jacobian_nnz()) else {
        return f64::INFINITY;
    };
    // The Jacobian of a linear system is the same everywhere: evaluate it at the origin.
    w.fill(T::ZERO);
    sys.jacobian(T::ZERO, w, u, vals);
    spectral_radius(sys.jacobian_rows(), sys.jacobian_cols(), vals, v, w)
}

/// The spectral radius of the Jacobian of a nonlinear system at `(t, x)` with inputs `u`:
/// the same guard, re-evaluated along a run, because the stiffness of a contact barrier or of
/// a regularized friction law appears only once the body touches or slides. `work` as for
/// [`spectral_radius_of`].
pub(crate) fn spectral_radius_at<T: Real, S: System<T> + ?Sized>(
    sys: &S,
    t: T,
    x: &[T],
    u: &[T],
    work: &mut [T],
) -> f64 {
    let Some((vals, v, w)) = carve(work, sys.n_states(), sys.jacobian_nnz()) else {
        return f64::INFINITY;
    };
    sys.jacobian(t, x, u, vals);
    spectral_radius(sys.jacobian_rows(), sys.jacobian_cols(), vals, v, w)
}
