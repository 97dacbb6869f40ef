//! `bgsim simulate`: one scene, one method, one CSV.
//!
//! Both engines end in the same code: the scene wrapped in [`Driven`] (which evaluates the
//! `--input` signals and can stop the integrator from inside), driven by `bgdsl::integrate`
//! through the one function [`integrate_grid`], each sample's outputs written as a CSV row.
//! Rows are at `t = k H` for `k = 0 ..= round(T / H)`, `t` computed as the product `k * H`;
//! numbers are written by [`fmt_f64`] (shortest round-trip). docs/CLI.md is the user's guide
//! to what follows: the checks before a run (grid, tolerances, files) and during it
//! (non-finite outputs, strains, Ctrl-C), each a clear error or warning.
//!
//! The CSV is written to a temporary file next to OUT and renamed over it only when the run
//! succeeds; a failed or interrupted run leaves OUT as it was and keeps its rows, if any, in
//! `OUT.partial`.

use std::io::{IsTerminal, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use bgdsl::System;
use bgdsl::integrate::{ConstraintKind, Error, Grid, Method, Options, Stats};
use bgdsl_codegen::Compiled;
use bgdsl_codegen::equations::SceneEquations;

/// Per-state absolute tolerances, the library's default rule ([`bgdsl::integrate::scaled_atol`]).
pub use bgdsl_studies::common::default_atol;

/// The simulation core shared with the studies (`bgdsl_studies::run`).
pub use bgdsl_studies::run::{MAX_ROWS, check_rtol, integrate_grid, output_grid};

use crate::input::{self, Driven, InputJacobian, Stop};
use crate::strain;
use crate::{Engine, Failure, SimulateArgs, choose_scene};
use bgdsl_studies::engines::{self, CompiledModel};
use bgdsl_studies::output::{AtomicFile, fmt_f64, same_file};

/// Most steps a fixed-step run may take (beyond it, no run ends in reasonable time).
pub const MAX_FIXED_STEPS: f64 = 1e12;

/// A scene ready to run, from either engine.
pub struct Prepared<'a> {
    pub system: &'a dyn System,
    pub horizon: Option<f64>,
    pub sample: Option<f64>,
    /// The scene's analysed model and equations, when at hand: input names and the input
    /// Jacobian for `--input`, mesh geometry for the strain check.
    pub analysed: Option<(&'a Compiled, &'a SceneEquations)>,
}

/// What to integrate and how.
pub struct Plan {
    pub method: Method,
    pub t_end: Option<f64>,
    pub dt_out: Option<f64>,
    pub dt: Option<f64>,
    /// `--h-max`: the largest step of any method.
    pub h_max: Option<f64>,
    pub rtol: f64,
    pub atol: Option<f64>,
    pub max_rows: u64,
    /// `--max-steps`: the adaptive methods' step limit.
    pub max_steps: usize,
    /// The `--input` arguments.
    pub inputs: Vec<String>,
    pub input_hold: bool,
}

impl Plan {
    /// The defaults of `bgsim simulate` with `method`.
    pub fn new(method: Method) -> Self {
        Plan {
            method,
            t_end: None,
            dt_out: None,
            dt: None,
            h_max: None,
            rtol: 1e-6,
            atol: None,
            max_rows: MAX_ROWS,
            max_steps: Options::DEFAULT.max_steps,
            inputs: Vec::new(),
            input_hold: false,
        }
    }
}

pub fn run(args: &SimulateArgs) -> Result<(), Failure> {
    let file = args.file.as_str();
    if same_file(&args.csv, Path::new(file)) {
        return Err(Failure(format!(
            "{}: error: --csv names the model file {file}; writing the CSV there would destroy \
             the model: choose another output file",
            args.csv.display()
        )));
    }
    for i in &args.input {
        if same_file(&args.csv, Path::new(i)) {
            return Err(Failure(format!(
                "{}: error: --csv names the input file {i}; writing the CSV there would \
                 destroy the input: choose another output file",
                args.csv.display()
            )));
        }
    }
    let text = crate::read_model(file)?;
    let hash = bgdsl_codegen::content_hash(&text);
    let plan = Plan {
        method: args.method,
        t_end: args.t_end,
        dt_out: args.dt_out,
        dt: args.dt,
        h_max: args.h_max,
        rtol: args.rtol.unwrap_or(1e-6),
        atol: args.atol,
        max_rows: args.max_rows,
        max_steps: args.max_steps,
        inputs: args.input.clone(),
        input_hold: args.input_hold,
    };
    if !plan.method.is_adaptive() {
        for (given, flag) in [
            (args.rtol.is_some(), "--rtol"),
            (args.atol.is_some(), "--atol"),
        ] {
            if given {
                eprintln!(
                    "{file}: warning: {flag} has no effect on `{}`, a fixed-step method (it \
                     steps at --dt)",
                    plan.method
                );
            }
        }
    } else if args.dt.is_some() {
        eprintln!(
            "{file}: warning: --dt has no effect on `{}`, an adaptive method (it chooses its \
             steps from --rtol and --atol)",
            plan.method
        );
    }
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
            let analysed = crate::compile(file, &text)?;
            let mut prepared = prepare_generated(model, scene, file)?;
            prepared.analysed = analysed.scene(scene).map(|eq| (&analysed, eq));
            eprintln!(
                "{file}: note: engine: generated (model `{}` compiled into bgsim{})",
                model.name,
                if args.engine.is_some() {
                    ""
                } else {
                    ", whose content hash matches the file's"
                }
            );
            simulate_to_csv(&prepared, &plan, &args.csv, file)
        }
        Engine::Runtime => {
            let (rt, scene, sc) = crate::twin_scene(file, &text, args.scene.as_deref())?;
            let scene = scene.as_str();
            let why = if args.engine.is_some() {
                "as asked"
            } else {
                "no simulator compiled into bgsim has the file's content hash"
            };
            eprintln!(
                "{file}: note: engine: runtime (the run-time twin interprets the file; {why})"
            );
            let prepared = Prepared {
                system: &sc,
                horizon: sc.horizon(),
                sample: sc.sample(),
                analysed: rt.compiled().scene(scene).map(|eq| (rt.compiled(), eq)),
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
        Some(m) if same_file(&m.source_path(), Path::new(file)) => Failure(format!(
            "{file}: error: stale generated simulator: model `{}` was compiled into bgsim from \
             this file ({}) with content hash {:#018x}, but the file has changed since (content \
             hash {hash:#018x}); rebuild bgsim (`cargo build --release -p bgsim`) or use \
             `--engine runtime`",
            m.name, m.source, m.content_hash
        )),
        Some(m) => Failure(format!(
            "{file}: error: {file} is not the compiled-in model file: bgsim's generated \
             simulator of model `{}` was compiled from {} (content hash {:#018x}), and {file} \
             (content hash {hash:#018x}) is another text with the same model name, so that \
             simulator would be stale for it; use `--engine runtime` to simulate {file}",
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
        analysed: None,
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

/// Why the sample callback stopped the run.
enum Halt {
    NonFinite { column: String, value: f64, t: f64 },
    Write(std::io::Error),
}

/// Integrates a prepared scene and writes the CSV.
pub fn simulate_to_csv(
    p: &Prepared<'_>,
    plan: &Plan,
    csv: &Path,
    file: &str,
) -> Result<(), Failure> {
    crate::interrupt::install();
    let t_end = plan.t_end.or(p.horizon).unwrap_or(10.0);
    let dt_out = plan.dt_out.or(p.sample).unwrap_or(t_end / 100.0);
    let (grid, grid_note) = output_grid(t_end, dt_out, plan.max_rows, file)?;
    let h = check_run(p, plan, t_end, dt_out, file)?;

    // The scene with its inputs.
    let bound = bind_inputs(p, plan, t_end, file)?;
    let stop = Stop::default();
    let jac_u = p.analysed.map(|(_, eq)| InputJacobian { eq });
    let sys = Driven::new(p.system, bound, jac_u, &stop);
    let sys: &dyn System = &sys;

    let n = sys.n_states();
    let mut x0 = vec![0.0; n];
    sys.initial_state(&mut x0);
    let atol_per_state = match plan.atol {
        None if plan.method.is_adaptive() => {
            Some(default_atol(sys, &x0, &[], &pilot_grid(&grid), plan.rtol))
        }
        _ => None,
    };
    let opts = Options {
        rtol: plan.rtol,
        atol: plan.atol.unwrap_or(Options::DEFAULT.atol),
        atol_per_state: atol_per_state.as_deref(),
        h: plan.dt,
        h_max: plan.h_max,
        max_steps: plan.max_steps,
        ..Options::DEFAULT
    };
    if let Some(note) = &grid_note {
        eprintln!("{note}");
    }
    warn_about_step(sys, plan.method, h, file);
    if crate::interrupt::requested() {
        return Err(interrupted(csv, None, 0));
    }

    let columns = distinct_columns(sys);
    let mut out = AtomicFile::create(csv)?;
    let mut header = String::from("t");
    for &i in &columns {
        header.push(',');
        header.push_str(sys.output_name(i));
    }
    writeln!(out.writer(), "{header}").map_err(|e| write_error(csv, e))?;

    let mut rec = Recorder {
        sys,
        grid: &grid,
        columns,
        progress: progress_bar(grid.n as u64 + 1),
        start: Instant::now(),
        monitor: p.analysed.and_then(|(c, eq)| strain::Monitor::new(c, eq)),
        y: vec![0.0; sys.n_outputs()],
        line: String::new(),
        halt: None,
        rows: 0,
        last_t: None,
    };
    let mut x = x0;
    let result = {
        let w = out.writer();
        integrate_grid(sys, plan.method, &mut x, &grid, &opts, |_, xs| {
            rec.sample(w, xs, &stop)
        })
    };
    finish(rec, result, out, plan.method, csv, file)
}

/// The checks of a run's settings before anything runs: the tolerance, the outputs and the
/// number of fixed steps. Returns the step of fixed-step methods (`--dt`, else dt-out).
fn check_run(
    p: &Prepared<'_>,
    plan: &Plan,
    t_end: f64,
    dt_out: f64,
    file: &str,
) -> Result<f64, Failure> {
    check_rtol(plan.rtol).map_err(|e| Failure(format!("--rtol {}: error: {e}", plan.rtol)))?;
    if p.system.n_outputs() == 0 {
        return Err(Failure(format!(
            "{file}: error: the scene has no outputs, so the CSV would hold only the time: \
             declare some with `output ...;` (e.g. `output energy;`)"
        )));
    }
    let h = plan.dt.unwrap_or(dt_out);
    if !plan.method.is_adaptive() && plan.method != Method::Exact {
        let steps = t_end / h;
        if steps.is_nan() || steps > MAX_FIXED_STEPS {
            return Err(Failure(format!(
                "{file}: error: --dt {} over {} s is {steps:e} steps of `{}`, more than any run \
                 can take ({MAX_FIXED_STEPS:e}): use a larger --dt",
                fmt_f64(h),
                fmt_f64(t_end),
                plan.method
            )));
        }
    }
    Ok(h)
}

/// The `--input` arguments bound to the scene's inputs (warnings printed).
fn bind_inputs(
    p: &Prepared<'_>,
    plan: &Plan,
    t_end: f64,
    file: &str,
) -> Result<input::Bound, Failure> {
    let input_names: Vec<String> = match p.analysed {
        Some((_, eq)) => eq.inputs.iter().map(|i| i.name.clone()).collect(),
        None => (0..p.system.n_inputs()).map(|k| format!("u{k}")).collect(),
    };
    let scene_name = p.analysed.map_or("?", |(_, eq)| eq.scene.as_str());
    let params = p
        .analysed
        .and_then(|(c, eq)| c.model.scenes.iter().find(|s| s.name == eq.scene))
        .map(|s| s.params.clone())
        .unwrap_or_default();
    let bound = input::bind(
        file,
        scene_name,
        &input_names,
        &plan.inputs,
        plan.input_hold,
        t_end,
        &params,
    )?;
    for w in &bound.warnings {
        eprintln!("{w}");
    }
    Ok(bound)
}

/// One column per quantity: an output named twice (a named node in `pad.u`) is written once.
fn distinct_columns(sys: &dyn System) -> Vec<usize> {
    let mut columns: Vec<usize> = Vec::new();
    for i in 0..sys.n_outputs() {
        if !columns
            .iter()
            .any(|&j| sys.output_name(j) == sys.output_name(i))
        {
            columns.push(i);
        }
    }
    columns
}

fn write_error(csv: &Path, e: std::io::Error) -> Failure {
    Failure(format!("{}: error: cannot write: {e}", csv.display()))
}

/// The sample callback's state: the rows written so far, the strain monitor, the progress
/// bar, and why it stopped the run, if it did.
struct Recorder<'a> {
    sys: &'a dyn System,
    grid: &'a Grid,
    columns: Vec<usize>,
    progress: Option<indicatif::ProgressBar>,
    start: Instant,
    monitor: Option<strain::Monitor>,
    y: Vec<f64>,
    line: String,
    halt: Option<Halt>,
    rows: usize,
    last_t: Option<f64>,
}

impl Recorder<'_> {
    /// One output time: its CSV row to `w`, or a request to `stop` on a non-finite output, a
    /// write error or Ctrl-C.
    fn sample(&mut self, w: &mut impl Write, xs: &[f64], stop: &Stop) {
        if self.halt.is_some() || crate::interrupt::requested() {
            stop.requested.set(true);
            return;
        }
        let (sys, y) = (self.sys, &mut self.y);
        // t as k * H exactly, as docs/CLI.md prescribes (the integrator's t is the same).
        let t = self.grid.time(self.rows);
        sys.outputs(t, xs, &[], y);
        if let Some(i) = (0..y.len()).find(|&i| !y[i].is_finite()) {
            self.halt = Some(Halt::NonFinite {
                column: sys.output_name(i).to_string(),
                value: y[i],
                t,
            });
            stop.requested.set(true);
            return;
        }
        let line = &mut self.line;
        line.clear();
        line.push_str(&fmt_f64(t));
        for &i in &self.columns {
            line.push(',');
            line.push_str(&fmt_f64(y[i]));
        }
        line.push('\n');
        if let Err(e) = w.write_all(line.as_bytes()) {
            self.halt = Some(Halt::Write(e));
            stop.requested.set(true);
            return;
        }
        self.rows += 1;
        self.last_t = Some(t);
        if let Some(m) = &mut self.monitor {
            m.observe(t, xs);
        }
        if let Some(b) = &self.progress {
            // Drawn once the run is expected to take more than about a second: projected
            // from the rows done after a quarter of a second.
            if b.is_hidden() {
                let spent = self.start.elapsed();
                let projected = spent.as_secs_f64() * (self.grid.n + 1) as f64 / self.rows as f64;
                if spent > Duration::from_millis(250) && projected > 1.0 {
                    b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                }
            }
            b.inc(1);
        }
    }
}

/// After the run: the CSV committed, or the error (a non-finite output, a write error,
/// Ctrl-C, a failed integration) with the rows kept in `OUT.partial`; the strain warning
/// either way.
fn finish(
    rec: Recorder<'_>,
    result: Result<Stats, Error>,
    out: AtomicFile,
    method: Method,
    csv: &Path,
    file: &str,
) -> Result<(), Failure> {
    if let Some(b) = &rec.progress {
        b.finish_and_clear();
    }
    let (rows, last_t) = (rec.rows, rec.last_t);
    let strain_warning = rec.monitor.as_ref().and_then(|m| m.message(file));
    match rec.halt {
        Some(Halt::Write(e)) => return Err(write_error(csv, e)),
        Some(Halt::NonFinite { column, value, t }) => {
            let kept = keep(out, rows)?;
            let mut msg = format!(
                "{file}: error: output `{column}` is {} at t = {} (row {} of the grid): the \
                 numbers are unusable from there on, so the run was stopped; {} was left \
                 untouched. A parameter or initial value so small or large that the scene's \
                 arithmetic overflows is the usual cause: rescale it",
                fmt_f64(value),
                fmt_f64(t),
                rows + 1,
                csv.display()
            );
            push_partial_note(&mut msg, kept.as_deref(), rows, last_t);
            if let Some(w) = strain_warning {
                msg = format!("{w}\n{msg}");
            }
            return Err(Failure(msg));
        }
        None => {}
    }
    if crate::interrupt::requested() {
        let kept = keep(out, rows)?;
        return Err(interrupted(csv, kept.as_deref().map(|p| (p, last_t)), rows));
    }
    if let Some(w) = &strain_warning {
        eprintln!("{w}");
    }
    match result {
        Ok(_) => out.commit(),
        Err(e) => {
            let kept = keep(out, rows)?;
            let mut msg = format!(
                "{file}: error: integration with `{}` failed: {}; {} was left untouched",
                method,
                failure_reason(rec.sys, e),
                csv.display()
            );
            if let Some(hint) = fixed_step_hint(method, e) {
                msg.push_str(&hint);
            }
            if let Error::MaxSteps { steps, .. } = e {
                msg.push_str(&format!(
                    " (raise --max-steps, now {steps}, or choose a higher-order method: \
                     docs/INTEGRATORS.md)"
                ));
            }
            push_partial_note(&mut msg, kept.as_deref(), rows, last_t);
            Err(Failure(msg))
        }
    }
}

/// For a fixed-step method, the fix of a failure that a shorter step avoids (a contact that
/// closes within one step, a Newton iteration that does not converge, a state that blows up):
/// such a method cannot shorten its step by itself, so the message says to, or to take an
/// adaptive stiff method, whatever the scene suggests otherwise (docs/CONTACT.md).
pub fn fixed_step_hint(method: Method, e: Error) -> Option<String> {
    let shorter = matches!(
        e,
        Error::Inadmissible { .. } | Error::NewtonFailed { .. } | Error::NonFinite { .. }
    );
    (shorter && !method.is_adaptive() && method != Method::Exact).then(|| {
        format!(
            " (`{}` takes fixed steps, which it cannot shorten to avoid this: give a smaller \
             --dt, or use an adaptive stiff method such as rodas4)",
            method.name()
        )
    })
}

/// Why the integration failed, in the scene's names: a state that leaves the model's domain
/// names the element that would invert or the contact that would close, and the fix.
pub fn failure_reason(sys: &dyn System, e: Error) -> String {
    let named = e.named(sys);
    match named.constraint.map(Error::constraint_kind) {
        Some(ConstraintKind::AreaRatio) => {
            format!(
                "{named}: reduce the load, use a smaller max step (--h-max), or refine the mesh"
            )
        }
        Some(ConstraintKind::Gap) => format!(
            "{named}: the contact cannot stop the approach; reduce the load or the approach \
             speed, or stiffen the contact"
        ),
        Some(ConstraintKind::Other) => format!(
            "{named}: the model has no meaning past it; check the loads and parameters that \
             drive it there"
        ),
        None => named.to_string(),
    }
}

fn progress_bar(len: u64) -> Option<indicatif::ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(len),
            indicatif::ProgressDrawTarget::hidden(),
        );
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} rows {elapsed} (about {eta} left)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    })
}

/// Keeps the rows of a failed run in `OUT.partial`, when there are any.
fn keep(out: AtomicFile, rows: usize) -> Result<Option<std::path::PathBuf>, Failure> {
    if rows == 0 {
        return Ok(None);
    }
    out.keep_partial().map(Some)
}

fn push_partial_note(msg: &mut String, kept: Option<&Path>, rows: usize, last_t: Option<f64>) {
    if let Some(p) = kept {
        msg.push_str(&format!(
            "\n{}: note: holds the {} computed before the failure (t = 0 to {}); it is not a \
             complete result",
            p.display(),
            rows_word(rows),
            last_t.map_or_else(|| "0".into(), fmt_f64)
        ));
    }
}

fn interrupted(csv: &Path, kept: Option<(&Path, Option<f64>)>, rows: usize) -> Failure {
    let mut msg = format!(
        "bgsim: interrupted: the run was stopped; {} was left untouched",
        csv.display()
    );
    if let Some((p, last_t)) = kept {
        msg.push_str(&format!(
            "\n{}: note: holds the {} computed before the interrupt, each whole (t = 0 to \
             {}); it is not a complete result",
            p.display(),
            rows_word(rows),
            last_t.map_or_else(|| "0".into(), fmt_f64)
        ));
    }
    Failure(msg)
}

fn rows_word(n: usize) -> String {
    if n == 1 {
        "1 row".into()
    } else {
        format!("{n} rows")
    }
}

/// Most output intervals of the pilot run behind the default tolerances of `simulate`: its
/// scales come from the largest values seen, which a coarser grid over the same horizon finds
/// as well, and its cost must not grow with the output grid (a pilot sampled at 1e-300 s never
/// ends: that was "rodas4 never leaves its pilot run").
const PILOT_INTERVALS: usize = 10_000;

/// The grid of the pilot run: the output grid, or for more than [`PILOT_INTERVALS`] intervals
/// a coarser one over the same horizon.
fn pilot_grid(grid: &Grid) -> Grid {
    if grid.n > PILOT_INTERVALS {
        let every = grid.n.div_ceil(PILOT_INTERVALS);
        Grid::new(grid.t0, grid.dt * every as f64, grid.n / every)
    } else {
        *grid
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pilot_grid_covers_the_horizon_in_at_most_ten_thousand_intervals() {
        // Small grids are the pilot's own, so the default tolerances stay as they were.
        let g = Grid::new(0.0, 0.01, 1000);
        assert_eq!(pilot_grid(&g), g);
        // The largest grid the row limit lets through: 1e7 intervals, sampled 1 in 1000.
        let g = Grid::new(0.0, 1e-6, 10_000_000);
        let p = pilot_grid(&g);
        assert!(p.n <= PILOT_INTERVALS, "{p:?}");
        assert!((p.time(p.n) - g.time(g.n)).abs() <= 1e-12, "{p:?}");
    }

    /// A scene with an element's area ratio, a contact gap and another constraint.
    struct Constrained;
    impl System for Constrained {
        fn n_states(&self) -> usize {
            1
        }
        fn n_inputs(&self) -> usize {
            0
        }
        fn n_outputs(&self) -> usize {
            0
        }
        fn state_name(&self, _i: usize) -> &str {
            "x"
        }
        fn state_kind(&self, _i: usize) -> bgdsl::StateKind {
            bgdsl::StateKind::Displacement
        }
        fn output_name(&self, _i: usize) -> &str {
            ""
        }
        fn initial_state(&self, x0: &mut [f64]) {
            x0[0] = 1.0;
        }
        fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], dx: &mut [f64]) {
            dx[0] = -1.0;
        }
        fn outputs(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64]) {}
        fn energy(&self, _t: f64, _x: &[f64], _u: &[f64]) -> f64 {
            0.0
        }
        fn jacobian_rows(&self) -> &[usize] {
            &[]
        }
        fn jacobian_cols(&self) -> &[usize] {
            &[]
        }
        fn jacobian(&self, _t: f64, _x: &[f64], _u: &[f64], _v: &mut [f64]) {}
        fn n_constraints(&self) -> usize {
            3
        }
        fn constraint_name(&self, k: usize) -> &str {
            ["pad.e17.J", "tip.gap", "valve.opening"][k]
        }
        fn violated_constraint(&self, _t: f64, x: &[f64], _u: &[f64]) -> Option<usize> {
            (x[0].is_nan() || x[0] <= 0.0).then_some(0)
        }
    }

    #[test]
    fn a_fixed_step_method_is_told_to_shorten_its_step() {
        let closes = Error::Inadmissible {
            t: 0.0,
            constraint: 1,
        };
        let newton = Error::NewtonFailed { t: 0.015 };
        for m in [
            Method::Rk4,
            Method::Trapezoid,
            Method::Midpoint,
            Method::Verlet,
        ] {
            for e in [closes, newton] {
                let hint = fixed_step_hint(m, e).expect("a hint");
                assert!(
                    hint.contains("smaller --dt") && hint.contains(m.name()),
                    "{hint}"
                );
            }
        }
        for m in [
            Method::Rodas4,
            Method::Radau5,
            Method::Dopri5,
            Method::Exact,
        ] {
            assert_eq!(fixed_step_hint(m, closes), None);
        }
        let na = Error::NotApplicable {
            method: Method::Verlet,
            reason: "damped",
        };
        assert_eq!(fixed_step_hint(Method::Verlet, na), None);
    }

    #[test]
    fn a_state_leaving_the_domain_is_reported_by_the_constraint_name_with_the_fix() {
        let at = |constraint| Error::Inadmissible {
            t: 0.25,
            constraint,
        };
        assert_eq!(
            failure_reason(&Constrained, at(0)),
            "element pad.e17 would invert (J <= 0) after t = 0.25 (constraint pad.e17.J): \
             reduce the load, use a smaller max step (--h-max), or refine the mesh"
        );
        assert_eq!(
            failure_reason(&Constrained, at(1)),
            "contact tip would close (gap <= 0) after t = 0.25 (constraint tip.gap): the \
             contact cannot stop the approach; reduce the load or the approach speed, or \
             stiffen the contact"
        );
        assert!(
            failure_reason(&Constrained, at(2)).starts_with(
                "state leaves the model's domain after t = 0.25: constraint valve.opening is \
                 violated: "
            ),
            "{}",
            failure_reason(&Constrained, at(2))
        );
        // An index the scene does not have, and other errors, as the library says them.
        assert_eq!(
            failure_reason(&Constrained, at(7)),
            "state leaves the model's domain after t = 0.25: constraint #7 is violated"
        );
        let e = Error::NonFinite { t: 1.0 };
        assert_eq!(failure_reason(&Constrained, e), e.to_string());
        // Through the integrator: x = 1 - t leaves x > 0 at t = 1.
        let mut x = [1.0];
        let grid = Grid::new(0.0, 0.5, 4);
        let e = integrate_grid(
            &Constrained,
            Method::Dopri5,
            &mut x,
            &grid,
            &Options::DEFAULT,
            |_, _| {},
        )
        .unwrap_err();
        let msg = failure_reason(&Constrained, e);
        assert!(
            msg.starts_with("element pad.e17 would invert (J <= 0) after t = 0.99"),
            "{msg}"
        );
    }

    #[test]
    fn rtol_range() {
        assert!(check_rtol(1e-14).is_ok() && check_rtol(0.999).is_ok());
        for bad in [0.0, -1e-6, 1e-15, 1.0, 1e10, f64::NAN, f64::INFINITY] {
            assert!(check_rtol(bad).is_err(), "{bad}");
        }
    }
}
