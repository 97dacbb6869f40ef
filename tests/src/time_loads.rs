//! The time-function models `models/rc_loads.bg` and `models/two_mass_loads.bg`, by hand: their
//! loads, breakpoints, state equations, explicit time derivatives `∂f/∂t` and exact responses
//! from rest, derived from the comment block of each file and sharing nothing with the
//! compiler but the parameter values. For breakpoint tests, `∂f/∂t` tests and the integrator
//! acceptance tests (every method against the exact response).

use nalgebra::{DMatrix, DVector};

/// The RC model's file, relative to the tests crate.
pub const RC_PATH: &str = "../models/rc_loads.bg";
/// The two-mass model's file, relative to the tests crate.
pub const TWO_MASS_PATH: &str = "../models/two_mass_loads.bg";

/// `H(t - t0)` with `H(0) = 1`, as the language defines `step`.
fn h(t: f64, t0: f64) -> f64 {
    if t >= t0 { 1.0 } else { 0.0 }
}

/// `E(t, t0) = 1 - exp(-(t - t0))` from `t0` on, 0 before: the unit step response of
/// `dq/dt = H(t - t0) - q` from rest.
fn e(t: f64, t0: f64) -> f64 {
    if t >= t0 { -(-(t - t0)).exp_m1() } else { 0.0 }
}

/// One scene of `models/rc_loads.bg` (`R = C = 1`, `dq/dt = V(t) - q`, `q(0) = 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcScene {
    pub name: &'static str,
    pub load: RcLoad,
    /// The scene's declared horizon and output step.
    pub horizon: f64,
    pub sample: f64,
}

/// The source voltage of an RC scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RcLoad {
    /// `step(a, t0)`.
    Step { a: f64, t0: f64 },
    /// `pulse(a, t0, t1)`.
    Pulse { a: f64, t0: f64, t1: f64 },
    /// `ramp(k, t0)`.
    Ramp { k: f64, t0: f64 },
    /// `a sin(w t)`.
    Sine { a: f64, w: f64 },
}

/// The scenes of `models/rc_loads.bg`, in declaration order.
pub const RC_SCENES: [RcScene; 6] = [
    RcScene {
        name: "step",
        load: RcLoad::Step { a: 1.0, t0: 0.5 },
        horizon: 3.0,
        sample: 0.01,
    },
    RcScene {
        name: "step_off_grid",
        load: RcLoad::Step { a: 1.0, t0: 0.537 },
        horizon: 3.0,
        sample: 0.01,
    },
    RcScene {
        name: "pulse",
        load: RcLoad::Pulse {
            a: 1.0,
            t0: 0.5,
            t1: 0.8,
        },
        horizon: 3.0,
        sample: 0.01,
    },
    RcScene {
        name: "ramp",
        load: RcLoad::Ramp { k: 1.0, t0: 0.5 },
        horizon: 3.0,
        sample: 0.01,
    },
    RcScene {
        name: "late_pulse",
        load: RcLoad::Pulse {
            a: 1.0,
            t0: 50.0,
            t1: 51.0,
        },
        horizon: 100.0,
        sample: 1.0,
    },
    RcScene {
        name: "sine",
        load: RcLoad::Sine { a: 0.5, w: 4.0 },
        horizon: 3.0,
        sample: 0.01,
    },
];

/// The RC scene named `name`.
pub fn rc_scene(name: &str) -> RcScene {
    RC_SCENES
        .iter()
        .copied()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("rc_loads has no scene {name}"))
}

impl RcScene {
    /// The source voltage `V(t)`.
    pub fn voltage(&self, t: f64) -> f64 {
        match self.load {
            RcLoad::Step { a, t0 } => a * h(t, t0),
            RcLoad::Pulse { a, t0, t1 } => a * (h(t, t0) - h(t, t1)),
            RcLoad::Ramp { k, t0 } => k * (t - t0).max(0.0),
            RcLoad::Sine { a, w } => a * (w * t).sin(),
        }
    }

    /// The times at which `V` jumps or has a kink.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self.load {
            RcLoad::Step { t0, .. } | RcLoad::Ramp { t0, .. } => vec![t0],
            RcLoad::Pulse { t0, t1, .. } => vec![t0, t1],
            RcLoad::Sine { .. } => vec![],
        }
    }

    /// `dq/dt = V(t) - q`.
    pub fn rhs(&self, t: f64, q: f64) -> f64 {
        self.voltage(t) - q
    }

    /// `∂f/∂t = V'(t)`, right-hand at a breakpoint.
    pub fn dfdt(&self, t: f64) -> f64 {
        match self.load {
            RcLoad::Step { .. } | RcLoad::Pulse { .. } => 0.0,
            RcLoad::Ramp { k, t0 } => k * h(t, t0),
            RcLoad::Sine { a, w } => a * w * (w * t).cos(),
        }
    }

    /// The exact charge `q(t)` from `q(0) = 0`.
    pub fn exact(&self, t: f64) -> f64 {
        match self.load {
            RcLoad::Step { a, t0 } => a * e(t, t0),
            RcLoad::Pulse { a, t0, t1 } => a * (e(t, t0) - e(t, t1)),
            // (t - t0) - E written as exp(-s) - 1 + s, with expm1 for small s.
            RcLoad::Ramp { k, t0 } => {
                let s = (t - t0).max(0.0);
                k * ((-s).exp_m1() + s)
            }
            RcLoad::Sine { a, w } => {
                a * ((w * t).sin() - w * (w * t).cos() + w * (-t).exp()) / (1.0 + w * w)
            }
        }
    }
}

/// The parameters of `models/two_mass_loads.bg`.
pub const TWO_MASS: TwoMass = TwoMass {
    m1: 1.0,
    m2: 0.5,
    k1: 40.0,
    k2: 20.0,
    c1: 0.8,
    c2: 0.4,
};

/// The two-mass model's parameters (states `[mass1.p, spring1.q, mass2.p, spring2.q]`).
#[derive(Clone, Copy, Debug)]
pub struct TwoMass {
    pub m1: f64,
    pub m2: f64,
    pub k1: f64,
    pub k2: f64,
    pub c1: f64,
    pub c2: f64,
}

/// The scenes of `models/two_mass_loads.bg`, in declaration order, with whether each has the
/// step-and-pulse force `F1` and the sine force `F2`.
pub const TWO_MASS_SCENES: [(&str, bool, bool); 3] = [
    ("mixed", true, true),
    ("piecewise", true, false),
    ("smooth", false, true),
];

/// The jumps of `F1 = step(1.0, 0.5) + pulse(2.0, 1.0, 1.3)`: `(time, size)`.
pub const F1_JUMPS: [(f64, f64); 3] = [(0.5, 1.0), (1.0, 2.0), (1.3, -2.0)];
/// `F2 = F2_AMPLITUDE sin(F2_OMEGA t)`.
pub const F2_AMPLITUDE: f64 = 0.5;
pub const F2_OMEGA: f64 = 5.0;
/// The horizon and output step the scenes declare.
pub const TWO_MASS_HORIZON: f64 = 5.0;
pub const TWO_MASS_SAMPLE: f64 = 0.01;

fn two_mass_flags(scene: &str) -> (bool, bool) {
    TWO_MASS_SCENES
        .iter()
        .find(|s| s.0 == scene)
        .map(|s| (s.1, s.2))
        .unwrap_or_else(|| panic!("two_mass_loads has no scene {scene}"))
}

impl TwoMass {
    /// `(F1(t), F2(t))` of `scene`.
    pub fn forces(&self, scene: &str, t: f64) -> (f64, f64) {
        let (has1, has2) = two_mass_flags(scene);
        let f1: f64 = F1_JUMPS.iter().map(|&(tj, df)| df * h(t, tj)).sum();
        let f2 = F2_AMPLITUDE * (F2_OMEGA * t).sin();
        (if has1 { f1 } else { 0.0 }, if has2 { f2 } else { 0.0 })
    }

    /// The breakpoints of `scene`: the jumps of `F1` where it is applied.
    pub fn breakpoints(&self, scene: &str) -> Vec<f64> {
        let (has1, _) = two_mass_flags(scene);
        if has1 {
            F1_JUMPS.iter().map(|j| j.0).collect()
        } else {
            Vec::new()
        }
    }

    /// The state equations of the file's comment block.
    pub fn rhs(&self, scene: &str, t: f64, x: &[f64]) -> Vec<f64> {
        let (p1, q1, p2, q2) = (x[0], x[1], x[2], x[3]);
        let (v1, v2) = (p1 / self.m1, p2 / self.m2);
        let fc = self.k2 * q2 + self.c2 * (v1 - v2);
        let (f1, f2) = self.forces(scene, t);
        vec![f1 - self.k1 * q1 - self.c1 * v1 - fc, v1, f2 + fc, v1 - v2]
    }

    /// `∂f/∂t = (F1'(t), 0, F2'(t), 0)`: `F1` is piecewise constant.
    pub fn dfdt(&self, scene: &str, t: f64) -> Vec<f64> {
        let (_, has2) = two_mass_flags(scene);
        let d2 = if has2 {
            F2_AMPLITUDE * F2_OMEGA * (F2_OMEGA * t).cos()
        } else {
            0.0
        };
        vec![0.0, 0.0, d2, 0.0]
    }

    /// `A` of `dx = A x + b1 F1 + b2 F2`.
    pub fn a(&self) -> DMatrix<f64> {
        let (m1, m2, k1, k2, c1, c2) = (self.m1, self.m2, self.k1, self.k2, self.c1, self.c2);
        DMatrix::from_row_slice(
            4,
            4,
            &[
                -(c1 + c2) / m1,
                -k1,
                c2 / m2,
                -k2,
                1.0 / m1,
                0.0,
                0.0,
                0.0,
                c2 / m1,
                0.0,
                -c2 / m2,
                k2,
                1.0 / m1,
                0.0,
                -1.0 / m2,
                0.0,
            ],
        )
    }

    /// The exact state at `t` from rest, by superposition: each jump `dF` of `F1` at `tj`
    /// adds `(e^{A (t - tj)} - I) A^-1 b1 dF` from `tj` on; the sine adds its periodic
    /// response `P sin(w t) + Q cos(w t)`, with `(A^2 + w^2 I) Q = -w a b2` and `P = A Q / w`,
    /// and the free response `-e^{A t} Q` that starts it from rest.
    pub fn exact(&self, scene: &str, t: f64) -> Vec<f64> {
        let (has1, has2) = two_mass_flags(scene);
        let a = self.a();
        let id = DMatrix::<f64>::identity(4, 4);
        let mut x = DVector::<f64>::zeros(4);
        if has1 {
            let b1 = DVector::from_column_slice(&[1.0, 0.0, 0.0, 0.0]);
            let a_inv_b1 = a.clone().lu().solve(&b1).expect("A is regular");
            for &(tj, df) in &F1_JUMPS {
                if t >= tj {
                    let phi = (&a * (t - tj)).exp();
                    x += (phi - &id) * &a_inv_b1 * df;
                }
            }
        }
        if has2 {
            let w = F2_OMEGA;
            let b2 = DVector::from_column_slice(&[0.0, 0.0, 1.0, 0.0]);
            let m = &a * &a + &id * (w * w);
            let q = m
                .lu()
                .solve(&(b2 * (-w * F2_AMPLITUDE)))
                .expect("no resonance");
            let p = &a * &q / w;
            let free = (&a * t).exp() * &q;
            x += p * (w * t).sin() + &q * (w * t).cos() - free;
        }
        x.as_slice().to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact responses solve their equations: central differences of `exact` equal the
    /// right-hand side away from the breakpoints, and they start from rest.
    #[test]
    fn exact_responses_solve_the_hand_derived_equations() {
        let h = 1e-5;
        for s in RC_SCENES {
            assert_eq!(s.exact(0.0), 0.0, "{}", s.name);
            for k in 1..300 {
                let t = k as f64 * s.horizon / 300.0 + 0.0013;
                if s.breakpoints().iter().any(|b| (t - b).abs() < 2.0 * h) {
                    continue;
                }
                let fd = (s.exact(t + h) - s.exact(t - h)) / (2.0 * h);
                let rhs = s.rhs(t, s.exact(t));
                assert!((fd - rhs).abs() < 1e-8, "{} at {t}: {fd} vs {rhs}", s.name);
            }
        }
        for (scene, _, _) in TWO_MASS_SCENES {
            let x0 = TWO_MASS.exact(scene, 0.0);
            assert!(x0.iter().all(|v| v.abs() < 1e-14), "{scene}: {x0:?}");
            for k in 1..200 {
                let t = k as f64 * TWO_MASS_HORIZON / 200.0 + 0.0013;
                let (xp, xm) = (TWO_MASS.exact(scene, t + h), TWO_MASS.exact(scene, t - h));
                let rhs = TWO_MASS.rhs(scene, t, &TWO_MASS.exact(scene, t));
                for i in 0..4 {
                    let fd = (xp[i] - xm[i]) / (2.0 * h);
                    assert!(
                        (fd - rhs[i]).abs() < 1e-7,
                        "{scene} at {t}, x{i}: {fd} vs {rhs:?}"
                    );
                }
            }
        }
    }
}
