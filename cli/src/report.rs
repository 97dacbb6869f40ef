//! `bgsim report`: the work-precision report, the stability study and the extreme cases
//! (`bgdsl_studies::report`; docs/PERFORMANCE.md and docs/STABILITY.md).

use std::path::Path;

use crate::CliResult;

pub fn run(out: &Path, check: bool, quick: bool, extremes: bool) -> CliResult {
    bgdsl_studies::report::run(out, check, quick, extremes)
}
