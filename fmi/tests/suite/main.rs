//! The integration tests of `bgdsl-fmi`, one test binary with a module per topic: one build and one
//! link for the crate instead of one per file, and the tests of every module run in parallel.
//! One module: `cargo test -p bgdsl-fmi --test suite -- MODULE::`.

mod abi;
mod xml;
