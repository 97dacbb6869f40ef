//! Semantic analysis: resolves names, checks every declaration, and produces the analysed
//! [`model::Model`]: the bond graph and, per scene, numeric element laws. All errors are
//! collected; nothing here panics on bad input.

pub mod expr;
mod fields;
pub mod model;

use crate::diagnostic::{Diagnostic, Diagnostics, Span};
use crate::ir::dag::Dag;
use crate::syntax::ast::{self, ElementKind, Item, Segment, Value};
use expr::{Scope, lower};
use model::*;
use std::collections::HashMap;

/// The one law-defining entry of an element: `= value` or `{ key: value }`.
#[derive(Clone, Debug)]
struct Spec {
    key: Option<ast::Ident>,
    value: Value,
}

struct Decls<'a> {
    params: Vec<(&'a ast::Ident, &'a ast::Expr)>,
    elements: Vec<&'a ast::ElementDecl>,
    specs: Vec<Option<Spec>>,
}

/// Checks a parsed model and resolves it.
pub fn analyse(m: &ast::Model) -> Result<Model, Diagnostics> {
    let mut diags = Diagnostics::default();
    check_module_name(&m.name, "model", &mut diags);
    for item in &m.items {
        if let Item::Scene(s) = item {
            check_module_name(&s.name, "scene", &mut diags);
        }
    }
    let mut names: HashMap<&str, Span> = HashMap::new();
    fn declare<'a>(
        names: &mut HashMap<&'a str, Span>,
        id: &'a ast::Ident,
        diags: &mut Diagnostics,
    ) -> bool {
        if let Some(prev) = names.get(id.name.as_str()) {
            diags.push(
                Diagnostic::new(
                    id.span,
                    format!(
                        "duplicate name `{}`: every parameter and element needs its own name",
                        id.name
                    ),
                )
                .with_related(*prev, format!("`{}` is first declared here", id.name)),
            );
            false
        } else {
            names.insert(&id.name, id.span);
            true
        }
    }

    let mut decls = Decls {
        params: Vec::new(),
        elements: Vec::new(),
        specs: Vec::new(),
    };
    let mut fem = fields::Fem::default();
    let mesh_names: Vec<&str> = m
        .items
        .iter()
        .filter_map(|i| {
            if let Item::Mesh(c) = i {
                Some(c.name.name.as_str())
            } else {
                None
            }
        })
        .collect();
    let mut bonds_ast = Vec::new();
    let mut outputs_ast = Vec::new();
    let mut scenes_ast = Vec::new();
    let mut inits = Vec::new();
    let (mut horizon, mut sample) = (None, None);
    for item in &m.items {
        match item {
            Item::Param(id, e) => {
                if declare(&mut names, id, &mut diags) {
                    decls.params.push((id, e));
                }
            }
            Item::Element(el) if fields::Fem::is_field_decl(el, &mesh_names) => {
                if declare(&mut names, &el.name, &mut diags) {
                    fem.add_field(el);
                }
            }
            Item::Element(el) => {
                if declare(&mut names, &el.name, &mut diags) {
                    decls.specs.push(element_spec(el, &mut diags));
                    decls.elements.push(el);
                }
            }
            Item::Bond(b) => bonds_ast.push(b),
            Item::Output(o) => outputs_ast.extend(o.iter()),
            Item::Scene(s) => scenes_ast.push(s),
            Item::Init(a) => inits.push(a),
            Item::Horizon(e) => horizon = Some(e),
            Item::Sample(e) => sample = Some(e),
            Item::Material(c) => {
                if declare(&mut names, &c.name, &mut diags) {
                    fem.add_material(c);
                }
            }
            Item::Mesh(c) => {
                if declare(&mut names, &c.name, &mut diags) {
                    fem.add_mesh(c);
                }
            }
            Item::Node(id, p) => {
                if declare(&mut names, id, &mut diags) {
                    fem.add_node(id, p);
                }
            }
            Item::Fix(p) => fem.add_fix(p),
        }
    }

    let mut elements: Vec<Element> = decls
        .elements
        .iter()
        .map(|d| Element {
            name: d.name.name.clone(),
            span: d.name.span,
            kind: d.kind,
            bonds: Vec::new(),
            ports: Vec::new(),
        })
        .collect();
    let index: HashMap<&str, ElemId> = decls
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| (e.name.name.as_str(), i))
        .collect();
    let param_names: Vec<&str> = decls
        .params
        .iter()
        .map(|(id, _)| id.name.as_str())
        .collect();

    let base_params = eval_params(&decls.params, &HashMap::new(), &mut diags);
    fem.build(&base_params, &mut diags);
    let mut bonds = Vec::new();
    fem.expand(&mut elements, &mut bonds, &base_params, &mut diags);
    let errors_before_bonds = diags.errors.len();
    for b in &bonds_ast {
        let is_group = |p: &ast::Path| p.single().is_some_and(|id| fem.is_group(&id.name));
        let is_failed = |p: &ast::Path| p.single().is_some_and(|id| fem.is_failed(&id.name));
        if is_failed(&b.from) || is_failed(&b.to) {
            continue;
        }
        if is_group(&b.from) || is_group(&b.to) {
            fem.multibond(b, &mut elements, &mut bonds, &mut diags);
            continue;
        }
        let from = resolve_element(&b.from, &index, &param_names, &mut diags);
        let to = resolve_element(&b.to, &index, &param_names, &mut diags);
        if let (Some(from), Some(to)) = (from, to) {
            if from == to {
                diags.error(
                    b.span,
                    format!(
                        "bond from `{}` to itself: a bond joins two different elements",
                        elements[from].name
                    ),
                );
                continue;
            }
            let id = bonds.len();
            elements[from].bonds.push(id);
            elements[to].bonds.push(id);
            bonds.push(Bond {
                from,
                to,
                span: b.span,
            });
        }
    }
    // A bond that could not be resolved is missing from the counts; checking them would only
    // echo that error as "has 0 bonds" on both of its elements.
    if diags.errors.len() == errors_before_bonds {
        check_ports(&elements, &bonds, &mut diags);
    }

    let mut outputs = Vec::new();
    for o in &outputs_ast {
        let ast::OutputItem::Path(p) = o;
        match fem.output(p, &elements) {
            Some(Ok(outs)) => outputs.extend(outs),
            Some(Err(d)) => diags.push(d),
            None => outputs.extend(resolve_output(o, &elements, &index, &mut diags)),
        }
    }

    let base_horizon =
        horizon.and_then(|e| positive_const(e, &base_params, "the horizon", &mut diags));
    let base_sample =
        sample.and_then(|e| positive_const(e, &base_params, "the output step", &mut diags));
    let mut base_init = vec![None; elements.len()];
    for a in &inits {
        set_init(
            a,
            &elements,
            &index,
            &base_params,
            &mut base_init,
            &mut diags,
        );
    }

    let mut scenes = Vec::new();
    if scenes_ast.is_empty() {
        let mut laws = build_laws(&elements, &decls.specs, &base_params, &mut diags);
        fem.scene_laws(
            &elements,
            &base_params,
            &fields::FieldOverrides::default(),
            &mut laws,
            &mut diags,
        );
        scenes.push(Scene {
            name: "nominal".into(),
            span: m.name.span,
            params: base_params.clone(),
            laws,
            init: base_init.clone(),
            horizon: base_horizon,
            sample: base_sample,
        });
    }
    let mut scene_names: HashMap<&str, Span> = HashMap::new();
    for s in &scenes_ast {
        if let Some(prev) = scene_names.insert(&s.name.name, s.name.span) {
            diags.push(
                Diagnostic::new(s.name.span, format!("duplicate scene `{}`", s.name.name))
                    .with_related(prev, "first declared here"),
            );
            continue;
        }
        let mut scene_diags = Diagnostics::default();
        let mut overrides: HashMap<String, &ast::Expr> = HashMap::new();
        let mut specs = decls.specs.clone();
        let (mut horizon, mut sample) = (base_horizon, base_sample);
        let mut scene_inits = Vec::new();
        let mut field_ov = fields::FieldOverrides::default();
        for item in &s.items {
            match item {
                ast::SceneItem::Set(a) => {
                    if !fem.apply_override(a, &base_params, &mut field_ov, &mut scene_diags) {
                        apply_override(
                            a,
                            &decls,
                            &index,
                            &mut overrides,
                            &mut specs,
                            &mut scene_diags,
                        );
                    }
                }
                ast::SceneItem::Init(a) => scene_inits.push(a),
                ast::SceneItem::Horizon(e) => {
                    horizon = Some(e.clone()).and_then(|e| {
                        positive_const(&e, &base_params, "the horizon", &mut scene_diags)
                    })
                }
                ast::SceneItem::Sample(e) => {
                    sample = Some(e.clone()).and_then(|e| {
                        positive_const(&e, &base_params, "the output step", &mut scene_diags)
                    })
                }
            }
        }
        let params = eval_params(&decls.params, &overrides, &mut scene_diags);
        let mut init = base_init.clone();
        for a in &inits {
            set_init(a, &elements, &index, &params, &mut init, &mut scene_diags);
        }
        for a in scene_inits {
            set_init(a, &elements, &index, &params, &mut init, &mut scene_diags);
        }
        let mut laws = build_laws(&elements, &specs, &params, &mut scene_diags);
        fem.scene_laws(&elements, &params, &field_ov, &mut laws, &mut scene_diags);
        diags.extend(scene_diags);
        scenes.push(Scene {
            name: s.name.name.clone(),
            span: s.name.span,
            params,
            laws,
            init,
            horizon,
            sample,
        });
    }
    dedup(&mut diags);
    diags.finish(Model {
        name: m.name.name.clone(),
        span: m.name.span,
        elements,
        bonds,
        outputs,
        scenes,
        meshes: fem.mesh_infos(),
    })
}

/// Models and scenes become Rust modules, so their names must not be Rust keywords.
fn check_module_name(id: &ast::Ident, what: &str, diags: &mut Diagnostics) {
    const KEYWORDS: &[&str] = &[
        "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
        "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move",
        "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait",
        "true", "type", "unsafe", "use", "where", "while", "abstract", "become", "box", "do",
        "final", "gen", "macro", "override", "priv", "try", "typeof", "unsized", "virtual",
        "yield",
    ];
    if KEYWORDS.contains(&id.name.as_str()) {
        diags.error(id.span, format!("`{}` is a Rust keyword and cannot name a {what} (it becomes a module of the generated code): rename it, e.g. `{}_{what}`", id.name, id.name));
    }
}

/// The same error found once per scene is reported once.
fn dedup(diags: &mut Diagnostics) {
    let mut seen = std::collections::HashSet::new();
    diags.errors.retain(|d| {
        !d.message.is_empty() && seen.insert((format!("{:?}", d.span), d.message.clone()))
    });
}

fn element_spec(el: &ast::ElementDecl, diags: &mut Diagnostics) -> Option<Spec> {
    let allowed = allowed_fields(el.kind);
    let mut specs: Vec<Spec> = Vec::new();
    if let Some(v) = &el.value {
        specs.push(Spec {
            key: None,
            value: v.clone(),
        });
    }
    for f in &el.fields {
        if !allowed.contains(&f.name.name.as_str()) {
            diags.error(
                f.name.span,
                unknown_field_message(el.kind, &el.name.name, &f.name.name),
            );
            continue;
        }
        specs.push(Spec {
            key: Some(f.name.clone()),
            value: Value::Expr(f.value.clone()),
        });
    }
    let is_junction = matches!(el.kind, ElementKind::Zero | ElementKind::One);
    if is_junction {
        if let Some(s) = specs.first() {
            diags.error(
                s.value.span(),
                format!(
                    "a {}-junction takes no value: write `{} {};`",
                    el.kind.keyword(),
                    el.kind.keyword(),
                    el.name.name
                ),
            );
        }
        return None;
    }
    match specs.len() {
        0 => {
            diags.error(
                el.name.span,
                format!(
                    "{} `{}` needs a value: {}",
                    el.kind.keyword(),
                    el.name.name,
                    value_hint(el.kind, &el.name.name)
                ),
            );
            None
        }
        1 => specs.pop(),
        _ => {
            diags.error(
                specs[1].value.span(),
                format!(
                    "{} `{}` is given more than one law: keep exactly one of `= value`, {}",
                    el.kind.keyword(),
                    el.name.name,
                    allowed
                        .iter()
                        .map(|f| format!("`{f}:`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            );
            None
        }
    }
}

fn allowed_fields(kind: ElementKind) -> &'static [&'static str] {
    match kind {
        ElementKind::C => &["compliance", "capacitance", "stiffness", "H"],
        ElementKind::I => &["inertia", "mass", "inductance", "H"],
        ElementKind::R => &["resistance", "r", "conductance", "e", "f"],
        ElementKind::Tf | ElementKind::Gy => &["ratio"],
        ElementKind::Se => &["effort"],
        ElementKind::Sf => &["flow"],
        ElementKind::Zero | ElementKind::One => &[],
    }
}

fn unknown_field_message(kind: ElementKind, name: &str, field: &str) -> String {
    let allowed = allowed_fields(kind);
    if allowed.is_empty() {
        format!("unknown field `{field}`: a junction has no fields")
    } else {
        format!(
            "unknown field `{field}` of {} `{name}`: expected one of {}",
            kind.keyword(),
            allowed
                .iter()
                .map(|f| format!("`{f}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

fn value_hint(kind: ElementKind, name: &str) -> String {
    match kind {
        ElementKind::C => format!(
            "`C {name} = compliance;`, `C {name} {{ stiffness: k }};` or `C {name} {{ H: 0.5 * k * q^2 }};`"
        ),
        ElementKind::I => format!("`I {name} = mass;` or `I {name} {{ H: p^2 / (2 * m) }};`"),
        ElementKind::R => format!(
            "`R {name} = resistance;`, `R {name} {{ e: b * tanh(f) }};` or `R {name} {{ f: e / r }};`"
        ),
        ElementKind::Tf => format!("`TF {name} = ratio;`"),
        ElementKind::Gy => format!("`GY {name} = ratio;`"),
        ElementKind::Se => {
            format!("`Se {name} = effort;`, a time function such as `step(1.0, 0.5)`, or `input`")
        }
        ElementKind::Sf => format!("`Sf {name} = flow;`, a time function, or `input`"),
        ElementKind::Zero | ElementKind::One => String::new(),
    }
}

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

fn check_ports(elements: &[Element], bonds: &[Bond], diags: &mut Diagnostics) {
    for (i, el) in elements.iter().enumerate() {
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

fn resolve_output(
    o: &ast::OutputItem,
    elements: &[Element],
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

fn eval_params(
    params: &[(&ast::Ident, &ast::Expr)],
    overrides: &HashMap<String, &ast::Expr>,
    diags: &mut Diagnostics,
) -> HashMap<String, f64> {
    let mut env = HashMap::new();
    for (id, e) in params {
        let e = overrides.get(&id.name).copied().unwrap_or(*e);
        let ctx = format!(
            "parameter `{}` (parameters are constants of earlier parameters)",
            id.name
        );
        match const_value(e, &env, &ctx) {
            Ok(v) => {
                env.insert(id.name.clone(), v);
            }
            Err(d) => {
                diags.push(d);
                env.insert(id.name.clone(), f64::NAN);
            }
        }
    }
    env
}

/// Evaluates a constant expression (numbers and parameters).
pub fn const_value(
    e: &ast::Expr,
    params: &HashMap<String, f64>,
    context: &str,
) -> Result<f64, Diagnostic> {
    let mut dag = Dag::new();
    let scope = Scope {
        params,
        locals: &[],
        time: false,
        context,
    };
    let id = lower(&mut dag, e, &scope)?;
    match dag.as_const(id) {
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(Diagnostic::new(
            e.span,
            format!("{context} evaluates to {v}: it must be a finite number"),
        )),
        None => Err(Diagnostic::new(
            e.span,
            format!("{context} must be a constant"),
        )),
    }
}

fn positive_const(
    e: &ast::Expr,
    params: &HashMap<String, f64>,
    what: &str,
    diags: &mut Diagnostics,
) -> Option<f64> {
    match const_value(e, params, what) {
        Ok(v) if v > 0.0 => Some(v),
        Ok(v) => {
            diags.error(e.span, format!("{what} is {v}: it must be positive"));
            None
        }
        Err(d) => {
            diags.push(d);
            None
        }
    }
}

fn set_init(
    a: &ast::Assign,
    elements: &[Element],
    index: &HashMap<&str, ElemId>,
    params: &HashMap<String, f64>,
    init: &mut [Option<f64>],
    diags: &mut Diagnostics,
) {
    let Some((el, var)) = a.target.pair() else {
        diags.error(
            a.target.span,
            "an initial condition is written `init C.q = value;` or `init I.p = value;`",
        );
        return;
    };
    let Some(&e) = index.get(el.name.as_str()) else {
        diags.error(
            el.span,
            format!("unknown element `{}` in initial condition", el.name),
        );
        return;
    };
    let ok = matches!(
        (elements[e].kind, var.name.as_str()),
        (ElementKind::C, "q") | (ElementKind::I, "p")
    );
    if !ok {
        diags.error(
            var.span,
            format!(
                "`{}.{}` is not a state: initial conditions set `q` of a C or `p` of an I",
                el.name, var.name
            ),
        );
        return;
    }
    match &a.value {
        Value::Input(s) => diags.error(*s, "an initial condition must be a constant, not an input"),
        Value::Expr(x) => match const_value(x, params, "an initial condition") {
            Ok(v) => init[e] = Some(v),
            Err(d) => diags.push(d),
        },
    }
}

fn apply_override<'a>(
    a: &'a ast::Assign,
    decls: &Decls,
    index: &HashMap<&str, ElemId>,
    overrides: &mut HashMap<String, &'a ast::Expr>,
    specs: &mut [Option<Spec>],
    diags: &mut Diagnostics,
) {
    let head = a.target.head();
    if a.target.segments.len() == 1 && decls.params.iter().any(|(id, _)| id.name == head.name) {
        match &a.value {
            Value::Expr(e) => {
                overrides.insert(head.name.clone(), e);
            }
            Value::Input(s) => diags.error(
                *s,
                format!(
                    "parameter `{}` cannot be an input: only sources (Se, Sf) take `input`",
                    head.name
                ),
            ),
        }
        return;
    }
    let Some(&e) = index.get(head.name.as_str()) else {
        let mut m = format!(
            "unknown scene override `{}`: no parameter or element of that name",
            a.target.text()
        );
        let all = decls
            .params
            .iter()
            .map(|(id, _)| id.name.as_str())
            .chain(index.keys().copied());
        if let Some(s) = suggest(&head.name, all) {
            m.push_str(&format!("; did you mean `{s}`?"));
        }
        diags.error(head.span, m);
        return;
    };
    let el = decls.elements[e];
    if matches!(el.kind, ElementKind::Zero | ElementKind::One) {
        diags.error(
            head.span,
            format!("junction `{}` has no value to override", head.name),
        );
        return;
    }
    if matches!(a.value, Value::Input(_)) && !matches!(el.kind, ElementKind::Se | ElementKind::Sf) {
        diags.error(
            a.value.span(),
            format!(
                "{} `{}` cannot be an input: only sources (Se, Sf) take `input`",
                el.kind.keyword(),
                head.name
            ),
        );
        return;
    }
    match a.target.segments.as_slice() {
        [_] => {
            // The element's one law entry keeps its meaning (`D = 0` sets `D`'s resistance).
            let key = specs[e].as_ref().and_then(|s| s.key.clone());
            specs[e] = Some(Spec {
                key,
                value: a.value.clone(),
            });
        }
        [_, Segment::Name(field)] => {
            if !allowed_fields(el.kind).contains(&field.name.as_str()) {
                diags.error(
                    field.span,
                    unknown_field_message(el.kind, &head.name, &field.name),
                );
                return;
            }
            specs[e] = Some(Spec {
                key: Some(field.clone()),
                value: a.value.clone(),
            });
        }
        _ => diags.error(
            a.target.span,
            format!(
                "cannot override `{}`: write `NAME = value;` or `NAME.field = value;`",
                a.target.text()
            ),
        ),
    }
}

fn build_laws(
    elements: &[Element],
    specs: &[Option<Spec>],
    params: &HashMap<String, f64>,
    diags: &mut Diagnostics,
) -> Vec<Law> {
    elements
        .iter()
        .enumerate()
        .map(|(i, el)| {
            specs
                .get(i)
                .and_then(|spec| build_law(el, spec.as_ref(), params, diags))
                .unwrap_or(Law::Junction)
        })
        .collect()
}

fn build_law(
    el: &Element,
    spec: Option<&Spec>,
    params: &HashMap<String, f64>,
    diags: &mut Diagnostics,
) -> Option<Law> {
    if matches!(el.kind, ElementKind::Zero | ElementKind::One) {
        return Some(Law::Junction);
    }
    let spec = spec?;
    let key = spec.key.as_ref().map(|k| k.name.as_str());
    let name = &el.name;
    let mut check = |r: Result<Law, Diagnostic>| match r {
        Ok(l) => Some(l),
        Err(d) => {
            diags.push(d);
            None
        }
    };
    let expr = match &spec.value {
        Value::Input(s) => {
            return match el.kind {
                ElementKind::Se => Some(Law::Effort(Source::Input)),
                ElementKind::Sf => Some(Law::Flow(Source::Input)),
                _ => {
                    diags.error(
                        *s,
                        format!(
                            "{} `{name}` cannot be an input: only sources (Se, Sf) take `input`",
                            el.kind.keyword()
                        ),
                    );
                    None
                }
            };
        }
        Value::Expr(e) => e,
    };
    let positive = |what: &str, allow_zero: bool| -> Result<f64, Diagnostic> {
        let ctx = format!("the {what} of {} `{name}`", el.kind.keyword());
        let v = const_value(expr, params, &ctx)?;
        if v > 0.0 || (allow_zero && v == 0.0) {
            Ok(v)
        } else {
            let bound = if allow_zero { ">= 0" } else { "> 0" };
            Err(Diagnostic::new(
                expr.span,
                format!(
                    "physically invalid {what} {v} for {} `{name}`: it must be {bound}",
                    el.kind.keyword()
                ),
            ))
        }
    };
    let validate = |local: &str, what: &str| -> Result<(), Diagnostic> {
        let mut dag = Dag::new();
        let v = dag.var(0);
        let ctx = format!("the {what} of {} `{name}`", el.kind.keyword());
        lower(
            &mut dag,
            expr,
            &Scope {
                params,
                locals: &[(local, v)],
                time: false,
                context: &ctx,
            },
        )
        .map(|_| ())
    };
    match (el.kind, key) {
        (ElementKind::C, None | Some("compliance") | Some("capacitance")) => check(
            positive(key.unwrap_or("compliance"), false)
                .map(|c| Law::Storage(Storage::Linear { modulus: 1.0 / c })),
        ),
        (ElementKind::C, Some("stiffness")) => check(
            positive("stiffness", false).map(|k| Law::Storage(Storage::Linear { modulus: k })),
        ),
        (ElementKind::I, None | Some("inertia") | Some("mass") | Some("inductance")) => check(
            positive(key.unwrap_or("mass"), false)
                .map(|m| Law::Storage(Storage::Linear { modulus: 1.0 / m })),
        ),
        (ElementKind::C, Some("H")) => check(
            validate("q", "stored energy H(q)")
                .map(|_| Law::Storage(Storage::Energy(expr.clone()))),
        ),
        (ElementKind::I, Some("H")) => check(
            validate("p", "stored energy H(p)")
                .map(|_| Law::Storage(Storage::Energy(expr.clone()))),
        ),
        (ElementKind::R, None | Some("resistance") | Some("r")) => {
            check(positive("resistance", true).map(|r| Law::R(Resistor::Linear(r))))
        }
        (ElementKind::R, Some("conductance")) => {
            check(positive("conductance", false).map(|g| Law::R(Resistor::Linear(1.0 / g))))
        }
        (ElementKind::R, Some("e")) => {
            check(validate("f", "effort law e(f)").map(|_| Law::R(Resistor::Effort(expr.clone()))))
        }
        (ElementKind::R, Some("f")) => {
            check(validate("e", "flow law f(e)").map(|_| Law::R(Resistor::Flow(expr.clone()))))
        }
        (ElementKind::Tf | ElementKind::Gy, _) => {
            let ctx = format!("the ratio of {} `{name}`", el.kind.keyword());
            check(const_value(expr, params, &ctx).and_then(|n| {
                if n == 0.0 {
                    Err(Diagnostic::new(expr.span, format!("physically invalid ratio 0 for {} `{name}`: a ratio of zero disconnects its ports; remove the element instead", el.kind.keyword())))
                } else if el.kind == ElementKind::Tf {
                    Ok(Law::Tf(n))
                } else {
                    Ok(Law::Gy(n))
                }
            }))
        }
        (ElementKind::Se | ElementKind::Sf, _) => {
            let ctx = format!("the value of {} `{name}`", el.kind.keyword());
            let mut dag = Dag::new();
            check(
                lower(
                    &mut dag,
                    expr,
                    &Scope {
                        params,
                        locals: &[],
                        time: true,
                        context: &ctx,
                    },
                )
                .map(|_| {
                    let s = Source::Expr(expr.clone());
                    if el.kind == ElementKind::Se {
                        Law::Effort(s)
                    } else {
                        Law::Flow(s)
                    }
                }),
            )
        }
        _ => None,
    }
}
