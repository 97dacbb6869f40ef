//! Equations: from the causal bond graph to explicit state equations in an expression DAG.

pub mod dag;
