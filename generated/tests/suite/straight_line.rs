//! The checked-in derivatives are straight-line code that leaves out what a scene does not
//! need (CONVENTIONS §4): no loops, no multiplication by 0 or 1, no constant arrays (in the
//! block form the fingertip gets, only the 2-lane constant pairs, none of them 0 or ±1), and no
//! damping terms in the undamped scene.

fn derivative_bodies(src: &str) -> Vec<(String, String)> {
    bodies_of(src, "derivative")
}

/// Per scene module, the body of its `fn NAME(`, on one line.
fn bodies_of(src: &str, name: &str) -> Vec<(String, String)> {
    let head = format!("pub fn {name}(");
    let mut out = Vec::new();
    let mut scene = String::new();
    let mut lines = src.lines();
    while let Some(line) = lines.next() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("pub mod ") {
            scene = rest.trim_end_matches(" {").to_string();
        }
        if t.starts_with(&head) {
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

/// No loops, no constant arrays, no multiplication by 0, 1 or -1.
fn assert_straight_line(scene: &str, body: &str) {
    for banned in ["for ", "while ", "loop ", "const ", "= ["] {
        assert!(
            !body.contains(banned),
            "{scene}: straight-line code contains `{banned}`"
        );
    }
    assert_no_trivial_products(scene, body);
}

/// Multiplication by 0, 1 or -1, checked token by token.
fn assert_no_trivial_products(scene: &str, body: &str) {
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
}

/// The block form: no loops and no constant array beyond the lane pairs `[a, b]` of the
/// 2-lane products, none of whose constants is 0, 1 or -1 (such entries are plain terms), and
/// no scalar multiplication by a trivial constant either. Returns the number of lane pairs.
fn assert_blocks(scene: &str, body: &str) -> usize {
    for banned in ["for ", "while ", "loop ", "const "] {
        assert!(
            !body.contains(banned),
            "{scene}: block code contains `{banned}`"
        );
    }
    let mut pairs = 0;
    for piece in body.split('[').skip(1) {
        let Some((inside, _)) = piece.split_once(']') else {
            continue;
        };
        let lanes: Vec<Result<f64, _>> = inside.split(", ").map(str::parse::<f64>).collect();
        if lanes.len() == 2 && lanes.iter().all(Result::is_ok) {
            pairs += 1;
            for v in lanes.into_iter().flatten() {
                assert!(
                    v != 0.0 && v.abs() != 1.0,
                    "{scene}: a lane of [{inside}] is a trivial constant"
                );
            }
        }
    }
    assert_no_trivial_products(scene, body);
    pairs
}

#[test]
fn fingertip_derivatives_are_straight_line() {
    let src = include_str!("../../src/fingertip.rs");
    let bodies = derivative_bodies(src);
    assert_eq!(bodies.len(), 5, "one derivative per scene");
    for (scene, body) in &bodies {
        // The cost model's choice for every scene of the fingertip (generate --stats).
        assert!(assert_blocks(scene, body) > 100, "{scene}: the block form");
        assert!(
            body.contains("dx[55] ="),
            "{scene}: all 56 rates are written"
        );
    }
    // The fingertip's scenes are autonomous: no time derivative is emitted.
    assert!(bodies_of(src, "time_derivative").is_empty());
    // The undamped scene's momentum rates have no velocity terms: its derivative reads each
    // momentum pair exactly once (dq/dt = p/m), the damped one twice (and damping).
    let count = |scene: &str, pat: &str| {
        bodies
            .iter()
            .find(|(s, _)| s == scene)
            .map(|(_, b)| b.matches(pat).count())
            .unwrap()
    };
    assert_eq!(count("case3_undamped", "p[27])"), 1);
    assert_eq!(count("case3_damped", "p[27])"), 2);
}

/// A non-autonomous model: the derivative and `∂f/∂t` are straight-line too, and `∂f/∂t`
/// reads no state (the loads are functions of `t` alone and the scene is linear).
#[test]
fn time_derivatives_are_straight_line() {
    let src = include_str!("../../src/two_mass_loads.rs");
    let derivatives = derivative_bodies(src);
    let times = bodies_of(src, "time_derivative");
    assert_eq!(derivatives.len(), 3, "one derivative per scene");
    assert_eq!(times.len(), 3, "one time derivative per scene");
    for (scene, body) in derivatives.iter().chain(&times) {
        assert_straight_line(scene, body);
    }
    for (scene, body) in &times {
        assert!(
            body.contains("dfdt[3] ="),
            "{scene}: all 4 rates are written"
        );
        assert!(
            !body.contains("x["),
            "{scene}: ∂f/∂t of a linear scene reads no state"
        );
    }
}
