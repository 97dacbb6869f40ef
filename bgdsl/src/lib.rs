//! bgdsl: bond-graph and finite-element models compiled to specialized simulators.
//!
//! The [`model!`] macro reads a model description, performs causality analysis and FEM assembly
//! at compile time and emits, for each scene, a module of straight-line Rust on fixed-size
//! arrays. Every emitted scene also implements [`System`], the slice-based interface that the
//! integrators in [`integrate`] drive; the run-time twin (`bgdsl-runtime`) implements the same
//! trait, so one integrator code serves both engines and comparisons between them are fair.
//!
//! This crate is `#![no_std]` and never allocates.
#![no_std]

#[cfg(feature = "macros")]
pub use bgdsl_macro::model;

pub mod integrate;
pub mod math;
pub mod system;

pub use system::{StateKind, System};
