//! Tokens, from either entry point: a source text (our own lexer, byte-offset spans) or a
//! `proc_macro2::TokenStream` (compiler spans). Both produce the same flat token list, so one
//! parser serves the macro, the CLI and the run-time twin.

use crate::diagnostic::{Diagnostics, Span};
use proc_macro2::{Delimiter, Spacing, TokenStream, TokenTree};

#[derive(Clone, Debug, PartialEq)]
pub enum TokKind {
    Ident(String),
    Number(f64),
    Str(String),
    Punct(Punct),
    Eof,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Punct {
    Semi,
    Comma,
    Colon,
    Dot,
    DotDot,
    Arrow,
    Eq,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    LBrace,
    RBrace,
    LBracket,
    RBracket,
}

impl Punct {
    pub fn text(self) -> &'static str {
        match self {
            Punct::Semi => ";",
            Punct::Comma => ",",
            Punct::Colon => ":",
            Punct::Dot => ".",
            Punct::DotDot => "..",
            Punct::Arrow => "->",
            Punct::Eq => "=",
            Punct::Plus => "+",
            Punct::Minus => "-",
            Punct::Star => "*",
            Punct::Slash => "/",
            Punct::Caret => "^",
            Punct::LParen => "(",
            Punct::RParen => ")",
            Punct::LBrace => "{",
            Punct::RBrace => "}",
            Punct::LBracket => "[",
            Punct::RBracket => "]",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Tok {
    pub kind: TokKind,
    pub span: Span,
}

impl Tok {
    pub fn describe(&self) -> String {
        match &self.kind {
            TokKind::Ident(s) => format!("`{s}`"),
            TokKind::Number(_) => "a number".into(),
            TokKind::Str(_) => "a string".into(),
            TokKind::Punct(p) => format!("`{}`", p.text()),
            TokKind::Eof => "the end of the model".into(),
        }
    }
}

/// Lexes a source text. `//` and `/* */` comments and whitespace are skipped.
pub fn lex_text(text: &str) -> Result<Vec<Tok>, Diagnostics> {
    let bytes = text.as_bytes();
    let mut toks = Vec::new();
    let mut diags = Diagnostics::default();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if c == b'/' && bytes.get(i + 1) == Some(&b'/') {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'/' && bytes.get(i + 1) == Some(&b'*') {
            i += 2;
            while i < bytes.len() && !(bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/')) {
                i += 1;
            }
            if i >= bytes.len() {
                diags.error(
                    Span::Text {
                        lo: start,
                        hi: start + 2,
                    },
                    "unterminated block comment: close it with `*/`",
                );
            }
            i += 2;
            continue;
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            toks.push(Tok {
                kind: TokKind::Ident(text[start..i].to_string()),
                span: Span::Text { lo: start, hi: i },
            });
            continue;
        }
        if c.is_ascii_digit() {
            i = scan_number(bytes, i);
            let span = Span::Text { lo: start, hi: i };
            // An identifier glued to a number (`6x2`) is a mistake; Rust would call it a suffix.
            if i < bytes.len() && (bytes[i].is_ascii_alphabetic() || bytes[i] == b'_') {
                let mut j = i;
                while j < bytes.len() && (bytes[j].is_ascii_alphanumeric() || bytes[j] == b'_') {
                    j += 1;
                }
                diags.error(
                    Span::Text { lo: start, hi: j },
                    format!(
                        "invalid number `{}`: separate a number from a name with a space",
                        &text[start..j]
                    ),
                );
                i = j;
                continue;
            }
            match parse_number(&text[start..i]) {
                Ok(v) => toks.push(Tok {
                    kind: TokKind::Number(v),
                    span,
                }),
                Err(bad) => diags.error(span, bad.message(&text[start..i], "")),
            }
            continue;
        }
        if c == b'"' {
            i += 1;
            while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                i += 1;
            }
            if i >= bytes.len() || bytes[i] != b'"' {
                diags.error(
                    Span::Text { lo: start, hi: i },
                    "unterminated string: close it with `\"`",
                );
                continue;
            }
            i += 1;
            toks.push(Tok {
                kind: TokKind::Str(text[start + 1..i - 1].to_string()),
                span: Span::Text { lo: start, hi: i },
            });
            continue;
        }
        let two = |a: u8, b: u8| c == a && bytes.get(i + 1) == Some(&b);
        let (p, len) = if two(b'-', b'>') {
            (Some(Punct::Arrow), 2)
        } else if two(b'.', b'.') {
            (Some(Punct::DotDot), 2)
        } else {
            (single_punct(c as char), 1)
        };
        let ch_len = text[i..].chars().next().map_or(1, char::len_utf8);
        match p {
            Some(p) => {
                toks.push(Tok {
                    kind: TokKind::Punct(p),
                    span: Span::Text { lo: i, hi: i + len },
                });
                i += len;
            }
            None => {
                let ch = &text[i..i + ch_len];
                diags.error(
                    Span::Text {
                        lo: i,
                        hi: i + ch_len,
                    },
                    format!("unexpected character `{ch}`"),
                );
                i += ch_len;
            }
        }
    }
    toks.push(Tok {
        kind: TokKind::Eof,
        span: Span::Text {
            lo: text.len(),
            hi: text.len(),
        },
    });
    diags.finish(toks)
}

fn single_punct(c: char) -> Option<Punct> {
    Some(match c {
        ';' => Punct::Semi,
        ',' => Punct::Comma,
        ':' => Punct::Colon,
        '.' => Punct::Dot,
        '=' => Punct::Eq,
        '+' => Punct::Plus,
        '-' => Punct::Minus,
        '*' => Punct::Star,
        '/' => Punct::Slash,
        '^' => Punct::Caret,
        '(' => Punct::LParen,
        ')' => Punct::RParen,
        '{' => Punct::LBrace,
        '}' => Punct::RBrace,
        '[' => Punct::LBracket,
        ']' => Punct::RBracket,
        _ => return None,
    })
}

/// Scans digits, an optional fraction (not when `..` follows, so `0..3` is a range) and an
/// optional exponent.
fn scan_number(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'_') {
        i += 1;
    }
    if i < b.len()
        && b[i] == b'.'
        && b.get(i + 1) != Some(&b'.')
        && !b
            .get(i + 1)
            .is_some_and(|c| c.is_ascii_alphabetic() || *c == b'_')
    {
        i += 1;
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'_') {
            i += 1;
        }
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    i
}

/// Why a number literal was refused.
enum BadNumber {
    Invalid,
    /// The literal's magnitude is beyond `f64` (it would be infinite) or so small that it
    /// would round to zero.
    OutOfRange,
}

impl BadNumber {
    fn message(&self, s: &str, hint: &str) -> String {
        match self {
            BadNumber::Invalid => format!("invalid number `{s}`{hint}"),
            BadNumber::OutOfRange => format!(
                "number out of range: `{s}` is beyond the range of f64 (magnitudes from about \
                 4.9e-324 to 1.8e308); rescale the model's units"
            ),
        }
    }
}

fn parse_number(s: &str) -> Result<f64, BadNumber> {
    let clean: String = s.chars().filter(|&c| c != '_').collect();
    let v = clean.parse::<f64>().map_err(|_| BadNumber::Invalid)?;
    let nonzero_digits = clean
        .split(['e', 'E'])
        .next()
        .is_some_and(|m| m.bytes().any(|b| (b'1'..=b'9').contains(&b)));
    if !v.is_finite() || (v == 0.0 && nonzero_digits) {
        return Err(BadNumber::OutOfRange);
    }
    Ok(v)
}

/// Flattens a macro's token stream into the parser's token list.
pub fn lex_tokens(stream: TokenStream) -> Result<Vec<Tok>, Diagnostics> {
    let mut toks = Vec::new();
    let mut diags = Diagnostics::default();
    flatten(stream, &mut toks, &mut diags);
    let end = toks
        .last()
        .map_or_else(proc_macro2::Span::call_site, |t: &Tok| t.span.proc_span());
    toks.push(Tok {
        kind: TokKind::Eof,
        span: Span::Tokens(end),
    });
    diags.finish(toks)
}

/// Flattens nested groups with an explicit stack of open groups, so deeply nested input
/// (thousands of parentheses) cannot overflow the stack.
fn flatten(stream: TokenStream, toks: &mut Vec<Tok>, diags: &mut Diagnostics) {
    // Each open group: its remaining tokens, the closing token to push after them, and the
    // pending joint punctuation of that level.
    type Level = (
        proc_macro2::token_stream::IntoIter,
        Option<Tok>,
        Option<(char, proc_macro2::Span)>,
    );
    let mut stack: Vec<Level> = vec![(stream.into_iter(), None, None)];
    while let Some((iter, _, pending_joint)) = stack.last_mut() {
        let Some(tt) = iter.next() else {
            if let Some((_, Some(close), _)) = stack.pop() {
                toks.push(close);
            }
            continue;
        };
        let joint = pending_joint.take();
        match tt {
            TokenTree::Group(g) => {
                let (open, close) = match g.delimiter() {
                    Delimiter::Parenthesis => (Punct::LParen, Punct::RParen),
                    Delimiter::Brace => (Punct::LBrace, Punct::RBrace),
                    Delimiter::Bracket => (Punct::LBracket, Punct::RBracket),
                    Delimiter::None => {
                        stack.push((g.stream().into_iter(), None, None));
                        continue;
                    }
                };
                toks.push(Tok {
                    kind: TokKind::Punct(open),
                    span: Span::Tokens(g.span_open()),
                });
                let close = Tok {
                    kind: TokKind::Punct(close),
                    span: Span::Tokens(g.span_close()),
                };
                stack.push((g.stream().into_iter(), Some(close), None));
            }
            TokenTree::Ident(id) => {
                let s = id.to_string();
                let s = s.strip_prefix("r#").map(str::to_string).unwrap_or(s);
                toks.push(Tok {
                    kind: TokKind::Ident(s),
                    span: Span::Tokens(id.span()),
                });
            }
            TokenTree::Punct(p) => {
                let c = p.as_char();
                let span = p.span();
                // Joint pairs: `->` and `..`.
                if let Some((prev, prev_span)) = joint {
                    let merged = match (prev, c) {
                        ('-', '>') => Some(Punct::Arrow),
                        ('.', '.') => Some(Punct::DotDot),
                        _ => None,
                    };
                    if let Some(m) = merged {
                        toks.pop();
                        toks.push(Tok {
                            kind: TokKind::Punct(m),
                            span: Span::Tokens(prev_span.join(span).unwrap_or(prev_span)),
                        });
                        continue;
                    }
                }
                match single_punct(c) {
                    Some(pk) => toks.push(Tok {
                        kind: TokKind::Punct(pk),
                        span: Span::Tokens(span),
                    }),
                    None => diags.error(Span::Tokens(span), format!("unexpected character `{c}`")),
                }
                if p.spacing() == Spacing::Joint
                    && let Some(level) = stack.last_mut()
                {
                    level.2 = Some((c, span));
                }
            }
            TokenTree::Literal(lit) => {
                let span = Span::Tokens(lit.span());
                let s = lit.to_string();
                if let Some(inner) = s.strip_prefix('"').and_then(|r| r.strip_suffix('"')) {
                    toks.push(Tok {
                        kind: TokKind::Str(inner.replace("\\\\", "\\").replace("\\\"", "\"")),
                        span,
                    });
                } else if s.starts_with(|c: char| c.is_ascii_digit()) {
                    // Rust lexes `0..3` as `0` `..` `3` and `1.0` as one literal; suffixes such
                    // as `1.0f64` or `6x2` are not numbers of this language.
                    let end = scan_number(s.as_bytes(), 0);
                    let parsed = if end == s.len() {
                        parse_number(&s)
                    } else {
                        Err(BadNumber::Invalid)
                    };
                    match parsed {
                        Ok(v) => toks.push(Tok {
                            kind: TokKind::Number(v),
                            span,
                        }),
                        Err(bad) => diags.error(
                            span,
                            bad.message(
                                &s,
                                ": write a plain number, separated from names by a space",
                            ),
                        ),
                    }
                } else {
                    diags.error(span, format!("unexpected literal `{s}`"));
                }
            }
        }
    }
}
