//! Band storage and the banded LU factorization with partial pivoting (LAPACK's `gbtf2` and
//! `gbtrs`), with the extents of the band's nonzeros skipped.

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
/// Returns `None` when a pivot is zero or not finite, else how [`band_solve`] sweeps the
/// factors. The reciprocals of the diagonal of `U` go to `dinv`, and zeros take their place in
/// `ab`.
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
) -> Option<Sweeps> {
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
            return None;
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
        // a third of its time. `U`'s column is scaled by it too, so that the back substitution
        // updates with the unscaled right-hand side and the scaling stays off its chain.
        *di = 1.0 / col[kv];
        col[kv] = 0.0;
        for x in &mut col[kv - *u..kv] {
            *x *= *di;
        }
    }
    Some(Sweeps::choose(&piv[..n], &lext[..n], &uext[..n]))
}

/// How [`band_solve`] sweeps the factors of [`band_factor`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum Sweeps {
    /// Row interchanges, or a column of `L` or `U` longer than [`WINDOW`]: [`sub_pairs`].
    #[default]
    Pairs,
    /// No interchanges; `kf` and `kb` the longest columns of `L` and of `U` (at most
    /// [`WINDOW`]): [`forward`] and [`backward`].
    Windowed { kf: usize, kb: usize },
}

impl Sweeps {
    fn choose(piv: &[usize], lext: &[usize], uext: &[usize]) -> Self {
        let kf = lext.iter().copied().max().unwrap_or(0);
        let kb = uext.iter().copied().max().unwrap_or(0);
        let pivoted = piv.iter().enumerate().any(|(j, &p)| p != j);
        if pivoted || kf > WINDOW || kb > WINDOW {
            Sweeps::Pairs
        } else {
            Sweeps::Windowed { kf, kb }
        }
    }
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

/// Solves `A x = b` in place with the factors of [`band_factor`] (LAPACK's `gbtrs`), swept as
/// it chose. `b` has [`band_solve_len`] entries: the right-hand side and two of padding.
///
/// Without row interchanges and with narrow factors (the common case: `d I` dominates and RCM
/// keeps the band near 10), the sweeps run in [`forward`] and [`backward`], which keep the
/// rows still being updated in registers. Otherwise each column's update runs over aligned
/// pairs of `b` ([`sub_pairs`]): it is widened to an even start and an even end with the zeros
/// that the band holds there (the zeroed diagonal, the entries above `U`'s extent or the
/// band's last row).
#[allow(clippy::too_many_arguments)]
pub(crate) fn band_solve(
    n: usize,
    kl: usize,
    ku: usize,
    sweeps: Sweeps,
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
    if let Sweeps::Windowed { kf, kb } = sweeps {
        windowed(kf, kb, ldab, kv, ab, &dinv[..n], &mut b[..n]);
        return;
    }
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
        let bj = b[j];
        let um = uext[j];
        if um > 0 {
            // Rows `s .. e`: `U`'s column from an even row down to the zeroed diagonal when
            // `j` is odd.
            let s = (j - um) & !1;
            let e = (j + 1) & !1;
            let base = j * ldab + kv + s - j;
            sub_pairs(bj, &ab[base..base + e - s], &mut b[s..e]);
        }
        b[j] = bj * dinv[j];
    }
}

/// The longest factor columns that [`forward`] and [`backward`] take.
const WINDOW: usize = 8;

/// Both sweeps of [`band_solve`] without row interchanges, in the windowed kernels sized to the
/// longest column of `L` (`kf`) and of `U` (`kb`), both at most [`WINDOW`].
fn windowed(kf: usize, kb: usize, ldab: usize, kv: usize, ab: &[f64], dinv: &[f64], b: &mut [f64]) {
    if b.is_empty() {
        return;
    }
    match kf {
        0 => {}
        1 => forward::<1>(ab, ldab, kv, b),
        2 => forward::<2>(ab, ldab, kv, b),
        3 => forward::<3>(ab, ldab, kv, b),
        4 => forward::<4>(ab, ldab, kv, b),
        5 => forward::<5>(ab, ldab, kv, b),
        6 => forward::<6>(ab, ldab, kv, b),
        7 => forward::<7>(ab, ldab, kv, b),
        _ => forward::<WINDOW>(ab, ldab, kv, b),
    }
    match kb {
        0 => {
            for (x, d) in b.iter_mut().zip(dinv) {
                *x *= d;
            }
        }
        1 => backward::<1>(ab, ldab, kv, dinv, b),
        2 => backward::<2>(ab, ldab, kv, dinv, b),
        3 => backward::<3>(ab, ldab, kv, dinv, b),
        4 => backward::<4>(ab, ldab, kv, dinv, b),
        5 => backward::<5>(ab, ldab, kv, dinv, b),
        6 => backward::<6>(ab, ldab, kv, dinv, b),
        7 => backward::<7>(ab, ldab, kv, dinv, b),
        _ => backward::<WINDOW>(ab, ldab, kv, dinv, b),
    }
}

/// The forward sweep with the unit lower factor, no interchanges, every column of `L` at most
/// `K` long: the `K` rows below the current one live in `w`, so the chain from one column's
/// result to the next is a single multiply and subtract. The band holds zeros below `L`'s
/// extents (and below the last row), so every column updates all `K`.
fn forward<const K: usize>(ab: &[f64], ldab: usize, kv: usize, b: &mut [f64]) {
    let n = b.len();
    let mut w = [0.0; K];
    for (i, w) in w.iter_mut().enumerate() {
        if let Some(&v) = b.get(1 + i) {
            *w = v;
        }
    }
    let mut x = b[0];
    for j in 0..n {
        b[j] = x;
        let col: &[f64; K] = ab[j * ldab + kv + 1..][..K].try_into().unwrap();
        let mut next = [0.0; K];
        for i in 0..K {
            next[i] = w[i] - col[i] * x;
        }
        x = next[0];
        w[..K - 1].copy_from_slice(&next[1..]);
        w[K - 1] = b.get(j + K + 1).copied().unwrap_or(0.0);
    }
}

/// The back substitution, every column of `U` (scaled by the reciprocal diagonal, see
/// [`band_factor`]) at most `K` long above the diagonal: the `K` rows above the current one
/// live in `w`, and the chain runs through the unscaled values; each result is scaled by
/// `dinv` as it is stored.
fn backward<const K: usize>(ab: &[f64], ldab: usize, kv: usize, dinv: &[f64], b: &mut [f64]) {
    let n = b.len();
    let mut w = [0.0; K];
    for (i, w) in w.iter_mut().enumerate() {
        if let Some(r) = (n - 1).checked_sub(1 + i) {
            *w = b[r];
        }
    }
    let mut y = b[n - 1];
    for j in (0..n).rev() {
        b[j] = y * dinv[j];
        // Rows `j - 1, j - 2, ...` of column `j`, read upwards from the diagonal; above row 0
        // the band holds zeros.
        let col: &[f64; K] = ab[j * ldab + kv - K..][..K].try_into().unwrap();
        let mut next = [0.0; K];
        for i in 0..K {
            next[i] = w[i] - col[K - 1 - i] * y;
        }
        y = next[0];
        w[..K - 1].copy_from_slice(&next[1..]);
        w[K - 1] = match j.checked_sub(K + 1) {
            Some(r) => b[r],
            None => 0.0,
        };
    }
}

/// The length of the right-hand side of [`band_solve`] for `n` unknowns.
pub(crate) const fn band_solve_len(n: usize) -> usize {
    n + 2
}
