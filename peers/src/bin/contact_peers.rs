//! The whole press on the 48 x 16 pad (models/contact/press_48x16.bg, docs/CONTACT.md "The cost
//! of contact"): bgdsl's stiff methods on the generated scene at rtol 1e-6 against SciPy's
//! `solve_ivp` (Radau, BDF, LSODA over a tolerance grid) calling the twin's right-hand side and
//! sparse Jacobian through the C ABI of `peers/ffi` (ctypes, `peers/scipy/contact_bench.py`).
//!
//! diffsol's BDF with its sparse LU (faer) runs the same scene on the generated right-hand side
//! and Jacobian (the same code bgdsl's methods call), over a tolerance grid, one timed run each
//! (a run takes seconds).
//!
//! ```sh
//! sh peers/scipy/setup.sh
//! cargo build --release -p bgdsl-peers-ffi
//! cargo run --release -p bgdsl-peers --features contact-48x16 --bin contact_peers \
//!     [-- --no-python] [--methods rodas5,radau5,...]
//! ```
//!
//! Every run is scored against a reference (rodas5 at rtol 1e-10 on the generated scene) with
//! the error of docs/CONVENTIONS.md §6 over the outputs touch.fy, touch.min_gap, mid.ux, mid.uy
//! at the 101 samples; before timing, the program checks the generated press against the twin's
//! (rodas5 at rtol 1e-9 both) and compares the last state with the static solve at the held
//! force. Without the venv it runs peers/scipy/setup.sh, and stops with an error when that fails.

use bgdsl::System;
use bgdsl::integrate::{Grid, Method, Options};
use bgdsl_peers::{fmt_duration, time};
use bgdsl_runtime::RuntimeModel;
use bgdsl_studies::common::default_atol;
use bgdsl_studies::run::integrate_grid;
use bgdsl_studies::statics::{StaticOptions, input_path};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

bgdsl::model!(scenes = [press], file = "../models/contact/press_48x16.bg");

const MODEL: &str = "models/contact/press_48x16.bg";
const FORCE: f64 = 0.0015708;
const GRID: Grid = Grid::new(0.0, 0.1, 100);

/// Outputs at every sample and the solver's work, or the error's text.
type Run = Result<(Vec<Vec<f64>>, String), String>;

fn simulate(sys: &dyn System, method: Method, rtol: f64, atol: &[f64]) -> Run {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let opts = Options {
        rtol,
        atol_per_state: Some(atol),
        max_steps: 1_000_000,
        ..Options::DEFAULT
    };
    let mut y = vec![0.0; sys.n_outputs()];
    let mut rows = Vec::with_capacity(GRID.n + 1);
    let s = integrate_grid(sys, method, &mut x, &GRID, &opts, |t, xk| {
        sys.outputs(t, xk, &[], &mut y);
        rows.push(y.clone());
    })
    .map_err(|e| e.to_string())?;
    let work = format!(
        "{} steps, {} rejected, {} f-evals, {} Jacobians, {} LU",
        s.accepted, s.rejected, s.f_evals, s.jac_evals, s.lu_decomps
    );
    Ok((rows, work))
}

/// CONVENTIONS §6: the worst column's max |error| over the samples / max |reference|.
fn error(got: &[Vec<f64>], reference: &[Vec<f64>]) -> f64 {
    if got.len() != reference.len() {
        return f64::INFINITY;
    }
    let mut e = bgdsl_tests::ColumnErr::new(reference[0].len());
    for (a, b) in got.iter().zip(reference) {
        e.push(a, b);
    }
    let w = e.worst();
    if w.is_finite() { w } else { f64::INFINITY }
}

/// The last state of a rodas5 run at rtol 1e-9 of `sys`.
fn final_state(sys: &dyn System, atol: &[f64]) -> Vec<f64> {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let opts = Options {
        rtol: 1e-9,
        atol_per_state: Some(atol),
        max_steps: 1_000_000,
        ..Options::DEFAULT
    };
    integrate_grid(sys, Method::Rodas5, &mut x, &GRID, &opts, |_, _| {})
        .unwrap_or_else(|e| panic!("rodas5 at rtol 1e-9: {e}"));
    x
}

fn amax(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0f64, |m, a| m.max(a.abs()))
}

/// The generated press against the twin's (rodas5, rtol 1e-9), and its last state against
/// the static equilibrium of models/contact/hertz_48x16.bg at the held force.
fn checks(root: &Path, generated: &dyn System, twin: &dyn System, atol: &[f64]) {
    let t0 = Instant::now();
    let xg = final_state(generated, atol);
    let tg = t0.elapsed();
    let t0 = Instant::now();
    let xt = final_state(twin, atol);
    let tt = t0.elapsed();
    let scale = amax(xt.iter().copied());
    let d = amax(xg.iter().zip(&xt).map(|(a, b)| a - b));
    println!(
        "generated vs twin, rodas5 at rtol 1e-9, state at t = 10 s: {:.1e} relative (max-norm); \
         generated {}, twin {}",
        d / scale,
        fmt_duration(tg),
        fmt_duration(tt)
    );
    let hertz = RuntimeModel::load(&root.join("models/contact/hertz_48x16.bg"))
        .map(|m| m.scene("press").expect("hertz_48x16 has scene press"))
        .unwrap_or_else(|e| panic!("{e}"));
    // The same pad and body in the same order (press_48x16's node alias `mid` renames one
    // node's states, so the names differ there): the same count and kind at every index.
    assert!(
        hertz.n_states() == twin.n_states()
            && (0..hertz.n_states()).all(|i| hertz.state_kind(i) == twin.state_kind(i)),
        "press_48x16 and hertz_48x16 have the same states"
    );
    let mut xs = vec![0.0; hertz.n_states()];
    hertz.initial_state(&mut xs);
    let steps: Vec<Vec<f64>> = (1..=8).map(|k| vec![-FORCE * k as f64 / 8.0]).collect();
    let opts = StaticOptions {
        max_iterations: 200,
        ..StaticOptions::default()
    };
    let (_, err) = input_path(&hertz, &steps, &mut xs, &opts);
    if let Some(e) = err {
        println!("static solve at {FORCE} N failed: {e}");
        return;
    }
    let disp: Vec<usize> = (0..xs.len())
        .filter(|&i| twin.state_kind(i) == bgdsl::StateKind::Displacement)
        .collect();
    let us = amax(disp.iter().map(|&i| xs[i]));
    let du = amax(disp.iter().map(|&i| xg[i] - xs[i]));
    println!(
        "press at t = 10 s vs the static rest at {FORCE} N: displacements {:.1e} relative \
         (max-norm; the largest static displacement {us:.3e} m)",
        du / us
    );
}

fn main() {
    let mut python = true;
    let mut methods = vec![
        Method::Rodas4,
        Method::Rodas5,
        Method::Radau5,
        Method::Esdirk34,
        Method::Trbdf2,
    ];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--no-python" => python = false,
            "--methods" => {
                let list = args.next().unwrap_or_default();
                methods = list
                    .split(',')
                    .map(|m| m.parse().unwrap_or_else(|e| panic!("--methods: {e}")))
                    .collect();
            }
            _ => {
                eprintln!("usage: contact_peers [--no-python] [--methods rodas5,radau5,...]");
                std::process::exit(2);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let generated = press_48x16::press::Scene;
    let twin = RuntimeModel::load(&root.join(MODEL))
        .map(|m| m.scene("press").expect("scene press"))
        .unwrap_or_else(|e| panic!("{e}"));
    let n = generated.n_states();
    let mut x0 = vec![0.0; n];
    generated.initial_state(&mut x0);
    // atol_i = rtol * scale_i: the library's default rule (CLI.md), computed once.
    let scale = default_atol(&generated, &x0, &[], &GRID, 1.0);
    let atol_at = |rtol: f64| scale.iter().map(|s| s * rtol).collect::<Vec<f64>>();
    println!(
        "press_48x16: {n} states, {} Jacobian entries",
        generated.jacobian_nnz()
    );
    checks(
        &root,
        &generated,
        &twin,
        &scale.iter().map(|s| s * 1e-9).collect::<Vec<_>>(),
    );

    let t0 = Instant::now();
    let (reference, work) = simulate(&generated, Method::Rodas5, 1e-10, &atol_at(1e-10))
        .unwrap_or_else(|e| panic!("reference: {e}"));
    println!(
        "reference: rodas5 at rtol 1e-10, {work}, {}",
        fmt_duration(t0.elapsed())
    );

    println!(
        "| contender | method | tolerances | max rel error | median time | runs | work per run |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    let mut best: Option<(Duration, f64, Method)> = None;
    for method in methods {
        let atol = atol_at(1e-6);
        match simulate(&generated, method, 1e-6, &atol) {
            Ok((rows, work)) => {
                let err = error(&rows, &reference);
                let t = time(Duration::from_secs(3), 3, || {
                    simulate(&generated, method, 1e-6, &atol)
                });
                println!(
                    "| bgdsl (generated) | {} | rtol 1e-6, atol per-state | {err:.2e} | {} | {} | {work} |",
                    method.name(),
                    fmt_duration(t.median),
                    t.runs
                );
                if best.is_none_or(|b| t.median < b.0) {
                    best = Some((t.median, err, method));
                }
            }
            Err(e) => println!(
                "| bgdsl (generated) | {} | rtol 1e-6 | fails: {e} | | | |",
                method.name()
            ),
        }
    }
    let Some((best_t, best_err, best_m)) = best else {
        eprintln!("contact_peers: no bgdsl method ran the press");
        std::process::exit(1);
    };
    diffsol_rows(
        &generated,
        &reference,
        &scale,
        best_err.max(1e-6),
        best_t,
        best_m,
    );
    if !python {
        return;
    }
    scipy(
        &root,
        &reference,
        &scale,
        best_err.max(1e-6),
        best_t,
        best_m,
    );
}

/// Writes the export, runs peers/scipy/contact_bench.py in the venv (made by setup.sh when
/// missing) and prints its rows and the ratio to bgdsl's best.
fn scipy(
    root: &Path,
    reference: &[Vec<f64>],
    scale: &[f64],
    target: f64,
    best_t: Duration,
    best_m: Method,
) {
    let venv = root.join("target/peers-venv/bin/python");
    if !venv.exists() {
        let ok = Command::new("sh")
            .arg(root.join("peers/scipy/setup.sh"))
            .status()
            .is_ok_and(|s| s.success());
        if !ok || !venv.exists() {
            eprintln!(
                "contact_peers: cannot make the venv target/peers-venv (sh peers/scipy/setup.sh failed)"
            );
            std::process::exit(1);
        }
    }
    let lib = root.join("target/release/libbgdsl_peers_ffi.so");
    if !lib.exists() {
        eprintln!(
            "contact_peers: {} is missing: build it with `cargo build --release -p bgdsl-peers-ffi`",
            lib.display()
        );
        std::process::exit(1);
    }
    let export = root.join("target/peers/contact_press.json");
    std::fs::create_dir_all(export.parent().expect("a folder")).expect("target/peers");
    let json = serde_json::json!({
        "model": root.join(MODEL).to_string_lossy(),
        "scene": "press",
        "t": (0..=GRID.n).map(|k| GRID.time(k)).collect::<Vec<f64>>(),
        "reference": reference,
        "atol_scale": scale,
        "target": target,
    });
    let tmp = export.with_extension("json.tmp");
    std::fs::write(&tmp, json.to_string()).expect("write the export");
    std::fs::rename(&tmp, &export).expect("rename the export");
    let out = Command::new(&venv)
        .arg(root.join("peers/scipy/contact_bench.py"))
        .arg(&export)
        .arg(&lib)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python: {e}"));
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    if !out.status.success() {
        eprintln!("contact_peers: contact_bench.py failed");
        std::process::exit(1);
    }
    let mut scipy_best: Option<(f64, String)> = None;
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        let s = |k: &str| v[k].as_str().unwrap_or("").to_string();
        let med = v["median_s"].as_f64().unwrap_or(0.0);
        let err = v["error"].as_f64().unwrap_or(f64::INFINITY);
        println!(
            "| {} | {} | {} | {err:.2e} | {} | {} | {} |",
            s("contender"),
            s("method"),
            s("tolerances"),
            if med > 0.0 {
                fmt_duration(Duration::from_secs_f64(med))
            } else {
                "-".into()
            },
            v["runs"].as_u64().unwrap_or(0),
            s("work")
        );
        if med > 0.0 && scipy_best.as_ref().is_none_or(|b| med < b.0) {
            scipy_best = Some((med, s("method")));
        }
    }
    match scipy_best {
        Some((med, m)) => println!(
            "\nSciPy's best at error <= {target:.1e} ({m}, {}) / bgdsl's best at rtol 1e-6 ({}, {}): {:.1}x",
            fmt_duration(Duration::from_secs_f64(med)),
            best_m.name(),
            fmt_duration(best_t),
            med / best_t.as_secs_f64()
        ),
        None => println!("\nno SciPy method met error <= {target:.1e}"),
    }
}

/// One whole press with diffsol's BDF and sparse LU on `sys`'s right-hand side; its
/// Jacobian-vector products evaluate `sys`'s sparse Jacobian (diffsol finds the pattern by
/// probing them and colours it). The outputs at the samples, from diffsol's dense output.
fn diffsol_run(sys: &dyn System, rtol: f64, atol: &[f64]) -> Run {
    use diffsol::{DenseMatrix, FaerSparseLU, FaerSparseMat, OdeBuilder, OdeSolverMethod};
    use std::cell::RefCell;
    let n = sys.n_states();
    let (rows, cols) = (sys.jacobian_rows(), sys.jacobian_cols());
    let vals = RefCell::new(vec![0.0; rows.len()]);
    let mut problem = OdeBuilder::<FaerSparseMat<f64>>::new()
        .rtol(rtol)
        .atol(atol.iter().copied())
        .rhs_implicit(
            |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| sys.derivative(t, x, &[], y),
            |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
                let mut vals = vals.borrow_mut();
                sys.jacobian(t, x, &[], &mut vals);
                y.fill(0.0);
                for ((&r, &c), &a) in rows.iter().zip(cols).zip(vals.iter()) {
                    y[r] += a * v[c];
                }
            },
        )
        .init(|_p: &[f64], _t: f64, y: &mut [f64]| sys.initial_state(y), n)
        .build()
        .map_err(|e| e.to_string())?;
    // diffsol stops at 5000 steps by default; bgdsl's runs allow a million.
    problem.ode_options.max_number_timesteps = 1_000_000;
    let mut solver = problem
        .bdf::<FaerSparseLU<f64>>()
        .map_err(|e| e.to_string())?;
    let t: Vec<f64> = (0..=GRID.n).map(|k| GRID.time(k)).collect();
    let ys = solver.solve_dense(&t).map_err(|e| e.to_string())?.0;
    let st = solver.get_statistics();
    let work = format!(
        "{} steps, {} rejected, {} LU",
        st.number_of_steps, st.number_of_error_test_failures, st.number_of_linear_solver_setups
    );
    let mut x = vec![0.0; n];
    let mut y = vec![0.0; sys.n_outputs()];
    let out = (0..t.len())
        .map(|k| {
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = ys.get_index(i, k);
            }
            sys.outputs(t[k], &x, &[], &mut y);
            y.clone()
        })
        .collect();
    Ok((out, work))
}

/// diffsol's sparse BDF over a tolerance grid until a setting meets `target`, one timed run
/// each, and its ratio to bgdsl's best.
fn diffsol_rows(
    sys: &dyn System,
    reference: &[Vec<f64>],
    scale: &[f64],
    target: f64,
    best_t: Duration,
    best_m: Method,
) {
    let mut met = None;
    for rtol in [1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8] {
        let atol: Vec<f64> = scale.iter().map(|s| s * rtol).collect();
        let t0 = Instant::now();
        let run = diffsol_run(sys, rtol, &atol);
        let el = t0.elapsed();
        match run {
            Ok((rows, work)) => {
                let err = error(&rows, reference);
                println!(
                    "| diffsol (faer sparse LU) | bdf | rtol {rtol:.0e}, atol per-state | {err:.2e} | {} | 1 | {work} |",
                    fmt_duration(el)
                );
                if err <= target {
                    met = Some((el, rtol));
                    break;
                }
            }
            Err(e) => {
                println!("| diffsol (faer sparse LU) | bdf | rtol {rtol:.0e} | fails: {e} | | | |")
            }
        }
    }
    match met {
        Some((el, rtol)) => println!(
            "\ndiffsol's sparse BDF at error <= {target:.1e} (rtol {rtol:.0e}, {}) / bgdsl's best at rtol 1e-6 ({}, {}): {:.1}x\n",
            fmt_duration(el),
            best_m.name(),
            fmt_duration(best_t),
            el.as_secs_f64() / best_t.as_secs_f64()
        ),
        None => {
            println!("\ndiffsol's sparse BDF met error <= {target:.1e} at no tolerance tried\n")
        }
    }
}
