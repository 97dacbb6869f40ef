//! Dense kernels on `n x n` row-major slices: LU with partial pivoting and its solve, the
//! matrix product, the 1-norm, the shifted iteration matrix `d I - s J` and a finiteness test
//! (for `exact`, the `3n x 3n` system of `radau5` and the dense [`Factorization`](super::Factorization)).

/// LU factorization with partial pivoting, in place: afterwards `a` holds `L` (unit diagonal,
/// below) and `U` (on and above the diagonal), and row `k` was swapped with row `piv[k]`.
/// Returns `false` when a pivot is zero or not finite (the matrix is singular to working
/// precision or contains NaN).
pub(crate) fn lu_factor(n: usize, a: &mut [f64], piv: &mut [usize]) -> bool {
    for k in 0..n {
        let mut p = k;
        let mut max = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > max {
                max = v;
                p = i;
            }
        }
        piv[k] = p;
        if max == 0.0 || !max.is_finite() {
            return false;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let inv = 1.0 / a[k * n + k];
        for i in k + 1..n {
            let l = a[i * n + k] * inv;
            a[i * n + k] = l;
            if l != 0.0 {
                for j in k + 1..n {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
    }
    true
}

/// Solves `A x = b` in place (`b` becomes `x`) with the factors of [`lu_factor`].
pub(crate) fn lu_solve(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64]) {
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    for i in 0..n {
        let mut s = b[i];
        for j in 0..i {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s / lu[i * n + i];
    }
}

/// `c = a b` for `n x n` row-major matrices; `c` must not alias `a` or `b`.
pub(crate) fn matmul(n: usize, a: &[f64], b: &[f64], c: &mut [f64]) {
    c.fill(0.0);
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            if aik != 0.0 {
                for j in 0..n {
                    c[i * n + j] += aik * b[k * n + j];
                }
            }
        }
    }
}

/// `y = a x` for an `n x n` row-major matrix (the reference the tests hold other products to).
#[cfg(test)]
pub(crate) fn matvec(n: usize, a: &[f64], x: &[f64], y: &mut [f64]) {
    for i in 0..n {
        y[i] = a[i * n..(i + 1) * n]
            .iter()
            .zip(x)
            .map(|(a, x)| a * x)
            .sum();
    }
}

/// The matrix 1-norm (largest column sum of absolute values).
pub(crate) fn norm1(n: usize, a: &[f64]) -> f64 {
    let mut max = 0.0_f64;
    for j in 0..n {
        let s: f64 = (0..n).map(|i| a[i * n + j].abs()).sum();
        // NaN must win, so that a non-finite matrix is reported rather than hidden.
        if s > max || s.is_nan() {
            max = s;
        }
    }
    max
}

/// Writes `m = diag - scale * j`: the iteration matrix `d I - s J` of the implicit methods.
pub(crate) fn shifted(n: usize, diag: f64, scale: f64, j: &[f64], m: &mut [f64]) {
    for (mi, ji) in m.iter_mut().zip(j) {
        *mi = -scale * ji;
    }
    for i in 0..n {
        m[i * n + i] += diag;
    }
}

/// True when every entry is finite.
pub(crate) fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}
