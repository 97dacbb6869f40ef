//! Equations: from the causal bond graph to explicit state equations in an expression DAG.

mod build;
pub mod checks;
pub mod dag;
pub mod solve;
pub mod time;

pub use build::{InputInfo, SceneEquations, StateInfo, StateKind, build};
