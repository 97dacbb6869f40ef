//! Property tests of the front end on hostile input: random strings, token soups from the
//! language's vocabulary, and mutations of every `models/*.bg` (tokens deleted, duplicated,
//! swapped, inserted, replaced; text truncated). Whatever the input, `compile_text` returns (never
//! panics), and every error it reports points into the text: a `Span::Text { lo, hi }` with
//! `lo <= hi <= len`, rendered as `FILE:LINE:COL: ` with LINE and COL at least 1.
//!
//! Seeded, so a failure reproduces; proptest shrinks a failing input before printing it.
//!
//! The whole `bgsim check` path (`compile_text`: syntax, sema, fem, causality, equations and
//! the check-time value checks) is fuzzed on mutated model files (`models/*.bg`,
//! `tests/models/*.bg`, `tests/cases/err/*.bg`): tokens deleted, duplicated, swapped and
//! inserted, numbers replaced by extremes (`0`, `-0`, `1e308`, `1e-308`, `NaN`, huge
//! integers...), deep nesting, long chains and runs of signs spliced in. Each case runs in its
//! own thread with a bounded stack ([`CASE_STACK`]) under `catch_unwind`, and is timed:
//! a panic, a stack overflow (which aborts the test process), an invalid span or a case over
//! [`CASE_LIMIT`] fails the test. `check_path_fuzz_seeded` runs a few thousand cases inside
//! `cargo test`; the dedicated run of 100,000 (or `BGDSL_FUZZ_CASES`) cases, which prints the
//! outcome counts and the slowest case, is
//!
//! ```text
//! BGDSL_FUZZ_CASES=100000 nice -n 10 cargo test --release -p bgdsl-codegen --test suite \
//!     -- --ignored fuzz_parser::check_path_fuzz_long --nocapture
//! ```

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use bgdsl_codegen::diagnostic::{Diagnostic, SourceFile, Span};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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

/// Whether a case compiled or was refused (with how many errors), or why it is a failure.
fn verify(text: &str) -> Result<Outcome, String> {
    let result = catch_unwind(AssertUnwindSafe(|| bgdsl_codegen::compile_text(text)));
    let (diags, outcome): (Vec<Diagnostic>, Outcome) = match result {
        Err(_) => return Err(format!("compile_text panicked on {text:?}")),
        Ok(Ok(c)) => (c.warnings, Outcome::Compiled),
        Ok(Err(d)) => {
            if d.is_empty() {
                return Err(format!("an Err without errors on {text:?}"));
            }
            let n = d.errors.len();
            (d.errors, Outcome::Refused(n))
        }
    };
    for d in &diags {
        let spans = std::iter::once(d.span).chain(d.related.iter().map(|r| r.0));
        for span in spans {
            match span {
                Span::Text { lo, hi } => {
                    if !(lo <= hi && hi <= text.len()) {
                        return Err(format!(
                            "span {lo}..{hi} outside the text (len {}) for `{}` on {text:?}",
                            text.len(),
                            d.message
                        ));
                    }
                }
                Span::Tokens(_) => {
                    return Err(format!(
                        "a token span from text for `{}` on {text:?}",
                        d.message
                    ));
                }
                Span::Synthetic => {
                    return Err(format!("a synthetic span for `{}` on {text:?}", d.message));
                }
            }
        }
    }
    let lines = text.split('\n').count();
    let rendered = SourceFile::new("fuzz.bg", text).render_list(&diags);
    for line in rendered.lines() {
        let Some(rest) = line.strip_prefix("fuzz.bg:") else {
            // A message may span several lines; only the first carries the location.
            continue;
        };
        let mut parts = rest.splitn(3, ':');
        let l = parts.next().and_then(|s| s.parse::<usize>().ok());
        let c = parts.next().and_then(|s| s.parse::<usize>().ok());
        if !matches!((l, c), (Some(l), Some(c)) if l >= 1 && c >= 1 && l <= lines) {
            return Err(format!("bad location in {line:?} for {text:?}"));
        }
    }
    if !diags.is_empty() && !rendered.starts_with("fuzz.bg:") {
        return Err(format!(
            "rendering does not start with a location: {rendered:?} for {text:?}"
        ));
    }
    Ok(outcome)
}

#[derive(Clone, Copy, Debug)]
enum Outcome {
    Compiled,
    Refused(usize),
}

fn check(text: &str) -> Result<(), TestCaseError> {
    verify(text).map(|_| ()).map_err(TestCaseError::fail)
}

/// The model files, read once: `models/*.bg`.
fn models() -> &'static [String] {
    static MODELS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    MODELS.get_or_init(|| {
        let texts = read_dir_bg("../models");
        assert!(!texts.is_empty(), "no models/*.bg");
        texts
    })
}

/// Every model file the check path is fuzzed on: `models/*.bg`, `tests/models/*.bg` and the
/// refused cases `tests/cases/err/*.bg`.
fn fuzz_corpus() -> &'static [String] {
    static CORPUS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    CORPUS.get_or_init(|| {
        let mut texts = models().to_vec();
        texts.extend(read_dir_bg("../tests/models"));
        texts.extend(read_dir_bg("../tests/cases/err"));
        texts
    })
}

fn read_dir_bg(rel: &str) -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bg"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect()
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
    for text in models().iter().chain(&read_dir_bg("../tests/models")) {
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

/// The stack of one fuzz case's thread: a quarter of a main thread's.
const CASE_STACK: usize = 2 << 20;

/// The longest a case may take.
const CASE_LIMIT: Duration = Duration::from_secs(10);

/// Numbers that are valid syntax with hostile values, and number-like text that is not.
const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "0.0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "1e-320",
    "1.7976931348623157e308",
    "1e309",
    "1e400",
    "1e-400",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "18446744073709551616",
    "340282366920938463463374607431768211456",
    "99999999999999999999999999999999999999999999999999",
    "1000000",
    "-1",
    "1e-12",
    "0.5",
    "0x10",
    "1_0",
    "1e",
    "1.e5",
];

/// A deep or long expression to splice in for a number, from the fuzz's own dice. Its value
/// is 1 (or -1), so the splice stresses the parser and the folding, not the size of a mesh
/// (long meshes are a known slow path of their own).
fn deep_piece(rng: &mut ChaCha8Rng) -> String {
    let n = [10, 90, 99, 100, 101, 150, 1000][rng.random_range(0..7)];
    match rng.random_range(0..6) {
        0 => format!("{}1{}", "(".repeat(n), ")".repeat(n)),
        1 => vec!["1"; 20 * n].join("*"),
        2 => vec!["0"; 20 * n].join("+") + "+1",
        3 => "-".repeat(10 * n + rng.random_range(0..2)) + "1",
        4 => vec!["1"; n].join("^"),
        _ => format!("{}1{}", "abs(".repeat(n), ")".repeat(n)),
    }
}

/// One mutated model file: 1 to 5 mutations of a corpus file.
fn fuzz_case(rng: &mut ChaCha8Rng) -> String {
    let corpus = fuzz_corpus();
    let mut p = pieces(&corpus[rng.random_range(0..corpus.len())]);
    for _ in 0..rng.random_range(1..=5) {
        if p.is_empty() {
            break;
        }
        let n = p.len();
        let i = rng.random_range(0..n);
        let numbers: Vec<usize> = (0..n)
            .filter(|&k| p[k].starts_with(|c: char| c.is_ascii_digit()))
            .collect();
        let number = if numbers.is_empty() {
            i
        } else {
            numbers[rng.random_range(0..numbers.len())]
        };
        match rng.random_range(0..10) {
            0 => {
                p.remove(i);
            }
            1 => {
                let s = p[i].clone();
                p.insert(i, s);
            }
            2 => p.swap(i, rng.random_range(0..n)),
            3 => p.insert(i, format!(" {} ", VOCAB[rng.random_range(0..VOCAB.len())])),
            4..=6 => p[number] = EXTREMES[rng.random_range(0..EXTREMES.len())].to_string(),
            7 => p[number] = deep_piece(rng),
            8 => {
                // Duplicate a whole line: repeated declarations and bonds.
                let text = p.concat();
                let lines: Vec<&str> = text.lines().collect();
                let k = rng.random_range(0..lines.len().max(1));
                let mut out: Vec<&str> = lines.clone();
                if let Some(l) = lines.get(k) {
                    out.insert(k, l);
                }
                p = pieces(&out.join("\n"));
            }
            _ => {
                let s: String = p.concat();
                let mut cut = rng.random_range(0..=s.len());
                while !s.is_char_boundary(cut) {
                    cut -= 1;
                }
                p = pieces(&s[..cut]);
            }
        }
    }
    p.concat()
}

/// What a run of the check-path fuzz saw.
#[derive(Default)]
struct FuzzStats {
    cases: usize,
    compiled: usize,
    refused: usize,
    errors: usize,
    slowest: Duration,
    slowest_case: String,
    total: Duration,
}

/// Runs `cases` seeded cases of the check path, each in a bounded-stack thread with a time
/// limit; the first failure (panic, invalid span, or a case over [`CASE_LIMIT`]) is an `Err`.
fn fuzz_check_path(cases: usize, seed: u64) -> Result<FuzzStats, String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stats = FuzzStats::default();
    for k in 0..cases {
        let text = fuzz_case(&mut rng);
        let (tx, rx) = std::sync::mpsc::channel();
        let input = text.clone();
        let start = Instant::now();
        std::thread::Builder::new()
            .stack_size(CASE_STACK)
            .spawn(move || {
                let r = verify(&input);
                let _ = tx.send(r);
            })
            .map_err(|e| format!("cannot spawn a case thread: {e}"))?;
        let outcome = match rx.recv_timeout(CASE_LIMIT) {
            Ok(r) => r.map_err(|e| format!("case {k} (seed {seed:#x}): {e}"))?,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                return Err(format!(
                    "case {k} (seed {seed:#x}) ran over {CASE_LIMIT:?}: {text:?}"
                ));
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(format!(
                    "case {k} (seed {seed:#x}) died without an answer: {text:?}"
                ));
            }
        };
        let took = start.elapsed();
        stats.cases += 1;
        stats.total += took;
        match outcome {
            Outcome::Compiled => stats.compiled += 1,
            Outcome::Refused(n) => {
                stats.refused += 1;
                stats.errors += n;
            }
        }
        if took > stats.slowest {
            stats.slowest = took;
            stats.slowest_case = text;
        }
    }
    Ok(stats)
}

fn report(stats: &FuzzStats) -> String {
    let snippet: String = stats
        .slowest_case
        .chars()
        .take(if std::env::var_os("BGDSL_FUZZ_FULL").is_some() {
            usize::MAX
        } else {
            160
        })
        .collect();
    format!(
        "{} cases: {} compiled, {} refused ({} errors), 0 panics, 0 stack overflows; \
         total {:.1?}, slowest {:.1?} on {snippet:?}...",
        stats.cases, stats.compiled, stats.refused, stats.errors, stats.total, stats.slowest
    )
}

#[test]
fn check_path_fuzz_seeded() {
    match fuzz_check_path(1500, 0xb9d5_0003) {
        Ok(stats) => {
            assert!(
                stats.compiled > 0 && stats.refused > 0,
                "{}",
                report(&stats)
            );
            println!("{}", report(&stats));
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
#[ignore = "the dedicated fuzz run: see the module's doc comment for its command"]
fn check_path_fuzz_long() {
    let cases = std::env::var("BGDSL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let seed = std::env::var("BGDSL_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0xb9d5_0004);
    match fuzz_check_path(cases, seed) {
        Ok(stats) => println!("{}", report(&stats)),
        Err(e) => panic!("{e}"),
    }
}
