//! bgdsl: bond-graph and finite-element models compiled to specialized simulators.
//!
//! The [`model!`] macro reads a model description, performs causality analysis and FEM assembly
//! at compile time and emits, for each scene, a module of straight-line Rust on fixed-size
//! arrays. Every emitted scene's `Scene` implements [`GeneratedScene`] and so, through one
//! blanket impl, [`System`], the slice-based interface that the integrators in [`integrate`]
//! drive; the run-time twin (`bgdsl-runtime`) implements the same
//! trait, so one integrator code serves both engines and comparisons between them are fair.
//!
//! This crate is `#![no_std]` and never allocates (the `alloc` feature adds a heap-backed
//! workspace, `integrate::WorkspaceBuf`).
//!
//! # Example
//!
//! ```
//! # #[cfg(feature = "macros")]
//! # fn main() {
//! bgdsl::model! {
//!     model msd {
//!         param m = 2.0;  param k = 50.0;  param c = 3.0;
//!         Se force = 1.0;  1 v;  I mass = m;  C spring { stiffness: k };  R damper = c;
//!         bond force -> v;  bond v -> mass;  bond v -> spring;  bond v -> damper;
//!         output spring.q, mass.f, energy;
//!         scene nominal { }
//!         scene undamped { damper = 0; }
//!     }
//! }
//!
//! // One module per scene: constants, straight-line functions, a `Scene` (a `bgdsl::System`).
//! let mut dx = [0.0; msd::nominal::N];
//! msd::nominal::derivative(0.0, &[0.0, 0.01], &[], &mut dx);
//! // States in declaration order: mass.p, spring.q. dp/dt = F - k q - c p / m.
//! assert_eq!(msd::nominal::STATE_NAMES, ["mass.p", "spring.q"]);
//! assert!((dx[0] - (1.0 - 50.0 * 0.01)).abs() < 1e-15);
//! assert_eq!(msd::undamped::JAC_NNZ, 2, "the undamped scene has no damping term");
//! # }
//! # #[cfg(not(feature = "macros"))]
//! # fn main() {}
//! ```
#![no_std]

#[cfg(feature = "alloc")]
extern crate alloc;

#[cfg(feature = "macros")]
pub use bgdsl_macro::model;

mod fixed;
pub mod integrate;
pub mod math;
mod real;
mod scene;
pub mod system;

pub use real::Real;
#[doc(hidden)]
pub use scene::__private;
pub use scene::{GeneratedScene, SceneInfo, dense};
pub use system::{ExactMap, StateKind, System};
