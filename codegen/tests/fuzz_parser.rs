//! Property tests of the front end on hostile input: random strings, token soups from the
//! language's vocabulary, and mutations of every `models/*.bg` (tokens deleted, duplicated,
//! swapped, inserted, replaced; text truncated). Whatever the input, `compile_text` returns (never
//! panics), and every error it reports points into the text: a `Span::Text { lo, hi }` with
//! `lo <= hi <= len`, rendered as `FILE:LINE:COL: ` with LINE and COL at least 1.
//!
//! Seeded, so a failure reproduces; proptest shrinks a failing input before printing it.

use std::panic::{AssertUnwindSafe, catch_unwind};

use bgdsl_codegen::diagnostic::{Diagnostics, SourceFile, Span};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Words, punctuation and numbers of the language, including near misses.
const VOCAB: &[&str] = &[
    "model",
    "param",
    "bond",
    "init",
    "horizon",
    "sample",
    "output",
    "scene",
    "input",
    "material",
    "mesh",
    "fix",
    "node",
    "elastic",
    "grid",
    "Se",
    "Sf",
    "I",
    "C",
    "R",
    "TF",
    "GY",
    "0",
    "1",
    "E",
    "nu",
    "plane",
    "stress",
    "strain",
    "thickness",
    "cells",
    "split",
    "diagonal",
    "x",
    "y",
    "top",
    "bottom",
    "left",
    "right",
    "free",
    "stiffness",
    "point_mass",
    "dashpot",
    "mass",
    "compliance",
    "inertia",
    "resistance",
    "conductance",
    "H",
    "e",
    "f",
    "q",
    "p",
    "t",
    "ux",
    "uy",
    "energy",
    "power",
    "dissipation",
    "pi",
    "sin",
    "sqrt",
    "tanh",
    "step",
    "ramp",
    "pulse",
    "pow",
    "min",
    "max",
    "fn",
    "self",
    "m",
    "v",
    "j",
    "k",
    "a",
    "b",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ";",
    ":",
    ",",
    "=",
    "->",
    "<-",
    ".",
    "..",
    "+",
    "-",
    "*",
    "/",
    "^",
    "//",
    "/*",
    "*/",
    "#",
    "\"",
    "'",
    "2.5",
    "-1.0",
    "1e3",
    "1e400",
    "0.0",
    "1e-320",
    "3",
    "007",
    "1.2.3",
    "_",
    "é",
    "\n",
    " ",
];

fn check(text: &str) -> Result<(), TestCaseError> {
    let result = catch_unwind(AssertUnwindSafe(|| bgdsl_codegen::compile_text(text)));
    let diags: Diagnostics = match result {
        Err(_) => {
            return Err(TestCaseError::fail(format!(
                "compile_text panicked on {text:?}"
            )));
        }
        Ok(Ok(_)) => return Ok(()),
        Ok(Err(d)) => d,
    };
    prop_assert!(!diags.is_empty(), "an Err without errors on {:?}", text);
    for d in &diags.errors {
        let spans = std::iter::once(d.span).chain(d.related.iter().map(|r| r.0));
        for span in spans {
            match span {
                Span::Text { lo, hi } => prop_assert!(
                    lo <= hi && hi <= text.len(),
                    "span {}..{} outside the text (len {}) for `{}` on {:?}",
                    lo,
                    hi,
                    text.len(),
                    d.message,
                    text
                ),
                Span::Tokens(_) => {
                    prop_assert!(
                        false,
                        "a token span from text for `{}` on {:?}",
                        d.message,
                        text
                    )
                }
            }
        }
    }
    let lines = text.split('\n').count();
    let rendered = SourceFile::new("fuzz.bg", text).render(&diags);
    for line in rendered.lines() {
        let Some(rest) = line.strip_prefix("fuzz.bg:") else {
            // A message may span several lines; only the first carries the location.
            continue;
        };
        let mut parts = rest.splitn(3, ':');
        let l = parts.next().and_then(|s| s.parse::<usize>().ok());
        let c = parts.next().and_then(|s| s.parse::<usize>().ok());
        prop_assert!(
            matches!((l, c), (Some(l), Some(c)) if l >= 1 && c >= 1 && l <= lines),
            "bad location in {:?} for {:?}",
            line,
            text
        );
    }
    prop_assert!(
        rendered.starts_with("fuzz.bg:"),
        "rendering does not start with a location: {:?} for {:?}",
        rendered,
        text
    );
    Ok(())
}

/// The model files, read once.
fn models() -> &'static [String] {
    static MODELS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    MODELS.get_or_init(|| {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "bg"))
            .collect();
        paths.sort();
        let texts: Vec<String> = paths
            .iter()
            .map(|p| std::fs::read_to_string(p).unwrap())
            .collect();
        assert!(!texts.is_empty(), "no models/*.bg");
        texts
    })
}

/// Splits a text into pieces whose concatenation is the text: runs of word characters,
/// runs of whitespace, and single other characters.
fn pieces(text: &str) -> Vec<String> {
    let class = |c: char| {
        if c.is_alphanumeric() || c == '_' || c == '.' {
            0
        } else if c.is_whitespace() {
            1
        } else {
            2
        }
    };
    let mut out: Vec<String> = Vec::new();
    let mut last = None;
    for ch in text.chars() {
        let k = class(ch);
        match out.last_mut() {
            Some(s) if last == Some(k) && k != 2 => s.push(ch),
            _ => out.push(ch.to_string()),
        }
        last = Some(k);
    }
    out
}

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Swap(usize, usize),
    Insert(usize, &'static str),
    /// Replaces a piece, e.g. a number by `0`, `-1.0` or `1e400`: valid syntax, hostile values.
    Replace(usize, &'static str),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let idx = any::<usize>();
    prop_oneof![
        idx.prop_map(Mutation::Delete),
        idx.prop_map(Mutation::Duplicate),
        (idx, idx).prop_map(|(a, b)| Mutation::Swap(a, b)),
        (idx, prop::sample::select(VOCAB)).prop_map(|(a, w)| Mutation::Insert(a, w)),
        (idx, prop::sample::select(VOCAB)).prop_map(|(a, w)| Mutation::Replace(a, w)),
        idx.prop_map(Mutation::Truncate),
    ]
}

fn mutate(text: &str, muts: &[Mutation]) -> String {
    let mut p = pieces(text);
    for m in muts {
        if p.is_empty() {
            break;
        }
        let n = p.len();
        match *m {
            Mutation::Delete(i) => {
                p.remove(i % n);
            }
            Mutation::Duplicate(i) => {
                let s = p[i % n].clone();
                p.insert(i % n, s);
            }
            Mutation::Swap(i, j) => p.swap(i % n, j % n),
            Mutation::Insert(i, w) => p.insert(i % (n + 1), format!(" {w} ")),
            Mutation::Replace(i, w) => p[i % n] = w.to_string(),
            Mutation::Truncate(i) => {
                let s: String = p.concat();
                let mut cut = i % (s.len() + 1);
                while !s.is_char_boundary(cut) {
                    cut -= 1;
                }
                p = pieces(&s[..cut]);
            }
        }
    }
    p.concat()
}

proptest! {
    #![proptest_config(config(2000, 0xb9d5_0001))]

    #[test]
    fn random_printable_text_never_panics(text in "[ -~\n\t]{0,300}") {
        check(&text)?;
    }

    #[test]
    fn random_unicode_never_panics(text in "\\PC{0,200}") {
        check(&text)?;
    }
}

proptest! {
    #![proptest_config(config(2000, 0xb9d5_0002))]

    #[test]
    fn token_soup_never_panics(
        words in prop::collection::vec(prop::sample::select(VOCAB), 0..80),
        glue in prop::collection::vec(prop::sample::select(&[" ", "", "\n"][..]), 80),
        wrapped in any::<bool>(),
    ) {
        let mut soup = String::new();
        for (w, g) in words.iter().zip(&glue) {
            soup.push_str(w);
            soup.push_str(g);
        }
        let text = if wrapped { format!("model m {{ {soup} }}") } else { soup };
        check(&text)?;
    }

    #[test]
    fn mutated_models_never_panic(
        which in any::<usize>(),
        muts in prop::collection::vec(mutation(), 1..6),
    ) {
        let models = models();
        let text = mutate(&models[which % models.len()], &muts);
        check(&text)?;
    }
}

#[test]
fn every_model_compiles_unmutated() {
    for text in models() {
        if let Err(d) = bgdsl_codegen::compile_text(text) {
            panic!("{}", SourceFile::new("model", text.as_str()).render(&d));
        }
    }
}

#[test]
fn pieces_reassemble() {
    for text in models() {
        assert_eq!(pieces(text).concat(), *text);
    }
}
