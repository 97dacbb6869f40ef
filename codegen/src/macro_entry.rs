//! The macro's work: options, the model from tokens or from a file, and errors as
//! `compile_error!`s with a stub of the model's modules beside them.

use crate::diagnostic::{self, Diagnostics, SourceFile};
use crate::{check_emit, compile, compile_text, content_hash, emit, emit_with, syntax};
use proc_macro2::{Span, TokenStream};
use quote::{quote, quote_spanned};

/// Expands `model { ... }` tokens or `file = "PATH"`, after options `precision = f32`,
/// `table_threshold = N`, `form = dense` and `scenes = [a, b]` (each followed by `,`). Errors become `compile_error!`s at their
/// spans, with a stub of the model module and its scene modules beside them, so the user sees
/// the real error rather than a cascade from code naming `model::scene::N`.
pub fn expand(input: TokenStream, manifest_dir: Option<&str>) -> TokenStream {
    let MacroInput {
        opts,
        file,
        scenes,
        rest,
        errors,
    } = macro_input(input);
    if !errors.is_empty() {
        let mut out = errors;
        if file.is_none()
            && let Ok(ast) = syntax::parse_tokens(rest)
        {
            out.extend(stub(&ast));
        }
        return out;
    }
    if let Some(lit) = file {
        if let Some(t) = rest.clone().into_iter().next() {
            let span = t.span();
            return quote_spanned!(span=> compile_error!("unexpected tokens after `file = \"...\"`: a model comes from the file or from the macro, not both"););
        }
        return expand_file(&lit, manifest_dir, &opts, scenes.as_deref());
    }
    match syntax::parse_tokens(rest) {
        Ok(ast) => match compile(&ast).and_then(|c| check_emit(&c, &opts).map(|()| c)) {
            Ok(mut c) => match select_scenes(&mut c, scenes.as_deref()) {
                Ok(()) => emit_with(&c, TokenStream::new(), &opts),
                Err(e) => e,
            },
            Err(d) => {
                let mut out = errors_to_tokens(&d);
                out.extend(stub(&ast));
                out
            }
        },
        Err(d) => errors_to_tokens(&d),
    }
}

/// The leading options, the rest of the input, and one `compile_error!` per bad option.
struct MacroInput {
    opts: emit::EmitOptions,
    file: Option<proc_macro2::Literal>,
    /// `scenes = [a, b]`: emit only these scenes.
    scenes: Option<Vec<proc_macro2::Ident>>,
    rest: TokenStream,
    errors: TokenStream,
}

fn compile_error(span: Span, msg: String) -> TokenStream {
    quote_spanned!(span=> compile_error!(#msg);)
}

/// Splits the leading `key = value,` options off the macro input. Every bad option is an
/// error; a missing value or `,` ends the options there.
fn macro_input(input: TokenStream) -> MacroInput {
    use proc_macro2::TokenTree as T;
    let tokens: Vec<T> = input.into_iter().collect();
    let mut m = MacroInput {
        opts: emit::EmitOptions::default(),
        file: None,
        scenes: None,
        rest: TokenStream::new(),
        errors: TokenStream::new(),
    };
    let mut i = 0;
    while let (Some(T::Ident(key)), Some(T::Punct(eq))) = (tokens.get(i), tokens.get(i + 1)) {
        if eq.as_char() != '=' {
            break;
        }
        let Some(value) = tokens.get(i + 2) else {
            m.errors.extend(compile_error(
                eq.span(),
                format!("expected a value after `{key} =`"),
            ));
            i = tokens.len();
            break;
        };
        if let Err((span, msg)) = option(&mut m, key, value) {
            m.errors.extend(compile_error(span, msg));
        }
        i += 3;
        match tokens.get(i) {
            Some(T::Punct(p)) if p.as_char() == ',' => i += 1,
            None => {}
            Some(t) => {
                m.errors.extend(compile_error(
                    t.span(),
                    format!("expected `,` after the option `{key} = ...`"),
                ));
                break;
            }
        }
    }
    m.rest = tokens[i..].iter().cloned().collect();
    m
}

/// Applies one option `key = value`.
fn option(
    m: &mut MacroInput,
    key: &proc_macro2::Ident,
    value: &proc_macro2::TokenTree,
) -> Result<(), (Span, String)> {
    use proc_macro2::TokenTree as T;
    match (key.to_string().as_str(), value) {
        ("file", T::Literal(l)) => m.file = Some(l.clone()),
        ("file", v) => {
            return Err((
                v.span(),
                "expected a string path: `file = \"../models/NAME.bg\"`".into(),
            ));
        }
        ("precision", v) => match emit::Precision::from_name(&v.to_string()) {
            Some(p) if matches!(v, T::Ident(_)) => m.opts.precision = p,
            _ => {
                return Err((
                    v.span(),
                    format!("unknown precision `{v}`: expected `f64` or `f32`"),
                ));
            }
        },
        ("table_threshold", v) => match v.to_string().replace('_', "").parse::<usize>() {
            Ok(n) => m.opts.table_threshold = n,
            Err(_) => {
                return Err((
                    v.span(),
                    format!("expected a number of nonzeros, found `{v}`"),
                ));
            }
        },
        ("form", v) => match emit::Form::from_name(&v.to_string()) {
            Some(f) if matches!(v, T::Ident(_)) => m.opts.form = f,
            _ => {
                return Err((
                    v.span(),
                    format!(
                        "unknown derivative form `{v}`: expected `auto`, `straight`, `dense`, `tables` or `blocks`"
                    ),
                ));
            }
        },
        ("scenes", T::Group(g)) if g.delimiter() == proc_macro2::Delimiter::Bracket => {
            let mut names = Vec::new();
            for (k, t) in g.stream().into_iter().enumerate() {
                match t {
                    T::Ident(id) if k % 2 == 0 => names.push(id),
                    T::Punct(p) if k % 2 == 1 && p.as_char() == ',' => {}
                    t => {
                        return Err((
                            t.span(),
                            format!(
                                "expected scene names separated by `,`, found `{t}`: `scenes = [case1, case4]`"
                            ),
                        ));
                    }
                }
            }
            if names.is_empty() {
                return Err((
                    g.span(),
                    "`scenes = []` selects no scene: name at least one, e.g. `scenes = [case1]`"
                        .into(),
                ));
            }
            m.scenes = Some(names);
        }
        ("scenes", v) => {
            return Err((
                v.span(),
                "expected a list of scene names: `scenes = [case1, case4]`".into(),
            ));
        }
        (other, _) => {
            return Err((
                key.span(),
                format!(
                    "unknown option `{other}`: expected `file`, `precision`, `table_threshold`, `form` or `scenes`"
                ),
            ));
        }
    }
    Ok(())
}

/// Keeps only the scenes `names` selects (all when `None`); a name the model lacks is an
/// error at that name.
fn select_scenes(
    c: &mut crate::Compiled,
    names: Option<&[proc_macro2::Ident]>,
) -> Result<(), TokenStream> {
    let Some(names) = names else { return Ok(()) };
    let mut errors = TokenStream::new();
    for n in names {
        let name = n.to_string();
        if !c.scenes.iter().any(|s| s.scene == name) {
            let all: Vec<&str> = c.scenes.iter().map(|s| s.scene.as_str()).collect();
            errors.extend(compile_error(
                n.span(),
                format!(
                    "no scene `{name}` in model `{}`: its scenes are {}",
                    c.model.name,
                    all.join(", ")
                ),
            ));
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let keep = |s: &str| names.iter().any(|n| *n == s);
    c.scenes.retain(|s| keep(&s.scene));
    c.model.scenes.retain(|s| keep(&s.name));
    Ok(())
}

fn expand_file(
    lit: &proc_macro2::Literal,
    manifest_dir: Option<&str>,
    opts: &emit::EmitOptions,
    scenes: Option<&[proc_macro2::Ident]>,
) -> TokenStream {
    let span = lit.span();
    let raw = lit.to_string();
    let Some(rel) = raw.strip_prefix('"').and_then(|r| r.strip_suffix('"')) else {
        return quote_spanned!(span=> compile_error!("expected a string path: `file = \"../models/NAME.bg\"`");).into_iter().collect();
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
            return quote_spanned!(span=> compile_error!(#msg);)
                .into_iter()
                .collect();
        }
    };
    let file = SourceFile::new(rel, text);
    let abs = path.to_string_lossy().to_string();
    let hash = content_hash(&file.text);
    match compile_text(&file.text).and_then(|c| check_emit(&c, opts).map(|()| c)) {
        Ok(mut c) => {
            if let Err(e) = select_scenes(&mut c, scenes) {
                return e;
            }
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
            let mut t = errors_to_tokens_at(&d, &file, span);
            if let Ok(ast) = syntax::parse_text(&file.text) {
                t.extend(stub(&ast));
            }
            let dep = quote!(
                const _: &str = include_str!(#abs);
            );
            t.extend(dep);
            t
        }
    }
}

/// What stands in for a model that failed: its module (`SCENES`, `scene`), and in it one
/// module per scene (the `nominal` one when it declares none) with the items of a generated
/// scene, empty (`N = NU = NY = 0`): `Scalar`, the sizes, names, `X0`, the Jacobian pattern
/// and flags, `derivative`, `outputs`, `energy`, `jacobian`, `INFO` and a `Scene` that is a
/// `bgdsl::System`, so that code naming them adds no error of its own.
fn stub(ast: &syntax::ast::Model) -> TokenStream {
    let m = quote::format_ident!("{}", ast.name.name);
    let mut scenes: Vec<&str> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            syntax::ast::Item::Scene(s) => Some(s.name.name.as_str()),
            _ => None,
        })
        .collect();
    if scenes.is_empty() {
        scenes.push("nominal");
    }
    let mut seen = std::collections::HashSet::new();
    scenes.retain(|s| seen.insert(*s));
    // A scene named by a Rust keyword is itself an error; it gets no module.
    let modules = scenes
        .iter()
        .filter_map(|s| syn::parse_str::<syn::Ident>(s).ok())
        .map(|s| {
            // `INFO`, `Scene` and its `GeneratedScene` impl, as every generated scene has them.
            let impls =
                crate::emit::scene_impls(crate::emit::Precision::F64, true, quote!(), false);
            quote! {
                pub mod #s {
                    pub type Scalar = f64;
                    pub const N: usize = 0;
                    pub const NU: usize = 0;
                    pub const NY: usize = 0;
                    pub const JAC_NNZ: usize = 0;
                    pub const STATE_NAMES: [&str; N] = [];
                    pub const STATE_KINDS: [::bgdsl::StateKind; N] = [];
                    pub const INPUT_NAMES: [&str; NU] = [];
                    pub const OUTPUT_NAMES: [&str; NY] = [];
                    pub const X0: [Scalar; N] = [];
                    pub const JAC_ROWS: [usize; JAC_NNZ] = [];
                    pub const JAC_COLS: [usize; JAC_NNZ] = [];
                    pub const A_VALUES: [Scalar; JAC_NNZ] = [];
                    pub const LINEAR: bool = false;
                    pub const AUTONOMOUS: bool = true;
                    pub const SPECTRAL_RADIUS_BOUND: ::core::option::Option<f64> =
                        ::core::option::Option::None;
                    pub const HORIZON: ::core::option::Option<f64> = ::core::option::Option::None;
                    pub const SAMPLE: ::core::option::Option<f64> = ::core::option::Option::None;
                    pub const BREAKPOINTS: [f64; 0] = [];
                    pub fn derivative(
                        _t: Scalar, _x: &[Scalar; N], _u: &[Scalar; NU], _dx: &mut [Scalar; N],
                    ) {}
                    pub fn outputs(
                        _t: Scalar, _x: &[Scalar; N], _u: &[Scalar; NU], _y: &mut [Scalar; NY],
                    ) {}
                    pub fn energy(_t: Scalar, _x: &[Scalar; N], _u: &[Scalar; NU]) -> Scalar {
                        0.0
                    }
                    pub fn jacobian(
                        _t: Scalar,
                        _x: &[Scalar; N],
                        _u: &[Scalar; NU],
                        _jac: &mut [Scalar; JAC_NNZ],
                    ) {}
                    #impls
                }
            }
        });
    if syn::parse_str::<syn::Ident>(&ast.name.name).is_err() {
        return TokenStream::new();
    }
    let names = scenes
        .iter()
        .filter(|s| syn::parse_str::<syn::Ident>(s).is_ok());
    quote! {
        #[allow(dead_code)]
        pub mod #m {
            pub const SCENES: &[&str] = &[#(#names),*];
            pub fn scene(_name: &str) -> ::core::option::Option<&'static dyn ::bgdsl::System> {
                ::core::option::Option::None
            }
            #(#modules)*
        }
    }
}

fn errors_to_tokens(d: &Diagnostics) -> TokenStream {
    let mut out = TokenStream::new();
    for e in d.errors.iter().take(diagnostic::MAX_SHOWN) {
        let msg = &e.message;
        let span = e.span.proc_span();
        out.extend(quote_spanned!(span=> compile_error!(#msg);));
        for (s, note) in &e.related {
            let span = s.proc_span();
            let note = format!("note: {note}");
            out.extend(quote_spanned!(span=> compile_error!(#note);));
        }
    }
    if let (Some(more), Some(first)) = (
        diagnostic::more_line(&d.errors),
        d.errors.get(diagnostic::MAX_SHOWN),
    ) {
        let span = first.span.proc_span();
        out.extend(quote_spanned!(span=> compile_error!(#more);));
    }
    out
}

fn errors_to_tokens_at(d: &Diagnostics, file: &SourceFile, span: Span) -> TokenStream {
    let mut out = TokenStream::new();
    for e in d.errors.iter().take(diagnostic::MAX_SHOWN) {
        let mut msg = format!("{}: {}", file.location(e.span), e.message);
        for (s, note) in &e.related {
            msg.push_str(&format!("\n{}: note: {note}", file.location(*s)));
        }
        out.extend(quote_spanned!(span=> compile_error!(#msg);));
    }
    if let (Some(more), Some(first)) = (
        diagnostic::more_line(&d.errors),
        d.errors.get(diagnostic::MAX_SHOWN),
    ) {
        let msg = format!("{}: {more}", file.location(first.span));
        out.extend(quote_spanned!(span=> compile_error!(#msg);));
    }
    out
}
