//! The numerical studies and the writers of their documents, in one place; `bgsim paper` and
//! `bgsim report` are thin command lines over [`paper`] and [`report`].
//!
//! - [`paper`]: the paper's five fingertip cases as CSVs, figures and a summary table.
//! - [`report`]: the work-precision report (docs/PERFORMANCE.md), with the extreme cases of
//!   docs/STABILITY.md (`report::extremes`) and the stability study.
//! - [`stability`] holds the analysis behind `cargo run --release -p bgdsl-studies --bin
//!   stability` (docs/STABILITY.md): the spectrum of a linear scene's `A`, stability limits of
//!   the explicit methods (predicted from the spectrum and observed by bisection), and runs of
//!   every method checked against an exact reference; [`stability_doc`] writes that document.
//! - [`engines`]: the simulators compiled in (one `bgdsl::model!` per model file), which
//!   bgsim's `simulate` uses too; [`run`]: the simulation core that bgsim's `simulate` shares
//!   with the studies (the checked output grid, the tolerance range, the one call into the
//!   integrators); [`output`]: files written whole or not at all, and the CSV number format.
//! - [`doc`]: the one writer of generated blocks in docs/*.md (replace the block between its
//!   markers, write atomically, or check it).
//! - [`plot`] draws every study's figures, and [`common`] holds what all of them share: the
//!   workspace root, the date, the default tolerances, the error of CONVENTIONS §6 and the
//!   exact solution of a linear scene.
//!
//! Every failure is a [`Failure`]: a message that already names its place.

pub mod common;
pub mod contact_study;
pub mod doc;
pub mod engines;
pub mod hertz;
pub mod large_deformation;
pub mod output;
pub mod paper;
pub mod plot;
pub mod report;
pub mod run;
pub mod stability;
pub mod stability_doc;
pub mod statics;

/// A failed step: the message to print (without a trailing newline), which already names its
/// place (`FILE:LINE:COL: error: ...` for model errors, `FILE: error: ...` for file-level
/// ones). bgsim prints it to stderr and exits with status 1.
#[derive(Debug)]
pub struct Failure(pub String);

impl Failure {
    pub fn new(msg: impl Into<String>) -> Self {
        Failure(msg.into())
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
