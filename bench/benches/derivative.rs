//! Derivative and Jacobian of the paper's five scenes, five ways, side by side in one run:
//! the generated straight-line code, the generated table form, `A x + c` assembled at run time
//! with `A` dense and in CSR (`LinearScene`), and the interpreting twin.
//!
//! `cargo bench -p bgdsl-bench --bench derivative`, then
//! `cargo run --release -p bgdsl-bench --bin report` prints the tables of
//! `docs/PERFORMANCE.md`. Inputs and outputs pass through `black_box`, so the straight-line code
//! cannot be folded into constants or its stores dropped.

use bgdsl::System;
use bgdsl_bench::{SCENES, group_id, test_state, workspace_root};
use bgdsl_runtime::{LinearScene, RuntimeModel};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

/// Benchmarks one generated scene module: its `derivative` and `jacobian` on fixed arrays.
macro_rules! bench_generated {
    ($c:expr, $scene:expr, $variant:literal, $($m:ident)::+) => {{
        use $($m)::+ as s;
        let v = test_state(s::N);
        let mut x = [0.0; s::N];
        x.copy_from_slice(&v);
        let u = [0.0; s::NU];
        let mut dx = [0.0; s::N];
        let mut jac = [0.0; s::JAC_NNZ];
        $c.benchmark_group(group_id("derivative", $scene))
            .bench_function($variant, |b| {
                b.iter(|| {
                    s::derivative(black_box(0.0), black_box(&x), black_box(&u), &mut dx);
                    black_box(&mut dx);
                })
            });
        $c.benchmark_group(group_id("jacobian", $scene))
            .bench_function($variant, |b| {
                b.iter(|| {
                    s::jacobian(black_box(0.0), black_box(&x), black_box(&u), &mut jac);
                    black_box(&mut jac);
                })
            });
    }};
}

/// Benchmarks a run-time [`System`] (slices, dynamic sizes) on the same state.
fn bench_system<S: System>(c: &mut Criterion, scene: &str, variant: &str, sys: &S) {
    let n = sys.n_states();
    let x = test_state(n);
    let u = vec![0.0; sys.n_inputs()];
    let mut dx = vec![0.0; n];
    let mut jac = vec![0.0; sys.jacobian_nnz()];
    c.benchmark_group(group_id("derivative", scene))
        .bench_function(variant, |b| {
            b.iter(|| {
                sys.derivative(
                    black_box(0.0),
                    black_box(&x),
                    black_box(&u),
                    black_box(&mut dx),
                );
                black_box(&mut dx);
            })
        });
    c.benchmark_group(group_id("jacobian", scene))
        .bench_function(variant, |b| {
            b.iter(|| {
                sys.jacobian(
                    black_box(0.0),
                    black_box(&x),
                    black_box(&u),
                    black_box(&mut jac),
                );
                black_box(&mut jac);
            })
        });
}

fn runtime_variants(c: &mut Criterion, model: &RuntimeModel, scene: &str) {
    let load = || {
        model
            .scene(scene)
            .expect("the scene is in models/fingertip.bg")
    };
    let dense = LinearScene::dense(load()).expect("the paper's scenes are linear");
    let csr = LinearScene::csr(load()).expect("the paper's scenes are linear");
    bench_system(c, scene, "dense", &dense);
    bench_system(c, scene, "csr", &csr);
    bench_system(c, scene, "twin", &load());
}

fn fingertip(c: &mut Criterion) {
    let model = RuntimeModel::load(&workspace_root().join("models/fingertip.bg"))
        .expect("models/fingertip.bg loads");
    // Scene by scene, every variant next to the others, so drift between them stays small.
    for scene in SCENES {
        match scene {
            "case1" => {
                bench_generated!(c, scene, "generated", bgdsl_generated::fingertip::case1);
                bench_generated!(
                    c,
                    scene,
                    "tables",
                    bgdsl_generated::tables::fingertip::case1
                );
            }
            "case3_undamped" => {
                bench_generated!(
                    c,
                    scene,
                    "generated",
                    bgdsl_generated::fingertip::case3_undamped
                );
                bench_generated!(
                    c,
                    scene,
                    "tables",
                    bgdsl_generated::tables::fingertip::case3_undamped
                );
            }
            "case3_damped" => {
                bench_generated!(
                    c,
                    scene,
                    "generated",
                    bgdsl_generated::fingertip::case3_damped
                );
                bench_generated!(
                    c,
                    scene,
                    "tables",
                    bgdsl_generated::tables::fingertip::case3_damped
                );
            }
            "case4" => {
                bench_generated!(c, scene, "generated", bgdsl_generated::fingertip::case4);
                bench_generated!(
                    c,
                    scene,
                    "tables",
                    bgdsl_generated::tables::fingertip::case4
                );
            }
            "case5" => {
                bench_generated!(c, scene, "generated", bgdsl_generated::fingertip::case5);
                bench_generated!(
                    c,
                    scene,
                    "tables",
                    bgdsl_generated::tables::fingertip::case5
                );
            }
            other => unreachable!("no generated module for scene {other}"),
        }
        runtime_variants(c, &model, scene);
    }
}

criterion_group! {
    name = benches;
    // Modest times: 50 benchmarks in a few minutes on a shared two-core machine. Override on
    // the command line (`-- --measurement-time 5`) for steadier figures.
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_millis(1500))
        .sample_size(50);
    targets = fingertip
}
criterion_main!(benches);
