//! Algebraic loops through resistors: solved exactly at compile time when linear, reported
//! with the loop's elements when not.

use bgdsl_codegen::compile_text;
use bgdsl_codegen::equations::dag::Node;

/// A current source into R1 in parallel with R2 + R3 in series. SCAP puts R1 and R2 in
/// resistance causality and R3 in conductance causality, which closes a loop
/// e_a = R1 (i - f_b), f_b = (e_a - R2 f_b) / R3.
const LOOP: &str = "model resistive_loop {
    Sf src = input;
    0 a; 1 b;
    R r1 = 3.0; R r2 = 4.0; R r3 = 5.0;
    bond src -> a; bond a -> r1; bond a -> b; bond b -> r2; bond b -> r3;
    output r1.e, r2.f, dissipation, power;
}";

#[test]
fn linear_loop_is_solved_exactly() {
    let c = compile_text(LOOP).unwrap();
    let s = &c.scenes[0];
    assert_eq!(s.states.len(), 0);
    assert_eq!(s.inputs.len(), 1);
    for i in [2.0, -0.7, 13.0] {
        let y = s.dag.eval(
            &s.outputs.iter().map(|o| o.value).collect::<Vec<_>>(),
            |n| {
                if matches!(n, Node::Input(0)) { i } else { 0.0 }
            },
        );
        // Current divider: R1 carries i * 9 / 12, the series branch i * 3 / 12.
        let (e1, f2) = (3.0 * i * 9.0 / 12.0, i * 3.0 / 12.0);
        assert!(
            (y[0] - e1).abs() <= 1e-14 * e1.abs(),
            "r1.e = {} vs {e1}",
            y[0]
        );
        assert!(
            (y[1] - f2).abs() <= 1e-14 * f2.abs(),
            "r2.f = {} vs {f2}",
            y[1]
        );
        // Power balance: all source power is dissipated.
        assert!(
            (y[2] - y[3]).abs() <= 1e-13 * y[3].abs(),
            "dissipation {} vs power {}",
            y[2],
            y[3]
        );
    }
}

#[test]
fn nonlinear_loop_is_reported_with_its_elements() {
    let text = LOOP.replace("R r2 = 4.0;", "R r2 { e: 4.0 * tanh(f) };");
    let err = compile_text(&text).unwrap_err();
    let msg = &err.errors[0].message;
    assert!(msg.contains("nonlinear algebraic loop"), "{msg}");
    for name in ["`r1`", "`r2`", "`r3`"] {
        assert!(msg.contains(name), "{msg} names {name}");
    }
}

#[test]
fn rust_keywords_cannot_name_models_or_scenes() {
    let err = compile_text("model loop { Se s = 1.0; R r = 1.0; bond s -> r; scene type { } }")
        .unwrap_err();
    let msgs: Vec<&str> = err.errors.iter().map(|e| e.message.as_str()).collect();
    assert!(
        msgs.iter().any(|m| m.contains("`loop` is a Rust keyword")),
        "{msgs:?}"
    );
    assert!(
        msgs.iter().any(|m| m.contains("`type` is a Rust keyword")),
        "{msgs:?}"
    );
}
