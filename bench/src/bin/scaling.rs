//! How generation, compilation and the derivative scale with the mesh: the fingertip meshed in
//! 6x2, 12x4, 24x8 and 48x16 squares (`models/scaling/`), each emitted straight-line (where
//! feasible) and in table form.
//!
//! For each mesh and form: the time of `bgdsl_codegen::generate_source_with` (best of three),
//! the generated source's size, the time of `cargo build --release` of a fresh cargo project
//! holding only that file and a timing `main` (after a warm-up build of `bgdsl` into the same
//! target folder, so only the generated code is compiled), and the median time of the compiled
//! derivative, which that program prints after checking it against `c + A x` from the
//! module's constant tables (`JAC_ROWS`, `JAC_COLS`, `A_VALUES`). The output is the markdown of the "Scaling" section
//! of `docs/PERFORMANCE.md`.
//!
//! `cargo run --release -p bgdsl-bench --bin scaling [-- --meshes 6x2,12x4 --forms lines,tables
//! --lines-max-nnz N --out DIR]`

use bgdsl_bench::{log_log_slope, today, workspace_root};
use bgdsl_codegen::emit::{EmitOptions, derivative_ops};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Meshes over this many Jacobian nonzeros are not emitted straight-line unless asked: rustc
/// needs minutes and gigabytes for them.
const DEFAULT_LINES_MAX_NNZ: usize = 10_000;

struct Args {
    meshes: Vec<String>,
    forms: Vec<Form>,
    lines_max_nnz: usize,
    out: PathBuf,
}

fn parse_args() -> Args {
    let mut a = Args {
        meshes: ["6x2", "12x4", "24x8", "48x16"].map(String::from).to_vec(),
        forms: vec![Form::Lines, Form::Tables],
        lines_max_nnz: DEFAULT_LINES_MAX_NNZ,
        out: workspace_root().join("target/scaling"),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .unwrap_or_else(|| fail(&format!("{flag} needs a value")))
        };
        match flag.as_str() {
            "--meshes" => a.meshes = value().split(',').map(String::from).collect(),
            "--forms" => {
                a.forms = value()
                    .split(',')
                    .map(|f| match f {
                        "lines" => Form::Lines,
                        "tables" => Form::Tables,
                        _ => fail("--forms takes lines, tables or both"),
                    })
                    .collect()
            }
            "--lines-max-nnz" => {
                a.lines_max_nnz = value()
                    .parse()
                    .unwrap_or_else(|_| fail("--lines-max-nnz needs a number"))
            }
            // Absolute: the builds run with each project folder as their working directory.
            "--out" => {
                let dir = PathBuf::from(value());
                a.out = std::path::absolute(&dir)
                    .unwrap_or_else(|e| fail(&format!("--out {}: {e}", dir.display())));
            }
            "-h" | "--help" => {
                println!(
                    "scaling [--meshes 6x2,12x4,24x8,48x16] [--forms lines,tables] \
                     [--lines-max-nnz N] [--out DIR]"
                );
                std::process::exit(0);
            }
            other => fail(&format!("unknown argument {other}")),
        }
    }
    a
}

fn fail(msg: &str) -> ! {
    eprintln!("scaling: {msg}");
    std::process::exit(2)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Form {
    Lines,
    Tables,
}

impl Form {
    fn name(self) -> &'static str {
        match self {
            Form::Lines => "straight-line",
            Form::Tables => "tables",
        }
    }
    fn short(self) -> &'static str {
        match self {
            Form::Lines => "lines",
            Form::Tables => "tables",
        }
    }
    fn options(self) -> EmitOptions {
        EmitOptions {
            form: match self {
                Form::Lines => bgdsl_codegen::emit::Form::Straight,
                Form::Tables => bgdsl_codegen::emit::Form::Tables,
            },
            ..EmitOptions::default()
        }
    }
}

struct Row {
    mesh: String,
    states: usize,
    nnz: usize,
    ops: usize,
    form: Form,
    default_form: bool,
    gen_s: f64,
    compile_s: f64,
    code_kb: f64,
    derivative_ns: f64,
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// `cargo ARGS` in `dir`, with the shared target folder when given; exits with cargo's output
/// on failure.
fn run_cargo(dir: &Path, target: Option<&Path>, args: &[&str]) {
    let mut cmd = Command::new(cargo());
    cmd.args(args);
    if let Some(t) = target {
        cmd.arg("--target-dir").arg(t);
    }
    let out = cmd
        .current_dir(dir)
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs");
    if !out.status.success() {
        fail(&format!(
            "cargo {} in {} failed:\n{}",
            args.join(" "),
            dir.display(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
}

/// Writes a binary crate named `name` in `dir` depending on `bgdsl` by path, with `main.rs`.
fn write_project(dir: &Path, name: &str, main: &str) {
    std::fs::create_dir_all(dir.join("src")).expect("project folder");
    let bgdsl = workspace_root().join("bgdsl");
    let manifest = format!(
        "[package]\nname = \"{name}\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
         [dependencies]\nbgdsl = {{ path = {:?}, default-features = false }}\n\n\
         # Not part of the bgdsl workspace above it.\n[workspace]\n",
        bgdsl.display().to_string()
    );
    write_if_changed(&dir.join("Cargo.toml"), &manifest);
    write_if_changed(&dir.join("src/main.rs"), main);
}

fn write_if_changed(path: &Path, text: &str) {
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::write(path, text).expect("write project file");
    }
}

/// The timing program: median over 51 batches of the per-call time of `derivative`, each batch
/// long enough (at least 2 ms) that the clock's resolution does not matter. It calls the
/// Jacobian, outputs and energy once too, so the build compiles what an integrator uses
/// (every generated function is `#[inline]`: an unused one would cost no compile time).
fn timing_main(model: &str, scene: &str) -> String {
    format!(
        r#"// Written by bench/src/bin/scaling.rs.
#[allow(dead_code)]
mod generated {{
    include!("generated.rs");
}}
use generated::{model}::{scene} as s;
use std::hint::black_box;
use std::time::Instant;

fn batch(k: usize, x: &[f64; s::N], u: &[f64; s::NU], dx: &mut [f64; s::N]) -> f64 {{
    let t0 = Instant::now();
    for _ in 0..k {{
        s::derivative(black_box(0.0), black_box(x), black_box(u), dx);
        black_box(&mut *dx);
    }}
    t0.elapsed().as_secs_f64()
}}

fn main() {{
    let mut x = [0.0f64; s::N];
    for (i, v) in x.iter_mut().enumerate() {{
        *v = 1e-3 * (0.7 * i as f64 + 0.3).sin();
    }}
    let u = [0.0f64; s::NU];
    let mut dx = [0.0f64; s::N];
    let mut jac = [0.0f64; s::JAC_NNZ];
    s::jacobian(0.0, black_box(&x), &u, &mut jac);
    let mut y = [0.0f64; s::NY];
    s::outputs(0.0, black_box(&x), &u, &mut y);
    black_box((&jac, &y, s::energy(0.0, black_box(&x), &u)));
    // The derivative is c + A x: check it against the CSR product of the constant tables
    // (c from the derivative at x = 0), so every form timed here is also verified.
    let mut c = [0.0f64; s::N];
    s::derivative(0.0, &[0.0; s::N], &u, &mut c);
    let mut ax = c;
    for ((&i, &j), &a) in s::JAC_ROWS.iter().zip(s::JAC_COLS.iter()).zip(s::A_VALUES.iter()) {{
        ax[i] += a * x[j];
    }}
    s::derivative(0.0, &x, &u, &mut dx);
    let scale = ax.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = dx.iter().zip(&ax).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    if !(err <= 1e-12 * scale) {{
        eprintln!("derivative differs from c + A x: max error {{err:e}}, scale {{scale:e}}");
        std::process::exit(1);
    }}
    let mut k = 1usize;
    while batch(k, &x, &u, &mut dx) < 2e-3 {{
        k *= 2;
    }}
    let mut per_call: Vec<f64> = (0..51).map(|_| batch(k, &x, &u, &mut dx) / k as f64).collect();
    per_call.sort_by(f64::total_cmp);
    println!("{{}}", per_call[per_call.len() / 2] * 1e9);
}}
"#
    )
}

fn secs(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

fn measure(args: &Args, target: &Path, mesh: &str, form: Form, default_form: bool) -> Row {
    let root = workspace_root();
    let rel = format!("models/scaling/fingertip_{mesh}.bg");
    let text = std::fs::read_to_string(root.join(&rel))
        .unwrap_or_else(|e| fail(&format!("{rel}: {e} (run models/scaling/make.sh)")));
    let compiled = bgdsl_codegen::compile_text(&text)
        .unwrap_or_else(|_| fail(&format!("{rel} does not compile (bgsim check {rel})")));
    let scene = &compiled.scenes[0];
    let opts = form.options();

    let mut source = String::new();
    let mut gen_s = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        source = bgdsl_codegen::generate_source_with(&rel, &text, "bench scaling", &opts)
            .unwrap_or_else(|_| fail(&format!("{rel}: generation failed")));
        gen_s = gen_s.min(secs(t0));
    }

    let name = format!("scaling_{mesh}_{}", form.short());
    let dir = args.out.join("projects").join(&name);
    write_project(
        &dir,
        &name,
        &timing_main(&compiled.model.name, &scene.scene),
    );
    write_if_changed(&dir.join("src/generated.rs"), &source);
    // Resolve the lock file first, so the timed build only compiles.
    run_cargo(&dir, None, &["generate-lockfile", "--offline", "-q"]);
    run_cargo(
        &dir,
        Some(target),
        &["clean", "--release", "-q", "-p", &name],
    );
    eprintln!("scaling: building {name} ...");
    let t0 = Instant::now();
    run_cargo(&dir, Some(target), &["build", "--release", "-q"]);
    let compile_s = secs(t0);

    // The least of three runs' medians: on a shared machine a run can land next to another
    // process on the same core for its whole (short) duration.
    let exe = target.join("release").join(&name);
    let derivative_ns = (0..3)
        .map(|_| {
            let out = Command::new(&exe)
                .output()
                .unwrap_or_else(|e| fail(&format!("{}: {e}", exe.display())));
            if !out.status.success() {
                fail(&format!(
                    "{} failed: {}",
                    exe.display(),
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
            String::from_utf8_lossy(&out.stdout)
                .trim()
                .parse::<f64>()
                .unwrap_or_else(|_| fail(&format!("{} printed no time", exe.display())))
        })
        .fold(f64::INFINITY, f64::min);

    Row {
        mesh: mesh.to_string(),
        states: scene.states.len(),
        nnz: scene.jacobian.len(),
        ops: derivative_ops(scene, &opts).flops(),
        form,
        default_form,
        gen_s,
        compile_s,
        code_kb: source.len() as f64 / 1024.0,
        derivative_ns,
    }
}

fn slope_line(rows: &[Row], label: &str, keep: impl Fn(&Row) -> bool) -> String {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| keep(r))
        .map(|r| (r.nnz as f64, r.derivative_ns))
        .collect();
    match log_log_slope(&pts) {
        Some(s) => format!("- {label}: slope {s:.3} over {} meshes", pts.len()),
        None => format!("- {label}: fewer than two meshes"),
    }
}

fn main() {
    let args = parse_args();
    let target = args.out.join("target");

    // Warm-up: bgdsl (and libm) into the shared target folder, so the timed builds compile
    // only the generated code and its timing main.
    let warm = args.out.join("projects/warmup");
    write_project(
        &warm,
        "scaling_warmup",
        "fn main() {\n    let _ = bgdsl::StateKind::Displacement;\n}\n",
    );
    eprintln!("scaling: warm-up build of bgdsl ...");
    run_cargo(&warm, Some(&target), &["build", "--release", "-q"]);

    let default_opts = EmitOptions::default();
    let mut rows = Vec::new();
    for mesh in &args.meshes {
        let rel = format!("models/scaling/fingertip_{mesh}.bg");
        let text = std::fs::read_to_string(workspace_root().join(&rel))
            .unwrap_or_else(|e| fail(&format!("{rel}: {e} (run models/scaling/make.sh)")));
        let compiled = bgdsl_codegen::compile_text(&text)
            .unwrap_or_else(|_| fail(&format!("{rel} does not compile")));
        let scene = &compiled.scenes[0];
        let default_form = if default_opts.uses_tables(scene) {
            Form::Tables
        } else {
            Form::Lines
        };
        for &form in &args.forms {
            if form == Form::Lines
                && default_form != Form::Lines
                && scene.jacobian.len() > args.lines_max_nnz
            {
                eprintln!(
                    "scaling: {mesh}: {} nonzeros, straight-line form skipped (--lines-max-nnz {})",
                    scene.jacobian.len(),
                    args.lines_max_nnz
                );
                continue;
            }
            let row = measure(&args, &target, mesh, form, form == default_form);
            eprintln!(
                "scaling: {mesh} {}: gen {:.2} s, compile {:.1} s, {:.0} KB, {:.0} ns",
                form.name(),
                row.gen_s,
                row.compile_s,
                row.code_kb,
                row.derivative_ns
            );
            rows.push(row);
        }
    }

    let rustc = Command::new("rustc")
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "Measured on {} by `cargo run --release -p bgdsl-bench --bin scaling` ({rustc}, {cores} \
         cores; default table threshold {} nonzeros, `*` marks the form a mesh gets by default).\n",
        today(),
        default_opts.table_threshold
    );
    println!(
        "| mesh | states | nonzeros | form | ops | gen s | compile s | code KB | derivative ns | ns / nonzero |"
    );
    println!("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    for r in &rows {
        println!(
            "| {} | {} | {} | {}{} | {} | {:.2} | {:.1} | {:.0} | {:.0} | {:.2} |",
            r.mesh,
            r.states,
            r.nnz,
            r.form.name(),
            if r.default_form { " *" } else { "" },
            r.ops,
            r.gen_s,
            r.compile_s,
            r.code_kb,
            r.derivative_ns,
            r.derivative_ns / r.nnz as f64
        );
    }
    println!("\nSlope of ln(derivative ns) against ln(nonzeros), least squares:\n");
    println!("{}", slope_line(&rows, "default form", |r| r.default_form));
    println!(
        "{}",
        slope_line(&rows, "straight-line", |r| r.form == Form::Lines)
    );
    println!(
        "{}",
        slope_line(&rows, "tables", |r| r.form == Form::Tables)
    );
    println!("\nGenerate + compile of each form, against the 60 s target:\n");
    for r in &rows {
        let total = r.gen_s + r.compile_s;
        println!(
            "- {} {}: {:.1} s ({})",
            r.mesh,
            r.form.name(),
            total,
            if total < 60.0 { "< 60 s" } else { "over 60 s" }
        );
    }
}
