//! Acceptance of the integrators on the paper's scenes (issue "Integrators"): every method on
//! the generated fingertip simulators against the exact modal reference of
//! [`bgdsl_tests::modal`], which is built from the FEM library directly and shares nothing
//! with the compiler or the integrators.
//!
//! Errors follow CONVENTIONS §6: per output column (r4.ux, r4.uy) the largest |error| over the
//! output samples divided by the largest |reference|, the worst column reported; "final" is the
//! same with the error at the last sample only. Every test prints its figures (run with
//! `--nocapture`) and checks the table of docs/INTEGRATORS.md that shows them
//! ([`bgdsl_tests::doc_tables`]; `BGDSL_UPDATE_DOCS=1` writes the measured tables in).
//!
//! These are long integrations: run them with
//! `cargo test -p bgdsl-tests --release --test paper -- integrators_paper:: --nocapture`.

use bgdsl::System;
use bgdsl::integrate::{Error, Grid, Method, Options, Stats, Workspace, integrate};
use bgdsl_tests::linalg::expm;
use bgdsl_tests::modal::{self, Fingertip, MASS, step_response};
use bgdsl_tests::{ColumnErr, convergence_slope as slope, doc_tables, rel_err};
use nalgebra::{DMatrix, DVector};

use crate::models::fingertip;

fn generated(name: &str) -> &'static dyn System {
    fingertip::scene(name).unwrap_or_else(|| panic!("unknown scene {name}"))
}

/// The paper's output grid: 101 samples, t = k 0.1 s, k = 0..=100.
const PAPER_GRID: Grid = Grid::new(0.0, 0.1, 100);

/// What one integration delivered at the output samples.
struct Run {
    t: Vec<f64>,
    r4: Vec<[f64; 2]>,
    energy: Vec<f64>,
    stats: Stats,
}

/// Integrates scene `sys` from rest with `method` over `grid`, recording r4 and the energy.
fn simulate(
    sys: &dyn System,
    method: Method,
    grid: &Grid,
    opts: &Options<'_>,
) -> Result<Run, Error> {
    assert_eq!(sys.output_name(0), "r4.ux");
    assert_eq!(sys.output_name(1), "r4.uy");
    assert_eq!(sys.output_name(2), "energy");
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; method.index_workspace_len(n)];
    let mut y = vec![0.0; sys.n_outputs()];
    let (mut t, mut r4, mut energy) = (Vec::new(), Vec::new(), Vec::new());
    let stats = integrate(
        sys,
        method,
        grid,
        opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |tk, xk| {
            sys.outputs(tk, xk, &[], &mut y);
            t.push(tk);
            r4.push([y[0], y[1]]);
            energy.push(y[2]);
        },
    )?;
    Ok(Run {
        t,
        r4,
        energy,
        stats,
    })
}

/// CONVENTIONS §6 errors against the reference at the same samples: (worst column over all
/// samples, worst column at the final sample).
fn errors(run: &Run, reference: &[[f64; 2]]) -> (f64, f64) {
    assert_eq!(run.r4.len(), reference.len(), "one reference per sample");
    let mut all = ColumnErr::new(2);
    for (a, b) in run.r4.iter().zip(reference) {
        all.push(a, b);
    }
    let scale = [0, 1].map(|j| reference.iter().fold(0.0f64, |m, r| m.max(r[j].abs())));
    let (a, b) = (run.r4.last().unwrap(), reference.last().unwrap());
    let last = (0..2)
        .map(|j| (a[j] - b[j]).abs() / scale[j])
        .fold(0.0, f64::max);
    (all.worst(), last)
}

fn stats_line(s: &Stats) -> String {
    format!(
        "accepted {}, rejected {}, f-evals {}, Jacobians {}, LU {}",
        s.accepted, s.rejected, s.f_evals, s.jac_evals, s.lu_decomps
    )
}

/// Checks table `name` of docs/INTEGRATORS.md against the measured `rows` (header first).
fn check_doc_table(name: &str, rows: Vec<String>) {
    if let Err(e) = doc_tables::check("docs/INTEGRATORS.md", name, &rows) {
        panic!("{e}");
    }
}

/// `n` followed by `word`, plural unless `n` is 1.
fn count(n: usize, word: &str) -> String {
    format!("{n} {word}{}", if n == 1 { "" } else { "s" })
}

// ---------------------------------------------------------------------------------------------
// The reference itself.

/// The scalar step response against the matrix exponential of the augmented first-order system
/// `[z, z', 1]' = [[0, 1, 0], [-w0^2, -2 alpha, w0^2], [0, 0, 0]] [z, z', 1]`, over undamped,
/// underdamped, critical, nearly critical and strongly overdamped oscillators (the fingertip's
/// slowest and fastest damped modes among them).
#[test]
fn step_response_matches_the_matrix_exponential() {
    let cases = [
        (1.0, 0.0, 4.0),
        (1.0, 0.5, 4.0),
        (1.0, 3.9999, 4.0),
        (1.0, 4.0, 4.0),
        (1.0, 4.0001, 4.0),
        (1.0, 4.5, 4.0),
        (MASS, 10.0, 0.43261),
        (MASS, 10.0, 37.9821),
    ];
    let times = [1e-3, 0.01, 0.1, 0.3, 0.5, 1.0, 3.0, 10.0, 30.0, 100.0];
    let mut worst = 0.0f64;
    for (m, r, k) in cases {
        let (alpha, w2) = (r / (2.0 * m), k / m);
        for t in times {
            let a = DMatrix::from_row_slice(
                3,
                3,
                &[0.0, 1.0, 0.0, -w2, -2.0 * alpha, w2, 0.0, 0.0, 0.0],
            ) * t;
            let want = (expm(&a) * DVector::from_column_slice(&[0.0, 0.0, 1.0]))[0];
            let got = step_response(m, r, k, t);
            let err = (got - want).abs();
            worst = worst.max(err);
            assert!(err <= 1e-11, "m {m}, r {r}, k {k}, t {t}: {got} vs {want}");
        }
        // Small times keep their relative precision: s = w0^2 t^2 / 2 (1 - 2 alpha t / 3 + ...).
        let t = 1e-7;
        let taylor = 0.5 * w2 * t * t * (1.0 - 2.0 * alpha * t / 3.0);
        let s = step_response(m, r, k, t);
        assert!(
            (s / taylor - 1.0).abs() <= 1e-9,
            "m {m}, r {r}, k {k}: s({t}) = {s}, Taylor {taylor}"
        );
        // The branches join continuously across critical damping (checked above at
        // r = 4 +- 1e-4) and settle at 1 when damped.
        if r > 0.0 {
            assert!((step_response(m, r, k, 1e4) - 1.0).abs() <= 1e-14);
        }
    }
    println!("step response vs expm of the 3 x 3 system: largest |difference| {worst:.3e}");
}

/// At t = 1000 s every damped mode has settled (the slowest decays like e^{-0.0433 t}), so the
/// modal sum must equal the static deflection from the FEM library's own LDL^T solve; and the
/// figures of CONVENTIONS §1.
#[test]
fn modal_reference_settles_to_the_static_deflection() {
    for name in ["case1", "case3_damped", "case4", "case5"] {
        let pad = Fingertip::scene(name).unwrap();
        let u = pad.displacement(1000.0);
        let err = rel_err(&u, &pad.static_displacement());
        println!("{name}: modal u(1000 s) vs Kf^-1 F: relative {err:.3e}");
        assert!(err <= 1e-12, "{name}: {err}");
    }
    let pad = Fingertip::scene("case1").unwrap();
    let [ux, uy] = pad.r4(1000.0);
    assert!((ux / -3.25201e-4 - 1.0).abs() < 1e-5, "ux = {ux}");
    assert!((uy / -2.19573e-3 - 1.0).abs() < 1e-5, "uy = {uy}");
    let ev = pad.eigenvalues();
    assert_eq!(ev.len(), 28);
    assert!((ev[0] / 0.43261 - 1.0).abs() < 1e-5, "lowest {}", ev[0]);
    assert!((ev[27] / 37.9821 - 1.0).abs() < 1e-5, "highest {}", ev[27]);
}

/// From rest under a step load, `M u'' + R u' + K u = F` gives
/// `u = F t^2 / (2 m) - r F t^3 / (6 m^2) + (r^2 F / m^3 - K F / m^2) t^4 / 24 + O(t^5)`.
#[test]
fn modal_reference_matches_the_taylor_expansion_at_small_t() {
    for name in modal::SCENES {
        let pad = Fingertip::scene(name).unwrap();
        let f = DVector::from_column_slice(pad.load());
        let kf = pad.stiffness().clone() * &f;
        let r = pad.damping();
        let taylor = |t: f64, terms: usize| -> Vec<f64> {
            let mut u = &f * (t * t / (2.0 * MASS));
            if terms > 1 {
                u -= &f * (r * t.powi(3) / (6.0 * MASS * MASS));
                u += (&f * (r * r / MASS.powi(3)) - &kf / (MASS * MASS)) * (t.powi(4) / 24.0);
            }
            u.iter().copied().collect()
        };
        // Leading term only: its relative remainder is r t / (3 m) = 3.3e-6 when damped.
        let t = 1e-8;
        let e1 = rel_err(&pad.displacement(t), &taylor(t, 1));
        // Three terms at a time where the leading term alone is 3e-3 off.
        let t = 1e-5;
        let e3 = rel_err(&pad.displacement(t), &taylor(t, 3));
        println!("{name}: u(1e-8) vs F t^2/2m: {e1:.2e}; u(1e-5) vs 3-term Taylor: {e3:.2e}");
        assert!(e1 <= 1e-5, "{name}: {e1}");
        assert!(e3 <= 1e-7, "{name}: {e3}");
    }
}

// ---------------------------------------------------------------------------------------------
// The methods.

/// `exact` (the zero-order-hold map `e^{A h}`, one Padé factorization) on the paper's 101
/// samples: case1 is the acceptance figure; the other scenes are checked the same way.
#[test]
fn exact_meets_the_modal_reference() {
    let mut failures = Vec::new();
    let mut rows = vec![
        "| scene | error | final | work |".to_string(),
        "| --- | --- | --- | --- |".to_string(),
    ];
    let mut first_work = None;
    for name in modal::SCENES {
        let run = simulate(
            generated(name),
            Method::Exact,
            &PAPER_GRID,
            &Options::default(),
        )
        .unwrap();
        let reference = modal::reference(name, &run.t);
        let (err, last) = errors(&run, &reference);
        println!(
            "exact on {name}, 101 samples: error {err:.3e}, final {last:.3e}; {}",
            stats_line(&run.stats)
        );
        if err > 1e-12 {
            failures.push(format!("{name}: exact vs modal reference: {err}"));
        }
        let s = &run.stats;
        let work = format!(
            "{}, {}, {}, {} LU",
            count(s.accepted, "step"),
            count(s.f_evals, "f-eval"),
            count(s.jac_evals, "Jacobian"),
            s.lu_decomps
        );
        let shown = if first_work.as_ref() == Some(&work) {
            "same".to_string()
        } else {
            first_work.get_or_insert(work).clone()
        };
        rows.push(format!("| {name} | {err:.3e} | {last:.3e} | {shown} |"));
    }
    assert!(failures.is_empty(), "{failures:#?}");
    check_doc_table("exact", rows);
}

/// A method's error on case3_undamped at the paper's samples, stepping at `h`.
fn fixed_error(method: Method, h: f64) -> f64 {
    let opts = Options {
        h: Some(h),
        ..Options::default()
    };
    let run = simulate(generated("case3_undamped"), method, &PAPER_GRID, &opts).unwrap();
    errors(&run, &modal::reference("case3_undamped", &run.t)).0
}

/// Fixed-step methods converge at their order on the undamped pad over 10 s. Steps are
/// `0.1 / m` (an output interval divided evenly, so no shortened steps): rk4 from below its
/// stability limit 2.83 / 61.63 s down to where its error nears rounding; the second-order
/// methods from where the fastest mode is resolved (h w_max <= 0.5).
#[test]
fn fixed_step_methods_converge_at_their_order() {
    let plans: [(Method, f64, &[usize]); 4] = [
        (Method::Rk4, 4.0, &[8, 16, 32, 64, 128]),
        (Method::Trapezoid, 2.0, &[16, 32, 64, 128, 256, 512]),
        (Method::Midpoint, 2.0, &[16, 32, 64, 128, 256, 512]),
        (Method::Verlet, 2.0, &[16, 32, 64, 128, 256, 512]),
    ];
    // Every fixed-step method but `exact` (which has no step error: it steps at the output
    // interval with e^{A h}) must be covered here.
    for m in Method::ALL {
        assert!(
            m.is_adaptive() || m == Method::Exact || plans.iter().any(|p| p.0 == m),
            "{m}: a fixed-step method without a convergence plan"
        );
    }
    let mut failures = Vec::new();
    let mut rows = vec![
        "| method | order | steps h (s) | errors | slope | successive slopes |".to_string(),
        "| --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    let mut before: Option<(Method, String, Vec<String>, String)> = None;
    for (method, order, divisions) in plans {
        let h: Vec<f64> = divisions.iter().map(|&m| 0.1 / m as f64).collect();
        let err: Vec<f64> = h.iter().map(|&h| fixed_error(method, h)).collect();
        let p = slope(&h, &err);
        let pairs: Vec<String> = (1..h.len())
            .map(|i| format!("{:.2}", (err[i] / err[i - 1]).ln() / (h[i] / h[i - 1]).ln()))
            .collect();
        let steps = format!(
            "{:.2e} ... {:.2e} (m = {} ... {})",
            h[0],
            h[h.len() - 1],
            divisions[0],
            divisions[divisions.len() - 1]
        );
        let errs: Vec<String> = err.iter().map(|e| format!("{e:.3e}")).collect();
        let pairs = pairs.join(" ");
        // A row repeating the one above says so instead of repeating it.
        let (steps_cell, errs_cell, pairs_cell) = match &before {
            Some((m, s, e, q)) if *s == steps => (
                "same".to_string(),
                if *e == errs {
                    format!("identical to {m} (linear autonomous scene)")
                } else {
                    errs.join(", ")
                },
                if *q == pairs {
                    "same".to_string()
                } else {
                    pairs.clone()
                },
            ),
            _ => (steps.clone(), errs.join(", "), pairs.clone()),
        };
        rows.push(format!(
            "| `{method}` | {order} | {steps_cell} | {errs_cell} | **{p:.3}** | {pairs_cell} |"
        ));
        before = Some((method, steps, errs.clone(), pairs.clone()));
        println!("{method} on case3_undamped: slope {p:.3} (order {order})");
        for (h, e) in h.iter().zip(&err) {
            println!("    h {h:.4e}  error {e:.3e}");
        }
        println!("    successive slopes {pairs}");
        if err.iter().any(|&e| e <= 1e-12) {
            failures.push(format!("{method}: an error reached 1e-12: {err:?}"));
        }
        if (p - order).abs() > 0.3 {
            failures.push(format!("{method}: slope {p} vs order {order}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    check_doc_table("fixed-step convergence", rows);
}

/// The per-state absolute tolerances used for the tolerance sweep: `rtol * max(m_i, 1e-3 M, 1e-12)`
/// with `m_i` the largest |x_i| over the output samples of a tight rodas4 run and `M` the
/// largest `m_j` of the same kind (displacement or momentum), the rule of the CLI's default.
fn atol_scale(sys: &dyn System) -> Vec<f64> {
    let n = sys.n_states();
    let mut x = vec![0.0; n];
    sys.initial_state(&mut x);
    let method = Method::Rodas4;
    let mut work = vec![0.0; method.workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; method.index_workspace_len(n)];
    let mut seen = vec![0.0f64; n];
    let opts = Options {
        rtol: 1e-8,
        atol: 1e-14,
        ..Options::default()
    };
    integrate(
        sys,
        method,
        &PAPER_GRID,
        &opts,
        &[],
        &mut x,
        Workspace::new(&mut work, &mut iwork),
        |_, xs| {
            for (s, v) in seen.iter_mut().zip(xs) {
                *s = s.max(v.abs());
            }
        },
    )
    .unwrap();
    let kind_max = |kind| {
        (0..n)
            .filter(|&i| sys.state_kind(i) == kind)
            .fold(0.0f64, |m, i| m.max(seen[i]))
    };
    (0..n)
        .map(|i| seen[i].max(1e-3 * kind_max(sys.state_kind(i))).max(1e-12))
        .collect()
}

/// Every adaptive method's error falls monotonically as rtol goes 1e-3 ... 1e-9 on the damped
/// pad over 10 s, with per-state absolute tolerances `rtol * scale_i` ([`atol_scale`]).
#[test]
fn adaptive_methods_error_falls_with_the_tolerance() {
    let sys = generated("case3_damped");
    let scale = atol_scale(sys);
    let kind_max = |kind| {
        (0..scale.len())
            .filter(|&i| sys.state_kind(i) == kind)
            .fold(0.0f64, |m, i| m.max(scale[i]))
    };
    println!(
        "case3_damped state scales: displacements up to {:.3e} m, momenta up to {:.3e} N s",
        kind_max(bgdsl::StateKind::Displacement),
        kind_max(bgdsl::StateKind::Momentum)
    );
    let mut failures = Vec::new();
    let methods: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| m.is_adaptive())
        .collect();
    // cells[k][i]: method i at rtol 1e-(k + 3).
    let mut cells = vec![Vec::new(); 7];
    for &method in &methods {
        println!("{method} on case3_damped, atol_i = rtol * scale_i:");
        let mut errs = Vec::new();
        for k in 3..=9 {
            let rtol = 10f64.powi(-k);
            let atol: Vec<f64> = scale.iter().map(|s| rtol * s).collect();
            let opts = Options {
                rtol,
                atol_per_state: Some(&atol),
                ..Options::default()
            };
            let run = simulate(sys, method, &PAPER_GRID, &opts).unwrap();
            let (err, last) = errors(&run, &modal::reference("case3_damped", &run.t));
            println!(
                "    rtol 1e-{k}: error {err:.3e}, final {last:.3e}; {}",
                stats_line(&run.stats)
            );
            errs.push(err);
            cells[k as usize - 3].push(format!("{err:.3e} ({})", run.stats.accepted));
        }
        if errs.windows(2).any(|w| w[1] >= w[0]) {
            failures.push(format!("{method}: not monotone: {errs:?}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    let names: Vec<String> = methods.iter().map(|m| format!(" `{m}` |")).collect();
    let mut rows = vec![
        format!("| rtol |{}", names.concat()),
        format!("| --- |{}", " --- |".repeat(methods.len())),
    ];
    for (k, row) in cells.iter().enumerate() {
        rows.push(format!("| 1e-{} | {} |", k + 3, row.join(" | ")));
    }
    check_doc_table("tolerance sweep", rows);
}

/// At the default options (rtol 1e-6, atol 1e-9) every adaptive method meets the reference
/// within 1e-4 on the damped pad over 10 s, and the stiff one does it in under 200 steps.
#[test]
fn adaptive_methods_at_the_default_options() {
    // The default tolerance is what `bgsim simulate` uses: rtol 1e-6 with the library's
    // per-state absolute tolerances (`bgdsl::integrate::scaled_atol`).
    let sys = generated("case3_damped");
    let n = sys.n_states();
    let mut x0 = vec![0.0; n];
    sys.initial_state(&mut x0);
    let mut work = vec![0.0; bgdsl::integrate::scaled_atol_workspace_len(n, sys.jacobian_nnz(), 0)];
    let mut iwork = vec![0; bgdsl::integrate::scaled_atol_index_workspace_len(n)];
    let mut atol = vec![0.0; n];
    bgdsl::integrate::scaled_atol(
        sys,
        &x0,
        &[],
        &PAPER_GRID,
        1e-6,
        &mut work,
        &mut iwork,
        &mut atol,
    );
    let defaults = Options {
        atol_per_state: Some(&atol),
        ..Options::default()
    };
    let mut failures = Vec::new();
    let mut best_stiff = usize::MAX;
    let mut measured = Vec::new();
    for method in Method::ALL.into_iter().filter(|m| m.is_adaptive()) {
        let run = simulate(sys, method, &PAPER_GRID, &defaults).unwrap();
        let (err, last) = errors(&run, &modal::reference("case3_damped", &run.t));
        measured.push((method, err, last, run.stats));
        println!(
            "{method} on case3_damped at the default tolerance: error {err:.3e}, final {last:.3e}; {}",
            stats_line(&run.stats)
        );
        if err > 1e-4 {
            failures.push(format!("{method}: error {err}"));
        }
        // For comparison: a single scalar atol (the library's `Options::default()`).
        let scalar = simulate(sys, method, &PAPER_GRID, &Options::default()).unwrap();
        let (e2, _) = errors(&scalar, &modal::reference("case3_damped", &scalar.t));
        println!(
            "    (with the scalar atol 1e-9 instead: error {e2:.3e}; {})",
            stats_line(&scalar.stats)
        );
        if method.uses_jacobian() {
            best_stiff = best_stiff.min(run.stats.accepted + run.stats.rejected);
        }
    }
    println!("best stiff method: {best_stiff} steps (accepted + rejected)");
    if best_stiff >= 200 {
        failures.push(format!("best stiff method took {best_stiff} steps"));
    }
    assert!(failures.is_empty(), "{failures:#?}");
    let mut rows = vec![
        "| method | error | final | accepted | rejected | f-evals | Jacobians | LU |".to_string(),
        "| --- | --- | --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    for (method, err, last, s) in measured {
        // The best stiff method's steps in bold.
        let accepted = if method.uses_jacobian() && s.accepted + s.rejected == best_stiff {
            format!("**{}**", s.accepted)
        } else {
            s.accepted.to_string()
        };
        rows.push(format!(
            "| `{method}` | {err:.3e} | {last:.3e} | {accepted} | {} | {} | {} | {} |",
            s.rejected, s.f_evals, s.jac_evals, s.lu_decomps
        ));
    }
    check_doc_table("default tolerance", rows);
}

/// Velocity Verlet over 1000 s at h = 1e-3 (10^6 steps) on the undamped pad: the total energy
/// `H = 1/2 p^T M^-1 p + 1/2 q^T K q - F^T q` (the generated `energy` output minus the load's
/// work, the load being -0.001 N on r4.uy) stays within 1e-4 of the largest stored energy of
/// H(0) = 0, and does not drift: its largest deviation in the last 100 s is at most 1.5 times
/// that in the first 100 s.
#[test]
fn verlet_conserves_energy_over_a_million_steps() {
    let sys = generated("case3_undamped");
    let pad = Fingertip::scene("case3_undamped").unwrap();
    let [rx, ry] = pad.r4_dofs();
    let f = pad.load();
    assert!(
        f.iter().enumerate().all(|(k, &v)| v == 0.0 || k == ry),
        "the load acts on r4.uy only"
    );
    assert_eq!(f[rx], 0.0);
    let grid = Grid::new(0.0, 0.1, 10_000);
    let opts = Options {
        h: Some(1e-3),
        ..Options::default()
    };
    let run = simulate(sys, Method::Verlet, &grid, &opts).unwrap();
    let h: Vec<f64> = run
        .energy
        .iter()
        .zip(&run.r4)
        .map(|(e, r4)| e - f[ry] * r4[1])
        .collect();
    let e_max = run.energy.iter().fold(0.0f64, |m, &e| m.max(e));
    let dev = |range: std::ops::Range<usize>| {
        h[range]
            .iter()
            .fold(0.0f64, |m, &v| m.max((v - h[0]).abs()))
    };
    let (all, first, last) = (dev(0..h.len()), dev(0..1001), dev(h.len() - 1001..h.len()));
    println!(
        "verlet on case3_undamped, h = 1e-3, 1000 s: {}; max stored energy {e_max:.4e} J; \
         max |H - H(0)| {all:.3e} J = {:.3e} of it; first 100 s {first:.3e}, last 100 s {last:.3e} \
         (ratio {:.3})",
        stats_line(&run.stats),
        all / e_max,
        last / first
    );
    assert_eq!(run.stats.accepted, 1_000_000);
    assert!(all <= 1e-4 * e_max, "energy error {all} vs {e_max}");
    assert!(last <= 1.5 * first, "drift: {last} vs {first}");
    check_doc_table(
        "verlet energy",
        vec![
            "| figure | value |".to_string(),
            "| --- | --- |".to_string(),
            format!("| largest stored energy | {e_max:.4e} J |"),
            format!(
                "| largest \\|H - H(0)\\| | {all:.3e} J = **{:.3e}** of it (required at most 1e-4) |",
                all / e_max
            ),
            format!(
                "| largest \\|H - H(0)\\|, first 100 s / last 100 s | {first:.3e} J / {last:.3e} J, \
                 ratio **{:.3}** (required at most 1.5) |",
                last / first
            ),
        ],
    );
}
