//! Small linear algebra on slices, without allocation.
//!
//! The implicit methods and `exact` need an LU factorization with partial pivoting, solves and
//! matrix products. The scenes are small (56 states for the paper's pad), so dense kernels on
//! caller-provided slices serve `exact` and the `3n x 3n` system of `radau5`.
//!
//! The iteration matrices `d I - s J` of the Rosenbrock, ESDIRK and implicit methods go through
//! a [`Factorization`] instead: bond-graph Jacobians are sparse (the pad's has 286 nonzeros in
//! 56 x 56) and, once the states are renumbered by reverse Cuthill-McKee ([`rcm()`]), banded with
//! a bandwidth near 10. A banded LU then costs `O(n kl (kl + ku))` instead of `O(n^3)`, and
//! assembling the matrix straight from the sparse values costs `O(nnz)` instead of `O(n^2)`.
//! The ordering depends only on the Jacobian's pattern, so it is computed once per integration;
//! when the band would not pay, the factorization stays dense in the System's own order.
//!
//! One file per operation: [`dense`] (LU, products, norms), [`sparse`] (the COO kernels),
//! [`rcm`] (the band order), [`banded`] (band storage and LU), [`condensed`] (the elimination
//! of an independent set of unknowns before a band LU of the rest) and [`factorization`] (the
//! choice between them for a given pattern).

mod banded;
mod condensed;
mod dense;
mod factorization;
mod rcm;
mod sparse;

pub(crate) use banded::*;
pub(crate) use dense::*;
pub(crate) use factorization::*;
pub(crate) use rcm::*;
pub(crate) use sparse::*;

#[cfg(test)]
mod tests;
