//! Syntax: tokens (from text or from a macro's tokens) to a spanned AST. One grammar, two
//! entry points; see `docs/LANGUAGE.md` for the language.

pub mod ast;
mod parser;
pub mod token;

pub use parser::{BALANCE_OVER, MAX_NESTING};

use crate::diagnostic::Diagnostics;

/// Parses a model from source text (a `.bg` file or a string at run time).
pub fn parse_text(text: &str) -> Result<ast::Model, Diagnostics> {
    let toks = token::lex_text(text)?;
    parser::Parser::new(toks).parse_model()
}

/// Parses one expression from text, e.g. `2 * step(0.5)` given on the command line; the whole
/// text must be the expression. Spans are byte offsets into `text`.
pub fn parse_expr_text(text: &str) -> Result<ast::Expr, Diagnostics> {
    let toks = token::lex_text(text)?;
    parser::Parser::new(toks).parse_expr_only()
}

/// Parses a model from the tokens of a `bgdsl::model! { ... }` invocation.
pub fn parse_tokens(stream: proc_macro2::TokenStream) -> Result<ast::Model, Diagnostics> {
    let toks = token::lex_tokens(stream)?;
    parser::Parser::new(toks).parse_model()
}
