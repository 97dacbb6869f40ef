//! What `bgsim report` runs: the work-precision part of CONVENTIONS §5's report (issue "Error
//! against run time"), written to DIR; with `--check`, regenerated into a temporary directory and compared
//! against the `## Work-precision` section of docs/PERFORMANCE.md.
//!
//! For every scene of [`SCENES`], every method that applies runs over a sweep of its accuracy
//! parameter (adaptive methods: `rtol` with the library's per-state atol rule; fixed-step
//! methods: steps `dt_out / 2^k` within their stability limit) on both engines: the generated
//! simulator compiled into bgsim and the run-time twin loaded from the model file. Each run is
//! measured against a reference computed another way ([`reference`]) and timed as CONVENTIONS §6
//! asks: one warm-up run, then the median of enough runs to fill a time budget (at least a
//! minimum count), `black_box` on inputs and outputs, set-up (workspace allocation, atol rule)
//! included. The results go to `work_precision.csv`, one log-log figure per scene and
//! `work_precision.md` ([`render`]); a full run also rewrites the docs section and figure, and
//! runs the stability study of docs/STABILITY.md ([`crate::stability_doc`]) and the extreme
//! cases of its section 8 ([`extremes`]).

pub mod extremes;
mod reference;
mod render;
mod single;

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options, Stats, Workspace, integrate};

use crate::Failure;
use crate::common::{default_atol, median, outputs_of, workspace_root};
use crate::engines;
use crate::output::write_text as write;
use crate::run::workspace;
use reference::Reference;

/// The scenes of the report: the paper's five cases and two textbook models (one linear, one
/// nonlinear and time-dependent).
pub const SCENES: [(&str, &str); 7] = [
    ("fingertip", "case1"),
    ("fingertip", "case3_undamped"),
    ("fingertip", "case3_damped"),
    ("fingertip", "case4"),
    ("fingertip", "case5"),
    ("mass_spring_damper", "nominal"),
    ("duffing", "nominal"),
];

/// The error a table row must reach.
pub const TARGET_ERROR: f64 = 1e-6;

/// What to sweep and how long to time.
pub struct Config {
    pub scenes: Vec<(&'static str, &'static str)>,
    pub rtols: Vec<f64>,
    /// Fixed-step methods step at `dt_out / 2^k` for these `k`.
    pub halvings: Vec<u32>,
    /// Time each contender should fill with timed runs.
    pub budget: Duration,
    pub min_runs: usize,
    pub max_runs: usize,
    /// An adaptive method's sweep stops after the first parameter whose run takes more steps
    /// (accepted and rejected) than this: the report has to fit in a few minutes, and a rule
    /// on work rather than on time keeps the rows the same from run to run (`--check`).
    pub max_adaptive_steps: usize,
    /// Fixed-step sweeps skip steps that would take more than this many steps over the horizon.
    pub max_fixed_steps: f64,
}

impl Config {
    /// The full report.
    pub fn full() -> Self {
        Config {
            scenes: SCENES.to_vec(),
            rtols: (3..=10).map(|k| 10f64.powi(-k)).collect(),
            halvings: (0..=7).collect(),
            budget: Duration::from_millis(50),
            min_runs: 5,
            max_runs: 1000,
            max_adaptive_steps: 4000,
            max_fixed_steps: 2.0e5,
        }
    }

    /// A reduced run for tests: case1 only, two tolerances, two steps, three runs.
    pub fn quick() -> Self {
        Config {
            scenes: vec![SCENES[0]],
            rtols: vec![1e-4, 1e-8],
            halvings: vec![0, 1],
            budget: Duration::from_millis(2),
            min_runs: 3,
            max_runs: 3,
            max_adaptive_steps: 4000,
            max_fixed_steps: 2.0e4,
        }
    }
}

/// Which simulator ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineKind {
    Generated,
    Runtime,
}

impl EngineKind {
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Generated => "generated",
            EngineKind::Runtime => "runtime",
        }
    }
}

/// A method's accuracy parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    Rtol(f64),
    Step(f64),
}

impl Param {
    pub fn kind(self) -> &'static str {
        match self {
            Param::Rtol(_) => "rtol",
            Param::Step(_) => "h",
        }
    }
    pub fn value(self) -> f64 {
        match self {
            Param::Rtol(v) | Param::Step(v) => v,
        }
    }
    /// As the tables show it: `rtol 1e-6`, `h 0.05`.
    pub fn text(self) -> String {
        match self {
            Param::Rtol(r) => format!("rtol {r:.0e}"),
            Param::Step(h) => format!("h {h}"),
        }
    }
}

/// The generated engine's row a table shows for `method`: the loosest parameter reaching
/// [`TARGET_ERROR`] (rows are in sweep order, loosest first), else the smallest error.
pub fn chosen_row(rows: &[Row], method: Method) -> Option<&Row> {
    let gen_rows = rows
        .iter()
        .filter(|row| row.method == method && row.engine == EngineKind::Generated);
    gen_rows
        .clone()
        .find(|row| row.error <= TARGET_ERROR)
        .or_else(|| gen_rows.min_by(|a, b| a.error.total_cmp(&b.error)))
}

/// One timed run.
pub struct Row {
    pub model: &'static str,
    pub scene: &'static str,
    pub engine: EngineKind,
    pub method: Method,
    pub param: Param,
    pub error: f64,
    pub final_error: f64,
    pub seconds: f64,
    pub runs: usize,
    pub stats: Stats,
}

/// A method (or one parameter of it) left out of a scene, and why.
pub struct Skip {
    pub method: Method,
    pub reason: String,
}

/// Everything measured on one scene.
pub struct SceneReport {
    pub model: &'static str,
    pub scene: &'static str,
    pub n_states: usize,
    pub reference_note: String,
    pub rows: Vec<Row>,
    pub skips: Vec<Skip>,
    /// The scene generated in `f32`, where bgsim has it (the fingertip's).
    pub single: Vec<single::SingleRow>,
}

pub fn run(out: &Path, check: bool, quick: bool, extremes: bool) -> Result<(), Failure> {
    let root = workspace_root();
    if extremes {
        // Only the extreme-cases section of docs/STABILITY.md: deterministic, under a second.
        return extremes::update(&root, check).map_err(located);
    }
    let cfg = if quick {
        Config::quick()
    } else {
        Config::full()
    };
    if check {
        let tmp = std::env::temp_dir().join(format!("bgsim-report-check-{}", std::process::id()));
        let reports = write_report(&tmp, &cfg)?;
        let doc = root.join("docs/PERFORMANCE.md");
        let text = std::fs::read_to_string(&doc)
            .map_err(|e| Failure(format!("{}: error: cannot read: {e}", doc.display())))?;
        let fresh = render::docs_section(&reports, &cfg);
        let result = render::compare_sections(&text, &fresh)
            .map_err(|msg| Failure(format!("{}: error: {msg}", doc.display())));
        let _ = std::fs::remove_dir_all(&tmp);
        result?;
        eprintln!(
            "{}: the Work-precision section is up to date (methods, parameters, errors)",
            doc.display()
        );
        if !quick {
            extremes::update(&root, true).map_err(located)?;
        }
        let _ = out;
        return Ok(());
    }
    let reports = write_report(out, &cfg)?;
    if !quick {
        let doc = root.join("docs/PERFORMANCE.md");
        render::update_docs(&doc, &render::docs_section(&reports, &cfg))?;
        println!("{}", doc.display());
        let figures = root.join("docs/figures");
        std::fs::create_dir_all(&figures)
            .map_err(|e| Failure(format!("{}: error: cannot create: {e}", figures.display())))?;
        for ext in ["png", "svg"] {
            let from = out.join(format!("work_precision_case1.{ext}"));
            let to = figures.join(format!("work_precision_case1.{ext}"));
            std::fs::copy(&from, &to).map_err(|e| {
                Failure(format!(
                    "{}: error: cannot copy to {}: {e}",
                    from.display(),
                    to.display()
                ))
            })?;
            println!("{}", to.display());
        }
        // The stability study (docs/STABILITY.md and its figures).
        let t = Instant::now();
        crate::stability_doc::write_stability_doc(&root)
            .map_err(|e| Failure(format!("bgsim: error: stability study: {e}")))?;
        eprintln!(
            "report: stability study in {:.1} s",
            t.elapsed().as_secs_f64()
        );
        extremes::update(&root, false).map_err(located)?;
    }
    Ok(())
}

/// An error of the extreme cases as a [`Failure`]: as it is when it already names its place
/// (`PATH: error: ...`), else under `bgsim: error:`.
fn located(e: String) -> Failure {
    if e.contains(": error: ") {
        Failure(e)
    } else {
        Failure(format!("bgsim: error: {e}"))
    }
}

/// Measures every scene and writes DIR's files.
fn write_report(out: &Path, cfg: &Config) -> Result<Vec<SceneReport>, Failure> {
    std::fs::create_dir_all(out)
        .map_err(|e| Failure(format!("{}: error: cannot create: {e}", out.display())))?;
    let start = Instant::now();
    let mut reports = Vec::new();
    for &(model, scene) in &cfg.scenes {
        let t = Instant::now();
        let r = measure_scene(model, scene, cfg)?;
        eprintln!(
            "report: {model}/{scene}: {} runs, {} skips, {:.1} s",
            r.rows.len(),
            r.skips.len(),
            t.elapsed().as_secs_f64()
        );
        let stem = out.join(format!("work_precision_{scene}"));
        for p in render::figure(&r)
            .save_loglog(&stem, (1000, 700))
            .map_err(Failure)?
        {
            println!("{}", p.display());
        }
        reports.push(r);
    }
    let csv = out.join("work_precision.csv");
    write(&csv, &render::csv(&reports))?;
    println!("{}", csv.display());
    let md = out.join("work_precision.md");
    write(&md, &render::markdown(&reports, cfg))?;
    println!("{}", md.display());
    eprintln!("report: done in {:.1} s", start.elapsed().as_secs_f64());
    Ok(reports)
}

/// Both engines of one scene, and its reference.
fn measure_scene(
    model_name: &'static str,
    scene: &'static str,
    cfg: &Config,
) -> Result<SceneReport, Failure> {
    let model = engines::by_name(model_name).ok_or_else(|| {
        Failure(format!(
            "bgsim: error: model `{model_name}` is not compiled into bgsim"
        ))
    })?;
    let compiled = model.scene(scene).ok_or_else(|| {
        Failure(format!(
            "bgsim: error: model `{model_name}` has no compiled scene `{scene}`"
        ))
    })?;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(model.source);
    let label = path.display().to_string();
    let twin_model =
        bgdsl_runtime::RuntimeModel::load(&path).map_err(|e| Failure(e.to_string()))?;
    if twin_model.content_hash() != model.content_hash {
        return Err(Failure(format!(
            "{label}: error: the file changed since bgsim was built (content hash differs from \
             the compiled-in simulator); rebuild bgsim"
        )));
    }
    let twin = twin_model
        .scene(scene)
        .ok_or_else(|| Failure(format!("{label}: error: no scene `{scene}`")))?;
    let generated: &dyn System = compiled.system;
    let runtime: &dyn System = &twin;

    let t_end = compiled.horizon.unwrap_or(10.0);
    let grid = Grid::up_to(0.0, t_end, t_end / 100.0);
    let linear = generated.is_linear() && generated.is_autonomous();
    let reference: Reference = if linear {
        let dense_twin = twin_model
            .scene(scene)
            .and_then(bgdsl_runtime::LinearScene::dense)
            .ok_or_else(|| Failure(format!("{label}: error: scene `{scene}` is not linear")))?;
        reference::exact(&dense_twin, &grid)
    } else {
        reference::tight(runtime, &grid)
    }
    .map_err(|e| Failure(format!("{label}: error: scene `{scene}`: {e}")))?;
    eprintln!("report: {model_name}/{scene}: {}", reference.note);

    let mut rows = Vec::new();
    let mut skips = Vec::new();
    let sweep = Sweep {
        model_name,
        scene,
        engines: [
            (EngineKind::Generated, generated),
            (EngineKind::Runtime, runtime),
        ],
        linear,
        rho: generated.spectral_radius_bound(),
        grid: &grid,
        reference: &reference,
        cfg,
    };
    for method in Method::ALL {
        sweep.method(method, &mut rows, &mut skips);
    }
    let single = if model_name == "fingertip" {
        single::measure(scene, &rows, &reference.outputs, &grid)
    } else {
        Vec::new()
    };
    Ok(SceneReport {
        model: model_name,
        scene,
        n_states: generated.n_states(),
        reference_note: reference.note,
        rows,
        skips,
        single,
    })
}

/// One scene's sweep: both engines, the reference, the configuration.
struct Sweep<'a> {
    model_name: &'static str,
    scene: &'static str,
    engines: [(EngineKind, &'a dyn System); 2],
    linear: bool,
    rho: Option<f64>,
    grid: &'a Grid,
    reference: &'a Reference,
    cfg: &'a Config,
}

impl Sweep<'_> {
    /// Every parameter of `method` on both engines: a row per run, a skip per parameter or
    /// method left out (a parameter one engine cannot do is not kept for the other either).
    fn method(&self, method: Method, rows: &mut Vec<Row>, skips: &mut Vec<Skip>) {
        let Sweep {
            model_name,
            scene,
            linear,
            grid,
            reference,
            cfg,
            ..
        } = *self;
        if method == Method::Exact && !linear {
            skips.push(Skip {
                method,
                reason: "the scene is nonlinear or time-dependent".into(),
            });
            return;
        }
        let params = parameters(method, grid, self.rho, cfg, skips);
        let before = rows.len();
        let mut first_error = None;
        'sweep: for param in params {
            let mut slow = None;
            for (engine, sys) in self.engines {
                match measure(sys, method, param, grid, cfg) {
                    Ok((m, states)) => {
                        let y = outputs_of(sys, grid, states.chunks_exact(sys.n_states()));
                        let (error, final_error) = reference::error(&y, &reference.outputs);
                        eprintln!(
                            "report: {model_name}/{scene} {:<9} {method:<9} {}={:<8.0e} \
                             error {error:.1e}  {:.3e} s ({} runs)",
                            engine.name(),
                            param.kind(),
                            param.value(),
                            m.seconds,
                            m.runs
                        );
                        let steps = m.stats.accepted + m.stats.rejected;
                        if method.is_adaptive() && steps > cfg.max_adaptive_steps {
                            slow = Some(steps);
                        }
                        rows.push(Row {
                            model: model_name,
                            scene,
                            engine,
                            method,
                            param,
                            error,
                            final_error,
                            seconds: m.seconds,
                            runs: m.runs,
                            stats: m.stats,
                        });
                        if let Some(steps) = slow
                            && engine == EngineKind::Runtime
                        {
                            skips.push(Skip {
                                method,
                                reason: format!(
                                    "sweep stopped after {}={:.0e}: {steps} steps, more than {}",
                                    param.kind(),
                                    param.value(),
                                    cfg.max_adaptive_steps
                                ),
                            });
                            break 'sweep;
                        }
                    }
                    Err(e) => {
                        if first_error.is_none() {
                            first_error = Some((param, e));
                        }
                        // A parameter one engine cannot do, the other is not asked either.
                        if engine == EngineKind::Runtime {
                            rows.retain(|r: &Row| !(r.method == method && r.param == param));
                        }
                        continue 'sweep;
                    }
                }
            }
        }
        match first_error {
            Some((_, e)) if rows.len() == before => {
                // A method that does not apply at all needs no note on its steps.
                if matches!(e, bgdsl::integrate::Error::NotApplicable { .. }) {
                    skips.retain(|k| k.method != method);
                }
                skips.push(Skip {
                    method,
                    reason: e.to_string(),
                });
            }
            Some((param, e)) => skips.push(Skip {
                method,
                reason: format!("failed at {}={:.0e}: {e}", param.kind(), param.value()),
            }),
            None => {}
        }
    }
}

/// The sweep of `method`'s parameter on this scene; steps beyond an explicit method's
/// stability limit (or too many to time) are left out with a note.
fn parameters(
    method: Method,
    grid: &Grid,
    rho: Option<f64>,
    cfg: &Config,
    skips: &mut Vec<Skip>,
) -> Vec<Param> {
    if method.is_adaptive() {
        return cfg.rtols.iter().map(|&r| Param::Rtol(r)).collect();
    }
    if method == Method::Exact {
        return vec![Param::Step(grid.dt)];
    }
    let t_end = grid.time(grid.n) - grid.t0;
    let mut out = Vec::new();
    let mut unstable = Vec::new();
    for &k in &cfg.halvings {
        let h = grid.dt / f64::from(1u32 << k);
        if let (Some(c), Some(rho)) = (method.stability_limit(), rho)
            && h * rho >= c
        {
            unstable.push(h);
            continue;
        }
        if t_end / h > cfg.max_fixed_steps {
            continue;
        }
        out.push(Param::Step(h));
    }
    if !unstable.is_empty() {
        let (c, rho) = (method.stability_limit().unwrap_or(0.0), rho.unwrap_or(0.0));
        let limit = c / rho;
        if out.is_empty() {
            // The largest stable steps dt_out / 2^k, as many as the step budget allows.
            let mut h = grid.dt;
            while h >= limit {
                h /= 2.0;
            }
            for _ in 0..3 {
                if t_end / h <= cfg.max_fixed_steps {
                    out.push(Param::Step(h));
                }
                h /= 2.0;
            }
        }
        skips.push(Skip {
            method,
            reason: format!(
                "steps {} left out: above the stability limit {c} / ρ = {limit:.2e} s \
                 (spectral radius bound ρ = {rho:.3e}){}",
                unstable
                    .iter()
                    .map(|h| format!("{h:.0e}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                if out.is_empty() {
                    "; no stable step within the step budget"
                } else {
                    ""
                }
            ),
        });
    }
    out
}

struct Measured {
    seconds: f64,
    runs: usize,
    stats: Stats,
}

/// One complete run as a user makes it: workspace, per-state atol (adaptive methods),
/// integration, every sample's state kept.
fn run_once(
    sys: &dyn System,
    method: Method,
    param: Param,
    grid: &Grid,
) -> Result<(Stats, Vec<f64>), bgdsl::integrate::Error> {
    let sys = black_box(sys);
    let n = sys.n_states();
    let u = vec![0.0; sys.n_inputs()];
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let (rtol, h) = match param {
        Param::Rtol(r) => (r, None),
        Param::Step(h) => (Options::DEFAULT.rtol, Some(h)),
    };
    let atol = method
        .is_adaptive()
        .then(|| default_atol(sys, &x, &u, grid, rtol));
    let opts = Options {
        rtol,
        atol_per_state: atol.as_deref(),
        h,
        max_steps: 1_000_000,
        ..Options::DEFAULT
    };
    let (mut work, mut iwork) = workspace(sys, method);
    let mut states = Vec::with_capacity(n * (grid.n + 1));
    let stats = integrate(
        sys,
        method,
        black_box(grid),
        &opts,
        black_box(&u),
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |_, xs| states.extend_from_slice(xs),
    )?;
    Ok((stats, black_box(states)))
}

/// Warm-up, then the median of enough runs to fill the budget.
fn measure(
    sys: &dyn System,
    method: Method,
    param: Param,
    grid: &Grid,
    cfg: &Config,
) -> Result<(Measured, Vec<f64>), bgdsl::integrate::Error> {
    let t = Instant::now();
    let (stats, states) = run_once(sys, method, param, grid)?;
    let single = t.elapsed();
    let fill = (cfg.budget.as_secs_f64() / single.as_secs_f64().max(1e-9)).ceil() as usize;
    let runs = fill.clamp(cfg.min_runs, cfg.max_runs);
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = Instant::now();
        let r = run_once(sys, method, param, grid);
        times.push(t.elapsed().as_secs_f64());
        drop(black_box(r));
    }
    let seconds = median(&mut times);
    Ok((
        Measured {
            seconds,
            runs,
            stats,
        },
        states,
    ))
}
