//! Static equilibrium of a scene under held inputs: `f(x, u) = 0` by Newton's method on the
//! scene's own sparse Jacobian, with a backtracking line search that never leaves the model's
//! domain ([`System::violated_constraint`]) and load stepping with adaptive increments.
//!
//! For the mechanical scenes of this workspace (`q' = M^-1 p`, `p' = -f_int(q) - D M^-1 p + F`)
//! the equilibrium is `p = 0`, `f_int(q) = F`: the static step of a FEM code. The Jacobian is
//! nonsingular wherever the tangent stiffness is, so the same solve serves linear and
//! hyperelastic materials; for a linear scene it converges in one step to `K^-1 F`.

use bgdsl::System;
use nalgebra::{DMatrix, DVector};

/// Why an equilibrium could not be found.
#[derive(Clone, Debug, PartialEq)]
pub enum StaticError {
    /// The Jacobian was singular (a mechanism: a rigid-body mode without support, or a
    /// tangent stiffness that lost its rank).
    Singular { load: f64 },
    /// Newton did not reach the tolerance in `max_iterations` even with halved increments.
    NoConvergence { load: f64, residual: f64 },
    /// Every line-search step left the model's domain (`constraint` is its name, e.g. an
    /// element that would invert).
    Inadmissible { load: f64, constraint: String },
    /// The residual or the Jacobian is not finite at an admissible state.
    NonFinite { load: f64 },
}

impl std::fmt::Display for StaticError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StaticError::Singular { load } => {
                write!(f, "singular Jacobian at load factor {load}")
            }
            StaticError::NoConvergence { load, residual } => write!(
                f,
                "Newton did not converge at load factor {load} (residual {residual:.3e})"
            ),
            StaticError::Inadmissible { load, constraint } => write!(
                f,
                "no admissible equilibrium at load factor {load}: `{constraint}` would be violated"
            ),
            StaticError::NonFinite { load } => {
                write!(f, "non-finite residual at load factor {load}")
            }
        }
    }
}

/// Newton settings.
#[derive(Clone, Copy, Debug)]
pub struct StaticOptions {
    /// Converged when `|dx|_inf <= tol (1 + |x|_inf)` after a full step.
    pub tol: f64,
    pub max_iterations: usize,
    /// Halvings of a load increment before giving up.
    pub max_bisections: usize,
}

impl Default for StaticOptions {
    fn default() -> Self {
        StaticOptions {
            tol: 1e-12,
            max_iterations: 40,
            max_bisections: 12,
        }
    }
}

fn residual<S: System + ?Sized>(sys: &S, x: &[f64], u: &[f64]) -> DVector<f64> {
    let mut f = vec![0.0; x.len()];
    sys.derivative(0.0, x, u, &mut f);
    DVector::from_vec(f)
}

fn jacobian<S: System + ?Sized>(sys: &S, x: &[f64], u: &[f64]) -> DMatrix<f64> {
    let n = x.len();
    let mut vals = vec![0.0; sys.jacobian_nnz()];
    sys.jacobian(0.0, x, u, &mut vals);
    let mut j = DMatrix::zeros(n, n);
    for ((&r, &c), v) in sys
        .jacobian_rows()
        .iter()
        .zip(sys.jacobian_cols())
        .zip(vals)
    {
        j[(r, c)] += v;
    }
    j
}

/// Solves `f(x, u) = 0` from the guess in `x` (left at the solution); returns the number of
/// Newton iterations. `load` only labels errors.
pub fn equilibrium<S: System + ?Sized>(
    sys: &S,
    u: &[f64],
    x: &mut [f64],
    load: f64,
    opts: &StaticOptions,
) -> Result<usize, StaticError> {
    let n = x.len();
    let mut f = residual(sys, x, u);
    let mut norm = f.norm();
    for it in 1..=opts.max_iterations {
        if !norm.is_finite() {
            return Err(StaticError::NonFinite { load });
        }
        let j = jacobian(sys, x, u);
        let Some(dx) = j.lu().solve(&(-&f)) else {
            return Err(StaticError::Singular { load });
        };
        if !dx.iter().all(|v| v.is_finite()) {
            return Err(StaticError::Singular { load });
        }
        let xnorm = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let step = dx.amax();
        // Backtracking: the full step unless it leaves the domain or raises the residual.
        let mut alpha = 1.0;
        let mut trial = vec![0.0; n];
        let mut last_violated = None;
        loop {
            for i in 0..n {
                trial[i] = x[i] + alpha * dx[i];
            }
            let violated = sys.violated_constraint(0.0, &trial, u);
            if violated.is_none() {
                let ft = residual(sys, &trial, u);
                let nt = ft.norm();
                if nt.is_finite()
                    && (nt <= (1.0 - 1e-4 * alpha) * norm
                        || alpha == 1.0 && step <= opts.tol * (1.0 + xnorm))
                {
                    x.copy_from_slice(&trial);
                    f = ft;
                    norm = nt;
                    break;
                }
            }
            last_violated = violated.or(last_violated);
            alpha *= 0.5;
            if alpha < 1e-10 {
                return Err(match last_violated {
                    Some(k) => StaticError::Inadmissible {
                        load,
                        constraint: sys.constraint_name(k).to_string(),
                    },
                    None => StaticError::NoConvergence {
                        load,
                        residual: norm,
                    },
                });
            }
        }
        if alpha == 1.0 && step <= opts.tol * (1.0 + xnorm) {
            return Ok(it);
        }
    }
    Err(StaticError::NoConvergence {
        load,
        residual: norm,
    })
}

/// One converged point of a load path.
#[derive(Clone, Debug)]
pub struct LoadPoint {
    /// The load factor `s` (inputs `s u_full`).
    pub factor: f64,
    pub x: Vec<f64>,
    /// Newton iterations spent to reach it from the previous point (all sub-increments).
    pub iterations: usize,
}

/// The equilibria at the increasing load factors `factors` (inputs `s u_full`), each reached
/// from the previous one; a failed increment is halved up to `max_bisections` times. Returns
/// the points reached and, when the path stopped early, why.
pub fn load_path<S: System + ?Sized>(
    sys: &S,
    u_full: &[f64],
    factors: &[f64],
    opts: &StaticOptions,
) -> (Vec<LoadPoint>, Option<StaticError>) {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let mut s = 0.0;
    let mut points = Vec::new();
    let mut u = vec![0.0; u_full.len()];
    for &target in factors {
        let mut iterations = 0;
        let mut ds = target - s;
        let mut halvings = 0;
        while s < target {
            let next = (s + ds).min(target);
            for (ui, uf) in u.iter_mut().zip(u_full) {
                *ui = next * uf;
            }
            let mut trial = x.clone();
            match equilibrium(sys, &u, &mut trial, next, opts) {
                Ok(it) => {
                    iterations += it;
                    x = trial;
                    s = next;
                }
                Err(e) => {
                    halvings += 1;
                    if halvings > opts.max_bisections {
                        return (points, Some(e));
                    }
                    ds *= 0.5;
                }
            }
        }
        points.push(LoadPoint {
            factor: target,
            x: x.clone(),
            iterations,
        });
    }
    (points, None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bgdsl_runtime::RuntimeModel;

    /// The paper's fingertip with its r4 load as an input: the equilibrium is `K^-1 F`, whose
    /// values CONVENTIONS §1 lists (ux = -3.25201e-4, uy = -2.19573e-3 at F = (0, -0.01)).
    #[test]
    fn linear_fingertip_equilibrium_is_k_inverse_f() {
        let text =
            std::fs::read_to_string(crate::common::workspace_root().join("models/fingertip.bg"))
                .unwrap()
                .replace(
                    "scene case1          { load.r4 = [0.0, -force]; }",
                    "scene case1 { load.r4 = input; }",
                );
        let model = RuntimeModel::from_text(&text).unwrap();
        let scene = model.scene("case1").unwrap();
        assert_eq!(scene.n_inputs(), 2);
        let (points, err) = load_path(
            &scene,
            &[0.0, -0.01],
            &[0.5, 1.0],
            &StaticOptions::default(),
        );
        assert!(err.is_none(), "{err:?}");
        let names: Vec<&str> = (0..scene.n_states()).map(|i| scene.state_name(i)).collect();
        let ux = names.iter().position(|n| *n == "K[r4.x]").unwrap();
        let uy = names.iter().position(|n| *n == "K[r4.y]").unwrap();
        for (p, s) in points.iter().zip([0.5, 1.0]) {
            assert!(
                (p.x[ux] / s - -3.25201e-4).abs() < 1e-5 * 3.25201e-4,
                "{}",
                p.x[ux]
            );
            assert!(
                (p.x[uy] / s - -2.19573e-3).abs() < 1e-5 * 2.19573e-3,
                "{}",
                p.x[uy]
            );
            // Linear: one Newton step, plus the one that confirms it.
            assert!(p.iterations <= 2, "{}", p.iterations);
        }
        // Momenta vanish at rest.
        for (i, v) in points[1].x.iter().enumerate() {
            if scene.state_kind(i) == bgdsl::StateKind::Momentum {
                assert!(v.abs() < 1e-15, "{} = {v}", names[i]);
            }
        }
    }
}
