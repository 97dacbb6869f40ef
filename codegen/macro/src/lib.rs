//! The proc-macro shim of bgdsl: all work happens in `bgdsl-codegen`.
use proc_macro::TokenStream;

/// Compiles a bond-graph model into one module per scene.
///
/// `bgdsl::model! { model NAME { ... } }` or `bgdsl::model!(file = "../models/NAME.bg")`, the
/// path relative to the invoking crate's `CARGO_MANIFEST_DIR`. See `docs/LANGUAGE.md`.
#[proc_macro]
pub fn model(input: TokenStream) -> TokenStream {
    let dir = std::env::var("CARGO_MANIFEST_DIR").ok();
    bgdsl_codegen::expand(input.into(), dir.as_deref()).into()
}
