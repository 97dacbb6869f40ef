//! Static equilibrium of a scene under held inputs: `f(x, u) = 0` by Newton's method on the
//! scene's own sparse Jacobian, with a backtracking line search that never leaves the model's
//! domain ([`System::violated_constraint`]) and load stepping with adaptive increments.
//!
//! For the mechanical scenes of this workspace (`q' = M^-1 p`, `p' = -f_int(q) - D M^-1 p + F`)
//! the equilibrium is `p = 0`, `f_int(q) = F`: the static step of a FEM code. The Jacobian is
//! nonsingular wherever the tangent stiffness is, so the same solve serves linear and
//! hyperelastic materials; for a linear scene it converges in one step to `K^-1 F`.

use bgdsl::System;
use faer::linalg::solvers::Solve as _;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{Pair, SparseColMat, SymbolicSparseColMat};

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
    /// The holds do not fit the scene or the path (a state out of range, a list of the
    /// wrong length, two holds on one reaction row).
    BadHold(String),
}

impl StaticError {
    /// The same error with its load relabelled by `f`.
    fn relabel(self, f: impl Fn(f64) -> f64) -> Self {
        match self {
            StaticError::Singular { load } => StaticError::Singular { load: f(load) },
            StaticError::NoConvergence { load, residual } => StaticError::NoConvergence {
                load: f(load),
                residual,
            },
            StaticError::Inadmissible { load, constraint } => StaticError::Inadmissible {
                load: f(load),
                constraint,
            },
            StaticError::NonFinite { load } => StaticError::NonFinite { load: f(load) },
            StaticError::BadHold(m) => StaticError::BadHold(m),
        }
    }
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
            StaticError::BadHold(m) => f.write_str(m),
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

fn residual<S: System + ?Sized>(sys: &S, x: &[f64], u: &[f64]) -> Vec<f64> {
    let mut f = vec![0.0; x.len()];
    sys.derivative(0.0, x, u, &mut f);
    f
}

/// A state held at prescribed values, one per load step: displacement control, as in a FEM
/// code's static step. The held state's reaction row ([`reaction_row`]) is replaced by the
/// equation `x[state] = value`; its residual at the equilibrium is the reaction
/// ([`LoadPoint::reactions`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Hold {
    /// The state's index (e.g. the body's displacement `touch[roller.y]`).
    pub state: usize,
    /// Its value at each load step.
    pub values: Vec<f64>,
}

/// The row of `f` that holding `state` gives up, whose residual is the reaction: for a
/// displacement whose derivative is one momentum over a mass (`q' = p / m`, a C port on an
/// I's 1-junction), that momentum's row (`p' = F - f_int(q) - ...`, whose residual at rest
/// is the force the drive must add); otherwise the state's own row.
pub fn reaction_row<S: System + ?Sized>(sys: &S, state: usize) -> usize {
    let mut momenta = sys
        .jacobian_rows()
        .iter()
        .zip(sys.jacobian_cols())
        .filter(|&(&r, &c)| {
            r == state && c != state && sys.state_kind(c) == bgdsl::StateKind::Momentum
        })
        .map(|(_, &c)| c)
        .collect::<Vec<usize>>();
    momenta.sort_unstable();
    momenta.dedup();
    match momenta[..] {
        [p] if sys.state_kind(state) == bgdsl::StateKind::Displacement => p,
        _ => state,
    }
}

/// The held states of one solve: each state, the row its hold replaces, and its value now.
#[derive(Clone, Debug, Default)]
struct Held {
    states: Vec<usize>,
    rows: Vec<usize>,
    values: Vec<f64>,
}

impl Held {
    /// `f` with every held row replaced by `x[state] - value`.
    fn residual<S: System + ?Sized>(&self, sys: &S, x: &[f64], u: &[f64]) -> Vec<f64> {
        let mut f = residual(sys, x, u);
        for ((&s, &r), &v) in self.states.iter().zip(&self.rows).zip(&self.values) {
            f[r] = x[s] - v;
        }
        f
    }

    /// The force each hold's drive must add at `x`: minus the residual of its row.
    fn reactions<S: System + ?Sized>(&self, sys: &S, x: &[f64], u: &[f64]) -> Vec<f64> {
        let f = residual(sys, x, u);
        self.rows.iter().map(|&r| -f[r]).collect()
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, a| m.max(a.abs()))
}

/// The scene's Jacobian as a sparse matrix over its own pattern (`jacobian_rows/cols`,
/// duplicates summed), factorized by faer's sparse LU with partial pivoting. The symbolic
/// analysis (the fill-reducing ordering) is done once per scene and reused at every Newton
/// iteration, so a 96 x 32 pad (12 000 states) factorizes in milliseconds.
struct SparseJacobian {
    n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: faer::sparse::Argsort<usize>,
    lu: Option<SymbolicLu<usize>>,
    /// The scene's Jacobian values.
    full: Vec<f64>,
    /// The entries of `full` outside the held rows, in the order of the matrix's pairs;
    /// the held rows' ones (`x[state] - value`, derivative 1) follow them.
    kept: Vec<usize>,
    vals: Vec<f64>,
}

impl SparseJacobian {
    fn new<S: System + ?Sized>(sys: &S, held: &Held) -> Option<Self> {
        let n = sys.n_states();
        let rows = sys.jacobian_rows();
        let cols = sys.jacobian_cols();
        let kept: Vec<usize> = (0..rows.len())
            .filter(|&k| !held.rows.contains(&rows[k]))
            .collect();
        let pairs: Vec<Pair<usize, usize>> = kept
            .iter()
            .map(|&k| Pair::new(rows[k], cols[k]))
            .chain(
                held.rows
                    .iter()
                    .zip(&held.states)
                    .map(|(&r, &s)| Pair::new(r, s)),
            )
            .collect();
        let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs).ok()?;
        Some(SparseJacobian {
            n,
            symbolic,
            argsort,
            lu: None,
            full: vec![0.0; sys.jacobian_nnz()],
            vals: vec![1.0; pairs.len()],
            kept,
        })
    }

    /// The Newton step `-J^-1 f` at `x`, or `None` where `J` is singular.
    fn step<S: System + ?Sized>(
        &mut self,
        sys: &S,
        x: &[f64],
        u: &[f64],
        f: &[f64],
    ) -> Option<Vec<f64>> {
        sys.jacobian(0.0, x, u, &mut self.full);
        if !self.full.iter().all(|v| v.is_finite()) {
            return None;
        }
        for (v, &k) in self.vals.iter_mut().zip(&self.kept) {
            *v = self.full[k];
        }
        let mat = SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, &self.vals)
            .ok()?;
        if self.lu.is_none() {
            self.lu = Some(SymbolicLu::try_new(mat.symbolic()).ok()?);
        }
        let lu = Lu::try_new_with_symbolic(self.lu.clone()?, mat.as_ref()).ok()?;
        let mut dx: Vec<f64> = f.iter().map(|v| -v).collect();
        lu.solve_in_place(faer::MatMut::from_column_major_slice_mut(
            &mut dx, self.n, 1,
        ));
        dx.iter().all(|v| v.is_finite()).then_some(dx)
    }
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
    let held = Held::default();
    let mut jac = SparseJacobian::new(sys, &held).ok_or(StaticError::Singular { load })?;
    equilibrium_with(sys, u, &held, x, load, opts, &mut jac)
}

fn equilibrium_with<S: System + ?Sized>(
    sys: &S,
    u: &[f64],
    held: &Held,
    x: &mut [f64],
    load: f64,
    opts: &StaticOptions,
    jac: &mut SparseJacobian,
) -> Result<usize, StaticError> {
    let n = x.len();
    let mut f = held.residual(sys, x, u);
    let mut norm_f = norm(&f);
    for it in 1..=opts.max_iterations {
        if !norm_f.is_finite() {
            return Err(StaticError::NonFinite { load });
        }
        let Some(dx) = jac.step(sys, x, u, &f) else {
            return Err(StaticError::Singular { load });
        };
        let xnorm = amax(x);
        let step = amax(&dx);
        // Backtracking: the full step unless it leaves the domain (a violated constraint, or
        // a residual that is not finite: a barrier's `ln` of a gap <= 0, while a scene's
        // `violated_constraint` is not emitted) or fails to lower the residual.
        let mut alpha = 1.0;
        let mut trial = vec![0.0; n];
        let mut last_violated = None;
        loop {
            for i in 0..n {
                trial[i] = x[i] + alpha * dx[i];
            }
            let violated = sys.violated_constraint(0.0, &trial, u);
            if violated.is_none() {
                let ft = held.residual(sys, &trial, u);
                let nt = norm(&ft);
                if nt.is_finite()
                    && (nt <= (1.0 - 1e-4 * alpha) * norm_f
                        || alpha == 1.0 && step <= opts.tol * (1.0 + xnorm))
                {
                    x.copy_from_slice(&trial);
                    f = ft;
                    norm_f = nt;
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
                        residual: norm_f,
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
        residual: norm_f,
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
    /// Per [`Hold`], in order: the force its drive must add to hold the state there, minus
    /// the residual of its [`reaction_row`] (for a body's displacement, the force on the body
    /// along that DOF that keeps it in place). Empty without holds.
    pub reactions: Vec<f64>,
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
    let steps: Vec<Vec<f64>> = factors
        .iter()
        .map(|s| u_full.iter().map(|u| s * u).collect())
        .collect();
    let mut x = vec![0.0; sys.n_states()];
    sys.initial_state(&mut x);
    let (mut points, err) = input_path(sys, &steps, &mut x, opts);
    for (p, &s) in points.iter_mut().zip(factors) {
        p.factor = s;
    }
    // The error's load is a fractional step index: back to a load factor.
    let err = err.map(|e| {
        e.relabel(|l| {
            let k = (l.ceil() as usize).clamp(1, factors.len().max(1));
            let from = if k >= 2 { factors[k - 2] } else { 0.0 };
            let to = factors.get(k - 1).copied().unwrap_or(from);
            from + (l - (k - 1) as f64) * (to - from)
        })
    });
    (points, err)
}

/// The equilibria at the input vectors `steps`, in order, each reached from the previous one
/// (the first from `x` at zero inputs: `x` is the initial guess, and is left at the last
/// equilibrium reached). Between two steps the inputs move linearly; an increment that
/// fails is halved, up to `max_bisections` times per step, and one that converged in at most
/// 8 iterations lets the next one double (up to the whole step). A point's `factor` is its step's
/// index + 1. Returns the points reached and, when the path stopped early, why (its `load`
/// is the fractional step index where it failed).
pub fn input_path<S: System + ?Sized>(
    sys: &S,
    steps: &[Vec<f64>],
    x: &mut [f64],
    opts: &StaticOptions,
) -> (Vec<LoadPoint>, Option<StaticError>) {
    input_path_from(sys, &vec![0.0; sys.n_inputs()], steps, x, opts)
}

/// [`input_path`] from the equilibrium `x` at the inputs `u0` instead of zero inputs.
pub fn input_path_from<S: System + ?Sized>(
    sys: &S,
    u0: &[f64],
    steps: &[Vec<f64>],
    x: &mut [f64],
    opts: &StaticOptions,
) -> (Vec<LoadPoint>, Option<StaticError>) {
    path(sys, u0, steps, &[], x, opts)
}

/// Load steps by prescribed states (displacement control): at step `k` every hold's state
/// is at its `values[k]` and the inputs at `steps[k]` (one vector per step; an empty `steps`
/// holds the inputs at zero), the other states in equilibrium. Each step is reached from the
/// previous one (the first from `x`, whose held states are where the path starts), the
/// held values and the inputs moving linearly in between, with the increments of
/// [`input_path`]. Each point carries the holds' reactions. For an indentation, hold the
/// body's displacement state (`touch[roller.y]`) with its force input at zero: the reaction
/// is the force that presses it there.
pub fn hold_path<S: System + ?Sized>(
    sys: &S,
    steps: &[Vec<f64>],
    holds: &[Hold],
    x: &mut [f64],
    opts: &StaticOptions,
) -> (Vec<LoadPoint>, Option<StaticError>) {
    let n = holds.first().map_or(steps.len(), |h| h.values.len());
    let mut rows = Vec::new();
    for h in holds {
        let bad = |m: String| (Vec::new(), Some(StaticError::BadHold(m)));
        if h.state >= sys.n_states() {
            return bad(format!(
                "held state {} is out of range: the scene has {} states",
                h.state,
                sys.n_states()
            ));
        }
        let name = sys.state_name(h.state);
        if h.values.len() != n || !steps.is_empty() && steps.len() != n {
            return bad(format!(
                "held state `{name}` has {} values, but the path has {n} steps: give every hold \
                 (and the inputs) one value per step",
                h.values.len()
            ));
        }
        let r = reaction_row(sys, h.state);
        if let Some(k) = rows.iter().position(|&q| q == r) {
            return bad(format!(
                "held states `{}` and `{name}` share the reaction row `{}`: hold one of them",
                sys.state_name(holds[k].state),
                sys.state_name(r)
            ));
        }
        rows.push(r);
    }
    let zeros = vec![vec![0.0; sys.n_inputs()]; if steps.is_empty() { n } else { 0 }];
    let steps = if steps.is_empty() { &zeros } else { steps };
    path(sys, &vec![0.0; sys.n_inputs()], steps, holds, x, opts)
}

/// The path behind [`input_path_from`] and [`hold_path`] (whose checks `holds` passed).
fn path<S: System + ?Sized>(
    sys: &S,
    u0: &[f64],
    steps: &[Vec<f64>],
    holds: &[Hold],
    x: &mut [f64],
    opts: &StaticOptions,
) -> (Vec<LoadPoint>, Option<StaticError>) {
    let m = sys.n_inputs();
    let mut held = Held {
        states: holds.iter().map(|h| h.state).collect(),
        rows: holds.iter().map(|h| reaction_row(sys, h.state)).collect(),
        values: holds.iter().map(|h| x[h.state]).collect(),
    };
    let mut jac = match SparseJacobian::new(sys, &held) {
        Some(j) => j,
        None => return (Vec::new(), Some(StaticError::Singular { load: 0.0 })),
    };
    let mut points = Vec::new();
    let mut prev: Vec<f64> = (0..m).map(|i| u0.get(i).copied().unwrap_or(0.0)).collect();
    let mut prev_held = held.values.clone();
    let mut u = vec![0.0; m];
    for (k, target) in steps.iter().enumerate() {
        // s runs from 0 (the previous step's inputs) to 1 (this step's).
        let mut s = 0.0f64;
        let mut ds = 1.0f64;
        let mut halvings = 0;
        let mut iterations = 0;
        while s < 1.0 {
            let next = (s + ds).min(1.0);
            for i in 0..m {
                let t = target.get(i).copied().unwrap_or(0.0);
                u[i] = prev[i] + next * (t - prev[i]);
            }
            for ((v, p), h) in held.values.iter_mut().zip(&prev_held).zip(holds) {
                *v = p + next * (h.values[k] - p);
            }
            let mut trial = x.to_vec();
            let load = k as f64 + next;
            match equilibrium_with(sys, &u, &held, &mut trial, load, opts, &mut jac) {
                Ok(it) => {
                    iterations += it;
                    x.copy_from_slice(&trial);
                    s = next;
                    // An easy increment lets the next one grow back.
                    if it <= 8 {
                        ds = (2.0 * ds).min(1.0);
                    }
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
        prev.copy_from_slice(&u);
        prev_held.copy_from_slice(&held.values);
        points.push(LoadPoint {
            factor: (k + 1) as f64,
            x: x.to_vec(),
            iterations,
            reactions: held.reactions(sys, x, &u),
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

    /// Load stepping through a contact: the flat punch over the whole top of the pad on
    /// rollers (models/contact_punch.bg, its push made an input) at three forces. The pad is
    /// in uniform uniaxial compression, exact for CST, so every step's top-node displacement
    /// is `u = F h / (E W t)` (W = 0.03, t = 0.005, h = 0.01, E = 1000), and the contact force
    /// is the push; every gap stays positive (the sparse solve on a 24 x 8 mesh).
    #[test]
    fn flat_punch_load_steps_are_exact_for_cst() {
        let text = std::fs::read_to_string(
            crate::common::workspace_root().join("models/contact_punch.bg"),
        )
        .unwrap()
        .replace("cells: 6 x 2", "cells: 24 x 8")
        .replace(
            "scene press { push.y = -press; }",
            "scene press { push.y = input; }",
        );
        let model = RuntimeModel::from_text(&text).unwrap();
        let scene = model.scene("press").unwrap();
        assert_eq!(scene.n_inputs(), 1);
        let forces = [0.005, 0.01, 0.015];
        let steps: Vec<Vec<f64>> = forces.iter().map(|f| vec![-f]).collect();
        let mut x = vec![0.0; scene.n_states()];
        scene.initial_state(&mut x);
        let (points, err) = input_path(&scene, &steps, &mut x, &StaticOptions::default());
        assert!(err.is_none(), "{err:?}");
        let out = |name: &str| {
            (0..scene.n_outputs())
                .find(|&i| scene.output_name(i) == name)
                .unwrap()
        };
        let (fy, gap, r4) = (out("touch.fy"), out("touch.min_gap"), out("r4.uy"));
        let mut y = vec![0.0; scene.n_outputs()];
        for ((p, u), f) in points.iter().zip(&steps).zip(forces) {
            scene.outputs(0.0, &p.x, u, &mut y);
            let exact = f * 0.01 / (1000.0 * 0.03 * 0.005);
            assert!(
                (-y[r4] - exact).abs() <= 1e-9 * exact,
                "F = {f}: u = {} vs {exact}",
                -y[r4]
            );
            assert!((y[fy] - f).abs() <= 1e-12, "F = {f}: contact {}", y[fy]);
            assert!(y[gap] > 0.0 && y[gap] <= 2e-4, "stand-off {}", y[gap]);
        }
    }

    /// A model file of the workspace with each `from` replaced by its `to` (an input for the
    /// push, a finer mesh).
    fn scene_with(file: &str, edits: &[(&str, &str)], scene: &str) -> RuntimeModel {
        let mut text = std::fs::read_to_string(crate::common::workspace_root().join(file)).unwrap();
        for (from, to) in edits {
            assert!(text.contains(from), "{file} has no `{from}`");
            text = text.replace(from, to);
        }
        let model = RuntimeModel::from_text(&text).unwrap();
        assert!(model.scene(scene).is_some());
        model
    }

    /// [`scene_with`]'s scene and the index of its state `state`.
    fn held_scene(
        file: &str,
        edits: &[(&str, &str)],
        scene: &str,
        state: &str,
    ) -> (bgdsl_runtime::Scene, usize) {
        let sc = scene_with(file, edits, scene).scene(scene).unwrap();
        let i = index(
            (0..sc.n_states()).map(|i| sc.state_name(i).to_string()),
            state,
        );
        (sc, i)
    }

    fn index(names: impl Iterator<Item = String>, name: &str) -> usize {
        names
            .enumerate()
            .find(|(_, n)| n == name)
            .unwrap_or_else(|| panic!("no {name}"))
            .0
    }

    /// Displacement control on the flat punch over the whole pad (24 x 8, on rollers): the
    /// punch's displacement held at three depths below the top (it starts 0.1 mm above),
    /// its push (an input) at zero. The reaction (the
    /// force the drive adds to hold it there, along y) is minus the load, and the top nodes'
    /// common displacement u gives it exactly for CST: `-reaction = E W t u / h`.
    #[test]
    fn flat_punch_by_indentation_gives_e_w_t_u_over_h() {
        let (scene, body) = held_scene(
            "models/contact_punch.bg",
            &[
                ("cells: 6 x 2", "cells: 24 x 8"),
                (
                    "scene press { push.y = -press; }",
                    "scene press { push.y = input; }",
                ),
            ],
            "press",
            "touch[punch.y]",
        );
        assert_eq!(
            scene.state_kind(reaction_row(&scene, body)),
            bgdsl::StateKind::Momentum
        );
        // From 0.1 mm above the pad: 0.5, 1 and 1.5 mm below it.
        let depths = [0.5e-3, 1e-3, 1.5e-3];
        let holds = [Hold {
            state: body,
            values: depths.iter().map(|d| -(1e-4 + d)).collect(),
        }];
        let mut x = vec![0.0; scene.n_states()];
        scene.initial_state(&mut x);
        let (points, err) = hold_path(&scene, &[], &holds, &mut x, &StaticOptions::default());
        assert!(err.is_none(), "{err:?}");
        let out = |name: &str| {
            index(
                (0..scene.n_outputs()).map(|i| scene.output_name(i).to_string()),
                name,
            )
        };
        let (fy, r4) = (out("touch.fy"), out("r4.uy"));
        let mut y = vec![0.0; scene.n_outputs()];
        for (p, (d, v)) in points.iter().zip(depths.iter().zip(&holds[0].values)) {
            assert_eq!(p.x[body], *v, "the held state is where it was put");
            scene.outputs(0.0, &p.x, &[0.0], &mut y);
            let u = -y[r4];
            let exact = 1000.0 * 0.03 * 0.005 * u / 0.01;
            let force = -p.reactions[0];
            assert!(
                (force - exact).abs() <= 1e-9 * exact,
                "d = {d}: reaction {force} vs E W t u / h = {exact}"
            );
            assert!((y[fy] - force).abs() <= 1e-12 * exact, "{}", y[fy]);
            // The pad moves the indentation below its top plus the barrier's stand-off
            // (the gap at rest, at most d̂).
            assert!(u > *d && u - *d <= 2e-4, "u = {u} at d = {d}");
        }
    }

    /// The cylinder on the paper's 6 x 2 pad: force-driven to case1's 0.01 N, then driven by
    /// the indentation that force reached (the roller's displacement held there, the push
    /// at zero): the reaction gives the force back, and the states are the same equilibrium.
    #[test]
    fn cylinder_by_its_indentation_gives_back_the_force() {
        let (scene, body) = held_scene(
            "models/contact_cylinder.bg",
            &[(
                "scene paper { push.y = -force; }",
                "scene paper { push.y = input; }",
            )],
            "paper",
            "touch[roller.y]",
        );
        let opts = StaticOptions::default();
        let mut forced = vec![0.0; scene.n_states()];
        scene.initial_state(&mut forced);
        let (fp, err) = input_path(&scene, &[vec![-0.005], vec![-0.01]], &mut forced, &opts);
        assert!(err.is_none(), "{err:?}");
        let holds = [Hold {
            state: body,
            values: fp.iter().map(|p| p.x[body]).collect(),
        }];
        let mut x = vec![0.0; scene.n_states()];
        scene.initial_state(&mut x);
        let (hp, err) = hold_path(&scene, &[], &holds, &mut x, &opts);
        assert!(err.is_none(), "{err:?}");
        for ((h, f), force) in hp.iter().zip(&fp).zip([0.005, 0.01]) {
            let r = h.reactions[0];
            assert!(
                (r - -force).abs() <= 1e-9 * force,
                "reaction {r} vs the push -{force}"
            );
            let scale = amax(&f.x);
            let diff = h.x.iter().zip(&f.x).map(|(a, b)| (a - b).abs());
            assert!(diff.fold(0.0, f64::max) <= 1e-9 * scale);
        }
    }

    #[test]
    fn bad_holds_are_errors_that_say_why() {
        let model = scene_with(
            "models/contact_cylinder.bg",
            &[(
                "scene paper { push.y = -force; }",
                "scene paper { push.y = input; }",
            )],
            "paper",
        );
        let scene = model.scene("paper").unwrap();
        let mut x = vec![0.0; scene.n_states()];
        let opts = StaticOptions::default();
        let hold = |state, values: Vec<f64>| Hold { state, values };
        let (_, err) = hold_path(&scene, &[], &[hold(10_000, vec![0.0])], &mut x, &opts);
        assert!(matches!(err, Some(StaticError::BadHold(m)) if m.contains("out of range")));
        let two = [hold(0, vec![0.0]), hold(1, vec![0.0, 1.0])];
        let (_, err) = hold_path(&scene, &[], &two, &mut x, &opts);
        assert!(matches!(err, Some(StaticError::BadHold(m)) if m.contains("one value per step")));
        let same = [hold(0, vec![0.0]), hold(0, vec![0.0])];
        let (_, err) = hold_path(&scene, &[], &same, &mut x, &opts);
        assert!(matches!(err, Some(StaticError::BadHold(m)) if m.contains("share the reaction")));
    }
}
