//! `cargo run --release -p bgdsl-studies --bin large_deformation`: r4's static deflection
//! against the load for the linear and the Neo-Hookean CST
//! ([`bgdsl_studies::large_deformation`]); writes its block of docs/FEM.md and
//! docs/figures/large_deformation.{png,svg}; `-- --check` fails instead when the section
//! differs from a fresh run.

use std::process::ExitCode;

fn main() -> ExitCode {
    let root = bgdsl_studies::common::workspace_root();
    let check = std::env::args().any(|a| a == "--check");
    match bgdsl_studies::large_deformation::write_doc(&root, check) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
