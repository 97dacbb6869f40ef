//! The no_std probe: exports each generated fingertip derivative with C linkage.
#![no_std]

use bgdsl_generated::fingertip;

/// The PI controller loop of tests/src/controller.rs, compiled here in `no_std`: its plant
/// comes from `bgdsl::model!(file = "../models/fingertip_driven.bg", precision = f32)`.
#[path = "../../tests/src/controller.rs"]
#[allow(dead_code)]
mod controller;

unsafe extern "C" {
    /// Deliberately undefined: if any exported function can reach a panic, the final link
    /// needs this symbol and fails.
    fn bgdsl_probe_panic_path_reached() -> !;
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    unsafe { bgdsl_probe_panic_path_reached() }
}

/// Exports the derivative of the scene module `$m` (a path) as `$name`.
macro_rules! export {
    ($name:ident, $($m:ident)::+) => {
        /// # Safety
        /// `x` and `dx` point to `N` doubles.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(t: f64, x: *const [f64; $($m)::+::N], dx: *mut [f64; $($m)::+::N]) {
            let (x, dx) = unsafe { (&*x, &mut *dx) };
            $($m)::+::derivative(t, x, &[], dx);
        }
    };
}

export!(probe_case1_derivative, fingertip::case1);
export!(probe_case3_undamped_derivative, fingertip::case3_undamped);
export!(probe_case3_damped_derivative, fingertip::case3_damped);
export!(probe_case4_derivative, fingertip::case4);
export!(probe_case5_derivative, fingertip::case5);

// The table form (loops over constant sparse arrays) must be panic-free too.
export!(probe_tables_case1_derivative, bgdsl_generated::tables::fingertip::case1);

/// The compile-time exact step (`x <- Phi x + gamma`).
///
/// # Safety
/// `x` points to 56 doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn probe_case1_exact_step(x: *mut [f64; 56]) {
    let x = unsafe { &mut *x };
    fingertip::case1::exact_step(x, &[]);
}

/// The modal form of the exact step: to modal coordinates, one step, one state back, all
/// states back (`modal_state` returns -1e300 for an index past the last state).
///
/// # Safety
/// `x` and `z` point to 56 doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn probe_case1_modal(x: *mut [f64; 56], z: *mut [f64; 56], i: usize) -> f64 {
    let (x, z) = unsafe { (&mut *x, &mut *z) };
    let m = fingertip::case1::modal_step;
    fingertip::case1::to_modal(x, z);
    m(z, &[]);
    fingertip::case1::from_modal(z, x);
    fingertip::case1::modal_state(i, z).unwrap_or(-1e300)
}

/// The undamped scene's modal form (its complex pairs as 2 x 2 rotation blocks) against its
/// exact step: ten steps from rest each, the max-norm difference relative to the exact state's
/// (infinite if the load left the pad at rest).
#[unsafe(no_mangle)]
pub extern "C" fn probe_case3_undamped_modal_error() -> f64 {
    use fingertip::case3_undamped as s;
    let (mut x, mut z, mut y) = ([0.0; s::N], [0.0; s::N], [0.0; s::N]);
    s::to_modal(&x, &mut z);
    for _ in 0..10 {
        s::exact_step(&mut x, &[]);
        s::modal_step(&mut z, &[]);
    }
    s::from_modal(&z, &mut y);
    let abs = |v: f64| if v < 0.0 { -v } else { v };
    let (mut scale, mut diff) = (0.0f64, 0.0f64);
    for (a, b) in x.iter().zip(&y) {
        scale = scale.max(abs(*a));
        diff = diff.max(abs(b - a));
    }
    if scale == 0.0 { f64::INFINITY } else { diff / scale }
}

/// The table-form energy loop.
///
/// # Safety
/// `x` points to 56 doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn probe_tables_case1_energy(x: *const [f64; 56]) -> f64 {
    let x = unsafe { &*x };
    bgdsl_generated::tables::fingertip::case1::energy(0.0, x, &[])
}

/// A non-autonomous scene's explicit time derivative (`∂f/∂t` of the two-mass model under
/// step, pulse and sine loads) must be panic-free too.
///
/// # Safety
/// `x` and `dfdt` point to 4 doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn probe_two_mass_time_derivative(t: f64, x: *const [f64; 4], dfdt: *mut [f64; 4]) {
    let (x, dfdt) = unsafe { (&*x, &mut *dfdt) };
    bgdsl_generated::two_mass_loads::mixed::time_derivative(t, x, &[], dfdt);
}

/// The single-precision fingertip (`--precision f32`): its derivative and exact step.
///
/// # Safety
/// `x` and `dx` point to 56 floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn probe_f32_case1_derivative(t: f32, x: *const [f32; 56], dx: *mut [f32; 56]) {
    let (x, dx) = unsafe { (&*x, &mut *dx) };
    bgdsl_generated::single::fingertip::case1::derivative(t, x, &[], dx);
}

/// # Safety
/// `x` points to 56 floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn probe_f32_case1_exact_step(x: *mut [f32; 56]) {
    let x = unsafe { &mut *x };
    bgdsl_generated::single::fingertip::case1::exact_step(x, &[]);
}

/// The controller in the loop: `samples` samples of the PI controller on the `f32` pad with
/// the stepper's `exact` method on its stack storage; r4.uy at the end (NaN on an error).
#[unsafe(no_mangle)]
pub extern "C" fn probe_controller_run(samples: u32) -> f32 {
    let mut storage = controller::PlantStorage::new();
    match controller::run(
        bgdsl::integrate::Method::Exact,
        &mut storage,
        samples as usize,
        &mut [],
    ) {
        Ok(y) => y,
        Err(_) => f32::NAN,
    }
}

/// The dense form of the derivative (`form = dense`: `A` column-major, one axpy per column)
/// and the Jacobian of a linear scene (one copy of `A_VALUES`), both panic-free.
mod dense {
    bgdsl::model!(form = dense, scenes = [case1], file = "../models/fingertip.bg");
}

export!(probe_dense_case1_derivative, dense::fingertip::case1);

/// The straight-line form (`form = straight`), beside the default the cost model chooses
/// (the block form for the fingertip's scenes).
mod straight {
    bgdsl::model!(form = straight, scenes = [case1], file = "../models/fingertip.bg");
}

export!(probe_straight_case1_derivative, straight::fingertip::case1);

/// # Safety
/// `x` points to 56 doubles, `jac` to `JAC_NNZ`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn probe_case1_jacobian(x: *const [f64; 56], jac: *mut [f64; fingertip::case1::JAC_NNZ]) {
    let (x, jac) = unsafe { (&*x, &mut *jac) };
    fingertip::case1::jacobian(0.0, x, &[], jac);
}
