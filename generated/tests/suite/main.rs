//! The integration tests of `bgdsl-generated`, one test binary with a module per topic: one build and one
//! link for the crate instead of one per file, and the tests of every module run in parallel.
//! One module: `cargo test -p bgdsl-generated --test suite -- MODULE::`.

mod straight_line;
mod tables;
mod up_to_date;
