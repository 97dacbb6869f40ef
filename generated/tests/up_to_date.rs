//! The checked-in generated sources equal the generator's output (rust-analyzer's
//! `codegen --check` pattern): write mode with `BGDSL_BLESS=1`, check mode otherwise.

use std::path::Path;

/// Model file and generated file, relative to the repository root.
pub const GENERATED: &[(&str, &str)] = &[
    ("models/fingertip.bg", "generated/src/fingertip.rs"),
    (
        "models/mass_spring_damper.bg",
        "generated/src/mass_spring_damper.rs",
    ),
];

#[test]
fn generated_sources_are_up_to_date() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let bless = std::env::var_os("BGDSL_BLESS").is_some();
    let mut stale = Vec::new();
    for (model, out) in GENERATED {
        let text = std::fs::read_to_string(root.join(model)).unwrap();
        let command = format!("bgsim generate {model} -o {out}");
        let want = bgdsl_codegen::generate_source(model, &text, &command)
            .unwrap_or_else(|d| panic!("{model} does not compile: {d:?}"));
        let path = root.join(out);
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        if have != want {
            if bless {
                std::fs::write(&path, &want).unwrap();
            } else {
                stale.push(*out);
            }
        }
    }
    assert!(
        stale.is_empty(),
        "stale generated files {stale:?}: run `BGDSL_BLESS=1 cargo test -p bgdsl-generated` or `bgsim generate`"
    );
}
