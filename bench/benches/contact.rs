//! Cost of contact (issue #10): derivative and Jacobian of the contact scenes, generated
//! straight-line code against the interpreting twin, side by side in one run, at a static
//! rest state with the contact active (several candidates within the barrier's reach):
//!
//! - `cylinder_6x2`: models/contact_cylinder.bg, scene `paper` (case1's 0.01 N through the
//!   cylinder; r3, r4, r5 in reach);
//! - `punch_6x2`: models/contact_punch.bg, scene `press` (every top node in reach);
//! - `hertz_24x8`, `hertz_48x16`: models/contact/hertz_*.bg, scene `press` at the input
//!   force 1.5708e-3 N (Hertz's a_H = 0.2 h).
//!
//! The rest states come from the workspace's static solve on the twin (not timed).
//! `cargo bench -p bgdsl-bench --bench contact` runs the first three;
//! `cargo bench -p bgdsl-bench --bench contact --features contact-48x16` adds the generated
//! 48 x 16 (a larger build, docs/CONTACT.md "The cost of contact"). Then
//! `cargo run --release -p bgdsl-bench --bin contact_table` prints the minima, medians and
//! ratios from `target/criterion/contact_*`.

use bgdsl::System;
use bgdsl_bench::workspace_root;
use bgdsl_runtime::RuntimeModel;
use bgdsl_studies::statics::{StaticOptions, input_path};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

bgdsl::model!(scenes = [paper], file = "../models/contact_cylinder.bg");
bgdsl::model!(scenes = [press], file = "../models/contact_punch.bg");
bgdsl::model!(scenes = [press], file = "../models/contact/hertz_24x8.bg");
#[cfg(feature = "contact-48x16")]
bgdsl::model!(scenes = [press], file = "../models/contact/hertz_48x16.bg");

/// The Hertz scenes' input force (N, down): a_H = 0.2 h.
const HERTZ_PUSH: f64 = -1.5708e-3;

/// The twin of `scene` of `file`, its inputs and its static rest state at those inputs,
/// reached by load steps from the undeformed state.
fn rest(file: &str, scene: &str) -> (bgdsl_runtime::Scene, Vec<f64>, Vec<f64>) {
    let model = RuntimeModel::load(&workspace_root().join(file)).expect("the model loads");
    let sys = model.scene(scene).expect("the scene exists");
    let u: Vec<f64> = vec![HERTZ_PUSH; sys.n_inputs()];
    let mut x = vec![0.0; sys.n_states()];
    sys.initial_state(&mut x);
    let opts = StaticOptions {
        max_iterations: 200,
        ..StaticOptions::default()
    };
    let steps: Vec<Vec<f64>> = if u.is_empty() {
        vec![Vec::new()]
    } else {
        (1..=8).map(|k| vec![HERTZ_PUSH * k as f64 / 8.0]).collect()
    };
    let (_, err) = input_path(&sys, &steps, &mut x, &opts);
    assert!(err.is_none(), "{file}: static rest: {err:?}");
    let gaps = sys.constraint_values(0.0, &x, &u);
    let dhat = if file.contains("hertz") { 2e-6 } else { 2e-4 };
    let in_reach = gaps.iter().filter(|&&g| g < dhat).count();
    assert!(gaps.iter().all(|&g| g > 0.0), "{file}: a gap closed");
    eprintln!("{file}: {} states, {in_reach} candidates in reach", x.len());
    (sys, u, x)
}

macro_rules! bench_generated {
    ($c:expr, $group:expr, $x:expr, $u:expr, $($m:ident)::+) => {{
        use $($m)::+ as s;
        let mut x = [0.0; s::N];
        x.copy_from_slice($x);
        let mut u = [0.0; s::NU];
        u.copy_from_slice($u);
        let mut dx = [0.0; s::N];
        let mut jac = [0.0; s::JAC_NNZ];
        $c.benchmark_group(format!("contact_derivative_{}", $group))
            .bench_function("generated", |b| {
                b.iter(|| {
                    s::derivative(black_box(0.0), black_box(&x), black_box(&u), &mut dx);
                    black_box(&mut dx);
                })
            });
        $c.benchmark_group(format!("contact_jacobian_{}", $group))
            .bench_function("generated", |b| {
                b.iter(|| {
                    s::jacobian(black_box(0.0), black_box(&x), black_box(&u), &mut jac);
                    black_box(&mut jac);
                })
            });
    }};
}

fn bench_twin(c: &mut Criterion, group: &str, sys: &bgdsl_runtime::Scene, x: &[f64], u: &[f64]) {
    let mut dx = vec![0.0; sys.n_states()];
    let mut jac = vec![0.0; sys.jacobian_nnz()];
    c.benchmark_group(format!("contact_derivative_{group}"))
        .bench_function("twin", |b| {
            b.iter(|| {
                sys.derivative(black_box(0.0), black_box(x), black_box(u), &mut dx);
                black_box(&mut dx);
            })
        });
    c.benchmark_group(format!("contact_jacobian_{group}"))
        .bench_function("twin", |b| {
            b.iter(|| {
                sys.jacobian(black_box(0.0), black_box(x), black_box(u), &mut jac);
                black_box(&mut jac);
            })
        });
}

fn contact(c: &mut Criterion) {
    let (sys, u, x) = rest("models/contact_cylinder.bg", "paper");
    bench_generated!(c, "cylinder_6x2", &x, &u, contact_cylinder::paper);
    bench_twin(c, "cylinder_6x2", &sys, &x, &u);
    let (sys, u, x) = rest("models/contact_punch.bg", "press");
    bench_generated!(c, "punch_6x2", &x, &u, contact_punch::press);
    bench_twin(c, "punch_6x2", &sys, &x, &u);
    let (sys, u, x) = rest("models/contact/hertz_24x8.bg", "press");
    bench_generated!(c, "hertz_24x8", &x, &u, hertz_24x8::press);
    bench_twin(c, "hertz_24x8", &sys, &x, &u);
    let (sys, u, x) = rest("models/contact/hertz_48x16.bg", "press");
    #[cfg(feature = "contact-48x16")]
    bench_generated!(c, "hertz_48x16", &x, &u, hertz_48x16::press);
    bench_twin(c, "hertz_48x16", &sys, &x, &u);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40);
    targets = contact
}
criterion_main!(benches);
