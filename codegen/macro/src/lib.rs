//! The proc-macro shim of bgdsl (being written).
use proc_macro::TokenStream;

/// Compiles a bond-graph model into one module per scene.
#[proc_macro]
pub fn model(input: TokenStream) -> TokenStream {
    let _ = proc_macro2::TokenStream::from(input);
    TokenStream::new()
}
