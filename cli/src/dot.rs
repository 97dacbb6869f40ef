//! `bgsim dot`: the analysed bond graph as Graphviz DOT text.
//!
//! One node per element (labelled with its keyword and name), one edge per bond in
//! declaration order, labelled with its number (1-based, as in `Compiled::causal_dump`). Every
//! edge is drawn `dir=both` from the bond's `from` element to its `to` element: the half arrow
//! (`lvee`) at the head shows the power direction, and a `tee` marks the causal stroke at the
//! end that receives the effort (the end opposite to the element that sets it). Storage in
//! derivative causality is drawn dashed. The text needs no Graphviz to produce; render it with
//! `dot -Tsvg`.

use bgdsl_codegen::Compiled;
use bgdsl_codegen::causality::End;
use bgdsl_codegen::syntax::ast::ElementKind;

use crate::Failure;

pub fn run(file: &str, scene: Option<&str>) -> Result<(), Failure> {
    let text = crate::read_model(file)?;
    let c = crate::compile(file, &text)?;
    let names: Vec<&str> = c.scenes.iter().map(|s| s.scene.as_str()).collect();
    // The causal graph does not depend on the scene; --scene names the drawing and is checked.
    let scene = match scene {
        Some(_) => Some(crate::choose_scene(file, &c.model.name, &names, scene)?),
        None if names.len() <= 1 => names.first().copied(),
        None => None,
    };
    print!("{}", to_dot(&c, scene));
    Ok(())
}

/// A DOT string literal.
fn quoted(s: &str) -> String {
    let mut q = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' | '\\' => {
                q.push('\\');
                q.push(ch);
            }
            '\n' => q.push_str("\\n"),
            _ => q.push(ch),
        }
    }
    q.push('"');
    q
}

/// The DOT text of a compiled model's bond graph.
pub fn to_dot(c: &Compiled, scene: Option<&str>) -> String {
    let m = &c.model;
    let title = match scene {
        Some(s) => format!("{} (scene {s})", m.name),
        None => m.name.clone(),
    };
    let mut out = format!("digraph {} {{\n", quoted(&m.name));
    out.push_str(&format!("    label={};\n", quoted(&title)));
    out.push_str("    rankdir=LR;\n    node [shape=plaintext, fontname=\"Helvetica\"];\n");
    out.push_str("    edge [dir=both, fontname=\"Helvetica\", fontsize=10];\n");
    for (i, el) in m.elements.iter_enumerated() {
        let label = match el.kind {
            ElementKind::Zero | ElementKind::One => format!("{}: {}", el.kind.keyword(), el.name),
            _ => format!("{} {}", el.kind.keyword(), el.name),
        };
        let storage = matches!(el.kind, ElementKind::C | ElementKind::I);
        let style = if storage && !c.causality.is_integral(i) {
            ", style=dashed, shape=box, tooltip=\"derivative causality (eliminated)\""
        } else {
            ""
        };
        out.push_str(&format!("    e{i} [label={}{style}];\n", quoted(&label)));
    }
    for (b, bond) in m.bonds.iter_enumerated() {
        // The effort setter's opposite end receives the effort and carries the stroke.
        let (head, tail) = match c.causality.effort_by[b] {
            End::From => ("teelvee", "none"),
            End::To => ("lvee", "tee"),
        };
        let setter = match c.causality.effort_by[b] {
            End::From => &m.elements[bond.from].name,
            End::To => &m.elements[bond.to].name,
        };
        out.push_str(&format!(
            "    e{} -> e{} [label=\"{}\", arrowhead={head}, arrowtail={tail}, tooltip={}];\n",
            bond.from,
            bond.to,
            b.index() + 1,
            quoted(&format!("bond {}: effort set by {setter}", b.index() + 1)),
        ));
    }
    out.push_str("}\n");
    out
}
