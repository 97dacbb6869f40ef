//! Envelope (skyline) LDL^T of a symmetric positive semi-definite matrix, with a rank test.
//!
//! FEM stiffnesses are banded under grid numbering (a row couples only to nodes one grid row
//! away), and the fill of an LDL^T stays inside each row's envelope, from its first nonzero to
//! the diagonal. Factoring only the envelope costs `O(n b^2)` instead of `O(n^3)`, which keeps
//! the rank check and static solves of fine meshes cheap.
//!
//! The envelope depends on the numbering: the grid numbers nodes along x first, so a long
//! pad (1600 x 2 squares) has a bandwidth of about 3 200 DOFs in its own order and 8 in the
//! other direction's. [`EnvelopeLdl::from_triplets`] therefore factors in a reverse
//! Cuthill-McKee order of the pattern ([`rcm`]), whichever way the mesh is long, and
//! [`EnvelopeLdl::solve_mut`] permutes in and out: the DOF numbering users see is unchanged.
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
    /// `perm[new] = old`: the order the factor is in (the identity for [`EnvelopeLdl::new`]).
    perm: Vec<usize>,
}

impl EnvelopeLdl {
    /// Factors the symmetric matrix `a` (only the lower triangle is read), in its own order.
    ///
    /// Panics if `a` is not square (programmer error).
    pub fn new(a: &DMatrix<f64>) -> EnvelopeLdl {
        assert!(a.is_square(), "LDL^T needs a square matrix");
        let n = a.nrows();
        let mut lower = Vec::new();
        for i in 0..n {
            for j in 0..=i {
                if a[(i, j)] != 0.0 {
                    lower.push((i, j, a[(i, j)]));
                }
            }
        }
        Self::factor(n, &lower, (0..n).collect())
    }

    /// Factors the symmetric `n x n` matrix with the entries `(row, col, value)` (both
    /// triangles or only the lower one: entries above the diagonal are ignored; duplicates
    /// add up) in the reverse Cuthill-McKee order of its pattern.
    ///
    /// Panics if an index is out of range (programmer error).
    pub fn from_triplets(n: usize, triplets: &[(usize, usize, f64)]) -> EnvelopeLdl {
        let perm = rcm(n, triplets);
        let mut iperm = vec![0; n];
        for (new, &old) in perm.iter().enumerate() {
            iperm[old] = new;
        }
        let lower: Vec<(usize, usize, f64)> = triplets
            .iter()
            .filter(|t| t.1 <= t.0)
            .map(|&(r, c, v)| {
                let (i, j) = (iperm[r], iperm[c]);
                (i.max(j), i.min(j), v)
            })
            .collect();
        Self::factor(n, &lower, perm)
    }

    /// Factors the lower triangle `lower` (`row >= col`, in the factor's order `perm`).
    fn factor(n: usize, lower: &[(usize, usize, f64)], perm: Vec<usize>) -> EnvelopeLdl {
        let mut diag = vec![0.0; n];
        let mut first: Vec<usize> = (0..n).collect();
        for &(i, j, v) in lower {
            if i == j {
                diag[i] += v;
            } else if v != 0.0 {
                first[i] = first[i].min(j);
            }
        }
        // Row i of the lower triangle, from first[i] to i - 1, as the right-hand side of its
        // row of L.
        let mut rows: Vec<Vec<f64>> = (0..n).map(|i| vec![0.0; i - first[i]]).collect();
        for &(i, j, v) in lower {
            if i != j && v != 0.0 {
                rows[i][j - first[i]] += v;
            }
        }
        let scale = diag.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let tol = ZERO_PIVOT * scale;
        let mut d = vec![0.0; n];
        let mut zero_modes = 0;
        for i in 0..n {
            let fi = first[i];
            let ai = std::mem::take(&mut rows[i]);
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
                let mut s = ai[j - fi];
                for k in k0..j {
                    s -= wi[k - fi] * lj[k - fj];
                }
                wi[j - fi] = s;
                li[j - fi] = s / d[j];
            }
            let mut di = diag[i];
            for k in 0..li.len() {
                di -= li[k] * wi[k];
            }
            if di <= tol {
                di = 0.0;
                zero_modes += 1;
            }
            d[i] = di;
            rows[i] = li;
        }
        EnvelopeLdl {
            first,
            rows,
            d,
            zero_modes,
            perm,
        }
    }

    /// The number of entries of the factor's envelope (the work of a solve).
    pub fn envelope_len(&self) -> usize {
        self.rows.iter().map(Vec::len).sum()
    }

    /// How many pivots were (numerically) zero: the nullity of a PSD matrix.
    pub fn zero_modes(&self) -> usize {
        self.zero_modes
    }

    /// The pivots D, in the factor's order.
    pub fn pivots(&self) -> &[f64] {
        &self.d
    }

    /// Solves `A x = b` in place. Only meaningful without zero modes; on a singular factor
    /// the zero-mode components are set to 0 (a particular, not the unique, solution).
    ///
    /// Panics if `b` has the wrong length (programmer error).
    pub fn solve_mut(&self, x: &mut [f64]) {
        let n = self.d.len();
        assert_eq!(x.len(), n, "right-hand side length");
        let mut b: Vec<f64> = self.perm.iter().map(|&old| x[old]).collect();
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
        for (&old, v) in self.perm.iter().zip(b) {
            x[old] = v;
        }
    }
}

/// Reverse Cuthill-McKee ordering of the symmetric pattern of `triplets` (`perm[new] = old`):
/// per connected component a breadth-first search from a pseudo-peripheral node (restarted
/// from a least-degree node of the last level while that deepens the level structure), each
/// level's nodes in the order of their parents and then by increasing degree; reversed.
/// `O(nnz log)` in all.
pub fn rcm(n: usize, triplets: &[(usize, usize, f64)]) -> Vec<usize> {
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(r, c, _) in triplets {
        if r != c {
            adj[r].push(c);
            adj[c].push(r);
        }
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    let deg: Vec<usize> = adj.iter().map(Vec::len).collect();
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut level = vec![usize::MAX; n];
    // Nodes by increasing degree, for the roots of new components.
    let mut by_degree: Vec<usize> = (0..n).collect();
    by_degree.sort_by_key(|&i| (deg[i], i));
    // A breadth-first search of `root`'s component: its nodes in Cuthill-McKee order and the
    // start of the last level. `level` is reset afterwards.
    let bfs = |root: usize, done: &[bool], level: &mut [usize]| -> (Vec<usize>, usize) {
        let mut q = vec![root];
        level[root] = 0;
        let (mut lo, mut last) = (0, 0);
        while lo < q.len() {
            let hi = q.len();
            last = lo;
            for k in lo..hi {
                let v = q[k];
                let start = q.len();
                for &w in &adj[v] {
                    if !done[w] && level[w] == usize::MAX {
                        level[w] = level[v] + 1;
                        q.push(w);
                    }
                }
                q[start..].sort_by_key(|&w| (deg[w], w));
            }
            lo = hi;
        }
        for &v in &q {
            level[v] = usize::MAX;
        }
        (q, last)
    };
    for &start in &by_degree {
        if done[start] {
            continue;
        }
        let (mut best, mut last) = bfs(start, &done, &mut level);
        let mut depth = levels(&best, &adj, &done);
        for _ in 0..8 {
            let cand = best[last..]
                .iter()
                .copied()
                .min_by_key(|&v| (deg[v], v))
                .unwrap_or(start);
            let (q, l) = bfs(cand, &done, &mut level);
            let d = levels(&q, &adj, &done);
            if d > depth {
                (best, last, depth) = (q, l, d);
            } else {
                break;
            }
        }
        for &v in &best {
            done[v] = true;
        }
        order.extend(best);
    }
    order.reverse();
    order
}

/// The number of levels of a Cuthill-McKee numbering `q` of one component (its eccentricity
/// from `q[0]`, plus one).
fn levels(q: &[usize], adj: &[Vec<usize>], done: &[bool]) -> usize {
    let mut lev = std::collections::HashMap::with_capacity(q.len());
    lev.insert(q[0], 0usize);
    let mut depth = 0;
    for &v in q {
        let lv = lev[&v];
        depth = depth.max(lv);
        for &w in &adj[v] {
            if !done[w] {
                lev.entry(w).or_insert(lv + 1);
            }
        }
    }
    depth + 1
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

    #[test]
    fn rcm_order_gives_the_same_solution_and_a_small_envelope() {
        // A long grid Laplacian (100 x 3 nodes, x fastest) plus the identity: in its own order
        // the envelope spans 100 columns in each row past the first row of nodes (67 a row on
        // average); in RCM order about 3.
        let (nx, ny) = (100, 3);
        let n = nx * ny;
        let mut t = Vec::new();
        for y in 0..ny {
            for x in 0..nx {
                let i = y * nx + x;
                t.push((i, i, 5.0));
                if x + 1 < nx {
                    t.extend([(i, i + 1, -1.0), (i + 1, i, -1.0)]);
                }
                if y + 1 < ny {
                    t.extend([(i, i + nx, -1.0), (i + nx, i, -1.0)]);
                }
            }
        }
        let dense = DMatrix::from_fn(n, n, |r, c| {
            t.iter().filter(|e| (e.0, e.1) == (r, c)).map(|e| e.2).sum()
        });
        let natural = EnvelopeLdl::new(&dense);
        let ordered = EnvelopeLdl::from_triplets(n, &t);
        assert!(
            natural.envelope_len() > 60 * n,
            "{}",
            natural.envelope_len()
        );
        assert!(ordered.envelope_len() < 5 * n, "{}", ordered.envelope_len());
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| dense[(i, j)] * x_true[j]).sum())
            .collect();
        for f in [&natural, &ordered] {
            let mut x = b.clone();
            f.solve_mut(&mut x);
            for i in 0..n {
                assert!((x[i] - x_true[i]).abs() < 1e-12);
            }
        }
    }
}
