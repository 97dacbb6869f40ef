//! The controller in the loop (tests/src/controller.rs): a PI controller holds r4 of the
//! fingertip pad at a set-point at 1 kHz in `f32`, the stepper advancing one sample per call
//! with the new force. The loop allocates nothing (a counting global allocator, in this test
//! binary only, reads 0 over the whole run) and the set-point error falls below 1 % within
//! 2 s, with `exact` (the compile-time step map, exact for a force held over the sample) and
//! with `rk4` at the sample period.

use bgdsl::integrate::Method;
use bgdsl_tests::controller::{self, PlantStorage, SET_POINT};

const SAMPLES: usize = 3000; // 3 s

#[test]
fn a_pi_controller_holds_r4_at_its_set_point_without_allocating() {
    for method in [Method::Exact, Method::Rk4] {
        let mut storage = PlantStorage::new();
        let mut trace = [0.0f32; SAMPLES];
        let mut result = None;
        let info = allocation_counter::measure(|| {
            result = Some(controller::run(method, &mut storage, SAMPLES, &mut trace));
        });
        let end = result.unwrap().unwrap();
        // The first time after which the error stays below 1 % of the set-point.
        let tol = 0.01 * SET_POINT.abs();
        let settled = trace
            .iter()
            .rposition(|y| (y - SET_POINT).abs() >= tol)
            .map_or(0, |k| k + 1);
        let peak = trace.iter().fold(0.0f32, |m, y| m.min(*y));
        println!(
            "{method}: r4.uy {end:.6e} m at 3 s (set-point {SET_POINT:e}), within 1 % from \
             t = {:.3} s, peak {peak:.4e} m; {} allocations, {} bytes",
            settled as f64 * controller::PERIOD,
            info.count_total,
            info.bytes_total
        );
        assert_eq!(info.count_total, 0, "{method}: the loop allocated");
        assert!(
            (settled as f64) * controller::PERIOD <= 2.0,
            "{method}: not within 1 % by 2 s (from {} s)",
            settled as f64 * controller::PERIOD
        );
        assert!((end - SET_POINT).abs() < tol, "{method}: {end}");
    }
}

/// The probe of the counter itself: a loop that does allocate is seen.
#[test]
fn the_counter_sees_an_allocation() {
    let info = allocation_counter::measure(|| {
        let v = std::hint::black_box(vec![1.0f32; 16]);
        std::hint::black_box(&v);
    });
    assert!(info.count_total >= 1);
}
