//! `cargo run --release -p bgdsl-studies --bin stability`: the stability study alone
//! ([`bgdsl_studies::stability_doc`]); `bgsim report` runs it too.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    match bgdsl_studies::stability_doc::write_stability_doc(&root) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
