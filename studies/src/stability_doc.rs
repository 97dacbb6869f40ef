//! The stability study of docs/STABILITY.md, run by `bgsim report` and by `cargo run --release
//! -p bgdsl-studies --bin stability`: loads the scenes of models/stability.bg,
//! models/stability_strain.bg and models/scaling/fingertip_12x4.bg through the run-time twin,
//! prints markdown tables and writes docs/STABILITY.md and docs/figures/stability_*.{png,svg}.
//! Every figure in the document comes from this run.

use crate::common::{LinearExact, default_atol, outputs_of, today};
use crate::plot::loglog::{LogLog, Series};
use crate::stability::{
    LocalError, Run, Spectrum, observed_step_limit, one_step_local_error, output_groups,
    relative_error, run_method, spectral_step_limit,
};
use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options};
use bgdsl_runtime::{LinearScene, RuntimeModel};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Error above which a run that returned `Ok` counts as silently wrong.
const SILENT_TOL: f64 = 1e-3;

/// (model file, scene, what it varies from the baseline).
const SCENES: &[(&str, &str, &str)] = &[
    ("models/stability.bg", "base", "baseline (case3_damped)"),
    ("models/stability.bg", "r_0", "R = 0"),
    ("models/stability.bg", "r_1em3", "R = 1e-3"),
    ("models/stability.bg", "r_1e3", "R = 1e3"),
    ("models/stability.bg", "r_1e5", "R = 1e5"),
    ("models/stability.bg", "e_1", "E = 1"),
    ("models/stability.bg", "e_1e6", "E = 1e6"),
    ("models/stability.bg", "e_1e9", "E = 1e9"),
    ("models/stability.bg", "m_1em6", "m = 1e-6"),
    ("models/stability.bg", "m_1", "m = 1"),
    ("models/stability.bg", "case1", "load 0.01 N (case1)"),
    (
        "models/stability.bg",
        "case1_x100",
        "load 1 N (100 x case1)",
    ),
    (
        "models/stability.bg",
        "base_x100",
        "load 0.1 N (100 x base)",
    ),
    (
        "models/stability_strain.bg",
        "nu_0p3",
        "plane strain, nu = 0.3",
    ),
    (
        "models/stability_strain.bg",
        "nu_0p49",
        "plane strain, nu = 0.49",
    ),
    (
        "models/stability_strain.bg",
        "nu_0p499",
        "plane strain, nu = 0.499",
    ),
    (
        "models/stability_strain.bg",
        "nu_0p4999",
        "plane strain, nu = 0.4999",
    ),
    (
        "models/scaling/fingertip_12x4.bg",
        "case1",
        "mesh 12 x 4 (case1)",
    ),
];

/// Everything the study finds for one scene.
struct SceneResult {
    label: String,
    varied: &'static str,
    n: usize,
    spectrum: Spectrum,
    gershgorin: Option<f64>,
    reference_check: f64,
    static_check: Option<f64>,
    slowest_left: f64,
    limits: Vec<Limit>,
    runs: Vec<Run>,
    /// Reruns of silently wrong adaptive methods at tighter `rtol`.
    sweeps: Sweeps,
    /// One-step local errors of the ESDIRK methods from exact states (scenes of
    /// [`LOCAL_SCENES`] only): method, start time, measurement.
    local: Vec<(Method, f64, LocalError)>,
}

/// Scenes on which the one-step local error of the ESDIRK methods is measured.
const LOCAL_SCENES: &[&str] = &["base", "r_0", "r_1em3"];
/// Start times of the one-step measurements (output samples, so the state is the reference's).
const LOCAL_TIMES: &[usize] = &[10, 50];

/// Step limits of one explicit method.
struct Limit {
    method: Method,
    /// `stability_limit / rho`, `stability_limit / Gershgorin bound`, from the spectrum, observed.
    over_rho: f64,
    over_bound: Option<f64>,
    spectral: Option<f64>,
    observed: Option<f64>,
}

fn g(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_infinite() {
        "inf".into()
    } else if v.is_nan() {
        "NaN".into()
    } else {
        format!("{v:.3e}")
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or("—".into(), g)
}

fn error_name(e: &Error) -> String {
    match *e {
        Error::NonFinite { t } => format!("NonFinite (t = {t:.3})"),
        Error::StepSizeTooSmall { t, .. } => format!("StepSizeTooSmall (t = {t:.3})"),
        Error::SingularMatrix { t } => format!("SingularMatrix (t = {t:.3})"),
        Error::NewtonFailed { t } => format!("NewtonFailed (t = {t:.3})"),
        Error::MaxSteps { t, .. } => format!("MaxSteps (t = {t:.3})"),
        Error::GlobalErrorTooLarge { t, estimate, .. } => {
            format!("GlobalErrorTooLarge (t = {t:.3}, {estimate:.0} tol)")
        }
        Error::NotApplicable { reason, .. } => format!("NotApplicable ({reason})"),
        Error::Inadmissible { t, constraint } => {
            format!("Inadmissible (constraint #{constraint}, t = {t:.3})")
        }
        ref other => format!("{other:?}"),
    }
}

fn study(
    root: &Path,
    file: &str,
    scene_name: &str,
    varied: &'static str,
) -> Result<SceneResult, String> {
    let model = RuntimeModel::load(&root.join(file)).map_err(|e| e.to_string())?;
    let scene = model
        .scene(scene_name)
        .ok_or_else(|| format!("{file}: no scene `{scene_name}`"))?;
    let horizon = scene.horizon().unwrap_or(10.0);
    let lin =
        LinearScene::dense(scene).ok_or_else(|| format!("{file}:{scene_name}: not linear"))?;
    let twin = lin.scene();
    let n = twin.n_states();
    let kinds: Vec<_> = (0..n).map(|i| twin.state_kind(i)).collect();
    let a = lin.a_dense();
    let c = lin.c().clone();
    let spectrum = Spectrum::new(&a, &kinds);
    let gershgorin = lin.spectral_radius_bound();

    let grid = Grid::up_to(0.0, horizon, 0.1);
    let mut x0 = vec![0.0; n];
    twin.initial_state(&mut x0);
    let exact = LinearExact::new(&a, &c, &x0);
    let ref_states = exact.on_grid(&grid);
    let ref_out = outputs_of(twin, &grid, ref_states.iter().map(Vec::as_slice));
    let halves: Vec<Vec<f64>> = (0..=grid.n)
        .map(|k| exact.at_in_halves(grid.time(k)).as_slice().to_vec())
        .collect();
    let groups = output_groups(twin);
    let reference_check = relative_error(
        &groups,
        &ref_out,
        &outputs_of(twin, &grid, halves.iter().map(Vec::as_slice)),
    )
    .worst;

    // The equilibrium, and how far the slowest mode is from it at the horizon.
    let x_star: Vec<f64> = a
        .clone()
        .lu()
        .solve(&(-&c))
        .ok_or("A is singular")?
        .as_slice()
        .to_vec();
    let slowest_left = (-spectrum.min_re * horizon).exp();
    let static_check = (slowest_left < 1e-6).then(|| {
        let fin = outputs_of(twin, &grid, [x_star.as_slice()]);
        let last = vec![ref_out.last().cloned().unwrap_or_default()];
        relative_error(&groups, &last, &fin).worst
    });

    let limits = step_limits(&lin, &spectrum, gershgorin, &x_star);

    let rtol = Options::DEFAULT.rtol;
    let atol = default_atol(twin, &x0, &[], &grid, rtol);
    let (runs, sweeps) = runs_and_sweeps(twin, &x0, &grid, &atol, &ref_out);
    let label = if file.contains("scaling") {
        format!("12x4/{scene_name}")
    } else {
        scene_name.to_string()
    };
    let local = if LOCAL_SCENES.contains(&label.as_str()) {
        let reference = Reference {
            a: &a,
            c: &c,
            grid: &grid,
            states: &ref_states,
        };
        local_errors(twin, &runs, horizon, &reference, rtol, &atol)
    } else {
        Vec::new()
    };
    Ok(SceneResult {
        label,
        varied,
        n,
        spectrum,
        gershgorin,
        reference_check,
        static_check,
        slowest_left,
        limits,
        runs,
        sweeps,
        local,
    })
}

/// The largest stable steps of the explicit methods on one scene (verlet on undamped ones only).
fn step_limits(
    lin: &LinearScene,
    spectrum: &Spectrum,
    gershgorin: Option<f64>,
    x_star: &[f64],
) -> Vec<Limit> {
    let undamped = spectrum.max_re == 0.0;
    let mut limits = Vec::new();
    for method in [Method::Rk4, Method::Dopri5, Method::Verlet] {
        if method == Method::Verlet && !undamped {
            continue;
        }
        let cst = method.stability_limit().expect("explicit");
        let spectral = spectral_step_limit(method, spectrum);
        let observed = match method {
            Method::Rk4 | Method::Verlet => {
                observed_step_limit(lin, method, x_star, spectral.unwrap_or(cst / spectrum.rho))
            }
            _ => None,
        };
        limits.push(Limit {
            method,
            over_rho: cst / spectrum.rho,
            over_bound: gershgorin.map(|b| cst / b),
            spectral,
            observed,
        });
    }
    limits
}

/// The adaptive methods run again at tighter tolerances: each with its `(rtol, run)` pairs.
type Sweeps = Vec<(Method, Vec<(f64, Run)>)>;

/// Every method at the default tolerance, and the silently wrong or stopped adaptive ones again
/// at tighter tolerances.
fn runs_and_sweeps(
    twin: &dyn System,
    x0: &[f64],
    grid: &Grid,
    atol: &[f64],
    ref_out: &[Vec<f64>],
) -> (Vec<Run>, Sweeps) {
    let rtol = Options::DEFAULT.rtol;
    let runs: Vec<Run> = Method::ALL
        .iter()
        .map(|&m| run_method(twin, m, x0, grid, rtol, atol, ref_out))
        .collect();
    // Adaptive methods that were silently off: do tighter tolerances cure it?
    let mut sweeps = Vec::new();
    for run in &runs {
        let stopped = matches!(run.result, Err(Error::GlobalErrorTooLarge { .. }));
        if (run.silent_failure(SILENT_TOL) || stopped) && run.method.is_adaptive() {
            let tighter = [1e-7, 1e-8, 1e-9]
                .iter()
                .map(|&rt| {
                    let atol = default_atol(twin, x0, &[], grid, rt);
                    (
                        rt,
                        run_method(twin, run.method, x0, grid, rt, &atol, ref_out),
                    )
                })
                .collect();
            sweeps.push((run.method, tighter));
        }
    }
    (runs, sweeps)
}

/// The exact solution of one scene on its grid, and the `A`, `c` it comes from.
struct Reference<'a> {
    a: &'a nalgebra::DMatrix<f64>,
    c: &'a nalgebra::DVector<f64>,
    grid: &'a Grid,
    states: &'a [Vec<f64>],
}

/// One-step local errors of the ESDIRK methods from reference states, at the run's mean step,
/// a quarter and four times it.
fn local_errors(
    twin: &dyn System,
    runs: &[Run],
    horizon: f64,
    reference: &Reference,
    rtol: f64,
    atol: &[f64],
) -> Vec<(Method, f64, LocalError)> {
    let mut local = Vec::new();
    for method in [Method::Trbdf2, Method::Esdirk34] {
        let Some(run) = runs.iter().find(|r| r.method == method) else {
            continue;
        };
        let Ok(st) = &run.result else { continue };
        // The run's mean step, and a quarter and four times it.
        let h_run = horizon / st.accepted.max(1) as f64;
        for &k in LOCAL_TIMES {
            for h in [h_run / 4.0, h_run, 4.0 * h_run] {
                if let Some(le) = one_step_local_error(
                    twin,
                    reference.a,
                    reference.c,
                    method,
                    reference.grid.time(k),
                    &reference.states[k],
                    h,
                    rtol,
                    atol,
                ) {
                    local.push((method, reference.grid.time(k), le));
                }
            }
        }
    }
    local
}

fn tables(results: &[SceneResult]) -> String {
    let mut s = String::new();
    spectrum_table(&mut s, results);
    reference_table(&mut s, results);
    limits_table(&mut s, results);
    success_table(&mut s, results);
    cost_table(&mut s, results);
    silent_table(&mut s, results);
    sweep_table(&mut s, results);
    local_table(&mut s, results);
    s
}

/// The spectrum of every scene's A.
fn spectrum_table(w: &mut String, results: &[SceneResult]) {
    let _ = writeln!(w, "## 1. Spectrum of A\n");
    let _ = writeln!(
        w,
        "Eigenvalues from the mechanical block form (roots of `s^2 + (r/m) s + mu`, `mu` the \
         eigenvalues of `K / m`) where A has it, else a Schur decomposition; `Schur dev` is \
         the relative difference of the Schur decomposition's spectral radius. The stiffness \
         ratio is max |Re| / min |Re| (inf when undamped). `bound` is the Gershgorin bound \
         emitted with the scene (`System::spectral_radius_bound`).\n"
    );
    let _ = writeln!(
        w,
        "| scene | varies | n | rho = max abs | min abs | min abs Re | max abs Re | max abs Im | stiffness ratio | bound | bound / rho | Schur dev |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in results {
        let sp = &r.spectrum;
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.label,
            r.varied,
            r.n,
            g(sp.rho),
            g(sp.min_abs),
            g(sp.min_re),
            g(sp.max_re),
            g(sp.max_im),
            g(sp.stiffness_ratio()),
            opt(r.gershgorin),
            opt(r.gershgorin.map(|b| b / sp.rho)),
            if sp.structural {
                g((sp.schur_rho - sp.rho).abs() / sp.rho)
            } else {
                "(Schur)".into()
            },
        );
    }
}

/// How close the reference is to exact.
fn reference_table(w: &mut String, results: &[SceneResult]) {
    let _ = writeln!(w, "\n## 2. The reference\n");
    let _ = writeln!(
        w,
        "Exact solution by `exp([[A, c], [0, 0]] t)`, evaluated afresh at each of the 101 samples \
         (`bgdsl_studies::common::LinearExact`, the work-precision report's too). `t vs t/2`: the same \
         from two exponentials of half the time per sample (worst output column, relative). \
         `static`: the reference at the horizon against the equilibrium `-A^-1 c`, where the \
         slowest mode has decayed below 1e-6 (`e^(-min Re T)` is the part of it left at T).\n"
    );
    let _ = writeln!(w, "| scene | t vs t/2 | e^(-min Re T) | static at T |");
    let _ = writeln!(w, "|---|---|---|---|");
    for r in results {
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} |",
            r.label,
            g(r.reference_check),
            g(r.slowest_left),
            opt(r.static_check)
        );
    }
}

/// The explicit methods' stability limits, predicted and observed.
fn limits_table(w: &mut String, results: &[SceneResult]) {
    let _ = writeln!(w, "\n## 3. Largest stable step of the explicit methods\n");
    let _ = writeln!(
        w,
        "`c / rho` and `c / bound`: `Method::stability_limit()` (rk4 2.785, dopri5 3.3, verlet 2) \
         over the true spectral radius and over the Gershgorin bound. `spectrum`: the largest h \
         with `|R(h lambda)| <= 1` for every eigenvalue, from the method's stability polynomial \
         (for verlet `h omega <= 2`). `observed`: bisection on fixed-step runs of 4000 steps \
         from the equilibrium plus a seeded perturbation of every state, unstable when the \
         deviation grows 1e6-fold or turns non-finite (rk4 on every scene, verlet on undamped \
         ones; dopri5 chooses its own steps). `obs / spectrum` near 1 means the prediction holds.\n"
    );
    let _ = writeln!(
        w,
        "| scene | method | c / rho | c / bound | spectrum | observed | obs / spectrum | obs / (c / rho) |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|");
    for r in results {
        for l in &r.limits {
            let ratio = |d: Option<f64>| match (l.observed, d) {
                (Some(o), Some(d)) => format!("{o_d:.4}", o_d = o / d),
                _ => "—".into(),
            };
            let _ = writeln!(
                w,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                r.label,
                l.method,
                g(l.over_rho),
                opt(l.over_bound),
                opt(l.spectral),
                opt(l.observed),
                ratio(l.spectral),
                ratio(Some(l.over_rho)),
            );
        }
    }
}

/// Each method's error or failure on every scene.
fn success_table(w: &mut String, results: &[SceneResult]) {
    let _ = writeln!(w, "\n## 4. Which methods succeed\n");
    let _ = writeln!(
        w,
        "Every method at its default tolerance (rtol 1e-6, per-state atol from `scaled_atol`), \
         fixed-step methods at their default step (the output interval, 0.1 s), 10 s, 101 \
         samples, on the run-time twin. A cell is the worst relative output error against the \
         reference, or the error the run returned. **Bold**: returned `Ok` with an error above \
         1e-3 (silently wrong).\n"
    );
    let _ = write!(w, "| scene |");
    for m in Method::ALL {
        let _ = write!(w, " {m} |");
    }
    let _ = writeln!(w);
    let _ = writeln!(w, "|---|{}", "---|".repeat(Method::ALL.len()));
    for r in results {
        let _ = write!(w, "| {} |", r.label);
        for run in &r.runs {
            let cell = match &run.result {
                Ok(_) if run.silent_failure(SILENT_TOL) => format!("**{}**", g(run.error.worst)),
                Ok(_) => g(run.error.worst),
                Err(e) => short_error(e),
            };
            let _ = write!(w, " {cell} |");
        }
        let _ = writeln!(w);
    }
}

/// What the successful runs cost.
fn cost_table(w: &mut String, results: &[SceneResult]) {
    let _ = writeln!(w, "\n## 5. Cost of the successful runs\n");
    let _ = writeln!(
        w,
        "Steps attempted (accepted + rejected), derivative evaluations, Jacobian evaluations, LU \
         factorizations and the least wall time of up to 5 repeats (ms; one shared machine, \
         read as ratios).\n"
    );
    let _ = writeln!(
        w,
        "| scene | method | error | worst output | error at T | steps | f-evals | J-evals | LUs | ms |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|---|");
    for r in results {
        for run in &r.runs {
            if let Ok(st) = &run.result {
                let _ = writeln!(
                    w,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.3} |",
                    r.label,
                    run.method,
                    g(run.error.worst),
                    run.error.output,
                    g(run.error.last),
                    st.accepted + st.rejected,
                    st.f_evals,
                    st.jac_evals,
                    st.lu_decomps,
                    run.seconds * 1e3
                );
            }
        }
    }
}

/// The runs that returned `Ok` with a large error.
fn silent_table(w: &mut String, results: &[SceneResult]) {
    let _ = writeln!(w, "\n## 6. Silent failures\n");
    let _ = writeln!(
        w,
        "Runs that returned `Ok` with a worst relative output error above 1e-3. Fixed-step \
         methods have no error control, so a coarse step is the caller's choice; an adaptive \
         method (or `exact`) here missed its tolerance without saying so.\n"
    );
    let mut any = false;
    let _ = writeln!(
        w,
        "| scene | method | kind | error | worst output | error at T | error / rtol | samples | steps |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|");
    for r in results {
        for run in &r.runs {
            if run.silent_failure(SILENT_TOL) {
                any = true;
                let kind = if run.method.is_adaptive() || run.method == Method::Exact {
                    "**adaptive/exact: tolerance not met**"
                } else {
                    "fixed step, no error control"
                };
                let st = run.result.as_ref().expect("ok");
                let _ = writeln!(
                    w,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    r.label,
                    run.method,
                    kind,
                    g(run.error.worst),
                    run.error.output,
                    g(run.error.last),
                    g(run.error.worst / Options::DEFAULT.rtol),
                    run.samples,
                    st.accepted + st.rejected
                );
            }
        }
    }
    if !any {
        let _ = writeln!(w, "| none | | | | | | | | |");
    }
}

/// The silently wrong or stopped adaptive runs at tighter tolerances.
fn sweep_table(w: &mut String, results: &[SceneResult]) {
    let _ = writeln!(w, "\n### Adaptive methods at tighter tolerances\n");
    let _ = writeln!(
        w,
        "Each silently wrong adaptive run, and each that stopped with `GlobalErrorTooLarge`, \
         again at rtol 1e-7, 1e-8 and 1e-9 (atol rescaled by `scaled_atol`): an error that \
         falls with the tolerance is the global error of a local error control accumulating \
         over many steps, not a broken step. trbdf2 works to tightened tolerances \
         (`Method::tolerance_scale`) so that its global error follows rtol, and its limit on \
         its global error estimate is 1e3 tolerances at every rtol, so a scene that \
         accumulates stops at every rtol.\n"
    );
    let _ = writeln!(
        w,
        "| scene | method | rtol | result | error | worst output | steps |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|");
    let mut swept = false;
    for r in results {
        for (m, rows) in &r.sweeps {
            let base = r.runs.iter().find(|run| run.method == *m).expect("ran");
            for (rt, run) in std::iter::once((Options::DEFAULT.rtol, base))
                .chain(rows.iter().map(|(a, b)| (*a, b)))
            {
                swept = true;
                let (res, steps) = match &run.result {
                    Ok(st) => ("Ok".to_string(), (st.accepted + st.rejected).to_string()),
                    Err(e) => (error_name(e), "—".into()),
                };
                let _ = writeln!(
                    w,
                    "| {} | {} | {} | {} | {} | {} | {} |",
                    r.label,
                    m,
                    g(rt),
                    res,
                    g(run.error.worst),
                    run.error.output,
                    steps
                );
            }
        }
    }
    if !swept {
        let _ = writeln!(w, "| none | | | | | | |");
    }
}

/// The ESDIRK methods' error estimates against their true local errors.
fn local_table(w: &mut String, results: &[SceneResult]) {
    let _ = writeln!(w, "\n### Local error estimates of the ESDIRK methods\n");
    let _ = writeln!(
        w,
        "One step of `h` from the reference state at `t0` (rtol 1e-6, the runs' atol): the \
         method's own error estimate (what its step control compares with 1, found by \
         bisection on the tolerance over one-step runs) against the step's true local error \
         (against `exp(A h)`), both in the weighted RMS norm of the step control. `h` is the \
         run's mean step `T / accepted steps`, a quarter and four times it. A ratio near 1 \
         means the estimate measures the local error of the solution the method propagates \
         (trbdf2); esdirk34 propagates its third-order solution and estimates the error of the \
         embedded second-order one, so its ratio is small.\n"
    );
    let _ = writeln!(
        w,
        "| scene | method | t0 | h | estimated | true | true / estimated |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|");
    for r in results {
        for (m, t0, le) in &r.local {
            let _ = writeln!(
                w,
                "| {} | {} | {} | {} | {} | {} | {:.3} |",
                r.label,
                m,
                t0,
                g(le.h),
                g(le.estimated),
                g(le.actual),
                le.actual / le.estimated
            );
        }
    }
}

/// The study's findings, in words around figures taken from the results.
fn findings(results: &[SceneResult]) -> String {
    let mut s = String::from("## Findings\n\n");
    let w = &mut s;
    let mut adaptive = Vec::new();
    let mut blown = Vec::new();
    let mut stopped = Vec::new();
    for r in results {
        for run in &r.runs {
            if let Err(Error::GlobalErrorTooLarge { t, estimate, .. }) = run.result {
                stopped.push(format!(
                    "{} on `{}` (at t = {t:.2} s, estimate {} tolerances; {} off up to there)",
                    run.method,
                    r.label,
                    g(estimate),
                    g(run.error.worst)
                ));
            }
        }
    }
    for r in results {
        for run in &r.runs {
            if !run.silent_failure(SILENT_TOL) {
                continue;
            }
            if run.method.is_adaptive() || run.method == Method::Exact {
                adaptive.push(format!(
                    "{} on `{}` ({} off by {})",
                    run.method,
                    r.label,
                    run.error.output,
                    g(run.error.worst)
                ));
            } else if run.method.stability_limit().is_some() && run.error.worst > 1.0 {
                blown.push(format!("{} on `{}`", run.method, r.label));
            }
        }
    }
    let _ = writeln!(
        w,
        "- Adaptive methods (and `exact`) that returned `Ok` more than 1e-3 off the reference: {}. \
         See the tolerance table in §6 for whether a tighter rtol cures each.",
        if adaptive.is_empty() {
            "none".to_string()
        } else {
            adaptive.join("; ")
        }
    );
    let _ = writeln!(
        w,
        "- Adaptive runs that stopped with `GlobalErrorTooLarge` (the propagated local error \
         estimates of trbdf2 exceeded 1e3 tolerances at rtol 1e-6: local errors accumulating \
         over many oscillation periods; the trbdf2 estimate of one step agrees with the true \
         local error, §6): {}.",
        if stopped.is_empty() {
            "none".to_string()
        } else {
            stopped.join("; ")
        }
    );
    let _ = writeln!(
        w,
        "- Explicit fixed-step runs past their stability limit that returned `Ok` with a \
         blown-up but still finite state (the integrators only flag non-finite states): {}.",
        if blown.is_empty() {
            "none".to_string()
        } else {
            blown.join("; ")
        }
    );
    let exact_worst = results
        .iter()
        .filter_map(|r| r.runs.iter().find(|run| run.method == Method::Exact))
        .fold(0.0f64, |m, run| m.max(run.error.worst));
    let ref_worst = results.iter().fold(0.0f64, |m, r| m.max(r.reference_check));
    let _ = writeln!(
        w,
        "- `exact` agrees with the matrix-exponential reference to {} at worst; the reference \
         agrees with itself from exponentials of half the time to {}.",
        g(exact_worst),
        g(ref_worst)
    );
    let worst_bound = results
        .iter()
        .filter_map(|r| r.gershgorin.map(|b| (b / r.spectrum.rho, &r.label)))
        .fold((0.0f64, String::new()), |m, (q, l)| {
            if q > m.0 { (q, l.clone()) } else { m }
        });
    let least_bound = results
        .iter()
        .filter_map(|r| r.gershgorin.map(|b| b / r.spectrum.rho))
        .fold(f64::INFINITY, f64::min);
    let _ = writeln!(
        w,
        "- The Gershgorin bound over the spectral radius is at least {:.4} on every scene; it \
         overestimates the radius by up to {} (`{}`): rows of `A` mix stiffness (N/m) and inverse mass (1/kg), so when `E / m` is \
         large the bound grows like `K` while the radius grows like `sqrt(K / m)`; a step limit \
         taken from the bound is safe but can be that much too small.",
        least_bound,
        g(worst_bound.0),
        worst_bound.1
    );
    let mut dopri = (f64::INFINITY, String::new());
    let mut rk4 = (0.0f64, 1.0f64);
    for r in results {
        for l in &r.limits {
            if let Some(sp) = l.spectral
                && l.method == Method::Dopri5
                && sp / l.over_rho < dopri.0
            {
                dopri = (sp / l.over_rho, r.label.clone());
            }
            if let (Some(o), Some(sp)) = (l.observed, l.spectral) {
                let q = o / sp;
                rk4 = (rk4.0.max(q), rk4.1.min(q));
            }
        }
    }
    let _ = writeln!(
        w,
        "- Bisection confirms the limits computed from the spectrum and the stability \
         polynomials: observed / predicted lies in [{:.4}, {:.4}]. `stability_limit / rho` \
         holds on the negative real axis (damped, overdamped scenes) but not for dopri5 near \
         the imaginary axis: its true limit is {:.3} of `3.3 / rho` on `{}` (there dopri5 is stable \
         only up to |h lambda| = {:.3}).",
        rk4.1,
        rk4.0,
        dopri.0,
        dopri.1,
        dopri.0 * Method::Dopri5.stability_limit().unwrap_or(0.0)
    );
    s
}

fn short_error(e: &Error) -> String {
    match e {
        Error::NotApplicable { .. } => "n/a".into(),
        other => error_name(other),
    }
}

fn figures(root: &Path, results: &[SceneResult]) -> Result<Vec<String>, String> {
    let dir = root.join("docs/figures");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let mut series = Vec::new();
    for (i, m) in Method::ALL.iter().enumerate() {
        if !m.is_adaptive() {
            continue;
        }
        let points = results
            .iter()
            .filter_map(|r| {
                let run = &r.runs[i];
                run.result
                    .as_ref()
                    .ok()
                    .map(|st| (r.spectrum.rho, (st.accepted + st.rejected) as f64))
            })
            .collect();
        series.push(Series {
            label: m.name().into(),
            points,
            line: false,
        });
    }
    LogLog {
        title: "Steps over 10 s against the spectral radius (successful runs)".into(),
        x_label: "spectral radius of A (1/s)".into(),
        y_label: "steps attempted".into(),
        series,
    }
    .save(&dir.join("stability_steps"))?;

    let mut observed = Vec::new();
    let mut predicted = Vec::new();
    for r in results {
        if let Some(l) = r.limits.iter().find(|l| l.method == Method::Rk4) {
            predicted.push((r.spectrum.rho, l.over_rho));
            if let Some(o) = l.observed {
                observed.push((r.spectrum.rho, o));
            }
        }
    }
    LogLog {
        title: "Largest stable rk4 step: observed and 2.785 / rho".into(),
        x_label: "spectral radius of A (1/s)".into(),
        y_label: "h (s)".into(),
        series: vec![
            Series {
                label: "2.785 / rho".into(),
                points: predicted,
                line: true,
            },
            Series {
                label: "observed (bisection)".into(),
                points: observed,
                line: false,
            },
        ],
    }
    .save(&dir.join("stability_rk4_limit"))?;
    Ok(vec!["stability_steps".into(), "stability_rk4_limit".into()])
}

/// Runs the study on the repository at `root` and writes docs/STABILITY.md and its figures;
/// prints the tables. The error names the scene or file that failed.
pub fn write_stability_doc(root: &Path) -> Result<(), String> {
    let start = Instant::now();
    let mut results = Vec::new();
    for &(file, scene, varied) in SCENES {
        let t = Instant::now();
        let r = study(root, file, scene, varied)?;
        eprintln!("{file} {scene}: {:.1} s", t.elapsed().as_secs_f64());
        results.push(r);
    }
    let body = tables(&results);
    println!("{}\n{body}", findings(&results));
    let figs = figures(root, &results).map_err(|e| format!("figures: {e}"))?;
    let mut doc = String::new();
    let _ = writeln!(doc, "# Stability on stiff and extreme scenes\n");
    let _ = writeln!(
        doc,
        "Written by `cargo run --release -p bgsim -- report --out out/report` (or `cargo run \
         --release -p bgdsl-studies --bin stability`) on {} ({:.0} s); every number and figure \
         below comes from that run. Do not edit by hand.\n",
        today(),
        start.elapsed().as_secs_f64()
    );
    let _ = writeln!(doc, "{INTRO}");
    let _ = writeln!(doc, "{}", findings(&results));
    let _ = writeln!(doc, "{body}");
    let _ = writeln!(doc, "\n## 7. Figures\n");
    for f in figs {
        let _ = writeln!(doc, "![{f}](figures/{f}.svg)\n");
    }
    crate::doc::write(&root.join("docs/STABILITY.md"), &doc)
}

const INTRO: &str = "\
The scenes are the paper's fingertip (CONVENTIONS §1) varied one thing at a time from the \
baseline `base`, the paper's case3_damped (0.001 N down at r4, plane stress E = 1000 N/m^2, \
nu = 0.5, 0.01 kg per node and direction, R = 10 N s/m per DOF): damping, Young's modulus \
and node mass in `models/stability.bg` (parameters overridden per scene, `D = ...`), plane \
strain with nu -> 0.5 in `models/stability_strain.bg`, loads 100 times the paper's, and the \
12 x 4 mesh of `models/scaling/fingertip_12x4.bg` (case1; the finer meshes of \
models/scaling/ are measured in the scaling benchmark). Every scene is linear and \
autonomous, `dx/dt = A x + c`; `A` and `c` are the run-time twin's (`LinearScene::dense`), \
so the analysis never goes through the integrators under test.
";
