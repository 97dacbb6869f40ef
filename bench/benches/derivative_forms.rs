//! Calibration of the derivative-form cost model (`codegen/src/emit/forms.rs`): each form
//! (`form = straight | dense | tables | blocks`) of four linear scenes of different sizes, side by side
//! in one run, and after the run a table of the fastest sample of each against the cost
//! model's estimate for it (`bgdsl_codegen::emit::derivative_costs`), so a drift of the
//! model from the machine shows as a ratio away from 1.
//!
//! `cargo bench -p bgdsl-bench --bench derivative_forms` (add `-- --measurement-time 4` for
//! steadier figures). Also times case1's `jacobian` (a copy of `A_VALUES`) against the same
//! copy from a `static` with `copy_from_slice`.

use bgdsl_bench::{criterion_home, fastest_ns, group_id, test_state, workspace_root};
use bgdsl_codegen::emit::{Form, derivative_costs};
use criterion::Criterion;
use std::hint::black_box;
use std::time::Duration;

macro_rules! forms {
    ($name:ident, $scene:ident, $file:tt) => {
        mod $name {
            pub mod straight {
                bgdsl::model!(form = straight, scenes = [$scene], file = $file);
            }
            pub mod dense {
                bgdsl::model!(form = dense, scenes = [$scene], file = $file);
            }
            pub mod tables {
                bgdsl::model!(form = tables, scenes = [$scene], file = $file);
            }
            pub mod blocks {
                bgdsl::model!(form = blocks, scenes = [$scene], file = $file);
            }
        }
    };
}

forms!(fingertip, case1, "../models/fingertip.bg");
forms!(msd, nominal, "../models/mass_spring_damper.bg");
forms!(mesh12x4, case1, "../models/scaling/fingertip_12x4.bg");
forms!(mesh24x8, case1, "../models/scaling/fingertip_24x8.bg");

/// The benchmarks: `(label, model file, scene)`; the forms are `FORMS`.
const SCENES: [(&str, &str, &str); 4] = [
    ("fingertip_case1", "models/fingertip.bg", "case1"),
    ("msd_nominal", "models/mass_spring_damper.bg", "nominal"),
    (
        "mesh12x4_case1",
        "models/scaling/fingertip_12x4.bg",
        "case1",
    ),
    (
        "mesh24x8_case1",
        "models/scaling/fingertip_24x8.bg",
        "case1",
    ),
];
const FORMS: [Form; 4] = [Form::Straight, Form::Dense, Form::Tables, Form::Blocks];

macro_rules! bench_derivative {
    ($c:expr, $label:expr, $variant:literal, $($m:ident)::+) => {{
        use $($m)::+ as s;
        let mut x = [0.0; s::N];
        x.copy_from_slice(&test_state(s::N));
        let u = [0.0; s::NU];
        let mut dx = [0.0; s::N];
        $c.benchmark_group(group_id("forms_derivative", $label))
            .bench_function($variant, |b| {
                b.iter(|| {
                    s::derivative(black_box(0.0), black_box(&x), black_box(&u), &mut dx);
                    black_box(&mut dx);
                })
            });
    }};
}

fn jacobian_copies(c: &mut Criterion) {
    use fingertip::straight::fingertip::case1 as s;
    static A: [f64; s::JAC_NNZ] = s::A_VALUES;
    let x = [0.0; s::N];
    let mut jac = [0.0; s::JAC_NNZ];
    let mut g = c.benchmark_group(group_id("forms_jacobian", "fingertip_case1"));
    g.bench_function("const", |b| {
        b.iter(|| {
            s::jacobian(black_box(0.0), black_box(&x), &[], &mut jac);
            black_box(&mut jac);
        })
    });
    g.bench_function("static", |b| {
        b.iter(|| {
            jac.copy_from_slice(black_box(&A));
            black_box(&mut jac);
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_derivative!(
        c,
        "fingertip_case1",
        "straight",
        fingertip::straight::fingertip::case1
    );
    bench_derivative!(
        c,
        "fingertip_case1",
        "dense",
        fingertip::dense::fingertip::case1
    );
    bench_derivative!(
        c,
        "fingertip_case1",
        "tables",
        fingertip::tables::fingertip::case1
    );
    bench_derivative!(
        c,
        "msd_nominal",
        "straight",
        msd::straight::mass_spring_damper::nominal
    );
    bench_derivative!(
        c,
        "msd_nominal",
        "dense",
        msd::dense::mass_spring_damper::nominal
    );
    bench_derivative!(
        c,
        "msd_nominal",
        "tables",
        msd::tables::mass_spring_damper::nominal
    );
    bench_derivative!(
        c,
        "mesh12x4_case1",
        "straight",
        mesh12x4::straight::fingertip_12x4::case1
    );
    // 208 states > 64: `form = dense` gives tables; timed under its own name all the same.
    bench_derivative!(
        c,
        "mesh12x4_case1",
        "dense",
        mesh12x4::dense::fingertip_12x4::case1
    );
    bench_derivative!(
        c,
        "mesh12x4_case1",
        "tables",
        mesh12x4::tables::fingertip_12x4::case1
    );
    bench_derivative!(
        c,
        "fingertip_case1",
        "blocks",
        fingertip::blocks::fingertip::case1
    );
    bench_derivative!(
        c,
        "msd_nominal",
        "blocks",
        msd::blocks::mass_spring_damper::nominal
    );
    bench_derivative!(
        c,
        "mesh12x4_case1",
        "blocks",
        mesh12x4::blocks::fingertip_12x4::case1
    );
    bench_derivative!(
        c,
        "mesh24x8_case1",
        "straight",
        mesh24x8::straight::fingertip_24x8::case1
    );
    bench_derivative!(
        c,
        "mesh24x8_case1",
        "dense",
        mesh24x8::dense::fingertip_24x8::case1
    );
    bench_derivative!(
        c,
        "mesh24x8_case1",
        "tables",
        mesh24x8::tables::fingertip_24x8::case1
    );
    bench_derivative!(
        c,
        "mesh24x8_case1",
        "blocks",
        mesh24x8::blocks::fingertip_24x8::case1
    );
    jacobian_copies(c);
}

/// The fastest sample of each form against the model's estimate.
fn calibration_table() {
    let home = criterion_home();
    println!("\n| scene | form | fastest ns | estimated ns | fastest / estimated |");
    println!("| --- | --- | ---: | ---: | ---: |");
    for (label, file, scene) in SCENES {
        let text = std::fs::read_to_string(workspace_root().join(file)).expect("model file");
        let compiled = bgdsl_codegen::compile_text(&text).expect("the model compiles");
        let s = compiled
            .scenes
            .iter()
            .find(|s| s.scene == scene)
            .expect("scene");
        let costs = derivative_costs(s);
        for form in FORMS {
            let est = match form {
                Form::Dense => costs.dense,
                Form::Tables => costs.tables,
                Form::Blocks => costs.blocks,
                _ => Some(costs.straight),
            };
            let got = fastest_ns(&home, "forms_derivative", label, form.name());
            let (Some(est), Some(got)) = (est, got) else {
                println!(
                    "| {label} | {} | {got:?} | - (not admitted) | - |",
                    form.name()
                );
                continue;
            };
            println!(
                "| {label} | {} | {got:.1} | {est:.1} | {:.2} |",
                form.name(),
                got / est
            );
        }
    }
    for v in ["const", "static"] {
        if let Some(ns) = fastest_ns(&home, "forms_jacobian", "fingertip_case1", v) {
            println!("fingertip_case1 jacobian, {v} copy: {ns:.1} ns (fastest sample)");
        }
    }
}

fn main() {
    let mut c = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_millis(1500))
        .sample_size(50)
        .configure_from_args();
    benches(&mut c);
    c.final_summary();
    calibration_table();
}
