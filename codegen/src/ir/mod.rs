//! The intermediate representation below every phase: the hash-consed expression DAG that
//! `sema` lowers parsed expressions into, `lower` and `equations` build the scenes'
//! equations in, and `emit` and the run-time twin walk.

pub mod dag;
pub mod index;
