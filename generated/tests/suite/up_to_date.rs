//! The checked-in generated sources equal the generator's output (rust-analyzer's
//! `codegen --check` pattern): write mode with `BGDSL_BLESS=1`, check mode otherwise.

use std::path::Path;

use bgdsl_codegen::emit::Precision;

/// Model file, generated file, the table threshold (`None`: the default) and the precision.
pub const GENERATED: &[(&str, &str, Option<usize>, Precision)] = &[
    (
        "models/fingertip.bg",
        "generated/src/fingertip.rs",
        None,
        Precision::F64,
    ),
    (
        "models/fingertip.bg",
        "generated/src/fingertip_tables.rs",
        Some(0),
        Precision::F64,
    ),
    (
        "models/fingertip.bg",
        "generated/src/fingertip_f32.rs",
        None,
        Precision::F32,
    ),
    (
        "models/mass_spring_damper.bg",
        "generated/src/mass_spring_damper.rs",
        None,
        Precision::F64,
    ),
    (
        "models/two_mass_loads.bg",
        "generated/src/two_mass_loads.rs",
        None,
        Precision::F64,
    ),
];

#[test]
fn generated_sources_are_up_to_date() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let bless = std::env::var_os("BGDSL_BLESS").is_some();
    let mut stale = Vec::new();
    for &(model, out, threshold, precision) in GENERATED {
        let text = std::fs::read_to_string(root.join(model)).unwrap();
        let mut opts = bgdsl_codegen::emit::EmitOptions::default();
        let mut command = format!("bgsim generate {model} -o {out}");
        if let Some(t) = threshold {
            opts.table_threshold = t;
            command.push_str(&format!(" --table-threshold {t}"));
        }
        if precision != Precision::F64 {
            opts.precision = precision;
            command.push_str(&format!(" --precision {}", precision.name()));
        }
        let want = bgdsl_codegen::generate_source_with(model, &text, &command, &opts)
            .unwrap_or_else(|d| panic!("{model} does not compile: {d:?}"));
        let path = root.join(out);
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        if have != want {
            if bless {
                std::fs::write(&path, &want).unwrap();
            } else {
                stale.push(out);
            }
        }
    }
    assert!(
        stale.is_empty(),
        "stale generated files {stale:?}: run `BGDSL_BLESS=1 cargo test -p bgdsl-generated --test suite -- up_to_date` or `bgsim generate`"
    );
}
