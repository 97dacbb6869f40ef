//! Name resolution: bond ends, outputs and near-miss suggestions; port-count checks.

use super::fields::Fem;
use super::model::*;
use crate::diagnostic::Diagnostics;
use crate::syntax::ast::{self, ElementKind};
use std::collections::HashMap;

fn resolve_element(
    p: &ast::Path,
    index: &HashMap<&str, ElemId>,
    params: &[&str],
    diags: &mut Diagnostics,
) -> Option<ElemId> {
    let Some(id) = p.single() else {
        diags.error(
            p.span,
            format!(
                "`{}` is not an element name: a bond joins two elements by name",
                p.text()
            ),
        );
        return None;
    };
    if let Some(&e) = index.get(id.name.as_str()) {
        return Some(e);
    }
    let msg = if params.contains(&id.name.as_str()) {
        format!(
            "`{}` is a parameter, not an element: a bond joins two elements",
            id.name
        )
    } else {
        let mut m = format!(
            "bond to an undefined name `{}`: declare the element first (e.g. `C {} = 1.0;`)",
            id.name, id.name
        );
        if let Some(s) = suggest(&id.name, index.keys().copied()) {
            m.push_str(&format!(", or did you mean `{s}`?"));
        }
        m
    };
    diags.error(id.span, msg);
    None
}

/// The closest name within a small edit distance, for "did you mean" hints.
pub fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, c)| *d <= 2.min(c.len().max(1)))
        .min()
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != b[j]))
                .min(row[j] + 1)
                .min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

pub(super) fn check_ports(
    elements: &IndexVec<ElemId, Element>,
    bonds: &IndexVec<BondId, Bond>,
    diags: &mut Diagnostics,
) {
    for (i, el) in elements.iter_enumerated() {
        let n = el.bonds.len();
        match el.kind {
            ElementKind::C | ElementKind::R if el.is_field() => {}
            ElementKind::Se
            | ElementKind::Sf
            | ElementKind::C
            | ElementKind::I
            | ElementKind::R => {
                if n != 1 {
                    diags.error(el.span, format!("{} `{}` has {n} bonds: a one-port element has exactly one; join several bonds through a 0- or 1-junction", el.kind.keyword(), el.name));
                }
            }
            ElementKind::Tf | ElementKind::Gy => {
                let ins = el.bonds.iter().filter(|&&b| bonds[b].to == i).count();
                if n != 2 || ins != 1 {
                    diags.error(el.span, format!("{} `{}` has {n} bonds ({ins} in, {} out): a two-port needs exactly one bond in (port 1) and one bond out (port 2)", el.kind.keyword(), el.name, n - ins));
                }
            }
            ElementKind::Zero | ElementKind::One => {
                if n < 2 {
                    diags.error(
                        el.span,
                        format!(
                            "{}-junction `{}` has {n} bond{}: a junction joins at least two bonds",
                            el.kind.keyword(),
                            el.name,
                            if n == 1 { "" } else { "s" }
                        ),
                    );
                }
            }
        }
    }
}

pub(super) fn resolve_output(
    o: &ast::OutputItem,
    elements: &IndexVec<ElemId, Element>,
    index: &HashMap<&str, ElemId>,
    diags: &mut Diagnostics,
) -> Option<Output> {
    let ast::OutputItem::Path(p) = o;
    let name = p.text();
    let kind = if let Some(id) = p.single() {
        match id.name.as_str() {
            "energy" => OutputKind::Energy,
            "power" => OutputKind::Power,
            "dissipation" => OutputKind::Dissipation,
            other => {
                let msg = match index.get(other) {
                    Some(_) => format!(
                        "output `{other}` needs a variable: `{other}.e`, `{other}.f`, `{other}.q`, `{other}.p` or `{other}.power`"
                    ),
                    None => format!(
                        "unknown output `{other}`: expected `energy`, `power`, `dissipation` or ELEMENT.VARIABLE"
                    ),
                };
                diags.error(id.span, msg);
                return None;
            }
        }
    } else if let Some((el, var)) = p.pair() {
        let Some(&e) = index.get(el.name.as_str()) else {
            let mut m = format!("unknown element `{}` in output", el.name);
            if let Some(s) = suggest(&el.name, index.keys().copied()) {
                m.push_str(&format!(": did you mean `{s}`?"));
            }
            diags.error(el.span, m);
            return None;
        };
        let k = elements[e].kind;
        match (var.name.as_str(), k) {
            ("e", _) => OutputKind::Effort(e),
            ("f", _) => OutputKind::Flow(e),
            ("power", _) => OutputKind::ElementPower(e),
            ("q", ElementKind::C) | ("p", ElementKind::I) => OutputKind::State(e),
            (v, _) => {
                let state = match k {
                    ElementKind::C => ", `q`",
                    ElementKind::I => ", `p`",
                    _ => "",
                };
                diags.error(
                    var.span,
                    format!(
                        "{} `{}` has no variable `{v}`: expected `e`, `f`{state} or `power`",
                        k.keyword(),
                        el.name
                    ),
                );
                return None;
            }
        }
    } else {
        diags.error(p.span, format!("cannot output `{name}`: expected `energy`, `power`, `dissipation` or ELEMENT.VARIABLE"));
        return None;
    };
    Some(Output {
        name,
        kind,
        span: p.span,
    })
}

/// Resolves one `bond A -> B`: a multibond between vector elements, or one scalar bond.
pub(super) fn bond(
    b: &ast::BondDecl,
    fem: &Fem,
    index: &HashMap<&str, ElemId>,
    param_names: &[&str],
    elements: &mut IndexVec<ElemId, Element>,
    bonds: &mut IndexVec<BondId, Bond>,
    diags: &mut Diagnostics,
) {
    let is_group = |p: &ast::Path| p.single().is_some_and(|id| fem.is_group(&id.name));
    let is_failed = |p: &ast::Path| p.single().is_some_and(|id| fem.is_failed(&id.name));
    if is_failed(&b.from) || is_failed(&b.to) {
        return;
    }
    if is_group(&b.from) || is_group(&b.to) {
        fem.multibond(b, elements, bonds, diags);
        return;
    }
    let from = resolve_element(&b.from, index, param_names, diags);
    let to = resolve_element(&b.to, index, param_names, diags);
    if let (Some(from), Some(to)) = (from, to) {
        if from == to {
            diags.error(
                b.span,
                format!(
                    "bond from `{}` to itself: a bond joins two different elements",
                    elements[from].name
                ),
            );
            return;
        }
        let id = bonds.push(Bond {
            from,
            to,
            span: b.span,
        });
        elements[from].bonds.push(id);
        elements[to].bonds.push(id);
    }
}
