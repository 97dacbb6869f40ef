//! Numerical studies on model files.
//!
//! [`stability`] holds the analysis behind `cargo run --release -p bgdsl-studies --bin
//! stability` (docs/STABILITY.md): the spectrum of a linear scene's `A`, an exact reference
//! by the matrix exponential, stability limits of the explicit methods (predicted from the
//! spectrum and observed by bisection), and runs of every method checked against the
//! reference. [`plot`] draws the study's figures; [`report`] writes the document.

pub mod plot;
pub mod report;
pub mod stability;
