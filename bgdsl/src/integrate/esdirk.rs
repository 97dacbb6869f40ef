//! `esdirk34` and `trbdf2`: stiffly accurate, L-stable singly diagonally implicit Runge-Kutta
//! methods with an explicit first stage (ESDIRK), adaptive through an embedded pair.
//!
//! Both methods share one stepper; only the Butcher tableau differs:
//!
//! * `esdirk34`: the implicit part of ARK3(2)4L\[2\]SA of Kennedy and Carpenter, "Additive
//!   Runge-Kutta schemes for convection-diffusion-reaction equations", Appl. Numer. Math. 44
//!   (2003), table 3: four stages, order 3, embedded order 2, `gamma = 0.4358665215`.
//! * `trbdf2`: TR-BDF2 of Bank et al. (1985) as the three-stage ESDIRK of Hosea and Shampine,
//!   "Analysis and implementation of TR-BDF2", Appl. Numer. Math. 20 (1996): a trapezoidal
//!   stage to `t + (2 - sqrt 2) h`, then a BDF2 stage to `t + h`; order 2, with their
//!   third-order companion formula for the error estimate.
//!
//! Stage `i` solves `Y_i = r_i + h gamma f(t + c_i h, Y_i)` with `r_i = x + h sum_{j<i} a_ij
//! k_j` by a simplified Newton iteration with the matrix `I - h gamma J`: every stage has the
//! same `gamma`, so one LU factorization serves all stages, and all steps while `h` and `J`
//! stay the same (the driver keeps `h` when the controller proposes only a small increase).
//! After convergence `k_i = (Y_i - r_i) / (h gamma)`, which satisfies the stage equation
//! exactly and costs no extra evaluation of `f`.
//!
//! The Jacobian of a linear system is evaluated once, and one Newton iteration is exact. For a
//! nonlinear system `J` is kept from step to step while Newton converges quickly (contraction
//! factor below [`THETA_REFRESH`](super::newton::THETA_REFRESH)); it is re-evaluated at the current point when Newton
//! converged slowly, when it fails, or after a rejected step. A Newton failure with a fresh
//! Jacobian rejects the step and the controller halves `h`.
//!
//! The error estimate `h sum_j (b_j - bhat_j) k_j` is filtered through `(I - h gamma J)^{-1}`
//! (Shampine's device, as in RADAU5 and ode23tb) so that stiff components, whose raw estimate
//! is `O(1)` rather than `O(h^3)`, do not force tiny steps. Dense output is cubic Hermite
//! between the step's end points.
//!
//! # The global error of `trbdf2`
//!
//! TR-BDF2 carries its second-order solution and estimates that solution's local error with
//! the third-order companion (no local extrapolation): one step from an exact state on the
//! undamped pad (docs/STABILITY.md) gives an estimate within 1 % of the true local error.
//! A local error control, however, bounds each step's error, not their sum. On a dissipative
//! scene early errors decay; on an undamped oscillation each step's phase error is kept, so
//! the global error grows like the number of steps times the tolerance (the undamped pad at
//! rtol 1e-6, before the tolerance map below: 8762 steps, 4e-3 off, falling only like
//! `rtol^(2/3)`). Two remedies:
//!
//! * **Tolerance proportionality.** Both methods work to tolerances tightened by
//!   [`Method::tolerance_scale`] (`trbdf2`: `4 rtol^(3/2)`), so that their global errors
//!   follow the rtol asked for rather than `rtol^(2/3)`.
//! * **A global error estimate.** Where local errors still accumulate past the tolerance (many
//!   periods of an undamped oscillation), `trbdf2` says so: once the sum of its accepted
//!   local error norms exceeds [`TRACK_FROM`] (the errors before add at most that much), it
//!   propagates `g <- Phi g + est` with the step's linearization `Phi` (see
//!   [`Esdirk::propagate_global_error`]) and stops with [`Error::GlobalErrorTooLarge`] when
//!   `|g|` exceeds [`GLOBAL_ERROR_LIMIT`] caller's tolerances, `|g|` in the weighted RMS norm
//!   with the scale `max(atol_i, rtol max_t |x_i|)` (the largest value each state has
//!   reached, as the relative output errors of CONVENTIONS §6 are measured).
//!
//! While it was being developed (before the estimate was capped by the sum of the local
//! errors, see below) the propagated estimate agreed with the true weighted global error to
//! 2 % where that error is large (undamped pad: 3457 against 3410 at the output samples) and
//! overestimated it on very stiff oscillatory scenes (E = 1e9: 137 against 0.013), which is
//! why the limit has a margin; docs/STABILITY.md gives the current figures (where the runs
//! stop, and with what estimate). esdirk34 carries its third-order solution and estimates its
//! second-order one, so its estimate bounds rather than tracks the error; it is not checked.

use super::driver::{Adaptive, Carve, Ctx, hermite};
use super::newton::{
    FIRST_CORRECTION_OK, JacobianAge, KAPPA_MAX, MAX_NEWTON_FAILURES, NEWTON_MAX, Newton,
    THETA_DIVERGE,
};
use super::{Error, Method, linalg};
use crate::System;

const MAX_STAGES: usize = 4;

/// An ESDIRK tableau: `a[i][j]` for `j < i` (the diagonal is `gamma` for `i > 0`, the first
/// row is zero), nodes `c`, and embedded weights `b_hat`. The weights `b` are the last row
/// of `A` (stiffly accurate): `b_j = a[s-1][j]`, `b_{s-1} = gamma`.
pub(crate) struct Tableau {
    pub method: Method,
    pub stages: usize,
    pub gamma: f64,
    pub c: [f64; MAX_STAGES],
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    pub b_hat: [f64; MAX_STAGES],
    /// The embedded formula is of higher order than the propagated one, so the estimate is
    /// the local error of the solution the method carries on (no local extrapolation), and
    /// propagating it estimates the global error (see [`GLOBAL_ERROR_LIMIT`]).
    pub estimates_propagated: bool,
}

impl Tableau {
    /// Weight `b_j` of the main method.
    pub fn b(&self, j: usize) -> f64 {
        if j + 1 == self.stages {
            self.gamma
        } else {
            self.a[self.stages - 1][j]
        }
    }
}

/// Kennedy-Carpenter ESDIRK3(2)4L\[2\]SA (the implicit part of ARK3(2)4L\[2\]SA), as exact
/// rationals from their paper.
const KC_GAMMA: f64 = 1_767_732_205_903.0 / 4_055_673_282_236.0;

pub(crate) const ESDIRK34: Tableau = Tableau {
    method: Method::Esdirk34,
    stages: 4,
    gamma: KC_GAMMA,
    c: [0.0, 2.0 * KC_GAMMA, 0.6, 1.0],
    a: [
        [0.0; MAX_STAGES],
        [KC_GAMMA, 0.0, 0.0, 0.0],
        [
            2_746_238_789_719.0 / 10_658_868_560_708.0,
            -640_167_445_237.0 / 6_845_629_431_997.0,
            0.0,
            0.0,
        ],
        [
            1_471_266_399_579.0 / 7_840_856_788_654.0,
            -4_482_444_167_858.0 / 7_529_755_066_697.0,
            11_266_239_266_428.0 / 11_593_286_722_821.0,
            0.0,
        ],
    ],
    b_hat: [
        2_756_255_671_327.0 / 12_835_298_489_170.0,
        -10_771_552_573_575.0 / 22_201_958_757_719.0,
        9_247_589_265_047.0 / 10_645_013_368_117.0,
        2_193_209_047_091.0 / 5_459_859_503_100.0,
    ],
    estimates_propagated: false,
};

/// TR-BDF2 with `d = gamma / 2 = 1 - sqrt(2)/2` and `w = sqrt(2)/4` (Hosea-Shampine).
const TR_D: f64 = 0.292_893_218_813_452_5;
const TR_W: f64 = 0.353_553_390_593_273_8;

pub(crate) const TRBDF2: Tableau = Tableau {
    method: Method::Trbdf2,
    stages: 3,
    gamma: TR_D,
    c: [0.0, 2.0 * TR_D, 1.0, 0.0],
    a: [
        [0.0; MAX_STAGES],
        [TR_D, 0.0, 0.0, 0.0],
        [TR_W, TR_W, 0.0, 0.0],
        [0.0; MAX_STAGES],
    ],
    b_hat: [
        (1.0 - TR_W) / 3.0,
        (3.0 * TR_W + 1.0) / 3.0,
        TR_D / 3.0,
        0.0,
    ],
    estimates_propagated: true,
};

/// The largest global error estimate of `trbdf2`, in units of the caller's tolerance (the
/// weighted RMS norm of the module documentation, times
/// [`Method::tolerance_scale`](super::Method::tolerance_scale)), before the run stops with
/// [`Error::GlobalErrorTooLarge`]: 1e3, the ratio of error to rtol at which docs/STABILITY.md
/// calls a run silently wrong. `trbdf2` works to tolerances tightened so that its global
/// error follows rtol (`Method::tolerance_scale`), so the limit is the same at every rtol:
/// whether a run stops depends on how the scene accumulates errors (an undamped oscillation
/// over many periods), not on the tolerance asked for. (The blow-up of tests/errors.rs at
/// rtol 1e-10 is a few thousand tolerances off before its singularity, which is the problem
/// to report.)
pub(crate) const GLOBAL_ERROR_LIMIT: f64 = 1e3;
/// The sum of the accepted steps' local error norms (in units of the caller's tolerance,
/// like [`GLOBAL_ERROR_LIMIT`]) from which the global error is propagated. The errors of the steps before add at most this much to the global error
/// (with non-expanding step maps), a tenth of [`GLOBAL_ERROR_LIMIT`]; the propagation costs
/// one sparse product with `J` and `stages - 1` solves per step, so short or damped runs
/// skip it (the paper's damped pad sums to 86 over 10 s at rtol 1e-6).
pub(crate) const TRACK_FROM: f64 = 100.0;

/// The error norm reported to the controller for a Newton failure: about halves the step
/// for an error order of 3.
const NEWTON_REJECT: f64 = 8.0;

/// The ESDIRK stepper and its workspace.
pub(crate) struct Esdirk<'w> {
    tab: &'static Tableau,
    n: usize,
    linear: bool,
    vals: &'w mut [f64],
    /// `I - h gamma J`, banded or dense as the Jacobian's pattern allows.
    lu: linalg::Factorization<'w>,
    /// The stage derivatives `k_i`, `stages` vectors one after the other.
    k: &'w mut [f64],
    f0: &'w mut [f64],
    f1: &'w mut [f64],
    r: &'w mut [f64],
    y: &'w mut [f64],
    delta: &'w mut [f64],
    est: &'w mut [f64],
    out: &'w mut [f64],
    /// The propagated global error estimate (methods with `estimates_propagated` only).
    global: &'w mut [f64],
    /// Its weighted norm after the last accepted step.
    global_norm: f64,
    /// The sum of the local error norms of the accepted steps.
    err_sum: f64,
    /// The local error norm of the last attempt.
    last_err: f64,
    /// The sum of the weighted norms of the local errors propagated into `global`.
    est_sum: f64,
    /// The caller's tolerance over the one the method works to
    /// ([`Method::tolerance_scale`](super::Method::tolerance_scale)): a weighted norm times
    /// this is in units of the caller's tolerance.
    tol_scale: f64,
    /// The largest `|x_i|` of the accepted points so far, the scale of the global error.
    scale: &'w mut [f64],
    /// The step size `lu` was factored for (NaN: none).
    lu_h: f64,
    /// When to re-evaluate `J`.
    age: JacobianAge,
    newton_failures: usize,
}

impl<'w> Esdirk<'w> {
    pub const fn workspace_len(tab: &Tableau, n: usize, nnz: usize) -> usize {
        nnz + linalg::Factorization::workspace_len(n) + (tab.stages + 9) * n
    }

    pub const fn index_workspace_len(n: usize) -> usize {
        linalg::Factorization::index_workspace_len(n)
    }

    pub fn new<S: System + ?Sized>(
        tab: &'static Tableau,
        sys: &S,
        n: usize,
        work: &mut Carve<'w, f64>,
        iwork: &mut Carve<'w, usize>,
    ) -> Self {
        Esdirk {
            tab,
            n,
            linear: sys.is_linear(),
            vals: work.take(sys.jacobian_nnz()),
            lu: linalg::Factorization::new(
                n,
                sys.jacobian_rows(),
                sys.jacobian_cols(),
                linalg::Choice::Auto,
                work.take(linalg::Factorization::workspace_len(n)),
                iwork.take(linalg::Factorization::index_workspace_len(n)),
            ),
            k: work.take(tab.stages * n),
            f0: work.take(n),
            f1: work.take(n),
            r: work.take(n),
            y: work.take(n),
            delta: work.take(n),
            est: work.take(n),
            out: work.take(n),
            global: work.take(n),
            global_norm: 0.0,
            err_sum: 0.0,
            last_err: 0.0,
            est_sum: 0.0,
            tol_scale: 1.0,
            scale: work.take(n),
            lu_h: f64::NAN,
            age: JacobianAge::new(sys.is_linear()),
            newton_failures: 0,
        }
    }

    fn evaluate_jacobian<S: System + ?Sized>(&mut self, cx: &mut Ctx<'_, S>, t: f64, x: &[f64]) {
        cx.jacobian_values(t, x, self.vals);
        self.age.evaluated();
        self.lu_h = f64::NAN;
    }

    /// Solves stage `s >= 1` of the step from `(t, x)`; on convergence `k_s` holds the stage
    /// derivative and `y` the stage value.
    fn stage<S: System + ?Sized>(
        &mut self,
        cx: &mut Ctx<'_, S>,
        s: usize,
        t: f64,
        h: f64,
        x: &[f64],
    ) -> Newton {
        let n = self.n;
        let tab = self.tab;
        let hg = h * tab.gamma;
        let (done, rest) = self.k.split_at_mut(s * n);
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..s {
                acc += tab.a[s][j] * done[j * n + i];
            }
            self.r[i] = x[i] + h * acc;
            // Predictor: the previous stage's derivative.
            self.y[i] = self.r[i] + hg * done[(s - 1) * n + i];
        }
        let tau = t + tab.c[s] * h;
        let ks = &mut rest[..n];
        let mut norm_old = 0.0;
        let kappa = KAPPA_MAX
            .min(libm::sqrt(cx.rtol))
            .max(10.0 * f64::EPSILON / cx.rtol);
        let mut converged = false;
        for iter in 0..NEWTON_MAX {
            cx.f(tau, self.y, ks);
            if !linalg::all_finite(ks) {
                return Newton::NonFinite;
            }
            for i in 0..n {
                self.delta[i] = self.r[i] + hg * ks[i] - self.y[i];
            }
            self.lu.solve(self.delta);
            for i in 0..n {
                self.y[i] += self.delta[i];
            }
            if self.linear {
                // Newton's method is exact for an affine f with its exact Jacobian.
                converged = true;
                break;
            }
            let norm = cx.err_norm(self.delta, x, self.y);
            if !norm.is_finite() {
                return Newton::NonFinite;
            }
            if iter == 0 {
                if norm <= FIRST_CORRECTION_OK {
                    converged = true;
                    break;
                }
            } else {
                let theta = norm / norm_old;
                self.age.theta_max = self.age.theta_max.max(theta);
                if theta >= THETA_DIVERGE {
                    return Newton::Diverged;
                }
                if theta / (1.0 - theta) * norm <= kappa {
                    converged = true;
                    break;
                }
            }
            norm_old = norm;
        }
        if !converged {
            self.age.theta_max = f64::INFINITY;
            return Newton::Diverged;
        }
        for i in 0..n {
            ks[i] = (self.y[i] - self.r[i]) / hg;
        }
        Newton::Converged
    }
}

impl Esdirk<'_> {
    /// The weighted RMS norm of `e` with the scale `max(atol_i, rtol max_t |x_i|)`.
    fn weighted_norm<S: System + ?Sized>(&self, cx: &Ctx<'_, S>, e: &[f64]) -> f64 {
        let n = self.n;
        if n == 0 {
            return 0.0;
        }
        let mut sum = 0.0;
        for i in 0..n {
            let r = e[i] / cx.atol_of(i).max(cx.rtol * self.scale[i]);
            sum += r * r;
        }
        libm::sqrt(sum / n as f64)
    }

    /// After an accepted step of `h` from `x` (to `y`): `g <- Phi g + est`, where `Phi` is
    /// the step's linearization (the ESDIRK stages applied to a perturbation, with the step's
    /// Jacobian and factorization: `dY_1 = g`, `dk_1 = J g`, `dY_s = (I - h gamma J)^{-1}
    /// (g + h sum_{j<s} a_sj dk_j)`, `dk_s = (dY_s - dr_s) / (h gamma)`, `Phi g = dY_last`)
    /// and `est` the step's filtered local error estimate; then the weighted norm of `g`,
    /// at most the sum of the local errors' norms.
    /// Costs one product with the sparse Jacobian and `stages - 1` solves per accepted step.
    fn propagate_global_error<S: System + ?Sized>(&mut self, cx: &Ctx<'_, S>, h: f64) {
        let n = self.n;
        let tab = self.tab;
        let hg = h * tab.gamma;
        // dk_1 = J g into the first stage slot.
        let (rows, cols) = (cx.sys.jacobian_rows(), cx.sys.jacobian_cols());
        linalg::sparse_matvec(rows, cols, self.vals, self.global, &mut self.k[..n]);
        for s in 1..tab.stages {
            let (done, rest) = self.k.split_at_mut(s * n);
            for i in 0..n {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += tab.a[s][j] * done[j * n + i];
                }
                self.r[i] = self.global[i] + h * acc;
                self.delta[i] = self.r[i];
            }
            self.lu.solve(self.delta);
            let ks = &mut rest[..n];
            for i in 0..n {
                ks[i] = (self.delta[i] - self.r[i]) / hg;
            }
        }
        // Stiffly accurate: Phi g is the last stage perturbation, now in `delta`.
        for i in 0..n {
            self.global[i] = self.delta[i] + self.est[i];
        }
        self.est_sum += self.weighted_norm(cx, self.est);
        self.global_norm = self.weighted_norm(cx, self.global);
        // Where the problem itself amplifies perturbations (a blow-up, an unstable
        // equilibrium), no local error control keeps the global error near the tolerance;
        // that is the problem's conditioning, not an accumulation of the method's errors, so
        // the estimate is held to the sum of the local errors it propagates (its bound for
        // non-expanding step maps).
        if self.global_norm > self.est_sum {
            let q = self.est_sum / self.global_norm;
            for v in self.global.iter_mut() {
                *v *= q;
            }
            self.global_norm = self.est_sum;
        }
        if !self.global_norm.is_finite() {
            // A step the control accepted has a finite estimate; an overflow here says
            // nothing about the solution, so tracking starts again.
            self.global.fill(0.0);
            self.global_norm = 0.0;
            self.est_sum = 0.0;
        }
    }
}

impl<S: System + ?Sized> Adaptive<S> for Esdirk<'_> {
    fn err_order(&self) -> f64 {
        // Both pairs estimate a local error of order h^3.
        3.0
    }

    fn start(&mut self, cx: &mut Ctx<'_, S>, t: f64, x: &[f64]) -> Result<(), Error> {
        cx.f(t, x, self.f0);
        self.age.start();
        self.global.fill(0.0);
        self.global_norm = 0.0;
        self.err_sum = 0.0;
        self.est_sum = 0.0;
        self.tol_scale = cx.tol_scale;
        for (s, v) in self.scale.iter_mut().zip(x) {
            *s = v.abs();
        }
        Ok(())
    }

    fn f0(&self) -> &[f64] {
        self.f0
    }

    fn attempt(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &[f64]) -> Result<f64, Error> {
        let n = self.n;
        let stages = self.tab.stages;
        // A non-finite derivative at an accepted point cannot be cured by a smaller step.
        if !linalg::all_finite(self.f0) {
            return Err(Error::NonFinite { t });
        }
        self.age.begin_attempt();
        loop {
            if self.age.needs_evaluation() {
                self.evaluate_jacobian(cx, t, x);
            }
            if h != self.lu_h {
                cx.stats.lu_decomps += 1;
                let (rows, cols) = (cx.sys.jacobian_rows(), cx.sys.jacobian_cols());
                if !self
                    .lu
                    .factor(1.0, h * self.tab.gamma, rows, cols, self.vals)
                {
                    self.lu_h = f64::NAN;
                    return Err(Error::SingularMatrix { t });
                }
                self.lu_h = h;
            }
            self.k[..n].copy_from_slice(self.f0);
            self.age.theta_max = 0.0;
            let mut outcome = Newton::Converged;
            for s in 1..stages {
                outcome = self.stage(cx, s, t, h, x);
                if !matches!(outcome, Newton::Converged) {
                    break;
                }
            }
            match outcome {
                Newton::Converged => break,
                // Rejected by the driver, which shrinks the step.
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
        // Stiffly accurate: the new point is the last stage value, now in `y`.
        let tab = self.tab;
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..stages {
                acc += (tab.b(j) - tab.b_hat[j]) * self.k[j * n + i];
            }
            self.est[i] = h * acc;
        }
        self.lu.solve(self.est);
        let err = cx.err_norm(self.est, x, self.y);
        self.last_err = err;
        Ok(cx.error_with_f_new(err, t + h, self.y, self.f1))
    }

    fn x_new(&self) -> &[f64] {
        self.y
    }

    fn accept(&mut self, cx: &mut Ctx<'_, S>, _t: f64, h: f64, _x: &[f64], _t_new: f64) {
        self.age.accepted();
        if self.tab.estimates_propagated {
            self.err_sum += self.last_err;
            // Track the running scale of every state from the start.
            for (s, v) in self.scale.iter_mut().zip(self.y.iter()) {
                *s = s.max(v.abs());
            }
            // `global` is propagated once the local errors sum past TRACK_FROM.
            if self.err_sum * self.tol_scale > TRACK_FROM {
                self.propagate_global_error(cx, h);
            }
        }
    }

    fn check_accepted(&self, t: f64) -> Result<(), Error> {
        if self.global_norm * self.tol_scale > GLOBAL_ERROR_LIMIT {
            return Err(Error::GlobalErrorTooLarge {
                method: self.tab.method,
                t,
                estimate: self.global_norm * self.tol_scale,
            });
        }
        Ok(())
    }

    fn dense(&mut self, theta: f64, h: f64, x: &[f64]) -> &[f64] {
        hermite(theta, h, x, self.f0, self.y, self.f1, self.out);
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
    use super::{ESDIRK34, TRBDF2, Tableau};

    /// `sum_j b_j phi_j` for weights `b` of a tableau.
    fn dot(tab: &Tableau, b: &dyn Fn(usize) -> f64, phi: &dyn Fn(usize) -> f64) -> f64 {
        (0..tab.stages).map(|j| b(j) * phi(j)).sum()
    }

    /// Full `A` including the diagonal.
    fn a(tab: &Tableau, i: usize, j: usize) -> f64 {
        if i > 0 && i == j {
            tab.gamma
        } else if j < i {
            tab.a[i][j]
        } else {
            0.0
        }
    }

    /// Residuals of the order conditions up to order 3 for weights `b`.
    fn order_residuals(tab: &Tableau, b: &dyn Fn(usize) -> f64) -> [f64; 4] {
        let c = |j: usize| tab.c[j];
        let ac = |i: usize| {
            (0..tab.stages)
                .map(|j| a(tab, i, j) * tab.c[j])
                .sum::<f64>()
        };
        [
            dot(tab, b, &|_| 1.0) - 1.0,
            dot(tab, b, &c) - 0.5,
            dot(tab, b, &|j| c(j) * c(j)) - 1.0 / 3.0,
            dot(tab, b, &ac) - 1.0 / 6.0,
        ]
    }

    /// The stability function `R(z)` of the (stiffly accurate) method at complex `z = (re, im)`:
    /// `Y_1 = 1`, `Y_i = (1 + z sum_{j<i} a_ij Y_j) / (1 - z gamma)`, `R = Y_s`.
    fn stability(tab: &Tableau, z: (f64, f64)) -> (f64, f64) {
        let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let div = |a: (f64, f64), b: (f64, f64)| {
            let d = b.0 * b.0 + b.1 * b.1;
            ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
        };
        let mut y = [(0.0, 0.0); 4];
        y[0] = (1.0, 0.0);
        for i in 1..tab.stages {
            let mut s = (0.0, 0.0);
            for j in 0..i {
                s.0 += tab.a[i][j] * y[j].0;
                s.1 += tab.a[i][j] * y[j].1;
            }
            let num = mul(z, s);
            let den = (1.0 - z.0 * tab.gamma, -z.1 * tab.gamma);
            y[i] = div((1.0 + num.0, num.1), den);
        }
        y[tab.stages - 1]
    }

    fn abs(z: (f64, f64)) -> f64 {
        z.0.hypot(z.1)
    }

    fn check_consistent_nodes(tab: &Tableau) {
        for i in 0..tab.stages {
            let row: f64 = (0..tab.stages).map(|j| a(tab, i, j)).sum();
            assert!(
                (row - tab.c[i]).abs() < 1e-15,
                "row {i}: {row} vs c {}",
                tab.c[i]
            );
        }
    }

    #[test]
    fn esdirk34_satisfies_its_order_conditions() {
        let tab = &ESDIRK34;
        check_consistent_nodes(tab);
        let r = order_residuals(tab, &|j| tab.b(j));
        assert!(r.iter().all(|r| r.abs() < 1e-15), "order 3: {r:?}");
        let rh = order_residuals(tab, &|j| tab.b_hat[j]);
        assert!(
            rh[..2].iter().all(|r| r.abs() < 1e-15),
            "embedded order 2: {rh:?}"
        );
        // The embedded method is of order exactly 2, or the estimate would vanish.
        assert!(rh[2].abs() > 1e-3 || rh[3].abs() > 1e-3, "{rh:?}");
    }

    #[test]
    fn trbdf2_satisfies_its_order_conditions() {
        let tab = &TRBDF2;
        check_consistent_nodes(tab);
        let r = order_residuals(tab, &|j| tab.b(j));
        assert!(r[..2].iter().all(|r| r.abs() < 1e-15), "order 2: {r:?}");
        assert!(r[2].abs() > 1e-3, "TR-BDF2 is of order 2 only: {r:?}");
        // Hosea-Shampine's companion formula is of order 3.
        let rh = order_residuals(tab, &|j| tab.b_hat[j]);
        assert!(
            rh.iter().all(|r| r.abs() < 1e-15),
            "embedded order 3: {rh:?}"
        );
        // gamma = 2 - sqrt 2 for the trapezoidal stage.
        assert!((tab.c[1] - (2.0 - 2f64.sqrt())).abs() < 1e-15);
    }

    #[test]
    fn both_methods_are_l_stable() {
        for tab in [&ESDIRK34, &TRBDF2] {
            // R(-inf) = 0.
            assert!(abs(stability(tab, (-1e12, 0.0))) < 1e-9);
            // |R| <= 1 on the imaginary axis and the negative real axis: with no poles in
            // the left half plane (the only pole is 1 / gamma > 0), the maximum principle
            // gives A-stability.
            for k in 0..400 {
                let r = f64::powf(10.0, -4.0 + 0.025 * k as f64);
                for z in [(0.0, r), (-r, 0.0)] {
                    let v = abs(stability(tab, z));
                    assert!(v <= 1.0 + 1e-14, "|R({z:?})| = {v}");
                }
            }
            // Consistent with e^z near 0.
            let z: f64 = 1e-2;
            assert!((stability(tab, (z, 0.0)).0 - z.exp()).abs() < 1e-6);
        }
    }
}
