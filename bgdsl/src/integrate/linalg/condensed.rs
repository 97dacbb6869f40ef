//! Static condensation of `A = d I - s J`: the unknowns of an independent set `D` of `J`'s
//! pattern (no two coupled) are eliminated first, so that only their Schur complement is
//! factored, banded.
//!
//! With `A` ordered as `[[A_SS, A_SD], [A_DS, P]]`, `P` diagonal (nothing couples two unknowns
//! of `D`), the system `A x = b` is
//!
//! ```text
//! (A_SS - A_SD P^-1 A_DS) x_S = b_S - A_SD P^-1 b_D,    x_D = P^-1 (b_D - A_DS x_S).
//! ```
//!
//! A mechanical bond graph is the common case: a displacement is driven only by momenta and a
//! momentum only by displacements and its own damping, so the momenta (or the displacements)
//! are independent, and the `n x n` band of the interleaved state becomes an `n / 2` band of
//! the stiffness pattern, with about half the bandwidth: a quarter of the factorization's
//! work and a serial chain of half the length in each triangular solve.
//!
//! The elimination of `D` does not pivot. Each pivot `P_k` must therefore dominate its column
//! as threshold pivoting asks (`|P_k| >= TAU max_i |A_ik|`, the threshold of sparse LU codes
//! such as UMFPACK); [`factor`] reports a pivot that does not, and the caller falls back to the
//! pivoted band factorization of the whole matrix.
//!
//! Storage, in the caller's `n^2` entries: the Schur complement's band, its reciprocal
//! diagonal and the permuted right-hand side of [`band_solve`], then `P^-1`, the values of
//! the couplings between `S` and `D`, and (see [`windows`]) the first unknowns in `S` of
//! `A_DS`'s rows and the rows as windows of `w` consecutive unknowns of `S` at the front; the couplings'
//! lists at the back (each entry's COO index, its unknown's position in `S`, then `2 nd + 1`
//! offsets, all as `f64` bit patterns).

use super::{Sweeps, adjacency, band_factor, band_index, band_rows, band_solve, band_solve_len};

/// The least ratio of a condensed pivot to the largest entry of its column.
const TAU: f64 = 0.1;

/// The shape of a condensed factorization: `m` unknowns in the Schur complement, of band
/// `kl, ku`, and `e` coupling entries between `S` and `D`. When `w > 0` the rows of `A_DS`
/// are also kept as windows of `w` consecutive unknowns of `S` (see [`windows`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Condensed {
    pub n: usize,
    pub m: usize,
    pub kl: usize,
    pub ku: usize,
    pub e: usize,
    pub w: usize,
}

/// The windows of `A_DS`'s rows are a multiple of this wide, so that their products run in
/// whole groups of independent partial sums.
const LANES: usize = 4;

impl Condensed {
    fn nd(&self) -> usize {
        self.n - self.m
    }

    fn head_len(&self) -> usize {
        let (m, nd) = (self.m, self.nd());
        band_rows(self.kl, self.ku) * m + m + band_solve_len(m) + nd + self.e + nd + nd * self.w
    }

    fn tail_len(&self) -> usize {
        tail_len(self.nd(), self.e)
    }

    /// The band work of one factorization (the Schur products included) and of one solve.
    pub fn work(&self, a: &[f64]) -> (usize, usize) {
        let lists = Lists::new(self, a);
        let mut schur = 0;
        for p in 0..self.nd() {
            schur += lists.col(p).len() * lists.row(p).len();
        }
        let (m, kl, ku) = (self.m, self.kl, self.ku);
        (m * kl * (kl + ku) + schur, m * (2 * kl + ku) + 2 * self.e)
    }
}

fn tail_len(nd: usize, e: usize) -> usize {
    2 * nd + 1 + 2 * e
}

/// The coupling lists at the back of the storage: for the `p`-th unknown of `D`, the entries
/// of its column with a row in `S` and then those of its row with a column in `S`.
struct Lists<'a> {
    off: &'a [f64],
    coo: &'a [f64],
    pos: &'a [f64],
}

fn bits(v: f64) -> usize {
    v.to_bits() as usize
}

impl<'a> Lists<'a> {
    fn new(c: &Condensed, a: &'a [f64]) -> Self {
        let tail = &a[a.len() - c.tail_len()..];
        let (coo, rest) = tail.split_at(c.e);
        let (pos, off) = rest.split_at(c.e);
        Lists { off, coo, pos }
    }
    fn col(&self, p: usize) -> core::ops::Range<usize> {
        bits(self.off[2 * p])..bits(self.off[2 * p + 1])
    }
    fn row(&self, p: usize) -> core::ops::Range<usize> {
        bits(self.off[2 * p + 1])..bits(self.off[2 * p + 2])
    }
}

/// Chooses `D` and the order of `S` for the pattern `(rows, cols)` of an `n x n` `J`, given
/// the band order `perm` (new -> old) of the whole matrix: a greedy maximal independent set,
/// unknowns with a structural diagonal entry (damping, which makes `P` dominant) first, and
/// `S` in the order of `perm`. Writes the condensed order to `cperm` (new -> old, `S` first)
/// and `ciperm`, the coupling lists to `a` and returns the shape; `None` when `D` would hold
/// less than a quarter of the unknowns or the storage does not fit in `a`. `scratch` needs `n`
/// entries.
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan(
    n: usize,
    rows: &[usize],
    cols: &[usize],
    perm: &[usize],
    cperm: &mut [usize],
    ciperm: &mut [usize],
    scratch: &mut [usize],
    a: &mut [f64],
) -> Option<Condensed> {
    if super::rcm_adjacency_len(n, rows, cols) > a.len() {
        return None;
    }
    // `ciperm`: 0 undecided, 1 in D, 2 beside a member of D; `scratch`: a structural diagonal.
    let (mark, diag) = (&mut ciperm[..n], &mut scratch[..n]);
    {
        let adj = adjacency(n, rows, cols, diag, &mut cperm[..n], a);
        diag.fill(0);
        for (&r, &c) in rows.iter().zip(cols) {
            if r == c {
                diag[r] = 1;
            }
        }
        mark.fill(0);
        for pass in [1, 0] {
            for &i in &perm[..n] {
                if mark[i] == 0 && diag[i] == pass {
                    mark[i] = 1;
                    for j in adj.neighbours(i) {
                        mark[j] = 2;
                    }
                }
            }
        }
    }
    let nd = mark.iter().filter(|&&k| k == 1).count();
    let m = n - nd;
    if 4 * nd < n {
        return None;
    }
    let (mut s, mut d) = (0, m);
    for &old in &perm[..n] {
        if mark[old] == 1 {
            cperm[d] = old;
            d += 1;
        } else {
            cperm[s] = old;
            s += 1;
        }
    }
    for (new, &old) in cperm[..n].iter().enumerate() {
        ciperm[old] = new;
    }
    // The offsets sit at the very end of `a`, whatever the number of couplings: count them
    // there (slot `2 p` the column of D's `p`-th unknown, `2 p + 1` its row), then place.
    let slot = |i: usize, j: usize| {
        if i < m && j >= m {
            Some((2 * (j - m), i))
        } else if i >= m && j < m {
            Some((2 * (i - m) + 1, j))
        } else {
            None
        }
    };
    let len = a.len();
    if 2 * nd + 1 > len {
        return None;
    }
    let off = &mut a[len - (2 * nd + 1)..];
    off.fill(f64::from_bits(0));
    let mut e = 0;
    for (&r, &c) in rows.iter().zip(cols) {
        if let Some((k, _)) = slot(ciperm[r], ciperm[c]) {
            off[k + 1] = f64::from_bits(bits(off[k + 1]) as u64 + 1);
            e += 1;
        }
    }
    if tail_len(nd, e) > len {
        return None;
    }
    for k in 1..off.len() {
        off[k] = f64::from_bits((bits(off[k]) + bits(off[k - 1])) as u64);
    }
    // `off[k]` is now slot `k`'s start; it serves as the cursor, and afterwards holds the
    // next slot's start, so the starts are shifted back.
    let (head, off) = a.split_at_mut(len - (2 * nd + 1));
    let tail = &mut head[len - tail_len(nd, e)..];
    let (coo, pos) = tail.split_at_mut(e);
    for (k, (&r, &c)) in rows.iter().zip(cols).enumerate() {
        if let Some((sl, at)) = slot(ciperm[r], ciperm[c]) {
            let cur = bits(off[sl]);
            coo[cur] = f64::from_bits(k as u64);
            pos[cur] = f64::from_bits(at as u64);
            off[sl] = f64::from_bits(cur as u64 + 1);
        }
    }
    for k in (1..off.len()).rev() {
        off[k] = off[k - 1];
    }
    off[0] = f64::from_bits(0);
    // The band of the Schur complement: S's own entries and the fill of each elimination.
    let mut c = Condensed {
        n,
        m,
        kl: 0,
        ku: 0,
        e,
        w: 0,
    };
    let (mut kl, mut ku) = (0, 0);
    let mut widen = |i: usize, j: usize| {
        if i > j {
            kl = kl.max(i - j);
        } else {
            ku = ku.max(j - i);
        }
    };
    for (&r, &col) in rows.iter().zip(cols) {
        let (i, j) = (ciperm[r], ciperm[col]);
        if i < m && j < m {
            widen(i, j);
        }
    }
    let lists = Lists::new(&c, a);
    for p in 0..nd {
        for ci in lists.col(p) {
            for rj in lists.row(p) {
                widen(bits(lists.pos[ci]), bits(lists.pos[rj]));
            }
        }
    }
    (c.kl, c.ku) = (kl, ku);
    if c.head_len() + c.tail_len() > a.len() {
        return None;
    }
    Some(windows(c, a))
}

/// The rows of `A_DS` as windows: a mechanical graph in band order couples a momentum to the
/// displacements of a few neighbouring nodes, so each row's columns in `S` are close together.
/// The product `A_DS x_S` of each solve then reads `x_S` contiguously, in loops of one length,
/// instead of through the coupling lists. Kept when the windows hold at most three times the
/// entries (a window entry costs half a two-lane load of each operand, a listed one three
/// scalar loads: value, position, operand) and fit in `a`; writes the windows' first
/// unknowns and returns the shape with `w` set, or `c` unchanged.
fn windows(c: Condensed, a: &mut [f64]) -> Condensed {
    let (m, nd) = (c.m, c.nd());
    // The start slots come before the windows whatever `w` ([`Condensed::head_len`]): each
    // row's first unknown goes there as the widths are measured, clamped once `w` is known.
    let (len, at) = (a.len(), c.head_len() - nd);
    let (head, tail) = a.split_at_mut(len - c.tail_len());
    let lists = Lists::new(&c, tail);
    let starts = &mut head[at..at + nd];
    let (mut w, mut entries) = (0, 0);
    for (p, start) in starts.iter_mut().enumerate() {
        let r = lists.row(p);
        entries += r.len();
        let (lo, hi) = span(&lists.pos[r]).unwrap_or((0, 0));
        w = w.max(hi - lo + 1);
        *start = f64::from_bits(lo as u64);
    }
    let w = w.div_ceil(LANES) * LANES;
    let windowed = Condensed { w, ..c };
    if w > m || nd * w > 3 * entries || windowed.head_len() + windowed.tail_len() > len {
        return c;
    }
    for start in starts.iter_mut() {
        *start = f64::from_bits(bits(*start).min(m - w) as u64);
    }
    windowed
}

/// The least and greatest positions in `pos` (as `f64` bit patterns), if any.
fn span(pos: &[f64]) -> Option<(usize, usize)> {
    pos.iter().map(|&v| bits(v)).fold(None, |acc, q| match acc {
        None => Some((q, q)),
        Some((lo, hi)) => Some((lo.min(q), hi.max(q))),
    })
}

/// The front of the storage: the band, `U`'s reciprocal diagonal, the right-hand side, `P^-1`,
/// the coupling values, the first unknowns in `S` of `A_DS`'s rows (as `f64` bit patterns,
/// written by [`windows`]) and their windows.
struct Head<'a> {
    band: &'a mut [f64],
    dinv: &'a mut [f64],
    rhs: &'a mut [f64],
    pinv: &'a mut [f64],
    val: &'a mut [f64],
    win: &'a mut [f64],
    start: &'a [f64],
}

fn split<'a>(c: &Condensed, a: &'a mut [f64]) -> (Head<'a>, Lists<'a>) {
    let len = a.len();
    let (head, tail) = a.split_at_mut(len - c.tail_len());
    let (m, nd) = (c.m, c.nd());
    let (band, rest) = head.split_at_mut(band_rows(c.kl, c.ku) * m);
    let (dinv, rest) = rest.split_at_mut(m);
    let (rhs, rest) = rest.split_at_mut(band_solve_len(m));
    let (pinv, rest) = rest.split_at_mut(nd);
    let (val, rest) = rest.split_at_mut(c.e);
    let (start, rest) = rest.split_at_mut(nd);
    let win = &mut rest[..nd * c.w];
    let (coo, rest) = tail.split_at(c.e);
    let (pos, off) = rest.split_at(c.e);
    (
        Head {
            band,
            dinv,
            rhs,
            pinv,
            val,
            win,
            start,
        },
        Lists { off, coo, pos },
    )
}

/// Assembles and factors `d I - s J` in the condensed order `iperm` (old -> new). Returns
/// `Some(None)` when the Schur complement is singular or not finite, `None` when a pivot of
/// `D` fails the threshold (the caller then factors the whole matrix with pivoting), and
/// otherwise how [`band_solve`] sweeps the Schur complement's factors.
#[allow(clippy::too_many_arguments)]
pub(crate) fn factor(
    c: &Condensed,
    d: f64,
    s: f64,
    rows: &[usize],
    cols: &[usize],
    vals: &[f64],
    iperm: &[usize],
    piv: &mut [usize],
    lext: &mut [usize],
    uext: &mut [usize],
    a: &mut [f64],
) -> Option<Option<Sweeps>> {
    let (m, kl, ku) = (c.m, c.kl, c.ku);
    let (ldab, kv) = (band_rows(kl, ku), kl + ku);
    let (h, lists) = split(c, a);
    h.band.fill(0.0);
    h.pinv.fill(d);
    for ((&r, &col), &v) in rows.iter().zip(cols).zip(vals) {
        let (i, j) = (iperm[r], iperm[col]);
        if i < m && j < m {
            h.band[band_index(ldab, kv, i, j)] -= s * v;
        } else if i == j {
            h.pinv[i - m] -= s * v;
        }
    }
    for i in 0..m {
        h.band[band_index(ldab, kv, i, i)] += d;
    }
    for (val, &k) in h.val.iter_mut().zip(lists.coo) {
        *val = -s * vals[bits(k)];
    }
    if c.w > 0 {
        h.win.fill(0.0);
        for (p, (win, &start)) in h.win.chunks_exact_mut(c.w).zip(h.start).enumerate() {
            let r = lists.row(p);
            for (v, &at) in h.val[r.clone()].iter().zip(&lists.pos[r]) {
                win[bits(at) - bits(start)] = *v;
            }
        }
    }
    for p in 0..c.nd() {
        let pivot = h.pinv[p];
        let col_max = h.val[lists.col(p)]
            .iter()
            .fold(0.0_f64, |mx, v| mx.max(v.abs()));
        // NaN fails the comparison, and so falls back too.
        if !(pivot.abs() >= TAU * col_max && pivot != 0.0 && pivot.is_finite()) {
            return None;
        }
        let inv = 1.0 / pivot;
        h.pinv[p] = inv;
        for ci in lists.col(p) {
            let f = h.val[ci] * inv;
            let i = bits(lists.pos[ci]);
            for rj in lists.row(p) {
                let j = bits(lists.pos[rj]);
                h.band[band_index(ldab, kv, i, j)] -= f * h.val[rj];
            }
        }
    }
    Some(band_factor(m, kl, ku, h.band, piv, lext, uext, h.dinv))
}

/// Solves `(d I - s J) x = b` in place with the last successful [`factor`]; `perm` is the
/// condensed order (new -> old).
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve(
    c: &Condensed,
    sweeps: Sweeps,
    perm: &[usize],
    piv: &[usize],
    lext: &[usize],
    uext: &[usize],
    a: &mut [f64],
    b: &mut [f64],
) {
    let m = c.m;
    let (h, lists) = split(c, a);
    for (t, &old) in h.rhs.iter_mut().zip(&perm[..m]) {
        *t = b[old];
    }
    h.rhs[m..].fill(0.0);
    // `b_D` stays in `b` until the last loop overwrites it.
    let dperm = &perm[m..c.n];
    for (p, (&old, &pinv)) in dperm.iter().zip(h.pinv.iter()).enumerate() {
        let z = b[old] * pinv;
        let r = lists.col(p);
        for (v, &at) in h.val[r.clone()].iter().zip(&lists.pos[r]) {
            h.rhs[bits(at)] -= v * z;
        }
    }
    band_solve(
        m, c.kl, c.ku, sweeps, h.band, piv, lext, uext, h.dinv, h.rhs,
    );
    if c.w > 0 {
        let rows = h.win.chunks_exact(c.w).zip(h.start);
        for ((&old, &pinv), (win, &start)) in dperm.iter().zip(h.pinv.iter()).zip(rows) {
            let at = bits(start);
            b[old] = pinv * (b[old] - window_dot(win, &h.rhs[at..at + c.w]));
        }
    } else {
        for (p, (&old, &pinv)) in dperm.iter().zip(h.pinv.iter()).enumerate() {
            let r = lists.row(p);
            let mut acc = b[old];
            for (v, &at) in h.val[r.clone()].iter().zip(&lists.pos[r]) {
                acc -= v * h.rhs[bits(at)];
            }
            b[old] = pinv * acc;
        }
    }
    for (&t, &old) in h.rhs.iter().zip(&perm[..m]) {
        b[old] = t;
    }
}

/// `win . x` for windows a multiple of [`LANES`] long, in that many independent partial sums.
#[inline]
fn window_dot(win: &[f64], x: &[f64]) -> f64 {
    let mut acc = [0.0; LANES];
    for (w, x) in win.chunks_exact(LANES).zip(x.chunks_exact(LANES)) {
        for i in 0..LANES {
            acc[i] += w[i] * x[i];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}
