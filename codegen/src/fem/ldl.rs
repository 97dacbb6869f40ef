//! Envelope (skyline) LDL^T of a symmetric positive semi-definite matrix, with a rank test.
//!
//! FEM stiffnesses are banded under grid numbering (a row couples only to nodes one grid row
//! away), and the fill of an LDL^T stays inside each row's envelope, from its first nonzero to
//! the diagonal. Factoring only the envelope costs `O(n b^2)` instead of `O(n^3)`, which keeps
//! the rank check and static solves of fine meshes cheap.
//!
//! Rank test: for a PSD matrix a zero pivot means the whole remaining row of the Schur
//! complement is zero, so such a pivot can be skipped (its column of L set to zero) and the
//! factorisation continued; the number of skipped pivots is the nullity. In floating point a
//! pivot counts as zero when `d_i <= ZERO_PIVOT * max_j A_jj`. Rigid-body pivots come out at
//! round-off level (about `n eps`), physical ones at least near the smallest eigenvalue, so a
//! relative threshold of 1e-10 separates them unless K's condition exceeds about 1e10.

use nalgebra::DMatrix;

/// Pivots below this fraction of the largest diagonal entry count as zero modes.
pub const ZERO_PIVOT: f64 = 1e-10;

/// The factorisation `A = L D L^T` of a symmetric PSD matrix restricted to its envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeLdl {
    /// `first[i]`: column of the first nonzero in row i of the lower triangle.
    first: Vec<usize>,
    /// `rows[i][k]` = `L[i][first[i] + k]` for columns before the diagonal.
    rows: Vec<Vec<f64>>,
    /// The pivots; exactly 0 for the skipped (zero-mode) ones.
    d: Vec<f64>,
    zero_modes: usize,
}

impl EnvelopeLdl {
    /// Factors the symmetric matrix `a` (only the lower triangle is read).
    ///
    /// Panics if `a` is not square (programmer error).
    pub fn new(a: &DMatrix<f64>) -> EnvelopeLdl {
        assert!(a.is_square(), "LDL^T needs a square matrix");
        let n = a.nrows();
        let scale = (0..n).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
        let tol = ZERO_PIVOT * scale;
        let first: Vec<usize> = (0..n)
            .map(|i| (0..i).find(|&j| a[(i, j)] != 0.0).unwrap_or(i))
            .collect();
        let mut rows: Vec<Vec<f64>> = Vec::with_capacity(n);
        let mut d = vec![0.0; n];
        let mut zero_modes = 0;
        for i in 0..n {
            let fi = first[i];
            // w[k] = L[i][k] d[k], kept alongside L[i][k] to halve the inner products' work.
            let mut li = vec![0.0; i - fi];
            let mut wi = vec![0.0; i - fi];
            for j in fi..i {
                if d[j] == 0.0 {
                    continue; // skipped pivot: its column of L is zero
                }
                let fj = first[j];
                let k0 = fi.max(fj);
                let lj = &rows[j];
                let mut s = a[(i, j)];
                for k in k0..j {
                    s -= wi[k - fi] * lj[k - fj];
                }
                wi[j - fi] = s;
                li[j - fi] = s / d[j];
            }
            let mut di = a[(i, i)];
            for k in 0..li.len() {
                di -= li[k] * wi[k];
            }
            if di <= tol {
                di = 0.0;
                zero_modes += 1;
            }
            d[i] = di;
            rows.push(li);
        }
        EnvelopeLdl {
            first,
            rows,
            d,
            zero_modes,
        }
    }

    /// How many pivots were (numerically) zero: the nullity of a PSD matrix.
    pub fn zero_modes(&self) -> usize {
        self.zero_modes
    }

    /// The pivots D.
    pub fn pivots(&self) -> &[f64] {
        &self.d
    }

    /// Solves `A x = b` in place. Only meaningful without zero modes; on a singular factor
    /// the zero-mode components are set to 0 (a particular, not the unique, solution).
    ///
    /// Panics if `b` has the wrong length (programmer error).
    pub fn solve_mut(&self, b: &mut [f64]) {
        let n = self.d.len();
        assert_eq!(b.len(), n, "right-hand side length");
        // L z = b (unit lower triangular).
        for i in 0..n {
            let fi = self.first[i];
            let s: f64 = self.rows[i].iter().zip(&b[fi..i]).map(|(l, z)| l * z).sum();
            b[i] -= s;
        }
        // D y = z.
        for i in 0..n {
            b[i] = if self.d[i] == 0.0 {
                0.0
            } else {
                b[i] / self.d[i]
            };
        }
        // L^T x = y, column by column from the end.
        for i in (0..n).rev() {
            let fi = self.first[i];
            let xi = b[i];
            for (k, l) in self.rows[i].iter().enumerate() {
                b[fi + k] -= l * xi;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_spd_tridiagonal() {
        let a = DMatrix::from_fn(5, 5, |i, j| match i.abs_diff(j) {
            0 => 2.0,
            1 => -1.0,
            _ => 0.0,
        });
        let f = EnvelopeLdl::new(&a);
        assert_eq!(f.zero_modes(), 0);
        let x_true = [1.0, -2.0, 3.0, 0.5, 4.0];
        let mut b: Vec<f64> = (0..5)
            .map(|i| (0..5).map(|j| a[(i, j)] * x_true[j]).sum())
            .collect();
        f.solve_mut(&mut b);
        for i in 0..5 {
            assert!((b[i] - x_true[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn counts_the_nullity_of_a_free_chain() {
        // A chain of springs without supports: one rigid translation.
        let a = DMatrix::from_fn(4, 4, |i, j| match (i.abs_diff(j), i, j) {
            (0, 0, _) | (0, 3, _) => 1.0,
            (0, _, _) => 2.0,
            (1, _, _) => -1.0,
            _ => 0.0,
        });
        assert_eq!(EnvelopeLdl::new(&a).zero_modes(), 1);
    }
}
