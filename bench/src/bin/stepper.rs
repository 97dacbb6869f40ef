//! The cost of one 1 kHz controller step: the PI loop of tests/src/controller.rs on the
//! fingertip pad with its force as an input (`models/fingertip_driven.bg`), in `f32` and in
//! `f64`, for each method that runs there. Each sample sets a new force and advances the
//! stepper by 1 ms; the time per sample is the minimum over repeats of a 2000-sample run,
//! divided by 2000 (CONVENTIONS §6: warm-up, minimum of many runs, `black_box` on the inputs and
//! the state).
//!
//! `cargo run --release -p bgdsl-bench --bin stepper` prints the table docs/EMBEDDING.md
//! quotes.

use std::hint::black_box;
use std::time::Instant;

use bgdsl::integrate::{Integrator, Method, Options, Stats, Workspace};

mod single {
    bgdsl::model!(file = "../models/fingertip_driven.bg", precision = f32);
}
mod double {
    bgdsl::model!(file = "../models/fingertip_driven.bg");
}

const SAMPLES: usize = 2000;
const PERIOD: f64 = 0.001;
const SET_POINT: f64 = -2.0e-4;
const REPEATS: usize = 7;

/// One timed loop in precision `$t` on scene module `$m`; returns (seconds per sample, stats).
macro_rules! timed_loop {
    ($t:ty, $m:path, $method:expr) => {{
        use $m as plant;
        let method: Method = $method;
        let mut real =
            vec![<$t>::default(); method.workspace_len(plant::N, plant::JAC_NNZ, plant::NU)];
        let mut index = vec![0usize; method.index_workspace_len(plant::N)];
        let mut best = f64::INFINITY;
        let mut stats = Stats::default();
        for _ in 0..REPEATS {
            let opts = Options {
                h: if method.is_adaptive() {
                    None
                } else {
                    Some(PERIOD)
                },
                ..Options::DEFAULT
            };
            let ws = Workspace::new(&mut real, &mut index);
            let mut sim = Integrator::new(&plant::Scene, method, &opts, ws).unwrap();
            let mut x = plant::X0;
            let mut u = [0.0 as $t; plant::NU];
            let mut y = [0.0 as $t; 2];
            let (mut integral, kp, ki) = (0.0 as $t, 100.0 as $t, 500.0 as $t);
            let start = Instant::now();
            for k in 0..SAMPLES {
                plant::outputs((k as f64 * PERIOD) as $t, &x, &u, &mut y);
                let e = SET_POINT as $t - y[1];
                integral += e * PERIOD as $t;
                u[1] = black_box(kp * e + ki * integral);
                sim.set_inputs(&u).unwrap();
                sim.advance_to((k + 1) as f64 * PERIOD, black_box(&mut x))
                    .unwrap();
            }
            best = best.min(start.elapsed().as_secs_f64() / SAMPLES as f64);
            stats = sim.stats();
            assert!(
                (y[1] as f64 - SET_POINT).abs() < 0.01 * SET_POINT.abs(),
                "{method}: {}",
                y[1]
            );
        }
        (best, stats)
    }};
}

fn row(precision: &str, method: Method, (secs, stats): (f64, Stats)) {
    println!(
        "| {precision} | `{method}` | {:.2} | {:.1} | {:.1} | {:.2} |",
        secs * 1e6,
        stats.f_evals as f64 / SAMPLES as f64,
        stats.accepted as f64 / SAMPLES as f64,
        stats.lu_decomps as f64 / SAMPLES as f64,
    );
}

fn main() {
    println!(
        "| precision | method | µs per 1 kHz step | f-evals per step | steps per sample | LU per step |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    for method in [Method::Exact, Method::Rk4] {
        row(
            "f32",
            method,
            timed_loop!(f32, single::fingertip_driven::driven, method),
        );
    }
    for method in [
        Method::Exact,
        Method::Rk4,
        Method::Trapezoid,
        Method::Rodas4,
        Method::Rodas5,
        Method::Esdirk34,
        Method::Radau5,
    ] {
        row(
            "f64",
            method,
            timed_loop!(f64, double::fingertip_driven::driven, method),
        );
    }
}
