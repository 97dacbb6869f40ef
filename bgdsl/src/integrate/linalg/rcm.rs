//! The row order of a band factorization: reverse Cuthill-McKee on the symmetrised pattern,
//! or the System's own order when its band is smaller.

use super::bandwidths;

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
    let adj = adjacency(n, rows, cols, deg, lev, adj);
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

/// The symmetrised off-diagonal pattern of `(rows, cols)` as adjacency lists in `adj`
/// ([`rcm_adjacency_len`] entries, indices as `f64` bit patterns): `deg[i]` gets node `i`'s
/// number of list entries; `cursor` (`n` entries) is scratch.
pub(crate) fn adjacency<'a>(
    n: usize,
    rows: &[usize],
    cols: &[usize],
    deg: &mut [usize],
    cursor: &mut [usize],
    adj: &'a mut [f64],
) -> Adjacency<'a> {
    let (deg, cursor) = (&mut deg[..n], &mut cursor[..n]);
    deg.fill(0);
    for (&r, &c) in rows.iter().zip(cols) {
        if r != c {
            deg[r] += 1;
            deg[c] += 1;
        }
    }
    // `adj[..=n]` are the offsets of the lists in `adj[n + 1..]`.
    let adj = &mut adj[..rcm_adjacency_len(n, rows, cols)];
    let (off, list) = adj.split_at_mut(n + 1);
    let mut sum = 0;
    for i in 0..n {
        off[i] = f64::from_bits(sum as u64);
        cursor[i] = sum;
        sum += deg[i];
    }
    off[n] = f64::from_bits(sum as u64);
    for (&r, &c) in rows.iter().zip(cols) {
        if r != c {
            list[cursor[r]] = f64::from_bits(c as u64);
            cursor[r] += 1;
            list[cursor[c]] = f64::from_bits(r as u64);
            cursor[c] += 1;
        }
    }
    Adjacency { off, list }
}

/// The symmetrised pattern as adjacency lists: node `i`'s neighbours are
/// `list[off[i] .. off[i + 1]]`.
pub(crate) struct Adjacency<'a> {
    off: &'a [f64],
    list: &'a [f64],
}

impl Adjacency<'_> {
    pub(crate) fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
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
pub(crate) fn band_order(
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
