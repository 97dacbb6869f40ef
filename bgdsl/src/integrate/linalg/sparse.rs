//! Kernels on a System's sparse Jacobian pattern (`rows`, `cols`, `vals`, a COO matrix).

use crate::Real;

/// Writes the dense `n x n` row-major matrix with the sparse entries `(rows[k], cols[k],
/// vals[k])`; duplicated positions add up, as in a COO matrix.
pub(crate) fn scatter(n: usize, rows: &[usize], cols: &[usize], vals: &[f64], dense: &mut [f64]) {
    dense.fill(0.0);
    for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
        dense[r * n + c] += v;
    }
}

/// `y = A x` for `A` given by its nonzeros (`rows`, `cols`, `vals`, as a System's Jacobian
/// pattern), in any precision; entries outside `y` or `x` are skipped.
pub(crate) fn sparse_matvec<T: Real>(
    rows: &[usize],
    cols: &[usize],
    vals: &[T],
    x: &[T],
    y: &mut [T],
) {
    y.fill(T::ZERO);
    for ((&r, &c), &a) in rows.iter().zip(cols).zip(vals) {
        if let (Some(yr), Some(&xc)) = (y.get_mut(r), x.get(c)) {
            *yr += a * xc;
        }
    }
}
