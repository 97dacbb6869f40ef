//! The exact response of the paper's linear fingertip scenes by modal decomposition
//! (CONVENTIONS §6), built from the FEM library directly, so it shares nothing with the bond
//! graph, the compiler, the generated code or the integrators.
//!
//! In every scene the masses are `M = m I` and the dashpots `R = r I`, so with the
//! eigendecomposition `Kf = Phi diag(lambda) Phi^T` (orthonormal `Phi`) the equations
//! `M u'' + R u' + Kf u = F` from rest split into 28 scalar oscillators
//!
//! ```text
//! m z_i'' + r z_i' + lambda_i z_i = g_i,   g = Phi^T F,   z_i(0) = z_i'(0) = 0,
//! ```
//!
//! whose solution is `z_i(t) = (g_i / lambda_i) s(t; m, r, lambda_i)` with the unit step
//! response `s` of [`step_response`] (0 at rest, 1 at the static deflection), and
//! `u(t) = Phi z(t)`.
//!
//! The damped fingertip modes are all overdamped (`r^2 > 4 m lambda`: the roots of
//! `m s^2 + r s + lambda` are real, from -999.957 to -0.0432629 1/s), which the obvious formulas
//! handle badly: the slow root `-alpha + beta` is a difference of two numbers near 500, and
//! `1 - y(t)` loses all relative precision at small `t`. [`step_response`] uses the
//! cancellation-free forms described there.

use bgdsl_codegen::fem::{
    Axis, Body, Fix, FreeSystem, Material, Mesh, Plane, Split, Supports, dof,
};
use nalgebra::{DMatrix, SymmetricEigen};

/// The paper's lumped mass per node and direction (kg).
pub const MASS: f64 = 0.01;

/// The scenes of `models/fingertip.bg` this module knows, as there.
pub const SCENES: [&str; 5] = ["case1", "case3_undamped", "case3_damped", "case4", "case5"];

/// `phi2(x) = (e^x - 1 - x) / x^2`, with `phi2(0) = 1/2`, accurate to rounding for every
/// `x <= 0` (and moderate positive `x`): a Taylor series near 0, where the closed form cancels,
/// and `expm1` elsewhere.
pub fn phi2(x: f64) -> f64 {
    if x.abs() < 0.5 {
        // sum_{k >= 0} x^k / (k + 2)!, 16 terms: the remainder is below 1e-19 for |x| < 0.5.
        horner_phi2(x)
    } else {
        (x.exp_m1() - x) / (x * x)
    }
}

/// Horner's rule for `sum_{k=0}^{15} x^k / (k + 2)!`.
fn horner_phi2(x: f64) -> f64 {
    let mut coef = [0.0; 16];
    let mut fact = 2.0; // 2!
    for (k, c) in coef.iter_mut().enumerate() {
        *c = 1.0 / fact;
        fact *= (k + 3) as f64;
    }
    coef.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

/// The unit step response of `m z'' + r z' + k z = k` from rest: `s(0) = s'(0) = 0`,
/// `s -> 1` when damped. With `alpha = r / (2 m)`, `w0^2 = k / m`:
///
/// * undamped (`r = 0`): `s = 1 - cos(w0 t) = 2 sin^2(w0 t / 2)`, without the cancellation of
///   `1 - cos`;
/// * clearly overdamped (`beta = sqrt(alpha^2 - w0^2) > 0.1 alpha`): with the real roots
///   `s2 = -(alpha + beta)` and `s1 = w0^2 / s2` (the slow root from the product of the roots,
///   not as the difference `-alpha + beta`),
///   `s = w0^2 t^2 [s2 phi2(s2 t) - s1 phi2(s1 t)] / (s2 - s1)` with [`phi2`] while
///   `|s1| t <= 1`: the terms of order `t^0` and `t^1` of `1 - y` cancel analytically, so the
///   formula is accurate to rounding relative to `s` itself, and the divided difference loses
///   at most a digit because the roots are well apart. Later its two terms approach `-1/t`
///   each and cancel, so there `s = [s1 expm1(s2 t) - s2 expm1(s1 t)] / (s2 - s1)`, dominated
///   by its second term once `|s1| t > 1` (then `s > 1/2`);
/// * underdamped, critical or nearly critical: `s = 1 - e^{-alpha t} (C + alpha S)` with
///   `C = cos(b t)`, `S = sin(b t) / b` (underdamped, `b^2 = w0^2 - alpha^2`), `C = cosh(b t)`,
///   `S = sinh(b t) / b` (overdamped) or `C = 1`, `S = t` (critical); near `t = 0`
///   (`max(2 alpha, w0) t < 1/2`) the Taylor series of `s` from the differential equation
///   instead, so that small times keep their relative precision. Elsewhere the error is a
///   few units of rounding relative to 1 (the static value).
///
/// # Panics
///
/// Unless `m > 0`, `r >= 0`, `k > 0` and `t >= 0` (a programmer error).
pub fn step_response(m: f64, r: f64, k: f64, t: f64) -> f64 {
    assert!(
        m > 0.0 && r >= 0.0 && k > 0.0 && t >= 0.0,
        "step_response needs m > 0, r >= 0, k > 0, t >= 0"
    );
    let alpha = r / (2.0 * m);
    let w2 = k / m;
    let w0 = w2.sqrt();
    if r == 0.0 {
        let s = (0.5 * w0 * t).sin();
        return 2.0 * s * s;
    }
    let d = alpha * alpha - w2;
    if d > 0.0 && d.sqrt() > 0.1 * alpha {
        let beta = d.sqrt();
        let s2 = -(alpha + beta);
        let s1 = w2 / s2;
        if -s1 * t <= 1.0 {
            return w2 * t * t * (s2 * phi2(s2 * t) - s1 * phi2(s1 * t)) / (s2 - s1);
        }
        return (s1 * (s2 * t).exp_m1() - s2 * (s1 * t).exp_m1()) / (s2 - s1);
    }
    if (2.0 * alpha).max(w0) * t < 0.5 {
        // s = sum a_j t^j with a_0 = a_1 = 0, a_2 = w0^2 / 2 and
        // (j + 2)(j + 1) a_{j+2} = -2 alpha (j + 1) a_{j+1} - w0^2 a_j.
        let (mut a0, mut a1) = (0.0, 0.5 * w2 * t * t); // a_j t^j, a_{j+1} t^{j+1} from j = 1
        let mut sum = a1;
        for j in 1..60 {
            let jf = j as f64;
            let next =
                -(2.0 * alpha * (jf + 1.0) * a1 * t + w2 * a0 * t * t) / ((jf + 2.0) * (jf + 1.0));
            sum += next;
            a0 = a1;
            a1 = next;
            if next.abs() <= 1e-18 * sum.abs() && a0.abs() <= 1e-17 * sum.abs() {
                break;
            }
        }
        return sum;
    }
    if alpha * t > 700.0 {
        // e^{-alpha t} (C + alpha S) < e^{-0.9 alpha t} (1 + alpha t) < 1e-270: negligible,
        // and cosh(b t) could overflow.
        return 1.0;
    }
    let (c, s) = if d < 0.0 {
        let b = (-d).sqrt();
        ((b * t).cos(), (b * t).sin() / b)
    } else if d > 0.0 {
        let b = d.sqrt();
        let bt = b * t;
        let sinhc = if bt.abs() < 1e-4 {
            t * (1.0 + bt * bt / 6.0)
        } else {
            bt.sinh() / b
        };
        (bt.cosh(), sinhc)
    } else {
        (1.0, t)
    };
    -(-alpha * t).exp_m1() - (-alpha * t).exp() * ((c - 1.0) + alpha * s)
}

/// One of the paper's scenes, decomposed: the pad's free-DOF stiffness from the FEM library,
/// its modes, the load, and the scene's damping.
#[derive(Clone, Debug)]
pub struct Fingertip {
    free: FreeSystem,
    r: f64,
    load: Vec<f64>,
    lambda: Vec<f64>,
    phi: DMatrix<f64>,
    /// `g_i / lambda_i`: the static amplitude of each mode.
    amplitude: Vec<f64>,
    r4: [usize; 2],
}

impl Fingertip {
    /// The pad of CONVENTIONS §1 with nodal forces `loads` (`(node, [fx, fy])`, nodes as in
    /// [`Mesh::grid`]) and dashpots `r` (N s/m) on every free DOF.
    pub fn new(loads: &[(usize, [f64; 2])], r: f64) -> Fingertip {
        let mesh = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal)
            .expect("the paper's mesh is valid");
        let material = Material::new(1000.0, 0.5, 0.005, Plane::Stress, None)
            .expect("the paper's material is valid");
        let body = Body::new(mesh, material);
        let mut supports = Supports::new(body.mesh());
        supports
            .fix(&body.mesh().bottom(), Fix::Both)
            .expect("the bottom row exists");
        let free = FreeSystem::new(&body, &supports).expect("the supported pad is nonsingular");
        let load = free.load_vector(loads).expect("loads on free nodes");
        let r4 = body.mesh().top_index(3).expect("r4 exists");
        let r4 = [
            free.free_index(dof(r4, Axis::X)).expect("r4 is free"),
            free.free_index(dof(r4, Axis::Y)).expect("r4 is free"),
        ];
        // nalgebra leaves the eigenpairs unordered; sort them by eigenvalue.
        let eig = SymmetricEigen::new(free.stiffness().clone());
        let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let lambda: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i]).collect();
        let phi = eig.eigenvectors.select_columns(&order);
        let g = phi.transpose() * nalgebra::DVector::from_column_slice(&load);
        let amplitude = g.iter().zip(&lambda).map(|(g, l)| g / l).collect();
        Fingertip {
            free,
            r,
            load,
            lambda,
            phi,
            amplitude,
            r4,
        }
    }

    /// The scene `name` of `models/fingertip.bg` (see [`SCENES`]), `None` for another name.
    pub fn scene(name: &str) -> Option<Fingertip> {
        let mesh = Mesh::grid((0.0, 0.03), (0.0, 0.01), (6, 2), Split::Diagonal).ok()?;
        let top = |k| mesh.top_index(k).expect("top node exists");
        let (r3, r4, r5) = (top(2), top(3), top(4));
        let deg = std::f64::consts::PI / 180.0;
        let (loads, r) = match name {
            "case1" => (vec![(r4, [0.0, -0.01])], 10.0),
            "case3_undamped" => (vec![(r4, [0.0, -0.001])], 0.0),
            "case3_damped" => (vec![(r4, [0.0, -0.001])], 10.0),
            "case4" => (
                vec![(r4, [-0.01 * (30.0 * deg).sin(), -0.01 * (30.0 * deg).cos()])],
                10.0,
            ),
            "case5" => (
                vec![
                    (r3, [0.0, -0.001]),
                    (r4, [0.0, -0.001]),
                    (r5, [0.0, -0.001]),
                ],
                10.0,
            ),
            _ => return None,
        };
        Some(Fingertip::new(&loads, r))
    }

    /// The free-DOF stiffness Kf (28 x 28).
    pub fn stiffness(&self) -> &DMatrix<f64> {
        self.free.stiffness()
    }

    /// The free-DOF load vector F.
    pub fn load(&self) -> &[f64] {
        &self.load
    }

    /// The dashpot constant r of the scene.
    pub fn damping(&self) -> f64 {
        self.r
    }

    /// The eigenvalues of Kf, increasing (N/m).
    pub fn eigenvalues(&self) -> &[f64] {
        &self.lambda
    }

    /// The free indices of r4's x and y displacements.
    pub fn r4_dofs(&self) -> [usize; 2] {
        self.r4
    }

    /// The static deflection `Kf^-1 F` by the FEM library's own factorization (not the modes).
    pub fn static_displacement(&self) -> Vec<f64> {
        self.free.solve(&self.load).expect("F has the free length")
    }

    /// The modal step response of every mode at `t`.
    fn modal(&self, t: f64) -> Vec<f64> {
        self.lambda
            .iter()
            .zip(&self.amplitude)
            .map(|(&l, &a)| a * step_response(MASS, self.r, l, t))
            .collect()
    }

    /// The free displacements `u(t) = Phi z(t)`.
    pub fn displacement(&self, t: f64) -> Vec<f64> {
        let z = nalgebra::DVector::from_vec(self.modal(t));
        (&self.phi * z).iter().copied().collect()
    }

    /// r4's displacement `[ux, uy]` at `t`.
    pub fn r4(&self, t: f64) -> [f64; 2] {
        let z = self.modal(t);
        self.r4
            .map(|row| (0..z.len()).map(|i| self.phi[(row, i)] * z[i]).sum::<f64>())
    }

    /// The work term `F^T u` of a free displacement vector.
    pub fn load_work(&self, u: &[f64]) -> f64 {
        self.load.iter().zip(u).map(|(f, u)| f * u).sum()
    }
}

/// r4's exact displacement `[ux, uy]` in scene `name` at the times `t`.
///
/// # Panics
///
/// For a scene this module does not know (see [`SCENES`]).
pub fn reference(scene: &str, t: &[f64]) -> Vec<[f64; 2]> {
    let pad = Fingertip::scene(scene).unwrap_or_else(|| panic!("unknown scene {scene}"));
    t.iter().map(|&t| pad.r4(t)).collect()
}
