use super::condensed::Condensed;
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

/// Factors the entries `e` of an `n x n` matrix of bandwidths `kl, ku` banded and dense,
/// solves against a random solution with both, and returns whether the band LU pivoted.
fn band_and_dense_agree(
    n: usize,
    kl: usize,
    ku: usize,
    e: &[(usize, usize, f64)],
    rng: &mut Lcg,
) -> bool {
    let mut dense = vec![0.0; n * n];
    let ldab = band_rows(kl, ku);
    let mut ab = vec![0.0; ldab * n];
    for &(i, j, v) in e {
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
    let sweeps = band_factor(
        n, kl, ku, &mut ab, &mut piv, &mut lext, &mut uext, &mut dinv,
    )
    .expect("not singular");
    let mut bp = vec![0.0; band_solve_len(n)];
    bp[..n].copy_from_slice(&b);
    band_solve(n, kl, ku, sweeps, &ab, &piv, &lext, &uext, &dinv, &mut bp);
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
    piv.iter().enumerate().any(|(k, &p)| p != k)
}

#[test]
fn band_lu_matches_dense_lu_with_pivoting() {
    let mut rng = Lcg(42);
    for &(n, kl, ku) in &[(40, 3, 2), (40, 1, 5), (33, 0, 4), (25, 6, 1), (8, 7, 7)] {
        let e = random_band(n, kl, ku, &mut rng);
        let pivoted = band_and_dense_agree(n, kl, ku, &e, &mut rng);
        assert!(pivoted || kl == 0, "pivoted");
    }
}

/// The windowed sweeps (no interchanges, factor columns at most `WINDOW` long) and the
/// fallback beyond it, on diagonally dominant bands of every width up to 10, including
/// matrices smaller than the window and bands whose columns end early.
#[test]
fn band_lu_without_pivoting_matches_dense_lu() {
    let mut rng = Lcg(7);
    for kl in 0..=10 {
        for ku in 0..=10 {
            for n in [1usize, 2, 3, 5, 9, 17, 30] {
                let mut e = Vec::new();
                for i in 0..n {
                    for j in i.saturating_sub(kl)..(i + ku + 1).min(n) {
                        // Some entries off the diagonal are zero, so extents vary by column.
                        let v = match (i == j, rng.index(5)) {
                            (true, _) => 2.0 * (kl + ku + 1) as f64,
                            (false, 0) => 0.0,
                            _ => rng.next(),
                        };
                        e.push((i, j, v));
                    }
                }
                assert!(!band_and_dense_agree(n, kl, ku, &e, &mut rng));
            }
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

/// The Jacobian of `k` masses on a scrambled grid of springs: `q_i' = w_i p_i`,
/// `p_i' = -sum_j K_ij q_j - r_i p_i` (no damping entries when `damped` is false), with the
/// states interleaved as a bond graph's are not: displacements first, then momenta.
fn mechanical(k: usize, damped: bool, rng: &mut Lcg) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let sigma = scramble(k, rng);
    let (kr, kc) = grid(k / 4, 4, &sigma);
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..k {
        rows.push(i);
        cols.push(k + i);
        vals.push(1.0 + rng.next().abs());
        if damped {
            rows.push(k + i);
            cols.push(k + i);
            vals.push(-50.0 - 10.0 * rng.next());
        }
    }
    for (&r, &c) in kr.iter().zip(&kc) {
        rows.push(k + r);
        cols.push(c);
        vals.push(if r == c { -4.0 } else { 0.5 + 0.4 * rng.next() });
    }
    (rows, cols, vals)
}

/// Solves `(d I - s J) x = b` with `choice` and returns `x`, the condensation planned and
/// whether the factorization was still condensed after factoring.
fn solve_with(
    n: usize,
    (rows, cols, vals): &(Vec<usize>, Vec<usize>, Vec<f64>),
    choice: Choice,
    (d, s): (f64, f64),
    b: &[f64],
) -> (Vec<f64>, Option<Condensed>, bool) {
    let mut a = vec![0.0; Factorization::workspace_len(n)];
    let mut iw = vec![0; Factorization::index_workspace_len(n)];
    let mut f = Factorization::new(n, rows, cols, choice, &mut a, &mut iw);
    let planned = f.condensed();
    assert!(f.factor(d, s, rows, cols, vals));
    let mut x = b.to_vec();
    f.solve(&mut x);
    // A second solve reuses the factors.
    let mut y = b.to_vec();
    f.solve(&mut y);
    assert_eq!(x, y);
    (x, planned, f.condensed().is_some())
}

#[test]
fn condensed_factorization_eliminates_the_momenta_and_matches_dense() {
    let mut rng = Lcg(5);
    // The grid's momenta couple to a few neighbouring displacements: the rows of `A_DS` are
    // kept as windows. One momentum coupled to every displacement makes its window the whole
    // of `S`: the coupling lists serve instead.
    for (damped, wide) in [(true, false), (false, false), (true, true)] {
        let k = 24;
        let n = 2 * k;
        let mut jac = mechanical(k, damped, &mut rng);
        if wide {
            for j in 0..k {
                jac.0.push(k);
                jac.1.push(j);
                jac.2.push(0.01 * rng.next());
            }
        }
        let b: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        // At d = 20 the condensed pivots dominate their columns; at d = 1e-3 the undamped
        // ones (d itself) do not, and the factorization falls back to the pivoted band.
        for d in [20.0, 1e-3] {
            let (x, planned, kept) = solve_with(n, &jac, Choice::Auto, (d, 1.0), &b);
            let (xd, _, _) = solve_with(n, &jac, Choice::Dense, (d, 1.0), &b);
            let planned = planned.expect("a mechanical pattern condenses");
            assert_eq!(
                planned.w > 0,
                !wide,
                "damped {damped}, wide {wide}: {planned:?}"
            );
            assert_eq!(kept, damped || d > 1.0, "damped {damped}, d {d}");
            let (rows, cols, vals) = &jac;
            let mut r: Vec<f64> = x.iter().map(|x| d * x).collect();
            for ((&i, &j), &v) in rows.iter().zip(cols).zip(vals) {
                r[i] -= v * x[j];
            }
            let scale = xd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                let tol = 1e-12 * 100.0 * scale.max(1.0);
                assert!(
                    (r[i] - b[i]).abs() < tol,
                    "residual, damped {damped}, d {d}"
                );
                assert!(
                    (x[i] - xd[i]).abs() <= 1e-11 * scale,
                    "damped {damped}, d {d}"
                );
            }
        }
    }
}
