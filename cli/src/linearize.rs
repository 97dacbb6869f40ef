//! `bgsim linearize`: the state-space model `dx = A dx + B du`, `dy = C dx + D du` of one
//! scene at a point, with its poles, stiffness ratio, controllability and observability
//! ranks and DC gain, written as JSON and NumPy `.npz`.
//!
//! All four matrices are symbolic: `A = df/dx` and `B = df/du` are the scene's Jacobian
//! expressions from the compiler (`SceneEquations::jacobian`, `input_jacobian`); `C = dy/dx`
//! and `D = dy/du` are the output expressions differentiated in the same expression DAG
//! (`Dag::diff_all`). Each is evaluated at the point by a plain pass over the DAG. For a
//! linear scene they are the constant coefficients (exact); for a nonlinear one, the
//! Jacobians at the point.
//!
//! The `.npz` holds `.npy` arrays in the documented format (version 1.0: magic, a Python
//! dict header padded to 64 bytes, little-endian C-order data) written here, inside a zip
//! archive written with the `zip` crate (stored, uncompressed). `npyz` was considered: its
//! `npz` feature pins an old `zip` (0.6) and its header parser pulls in `py_literal` and
//! `pest`, which is more build than a 30-line writer of a fixed format.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use bgdsl::System;
use bgdsl::integrate::{Integrator, Method, Options, Workspace};
use bgdsl_codegen::equations::SceneEquations;
use bgdsl_codegen::equations::dag::{self, Dag, Id, Node};
use bgdsl_codegen::ir::index::IndexVec;
use nalgebra::{DMatrix, DVector};

use crate::Failure;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The model file (.bg).
    pub file: String,
    /// Scene to linearize; optional when the model has at most one scene.
    #[arg(long)]
    pub scene: Option<String>,
    /// The point: `equilibrium` (a static solve for a linear scene, else the final state of
    /// a damped run), `t=T` (the state reached at T from the scene's initial state, inputs
    /// held), or `initial` [default: equilibrium, unless --state is given].
    #[arg(long, value_name = "equilibrium|t=T|initial")]
    pub at: Option<String>,
    /// The point as a CSV file of `STATE,VALUE` lines (every state once; a header line
    /// `state,value` is allowed).
    #[arg(long, value_name = "CSV", conflicts_with = "at")]
    pub state: Option<PathBuf>,
    /// An input's value at the point, `NAME=VALUE` (repeatable; inputs not named are 0).
    #[arg(long = "u", value_name = "NAME=VALUE")]
    pub inputs: Vec<String>,
    /// Horizon of the damped run that finds the equilibrium of a nonlinear scene, seconds.
    #[arg(long, value_name = "T", default_value_t = 1000.0)]
    pub settle: f64,
    /// Write A, B, C, D, the point and the analysis as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Write A, B, C, D, the point and the names as NumPy arrays in a .npz archive.
    #[arg(long, value_name = "OUT.npz")]
    pub npz: Option<PathBuf>,
}

/// A state-space model at a point.
#[derive(Clone, Debug)]
pub struct StateSpace {
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub t: f64,
    pub x0: DVector<f64>,
    pub u0: DVector<f64>,
    /// `f(t, x0, u0)` (zero at an equilibrium).
    pub f0: DVector<f64>,
    /// `y(t, x0, u0)`.
    pub y0: DVector<f64>,
    /// Per output: whether it is affine in `x` and `u` (its C and D rows are constants).
    pub affine_outputs: Vec<bool>,
    pub linear: bool,
}

/// Every node of the DAG evaluated at `(t, x, u)`, in id order (children come first).
fn eval_dag(dag: &Dag, t: f64, x: &[f64], u: &[f64]) -> IndexVec<Id, f64> {
    let mut v: IndexVec<Id, f64> = IndexVec::with_capacity(dag.len());
    for node in dag.nodes() {
        let r = match *node {
            Node::Time => t,
            // Leaves that no root reaches (states eliminated during derivation) may name
            // indices beyond the scene's; they are never read.
            Node::State(i) => x.get(i as usize).copied().unwrap_or(f64::NAN),
            Node::Input(k) => u.get(k as usize).copied().unwrap_or(f64::NAN),
            ref op => dag::apply(op, |c| v[c]),
        };
        v.push(r);
    }
    v
}

/// The symbolic state-space matrices of a scene at `(t, x, u)`.
pub fn state_space(eq: &SceneEquations, t: f64, x: &[f64], u: &[f64]) -> StateSpace {
    let (n, nu, ny) = (eq.states.len(), eq.inputs.len(), eq.outputs.len());
    let mut dag = eq.dag.clone();
    let outs: Vec<Id> = eq.outputs.iter().map(|o| o.value).collect();
    // dy/dx_j and dy/du_k, one pass over the outputs per leaf.
    let mut c_ids = Vec::with_capacity(n);
    for j in 0..n {
        let leaf = dag.state(j);
        c_ids.push(dag.diff_all(&outs, leaf));
    }
    let mut d_ids = Vec::with_capacity(nu);
    for k in 0..nu {
        let leaf = dag.input(k);
        d_ids.push(dag.diff_all(&outs, leaf));
    }
    let v = eval_dag(&dag, t, x, u);
    let val = |id: Id| v[id];
    let mut a = DMatrix::zeros(n, n);
    for e in &eq.jacobian {
        let (i, j, id) = (e.row, e.col, e.value);
        a[(i, j)] = val(id);
    }
    let mut b = DMatrix::zeros(n, nu);
    for e in &eq.input_jacobian {
        let (i, k, id) = (e.row, e.col, e.value);
        b[(i, k)] = val(id);
    }
    // An output is affine when every entry of its C and D rows is a constant expression.
    let affine: Vec<bool> = (0..ny)
        .map(|r| {
            c_ids
                .iter()
                .chain(&d_ids)
                .all(|col| dag.as_const(col[r]).is_some())
        })
        .collect();
    let c = DMatrix::from_fn(ny, n, |r, j| val(c_ids[j][r]));
    let d = DMatrix::from_fn(ny, nu, |r, k| val(d_ids[k][r]));
    StateSpace {
        states: eq.states.iter().map(|s| s.name.clone()).collect(),
        inputs: eq.inputs.iter().map(|s| s.name.clone()).collect(),
        outputs: eq.outputs.iter().map(|o| o.name.clone()).collect(),
        a,
        b,
        c,
        d,
        t,
        x0: DVector::from_column_slice(x),
        u0: DVector::from_column_slice(u),
        f0: DVector::from_iterator(n, eq.derivative.iter().map(|&id| val(id))),
        y0: DVector::from_iterator(ny, outs.iter().map(|&id| val(id))),
        affine_outputs: affine,
        linear: eq.linear,
    }
}

/// Poles, stiffness ratio, ranks and DC gain.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// Eigenvalues of A as `(re, im)`, sorted by real part, fastest (most negative) first.
    pub poles: Vec<(f64, f64)>,
    /// `max |Re| / min |Re|` over the poles with `Re < 0`; `None` with fewer than one.
    pub stiffness_ratio: Option<f64>,
    pub controllability_rank: usize,
    pub observability_rank: usize,
    /// A Krylov direction counts when its residual after orthogonalization exceeds this
    /// times its norm before.
    pub rank_tolerance: f64,
    /// `D - C A^-1 B`; `None` when A is singular (a pole at 0).
    pub dc_gain: Option<DMatrix<f64>>,
}

/// The tolerance of the rank tests (relative residual of Gram-Schmidt).
pub const RANK_TOLERANCE: f64 = 1e-10;

/// The dimension of the Krylov space `span{B, A B, A^2 B, ...}`, built one orthonormal block
/// at a time (the staircase of controllability): numerically far better than the rank of
/// `[B, A B, ..., A^(n-1) B]`, whose columns grow like `|A|^k`.
pub fn krylov_rank(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> usize {
    let n = a.nrows();
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut fresh: Vec<DVector<f64>> = b.column_iter().map(|c| c.into_owned()).collect();
    let mut first = true;
    while !fresh.is_empty() && basis.len() < n {
        let candidates: Vec<DVector<f64>> = if first {
            std::mem::take(&mut fresh)
        } else {
            fresh.drain(..).map(|q| a * q).collect()
        };
        first = false;
        for mut v in candidates {
            let norm0 = v.norm();
            if norm0 == 0.0 || !norm0.is_finite() {
                continue;
            }
            for _ in 0..2 {
                for q in &basis {
                    let p = q.dot(&v);
                    v.axpy(-p, q, 1.0);
                }
            }
            let r = v.norm();
            if r > tol * norm0 && basis.len() < n {
                v /= r;
                basis.push(v.clone());
                fresh.push(v);
            }
        }
    }
    basis.len()
}

pub fn analyse(ss: &StateSpace) -> Analysis {
    let mut poles: Vec<(f64, f64)> =
        ss.a.clone()
            .complex_eigenvalues()
            .iter()
            .map(|z| (z.re, z.im))
            .collect();
    poles.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let decaying: Vec<f64> = poles.iter().filter(|p| p.0 < 0.0).map(|p| -p.0).collect();
    let stiffness_ratio = if decaying.is_empty() {
        None
    } else {
        let max = decaying.iter().fold(0.0f64, |m, v| m.max(*v));
        let min = decaying.iter().fold(f64::INFINITY, |m, v| m.min(*v));
        Some(max / min)
    };
    let controllability_rank = krylov_rank(&ss.a, &ss.b, RANK_TOLERANCE);
    let observability_rank = krylov_rank(&ss.a.transpose(), &ss.c.transpose(), RANK_TOLERANCE);
    let dc_gain = {
        let lu = ss.a.clone().lu();
        // Singular, or so ill-conditioned that the solve is meaningless.
        match lu.solve(&ss.b) {
            Some(x) if x.iter().all(|v| v.is_finite()) && lu.is_invertible() => {
                Some(&ss.d - &ss.c * x)
            }
            _ => None,
        }
    };
    Analysis {
        poles,
        stiffness_ratio,
        controllability_rank,
        observability_rank,
        rank_tolerance: RANK_TOLERANCE,
        dc_gain,
    }
}

/// Integrates the twin from its initial state with the inputs held to `t_end` (rodas4,
/// rtol 1e-10): the one place this command uses the stepper.
pub fn run_to(scene: &dyn System, u: &[f64], t_end: f64) -> Result<Vec<f64>, String> {
    let (n, nu, nnz) = (scene.n_states(), scene.n_inputs(), scene.jacobian_nnz());
    let method = Method::Rodas4;
    let mut real = vec![0.0; method.workspace_len(n, nnz, nu)];
    let mut index = vec![0; method.index_workspace_len(n)];
    let mut x0 = vec![0.0; n];
    scene.initial_state(&mut x0);
    let scale = x0.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-9);
    let opts = Options {
        rtol: 1e-10,
        atol: 1e-14 * scale.max(1e-3),
        max_steps: 1_000_000,
        ..Options::DEFAULT
    };
    let mut it = Integrator::new(scene, method, &opts, Workspace::new(&mut real, &mut index))
        .map_err(|e| e.to_string())?;
    it.set_inputs(u).map_err(|e| e.to_string())?;
    it.set_stop_time(Some(t_end));
    let mut x = x0;
    it.advance_to(t_end, &mut x).map_err(|e| e.to_string())?;
    Ok(x)
}

/// Writes `bytes` to `path` whole: a temporary file beside it, then a rename
/// (`bgdsl_studies::output::write_bytes`).
pub fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    bgdsl_studies::output::write_bytes(path, bytes)
}

/// One `.npy` file (format version 1.0) of float64 data in C order.
pub fn npy_f64(shape: &[usize], data: &[f64]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut out = npy_header(&format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}"
    ));
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// One `.npy` file of a 1-D array of unicode strings (`<U` with the longest length).
pub fn npy_str(items: &[String]) -> Vec<u8> {
    let width = items
        .iter()
        .map(|s| s.chars().count())
        .max()
        .unwrap_or(0)
        .max(1);
    let mut out = npy_header(&format!(
        "{{'descr': '<U{width}', 'fortran_order': False, 'shape': ({},), }}",
        items.len()
    ));
    for s in items {
        let mut k = 0;
        for c in s.chars() {
            out.extend_from_slice(&(c as u32).to_le_bytes());
            k += 1;
        }
        for _ in k..width {
            out.extend_from_slice(&0u32.to_le_bytes());
        }
    }
    out
}

/// Magic, version 1.0, header length and the header padded with spaces and a newline so
/// that the data starts at a multiple of 64 bytes.
fn npy_header(dict: &str) -> Vec<u8> {
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    let unpadded = 10 + dict.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    let header = format!("{dict}{}\n", " ".repeat(pad));
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

/// A zip archive (stored, no compression) of named members, in memory.
pub fn zip_stored(members: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut z = zip::ZipWriter::new(&mut buf);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .unix_permissions(0o644);
        for (name, bytes) in members {
            z.start_file(name.as_str(), opts)
                .map_err(|e| e.to_string())?;
            z.write_all(bytes).map_err(|e| e.to_string())?;
        }
        z.finish().map_err(|e| e.to_string())?;
    }
    Ok(buf.into_inner())
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.len());
    for r in 0..m.nrows() {
        for c in 0..m.ncols() {
            v.push(m[(r, c)]);
        }
    }
    v
}

/// The `.npz` archive: `A`, `B`, `C`, `D`, `x0`, `u0`, `y0`, `f0`, `t`, and the names
/// `states`, `inputs`, `outputs`.
pub fn npz(ss: &StateSpace) -> Result<Vec<u8>, String> {
    let m = |name: &str, mat: &DMatrix<f64>| {
        (
            format!("{name}.npy"),
            npy_f64(&[mat.nrows(), mat.ncols()], &row_major(mat)),
        )
    };
    let v = |name: &str, vec: &DVector<f64>| {
        (format!("{name}.npy"), npy_f64(&[vec.len()], vec.as_slice()))
    };
    zip_stored(&[
        m("A", &ss.a),
        m("B", &ss.b),
        m("C", &ss.c),
        m("D", &ss.d),
        v("x0", &ss.x0),
        v("u0", &ss.u0),
        v("y0", &ss.y0),
        v("f0", &ss.f0),
        ("t.npy".into(), npy_f64(&[1], &[ss.t])),
        ("states.npy".into(), npy_str(&ss.states)),
        ("inputs.npy".into(), npy_str(&ss.inputs)),
        ("outputs.npy".into(), npy_str(&ss.outputs)),
    ])
}

fn json_matrix(m: &DMatrix<f64>) -> serde_json::Value {
    serde_json::Value::Array(
        (0..m.nrows())
            .map(|r| {
                (0..m.ncols())
                    .map(|c| m[(r, c)])
                    .collect::<Vec<f64>>()
                    .into()
            })
            .collect(),
    )
}

pub fn json(model: &str, scene: &str, how: &str, ss: &StateSpace, an: &Analysis) -> String {
    use serde_json::json;
    let v = json!({
        "model": model,
        "scene": scene,
        "point": { "how": how, "t": ss.t },
        "linear": ss.linear,
        "affine_outputs": ss.affine_outputs,
        "states": ss.states,
        "inputs": ss.inputs,
        "outputs": ss.outputs,
        "A": json_matrix(&ss.a),
        "B": json_matrix(&ss.b),
        "C": json_matrix(&ss.c),
        "D": json_matrix(&ss.d),
        "x0": ss.x0.as_slice(),
        "u0": ss.u0.as_slice(),
        "y0": ss.y0.as_slice(),
        "f0": ss.f0.as_slice(),
        "analysis": {
            "poles": an.poles.iter().map(|p| json!({"re": p.0, "im": p.1})).collect::<Vec<_>>(),
            "stiffness_ratio": an.stiffness_ratio,
            "controllability_rank": an.controllability_rank,
            "observability_rank": an.observability_rank,
            "rank_tolerance": an.rank_tolerance,
            "dc_gain": an.dc_gain.as_ref().map(json_matrix),
        },
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

/// Reads `STATE,VALUE` lines.
fn read_state_csv(path: &Path, names: &[String]) -> Result<Vec<f64>, Failure> {
    let label = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure(format!("{label}: error: cannot read the state file: {e}")))?;
    let index: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, s)| (s.as_str(), i))
        .collect();
    let mut x = vec![None; names.len()];
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || (ln == 0 && line.eq_ignore_ascii_case("state,value")) {
            continue;
        }
        let at = format!("{label}:{}", ln + 1);
        let Some((name, value)) = line.rsplit_once(',') else {
            return Err(Failure(format!(
                "{at}: error: expected `STATE,VALUE`, found `{line}`"
            )));
        };
        let name = name.trim();
        let Some(&i) = index.get(name) else {
            return Err(Failure(format!(
                "{at}: error: the scene has no state `{name}`; its states: {}",
                names.join(", ")
            )));
        };
        let v: f64 = value.trim().parse().map_err(|_| {
            Failure(format!(
                "{at}: error: `{}` is not a number (the value of `{name}`)",
                value.trim()
            ))
        })?;
        if !v.is_finite() {
            return Err(Failure(format!(
                "{at}: error: the value of `{name}` must be finite"
            )));
        }
        if x[i].replace(v).is_some() {
            return Err(Failure(format!(
                "{at}: error: state `{name}` is given twice"
            )));
        }
    }
    let missing: Vec<&str> = names
        .iter()
        .zip(&x)
        .filter(|(_, v)| v.is_none())
        .map(|(n, _)| n.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(Failure(format!(
            "{label}: error: missing states (give every state once): {}",
            missing.join(", ")
        )));
    }
    Ok(x.into_iter().map(|v| v.unwrap_or(0.0)).collect())
}

/// Parses `--u NAME=VALUE` options against the scene's input names.
pub fn parse_inputs(file: &str, given: &[String], names: &[String]) -> Result<Vec<f64>, Failure> {
    let mut u = vec![0.0; names.len()];
    for g in given {
        let Some((name, value)) = g.split_once('=') else {
            return Err(Failure(format!(
                "{file}: error: --u {g}: expected NAME=VALUE"
            )));
        };
        let Some(k) = names.iter().position(|n| n == name.trim()) else {
            return Err(Failure(format!(
                "{file}: error: --u {g}: the scene has no input `{}`; its inputs: {}",
                name.trim(),
                if names.is_empty() {
                    "(none)".to_string()
                } else {
                    names.join(", ")
                }
            )));
        };
        match value.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => u[k] = v,
            _ => {
                return Err(Failure(format!(
                    "{file}: error: --u {g}: `{}` is not a finite number",
                    value.trim()
                )));
            }
        }
    }
    Ok(u)
}

/// Where to linearize, and how it was found (said on stderr).
pub fn find_point(
    eq: &SceneEquations,
    at: &str,
    u: &[f64],
    settle: f64,
) -> Result<(f64, Vec<f64>, String), String> {
    let scene = bgdsl_runtime::Scene::new(eq.clone());
    let n = eq.states.len();
    if at == "initial" {
        let mut x = vec![0.0; n];
        scene.initial_state(&mut x);
        return Ok((0.0, x, "the scene's initial state at t = 0".into()));
    }
    if let Some(t) = at.strip_prefix("t=") {
        let t: f64 = t
            .trim()
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| {
                format!("--at {at}: T must be a non-negative number of seconds, as in --at t=2.5")
            })?;
        let x = if t == 0.0 {
            let mut x = vec![0.0; n];
            scene.initial_state(&mut x);
            x
        } else {
            run_to(&scene, u, t)?
        };
        return Ok((
            t,
            x,
            format!("the state at t = {t} of a run from the initial state (rodas4, rtol 1e-10)"),
        ));
    }
    if at != "equilibrium" {
        return Err(format!(
            "--at {at}: expected `equilibrium`, `t=T` (e.g. t=2.5) or `initial`"
        ));
    }
    if eq.linear {
        // f = A x + B u + c with c = f(0, 0, 0): solve A x = -(B u + c).
        let zx = vec![0.0; n];
        let ss = state_space(eq, 0.0, &zx, u);
        let rhs = -&ss.f0;
        let lu = ss.a.clone().lu();
        if let Some(x) = lu.solve(&rhs).filter(|x| x.iter().all(|v| v.is_finite()))
            && lu.is_invertible()
        {
            return Ok((
                0.0,
                x.as_slice().to_vec(),
                "equilibrium by a static solve A x = -(B u + c) (linear scene)".into(),
            ));
        }
        return Err(
            "--at equilibrium: A is singular (a free mode or an undamped rigid motion), so the \
             linear scene has no unique equilibrium; give the point with --state CSV or --at t=T"
                .into(),
        );
    }
    let x = run_to(&scene, u, settle)?;
    let mut f = vec![0.0; n];
    scene.derivative(settle, &x, u, &mut f);
    let res = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let warning = if res > 1e-6 * xmax.max(1e-12) {
        "; WARNING: the run has not settled (an undamped or unstable scene?), so this is no \
         equilibrium: give the point with --state CSV, or a longer --settle"
    } else {
        ""
    };
    Ok((
        settle,
        x,
        format!(
            "equilibrium as the final state of a damped run (nonlinear scene; rodas4, rtol \
             1e-10, to t = {settle} s): max |f| there = {res:.3e}{warning}"
        ),
    ))
}

fn fmt_pole(p: (f64, f64)) -> String {
    if p.1 == 0.0 {
        format!("{:.6e}", p.0)
    } else {
        format!(
            "{:.6e} {} {:.6e}i",
            p.0,
            if p.1 < 0.0 { "-" } else { "+" },
            p.1.abs()
        )
    }
}

/// `bgsim linearize FILE --scene S [--at ...|--state CSV] [--u NAME=V] [--json] [--npz]`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let file = args.file.as_str();
    let text = crate::read_model(file)?;
    let compiled = crate::compile(file, &text)?;
    let names: Vec<&str> = compiled.scenes.iter().map(|s| s.scene.as_str()).collect();
    let scene = crate::choose_scene(file, &compiled.model.name, &names, args.scene.as_deref())?;
    let Some(eq) = compiled.scene(scene) else {
        return Err(Failure(format!("{file}: error: no scene `{scene}`")));
    };
    let input_names: Vec<String> = eq.inputs.iter().map(|i| i.name.clone()).collect();
    let state_names: Vec<String> = eq.states.iter().map(|s| s.name.clone()).collect();
    let u = parse_inputs(file, &args.inputs, &input_names)?;
    if !(args.settle > 0.0 && args.settle.is_finite()) {
        return Err(Failure(format!(
            "{file}: error: --settle must be a positive number of seconds"
        )));
    }
    let (t, x, how) = match &args.state {
        Some(p) => (
            0.0,
            read_state_csv(p, &state_names)?,
            format!("the state given in {}", p.display()),
        ),
        None => find_point(
            eq,
            args.at.as_deref().unwrap_or("equilibrium"),
            &u,
            args.settle,
        )
        .map_err(|e| Failure(format!("{file}: error: scene `{scene}`: {e}")))?,
    };
    eprintln!("linearizing `{scene}` at {how}");
    let ss = state_space(eq, t, &x, &u);
    let an = analyse(&ss);
    let (n, nu, ny) = (ss.states.len(), ss.inputs.len(), ss.outputs.len());
    let curved: Vec<&str> = ss
        .outputs
        .iter()
        .zip(&ss.affine_outputs)
        .filter(|(_, a)| !**a)
        .map(|(o, _)| o.as_str())
        .collect();
    println!(
        "scene {scene}: {n} states, {nu} inputs, {ny} outputs; {}; C, D symbolic: exact for \
         the affine outputs{}",
        if ss.linear {
            "linear: A, B are the exact coefficients"
        } else {
            "nonlinear: A, B are the Jacobians at the point"
        },
        if curved.is_empty() {
            String::new()
        } else {
            format!(", the Jacobian at the point for {}", curved.join(", "))
        }
    );
    let fmax = ss.f0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("point: t = {}, max |f(x, u)| = {fmax:.3e}", ss.t);
    match an.poles.len() {
        0 => println!("poles: none"),
        k if k <= 8 => {
            let all: Vec<String> = an.poles.iter().map(|p| fmt_pole(*p)).collect();
            println!("poles: {}", all.join(", "));
        }
        k => {
            let first: Vec<String> = an.poles[..3].iter().map(|p| fmt_pole(*p)).collect();
            let last: Vec<String> = an.poles[k - 3..].iter().map(|p| fmt_pole(*p)).collect();
            println!(
                "poles ({k}, by real part): {} ... {}",
                first.join(", "),
                last.join(", ")
            );
        }
    }
    match an.stiffness_ratio {
        Some(r) => println!("stiffness ratio max|Re|/min|Re|: {r:.4e}"),
        None => println!("stiffness ratio: undefined (no decaying pole)"),
    }
    println!(
        "controllability rank {} of {n}, observability rank {} of {n} (orthogonal Krylov \
         staircase, relative tolerance {:e})",
        an.controllability_rank, an.observability_rank, an.rank_tolerance
    );
    match &an.dc_gain {
        Some(g) if nu > 0 && ny > 0 => {
            println!("DC gain D - C A^-1 B ({ny} x {nu}):");
            for (r, name) in ss.outputs.iter().enumerate() {
                let row: Vec<String> = (0..nu).map(|k| format!("{:.6e}", g[(r, k)])).collect();
                println!("  {name}: {}", row.join(" "));
            }
        }
        Some(_) => println!("DC gain: empty (no inputs or no outputs)"),
        None => println!("DC gain: undefined (A is singular)"),
    }
    if let Some(p) = &args.json {
        let s = json(&compiled.model.name, scene, &how, &ss, &an);
        write_whole(p, s.as_bytes())?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(p) = &args.npz {
        let bytes = npz(&ss).map_err(|e| {
            Failure(format!(
                "{}: error: cannot build the .npz: {e}",
                p.display()
            ))
        })?;
        write_whole(p, &bytes)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bgdsl_runtime::{LinearScene, Scene};

    fn root() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    /// Every model file of models/, compiled.
    fn models() -> Vec<(String, bgdsl_codegen::Compiled)> {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("models"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "bg"))
            .collect();
        paths.sort();
        paths
            .into_iter()
            .map(|p| {
                let text = std::fs::read_to_string(&p).unwrap();
                let c = bgdsl_codegen::compile_text(&text).unwrap();
                (p.display().to_string(), c)
            })
            .collect()
    }

    fn max_abs(m: &DMatrix<f64>) -> f64 {
        m.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    }

    /// max |got - want| / max |want| (CONVENTIONS §6), or the absolute difference when want is 0.
    fn rel(got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
        assert_eq!(got.shape(), want.shape());
        max_abs(&(got - want)) / max_abs(want).max(f64::MIN_POSITIVE)
    }

    /// A deterministic, non-trivial point of a scene.
    fn point(eq: &SceneEquations) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = eq
            .states
            .iter()
            .enumerate()
            .map(|(i, s)| s.initial + 0.3 * ((i + 1) as f64).sin())
            .collect();
        let u: Vec<f64> = (0..eq.inputs.len())
            .map(|k| 0.5 * ((k + 1) as f64).cos())
            .collect();
        (x, u)
    }

    #[test]
    fn linear_scenes_a_and_b_equal_the_twins_assembled_matrices() {
        let mut checked = 0;
        for (path, c) in models() {
            for eq in c.scenes.iter().filter(|s| s.linear && s.autonomous) {
                let twin = LinearScene::dense(Scene::new(eq.clone())).unwrap();
                let (n, nu) = (eq.states.len(), eq.inputs.len());
                // At a random point: the coefficients of a linear scene do not depend on it.
                let (x, u) = point(eq);
                let ss = state_space(eq, 0.7, &x, &u);
                let ea = rel(&ss.a, &twin.a_dense());
                assert!(ea <= 1e-12, "{path} {}: A differs by {ea:e}", eq.scene);
                if nu > 0 {
                    let eb = rel(&ss.b, twin.b());
                    assert!(eb <= 1e-12, "{path} {}: B differs by {eb:e}", eq.scene);
                }
                // The affine term: f(x, u) = A x + B u + c with the twin's c.
                let f = &twin.a_dense() * DVector::from_column_slice(&x)
                    + twin.b() * DVector::from_column_slice(&u)
                    + twin.c();
                let scale = f.amax().max(f64::MIN_POSITIVE);
                assert!((&ss.f0 - &f).amax() <= 1e-12 * scale.max(1.0), "{path}");
                assert_eq!(ss.a.shape(), (n, n));
                checked += 1;
            }
        }
        assert!(checked >= 20, "only {checked} linear scenes checked");
    }

    /// Central differences of the twin's derivative and outputs at the point.
    fn central(
        scene: &Scene,
        x: &[f64],
        u: &[f64],
        t: f64,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let (n, nu, ny) = (scene.n_states(), scene.n_inputs(), scene.n_outputs());
        let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, nu));
        let (mut c, mut d) = (DMatrix::zeros(ny, n), DMatrix::zeros(ny, nu));
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        let (mut yp, mut ym) = (vec![0.0; ny], vec![0.0; ny]);
        for j in 0..n + nu {
            let (mut xp, mut xm, mut up, mut um) = (x.to_vec(), x.to_vec(), u.to_vec(), u.to_vec());
            let h = if j < n {
                let h = 1e-6 * x[j].abs().max(1.0);
                xp[j] += h;
                xm[j] -= h;
                h
            } else {
                let h = 1e-6 * u[j - n].abs().max(1.0);
                up[j - n] += h;
                um[j - n] -= h;
                h
            };
            scene.derivative(t, &xp, &up, &mut fp);
            scene.derivative(t, &xm, &um, &mut fm);
            scene.outputs(t, &xp, &up, &mut yp);
            scene.outputs(t, &xm, &um, &mut ym);
            for i in 0..n {
                let v = (fp[i] - fm[i]) / (2.0 * h);
                if j < n {
                    a[(i, j)] = v
                } else {
                    b[(i, j - n)] = v
                }
            }
            for i in 0..ny {
                let v = (yp[i] - ym[i]) / (2.0 * h);
                if j < n {
                    c[(i, j)] = v
                } else {
                    d[(i, j - n)] = v
                }
            }
        }
        (a, b, c, d)
    }

    #[test]
    fn nonlinear_scenes_jacobians_equal_central_differences() {
        let mut checked = 0;
        for (path, c) in models() {
            for eq in c.scenes.iter().filter(|s| !s.linear) {
                let scene = Scene::new(eq.clone());
                let (x, u) = point(eq);
                let ss = state_space(eq, 0.3, &x, &u);
                let (a, b, cm, d) = central(&scene, &x, &u, 0.3);
                for (name, got, want) in [
                    ("A", &ss.a, &a),
                    ("B", &ss.b, &b),
                    ("C", &ss.c, &cm),
                    ("D", &ss.d, &d),
                ] {
                    if want.is_empty() || max_abs(want) == 0.0 {
                        assert!(max_abs(got) <= 1e-9, "{path} {} {name}", eq.scene);
                        continue;
                    }
                    let e = rel(got, want);
                    assert!(
                        e <= 1e-6,
                        "{path} {}: {name} differs from central differences by {e:e}",
                        eq.scene
                    );
                }
                checked += 1;
            }
        }
        assert!(checked >= 3, "only {checked} nonlinear scenes checked");
    }

    #[test]
    fn affine_outputs_c_and_d_equal_differences_of_the_outputs() {
        // For an affine output y = C x + D u + e, y(e_j) - y(0) is column j exactly (up to
        // rounding): an independent evaluation by the twin's interpreter. The driven pad's
        // outputs (r4.ux, r4.uy) are all affine, with inputs (so D too); case3_damped's are
        // the pad's displacements and `energy`, its one quadratic output.
        for (file, scene, quadratic) in [
            ("models/fingertip_driven.bg", "driven", 0),
            ("models/fingertip.bg", "case3_damped", 1),
        ] {
            affine_outputs_match_differences(file, scene, quadratic);
        }
    }

    fn affine_outputs_match_differences(file: &str, scene_name: &str, quadratic: usize) {
        let text = std::fs::read_to_string(root().join(file)).unwrap();
        let c = bgdsl_codegen::compile_text(&text).unwrap();
        let eq = c.scene(scene_name).unwrap();
        let scene = Scene::new(eq.clone());
        let (n, nu, ny) = (scene.n_states(), scene.n_inputs(), scene.n_outputs());
        let ss = state_space(eq, 0.0, &vec![0.0; n], &vec![0.0; nu]);
        let mut y0 = vec![0.0; ny];
        scene.outputs(0.0, &vec![0.0; n], &vec![0.0; nu], &mut y0);
        let mut y = vec![0.0; ny];
        let mut affine_rows = 0;
        for (r, name) in ss.outputs.iter().enumerate() {
            if !ss.affine_outputs[r] {
                assert_eq!(name, "energy");
                continue;
            }
            affine_rows += 1;
            for j in 0..n + nu {
                let (mut x, mut u) = (vec![0.0; n], vec![0.0; nu]);
                if j < n {
                    x[j] = 1.0
                } else {
                    u[j - n] = 1.0
                }
                scene.outputs(0.0, &x, &u, &mut y);
                let want = y[r] - y0[r];
                let got = if j < n {
                    ss.c[(r, j)]
                } else {
                    ss.d[(r, j - n)]
                };
                assert!(
                    (got - want).abs() <= 1e-14,
                    "{name} column {j}: {got} vs {want}"
                );
            }
        }
        assert_eq!(affine_rows, ny - quadratic, "{file} {scene_name}");
    }

    #[test]
    fn damped_pad_poles_and_the_mass_spring_damper_analysis() {
        let text = std::fs::read_to_string(root().join("models/fingertip.bg")).unwrap();
        let c = bgdsl_codegen::compile_text(&text).unwrap();
        let eq = c.scene("case3_damped").unwrap();
        let ss = state_space(eq, 0.0, &vec![0.0; 56], &[]);
        let an = analyse(&ss);
        // docs/STABILITY.md: real, from -999.957 to -0.0432629 1/s.
        let (fast, slow) = (an.poles[0], an.poles[55]);
        assert!((fast.0 + 999.957).abs() <= 1e-6 * 999.957, "{fast:?}");
        assert!((slow.0 + 0.0432629).abs() <= 1e-6 * 0.0432629, "{slow:?}");
        assert!(an.poles.iter().all(|p| p.1 == 0.0));
        assert_eq!(an.controllability_rank, 0); // no inputs
        // m q'' + c q' + k q = F with m = 2, k = 50, c = 3: poles (-3 ± sqrt(9 - 400)) / 4,
        // controllable and observable from the force to spring.q, DC gain 1 / k.
        let text = std::fs::read_to_string(root().join("models/mass_spring_damper.bg")).unwrap();
        let c = bgdsl_codegen::compile_text(&text).unwrap();
        let eq = c.scene("driven").unwrap();
        let ss = state_space(eq, 0.0, &[0.0, 0.0], &[0.0]);
        let an = analyse(&ss);
        let im = (400.0f64 - 9.0).sqrt() / 4.0;
        for p in &an.poles {
            assert!(
                (p.0 + 0.75).abs() < 1e-12 && (p.1.abs() - im).abs() < 1e-12,
                "{p:?}"
            );
        }
        assert_eq!((an.controllability_rank, an.observability_rank), (2, 2));
        let q = ss.outputs.iter().position(|o| o == "spring.q").unwrap();
        let g = an.dc_gain.unwrap()[(q, 0)];
        assert!((g - 1.0 / 50.0).abs() < 1e-15, "{g}");
        assert!(an.stiffness_ratio.is_some_and(|r| (r - 1.0).abs() < 1e-12));
    }

    #[test]
    fn npy_files_follow_the_documented_layout() {
        let bytes = npy_f64(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.5]);
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
        assert!(header.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(header.ends_with('\n'));
        let data: Vec<f64> = bytes[10 + hlen..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(data, [1.0, 2.0, 3.0, 4.0, 5.0, 6.5]);
        let s = npy_str(&["ab".into(), "K[r4.y]".into()]);
        let hlen = u16::from_le_bytes([s[8], s[9]]) as usize;
        assert!(
            std::str::from_utf8(&s[10..10 + hlen])
                .unwrap()
                .contains("'<U7'")
        );
        assert_eq!(s.len() - 10 - hlen, 2 * 7 * 4);
    }

    #[test]
    fn bad_input_and_state_files_are_located_errors() {
        let names = vec!["force".to_string()];
        let e = parse_inputs("m.bg", &["forse=1".into()], &names).unwrap_err();
        assert!(
            e.0.contains("no input `forse`") && e.0.contains("force"),
            "{}",
            e.0
        );
        let e = parse_inputs("m.bg", &["force=abc".into()], &names).unwrap_err();
        assert!(e.0.contains("not a finite number"), "{}", e.0);
        assert_eq!(
            parse_inputs("m.bg", &["force=2.5".into()], &names).unwrap(),
            [2.5]
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.csv");
        std::fs::write(&p, "state,value\nmass.p,1.0\nmass.p,2.0\n").unwrap();
        let states = vec!["mass.p".to_string(), "spring.q".to_string()];
        let e = read_state_csv(&p, &states).unwrap_err();
        assert!(
            e.0.contains(":3: error: state `mass.p` is given twice"),
            "{}",
            e.0
        );
        std::fs::write(&p, "mass.p,1.0\n").unwrap();
        let e = read_state_csv(&p, &states).unwrap_err();
        assert!(
            e.0.contains("missing states") && e.0.contains("spring.q"),
            "{}",
            e.0
        );
        std::fs::write(&p, "spring.q,0.25\nmass.p,-1\n").unwrap();
        assert_eq!(read_state_csv(&p, &states).unwrap(), [-1.0, 0.25]);
    }
}
