//! A controller in the loop: a PI controller holds r4 of the fingertip pad at a set-point by
//! the vertical force at r4, sampled at 1 kHz, in `f32`, `no_std`, with no allocation.
//!
//! The plant is `models/fingertip_driven.bg` (case3_damped's pad with `load.r4 = input`),
//! compiled here in `f32`. Every sample the loop reads r4.uy from the state, updates the
//! controller, sets the new force (held over the sample) and advances the stepper by one
//! sample. The stepper lives on a [`Storage`] array whose size is a constant, so the whole
//! loop runs on the stack; `probe/` links this same file into a `no_std` staticlib with an
//! undefined panic handler, which proves the loop has no panic path, and
//! `tests/tests/paper/controller.rs` proves it allocates nothing.
//!
//! This file uses `core` only: the probe includes it with `#[path]`.

use bgdsl::integrate::{Error, Integrator, Method, Options, Storage};

bgdsl::model!(file = "../models/fingertip_driven.bg", precision = f32);

/// The plant's scene module: `N` = 56 states, `NU` = 2 inputs (the force at r4, x and y).
pub use fingertip_driven::driven as plant;

/// The sample period, s (the scene's `sample`, so `exact` uses its compile-time map).
pub const PERIOD: f64 = 0.001;
/// The set-point of r4.uy, m: 0.2 mm down, about 0.91 mN of static force.
pub const SET_POINT: f32 = -2.0e-4;
/// Proportional gain, N/m.
pub const KP: f32 = 100.0;
/// Integral gain, N/(m s).
pub const KI: f32 = 500.0;

/// Storage for either method the loop offers in `f32`: `exact` on the compile-time map
/// (`2 + 4 * 56` entries) or `rk4` (its stages and the stability guard's scratch).
pub const REAL_LEN: usize = max(
    Method::exact_map_workspace_len(plant::N, plant::NU),
    Method::Rk4.workspace_len(plant::N, plant::JAC_NNZ, plant::NU),
);

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// The stepper's storage: no index part (neither method factors a matrix).
pub type PlantStorage = Storage<f32, REAL_LEN, 0>;

/// A PI controller with its integral state.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pi {
    /// Proportional gain.
    pub kp: f32,
    /// Integral gain.
    pub ki: f32,
    /// The integral of the error so far.
    pub integral: f32,
}

impl Pi {
    /// The command for `error`, integrating it over the sample `dt` (forward Euler, as a
    /// sampled controller does).
    pub fn update(&mut self, error: f32, dt: f32) -> f32 {
        self.integral += error * dt;
        self.kp * error + self.ki * self.integral
    }
}

/// Runs the loop for `samples` samples with `method` (`exact` or `rk4` at the sample
/// period) on `storage`, writing r4.uy at the start of each sample into `trace` (as many
/// as it holds). Returns r4.uy at the end.
pub fn run(
    method: Method,
    storage: &mut PlantStorage,
    samples: usize,
    trace: &mut [f32],
) -> Result<f32, Error> {
    let opts = Options {
        h: Some(PERIOD),
        ..Options::DEFAULT
    };
    let mut sim = Integrator::new(&plant::Scene, method, &opts, storage.workspace())?;
    let mut pi = Pi {
        kp: KP,
        ki: KI,
        integral: 0.0,
    };
    let mut x = plant::X0;
    let mut u = [0.0f32; plant::NU];
    let mut y = [0.0f32; 2];
    let mut out = trace.iter_mut();
    for k in 0..samples {
        let t = k as f64 * PERIOD;
        plant::outputs(t as f32, &x, &u, &mut y);
        if let Some(o) = out.next() {
            *o = y[1];
        }
        u[1] = pi.update(SET_POINT - y[1], PERIOD as f32);
        sim.set_inputs(&u)?;
        sim.advance_to((k + 1) as f64 * PERIOD, &mut x)?;
    }
    plant::outputs((samples as f64 * PERIOD) as f32, &x, &u, &mut y);
    Ok(y[1])
}
