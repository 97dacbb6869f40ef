//! Explicit Runge-Kutta methods: `dopri5` (Dormand-Prince 5(4), adaptive, with its
//! 4th-order continuous extension); classical `rk4`'s step is in `crate::fixed`, in any
//! precision.
//!
//! Both are cheap per step and fine for non-stiff scenes; on the damped pad (stiffness ratio
//! 2.3e4) their stability limit forces steps of about 3e-3 s, which is what `rodas4` is for.

use super::Error;
use super::driver::{Adaptive, Carve, Ctx};
use crate::System;

// Dormand-Prince 5(4) coefficients (Hairer, Norsett, Wanner, "Solving ODEs I", table II.5.2)
// and the dense output coefficients of Hairer's DOPRI5 code (CONTD5).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Dormand-Prince 5(4): seven stages, the last one evaluated at the new point and reused as
/// the first of the next step (FSAL), so an accepted step costs six evaluations.
pub(crate) struct Dopri5<'w> {
    k: [&'w mut [f64]; 7],
    y1: &'w mut [f64],
    tmp: &'w mut [f64],
    /// Dense output coefficients `r2..r5` of CONTD5 (`r1` is the old state itself).
    r: [&'w mut [f64]; 4],
    out: &'w mut [f64],
}

impl<'w> Dopri5<'w> {
    pub const fn workspace_len(n: usize) -> usize {
        14 * n
    }

    pub fn new(n: usize, work: &mut Carve<'w, f64>) -> Self {
        Dopri5 {
            k: core::array::from_fn(|_| work.take(n)),
            y1: work.take(n),
            tmp: work.take(n),
            r: core::array::from_fn(|_| work.take(n)),
            out: work.take(n),
        }
    }

    /// `tmp = x + h sum_j a_j k_j`.
    fn stage_point(&mut self, x: &[f64], h: f64, a: &[f64]) {
        for i in 0..x.len() {
            let mut s = 0.0;
            for (j, aj) in a.iter().enumerate() {
                s += aj * self.k[j][i];
            }
            self.tmp[i] = x[i] + h * s;
        }
    }
}

impl<S: System + ?Sized> Adaptive<S> for Dopri5<'_> {
    fn err_order(&self) -> f64 {
        5.0
    }

    fn start(&mut self, cx: &mut Ctx<'_, S>, t: f64, x: &[f64]) -> Result<(), Error> {
        cx.f(t, x, self.k[0]);
        Ok(())
    }

    fn f0(&self) -> &[f64] {
        self.k[0]
    }

    fn attempt(&mut self, cx: &mut Ctx<'_, S>, t: f64, h: f64, x: &[f64]) -> Result<f64, Error> {
        // A non-finite derivative at an accepted point cannot be cured by a smaller step.
        if !super::linalg::all_finite(self.k[0]) {
            return Err(Error::NonFinite { t });
        }
        let rows: [(&[f64], f64); 5] = [
            (&[A21], C2),
            (&[A31, A32], C3),
            (&[A41, A42, A43], C4),
            (&[A51, A52, A53, A54], C5),
            (&[A61, A62, A63, A64, A65], 1.0),
        ];
        for (s, (a, c)) in rows.iter().enumerate() {
            self.stage_point(x, h, a);
            let (_, after) = self.k.split_at_mut(s + 1);
            cx.f(t + c * h, self.tmp, after[0]);
        }
        self.stage_point(x, h, &[A71, 0.0, A73, A74, A75, A76]);
        self.y1.copy_from_slice(self.tmp);
        cx.f(t + h, self.y1, self.k[6]);
        let k = &self.k;
        for i in 0..x.len() {
            self.tmp[i] = h
                * (E1 * k[0][i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k[6][i]);
        }
        Ok(cx.err_norm(self.tmp, x, self.y1))
    }

    fn x_new(&self) -> &[f64] {
        self.y1
    }

    fn accept(&mut self, _cx: &mut Ctx<'_, S>, _t: f64, h: f64, x: &[f64], _t_new: f64) {
        let k = &self.k;
        let [r2, r3, r4, r5] = &mut self.r;
        for i in 0..x.len() {
            r2[i] = self.y1[i] - x[i];
            r3[i] = h * k[0][i] - r2[i];
            r4[i] = r2[i] - h * k[6][i] - r3[i];
            r5[i] = h
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
    }

    fn dense(&mut self, theta: f64, _h: f64, x: &[f64]) -> &[f64] {
        let s = theta;
        let s1 = 1.0 - theta;
        let [r2, r3, r4, r5] = &self.r;
        for i in 0..x.len() {
            self.out[i] = x[i] + s * (r2[i] + s1 * (r3[i] + s * (r4[i] + s1 * r5[i])));
        }
        self.out
    }

    fn commit(&mut self) {
        // First same as last: the derivative at the new point starts the next step.
        self.k.swap(0, 6);
    }
}
