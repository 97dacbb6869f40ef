//! The numerical studies and the writers of their documents, in one place.
//!
//! [`stability`] holds the analysis behind `cargo run --release -p bgdsl-studies --bin
//! stability` (docs/STABILITY.md): the spectrum of a linear scene's `A`, stability limits of
//! the explicit methods (predicted from the spectrum and observed by bisection), and runs of
//! every method checked against an exact reference. [`report`] writes that document,
//! [`plot`] draws every study's figures (`bgsim paper` and `bgsim report` too), and [`common`]
//! holds what all of them share: the workspace root, the date, the default tolerances, the
//! error of CONVENTIONS §6 and the exact solution of a linear scene.

pub mod common;
pub mod large_deformation;
pub mod plot;
pub mod report;
pub mod stability;
pub mod statics;
