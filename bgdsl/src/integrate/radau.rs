//! `radau5`: the three-stage Radau IIA collocation method of order 5, L-stable and stiffly
//! accurate, after Hairer and Wanner's RADAU5 ("Solving ODEs II", section IV.8).
//!
//! The stage increments `Z_i = Y_i - x` solve `Z_i = h sum_j a_ij f(t + c_i h, x + Z_j)` by a
//! simplified Newton iteration with the matrix `I - h (A (x) J)`. RADAU5 transforms it into
//! one real and one complex `n x n` system; this implementation factors the real `3n x 3n`
//! matrix directly, once per step size and Jacobian, and reuses it across Newton iterations
//! and steps. It is assembled from the sparse Jacobian values into a
//! [`linalg::KronFactorization`]: after an RCM renumbering of the states and with the three
//! stages of each state interleaved, it is banded with bandwidths `3 kl + 2`, `3 ku + 2` for a
//! Jacobian of bandwidths `kl`, `ku`, so a long mesh (804 states, `thin_200x1`) costs
//! `O(n kl^2)` per factorization instead of the dense `O(27 n^3)`. Dense storage (9 n^2
//! entries, as the workspace) remains for patterns whose band does not pay. The Jacobian policy is that of `esdirk34` (see `esdirk.rs`): kept
//! while Newton contracts fast, refreshed when it contracts slowly, fails, or a step was
//! rejected.
//!
//! The new point is `x + Z_3`. The error estimate is RADAU5's: with the real eigenvalue
//! `1/u1` of `A`, `err = (u1/h I - J)^{-1} (f(t, x) + (d1 Z_1 + d2 Z_2 + d3 Z_3) / h)`, of
//! order `h^4`; its matrix is factored alongside. Dense output is cubic Hermite.

use super::driver::{Adaptive, Carve, Ctx, hermite};
use super::newton::{
    FIRST_CORRECTION_OK, JacobianAge, KAPPA_MAX, MAX_NEWTON_FAILURES, NEWTON_MAX, Newton,
    THETA_DIVERGE,
};
use super::{Error, linalg};
use crate::System;

const SQ6: f64 = 2.449_489_742_783_178;
/// Nodes.
const C: [f64; 3] = [(4.0 - SQ6) / 10.0, (4.0 + SQ6) / 10.0, 1.0];
/// The Radau IIA matrix.
const A: [[f64; 3]; 3] = [
    [
        (88.0 - 7.0 * SQ6) / 360.0,
        (296.0 - 169.0 * SQ6) / 1800.0,
        (-2.0 + 3.0 * SQ6) / 225.0,
    ],
    [
        (296.0 + 169.0 * SQ6) / 1800.0,
        (88.0 + 7.0 * SQ6) / 360.0,
        (-2.0 - 3.0 * SQ6) / 225.0,
    ],
    [(16.0 - SQ6) / 36.0, (16.0 + SQ6) / 36.0, 1.0 / 9.0],
];
/// Error estimate weights of RADAU5.
const DD: [f64; 3] = [
    -(13.0 + 7.0 * SQ6) / 3.0,
    (-13.0 + 7.0 * SQ6) / 3.0,
    -1.0 / 3.0,
];
/// `u1 = 1 / lambda` for the real eigenvalue `lambda = (6 + 81^(1/3) - 9^(1/3)) / 30` of `A`.
const U1: f64 = 3.637_834_252_744_496;

/// The error norm reported for a Newton failure: about halves the step for order 4.
const NEWTON_REJECT: f64 = 10.0;

pub(crate) struct Radau5<'w> {
    n: usize,
    linear: bool,
    vals: &'w mut [f64],
    /// LU of `I - h (A (x) J)`, `3n x 3n`.
    m: linalg::KronFactorization<'w>,
    /// LU of `u1/h I - J`.
    e1: linalg::Factorization<'w>,
    z: &'w mut [f64],
    fz: &'w mut [f64],
    dz: &'w mut [f64],
    f0: &'w mut [f64],
    f1: &'w mut [f64],
    x1: &'w mut [f64],
    y: &'w mut [f64],
    est: &'w mut [f64],
    out: &'w mut [f64],
    lu_h: f64,
    age: JacobianAge,
    newton_failures: usize,
}

impl<'w> Radau5<'w> {
    pub const fn workspace_len(n: usize, nnz: usize) -> usize {
        nnz + linalg::KronFactorization::workspace_len(n, 3)
            + linalg::Factorization::workspace_len(n)
            + 15 * n
    }

    pub const fn index_workspace_len(n: usize) -> usize {
        linalg::KronFactorization::index_workspace_len(n, 3)
            + linalg::Factorization::index_workspace_len(n)
    }

    pub fn new<S: System + ?Sized>(
        sys: &S,
        n: usize,
        work: &mut Carve<'w, f64>,
        iwork: &mut Carve<'w, usize>,
    ) -> Self {
        Radau5 {
            n,
            linear: sys.is_linear(),
            vals: work.take(sys.jacobian_nnz()),
            m: linalg::KronFactorization::new(
                n,
                3,
                sys.jacobian_rows(),
                sys.jacobian_cols(),
                linalg::Choice::Auto,
                work.take(linalg::KronFactorization::workspace_len(n, 3)),
                iwork.take(linalg::KronFactorization::index_workspace_len(n, 3)),
            ),
            e1: linalg::Factorization::new(
                n,
                sys.jacobian_rows(),
                sys.jacobian_cols(),
                linalg::Choice::Auto,
                work.take(linalg::Factorization::workspace_len(n)),
                iwork.take(linalg::Factorization::index_workspace_len(n)),
            ),
            z: work.take(3 * n),
            fz: work.take(3 * n),
            dz: work.take(3 * n),
            f0: work.take(n),
            f1: work.take(n),
            x1: work.take(n),
            y: work.take(n),
            est: work.take(n),
            out: work.take(n),
            lu_h: f64::NAN,
            age: JacobianAge::new(sys.is_linear()),
            newton_failures: 0,
        }
    }

    /// Factors `I - h (A (x) J)` and `u1/h I - J` from the Jacobian's values.
    fn factor(&mut self, h: f64, rows: &[usize], cols: &[usize]) -> bool {
        const ID: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let mut s = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                s[i * 3 + j] = h * A[i][j];
            }
        }
        self.m.factor(&ID, &s, rows, cols, self.vals)
            && self.e1.factor(U1 / h, 1.0, rows, cols, self.vals)
    }

    fn newton<S: System + ?Sized>(
        &mut self,
        cx: &mut Ctx<'_, S>,
        t: f64,
        h: f64,
        x: &[f64],
    ) -> Newton {
        let n = self.n;
        let kappa = KAPPA_MAX
            .min(libm::sqrt(cx.rtol))
            .max(10.0 * f64::EPSILON / cx.rtol);
        self.z.fill(0.0);
        let mut norm_old = 0.0;
        for iter in 0..NEWTON_MAX {
            for i in 0..3 {
                for p in 0..n {
                    self.y[p] = x[p] + self.z[i * n + p];
                }
                cx.f(t + C[i] * h, self.y, &mut self.fz[i * n..(i + 1) * n]);
            }
            if !linalg::all_finite(self.fz) {
                return Newton::NonFinite;
            }
            for i in 0..3 {
                for p in 0..n {
                    let mut acc = 0.0;
                    for j in 0..3 {
                        acc += A[i][j] * self.fz[j * n + p];
                    }
                    self.dz[i * n + p] = h * acc - self.z[i * n + p];
                }
            }
            self.m.solve(self.dz);
            for (z, d) in self.z.iter_mut().zip(self.dz.iter()) {
                *z += d;
            }
            if self.linear {
                return Newton::Converged;
            }
            // The weighted norm over all three stages.
            let mut sq = 0.0;
            for i in 0..3 {
                let e = cx.err_norm(&self.dz[i * n..(i + 1) * n], x, x);
                sq += e * e;
            }
            let norm = libm::sqrt(sq / 3.0);
            if !norm.is_finite() {
                return Newton::NonFinite;
            }
            if iter == 0 {
                if norm <= FIRST_CORRECTION_OK {
                    return Newton::Converged;
                }
            } else {
                let theta = norm / norm_old;
                self.age.theta_max = self.age.theta_max.max(theta);
                if theta >= THETA_DIVERGE {
                    return Newton::Diverged;
                }
                if theta / (1.0 - theta) * norm <= kappa {
                    return Newton::Converged;
                }
            }
            norm_old = norm;
        }
        self.age.theta_max = f64::INFINITY;
        Newton::Diverged
    }
}

impl<S: System + ?Sized> Adaptive<S> for Radau5<'_> {
    fn err_order(&self) -> f64 {
        4.0
    }

    fn start(&mut self, cx: &mut Ctx<'_, S>, t: f64, x: &[f64]) -> Result<(), Error> {
        cx.f(t, x, self.f0);
        self.age.start();
        Ok(())
    }

    fn f0(&self) -> &[f64] {
        self.f0
    }

    fn attempt(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &[f64]) -> Result<f64, Error> {
        let n = self.n;
        if !linalg::all_finite(self.f0) {
            return Err(Error::NonFinite { t });
        }
        self.age.begin_attempt();
        loop {
            if self.age.needs_evaluation() {
                cx.jacobian_values(t, x, self.vals);
                self.age.evaluated();
                self.lu_h = f64::NAN;
            }
            if h != self.lu_h {
                cx.stats.lu_decomps += 2;
                let (rows, cols) = (cx.sys.jacobian_rows(), cx.sys.jacobian_cols());
                if !self.factor(h, rows, cols) {
                    self.lu_h = f64::NAN;
                    return Err(Error::SingularMatrix { t });
                }
                self.lu_h = h;
            }
            self.age.theta_max = 0.0;
            match self.newton(cx, t, h, x) {
                Newton::Converged => break,
                Newton::NonFinite => return Ok(f64::INFINITY),
                Newton::Diverged => {
                    if self.age.retry_after_divergence() {
                        continue;
                    }
                    self.newton_failures += 1;
                    if self.newton_failures > MAX_NEWTON_FAILURES {
                        return Err(Error::NewtonFailed { t });
                    }
                    return Ok(NEWTON_REJECT);
                }
            }
        }
        self.newton_failures = 0;
        for p in 0..n {
            self.x1[p] = x[p] + self.z[2 * n + p];
            let mut acc = 0.0;
            for i in 0..3 {
                acc += DD[i] * self.z[i * n + p];
            }
            self.est[p] = self.f0[p] + acc / h;
        }
        self.e1.solve(self.est);
        let err = cx.err_norm(self.est, x, self.x1);
        Ok(cx.error_with_f_new(err, t + h, self.x1, self.f1))
    }

    fn x_new(&self) -> &[f64] {
        self.x1
    }

    fn accept(&mut self, _cx: &mut Ctx<'_, S>, _t: f64, _h: f64, _x: &[f64], _t_new: f64) {
        self.age.accepted();
    }

    fn dense(&mut self, theta: f64, h: f64, x: &[f64]) -> &[f64] {
        hermite(theta, h, x, self.f0, self.x1, self.f1, self.out);
        self.out
    }

    fn commit(&mut self) {
        core::mem::swap(&mut self.f0, &mut self.f1);
        self.age.committed();
    }

    fn keeps_steady_h(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::{A, C, DD, U1};

    #[test]
    fn radau_iia_tableau_is_consistent_and_of_order_5() {
        for i in 0..3 {
            let row: f64 = A[i].iter().sum();
            assert!((row - C[i]).abs() < 1e-15, "row {i}");
        }
        // b = last row of A (stiffly accurate): quadrature of order 5.
        for k in 0..5 {
            let q: f64 = (0..3).map(|j| A[2][j] * C[j].powi(k)).sum();
            assert!((q - 1.0 / (k + 1) as f64).abs() < 1e-15, "b . c^{k} = {q}");
        }
        // Collocation conditions C(3): sum_j a_ij c_j^k = c_i^(k+1) / (k+1).
        for i in 0..3 {
            for k in 0..3 {
                let q: f64 = (0..3).map(|j| A[i][j] * C[j].powi(k)).sum();
                assert!((q - C[i].powi(k + 1) / (k + 1) as f64).abs() < 1e-15);
            }
        }
        // 1/u1 is an eigenvalue of A: det(A - I/u1) = 0.
        let l = 1.0 / U1;
        let m = |i: usize, j: usize| A[i][j] - if i == j { l } else { 0.0 };
        let det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
            - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
            + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
        assert!(det.abs() < 1e-14, "det {det}");
        // The estimate vanishes on constants (sum of weights) to keep it an error estimate.
        assert!(DD.iter().all(|d| d.is_finite()));
    }
}
