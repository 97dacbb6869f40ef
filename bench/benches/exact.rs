//! The exact step of case1 (56 states) in its two forms, side by side in one run: the emitted
//! column form (`exact_step`, axpys over `PHI_COLS`, vectorized) and the row form the emitter
//! wrote before (a dependent dot product per row over `Phi` row-major, reproduced here as the
//! reference); and the whole embedded run, 100 steps of 0.1 s with the outputs at each of the
//! 101 samples, in each form; and r4 alone at every sample, in the column form and in the modal
//! form (`modal_step` and two rows of `V`).
//!
//! `cargo bench -p bgdsl-bench --bench exact`; report the minimum of criterion's samples.

use bgdsl_generated::fingertip::case1 as s;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

/// `Phi` row-major, transposed from the emitted column-major `PHI_COLS` (the scene emits the
/// map in the one layout its step uses).
static PHI: [[f64; s::N]; s::N] = {
    let mut rows = [[0.0; s::N]; s::N];
    let mut j = 0;
    while j < s::N {
        let mut i = 0;
        while i < s::N {
            rows[i][j] = s::PHI_COLS[j][i];
            i += 1;
        }
        j += 1;
    }
    rows
};

/// The row form: `x <- Phi x + gamma`, one dot product per row.
#[inline]
fn step_rows(x: &mut [f64; s::N]) {
    let x0 = *x;
    for ((xi, prow), g) in x.iter_mut().zip(PHI.iter()).zip(s::GAMMA.iter()) {
        let mut acc = *g;
        for (p, xj) in prow.iter().zip(x0.iter()) {
            acc += *p * *xj;
        }
        *xi = acc;
    }
}

fn run(step: impl Fn(&mut [f64; s::N]), y: &mut [[f64; s::NY]; 101]) {
    let mut x = [0.0; s::N];
    s::outputs(0.0, &x, &[], &mut y[0]);
    for (k, yk) in y.iter_mut().enumerate().skip(1) {
        step(black_box(&mut x));
        s::outputs(k as f64 * 0.1, &x, &[], yk);
    }
}

fn exact(c: &mut Criterion) {
    let x0: [f64; s::N] = core::array::from_fn(|i| 1e-3 * (0.7 * i as f64 + 0.3).sin());
    let mut g = c.benchmark_group("exact_step-case1");
    g.bench_function("columns", |b| {
        let mut x = x0;
        b.iter(|| {
            s::exact_step(black_box(&mut x), &[]);
            black_box(&mut x);
        })
    });
    g.bench_function("rows", |b| {
        let mut x = x0;
        b.iter(|| {
            step_rows(black_box(&mut x));
            black_box(&mut x);
        })
    });
    g.finish();
    let mut y = [[0.0; s::NY]; 101];
    let mut g = c.benchmark_group("exact_run-case1");
    g.bench_function("columns", |b| {
        b.iter(|| {
            run(|x| s::exact_step(x, &[]), &mut y);
            black_box(&mut y);
        })
    });
    g.bench_function("rows", |b| {
        b.iter(|| {
            run(step_rows, &mut y);
            black_box(&mut y);
        })
    });
    // r4 alone (two states) at every sample: the state form steps all 56 states (N^2
    // multiply-adds), the modal form steps N modal coordinates and reads two rows of V.
    let pos = |name: &str| s::STATE_NAMES.iter().position(|&n| n == name).unwrap();
    let (ix, iy) = (pos("K[r4.x]"), pos("K[r4.y]"));
    let mut r4 = [[0.0; 2]; 101];
    g.bench_function("columns, r4 only", |b| {
        b.iter(|| {
            let mut x = [0.0; s::N];
            for (k, r) in r4.iter_mut().enumerate() {
                if k > 0 {
                    s::exact_step(black_box(&mut x), &[]);
                }
                *r = [x[ix], x[iy]];
            }
            black_box(&mut r4);
        })
    });
    g.bench_function("modal, r4 only", |b| {
        b.iter(|| {
            let mut z = [0.0; s::N];
            s::to_modal(black_box(&[0.0; s::N]), &mut z);
            for (k, r) in r4.iter_mut().enumerate() {
                if k > 0 {
                    s::modal_step(black_box(&mut z), &[]);
                }
                *r = [
                    s::modal_state(ix, &z).unwrap_or(0.0),
                    s::modal_state(iy, &z).unwrap_or(0.0),
                ];
            }
            black_box(&mut r4);
        })
    });
    g.finish();
}

criterion_group!(benches, exact);
criterion_main!(benches);
