//! `rodas4` and `rodas5`: L-stable, stiffly accurate Rosenbrock methods.
//!
//! * `rodas4`: order 4(3) of Hairer and Wanner ("Solving ODEs II", section IV.7; the
//!   coefficients of their RODAS code), six stages, `gamma = 0.25`.
//! * `rodas5`: order 5(4) of Di Marzo, "RODAS5(4) -- Méthodes de Rosenbrock d'ordre 5(4)
//!   adaptées aux problèmes différentiels-algébriques", MSc thesis, Université de Genève
//!   (1993): eight stages, `gamma = 0.19`, in the same transformed form (the coefficients as
//!   tabulated by OrdinaryDiffEq.jl's `Rodas5Tableau`).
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
//! and the step is `x + sum_j m_j K_j`; for both methods the last stage is the error estimate
//! (the solution weights are the last stage's `a` row plus one).
//!
//! The Jacobian is evaluated once per accepted step (once in all for a linear system, whose
//! Jacobian is constant) and `W` is refactored only when `h` or `J` changed; for linear
//! systems the driver also keeps `h` when the controller proposes only a small increase, so
//! a long smooth stretch runs on one factorization. Dense output is cubic Hermite between the
//! step's end points (the derivative at the new point is the next step's first stage anyway).

use super::driver::{Adaptive, Carve, Ctx, hermite};
use super::{Error, linalg};
use crate::System;

/// A Rosenbrock tableau in the transformed form of RODAS.
pub(crate) struct Tableau<const S: usize> {
    pub gamma: f64,
    /// Stage times `alpha_i`.
    pub alpha: [f64; S],
    /// Coefficients `gamma_i` of the time derivative.
    pub gamma_t: [f64; S],
    /// `a_ij`, strictly lower triangular, row by row.
    pub a: [[f64; S]; S],
    /// `c_ij`, strictly lower triangular, row by row.
    pub c: [[f64; S]; S],
    /// Solution weights `m_j`.
    pub m: [f64; S],
    /// Order `q` of the error estimate `K_S ~ h^q`.
    pub err_order: f64,
    /// The method's own continuous extension, if any: rows `h_r` with `D_r = sum_j h_rj K_j`
    /// and `x(theta) = (1 - theta) x0 + theta (x1 + (1 - theta) (D_1 + theta (D_2 +
    /// theta D_3)))`. Without one, dense output is cubic Hermite.
    pub dense: Option<[[f64; S]; 3]>,
}

const STAGES: usize = 6;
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

pub(crate) const RODAS4: Tableau<6> = Tableau {
    gamma: 0.25,
    alpha: ALPHA,
    gamma_t: GAMMA_T,
    a: A,
    c: C,
    m: M,
    err_order: 4.0,
    dense: None,
};

/// RODAS5 (Di Marzo 1993): `gamma_i`, `alpha_i`, `a_ij` and `c_ij`; the last three rows of
/// `a` repeat the sixth with ones appended (stiffly accurate), and `m` is the eighth row plus
/// one.
const R5_A6: [f64; 5] = [
    -14.096_407_730_512_59,
    6.925_207_756_232_704,
    -41.475_108_932_107_28,
    2.343_771_018_586_405,
    24.132_152_291_960_62,
];

pub(crate) const RODAS5: Tableau<8> = Tableau {
    gamma: 0.19,
    alpha: [
        0.0,
        0.38,
        0.387_850_999_832_153_3,
        0.483_971_893_787_384,
        0.457_047_700_881_958,
        1.0,
        1.0,
        1.0,
    ],
    gamma_t: [
        0.19,
        -0.182_307_922_533_371_46,
        -0.319_231_832_186_874_9,
        0.344_982_862_472_534_3,
        -0.377_417_564_392_089_8,
        0.0,
        0.0,
        0.0,
    ],
    a: [
        [0.0; 8],
        [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [
            3.040_894_194_418_781,
            1.041_747_909_077_569,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            2.576_417_536_461_461,
            1.622_083_060_776_64,
            -0.908_966_856_026_453_2,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            2.760_842_080_225_597,
            1.446_624_659_844_071,
            -0.303_698_008_455_373_8,
            0.287_749_860_032_544_3,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            R5_A6[0], R5_A6[1], R5_A6[2], R5_A6[3], R5_A6[4], 0.0, 0.0, 0.0,
        ],
        [
            R5_A6[0], R5_A6[1], R5_A6[2], R5_A6[3], R5_A6[4], 1.0, 0.0, 0.0,
        ],
        [
            R5_A6[0], R5_A6[1], R5_A6[2], R5_A6[3], R5_A6[4], 1.0, 1.0, 0.0,
        ],
    ],
    c: [
        [0.0; 8],
        [-10.313_238_851_339_93, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [
            -21.048_231_176_500_03,
            -7.234_992_135_176_716,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            32.227_515_418_533_23,
            -4.943_732_386_540_191,
            19.449_220_310_418_79,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            -20.698_655_795_900_63,
            -8.816_374_604_402_768,
            1.260_436_877_740_897,
            -0.749_564_761_378_714_6,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            -46.220_043_527_112_57,
            -17.495_348_628_574_72,
            -289.638_958_289_205_7,
            93.608_554_004_009_06,
            318.382_253_421_214_7,
            0.0,
            0.0,
            0.0,
        ],
        [
            34.200_137_334_729_35,
            -14.155_354_027_176_9,
            57.823_356_409_884,
            25.833_629_854_123_65,
            1.408_950_972_071_624,
            -6.551_835_421_242_162,
            0.0,
            0.0,
        ],
        [
            42.570_767_422_911_01,
            -13.807_706_720_179_97,
            93.989_384_324_271_24,
            18.779_196_337_145_03,
            -31.583_591_872_233_7,
            -6.685_968_952_921_985,
            -5.810_979_938_412_932,
            0.0,
        ],
    ],
    m: [
        R5_A6[0], R5_A6[1], R5_A6[2], R5_A6[3], R5_A6[4], 1.0, 1.0, 1.0,
    ],
    err_order: 5.0,
    // Fourth-order dense output of OrdinaryDiffEq.jl's Rodas5 (its `h_ij`).
    dense: Some([
        [
            27.354_592_673_333_357,
            -6.925_207_756_232_857,
            26.400_377_332_588_59,
            0.563_523_050_105_297_9,
            -4.699_151_156_849_391,
            -1.600_867_746_942_272_5,
            -1.530_607_444_674_802_8,
            -1.392_987_294_071_634_4,
        ],
        [
            44.190_242_395_017_22,
            1.367_794_766_338_192_9e-13,
            202.932_618_521_716_22,
            -35.566_933_978_915_4,
            -181.910_951_521_606_45,
            3.411_635_140_366_503_3,
            2.579_354_025_730_806_7,
            2.243_512_258_273_406_6,
        ],
        [
            -44.098_815_002_174_7,
            -5.755_396_159_656_812e-13,
            -181.261_750_345_866_77,
            56.993_021_948_116_76,
            183.211_827_414_273_98,
            -7.480_257_918_273_637,
            -5.792_426_076_169_686,
            -5.325_038_597_941_43,
        ],
    ]),
};

/// `y += a x`.
#[inline]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

/// `out = base + sum_j coef_j terms_j` (`base` is `out` itself when `None`), each entry
/// summed in the order of the terms, as consecutive [`axpy`]s would, but in blocks of entries
/// whose sums stay in registers: `out` is written once instead of once per term.
fn combine(out: &mut [f64], base: Option<&[f64]>, coef: &[f64], terms: &[&mut [f64]]) {
    const B: usize = 8;
    let n = out.len();
    let full = n - n % B;
    for i in (0..full).step_by(B) {
        let mut acc: [f64; B] = match base {
            Some(b) => b[i..i + B].try_into().unwrap(),
            None => out[i..i + B].try_into().unwrap(),
        };
        for (k, &c) in terms.iter().zip(coef) {
            let k: &[f64; B] = k[i..i + B].try_into().unwrap();
            for l in 0..B {
                acc[l] += c * k[l];
            }
        }
        out[i..i + B].copy_from_slice(&acc);
    }
    for i in full..n {
        let mut acc = base.map_or(out[i], |b| b[i]);
        for (k, &c) in terms.iter().zip(coef) {
            acc += c * k[i];
        }
        out[i] = acc;
    }
}

/// A RODAS stepper with `S` stages and its workspace.
pub(crate) struct Rosenbrock<'w, const S: usize> {
    tab: &'static Tableau<S>,
    n: usize,
    vals: &'w mut [f64],
    /// `W`, banded or dense as the Jacobian's pattern allows.
    lu: linalg::Factorization<'w>,
    k: [&'w mut [f64]; S],
    f0: &'w mut [f64],
    f1: &'w mut [f64],
    ft: &'w mut [f64],
    y: &'w mut [f64],
    x1: &'w mut [f64],
    out: &'w mut [f64],
    /// `D_1, D_2, D_3` of the continuous extension (empty without one).
    d: &'w mut [f64],
    /// The step size `W` was factored for (NaN: none).
    lu_h: f64,
    /// Whether `vals` (and `ft`) belong to the current accepted point.
    jac_current: bool,
    /// Whether `ft` belongs to the current accepted point.
    ft_current: bool,
    linear: bool,
    autonomous: bool,
}

impl<'w, const S: usize> Rosenbrock<'w, S> {
    pub const fn workspace_len(tab: &Tableau<S>, n: usize, nnz: usize) -> usize {
        let dense = if tab.dense.is_some() { 3 * n } else { 0 };
        nnz + linalg::Factorization::workspace_len(n) + (S + 6) * n + dense
    }

    pub const fn index_workspace_len(n: usize) -> usize {
        linalg::Factorization::index_workspace_len(n)
    }

    pub fn new<Y: System + ?Sized>(
        tab: &'static Tableau<S>,
        sys: &Y,
        n: usize,
        work: &mut Carve<'w, f64>,
        iwork: &mut Carve<'w, usize>,
    ) -> Self {
        Rosenbrock {
            tab,
            n,
            vals: work.take(sys.jacobian_nnz()),
            lu: linalg::Factorization::new(
                n,
                sys.jacobian_rows(),
                sys.jacobian_cols(),
                linalg::Choice::Auto,
                work.take(linalg::Factorization::workspace_len(n)),
                iwork.take(linalg::Factorization::index_workspace_len(n)),
            ),
            k: core::array::from_fn(|_| work.take(n)),
            f0: work.take(n),
            f1: work.take(n),
            ft: work.take(n),
            y: work.take(n),
            x1: work.take(n),
            out: work.take(n),
            d: work.take(if tab.dense.is_some() { 3 * n } else { 0 }),
            lu_h: f64::NAN,
            jac_current: false,
            ft_current: false,
            linear: sys.is_linear(),
            autonomous: sys.is_autonomous(),
        }
    }

    /// `df/dt` at `(t, x)` (non-autonomous systems only): the system's own
    /// ([`System::time_derivative`]) when it provides one, else a forward difference whose
    /// increment is RODAS's `sqrt(eps max(1e-5, |t|))`, shortened so that it stays before the
    /// next breakpoint ([`Ctx::t_ceil`]): a difference across a jump of a time function
    /// would be of the order of the jump over the increment, not a derivative.
    fn refresh_time_derivative<Y: System + ?Sized>(
        &mut self,
        cx: &mut Ctx<'_, Y>,
        t: f64,
        x: &[f64],
    ) {
        self.ft_current = true;
        if cx.time_derivative(t, x, self.ft) {
            return;
        }
        let mut dt = libm::sqrt(f64::EPSILON * t.abs().max(1e-5));
        if t + dt > cx.t_ceil {
            dt = cx.t_ceil - t;
        }
        if dt.is_nan() || dt <= 0.0 {
            // The step starts on the breakpoint's left limit: it has no length to speak of.
            self.ft.fill(0.0);
            return;
        }
        cx.f(t + dt, x, self.ft);
        for (ft, f0) in self.ft.iter_mut().zip(self.f0.iter()) {
            *ft = (*ft - f0) / dt;
        }
    }
}

impl<Y: System + ?Sized, const S: usize> Adaptive<Y> for Rosenbrock<'_, S> {
    fn err_order(&self) -> f64 {
        self.tab.err_order
    }

    fn start(&mut self, cx: &mut Ctx<'_, Y>, t: f64, x: &[f64]) -> Result<(), Error> {
        cx.f(t, x, self.f0);
        self.jac_current = false;
        self.ft_current = false;
        Ok(())
    }

    fn f0(&self) -> &[f64] {
        self.f0
    }

    fn attempt(&mut self, cx: &mut Ctx<'_, Y>, t: f64, h: f64, x: &[f64]) -> Result<f64, Error> {
        // A non-finite derivative at an accepted point cannot be cured by a smaller step.
        if !linalg::all_finite(self.f0) {
            return Err(Error::NonFinite { t });
        }
        if !self.jac_current {
            cx.jacobian_values(t, x, self.vals);
            self.jac_current = true;
            self.lu_h = f64::NAN;
        }
        if !self.autonomous && !self.ft_current {
            self.refresh_time_derivative(cx, t, x);
        }
        if h != self.lu_h {
            cx.stats.lu_decomps += 1;
            let (rows, cols) = (cx.sys.jacobian_rows(), cx.sys.jacobian_cols());
            if !self
                .lu
                .factor(1.0 / (self.tab.gamma * h), 1.0, rows, cols, self.vals)
            {
                self.lu_h = f64::NAN;
                return Err(Error::SingularMatrix { t });
            }
            self.lu_h = h;
        }
        let tab = self.tab;
        // The stage sums run as one `axpy` per earlier stage, over contiguous vectors; each
        // entry still accumulates its terms in stage order.
        for s in 0..S {
            let (done, rest) = self.k.split_at_mut(s);
            let ks = &mut *rest[0];
            if s == 0 {
                ks.copy_from_slice(self.f0);
            } else {
                combine(self.y, Some(x), &tab.a[s][..s], done);
                cx.f(t + tab.alpha[s] * h, self.y, ks);
            }
            // `c_ij / h` once per stage rather than once per state.
            let mut c = [0.0; S];
            for (c, &cij) in c.iter_mut().zip(&tab.c[s][..s]) {
                *c = cij / h;
            }
            combine(ks, None, &c[..s], done);
            if !self.autonomous {
                axpy(tab.gamma_t[s] * h, self.ft, ks);
            }
            self.lu.solve(ks);
        }
        combine(self.x1, Some(x), &tab.m, &self.k);
        let err = cx.err_norm(self.k[S - 1], x, self.x1);
        Ok(cx.error_with_f_new(err, t + h, self.x1, self.f1))
    }

    fn x_new(&self) -> &[f64] {
        self.x1
    }

    fn accept(&mut self, _cx: &mut Ctx<'_, Y>, _t: f64, _h: f64, _x: &[f64], _t_new: f64) {
        if let Some(rows) = &self.tab.dense {
            for (row, d) in rows.iter().zip(self.d.chunks_exact_mut(self.n)) {
                d.fill(0.0);
                combine(d, None, row, &self.k);
            }
        }
    }

    fn dense(&mut self, theta: f64, h: f64, x: &[f64]) -> &[f64] {
        if self.tab.dense.is_some() {
            let n = self.n;
            let s = 1.0 - theta;
            let (d1, rest) = self.d.split_at(n);
            let (d2, d3) = rest.split_at(n);
            for i in 0..n {
                self.out[i] =
                    s * x[i] + theta * (self.x1[i] + s * (d1[i] + theta * (d2[i] + theta * d3[i])));
            }
        } else {
            hermite(theta, h, x, self.f0, self.x1, self.f1, self.out);
        }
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

#[cfg(test)]
mod tests {
    use super::{RODAS4, RODAS5, Tableau};

    /// Undoes the transformation of the tableau: with `Gamma^{-1} = diag(1 / gamma) - C`
    /// (`C` strictly lower), the original coefficients are `Gamma` and `alpha_ij = (A
    /// Gamma)_ij`; a Rosenbrock method applied to the autonomised system `t' = 1` needs
    /// `gamma_i = sum_j gamma_ij` and `alpha_i = sum_j alpha_ij`. This checks the tabulated
    /// time coefficients against the rest of the tableau (the issue's rodas5 error after a
    /// step input was not in them: see bgdsl/tests/suite/discontinuities.rs).
    fn check<const S: usize>(tab: &Tableau<S>) {
        let mut gi = [[0.0; S]; S];
        for i in 0..S {
            gi[i][i] = 1.0 / tab.gamma;
            for j in 0..i {
                gi[i][j] = -tab.c[i][j];
            }
        }
        // Invert the lower-triangular Gamma^{-1} by forward substitution.
        let mut g = [[0.0; S]; S];
        for i in 0..S {
            g[i][i] = 1.0 / gi[i][i];
            for j in (0..i).rev() {
                let acc: f64 = (j..i).map(|k| gi[i][k] * g[k][j]).sum();
                g[i][j] = -acc / gi[i][i];
            }
        }
        for i in 0..S {
            let gamma_i: f64 = g[i].iter().sum();
            let alpha_i: f64 = (0..S)
                .map(|j| (0..S).map(|k| tab.a[i][k] * g[k][j]).sum::<f64>())
                .sum();
            assert!(
                (gamma_i - tab.gamma_t[i]).abs() < 1e-12,
                "gamma_{i}: {gamma_i} vs {}",
                tab.gamma_t[i]
            );
            assert!(
                (alpha_i - tab.alpha[i]).abs() < 1e-12,
                "alpha_{i}: {alpha_i} vs {}",
                tab.alpha[i]
            );
        }
    }

    #[test]
    fn time_coefficients_match_the_transformed_tableau() {
        check(&RODAS4);
        check(&RODAS5);
    }
}
