//! Cost of the Neo-Hookean CST (issue #11): derivative and Jacobian of the fingertip's case1
//! (models/large_deformation/), linear and Neo-Hookean, on the 6 x 2 and 24 x 8 meshes, as
//! generated straight-line code and on the interpreting twin, side by side in one run, at the
//! same deformed state (case1's static deflection shape scaled into every element's J > 0).
//!
//! `cargo bench -p bgdsl-bench --bench neo_hookean`; the medians and minima are in
//! `target/criterion/neo_hookean_*` and docs/FEM.md quotes them.

use bgdsl::System;
use bgdsl_bench::{test_state, workspace_root};
use bgdsl_runtime::RuntimeModel;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

bgdsl::model!(
    scenes = [case1],
    file = "../models/large_deformation/linear_6x2.bg"
);
bgdsl::model!(
    scenes = [case1],
    file = "../models/large_deformation/neo_hookean_6x2.bg"
);
bgdsl::model!(
    scenes = [case1],
    file = "../models/large_deformation/linear_24x8.bg"
);
bgdsl::model!(
    scenes = [case1],
    file = "../models/large_deformation/neo_hookean_24x8.bg"
);

/// A deformed state: `test_state`'s pattern at 1e-4 m (and 1e-4 kg m/s), well inside
/// every element's admissible set, so the Neo-Hookean law runs its general path.
fn state(n: usize) -> Vec<f64> {
    test_state(n).into_iter().map(|v| 0.1 * v).collect()
}

macro_rules! bench_generated {
    ($c:expr, $group:expr, $variant:expr, $($m:ident)::+) => {{
        use $($m)::+ as s;
        let v = state(s::N);
        let mut x = [0.0; s::N];
        x.copy_from_slice(&v);
        let u = [0.0; s::NU];
        let mut dx = [0.0; s::N];
        let mut jac = [0.0; s::JAC_NNZ];
        $c.benchmark_group(format!("neo_hookean_derivative_{}", $group))
            .bench_function($variant, |b| {
                b.iter(|| {
                    s::derivative(black_box(0.0), black_box(&x), black_box(&u), &mut dx);
                    black_box(&mut dx);
                })
            });
        $c.benchmark_group(format!("neo_hookean_jacobian_{}", $group))
            .bench_function($variant, |b| {
                b.iter(|| {
                    s::jacobian(black_box(0.0), black_box(&x), black_box(&u), &mut jac);
                    black_box(&mut jac);
                })
            });
    }};
}

fn bench_twin(c: &mut Criterion, group: &str, variant: &str, file: &str) {
    let model = RuntimeModel::load(&workspace_root().join(file)).expect("the model loads");
    let sys = model.scene("case1").expect("case1");
    let n = sys.n_states();
    let x = state(n);
    let u = vec![0.0; sys.n_inputs()];
    let mut dx = vec![0.0; n];
    let mut jac = vec![0.0; sys.jacobian_nnz()];
    c.benchmark_group(format!("neo_hookean_derivative_{group}"))
        .bench_function(variant, |b| {
            b.iter(|| {
                sys.derivative(black_box(0.0), black_box(&x), black_box(&u), &mut dx);
                black_box(&mut dx);
            })
        });
    c.benchmark_group(format!("neo_hookean_jacobian_{group}"))
        .bench_function(variant, |b| {
            b.iter(|| {
                sys.jacobian(black_box(0.0), black_box(&x), black_box(&u), &mut jac);
                black_box(&mut jac);
            })
        });
}

fn neo_hookean(c: &mut Criterion) {
    bench_generated!(c, "6x2", "linear_generated", linear_6x2::case1);
    bench_generated!(c, "6x2", "neo_hookean_generated", neo_hookean_6x2::case1);
    bench_twin(
        c,
        "6x2",
        "linear_twin",
        "models/large_deformation/linear_6x2.bg",
    );
    bench_twin(
        c,
        "6x2",
        "neo_hookean_twin",
        "models/large_deformation/neo_hookean_6x2.bg",
    );
    bench_generated!(c, "24x8", "linear_generated", linear_24x8::case1);
    bench_generated!(c, "24x8", "neo_hookean_generated", neo_hookean_24x8::case1);
    bench_twin(
        c,
        "24x8",
        "linear_twin",
        "models/large_deformation/linear_24x8.bg",
    );
    bench_twin(
        c,
        "24x8",
        "neo_hookean_twin",
        "models/large_deformation/neo_hookean_24x8.bg",
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40);
    targets = neo_hookean
}
criterion_main!(benches);
