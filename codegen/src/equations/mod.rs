//! Equations: from the causal bond graph to explicit state equations in an expression DAG.

mod build;
pub mod checks;
/// The expression DAG, which lives in [`crate::ir`]; re-exported here for existing users.
pub use crate::ir::dag;
pub mod solve;
pub mod time;

pub use build::{
    InputInfo, JacobianEntry, NamedOutput, SceneEquations, StateInfo, StateKind, build,
};
