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
