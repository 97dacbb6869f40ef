//! The factorizations of the iteration matrices: [`Factorization`] (`d I - s J`) and
//! [`KronFactorization`] (radau5's Kronecker system), banded after the [`band_order`] when
//! that pays, else dense.

use super::condensed::{self, Condensed};
use super::*;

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
    /// Static condensation ([`super::condensed`]), when it pays; `perm` and `iperm` are then
    /// its order. Dropped for `layout` when a condensed pivot fails its threshold.
    cond: Option<Condensed>,
    /// How the last band factorization is swept ([`band_factor`]).
    sweeps: Sweeps,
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
            cond: None,
            sweeps: Sweeps::Pairs,
        };
        if choice == Choice::Dense || n < 4 {
            return f;
        }
        f.choose_layout(rows, cols);
        f.cond = condensed::plan(n, rows, cols, f.perm, f.piv, f.lext, f.uext, f.a);
        if let Some(c) = f.cond {
            // A typical use solves several times per factorization (a Rosenbrock step: one
            // solve per stage); the solves of a band are serial chains, so count them.
            let (lu, solve) = match f.layout {
                Layout::Banded { kl, ku } => (n * kl * (kl + ku), n * (2 * kl + ku)),
                Layout::Dense => (n * n * n / 3, n * n),
            };
            let (clu, csolve) = c.work(f.a);
            if clu + 4 * csolve < lu + 4 * solve {
                f.perm.copy_from_slice(f.piv);
                for (new, &old) in f.perm.iter().enumerate() {
                    f.iperm[old] = new;
                }
            } else {
                f.cond = None;
            }
        }
        f
    }

    /// Chooses banded or dense storage of the whole matrix for the pattern `(rows, cols)`.
    fn choose_layout(&mut self, rows: &[usize], cols: &[usize]) {
        let n = self.n;
        let (kl, ku) = band_order(
            n, rows, cols, self.perm, self.iperm, self.piv, self.lext, self.a,
        );
        let pays = 6 * kl * (kl + ku) < n * n;
        let fits = (band_rows(kl, ku) + 1) * n + band_solve_len(n) <= n * n;
        self.layout = if pays && fits {
            Layout::Banded { kl, ku }
        } else {
            Layout::Dense
        };
    }

    /// The storage chosen.
    #[cfg(test)]
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The condensation chosen, if any.
    #[cfg(test)]
    pub fn condensed(&self) -> Option<Condensed> {
        self.cond
    }

    /// Assembles `d I - s J` from the sparse values `vals` of `J` (in the order of `rows`,
    /// `cols`) and factors it. Returns `false` when it is singular to working precision or not
    /// finite.
    pub fn factor(&mut self, d: f64, s: f64, rows: &[usize], cols: &[usize], vals: &[f64]) -> bool {
        let n = self.n;
        if let Some(c) = self.cond {
            let (piv, lext, uext) = (&mut *self.piv, &mut *self.lext, &mut *self.uext);
            match condensed::factor(
                &c, d, s, rows, cols, vals, self.iperm, piv, lext, uext, self.a,
            ) {
                Some(sweeps) => {
                    self.sweeps = sweeps.unwrap_or_default();
                    return sweeps.is_some();
                }
                // A pivot of the condensed unknowns is too small for elimination without
                // pivoting: from now on, the whole matrix with partial pivoting.
                None => {
                    self.cond = None;
                    self.choose_layout(rows, cols);
                }
            }
        }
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
                let sweeps = band_factor(
                    n,
                    kl,
                    ku,
                    ab,
                    self.piv,
                    self.lext,
                    self.uext,
                    &mut rest[..n],
                );
                self.sweeps = sweeps.unwrap_or_default();
                sweeps.is_some()
            }
        }
    }

    /// Solves `(d I - s J) x = b` in place with the last successful [`Factorization::factor`].
    pub fn solve(&mut self, b: &mut [f64]) {
        let n = self.n;
        if let Some(c) = &self.cond {
            let sw = self.sweeps;
            condensed::solve(c, sw, self.perm, self.piv, self.lext, self.uext, self.a, b);
            return;
        }
        match self.layout {
            Layout::Dense => lu_solve(n, self.a, self.piv, b),
            Layout::Banded { kl, ku } => {
                let (ab, rest) = self.a.split_at_mut(band_rows(kl, ku) * n);
                let (dinv, tmp) = rest.split_at_mut(n);
                let tmp = &mut tmp[..band_solve_len(n)];
                for (t, &old) in tmp.iter_mut().zip(self.perm.iter()) {
                    *t = b[old];
                }
                let sw = self.sweeps;
                band_solve(n, kl, ku, sw, ab, self.piv, self.lext, self.uext, dinv, tmp);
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
    /// How the last band factorization is swept ([`band_factor`]).
    sweeps: Sweeps,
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
            sweeps: Sweeps::Pairs,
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
                let sweeps = band_factor(
                    nb,
                    kl,
                    ku,
                    ab,
                    self.piv,
                    self.lext,
                    self.uext,
                    &mut rest[..nb],
                );
                self.sweeps = sweeps.unwrap_or_default();
                sweeps.is_some()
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
                let sw = self.sweeps;
                band_solve(
                    nb, kl, ku, sw, ab, self.piv, self.lext, self.uext, dinv, tmp,
                );
                for (new, &old) in self.perm.iter().enumerate() {
                    for i in 0..b {
                        x[i * n + old] = tmp[b * new + i];
                    }
                }
            }
        }
    }
}
