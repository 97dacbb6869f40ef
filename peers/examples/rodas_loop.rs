//! Runs one bgdsl setting of the peers benchmark many times, for a profiler.
//! `cargo run --release -p bgdsl-peers --example rodas_loop -- [rodas5|rodas4|...] RTOL ATOL ITERS`
use bgdsl::integrate::Method;
use bgdsl_peers::generated::{Atol, simulate};
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let method: Method = a.first().map_or("rodas5", |s| s).parse().expect("method");
    let rtol: f64 = a.get(1).map_or(3e-5, |s| s.parse().unwrap());
    let atol: f64 = a.get(2).map_or(3e-9, |s| s.parse().unwrap());
    let iters: usize = a.get(3).map_or(2000, |s| s.parse().unwrap());
    let p = bgdsl_peers::Problem::assemble();
    let (r4, work) = simulate(&p, method, rtol, Atol::Scalar(atol), &[]).expect("runs");
    let err = bgdsl_peers::error(&r4, &p.reference);
    println!("{method} rtol {rtol:e} atol {atol:e}: error {err:.3e}, {work}");
    // The fastest of ten batches: on a shared machine the mean drifts with the load.
    let mut s = 0.0;
    let mut best = f64::INFINITY;
    for _ in 0..10 {
        let t0 = Instant::now();
        for _ in 0..iters.div_ceil(10) {
            s += simulate(&p, method, rtol, Atol::Scalar(atol), &[])
                .unwrap()
                .0[50][1];
        }
        best = best.min(t0.elapsed().as_secs_f64() / iters.div_ceil(10) as f64);
    }
    println!("{:.1} us per run, fastest batch of ten ({s:e})", best * 1e6);
}
