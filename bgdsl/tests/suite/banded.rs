//! Banded and dense iteration matrices must give the same integration.
//!
//! The stiff methods factor `d I - s J` in band storage after a reverse Cuthill-McKee
//! renumbering when the Jacobian's pattern is banded enough, and dense otherwise. A System
//! that declares its full `n x n` pattern (with zeros off the band) is the same ODE but takes
//! the dense path, so running both compares the two paths on identical mathematics.
//!
//! The test systems are tridiagonal in a scrambled state order (so only a renumbering finds the
//! band), stiff (eigenvalues from about -1 to -4e3, with oscillating parts), and linear or with
//! a cubic damping term per state (a Jacobian that changes every step).
//!
//! Speed is measured in benchmarks (`bench/`, `bgsim report`, the peers driver), not here.

use crate::common;

use bgdsl::StateKind;
use bgdsl::integrate::{Grid, Method, Options};
use common::{Constraints, TestSystem, run};

/// A seeded permutation of `0..n` (a linear congruential generator drives Fisher-Yates).
fn scramble(n: usize, seed: u64) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    let mut s = seed;
    for i in (1..n).rev() {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let j = ((s >> 33) % (i as u64 + 1)) as usize;
        p.swap(i, j);
    }
    p
}

/// `x' = A x - c x^3` with `A` tridiagonal in the order `sigma` (state `sigma[i]` is chain node
/// `i`): diffusion `d` plus a skew coupling `k`. With `full`, the declared pattern is all of
/// `n x n`.
fn chain(n: usize, cubic: f64, full: bool) -> TestSystem {
    let sigma = scramble(n, 0x5eed);
    let (d, k) = (1.0e3, 3.0e2);
    // The band entries (node i, node j, value), node order.
    let mut band = Vec::new();
    for i in 0..n {
        band.push((i, i, -2.0 * d - 1.0));
        if i > 0 {
            band.push((i, i - 1, d + k));
        }
        if i + 1 < n {
            band.push((i, i + 1, d - k));
        }
    }
    let entries: Vec<(usize, usize, f64)> = band
        .iter()
        .map(|&(i, j, v)| (sigma[i], sigma[j], v))
        .collect();
    let (rows, cols): (Vec<usize>, Vec<usize>) = if full {
        (0..n * n).map(|e| (e / n, e % n)).unzip()
    } else {
        entries.iter().map(|&(r, c, _)| (r, c)).unzip()
    };
    let (e_f, e_j) = (entries.clone(), entries);
    let x0: Vec<f64> = (0..n).map(|i| ((i * 7 % 11) as f64 - 5.0) / 5.0).collect();
    TestSystem {
        kinds: vec![StateKind::Displacement; n],
        rows,
        cols,
        f: Box::new(move |_, x, dx| {
            for (i, xi) in x.iter().enumerate() {
                dx[i] = -cubic * xi * xi * xi;
            }
            for &(r, c, v) in &e_f {
                dx[r] += v * x[c];
            }
        }),
        jac: Box::new(move |_, x, vals| {
            if full {
                vals.fill(0.0);
                for &(r, c, v) in &e_j {
                    vals[r * n + c] += v;
                }
                for i in 0..n {
                    vals[i * n + i] -= 3.0 * cubic * x[i] * x[i];
                }
            } else {
                // The diagonal entries come first in every node's triple, in `band` order.
                for (val, &(r, c, v)) in vals.iter_mut().zip(&e_j) {
                    *val = if r == c {
                        v - 3.0 * cubic * x[r] * x[r]
                    } else {
                        v
                    };
                }
            }
        }),
        linear: cubic == 0.0,
        autonomous: true,
        x0,
        constraints: Constraints::none(),
    }
}

const STIFF: [Method; 7] = [
    Method::Rodas4,
    Method::Rodas5,
    Method::Esdirk34,
    Method::Trbdf2,
    Method::Radau5,
    Method::Trapezoid,
    Method::Midpoint,
];

/// The same working tolerances, rtol 1e-6 and atol 1e-9, for every method: `trbdf2` tightens
/// the tolerances it is given (`Method::tolerance_scale`: `4 rtol^(3/2)`), so it is given
/// the rtol that becomes 1e-6 and the atol that becomes 1e-9. (At rtol 1e-6 itself it
/// works to 4e-9 and takes some 9 500 steps, over which the banded and dense round-off, 1e-16
/// apart, tip a few of the controller's keep-or-change decisions differently: 9557 against
/// 9531 steps.)
fn opts(m: Method) -> Options<'static> {
    let rtol = if m == Method::Trbdf2 {
        (1e-6f64 / 4.0).powf(2.0 / 3.0)
    } else {
        1e-6
    };
    let scale = m.tolerance_scale(rtol, 1e-9);
    Options {
        rtol,
        atol: 1e-9 / scale,
        h: Some(1e-2),
        ..Options::default()
    }
}

#[test]
fn banded_and_dense_paths_agree() {
    let n = 50;
    let grid = Grid::new(0.0, 0.05, 20);
    for cubic in [0.0, 5.0] {
        let (sparse, full) = (chain(n, cubic, false), chain(n, cubic, true));
        for m in STIFF {
            let (a, sa) = run(&sparse, m, grid, &opts(m)).unwrap();
            let (b, sb) = run(&full, m, grid, &opts(m)).unwrap();
            assert_eq!(sa.accepted, sb.accepted, "{m} cubic {cubic}: same steps");
            let scale = b
                .iter()
                .flat_map(|s| &s.1)
                .fold(0.0_f64, |m, v| m.max(v.abs()));
            let diff = a
                .iter()
                .zip(&b)
                .flat_map(|(x, y)| x.1.iter().zip(&y.1))
                .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
            // Round-off (the two factorizations order their operations differently) grows
            // with the number of steps: 1e-12, or 1e-14 per step on long runs (measured:
            // trbdf2 2.1e-12 and 5.5e-12 over 1493 and 1486 steps, rodas5 9.2e-14 over 177,
            // the others below 4e-15).
            let bound = 1e-12_f64.max(1e-14 * sa.accepted as f64);
            assert!(
                diff <= bound * scale,
                "{m} cubic {cubic}: banded and dense differ by {diff:e} (scale {scale:e})"
            );
        }
    }
}
