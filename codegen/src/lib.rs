//! The bgdsl compiler as a plain library.
//!
//! Phases, one way: [`syntax`] (text or tokens to a spanned AST) -> [`sema`] (names, checks,
//! diagnostics) -> [`fem`] (meshes, CST elements, assembly) -> [`causality`] (SCAP) ->
//! [`equations`] (expression DAG with folding and CSE) -> [`emit`] (TokenStream).
//! Errors are collected, never panicked; emission assumes valid input.

pub mod fem;
pub mod diagnostic;
pub mod syntax;
pub mod equations;
pub mod sema;
