//! `bgsim simulate`: one scene, one method, one CSV.
//!
//! Both engines end in the same code: a `&dyn System` driven by `bgdsl::integrate` with a
//! heap workspace, each sample's outputs written as a CSV row. Rows are at `t = k H` for
//! `k = 0 ..= round(T / H)`, `t` computed as the product `k * H` and printed with `{}`
//! (shortest round-trip). Inputs of a scene declared with `input` are held at 0.

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::Path;

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Workspace, integrate};

use crate::engines::{self, CompiledModel};
use crate::{Engine, Failure, SimulateArgs, choose_scene};

/// A scene ready to run, from either engine.
pub struct Prepared<'a> {
    pub system: &'a dyn System,
    pub horizon: Option<f64>,
    pub sample: Option<f64>,
}

/// What to integrate and how.
pub struct Plan {
    pub method: Method,
    pub t_end: Option<f64>,
    pub dt_out: Option<f64>,
    pub dt: Option<f64>,
    pub rtol: f64,
    pub atol: Option<f64>,
}

pub fn run(args: &SimulateArgs) -> Result<(), Failure> {
    let file = args.file.as_str();
    let text = crate::read_model(file)?;
    let hash = bgdsl_codegen::content_hash(&text);
    let plan = Plan {
        method: args.method,
        t_end: args.t_end,
        dt_out: args.dt_out,
        dt: args.dt,
        rtol: args.rtol,
        atol: args.atol,
    };
    let compiled = engines::by_hash(hash);
    let engine = match (args.engine, compiled) {
        (Some(e), _) => e,
        (None, Some(_)) => Engine::Generated,
        (None, None) => Engine::Runtime,
    };
    match engine {
        Engine::Generated => {
            let model = match compiled {
                Some(m) => m,
                None => return Err(not_compiled_in(file, &text, hash)),
            };
            let scene = choose_scene(file, model.name, model.scene_names, args.scene.as_deref())?;
            let prepared = prepare_generated(model, scene, file)?;
            simulate_to_csv(&prepared, &plan, &args.csv, file)
        }
        Engine::Runtime => {
            let rt = bgdsl_runtime::RuntimeModel::from_text(&text).map_err(|d| {
                Failure(bgdsl_codegen::diagnostic::SourceFile::new(file, text.as_str()).render(&d))
            })?;
            let names = rt.scene_names();
            let scene = choose_scene(file, rt.name(), &names, args.scene.as_deref())?;
            let sc = rt
                .scene(scene)
                .ok_or_else(|| Failure(format!("{file}: error: no scene `{scene}`")))?;
            let prepared = Prepared {
                system: &sc,
                horizon: sc.horizon(),
                sample: sc.sample(),
            };
            simulate_to_csv(&prepared, &plan, &args.csv, file)
        }
    }
}

/// The error for `--engine generated` on a file bgsim was not built from.
fn not_compiled_in(file: &str, text: &str, hash: u64) -> Failure {
    let name = bgdsl_codegen::syntax::parse_text(text)
        .ok()
        .map(|m| m.name.name);
    match name.as_deref().and_then(engines::by_name) {
        Some(m) => Failure(format!(
            "{file}: error: stale generated simulator: model `{}` was compiled into bgsim from \
             {} with content hash {:#018x}, but {file} has content hash {hash:#018x}; rebuild \
             bgsim (`cargo build --release -p bgsim`) or use `--engine runtime`",
            m.name, m.source, m.content_hash
        )),
        None => {
            let known: Vec<&str> = engines::MODELS.iter().map(|m| m.name).collect();
            Failure(format!(
                "{file}: error: model `{}` is not compiled into bgsim (compiled in: {}); use \
                 `--engine runtime`",
                name.as_deref().unwrap_or("?"),
                known.join(", ")
            ))
        }
    }
}

pub fn prepare_generated(
    model: &'static CompiledModel,
    scene: &str,
    file: &str,
) -> Result<Prepared<'static>, Failure> {
    let s = model.scene(scene).ok_or_else(|| {
        Failure(format!(
            "{file}: error: scene `{scene}` of model `{}` is not registered in bgsim's engines",
            model.name
        ))
    })?;
    Ok(Prepared {
        system: s.system,
        horizon: s.horizon,
        sample: s.sample,
    })
}

/// Warns about a fixed step the scene cannot take well: beyond an explicit method's stability
/// limit (the run would blow up or be garbage), or, for `trapezoid` and `midpoint` (A-stable,
/// so they never blow up), so long that the fastest modes are not resolved; these two do not
/// damp such modes, so their errors stay in the output. Both use the scene's spectral radius
/// bound.
fn warn_about_step(sys: &dyn System, method: Method, h: f64, file: &str) {
    if method.is_adaptive() {
        return;
    }
    let Some(rho) = sys.spectral_radius_bound() else {
        return;
    };
    if let Some(c) = method.stability_limit()
        && h * rho > c
    {
        eprintln!(
            "{file}: warning: step {h} exceeds the stable limit of `{method}` for this scene \
             (about {:.3e} s = {c} / spectral radius bound {rho:.4e}); use a smaller --dt or a \
             stiff method such as rodas4",
            c / rho
        );
    }
    if matches!(method, Method::Trapezoid | Method::Midpoint) && h * rho > UNRESOLVED {
        eprintln!(
            "{file}: warning: step {h} leaves this scene's fastest modes unresolved with \
             `{method}` (h times the spectral radius bound {rho:.4e} is {:.1}, above \
             {UNRESOLVED}); `{method}` neither damps nor follows them, so expect large errors \
             where they are excited: use --dt below {:.3e} s or an adaptive method such as \
             rodas4",
            h * rho,
            UNRESOLVED / rho
        );
    }
}

/// `h rho` above which `trapezoid` and `midpoint` no longer follow the fastest mode: an
/// oscillation of frequency `w` turns by `2 atan(h w / 2)` a step instead of `h w` (0.43 rad
/// short at `h w = 2`), and a decaying mode's factor `(1 - h r / 2) / (1 + h r / 2)` turns
/// negative past `h r = 2` and tends to -1 (the mode flips sign each step and stays).
const UNRESOLVED: f64 = 2.0;

/// Integrates a prepared scene and writes the CSV.
pub fn simulate_to_csv(
    p: &Prepared<'_>,
    plan: &Plan,
    csv: &Path,
    file: &str,
) -> Result<(), Failure> {
    let sys = p.system;
    let t_end = plan.t_end.or(p.horizon).unwrap_or(10.0);
    let dt_out = plan.dt_out.or(p.sample).unwrap_or(t_end / 100.0);
    if !(dt_out > 0.0 && dt_out.is_finite()) {
        return Err(Failure(format!(
            "{file}: error: the output interval {dt_out} (from t-end {t_end}) must be positive"
        )));
    }
    let grid = Grid::up_to(0.0, t_end, dt_out);
    let n = sys.n_states();
    let u = vec![0.0; sys.n_inputs()];
    let mut x0 = vec![0.0; n];
    sys.initial_state(&mut x0);
    let atol_per_state = match plan.atol {
        None if plan.method.is_adaptive() => Some(default_atol(sys, &x0, &u, &grid, plan.rtol)),
        _ => None,
    };
    let opts = Options {
        rtol: plan.rtol,
        atol: plan.atol.unwrap_or(Options::DEFAULT.atol),
        atol_per_state: atol_per_state.as_deref(),
        h: plan.dt,
        ..Options::DEFAULT
    };

    warn_about_step(sys, plan.method, plan.dt.unwrap_or(dt_out), file);

    let out = File::create(csv)
        .map_err(|e| Failure(format!("{}: error: cannot create: {e}", csv.display())))?;
    let mut w = BufWriter::new(out);
    let mut header = String::from("t");
    for i in 0..sys.n_outputs() {
        header.push(',');
        header.push_str(sys.output_name(i));
    }
    let io_err =
        |e: std::io::Error| Failure(format!("{}: error: cannot write: {e}", csv.display()));
    writeln!(w, "{header}").map_err(io_err)?;

    let progress = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(grid.n as u64 + 1);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} samples {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });

    let mut y = vec![0.0; sys.n_outputs()];
    let mut line = String::new();
    let mut write_error = None;
    let mut k = 0usize;
    let mut x = x0;
    let (mut work, mut iwork) = workspace(sys, plan.method);
    let result = integrate(
        sys,
        plan.method,
        &grid,
        &opts,
        &u,
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |_, xs| {
            // t as k * H exactly, as DESIGN §5 prescribes (the integrator's t is the same).
            let t = grid.time(k);
            k += 1;
            if write_error.is_some() {
                return;
            }
            sys.outputs(t, xs, &u, &mut y);
            line.clear();
            line.push_str(&format!("{t}"));
            for v in &y {
                line.push(',');
                line.push_str(&format!("{v}"));
            }
            if let Err(e) = writeln!(w, "{line}") {
                write_error = Some(e);
            }
            if let Some(b) = &progress {
                b.inc(1);
            }
        },
    );
    if let Some(b) = &progress {
        b.finish_and_clear();
    }
    if let Some(e) = write_error {
        return Err(io_err(e));
    }
    w.flush().map_err(io_err)?;
    match result {
        Ok(_) => Ok(()),
        Err(e) => Err(integration_failure(file, plan.method, &e, csv, k)),
    }
}

fn integration_failure(file: &str, method: Method, e: &Error, csv: &Path, rows: usize) -> Failure {
    Failure(format!(
        "{file}: error: integration with `{method}` failed: {e}\n{}: note: holds the {rows} \
         samples computed before the failure",
        csv.display()
    ))
}

/// Heap workspaces of the sizes the method needs.
pub fn workspace(sys: &dyn System, method: Method) -> (Vec<f64>, Vec<usize>) {
    let n = sys.n_states();
    (
        vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), sys.n_inputs())],
        vec![0; method.index_workspace_len(n)],
    )
}

/// Per-state absolute tolerances, the library's default rule
/// ([`bgdsl::integrate::scaled_atol`]): `atol_i = rtol * max(m_i, 1e-3 * M_kind, 1e-12)` with
/// `m_i` the largest `|x_i|` of a coarse pilot run.
pub fn default_atol(sys: &dyn System, x0: &[f64], u: &[f64], grid: &Grid, rtol: f64) -> Vec<f64> {
    let n = x0.len();
    let mut work =
        vec![
            0.0;
            bgdsl::integrate::scaled_atol_workspace_len(n, sys.jacobian_nnz(), sys.n_inputs())
        ];
    let mut iwork = vec![0; bgdsl::integrate::scaled_atol_index_workspace_len(n)];
    let mut atol = vec![0.0; n];
    bgdsl::integrate::scaled_atol(sys, x0, u, grid, rtol, &mut work, &mut iwork, &mut atol);
    atol
}
