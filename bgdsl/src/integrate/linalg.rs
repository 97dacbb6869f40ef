//! Small linear algebra on slices, without allocation.
//!
//! The implicit methods and `exact` need an LU factorization with partial pivoting, solves and
//! matrix products. The scenes are small (56 states for the paper's pad), so dense kernels on
//! caller-provided slices serve `exact` and the `3n x 3n` system of `radau5`.
//!
//! The iteration matrices `d I - s J` of the Rosenbrock, ESDIRK and implicit methods go through
//! a [`Factorization`] instead: bond-graph Jacobians are sparse (the pad's has 286 nonzeros in
//! 56 x 56) and, once the states are renumbered by reverse Cuthill-McKee ([`rcm`]), banded with
//! a bandwidth near 10. A banded LU then costs `O(n kl (kl + ku))` instead of `O(n^3)`, and
//! assembling the matrix straight from the sparse values costs `O(nnz)` instead of `O(n^2)`.
//! The ordering depends only on the Jacobian's pattern, so it is computed once per integration;
//! when the band would not pay, the factorization stays dense in the System's own order.

use crate::Real;

/// Writes the dense `n x n` row-major matrix with the sparse entries `(rows[k], cols[k],
/// vals[k])`; duplicated positions add up, as in a COO matrix.
pub(crate) fn scatter(n: usize, rows: &[usize], cols: &[usize], vals: &[f64], dense: &mut [f64]) {
    dense.fill(0.0);
    for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
        dense[r * n + c] += v;
    }
}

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

/// Marks a node the breadth-first search has not reached.
const UNSEEN: usize = usize::MAX;

/// Reverse Cuthill-McKee ordering of the symmetrised pattern of `I + J`, where `J` has the
/// structural nonzeros `(rows[k], cols[k])`: `perm[new] = old`.
///
/// Each connected component is numbered by a breadth-first search from a pseudo-peripheral
/// node (George and Liu's iteration: restart from a least-degree node of the last level while
/// that deepens the level structure), each level in the order of its parents and then by
/// increasing degree; the whole numbering is then reversed. The degree is the number of
/// off-diagonal pattern entries in a node's row and column, so a symmetric pattern counts
/// each neighbour twice; that changes no comparison.
///
/// The searches walk an adjacency list that is built first in `adj`, which needs
/// [`rcm_adjacency_len`] entries: the library's workspaces are `f64`, so the indices are kept
/// as `f64` bit patterns (`f64::from_bits`, never used as numbers). So each search costs
/// `O(nnz)`, and the whole
/// ordering a few microseconds for the pad, once per integration. `deg`, `lev` and `par` are
/// scratch vectors of `n` entries.
#[allow(clippy::too_many_arguments)]
pub(crate) fn rcm(
    n: usize,
    rows: &[usize],
    cols: &[usize],
    perm: &mut [usize],
    deg: &mut [usize],
    lev: &mut [usize],
    par: &mut [usize],
    adj: &mut [f64],
) {
    let (perm, deg, lev, par) = (&mut perm[..n], &mut deg[..n], &mut lev[..n], &mut par[..n]);
    deg.fill(0);
    for (&r, &c) in rows.iter().zip(cols) {
        if r != c {
            deg[r] += 1;
            deg[c] += 1;
        }
    }
    // `adj[..=n]` are the offsets of the lists in `adj[n + 1..]`; `lev` is the fill cursor.
    let adj = &mut adj[..rcm_adjacency_len(n, rows, cols)];
    let (off, list) = adj.split_at_mut(n + 1);
    let mut sum = 0;
    for i in 0..n {
        off[i] = f64::from_bits(sum as u64);
        lev[i] = sum;
        sum += deg[i];
    }
    off[n] = f64::from_bits(sum as u64);
    for (&r, &c) in rows.iter().zip(cols) {
        if r != c {
            list[lev[r]] = f64::from_bits(c as u64);
            lev[r] += 1;
            list[lev[c]] = f64::from_bits(r as u64);
            lev[c] += 1;
        }
    }
    let adj = Adjacency { off, list };
    // `lev` stays set for numbered nodes, so it also marks what is done; a search from a new
    // component never reaches them.
    lev.fill(UNSEEN);
    let mut start = 0;
    while start < n {
        let mut root = UNSEEN;
        for i in 0..n {
            if lev[i] == UNSEEN && (root == UNSEEN || deg[i] < deg[root]) {
                root = i;
            }
        }
        let (mut end, mut last, mut depth) = bfs(root, start, &adj, deg, lev, par, perm);
        loop {
            // The least-degree node of the last level is the next candidate root.
            let cand = perm[last..end]
                .iter()
                .copied()
                .min_by_key(|&v| deg[v])
                .unwrap_or(root);
            clear(&perm[start..end], lev);
            let (e, l, d) = bfs(cand, start, &adj, deg, lev, par, perm);
            if d > depth {
                (root, end, last, depth) = (cand, e, l, d);
            } else {
                // Keep the better search, the one from `root`.
                clear(&perm[start..e], lev);
                let (e, _, _) = bfs(root, start, &adj, deg, lev, par, perm);
                end = e;
                break;
            }
        }
        start = end;
    }
    perm.reverse();
}

/// The entries of the adjacency list that [`rcm`] builds: `n + 1` offsets and two per
/// off-diagonal pattern entry.
pub(crate) fn rcm_adjacency_len(n: usize, rows: &[usize], cols: &[usize]) -> usize {
    n + 1 + 2 * rows.iter().zip(cols).filter(|(r, c)| r != c).count()
}

/// The symmetrised pattern as adjacency lists: node `i`'s neighbours are
/// `list[off[i] .. off[i + 1]]`.
struct Adjacency<'a> {
    off: &'a [f64],
    list: &'a [f64],
}

impl Adjacency<'_> {
    fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let (a, b) = (
            self.off[i].to_bits() as usize,
            self.off[i + 1].to_bits() as usize,
        );
        self.list[a..b].iter().map(|&v| v.to_bits() as usize)
    }
}

fn clear(nodes: &[usize], lev: &mut [usize]) {
    for &v in nodes {
        lev[v] = UNSEEN;
    }
}

/// A Cuthill-McKee search of `root`'s component, numbered into `queue[start..]`. Returns the
/// end of the numbering, the start of the last level and the number of levels less one.
fn bfs(
    root: usize,
    start: usize,
    adj: &Adjacency<'_>,
    deg: &[usize],
    lev: &mut [usize],
    par: &mut [usize],
    queue: &mut [usize],
) -> (usize, usize, usize) {
    // For numbered nodes `par` holds their position; for nodes of the level being built, the
    // least position of a parent, which orders the level. The level's nodes are expanded in
    // the order of their positions, so the first parent to reach a node is its least.
    queue[start] = root;
    lev[root] = 0;
    par[root] = start;
    let (mut lo, mut hi, mut depth) = (start, start + 1, 0);
    loop {
        let mut next = hi;
        for q in lo..hi {
            let a = queue[q];
            for b in adj.neighbours(a) {
                if lev[b] == UNSEEN {
                    lev[b] = depth + 1;
                    par[b] = q;
                    queue[next] = b;
                    next += 1;
                }
            }
        }
        if next == hi {
            return (hi, lo, depth);
        }
        // Insertion sort by (parent, degree, index): levels are short.
        let level = &mut queue[hi..next];
        for i in 1..level.len() {
            let v = level[i];
            let key = (par[v], deg[v], v);
            let mut j = i;
            while j > 0 && (par[level[j - 1]], deg[level[j - 1]], level[j - 1]) > key {
                level[j] = level[j - 1];
                j -= 1;
            }
            level[j] = v;
        }
        for (k, &v) in level.iter().enumerate() {
            par[v] = hi + k;
        }
        (lo, hi, depth) = (hi, next, depth + 1);
    }
}

/// The row order of a band factorization of the `n x n` pattern `(rows, cols)`: the System's
/// own order, or RCM's when its adjacency list fits in `a` (when it does not, the pattern is
/// far too dense for a band to pay anyway), whichever gives the smaller band `kl (kl + ku)`
/// (RCM minimises the symmetrised profile; the own order can still be better). Writes the
/// order to `perm` (new -> old) and `iperm` (old -> new) and returns its bandwidths; `piv`,
/// `lext` (at least `n` each) and `a` are RCM's scratch.
fn band_order(
    n: usize,
    rows: &[usize],
    cols: &[usize],
    perm: &mut [usize],
    iperm: &mut [usize],
    piv: &mut [usize],
    lext: &mut [usize],
    a: &mut [f64],
) -> (usize, usize) {
    for (i, p) in perm[..n].iter_mut().enumerate() {
        *p = i;
    }
    let (kl0, ku0) = bandwidths(rows, cols, perm);
    let (mut kl, mut ku) = (n, n);
    if rcm_adjacency_len(n, rows, cols) <= a.len() {
        rcm(n, rows, cols, perm, piv, iperm, lext, a);
        for (new, &old) in perm[..n].iter().enumerate() {
            iperm[old] = new;
        }
        (kl, ku) = bandwidths(rows, cols, iperm);
    }
    if kl0 * (kl0 + ku0) <= kl * (kl + ku) {
        (kl, ku) = (kl0, ku0);
        for i in 0..n {
            perm[i] = i;
            iperm[i] = i;
        }
    }
    (kl, ku)
}

/// The lower and upper bandwidths `(kl, ku)` of the pattern `(rows, cols)` after the
/// renumbering `iperm[old] = new`.
pub(crate) fn bandwidths(rows: &[usize], cols: &[usize], iperm: &[usize]) -> (usize, usize) {
    let (mut kl, mut ku) = (0, 0);
    for (&r, &c) in rows.iter().zip(cols) {
        let (i, j) = (iperm[r], iperm[c]);
        if i > j {
            kl = kl.max(i - j);
        } else {
            ku = ku.max(j - i);
        }
    }
    (kl, ku)
}

/// Rows of the band storage of an `n x n` matrix with bandwidths `kl, ku` that
/// [`band_factor`] needs: `2 kl + ku + 1` as LAPACK's `gbtrf` (the `kl` extra superdiagonals
/// take the fill of row interchanges), and one more row that stays zero, for the paired
/// updates of [`band_solve`].
pub(crate) const fn band_rows(kl: usize, ku: usize) -> usize {
    2 * kl + ku + 2
}

/// The index of entry `(i, j)` in band storage: column-major, `ldab = band_rows(kl, ku)` rows
/// per column, the diagonal in row `kl + ku`.
#[inline]
pub(crate) const fn band_index(ldab: usize, kv: usize, i: usize, j: usize) -> usize {
    j * ldab + kv + i - j
}

/// Banded LU factorization with partial pivoting in place (LAPACK's `gbtf2`): `ab` holds the
/// matrix in band storage ([`band_index`], the top `kl` rows zero), and afterwards `U` (with
/// `kl + ku` superdiagonals) and the multipliers of `L`; row `k` was swapped with `piv[k]`.
/// Returns `false` when a pivot is zero or not finite. The reciprocals of the diagonal of `U`
/// go to `dinv`, and zeros take their place in `ab`.
///
/// The band is rarely full: RCM keeps the profile below the bandwidth and pivots are rare
/// when `d I` dominates. So `lext[j]` gets the number of multipliers in column `j` of `L` up
/// to its last nonzero, and `uext[j]` the number of entries of column `j` of `U` above the
/// diagonal from its first nonzero; the elimination and [`band_solve`] skip the rest.
pub(crate) fn band_factor(
    n: usize,
    kl: usize,
    ku: usize,
    ab: &mut [f64],
    piv: &mut [usize],
    lext: &mut [usize],
    uext: &mut [usize],
    dinv: &mut [f64],
) -> bool {
    let ldab = band_rows(kl, ku);
    let kv = kl + ku;
    let ab = &mut ab[..ldab * n];
    // The last column that the pivots so far have made nonzero in the rows being eliminated.
    let mut ju = 0;
    for j in 0..n {
        let km = kl.min(n - 1 - j);
        let colj = &ab[j * ldab + kv..j * ldab + kv + km + 1];
        let mut jp = 0;
        let mut max = colj[0].abs();
        for (r, v) in colj.iter().enumerate().skip(1) {
            if v.abs() > max {
                max = v.abs();
                jp = r;
            }
        }
        piv[j] = j + jp;
        if max == 0.0 || !max.is_finite() {
            return false;
        }
        ju = ju.max((j + ku + jp).min(n - 1));
        if jp != 0 {
            for c in j..=ju {
                ab.swap(band_index(ldab, kv, j, c), band_index(ldab, kv, j + jp, c));
            }
        }
        lext[j] = 0;
        if km > 0 {
            let (left, right) = ab.split_at_mut((j + 1) * ldab);
            let colj = &mut left[j * ldab + kv..j * ldab + kv + km + 1];
            let inv = 1.0 / colj[0];
            let l = &mut colj[1..];
            for x in l.iter_mut() {
                *x *= inv;
            }
            let km = l.iter().rposition(|&x| x != 0.0).map_or(0, |p| p + 1);
            lext[j] = km;
            let l = &l[..km];
            for c in j + 1..=ju {
                let col = &mut right[(c - j - 1) * ldab..(c - j) * ldab];
                let top = kv + j - c;
                let akc = col[top];
                if akc != 0.0 {
                    for (x, li) in col[top + 1..top + 1 + km].iter_mut().zip(l) {
                        *x -= li * akc;
                    }
                }
            }
        }
    }
    for (j, (u, di)) in uext[..n].iter_mut().zip(&mut dinv[..n]).enumerate() {
        let col = &mut ab[j * ldab..j * ldab + kv + 1];
        *u = col[..kv]
            .iter()
            .position(|&x| x != 0.0)
            .map_or(0, |p| kv - p);
        // The solve multiplies by the reciprocal: a division on its critical path would cost
        // a third of its time.
        *di = 1.0 / col[kv];
        col[kv] = 0.0;
    }
    true
}

/// `y -= a x` by aligned pairs: `y` starts at an even index of the right-hand side and has
/// an even length. Consecutive columns of the band solve update windows shifted by one entry;
/// two-entry vector loads that straddle two earlier two-entry stores cannot take their data
/// from the store buffer and stall, so every access to the right-hand side's entries within
/// a sweep stays on the same pairs.
#[inline]
fn sub_pairs(a: f64, x: &[f64], y: &mut [f64]) {
    for (y, x) in y.chunks_exact_mut(2).zip(x.chunks_exact(2)) {
        y[0] -= x[0] * a;
        y[1] -= x[1] * a;
    }
}

/// Solves `A x = b` in place with the factors of [`band_factor`] (LAPACK's `gbtrs`). `b`
/// has [`band_solve_len`] entries: the right-hand side and two of padding.
///
/// Each column's update runs over aligned pairs of `b` ([`sub_pairs`]): it is widened to an
/// even start and an even end with the zeros that the band holds there (the zeroed diagonal,
/// the entries above `U`'s extent or the band's last row).
#[allow(clippy::too_many_arguments)]
pub(crate) fn band_solve(
    n: usize,
    kl: usize,
    ku: usize,
    ab: &[f64],
    piv: &[usize],
    lext: &[usize],
    uext: &[usize],
    dinv: &[f64],
    b: &mut [f64],
) {
    let ldab = band_rows(kl, ku);
    let kv = kl + ku;
    let b = &mut b[..band_solve_len(n)];
    let ab = &ab[..ldab * n];
    if kl > 0 {
        for j in 0..n {
            let p = piv[j];
            if p != j {
                b.swap(j, p);
            }
            let lm = lext[j];
            if lm == 0 {
                continue;
            }
            let bj = b[j];
            // Rows `s .. e` of column `j`: `L`'s multipliers, after the zeroed diagonal when
            // `j` is even, and a zero of the band's last row when needed.
            let s = (j + 1) & !1;
            let e = (j + 2 + lm) & !1;
            let base = j * ldab + kv + s - j;
            sub_pairs(bj, &ab[base..base + e - s], &mut b[s..e]);
        }
    }
    for j in (0..n).rev() {
        let bj = b[j] * dinv[j];
        let um = uext[j];
        if um > 0 {
            // Rows `s .. e`: `U`'s column from an even row down to the zeroed diagonal when
            // `j` is odd.
            let s = (j - um) & !1;
            let e = (j + 1) & !1;
            let base = j * ldab + kv + s - j;
            sub_pairs(bj, &ab[base..base + e - s], &mut b[s..e]);
        }
        b[j] = bj;
    }
}

/// The length of the right-hand side of [`band_solve`] for `n` unknowns.
pub(crate) const fn band_solve_len(n: usize) -> usize {
    n + 2
}

/// The storage a [`Factorization`] chose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Layout {
    /// Dense row-major `n x n` in the System's order, factored by [`lu_factor`].
    Dense,
    /// Band storage in the RCM order, factored by [`band_factor`].
    Banded { kl: usize, ku: usize },
}

/// Whether to let the pattern decide the storage or to force one (tests compare the two).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Choice {
    Auto,
    Dense,
}

/// The LU factorization of an iteration matrix `d I - s J` whose `J` has a fixed sparse
/// pattern, banded after an RCM renumbering when that pays and dense otherwise.
///
/// The renumbering and the choice are made once, in [`Factorization::new`], from the pattern.
/// Banded storage is chosen when the band factorization's work `n kl (kl + ku)` is below
/// `n^3 / 6` (about a quarter of the dense LU's) and the band, with its fill rows, the
/// reciprocal diagonal and the padded vector for permuting right-hand sides, fits in the `n^2`
/// entries the dense matrix would take; so the workspace is the same either way.
pub(crate) struct Factorization<'w> {
    n: usize,
    layout: Layout,
    /// `n^2` entries: the dense matrix, or the band followed by `U`'s reciprocal diagonal and
    /// the right-hand side of [`band_solve`].
    a: &'w mut [f64],
    piv: &'w mut [usize],
    /// `perm[new] = old` and `iperm[old] = new` (banded only).
    perm: &'w mut [usize],
    iperm: &'w mut [usize],
    /// The extents of `L`'s and `U`'s columns (banded only, see [`band_factor`]).
    lext: &'w mut [usize],
    uext: &'w mut [usize],
}

impl<'w> Factorization<'w> {
    /// `f64` entries [`Factorization::new`] takes.
    pub const fn workspace_len(n: usize) -> usize {
        n * n
    }

    /// `usize` entries [`Factorization::new`] takes: pivots, the permutation both ways, and
    /// the column extents of the band factors (which are RCM's scratch before).
    pub const fn index_workspace_len(n: usize) -> usize {
        5 * n
    }

    /// Chooses the storage for the pattern `(rows, cols)` of `J` (the diagonal of `d I` is
    /// implied). `a` needs [`Factorization::workspace_len`] entries and `iwork`
    /// [`Factorization::index_workspace_len`].
    pub fn new(
        n: usize,
        rows: &[usize],
        cols: &[usize],
        choice: Choice,
        a: &'w mut [f64],
        iwork: &'w mut [usize],
    ) -> Self {
        let (piv, rest) = iwork[..5 * n].split_at_mut(n);
        let (perm, rest) = rest.split_at_mut(n);
        let (iperm, rest) = rest.split_at_mut(n);
        let (lext, uext) = rest.split_at_mut(n);
        let mut f = Factorization {
            n,
            layout: Layout::Dense,
            a: &mut a[..n * n],
            piv,
            perm,
            iperm,
            lext,
            uext,
        };
        if choice == Choice::Dense || n < 4 {
            return f;
        }
        let (kl, ku) = band_order(n, rows, cols, f.perm, f.iperm, f.piv, f.lext, f.a);
        let pays = 6 * kl * (kl + ku) < n * n;
        let fits = (band_rows(kl, ku) + 1) * n + band_solve_len(n) <= n * n;
        if pays && fits {
            f.layout = Layout::Banded { kl, ku };
        }

        f
    }

    /// The storage chosen.
    #[cfg(test)]
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Assembles `d I - s J` from the sparse values `vals` of `J` (in the order of `rows`,
    /// `cols`) and factors it. Returns `false` when it is singular to working precision or not
    /// finite.
    pub fn factor(&mut self, d: f64, s: f64, rows: &[usize], cols: &[usize], vals: &[f64]) -> bool {
        let n = self.n;
        match self.layout {
            Layout::Dense => {
                self.a.fill(0.0);
                for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
                    self.a[r * n + c] -= s * v;
                }
                for i in 0..n {
                    self.a[i * n + i] += d;
                }
                lu_factor(n, self.a, self.piv)
            }
            Layout::Banded { kl, ku } => {
                let ldab = band_rows(kl, ku);
                let kv = kl + ku;
                let (ab, rest) = self.a.split_at_mut(ldab * n);
                ab.fill(0.0);
                for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
                    let (i, j) = (self.iperm[r], self.iperm[c]);
                    ab[band_index(ldab, kv, i, j)] -= s * v;
                }
                for j in 0..n {
                    ab[band_index(ldab, kv, j, j)] += d;
                }
                band_factor(
                    n,
                    kl,
                    ku,
                    ab,
                    self.piv,
                    self.lext,
                    self.uext,
                    &mut rest[..n],
                )
            }
        }
    }

    /// Solves `(d I - s J) x = b` in place with the last successful [`Factorization::factor`].
    pub fn solve(&mut self, b: &mut [f64]) {
        let n = self.n;
        match self.layout {
            Layout::Dense => lu_solve(n, self.a, self.piv, b),
            Layout::Banded { kl, ku } => {
                let (ab, rest) = self.a.split_at_mut(band_rows(kl, ku) * n);
                let (dinv, tmp) = rest.split_at_mut(n);
                let tmp = &mut tmp[..band_solve_len(n)];
                for (t, &old) in tmp.iter_mut().zip(self.perm.iter()) {
                    *t = b[old];
                }
                band_solve(n, kl, ku, ab, self.piv, self.lext, self.uext, dinv, tmp);
                for (&t, &old) in tmp.iter().zip(self.perm.iter()) {
                    b[old] = t;
                }
            }
        }
    }
}

/// The LU factorization of a block iteration matrix `D (x) I - S (x) J` of size `b n`, for
/// `b x b` coefficient matrices `D`, `S` and a Jacobian `J` with a fixed sparse pattern: the
/// `3n x 3n` system `I - h (A (x) J)` of the Radau IIA method, for one.
///
/// As [`Factorization`], it is banded when that pays: the states are renumbered by RCM on
/// `J`'s pattern and the `b` unknowns of each state interleaved (unknown `(i, p)`, block `i`
/// of state `p`, goes to `b iperm[p] + i`), so bandwidths `kl, ku` of `J` become
/// `b kl + b - 1` and `b ku + b - 1`, and the work `O(b^3 n kl (kl + ku))` instead of
/// `O(b^3 n^3)`. Dense storage keeps the caller's block-major order (`i n + p`), so it needs no
/// scratch for permuting right-hand sides.
pub(crate) struct KronFactorization<'w> {
    n: usize,
    b: usize,
    layout: Layout,
    /// `(b n)^2` entries: the dense matrix, or the band followed by `U`'s reciprocal diagonal
    /// and the permuted right-hand side.
    a: &'w mut [f64],
    /// `b n` pivots.
    piv: &'w mut [usize],
    /// `perm[new] = old` and `iperm[old] = new` over the `n` states (banded only).
    perm: &'w mut [usize],
    iperm: &'w mut [usize],
    /// `b n` extents of `L`'s and `U`'s columns (banded only).
    lext: &'w mut [usize],
    uext: &'w mut [usize],
}

impl<'w> KronFactorization<'w> {
    /// `f64` entries [`KronFactorization::new`] takes.
    pub const fn workspace_len(n: usize, b: usize) -> usize {
        (b * n) * (b * n)
    }

    /// `usize` entries [`KronFactorization::new`] takes.
    pub const fn index_workspace_len(n: usize, b: usize) -> usize {
        3 * b * n + 2 * n
    }

    /// Chooses the storage for `b` blocks over the pattern `(rows, cols)` of `J` (the
    /// diagonal blocks `D (x) I` are implied).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        b: usize,
        rows: &[usize],
        cols: &[usize],
        choice: Choice,
        a: &'w mut [f64],
        iwork: &'w mut [usize],
    ) -> Self {
        let nb = b * n;
        let (piv, rest) = iwork[..Self::index_workspace_len(n, b)].split_at_mut(nb);
        let (perm, rest) = rest.split_at_mut(n);
        let (iperm, rest) = rest.split_at_mut(n);
        let (lext, uext) = rest.split_at_mut(nb);
        let mut f = KronFactorization {
            n,
            b,
            layout: Layout::Dense,
            a: &mut a[..nb * nb],
            piv,
            perm,
            iperm,
            lext,
            uext,
        };
        if choice == Choice::Dense || nb < 4 {
            return f;
        }
        let (kl, ku) = band_order(n, rows, cols, f.perm, f.iperm, f.piv, f.lext, f.a);
        let (kl, ku) = (b * kl + b - 1, b * ku + b - 1);
        let pays = 6 * kl * (kl + ku) < nb * nb;
        let fits = (band_rows(kl, ku) + 1) * nb + band_solve_len(nb) <= nb * nb;
        if pays && fits {
            f.layout = Layout::Banded { kl, ku };
        }
        f
    }

    /// The storage chosen.
    #[cfg(test)]
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Assembles `D (x) I - S (x) J` (`D`, `S` row-major `b x b`) from the sparse values
    /// `vals` of `J` and factors it. Returns `false` when it is singular to working precision
    /// or not finite.
    pub fn factor(
        &mut self,
        d: &[f64],
        s: &[f64],
        rows: &[usize],
        cols: &[usize],
        vals: &[f64],
    ) -> bool {
        let (n, b) = (self.n, self.b);
        let nb = n * b;
        match self.layout {
            Layout::Dense => {
                let a = &mut *self.a;
                a.fill(0.0);
                for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
                    for i in 0..b {
                        for j in 0..b {
                            a[(i * n + r) * nb + j * n + c] -= s[i * b + j] * v;
                        }
                    }
                }
                for p in 0..n {
                    for i in 0..b {
                        for j in 0..b {
                            a[(i * n + p) * nb + j * n + p] += d[i * b + j];
                        }
                    }
                }
                lu_factor(nb, a, self.piv)
            }
            Layout::Banded { kl, ku } => {
                let ldab = band_rows(kl, ku);
                let kv = kl + ku;
                let (ab, rest) = self.a.split_at_mut(ldab * nb);
                ab.fill(0.0);
                for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
                    let (pr, pc) = (b * self.iperm[r], b * self.iperm[c]);
                    for i in 0..b {
                        for j in 0..b {
                            ab[band_index(ldab, kv, pr + i, pc + j)] -= s[i * b + j] * v;
                        }
                    }
                }
                for p in 0..n {
                    for i in 0..b {
                        for j in 0..b {
                            ab[band_index(ldab, kv, b * p + i, b * p + j)] += d[i * b + j];
                        }
                    }
                }
                band_factor(
                    nb,
                    kl,
                    ku,
                    ab,
                    self.piv,
                    self.lext,
                    self.uext,
                    &mut rest[..nb],
                )
            }
        }
    }

    /// Solves the system in place for `x` in block-major order (entry `i n + p`: block `i`,
    /// state `p`), with the last successful [`KronFactorization::factor`].
    pub fn solve(&mut self, x: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let nb = n * b;
        match self.layout {
            Layout::Dense => lu_solve(nb, self.a, self.piv, x),
            Layout::Banded { kl, ku } => {
                let (ab, rest) = self.a.split_at_mut(band_rows(kl, ku) * nb);
                let (dinv, tmp) = rest.split_at_mut(nb);
                let tmp = &mut tmp[..band_solve_len(nb)];
                for (new, &old) in self.perm.iter().enumerate() {
                    for i in 0..b {
                        tmp[b * new + i] = x[i * n + old];
                    }
                }
                band_solve(nb, kl, ku, ab, self.piv, self.lext, self.uext, dinv, tmp);
                for (new, &old) in self.perm.iter().enumerate() {
                    for i in 0..b {
                        x[i * n + old] = tmp[b * new + i];
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_pivoting_system() {
        // The (0, 0) entry is zero, so the factorization must pivot.
        let mut a = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let orig = a;
        let mut piv = [0; 3];
        assert!(lu_factor(3, &mut a, &mut piv));
        let x = [1.0, -2.0, 3.0];
        let mut b = [0.0; 3];
        matvec(3, &orig, &x, &mut b);
        lu_solve(3, &a, &piv, &mut b);
        for (bi, xi) in b.iter().zip(x) {
            assert!((bi - xi).abs() < 1e-14);
        }
    }

    #[test]
    fn singular_matrix_is_reported() {
        let mut a = [1.0, 2.0, 2.0, 4.0];
        let mut piv = [0; 2];
        assert!(!lu_factor(2, &mut a, &mut piv));
    }

    extern crate std;
    use std::vec;
    use std::vec::Vec;

    /// A seeded generator in `[-1, 1)`.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
        fn index(&mut self, n: usize) -> usize {
            ((self.next() + 1.0) * 0.5 * n as f64) as usize % n
        }
    }

    fn scramble(n: usize, rng: &mut Lcg) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            p.swap(i, rng.index(i + 1));
        }
        p
    }

    /// The pattern of an `nx x ny` grid Laplacian (5-point stencil, with the diagonal), its
    /// nodes renamed by `sigma`.
    fn grid(nx: usize, ny: usize, sigma: &[usize]) -> (Vec<usize>, Vec<usize>) {
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        for y in 0..ny {
            for x in 0..nx {
                let i = y * nx + x;
                let mut add = |j: usize| {
                    rows.push(sigma[i]);
                    cols.push(sigma[j]);
                };
                add(i);
                if x > 0 {
                    add(i - 1);
                }
                if x + 1 < nx {
                    add(i + 1);
                }
                if y > 0 {
                    add(i - nx);
                }
                if y + 1 < ny {
                    add(i + nx);
                }
            }
        }
        (rows, cols)
    }

    fn rcm_bandwidths(n: usize, rows: &[usize], cols: &[usize]) -> (usize, usize) {
        let mut perm = vec![0; n];
        let (mut a, mut b, mut c) = (vec![0; n], vec![0; n], vec![0; n]);
        let mut adj = vec![0.0; rcm_adjacency_len(n, rows, cols)];
        rcm(n, rows, cols, &mut perm, &mut a, &mut b, &mut c, &mut adj);
        let mut iperm = vec![usize::MAX; n];
        for (new, &old) in perm.iter().enumerate() {
            iperm[old] = new;
        }
        assert!(iperm.iter().all(|&i| i < n), "RCM returns a permutation");
        bandwidths(rows, cols, &iperm)
    }

    #[test]
    fn rcm_recovers_the_band_of_scrambled_patterns() {
        let mut rng = Lcg(7);
        // A path (tridiagonal): bandwidth 1 after RCM.
        let n = 50;
        let sigma = scramble(n, &mut rng);
        let (rows, cols) = grid(n, 1, &sigma);
        let identity: Vec<usize> = (0..n).collect();
        assert!(bandwidths(&rows, &cols, &identity).0 > 10, "scrambled");
        assert_eq!(rcm_bandwidths(n, &rows, &cols), (1, 1));
        // A 6 x 9 grid: the natural order has bandwidth 6, and RCM finds no worse.
        let n = 54;
        let sigma = scramble(n, &mut rng);
        let (rows, cols) = grid(6, 9, &sigma);
        let (kl, ku) = rcm_bandwidths(n, &rows, &cols);
        assert_eq!(kl, ku);
        assert!(kl <= 6, "bandwidth {kl}");
        // Two components and an isolated node.
        let (mut rows, mut cols) = grid(5, 1, &[0, 2, 4, 6, 8]);
        let (r2, c2) = grid(4, 1, &[1, 3, 5, 7]);
        rows.extend(r2);
        cols.extend(c2);
        assert_eq!(rcm_bandwidths(10, &rows, &cols), (1, 1));
    }

    /// A well-conditioned random `n x n` matrix with bandwidths `kl, ku` that needs pivoting:
    /// a diagonally dominant band matrix of bandwidths `kl - 1, ku - 1` with rows `2m` and
    /// `2m + 1` swapped (unswapped when `kl` or `ku` is 0); as (row, col, value).
    fn random_band(n: usize, kl: usize, ku: usize, rng: &mut Lcg) -> Vec<(usize, usize, f64)> {
        let swap = kl > 0 && ku > 0;
        let (bl, bu) = if swap { (kl - 1, ku - 1) } else { (kl, ku) };
        let mut e = Vec::new();
        for i in 0..n {
            let row = if swap && i + 1 - i % 2 * 2 < n {
                i + 1 - i % 2 * 2
            } else {
                i
            };
            for j in i.saturating_sub(bl)..(i + bu + 1).min(n) {
                let v = if i == j {
                    2.0 * (bl + bu + 1) as f64
                } else {
                    rng.next()
                };
                e.push((row, j, v));
            }
        }
        e
    }

    #[test]
    fn band_lu_matches_dense_lu_with_pivoting() {
        let mut rng = Lcg(42);
        for &(n, kl, ku) in &[(40, 3, 2), (40, 1, 5), (33, 0, 4), (25, 6, 1), (8, 7, 7)] {
            let e = random_band(n, kl, ku, &mut rng);
            let mut dense = vec![0.0; n * n];
            let ldab = band_rows(kl, ku);
            let mut ab = vec![0.0; ldab * n];
            for &(i, j, v) in &e {
                dense[i * n + j] = v;
                ab[band_index(ldab, kl + ku, i, j)] = v;
            }
            let x: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            let mut b = vec![0.0; n];
            matvec(n, &dense, &x, &mut b);
            let mut bd = b.clone();
            let mut piv = vec![0; n];
            let (mut lext, mut uext) = (vec![0; n], vec![0; n]);
            let mut dinv = vec![0.0; n];
            assert!(band_factor(
                n, kl, ku, &mut ab, &mut piv, &mut lext, &mut uext, &mut dinv
            ));
            if kl > 0 {
                assert!(piv.iter().enumerate().any(|(k, &p)| p != k), "pivoted");
            }
            let mut bp = vec![0.0; band_solve_len(n)];
            bp[..n].copy_from_slice(&b);
            band_solve(n, kl, ku, &ab, &piv, &lext, &uext, &dinv, &mut bp);
            b.copy_from_slice(&bp[..n]);
            let mut dpiv = vec![0; n];
            assert!(lu_factor(n, &mut dense, &mut dpiv));
            lu_solve(n, &dense, &dpiv, &mut bd);
            let scale = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!(
                    (b[i] - bd[i]).abs() <= 1e-12 * scale,
                    "n {n} kl {kl} ku {ku}"
                );
                assert!((b[i] - x[i]).abs() <= 1e-9 * scale, "n {n} kl {kl} ku {ku}");
            }
        }
    }

    #[test]
    fn factorization_chooses_the_band_and_solves_in_the_original_order() {
        let mut rng = Lcg(3);
        let n = 50;
        let sigma = scramble(n, &mut rng);
        let (rows, cols) = grid(n, 1, &sigma);
        let vals: Vec<f64> = rows.iter().map(|_| rng.next()).collect();
        let (d, s) = (0.7, 1.3);
        let mut sol = [vec![0.0; n], vec![0.0; n]];
        for (k, choice) in [Choice::Auto, Choice::Dense].into_iter().enumerate() {
            let mut a = vec![0.0; Factorization::workspace_len(n)];
            let mut iw = vec![0; Factorization::index_workspace_len(n)];
            let mut f = Factorization::new(n, &rows, &cols, choice, &mut a, &mut iw);
            let expect = if k == 0 {
                Layout::Banded { kl: 1, ku: 1 }
            } else {
                Layout::Dense
            };
            assert_eq!(f.layout(), expect);
            assert!(f.factor(d, s, &rows, &cols, &vals));
            sol[k] = (0..n).map(|i| i as f64 - 20.0).collect();
            f.solve(&mut sol[k]);
        }
        // Check the residual of the band solution against d I - s J directly.
        let mut r: Vec<f64> = sol[0].iter().map(|x| d * x).collect();
        for ((&i, &j), &v) in rows.iter().zip(&cols).zip(&vals) {
            r[i] -= s * v * sol[0][j];
        }
        for i in 0..n {
            assert!((r[i] - (i as f64 - 20.0)).abs() < 1e-10);
            assert!((sol[0][i] - sol[1][i]).abs() <= 1e-12 * sol[1][i].abs().max(1.0));
        }
        // A dense pattern stays dense; a singular band is reported.
        let (fr, fc): (Vec<usize>, Vec<usize>) = (0..n * n).map(|e| (e / n, e % n)).unzip();
        let mut a = vec![0.0; n * n];
        let mut iw = vec![0; 5 * n];
        assert_eq!(
            Factorization::new(n, &fr, &fc, Choice::Auto, &mut a, &mut iw).layout(),
            Layout::Dense
        );
        let mut f = Factorization::new(n, &rows, &cols, Choice::Auto, &mut a, &mut iw);
        let zeros = vec![0.0; rows.len()];
        assert!(!f.factor(0.0, 1.0, &rows, &cols, &zeros));
    }
    #[test]
    fn kron_factorization_is_banded_and_solves_in_block_major_order() {
        let mut rng = Lcg(11);
        let (n, b) = (40, 3);
        let sigma = scramble(n, &mut rng);
        let (rows, cols) = grid(n, 1, &sigma);
        let vals: Vec<f64> = rows.iter().map(|_| rng.next()).collect();
        let d = [1.0, 0.1, 0.0, -0.2, 1.0, 0.3, 0.0, 0.1, 1.0];
        let s: Vec<f64> = (0..9).map(|_| 0.4 * rng.next()).collect();
        let rhs: Vec<f64> = (0..b * n).map(|_| rng.next()).collect();
        let mut sol = [vec![0.0; b * n], vec![0.0; b * n]];
        for (k, choice) in [Choice::Auto, Choice::Dense].into_iter().enumerate() {
            let mut a = vec![0.0; KronFactorization::workspace_len(n, b)];
            let mut iw = vec![0; KronFactorization::index_workspace_len(n, b)];
            let mut f = KronFactorization::new(n, b, &rows, &cols, choice, &mut a, &mut iw);
            let expect = if k == 0 {
                Layout::Banded { kl: 5, ku: 5 }
            } else {
                Layout::Dense
            };
            assert_eq!(f.layout(), expect);
            assert!(f.factor(&d, &s, &rows, &cols, &vals));
            sol[k].copy_from_slice(&rhs);
            f.solve(&mut sol[k]);
        }
        // The residual of (D (x) I - S (x) J) x = rhs, block-major, computed directly.
        let x = &sol[0];
        for i in 0..b {
            for p in 0..n {
                let mut r = 0.0;
                for j in 0..b {
                    r += d[i * b + j] * x[j * n + p];
                }
                for ((&rr, &c), &v) in rows.iter().zip(&cols).zip(&vals) {
                    if rr == p {
                        for j in 0..b {
                            r -= s[i * b + j] * v * x[j * n + c];
                        }
                    }
                }
                assert!((r - rhs[i * n + p]).abs() < 1e-12, "row ({i}, {p})");
            }
        }
        for (u, v) in sol[0].iter().zip(&sol[1]) {
            assert!((u - v).abs() <= 1e-12 * v.abs().max(1.0));
        }
    }
}
