//! `bgsim report`: work-precision diagrams, benchmarks and stability figures (DESIGN.md §5,
//! §6), written to DIR, or with `--check` compared against DIR. Not implemented yet: the
//! subcommand and its flags exist so that scripts can rely on them.

use std::path::Path;

use crate::Failure;

pub fn run(out: &Path, check: bool) -> Result<(), Failure> {
    let mode = if check { "check" } else { "write" };
    Err(Failure(format!(
        "bgsim: error: `bgsim report` is not implemented yet (asked to {mode} {})",
        out.display()
    )))
}
