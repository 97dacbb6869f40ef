//! Simulators generated from the model files in `models/` by `bgsim generate` and checked in,
//! so a user (or an embedded target) can depend on them without running the compiler.
//! `#![no_std]`, no `alloc`, no panics in the derivative. The test `tests/suite/up_to_date.rs`
//! fails when a file here differs from what the generator writes today; `BGDSL_BLESS=1 cargo
//! test -p bgdsl-generated` (or `bgsim generate ... -o ...`) rewrites them.
#![no_std]

include!("fingertip.rs");

/// The fingertip in table form (every scene over the table threshold): loops over constant
/// sparse arrays instead of straight-line code, as large meshes get.
pub mod tables {
    include!("fingertip_tables.rs");
}

/// The fingertip in single precision (`--precision f32`): `f32` states, constants and
/// arithmetic for targets without a double-precision FPU. Each scene implements
/// `bgdsl::System<f32>` (driven by `bgdsl::fixed`) and `bgdsl::System<f64>` (rounding to `f32`
/// inside, for every integrator of `bgdsl::integrate`).
pub mod single {
    include!("fingertip_f32.rs");
}
include!("mass_spring_damper.rs");

// A small non-autonomous model (step, pulse and sine loads): its scenes carry `BREAKPOINTS` and
// a straight-line `time_derivative`, for review and for the straight-line and no_std checks.
include!("two_mass_loads.rs");
