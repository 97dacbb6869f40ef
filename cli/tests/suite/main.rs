//! The integration tests of `bgsim`, one test binary with a module per topic: one build and one
//! link for the crate instead of one per file, and the tests of every module run in parallel.
//! One module: `cargo test -p bgsim --test suite -- MODULE::`.

mod check_input;
mod cli;
mod cli_doc;
mod inputs;
mod linearize;
mod paper;
mod report;
mod simulate_checks;
mod static_solve;
mod stats;
