//! UI tests of the compiler's diagnostics: one diagnostic per `ui/cases/<category>/<case>.rs`,
//! its expected rustc output in the `.stderr` beside it. Regenerate with
//! `TRYBUILD=overwrite cargo test -p bgdsl-ui --test ui` and review the diff: every `^^^`
//! must sit under the offending token.
//!
//! The cases live in this crate of their own because trybuild builds its cases in a project
//! with the dependencies of the crate under test: here that is `bgdsl` (and the macro) alone,
//! not the solvers, plotting and benchmarking crates of the workspace's other tests.

use std::path::PathBuf;

/// The folder trybuild builds its cases in, `<target>/tests/trybuild/<crate>/` (trybuild takes
/// the target folder from `cargo metadata`, so `CARGO_TARGET_DIR` and `build.target-dir` move it).
fn trybuild_project_dir() -> PathBuf {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--no-deps", "--format-version=1"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata failed");
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("cargo metadata JSON");
    let target = meta["target_directory"]
        .as_str()
        .expect("cargo metadata names the target directory");
    PathBuf::from(target)
        .join("tests")
        .join("trybuild")
        .join(env!("CARGO_PKG_NAME"))
}

#[test]
fn ui() {
    // A `model!(file = ...)` path is relative to the CARGO_MANIFEST_DIR of the crate trybuild
    // builds, which sits in the target folder; the model file goes there, so the case's path
    // does not depend on where the target folder is.
    let project = trybuild_project_dir();
    std::fs::create_dir_all(&project).expect("trybuild project folder");
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/file/broken.bg");
    std::fs::copy(model, project.join("broken.bg")).expect("copy cases/file/broken.bg");

    let t = trybuild::TestCases::new();
    t.compile_fail("cases/*/*.rs");
}
