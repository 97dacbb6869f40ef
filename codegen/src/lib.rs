//! The bgdsl compiler as a plain library.
//!
//! Phases, one way: [`syntax`] (text or tokens to a spanned AST) -> [`sema`] (names, checks,
//! diagnostics) -> [`fem`] (meshes, CST elements, assembly) -> [`causality`] (SCAP) ->
//! [`equations`] (expression DAG with folding and CSE) -> [`emit`] (TokenStream).
//! Errors are collected, never panicked; emission assumes valid input.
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

use diagnostic::{Diagnostic, Diagnostics, SourceFile, Span};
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

/// Runs semantic analysis, causality and equation derivation on a parsed model.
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
                Span::Text { lo: 0, hi: 0 },
                format!("internal error: emitted code does not parse: {e}"),
            )
            .into());
        }
    };
    let body = prettyplease::unparse(&file);
    Ok(format!(
        "// @generated by `{command}` from {file_label} (content hash {hash:#018x}).\n// Do not edit: regenerate with the command above.\n\n{body}"
    ))
}

/// The macro's work: expands `model { ... }` tokens or `file = "PATH"`, after options
/// `precision = f32` and `table_threshold = N` (each followed by `,`). Errors become
/// `compile_error!`s at their spans, with an empty model module beside them so the user sees
/// the real error rather than a cascade.
pub fn expand(input: TokenStream, manifest_dir: Option<&str>) -> TokenStream {
    let MacroInput { opts, file, rest } = match macro_input(input) {
        Ok(m) => m,
        Err(e) => return e,
    };
    if let Some(lit) = file {
        if let Some(t) = rest.clone().into_iter().next() {
            let span = t.span();
            return quote::quote_spanned!(span=> compile_error!("unexpected tokens after `file = \"...\"`: a model comes from the file or from the macro, not both"););
        }
        return expand_file(&lit, manifest_dir, &opts);
    }
    match syntax::parse_tokens(rest) {
        Ok(ast) => match compile(&ast).and_then(|c| check_emit(&c, &opts).map(|()| c)) {
            Ok(c) => emit_with(&c, TokenStream::new(), &opts),
            Err(d) => errors_to_tokens(&d, None, Some(&ast.name.name)),
        },
        Err(d) => errors_to_tokens(&d, None, None),
    }
}

struct MacroInput {
    opts: emit::EmitOptions,
    file: Option<proc_macro2::Literal>,
    rest: TokenStream,
}

/// Splits the leading `key = value,` options off the macro input.
fn macro_input(input: TokenStream) -> Result<MacroInput, TokenStream> {
    use proc_macro2::TokenTree as T;
    let tokens: Vec<T> = input.into_iter().collect();
    let mut m = MacroInput {
        opts: emit::EmitOptions::default(),
        file: None,
        rest: TokenStream::new(),
    };
    let err =
        |span: proc_macro2::Span, msg: String| quote::quote_spanned!(span=> compile_error!(#msg););
    let mut i = 0;
    while let (Some(T::Ident(key)), Some(T::Punct(eq))) = (tokens.get(i), tokens.get(i + 1)) {
        if eq.as_char() != '=' {
            break;
        }
        let Some(value) = tokens.get(i + 2) else {
            return Err(err(eq.span(), format!("expected a value after `{key} =`")));
        };
        match (key.to_string().as_str(), value) {
            ("file", T::Literal(l)) => m.file = Some(l.clone()),
            ("file", v) => {
                return Err(err(
                    v.span(),
                    "expected a string path: `file = \"../models/NAME.bg\"`".into(),
                ));
            }
            ("precision", v) => match emit::Precision::from_name(&v.to_string()) {
                Some(p) if matches!(v, T::Ident(_)) => m.opts.precision = p,
                _ => {
                    return Err(err(
                        v.span(),
                        format!("unknown precision `{v}`: expected `f64` or `f32`"),
                    ));
                }
            },
            ("table_threshold", v) => match v.to_string().replace('_', "").parse::<usize>() {
                Ok(n) => m.opts.table_threshold = n,
                Err(_) => {
                    return Err(err(
                        v.span(),
                        format!("expected a number of nonzeros, found `{v}`"),
                    ));
                }
            },
            (other, _) => {
                return Err(err(
                    key.span(),
                    format!(
                        "unknown option `{other}`: expected `file`, `precision` or `table_threshold`"
                    ),
                ));
            }
        }
        i += 3;
        match tokens.get(i) {
            Some(T::Punct(p)) if p.as_char() == ',' => i += 1,
            None => {}
            Some(t) => {
                return Err(err(
                    t.span(),
                    format!("expected `,` after the option `{key} = ...`"),
                ));
            }
        }
    }
    m.rest = tokens[i..].iter().cloned().collect();
    Ok(m)
}

fn expand_file(
    lit: &proc_macro2::Literal,
    manifest_dir: Option<&str>,
    opts: &emit::EmitOptions,
) -> TokenStream {
    let span = lit.span();
    let raw = lit.to_string();
    let Some(rel) = raw.strip_prefix('"').and_then(|r| r.strip_suffix('"')) else {
        return quote::quote_spanned!(span=> compile_error!("expected a string path: `file = \"../models/NAME.bg\"`");).into_iter().collect();
    };
    let path = match manifest_dir {
        Some(dir) => std::path::Path::new(dir).join(rel),
        None => std::path::PathBuf::from(rel),
    };
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            let msg = format!(
                "cannot read model file `{rel}` ({e}); the path is relative to the crate's CARGO_MANIFEST_DIR"
            );
            return quote::quote_spanned!(span=> compile_error!(#msg);)
                .into_iter()
                .collect();
        }
    };
    let file = SourceFile::new(rel, text);
    let abs = path.to_string_lossy().to_string();
    let hash = content_hash(&file.text);
    match compile_text(&file.text).and_then(|c| check_emit(&c, opts).map(|()| c)) {
        Ok(c) => {
            let extra = quote! {
                // Rebuild when the model file changes.
                const _: &str = include_str!(#abs);
                /// The model file this code was generated from.
                pub const SOURCE: &str = #rel;
                /// FNV-1a hash of the model file's content.
                pub const CONTENT_HASH: u64 = #hash;
            };
            emit_with(&c, extra, opts)
        }
        Err(d) => {
            let name = syntax::parse_text(&file.text).ok().map(|m| m.name.name);
            let mut t = errors_to_tokens_at(&d, &file, span);
            if let Some(n) = name {
                let m = quote::format_ident!("{}", n);
                t.extend(quote!(pub mod #m {}));
            }
            let dep = quote!(
                const _: &str = include_str!(#abs);
            );
            t.extend(dep);
            t
        }
    }
}

fn errors_to_tokens(
    d: &Diagnostics,
    _file: Option<&SourceFile>,
    model_name: Option<&str>,
) -> TokenStream {
    let mut out = TokenStream::new();
    for e in d.errors.iter().take(diagnostic::MAX_SHOWN) {
        let msg = &e.message;
        let span = e.span.proc_span();
        out.extend(quote::quote_spanned!(span=> compile_error!(#msg);));
        for (s, note) in &e.related {
            let span = s.proc_span();
            let note = format!("note: {note}");
            out.extend(quote::quote_spanned!(span=> compile_error!(#note);));
        }
    }
    if let (Some(more), Some(first)) = (
        diagnostic::more_line(&d.errors),
        d.errors.get(diagnostic::MAX_SHOWN),
    ) {
        let span = first.span.proc_span();
        out.extend(quote::quote_spanned!(span=> compile_error!(#more);));
    }
    if let Some(n) = model_name {
        let m = quote::format_ident!("{}", n);
        out.extend(quote!(pub mod #m {}));
    }
    out
}

fn errors_to_tokens_at(d: &Diagnostics, file: &SourceFile, span: proc_macro2::Span) -> TokenStream {
    let mut out = TokenStream::new();
    for e in d.errors.iter().take(diagnostic::MAX_SHOWN) {
        let mut msg = format!("{}: {}", file.location(e.span), e.message);
        for (s, note) in &e.related {
            msg.push_str(&format!("\n{}: note: {note}", file.location(*s)));
        }
        out.extend(quote::quote_spanned!(span=> compile_error!(#msg);));
    }
    if let (Some(more), Some(first)) = (
        diagnostic::more_line(&d.errors),
        d.errors.get(diagnostic::MAX_SHOWN),
    ) {
        let msg = format!("{}: {more}", file.location(first.span));
        out.extend(quote::quote_spanned!(span=> compile_error!(#msg);));
    }
    out
}
