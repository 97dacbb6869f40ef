//! The generated file's text: prettyplease's layout, then a pass that only moves whitespace and
//! adds line comments (token streams carry no comments, and the `include!`d files never see
//! rustfmt). Runs of array elements that are plain literals (numbers, strings, `[]`, state
//! kinds), one a line from prettyplease, are packed several a line up to [`WIDTH`] columns;
//! and each `dx[i] = ...` line of a straight-line derivative gets `// <state name>`. The
//! result is deterministic and parses to the same tokens.

use crate::equations::SceneEquations;
use std::collections::HashMap;

/// The widest line the packing writes (a single element wider than this stays alone).
pub const WIDTH: usize = 100;

/// The formatted source of an emitted file whose scene modules are `scenes`.
pub fn format_source(file: &syn::File, scenes: &[SceneEquations]) -> String {
    let text = prettyplease::unparse(file);
    let names: HashMap<&str, Vec<&str>> = scenes
        .iter()
        .map(|s| {
            let states = s.states.iter().map(|x| x.name.as_str()).collect();
            (s.scene.as_str(), states)
        })
        .collect();
    let commented = state_comments(&text, &names);
    pack_literals(&commented)
}

/// Appends `// NAME` to each line that starts `dx[i] = ` inside a scene's `fn derivative`.
fn state_comments(text: &str, names: &HashMap<&str, Vec<&str>>) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 8);
    let mut scene: Option<&Vec<&str>> = None;
    // The indentation of the `pub fn derivative(` line while inside its body.
    let mut in_derivative: Option<usize> = None;
    for line in text.lines() {
        let t = line.trim_start();
        let indent = line.len() - t.len();
        let module = t
            .strip_prefix("pub mod ")
            .and_then(|r| r.strip_suffix(" {"));
        if let Some(states) = module.and_then(|name| names.get(name)) {
            scene = Some(states);
        }
        if t.starts_with("pub fn derivative(") {
            in_derivative = Some(indent);
        } else if in_derivative == Some(indent) && t == "}" {
            in_derivative = None;
        }
        out.push_str(line);
        if in_derivative.is_some() {
            let name = scene.and_then(|states| states.get(assigned_rate(t)?));
            if let Some(name) = name {
                out.push_str(" // ");
                out.push_str(name);
            }
        }
        out.push('\n');
    }
    out
}

/// `i` when `line` (trimmed) starts `dx[i] = `.
fn assigned_rate(line: &str) -> Option<usize> {
    let rest = line.strip_prefix("dx[")?;
    let close = rest.find(']')?;
    let i = rest[..close].parse().ok()?;
    rest[close..].starts_with("] = ").then_some(i)
}

/// Packs runs of lines that are each one literal array element at the same indentation.
fn pack_literals(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut run: Vec<&str> = Vec::new();
    let mut run_indent = 0;
    let flush = |out: &mut String, run: &mut Vec<&str>, indent: usize| {
        let mut line = String::new();
        for item in run.drain(..) {
            if !line.is_empty() && indent + line.len() + 1 + item.len() > WIDTH {
                push_line(out, indent, &line);
                line.clear();
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(item);
        }
        if !line.is_empty() {
            push_line(out, indent, &line);
        }
    };
    for line in text.lines() {
        let t = line.trim_start();
        let indent = line.len() - t.len();
        if is_literal_element(t) {
            if !run.is_empty() && indent != run_indent {
                flush(&mut out, &mut run, run_indent);
            }
            run_indent = indent;
            run.push(t);
            continue;
        }
        flush(&mut out, &mut run, run_indent);
        out.push_str(line);
        out.push('\n');
    }
    flush(&mut out, &mut run, run_indent);
    out
}

fn push_line(out: &mut String, indent: usize, line: &str) {
    out.push_str(&" ".repeat(indent));
    out.push_str(line);
    out.push('\n');
}

/// A whole line `LITERAL,`: a number, a string without escapes, `[]` or a state kind.
fn is_literal_element(t: &str) -> bool {
    let Some(e) = t.strip_suffix(',') else {
        return false;
    };
    let number = {
        let digits = e.strip_prefix('-').unwrap_or(e);
        digits.starts_with(|c: char| c.is_ascii_digit())
            && digits
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '+' | '-'))
    };
    let string = e.len() >= 2
        && e.starts_with('"')
        && e.ends_with('"')
        && !e[1..e.len() - 1].contains(['"', '\\']);
    number
        || string
        || e == "[]"
        || e == "::bgdsl::StateKind::Displacement"
        || e == "::bgdsl::StateKind::Momentum"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packs_literal_runs_within_the_width() {
        let mut text = String::from("    pub const X: [f64; 40] = [\n");
        for i in 0..40 {
            text.push_str(&format!("        -0.{i}e-7,\n"));
        }
        text.push_str("    ];\n");
        let packed = pack_literals(&text);
        assert!(packed.lines().all(|l| l.len() <= WIDTH));
        assert!(packed.lines().count() < 10);
        let squash = |s: &str| s.split_whitespace().collect::<String>();
        assert_eq!(squash(&packed), squash(&text));
    }

    #[test]
    fn leaves_code_alone() {
        let text = "        f(\n            t,\n            x,\n        );\n        // 1.0,\n";
        assert_eq!(pack_literals(text), text);
    }

    #[test]
    fn names_the_rates() {
        let names = HashMap::from([("s", vec!["a.q", "b.p"])]);
        let text = "    pub mod s {\n        pub fn derivative(\n        ) {\n            dx[1] = x[0];\n        }\n        dx[0] = 1.0;\n    }\n";
        let out = state_comments(text, &names);
        assert!(out.contains("dx[1] = x[0]; // b.p\n"));
        assert!(
            out.contains("        dx[0] = 1.0;\n"),
            "outside the derivative: no comment"
        );
    }
}
