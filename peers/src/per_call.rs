//! Per-call cost of case1's right-hand side and Jacobian, side by side in one run: the
//! generated code (`bgdsl_generated::fingertip::case1`), the interpreting run-time twin, and
//! CasADi's generated C (`peers/casadi/bench.py`, compiled with gcc -O3 -march=native and timed
//! by its C harness). Every contender evaluates at the same state, [`probe_state`], which the
//! export carries to the CasADi script as `x_probe`.
//!
//! Every contender is timed the same way: `samples` samples, each of `calls` consecutive calls,
//! the time per call of each sample; the minimum and the median over the samples. Inputs and
//! outputs pass through `black_box` (in C, an empty asm statement with a memory clobber).

use bgdsl::System;
use bgdsl_generated::fingertip::case1 as generated;
use bgdsl_runtime::RuntimeModel;
use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// The state every contender evaluates at (the same formula as the criterion benches' state).
pub fn probe_state(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 1e-3 * (0.7 * i as f64 + 0.3).sin())
        .collect()
}

/// Minimum and median time per call over the samples.
#[derive(Clone, Copy, Debug)]
pub struct PerCall {
    pub min: Duration,
    pub median: Duration,
}

/// One row: a contender's derivative and Jacobian.
#[derive(Clone, Debug)]
pub struct Row {
    pub contender: String,
    pub derivative: PerCall,
    pub jacobian: PerCall,
}

/// Samples of `calls` calls each; per-call minimum and median.
pub fn per_call(samples: usize, calls: usize, mut f: impl FnMut()) -> PerCall {
    for _ in 0..calls {
        f();
    }
    let mut t: Vec<Duration> = (0..samples)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..calls {
                f();
            }
            t0.elapsed() / calls as u32
        })
        .collect();
    t.sort();
    PerCall {
        min: t[0],
        median: t[t.len() / 2],
    }
}

/// case1 with its derivative in the dense form (`A` column-major, one axpy per column).
mod dense {
    bgdsl::model!(
        form = dense,
        scenes = [case1],
        file = "../models/fingertip.bg"
    );
}

/// case1 with its derivative in straight-line code (the default before the block form).
mod straight {
    bgdsl::model!(
        form = straight,
        scenes = [case1],
        file = "../models/fingertip.bg"
    );
}

/// One row for a generated scene module: its `derivative` and `jacobian` on fixed arrays.
macro_rules! generated_row {
    ($name:expr, $samples:expr, $calls:expr, $($m:ident)::+) => {{
        use $($m)::+ as s;
        let mut x = [0.0; s::N];
        x.copy_from_slice(&probe_state(s::N));
        let u = [0.0; s::NU];
        let mut dx = [0.0; s::N];
        let mut jac = [0.0; s::JAC_NNZ];
        Row {
            contender: $name.into(),
            derivative: per_call($samples, $calls, || {
                s::derivative(black_box(0.0), black_box(&x), black_box(&u), &mut dx);
                black_box(&mut dx);
            }),
            jacobian: per_call($samples, $calls, || {
                s::jacobian(black_box(0.0), black_box(&x), black_box(&u), &mut jac);
                black_box(&mut jac);
            }),
        }
    }};
}

/// The generated code (its default form, which the cost model makes the block form for case1,
/// and the forced straight-line, dense and table forms) and the twin, timed here.
pub fn rust_rows(samples: usize, calls: usize) -> Vec<Row> {
    let gen_row = generated_row!(
        "bgdsl generated (default: blocks)",
        samples,
        calls,
        generated
    );
    let straight_row = generated_row!(
        "bgdsl generated, form = straight",
        samples,
        calls,
        straight::fingertip::case1
    );
    let dense_row = generated_row!(
        "bgdsl generated, form = dense",
        samples,
        calls,
        dense::fingertip::case1
    );
    let tables_row = generated_row!(
        "bgdsl generated, form = tables",
        samples,
        calls,
        bgdsl_generated::tables::fingertip::case1
    );
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/fingertip.bg");
    let model = RuntimeModel::load(Path::new(path)).expect("the fingertip model loads");
    let twin = model.scene(crate::SCENE).expect("case1 is in the model");
    let n = twin.n_states();
    let xv = probe_state(n);
    let mut dxv = vec![0.0; n];
    let mut jv = vec![0.0; twin.jacobian_nnz()];
    let twin_row = Row {
        contender: "bgdsl run-time twin (interpreter)".into(),
        derivative: per_call(samples, calls / 10 + 1, || {
            twin.derivative(black_box(0.0), black_box(&xv), &[], black_box(&mut dxv));
            black_box(&mut dxv);
        }),
        jacobian: per_call(samples, calls / 10 + 1, || {
            twin.jacobian(black_box(0.0), black_box(&xv), &[], black_box(&mut jv));
            black_box(&mut jv);
        }),
    };
    vec![gen_row, straight_row, dense_row, tables_row, twin_row]
}

/// Runs the CasADi script with its virtual environment on the export; `None` (with a message)
/// when the venv is missing or the script fails.
pub fn casadi_row(root: &Path, export: &Path, samples: usize, calls: usize) -> Option<Row> {
    let py = root.join("target/casadi-venv/bin/python");
    if !py.exists() {
        eprintln!(
            "CasADi peer skipped: no virtual environment at target/casadi-venv; run peers/casadi/setup.sh"
        );
        return None;
    }
    let out = Command::new(&py)
        .arg(root.join("peers/casadi/bench.py"))
        .arg(export)
        .args([
            "--samples",
            &samples.to_string(),
            "--calls",
            &calls.to_string(),
        ])
        .output()
        .expect("cannot run the CasADi script");
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    if !out.status.success() {
        eprintln!("the CasADi script failed ({})", out.status);
        return None;
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).ok()?;
    let pc = |k: &str| PerCall {
        min: Duration::from_secs_f64(v[k]["min_s"].as_f64().unwrap_or(f64::NAN)),
        median: Duration::from_secs_f64(v[k]["median_s"].as_f64().unwrap_or(f64::NAN)),
    };
    Some(Row {
        contender: v["contender"].as_str().unwrap_or("CasADi").to_string(),
        derivative: pc("derivative"),
        jacobian: pc("jacobian"),
    })
}

/// The table, with every time's ratio to CasADi's (min to min, median to median).
pub fn print(rows: &[Row]) {
    let cas = rows.iter().find(|r| r.contender.starts_with("CasADi"));
    let ns = |d: Duration| d.as_secs_f64() * 1e9;
    let ratio = |d: Duration, c: Option<Duration>| match c {
        Some(c) => format!("{:.2}", d.as_secs_f64() / c.as_secs_f64()),
        None => "-".into(),
    };
    println!(
        "| contender | derivative min (ns) | median (ns) | min / CasADi min | Jacobian min (ns) | median (ns) | min / CasADi min |"
    );
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    for r in rows {
        println!(
            "| {} | {:.1} | {:.1} | {} | {:.1} | {:.1} | {} |",
            r.contender,
            ns(r.derivative.min),
            ns(r.derivative.median),
            ratio(r.derivative.min, cas.map(|c| c.derivative.min)),
            ns(r.jacobian.min),
            ns(r.jacobian.median),
            ratio(r.jacobian.min, cas.map(|c| c.jacobian.min)),
        );
    }
    println!();
}
