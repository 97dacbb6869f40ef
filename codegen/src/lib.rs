//! The bgdsl compiler as a plain library.
//!
//! Phases, one way: [`syntax`] (text or tokens to a spanned AST) -> [`sema`] (names, kinds and
//! checks: a [`sema::Checked`] model whose laws are still expressions) -> [`lower`] (each
//! scene's numbers: overrides, initial conditions, element laws, the FEM fields' through
//! [`fem`]) -> [`causality`] (SCAP) -> [`equations`] (each scene's explicit equations,
//! Jacobians) -> [`emit`] (TokenStream). Below them all, [`ir`] holds the expression DAG
//! (folding, CSE, derivatives) that sema lowers expressions into and the later phases build
//! on. No phase imports a later one. Errors are collected, never panicked; emission assumes
//! valid input.
//!
//! The proc macro (`bgdsl-macro`), the CLI (`bgsim`) and the run-time twin (`bgdsl-runtime`)
//! all enter through [`compile`]; only the macro and the CLI go on to [`emit`].

pub mod causality;
pub mod diagnostic;
pub mod emit;
pub mod equations;
pub mod fem;
pub mod ir;
pub mod lower;
pub mod sema;
pub mod syntax;

mod macro_entry;
pub use macro_entry::expand;

use diagnostic::{Diagnostic, Diagnostics, Span};
use proc_macro2::TokenStream;
use quote::quote;

/// A model through every phase before emission.
#[derive(Clone, Debug)]
pub struct Compiled {
    pub model: sema::model::Model,
    pub causality: causality::Causality,
    /// One entry per scene, in declaration order.
    pub scenes: Vec<equations::SceneEquations>,
    /// Warnings ([`diagnostic::Severity::Warning`]): the model compiles, but probably not as
    /// meant (e.g. a stored energy without a minimum at the initial state).
    pub warnings: Vec<Diagnostic>,
}

impl Compiled {
    pub fn scene(&self, name: &str) -> Option<&equations::SceneEquations> {
        self.scenes.iter().find(|s| s.scene == name)
    }

    /// The causal graph as text, for review and snapshots.
    pub fn causal_dump(&self) -> String {
        causality::dump(&self.model, &self.causality)
    }
}

/// Runs semantic analysis, lowering, causality and equation derivation on a parsed model.
pub fn compile(ast: &syntax::ast::Model) -> Result<Compiled, Diagnostics> {
    let model = lower::lower(sema::analyse(ast))?;
    let causality = causality::assign(&model)?;
    let mut diags = Diagnostics::default();
    let mut scenes = Vec::new();
    let mut warnings = Vec::new();
    let mut overflow_seen = std::collections::HashSet::new();
    for sc in &model.scenes {
        warnings.extend(equations::checks::energy_warnings(&model, &causality, sc));
        match equations::build(&model, &causality, sc) {
            Ok(s) => {
                if let Some((key, d)) = equations::checks::overflow(&model, sc, &s)
                    && overflow_seen.insert(key)
                {
                    diags.push(d);
                }
                scenes.push(s);
            }
            Err(d) => diags.extend(d),
        }
    }
    // Dedupe the same error or warning found in every scene.
    let mut seen = std::collections::HashSet::new();
    diags.errors.retain(|d| seen.insert(d.message.clone()));
    warnings.retain(|d| seen.insert(d.message.clone()));
    diags.finish(Compiled {
        model,
        causality,
        scenes,
        warnings,
    })
}

/// Parses and compiles a model text (a `.bg` file's content).
pub fn compile_text(text: &str) -> Result<Compiled, Diagnostics> {
    compile(&syntax::parse_text(text)?)
}

/// A 64-bit FNV-1a hash of a model's text, compiled into generated code so a stale
/// simulator is detected.
pub fn content_hash(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Tokens for a compiled model: one module per scene, plus `extra` items in the model module.
pub fn emit(compiled: &Compiled, extra: TokenStream) -> TokenStream {
    emit_with(compiled, extra, &emit::EmitOptions::default())
}

/// [`emit`] with explicit emitter options.
pub fn emit_with(compiled: &Compiled, extra: TokenStream, opts: &emit::EmitOptions) -> TokenStream {
    emit::emit_model(&compiled.model.name, &compiled.scenes, extra, opts)
}

/// Whether every scene can be emitted with `opts`: in `f32`, a constant beyond the range of
/// `f32` (about 3.4e38) is an error at its scene.
pub fn check_emit(compiled: &Compiled, opts: &emit::EmitOptions) -> Result<(), Diagnostics> {
    let mut d = Diagnostics::default();
    if opts.precision == emit::Precision::F32 {
        for (s, sc) in compiled.scenes.iter().zip(&compiled.model.scenes) {
            if let Some(v) = emit::f32_overflow(s) {
                d.push(Diagnostic::new(
                    sc.span,
                    format!(
                        "scene `{}` has the constant {v:e}, beyond the range of f32 (about 3.4e38); \
                         rescale the model's units or generate it in f64",
                        s.scene
                    ),
                ));
            }
        }
    }
    d.finish(())
}

/// The generated Rust source of a model file, formatted, with a header naming the command
/// and the hash of the input.
pub fn generate_source(file_label: &str, text: &str, command: &str) -> Result<String, Diagnostics> {
    generate_source_with(file_label, text, command, &emit::EmitOptions::default())
}

/// [`generate_source`] with explicit emitter options.
pub fn generate_source_with(
    file_label: &str,
    text: &str,
    command: &str,
    opts: &emit::EmitOptions,
) -> Result<String, Diagnostics> {
    let compiled = compile_text(text)?;
    check_emit(&compiled, opts)?;
    let hash = content_hash(text);
    let source = file_label.to_string();
    let extra = quote! {
        /// The model file this code was generated from.
        pub const SOURCE: &str = #source;
        /// FNV-1a hash of the model file's content.
        pub const CONTENT_HASH: u64 = #hash;
    };
    let tokens = emit::emit_model(&compiled.model.name, &compiled.scenes, extra, opts);
    let file: syn::File = match syn::parse2(tokens) {
        Ok(f) => f,
        Err(e) => {
            return Err(Diagnostic::new(
                Span::Synthetic,
                format!("internal error: emitted code does not parse: {e}"),
            )
            .into());
        }
    };
    let body = emit::format_source(&file, &compiled.scenes);
    Ok(format!(
        "// @generated by `{command}` from {file_label} (content hash {hash:#018x}).\n// Do not edit: regenerate with the command above.\n\n{body}"
    ))
}
