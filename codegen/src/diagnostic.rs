//! Spans, diagnostics and their rendering.
//!
//! A model comes either as tokens inside `bgdsl::model! { ... }` (spans are compiler spans, so
//! `compile_error!` lands on the offending token) or as text from a file (spans are byte
//! ranges, rendered as `FILE:LINE:COL: message`). Every phase collects all of its errors in a
//! [`Diagnostics`] before the pipeline stops, so a user sees every problem at once. A
//! [`Severity::Warning`] (a model that compiles but is likely wrong) never stops it; warnings
//! travel beside the result ([`crate::Compiled::warnings`]). Rendering shows at most
//! [`MAX_SHOWN`] diagnostics, then how many more there were.

use std::fmt;

/// Where a token came from.
#[derive(Clone, Copy, Debug)]
pub enum Span {
    /// A token of a macro invocation.
    Tokens(proc_macro2::Span),
    /// A byte range `lo..hi` of a source text.
    Text { lo: usize, hi: usize },
    /// No place in the source: something the compiler made itself (a support's zero flow,
    /// an internal error about emitted code). Rendered at the start of the text.
    Synthetic,
}

impl Span {
    /// A span covering both `self` and `other` where possible (text spans), else `self`.
    pub fn to(self, other: Span) -> Span {
        match (self, other) {
            (Span::Text { lo, .. }, Span::Text { hi, .. }) if hi >= lo => Span::Text { lo, hi },
            (Span::Tokens(a), Span::Tokens(b)) => Span::Tokens(a.join(b).unwrap_or(a)),
            _ => self,
        }
    }

    /// The compiler span to attach an error to (the call site for text spans).
    pub fn proc_span(self) -> proc_macro2::Span {
        match self {
            Span::Tokens(s) => s,
            Span::Text { .. } | Span::Synthetic => proc_macro2::Span::call_site(),
        }
    }
}

/// How many diagnostics a rendering shows before it counts the rest.
pub const MAX_SHOWN: usize = 50;

/// Whether a diagnostic stops compilation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Severity {
    /// The model is refused.
    #[default]
    Error,
    /// The model compiles, but is probably not what was meant.
    Warning,
}

impl Severity {
    /// `error` or `warning`, as rendered after the location.
    pub fn label(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }
}

/// One error or warning, with an optional second location (the other party of a conflict).
#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub span: Span,
    pub message: String,
    pub related: Vec<(Span, String)>,
    pub severity: Severity,
}

impl Diagnostic {
    /// An error.
    pub fn new(span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            span,
            message: message.into(),
            related: Vec::new(),
            severity: Severity::Error,
        }
    }

    /// A warning: reported, but the model still compiles.
    pub fn warning(span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::new(span, message)
        }
    }

    /// Adds a second location, e.g. the other element of a causal conflict.
    pub fn with_related(mut self, span: Span, message: impl Into<String>) -> Self {
        self.related.push((span, message.into()));
        self
    }
}

/// Errors collected by a phase.
#[derive(Clone, Debug, Default)]
pub struct Diagnostics {
    pub errors: Vec<Diagnostic>,
}

impl Diagnostics {
    pub fn push(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }

    pub fn error(&mut self, span: Span, message: impl Into<String>) {
        self.errors.push(Diagnostic::new(span, message));
    }

    pub fn is_empty(&self) -> bool {
        self.errors.is_empty()
    }

    pub fn extend(&mut self, other: Diagnostics) {
        self.errors.extend(other.errors);
    }

    /// `Ok(value)` when nothing was reported, else every collected error.
    pub fn finish<T>(self, value: T) -> Result<T, Diagnostics> {
        if self.errors.is_empty() {
            Ok(value)
        } else {
            Err(self)
        }
    }
}

impl Diagnostics {
    /// Adds every error of `other` after this one's (as `syn::Error::combine` does).
    pub fn combine(&mut self, other: impl Into<Diagnostics>) {
        self.extend(other.into());
    }

    /// Records a [`Failure`]: a new error is added; one already reported adds nothing.
    pub fn report(&mut self, f: Failure) {
        if let Failure::Error(d) = f {
            self.push(d);
        }
    }
}

/// Without a source text to place them: one message per line.
impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.errors.iter().enumerate() {
            if i > 0 {
                f.write_str("\n")?;
            }
            write!(f, "{}: {}", d.severity.label(), d.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

impl AsRef<Diagnostics> for Diagnostics {
    fn as_ref(&self) -> &Diagnostics {
        self
    }
}

/// Why a check failed: a new error, or a use of a name whose own declaration failed and was
/// already reported. The second stays silent, so the user sees the real error rather than a
/// cascade.
#[derive(Clone, Debug)]
pub enum Failure {
    Error(Diagnostic),
    Reported,
}

impl From<Diagnostic> for Failure {
    fn from(d: Diagnostic) -> Self {
        Failure::Error(d)
    }
}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics { errors: vec![d] }
    }
}

/// A source text with the name the user gave it, for rendering text spans.
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub name: String,
    pub text: String,
    line_starts: Vec<usize>,
}

impl SourceFile {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(
            text.char_indices()
                .filter(|&(_, c)| c == '\n')
                .map(|(i, _)| i + 1),
        );
        SourceFile {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let col = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        (line + 1, col + 1)
    }

    /// `FILE:LINE:COL` of a span (spans from tokens have no position in this file).
    pub fn location(&self, span: Span) -> String {
        match span {
            Span::Text { lo, .. } => {
                let (l, c) = self.line_col(lo);
                format!("{}:{}:{}", self.name, l, c)
            }
            Span::Synthetic => format!("{}:1:1", self.name),
            Span::Tokens(s) => {
                let lc = s.start();
                format!("{}:{}:{}", self.name, lc.line, lc.column + 1)
            }
        }
    }

    /// Every error as `FILE:LINE:COL: error: message`, related locations on their own
    /// lines; at most [`MAX_SHOWN`], then a line counting the rest.
    pub fn render(&self, diags: &impl AsRef<Diagnostics>) -> String {
        self.render_list(&diags.as_ref().errors)
    }

    /// Diagnostics of either severity as `FILE:LINE:COL: error: message` or
    /// `FILE:LINE:COL: warning: message`; at most [`MAX_SHOWN`], then a count of the rest.
    pub fn render_list(&self, diags: &[Diagnostic]) -> String {
        let mut out = String::new();
        for d in diags.iter().take(MAX_SHOWN) {
            out.push_str(&format!(
                "{}: {}: {}\n",
                self.location(d.span),
                d.severity.label(),
                d.message
            ));
            for (span, msg) in &d.related {
                out.push_str(&format!("{}: note: {}\n", self.location(*span), msg));
            }
        }
        if let (Some(more), Some(first)) = (more_line(diags), diags.get(MAX_SHOWN)) {
            out.push_str(&format!("{}: {more}\n", self.location(first.span)));
        }
        out
    }
}

/// `note: and N more errors from here on (only the first 50 are shown)` when a list is
/// capped; rendered at the first diagnostic left out.
pub fn more_line(diags: &[Diagnostic]) -> Option<String> {
    let rest = diags.get(MAX_SHOWN..)?;
    if rest.is_empty() {
        return None;
    }
    let errors = rest
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .count();
    let warnings = rest.len() - errors;
    let count = |n: usize, what: &str| match n {
        0 => None,
        1 => Some(format!("1 more {what}")),
        n => Some(format!("{n} more {what}s")),
    };
    let parts: Vec<String> = [count(errors, "error"), count(warnings, "warning")]
        .into_iter()
        .flatten()
        .collect();
    Some(format!(
        "note: and {} from here on (only the first {MAX_SHOWN} are shown)",
        parts.join(" and ")
    ))
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Diagnostic {}
