//! The integration tests of `bgdsl`, one test binary with a module per topic: one build and one
//! link for the crate instead of one per file, and the tests of every module run in parallel.
//! One module: `cargo test -p bgdsl --test suite -- MODULE::`.

mod admissible;
mod banded;
mod common;
mod convergence;
mod discontinuities;
mod errors;
mod exact_and_energy;
mod global_error;
mod stepper;
mod stiff;
