//! The paper's fingertip through the whole pipeline: the generated scenes against the twin,
//! the integrators on the paper's cases, the stepper, the controller loop and driven loads.
//!
//! The crate's tests are three binaries, so that they build side by side and each links once;
//! one module: `cargo test -p bgdsl-tests --test paper -- MODULE::`.

mod controller;
mod driven_acceptance;
mod exact_stiff;
mod fingertip;
mod integrators_paper;
mod models;
mod stepper;
