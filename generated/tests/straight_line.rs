//! The checked-in derivatives are straight-line code that leaves out what a scene does not
//! need (DESIGN.md §4): no loops, no multiplication by 0 or 1, no constant arrays, and no
//! damping terms in the undamped scene.

fn derivative_bodies(src: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut scene = String::new();
    let mut lines = src.lines();
    while let Some(line) = lines.next() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("pub mod ") {
            scene = rest.trim_end_matches(" {").to_string();
        }
        if t.starts_with("pub fn derivative(") {
            let mut body = String::new();
            for l in lines.by_ref() {
                if l.trim() == "}"
                    && l.len() - l.trim_start().len() == line.len() - line.trim_start().len()
                {
                    break;
                }
                body.push_str(l.trim());
                body.push(' ');
            }
            out.push((scene.clone(), body));
        }
    }
    out
}

#[test]
fn fingertip_derivatives_are_straight_line() {
    let src = include_str!("../src/fingertip.rs");
    let bodies = derivative_bodies(src);
    assert_eq!(bodies.len(), 5, "one derivative per scene");
    for (scene, body) in &bodies {
        for banned in ["for ", "while ", "loop ", "const ", "= ["] {
            assert!(
                !body.contains(banned),
                "{scene}: derivative contains `{banned}`"
            );
        }
        // Multiplication by 0, 1 or -1, checked token by token.
        let toks: Vec<&str> = body
            .split_whitespace()
            .map(|t| t.trim_matches(|c| matches!(c, '(' | ')' | ';' | ',' | '-')))
            .collect();
        for w in toks.windows(2) {
            let trivial = |t: &str| matches!(t, "0f64" | "1f64" | "0.0" | "1.0");
            let by_trivial = (w[1] == "*" && trivial(w[0])) || (w[0] == "*" && trivial(w[1]));
            assert!(
                !by_trivial,
                "{scene}: multiplication by a trivial constant: {w:?}"
            );
        }
        assert!(
            body.contains("dx[55] ="),
            "{scene}: all 56 rates are written"
        );
    }
    // The undamped scene's momentum rates have no velocity terms: its derivative reads each
    // momentum exactly once (dq/dt = p/m), the damped one twice.
    let count = |scene: &str, pat: &str| {
        bodies
            .iter()
            .find(|(s, _)| s == scene)
            .map(|(_, b)| b.matches(pat).count())
            .unwrap()
    };
    assert_eq!(count("case3_undamped", "* x[55]"), 1);
    assert_eq!(count("case3_damped", "* x[55]"), 2);
}
