//! The integration tests of `bgdsl-codegen`, one test binary with a module per topic: one build and one
//! link for the crate instead of one per file, and the tests of every module run in parallel.
//! One module: `cargo test -p bgdsl-codegen --test suite -- MODULE::`.

mod algebraic_loops;
mod check_values;
mod deep_input;
mod diagnostics_api;
mod fem_convergence;
mod fem_cst;
mod fem_errors;
mod fem_fingertip;
mod fem_patch;
mod fem_proptest;
mod fuzz_parser;
mod long_mesh_steps;
mod macro_errors;
mod scene_params;
