//! UI tests of the compiler's diagnostics: one diagnostic per `tests/ui/<category>/<case>.rs`,
//! its expected rustc output in the `.stderr` beside it. Regenerate with
//! `TRYBUILD=overwrite cargo test -p bgdsl-tests --test ui` and review the diff: every `^^^`
//! must sit under the offending token.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("ui/*/*.rs");
}
