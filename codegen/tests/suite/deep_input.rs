//! Deep and long input must not overflow the stack (issue 15, item 9): 5,000 nested
//! parentheses, a 20,000-term sum, 100,000 unary minus signs and a law with 20,000 terms once
//! crashed `bgsim check` with SIGABRT and no location. Nesting beyond
//! `bgdsl_codegen::syntax::MAX_NESTING` is a located error; long flat sums and products, runs
//! of signs and junctions with thousands of bonds compile.
//!
//! Every case runs in a thread with a small stack (2 MiB, a quarter of a main thread's), through
//! the whole check path (`compile_text`: syntax, sema, fem, causality, equations) and the
//! macro's emission path (`expand` on tokens, which emits the simulator), so a recursion that
//! grows with the input fails here rather than only on bigger inputs.

use std::str::FromStr;

use bgdsl_codegen::diagnostic::{Diagnostics, SourceFile};
use bgdsl_codegen::syntax::MAX_NESTING;
use proc_macro2::TokenStream;

const STACK: usize = 2 << 20;

/// Runs `f` in a thread with a [`STACK`]-byte stack.
fn small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(STACK)
        .spawn(f)
        .expect("spawn a thread")
        .join()
        .expect("the case panicked")
}

/// A model whose effort source has the value `expr`.
fn with_source(expr: &str) -> String {
    format!("model deep {{ Se s = {expr}; 1 j; I m = 1.0; bond s -> j; bond j -> m; output m.p; }}")
}

/// A model whose resistor has the law `e: law`.
fn with_law(law: &str) -> String {
    format!(
        "model deep {{ Se s = 1.0; 1 j; I m = 1.0; R d {{ e: {law} }}; \
         bond s -> j; bond j -> m; bond j -> d; output d.e; }}"
    )
}

/// Checks `text` and expands it through the macro's path. Returns the check result's
/// rendering (empty when it compiled) and the emitted tokens as text.
fn both_paths(text: String) -> (Result<(), String>, String) {
    small_stack(move || {
        let checked = bgdsl_codegen::compile_text(&text)
            .map(|_| ())
            .map_err(|d: Diagnostics| SourceFile::new("deep.bg", text.as_str()).render(&d));
        let tokens = TokenStream::from_str(&text).expect("the case lexes as Rust tokens");
        let emitted = bgdsl_codegen::expand(tokens, None).to_string();
        (checked, emitted)
    })
}

/// The one value of the source's output `m.p`'s rate, from the compiled scene.
fn source_value(text: String) -> f64 {
    small_stack(move || {
        let c = bgdsl_codegen::compile_text(&text).expect("compiles");
        let s = &c.scenes[0];
        s.dag.eval(&s.derivative, |_| 0.0)[0]
    })
}

#[test]
fn nesting_at_the_limit_compiles() {
    let n = MAX_NESTING - 1;
    let text = with_source(&format!("{}2{}", "(".repeat(n), ")".repeat(n)));
    let (checked, emitted) = both_paths(text.clone());
    assert_eq!(checked, Ok(()));
    assert!(!emitted.contains("compile_error"), "{emitted}");
    assert_eq!(source_value(text), 2.0);
}

#[test]
fn ten_times_the_nesting_limit_is_a_located_error() {
    for n in [10 * MAX_NESTING, 5_000] {
        let text = with_source(&format!("{}2{}", "(".repeat(n), ")".repeat(n)));
        // The first parenthesis past the limit: the limit's worth of `(` are open before it.
        let col = text.find('(').unwrap() + MAX_NESTING + 1;
        let (checked, emitted) = both_paths(text);
        let rendered = checked.expect_err("too deep");
        assert!(
            rendered.starts_with(&format!(
                "deep.bg:1:{col}: error: expression nested too deeply"
            )),
            "{rendered}"
        );
        assert!(rendered.contains(&format!("more than {MAX_NESTING} levels")));
        assert_eq!(
            rendered.lines().count(),
            1,
            "one error, no cascade: {rendered}"
        );
        assert!(
            emitted.contains("expression nested too deeply"),
            "{emitted}"
        );
    }
}

#[test]
fn deep_powers_and_calls_are_located_errors() {
    let n = 10 * MAX_NESTING;
    for expr in [
        vec!["1.0"; n].join(" ^ "),
        format!("{}1{}", "sin(".repeat(n), ")".repeat(n)),
        format!("{}1{}", "-(".repeat(n), ")".repeat(n)),
    ] {
        let (checked, _) = both_paths(with_source(&expr));
        let rendered = checked.expect_err("too deep");
        assert!(
            rendered.starts_with("deep.bg:1:") && rendered.contains("nested too deeply"),
            "{rendered}"
        );
    }
}

#[test]
fn long_flat_sums_compile_and_fold() {
    // The 20,000 terms, and ten times that.
    for n in [20_000, 200_000] {
        let text = with_source(&vec!["1"; n].join("+"));
        let (checked, emitted) = both_paths(text.clone());
        assert_eq!(checked, Ok(()));
        assert!(!emitted.contains("compile_error"));
        assert_eq!(source_value(text), n as f64);
    }
}

#[test]
fn long_mixed_chains_keep_their_signs() {
    // 1 - 2 + 3 - 4 + ... - 20000 = -10000, and a product chain 2 * 0.5 / 2 * 2 ... = 1.
    let n = 20_000;
    let mut s = String::from("1");
    for k in 2..=n {
        s.push_str(if k % 2 == 0 { " - " } else { " + " });
        s.push_str(&k.to_string());
    }
    assert_eq!(source_value(with_source(&s)), -(n as f64) / 2.0);
    let mut p = String::from("2");
    for k in 1..n {
        p.push_str(if k % 2 == 1 { " / 2" } else { " * 2" });
    }
    assert_eq!(source_value(with_source(&p)), 1.0);
}

#[test]
fn a_hundred_thousand_minus_signs_are_one_sign_or_none() {
    // Ten times the 100,000 as well: signs are read in a loop, not recursively.
    for (n, want) in [(100_000, 3.0), (100_001, -3.0), (1_000_000, 3.0)] {
        let text = with_source(&format!("{}3", "-".repeat(n)));
        let (checked, emitted) = both_paths(text.clone());
        assert_eq!(checked, Ok(()));
        assert!(!emitted.contains("compile_error"));
        assert_eq!(source_value(text), want);
    }
}

#[test]
fn a_law_with_twenty_thousand_terms_compiles() {
    // e(f) = tanh(f) + tanh(f/2) + ...: distinct terms, so nothing folds away.
    for n in [2_000, 20_000] {
        let law: Vec<String> = (0..n).map(|k| format!("tanh(f / {})", k + 1)).collect();
        let text = with_law(&law.join(" + "));
        let (checked, emitted) = both_paths(text);
        assert_eq!(checked, Ok(()));
        assert!(!emitted.contains("compile_error"));
    }
}

#[test]
fn a_junction_with_thousands_of_bonds_compiles() {
    // One 1-junction with 5,000 resistors: its effort sum is a chain of 5,000 terms in the
    // DAG, which substitution, differentiation and emission walk without recursion.
    let n = 5_000;
    let mut text =
        String::from("model wide { Se s = 1.0; 1 j; I m = 1.0; bond s -> j; bond j -> m; ");
    for k in 0..n {
        text.push_str(&format!("R r{k} = {}; bond j -> r{k}; ", 1 + k % 5));
    }
    text.push_str("output m.f, dissipation; }");
    let (checked, emitted) = both_paths(text);
    assert_eq!(checked, Ok(()));
    assert!(!emitted.contains("compile_error"));
}

#[test]
fn generated_source_of_a_long_sum_formats() {
    // `bgsim generate` formats the emitted code with syn and prettyplease, which recurse on
    // nesting: the emitted expressions are bounded in depth.
    let law: Vec<String> = (0..20_000)
        .map(|k| format!("tanh(f / {})", k + 1))
        .collect();
    let text = with_law(&law.join(" + "));
    let src = small_stack(move || {
        bgdsl_codegen::generate_source("deep.bg", &text, "test").map_err(|d| d.errors.len())
    });
    assert!(src.expect("generates").contains("pub mod deep"));
}
