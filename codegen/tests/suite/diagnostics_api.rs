//! `Diagnostics` as an error type at crate boundaries.

use bgdsl_codegen::diagnostic::{Diagnostic, Diagnostics, SourceFile, Span};

#[test]
fn diagnostics_are_a_std_error_with_every_message() {
    let d = bgdsl_codegen::compile_text("model m { 1 v; bond v -> a; bond v -> b; }").unwrap_err();
    assert_eq!(d.errors.len(), 2, "{d:?}");
    let shown = d.to_string();
    assert_eq!(shown.lines().count(), 2, "{shown}");
    assert!(shown.lines().all(|l| l.starts_with("error: ")), "{shown}");
    let boxed: Box<dyn std::error::Error> = Box::new(d);
    assert_eq!(boxed.to_string(), shown);
}

#[test]
fn combine_appends_in_order() {
    let mut a = Diagnostics::from(Diagnostic::new(Span::Synthetic, "first"));
    a.combine(Diagnostic::new(Span::Synthetic, "second"));
    a.combine(Diagnostics::from(Diagnostic::new(Span::Synthetic, "third")));
    let m: Vec<&str> = a.errors.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(m, ["first", "second", "third"]);
}

#[test]
fn a_synthetic_span_renders_at_the_start_of_the_text() {
    let d = Diagnostics::from(Diagnostic::new(Span::Synthetic, "made by the compiler"));
    let r = SourceFile::new("m.bg", "model m {}\n").render(&d);
    assert_eq!(r, "m.bg:1:1: error: made by the compiler\n");
}
