//! The code-generation forms, each against the twin: derivative forms, the table form, single
//! precision, and the time functions with their tables.
//!
//! The crate's tests are three binaries, so that they build side by side and each links once;
//! one module: `cargo test -p bgdsl-tests --test forms -- MODULE::`.

mod derivative_forms;
mod single_precision;
mod table_form;
mod time_functions;
