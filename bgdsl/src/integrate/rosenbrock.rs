//! `rodas4`: the L-stable, stiffly accurate Rosenbrock method of order 4(3) of Hairer and
//! Wanner ("Solving ODEs II", section IV.7; the coefficients of their RODAS code).
//!
//! A Rosenbrock method solves one linear system per stage with the same matrix
//! `W = I / (gamma h) - J` and needs no Newton iteration, which suits the linear and mildly
//! nonlinear scenes of bond graphs. In the form used by RODAS (transformed stage variables
//! `K_i`), stage `i` solves
//!
//! ```text
//! W K_i = f(t + alpha_i h, x + sum_j a_ij K_j) + sum_j (c_ij / h) K_j + gamma_i h df/dt
//! ```
//!
//! and the step is `x + sum_j m_j K_j`; for RODAS4 the last stage is the error estimate.
//!
//! The Jacobian is evaluated once per accepted step (once in all for a linear system, whose
//! Jacobian is constant) and `W` is refactored only when `h` or `J` changed; for linear
//! systems the driver also keeps `h` when the controller proposes only a small increase, so
//! a long smooth stretch runs on one factorization. Dense output is cubic Hermite between the
//! step's end points (the derivative at the new point is the next step's first stage anyway).

use super::driver::{Adaptive, Carve, Ctx, hermite};
use super::{Error, linalg};
use crate::System;

const STAGES: usize = 6;
const GAMMA: f64 = 0.25;
/// Stage times `alpha_i`.
const ALPHA: [f64; STAGES] = [0.0, 0.386, 0.21, 0.63, 1.0, 1.0];
/// Coefficients `gamma_i` of the time derivative.
const GAMMA_T: [f64; STAGES] = [0.25, -0.1043, 0.1035, -0.036_200_000_000_000_23, 0.0, 0.0];
/// `a_ij`, strictly lower triangular, row by row.
const A: [[f64; STAGES]; STAGES] = [
    [0.0; STAGES],
    [1.544, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        0.946_678_528_081_582_6,
        0.255_701_169_898_328_4,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        3.314_825_187_068_521,
        2.896_124_015_972_201,
        0.998_641_913_997_781_7,
        0.0,
        0.0,
        0.0,
    ],
    [
        1.221_224_509_226_641,
        6.019_134_481_288_629,
        12.537_083_329_320_87,
        -0.687_886_036_105_895,
        0.0,
        0.0,
    ],
    [
        1.221_224_509_226_641,
        6.019_134_481_288_629,
        12.537_083_329_320_87,
        -0.687_886_036_105_895,
        1.0,
        0.0,
    ],
];
/// `c_ij`, strictly lower triangular, row by row.
const C: [[f64; STAGES]; STAGES] = [
    [0.0; STAGES],
    [-5.6688, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        -2.430_093_356_833_875,
        -0.206_359_915_709_191_5,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        -0.107_352_905_815_137_5,
        -9.594_562_251_023_355,
        -20.470_286_148_096_16,
        0.0,
        0.0,
        0.0,
    ],
    [
        7.496_443_313_967_647,
        -10.246_804_314_643_52,
        -33.999_903_528_199_05,
        11.708_908_932_061_6,
        0.0,
        0.0,
    ],
    [
        8.083_246_795_921_522,
        -7.981_132_988_064_893,
        -31.521_594_328_743_71,
        16.319_305_431_231_36,
        -6.058_818_238_834_054,
        0.0,
    ],
];
/// Solution weights `m_j`: stiffly accurate, the new point is the last stage's point plus
/// `K_6`.
const M: [f64; STAGES] = [
    1.221_224_509_226_641,
    6.019_134_481_288_629,
    12.537_083_329_320_87,
    -0.687_886_036_105_895,
    1.0,
    1.0,
];

/// The RODAS4 stepper and its workspace.
pub(crate) struct Rodas4<'w> {
    n: usize,
    vals: &'w mut [f64],
    jac: &'w mut [f64],
    lu: &'w mut [f64],
    piv: &'w mut [usize],
    k: [&'w mut [f64]; STAGES],
    f0: &'w mut [f64],
    f1: &'w mut [f64],
    ft: &'w mut [f64],
    y: &'w mut [f64],
    rhs: &'w mut [f64],
    x1: &'w mut [f64],
    out: &'w mut [f64],
    /// The step size `W` was factored for (NaN: none).
    lu_h: f64,
    /// Whether `jac` (and `ft`) belong to the current accepted point.
    jac_current: bool,
    /// Whether `ft` belongs to the current accepted point.
    ft_current: bool,
    linear: bool,
    autonomous: bool,
}

impl<'w> Rodas4<'w> {
    pub const fn workspace_len(n: usize, nnz: usize) -> usize {
        nnz + 2 * n * n + (STAGES + 7) * n
    }

    pub const fn index_workspace_len(n: usize) -> usize {
        n
    }

    pub fn new<S: System + ?Sized>(
        sys: &S,
        n: usize,
        work: &mut Carve<'w, f64>,
        iwork: &mut Carve<'w, usize>,
    ) -> Self {
        Rodas4 {
            n,
            vals: work.take(sys.jacobian_nnz()),
            jac: work.take(n * n),
            lu: work.take(n * n),
            piv: iwork.take(n),
            k: core::array::from_fn(|_| work.take(n)),
            f0: work.take(n),
            f1: work.take(n),
            ft: work.take(n),
            y: work.take(n),
            rhs: work.take(n),
            x1: work.take(n),
            out: work.take(n),
            lu_h: f64::NAN,
            jac_current: false,
            ft_current: false,
            linear: sys.is_linear(),
            autonomous: sys.is_autonomous(),
        }
    }

    /// Evaluates `df/dt` at `(t, x)` by a forward difference (non-autonomous systems only).
    fn refresh_time_derivative<S: System + ?Sized>(
        &mut self,
        cx: &mut Ctx<'_, S>,
        t: f64,
        x: &[f64],
    ) {
        let dt = libm::sqrt(f64::EPSILON) * t.abs().max(1e-5);
        cx.f(t + dt, x, self.ft);
        for (ft, f0) in self.ft.iter_mut().zip(self.f0.iter()) {
            *ft = (*ft - f0) / dt;
        }
        self.ft_current = true;
    }
}

impl<S: System + ?Sized> Adaptive<S> for Rodas4<'_> {
    const ERR_ORDER: f64 = 4.0;

    fn start(&mut self, cx: &mut Ctx<'_, S>, t: f64, x: &[f64]) -> Result<(), Error> {
        cx.f(t, x, self.f0);
        self.jac_current = false;
        self.ft_current = false;
        Ok(())
    }

    fn f0(&self) -> &[f64] {
        self.f0
    }

    fn attempt(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &[f64]) -> Result<f64, Error> {
        let n = self.n;
        // A non-finite derivative at an accepted point cannot be cured by a smaller step.
        if !linalg::all_finite(self.f0) {
            return Err(Error::NonFinite { t });
        }
        if !self.jac_current {
            cx.jacobian(t, x, self.vals, self.jac);
            self.jac_current = true;
            self.lu_h = f64::NAN;
        }
        if !self.autonomous && !self.ft_current {
            self.refresh_time_derivative(cx, t, x);
        }
        if h != self.lu_h {
            linalg::shifted(n, 1.0 / (GAMMA * h), 1.0, self.jac, self.lu);
            cx.stats.lu_decomps += 1;
            if !linalg::lu_factor(n, self.lu, self.piv) {
                self.lu_h = f64::NAN;
                return Err(Error::SingularMatrix { t });
            }
            self.lu_h = h;
        }
        for s in 0..STAGES {
            let (done, rest) = self.k.split_at_mut(s);
            let ks = &mut *rest[0];
            if s == 0 {
                ks.copy_from_slice(self.f0);
            } else {
                for i in 0..n {
                    let mut acc = x[i];
                    for (j, kj) in done.iter().enumerate() {
                        acc += A[s][j] * kj[i];
                    }
                    self.y[i] = acc;
                }
                cx.f(t + ALPHA[s] * h, self.y, ks);
            }
            for i in 0..n {
                let mut acc = ks[i];
                for (j, kj) in done.iter().enumerate() {
                    acc += C[s][j] / h * kj[i];
                }
                if !self.autonomous {
                    acc += GAMMA_T[s] * h * self.ft[i];
                }
                self.rhs[i] = acc;
            }
            linalg::lu_solve(n, self.lu, self.piv, self.rhs);
            ks.copy_from_slice(self.rhs);
        }
        for i in 0..n {
            let mut acc = x[i];
            for (j, kj) in self.k.iter().enumerate() {
                acc += M[j] * kj[i];
            }
            self.x1[i] = acc;
        }
        Ok(cx.err_norm(self.k[STAGES - 1], x, self.x1))
    }

    fn x_new(&self) -> &[f64] {
        self.x1
    }

    fn accept(&mut self, cx: &mut Ctx<'_, S>, _t: f64, _h: f64, _x: &[f64], t_new: f64) {
        // Needed for the Hermite dense output and as the first stage of the next step.
        cx.f(t_new, self.x1, self.f1);
    }

    fn dense(&mut self, theta: f64, h: f64, x: &[f64]) -> &[f64] {
        hermite(theta, h, x, self.f0, self.x1, self.f1, self.out);
        self.out
    }

    fn commit(&mut self) {
        core::mem::swap(&mut self.f0, &mut self.f1);
        // A linear system's Jacobian is constant; anything else is re-evaluated at the new
        // point, as a Rosenbrock method's order requires the exact Jacobian.
        if !self.linear {
            self.jac_current = false;
        }
        self.ft_current = false;
    }

    fn keeps_steady_h(&self) -> bool {
        self.linear
    }
}
