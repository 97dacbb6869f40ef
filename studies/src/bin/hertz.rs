//! `cargo run --release -p bgdsl-studies --bin hertz`: the Hertz limit of the contact field
//! ([`bgdsl_studies::hertz`]); writes its section of docs/CONTACT.md, docs/figures/hertz.csv
//! and docs/figures/hertz_{width,curves}.{png,svg}; `-- --check` fails instead when the
//! section differs from a fresh run. `-- --meshes 6x2,12x4` runs only those meshes.

use std::process::ExitCode;

fn main() -> ExitCode {
    let root = bgdsl_studies::common::workspace_root();
    let args: Vec<String> = std::env::args().collect();
    let check = args.iter().any(|a| a == "--check");
    let meshes = match args.iter().position(|a| a == "--meshes") {
        Some(k) => {
            let parsed: Option<Vec<(usize, usize)>> = args.get(k + 1).and_then(|list| {
                list.split(',')
                    .map(|m| {
                        let (a, b) = m.split_once('x')?;
                        Some((a.parse().ok()?, b.parse().ok()?))
                    })
                    .collect()
            });
            match parsed {
                Some(m) if !m.is_empty() => m,
                _ => {
                    eprintln!("error: --meshes takes NXxNY,... (e.g. 6x2,12x4)");
                    return ExitCode::FAILURE;
                }
            }
        }
        None => bgdsl_studies::hertz::MESHES.to_vec(),
    };
    match bgdsl_studies::hertz::write_doc(&root, check, &meshes) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
